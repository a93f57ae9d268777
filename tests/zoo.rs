//! Every method on every hard case of `data/hardcases/` at 128²: finite
//! colour-side AOVs everywhere, zero validation messages; and the sanity
//! relations theory guarantees.

use crate::common;

use std::path::{Path, PathBuf};

use cobble::scene::load_scene;
use cobble::View;
use cobble::{Method, RenderOptions, Renderer};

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

#[test]
fn every_method_on_every_hard_case_is_finite_and_valid() {
    let cases = hardcases();
    assert!(
        cases.len() >= 20,
        "hard-case suite incomplete ({})",
        cases.len()
    );
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    for case in &cases {
        let scene = load_scene(case).unwrap();
        let mut prepared = r.prepare(&scene, &RenderOptions::default()).unwrap();
        for &m in Method::ALL {
            let opts = RenderOptions {
                width: 128,
                height: 128,
                method: m,
                aov: true,
                ..Default::default()
            };
            let f = r.render(&mut prepared, &View::of(&scene), &opts).unwrap();
            let aov = f.aov.unwrap();
            for (name, plane) in cobble::aov::CHANNELS.iter().zip(&aov.channels) {
                let bad = plane.iter().filter(|v| !v.is_finite()).count();
                assert_eq!(
                    bad,
                    0,
                    "{}: {}: {bad} non-finite `{name}`",
                    case.display(),
                    m.name()
                );
            }
        }
    }
    drop(r);
    common::assert_clean(&d);
}

/// More linear-search samples never raise the wrong-layer fraction on a
/// smooth field (Gaussian bumps): with a smooth profile a finer search
/// only brackets crossings it missed before. Checked for `steep` against
/// the exact reference at 8, 32 and 128 samples, with a slack of 0.2
/// percentage points for pixels on silhouettes where both are ambiguous.
#[test]
fn more_samples_never_add_wrong_layers_on_a_smooth_field() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hardcases/bits-16.toml");
    let scene = load_scene(&case).unwrap();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut prepared = r.prepare(&scene, &RenderOptions::default()).unwrap();
    let field = cobble_truth::HeightField::of_material(&scene.materials[0]);
    let ds = scene.materials[0].params.depth_scale as f64;
    let mut last = f64::INFINITY;
    for q in [8, 32, 128] {
        let opts = RenderOptions {
            width: 128,
            height: 128,
            method: Method::Steep,
            samples: Some(q),
            aov: true,
            ..Default::default()
        };
        let f = r.render(&mut prepared, &View::of(&scene), &opts).unwrap();
        let px = common::pixel_samples(
            f.aov.as_ref().unwrap(),
            scene.materials[0].params.lod_threshold,
        );
        let rep = cobble_truth::metrics::evaluate(&field, ds, &px);
        eprintln!(
            "steep {q}: wrong layer {:.4}, p99 {:.3} texels",
            rep.wrong_layer, rep.texel.p99
        );
        assert!(
            rep.wrong_layer <= last + 0.002,
            "{q} samples: {} > {last}",
            rep.wrong_layer
        );
        last = rep.wrong_layer;
    }
    drop(prepared);
    drop(r);
    common::assert_clean(&d);
}
