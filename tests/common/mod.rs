//! Shared helpers of the root crate's render tests: a validated device,
//! a clean-log assertion, strict goldens compared with FLIP, and the
//! height-equation check of the AOV contract.

#![allow(dead_code)]

use std::path::PathBuf;

use cobble::scene::Scene;
use cobble::vk::{Device, InstanceDesc};
use cobble::Aov;

/// A device with validation (and synchronization validation) on. Without
/// a driver this panics with the install hint: tests never pass silently.
pub fn device() -> Device {
    Device::new(&InstanceDesc {
        validation: true,
        extensions: Vec::new(),
    })
    .unwrap_or_else(|e| panic!("cannot create a validated Vulkan device: {e}"))
}

pub fn assert_clean(d: &Device) {
    let (e, w) = d.log().counts();
    assert_eq!((e, w), (0, 0), "validation messages:\n{}", d.log().report());
}

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("goldens");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Compares an sRGB RGBA8 frame with `tests/goldens/<name>.png` by mean
/// FLIP. A missing golden fails unless `COBBLE_UPDATE_GOLDENS=1` (which
/// writes it). On failure writes `<name>-actual.png` and `<name>-diff.png`
/// under the target directory.
pub fn check_golden(name: &str, w: u32, h: u32, rgba: &[u8], max_mean_flip: f32) {
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/goldens")
        .join(format!("{name}.png"));
    let actual = image::RgbaImage::from_raw(w, h, rgba.to_vec()).expect("frame size");
    let update = std::env::var("COBBLE_UPDATE_GOLDENS")
        .map(|v| v == "1")
        .unwrap_or(false);
    if update {
        actual.save(&golden).expect("write golden");
        eprintln!("updated golden {}", golden.display());
        return;
    }
    let act_path = out_dir().join(format!("{name}-actual.png"));
    let Ok(reference) = image::open(&golden) else {
        actual.save(&act_path).unwrap();
        panic!(
            "golden {} is missing (actual written to {}); run with COBBLE_UPDATE_GOLDENS=1 to create it",
            golden.display(),
            act_path.display()
        );
    };
    let reference = reference.to_rgb8();
    assert_eq!(
        (reference.width(), reference.height()),
        (w, h),
        "golden size differs"
    );
    let test_rgb = image::DynamicImage::ImageRgba8(actual.clone()).to_rgb8();
    let ref_img = nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw());
    let test_img = nv_flip::FlipImageRgb8::with_data(w, h, test_rgb.as_raw());
    let err = nv_flip::flip(ref_img, test_img, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&err).mean();
    eprintln!("{name}: mean FLIP {mean:.5} (bound {max_mean_flip})");
    if mean > max_mean_flip {
        actual.save(&act_path).unwrap();
        let diff = err.apply_color_lut(&nv_flip::magma_lut());
        let diff_path = out_dir().join(format!("{name}-diff.png"));
        image::RgbImage::from_raw(w, h, diff.to_vec())
            .unwrap()
            .save(&diff_path)
            .unwrap();
        panic!(
            "{name}: mean FLIP {mean:.4} > {max_mean_flip} (actual {}, diff {})",
            act_path.display(),
            diff_path.display()
        );
    }
}

/// Covered pixels of object 1 below the LOD threshold as metric samples.
pub fn pixel_samples(aov: &cobble::Aov, lod_max: f32) -> Vec<cobble_truth::metrics::PixelSample> {
    cobble_truth::metrics::samples(aov, 1.0, lod_max)
}

