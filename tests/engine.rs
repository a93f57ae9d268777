//! Engine integration (docs/engine-integration.md), validation and
//! synchronization validation on: the example's host engine (raw `ash`,
//! shared with `examples/engine_integration.rs`) draws a box half-sunk
//! into cobble's parallax floor; cobble, on the engine's borrowed device,
//! records into the engine's command buffer loading colour and depth.

use crate::common;

#[path = "../examples/engine_integration.rs"]
#[allow(dead_code)]
mod example;

use cobble::scene::Scene;
use cobble::vk::{vk, CommandBuffer, Image, ImageDesc};
use cobble::{Contents, DepthConvention, FrameInput, Targets, View};
use cobble::{RenderError, RenderOptions, Renderer};
use example::host::{Host, Output};
use example::{frame, Cobble, EngineCamera, Projection, SIZE};

/// The example's camera for a `size`² host.
fn small(size: u32) -> EngineCamera {
    EngineCamera {
        viewport: [0, 0, size, size],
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

/// A frame composed with `camera` (the engine's matrices, depth
/// convention and viewport): the box is cut by the relief, not by the
/// flat plane. Per box pixel the test knows the box's depth (the engine's
/// frame without cobble), the relief's displaced depth and the flat
/// plane's depth (cobble's offscreen path on the same borrowed device
/// with the same matrices and convention, pixel depth on and off). Where
/// the box lies behind the flat plane (which would hide all of it), the
/// composed frame must show the box exactly where the relief dips below
/// it and the relief where it rises above: depth = the nearer of box and
/// relief, the colour the winner's. Both cases must be common, so the
/// result differs from the flat plane's. Outside the box the floor is
/// cobble's offscreen frame and the engine's sky stays; outside the
/// viewport every pixel is the engine's frame without cobble. Returns the
/// composed frame.
fn compose(camera: EngineCamera) -> Output {
    let reverse = camera.depth == DepthConvention::ReverseZ;
    let mut host = Host::with_depth(SIZE, true, reverse).unwrap();
    host.viewport = camera.viewport;
    let mut cobble = Cobble::new(&host, &example::floor(true), camera).unwrap();
    let composed = frame(&host, Some(&mut cobble), &camera, true).unwrap();
    let boxed = frame(&host, None, &camera, true).unwrap();
    let [vx, vy, vw, vh] = camera.viewport;
    let opts = RenderOptions {
        width: vw,
        height: vh,
        read_depth: true,
        depth_convention: camera.depth,
        ..Default::default()
    };
    let relief = cobble
        .renderer
        .render(&mut cobble.scene, &cobble.view, &opts)
        .unwrap();
    let flat_scene = example::floor(false);
    let mut flat_prepared = cobble.renderer.prepare(&flat_scene, &opts).unwrap();
    let flat_view = example::engine_view(&flat_scene, &camera);
    let flat = cobble
        .renderer
        .render(&mut flat_prepared, &flat_view, &opts)
        .unwrap();
    let (d_relief, d_flat) = (relief.depth.unwrap(), flat.depth.unwrap());
    let far = camera.depth.clear_depth();
    // Whether depth a is nearer than b in the convention.
    let nearer = |a: f32, b: f32| if reverse { a > b } else { a < b };

    let px = |v: &[u8], k: usize| [v[4 * k], v[4 * k + 1], v[4 * k + 2], v[4 * k + 3]];
    // A viewport off the origin rasterises the same triangles at other
    // framebuffer coordinates: the attributes' f32 interpolation rounds
    // differently, so colours may differ by a step and depths by ulps, and
    // a ray grazing a stone's edge may land on the other side of it (a
    // few pixels in a thousand may differ more). At the origin the
    // offscreen frame is the same computation: exact everywhere.
    let at_origin = vx == 0 && vy == 0;
    let (step, ulps) = if at_origin { (0, 0.0) } else { (1, 1e-6) };
    let allowed = |n: usize| if at_origin { 0 } else { n / 250 };
    let (mut floor_off, mut worst_depth) = (0, 0.0f32);
    let same = |a: [u8; 4], b: [u8; 4]| a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= step);
    let (mut behind, mut shown, mut hidden, mut wrong_depth, mut wrong_colour) = (0, 0, 0, 0, 0);
    let (mut in_front, mut floor, mut sky, mut outside) = (0, 0, 0, 0);
    for k in 0..(SIZE * SIZE) as usize {
        let (x, y) = (k as u32 % SIZE, k as u32 / SIZE);
        if x < vx || y < vy || x >= vx + vw || y >= vy + vh {
            outside += 1;
            assert_eq!(
                px(&composed.rgba, k),
                px(&boxed.rgba, k),
                "pixel {x},{y} outside the viewport"
            );
            assert_eq!(
                composed.depth[k], boxed.depth[k],
                "depth {x},{y} outside the viewport"
            );
            continue;
        }
        let o = ((y - vy) * vw + (x - vx)) as usize; // the offscreen pixel
        let b = boxed.depth[k];
        if b == far {
            // Outside the box: cobble's floor as offscreen, or the sky.
            if d_relief[o] != far {
                floor += 1;
                let (c, r) = (px(&composed.rgba, k), px(&relief.rgba8, o));
                if !same(c, r) {
                    floor_off += 1;
                    if floor_off <= 3 {
                        eprintln!("floor pixel {x},{y}: {c:?}, offscreen {r:?}");
                    }
                }
            } else {
                sky += 1;
                assert_eq!(
                    px(&composed.rgba, k),
                    px(&boxed.rgba, k),
                    "sky pixel {x},{y}"
                );
            }
            continue;
        }
        if nearer(b, d_flat[o]) {
            in_front += 1;
            continue;
        }
        behind += 1;
        let r = d_relief[o];
        let expected = if (r - b).abs() < 1e-6 + 4.0 * ulps {
            continue; // a tie: either may win
        } else if nearer(b, r) {
            shown += 1;
            px(&boxed.rgba, k)
        } else {
            hidden += 1;
            px(&relief.rgba8, o)
        };
        let want = if nearer(b, r) { b } else { r };
        if (composed.depth[k] - want).abs() > ulps {
            wrong_depth += 1;
            worst_depth = worst_depth.max((composed.depth[k] - want).abs());
        }
        if !same(px(&composed.rgba, k), expected) {
            wrong_colour += 1;
        }
    }
    eprintln!(
        "{camera:?}: box pixels: {in_front} in front of the flat plane, {behind} behind it: \
         {shown} shown where the relief dips below, {hidden} hidden by stones; \
         {wrong_depth} wrong depths, {wrong_colour} wrong colours; outside the box: {floor} \
         floor pixels ({floor_off} off the offscreen frame), {sky} of the engine's sky; \
         {outside} outside the viewport"
    );
    assert!(
        behind > 500,
        "only {behind} box pixels behind the flat plane"
    );
    assert!(
        shown * 10 > behind && hidden * 10 > behind,
        "the relief should both show and hide the sunk box ({shown} shown, {hidden} hidden of {behind})"
    );
    assert!(
        wrong_depth <= allowed(behind),
        "depth is not the nearer of box and relief at {wrong_depth} of {behind} pixels \
         (by up to {worst_depth:.2e})"
    );
    assert!(
        wrong_colour <= allowed(behind),
        "colour is not the nearer surface's at {wrong_colour} of {behind} pixels"
    );
    assert!(floor > 0, "no floor pixel");
    assert!(
        floor_off <= allowed(floor),
        "{floor_off} of {floor} floor pixels differ from the offscreen frame"
    );
    // The orthographic view sees only floor; the perspectives see the sky.
    assert!(sky > 0 || camera.projection == Projection::Orthographic);
    common::assert_clean(cobble.renderer.device());
    drop((flat_prepared, cobble));
    host.device_still_usable().unwrap();
    assert_clean_through_teardown(host);
    composed
}

/// The example's default engine camera (reverse-Z, infinite far plane)
/// composes correctly and matches its golden.
#[test]
fn relief_cuts_the_engines_box_reverse_z() {
    let composed = compose(EngineCamera::default());
    common::check_golden("engine-integration", SIZE, SIZE, &composed.rgba, 0.02);
}

/// The same with a standard-depth engine (`LESS`, cleared to 1).
#[test]
fn relief_cuts_the_engines_box_standard_depth() {
    compose(EngineCamera {
        depth: DepthConvention::Standard,
        ..Default::default()
    });
}

/// An off-axis perspective into a viewport that leaves a border of the
/// engine's frame on every side (reverse-Z), and an orthographic one in
/// standard depth.
#[test]
fn relief_cuts_the_engines_box_off_axis_and_orthographic_in_a_viewport() {
    compose(EngineCamera {
        projection: Projection::OffAxis,
        viewport: [24, 10, 200, 226],
        ..Default::default()
    });
    compose(EngineCamera {
        depth: DepthConvention::Standard,
        projection: Projection::Orthographic,
        viewport: [0, 40, 256, 180],
    });
}

/// The example's run: eight frames, two in flight, stepping stones added
/// and removed between them. Validation stays clean (the layer checks
/// every frame's synchronisation with the one still in flight), three
/// stones are left, and where cobble drew outside the engine's box the
/// last frame is cobble's offscreen frame of the same prepared scene,
/// pixel for pixel.
#[test]
fn objects_change_while_two_frames_are_in_flight() {
    let camera = EngineCamera::default();
    let host = Host::with_depth(SIZE, true, true).unwrap();
    let mut cobble = Cobble::new(&host, &example::floor(true), camera).unwrap();
    let last = example::run(&host, &mut cobble, &camera).unwrap();
    assert_eq!(cobble.stones.len(), 3);
    assert_eq!(
        cobble.scene.object_ids().count(),
        4,
        "the floor and three stones"
    );
    let boxed = frame(&host, None, &camera, true).unwrap();
    let opts = RenderOptions {
        width: SIZE,
        height: SIZE,
        read_depth: true,
        depth_convention: camera.depth,
        ..Default::default()
    };
    let alone = cobble
        .renderer
        .render(&mut cobble.scene, &cobble.view, &opts)
        .unwrap();
    // Where the box is not and cobble drew (not the engine's sky).
    let drawn = alone.depth.as_ref().unwrap();
    let outside_box: Vec<usize> = (0..(SIZE * SIZE) as usize)
        .filter(|&k| boxed.depth[k] == 0.0 && drawn[k] != 0.0)
        .collect();
    let differ = outside_box
        .iter()
        .filter(|&&k| last.rgba[4 * k..4 * k + 4] != alone.rgba8[4 * k..4 * k + 4])
        .count();
    assert!(outside_box.len() > 1000);
    assert_eq!(
        differ, 0,
        "{differ} pixels outside the box differ from the offscreen frame"
    );
    common::assert_clean(cobble.renderer.device());
    drop(cobble);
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
        let cobble = Cobble::new(&host, &Scene::sidewalk(), small(64)).unwrap();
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
    let again = frame(&host, None, &small(64), true).unwrap();
    assert!(again.depth.iter().any(|z| *z < 1.0), "the engine draws on");
    assert_clean_through_teardown(host);
}

/// Without debug utils on the engine's instance cobble uses none (no
/// names, labels or messenger) and still renders.
#[test]
fn borrowed_instance_without_debug_utils_renders() {
    let host = Host::new(64, false).unwrap();
    let camera = EngineCamera {
        depth: DepthConvention::Standard,
        ..small(64)
    };
    let mut cobble = Cobble::new(&host, &example::floor(true), camera).unwrap();
    assert!(!cobble.renderer.device().instance().debug_utils());
    let out = frame(&host, Some(&mut cobble), &camera, true).unwrap();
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
        depth_convention: Default::default(),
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
