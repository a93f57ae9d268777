//! Chunks of a mesh for the draw-level LOD (docs/material.md, "Draw-level
//! LOD"): at prepare a large mesh's triangles are grouped into a grid of
//! cells by centroid, the index buffer is reordered so each chunk is one
//! contiguous range, and each chunk keeps its local bounding box and the
//! smallest texel density of its triangles' UVs.

use std::collections::BTreeMap;

use cobble_scene::Mesh;
use glam::{DVec3, Mat4, Vec2, Vec3, Vec4};

use crate::camera::Eye;

/// Meshes with fewer triangles stay one chunk.
const MIN_TRIANGLES: usize = 64;
/// Triangles per chunk aimed at (at least).
const TRIANGLES_PER_CHUNK: usize = 8;
/// Most chunks per mesh.
const MAX_CHUNKS: usize = 64;

/// The most grazing incidence (from the normal, radians) at which the
/// bound still covers coarse derivatives taken between two helper lanes
/// (docs/material.md, "Draw-level LOD"): 89°.
const GRAZING_MAX: f32 = 89.0 * std::f32::consts::PI / 180.0;

/// Mip levels always subtracted from the bound for the shader's f32
/// rounding (the derivatives, `log2`).
const ROUNDING_MARGIN: f32 = 0.01;

/// One contiguous range of an object's reordered index buffer.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chunk {
    /// First index.
    pub first: u32,
    /// Number of indices.
    pub count: u32,
    /// Local (mesh space) bounding box.
    pub min: Vec3,
    /// Local bounding box, upper corner.
    pub max: Vec3,
    /// Smallest texels per local unit over the chunk's triangles in any
    /// direction of the triangle's plane (the smallest singular value of
    /// the UV map scaled by the texture size); 0 if a triangle's UVs are
    /// degenerate.
    pub density: f32,
}

/// The smallest singular value of the map from triangle-plane coordinates
/// (local units) to texels, or `None` for a triangle of no area.
fn min_texel_density(p: [DVec3; 3], uv: [[f64; 2]; 3], tex: [f64; 2]) -> Option<f64> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let l1 = e1.length();
    let n = e1.cross(e2);
    if l1 <= 0.0 || n.length() <= 1e-12 * l1 * e2.length().max(1e-30) {
        return None;
    }
    let a = e1 / l1;
    let b = n.cross(a).normalize();
    // Plane coordinates of the edges: (l1, 0) and (e2.a, e2.b).
    let (a2, b2) = (e2.dot(a), e2.dot(b));
    if b2.abs() <= 0.0 {
        return None;
    }
    let t1 = [
        (uv[1][0] - uv[0][0]) * tex[0],
        (uv[1][1] - uv[0][1]) * tex[1],
    ];
    let t2 = [
        (uv[2][0] - uv[0][0]) * tex[0],
        (uv[2][1] - uv[0][1]) * tex[1],
    ];
    // J = [t1 t2] * inverse([[l1, a2], [0, b2]]).
    let inv = [[1.0 / l1, -a2 / (l1 * b2)], [0.0, 1.0 / b2]];
    let j = [
        [
            t1[0] * inv[0][0] + t2[0] * inv[1][0],
            t1[0] * inv[0][1] + t2[0] * inv[1][1],
        ],
        [
            t1[1] * inv[0][0] + t2[1] * inv[1][0],
            t1[1] * inv[0][1] + t2[1] * inv[1][1],
        ],
    ];
    let f2 = j[0][0].powi(2) + j[0][1].powi(2) + j[1][0].powi(2) + j[1][1].powi(2);
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let disc = (f2 * f2 - 4.0 * det * det).max(0.0).sqrt();
    // σ_min² = (F² − √(F⁴ − 4 det²)) / 2, written without cancellation.
    let smin2 = if f2 + disc > 0.0 {
        2.0 * det * det / (f2 + disc)
    } else {
        0.0
    };
    Some(smin2.max(0.0).sqrt())
}

/// Most triangles a chunk may have to be tested triangle by triangle (a
/// far sphere's coarsest level, the octahedron, has 8).
pub(crate) const MAX_TRIANGLES: usize = 64;

/// Most distinct positions of such a chunk.
pub(crate) const MAX_VERTICES: usize = 64;

