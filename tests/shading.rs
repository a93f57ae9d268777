//! Shading against an independent CPU model (`common/shade.rs`, f64, from
//! docs/lighting.md and docs/material.md), validation on: albedo (sRGB →
//! linear), the normal map (OpenGL and DirectX conventions), directional,
//! point and spot lights (the window `(1 − (d/range)⁴)² / max(d², 10⁻⁴)`
//! and the spot's smoothstep cone), Blinn–Phong specular, ambient,
//! exposure, the tone map and the sRGB encode, for 1, 3 and 16 lights.
//!
//! What the model cannot reproduce exactly is taken out of the picture:
//! self-shadows off (material `shadows = false`) and shadow maps off
//! (`RenderOptions::shadow_maps = false`), so every visibility is 1; the
//! maps are 32² over the whole plane, magnified (each texel 1.7 pixels
//! wide or more: the `lod` AOV is asserted ≤ −0.5 at every covered
//! pixel, measured ≤ −0.76), so bilinear sampling of mip 0 is the right
//! model; and the hit UV and depth come from the AOVs, so the ray cast is
//! not what is tested here. The world hit and the frame are derived from
//! the mesh and camera (see `common/shade.rs`); the AOV's tangent-space
//! direction toward the first light is compared with the model's to check
//! that derivation.
//!
//! Tolerance, 8-bit frames: the p99 of the largest channel difference per
//! covered pixel is at most 2/255. The model is exact in f64; the shader
//! runs in f32 (relative error ~10⁻⁶, invisible at 8 bits), but the driver
//! reads textures less exactly: lavapipe decodes sRGB texels with an
//! approximation of the curve (0.34 % high at 128) and filters UNORM8
//! normals in 8-bit fixed point (the filtered normal off by up to about
//! one 8-bit step, 0.008 in n·L, measured; see `common/shade.rs`), which
//! the Blinn–Phong lobe multiplies by its exponent (16 here). The sRGB
//! decode error is a third of a step or less after the encode, the normal
//! noise a step or so in highlights, and a value near a rounding boundary
//! lands one step off anyway: 1/255 is common, 2/255 is the bound, and
//! 3/255 occurs at a few highlight pixels (so the p99, not the maximum, is
//! bounded; the test prints both and the histogram). A wrong formula moves
//! a large part of the image by more. The tone map's shoulder has a second,
//! finer check (`check_ldr`: the mean signed difference where the exposed
//! value lies in [0.9, 1.2]), since a knee moved by 0.05 changes single
//! pixels by only about two steps. HDR frames: a per-pixel budget, see
//! `hdr_matches_the_model_before_the_tone_map`.

use crate::common;
#[path = "common/shade.rs"]
mod shade;

use cobble::scene::mesh::{Mesh, Shape};
use cobble::scene::{
    HeightMap, Light, LightKind, Material, MaterialParams, NormalConvention, Object, Rgba8Image,
    Scene,
};
use cobble::{Frame, RenderOptions, Renderer, View};
use glam::{DVec3, Mat4, Vec3};
use shade::{PixelInput, Plane};

const SIZE: u32 = 128;
/// Texels per side of every map (height, normal, albedo: one size, so the
/// `lod` AOV, in height-map levels, is the level of all three).
const TEX: u32 = 32;
const PLANE: Plane = Plane {
    size: 2.0,
    tiling: 1.0,
};

fn tau(x: f64) -> f64 {
    x * std::f64::consts::TAU
}

