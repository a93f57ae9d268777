//! Sample coverage: proving on the CPU that a box (or the few triangles
//! in it) drawn with a transform covers no pixel centre of a viewport, so that drawing it could not
//! produce a single fragment and skipping it changes no bit of the frame
//! (docs/material.md, "Culling").
//!
//! Invariants:
//! - every target cobble draws into is single-sampled, its viewport and
//!   scissor on whole pixels (`CommandBuffer::set_viewport`), so a
//!   fragment exists only where a pixel centre `(k + ½, l + ½)` of the
//!   viewport lies inside a triangle (or on an edge the tie rule keeps);
//! - a triangle's vertices lie in its chunk's box, and the vertex stage
//!   only transforms them (`glsl/material.vert`): with every corner of
//!   the box in front of the eye (clip w > 0), the triangles project
//!   inside the convex hull of the projected corners, so inside their
//!   bounding rectangle;
//! - that rectangle is widened by the vertices' snapping to the
//!   rasterizer's sub-pixel grid (`subPixelPrecisionBits`, at least 4:
//!   at most 1/32 pixel) and by the f32 rounding of both the GPU's and this
//!   module's transform (bounded from the magnitudes involved), so "no
//!   centre in it" is a proof; a box that reaches behind the eye, or a
//!   non-finite value, proves nothing;
//! - where that rectangle still holds a few centres and the chunk has few
//!   triangles (a coarse mesh level: a far speck), each centre is tested
//!   against each triangle projected the same way: a centre beyond one
//!   edge's line by more than the vertices can move (snapping and
//!   rounding) is outside the triangle wherever the rasterizer puts it.

use glam::{Mat4, Vec2, Vec4};

use crate::chunks::{Chunk, SmallMesh, MAX_VERTICES, NO_TRIANGLES};

/// Vulkan's least `subPixelPrecisionBits`.
pub(crate) const MIN_SUB_PIXEL_BITS: u32 = 4;

/// Pixels a rasterizer snapping to 1/2^`bits` of a pixel may move a
/// vertex by on each axis (half a step), doubled for room to spare; a
/// device reporting fewer bits than Vulkan's least is taken at the least.
pub(crate) fn snap_px(bits: u32) -> f32 {
    let bits = bits.clamp(MIN_SUB_PIXEL_BITS, 16);
    1.0 / (1u32 << bits) as f32
}

/// Relative rounding allowed per clip coordinate, as a multiple of f32's
/// epsilon times the magnitudes summed: the GPU's two products (model,
/// then view-projection) and this module's product of the two matrices
/// and its own product, each a few roundings, with room to spare.
const ROUNDING_EPS: f32 = 64.0 * f32::EPSILON;

/// Rounding allowed for the projection to pixels and the distances to a
/// triangle's edges, in multiples of f32's epsilon times the largest
/// pixel coordinate involved (each is a few roundings).
const DISTANCE_ULPS: f32 = 64.0;

/// Most pixel centres one box is tested against its triangles for.
pub(crate) const MAX_CENTRES: usize = 16;

/// One object as one pass sees it: object to clip, and what bounds the
/// rounding of that transform.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SampleGrid {
    /// Object to clip (the pass's view-projection times the model).
    to_clip: Mat4,
    /// `|view_proj| · |model|` elementwise: `abs · (|p|, 1)` bounds the
    /// magnitude of every term summed into a clip coordinate of `p`.
    abs: Mat4,
    /// The viewport's size in pixels.
    size: Vec2,
    /// Pixels a vertex may move by when snapped ([`snap_px`]).
    snap: f32,
}

/// The elementwise absolute value of `m`.
fn abs(m: &Mat4) -> Mat4 {
    Mat4::from_cols(
        m.x_axis.abs(),
        m.y_axis.abs(),
        m.z_axis.abs(),
        m.w_axis.abs(),
    )
}

impl SampleGrid {
    /// An object drawn with `model` by a pass with `view_proj` into a
    /// viewport of `size` pixels by a rasterizer snapping vertices by at
    /// most `snap` pixels per axis.
    pub fn new(view_proj: &Mat4, model: &Mat4, size: (u32, u32), snap: f32) -> Self {
        SampleGrid {
            to_clip: *view_proj * *model,
            abs: abs(view_proj) * abs(model),
            size: Vec2::new(size.0 as f32, size.1 as f32),
            snap,
        }
    }

    /// Whether `chunk`'s box is proved to cover no pixel centre of the
    /// viewport (see the module header); `false` when nothing is proved.
    pub fn covers_no_sample(&self, chunk: &Chunk) -> bool {
        self.covers_no_sample_of(chunk, &NO_TRIANGLES)
    }

