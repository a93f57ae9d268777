//! Triangle meshes on the CPU: the vertex format, built-in shapes (the
//! curved ones with coarser levels of detail) and MikkTSpace tangent
//! frames.
//!
//! Invariant: every `Mesh` has finite positions, unit normals, tangents from
//! MikkTSpace with the bitangent sign in `tangent[3]` (±1), and indices in
//! range. Vertices whose MikkTSpace tangents differ (mirror seams) are split.

use std::collections::HashMap;

/// One vertex as the GPU reads it (48 bytes, tightly packed).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub tangent: [f32; 4],
    pub uv: [f32; 2],
}

impl Vertex {
    /// Raw bytes of a vertex slice for upload.
    pub fn as_bytes(v: &[Vertex]) -> &[u8] {
        // SAFETY: `Vertex` is `repr(C)` of f32s with no padding.
        unsafe { std::slice::from_raw_parts(v.as_ptr() as *const u8, std::mem::size_of_val(v)) }
    }
}

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    /// Coarser versions of the same surface, finest first (empty: none).
    /// The built-in sphere and torus have them (the same parametric
    /// surface on coarser grids); meshes from files have none. A renderer
    /// may draw one where its [`Lod::error`] is invisible.
    pub lods: Vec<Lod>,
    /// Joint influences per vertex, for an object with a skin
    /// ([`crate::skin`]); `None`: a rigid mesh.
    pub skin_weights: Option<std::sync::Arc<SkinWeights>>,
    /// Morph targets, for an object whose skin has morph weights
    /// ([`crate::skin`]); `None`: none.
    pub morph: Option<std::sync::Arc<Morph>>,
}

/// A coarser version of a [`Mesh`] (a geometric level of detail).
#[derive(Clone, Debug, Default)]
pub struct Lod {
    /// Its triangles (with no levels of its own).
    pub mesh: Mesh,
    /// An upper bound, in object units, of the distance between each
    /// point of this level and the point of the full mesh with the same
    /// texture coordinates (so of the distance between the two surfaces).
    pub error: f32,
}

/// Built-in shapes, all with UVs spanning [0, tiling].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Square in the XZ plane, normal +Y, side `size`.
    Plane { size: f32 },
    /// UV sphere of radius 1 (UV seam at u = 0).
    Sphere,
    /// Unit cube `[-1,1]^3`, each face with its own `[0,1]` UVs.
    Cube,
    /// Torus with major radius 1 and minor radius `minor`.
    Torus { minor: f32 },
}

struct Tangents<'a> {
    tri: &'a mut [Vertex],
}

impl bevy_mikktspace::Geometry for Tangents<'_> {
    fn num_faces(&self) -> usize {
        self.tri.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.tri[face * 3 + vert].position
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.tri[face * 3 + vert].normal
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.tri[face * 3 + vert].uv
    }
    fn set_tangent_encoded(&mut self, t: [f32; 4], face: usize, vert: usize) {
        self.tri[face * 3 + vert].tangent = t;
    }
}

