//! The exact tier (`--method exact`, docs/material.md "The exact tier")
//! against `cobble-truth` on lavapipe, validation and synchronization
//! validation on: on every hard case at 256² the hit is within 0.05 texel
//! of the exact f64 hit at p99, no pixel is on another layer, the
//! traversal never reaches its iteration cap (read from the `steps` AOV)
//! and nothing is non-finite; and on a dynamic height field the same holds
//! over 100 frames against the field read back at the frames checked.
//!
//! Rule tested: the exact methods intersect the bilinear **mip-0** field at
//! every level of detail below the end of the LOD band (there is no
//! prefiltered exact surface), so every pixel shaded at the full effect
//! (LOD below `lod_threshold`, which the hard cases set to 10) is compared
//! with the mip-0 reference, minified or not.

use crate::common;

use std::path::{Path, PathBuf};

use cobble::scene::{load_scene, parse_scene, Scene};
use cobble::vk::transfer::read_image;
use cobble::vk::{Access, CommandBuffer};
use cobble::View;
use cobble::{Method, RenderOptions, Renderer};
use cobble_truth::metrics::{self, PixelSample};

/// `EXACT_MAX_ITERS` of `glsl/pom.glsl`.
const CAP: f32 = 1024.0;

fn hardcases() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hardcases");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

struct Checked {
    p99: f64,
    wrong: f64,
    pixels: usize,
    max_steps: f32,
}

/// Renders `scene` at `view` with `method` at `size`² and compares every
/// full-effect pixel of object 1 with the exact hit on `field`.
fn check(
    r: &mut Renderer,
    p: &mut cobble::PreparedScene,
    scene: &Scene,
    view: &View,
    field: &cobble_truth::HeightField,
    (size, method): (u32, Method),
    what: &str,
) -> Checked {
    let opts = RenderOptions {
        width: size,
        height: size,
        method,
        aov: true,
        ..Default::default()
    };
    let f = r.render(p, view, &opts).unwrap();
    let aov = f.aov.unwrap();
    for (name, plane) in cobble::aov::CHANNELS.iter().zip(&aov.channels) {
        let bad = plane.iter().filter(|v| !v.is_finite()).count();
        assert_eq!(bad, 0, "{what}: {bad} non-finite `{name}`");
    }
    let steps = aov.channel(cobble::aov::STEPS).unwrap();
    let max_steps = steps.iter().fold(0f32, |m, s| m.max(*s));
    let lod_max = scene.materials[0].params.lod_threshold;
    let px: Vec<PixelSample> = metrics::samples(&aov, 1.0, lod_max);
    let ds = scene.materials[0].params.depth_scale as f64;
    let rep = metrics::evaluate(field, ds, &px);
    eprintln!(
        "{what}: {} px, texel p50 {:.4} p99 {:.4} max {:.3}, wrong layer {:.4}%, vis err {:.3}, max steps {max_steps}",
        rep.pixels,
        rep.texel.p50,
        rep.texel.p99,
        rep.texel.max,
        100.0 * rep.wrong_layer,
        rep.visibility.mean
    );
    assert!(max_steps < CAP, "{what}: the iteration cap was reached");
    Checked {
        p99: rep.texel.p99,
        wrong: rep.wrong_layer,
        pixels: rep.pixels,
        max_steps,
    }
}

/// `scene` drawn with `exact` at 256² from its own view against the
/// reference on its first material's field: `Some(message)` when p99 is
/// above 0.05 texel or any pixel is on the wrong layer.
fn exact_failure(r: &mut Renderer, scene: &Scene, name: &str) -> Option<String> {
    let field = cobble_truth::HeightField::of_material(&scene.materials[0]);
    let mut p = r.prepare(scene, &RenderOptions::default()).unwrap();
    let c = check(
        r,
        &mut p,
        scene,
        &View::of(scene),
        &field,
        (256, Method::Exact),
        name,
    );
    assert!(c.pixels > 1000, "{name}: {} pixels", c.pixels);
    (c.p99 > 0.05 || c.wrong > 0.0).then(|| {
        format!(
            "{name}: p99 {:.4} texel, wrong layer {:.4}%, max steps {}",
            c.p99,
            100.0 * c.wrong,
            c.max_steps
        )
    })
}

