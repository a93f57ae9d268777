//! Material behaviour on lavapipe at test sizes, validation on: the AOV
//! contract against a CPU bilinear height field, mirrored frames, LOD fade
//! without popping, close-up smoothness, interpenetration and hard cases.

mod common;

use std::path::{Path, PathBuf};

use cobble::renderer::View;
use cobble::scene::{load_scene, parse_scene, Scene};
use cobble::{Aov, Frame, Method, RenderOptions, Renderer};
use cobble_truth::{HeightField, MipChain};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(p)
}

fn render_all(scene: &Scene, views: &[View], opts: &RenderOptions) -> Vec<Frame> {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let prepared = r.prepare(scene).unwrap();
    let frames = views
        .iter()
        .map(|v| r.render(&prepared, v, opts).unwrap())
        .collect();
    drop(prepared);
    drop(r);
    common::assert_clean(&d);
    frames
}

fn render_aov(scene: &Scene, w: u32, h: u32) -> Frame {
    let opts = RenderOptions {
        width: w,
        height: h,
        aov: true,
        ..Default::default()
    };
    render_all(scene, &[View::of(scene)], &opts).remove(0)
}

fn field_of(scene: &Scene, material: usize) -> HeightField {
    let m = &scene.materials[material].height;
    HeightField {
        width: m.width as usize,
        height: m.height as usize,
        data: (0..m.height)
            .flat_map(|j| (0..m.width).map(move |i| (i, j)))
            .map(|(i, j)| m.get(i, j) as f64)
            .collect(),
        wrap: true,
    }
}

/// Checks the height equation of DESIGN §3 for every covered pixel of
/// `object` shaded with the full effect (lod below the LOD threshold). The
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
fn check_height_equation(scene: &Scene, aov: &Aov, object: usize) -> usize {
    let material = scene.objects[object].material;
    let chain = MipChain::new(field_of(scene, material));
    let p = &scene.materials[material].params;
    let ch = |n: &str| aov.channel(n).unwrap();
    let (eu, ev, pu, pv) = (ch("entry.u"), ch("entry.v"), ch("ppd.u"), ch("ppd.v"));
    let (hu, hv, hd) = (ch("hit.u"), ch("hit.v"), ch("hit.depth"));
    let (lod, cov, obj) = (ch("lod"), ch("coverage"), ch("object"));
    let mut checked = 0;
    let mut worst = 0.0f64;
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
        worst = worst.max(residual - tol);
        assert!(
            residual <= tol,
            "pixel {k}: |d - (1 - H)| = {residual:.5} > {tol:.5} (d {d:.4}, n {n0}, lod {l}, p ({ppu}, {ppv}), uv0 ({u0}, {v0}))"
        );
        checked += 1;
    }
    eprintln!("checked {checked} pixels, worst margin {worst:.5}");
    checked
}

#[test]
fn aov_hits_satisfy_the_height_equation_default_scene() {
    let scene = Scene::sidewalk();
    let f = render_aov(&scene, 256, 256);
    let aov = f.aov.as_ref().unwrap();
    let floor = check_height_equation(&scene, aov, 0);
    let sphere = check_height_equation(&scene, aov, 1);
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
    let f = render_aov(&scene, 256, 256);
    let checked = check_height_equation(&scene, f.aov.as_ref().unwrap(), 0);
    assert!(checked > 20_000, "too few mip-0 pixels checked ({checked})");
}