/// A chunk small enough to be tested triangle by triangle: its distinct
/// positions and its triangles as indices into them (both empty: too
/// large, never tested).
#[derive(Clone, Debug, Default)]
pub(crate) struct SmallMesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u8; 3]>,
}

/// [`SmallMesh::NONE`], to borrow.
pub(crate) static NO_TRIANGLES: SmallMesh = SmallMesh::NONE;

impl SmallMesh {
    /// None: nothing to test.
    pub const NONE: SmallMesh = SmallMesh {
        positions: Vec::new(),
        triangles: Vec::new(),
    };

    /// The triangles `indices` draw of `positions`, when there are at
    /// most [`MAX_TRIANGLES`] of them over at most [`MAX_VERTICES`]
    /// distinct positions; [`SmallMesh::NONE`] otherwise.
    pub fn of(positions: &[Vec3], indices: &[u32]) -> SmallMesh {
        if indices.len() > 3 * MAX_TRIANGLES {
            return SmallMesh::NONE;
        }
        let mut mesh = SmallMesh::NONE;
        let mut seen: Vec<(u32, u8)> = Vec::new();
        for t in indices.chunks_exact(3) {
            let mut tri = [0u8; 3];
            for (slot, &i) in tri.iter_mut().zip(t) {
                let k = match seen.iter().find(|(j, _)| *j == i) {
                    Some((_, k)) => *k,
                    None => {
                        let Some(&p) = positions.get(i as usize) else {
                            return SmallMesh::NONE;
                        };
                        if mesh.positions.len() == MAX_VERTICES {
                            return SmallMesh::NONE;
                        }
                        mesh.positions.push(p);
                        let k = (mesh.positions.len() - 1) as u8;
                        seen.push((i, k));
                        k
                    }
                };
                *slot = k;
            }
            mesh.triangles.push(tri);
        }
        mesh
    }
}

/// A coarser level of a mesh ([`cobble_scene::Lod`]) as uploaded: one
/// chunk (its index range in the mesh's index buffer, after the full
/// mesh's and finer levels', its box and density) and its error.
#[derive(Clone, Debug)]
pub(crate) struct MeshLevel {
    /// Its indices, box and smallest texel density.
    pub chunk: Chunk,
    /// Largest distance from the full mesh, object units
    /// ([`cobble_scene::Lod::error`]).
    pub error: f32,
    /// Its triangles when they are few ([`SmallMesh::of`]), for
    /// proving which pixel centres it covers.
    pub triangles: std::sync::Arc<SmallMesh>,
}

impl Chunk {
    /// The eight corners of its local box.
    pub fn corners(&self) -> [Vec3; 8] {
        crate::shadows::Bounds {
            min: self.min,
            max: self.max,
        }
        .corners()
    }
}

/// An object's transform with what the bounds of its chunks take from
/// it, computed once per frame (not once per chunk and pass).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Placement {
    /// Object to world.
    pub transform: Mat4,
    /// World to object.
    pub inverse: Mat4,
    /// Upper bound of how much the transform stretches a length
    /// ([`max_singular_value`]).
    pub stretch: f32,
}

impl Placement {
    /// The placement of an object drawn with `transform`.
    pub fn new(transform: Mat4) -> Self {
        Placement {
            transform,
            inverse: transform.inverse(),
            stretch: max_singular_value(glam::Mat3::from_mat4(transform)),
        }
    }
}

/// The union of `chunks`' boxes with their smallest density and every
/// index they cover (their first to their last): a box holding each
/// chunk's, with a density no larger than any chunk's, so any LOD or
/// culling bound of it bounds every chunk's too.
pub(crate) fn union(chunks: &[Chunk]) -> Chunk {
    let mut u = Chunk {
        first: chunks.iter().map(|c| c.first).min().unwrap_or(0),
        count: 0,
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
        density: f32::INFINITY,
    };
    for c in chunks {
        u.count = u.count.max(c.first + c.count - u.first);
        u.min = u.min.min(c.min);
        u.max = u.max.max(c.max);
        u.density = u.density.min(c.density);
    }
    if chunks.is_empty() {
        u.min = Vec3::ZERO;
        u.max = Vec3::ZERO;
        u.density = 0.0;
    }
    u
}