#[test]
fn exact_agrees_with_the_reference_on_every_hard_case() {
    let cases = hardcases();
    assert!(cases.len() >= 20);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut failures = Vec::new();
    for case in &cases {
        let scene = load_scene(case).unwrap();
        let name = case.file_stem().unwrap().to_string_lossy().into_owned();
        failures.extend(exact_failure(&mut r, &scene, &name));
    }
    drop(r);
    common::assert_clean(&d);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The soft-shadow variant traces the same view ray: the same hits.
#[test]
fn exact_soft_has_the_same_hits() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hardcases/grazing-85.toml");
    let scene = load_scene(&case).unwrap();
    let field = cobble_truth::HeightField::of_material(&scene.materials[0]);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&scene, &RenderOptions::default()).unwrap();
    let c = check(
        &mut r,
        &mut p,
        &scene,
        &View::of(&scene),
        &field,
        (128, Method::ExactSoft),
        "grazing-85 exact-soft",
    );
    assert!(c.p99 <= 0.05 && c.wrong == 0.0);
    drop((p, r));
    common::assert_clean(&d);
}

/// A dynamic field (waves, a ripple, footprints) over 100 frames at 60 Hz,
/// the pyramid rebuilt each frame: validation stays clean and every 25th
/// frame agrees with the exact reference on the field read back.
#[test]
fn exact_on_a_dynamic_field_over_100_frames() {
    let text = r#"
[camera]
position = [0.0, 0.5, 1.5]
target = [0.0, 0.0, 0.0]
fov = 50
[[lights]]
direction = [-0.5, 0.3, -0.4]
[materials.m]
height = "builtin:cobblestone"
depth_scale = 0.06
lod_threshold = 10
[materials.m.dynamic]
size = 128
waves = [{ direction = [1, 0], wavelength = 0.25, amplitude = 0.05, speed = 0.1 }]
ripples = [{ center = [0.4, 0.6], time = 0.2, amplitude = 0.15, wavelength = 0.08, speed = 0.3, decay = 0.5 }]
[materials.m.dynamic.stamp]
footprint = "../textures/footprint.png"
size = [0.12, 0.24]
pressure = 0.5
interval = 0.25
path = { times = [0.0, 2.0], values = [[0.2, 0.3], [0.8, 0.7]] }
[[objects]]
mesh = "plane"
size = 2
tiling = 1
material = "m"
"#;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dynamic-test.toml");
    let scene = parse_scene(&path, text).unwrap();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&scene, &RenderOptions::default()).unwrap();
    let n = scene.materials[0].dynamic.as_ref().unwrap().size as usize;
    for frame in 0..100 {
        let t = frame as f32 / 60.0;
        let view = View {
            time: t,
            ..View::of(&scene)
        };
        if frame % 25 == 24 {
            // The traversal reads the pyramid this frame's update rebuilt.
            let opts = RenderOptions {
                width: 16,
                height: 16,
                method: Method::Exact,
                ..Default::default()
            };
            r.render(&mut p, &view, &opts).unwrap();
            let img = p.height_image(0).unwrap();
            let heights: Vec<f32> = bytemuck::pod_collect_to_vec(&read_image(&d, img).unwrap());
            // The readback left mip 0 in a transfer state, and the next
            // render of the same time records no update: back to sampling.
            let mut cmd = CommandBuffer::new(&d, "back to sampled").unwrap();
            cmd.barrier(img, Access::FragmentSampled);
            d.wait(cmd.submit(&[]).unwrap()).unwrap();
            let field = cobble_truth::HeightField {
                width: n,
                height: n,
                data: heights.iter().map(|h| *h as f64).collect(),
                addressing: cobble::scene::Addressing::REPEAT,
            };
            let c = check(
                &mut r,
                &mut p,
                &scene,
                &view,
                &field,
                (128, Method::Exact),
                &format!("dynamic frame {frame}"),
            );
            assert!(c.pixels > 1000);
            assert!(
                c.p99 <= 0.05 && c.wrong == 0.0,
                "frame {frame}: p99 {} wrong {}",
                c.p99,
                c.wrong
            );
        } else {
            let opts = RenderOptions {
                width: 64,
                height: 64,
                method: Method::Exact,
                ..Default::default()
            };
            r.render(&mut p, &view, &opts).unwrap();
        }
    }
    drop((p, r));
    common::assert_clean(&d);
}

