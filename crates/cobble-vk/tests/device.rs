//! Device-layer tests on the real driver (lavapipe on CI), validation on.
//! Without a Vulkan driver these fail and say what to install.

use cobble_vk::{
    vk, Access, Buffer, CommandBuffer, Device, Image, ImageDesc, InstanceDesc, Memory, Semaphore,
    TimestampPool, VkError,
};

fn device() -> Device {
    Device::new(&InstanceDesc {
        validation: true,
        extensions: Vec::new(),
    })
    .unwrap_or_else(|e| panic!("cannot create a validated Vulkan device: {e}"))
}

fn assert_clean(d: &Device) {
    let (e, w) = d.log().counts();
    assert_eq!((e, w), (0, 0), "validation messages:\n{}", d.log().report());
}

fn image(d: &Device, format: vk::Format) -> Image {
    image_with_mips(d, format, 1)
}

/// A 16x8 transfer and sampled image with `mips` levels.
fn image_with_mips(d: &Device, format: vk::Format, mips: u32) -> Image {
    Image::new(
        d,
        &ImageDesc {
            name: "test image",
            width: 16,
            height: 8,
            mips,
            format,
            usage: vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::SAMPLED,
        },
    )
    .unwrap()
}

/// A host-readable buffer the size of an RGBA8 test image.
fn readback(d: &Device, name: &str) -> Buffer {
    Buffer::new(
        d,
        name,
        16 * 8 * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Readback,
    )
    .unwrap()
}

fn states(img: &Image) -> Vec<Access> {
    (0..img.mips()).map(|l| img.state(l)).collect()
}

#[test]
fn readback_rgba8_and_rgba32f() {
    let d = device();
    for (format, expect) in [
        (vk::Format::R8G8B8A8_UNORM, vec![255u8, 0, 255, 255]),
        (
            vk::Format::R32G32B32A32_SFLOAT,
            [1.0f32, 0.0, 1.0, 1.0]
                .iter()
                .flat_map(|f| f.to_le_bytes())
                .collect(),
        ),
    ] {
        let img = image(&d, format);
        let mut cmd = CommandBuffer::new(&d, "clear").unwrap();
        cmd.barrier(&img, Access::TransferWrite);
        cmd.clear_color(&img, [1.0, 0.0, 1.0, 1.0]);
        let done = cmd.submit(&[]).unwrap();
        d.wait(done).unwrap();
        let bytes = cobble_vk::transfer::read_image(&d, &img).unwrap();
        assert_eq!(bytes.len(), 16 * 8 * expect.len());
        for px in bytes.chunks(expect.len()) {
            assert_eq!(px, expect.as_slice(), "{format:?}");
        }
    }
    assert_clean(&d);
}

/// The log must catch errors, or an empty log proves nothing: a clear
/// followed by a copy of the same image with no barrier between them is a
/// read-after-write hazard that only synchronization validation reports.
#[test]
fn validation_log_catches_a_missing_barrier() {
    let d = device();
    let img = image(&d, vk::Format::R8G8B8A8_UNORM);
    let buf = readback(&d, "hazard readback");
    let mut cmd = CommandBuffer::new(&d, "hazard").unwrap();
    cmd.barrier(&img, Access::General);
    cmd.clear_color(&img, [1.0; 4]);
    // Deliberately no barrier here: General serves both the clear and the
    // copy, so only the missing dependency is wrong.
    cmd.copy_image_to_buffer(&img, &buf);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    let msgs = d.log().messages();
    assert!(
        msgs.iter().any(|m| m.id_name.contains("SYNC-HAZARD-READ")),
        "expected a sync hazard, got: {msgs:?}"
    );
}

/// A buffer dropped while a submission that uses it is blocked on a gate
/// stays alive until the timeline passes that submission.
#[test]
fn deferred_destruction_waits_for_the_timeline() {
    let d = device();
    let gate = Semaphore::timeline(&d, "gate").unwrap();
    let src = Buffer::new(
        &d,
        "src",
        1024,
        vk::BufferUsageFlags::TRANSFER_SRC,
        Memory::Upload,
    )
    .unwrap();
    let dst = Buffer::new(
        &d,
        "dst",
        1024,
        vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Gpu,
    )
    .unwrap();
    let mut cmd = CommandBuffer::new(&d, "gated copy").unwrap();
    cmd.copy_buffer(&src, &dst);
    let done = cmd.submit(&[(&gate, 1)]).unwrap();
    let before = d.pending_destruction();
    drop(src);
    drop(dst);
    d.collect_garbage().unwrap();
    assert!(
        d.completed().unwrap() < done,
        "submission ran before its gate opened"
    );
    assert_eq!(
        d.pending_destruction(),
        before + 2,
        "buffers in use were destroyed before the GPU finished"
    );
    gate.signal(1).unwrap();
    d.wait(done).unwrap();
    assert_eq!(
        d.pending_destruction(),
        0,
        "garbage not collected after the timeline passed"
    );
    assert_clean(&d);
}

