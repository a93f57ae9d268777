//! Exact ray walks over the bilinear cells of a height field.
//!
//! A cell (i, j) spans the square between texel centres i..i+1 and j..j+1
//! in lattice coordinates X = u·W − ½, Y = v·H − ½; inside it the surface
//! is H = h00 + bx·x + by·y + bxy·x·y with local x, y ∈ [0, 1]. Along a ray
//! uv(t) = uv0 + dir·t both x and y are linear in t, so the height is a
//! quadratic in t and each cell is solved exactly.
//!
//! Every walk is bounded: a ray with a non-finite start, direction or
//! length or a start beyond [`MAX_START`] cells is [`Walk::Skipped`] before
//! any cell, and one that needs more than [`CELL_BUDGET`] cells or meets a
//! cell whose coefficients are not finite is skipped there — no answer is
//! made up for it, and nothing panics.

use crate::HeightField;

/// Most cells one walk visits before it is skipped (a ray crosses at most
/// `(|Δx| + |Δy|) · t_max + 2` cells, `Δ` its direction in texels). 2²² is
/// far above any view ray the renderer casts: at the default depth scale
/// 0.05 and the shader's clamp `V.z ≥ 10⁻³`, one over a 16384² height map
/// crosses at most about 1.2 million cells. A walk that stops early (a
/// hit, a blocked light ray) never nears it; one that uses it all takes
/// about 0.2 s.
pub const CELL_BUDGET: usize = 1 << 22;

/// Largest |lattice coordinate| a walk may start at (2³², i.e. 2¹⁸ tiles of
/// a 16384² map): beyond it f64 no longer resolves a cell finely.
pub const MAX_START: f64 = 4_294_967_296.0;

/// How a walk ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Walk<T> {
    /// The visitor stopped it with a value.
    Stopped(T),
    /// It reached `t_max` without the visitor stopping it.
    Reached,
    /// The ray was not walked, or not to its end: non-finite or out-of-range
    /// input, more than [`CELL_BUDGET`] cells, or a non-finite cell.
    Skipped,
}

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
    r.sort_by(f64::total_cmp);
    r
}

