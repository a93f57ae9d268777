//! Exact ray walks over the bilinear cells of a height field.
//!
//! A cell (i, j) spans the square between texel centres i..i+1 and j..j+1
//! in lattice coordinates X = u·W − ½, Y = v·H − ½; inside it the surface
//! is H = h00 + bx·x + by·y + bxy·x·y with local x, y ∈ [0, 1]. Along a ray
//! uv(t) = uv0 + dir·t both x and y are linear in t, so the height is a
//! quadratic in t and each cell is solved exactly.

use crate::HeightField;

/// The bilinear patch of one cell, restricted to a ray segment: the height
/// along the segment is `a + b·s + c·s²` for `s ∈ [0, len]`, where
/// `s = t − t0`.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    pub t0: f64,
    pub len: f64,
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl Cell {
    /// Height at parameter `t` (absolute) inside the cell.
    pub fn height(&self, t: f64) -> f64 {
        let s = t - self.t0;
        self.a + (self.b + self.c * s) * s
    }
}

/// Roots of `a s² + b s + c = 0`, solved without catastrophic cancellation;
/// the degenerate (linear, constant) cases handled. Sorted ascending.
pub fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return vec![0.0];
    }
    if a.abs() <= 1e-14 * scale {
        if b.abs() <= 1e-14 * scale {
            return Vec::new();
        }
        return vec![-c / b];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        // A grazing double root can come out slightly negative.
        if disc > -1e-14 * b * b.max(1.0) {
            return vec![-b / (2.0 * a)];
        }
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let mut r = if q == 0.0 {
        vec![0.0]
    } else {
        vec![q / a, c / q]
    };
    r.sort_by(|x, y| x.partial_cmp(y).unwrap());
    r
}

impl HeightField {
    /// Visits the cells crossed by uv(t) = uv0 + dir·t for t ∈ [0, t_max]
    /// in order; `visit` returns `Some` to stop with a value.
    pub fn walk<T>(
        &self,
        uv0: [f64; 2],
        dir: [f64; 2],
        t_max: f64,
        mut visit: impl FnMut(&Cell) -> Option<T>,
    ) -> Option<T> {
        let (w, h) = (self.width as f64, self.height as f64);
        let x0 = uv0[0] * w - 0.5;
        let y0 = uv0[1] * h - 0.5;
        let (dx, dy) = (dir[0] * w, dir[1] * h);
        let mut i = x0.floor();
        let mut j = y0.floor();
        let step = |d: f64| if d > 0.0 { 1.0 } else { -1.0 };
        let next = |p0: f64, d: f64, cell: f64| {
            if d > 0.0 {
                (cell + 1.0 - p0) / d
            } else if d < 0.0 {
                (cell - p0) / d
            } else {
                f64::INFINITY
            }
        };
        let mut tx = next(x0, dx, i);
        let mut ty = next(y0, dy, j);
        let dtx = if dx != 0.0 {
            1.0 / dx.abs()
        } else {
            f64::INFINITY
        };
        let dty = if dy != 0.0 {
            1.0 / dy.abs()
        } else {
            f64::INFINITY
        };
        let mut t = 0.0;
        // Each step advances one cell; the count is bounded by the footprint.
        let limit = ((dx.abs() + dy.abs()) * t_max).ceil() as usize + 4;
        for _ in 0..limit.min(50_000_000) {
            let t_end = tx.min(ty).min(t_max);
            let (ci, cj) = (i as i64, j as i64);
            let h00 = self.texel(ci, cj);
            let h10 = self.texel(ci + 1, cj);
            let h01 = self.texel(ci, cj + 1);
            let h11 = self.texel(ci + 1, cj + 1);
            let (bx, by, bxy) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
            // Local coordinates at the segment start, clamped into the cell
            // against rounding at its boundary.
            let xa = (x0 + dx * t - i).clamp(0.0, 1.0);
            let ya = (y0 + dy * t - j).clamp(0.0, 1.0);
            let cell = Cell {
                t0: t,
                len: (t_end - t).max(0.0),
                a: h00 + bx * xa + by * ya + bxy * xa * ya,
                b: bx * dx + by * dy + bxy * (xa * dy + ya * dx),
                c: bxy * dx * dy,
            };
            if let Some(v) = visit(&cell) {
                return Some(v);
            }
            if t_end >= t_max {
                return None;
            }
            t = t_end;
            if tx <= ty {
                i += step(dx);
                tx += dtx;
            } else {
                j += step(dy);
                ty += dty;
            }
        }
        None
    }

    /// The exact first hit of the view ray entering at `uv0` with parallax
    /// offset `p` (UV per unit depth): the smallest t = d ∈ [0, 1] with
    /// d ≥ 1 − H(uv0 + p·d). Always exists (f(1) ≥ 0 since H ≥ 0).
    pub fn intersect(&self, uv0: [f64; 2], p: [f64; 2]) -> f64 {
        // f(t) = t − 1 + H(t) = c s² + (b + 1) s + (a + t0 − 1).
        self.walk(uv0, p, 1.0, |cell| {
            let f0 = cell.a + cell.t0 - 1.0;
            if f0 >= 0.0 {
                return Some(cell.t0);
            }
            let roots = quadratic_roots(cell.c, cell.b + 1.0, f0);
            let tol = 1e-12 * (1.0 + cell.len);
            if let Some(s) = roots
                .into_iter()
                .find(|s| *s >= -tol && *s <= cell.len + tol)
            {
                return Some(cell.t0 + s.clamp(0.0, cell.len));
            }
            // Robustness: a crossing lost to rounding at the segment end.
            let t1 = cell.t0 + cell.len;
            (t1 - 1.0 + cell.height(t1) >= 0.0).then_some(t1)
        })
        .unwrap_or(1.0)
    }

    /// Exact hard visibility of a light in tangent-space direction `l`
    /// (unit, toward the light) from the surface point at `uv` and depth
    /// `d`, for a relief of `depth_scale` UV units: true when the light ray
    /// stays above the surface until it leaves the relief (depth 0). The
    /// point itself is excluded (it lies on the surface).
    pub fn visible(&self, uv: [f64; 2], d: f64, l: [f64; 3], depth_scale: f64) -> bool {
        if l[2] <= 0.0 {
            return false;
        }
        if d <= 0.0 || depth_scale <= 0.0 {
            return true;
        }
        // Parameter λ: tangent-space distance along the light ray (UV
        // units). Depth falls as d − (l.z / depth_scale)·λ.
        let k = l[2] / depth_scale;
        let exit = d / k;
        let eps = 1e-9;
        let blocked = self.walk(uv, [l[0], l[1]], exit, |cell| {
            // g(λ) = ray depth − surface depth = (d − kλ) − 1 + H(λ) > 0 blocks.
            let g = |lam: f64| (d - k * lam) - 1.0 + cell.height(lam);
            let (a, b) = (cell.t0.max(eps * (1.0 + exit)), cell.t0 + cell.len);
            if b <= a {
                return None;
            }
            let mut m = g(a).max(g(b));
            // Interior extremum of the quadratic (c s² + (b − k) s + ...).
            if cell.c != 0.0 {
                let s = -(cell.b - k) / (2.0 * cell.c);
                let lam = cell.t0 + s;
                if lam > a && lam < b {
                    m = m.max(g(lam));
                }
            }
            (m > 1e-9).then_some(())
        });
        blocked.is_none()
    }
}
