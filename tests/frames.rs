//! The renderer's structure, validation on: one `record` path for every
//! target (the offscreen path and a caller's own command buffer and
//! attachments give the same pixels), frames in flight on separate slots,
//! no device allocation, no heap allocation in `record` and no pipeline
//! creation in steady state, depth read back only on request, textures
//! shared by source.

use crate::common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts the heap allocations of the current thread while it is asked to
/// (tests run as threads: each counts only its own).
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note_allocation() {
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: every call is forwarded to the system allocator unchanged; the
// counting touches only const-initialised thread locals (no allocation).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Heap allocations this thread makes in `f`.
fn heap_allocations<T>(f: impl FnOnce() -> T) -> (T, u64) {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    let out = f();
    COUNTING.with(|c| c.set(false));
    (out, ALLOCATIONS.with(|n| n.get()))
}

use cobble::scene::Scene;
use cobble::vk::transfer::read_image;
use cobble::vk::{vk, Access, CommandBuffer, Device, Image, ImageDesc};
use cobble::DEPTH_FORMAT;
use cobble::{FrameInput, Targets, View};
use cobble::{RenderError, RenderOptions, Renderer};

const SIZE: u32 = 128;

fn opts() -> RenderOptions {
    RenderOptions {
        width: SIZE,
        height: SIZE,
        ..Default::default()
    }
}

fn attachment(d: &Device, name: &str, format: vk::Format) -> Image {
    let usage = if format == DEPTH_FORMAT {
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
    } else {
        vk::ImageUsageFlags::COLOR_ATTACHMENT
    };
    Image::new(
        d,
        &ImageDesc {
            name,
            width: SIZE,
            height: SIZE,
            mips: 1,
            format,
            usage: usage | vk::ImageUsageFlags::TRANSFER_SRC,
        },
    )
    .unwrap()
}

/// A view of the default scene with the camera moved sideways by `dx`.
fn moved(scene: &Scene, dx: f32) -> View {
    let mut v = View::of(scene);
    v.camera.scene_mut().unwrap().position.x += dx;
    v
}

/// 100 frames of the same view: after the first, no device memory is
/// allocated and no pipeline is created; every frame is the same image.
#[test]
fn steady_state_allocates_nothing() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let opts = RenderOptions {
        aov: true,
        ..opts()
    };
    let mut p = r.prepare(&scene, &opts).unwrap();
    let pipelines = r.pipeline_count();
    assert!(pipelines > 0, "prepare created the scene's pipelines");
    let view = View::of(&scene);
    let first = r.render(&mut p, &view, &opts).unwrap();
    let after_first = d.allocations_made();
    for i in 1..100 {
        let f = r.render(&mut p, &view, &opts).unwrap();
        assert!(f.rgba8 == first.rgba8, "frame {i} differs from frame 0");
    }
    assert_eq!(
        d.allocations_made(),
        after_first,
        "device allocations after the first frame"
    );
    assert_eq!(
        r.pipeline_count(),
        pipelines,
        "pipelines created while drawing"
    );
    drop((p, r));
    common::assert_clean(&d);
}

