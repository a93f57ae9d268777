//! The exact reference against closed forms and properties.

use std::time::{Duration, Instant};

use cobble_scene::{Addressing, Wrap};
use cobble_truth::metrics::{compare, evaluate, exact, PixelSample, Stats};
use cobble_truth::HeightField;
use proptest::prelude::*;

fn field(w: usize, h: usize, wrap: bool, f: impl Fn(usize, usize) -> f64) -> HeightField {
    HeightField {
        width: w,
        height: h,
        data: (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| f(i, j))
            .collect(),
        addressing: if wrap {
            Addressing::REPEAT
        } else {
            Addressing::CLAMP
        },
    }
}

fn residual(f: &HeightField, uv0: [f64; 2], p: [f64; 2], t: f64) -> f64 {
    t - (1.0 - f.bilinear(uv0[0] + p[0] * t, uv0[1] + p[1] * t))
}

#[test]
fn constant_height() {
    let f = field(8, 8, true, |_, _| 0.3);
    for p in [[0.0, 0.0], [0.5, -0.2], [-30.0, 12.0]] {
        assert!((f.intersect([0.4, 0.7], p) - 0.7).abs() < 1e-12);
    }
    let top = field(4, 4, true, |_, _| 1.0);
    assert_eq!(
        top.intersect([0.1, 0.1], [3.0, 0.0]),
        0.0,
        "ray starting on the surface"
    );
}

#[test]
fn tilted_plane_closed_form() {
    // h = c + s·u exactly at texel centres (clamp; the ray stays inside).
    let n = 16;
    let (c, s) = (0.2, 0.5);
    let f = field(n, n, false, |i, _| c + s * (i as f64 + 0.5) / n as f64);
    let (u0, pu) = (0.6, -0.25);
    let expect = (1.0 - c - s * u0) / (1.0 + s * pu);
    let t = f.intersect([u0, 0.5], [pu, 0.05]);
    assert!((t - expect).abs() < 1e-12, "{t} vs {expect}");
}

#[test]
fn single_raised_texel() {
    let n = 8;
    let f = field(n, n, false, |i, j| if i == 3 && j == 3 { 1.0 } else { 0.0 });
    let c = 3.5 / n as f64;
    assert_eq!(
        f.intersect([c, c], [0.0, 0.0]),
        0.0,
        "vertical ray on the spike's centre"
    );
    // Vertical ray a quarter texel off: H = 0.75 (bilinear weight).
    let t = f.intersect([c + 0.25 / n as f64, c], [0.0, 0.0]);
    assert!((t - 0.25).abs() < 1e-12);
    // A grazing ray passing right over the spike's centre hits its slope.
    let t = f.intersect([c + 2.0 / n as f64, c], [-4.0 / n as f64, 0.0]);
    assert!(residual(&f, [c + 2.0 / n as f64, c], [-4.0 / n as f64, 0.0], t).abs() < 1e-12);
    assert!(t > 0.25 && t < 0.75, "{t}");
}

#[test]
fn step_closed_form() {
    // Left half 1, right half 0; the bilinear ramp between the centres of
    // texels n/2-1 and n/2: H = 1 - x, x the local coordinate.
    let n = 8;
    let f = field(n, 1, false, |i, _| if i < n / 2 { 1.0 } else { 0.0 });
    let x_left = (n as f64 / 2.0 - 0.5) / n as f64; // centre of texel 3 (H = 1)
                                                    // Enter in the flat right part, travel left; within the ramp
                                                    // t = 1 - H = x(t) = (u(t) - x_left)·n.
    let (u0, pu) = (0.75, -0.5);
    let expect = (u0 - x_left) * n as f64 / (1.0 - pu * n as f64);
    let t = f.intersect([u0, 0.5], [pu, 0.0]);
    assert!((t - expect).abs() < 1e-12, "{t} vs {expect}");
}

#[test]
fn grazing_edge_and_corner_rays() {
    let f = field(16, 16, true, |i, j| ((i * 7 + j * 3) % 5) as f64 / 4.0);
    let ds = 0.05f64;
    let tan = (89.9f64).to_radians().tan();
    for (uv0, p) in [
        ([0.3, 0.6], [ds * tan, 0.0]),          // 89.9°
        ([3.5 / 16.0, 0.1], [0.0, 0.9]),        // along texel centres (cell edge)
        ([2.5 / 16.0, 2.5 / 16.0], [0.7, 0.7]), // through cell corners
        ([0.2, 0.2], [-ds * tan * 0.6, ds * tan * 0.8]),
    ] {
        let t = f.intersect(uv0, p);
        assert!((0.0..=1.0).contains(&t));
        if t > 0.0 {
            assert!(
                residual(&f, uv0, p, t).abs() < 1e-9,
                "{uv0:?} {p:?}: residual"
            );
        }
        // No earlier crossing on a dense sampling of the ray.
        for k in 0..20_000 {
            let s = t * k as f64 / 20_000.0;
            assert!(
                residual(&f, uv0, p, s) < 1e-9,
                "{uv0:?} {p:?}: earlier crossing at {s}"
            );
        }
    }
}

