//! Material behaviour on lavapipe at test sizes, validation on: the AOV
//! contract against a CPU bilinear height field, mirrored frames, LOD fade
//! without popping, close-up smoothness, interpenetration and hard cases.

use crate::common;

use std::path::{Path, PathBuf};

use cobble::scene::{load_scene, parse_scene, Scene};
use cobble::View;
use cobble::{Frame, Method, RenderOptions, Renderer};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(p)
}

fn render_all(scene: &Scene, views: &[View], opts: &RenderOptions) -> Vec<Frame> {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut prepared = r.prepare(scene, opts).unwrap();
    let frames = views
        .iter()
        .map(|v| r.render(&mut prepared, v, opts).unwrap())
        .collect();
    drop(prepared);
    drop(r);
    common::assert_clean(&d);
    frames
}

fn render_aov(scene: &Scene, w: u32, h: u32) -> Frame {
    render_aov_with(scene, w, h, Method::default_method())
}

fn render_aov_with(scene: &Scene, w: u32, h: u32, method: Method) -> Frame {
    let opts = RenderOptions {
        width: w,
        height: h,
        aov: true,
        method,
        ..Default::default()
    };
    render_all(scene, &[View::of(scene)], &opts).remove(0)
}

#[test]
fn aov_hits_satisfy_the_height_equation_default_scene() {
    let scene = Scene::sidewalk();
    let f = render_aov_with(&scene, 256, 256, Method::Pom);
    let aov = f.aov.as_ref().unwrap();
    let floor = common::check_height_equation(&scene, aov, 0);
    let sphere = common::check_height_equation(&scene, aov, 1);
    assert!(
        floor + sphere > 300,
        "too few mip-0 pixels checked ({floor} + {sphere})"
    );
}

const TILTED: &str = r#"
[camera]
position = [0.0, 0.55, 0.75]
target = [0.0, 0.0, 0.0]
fov = 40
[[lights]]
direction = [-0.4, 0.7, -0.3]
[materials.stone]
height = "builtin:cobblestone"
albedo = "builtin:cobblestone"
depth_scale = 0.05
[[objects]]
mesh = "plane"
size = 2
tiling = 1
rotate = [20.0, 15.0, 0.0]
material = "stone"
"#;

#[test]
fn aov_hits_satisfy_the_height_equation_tilted_plane() {
    let scene = parse_scene(Path::new("tilted.toml"), TILTED).unwrap();
    let f = render_aov_with(&scene, 256, 256, Method::Pom);
    let checked = common::check_height_equation(&scene, f.aov.as_ref().unwrap(), 0);
    assert!(checked > 20_000, "too few mip-0 pixels checked ({checked})");
}

