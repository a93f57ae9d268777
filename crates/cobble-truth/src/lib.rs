//! `cobble-truth`: the exact reference. Double-precision evaluation of the
//! bilinear height field of DESIGN §3 (mip 0, texel centres at (i+0.5)/N,
//! repeat or clamp addressing); the ray intersection walks arrive with the
//! accuracy work.

/// A height field in f64 with its addressing.
#[derive(Clone, Debug)]
pub struct HeightField {
    pub width: usize,
    pub height: usize,
    /// Row-major heights in [0, 1], row 0 at v = 0.
    pub data: Vec<f64>,
    /// true: repeat; false: clamp to edge.
    pub wrap: bool,
}

impl HeightField {
    fn texel(&self, i: i64, j: i64) -> f64 {
        let (w, h) = (self.width as i64, self.height as i64);
        let (i, j) = if self.wrap {
            (i.rem_euclid(w), j.rem_euclid(h))
        } else {
            (i.clamp(0, w - 1), j.clamp(0, h - 1))
        };
        self.data[(j * w + i) as usize]
    }

    /// Bilinear height H(u, v) exactly as a GPU linear sampler of mip 0
    /// defines it (texel centres at (i + 0.5) / N), in f64.
    pub fn bilinear(&self, u: f64, v: f64) -> f64 {
        let x = u * self.width as f64 - 0.5;
        let y = v * self.height as f64 - 0.5;
        let (i, j) = (x.floor(), y.floor());
        let (fx, fy) = (x - i, y - j);
        let (i, j) = (i as i64, j as i64);
        let h00 = self.texel(i, j);
        let h10 = self.texel(i + 1, j);
        let h01 = self.texel(i, j + 1);
        let h11 = self.texel(i + 1, j + 1);
        let top = h00 + (h10 - h00) * fx;
        let bot = h01 + (h11 - h01) * fx;
        top + (bot - top) * fy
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
            wrap: false,
        };
        assert_eq!(f.bilinear(0.25, 0.5), 0.0);
        assert_eq!(f.bilinear(0.75, 0.5), 1.0);
        assert!((f.bilinear(0.5, 0.5) - 0.5).abs() < 1e-12);
        // Clamp: beyond the last centre the edge value holds.
        assert_eq!(f.bilinear(0.9, 0.5), 1.0);
        let r = HeightField { wrap: true, ..f };
        // Repeat: between the last centre and the first (wrapped) one.
        assert!((r.bilinear(1.0, 0.5) - 0.5).abs() < 1e-12);
    }
}
