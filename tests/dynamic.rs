//! Dynamic height fields on lavapipe, validation (with synchronization
//! validation) on: the GPU field equals the CPU model of
//! `cobble_scene::dynamic` at several times, the AOV hits satisfy the
//! height equation against the field read back, 100 frames run clean and
//! allocate nothing, and a time rendered alone equals that frame of a
//! sequence bit for bit.

use crate::common;

use std::path::{Path, PathBuf};

use cobble::scene::{parse_scene, Scene};
use cobble::vk::transfer::read_image;
use cobble::vk::Device;
use cobble::View;
use cobble::{Method, PreparedScene, RenderOptions, Renderer};

const SIZE: u32 = 128;

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dynamic-test.toml")
}

const CAMERA: &str = r#"
[camera]
position = [0.0, 1.1, 1.1]
target = [0.0, 0.0, 0.0]
fov = 50
[[lights]]
direction = [-0.5, 0.6, -0.4]
"#;

const OBJECT: &str = r#"
[[objects]]
mesh = "plane"
size = 2
tiling = 1
material = "m"
"#;

/// Waves and a ripple over the cobblestone rest field.
const WAVES: &str = r#"
[materials.m]
height = "builtin:cobblestone"
albedo = "builtin:cobblestone"
depth_scale = 0.05
[materials.m.dynamic]
size = 128
waves = [
  { direction = [1, 0], wavelength = 0.25, amplitude = 0.06, speed = 0.1 },
  { direction = [0, 1], wavelength = 0.5, amplitude = 0.04, speed = -0.2, phase = 1.0 },
]
ripples = [{ center = [0.4, 0.6], time = 0.2, amplitude = 0.15, wavelength = 0.08, speed = 0.3, decay = 0.5 }]
"#;

/// Footprints pressed along a path into a flat rest, with a wave.
const STAMPS: &str = r#"
[materials.m]
depth_scale = 0.06
[materials.m.dynamic]
size = 128
base = 0.7
waves = [{ direction = [1, 1], wavelength = 0.7071, amplitude = 0.02, speed = 0.05 }]
[materials.m.dynamic.stamp]
footprint = "../textures/footprint.png"
size = [0.12, 0.24]
pressure = 0.5
interval = 0.25
path = { times = [0.0, 2.0], values = [[0.2, 0.3], [0.8, 0.7]] }
"#;

fn scene(material: &str) -> Scene {
    let text = format!("{CAMERA}{material}{OBJECT}");
    parse_scene(&scene_path(), &text).unwrap()
}

fn opts(aov: bool) -> RenderOptions {
    RenderOptions {
        width: SIZE,
        height: SIZE,
        aov,
        method: Method::Pom,
        ..Default::default()
    }
}

fn at(scene: &Scene, t: f32) -> View {
    View {
        time: t,
        ..View::of(scene)
    }
}

fn floats(bytes: &[u8]) -> Vec<f32> {
    bytemuck::pod_collect_to_vec(bytes)
}