fn luma(f: &Frame, x: u32, y: u32) -> f32 {
    let k = ((y * f.width + x) * 4) as usize;
    let p = &f.rgba8[k..k + 3];
    (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0
}

/// (mean, p99) of |luma(a, x, y) − luma(b, w − 1 − x, y)| over the first
/// `columns` columns: how far `b` is from the mirror image of `a`.
fn mirror_error(a: &Frame, b: &Frame, columns: u32) -> (f32, f32) {
    let w = a.width;
    let mut diffs = Vec::new();
    for y in 0..a.height {
        for x in 0..columns {
            diffs.push((luma(a, x, y) - luma(b, w - 1 - x, y)).abs());
        }
    }
    diffs.sort_by(f32::total_cmp);
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    (mean, diffs[diffs.len() * 99 / 100])
}

/// Mirrored UVs (u = |x|, opposite bitangent signs on the two halves),
/// seen from above with the light in the mirror plane: the left half must
/// be the mirror image of the right. A wrong bitangent sign flips the
/// parallax offset and the shadows on one half, which changes ~30% of the
/// pixels by > 0.1; the bound allows rasterisation and filtering noise.
#[test]
fn mirrored_uvs_render_as_the_mirror_image() {
    let scene = load_scene(&data("scenes/mirrored.toml")).unwrap();
    let opts = RenderOptions::default();
    let f = render_all(&scene, &[View::of(&scene)], &opts).remove(0);
    let (mean, p99) = mirror_error(&f, &f, f.width / 2);
    eprintln!("mirror: mean {mean:.4}, p99 {p99:.4}");
    assert!(
        mean < 0.01 && p99 < 0.08,
        "halves differ: mean {mean:.4}, p99 {p99:.4}"
    );
}

/// The world mirrored in the camera's symmetry plane x = 0 (every object's
/// transform scaled by −1 in x, the light's x negated): the picture must be
/// the mirror image of the unmirrored one, for the built-in plane, the
/// sphere and an OBJ mesh. A mirroring transform reverses every triangle's
/// winding; with a fixed front face the plane vanishes (back-face culled)
/// and the sphere shows its inside, changing most covered pixels. Bounds:
/// those of the mirrored-UV test above (rasterisation and filtering noise).
#[test]
fn mirrored_objects_render_as_the_mirror_image() {
    let sphere = parse_scene(
        &data("scenes/sphere.toml"),
        r#"
[camera]
position = [0.0, 0.6, 2.4]
target = [0.0, 0.0, 0.0]
[[lights]]
direction = [-0.6, 0.5, 0.4]
[materials.m]
height = "builtin:cobblestone"
albedo = "builtin:cobblestone"
depth_scale = 0.04
[[objects]]
mesh = "sphere"
tiling = 2
scale = 0.9
translate = [0.3, 0.0, 0.0]
material = "m"
"#,
    )
    .unwrap();
    let obj = load_scene(&data("scenes/obj-mesh.toml")).unwrap();
    for (name, scene) in [("plane", Scene::plane()), ("sphere", sphere), ("obj", obj)] {
        assert_eq!(
            scene.camera.position.x, 0.0,
            "{name}: camera off the mirror plane"
        );
        let mut mirrored = scene.clone();
        let flip = glam::Mat4::from_scale(glam::Vec3::new(-1.0, 1.0, 1.0));
        for o in &mut mirrored.objects {
            o.transform = flip * o.transform;
        }
        for l in &mut mirrored.lights {
            l.direction.x = -l.direction.x;
        }
        let opts = RenderOptions {
            width: 128,
            height: 128,
            ..Default::default()
        };
        let a = render_all(&scene, &[View::of(&scene)], &opts).remove(0);
        let b = render_all(&mirrored, &[View::of(&mirrored)], &opts).remove(0);
        let (mean, p99) = mirror_error(&a, &b, a.width);
        eprintln!("{name} mirrored: mean {mean:.4}, p99 {p99:.4}");
        assert!(
            mean < 0.01 && p99 < 0.08,
            "{name}: mirrored picture differs: mean {mean:.4}, p99 {p99:.4}"
        );
    }
}

/// Close-up (one texel over ~50 pixels): hit depth along the middle
/// scanline must be smooth. A stair-stepped surface (nearest sampling, or
/// a step search without the linear intersection) jumps by ~1/n (> 0.02)
/// between neighbours; the bilinear surface changes by the local slope
/// times one pixel's footprint (1/50 texel), far below. Bound: 0.01 per
/// pixel, and the depth really varies along the line (> 0.05 in total).
#[test]
fn close_up_is_smooth() {
    let scene = load_scene(&data("scenes/closeup.toml")).unwrap();
    let f = render_aov(&scene, 256, 256);
    let aov = f.aov.as_ref().unwrap();
    let u = aov.channel("entry.u").unwrap();
    let (u_min, u_max) = u
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    let px_per_texel = 256.0 / ((u_max - u_min) * 512.0);
    assert!(
        px_per_texel > 30.0,
        "not a close-up: {px_per_texel:.1} px per texel"
    );
    let d = aov.channel("hit.depth").unwrap();
    let row = &d[128 * 256..129 * 256];
    let max_step = row
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f32::max);
    let range =
        row.iter().fold(f32::MIN, |a, x| a.max(*x)) - row.iter().fold(f32::MAX, |a, x| a.min(*x));
    eprintln!("close-up: {px_per_texel:.1} px/texel, max step {max_step:.5}, range {range:.4}");
    assert!(range > 0.05, "depth barely varies ({range})");
    assert!(max_step < 0.01, "step of {max_step} in hit depth");
}