/// Smooth periodic maps (one period over the texture, so repeat addressing
/// has no seam): a gentle height, a normal map tilting up to ~24° in both
/// tangent axes, and an sRGB albedo; neighbouring texels differ by at most
/// ~12/255.
fn material(convention: NormalConvention) -> Material {
    let n = TEX as usize;
    let s = |i: usize| (i as f64 + 0.5) / TEX as f64;
    let mut height = Vec::with_capacity(n * n);
    let mut normal = Vec::with_capacity(4 * n * n);
    let mut albedo = Vec::with_capacity(4 * n * n);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (s(i), s(j));
            let h = 0.6 + 0.4 * (0.5 + 0.5 * tau(x).sin() * tau(y).cos());
            height.push((h * 255.0).round() as u8);
            let t = DVec3::new(
                0.45 * tau(x + 0.15).sin(),
                0.45 * tau(y + 0.1).sin() * tau(x).cos().abs().max(0.4),
                1.0,
            )
            .normalize();
            for c in [t.x, t.y, t.z] {
                normal.push(((c * 0.5 + 0.5) * 255.0).round() as u8);
            }
            normal.push(255);
            for c in [
                70.0 + 120.0 * (0.5 + 0.5 * tau(x).sin()),
                90.0 + 100.0 * (0.5 + 0.5 * tau(y).cos()),
                110.0 + 90.0 * (0.5 + 0.5 * tau(x + y).sin()),
            ] {
                albedo.push(c.round() as u8);
            }
            albedo.push(255);
        }
    }
    let image = |data| Rgba8Image {
        width: TEX,
        height: TEX,
        data,
    };
    Material {
        name: "shade".into(),
        height: HeightMap {
            width: TEX,
            height: TEX,
            data: cobble::scene::images::HeightData::U8(height),
        },
        normal: Some(image(normal)),
        albedo: Some(image(albedo)),
        params: MaterialParams {
            depth_scale: 0.03,
            shadows: false,
            normal_convention: convention,
            specular: 0.4,
            specular_power: 16.0,
            ..MaterialParams::default()
        },
        dynamic: None,
        surface: None,
        emissive_map: None,
        sources: Default::default(),
        uv_maps: Default::default(),
    }
}

/// The plane (side 2, tiling 1) seen at 45° from 2.3 units, lit by `lights`.
fn scene(lights: Vec<Light>, exposure: f32, convention: NormalConvention) -> Scene {
    let mut s = Scene::plane();
    s.lights = lights;
    s.ambient = 0.1;
    s.exposure = exposure;
    s.materials = vec![material(convention)];
    s.objects = vec![Object {
        name: "plane".into(),
        mesh: Mesh::shape(
            Shape::Plane {
                size: PLANE.size as f32,
            },
            PLANE.tiling as f32,
        )
        .into(),
        material: 0,
        transform: Mat4::IDENTITY,
        uv_max: PLANE.tiling as f32,
        motion: None,
        skin: None,
    }];
    s.validate().expect("test scene is valid");
    s
}

fn spot(position: Vec3, target: Vec3, inner: f32, outer: f32, range: f32) -> Light {
    Light {
        kind: LightKind::Spot,
        direction: (target - position).normalize(),
        inner_deg: inner,
        outer_deg: outer,
        ..Light::point(position, range, Vec3::ONE, 1.0)
    }
}

/// One sun whose mirror direction points at the camera (a highlight in
/// the middle), exposed so that much of the plane lies above the knee.
fn one_light() -> Scene {
    let sun = Light::directional(
        Vec3::new(0.15, 0.75, -0.66).normalize(),
        Vec3::new(1.0, 0.95, 0.85),
        1.1,
    );
    scene(vec![sun], 1.8, NormalConvention::Gl)
}

/// A point light (first, so the AOV's light direction checks the displaced
/// hit), a spot whose cone edge crosses the plane, and a dim sun; a
/// DirectX normal map.
fn three_lights() -> Scene {
    let lights = vec![
        Light::point(
            Vec3::new(0.45, 0.55, 0.25),
            1.6,
            Vec3::new(1.0, 0.8, 0.6),
            0.7,
        ),
        Light {
            color: Vec3::new(0.7, 0.85, 1.0),
            intensity: 2.2,
            ..spot(
                Vec3::new(-0.5, 1.2, -0.2),
                Vec3::new(-0.2, 0.0, 0.15),
                15.0,
                30.0,
                4.0,
            )
        },
        Light::directional(
            Vec3::new(0.5, 0.6, -0.4).normalize(),
            Vec3::new(1.0, 1.0, 0.9),
            0.35,
        ),
    ];
    scene(lights, 1.2, NormalConvention::Dx)
}

