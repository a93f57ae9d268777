//! Meshes: each triangle primitive as a [`Mesh`] (positions, UVs ×
//! tiling, normals, flat ones where the primitive has none, and tangents,
//! the file's or MikkTSpace's), built once per (mesh, primitive).
//!
//! Invariants: meshes returned satisfy the [`Mesh`] invariants; indices are
//! in range and a multiple of three; positions, and UVs × tiling, lie
//! within ±[`MAX_COORD`]; a primitive that is not a triangle list, has no
//! POSITION or no triangles is skipped with a note.

use ::gltf::json;
use glam::Vec3;
use json::validation::Checked;

use super::accessors::Components;
use super::container::{Doc, Primitive};
use crate::error::SceneError;
use crate::limits::{MAX_COORD, MAX_VERTICES};
use crate::mesh::{unit_normal, Mesh, Vertex};
use crate::skin::MAX_TARGETS;

/// A primitive's vertex attributes as read, each as long as `positions`.
struct Attributes {
    positions: Vec<[f32; 3]>,
    /// The material's texture coordinates (TEXCOORD_n, mapped by
    /// `KHR_texture_transform`: `uvmap`), or zeros where the primitive
    /// has none (`textured`).
    uvs: Vec<[f32; 2]>,
    /// The name of the set read (`TEXCOORD_0`, …), for messages.
    uv_set: String,
    /// Whether the primitive has the set.
    textured: bool,
    /// Whether the mapping turns the UV axes (the file's tangents then do
    /// not follow the mapped UVs).
    turned: bool,
    normals: Option<Vec<[f32; 3]>>,
    tangents: Option<Vec<[f32; 4]>>,
    /// JOINTS_0 and WEIGHTS_0 (weights normalised), when both are there.
    skin: Option<Influences>,
    /// The morph targets' POSITION, NORMAL and TANGENT displacements.
    morph: Displacements,
}

/// Per morph target, its POSITION, NORMAL and TANGENT displacements.
type Displacements = Vec<[Option<Vec<[f32; 3]>>; 3]>;

/// Four joint indices and four weights per vertex.
type Influences = (Vec<[u16; 4]>, Vec<[f32; 4]>);