/// Level 0 of the pyramid read back is the max of each cell's four corner
/// heights under the material's addressing (repeat and clamp).
#[test]
fn pyramid_level0_is_the_max_of_each_cells_corners() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    for case in ["binary", "outside-uv"] {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("data/hardcases/{case}.toml"));
        let scene = load_scene(&path).unwrap();
        let field = cobble_truth::HeightField::of_material(&scene.materials[0]);
        let exact = RenderOptions {
            method: Method::Exact,
            ..Default::default()
        };
        let p = r.prepare(&scene, &exact).unwrap();
        let gpu: Vec<f32> =
            bytemuck::pod_collect_to_vec(&read_image(&d, p.maxmip_image(0).unwrap()).unwrap());
        let (w, h) = (field.width as i64, field.height as i64);
        let at = |i: i64, j: i64| {
            let (i, j) = field.addressing.texel(i, j, w, h);
            field.data[(j * w + i) as usize]
        };
        let mut worst = 0f64;
        for j in 0..h {
            for i in 0..w {
                let m = at(i, j)
                    .max(at(i + 1, j))
                    .max(at(i, j + 1))
                    .max(at(i + 1, j + 1));
                worst = worst.max((gpu[(j * w + i) as usize] as f64 - m).abs());
            }
        }
        eprintln!("{case}: max |pyramid - corner max| = {worst:.2e}");
        assert!(worst < 1e-6, "{case}: {worst}");
        drop(p);
    }
    drop(r);
    common::assert_clean(&d);
}

/// The cost of a pyramid rebuild against the default scene's frame at
/// 512² (docs/speed-vs-error.md quotes it): run with `--ignored
/// --nocapture`. Median of 9 of each, GPU timestamps.
#[test]
#[ignore]
fn pyramid_rebuild_cost_against_the_default_frame() {
    use cobble::vk::TimestampPool;
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = Scene::sidewalk();
    let opts = RenderOptions {
        width: 512,
        height: 512,
        ..Default::default()
    };
    let mut p = r.prepare(&scene, &opts).unwrap();
    let view = View::of(&scene);
    r.render(&mut p, &view, &opts).unwrap();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let frame = median(
        (0..9)
            .map(|_| r.render(&mut p, &view, &opts).unwrap().gpu_ms)
            .collect(),
    );
    let pool = TimestampPool::new(&d, "pyramid timer", 2).unwrap();
    let rebuild = median(
        (0..9)
            .map(|_| {
                let mut cmd = CommandBuffer::new(&d, "pyramid rebuild").unwrap();
                cmd.reset_queries(&pool);
                cmd.timestamp(&pool, 0);
                p.record_pyramid_rebuilds(&mut cmd);
                cmd.timestamp(&pool, 1);
                d.wait(cmd.submit(&[]).unwrap()).unwrap();
                let ts = pool.read_ns().unwrap();
                (ts[1] - ts[0]) / 1e6
            })
            .collect(),
    );
    eprintln!(
        "default scene 512²: frame {frame:.3} ms, pyramid rebuild (the scene's one 512² pyramid, shared by both materials) {rebuild:.3} ms = {:.1}% of the frame",
        100.0 * rebuild / frame
    );
    drop((p, r));
    common::assert_clean(&d);
}

