//! Sample coverage: proving on the CPU that a box drawn with a transform
//! covers no pixel centre of a viewport, so that drawing it could not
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
//!   rasterizer's sub-pixel grid (Vulkan guarantees at least 4 bits: at
//!   most 1/32 pixel) and by the f32 rounding of both the GPU's and this
//!   module's transform (bounded from the magnitudes involved), so "no
//!   centre in it" is a proof; a box that reaches behind the eye, or a
//!   non-finite value, proves nothing.

use glam::{Mat4, Vec2, Vec4};

use crate::chunks::Chunk;

/// Pixels the rectangle is always widened by: the sub-pixel snapping
/// (≤ 1/32 pixel at Vulkan's minimum 4 bits) with room to spare.
const SNAP_MARGIN_PX: f32 = 0.125;

/// Relative rounding allowed per clip coordinate, as a multiple of f32's
/// epsilon times the magnitudes summed: the GPU's two products (model,
/// then view-projection) and this module's product of the two matrices
/// and its own product, each a few roundings, with room to spare.
const ROUNDING_EPS: f32 = 64.0 * f32::EPSILON;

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
    /// viewport of `size` pixels.
    pub fn new(view_proj: &Mat4, model: &Mat4, size: (u32, u32)) -> Self {
        SampleGrid {
            to_clip: *view_proj * *model,
            abs: abs(view_proj) * abs(model),
            size: Vec2::new(size.0 as f32, size.1 as f32),
        }
    }

    /// Whether `chunk`'s box is proved to cover no pixel centre of the
    /// viewport (see the module header); `false` when nothing is proved.
    pub fn covers_no_sample(&self, chunk: &Chunk) -> bool {
        let magnitude = chunk.min.abs().max(chunk.max.abs());
        let bound = self.abs * magnitude.extend(1.0);
        let delta = bound * ROUNDING_EPS;
        let half = self.size * 0.5;
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        let mut margin = Vec2::splat(SNAP_MARGIN_PX);
        for p in chunk.corners() {
            let c: Vec4 = self.to_clip * p.extend(1.0);
            // In front of the eye by more than the rounding of w.
            if !c.is_finite() || c.w <= delta.w {
                return false;
            }
            let w = c.w - delta.w;
            let ndc = Vec2::new(c.x, c.y) / c.w;
            // |x/w − x'/w'| ≤ (δx + |x/w| δw) / (w − δw).
            let err = (Vec2::new(delta.x, delta.y) + ndc.abs() * delta.w) / w;
            margin = margin.max(err * half);
            let f = (ndc + 1.0) * half;
            lo = lo.min(f);
            hi = hi.max(f);
        }
        if !(lo.is_finite() && hi.is_finite() && margin.is_finite()) {
            return false;
        }
        // Centres k + ½ for k in 0..size inside [lo − m, hi + m].
        let first = (lo - margin - 0.5).ceil().max(Vec2::ZERO);
        let last = (hi + margin - 0.5).floor().min(self.size - 1.0);
        first.x > last.x || first.y > last.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        SampleGrid::new(&view_proj, &Mat4::IDENTITY, (4, 4))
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
        let g = SampleGrid::new(&(proj * view), &Mat4::IDENTITY, (64, 64));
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
}