#[test]
fn hard_shadows() {
    let flat = field(8, 8, true, |_, _| 0.5);
    assert!(flat.visible([0.5, 0.5], 0.5, [0.6, 0.0, 0.8], 0.1));
    assert!(
        !flat.visible([0.5, 0.5], 0.5, [1.0, 0.0, 0.0], 0.1),
        "light on the horizon"
    );
    // A wall of height 1 at texels 5.. ; receiver at the floor (h = 0) at u = 0.35.
    let wall = field(
        16,
        1,
        true,
        |i, _| if (8..12).contains(&i) { 1.0 } else { 0.0 },
    );
    let l_toward = [0.97f64, 0.0, 0.243];
    let l_away = [-0.97f64, 0.0, 0.243];
    assert!(
        !wall.visible([0.35, 0.5], 1.0, l_toward, 0.1),
        "wall blocks"
    );
    assert!(
        wall.visible([0.35, 0.5], 1.0, l_away, 0.1),
        "nothing behind"
    );
    // A high sun clears the wall: the ray leaves the relief first.
    assert!(wall.visible([0.35, 0.5], 1.0, [0.05, 0.0, 0.9987], 0.1));
}

#[test]
fn metrics_of_the_exact_answer_are_zero() {
    let f = field(8, 8, true, |i, j| ((i + 2 * j) % 4) as f64 / 3.0);
    let mut px = Vec::new();
    for k in 0..50 {
        let uv0 = [k as f64 / 50.0, 0.3];
        let p = [0.2, -0.1];
        let t = f.intersect(uv0, p);
        let hit = [uv0[0] + p[0] * t, uv0[1] + p[1] * t];
        let v = if f.visible(hit, t, [0.0, 0.6, 0.8], 0.05) {
            1.0
        } else {
            0.0
        };
        px.push(PixelSample {
            entry: uv0,
            ppd: p,
            hit,
            depth: t,
            visibility: v,
            light: [0.0, 0.6, 0.8],
        });
    }
    let r = evaluate(&f, 0.05, &px);
    assert_eq!(r.pixels, 50);
    assert_eq!(r.texel, Stats::default());
    assert_eq!(r.wrong_layer, 0.0);
    assert_eq!(r.visibility.max, 0.0);
}

fn pixel(entry: [f64; 2], ppd: [f64; 2], light: [f64; 3]) -> PixelSample {
    PixelSample {
        entry,
        ppd,
        hit: entry,
        depth: 0.5,
        visibility: 1.0,
        light,
    }
}

/// Non-finite and absurd rays finish at once, without a panic, and are
/// counted as skipped rather than answered; a valid pixel beside them is
/// still compared.
#[test]
fn absurd_rays_are_skipped() {
    let f = field(8, 8, true, |i, j| ((i * 3 + j) % 5) as f64 / 5.0);
    let light = [0.0, 0.6, 0.8];
    let bad = [
        pixel([f64::NAN, 0.5], [0.1, 0.0], light),
        pixel([0.5, 0.5], [f64::NAN, 0.0], light),
        pixel([0.5, 0.5], [1e30, 0.0], light),
        pixel([0.5, 0.5], [1e12, 0.0], light),
        pixel([0.5, 0.5], [0.0, -1e12], light),
        pixel([0.5, f64::INFINITY], [0.1, 0.0], light),
        pixel([1e30, 0.5], [0.1, 0.0], light),
        pixel([0.5, 0.5], [0.1, 0.0], [f64::NAN, 0.0, 0.8]),
    ];
    for px in &bad {
        let start = Instant::now();
        assert!(exact(&f, 0.05, px).is_none(), "{px:?} answered");
        assert!(f.intersect_checked(px.entry, px.ppd).is_none() || px.light[0].is_nan());
        assert!(start.elapsed() < Duration::from_secs(10), "{px:?} slow");
    }
    let mut all = bad.to_vec();
    all.push(pixel([0.5, 0.5], [0.1, 0.0], light));
    let start = Instant::now();
    let r = evaluate(&f, 0.05, &all);
    assert!(start.elapsed() < Duration::from_secs(10));
    assert_eq!((r.pixels, r.skipped), (1, bad.len()));
    assert!(r.texel.max.is_finite() && r.depth.max.is_finite());
    let answers: Vec<_> = all.iter().map(|p| exact(&f, 0.05, p)).collect();
    let c = compare(&f, &all, &answers);
    assert_eq!((c.pixels, c.skipped), (1, bad.len()));
}

