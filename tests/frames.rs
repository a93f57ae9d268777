//! The renderer's structure, validation on: one `record` path for every
//! target (the offscreen path and a caller's own command buffer and
//! attachments give the same pixels), frames in flight on separate slots,
//! no device allocation and no pipeline creation in steady state, depth
//! read back only on request, textures shared by source.

mod common;

use cobble::offscreen::DEPTH_FORMAT;
use cobble::renderer::{FrameInput, Targets, View};
use cobble::scene::Scene;
use cobble::vk::transfer::read_image;
use cobble::vk::{vk, Access, CommandBuffer, Device, Image, ImageDesc};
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
    v.camera.position.x += dx;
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
    r.prepare_pipelines(&p, &shading, t0.formats()).unwrap();

    // Both frames recorded and submitted before either is waited for.
    let mut done = Vec::new();
    for (slot, (view, (color, depth))) in views.iter().zip(&targets).enumerate() {
        let mut cmd = CommandBuffer::new(&d, &format!("engine frame {slot}")).unwrap();
        let t = Targets {
            color,
            depth: Some(depth),
            aov: &[],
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
