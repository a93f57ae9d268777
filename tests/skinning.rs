//! Skinned and morphed meshes (docs/gltf.md, "Skins", "Morph targets") on
//! the real driver, validation on, with the bending bar and the swelling
//! sheet of `tools/gltfgen` (`data/scenes/gltf-bar.toml`, `gltf-morph.toml`):
//! - the GPU's skinning draws what the same pose baked on the CPU
//!   (`cobble_scene::skin::skin_mesh`, an independent f64-free reference
//!   of the same formulas) draws: per pixel of the bar, the entry point,
//!   the parallax offset vector (the tangent frame in the view) and the
//!   hit agree to rounding, and so does the colour, at several times of
//!   the bend;
//! - the hits of the paper's method stay on the height equation on the
//!   deforming bar at every time checked;
//! - they do move: their pixels change between the times.

use crate::common;

use std::path::Path;
use std::sync::Arc;

use cobble::scene::Scene;
use cobble::{Frame, Method, RenderOptions, Renderer, View};

fn load(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("data/scenes/{name}.toml"));
    cobble::scene::load::load_scene(&p).unwrap()
}

fn bar_scene() -> Scene {
    load("gltf-bar")
}

/// The index of the scene's skinned object.
fn skinned(scene: &Scene) -> usize {
    scene
        .objects
        .iter()
        .position(|o| o.skin.is_some())
        .expect("the bar is skinned")
}

/// `scene` with its skinned object replaced by its pose at `t` baked on
/// the CPU (morphed, skinned: a rigid mesh in world space).
fn baked(scene: &Scene, t: f32) -> Scene {
    let mut b = scene.clone();
    let k = skinned(&b);
    let o = &mut b.objects[k];
    let skin = o.skin.take().unwrap();
    let weights = o.mesh.skin_weights.clone().unwrap();
    o.mesh = Arc::new(cobble::scene::skin::pose(&o.mesh, &weights, &skin, t));
    o.transform = glam::Mat4::IDENTITY;
    o.motion = None;
    b
}

/// `method` at 192², with AOVs and depth.
fn opts(method: Method) -> RenderOptions {
    common::layout_options(method)
}

fn render_at(r: &mut Renderer, scene: &Scene, t: f32, o: &RenderOptions) -> Frame {
    let mut p = r.prepare(scene, o).unwrap();
    p.pose(scene, t);
    r.render(&mut p, &View::at(scene, t), o).unwrap()
}

/// The pixels whose `object` AOV is object `k`, fully covered.
fn mask(f: &Frame, k: usize) -> Vec<bool> {
    let aov = f.aov.as_ref().unwrap();
    let (obj, cov) = (
        aov.channel("object").unwrap(),
        aov.channel("coverage").unwrap(),
    );
    obj.iter()
        .zip(cov)
        .map(|(o, c)| *o == (k + 1) as f32 && *c == 1.0)
        .collect()
}

#[test]
fn skinned_frames_match_the_pose_baked_on_the_cpu() {
    matches_the_baked_pose("gltf-bar", &[0.0, 0.6, 1.0, 2.5, 3.0]);
}

/// The same for morph targets (`data/scenes/gltf-morph.toml`: a sheet
/// whose dome and shear targets are animated by a `weights` channel,
/// drawn as a skin of one joint).
#[test]
fn morphed_frames_match_the_pose_baked_on_the_cpu() {
    matches_the_baked_pose("gltf-morph", &[0.0, 0.5, 1.0, 1.7, 2.0]);
}