/// `record` of a steady frame allocates nothing on the heap: the plan's
/// vectors are the slot's and keep their capacity, labels are made at
/// prepare, and command recording (barriers, attachments, descriptors)
/// uses the stack. Checked on the default scene (shadow maps, a point
/// light, AOV targets) and on a dynamic height field (its update recorded
/// every frame), with the view moving so every frame is planned anew.
#[test]
fn steady_record_allocates_nothing_on_the_heap() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let dynamic = cobble::scene::load_scene(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/puddle-ripples.toml"),
    )
    .unwrap();
    for scene in [Scene::sidewalk(), dynamic] {
        let opts = RenderOptions {
            aov: true,
            ..opts()
        };
        let mut p = r.prepare(&scene, &opts).unwrap();
        let color = attachment(&d, "colour", vk::Format::R8G8B8A8_SRGB);
        let depth = attachment(&d, "depth", DEPTH_FORMAT);
        let aovs: Vec<Image> = (0..cobble::AOV_TARGETS)
            .map(|i| attachment(&d, &format!("aov {i}"), cobble::AOV_FORMAT))
            .collect();
        let aov_refs: Vec<&Image> = aovs.iter().collect();
        let targets = Targets {
            color: &color,
            depth: Some(&depth),
            aov: &aov_refs,
            area: None,
            depth_convention: Default::default(),
        };
        let shading = opts.shading();
        r.prepare_pipelines(&mut p, &shading, targets.formats())
            .unwrap();
        let mut cmds: Vec<CommandBuffer> = (0..cobble::FRAMES_IN_FLIGHT)
            .map(|s| CommandBuffer::new(&d, &format!("frame slot {s}")).unwrap())
            .collect();
        let mut counts = Vec::new();
        for frame in 0..8usize {
            let slot = frame % cobble::FRAMES_IN_FLIGHT;
            let mut view = View::at(&scene, frame as f32 * 0.1);
            view.camera.scene_mut().unwrap().position.x += frame as f32 * 0.05;
            let input = FrameInput {
                slot,
                view: &view,
                shading: &shading,
            };
            let cmd = &mut cmds[slot];
            if frame >= cobble::FRAMES_IN_FLIGHT {
                cmd.restart().unwrap();
            }
            let (result, n) = heap_allocations(|| r.record(cmd, &mut p, &input, &targets));
            result.unwrap();
            d.wait(cmd.submit(&[]).unwrap()).unwrap();
            counts.push(n);
        }
        // The first frame of each slot grows its plan; none after.
        assert!(
            counts[cobble::FRAMES_IN_FLIGHT..].iter().all(|n| *n == 0),
            "heap allocations per recorded frame: {counts:?}"
        );
        if scene.materials.iter().any(|m| m.dynamic.is_some()) {
            assert!(
                p.dynamic_writes() >= 8,
                "the dynamic field was updated every frame"
            );
        }
        drop((cmds, p));
    }
    drop(r);
    common::assert_clean(&d);
}

/// An engine's own attachments (here a BGRA swapchain-style colour format)
/// and command buffer: `record` gives the pixels of the offscreen path, and
/// two frames on the two slots can be in flight at once.
#[test]
fn record_into_caller_targets_matches_offscreen() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let opts = opts();
    let mut p = r.prepare(&scene, &opts).unwrap();
    let views = [moved(&scene, 0.0), moved(&scene, 0.3)];
    let offscreen: Vec<Vec<u8>> = views
        .iter()
        .map(|v| r.render(&mut p, v, &opts).unwrap().rgba8)
        .collect();

    let bgra = vk::Format::B8G8R8A8_SRGB;
    let targets: Vec<(Image, Image)> = (0..2)
        .map(|i| {
            (
                attachment(&d, &format!("engine colour {i}"), bgra),
                attachment(&d, &format!("engine depth {i}"), DEPTH_FORMAT),
            )
        })
        .collect();
    let shading = opts.shading();
    let t0 = Targets {
        color: &targets[0].0,
        depth: Some(&targets[0].1),
        aov: &[],
        area: None,
        depth_convention: Default::default(),
    };
    // Pipelines for a new format must be prepared first: recording never
    // creates one.
    let mut cmd = CommandBuffer::new(&d, "unprepared").unwrap();
    let frame = FrameInput {
        slot: 0,
        view: &views[0],
        shading: &shading,
    };
    assert!(matches!(
        r.record(&mut cmd, &mut p, &frame, &t0),
        Err(RenderError::NotPrepared(_))
    ));
    drop(cmd);
    r.prepare_pipelines(&mut p, &shading, t0.formats()).unwrap();

    // Both frames recorded and submitted before either is waited for.
    let mut done = Vec::new();
    for (slot, (view, (color, depth))) in views.iter().zip(&targets).enumerate() {
        let mut cmd = CommandBuffer::new(&d, &format!("engine frame {slot}")).unwrap();
        let t = Targets {
            color,
            depth: Some(depth),
            aov: &[],
            area: None,
            depth_convention: Default::default(),
        };
        let frame = FrameInput {
            slot,
            view,
            shading: &shading,
        };
        r.record(&mut cmd, &mut p, &frame, &t).unwrap();
        done.push(cmd.submit(&[]).unwrap());
    }
    for (k, ((color, _), expected)) in targets.iter().zip(&offscreen).enumerate() {
        d.wait(done[k]).unwrap();
        assert_eq!(
            color.state(0),
            Access::ColorAttachment,
            "record leaves colour"
        );
        let bgra = read_image(&d, color).unwrap();
        let rgba: Vec<u8> = bgra
            .chunks(4)
            .flat_map(|p| [p[2], p[1], p[0], p[3]])
            .collect();
        let differing = rgba
            .chunks(4)
            .zip(expected.chunks(4))
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(
            differing, 0,
            "frame {k}: {differing} pixels differ from offscreen"
        );
    }
    assert_ne!(offscreen[0], offscreen[1], "the two views differ");
    drop((targets, p, r));
    common::assert_clean(&d);
}

