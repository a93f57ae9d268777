//! Block compression (`compression = "bc"`, docs/material.md, "Memory"):
//! height BC4 + normal BC5 take 2 bytes per texel with mips; the hits
//! satisfy the height equation of the field the BC4 blocks decode to (the
//! format's decoder, run on the CPU) as the uncompressed layout's satisfy
//! the 16-bit one; the BC5 normals (Z rebuilt in the shader) shade the
//! bump picture as the RGBA8 normals do; and the combinations that cannot
//! work are refused by name.

use crate::common;

use cobble::scene::bc;
use cobble::scene::load::load_scene;
use cobble::scene::{Compression, Scene};
use cobble::{Method, Renderer};
use cobble_truth::metrics::{evaluate, samples};
use cobble_truth::HeightField;

fn compressed(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    for m in &mut s.materials {
        m.params.compression = Compression::Bc;
    }
    s
}

/// Bytes of a chain of 4×4 blocks of `block` bytes down to the last level
/// at least 4 texels on both sides.
fn block_chain(w: u32, h: u32, block: u64) -> u64 {
    (0..)
        .map(|l| (w >> l, h >> l))
        .take_while(|(a, b)| *a >= 4 && *b >= 4)
        .map(|(a, b)| a.div_ceil(4) as u64 * b.div_ceil(4) as u64 * block)
        .sum()
}

/// The field the material's BC4 blocks decode to (level 0), by the
/// format's own decoder.
fn decoded_field(m: &cobble::scene::Material) -> HeightField {
    let field = HeightField::of_material(m);
    let c = bc::Channel {
        width: m.height.width,
        height: m.height.height,
        values: field.data.iter().map(|h| *h as f32).collect(),
    };
    let d = bc::bc4_decode(&bc::bc4_encode(&c), c.width, c.height, 8, 0);
    HeightField {
        data: d.values.iter().map(|v| f64::from(*v)).collect(),
        ..field
    }
}

/// The default 512² cobblestone (a 16-bit height, derived normals) holds
/// height + normal in 2 bytes per texel: BC4 and BC5 chains to 4×4 in
/// place of R16 and RGBA8 full chains, everything else (the albedo, the
/// max pyramid) unchanged.
#[test]
fn bc_height_and_normal_take_two_bytes_per_texel() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = Scene::plane();
    let (w, h) = (
        scene.materials[0].height.width,
        scene.materials[0].height.height,
    );
    let (_, separate) =
        common::render_with_bytes(&mut r, &scene, &common::layout_options(Method::Bump));
    let (_, bc_bytes) = common::render_with_bytes(
        &mut r,
        &compressed(&scene),
        &common::layout_options(Method::Bump),
    );
    let uncompressed = 6 * common::mip_texels(w, h);
    let blocks = block_chain(w, h, 8) + block_chain(w, h, 16);
    assert_eq!(
        separate - bc_bytes,
        uncompressed - blocks,
        "{bc_bytes} B compressed, {separate} B separate"
    );
    let per_texel = blocks as f64 / (w as f64 * h as f64);
    eprintln!(
        "height + normal: {per_texel:.4} B/texel compressed, {:.4} separate",
        uncompressed as f64 / (w as f64 * h as f64)
    );
    assert!(per_texel <= 2.0, "{per_texel} B/texel");
    common::assert_clean(&d);
}