/// Mip 0 of material 0's height texture.
fn height(d: &Device, p: &PreparedScene) -> Vec<f32> {
    floats(&read_image(d, p.height_image(0).unwrap()).unwrap())
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// At two times (in sequence, and the second one again after an earlier
/// time: the stamp state is rebuilt) the height texture read back equals
/// the CPU model within f32 evaluation error (R32F stores it exactly).
#[test]
fn gpu_field_matches_the_cpu_model() {
    for (name, text) in [("waves+ripple", WAVES), ("stamps", STAMPS)] {
        let s = scene(text);
        let def = s.materials[0].dynamic.clone().unwrap();
        let d = common::device();
        let mut r = Renderer::new(d.clone()).unwrap();
        let mut p = r.prepare(&s, &opts(false)).unwrap();
        for t in [0.6, 1.3, 0.6] {
            r.render(&mut p, &at(&s, t), &opts(false)).unwrap();
            let gpu = height(&d, &p);
            let cpu = def.field(t);
            let err = max_diff(&gpu, &cpu);
            let range =
                cpu.iter().fold(0f32, |m, h| m.max(*h)) - cpu.iter().fold(1f32, |m, h| m.min(*h));
            eprintln!("{name} t={t}: max |gpu - cpu| = {err:.2e} (field range {range:.3})");
            // docs/dynamic.md quotes this bound: a few f32 ulps of a field in
            // [0, 1] (the GPU and the CPU model evaluate the same formulas).
            assert!(err <= 5e-7, "{name} at t={t}: {err}");
            assert!(range > 0.05, "{name}: the field is not flat");
            if def.stamp.is_some() {
                let state = floats(&read_image(&d, p.stamp_state(0).unwrap()).unwrap());
                let n = def.size;
                let cpu_state: Vec<f32> = (0..n * n)
                    .map(|k| {
                        let (i, j) = (k % n, k / n);
                        let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                        def.stamped(u, v, t)
                    })
                    .collect();
                let err = max_diff(&state, &cpu_state);
                let pressed = state.iter().filter(|s| **s < -0.01).count();
                eprintln!(
                    "stamps t={t}: {} presses, {pressed} texels pressed, max state error {err:.2e}",
                    def.presses_at(t)
                );
                assert!(
                    err <= 5e-7 && pressed > 50,
                    "state error {err}, {pressed} pressed"
                );
            }
        }
        drop((p, r));
        common::assert_clean(&d);
    }
}

/// Every covered pixel's hit satisfies the height equation against the
/// field read back from the GPU (not the rest map): occlusion follows the
/// moving surface.
#[test]
fn aov_hits_satisfy_the_height_equation_on_the_dynamic_field() {
    for (name, text, t) in [("waves+ripple", WAVES, 1.0), ("stamps", STAMPS, 1.6)] {
        let s = scene(text);
        let d = common::device();
        let mut r = Renderer::new(d.clone()).unwrap();
        let o = RenderOptions {
            width: 256,
            height: 256,
            ..opts(true)
        };
        let mut p = r.prepare(&s, &o).unwrap();
        let f = r.render(&mut p, &at(&s, t), &o).unwrap();
        let n = s.materials[0].dynamic.as_ref().unwrap().size as usize;
        let field = cobble_truth::HeightField {
            width: n,
            height: n,
            data: height(&d, &p).iter().map(|h| *h as f64).collect(),
            addressing: cobble::scene::Addressing::REPEAT,
        };
        let checked = common::check_height_equation_field(&s, f.aov.as_ref().unwrap(), 0, field);
        eprintln!("{name} t={t}: {checked} pixels checked");
        assert!(checked > 1000, "{name}: only {checked} pixels checked");
        drop((p, r));
        common::assert_clean(&d);
    }
}

/// 100 frames of a dynamic scene at 60 Hz: no validation message (sync
/// validation on), no device allocation after the first frame, the picture
/// changes, and the update is timed.
#[test]
fn hundred_frames_run_clean_and_allocate_nothing() {
    let s = scene(STAMPS);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&s, &opts(false)).unwrap();
    assert!(p.is_dynamic());
    let first = r.render(&mut p, &at(&s, 0.0), &opts(false)).unwrap();
    let allocations = d.allocations_made();
    let (mut update, mut pass) = (0.0, 0.0);
    let mut last = first.rgba8.clone();
    let mut changed = 0;
    for k in 1..100 {
        let f = r
            .render(&mut p, &at(&s, k as f32 / 60.0), &opts(false))
            .unwrap();
        changed += (f.rgba8 != last) as usize;
        last = f.rgba8;
        update += f.update_ms;
        pass += f.gpu_ms;
    }
    assert_eq!(
        d.allocations_made(),
        allocations,
        "allocations in steady state"
    );
    assert!(changed > 90, "only {changed} of 99 frames changed");
    if d.adapter().timestamps_on_graphics {
        assert!(update > 0.0);
        eprintln!(
            "128² field, {SIZE}² frame: update {:.3} ms, scene pass {:.3} ms per frame (ratio {:.2})",
            update / 99.0,
            pass / 99.0,
            update / pass
        );
    }
    drop((p, r));
    common::assert_clean(&d);
}