impl Mesh {
    /// Computes MikkTSpace tangents, splitting vertices where faces disagree.
    /// Degenerate UV triangles get an arbitrary tangent perpendicular to the
    /// normal (never NaN).
    pub fn generate_tangents(&mut self) {
        let mut tri: Vec<Vertex> = self
            .indices
            .iter()
            .map(|&i| self.vertices[i as usize])
            .collect();
        let _ = bevy_mikktspace::generate_tangents(&mut Tangents { tri: &mut tri });
        for v in &mut tri {
            let t = v.tangent;
            let ok = t.iter().all(|x| x.is_finite())
                && (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) > 1e-12;
            if !ok {
                let n = v.normal;
                let a = if n[0].abs() < 0.9 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 1.0, 0.0]
                };
                let d = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
                let mut tt = [a[0] - d * n[0], a[1] - d * n[1], a[2] - d * n[2]];
                let l = (tt[0] * tt[0] + tt[1] * tt[1] + tt[2] * tt[2])
                    .sqrt()
                    .max(1e-12);
                tt.iter_mut().for_each(|x| *x /= l);
                v.tangent = [tt[0], tt[1], tt[2], 1.0];
            }
            v.tangent[3] = if v.tangent[3] < 0.0 { -1.0 } else { 1.0 };
        }
        // Re-weld identical vertices; where per-vertex data rides along
        // (joint influences, morph targets), only corners of the same
        // source vertex, which then keep its data.
        let per_vertex = self.skin_weights.is_some() || self.morph.is_some();
        let mut map: HashMap<([u32; 12], u32), u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut source = Vec::new();
        let mut indices = Vec::with_capacity(tri.len());
        for (v, &s) in tri.into_iter().zip(&self.indices) {
            let key = (bits(&v), if per_vertex { s } else { 0 });
            let idx = *map.entry(key).or_insert_with(|| {
                vertices.push(v);
                source.push(s as usize);
                (vertices.len() - 1) as u32
            });
            indices.push(idx);
        }
        self.vertices = vertices;
        self.indices = indices;
        if let Some(w) = self.skin_weights.take() {
            self.skin_weights = Some(std::sync::Arc::new(SkinWeights {
                joints: source.iter().map(|&s| w.joints[s]).collect(),
                weights: source.iter().map(|&s| w.weights[s]).collect(),
            }));
        }
        if let Some(m) = self.morph.take() {
            self.morph = Some(std::sync::Arc::new(m.remapped(&source)));
        }
    }

    /// A built-in shape with UVs scaled by `tiling`, tangents generated;
    /// the sphere and the torus with their coarser levels.
    pub fn shape(shape: Shape, tiling: f32) -> Mesh {
        let mut m = match shape {
            Shape::Plane { size } => grid(16, 16, |s, t| {
                let p = [(s - 0.5) * size, 0.0, (t - 0.5) * size];
                (p, [0.0, 1.0, 0.0], [s, t])
            }),
            Shape::Sphere => with_lods(64, 32, |s, t| {
                let (phi, theta) = (s * std::f32::consts::TAU, t * std::f32::consts::PI);
                let n = [
                    -phi.cos() * theta.sin(),
                    theta.cos(),
                    phi.sin() * theta.sin(),
                ];
                (n, n, [s, t])
            }),
            Shape::Torus { minor } => with_lods(64, 32, |s, t| {
                let (a, b) = (s * std::f32::consts::TAU, t * std::f32::consts::TAU);
                let n = [a.cos() * b.cos(), b.sin(), -a.sin() * b.cos()];
                let p = [
                    a.cos() * (1.0 + minor * b.cos()),
                    minor * b.sin(),
                    -a.sin() * (1.0 + minor * b.cos()),
                ];
                (p, n, [s, 1.0 - t])
            }),
            Shape::Cube => cube(),
        };
        m.map_uv(|uv| [uv[0] * tiling, uv[1] * tiling]);
        m
    }

    /// Replaces every texture coordinate `uv` by `f(uv)`, in the mesh and
    /// its levels, and generates their tangents again.
    pub fn map_uv(&mut self, f: impl Fn([f32; 2]) -> [f32; 2]) {
        let mut lods = std::mem::take(&mut self.lods);
        let levels = std::iter::once(&mut *self).chain(lods.iter_mut().map(|l| &mut l.mesh));
        for m in levels {
            for v in &mut m.vertices {
                v.uv = f(v.uv);
            }
            m.generate_tangents();
        }
        self.lods = lods;
    }
}

/// The parametric surface `f` on an `nu`×`nv` grid (see [`grid`]) with
/// its coarser levels: the same surface on the grids 2, 4, 8, … times
/// coarser (while at least 4×2 cells). Each coarse cell is a union of
/// fine cells split along the same diagonal, so every fine triangle lies
/// inside one coarse triangle: the difference between the two surfaces at
/// equal (s, t) is linear on each fine triangle and largest at a fine
/// vertex, which is where [`Lod::error`] is measured (in f64, rounded up).
fn with_lods(nu: u32, nv: u32, f: impl Fn(f32, f32) -> ([f32; 3], [f32; 3], [f32; 2])) -> Mesh {
    let mut m = grid(nu, nv, &f);
    let pos = |s: f32, t: f32| {
        let p = f(s, t).0;
        [p[0] as f64, p[1] as f64, p[2] as f64]
    };
    let mut k = 2;
    while nu.is_multiple_of(k) && nv.is_multiple_of(k) && nu / k >= 4 && nv / k >= 2 {
        let (cu, cv) = (nu / k, nv / k);
        let corner = |i: u32, j: u32| pos(i as f32 / cu as f32, j as f32 / cv as f32);
        let mut error = 0.0f64;
        for j in 0..=nv {
            for i in 0..=nu {
                let (ci, cj) = ((i / k).min(cu - 1), (j / k).min(cv - 1));
                let x = (i - ci * k) as f64 / k as f64;
                let y = (j - cj * k) as f64 / k as f64;
                let (a, b) = (corner(ci, cj), corner(ci + 1, cj));
                let (c, d) = (corner(ci, cj + 1), corner(ci + 1, cj + 1));
                // Cells split along b–c (see `grid`).
                let p: [f64; 3] = std::array::from_fn(|n| {
                    if x + y <= 1.0 {
                        a[n] + x * (b[n] - a[n]) + y * (c[n] - a[n])
                    } else {
                        d[n] + (1.0 - x) * (c[n] - d[n]) + (1.0 - y) * (b[n] - d[n])
                    }
                });
                let q = pos(i as f32 / nu as f32, j as f32 / nv as f32);
                let e = (0..3).map(|n| (p[n] - q[n]).powi(2)).sum::<f64>().sqrt();
                error = error.max(e);
            }
        }
        let mut coarse = grid(cu, cv, &f);
        drop_degenerate(&mut coarse);
        m.lods.push(Lod {
            mesh: coarse,
            error: (error * (1.0 + 1e-4) + 1e-6) as f32,
        });
        k *= 2;
    }
    m
}