/// Depth is read back only when asked for, and then holds the scene.
#[test]
fn depth_is_read_back_only_on_request() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&scene, &opts()).unwrap();
    let view = View::of(&scene);
    let plain = r.render(&mut p, &view, &opts()).unwrap();
    assert!(plain.depth.is_none());
    let with = RenderOptions {
        read_depth: true,
        ..opts()
    };
    let f = r.render(&mut p, &view, &with).unwrap();
    let depth = f.depth.expect("depth was asked for");
    assert_eq!(depth.len(), (SIZE * SIZE) as usize);
    assert!(depth.iter().all(|z| (0.0..=1.0).contains(z)));
    let covered = depth.iter().filter(|z| **z < 1.0).count();
    assert!(
        covered > depth.len() / 4,
        "only {covered} pixels have geometry"
    );
    assert!(f.rgba8 == plain.rgba8, "reading depth changed the image");
    drop((p, r));
    common::assert_clean(&d);
}

/// The default scene's two materials use the same height and albedo
/// images (their derived normals differ with the depth scale): they share
/// one GPU image each, and the scene total counts them once.
#[test]
fn materials_share_textures_by_source() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let p = r.prepare(&scene, &opts()).unwrap();
    let mem = p.material_memory();
    assert_eq!(mem.len(), 2);
    assert!(mem[0].shared_with.is_empty(), "{mem:?}");
    assert_eq!(mem[1].shared_with, vec![mem[0].name.clone()], "{mem:?}");
    assert!(mem[1].shared_bytes > 0 && mem[1].shared_bytes < mem[1].bytes);
    assert_eq!(
        p.texture_bytes(),
        mem[0].bytes + mem[1].bytes - mem[1].shared_bytes
    );
    drop((p, r));
    common::assert_clean(&d);
}

/// Objects drawing the same mesh share one GPU mesh: the default scene's
/// sphere repeated, plus its floor, is two meshes however many spheres,
/// and an added sphere allocates nothing on the device.
#[test]
fn equal_meshes_share_gpu_buffers() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let base = Scene::sidewalk();
    let mut counts = Vec::new();
    for extra in [1usize, 9] {
        let mut scene = base.clone();
        let sphere = common::sidewalk_sphere(&scene);
        for k in 0..extra {
            let mut o = sphere.clone();
            o.name = format!("sphere {k}");
            o.transform = glam::Mat4::from_translation(glam::Vec3::new(k as f32, 0.5, -3.0))
                * glam::Mat4::from_scale(glam::Vec3::splat(0.3));
            scene.objects.push(o);
        }
        let before = d.allocations_made();
        let p = r.prepare(&scene, &opts()).unwrap();
        counts.push(d.allocations_made() - before);
        assert_eq!(p.mesh_count(), 2, "{} objects", scene.objects.len());
        drop(p);
    }
    // Eight more objects: no device allocation at all (their elements of
    // the slots' `objects` buffers and instance lists are in buffers every
    // scene has).
    assert_eq!(
        counts[1], counts[0],
        "device allocations for 8 more spheres: {counts:?}"
    );
    drop(r);
    common::assert_clean(&d);
}