#[test]
fn timestamps_measure_gpu_time() {
    let d = device();
    let pool = TimestampPool::new(&d, "t", 2).unwrap();
    let img = image(&d, vk::Format::R8G8B8A8_UNORM);
    let mut cmd = CommandBuffer::new(&d, "timed").unwrap();
    cmd.reset_queries(&pool);
    cmd.timestamp(&pool, 0);
    cmd.barrier(&img, Access::TransferWrite);
    cmd.clear_color(&img, [0.5; 4]);
    cmd.timestamp(&pool, 1);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    let t = pool.read_ns().unwrap();
    assert!(t[1] >= t[0] && t[0] > 0.0, "{t:?}");
    assert_clean(&d);
}

#[test]
fn zero_sized_image_is_an_error_not_a_panic() {
    let d = device();
    let r = Image::new(
        &d,
        &ImageDesc {
            name: "empty",
            width: 0,
            height: 4,
            mips: 1,
            format: vk::Format::R8_UNORM,
            usage: vk::ImageUsageFlags::SAMPLED,
        },
    );
    assert!(r.is_err());
    assert_clean(&d);
}

#[test]
fn allocations_made_counts_each_allocation() {
    let d = device();
    let before = d.allocations_made();
    let buf = Buffer::new(
        &d,
        "counted",
        256,
        vk::BufferUsageFlags::TRANSFER_SRC,
        Memory::Upload,
    )
    .unwrap();
    assert_eq!(d.allocations_made(), before + 1);
    let img = image(&d, vk::Format::R8G8B8A8_UNORM);
    assert_eq!(d.allocations_made(), before + 2);
    drop((buf, img));
    d.wait_idle().unwrap();
    assert_eq!(d.allocations_made(), before + 2, "frees must not lower it");
    assert_clean(&d);
}

#[test]
fn images_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Image>();
}

#[test]
fn tracked_state_follows_recorded_barriers() {
    use Access::*;
    let d = device();
    let img = image_with_mips(&d, vk::Format::R8G8B8A8_UNORM, 4);
    assert_eq!(states(&img), [Undefined; 4]);
    let mut cmd = CommandBuffer::new(&d, "states").unwrap();
    cmd.barrier_levels(&img, TransferWrite, 1, 3);
    assert_eq!(
        states(&img),
        [Undefined, TransferWrite, TransferWrite, TransferWrite]
    );
    cmd.barrier_levels(&img, TransferRead, 0, 2);
    assert_eq!(
        states(&img),
        [TransferRead, TransferRead, TransferWrite, TransferWrite]
    );
    cmd.barrier(&img, FragmentSampled);
    assert_eq!(states(&img), [FragmentSampled; 4]);
    // Read after the same read: nothing to record, the state stays.
    cmd.barrier(&img, FragmentSampled);
    assert_eq!(states(&img), [FragmentSampled; 4]);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    // The state carries over to the next command buffer.
    assert_eq!(img.state(3), FragmentSampled);
    img.assume_state(General);
    assert_eq!(states(&img), [General; 4]);
    assert_clean(&d);
}