/// A dolly of 60 frames through the LOD band. Popping shows as a
/// frame-to-frame jump in the band. Measure per frame pair the mean
/// absolute colour change over pixels inside the band; the same measure
/// for bump mapping (no band, no LOD switch at all) over the same pixels
/// bounds what motion alone causes. Bound: POM's largest change in the
/// band is at most 1.5× bump's largest change there plus 0.01 (POM adds
/// shadows and parallax, so it legitimately changes a little more).
#[test]
fn lod_band_does_not_pop_during_a_dolly() {
    let scene = Scene::sidewalk();
    let views: Vec<View> = (0..60)
        .map(|i| {
            let mut v = View::of(&scene);
            let t = i as f32 / 59.0;
            let dz = -3.0 * t;
            v.camera.scene_mut().unwrap().position.z += dz;
            v.camera.scene_mut().unwrap().target.z += dz;
            v
        })
        .collect();
    let mut opts = RenderOptions {
        width: 160,
        height: 120,
        aov: true,
        ..Default::default()
    };
    let pom = render_all(&scene, &views, &opts);
    opts.method = Method::Bump;
    let bump = render_all(&scene, &views, &opts);
    let p = &scene.materials[0].params;
    let (lo, hi) = (p.lod_threshold, p.lod_threshold + p.lod_band);
    let mut worst_pom = 0.0f32;
    let mut worst_bump = 0.0f32;
    let mut band_pixels = 0;
    for i in 1..pom.len() {
        let lod = pom[i].aov.as_ref().unwrap().channel("lod").unwrap();
        let obj = pom[i].aov.as_ref().unwrap().channel("object").unwrap();
        let in_band: Vec<usize> = (0..lod.len())
            .filter(|&k| obj[k] == 1.0 && lod[k] > lo && lod[k] < hi)
            .collect();
        band_pixels = band_pixels.max(in_band.len());
        let change = |f: &[Frame]| {
            in_band
                .iter()
                .map(|&k| {
                    let (x, y) = (k as u32 % f[i].width, k as u32 / f[i].width);
                    (luma(&f[i], x, y) - luma(&f[i - 1], x, y)).abs()
                })
                .sum::<f32>()
                / in_band.len().max(1) as f32
        };
        worst_pom = worst_pom.max(change(&pom));
        worst_bump = worst_bump.max(change(&bump));
    }
    eprintln!(
        "dolly: band pixels {band_pixels}, worst change pom {worst_pom:.4}, bump {worst_bump:.4}"
    );
    assert!(
        band_pixels > 200,
        "the band is not in view ({band_pixels} pixels)"
    );
    assert!(
        worst_pom <= 1.5 * worst_bump + 0.01,
        "LOD band pops: {worst_pom:.4} vs bump {worst_bump:.4}"
    );
}

const SUNK: &str = r#"
[camera]
position = [0.0, 2.5, 0.001]
target = [0.0, 0.0, 0.0]
fov = 30
[[lights]]
direction = [-0.3, 0.9, -0.2]
[materials.stone]
height = "builtin:cobblestone"
albedo = "builtin:cobblestone"
depth_scale = 0.06
pixel_depth = PIXEL_DEPTH
[materials.flat]
height = "builtin:cobblestone"
depth_scale = 0.0
[[objects]]
name = "floor"
mesh = "plane"
size = 4
tiling = 2
material = "stone"
[[objects]]
name = "slab"
mesh = "cube"
scale = [0.5, 0.06, 0.5]
translate = [0.0, -0.12, 0.0]
material = "flat"
"#;