impl Doc<'_> {
    /// Mesh `m`'s primitive `p` (cached): `None` when it is skipped.
    pub(super) fn primitive(
        &mut self,
        m: usize,
        p: usize,
    ) -> Result<Option<Primitive>, SceneError> {
        if let Some(done) = self.primitives.get(&(m, p)) {
            return Ok(done.clone());
        }
        let built = self.build_primitive(m, p)?;
        self.primitives.insert((m, p), built.clone());
        Ok(built)
    }

    fn build_primitive(&mut self, m: usize, p: usize) -> Result<Option<Primitive>, SceneError> {
        use json::mesh::Mode;
        let item = format!("meshes[{m}].primitives[{p}]");
        let Some(mesh) = self.root.meshes.get(m) else {
            return Err(self.err(format!("meshes[{m}]"), "does not exist"));
        };
        let name = mesh.name.clone().unwrap_or_else(|| format!("meshes[{m}]"));
        let Some(prim) = mesh.primitives.get(p) else {
            return Err(self.err(item, "does not exist"));
        };
        let prim = prim.clone();
        match prim.mode {
            Checked::Valid(Mode::Triangles) => {}
            Checked::Valid(mode) => {
                self.note(
                    &item,
                    format!("skipped: mode {mode:?}; only triangle lists are drawn"),
                );
                return Ok(None);
            }
            Checked::Invalid => return Err(self.err(format!("{item}.mode"), "unknown mode")),
        }
        let Some(attrs) = self.attributes(&item, &name, &prim)? else {
            return Ok(None);
        };
        let Some(indices) = self.triangles(&item, &prim, attrs.positions.len())? else {
            return Ok(None);
        };
        self.check_coordinates(&item, &attrs)?;
        let colors = json::mesh::Semantic::Colors(0);
        if prim.attributes.contains_key(&Checked::Valid(colors)) {
            self.note(&item, "COLOR_0 ignored");
        }
        let textured = attrs.textured;
        let out = self.assemble(&item, attrs, indices);
        Ok(Some((
            out.into(),
            prim.material.map(|i| i.value()),
            textured,
        )))
    }

    /// The primitive's POSITION, TEXCOORD_0, NORMAL and TANGENT (`None`:
    /// skipped, without POSITION), each as long as POSITION.
    fn attributes(
        &mut self,
        item: &str,
        name: &str,
        prim: &json::mesh::Primitive,
    ) -> Result<Option<Attributes>, SceneError> {
        use json::mesh::Semantic;
        let mapping = self.uv_mapping(prim.material.map(|m| m.value()))?;
        let attr = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
        let attr_item = |s: &str| format!("{item}.attributes.{s}");
        let Some(pos) = attr(Semantic::Positions) else {
            self.note(item, "skipped: no POSITION");
            return Ok(None);
        };
        let positions: Vec<[f32; 3]> =
            self.vectors(&attr_item("POSITION"), pos, Components::Float)?;
        let n = positions.len();
        if n > MAX_VERTICES {
            return Err(self.err(
                attr_item("POSITION"),
                format!("{n} vertices, more than the {MAX_VERTICES} accepted"),
            ));
        }
        let same = |s: &str, len: usize| -> Result<(), SceneError> {
            if len == n {
                Ok(())
            } else {
                Err(self.err(
                    attr_item(s),
                    format!("{len} elements, but POSITION has {n}"),
                ))
            }
        };
        let set = format!("TEXCOORD_{}", mapping.set);
        let uv = attr(Semantic::TexCoords(mapping.set));
        let uvs: Vec<[f32; 2]> = match uv {
            Some(uv) => {
                let v: Vec<[f32; 2]> = self.vectors(&attr_item(&set), uv, Components::Unsigned)?;
                same(&set, v.len())?;
                v.into_iter().map(|t| mapping.apply(t)).collect()
            }
            None => vec![[0.0; 2]; n],
        };
        let normals = match attr(Semantic::Normals) {
            Some(a) => {
                let v: Vec<[f32; 3]> = self.vectors(&attr_item("NORMAL"), a, Components::Float)?;
                same("NORMAL", v.len())?;
                Some(v)
            }
            None => None,
        };
        let tangents = match (attr(Semantic::Tangents), &normals) {
            (Some(a), Some(_)) => {
                let v: Vec<[f32; 4]> = self.vectors(&attr_item("TANGENT"), a, Components::Float)?;
                same("TANGENT", v.len())?;
                Some(v)
            }
            (Some(_), None) => {
                self.note(
                    item,
                    "TANGENT ignored: without NORMAL, flat normals and MikkTSpace tangents are computed",
                );
                None
            }
            (None, _) => None,
        };
        let skin = self.influences(item, prim, n)?;
        let morph = self.targets(item, prim, n)?;
        if uv.is_none() {
            self.note(
                &format!("{item}.attributes"),
                format!(
                    "mesh `{name}` has no {set} (its material's texture coordinates): drawn \
                     with its material's factors only (no texture, no relief)"
                ),
            );
        }
        Ok(Some(Attributes {
            positions,
            uvs,
            uv_set: set,
            textured: uv.is_some(),
            turned: mapping.turns_axes(),
            normals,
            tangents,
            skin,
            morph,
        }))
    }

    /// The primitive's morph targets over `n` vertices: each target's
    /// POSITION, NORMAL and TANGENT displacements (FLOAT or normalized
    /// integers), at most [`MAX_TARGETS`].
    fn targets(
        &mut self,
        item: &str,
        prim: &json::mesh::Primitive,
        n: usize,
    ) -> Result<Displacements, SceneError> {
        let targets = prim.targets.clone().unwrap_or_default();
        if targets.len() > MAX_TARGETS {
            return Err(self.err(
                format!("{item}.targets"),
                format!("{} morph targets (at most {MAX_TARGETS})", targets.len()),
            ));
        }
        let mut out = Vec::with_capacity(targets.len());
        for (k, t) in targets.iter().enumerate() {
            let read = |what: &str, a: Option<json::Index<json::Accessor>>| {
                let Some(a) = a else {
                    return Ok(None);
                };
                let user = format!("{item}.targets[{k}].{what}");
                let v: Vec<[f32; 3]> = self.vectors(&user, a.value(), Components::Signed)?;
                if v.len() != n {
                    return Err(
                        self.err(user, format!("{} elements, but POSITION has {n}", v.len()))
                    );
                }
                Ok(Some(v))
            };
            out.push([
                read("POSITION", t.positions)?,
                read("NORMAL", t.normals)?,
                read("TANGENT", t.tangents)?,
            ]);
        }
        Ok(out)
    }

    /// The primitive's JOINTS_0 and WEIGHTS_0 over `n` vertices, weights
    /// normalised to sum 1 (`None` without them; further sets are noted
    /// and ignored). A joint index beyond 16 bits, or weights that sum
    /// to zero, are errors naming the attribute and the vertex.
    fn influences(
        &mut self,
        item: &str,
        prim: &json::mesh::Primitive,
        n: usize,
    ) -> Result<Option<Influences>, SceneError> {
        use json::mesh::Semantic;
        let attr = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
        let (joints, weights) = match (attr(Semantic::Joints(0)), attr(Semantic::Weights(0))) {
            (Some(j), Some(w)) => (j, w),
            (None, None) => return Ok(None),
            (j, _) => {
                let (has, lacks) = match j {
                    Some(_) => ("JOINTS_0", "WEIGHTS_0"),
                    None => ("WEIGHTS_0", "JOINTS_0"),
                };
                return Err(self.err(
                    format!("{item}.attributes.{has}"),
                    format!("{has} without {lacks}"),
                ));
            }
        };
        if attr(Semantic::Joints(1)).is_some() || attr(Semantic::Weights(1)).is_some() {
            self.note(
                &format!("{item}.attributes"),
                "JOINTS_1/WEIGHTS_1 ignored: the first four influences of each vertex are used",
            );
        }
        let at = |s: &str| format!("{item}.attributes.{s}");
        let j: Vec<[f32; 4]> = self.vectors(&at("JOINTS_0"), joints, Components::Index)?;
        let w: Vec<[f32; 4]> = self.vectors(&at("WEIGHTS_0"), weights, Components::Unsigned)?;
        for (name, len) in [("JOINTS_0", j.len()), ("WEIGHTS_0", w.len())] {
            if len != n {
                return Err(self.err(at(name), format!("{len} elements, but POSITION has {n}")));
            }
        }
        let mut out_j = Vec::with_capacity(n);
        let mut out_w = Vec::with_capacity(n);
        for (k, (j, w)) in j.iter().zip(&w).enumerate() {
            if let Some(x) = j.iter().find(|x| **x > u16::MAX as f32) {
                return Err(self.err(
                    at("JOINTS_0"),
                    format!("element {k}: joint {x} beyond 65535"),
                ));
            }
            let Some(w) = crate::skin::normalised(*w) else {
                return Err(self.err(
                    at("WEIGHTS_0"),
                    format!("element {k}: weights {w:?} sum to zero"),
                ));
            };
            out_j.push(j.map(|x| x as u16));
            out_w.push(w);
        }
        Ok(Some((out_j, out_w)))
    }

    /// The primitive's triangle list over `n` vertices (its indices, or
    /// the vertices in order); `None`: skipped, no triangles.
    fn triangles(
        &mut self,
        item: &str,
        prim: &json::mesh::Primitive,
        n: usize,
    ) -> Result<Option<Vec<u32>>, SceneError> {
        let indices = match prim.indices {
            Some(i) => {
                let idx = self.indices(&format!("{item}.indices"), i.value())?;
                if let Some((k, &x)) = idx.iter().enumerate().find(|(_, &x)| x as usize >= n) {
                    return Err(self.err(
                        format!("{item}.indices"),
                        format!("index {x} (element {k}) out of range for {n} vertices"),
                    ));
                }
                idx
            }
            None => (0..n as u32).collect(),
        };
        if indices.len() % 3 != 0 {
            return Err(self.err(
                if prim.indices.is_some() {
                    format!("{item}.indices")
                } else {
                    format!("{item}.attributes.POSITION")
                },
                format!(
                    "{} vertices of triangles is not a multiple of 3",
                    indices.len()
                ),
            ));
        }
        if indices.is_empty() {
            self.note(item, "skipped: no triangles");
            return Ok(None);
        }
        Ok(Some(indices))
    }

    /// Positions, and UVs × tiling, within ±[`MAX_COORD`].
    fn check_coordinates(&self, item: &str, attrs: &Attributes) -> Result<(), SceneError> {
        let tiling = self.tiling;
        for (k, q) in attrs.positions.iter().enumerate() {
            if q.iter().any(|x| x.abs() > MAX_COORD) {
                return Err(self.err(
                    format!("{item}.attributes.POSITION"),
                    format!("vertex {k} ({q:?}) is outside ±{MAX_COORD:e}"),
                ));
            }
        }
        for (k, t) in attrs.uvs.iter().enumerate() {
            if t.iter()
                .any(|x| !(x * tiling).is_finite() || (x * tiling).abs() > MAX_COORD)
            {
                return Err(self.err(
                    format!("{item}.attributes.{}", attrs.uv_set),
                    format!(
                        "element {k} ({t:?}, after any KHR_texture_transform) times tiling \
                         {tiling} is outside ±{MAX_COORD:e}"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The mesh of checked attributes and triangles: flat normals where
    /// there are none, the file's tangents where all are usable, else
    /// MikkTSpace's.
    fn assemble(&mut self, item: &str, attrs: Attributes, indices: Vec<u32>) -> Mesh {
        let tiling = self.tiling;
        let (positions, uvs) = (&attrs.positions, &attrs.uvs);
        let vertex = |k: usize, normal: [f32; 3]| Vertex {
            position: positions[k],
            normal,
            tangent: [0.0; 4],
            uv: [uvs[k][0] * tiling, uvs[k][1] * tiling],
        };
        let mut out = Mesh::default();
        // Which source vertex each vertex of the mesh is.
        let mut source: Vec<u32> = Vec::new();
        match &attrs.normals {
            Some(ns) => {
                out.vertices = (0..positions.len())
                    .map(|k| vertex(k, unit_normal(ns[k])))
                    .collect();
                source = (0..positions.len() as u32).collect();
                out.indices = indices;
            }
            None => {
                // Flat normals (the format's rule): each triangle its own
                // corners, with the normal of its winding.
                for t in indices.chunks_exact(3) {
                    let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i as usize]));
                    let face = unit_normal((b - a).cross(c - a).to_array());
                    for &i in t {
                        out.indices.push(out.vertices.len() as u32);
                        out.vertices.push(vertex(i as usize, face));
                        source.push(i);
                    }
                }
            }
        }
        if !attrs.morph.is_empty() {
            if attrs.normals.is_none() && attrs.morph.iter().any(|t| t[1].is_some()) {
                self.note(
                    &format!("{item}.targets"),
                    "NORMAL displacements ignored: without NORMAL, flat normals are computed",
                );
            }
            let pick = |d: &Option<Vec<[f32; 3]>>| {
                d.as_ref()
                    .map(|d| source.iter().map(|&k| d[k as usize]).collect())
                    .unwrap_or_default()
            };
            let flat = attrs.normals.is_none();
            out.morph = Some(std::sync::Arc::new(crate::skin::Morph {
                targets: attrs
                    .morph
                    .iter()
                    .map(|[p, n, t]| crate::skin::MorphTarget {
                        position: pick(p),
                        normal: if flat { Vec::new() } else { pick(n) },
                        tangent: pick(t),
                    })
                    .collect(),
            }));
        }
        if let Some((j, w)) = &attrs.skin {
            out.skin_weights = Some(std::sync::Arc::new(crate::skin::SkinWeights {
                joints: source.iter().map(|&k| j[k as usize]).collect(),
                weights: source.iter().map(|&k| w[k as usize]).collect(),
            }));
        }
        self.tangents(item, &attrs, &mut out);
        out
    }

    /// The file's tangents of `attrs` where they are usable (finite, of
    /// nonzero length, and the texture axes not turned by a transform),
    /// else MikkTSpace tangents of `out`, each fallback noted.
    fn tangents(&mut self, item: &str, attrs: &Attributes, out: &mut Mesh) {
        if attrs.turned && attrs.tangents.is_some() {
            self.note(
                &format!("{item}.attributes.TANGENT"),
                "KHR_texture_transform turns the texture axes: MikkTSpace tangents of the \
                 mapped UVs are computed instead",
            );
        }
        let given = attrs.tangents.as_ref().filter(|_| !attrs.turned);
        let usable = given.and_then(|ts| {
            ts.iter()
                .map(|t| {
                    let v = Vec3::new(t[0], t[1], t[2]);
                    let l = v.length();
                    (t[3].is_finite() && l.is_finite() && l > 1e-6).then(|| {
                        let v = v / l;
                        [v.x, v.y, v.z, gltf_handedness(t[3])]
                    })
                })
                .collect::<Option<Vec<_>>>()
        });
        match usable {
            Some(ts) => {
                for (v, t) in out.vertices.iter_mut().zip(ts) {
                    v.tangent = t;
                }
            }
            None => {
                if given.is_some() {
                    self.note(
                        &format!("{item}.attributes.TANGENT"),
                        "a tangent of zero length: MikkTSpace tangents are computed instead",
                    );
                }
                out.generate_tangents();
            }
        }
    }
}

/// cobble's bitangent sign (`tangent.w`) for a glTF file's `w`. glTF's
/// bitangent `cross(N, T) · w` is the normal map's +Y, which is image-up:
/// toward decreasing `v` (glTF's texture coordinates run top-down, like
/// cobble's), `−∂P/∂v`. cobble's (MikkTSpace over the same coordinates,
/// docs/material.md, "Conventions") is `+∂P/∂v`, so the sign flips: a
/// file's tangents and the ones cobble generates give the same frame.
fn gltf_handedness(w: f32) -> f32 {
    if w < 0.0 {
        1.0
    } else {
        -1.0
    }
}