/// Splits `mesh` into chunks (one if `split` is false or the mesh is
/// small) for a height texture of `tex` texels; returns the chunks and the
/// reordered index buffer.
pub(crate) fn split(mesh: &Mesh, tex: [f32; 2], split: bool) -> (Vec<Chunk>, Vec<u32>) {
    let v = &mesh.vertices;
    let tris: Vec<[u32; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let pos = |i: u32| Vec3::from_array(v[i as usize].position);
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for t in &tris {
        for &i in t {
            lo = lo.min(pos(i));
            hi = hi.max(pos(i));
        }
    }
    let extent = (hi - lo).max(Vec3::ZERO);
    let largest = extent.max_element();
    let dims = extent
        .to_array()
        .iter()
        .filter(|&&e| e > largest * 1e-3)
        .count()
        .max(1);
    let target = (tris.len() / TRIANGLES_PER_CHUNK).min(MAX_CHUNKS);
    let grid = if split && tris.len() >= MIN_TRIANGLES && largest > 0.0 {
        ((target as f64).powf(1.0 / dims as f64).floor() as usize).max(1)
    } else {
        1
    };
    let mut cells: BTreeMap<[usize; 3], Vec<[u32; 3]>> = BTreeMap::new();
    for t in &tris {
        let c = (pos(t[0]) + pos(t[1]) + pos(t[2])) / 3.0;
        let mut key = [0usize; 3];
        for (k, key) in key.iter_mut().enumerate() {
            if extent[k] > largest * 1e-3 {
                let f = ((c[k] - lo[k]) / extent[k]).clamp(0.0, 1.0);
                *key = ((f * grid as f32) as usize).min(grid - 1);
            }
        }
        cells.entry(key).or_default().push(*t);
    }
    let texd = [tex[0] as f64, tex[1] as f64];
    let mut chunks = Vec::with_capacity(cells.len());
    let mut indices = Vec::with_capacity(mesh.indices.len());
    for tris in cells.values() {
        let first = indices.len() as u32;
        let (mut cmin, mut cmax) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        let mut density = f64::INFINITY;
        for t in tris {
            indices.extend_from_slice(t);
            let p = t.map(|i| pos(i).as_dvec3());
            let uv = t.map(|i| {
                let uv = v[i as usize].uv;
                [uv[0] as f64, uv[1] as f64]
            });
            for &i in t {
                cmin = cmin.min(pos(i));
                cmax = cmax.max(pos(i));
            }
            if let Some(d) = min_texel_density(p, uv, texd) {
                density = density.min(d);
            }
        }
        chunks.push(Chunk {
            first,
            count: indices.len() as u32 - first,
            min: cmin,
            max: cmax,
            // No triangle of area: it covers no pixel, any density does.
            density: if density.is_finite() {
                density as f32
            } else {
                0.0
            },
        });
    }
    (chunks, indices)
}

/// The camera of one frame as the draw-level LOD bound needs it.
pub(crate) struct LodCamera {
    /// World position.
    position: Vec3,
    /// Unit view direction.
    forward: Vec3,
    /// Orthographic: one pixel is `pixel` world units at every depth.
    ortho: bool,
    /// The clip planes a covered pixel lies inside (world space, inside
    /// where `dot(plane, (p, 1)) >= 0`): near and the four sides, the sides
    /// widened by two pixels.
    planes: [Vec4; 5],
    /// The near plane's corners, widened as the sides.
    near_corners: [Vec3; 4],
    /// Perspective: view-slope step of one pixel (the smaller of its
    /// width and height, 2 tan(fov/2) / height for a centred square-pixel
    /// frustum); orthographic: world units per pixel.
    pixel: f32,
    /// 1 + the largest slope of the frustum's corner rays (widened as the
    /// sides): how much more than `|δ| / z` a displacement δ at view depth
    /// z can move in the image plane.
    corner_slope: f32,
}

impl LodCamera {
    /// The bound's camera for `eye` drawn at `width` × `height`.
    pub fn new(eye: &Eye, width: u32, height: u32) -> Self {
        let (kx, ky) = (1.0 + 4.0 / width as f32, 1.0 + 4.0 / height as f32);
        let r = |i| eye.view_proj.row(i);
        let planes = [
            eye.near_plane(),
            r(3) * kx + r(0),
            r(3) * kx - r(0),
            r(3) * ky + r(1),
            r(3) * ky - r(1),
        ];
        // The window widened about its centre as the side planes are.
        let [lo, hi] = eye.window;
        let (c, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5 * Vec2::new(kx, ky));
        let corners = [
            c - half,
            Vec2::new(c.x + half.x, c.y - half.y),
            Vec2::new(c.x - half.x, c.y + half.y),
            c + half,
        ];
        let near_corners = corners.map(|w| eye.point(eye.near, w));
        let slope = corners.iter().map(|w| w.length()).fold(0.0f32, f32::max);
        let extent = hi - lo;
        LodCamera {
            position: eye.position,
            forward: eye.forward,
            ortho: eye.ortho,
            planes,
            near_corners,
            pixel: (extent.x / width as f32).min(extent.y / height as f32),
            corner_slope: 1.0 + slope,
        }
    }

    /// An upper bound of the pixels a displacement of one world unit can
    /// move at any point of `chunk` drawn with `transform` that lies in
    /// front of the near plane: a displacement δ at view depth z moves the
    /// projected point (x/z, y/z) by at most `|δ| (1 + |x/z| + |y/z|) / z`
    /// ≤ `|δ| corner_slope / z` inside the frustum, one pixel being `z ·
    /// pixel` wide; z is at least the box's smallest view depth. Infinite
    /// when the box reaches the near plane (nothing proved).
    pub fn pixels_per_unit(&self, chunk: &Chunk, transform: &Mat4) -> f32 {
        let mut z_min = f32::INFINITY;
        for c in chunk.corners() {
            let w = transform.transform_point3(c);
            z_min = z_min.min((w - self.position).dot(self.forward));
        }
        let near = self.near_corners[0] - self.position;
        if z_min.is_nan() || z_min <= near.dot(self.forward) || !z_min.is_finite() {
            return f32::INFINITY;
        }
        if self.ortho {
            // A displacement δ moves the projected point by at most |δ|.
            return 1.0 / self.pixel;
        }
        self.corner_slope / (z_min * self.pixel)
    }

    /// A lower bound of the shader's mip level λ over every pixel of
    /// `chunk` drawn with `transform`, in mip levels, the margin
    /// subtracted; `-inf` when nothing can be proved, `+inf` when the
    /// chunk covers no pixel.
    pub fn lod_lower_bound(&self, chunk: &Chunk, placement: &Placement) -> f32 {
        let (transform, stretch) = (&placement.transform, placement.stretch);
        if chunk.density <= 0.0 || stretch <= 0.0 || !stretch.is_finite() {
            return f32::NEG_INFINITY;
        }
        let w: [Vec3; 8] = chunk.corners().map(|c| transform.transform_point3(c));
        // The box's faces (corner indices of quads), clipped to the planes:
        // the vertices of (box ∩ frustum) are theirs, or near-plane corners.
        const FACES: [[usize; 4]; 6] = [
            [0, 1, 3, 2],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 3, 7, 5],
        ];
        let mut z_min = f32::INFINITY;
        let mut ray_max = 0.0f32; // |ray| / view depth
        let mut visit = |p: Vec3| {
            let v = p - self.position;
            let z = v.dot(self.forward);
            z_min = z_min.min(z);
            ray_max = ray_max.max(v.length() / z.max(1e-30));
        };
        // A box inside every plane clips to itself: its corners are the
        // vertices (what clipping each face would return, unchanged).
        let inside = |p: &Vec3| {
            self.planes
                .iter()
                .all(|plane| plane.truncate().dot(*p) + plane.w >= 0.0)
        };
        let faces: &[[usize; 4]] = if w.iter().all(inside) {
            w.iter().copied().for_each(&mut visit);
            &[]
        } else {
            &FACES
        };
        for f in faces {
            let mut poly = Poly::default();
            f.iter().for_each(|&k| poly.push(w[k]));
            for plane in &self.planes {
                poly = clip(&poly, *plane);
                if poly.is_empty() {
                    break;
                }
            }
            if poly.overflow {
                return f32::NEG_INFINITY;
            }
            poly.points().iter().copied().for_each(&mut visit);
        }
        let inv = placement.inverse;
        if !inv.is_finite() {
            return f32::NEG_INFINITY;
        }
        let eps = (chunk.max - chunk.min).max_element() * 1e-4 + 1e-6;
        for c in self.near_corners {
            let l = inv.transform_point3(c);
            if l.cmpge(chunk.min - eps).all() && l.cmple(chunk.max + eps).all() {
                visit(c);
            }
        }
        if z_min == f32::INFINITY {
            return f32::INFINITY;
        }
        if self.ortho {
            // Parallel rays: as a shadow tile's orthographic view.
            return ortho_lod_lower_bound(chunk, placement, self.pixel);
        }
        if z_min.is_nan() || z_min <= 0.0 || !ray_max.is_finite() {
            return f32::NEG_INFINITY;
        }
        // One pixel step moves the surface point at least
        // z · pixel / |ray of the neighbour| (docs/material.md).
        let footprint = self.pixel * z_min / (ray_max + self.pixel);
        let texels = chunk.density / stretch * footprint;
        if texels.is_nan() || texels <= 0.0 || !texels.is_finite() {
            return f32::NEG_INFINITY;
        }
        // Coarse derivatives between helper lanes one pixel off a covered
        // pixel: on a triangle seen at most GRAZING_MAX from its normal their
        // depth is at least z / (1 + pixel / cos GRAZING_MAX).
        let margin = (1.0 + self.pixel / GRAZING_MAX.cos()).log2() + ROUNDING_MARGIN;
        texels.log2() - margin
    }
}