/// Objects that share mesh, material, pipeline and winding are drawn as
/// instanced batches; the picture is the picture of drawing them one at a
/// time, checked against the same scene in which every sphere has a
/// material of its own (equal parameters and images, so nothing batches):
/// colour, depth, every AOV and the shadow atlas bit for bit the same,
/// with far fewer draws. The spheres stand near and far, a third of them
/// mirrored, and take coarser mesh levels; the default scene's sphere
/// keeps its full mesh and straddles the LOD band chunk by chunk.
#[test]
fn batches_draw_what_objects_draw_one_by_one() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut batched = Scene::sidewalk();
    for l in batched.lights.iter_mut() {
        l.shadows = true;
    }
    let sphere = common::sidewalk_sphere(&batched);
    for k in 0..40 {
        let mut o = sphere.clone();
        o.name = format!("sphere {k}");
        let (i, j) = ((k % 8) as f32, (k / 8) as f32);
        let mirror = if k % 3 == 0 { -1.0 } else { 1.0 };
        o.transform = glam::Mat4::from_translation(glam::Vec3::new(
            (i - 3.5) * 0.5 * (1.0 + j),
            0.2,
            -1.0 - j * j * 2.0,
        )) * glam::Mat4::from_scale(glam::Vec3::new(0.2 * mirror, 0.2, 0.2));
        batched.objects.push(o);
    }
    let mut single = batched.clone();
    let material = sphere.material;
    for (k, o) in single.objects.iter_mut().enumerate() {
        if o.material == material && o.name != "sphere" {
            let mut m = single.materials[material].clone();
            m.name = format!("sphere material {k}");
            single.materials.push(m);
            o.material = single.materials.len() - 1;
        }
    }
    let o = RenderOptions {
        aov: true,
        read_depth: true,
        width: 256,
        height: 256,
        ..Default::default()
    };
    let mut render = |scene: &Scene| {
        let mut p = r.prepare(scene, &o).unwrap();
        let f = r.render(&mut p, &View::of(scene), &o).unwrap();
        let atlas = read_image(r.device(), p.shadow_atlas()).unwrap();
        (f, atlas, p.last_frame_stats())
    };
    let (a, atlas_a, sa) = render(&batched);
    let (b, atlas_b, sb) = render(&single);
    eprintln!(
        "draws: batched {} (shadow maps {}), one at a time {} ({}); coarse objects {}",
        sa.draws, sa.caster_calls, sb.draws, sb.caster_calls, sa.coarse_objects
    );
    common::assert_same_frame(&a, &b, "batched against one material per sphere");
    assert!(atlas_a == atlas_b, "the shadow atlas differs");
    let n = batched.objects.len() as u32;
    assert!(sa.coarse_objects >= 40 && sa.coarse_objects < n, "{sa:?}");
    assert!(sa.bump_chunks > 0 && sa.bump_chunks < sa.chunks, "{sa:?}");
    assert!(
        sa.draws * 2 < sb.draws && sa.caster_calls * 3 < sb.caster_calls,
        "batched {sa:?} against {sb:?}"
    );
    common::assert_clean(&d);
}

/// The number of frame slots is chosen at prepare (1 to 4): with 4, four
/// frames of different views are recorded into their own slots and
/// submitted before any is waited for, and each gives the pixels of the
/// offscreen path; slot 4 is refused before anything is recorded, and so
/// are 0 and 5 slots at prepare. The offscreen path works with 1 slot.
#[test]
fn frame_slots_are_chosen_at_prepare() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let shading = opts().shading();
    let formats = cobble::TargetFormats {
        color: vk::Format::R8G8B8A8_SRGB,
        depth: Some(DEPTH_FORMAT),
        aov: false,
        depth_convention: Default::default(),
    };
    for bad in [0, 5] {
        let e = r.prepare_async_with_slots(&scene, &shading, formats, bad);
        assert!(
            matches!(
                &e,
                Err(RenderError::Option {
                    field: "frame_slots",
                    ..
                })
            ),
            "{bad} slots"
        );
    }
    let (mut p, ready) = r
        .prepare_async_with_slots(&scene, &shading, formats, 4)
        .unwrap();
    d.wait(ready).unwrap();
    assert_eq!(p.frame_slots(), 4);
    let views: Vec<View> = (0..4).map(|k| moved(&scene, k as f32 * 0.2)).collect();
    let targets: Vec<(Image, Image)> = (0..4)
        .map(|i| {
            (
                attachment(&d, &format!("colour {i}"), formats.color),
                attachment(&d, &format!("depth {i}"), DEPTH_FORMAT),
            )
        })
        .collect();
    let mut cmds = Vec::new();
    let mut done = Vec::new();
    for (slot, (view, (color, depth))) in views.iter().zip(&targets).enumerate() {
        let mut cmd = CommandBuffer::new(&d, &format!("slot {slot}")).unwrap();
        let t = Targets {
            color,
            depth: Some(depth),
            aov: &[],
            area: None,
            depth_convention: Default::default(),
        };
        let frame = FrameInput {
            slot,
            view,
            shading: &shading,
        };
        r.record(&mut cmd, &mut p, &frame, &t).unwrap();
        done.push(cmd.submit(&[]).unwrap());
        cmds.push(cmd);
    }
    // A fifth slot does not exist.
    let mut cmd = CommandBuffer::new(&d, "slot 4").unwrap();
    let t = Targets {
        color: &targets[0].0,
        depth: Some(&targets[0].1),
        aov: &[],
        area: None,
        depth_convention: Default::default(),
    };
    let frame = FrameInput {
        slot: 4,
        view: &views[0],
        shading: &shading,
    };
    assert!(matches!(
        r.record(&mut cmd, &mut p, &frame, &t),
        Err(RenderError::Targets(_))
    ));
    drop(cmd);
    let mut pixels = Vec::new();
    for (k, (color, _)) in targets.iter().enumerate() {
        d.wait(done[k]).unwrap();
        pixels.push(read_image(&d, color).unwrap());
    }
    drop((cmds, targets, p));
    // The same views offscreen, through one slot.
    let one = RenderOptions {
        frame_slots: 1,
        ..opts()
    };
    let mut q = r.prepare(&scene, &one).unwrap();
    assert_eq!(q.frame_slots(), 1);
    for (k, view) in views.iter().enumerate() {
        let f = r.render(&mut q, view, &one).unwrap();
        assert!(f.rgba8 == pixels[k], "slot {k} differs from offscreen");
    }
    assert_ne!(pixels[0], pixels[3], "the views differ");
    drop((q, r));
    common::assert_clean(&d);
}