/// Checks the height equation (docs/material.md, "Conventions") for every covered pixel of
/// `object` shaded by `pom` (the paper's method, whose chord bracket the
/// tolerance below is derived for) with the full effect (lod below the LOD threshold). The
/// shader samples with explicit gradients, so the surface it intersects is
/// the trilinear sample of the mip chain at the pixel's LOD (mip 0 when
/// magnified); the CPU evaluates exactly that surface, with the mip chain
/// built as the GPU blits build it. Returns the pixels checked.
///
/// Tolerance (derived): the shader intersects the ray with the chord of
/// the depth profile s(d) = 1 - H(uv0 + p d) between the bracketing
/// samples d0 = k/n and d1 = (k+1)/n. At the hit, d = chord(d), so
/// |d - s(d)| = |chord(d) - s(d)| <= max over [d0, d1] of |chord - s|,
/// which the test evaluates on the CPU (64 points) for the bracket that
/// contains the hit (both neighbours if the hit sits on a sample).
/// Added slack: the GPU's level of detail may differ slightly from the
/// AOV's (see below); filtering with 8 bits of sub-texel precision (lavapipe's
/// subTexelPrecisionBits) moves H by at most the local texel step / 256,
/// bounded here by 1/256, plus 1e-4 for f32 arithmetic.
pub fn check_height_equation(scene: &Scene, aov: &Aov, object: usize) -> usize {
    let material = scene.objects[object].material;
    let field = cobble_truth::HeightField::of_material(&scene.materials[material]);
    check_height_equation_field(scene, aov, object, field)
}

/// [`check_height_equation`] against a given mip-0 `field` (e.g. a
/// dynamic height texture read back from the GPU) instead of the
/// material's map; the mip chain is built from it as the GPU blits build it.
pub fn check_height_equation_field(
    scene: &Scene,
    aov: &Aov,
    object: usize,
    field: cobble_truth::HeightField,
) -> usize {
    let material = scene.objects[object].material;
    let chain = cobble_truth::MipChain::new(field);
    let p = &scene.materials[material].params;
    let ch = |n: &str| aov.channel(n).unwrap();
    let (eu, ev, pu, pv) = (ch("entry.u"), ch("entry.v"), ch("ppd.u"), ch("ppd.v"));
    let (hu, hv, hd) = (ch("hit.u"), ch("hit.v"), ch("hit.depth"));
    let (lod, cov, obj) = (ch("lod"), ch("coverage"), ch("object"));
    let mut checked = 0;
    let mut worst = 0.0f64; // largest residual / tolerance
    for k in 0..eu.len() {
        if cov[k] != 1.0 || obj[k] != (object + 1) as f32 || lod[k] >= p.lod_threshold {
            continue;
        }
        let (u0, v0, ppu, ppv, d) = (
            eu[k] as f64,
            ev[k] as f64,
            pu[k] as f64,
            pv[k] as f64,
            hd[k] as f64,
        );
        // AOV consistency: the hit lies on the ray from the entry point.
        assert!(
            (hu[k] as f64 - (u0 + ppu * d)).abs() < 1e-4,
            "pixel {k}: hit.u off the ray"
        );
        assert!(
            (hv[k] as f64 - (v0 + ppv * d)).abs() < 1e-4,
            "pixel {k}: hit.v off the ray"
        );
        let l = lod[k] as f64;
        let s = |t: f64| 1.0 - chain.sample(u0 + ppu * t, v0 + ppv * t, l);
        // The shader's sample count: n = mix(n_max, n_min, V.z), with V.z
        // recovered from |p| = depth_scale |V.xy| / V.z.
        let r = (ppu * ppu + ppv * ppv).sqrt() / p.depth_scale as f64;
        let vz = 1.0 / (1.0 + r * r).sqrt();
        let n = (p.n_max as f64 + (p.n_min as f64 - p.n_max as f64) * vz).clamp(1.0, 256.0);
        // f32 on the GPU can land on either side of an integer: the
        // bracket may come from n - 1, n or n + 1 samples.
        let mut bound: f64 = 0.0;
        let n0 = n.trunc();
        for (n, b) in [n0 - 1.0, n0, n0 + 1.0]
            .into_iter()
            .filter(|n| *n >= 1.0)
            .flat_map(|n| [(n, (d * n).floor() - 1.0), (n, (d * n).floor())])
        {
            let (d0, d1) = (b / n, (b + 1.0) / n);
            if d1 < d - 1e-6 || d0 > d + 1e-6 || d0 < -1e-9 {
                continue;
            }
            let (s0, s1) = (s(d0.max(0.0)), s(d1.min(1.0)));
            for i in 0..=64 {
                let t = d0 + (d1 - d0) * i as f64 / 64.0;
                let chord = s0 + (s1 - s0) * (t - d0) / (d1 - d0);
                bound = bound.max((chord - s(t)).abs());
            }
        }
        if d <= 1e-6 {
            bound = bound.max(s(0.0).max(0.0));
        }
        // The level itself: mipLodPrecisionBits (4 on lavapipe) and the
        // driver's fast log2 let the GPU's level differ from the AOV's by a
        // small amount; allow the change of s over ±0.1 levels at the hit.
        let lod_slack = if l > 0.0 {
            [l - 0.1, l + 0.1]
                .iter()
                .map(|ll| ((1.0 - chain.sample(u0 + ppu * d, v0 + ppv * d, *ll)) - s(d)).abs())
                .fold(0.0, f64::max)
        } else {
            0.0
        };
        let residual = (d - s(d)).abs();
        let tol = bound + lod_slack + 1.0 / 256.0 + 1e-4;
        worst = worst.max(residual / tol);
        assert!(
            residual <= tol,
            "pixel {k}: |d - (1 - H)| = {residual:.5} > {tol:.5} (d {d:.4}, n {n0}, lod {l}, p ({ppu}, {ppv}), uv0 ({u0}, {v0}))"
        );
        checked += 1;
    }
    eprintln!("checked {checked} pixels, largest residual/tolerance {worst:.3}");
    checked
}