fn bits(v: &Vertex) -> [u32; 12] {
    let mut k = [0u32; 12];
    let all = v
        .position
        .iter()
        .chain(v.normal.iter())
        .chain(v.tangent.iter())
        .chain(v.uv.iter());
    for (i, x) in all.enumerate() {
        k[i] = x.to_bits();
    }
    k
}

/// A (nu+1)×(nv+1) vertex grid over s,t ∈ [0,1], counter-clockwise seen
/// from the side the normal points to.
fn grid(nu: u32, nv: u32, f: impl Fn(f32, f32) -> ([f32; 3], [f32; 3], [f32; 2])) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=nv {
        for i in 0..=nu {
            let (p, n, uv) = f(i as f32 / nu as f32, j as f32 / nv as f32);
            m.vertices.push(Vertex {
                position: p,
                normal: n,
                tangent: [0.0; 4],
                uv,
            });
        }
    }
    let row = nu + 1;
    for j in 0..nv {
        for i in 0..nu {
            let a = j * row + i;
            let (b, c, d) = (a + 1, a + row, a + row + 1);
            m.indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    fix_winding(&mut m);
    m
}

/// Removes triangles of no area (two corners at one point, as at a
/// sphere's poles): they cover no pixel but cost a coarse level's draw
/// as much as the others. "No area" is relative: the parametric poles
/// meet only to the rounding of sin π, so a triangle whose edges'
/// cross product is under 1e-6 of their lengths' product (a sine of the
/// angle between them under 1e-6) is one.
fn drop_degenerate(m: &mut Mesh) {
    let v = &m.vertices;
    let len2 = |a: [f32; 3]| a.iter().map(|x| (*x as f64).powi(2)).sum::<f64>();
    let keep: Vec<u32> = m
        .indices
        .chunks_exact(3)
        .filter(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| v[i as usize].position);
            let (e1, e2) = (sub(b, a), sub(c, a));
            let area2 = len2(cross(e1, e2));
            area2 > 1e-12 * len2(e1) * len2(e2)
        })
        .flatten()
        .copied()
        .collect();
    m.indices = keep;
}

/// Flips triangles whose geometric normal disagrees with the vertex normals.
fn fix_winding(m: &mut Mesh) {
    for t in m.indices.chunks_mut(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize]);
        let e1 = sub(b.position, a.position);
        let e2 = sub(c.position, a.position);
        let g = cross(e1, e2);
        let n = [
            a.normal[0] + b.normal[0] + c.normal[0],
            a.normal[1] + b.normal[1] + c.normal[1],
            a.normal[2] + b.normal[2] + c.normal[2],
        ];
        if g[0] * n[0] + g[1] * n[1] + g[2] * n[2] < 0.0 {
            t.swap(1, 2);
        }
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn cube() -> Mesh {
    let mut m = Mesh::default();
    // (normal, u axis, v axis): u to the right and v down as seen from outside.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
    ];
    for (n, a, b) in faces {
        let base = m.vertices.len() as u32;
        for (s, t) in [(0.0f32, 0.0f32), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let (x, y) = (2.0 * s - 1.0, 2.0 * t - 1.0);
            let p = [
                n[0] + a[0] * x + b[0] * y,
                n[1] + a[1] * x + b[1] * y,
                n[2] + a[2] * x + b[2] * y,
            ];
            m.vertices.push(Vertex {
                position: p,
                normal: n,
                tangent: [0.0; 4],
                uv: [s, t],
            });
        }
        m.indices
            .extend_from_slice(&[base, base + 2, base + 1, base + 1, base + 2, base + 3]);
    }
    fix_winding(&mut m);
    m
}

