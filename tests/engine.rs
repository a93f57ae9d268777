//! Engine integration (docs/engine-integration.md), validation and
//! synchronization validation on: the example's host engine (raw `ash`,
//! shared with `examples/engine_integration.rs`) draws a box half-sunk
//! into cobble's parallax floor; cobble, on the engine's borrowed device,
//! records into the engine's command buffer loading colour and depth.

mod common;

#[path = "../examples/engine_integration.rs"]
#[allow(dead_code)]
mod example;

use cobble::scene::Scene;
use cobble::vk::{vk, CommandBuffer, Image, ImageDesc};
use cobble::{Contents, FrameInput, Targets, View};
use cobble::{RenderError, RenderOptions, Renderer};
use example::host::Host;
use example::{frame, Cobble, SIZE};

fn offscreen() -> RenderOptions {
    RenderOptions {
        width: SIZE,
        height: SIZE,
        read_depth: true,
        ..Default::default()
    }
}

fn assert_host_clean(host: &Host) {
    let (e, w) = host.log.counts();
    assert_eq!(
        (e, w),
        (0, 0),
        "validation messages:\n{}",
        host.log.report()
    );
}

/// The host's log is clean, and stays clean when the host destroys its
/// device and instance (the layer names any object cobble leaked there).
fn assert_clean_through_teardown(host: Host) {
    assert_host_clean(&host);
    let log = host.log.clone();
    drop(host);
    let (e, w) = log.counts();
    assert_eq!((e, w), (0, 0), "at teardown:\n{}", log.report());
}

/// The example's frame matches its golden, and the box is cut by the
/// relief, not by the flat plane. Per box pixel the test knows the box's
/// depth (the engine's frame without cobble), the relief's displaced
/// depth and the flat plane's depth (cobble's offscreen path on the same
/// borrowed device, pixel depth on and off). Where the box lies behind
/// the flat plane (which would hide all of it), the composed frame must
/// show the box exactly where the relief dips below it and the relief
/// where it rises above: depth = min(box, relief) and the colour of the
/// winner. Both cases must be common, so the result differs from the
/// flat plane's.
#[test]
fn relief_cuts_the_engines_box() {
    let host = Host::new(SIZE, true).unwrap();
    let mut cobble = Cobble::new(&host, &example::floor(true)).unwrap();
    let composed = frame(&host, Some(&mut cobble), true).unwrap();
    let boxed = frame(&host, None, true).unwrap();
    let relief = cobble
        .renderer
        .render(&mut cobble.scene, &cobble.view, &offscreen())
        .unwrap();
    let flat_scene = example::floor(false);
    let mut flat_prepared = cobble.renderer.prepare(&flat_scene, &offscreen()).unwrap();
    let flat = cobble
        .renderer
        .render(&mut flat_prepared, &View::of(&flat_scene), &offscreen())
        .unwrap();
    let (d_relief, d_flat) = (relief.depth.unwrap(), flat.depth.unwrap());

    let px = |v: &[u8], k: usize| [v[4 * k], v[4 * k + 1], v[4 * k + 2], v[4 * k + 3]];
    let (mut behind, mut shown, mut hidden, mut wrong_depth, mut wrong_colour) = (0, 0, 0, 0, 0);
    let mut in_front = 0;
    for k in 0..(SIZE * SIZE) as usize {
        let b = boxed.depth[k];
        if b >= 1.0 {
            continue;
        }
        if b < d_flat[k] {
            in_front += 1;
            continue;
        }
        behind += 1;
        let r = d_relief[k];
        let expected = if (r - b).abs() < 1e-6 {
            continue; // a tie: either may win
        } else if r > b {
            shown += 1;
            px(&boxed.rgba, k)
        } else {
            hidden += 1;
            px(&relief.rgba8, k)
        };
        if composed.depth[k] != b.min(r) {
            wrong_depth += 1;
        }
        if px(&composed.rgba, k) != expected {
            wrong_colour += 1;
        }
    }
    eprintln!(
        "box pixels: {in_front} in front of the flat plane, {behind} behind it: \
         {shown} shown where the relief dips below, {hidden} hidden by stones; \
         {wrong_depth} wrong depths, {wrong_colour} wrong colours"
    );
    assert!(
        behind > 1000,
        "only {behind} box pixels behind the flat plane"
    );
    assert!(
        shown * 10 > behind && hidden * 10 > behind,
        "the relief should both show and hide the sunk box ({shown} shown, {hidden} hidden of {behind})"
    );
    assert_eq!(wrong_depth, 0, "depth is not min(box, relief)");
    assert_eq!(wrong_colour, 0, "colour is not the nearer surface's");
    // Outside the box the floor is cobble's offscreen frame; beyond the
    // floor the engine's own sky stays (loaded, not cleared to cobble's).
    let (mut floor, mut sky) = (0, 0);
    for k in (0..(SIZE * SIZE) as usize).filter(|&k| boxed.depth[k] >= 1.0) {
        if d_relief[k] < 1.0 {
            floor += 1;
            assert_eq!(
                px(&composed.rgba, k),
                px(&relief.rgba8, k),
                "floor pixel {k}"
            );
        } else {
            sky += 1;
            assert_eq!(px(&composed.rgba, k), px(&boxed.rgba, k), "sky pixel {k}");
        }
    }
    eprintln!("outside the box: {floor} floor pixels as offscreen, {sky} of the engine's sky");
    assert!(floor > 0 && sky > 0);

    common::check_golden("engine-integration", SIZE, SIZE, &composed.rgba, 0.02);
    common::assert_clean(cobble.renderer.device());
    drop((flat_prepared, cobble));
    host.device_still_usable().unwrap();
    assert_clean_through_teardown(host);
}