/// Scene `name` at each of `times` (the first a rest pose): the GPU-posed
/// object against its pose baked on the CPU, per pixel of it; and the
/// pose moves the picture.
fn matches_the_baked_pose(name: &str, times: &[f32]) {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut scene = load(name);
    // Shadow maps fit their tiles to the scene's bounds, which a posed
    // box bounds more loosely than a baked mesh: compare without them.
    for l in scene.lights.iter_mut() {
        l.shadows = false;
    }
    let k = skinned(&scene);
    let o = opts(Method::default_method());
    let mut entries = Vec::new();
    for &t in times {
        let gpu = render_at(&mut r, &scene, t, &o);
        let b = baked(&scene, t);
        let cpu = render_at(&mut r, &b, t, &o);
        let (mg, mc) = (mask(&gpu, k), mask(&cpu, k));
        let both: Vec<usize> = (0..mg.len()).filter(|&i| mg[i] && mc[i]).collect();
        let either = (0..mg.len()).filter(|&i| mg[i] || mc[i]).count();
        assert!(
            both.len() > 800,
            "{name} t {t}: the object covers {} pixels",
            both.len()
        );
        // Silhouette pixels may flip with the rounding of the positions.
        let flipped = either - both.len();
        assert!(
            flipped * 100 <= both.len(),
            "{name} t {t}: {flipped} pixels are the object in one picture only ({} in both)",
            both.len()
        );
        let (ag, ac) = (gpu.aov.as_ref().unwrap(), cpu.aov.as_ref().unwrap());
        let mut worst = [0.0f32; 3];
        for (slot, names) in [
            (0, ["entry.u", "entry.v"]),
            (1, ["ppd.u", "ppd.v"]),
            (2, ["hit.u", "hit.v"]),
        ] {
            for n in names {
                let (x, y) = (ag.channel(n).unwrap(), ac.channel(n).unwrap());
                for &i in &both {
                    worst[slot] = worst[slot].max((x[i] - y[i]).abs());
                }
            }
        }
        eprintln!(
            "{name} t {t}: {} pixels, largest |Δ| entry {:.2e}, ppd {:.2e}, hit {:.2e}; {flipped} flipped",
            both.len(),
            worst[0],
            worst[1],
            worst[2]
        );
        // The entry point moves with the rasterised position; the offset
        // vector follows the tangent frame and the view.
        assert!(
            worst[0] < 1e-3,
            "{name} t {t}: entry points differ by {}",
            worst[0]
        );
        assert!(
            worst[1] < 1e-3,
            "{name} t {t}: parallax offsets differ by {}",
            worst[1]
        );
        assert!(worst[2] < 2e-3, "{name} t {t}: hits differ by {}", worst[2]);
        // And so does the shading (normal, tangent frame, lights).
        let colour = both
            .iter()
            .flat_map(|&i| (0..3).map(move |c| 4 * i + c))
            .map(|j| gpu.rgba8[j].abs_diff(cpu.rgba8[j]))
            .max()
            .unwrap_or(0);
        assert!(
            colour <= 2,
            "{name} t {t}: the colour differs by {colour}/255"
        );
        let entry = ag.channel("entry.u").unwrap().to_vec();
        entries.push((mg, entry));
    }
    // It moves: at every later time many pixels show another object or
    // another point of it than at rest.
    let (rest_mask, rest_entry) = &entries[0];
    for (t, (m, e)) in times.iter().zip(&entries).skip(1) {
        let moved = (0..m.len())
            .filter(|&i| m[i] != rest_mask[i] || (m[i] && (e[i] - rest_entry[i]).abs() > 1e-2))
            .count();
        assert!(moved > 400, "{name} t {t}: only {moved} pixels changed");
    }
    common::assert_clean(&d);
}

#[test]
fn skinned_hits_stay_on_the_height_equation() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut scene = bar_scene();
    // Close enough that the bar's pixels are below the LOD threshold.
    scene.camera.position = glam::Vec3::new(0.3, 1.3, 1.1);
    scene.camera.target = glam::Vec3::new(0.0, 1.1, 0.0);
    let k = skinned(&scene);
    let o = RenderOptions {
        width: 256,
        height: 256,
        ..opts(Method::Pom)
    };
    for t in [0.0f32, 1.0, 3.0] {
        let f = render_at(&mut r, &scene, t, &o);
        let checked = common::check_height_equation(&scene, f.aov.as_ref().unwrap(), k);
        assert!(checked > 500, "t {t}: {checked} pixels checked");
    }
    common::assert_clean(&d);
}

/// A skinned object added to a prepared scene (an engine's character
/// spawned later) is posed like a scene's: the ground alone plus the bar
/// added and posed at 1 s gives the colour of the whole scene at 1 s, bit
/// for bit; posing an object without a skin is an error.
#[test]
fn an_added_skinned_object_is_posed() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = bar_scene();
    let k = skinned(&scene);
    let o = opts(Method::default_method());
    let whole = render_at(&mut r, &scene, 1.0, &o);
    let mut ground = scene.clone();
    let bar = ground.objects.remove(k);
    let mut p = r.prepare(&ground, &o).unwrap();
    let (id, _) = r.add_object(&mut p, &bar).unwrap();
    p.pose_object(id, 1.0).unwrap();
    let f = r.render(&mut p, &View::at(&scene, 1.0), &o).unwrap();
    assert!(f.rgba8 == whole.rgba8, "the added bar's frame differs");
    p.pose_object(id, 0.0).unwrap();
    let rest = r.render(&mut p, &View::at(&scene, 1.0), &o).unwrap();
    assert!(rest.rgba8 != whole.rgba8, "posing it again changed nothing");
    let (rigid, _) = r.add_object(&mut p, &ground.objects[0]).unwrap();
    let e = p.pose_object(rigid, 1.0).unwrap_err().to_string();
    assert!(e.contains("has no skin"), "{e}");
    common::assert_clean(&d);
}
