//! The packed layout (docs/material.md, "Memory"): normal and height in one
//! RGBA8 texture. With an 8-bit height source it is the separate layout bit
//! for bit (colour, depth, every AOV); with a 16-bit source its hits
//! satisfy the height equation of the 8-bit field it holds as the separate
//! layout's satisfy the 16-bit one; it takes 4 of the separate layout's 5
//! or 6 bytes per texel (mips included); and a dynamic material refuses it.

use crate::common;

use std::path::Path;

use cobble::scene::load::load_scene;
use cobble::scene::Scene;
use cobble::{Method, Renderer};
use cobble_truth::metrics::{evaluate, samples};
use cobble_truth::HeightField;

fn hardcase(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("data/hardcases/{name}.toml"));
    load_scene(&p).unwrap()
}

fn packed(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    for m in &mut s.materials {
        m.params.packed = true;
    }
    s
}

/// Bytes per texel of the source height map of the scene's first material
/// (1 for 8-bit, 2 for 16-bit) and its size.
fn height_source(scene: &Scene) -> (u64, u32, u32) {
    let h = &scene.materials[0].height;
    let wide = matches!(h.data, cobble::scene::images::HeightData::U16(_));
    (if wide { 2 } else { 1 }, h.width, h.height)
}

/// An 8-bit height map packed is the separate layout bit for bit, for a
/// ray-marching method and the exact tier, and takes less memory.
#[test]
fn packed_8_bit_equals_separate() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = hardcase("bits-8");
    for method in [Method::PomSecant, Method::Exact] {
        let (a, bytes_a) =
            common::render_with_bytes(&mut r, &scene, &common::layout_options(method));
        let (b, bytes_b) =
            common::render_with_bytes(&mut r, &packed(&scene), &common::layout_options(method));
        common::assert_same_frame(&a, &b, method.name());
        // R8 height + RGBA8 normal (5 B/texel) against one RGBA8 (4): the
        // packed scene holds exactly the separate height's bytes less.
        let (bpp, w, h) = height_source(&scene);
        assert_eq!(bpp, 1, "bits-8 has an 8-bit height");
        assert_eq!(
            bytes_a - bytes_b,
            common::mip_texels(w, h),
            "{bytes_b} B packed, {bytes_a} B separate: not 4 of 5 bytes per texel"
        );
    }
    common::assert_clean(&d);
}

/// A 16-bit height (the built-in cobblestone) packed holds it at 8 bits:
/// against the exact reference of the field each layout holds (the 8-bit
/// quantised one for packed), hits are as good: p99 within 0.05 texel and
/// wrong-layer fraction within 0.2 points of the separate layout's.
#[test]
fn packed_16_bit_hits_satisfy_the_height_equation() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = Scene::plane();
    let m = &scene.materials[0];
    let ds = m.params.depth_scale as f64;
    let field = HeightField::of_material(m);
    let quantised = HeightField {
        data: field
            .data
            .iter()
            .map(|h| (h * 255.0).round() / 255.0)
            .collect(),
        ..field.clone()
    };
    let lod = m.params.lod_threshold - 1.0;
    for method in [Method::PomSecant, Method::Exact] {
        let (a, bytes_a) =
            common::render_with_bytes(&mut r, &scene, &common::layout_options(method));
        let (b, bytes_b) =
            common::render_with_bytes(&mut r, &packed(&scene), &common::layout_options(method));
        // R16 height + RGBA8 normal (6 B/texel) against one RGBA8 (4).
        let (bpp, w, h) = height_source(&scene);
        assert_eq!(bpp, 2, "the built-in cobblestone is 16-bit");
        assert_eq!(
            bytes_a - bytes_b,
            2 * common::mip_texels(w, h),
            "{bytes_b} B packed, {bytes_a} B separate: not 4 of 6 bytes per texel"
        );
        let ra = evaluate(&field, ds, &samples(a.aov.as_ref().unwrap(), 1.0, lod));
        let rb = evaluate(&quantised, ds, &samples(b.aov.as_ref().unwrap(), 1.0, lod));
        eprintln!(
            "{}: separate p99 {:.4} wrong {:.4}; packed p99 {:.4} wrong {:.4} ({} px)",
            method.name(),
            ra.texel.p99,
            ra.wrong_layer,
            rb.texel.p99,
            rb.wrong_layer,
            rb.pixels
        );
        // The 8-bit quantisation measured against the 16-bit truth
        // (docs/material.md quotes these bounds for `exact`).
        let rc = evaluate(&field, ds, &samples(b.aov.as_ref().unwrap(), 1.0, lod));
        eprintln!(
            "{}: packed against the 16-bit truth: p99 {:.4}",
            method.name(),
            rc.texel.p99
        );
        if method == Method::Exact {
            assert!(ra.texel.p99 <= 0.001, "separate exact p99 {}", ra.texel.p99);
            assert!(
                rc.texel.p99 <= 0.1,
                "packed exact p99 against 16 bits {}",
                rc.texel.p99
            );
        }
        assert!(rb.pixels > 2000, "{} pixels", rb.pixels);
        assert!(rb.texel.p99 <= ra.texel.p99 + 0.05, "p99 {}", rb.texel.p99);
        assert!(
            rb.wrong_layer <= ra.wrong_layer + 0.002,
            "wrong {}",
            rb.wrong_layer
        );
    }
    common::assert_clean(&d);
}

/// `packed` with a dynamic height field is an error naming the field.
#[test]
fn packed_dynamic_is_refused() {
    let dir = std::env::temp_dir().join(format!("cobble-packed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        "[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n\
         [materials.m]\npacked = true\n[materials.m.dynamic]\nsize = 64\n\
         [[materials.m.dynamic.waves]]\namplitude = 0.1\nwavelength = 0.5\ndirection = [1, 0]\nspeed = 1\n\
         [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let err = load_scene(&path).expect_err("refused").to_string();
    assert!(err.contains("materials.m.packed"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
