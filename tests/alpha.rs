//! Alpha testing (`alpha_cutoff`, glTF's `alphaMode` MASK; docs/material.md,
//! "Parameters"): pixels whose filtered albedo alpha is below the cutoff
//! are not drawn, by every method, validation on; the same file with no
//! cutoff covers them all.

use crate::common;

use cobble::scene::load::load_scene;
use cobble::{Method, Renderer};

/// A plane whose 64×64 albedo is a checker of 8×8 squares, alpha 255 and
/// 0, seen from above; `material` adds keys.
fn scene(dir: &std::path::Path, material: &str) -> cobble::scene::Scene {
    let data: Vec<u8> = (0..64 * 64)
        .flat_map(|k| {
            let (x, y) = (k % 64, k / 64);
            let a = if (x / 8 + y / 8) % 2 == 0 { 255 } else { 0 };
            [180, 150, 120, a]
        })
        .collect();
    image::RgbaImage::from_raw(64, 64, data)
        .unwrap()
        .save(dir.join("a.png"))
        .unwrap();
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        format!(
            "[camera]\nposition = [0.0, 1.6, 0.4]\ntarget = [0.0, 0.0, 0.0]\nfov = 50\n\
             [[lights]]\ndirection = [-0.4, 0.8, -0.3]\n\
             [materials.m]\nheight = \"builtin:cobblestone\"\nalbedo = \"a.png\"\n{material}\n\
             [[objects]]\nmesh = \"plane\"\nsize = 2\nmaterial = \"m\"\n"
        ),
    )
    .unwrap();
    load_scene(&path).unwrap()
}

#[test]
fn pixels_below_the_cutoff_are_not_drawn() {
    let dir = std::env::temp_dir().join(format!("cobble-alpha-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let covered = |r: &mut Renderer, s: &cobble::scene::Scene, method: Method| {
        let o = cobble::RenderOptions {
            width: 128,
            height: 128,
            method,
            aov: true,
            ..Default::default()
        };
        let (f, _) = common::render_with_bytes(r, s, &o);
        let c = f
            .aov
            .as_ref()
            .unwrap()
            .channel(cobble::aov::COVERAGE)
            .unwrap()
            .to_vec();
        c.iter().filter(|v| **v > 0.0).count()
    };
    let opaque = scene(&dir, "");
    let masked = scene(&dir, "alpha_cutoff = 0.5");
    let everything = scene(&dir, "alpha_cutoff = 0.0");
    assert_eq!(masked.materials[0].params.alpha_cutoff, Some(0.5));
    for method in [Method::Bump, Method::PomSecant, Method::Exact] {
        let all = covered(&mut r, &opaque, method);
        let kept = covered(&mut r, &masked, method);
        let zero = covered(&mut r, &everything, method);
        let share = kept as f64 / all as f64;
        eprintln!(
            "{}: {kept} of {all} covered pixels kept ({share:.3})",
            method.name()
        );
        assert!(
            all > 8000,
            "{}: the plane covers {all} pixels",
            method.name()
        );
        assert!((0.35..0.65).contains(&share), "{}: {share}", method.name());
        assert_eq!(
            zero,
            all,
            "{}: a cutoff of 0 keeps every pixel",
            method.name()
        );
    }
    common::assert_clean(&d);
    let bad = std::fs::read_to_string(dir.join("s.toml"))
        .unwrap()
        .replace("alpha_cutoff = 0.0", "alpha_cutoff = 1.5");
    std::fs::write(dir.join("s.toml"), bad).unwrap();
    let e = load_scene(&dir.join("s.toml"))
        .expect_err("cutoff 1.5")
        .to_string();
    assert!(e.contains("materials.m.alpha_cutoff"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