    /// [`SampleGrid::covers_no_sample`], and where the box holds a few
    /// centres (at most [`MAX_CENTRES`]) and `mesh` (the chunk's own
    /// triangles, in its box) is not empty, whether every one of those
    /// centres is proved outside every triangle.
    pub fn covers_no_sample_of(&self, chunk: &Chunk, mesh: &SmallMesh) -> bool {
        let Some(r) = self.rectangle(chunk) else {
            return false;
        };
        let (first, last) = (r.first, r.last);
        if first.x > last.x || first.y > last.y {
            return true;
        }
        let centres = (last - first + 1.0).element_product();
        if mesh.triangles.is_empty() || centres > MAX_CENTRES as f32 {
            return false;
        }
        // Each distinct position once.
        let mut at = [Vec2::ZERO; MAX_VERTICES];
        let mut largest = self.size.max_element();
        for (q, p) in at.iter_mut().zip(&mesh.positions) {
            let c = self.to_clip * p.extend(1.0);
            // In the box, so in front of the eye (w is affine, its least
            // value on the box is at a corner).
            if !c.is_finite() || c.w <= 0.0 {
                return false;
            }
            *q = (Vec2::new(c.x, c.y) / c.w + 1.0) * self.size * 0.5;
            largest = largest.max(q.abs().max_element());
        }
        let projected = mesh.triangles.iter().map(|t| t.map(|k| at[k as usize]));
        // Each vertex is where the rasterizer puts it within `reach`
        // pixels (both axes' bounds together), plus the rounding of the
        // viewport transform and of the distances below (a few ulps of
        // the largest coordinate).
        let reach = r.margin.length() + DISTANCE_ULPS * f32::EPSILON * largest;
        if !reach.is_finite() {
            return false;
        }
        let (nx, ny) = ((last.x - first.x) as u32, (last.y - first.y) as u32);
        (0..=ny).all(|j| {
            (0..=nx).all(|i| {
                let centre = first + Vec2::new(i as f32, j as f32) + 0.5;
                projected
                    .clone()
                    .all(|t| outside_triangle(centre, &t, reach))
            })
        })
    }

    /// The pixel-centre rectangle the box can reach (indices of the first
    /// and last centre per axis) and the margin per axis it was widened
    /// by; `None` when nothing is proved (behind the eye, not finite).
    fn rectangle(&self, chunk: &Chunk) -> Option<Rectangle> {
        let magnitude = chunk.min.abs().max(chunk.max.abs());
        let bound = self.abs * magnitude.extend(1.0);
        let delta = bound * ROUNDING_EPS;
        let half = self.size * 0.5;
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        let (mut w_min, mut ndc_max) = (f32::INFINITY, Vec2::ZERO);
        for p in chunk.corners() {
            let c: Vec4 = self.to_clip * p.extend(1.0);
            // In front of the eye by more than the rounding of w.
            if !c.is_finite() || c.w <= delta.w {
                return None;
            }
            let ndc = Vec2::new(c.x, c.y) / c.w;
            w_min = w_min.min(c.w - delta.w);
            ndc_max = ndc_max.max(ndc.abs());
            let f = (ndc + 1.0) * half;
            lo = lo.min(f);
            hi = hi.max(f);
        }
        // Every point of the box has w ≥ the corners' least and its
        // projection in their hull: |x/w − x'/w'| ≤ (δx + |x/w| δw) / (w − δw).
        let err = (Vec2::new(delta.x, delta.y) + ndc_max * delta.w) / w_min;
        let margin = (err * half).max(Vec2::ZERO) + self.snap;
        if !(lo.is_finite() && hi.is_finite() && margin.is_finite()) {
            return None;
        }
        // Centres k + ½ for k in 0..size inside [lo − m, hi + m].
        Some(Rectangle {
            first: (lo - margin - 0.5).ceil().max(Vec2::ZERO),
            last: (hi + margin - 0.5).floor().min(self.size - 1.0),
            margin,
        })
    }
}

/// What [`SampleGrid::rectangle`] proves of a box.
struct Rectangle {
    /// Index of the first pixel centre per axis that the box may cover.
    first: Vec2,
    /// Index of the last (below `first` on an axis: none).
    last: Vec2,
    /// Pixels the box's projection was widened by, per axis.
    margin: Vec2,
}