/// The background is the caller's: offscreen (`RenderOptions::background`)
/// and recording into an engine's targets (`Contents::ClearTo`) clear the
/// colour target to it, so every pixel no surface covers (depth 1) is the
/// colour encoded (linear 1, 0.5, 0 → sRGB 255, 188, 0), and every covered
/// pixel is the default frame's.
#[test]
fn the_background_is_the_callers() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let base = RenderOptions {
        read_depth: true,
        ..opts()
    };
    let orange = [1.0, 0.5, 0.0, 1.0];
    let with = RenderOptions {
        background: orange,
        ..base.clone()
    };
    let mut p = r.prepare(&scene, &base).unwrap();
    let view = View::of(&scene);
    let sky = r.render(&mut p, &view, &base).unwrap();
    let mine = r.render(&mut p, &view, &with).unwrap();
    let depth = mine.depth.as_ref().unwrap();
    let empty = depth.iter().filter(|z| **z == 1.0).count();
    assert!(
        empty > 100,
        "the view shows some background ({empty} pixels)"
    );
    for (k, z) in depth.iter().enumerate() {
        let (a, b) = (&sky.rgba8[k * 4..k * 4 + 4], &mine.rgba8[k * 4..k * 4 + 4]);
        if *z == 1.0 {
            assert_eq!(b, &[255, 188, 0, 255], "background pixel {k}");
            assert_ne!(a, b);
        } else {
            assert_eq!(a, b, "covered pixel {k}");
        }
    }
    // The same through record_with into the caller's targets.
    let formats = cobble::TargetFormats {
        color: vk::Format::R8G8B8A8_SRGB,
        depth: Some(DEPTH_FORMAT),
        aov: false,
        depth_convention: Default::default(),
    };
    let shading = base.shading();
    r.prepare_pipelines(&mut p, &shading, formats).unwrap();
    let color = attachment(&d, "colour", formats.color);
    let depth_image = attachment(&d, "depth", DEPTH_FORMAT);
    let targets = Targets {
        color: &color,
        depth: Some(&depth_image),
        aov: &[],
        area: None,
        depth_convention: Default::default(),
    };
    let mut cmd = CommandBuffer::new(&d, "caller's background").unwrap();
    let frame = FrameInput {
        slot: 0,
        view: &view,
        shading: &shading,
    };
    r.record_with(
        &mut cmd,
        &mut p,
        &frame,
        &targets,
        cobble::Contents::ClearTo(orange),
    )
    .unwrap();
    d.wait(cmd.submit(&[]).unwrap()).unwrap();
    assert!(read_image(&d, &color).unwrap() == mine.rgba8);
    drop((cmd, color, depth_image, p, r));
    common::assert_clean(&d);
}

