//! Device-layer tests on the real driver (lavapipe on CI), validation on.
//! Without a Vulkan driver these fail and say what to install.

use cobble_vk::{
    vk, Access, Buffer, CommandBuffer, Device, Image, ImageDesc, InstanceDesc, Memory, Semaphore,
    TimestampPool,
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
    Image::new(
        d,
        &ImageDesc {
            name: "test image",
            width: 16,
            height: 8,
            mips: 1,
            format,
            usage: vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST,
        },
    )
    .unwrap()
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
        cmd.image_barrier(&img, Access::Undefined, Access::TransferWrite, None);
        cmd.clear_color(&img, Access::TransferWrite, [1.0, 0.0, 1.0, 1.0]);
        let done = cmd.submit(&[]).unwrap();
        d.wait(done).unwrap();
        let bytes = cobble_vk::transfer::read_image(&d, &img, Access::TransferWrite).unwrap();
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
    let buf = Buffer::new(
        &d,
        "hazard readback",
        16 * 8 * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Readback,
    )
    .unwrap();
    let mut cmd = CommandBuffer::new(&d, "hazard").unwrap();
    cmd.image_barrier(&img, Access::Undefined, Access::General, None);
    cmd.clear_color(&img, Access::General, [1.0; 4]);
    // Deliberately no barrier here.
    cmd.copy_image_to_buffer(&img, Access::General, &buf);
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
    cmd.image_barrier(&img, Access::Undefined, Access::TransferWrite, None);
    cmd.clear_color(&img, Access::TransferWrite, [0.5; 4]);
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