/// Whether `p` is proved outside the triangle whose vertices the
/// rasterizer puts within `reach` of `t`'s: beyond `reach` of its
/// bounding rectangle, or some edge's line has the third vertex on one
/// side (or on it) and `p` beyond `reach` on the other. The moved
/// triangle then lies within `reach` of that closed half-plane (each
/// moved vertex does, and it is their hull), so `p` is not in it, nor on
/// its edges.
fn outside_triangle(p: Vec2, t: &[Vec2; 3], reach: f32) -> bool {
    // The axes first: they separate a centre beyond the ends of a
    // triangle of no area (a segment), which no edge's line does.
    let (lo, hi) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
    if (p - lo).min_element() < -reach || (p - hi).max_element() > reach {
        return true;
    }
    (0..3).any(|k| {
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let e = b - a;
        let len = e.length();
        if len.is_nan() || len <= 0.0 {
            return false;
        }
        let n = e.perp() / len;
        let (dc, dp) = (n.dot(c - a), n.dot(p - a));
        (dc >= 0.0 && dp < -reach) || (dc <= 0.0 && dp > reach)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chunks::MAX_TRIANGLES;
    use glam::Vec3;

    /// A chunk of box `min`..`max`.
    fn chunk(min: Vec3, max: Vec3) -> Chunk {
        Chunk {
            first: 0,
            count: 3,
            min,
            max,
            density: 1.0,
        }
    }

    /// An orthographic 4×4 viewport over x, y in 0..4 (one unit a pixel).
    fn grid() -> SampleGrid {
        let view_proj = Mat4::orthographic_rh(0.0, 4.0, 0.0, 4.0, -1.0, 1.0);
        SampleGrid::new(&view_proj, &Mat4::IDENTITY, (4, 4), snap_px(4))
    }

    /// A box between pixel centres covers none; one reaching a centre (or
    /// within the margin of one) covers it; outside the viewport covers
    /// none.
    #[test]
    fn centres_inside_and_out() {
        let g = grid();
        let z = |x0: f32, y0: f32, x1: f32, y1: f32| {
            g.covers_no_sample(&chunk(Vec3::new(x0, y0, 0.0), Vec3::new(x1, y1, 0.0)))
        };
        assert!(z(0.7, 0.7, 1.3, 1.3), "between centres");
        assert!(z(0.7, 1.2, 1.3, 1.8), "a centre's row, not its column");
        assert!(!z(1.2, 1.2, 1.6, 1.6), "holds the centre (1.5, 1.5)");
        assert!(!z(1.4, 1.4, 1.45, 1.45), "within the margin of a centre");
        assert!(z(4.7, 0.0, 6.0, 4.0), "beyond the right edge");
        assert!(
            z(-3.0, -3.0, -0.7, -0.7),
            "beyond the left and bottom edges"
        );
        assert!(!z(-3.0, -3.0, 9.0, 9.0), "covers the viewport");
    }

    /// A box reaching behind a perspective eye proves nothing; in front
    /// and small between centres it proves.
    #[test]
    fn perspective_and_behind() {
        let proj = Mat4::perspective_rh(1.0, 1.0, 0.1, 100.0);
        let view = Mat4::look_at_rh(Vec3::ZERO, -Vec3::Z, Vec3::Y);
        let g = SampleGrid::new(&(proj * view), &Mat4::IDENTITY, (64, 64), snap_px(4));
        let tiny = chunk(
            Vec3::new(0.001, 0.001, -10.0),
            Vec3::new(0.002, 0.002, -10.0),
        );
        // The centre of the view is the corner of four pixels: a speck
        // just beside it covers no centre.
        assert!(g.covers_no_sample(&tiny));
        let behind = chunk(Vec3::new(0.001, 0.001, -10.0), Vec3::new(0.002, 0.002, 1.0));
        assert!(!g.covers_no_sample(&behind));
        let nan = chunk(Vec3::splat(f32::NAN), Vec3::splat(1.0));
        assert!(!g.covers_no_sample(&nan));
    }

    /// The box of `triangles`.
    fn box_of(triangles: &[[Vec3; 3]]) -> Chunk {
        let all = triangles.iter().flatten();
        let min = all.clone().fold(Vec3::INFINITY, |m, p| m.min(*p));
        let max = all.fold(Vec3::NEG_INFINITY, |m, p| m.max(*p));
        chunk(min, max)
    }

    /// Whether the pixel centre `c` lies in the triangle `t` (or on an
    /// edge), in f64: the independent model.
    fn inside(c: [f64; 2], t: &[[f64; 2]; 3]) -> bool {
        let edge = |a: [f64; 2], b: [f64; 2]| {
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        };
        let e = [edge(t[0], t[1]), edge(t[1], t[2]), edge(t[2], t[0])];
        e.iter().all(|v| *v >= 0.0) || e.iter().all(|v| *v <= 0.0)
    }

    /// The triangle test proves only what holds wherever the rasterizer
    /// snaps the vertices, and proves what the box cannot: a thousand
    /// random specks of one to three triangles (some of no area) around a
    /// pixel corner of an orthographic 4×4 viewport. Whenever a speck is
    /// proved empty, no centre of its box lies in any of its triangles
    /// with every vertex moved by up to the snap on each axis (64 random
    /// moves and the unmoved, in f64); a speck with a centre inside is
    /// never proved; and many specks whose box holds a centre are proved.
    #[test]
    fn triangles_prove_only_what_snapping_keeps() {
        let g = grid();
        let snap = snap_px(4) as f64;
        let mut seed = 0x9e37_79b9_u32;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f64 / u32::MAX as f64
        };
        let (mut proved, mut box_held, mut covered) = (0, 0, 0);
        for k in 0..1000 {
            let n = 1 + k % 3;
            let mut tris = Vec::new();
            let at = [1.2 + next() * 1.6, 1.2 + next() * 1.6];
            for _ in 0..n {
                let mut t = [[0.0f64; 2]; 3];
                for v in t.iter_mut() {
                    *v = [at[0] + next() * 0.8 - 0.4, at[1] + next() * 0.8 - 0.4];
                }
                if k % 7 == 0 {
                    t[2] = t[1]; // of no area
                }
                tris.push(t);
            }
            let world: Vec<[Vec3; 3]> = tris
                .iter()
                .map(|t| t.map(|v| Vec3::new(v[0] as f32, v[1] as f32, 0.0)))
                .collect();
            // Back in f64 from what the test sees (the f32 positions).
            let tris: Vec<[[f64; 2]; 3]> = world
                .iter()
                .map(|t| t.map(|v| [v.x as f64, v.y as f64]))
                .collect();
            let b = box_of(&world);
            let centres: Vec<[f64; 2]> = [[1.5, 1.5], [1.5, 2.5], [2.5, 1.5], [2.5, 2.5]]
                .into_iter()
                .filter(|c| {
                    (0..2).all(|a| c[a] >= b.min[a] as f64 - 0.2 && c[a] <= b.max[a] as f64 + 0.2)
                })
                .collect();
            let hit = |t: &[[f64; 2]; 3]| centres.iter().any(|c| inside(*c, t));
            let any_in = tris.iter().any(hit);
            covered += any_in as u32;
            let positions: Vec<Vec3> = world.iter().flatten().copied().collect();
            let indices: Vec<u32> = (0..positions.len() as u32).collect();
            let mesh = SmallMesh::of(&positions, &indices);
            assert_eq!(mesh.triangles.len(), n);
            let is_proved = g.covers_no_sample_of(&b, &mesh);
            if !is_proved {
                continue;
            }
            assert!(
                !any_in,
                "speck {k} covers a centre yet is proved empty: {tris:?}"
            );
            proved += 1;
            box_held += !g.covers_no_sample(&b) as u32;
            for _ in 0..64 {
                for t in &tris {
                    let moved = t.map(|v| {
                        [
                            v[0] + (next() * 2.0 - 1.0) * snap,
                            v[1] + (next() * 2.0 - 1.0) * snap,
                        ]
                    });
                    assert!(
                        !hit(&moved),
                        "speck {k}: a snapped vertex puts a centre inside {moved:?}"
                    );
                }
            }
        }
        eprintln!("{proved} proved ({box_held} whose box holds a centre), {covered} cover one");
        assert!(covered > 50, "the specks reach centres");
        assert!(
            box_held > 100,
            "the triangles prove what boxes cannot: {box_held}"
        );
    }

    /// A small mesh keeps each distinct position once; a mesh of too
    /// many triangles or positions, or an index beyond the positions, is
    /// none (never tested).
    #[test]
    fn small_meshes() {
        let quad = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE];
        let m = SmallMesh::of(&quad, &[0, 1, 2, 2, 1, 3]);
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [2, 1, 3]]);
        let many: Vec<u32> = (0..3 * MAX_TRIANGLES as u32 + 3).map(|i| i % 4).collect();
        assert!(SmallMesh::of(&quad, &many).triangles.is_empty());
        let spread: Vec<Vec3> = (0..MAX_VERTICES + 3)
            .map(|i| Vec3::splat(i as f32))
            .collect();
        let fan: Vec<u32> = (0..MAX_VERTICES as u32 + 3).collect();
        assert!(SmallMesh::of(&spread, &fan[..fan.len() / 3 * 3])
            .triangles
            .is_empty());
        assert!(SmallMesh::of(&quad, &[0, 1, 9]).triangles.is_empty());
    }
}