/// A lower bound of the shader's mip level λ over every pixel of `chunk`
/// drawn with `transform` by an orthographic view whose pixels are
/// `pixel` world units wide (a directional light's shadow-map tile): one
/// pixel step moves at least `pixel` along the surface (a projection only
/// shortens lengths), so the footprint holds at least `pixel × density /
/// stretch` texels; UV is affine in screen space on each triangle of an
/// orthographic view, so derivatives are exact and only the rounding
/// margin is subtracted. `-inf` when nothing can be proved.
pub(crate) fn ortho_lod_lower_bound(chunk: &Chunk, placement: &Placement, pixel: f32) -> f32 {
    let stretch = placement.stretch;
    let texels = chunk.density / stretch * pixel;
    if texels.is_nan() || texels <= 0.0 || !texels.is_finite() {
        return f32::NEG_INFINITY;
    }
    texels.log2() - ROUNDING_MARGIN
}

/// An upper bound of the largest singular value of `m` (how much it can
/// stretch a length): the square root of the largest eigenvalue of `mᵀm`
/// by the closed form for symmetric 3×3 matrices, in f64, raised by 10⁻⁶
/// relative for its rounding.
pub(crate) fn max_singular_value(m: glam::Mat3) -> f32 {
    let m = m.as_dmat3();
    let a = m.transpose() * m;
    let (a00, a11, a22) = (a.x_axis.x, a.y_axis.y, a.z_axis.z);
    let (a01, a02, a12) = (a.y_axis.x, a.z_axis.x, a.z_axis.y);
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let top = if p1 == 0.0 {
        a00.max(a11).max(a22)
    } else {
        let q = (a00 + a11 + a22) / 3.0;
        let p2 = (a00 - q).powi(2) + (a11 - q).powi(2) + (a22 - q).powi(2) + 2.0 * p1;
        let p = (p2 / 6.0).sqrt();
        let b = (a - glam::DMat3::from_diagonal(glam::DVec3::splat(q))) * (1.0 / p);
        let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
        q + 2.0 * p * (r.acos() / 3.0).cos()
    };
    (top.max(0.0).sqrt() * (1.0 + 1e-6)) as f32
}