/// Wrapping the engine's device and dropping the wrappers destroys only
/// what cobble created: the engine's device, queue and images stay
/// usable (a buffer and a semaphore are created and destroyed on it, and
/// the engine draws another frame), and the layer reports nothing at the
/// engine's own vkDestroyDevice (which names any object cobble leaked) or
/// vkDestroyInstance.
#[test]
fn borrowed_device_leaves_the_engines_device_alone() {
    let host = Host::new(64, true).unwrap();
    {
        let cobble = Cobble::new(&host, &Scene::sidewalk()).unwrap();
        let d = cobble.renderer.device();
        assert!(!d.owned() && !d.instance().owned());
        assert!(d.instance().debug_utils(), "the host enabled debug utils");
        assert_ne!(d.timeline_semaphore(), vk::Semaphore::null());
        // The upload was left in flight; the host may wait for it.
        d.wait(cobble.uploaded).unwrap();
        assert!(d.completed().unwrap() >= cobble.uploaded);
        common::assert_clean(d);
    }
    host.device_still_usable().unwrap();
    let again = frame(&host, None, true).unwrap();
    assert!(again.depth.iter().any(|z| *z < 1.0), "the engine draws on");
    assert_clean_through_teardown(host);
}

/// Without debug utils on the engine's instance cobble uses none (no
/// names, labels or messenger) and still renders.
#[test]
fn borrowed_instance_without_debug_utils_renders() {
    let host = Host::new(64, false).unwrap();
    let mut cobble = Cobble::new(&host, &example::floor(true)).unwrap();
    assert!(!cobble.renderer.device().instance().debug_utils());
    let out = frame(&host, Some(&mut cobble), true).unwrap();
    let covered = out.depth.iter().filter(|z| **z < 1.0).count();
    assert!(covered > out.depth.len() / 2, "only {covered} pixels drawn");
    drop(cobble);
    host.device_still_usable().unwrap();
}

/// Loading an attachment whose state is undefined (an engine image whose
/// state was never declared) is an error, not garbage.
#[test]
fn loading_an_undeclared_attachment_is_an_error() {
    let d = common::device();
    let scene = Scene::sidewalk();
    let mut r = Renderer::new(d.clone()).unwrap();
    let opts = RenderOptions {
        width: 32,
        height: 32,
        ..Default::default()
    };
    let mut p = r.prepare(&scene, &opts).unwrap();
    let image = |name, format, usage| {
        Image::new(
            &d,
            &ImageDesc {
                name,
                width: 32,
                height: 32,
                mips: 1,
                format,
                usage,
            },
        )
        .unwrap()
    };
    let color = image(
        "colour",
        cobble::COLOR_FORMAT,
        vk::ImageUsageFlags::COLOR_ATTACHMENT,
    );
    let depth = image(
        "depth",
        cobble::DEPTH_FORMAT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    );
    let targets = Targets {
        color: &color,
        depth: Some(&depth),
        aov: &[],
        area: None,
    };
    let view = View::of(&scene);
    let shading = opts.shading();
    let frame = FrameInput {
        slot: 0,
        view: &view,
        shading: &shading,
    };
    let mut cmd = CommandBuffer::new(&d, "load undefined").unwrap();
    let e = r
        .record_with(&mut cmd, &mut p, &frame, &targets, Contents::Load)
        .unwrap_err();
    assert!(
        matches!(&e, RenderError::Targets(m) if m.contains("Undefined")),
        "{e}"
    );
    drop((cmd, color, depth, p, r));
    common::assert_clean(&d);
}
