//! `cobble-truth`: the exact reference, in f64, never touching the GPU.
//!
//! - [`HeightField`]: the bilinear height field of docs/material.md,
//!   "Conventions" (mip 0, texel centres at (i+0.5)/N, repeat or clamp
//!   addressing) and a [`MipChain`] built as GPU blits build it.
//! - [`HeightField::intersect`]: the exact first intersection of a view ray
//!   with that field — a 2D DDA over the bilinear cells the ray's UV
//!   footprint crosses, and in each cell the exact, stably solved quadratic.
//! - [`HeightField::visible`]: exact hard visibility toward a light.
//! - Rays the reference cannot answer (non-finite, or crossing more than
//!   [`CELL_BUDGET`] cells) are reported as skipped by the `_checked`
//!   forms, never answered with a made-up value; nothing here panics on
//!   such input or loops without bound.
//! - [`metrics`]: error statistics of a method's AOVs against these.

pub mod metrics;
mod walk;

pub use walk::{Cell, Walk, CELL_BUDGET, MAX_START};

/// A height field in f64 with its addressing.
#[derive(Clone, Debug)]
pub struct HeightField {
    pub width: usize,
    pub height: usize,
    /// Row-major heights in [0, 1], row 0 at v = 0.
    pub data: Vec<f64>,
    /// Per axis: repeat, clamp to the edge or mirror (as the shaders
    /// address texels).
    pub addressing: cobble_scene::Addressing,
}

impl HeightField {
    /// The mip-0 field of a material as its shader samples it (height
    /// convention applied, the sampler's addressing).
    pub fn of_material(m: &cobble_scene::Material) -> HeightField {
        HeightField {
            width: m.height.width as usize,
            height: m.height.height as usize,
            data: m.heights(),
            addressing: m.params.addressing,
        }
    }

    /// Texel (i, j) under the field's addressing; NaN for a field whose
    /// data does not cover `width × height` (never a panic).
    fn texel(&self, i: i64, j: i64) -> f64 {
        self.texel_with(i, j, self.addressing)
    }

    /// Texel (i, j) under addressing `a`.
    fn texel_with(&self, i: i64, j: i64, a: cobble_scene::Addressing) -> f64 {
        let (w, h) = (self.width as i64, self.height as i64);
        if w <= 0 || h <= 0 {
            return f64::NAN;
        }
        let (i, j) = a.texel(i, j, w, h);
        self.data
            .get((j * w + i) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// The four texels around the lattice cell (i, j): h00, h10, h01, h11.
    fn corners(&self, i: i64, j: i64) -> [f64; 4] {
        let (i1, j1) = (i.saturating_add(1), j.saturating_add(1));
        [
            self.texel(i, j),
            self.texel(i1, j),
            self.texel(i, j1),
            self.texel(i1, j1),
        ]
    }

    /// Bilinear height H(u, v) exactly as a GPU linear sampler of mip 0
    /// defines it (texel centres at (i + 0.5) / N), in f64.
    pub fn bilinear(&self, u: f64, v: f64) -> f64 {
        let x = u * self.width as f64 - 0.5;
        let y = v * self.height as f64 - 0.5;
        let (i, j) = (x.floor(), y.floor());
        let (fx, fy) = (x - i, y - j);
        let [h00, h10, h01, h11] = self.corners(i as i64, j as i64);
        let top = h00 + (h10 - h00) * fx;
        let bot = h01 + (h11 - h01) * fx;
        top + (bot - top) * fy
    }
}

impl HeightField {
    /// The next mip level as a GPU linear blit of an exact halving makes
    /// it: the mean of each 2×2 block (odd sizes clamp the last column/row).
    pub fn downsample(&self) -> HeightField {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut data = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let (x, y) = ((2 * i) as i64, (2 * j) as i64);
                let t = |a: i64, b: i64| self.texel_with(a, b, cobble_scene::Addressing::CLAMP);
                data.push(0.25 * (t(x, y) + t(x + 1, y) + t(x, y + 1) + t(x + 1, y + 1)));
            }
        }
        HeightField {
            width: w,
            height: h,
            data,
            addressing: self.addressing,
        }
    }
}

/// A full mip chain of a height field, sampled like a trilinear sampler.
#[derive(Clone, Debug)]
pub struct MipChain {
    pub levels: Vec<HeightField>,
}

impl MipChain {
    pub fn new(base: HeightField) -> MipChain {
        let mut levels = vec![base];
        loop {
            let last = &levels[levels.len() - 1];
            if last.width <= 1 && last.height <= 1 {
                break;
            }
            let next = last.downsample();
            levels.push(next);
        }
        MipChain { levels }
    }

    /// Trilinear sample at level-of-detail `lod` (clamped to the chain;
    /// `lod <= 0` is bilinear on mip 0; NaN for an empty chain).
    pub fn sample(&self, u: f64, v: f64, lod: f64) -> f64 {
        if self.levels.is_empty() {
            return f64::NAN;
        }
        let max = (self.levels.len() - 1) as f64;
        let l = lod.clamp(0.0, max);
        let i = l.floor() as usize;
        let f = l - i as f64;
        let a = self.levels[i].bilinear(u, v);
        if f == 0.0 || i + 1 >= self.levels.len() {
            return a;
        }
        a + (self.levels[i + 1].bilinear(u, v) - a) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_hits_texel_centres_and_interpolates() {
        let f = HeightField {
            width: 2,
            height: 1,
            data: vec![0.0, 1.0],
            addressing: cobble_scene::Addressing::CLAMP,
        };
        assert_eq!(f.bilinear(0.25, 0.5), 0.0);
        assert_eq!(f.bilinear(0.75, 0.5), 1.0);
        assert!((f.bilinear(0.5, 0.5) - 0.5).abs() < 1e-12);
        // Clamp: beyond the last centre the edge value holds.
        assert_eq!(f.bilinear(0.9, 0.5), 1.0);
        let r = HeightField {
            addressing: cobble_scene::Addressing::REPEAT,
            ..f
        };
        // Repeat: between the last centre and the first (wrapped) one.
        assert!((r.bilinear(1.0, 0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn mip_chain_averages_and_interpolates_levels() {
        let f = HeightField {
            width: 2,
            height: 2,
            data: vec![0.0, 1.0, 1.0, 0.0],
            addressing: cobble_scene::Addressing::REPEAT,
        };
        let c = MipChain::new(f);
        assert_eq!(c.levels.len(), 2);
        assert_eq!(c.levels[1].data, vec![0.5]);
        let at0 = c.sample(0.25, 0.25, 0.0);
        assert_eq!(at0, 0.0);
        assert!((c.sample(0.25, 0.25, 0.5) - 0.25).abs() < 1e-12);
        assert_eq!(c.sample(0.25, 0.25, 9.0), 0.5);
    }
}