/// Interpenetration: a flat slab whose top lies halfway down the relief
/// (world depth 0.06 of 0.12). With the displaced depth written, the slab
/// shows through wherever the relief is deeper than half (mortar and low
/// stones) and is hidden by the stones elsewhere; against the flat
/// reference plane it would be hidden everywhere. Seen from straight
/// above, the visible fraction must match the fraction of the height map
/// below 0.5 within ±15% (parallax near the slab's edges and the view's
/// slight perspective move it), and be zero with pixel depth off.
#[test]
fn relief_cuts_a_sunk_object() {
    let run = |on: bool| {
        let text = SUNK.replace("PIXEL_DEPTH", if on { "true" } else { "false" });
        let scene = parse_scene(Path::new("sunk.toml"), &text).unwrap();
        let f = render_aov(&scene, 256, 256);
        let obj = f.aov.as_ref().unwrap().channel("object").unwrap().to_vec();
        (scene, obj)
    };
    let (scene, on) = run(true);
    let (_, off) = run(false);
    // The slab's top is 1.0 x 1.0 world units at the centre: the screen
    // region it covers from above (fov 30 at 2.5: ~1.34 units across).
    let region: Vec<usize> = (0..256 * 256)
        .filter(|k| {
            let (x, y) = ((k % 256) as f32, (k / 256) as f32);
            let half = 256.0 * 0.5 / 1.34 * 0.9;
            (x - 128.0).abs() < half && (y - 128.0).abs() < half
        })
        .collect();
    let frac = |obj: &[f32]| {
        region.iter().filter(|&&k| obj[k] == 2.0).count() as f64 / region.len() as f64
    };
    let h = &scene.materials[0].height;
    let below = (0..h.height)
        .flat_map(|j| (0..h.width).map(move |i| (i, j)))
        .filter(|&(i, j)| h.get(i, j) < 0.5)
        .count() as f64
        / (h.width * h.height) as f64;
    let (f_on, f_off) = (frac(&on), frac(&off));
    eprintln!(
        "slab visible: {f_on:.3} with pixel depth, {f_off:.3} without; height < 0.5: {below:.3}"
    );
    assert_eq!(f_off, 0.0, "slab visible through the flat reference plane");
    assert!(
        (f_on - below).abs() <= 0.15 * below,
        "visible fraction {f_on:.3} does not follow the relief ({below:.3})"
    );
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_height(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> f32) {
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(w, h, |i, j| {
        image::Luma([(f(i, j).clamp(0.0, 1.0) * 65535.0) as u16])
    });
    img.save(path).unwrap();
}

/// Hard cases (docs/material.md, "Hard cases") that threaten NaN/Inf: grazing views (89°),
/// light at 1° and parallel to the surface, one-texel spikes, vertical
/// steps, NPOT maps and degenerate UV triangles. Every AOV channel must be
/// finite on every pixel, and validation stays clean.
#[test]
fn hard_cases_produce_no_nan_or_inf() {
    let dir = tmp_dir("hardcases");
    write_height(&dir.join("spike.png"), 64, 64, |i, j| {
        if i == 31 && j == 31 {
            1.0
        } else {
            0.0
        }
    });
    write_height(&dir.join("step.png"), 300, 200, |i, _| {
        if i < 150 {
            1.0
        } else {
            0.0
        }
    });
    std::fs::write(
        dir.join("degenerate.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0.5 0.5\nvn 0 1 0\nf 1/1/1 4/1/1 3/1/1 2/1/1\n",
    )
    .unwrap();
    let cases = [
        // (height map, camera position, light direction, depth scale, mesh)
        (
            "spike.png",
            "[0.0, 0.0175, 1.0]",
            "[0.3, 0.0175, -1.0]",
            0.2,
            "plane",
        ),
        (
            "step.png",
            "[0.0, 0.0175, 1.0]",
            "[1.0, 0.0, 0.0]",
            0.1,
            "plane",
        ),
        (
            "step.png",
            "[0.2, 1.5, 0.3]",
            "[0.0, 0.0175, 1.0]",
            0.5,
            "plane",
        ),
        (
            "spike.png",
            "[0.0, 1.0, 1.0]",
            "[0.2, 1.0, 0.1]",
            1.0,
            "degenerate.obj",
        ),
    ];
    for (k, (height, cam, light, ds, mesh)) in cases.iter().enumerate() {
        // `size` is the plane's (on another mesh it is an error).
        let size = if *mesh == "plane" { "size = 2\n" } else { "" };
        let text = format!(
            "[camera]\nposition = {cam}\ntarget = [0.0, 0.0, 0.0]\nfov = 60\n\
             [[lights]]\ndirection = {light}\n\
             [materials.m]\nheight = \"{height}\"\ndepth_scale = {ds}\n\
             [[objects]]\nmesh = \"{mesh}\"\n{size}tiling = 1\nmaterial = \"m\"\n"
        );
        let scene = parse_scene(&dir.join(format!("case{k}.toml")), &text).unwrap();
        let f = render_aov(&scene, 128, 128);
        let aov = f.aov.unwrap();
        for (name, plane) in cobble::aov::CHANNELS.iter().zip(&aov.channels) {
            let bad = plane.iter().filter(|v| !v.is_finite()).count();
            assert_eq!(bad, 0, "case {k}: {bad} non-finite values in `{name}`");
        }
        let covered = aov
            .channel("coverage")
            .unwrap()
            .iter()
            .filter(|c| **c == 1.0)
            .count();
        assert!(
            covered > 100,
            "case {k}: surface not in view ({covered} px)"
        );
    }
}

/// Goldens of every data scene (same bound as the built-in goldens).
/// `data/scenes/sidewalk.toml` is the built-in default scene written as a
/// file: it is held to the built-in's golden (`tests/render.rs`), one file.
#[test]
fn golden_data_scenes() {
    for name in ["sidewalk", "closeup", "mirrored", "obj-mesh"] {
        let scene = load_scene(&data(&format!("scenes/{name}.toml"))).unwrap();
        let opts = RenderOptions::default();
        let f = render_all(&scene, &[View::of(&scene)], &opts).remove(0);
        let golden = match name {
            "sidewalk" => "sidewalk".to_string(),
            _ => format!("scene-{name}"),
        };
        common::check_golden(&golden, f.width, f.height, &f.rgba8, 0.005);
    }
}