/// A frame drawn into a rectangle of the attachments (`Targets::area`):
/// split screen, two views on two slots into the left and right halves of
/// one 256 × 128 target, each half the 128² offscreen frame of its view
/// (the frame's size, aspect and LOD are the rectangle's; the clear of
/// the right half leaves the left one): the left half bit for bit, the
/// right one within the rasteriser's rounding at an offset of 128 pixels;
/// a rectangle outside the attachments is refused.
#[test]
fn frames_draw_into_a_rectangle() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let half = RenderOptions {
        width: 128,
        height: 128,
        ..Default::default()
    };
    let mut p = r.prepare(&scene, &half).unwrap();
    let views = [moved(&scene, 0.0), moved(&scene, 0.4)];
    let expected: Vec<Vec<u8>> = views
        .iter()
        .map(|v| r.render(&mut p, v, &half).unwrap().rgba8)
        .collect();
    let image = |name: &str, format: vk::Format, usage: vk::ImageUsageFlags| {
        Image::new(
            &d,
            &ImageDesc {
                name,
                width: 256,
                height: 128,
                mips: 1,
                format,
                usage: usage | vk::ImageUsageFlags::TRANSFER_SRC,
            },
        )
        .unwrap()
    };
    let color = image(
        "split colour",
        vk::Format::R8G8B8A8_SRGB,
        vk::ImageUsageFlags::COLOR_ATTACHMENT,
    );
    let depth = image(
        "split depth",
        DEPTH_FORMAT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    );
    let shading = half.shading();
    let targets = |area| Targets {
        color: &color,
        depth: Some(&depth),
        aov: &[],
        area: Some(area),
        depth_convention: Default::default(),
    };
    r.prepare_pipelines(&mut p, &shading, targets([0, 0, 128, 128]).formats())
        .unwrap();
    for bad in [[200, 0, 128, 128], [0, 0, 0, 10], [0, 100, 10, 29]] {
        let mut cmd = CommandBuffer::new(&d, "bad area").unwrap();
        let frame = FrameInput {
            slot: 0,
            view: &views[0],
            shading: &shading,
        };
        assert!(
            matches!(
                r.record(&mut cmd, &mut p, &frame, &targets(bad)),
                Err(RenderError::Targets(_))
            ),
            "{bad:?}"
        );
    }
    let mut cmd = CommandBuffer::new(&d, "split screen").unwrap();
    for (slot, view) in views.iter().enumerate() {
        let frame = FrameInput {
            slot,
            view,
            shading: &shading,
        };
        let area = [slot as u32 * 128, 0, 128, 128];
        r.record(&mut cmd, &mut p, &frame, &targets(area)).unwrap();
    }
    d.wait(cmd.submit(&[]).unwrap()).unwrap();
    let pixels = read_image(&d, &color).unwrap();
    for (k, want) in expected.iter().enumerate() {
        let got: Vec<u8> = (0..128)
            .flat_map(|y| {
                let row = (y * 256 + k * 128) * 4;
                pixels[row..row + 128 * 4].to_vec()
            })
            .collect();
        let diffs: Vec<i32> = got
            .chunks(4)
            .zip(want.chunks(4))
            .map(|(a, b)| {
                (0..3)
                    .map(|c| (a[c] as i32 - b[c] as i32).abs())
                    .max()
                    .unwrap()
            })
            .collect();
        let differing = diffs.iter().filter(|d| **d > 0).count();
        let max = *diffs.iter().max().unwrap();
        eprintln!("half {k}: {differing} pixels differ, max {max}");
        if k == 0 {
            assert_eq!(differing, 0, "the left half (no offset) differs");
        } else {
            // 128 pixels to the right the rasteriser interpolates with f32
            // positions one binary order larger: a step or two of rounding
            // on a few pixels (measured: 57 of 16384, at most 2/255).
            assert!(
                max <= 2 && differing <= diffs.len() / 100,
                "half {k}: {differing} pixels differ, by up to {max}"
            );
        }
    }
    assert_ne!(expected[0], expected[1], "the two views differ");
    drop((cmd, color, depth, p, r));
    common::assert_clean(&d);
}