/// The max pyramid is made only for the methods that read it: a scene
/// prepared for `pom-secant` has none (its memory is the images alone);
/// drawing it with `exact` makes one pyramid per distinct height (the
/// sidewalk's two materials share theirs) and draws what a scene prepared
/// for `exact` from the start draws, bit for bit. A dynamic field gets its
/// pyramid written by the next update, whatever the time.
#[test]
fn pyramids_come_with_the_first_method_that_reads_them() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let opts = |method| RenderOptions {
        width: 128,
        height: 96,
        method,
        aov: true,
        read_depth: true,
        ..Default::default()
    };
    let scenes = [
        Scene::sidewalk(),
        load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/puddle-ripples.toml"))
            .unwrap(),
    ];
    for scene in &scenes {
        let mut p = r.prepare(scene, &opts(Method::PomSecant)).unwrap();
        assert!(p.maxmip_image(0).is_none(), "a pyramid before exact");
        let before = p.texture_bytes();
        let view = View::of(scene);
        r.render(&mut p, &view, &opts(Method::PomSecant)).unwrap();
        let late = r.render(&mut p, &view, &opts(Method::Exact)).unwrap();
        // Each distinct pyramid once: the sidewalk's two materials share
        // one height, the puddle scene's stone and dynamic puddle do not.
        let mut distinct: Vec<&cobble::vk::Image> = Vec::new();
        for m in 0..scene.materials.len() {
            let pyramid = p.maxmip_image(m).expect("a pyramid once exact is drawn");
            if !distinct.iter().any(|q| std::ptr::eq(*q, pyramid)) {
                distinct.push(pyramid);
            }
        }
        let dynamic = scene.materials.iter().any(|m| m.dynamic.is_some());
        assert_eq!(distinct.len(), if dynamic { 2 } else { 1 });
        let added: u64 = distinct
            .iter()
            .map(|i| {
                cobble::vk::conv::image_bytes(i.format(), i.width(), i.height(), i.mips()).unwrap()
            })
            .sum();
        assert_eq!(p.texture_bytes(), before + added);
        let mut fresh = r.prepare(scene, &opts(Method::Exact)).unwrap();
        let first = r.render(&mut fresh, &view, &opts(Method::Exact)).unwrap();
        common::assert_same_frame(&late, &first, "exact after pom-secant");
    }
    drop(r);
    common::assert_clean(&d);
}

/// Per-axis addressing, mirror included: the cobblestone plane tiled 3 ×
/// 3 (so every ray crosses seams of the mirrored copies) with each mix of
/// repeat, clamp and mirror on u and v agrees with the CPU reference,
/// which addresses texels by the same rule (`Wrap::texel`), at p99 within
/// 0.05 texel and no wrong layer.
#[test]
fn exact_follows_every_addressing_per_axis() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hardcases/outside-uv.toml"),
    )
    .unwrap();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut failures = Vec::new();
    for (u, v) in [
        ("mirror", "mirror"),
        ("mirror", "clamp"),
        ("repeat", "mirror"),
        ("clamp", "repeat"),
    ] {
        let t = text
            .replace(
                "addressing = \"clamp\"",
                &format!("addressing = [\"{u}\", \"{v}\"]"),
            )
            .replace("discard_outside = true", "discard_outside = false")
            .replace("tiling = 1", "tiling = 3");
        let scene = parse_scene(Path::new("mixed.toml"), &t).unwrap();
        assert_eq!(scene.materials[0].params.addressing.u.name(), u);
        failures.extend(exact_failure(
            &mut r,
            &scene,
            &format!("addressing [{u}, {v}]"),
        ));
    }
    drop(r);
    common::assert_clean(&d);
    assert!(failures.is_empty(), "{failures:#?}");
}