/// Vertices a clipped polygon holds: a quad clipped by the 5 planes of
/// [`LodCamera`] gains at most one per plane; the rest is margin.
const POLY_MAX: usize = 16;

/// A convex polygon on the stack (the bound is computed every frame for
/// every chunk, without allocating). `overflow` records a vertex that did
/// not fit (never for convex input; the bound then proves nothing).
#[derive(Clone, Copy)]
struct Poly {
    v: [Vec3; POLY_MAX],
    n: usize,
    overflow: bool,
}

impl Default for Poly {
    fn default() -> Self {
        Poly {
            v: [Vec3::ZERO; POLY_MAX],
            n: 0,
            overflow: false,
        }
    }
}

impl Poly {
    fn push(&mut self, p: Vec3) {
        if self.n < POLY_MAX {
            self.v[self.n] = p;
            self.n += 1;
        } else {
            self.overflow = true;
        }
    }

    fn points(&self) -> &[Vec3] {
        &self.v[..self.n]
    }

    fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// `poly` clipped to the half-space `dot(plane, (p, 1)) >= 0`
/// (Sutherland–Hodgman).
fn clip(poly: &Poly, plane: Vec4) -> Poly {
    let d = |p: Vec3| plane.truncate().dot(p) + plane.w;
    let mut out = Poly {
        overflow: poly.overflow,
        ..Poly::default()
    };
    let pts = poly.points();
    for (i, &a) in pts.iter().enumerate() {
        let b = pts[(i + 1) % pts.len()];
        let (da, db) = (d(a), d(b));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// The least and greatest corner of every chunk's box taken to the world
/// by `transform`.
pub(crate) fn world_box(chunks: &[Chunk], transform: &Mat4) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for c in chunks {
        for p in c.corners() {
            let w = transform.transform_point3(p);
            min = min.min(w);
            max = max.max(w);
        }
    }
    (min, max)
}

/// Whether `chunk`'s box, taken to clip space by `to_clip`, lies entirely
/// beyond one of the side planes (x = ±w, y = ±w): then no triangle of it
/// reaches the viewport, whatever its depth. Clip coordinates are linear
/// in the position, so eight corners beyond one plane put the whole box
/// beyond it (conservative: a box straddling the view is never culled).
pub(crate) fn outside_clip_xy(chunk: &Chunk, to_clip: &Mat4) -> bool {
    let mut out = [true; 4];
    for p in chunk.corners() {
        let c = *to_clip * p.extend(1.0);
        if !c.is_finite() {
            return false;
        }
        out[0] &= c.x > c.w;
        out[1] &= c.x < -c.w;
        out[2] &= c.y > c.w;
        out[3] &= c.y < -c.w;
    }
    out.iter().any(|o| *o)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square mapped to 0..1 UV at 512² texels has 512 texels per
    /// unit in every direction.
    #[test]
    fn density_of_a_square() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Z];
        let d = min_texel_density(p, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [512.0, 512.0]);
        assert!((d.unwrap() - 512.0).abs() < 1e-9);
        // Stretched: 2 UV units along x, 1 along z: the smallest is 512.
        let d = min_texel_density(p, [[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]], [512.0, 512.0]);
        assert!((d.unwrap() - 512.0).abs() < 1e-9);
        let d = min_texel_density(p, [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]], [512.0, 512.0]);
        assert_eq!(d, Some(0.0));
    }

    /// The stretch bound is the largest singular value: 1 for a rotation,
    /// the largest scale for a scaled rotation.
    #[test]
    fn stretch_of_transforms() {
        let r = glam::Mat3::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0);
        assert!((max_singular_value(r) - 1.0).abs() < 1e-5);
        let s = r * glam::Mat3::from_diagonal(Vec3::new(0.5, 3.0, -2.0));
        assert!((max_singular_value(s) - 3.0).abs() < 1e-5);
        assert!((max_singular_value(glam::Mat3::IDENTITY) - 1.0).abs() < 1e-5);
        // Shear: at least every column's length.
        let sh = glam::Mat3::from_cols(Vec3::X, Vec3::new(2.0, 1.0, 0.0), Vec3::Z);
        assert!(max_singular_value(sh) >= sh.y_axis.length());
    }

    /// The built-in plane splits into an 8×8 grid covering every triangle.
    #[test]
    fn plane_splits_into_a_grid() {
        let mesh = Mesh::shape(cobble_scene::mesh::Shape::Plane { size: 2.0 }, 2.0);
        let (chunks, indices) = split(&mesh, [512.0, 512.0], true);
        assert_eq!(chunks.len(), 64);
        assert_eq!(indices.len(), mesh.indices.len());
        assert_eq!(
            chunks.iter().map(|c| c.count).sum::<u32>() as usize,
            indices.len()
        );
        let (one, _) = split(&mesh, [512.0, 512.0], false);
        assert_eq!(one.len(), 1);
    }
}