/// Hits of the compressed height satisfy the height equation of the
/// decoded field: `exact` within 0.1 texel at p99 and under half its
/// distance to the 16-bit source, `pom-secant` within
/// 0.05 texel of the uncompressed layout's p99 against its own field and
/// within 0.5 points of its wrong-layer fraction (the blocks' steps are
/// high-frequency detail a ray march of the same samples misses more). The
/// figures against the 16-bit source are printed (docs/material.md).
#[test]
fn bc_hits_satisfy_the_decoded_height_equation() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = Scene::plane();
    let m = &scene.materials[0];
    let ds = m.params.depth_scale as f64;
    let field = HeightField::of_material(m);
    let decoded = decoded_field(m);
    let lod = m.params.lod_threshold - 1.0;
    for method in [Method::PomSecant, Method::Exact] {
        let (a, _) = common::render_with_bytes(&mut r, &scene, &common::layout_options(method));
        let (b, _) =
            common::render_with_bytes(&mut r, &compressed(&scene), &common::layout_options(method));
        let ra = evaluate(&field, ds, &samples(a.aov.as_ref().unwrap(), 1.0, lod));
        let rb = evaluate(&decoded, ds, &samples(b.aov.as_ref().unwrap(), 1.0, lod));
        let rc = evaluate(&field, ds, &samples(b.aov.as_ref().unwrap(), 1.0, lod));
        eprintln!(
            "{}: separate p99 {:.4} wrong {:.4}; bc against its decoded field p99 {:.4} wrong {:.4}; \
             bc against the 16-bit source p99 {:.4} wrong {:.4} ({} px)",
            method.name(),
            ra.texel.p99,
            ra.wrong_layer,
            rb.texel.p99,
            rb.wrong_layer,
            rc.texel.p99,
            rc.wrong_layer,
            rb.pixels
        );
        assert!(rb.pixels > 2000, "{} pixels", rb.pixels);
        if method == Method::Exact {
            // Implementations decode BC4's interpolants at their own
            // precision (8-bit steps are allowed: at this depth scale and
            // view 1/255 of height is about 0.05 texel), so the bound is
            // a tenth of a texel, and well under the distance to the
            // 16-bit source the blocks were encoded from.
            assert!(
                rb.texel.p99 <= 0.1 && rb.texel.p99 < 0.5 * rc.texel.p99,
                "exact p99 against the decoded field {}, against the source {}",
                rb.texel.p99,
                rc.texel.p99
            );
        }
        assert!(rb.texel.p99 <= ra.texel.p99 + 0.05, "p99 {}", rb.texel.p99);
        assert!(
            rb.wrong_layer <= ra.wrong_layer + 0.005,
            "wrong {}",
            rb.wrong_layer
        );
    }
    common::assert_clean(&d);
}

/// The BC5 normal map (two channels, Z rebuilt) shades the bump picture
/// as the RGBA8 one does: mean colour difference under 2 levels of 255.
/// Read as three channels (Z = 0), the same normals would face sideways.
#[test]
fn bc_normals_shade_like_the_uncompressed() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = Scene::plane();
    let (a, _) = common::render_with_bytes(&mut r, &scene, &common::layout_options(Method::Bump));
    let (b, _) = common::render_with_bytes(
        &mut r,
        &compressed(&scene),
        &common::layout_options(Method::Bump),
    );
    let (mean, max) = common::colour_difference(&a, &b);
    eprintln!("bump colour: mean difference {mean:.3}, largest {max}");
    assert!(mean < 2.0, "mean colour difference {mean}");
    // The lit plane is not black anywhere a flipped Z would make it so.
    let dark = b
        .rgba8
        .chunks_exact(4)
        .filter(|p| p[0] < 8 && p[1] < 8 && p[2] < 8)
        .count();
    let dark_a = a
        .rgba8
        .chunks_exact(4)
        .filter(|p| p[0] < 8 && p[1] < 8 && p[2] < 8)
        .count();
    assert_eq!(dark, dark_a, "black pixels");
    common::assert_clean(&d);
}

/// A scene file's `compression`: `bc` loads; an unknown value, `bc` with
/// `packed` and `bc` on a dynamic height field are errors naming
/// `materials.m.compression`.
#[test]
fn bc_compression_is_read_and_its_conflicts_refused() {
    let dir = std::env::temp_dir().join(format!("cobble-bc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = |material: &str| {
        let path = dir.join("s.toml");
        std::fs::write(
            &path,
            format!(
                "[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n\
                 [materials.m]\nheight = \"builtin:cobblestone\"\n{material}\n[[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n"
            ),
        )
        .unwrap();
        load_scene(&path).map_err(|e| e.to_string())
    };
    let s = scene("compression = \"bc\"").unwrap();
    assert_eq!(s.materials[0].params.compression, Compression::Bc);
    let dynamic = "compression = \"bc\"\n[materials.m.dynamic]\nsize = 64\n\
                   [[materials.m.dynamic.waves]]\namplitude = 0.1\nwavelength = 0.5\ndirection = [1, 0]\nspeed = 1";
    for bad in [
        "compression = \"bc7\"",
        "compression = \"bc\"\npacked = true",
        dynamic,
    ] {
        let err = scene(bad).expect_err(bad);
        assert!(err.contains("materials.m.compression"), "{bad}: {err}");
    }
    // A scene built in code is checked by the same rule.
    let mut s = s;
    s.materials[0].params.packed = true;
    let err = s.validate().expect_err("packed + bc").to_string();
    assert!(err.contains("compression"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