/// Bit-exact comparison of colour, depth and every AOV channel.
pub fn assert_same_frame(a: &cobble::Frame, b: &cobble::Frame, what: &str) {
    assert!(a.rgba8 == b.rgba8, "{what}: colour differs");
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (da, db) = (a.depth.as_ref().unwrap(), b.depth.as_ref().unwrap());
    let differing = da
        .iter()
        .zip(db)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    assert_eq!(differing, 0, "{what}: depth differs at {differing} pixels");
    let (aa, ab) = (a.aov.as_ref().unwrap(), b.aov.as_ref().unwrap());
    for (k, (ca, cb)) in aa.channels.iter().zip(&ab.channels).enumerate() {
        assert!(
            bits(ca) == bits(cb),
            "{what}: AOV channel {} differs",
            cobble::aov::CHANNELS[k]
        );
    }
}

/// The default scene's sphere (an object to copy into larger scenes).
#[allow(dead_code)]
pub fn sidewalk_sphere(scene: &cobble::scene::Scene) -> cobble::scene::Object {
    scene
        .objects
        .iter()
        .find(|o| o.name == "sphere")
        .cloned()
        .expect("the default scene has a sphere")
}

/// Options of the memory-layout tests (packed, compressed): `method` at
/// 192², with AOVs and depth read back.
pub fn layout_options(method: cobble::Method) -> cobble::RenderOptions {
    cobble::RenderOptions {
        width: 192,
        height: 192,
        method,
        aov: true,
        read_depth: true,
        ..Default::default()
    }
}

/// `scene` prepared and rendered from its own view with `o`: the frame
/// and the prepared scene's texture bytes.
pub fn render_with_bytes(
    r: &mut cobble::Renderer,
    scene: &Scene,
    o: &cobble::RenderOptions,
) -> (cobble::Frame, u64) {
    let mut p = r.prepare(scene, o).unwrap();
    let f = r.render(&mut p, &cobble::View::of(scene), o).unwrap();
    (f, p.texture_bytes())
}

/// Mean and largest absolute difference of two frames' colours (0..255).
pub fn colour_difference(a: &cobble::Frame, b: &cobble::Frame) -> (f64, u8) {
    let diffs: Vec<u8> = a
        .rgba8
        .iter()
        .zip(&b.rgba8)
        .map(|(x, y)| x.abs_diff(*y))
        .collect();
    let mean = diffs.iter().map(|d| f64::from(*d)).sum::<f64>() / diffs.len() as f64;
    (mean, diffs.iter().copied().max().unwrap_or(0))
}

/// Texels of a `w × h` image with its full mip chain.
pub fn mip_texels(w: u32, h: u32) -> u64 {
    let levels = 32 - w.max(h).leading_zeros();
    (0..levels)
        .map(|l| (w >> l).max(1) as u64 * (h >> l).max(1) as u64)
        .sum()
}