/// Sixteen lights: six point (the first is light 0), five spot and five
/// directional, spread around the plane in varied colours.
fn sixteen_lights() -> Scene {
    let lights = (0..16)
        .map(|k| {
            let a = k as f32 * 2.4;
            let color = Vec3::new(
                0.6 + 0.4 * (k as f32).sin(),
                0.6 + 0.4 * (k as f32 + 2.0).sin(),
                0.6 + 0.4 * (k as f32 + 4.0).sin(),
            );
            let light = match k % 3 {
                0 => Light::point(
                    Vec3::new(0.8 * a.cos(), 0.25 + 0.1 * (k % 4) as f32, 0.8 * a.sin()),
                    1.2 + 0.1 * k as f32,
                    Vec3::ONE,
                    0.12,
                ),
                1 => Light {
                    intensity: 0.4,
                    ..spot(
                        Vec3::new(0.6 * a.cos(), 0.9, 0.6 * a.sin()),
                        Vec3::new(0.3 * (a + 1.0).cos(), 0.0, 0.3 * (a + 1.0).sin()),
                        10.0 + k as f32,
                        25.0 + k as f32,
                        3.0,
                    )
                },
                _ => Light::directional(
                    Vec3::new(0.6 * a.cos(), 0.8, 0.6 * a.sin()).normalize(),
                    Vec3::ONE,
                    0.09,
                ),
            };
            Light { color, ..light }
        })
        .collect();
    scene(lights, 1.0, NormalConvention::Gl)
}

fn options(hdr: bool) -> RenderOptions {
    RenderOptions {
        width: SIZE,
        height: SIZE,
        aov: true,
        hdr,
        shadow_maps: false,
        ..Default::default()
    }
}

fn render(r: &mut Renderer, s: &Scene, opts: &RenderOptions) -> Frame {
    let mut p = r.prepare(s, opts).expect("prepare");
    r.render(&mut p, &View::of(s), opts).expect("render")
}

/// A covered pixel: its index and what the model predicts for it.
struct Covered {
    k: usize,
    model: shade::Shaded,
}

/// The model at every covered pixel of `f`, after checking that the pixel
/// is magnified (mip 0) and that the model's direction toward the first
/// light agrees with the AOV's (the displaced hit and the frame derived
/// right, to 2·10⁻³: f32 arithmetic on the GPU, f64 here).
fn model_pixels(name: &str, s: &Scene, f: &Frame) -> Vec<Covered> {
    let aov = f.aov.as_ref().expect("AOVs requested");
    let ch = |n: &str| aov.channel(n).expect("AOV channel");
    let (eu, ev, hu, hv, hd) = (
        ch("entry.u"),
        ch("entry.v"),
        ch("hit.u"),
        ch("hit.v"),
        ch("hit.depth"),
    );
    let (lod, obj) = (ch("lod"), ch("object"));
    let (lx, ly, lz) = (ch("light.x"), ch("light.y"), ch("light.z"));
    let mut out = Vec::new();
    let (mut worst_l, mut worst_lod) = (0.0f64, f32::MIN);
    for k in 0..obj.len() {
        if obj[k] != 1.0 {
            continue;
        }
        worst_lod = worst_lod.max(lod[k]);
        let model = shade::shade(
            s,
            PLANE,
            PixelInput {
                entry: (eu[k] as f64, ev[k] as f64),
                hit: (hu[k] as f64, hv[k] as f64),
                depth: hd[k] as f64,
            },
        );
        let l = DVec3::new(lx[k] as f64, ly[k] as f64, lz[k] as f64);
        worst_l = worst_l.max((l - model.l0).abs().max_element());
        out.push(Covered { k, model });
    }
    eprintln!(
        "{name}: {} covered px, largest lod {worst_lod:.2}, light-0 direction vs AOV {worst_l:.2e}",
        out.len()
    );
    assert!(
        out.len() > 8000,
        "{name}: the plane covers {} px, expected most of the frame",
        out.len()
    );
    assert!(
        worst_lod <= -0.5,
        "{name}: a covered pixel has lod {worst_lod} > -0.5: not magnified, mip 0 is not the model"
    );
    assert!(
        worst_l <= 2e-3,
        "{name}: the model's tangent-space direction toward light 0 differs from the AOV's by \
         {worst_l:.2e} (> 2e-3): the displaced hit or the frame is derived wrong"
    );
    out
}

/// The tone map's most sensitive band of exposed values: a knee moved by
/// 0.05 changes the 8-bit result here by 1.4–2.2 steps (0.7 at 0.85), too
/// little for the p99 bound alone to see reliably.
const SHOULDER: (f64, f64) = (0.9, 1.2);