/// Transitions of partial level ranges through several states, across two
/// submissions, with a mip chain built by blits in between: sync
/// validation must find nothing, and level 0 must read back as uploaded.
#[test]
fn partial_level_transitions_are_clean() {
    use Access::*;
    let d = device();
    let img = image_with_mips(&d, vk::Format::R8G8B8A8_UNORM, ImageDesc::full_mips(16, 8));
    let data: Vec<u8> = (0..16 * 8 * 4).map(|i| (i * 7 % 251) as u8).collect();
    let mut cmd = CommandBuffer::new(&d, "mips").unwrap();
    let staging = cobble_vk::transfer::upload_level0(&mut cmd, &d, &img, &data).unwrap();
    cmd.barrier_levels(&img, TransferRead, 0, 1);
    for l in 1..img.mips() {
        // Level l is still TransferWrite from the upload: a write after a
        // write, so this barrier is recorded, not skipped.
        cmd.barrier_levels(&img, TransferWrite, l, 1);
        cmd.blit_down(&img, l);
        cmd.barrier_levels(&img, TransferRead, l, 1);
    }
    cmd.barrier(&img, FragmentSampled);
    cmd.barrier_levels(&img, FragmentSampled, 1, 2);
    cmd.barrier_levels(&img, ComputeRead, 2, 3);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    drop(staging);

    let mut cmd = CommandBuffer::new(&d, "more states").unwrap();
    cmd.barrier_levels(&img, TransferWrite, 3, 2);
    cmd.barrier_levels(&img, General, 1, 3);
    cmd.barrier_levels(&img, TransferRead, 1, 1);
    cmd.barrier_levels(&img, TransferWrite, 2, 1);
    cmd.blit_down(&img, 2);
    cmd.barrier(&img, FragmentSampled);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    assert_eq!(states(&img), [FragmentSampled; 5]);
    assert_eq!(cobble_vk::transfer::read_image(&d, &img).unwrap(), data);
    assert_eq!(img.state(0), TransferRead);
    assert_eq!(img.state(1), FragmentSampled);
    assert_clean(&d);
}

/// Clearing twice with a barrier to the same write state between: the
/// barrier must be recorded (write after write), or sync validation reports
/// a hazard.
#[test]
fn a_repeated_write_state_still_gets_a_barrier() {
    let d = device();
    let img = image(&d, vk::Format::R8G8B8A8_UNORM);
    let mut cmd = CommandBuffer::new(&d, "clear twice").unwrap();
    cmd.barrier(&img, Access::TransferWrite);
    cmd.clear_color(&img, [1.0; 4]);
    cmd.barrier(&img, Access::TransferWrite);
    cmd.clear_color(&img, [0.0; 4]);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    assert_eq!(
        cobble_vk::transfer::read_image(&d, &img).unwrap(),
        vec![0u8; 16 * 8 * 4]
    );
    assert_clean(&d);
}

/// One command buffer reused for several frames: each frame clears the
/// image to its own colour and copies it out. No frame after the first
/// creates a Vulkan object or allocates, and validation stays clean.
#[test]
fn restart_reuses_one_command_buffer() {
    let d = device();
    let img = image(&d, vk::Format::R8G8B8A8_UNORM);
    let buf = readback(&d, "frame readback");
    let mut cmd = CommandBuffer::new(&d, "frame").unwrap();
    let allocations = d.allocations_made();
    for frame in 0..4u8 {
        if frame > 0 {
            cmd.restart().unwrap();
        }
        cmd.barrier(&img, Access::TransferWrite);
        cmd.clear_color(&img, [f32::from(frame) / 255.0, 0.0, 0.0, 1.0]);
        cmd.barrier(&img, Access::TransferRead);
        cmd.copy_image_to_buffer(&img, &buf);
        cmd.memory_barrier(Access::TransferWrite, Access::HostRead);
        let done = cmd.submit(&[]).unwrap();
        d.wait(done).unwrap();
        assert_eq!(&buf.read().unwrap()[..4], [frame, 0, 0, 255]);
        assert_eq!(d.pending_destruction(), 0, "frame {frame} left garbage");
    }
    assert_eq!(d.allocations_made(), allocations);
    assert_clean(&d);
}

/// `restart` refuses while the last submission is in flight (held back by
/// a gate semaphore, so the timing is certain) or before any submission;
/// a second `submit` without a restart is refused too.
#[test]
fn restart_refuses_a_buffer_in_flight() {
    let d = device();
    let gate = Semaphore::timeline(&d, "gate").unwrap();
    let img = image(&d, vk::Format::R8G8B8A8_UNORM);
    let mut cmd = CommandBuffer::new(&d, "gated").unwrap();
    assert!(
        matches!(cmd.restart(), Err(VkError::Invalid(_))),
        "restart while recording"
    );
    cmd.barrier(&img, Access::TransferWrite);
    cmd.clear_color(&img, [1.0; 4]);
    let done = cmd.submit(&[(&gate, 1)]).unwrap();
    assert!(matches!(cmd.submit(&[]), Err(VkError::Invalid(_))));
    assert!(d.completed().unwrap() < done);
    assert!(
        matches!(cmd.restart(), Err(VkError::Invalid(_))),
        "restart while in flight"
    );
    gate.signal(1).unwrap();
    d.wait(done).unwrap();
    cmd.restart().unwrap();
    cmd.barrier(&img, Access::TransferWrite);
    cmd.clear_color(&img, [0.0; 4]);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    assert_clean(&d);
}