/// A frame at time T rendered alone on a fresh prepared scene equals, bit
/// for bit, frame T of a 30 Hz sequence (the stamps are simulated from 0 in
/// fixed steps either way); going back in time gives the earlier frame.
#[test]
fn a_time_alone_equals_that_frame_of_a_sequence() {
    let s = scene(STAMPS);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut seq = r.prepare(&s, &opts(false)).unwrap();
    let time = |k: u32| k as f32 / 30.0;
    let mut frames = Vec::new();
    for k in 0..=40 {
        frames.push(
            r.render(&mut seq, &at(&s, time(k)), &opts(false))
                .unwrap()
                .rgba8,
        );
    }
    let seq_height = height(&d, &seq);
    let mut alone = r.prepare(&s, &opts(false)).unwrap();
    let f = r
        .render(&mut alone, &at(&s, time(40)), &opts(false))
        .unwrap();
    assert!(
        f.rgba8 == frames[40],
        "frame 40 alone differs from the sequence's"
    );
    assert!(height(&d, &alone) == seq_height, "the height fields differ");
    assert!(frames[40] != frames[10], "the stamps changed the picture");
    let back = r.render(&mut seq, &at(&s, time(10)), &opts(false)).unwrap();
    assert!(back.rgba8 == frames[10], "going back to frame 10 differs");
    drop((seq, alone, r));
    common::assert_clean(&d);
}

/// A static scene records no update: no update time, the same frames.
#[test]
fn static_scenes_record_no_update() {
    let s = Scene::sidewalk();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&s, &opts(false)).unwrap();
    assert!(!p.is_dynamic());
    let a = r.render(&mut p, &at(&s, 0.0), &opts(false)).unwrap();
    let b = r.render(&mut p, &at(&s, 5.0), &opts(false)).unwrap();
    assert_eq!((a.update_ms, p.update_ms(0).unwrap()), (0.0, None));
    assert!(a.rgba8 == b.rgba8);
    drop((p, r));
    common::assert_clean(&d);
}

/// The per-frame cost of the update against the scene pass for the puddle
/// scene at 512² and 2048² fields (256² frames, median of 10 frames); run
/// with `--ignored --nocapture` (docs/dynamic.md quotes it).
#[test]
#[ignore]
fn update_cost_against_the_scene_pass() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/puddle-ripples.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let o = RenderOptions {
        width: 256,
        height: 256,
        ..Default::default()
    };
    for size in [512, 2048] {
        let s = parse_scene(
            &path,
            &text.replace("size = 512", &format!("size = {size}")),
        )
        .unwrap();
        let mut p = r.prepare(&s, &o).unwrap();
        let (mut up, mut pass) = (Vec::new(), Vec::new());
        for k in 0..11 {
            let f = r
                .render(&mut p, &at(&s, 1.0 + k as f32 / 60.0), &o)
                .unwrap();
            if k > 0 {
                up.push(f.update_ms);
                pass.push(f.gpu_ms);
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (u, g) = (median(&mut up), median(&mut pass));
        eprintln!(
            "field {size}²: update {u:.2} ms, scene pass {g:.2} ms, ratio {:.2}",
            u / g
        );
    }
    common::assert_clean(&d);
}

/// Only what changes is updated: a stamp-only field between presses, and
/// the same time again, record no update; a new press does, and the
/// picture follows it.
#[test]
fn unchanged_fields_record_no_update() {
    let stamps_only = STAMPS.replace(
        "waves = [{ direction = [1, 1], wavelength = 0.7071, amplitude = 0.02, speed = 0.05 }]\n",
        "",
    );
    let s = scene(&stamps_only);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&s, &opts(false)).unwrap();
    let a = r.render(&mut p, &at(&s, 0.3), &opts(false)).unwrap();
    assert_eq!(p.dynamic_writes(), 1);
    // 0.3 s and 0.45 s lie between the presses at 0.25 and 0.5 s.
    let b = r.render(&mut p, &at(&s, 0.45), &opts(false)).unwrap();
    let c = r.render(&mut p, &at(&s, 0.45), &opts(false)).unwrap();
    assert_eq!(p.dynamic_writes(), 1, "an unchanged field was rewritten");
    assert!(a.rgba8 == b.rgba8 && b.rgba8 == c.rgba8);
    let e = r.render(&mut p, &at(&s, 0.55), &opts(false)).unwrap();
    assert_eq!(p.dynamic_writes(), 2, "a new press recorded no update");
    assert!(e.rgba8 != b.rgba8, "the press at 0.5 s changed nothing");
    // And the skipped frames equal a fresh render of their time.
    let mut fresh = r.prepare(&s, &opts(false)).unwrap();
    let f = r.render(&mut fresh, &at(&s, 0.45), &opts(false)).unwrap();
    assert!(f.rgba8 == c.rgba8);
    drop((p, fresh, r));
    common::assert_clean(&d);
}