/// Renders `s` to sRGB RGBA8 and compares every covered pixel with the
/// model: p99 of the largest channel difference ≤ 2/255 (module header).
/// And, where at least `shoulder_min` channels have exposed values in
/// [`SHOULDER`], their mean signed difference is within ±0.6/255: the
/// driver's errors there are a fraction of a step and of either sign
/// (the sRGB-decode approximation, 0.34 % high, moves these values by
/// about 0.15/255; normal noise averages out), while a tone map off by a
/// knee shift of 0.05 biases them all by 1.4–2.2 steps.
fn check_ldr(name: &str, s: &Scene, shoulder_min: usize) {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let f = render(&mut r, s, &options(false));
    let pixels = model_pixels(name, s, &f);
    let mut diffs: Vec<u8> = Vec::with_capacity(pixels.len());
    let mut worst = (0u8, 0usize, [0u8; 3], [0u8; 3]);
    let mut above_knee = 0usize;
    let (mut shoulder_n, mut shoulder_sum) = (0usize, 0i64);
    for p in &pixels {
        let got = &f.rgba8[4 * p.k..4 * p.k + 3];
        for (c, g) in got.iter().enumerate() {
            if (SHOULDER.0..=SHOULDER.1).contains(&p.model.hdr[c]) {
                shoulder_n += 1;
                shoulder_sum += *g as i64 - p.model.rgb8[c] as i64;
            }
        }
        let e = (0..3)
            .map(|c| got[c].abs_diff(p.model.rgb8[c]))
            .max()
            .unwrap();
        if e > worst.0 {
            worst = (e, p.k, [got[0], got[1], got[2]], p.model.rgb8);
        }
        above_knee += (p.model.hdr.max_element() > shade::KNEE) as usize;
        diffs.push(e);
    }
    let mut sorted = diffs.clone();
    sorted.sort_unstable();
    let p99 = sorted[(sorted.len() * 99) / 100];
    let hist: Vec<usize> = (0..=3)
        .map(|e| diffs.iter().filter(|&&x| x.min(3) == e).count())
        .collect();
    eprintln!(
        "{name}: p99 {p99}/255, max {}/255 at px {} (got {:?}, model {:?}); pixels off by 0, 1, 2, \
         3+: {hist:?}; {above_knee} px above the knee",
        worst.0, worst.1, worst.2, worst.3
    );
    let bias = shoulder_sum as f64 / shoulder_n.max(1) as f64;
    eprintln!(
        "{name}: {shoulder_n} channels with exposed values in {SHOULDER:?}, mean signed \
         difference {bias:+.3}/255"
    );
    assert!(
        shoulder_n >= shoulder_min,
        "{name}: only {shoulder_n} channels in the tone map's shoulder {SHOULDER:?}, expected \
         at least {shoulder_min}"
    );
    // Both claims are checked and every failed one is named.
    let mut failed = Vec::new();
    if p99 > 2 {
        failed.push(format!(
            "rendered colour differs from the CPU shading model: p99 {p99}/255 > 2/255 (max \
             {}/255 at px {}: got {:?}, model {:?})",
            worst.0, worst.1, worst.2, worst.3
        ));
    }
    if shoulder_min > 0 && bias.abs() > 0.6 {
        failed.push(format!(
            "colours in the tone map's shoulder (exposed values in {SHOULDER:?}) differ from \
             the model by {bias:+.3}/255 on average (bound ±0.6)"
        ));
    }
    assert!(failed.is_empty(), "{name}: {}", failed.join("; "));
    common::assert_clean(&d);
}

#[test]
fn one_light_matches_the_model() {
    check_ldr("1 light", &one_light(), 2000);
}

#[test]
fn three_lights_match_the_model() {
    check_ldr("3 lights", &three_lights(), 1000);
}

#[test]
fn sixteen_lights_match_the_model() {
    // Below the knee almost everywhere: its shoulder is not checked here.
    check_ldr("16 lights", &sixteen_lights(), 0);
}

/// One light and an emissive material (a warm glow added before
/// exposure, docs/material.md): the 8-bit frame and HDR radiance follow
/// the model with its emitted term.
fn emissive() -> Scene {
    let mut s = one_light();
    s.materials[0].params.emissive = [0.3, 0.12, 0.02];
    s
}