/// A borrowed buffer records, refuses submit and restart, and frees nothing
/// when dropped: its pool stays the engine's to destroy.
#[test]
fn borrowed_command_buffer_is_left_to_its_engine() {
    let d = device();
    let pending = d.pending_destruction();
    // SAFETY: the test plays the engine: it creates the pool and buffer,
    // begins it, and ends and destroys them after the wrapper is gone.
    unsafe {
        let raw = d.raw();
        let pool = raw
            .create_command_pool(&vk::CommandPoolCreateInfo::default(), None)
            .unwrap();
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        let cb = raw.allocate_command_buffers(&alloc).unwrap()[0];
        raw.begin_command_buffer(cb, &vk::CommandBufferBeginInfo::default())
            .unwrap();
        let mut cmd = CommandBuffer::borrowed(&d, cb);
        cmd.begin_label("engine pass");
        cmd.end_label();
        assert!(matches!(cmd.submit(&[]), Err(VkError::Invalid(_))));
        assert!(matches!(cmd.restart(), Err(VkError::Invalid(_))));
        drop(cmd);
        assert_eq!(d.pending_destruction(), pending);
        raw.end_command_buffer(cb).unwrap();
        raw.destroy_command_pool(pool, None);
    }
    assert_clean(&d);
}

/// Every image is checked against the device before it is created: beyond
/// `maxImageDimension2D`, a format unsupported for the usage, or more
/// levels than the format allows give `ImageLimit` naming the limit; the
/// driver never sees the image and nothing is allocated.
#[test]
fn images_beyond_device_limits_are_refused() {
    let d = device();
    let max = d.adapter().max_image_dimension_2d;
    assert!(max >= 4096, "Vulkan guarantees 4096, got {max}");
    let before = d.allocations_made();
    for (width, mips, format, usage, limit) in [
        (
            max + 1,
            1,
            vk::Format::R8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
            "maxImageDimension2D",
        ),
        (
            70_000,
            1,
            vk::Format::R8G8B8A8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
            "maxImageDimension2D",
        ),
        // sRGB formats are not storage-capable.
        (
            64,
            1,
            vk::Format::R8G8B8A8_SRGB,
            vk::ImageUsageFlags::STORAGE,
            "supported formats",
        ),
        (
            64,
            40,
            vk::Format::R8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
            "maxMipLevels",
        ),
    ] {
        let r = Image::new(
            &d,
            &ImageDesc {
                name: "too much",
                width,
                height: 1,
                mips,
                format,
                usage,
            },
        );
        match r {
            Err(VkError::ImageLimit { limit: l, .. }) => {
                assert!(l.contains(limit), "{width} {format:?}: {l}")
            }
            Err(e) => panic!("{width} {format:?}: unexpected {e}"),
            Ok(_) => panic!("{width} {format:?}: created"),
        }
    }
    assert_eq!(d.allocations_made(), before, "nothing allocated");
    assert_clean(&d);
}

/// The requirement check that `Device::borrowed` (and adapter choice) runs
/// names what is missing: a real adapter's description with one feature,
/// the push-descriptor extension, or the API version taken away.
#[test]
fn a_missing_requirement_is_named() {
    let instance = cobble_vk::Instance::new(&InstanceDesc::default()).unwrap();
    let real = instance.choose_adapter().unwrap();
    assert!(real.check().is_ok(), "{:?}", real.missing());
    let without = |name: &str| {
        let mut a = real.clone();
        let f = a.features.iter_mut().find(|(n, _)| *n == name).unwrap();
        f.1 = false;
        a.check().unwrap_err()
    };
    for (name, what) in [
        ("dynamicRendering", "feature"),
        ("synchronization2", "feature"),
        ("timelineSemaphore", "feature"),
        ("VK_KHR_push_descriptor", "extension"),
    ] {
        let e = without(name);
        assert!(
            matches!(&e, VkError::MissingFeature { name: n, what: w, .. } if *n == name && *w == what),
            "{e:?}"
        );
        let text = e.to_string();
        assert!(text.contains(name) && text.contains(&real.name), "{text}");
    }
    let mut old = real.clone();
    old.api_version = vk::make_api_version(0, 1, 2, 0);
    let e = old.check().unwrap_err();
    assert!(e.to_string().contains("Vulkan 1.3"), "{e}");
    // The physical device must be one of the instance's.
    assert!(instance.adapter_of(vk::PhysicalDevice::null()).is_err());
    let same = instance.adapter_of(real.physical_device()).unwrap();
    assert_eq!(same.name, real.name);
}
