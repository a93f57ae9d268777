//! Error metrics of a method's per-pixel AOVs against the exact reference:
//! hit UV error in mip-0 texels, depth error, visibility error against the
//! exact hard shadow, their distribution, and the wrong-layer fraction.
//! AOVs are read by the names of the contract in [`cobble_scene::aov`].
//! Pixels whose ray the reference cannot answer (see [`crate::Walk`]) are
//! counted in [`Report::skipped`] and left out of every statistic.

use cobble_scene::aov::{self, Aov};

use crate::HeightField;

/// Percentiles of one error distribution.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
    pub max: f64,
    pub mean: f64,
}

impl Stats {
    /// Statistics of `v` (empty → all zero). NaN entries count as +inf.
    pub fn of(mut v: Vec<f64>) -> Stats {
        if v.is_empty() {
            return Stats::default();
        }
        for x in &mut v {
            if x.is_nan() {
                *x = f64::INFINITY;
            }
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Stats {
            p50: at(0.5),
            p95: at(0.95),
            p99: at(0.99),
            max: at(1.0),
            mean: v.iter().sum::<f64>() / v.len() as f64,
        }
    }
}

/// One pixel of a method's AOVs (the inputs the metrics need).
#[derive(Clone, Copy, Debug)]
pub struct PixelSample {
    pub entry: [f64; 2],
    pub ppd: [f64; 2],
    pub hit: [f64; 2],
    pub depth: f64,
    pub visibility: f64,
    /// Tangent-space direction toward the light.
    pub light: [f64; 3],
}

/// Errors of one method on one image.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Pixels in the statistics (compared with an exact answer).
    pub pixels: usize,
    /// Pixels left out because the reference skipped their ray
    /// (non-finite or absurd input; see [`crate::Walk`]).
    pub skipped: usize,
    pub texel: Stats,
    pub depth: Stats,
    pub visibility: Stats,
    /// Fraction of pixels whose hit is more than one texel from the exact
    /// hit (the method found another surface layer).
    pub wrong_layer: f64,
}

/// The exact answer for one pixel's ray.
#[derive(Clone, Copy, Debug)]
pub struct Exact {
    /// Depth of the exact hit.
    pub t: f64,
    pub hit: [f64; 2],
    /// Exact hard visibility of the light from the hit.
    pub visible: bool,
}

/// The exact hit and hard shadow for a pixel's ray (entry, offset, light);
/// `None` when either ray is skipped (non-finite or beyond the cell budget).
pub fn exact(field: &HeightField, depth_scale: f64, px: &PixelSample) -> Option<Exact> {
    let t = field.intersect_checked(px.entry, px.ppd)?;
    let hit = [px.entry[0] + px.ppd[0] * t, px.entry[1] + px.ppd[1] * t];
    Some(Exact {
        t,
        hit,
        visible: field.visible_checked(hit, t, px.light, depth_scale)?,
    })
}

/// Errors of a method's pixels against their exact answers (same order;
/// `None` answers are counted as skipped).
pub fn compare(field: &HeightField, pixels: &[PixelSample], exact: &[Option<Exact>]) -> Report {
    let n = pixels.len().min(exact.len());
    let mut texel = Vec::with_capacity(n);
    let mut depth = Vec::with_capacity(n);
    let mut vis = Vec::with_capacity(n);
    let (w, h) = (field.width as f64, field.height as f64);
    let answered = pixels
        .iter()
        .zip(exact)
        .filter_map(|(px, e)| e.as_ref().map(|e| (px, e)));
    for (px, e) in answered {
        let du = (px.hit[0] - e.hit[0]) * w;
        let dv = (px.hit[1] - e.hit[1]) * h;
        texel.push((du * du + dv * dv).sqrt());
        depth.push((px.depth - e.t).abs());
        vis.push((px.visibility - if e.visible { 1.0 } else { 0.0 }).abs());
    }
    let wrong = texel.iter().filter(|e| **e > 1.0 || e.is_nan()).count();
    let (skipped, n) = (n - texel.len(), texel.len());
    Report {
        pixels: n,
        skipped,
        texel: Stats::of(texel),
        depth: Stats::of(depth),
        visibility: Stats::of(vis),
        wrong_layer: if n == 0 { 0.0 } else { wrong as f64 / n as f64 },
    }
}

/// Compares every pixel with the exact hit and hard shadow.
pub fn evaluate(field: &HeightField, depth_scale: f64, pixels: &[PixelSample]) -> Report {
    let exact: Vec<Option<Exact>> = pixels
        .iter()
        .map(|p| exact(field, depth_scale, p))
        .collect();
    compare(field, pixels, &exact)
}

/// Per-pixel access to the AOV channels the metrics need, by the names of
/// the contract.
pub struct AovView<'a> {
    coverage: &'a [f32],
    object: &'a [f32],
    lod: &'a [f32],
    entry: [&'a [f32]; 2],
    ppd: [&'a [f32]; 2],
    hit: [&'a [f32]; 2],
    depth: &'a [f32],
    visibility: &'a [f32],
    light: [&'a [f32]; 3],
}

impl<'a> AovView<'a> {
    /// The channels of `aov`; `None` if any is missing or the planes'
    /// lengths differ.
    pub fn new(aov: &'a Aov) -> Option<AovView<'a>> {
        let g = |n: &str| aov.channel(n);
        let v = AovView {
            coverage: g(aov::COVERAGE)?,
            object: g(aov::OBJECT)?,
            lod: g(aov::LOD)?,
            entry: [g(aov::ENTRY_U)?, g(aov::ENTRY_V)?],
            ppd: [g(aov::PPD_U)?, g(aov::PPD_V)?],
            hit: [g(aov::HIT_U)?, g(aov::HIT_V)?],
            depth: g(aov::HIT_DEPTH)?,
            visibility: g(aov::VISIBILITY)?,
            light: [g(aov::LIGHT_X)?, g(aov::LIGHT_Y)?, g(aov::LIGHT_Z)?],
        };
        let n = v.coverage.len();
        let mut planes = [v.object, v.lod, v.depth, v.visibility]
            .into_iter()
            .chain(v.entry)
            .chain(v.ppd)
            .chain(v.hit)
            .chain(v.light);
        planes.all(|p| p.len() == n).then_some(v)
    }

    /// Pixels per plane.
    pub fn len(&self) -> usize {
        self.coverage.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether pixel `k` (`< len()`) shows object `object` (index + 1) with
    /// a parallax material below level of detail `lod_max`.
    pub fn selected(&self, k: usize, object: f32, lod_max: f32) -> bool {
        self.coverage[k] == 1.0 && self.object[k] == object && self.lod[k] < lod_max
    }

    /// Pixel `k` (`< len()`) as a metric sample.
    pub fn sample(&self, k: usize) -> PixelSample {
        let g = |c: &[f32]| c[k] as f64;
        PixelSample {
            entry: self.entry.map(g),
            ppd: self.ppd.map(g),
            hit: self.hit.map(g),
            depth: g(self.depth),
            visibility: g(self.visibility),
            light: self.light.map(g),
        }
    }
}

/// Metric samples of the covered pixels of object `object` (index + 1 as
/// stored) below level of detail `lod_max`. An AOV missing a channel the
/// metrics need gives none.
pub fn samples(aov: &Aov, object: f32, lod_max: f32) -> Vec<PixelSample> {
    let Some(v) = AovView::new(aov) else {
        return Vec::new();
    };
    (0..v.len())
        .filter(|&k| v.selected(k, object, lod_max))
        .map(|k| v.sample(k))
        .collect()
}
