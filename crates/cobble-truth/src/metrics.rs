//! Error metrics of a method's per-pixel AOVs against the exact reference:
//! hit UV error in mip-0 texels, depth error, visibility error against the
//! exact hard shadow, their distribution, and the wrong-layer fraction.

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
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Stats {
            p50: at(0.5),
            p95: at(0.95),
            p99: at(0.99),
            max: *v.last().unwrap(),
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
    pub pixels: usize,
    pub texel: Stats,
    pub depth: Stats,
    pub visibility: Stats,
    /// Fraction of pixels whose hit is more than one texel from the exact
    /// hit (the method found another surface layer).
    pub wrong_layer: f64,
}

/// Compares every pixel with the exact hit and hard shadow.
pub fn evaluate(field: &HeightField, depth_scale: f64, pixels: &[PixelSample]) -> Report {
    let n = pixels.len();
    let mut texel = Vec::with_capacity(n);
    let mut depth = Vec::with_capacity(n);
    let mut vis = Vec::with_capacity(n);
    let (w, h) = (field.width as f64, field.height as f64);
    for px in pixels {
        let t = field.intersect(px.entry, px.ppd);
        let exact = [px.entry[0] + px.ppd[0] * t, px.entry[1] + px.ppd[1] * t];
        let du = (px.hit[0] - exact[0]) * w;
        let dv = (px.hit[1] - exact[1]) * h;
        texel.push((du * du + dv * dv).sqrt());
        depth.push((px.depth - t).abs());
        let v = if field.visible(exact, t, px.light, depth_scale) {
            1.0
        } else {
            0.0
        };
        vis.push((px.visibility - v).abs());
    }
    let wrong = texel.iter().filter(|e| **e > 1.0 || e.is_nan()).count();
    Report {
        pixels: n,
        texel: Stats::of(texel),
        depth: Stats::of(depth),
        visibility: Stats::of(vis),
        wrong_layer: if n == 0 { 0.0 } else { wrong as f64 / n as f64 },
    }
}

/// Metric samples from named AOV channels (see `cobble::AOV_CHANNELS`):
/// the covered pixels of object `object` (index + 1 as stored) whose level
/// of detail is below `lod_max`. Missing channels give no samples.
pub fn samples_from_channels<'a>(
    get: impl Fn(&str) -> Option<&'a [f32]>,
    object: f32,
    lod_max: f32,
) -> Vec<PixelSample> {
    let names = [
        "coverage",
        "object",
        "lod",
        "entry.u",
        "entry.v",
        "ppd.u",
        "ppd.v",
        "hit.u",
        "hit.v",
        "hit.depth",
        "visibility",
        "light.x",
        "light.y",
        "light.z",
    ];
    let Some(ch) = names
        .iter()
        .map(|n| get(n))
        .collect::<Option<Vec<&[f32]>>>()
    else {
        return Vec::new();
    };
    let g = |c: usize, k: usize| ch[c][k] as f64;
    (0..ch[0].len())
        .filter(|&k| ch[0][k] == 1.0 && ch[1][k] == object && ch[2][k] < lod_max)
        .map(|k| PixelSample {
            entry: [g(3, k), g(4, k)],
            ppd: [g(5, k), g(6, k)],
            hit: [g(7, k), g(8, k)],
            depth: g(9, k),
            visibility: g(10, k),
            light: [g(11, k), g(12, k), g(13, k)],
        })
        .collect()
}

/// Named float channels of an AOV EXR (first layer).
pub fn read_exr_channels(path: &std::path::Path) -> Result<Vec<(String, Vec<f32>)>, String> {
    use exr::prelude::*;
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(img
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect())
}