/// The emissive material with an emission map (sRGB, smooth and
/// periodic): the emitted term is the factor times the filtered map.
fn emission_mapped() -> Scene {
    let mut s = emissive();
    s.materials[0].params.emissive = [0.6, 0.5, 0.3];
    s.materials[0].emissive_map = Some(periodic_map(|x, y| {
        [
            (40.0 + 200.0 * (0.5 + 0.5 * tau(y).sin())) / 255.0,
            (30.0 + 150.0 * (0.5 + 0.5 * tau(x).cos())) / 255.0,
            (20.0 + 100.0 * (0.5 + 0.5 * tau(x - y).sin())) / 255.0,
        ]
    }));
    s
}

/// A `TEX × TEX` RGBA8 map of `f(u, v)` (channels in [0, 1]) at texel
/// centres, alpha 1.
fn periodic_map(f: impl Fn(f64, f64) -> [f64; 3]) -> Rgba8Image {
    let n = TEX as usize;
    let t = |i: usize| (i as f64 + 0.5) / TEX as f64;
    let mut data = Vec::with_capacity(4 * n * n);
    for j in 0..n {
        for i in 0..n {
            for c in f(t(i), t(j)) {
                data.push((c * 255.0).round() as u8);
            }
            data.push(255);
        }
    }
    Rgba8Image {
        width: TEX,
        height: TEX,
        data,
    }
}

#[test]
fn an_emissive_material_matches_the_model() {
    check_ldr("emissive", &emissive(), 0);
    check_ldr("emission map", &emission_mapped(), 0);
}

/// Colour maps with mappings of their own (a glTF texture's
/// `KHR_texture_transform` that differs from the height map's: docs/gltf.md):
/// the albedo turned and scaled, the surface map shifted and squeezed,
/// the emission map shifted; the model reads each map through its mapping.
#[test]
fn colour_maps_with_their_own_mappings_match_the_model() {
    let (sn, cs) = 0.5f32.sin_cos();
    let turned = [0.9 * cs, 0.9 * sn, -0.9 * sn, 0.9 * cs, 0.31, -0.17];
    let mut s = emission_mapped();
    s.materials[0].uv_maps = cobble::scene::UvMaps {
        albedo: Some(turned),
        emissive: Some([1.0, 0.0, 0.0, 1.0, 0.37, 0.11]),
        ..Default::default()
    };
    check_ldr("albedo and emission mapped", &s, 0);
    // The normal map turned by 0.6 rad, squeezed and shifted: its normals
    // are turned back into the height map's frame.
    let (sn, cs) = 0.6f32.sin_cos();
    let mut s = one_light();
    s.materials[0].uv_maps = cobble::scene::UvMaps {
        normal: Some([0.8 * cs, 0.7 * sn, -0.8 * sn, 0.7 * cs, 0.2, 0.45]),
        ..Default::default()
    };
    check_ldr("normal map mapped", &s, 0);
    let mut s = with_surface(metallic_roughness(three_lights(), 1.0, 0.9));
    s.materials[0].uv_maps = cobble::scene::UvMaps {
        surface: Some([0.75, 0.0, 0.1, 0.8, 0.5, 0.25]),
        ..Default::default()
    };
    check_ldr("surface mapped", &s, 0);
}

/// glTF's metallic-roughness BRDF (docs/lighting.md, "Shading models"):
/// a dielectric and a half-metal under one sun, and a rough metal under
/// the three lights, follow the model's GGX, Smith and Schlick terms.
fn metallic_roughness(mut s: Scene, metallic: f32, roughness: f32) -> Scene {
    let p = &mut s.materials[0].params;
    p.brdf = cobble::scene::Brdf::MetallicRoughness;
    p.metallic = metallic;
    p.roughness = roughness;
    s
}

/// A smooth periodic surface map over `s`'s material: occlusion 0.3–1
/// (red), roughness 0.6–1 (green), metalness 0–1 (blue), with occlusion
/// strength 0.8.
fn with_surface(mut s: Scene) -> Scene {
    let m = &mut s.materials[0];
    m.surface = Some(periodic_map(|x, y| {
        [
            0.3 + 0.7 * (0.5 + 0.5 * tau(x).cos()),
            0.6 + 0.4 * (0.5 + 0.5 * tau(y).sin()),
            0.5 + 0.5 * tau(x + y).sin(),
        ]
    }));
    m.params.occlusion_strength = 0.8;
    s
}