impl HeightField {
    /// Visits the cells crossed by uv(t) = uv0 + dir·t for t ∈ [0, t_max]
    /// in order; `visit` returns `Some` to stop with a value. Rays outside
    /// the bounds of this module are [`Walk::Skipped`] before any cell.
    pub fn walk<T>(
        &self,
        uv0: [f64; 2],
        dir: [f64; 2],
        t_max: f64,
        mut visit: impl FnMut(&Cell) -> Option<T>,
    ) -> Walk<T> {
        let (w, h) = (self.width as f64, self.height as f64);
        let x0 = uv0[0] * w - 0.5;
        let y0 = uv0[1] * h - 0.5;
        let (dx, dy) = (dir[0] * w, dir[1] * h);
        let inside = |v: f64| v.abs() <= MAX_START;
        if !(inside(x0) && inside(y0) && dx.is_finite() && dy.is_finite() && t_max.is_finite()) {
            return Walk::Skipped;
        }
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
        // Each step advances one cell: the footprint, (|Δx| + |Δy|)·t_max
        // cells, bounds the count (+4 against rounding), and so does the
        // budget. An inf footprint (overflow) is cut to the budget.
        let footprint = (dx.abs() + dy.abs()) * t_max.max(0.0);
        let limit = (footprint.ceil() + 4.0).min(CELL_BUDGET as f64) as usize;
        for _ in 0..limit {
            let t_end = tx.min(ty).min(t_max);
            let [h00, h10, h01, h11] = self.corners(i as i64, j as i64);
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
            if !(cell.a.is_finite() && cell.b.is_finite() && cell.c.is_finite()) {
                return Walk::Skipped;
            }
            if let Some(v) = visit(&cell) {
                return Walk::Stopped(v);
            }
            if t_end >= t_max {
                return Walk::Reached;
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
        // Over the budget (or, in theory, rounding past the footprint): the
        // walk did not reach t_max, so there is no answer.
        Walk::Skipped
    }

    /// The exact first hit of the view ray entering at `uv0` with parallax
    /// offset `p` (UV per unit depth): the smallest t = d ∈ [0, 1] with
    /// d ≥ 1 − H(uv0 + p·d). For a walked ray it always exists (f(1) ≥ 0
    /// since H ≥ 0); `None` when the ray is [`Walk::Skipped`], and up front
    /// when its footprint exceeds [`CELL_BUDGET`] cells: a cell would then
    /// span less depth than the root's tolerance, so no answer is exact.
    pub fn intersect_checked(&self, uv0: [f64; 2], p: [f64; 2]) -> Option<f64> {
        let footprint = (p[0] * self.width as f64).abs() + (p[1] * self.height as f64).abs();
        if footprint.is_nan() || footprint > CELL_BUDGET as f64 {
            return None;
        }
        // f(t) = t − 1 + H(t) = c s² + (b + 1) s + (a + t0 − 1).
        let walk = self.walk(uv0, p, 1.0, |cell| {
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
        });
        match walk {
            Walk::Stopped(t) => Some(t),
            Walk::Reached => Some(1.0),
            Walk::Skipped => None,
        }
    }

    /// [`HeightField::intersect_checked`] for rays known to be valid: NaN
    /// for a skipped ray.
    pub fn intersect(&self, uv0: [f64; 2], p: [f64; 2]) -> f64 {
        self.intersect_checked(uv0, p).unwrap_or(f64::NAN)
    }

    /// Exact hard visibility of a light in tangent-space direction `l`
    /// (unit, toward the light) from the surface point at `uv` and depth
    /// `d`, for a relief of `depth_scale` UV units: true when the light ray
    /// stays above the surface until it leaves the relief (depth 0). The
    /// point itself is excluded (it lies on the surface). `None` for
    /// non-finite input or a skipped light ray.
    pub fn visible_checked(
        &self,
        uv: [f64; 2],
        d: f64,
        l: [f64; 3],
        depth_scale: f64,
    ) -> Option<bool> {
        let mut finite = uv.iter().chain(&l).chain([&d, &depth_scale]);
        if !finite.all(|x| x.is_finite()) {
            return None;
        }
        if l[2] <= 0.0 {
            return Some(false);
        }
        if d <= 0.0 || depth_scale <= 0.0 {
            return Some(true);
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
        match blocked {
            Walk::Stopped(()) => Some(false),
            Walk::Reached => Some(true),
            Walk::Skipped => None,
        }
    }

    /// [`HeightField::visible_checked`] for rays known to be valid: false
    /// (in shadow) for a skipped ray.
    pub fn visible(&self, uv: [f64; 2], d: f64, l: [f64; 3], depth_scale: f64) -> bool {
        self.visible_checked(uv, d, l, depth_scale).unwrap_or(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(n: usize) -> HeightField {
        HeightField {
            width: n,
            height: n,
            data: vec![0.0; n * n],
            addressing: cobble_scene::Addressing::REPEAT,
        }
    }

    #[test]
    fn walks_within_the_footprint_and_skips_beyond_the_budget() {
        let f = flat(8);
        let mut cells = 0;
        let end = f.walk([0.5, 0.5], [125.0, 0.0], 1.0, |_| {
            cells += 1;
            None::<()>
        });
        assert_eq!(end, Walk::Reached);
        assert!((1000..=1004).contains(&cells), "{cells}");
        let over = (CELL_BUDGET as f64 + 8.0) / 8.0;
        let mut visited = 0;
        let end = f.walk([0.5, 0.5], [over, 0.0], 1.0, |_| {
            visited += 1;
            None::<()>
        });
        assert_eq!((end, visited), (Walk::Skipped, CELL_BUDGET));
        // A long ray stopped early is answered.
        let end = f.walk([0.5, 0.5], [1e30, 0.0], 1.0, |c| {
            (c.t0 > 0.0).then_some(c.t0)
        });
        assert!(matches!(end, Walk::Stopped(t) if t > 0.0 && t < 1e-29));
    }

    #[test]
    fn non_finite_input_is_skipped_before_any_cell() {
        let f = flat(4);
        let nan = f64::NAN;
        for (uv0, dir, t_max) in [
            ([nan, 0.0], [0.1, 0.1], 1.0),
            ([0.0, 0.0], [0.1, nan], 1.0),
            ([0.0, 0.0], [0.1, 0.1], nan),
            ([0.0, 0.0], [0.1, 0.1], f64::INFINITY),
            ([1e300, 0.0], [0.1, 0.1], 1.0),
        ] {
            let end = f.walk(uv0, dir, t_max, |_| -> Option<()> { panic!("visited") });
            assert_eq!(end, Walk::Skipped);
        }
        // NaN heights give non-finite cells: skipped, not answered.
        let bad = HeightField {
            data: vec![f64::NAN; 16],
            ..f
        };
        assert_eq!(bad.intersect_checked([0.5, 0.5], [0.1, 0.0]), None);
    }

    #[test]
    fn quadratic_roots_of_nan_do_not_panic() {
        for (a, b, c) in [
            (f64::NAN, 1.0, 1.0),
            (1.0, f64::NAN, 0.5),
            (1.0, 3.0, f64::NAN),
        ] {
            assert!(quadratic_roots(a, b, c).len() <= 2);
        }
        assert_eq!(quadratic_roots(1.0, 0.0, -1.0), vec![-1.0, 1.0]);
    }
}