/// Light rays likewise; the last two walk the whole cell budget (a light
/// ray is walked until blocked, however long) and still end quickly.
#[test]
fn absurd_light_rays_are_skipped() {
    let f = field(8, 8, true, |i, _| (i % 2) as f64);
    let up = [0.0, 0.6, 0.8];
    for (uv, d, l) in [
        ([0.5, 0.5], 0.5, [f64::NAN, 0.0, 0.5]),
        ([0.5, 0.5], 0.5, [0.6, 0.0, f64::NAN]),
        ([0.5, f64::NAN], 0.5, up),
        ([0.5, 0.5], f64::NAN, up),
        ([0.5, 0.5], 0.5, [1e30, 0.0, 0.5]),
        ([0.5, 0.5], 0.5, [1.0, 0.0, 1e-300]),
    ] {
        let start = Instant::now();
        assert_eq!(f.visible_checked(uv, d, l, 0.05), None, "{uv:?} {d} {l:?}");
        assert!(start.elapsed() < Duration::from_secs(10), "{l:?} slow");
    }
}

/// Errors of the method itself that are not finite still count as +inf.
#[test]
fn stats_count_nan_as_infinite() {
    let s = Stats::of(vec![1.0, f64::NAN, 0.5]);
    assert_eq!((s.p50, s.max), (1.0, f64::INFINITY));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The root satisfies the equation to 1e-9 and dense sampling finds no
    /// earlier crossing, for random fields, entries and offsets up to 89.7°
    /// at depth scale 0.05.
    #[test]
    fn root_is_exact_and_first(
        data in proptest::collection::vec(0.0f64..=1.0, 64),
        u0 in 0.0f64..1.0, v0 in 0.0f64..1.0,
        ang in 0.0f64..std::f64::consts::TAU, theta in 0.0f64..89.7,
        modes in (0usize..3, 0usize..3),
    ) {
        // Every addressing per axis: repeat, clamp, mirror.
        let wraps = [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror];
        let addressing = Addressing { u: wraps[modes.0], v: wraps[modes.1] };
        let f = HeightField { width: 8, height: 8, data, addressing };
        let r = 0.05 * theta.to_radians().tan();
        let p = [r * ang.cos(), r * ang.sin()];
        let t = f.intersect([u0, v0], p);
        prop_assert!((0.0..=1.0).contains(&t));
        let res = residual(&f, [u0, v0], p, t);
        if t > 0.0 {
            prop_assert!(res.abs() < 1e-9, "residual {}", res);
        } else {
            prop_assert!(res >= -1e-12);
        }
        for k in 0..4000 {
            let s = t * k as f64 / 4000.0;
            prop_assert!(residual(&f, [u0, v0], p, s) < 1e-9, "earlier crossing at {} (hit {})", s, t);
        }
    }
}

/// Samples are read from an AOV by the contract's channel names.
#[test]
fn samples_read_the_aov_contract() {
    use cobble_scene::aov::{self, Aov, CHANNELS};
    use cobble_truth::metrics::{samples, AovView};
    // Two pixels: the first is object 1 with a parallax material.
    let mut a = Aov {
        width: 2,
        height: 1,
        channels: vec![vec![0.0; 2]; CHANNELS.len()],
    };
    let mut set = |name: &str, v: [f32; 2]| {
        let k = CHANNELS.iter().position(|c| *c == name).unwrap();
        a.channels[k] = v.to_vec();
    };
    set(aov::COVERAGE, [1.0, 1.0]);
    set(aov::OBJECT, [1.0, 2.0]);
    set(aov::ENTRY_U, [0.25, 0.0]);
    set(aov::PPD_V, [-0.5, 0.0]);
    set(aov::HIT_DEPTH, [0.75, 0.0]);
    set(aov::LIGHT_Z, [1.0, 0.0]);
    let s = samples(&a, 1.0, 3.0);
    assert_eq!(s.len(), 1);
    assert_eq!(
        (s[0].entry, s[0].ppd, s[0].depth),
        ([0.25, 0.0], [0.0, -0.5], 0.75)
    );
    assert_eq!(s[0].light, [0.0, 0.0, 1.0]);
    assert!(samples(&a, 1.0, 0.0).is_empty(), "lod 0 is not below 0");
    // A missing or short plane gives no view (and no samples), not a panic.
    let mut short = a.clone();
    short.channels[3].pop();
    assert!(AovView::new(&short).is_none());
    short.channels.truncate(5);
    assert!(AovView::new(&short).is_none());
    assert!(samples(&short, 1.0, 3.0).is_empty());
}