/// A normal of unit length (`+y` for a zero or non-finite one), in `f64`
/// so that the sum of squares of `f32` components cannot overflow.
pub(crate) fn unit_normal(n: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = n.map(f64::from);
    let l = (x * x + y * y + z * z).sqrt();
    if l > 1e-12 && l.is_finite() {
        [(x / l) as f32, (y / l) as f32, (z / l) as f32]
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// The joint influences of a mesh's vertices: four joint indices (into
/// the skin of the object drawing it) and four weights per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinWeights {
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
}

/// One morph target: displacements of every vertex's position, normal
/// and tangent (each empty, or one per vertex).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    pub position: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    pub tangent: Vec<[f32; 3]>,
}

/// A mesh's morph targets.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Morph {
    pub targets: Vec<MorphTarget>,
}

impl Morph {
    /// The targets of a mesh whose vertex `i` is vertex `source[i]` of
    /// this one's.
    pub fn remapped(&self, source: &[usize]) -> Morph {
        let pick = |d: &Vec<[f32; 3]>| {
            if d.is_empty() {
                Vec::new()
            } else {
                source.iter().map(|&s| d[s]).collect()
            }
        };
        Morph {
            targets: self
                .targets
                .iter()
                .map(|t| MorphTarget {
                    position: pick(&t.position),
                    normal: pick(&t.normal),
                    tangent: pick(&t.tangent),
                })
                .collect(),
        }
    }

    /// Per target, the largest |position displacement| per axis: a
    /// vertex morphed with weights `w` moves at most `Σ |wₖ| extentₖ`.
    pub fn extents(&self) -> Vec<glam::Vec3> {
        self.targets
            .iter()
            .map(|t| {
                t.position
                    .iter()
                    .fold(glam::Vec3::ZERO, |a, d| a.max(glam::Vec3::from(*d).abs()))
            })
            .collect()
    }
}

/// The box of every vertex of a mesh and its levels (f64), `None` for no
/// vertex.
pub(crate) type MeshBox = Option<(glam::DVec3, glam::DVec3)>;

/// The [`MeshBox`] of `m`.
pub(crate) fn mesh_box(m: &Mesh) -> MeshBox {
    let levels = std::iter::once(m).chain(m.lods.iter().map(|l| &l.mesh));
    let mut it = levels
        .flat_map(|l| l.vertices.iter())
        .map(|v| glam::DVec3::from(v.position.map(f64::from)));
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

/// The eight corners of the box `lo`–`hi`.
pub(crate) fn box_corners(lo: glam::DVec3, hi: glam::DVec3) -> [glam::DVec3; 8] {
    std::array::from_fn(|k| {
        glam::DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_have_valid_frames() {
        for s in [
            Shape::Plane { size: 2.0 },
            Shape::Sphere,
            Shape::Cube,
            Shape::Torus { minor: 0.4 },
        ] {
            let m = Mesh::shape(s, 2.0);
            assert!(!m.indices.is_empty());
            assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
            for v in &m.vertices {
                assert!(v.tangent[3].abs() == 1.0, "{s:?} sign");
                let t = v.tangent;
                let n = v.normal;
                let dot = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
                assert!(dot.abs() < 1e-3, "{s:?}: tangent not orthogonal ({dot})");
            }
        }
    }

    /// No level keeps a triangle of no area: the coarsest sphere is the
    /// octahedron (8 triangles), and every triangle of every level spans
    /// an angle whose sine is above 1e-6.
    #[test]
    fn levels_drop_triangles_of_no_area() {
        for s in [Shape::Sphere, Shape::Torus { minor: 0.4 }] {
            let m = Mesh::shape(s, 2.0);
            assert!(!m.lods.is_empty(), "{s:?}");
            for l in &m.lods {
                for t in l.mesh.indices.chunks_exact(3) {
                    let [a, b, c] =
                        [t[0], t[1], t[2]].map(|i| l.mesh.vertices[i as usize].position);
                    let (e1, e2) = (sub(b, a), sub(c, a));
                    let n = |v: [f32; 3]| v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
                    let sine = n(cross(e1, e2)) / (n(e1) * n(e2));
                    assert!(sine > 1e-6, "{s:?}: a triangle of no area ({sine})");
                }
            }
        }
        let sphere = Mesh::shape(Shape::Sphere, 2.0);
        assert_eq!(sphere.lods.last().unwrap().mesh.indices.len(), 3 * 8);
    }

    #[test]
    fn plane_tangent_follows_u() {
        let m = Mesh::shape(Shape::Plane { size: 2.0 }, 1.0);
        let v = m.vertices[0];
        assert!((v.tangent[0] - 1.0).abs() < 1e-4, "{:?}", v.tangent);
    }
}