#[test]
fn the_metallic_roughness_brdf_matches_the_model() {
    check_ldr(
        "dielectric r 0.5",
        &metallic_roughness(one_light(), 0.0, 0.5),
        0,
    );
    check_ldr(
        "metal 0.6 r 0.7",
        &metallic_roughness(one_light(), 0.6, 0.7),
        0,
    );
    check_ldr(
        "metal r 0.8, 3 lights",
        &metallic_roughness(three_lights(), 1.0, 0.8),
        0,
    );
    check_ldr(
        "surface map, 3 lights",
        &with_surface(metallic_roughness(three_lights(), 1.0, 0.9)),
        0,
    );
}

/// `RenderOptions::hdr`: `Frame::hdr` holds the exposed linear radiance
/// before the tone map. Every covered pixel's channels agree with the
/// model within the model's per-pixel budget for the driver's texture
/// precision (`shade::Shaded::hdr_tol`: 0.6 % of the albedo-weighted
/// diffuse term plus a normal off by 10⁻² (about one 8-bit step) carried through both terms),
/// for the scenes above (the metallic-roughness ones with sharper lobes
/// than the 8-bit check allows: a normal one step off moves a highlight of
/// roughness 0.4 by several 8-bit steps, which the budget's derivative of
/// the BRDF carries); the test prints the error as a fraction of
/// the value and of the budget.
#[test]
fn hdr_matches_the_model_before_the_tone_map() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    for (name, s) in [
        ("1 light", one_light()),
        ("3 lights", three_lights()),
        ("16 lights", sixteen_lights()),
        ("emissive", emissive()),
        ("emission map", emission_mapped()),
        (
            "metallic-roughness, metal 0.6 r 0.4",
            metallic_roughness(one_light(), 0.6, 0.4),
        ),
        (
            "metallic-roughness, 3 lights",
            metallic_roughness(three_lights(), 0.3, 0.35),
        ),
        (
            "metallic-roughness, surface map",
            with_surface(metallic_roughness(one_light(), 1.0, 0.7)),
        ),
    ] {
        let f = render(&mut r, &s, &options(true));
        let hdr = f.hdr.as_ref().expect("HDR frame requested");
        let pixels = model_pixels(name, &s, &f);
        let (mut rel, mut budget) = (Vec::new(), Vec::new());
        let mut worst = (0.0f64, 0usize, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        for p in &pixels {
            let got = DVec3::new(
                hdr[4 * p.k] as f64,
                hdr[4 * p.k + 1] as f64,
                hdr[4 * p.k + 2] as f64,
            );
            let err = (got - p.model.hdr).abs();
            rel.push((err / p.model.hdr.max(DVec3::splat(1e-3))).max_element());
            let b = (err / p.model.hdr_tol).max_element();
            if b > worst.0 {
                worst = (b, p.k, got, p.model.hdr, p.model.hdr_tol);
            }
            budget.push(b);
        }
        rel.sort_by(f64::total_cmp);
        budget.sort_by(f64::total_cmp);
        let q = |v: &[f64], f: f64| v[((v.len() - 1) as f64 * f) as usize];
        eprintln!(
            "{name} (HDR): error / value p50 {:.1e}, p99 {:.1e}, max {:.1e}; error / budget p50 \
             {:.2}, p99 {:.2}, max {:.2} at px {} (got {:.5}, model {:.5} ± {:.5})",
            q(&rel, 0.5),
            q(&rel, 0.99),
            q(&rel, 1.0),
            q(&budget, 0.5),
            q(&budget, 0.99),
            worst.0,
            worst.1,
            worst.2,
            worst.3,
            worst.4
        );
        assert!(
            worst.0 <= 1.0,
            "{name}: HDR radiance differs from the model before the tone map by {:.2} times its \
             budget at px {} (got {:.5}, model {:.5} ± {:.5})",
            worst.0,
            worst.1,
            worst.2,
            worst.3,
            worst.4
        );
    }
    common::assert_clean(&d);
}
