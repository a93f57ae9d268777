//! Deforming meshes (docs/gltf.md, "Skins" and "Morph targets"): a mesh's
//! per-vertex joint influences ([`SkinWeights`]) and morph targets
//! ([`Morph`]), an object's [`Skin`] (each joint's motion in world space
//! and its inverse bind matrix, and the morph weights over time), the
//! joint matrices and weights at a time, and the CPU reference of
//! morphing then linear blend skinning that the GPU's `glsl/skin.comp`
//! must reproduce (tests bake a pose with it, [`pose`]).
//!
//! A morphed rigid node is a skin of one joint (its node chain, identity
//! inverse bind) that every vertex follows with weight 1.
//!
//! Invariants (checked by [`Skin::check`], which [`crate::Scene::validate`]
//! calls for every skinned object):
//! - `weights.joints.len() == weights.weights.len() == mesh.vertices.len()`;
//! - every joint index a vertex names with a weight above 0 is below the
//!   skin's joint count, at most [`MAX_JOINTS`];
//! - every weight is finite and non-negative, and a vertex's four sum to
//!   1 within 10⁻³ (a loader normalises them): a skinned position is then
//!   a convex combination of the joints' transforms of the rest position,
//!   so it lies in the union of the joints' boxes of the vertices they
//!   influence ([`joint_boxes`]) — what bounds a posed object for culling
//!   and the shadow maps.
//!
//! The skinned object's world position is `Σ wᵢ Jᵢ p` with `Jᵢ` joint
//! `i`'s world matrix at the time times its inverse bind matrix; the
//! object's own transform is not applied (glTF: the skinned mesh node's
//! transform is ignored). Normals transform with the cofactor of the
//! blended 3×3 part, tangents with the part itself; a blend that mirrors
//! (negative determinant) flips the tangent's handedness sign.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};

use crate::anim::Motion;
use crate::mesh::{Mesh, Vertex};
pub use crate::mesh::{Morph, MorphTarget, SkinWeights};

/// Most joints one skin may have.
pub const MAX_JOINTS: usize = 1024;

/// Morph targets most meshes may have.
pub const MAX_TARGETS: usize = 64;

/// The morph weights of an object over time: per target its default and,
/// where animated, its track.
#[derive(Clone, Debug, Default)]
pub struct MorphWeights {
    pub default: Vec<f32>,
    pub tracks: Vec<Option<crate::anim::Track<f32>>>,
}

impl MorphWeights {
    /// The weights at time `t`, into `out` (cleared first).
    pub fn at(&self, t: f32, out: &mut Vec<f32>) {
        out.clear();
        out.extend(self.default.iter().enumerate().map(|(k, d)| {
            self.tracks
                .get(k)
                .and_then(|x| x.as_ref())
                .map_or(*d, |x| x.sample(t))
        }));
    }

    /// The last key time of any track.
    pub fn end(&self) -> f32 {
        self.tracks
            .iter()
            .flatten()
            .map(|x| x.end())
            .fold(0.0, f32::max)
    }
}

/// One joint of a skin.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The node's name (or JSON path), for messages.
    pub name: String,
    /// Its world transform over time (the node chain, root first).
    pub motion: Motion,
    /// Mesh space to the joint's space at the bind pose.
    pub inverse_bind: Mat4,
}

/// What poses a deforming object: its joints and its morph weights
/// (`None`: the mesh is not morphed).
#[derive(Clone, Debug, Default)]
pub struct Skin {
    pub joints: Vec<Joint>,
    pub morph: Option<MorphWeights>,
}

impl Skin {
    /// Every joint's matrix at time `t` (world at `t` × inverse bind),
    /// into `out` (cleared first).
    pub fn matrices_at(&self, t: f32, out: &mut Vec<Mat4>) {
        out.clear();
        out.extend(
            self.joints
                .iter()
                .map(|j| j.motion.transform_at(t) * j.inverse_bind),
        );
    }

    /// The last key time of any joint's motion or morph weight (0 when
    /// none moves).
    pub fn end(&self) -> f32 {
        let morph = self.morph.as_ref().map_or(0.0, MorphWeights::end);
        self.joints
            .iter()
            .map(|j| j.motion.end())
            .fold(morph, f32::max)
    }

    /// Whether `weights` can be drawn with this skin for `mesh` (the
    /// module's invariants); the message names the first vertex that
    /// breaks one.
    pub fn check(&self, mesh: &Mesh, weights: &SkinWeights) -> Result<(), String> {
        let n = mesh.vertices.len();
        if weights.joints.len() != n || weights.weights.len() != n {
            return Err(format!(
                "{} joint sets and {} weight sets for {n} vertices",
                weights.joints.len(),
                weights.weights.len()
            ));
        }
        if self.joints.is_empty() || self.joints.len() > MAX_JOINTS {
            return Err(format!("{} joints (1 to {MAX_JOINTS})", self.joints.len()));
        }
        self.check_morph(mesh)?;
        for (k, (j, w)) in weights.joints.iter().zip(&weights.weights).enumerate() {
            if w.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(format!(
                    "vertex {k}: weights {w:?} are not finite and non-negative"
                ));
            }
            let sum: f32 = w.iter().sum();
            if (sum - 1.0).abs() > 1e-3 {
                return Err(format!("vertex {k}: weights {w:?} sum to {sum}, not 1"));
            }
            for (i, x) in j.iter().zip(w) {
                if *x > 0.0 && *i as usize >= self.joints.len() {
                    return Err(format!(
                        "vertex {k}: joint {i} of a skin of {} joints",
                        self.joints.len()
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Skin {
    /// The morph rules (with weights): weights for every target of the
    /// mesh (and targets for every weight), finite; each target's arrays empty or
    /// one per vertex, finite; at most [`MAX_TARGETS`].
    fn check_morph(&self, mesh: &Mesh) -> Result<(), String> {
        // Without weights the targets are not applied.
        let Some(w) = &self.morph else {
            return Ok(());
        };
        let targets = mesh.morph.as_ref().map_or(0, |m| m.targets.len());
        let weights = w.default.len();
        if w.tracks.len() != weights {
            return Err(format!(
                "{weights} morph weights but {} tracks",
                w.tracks.len()
            ));
        }
        if targets != weights {
            return Err(format!("{targets} morph targets but {weights} weights"));
        }
        if targets > MAX_TARGETS {
            return Err(format!("{targets} morph targets (at most {MAX_TARGETS})"));
        }
        let (Some(morph), Some(w)) = (&mesh.morph, &self.morph) else {
            return Ok(());
        };
        if let Some(k) = w.default.iter().position(|x| !x.is_finite()) {
            return Err(format!("morph weight {k} is not finite"));
        }
        let n = mesh.vertices.len();
        for (k, t) in morph.targets.iter().enumerate() {
            for (what, d) in [
                ("position", &t.position),
                ("normal", &t.normal),
                ("tangent", &t.tangent),
            ] {
                if !d.is_empty() && d.len() != n {
                    return Err(format!(
                        "morph target {k}: {} {what} displacements for {n} vertices",
                        d.len()
                    ));
                }
                if let Some(v) = d.iter().position(|x| x.iter().any(|c| !c.is_finite())) {
                    return Err(format!(
                        "morph target {k}: {what} displacement {v} is not finite"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `v` (vertex `k` of a mesh with `morph`) displaced by the targets with
/// `weights` (what `glsl/skin.comp` does before skinning).
pub fn morph_vertex(v: &Vertex, k: usize, morph: &Morph, weights: &[f32]) -> Vertex {
    let mut p = Vec3::from(v.position);
    let mut n = Vec3::from(v.normal);
    let mut t = Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
    for (target, w) in morph.targets.iter().zip(weights) {
        if *w == 0.0 {
            continue;
        }
        let d = |a: &Vec<[f32; 3]>| a.get(k).map_or(Vec3::ZERO, |x| Vec3::from(*x) * *w);
        p += d(&target.position);
        n += d(&target.normal);
        t += d(&target.tangent);
    }
    Vertex {
        position: p.to_array(),
        normal: n.to_array(),
        tangent: [t.x, t.y, t.z, v.tangent[3]],
        uv: v.uv,
    }
}

/// The object's mesh posed by `skin` at time `t` on the CPU: morphed by
/// the weights at `t`, then skinned by the joint matrices at `t` (the
/// reference the GPU's posing is compared with).
pub fn pose(mesh: &Mesh, weights: &SkinWeights, skin: &Skin, t: f32) -> Mesh {
    let mut palette = Vec::new();
    skin.matrices_at(t, &mut palette);
    let morphed;
    let source = match (&mesh.morph, &skin.morph) {
        (Some(m), Some(w)) => {
            let mut ws = Vec::new();
            w.at(t, &mut ws);
            morphed = Mesh {
                vertices: mesh
                    .vertices
                    .iter()
                    .enumerate()
                    .map(|(k, v)| morph_vertex(v, k, m, &ws))
                    .collect(),
                indices: mesh.indices.clone(),
                ..Default::default()
            };
            &morphed
        }
        _ => mesh,
    };
    skin_mesh(source, weights, &palette)
}

/// Weights normalised to sum 1 (a loader's step; glTF asks exporters
/// for sums of 1 but 8-bit weights rarely add up exactly), or `None`
/// where they sum to zero or are not finite and non-negative.
pub fn normalised(w: [f32; 4]) -> Option<[f32; 4]> {
    let sum: f32 = w.iter().sum();
    (w.iter().all(|x| x.is_finite() && *x >= 0.0) && sum > 0.0 && sum.is_finite())
        .then(|| w.map(|x| x / sum))
}

/// The blended matrix of one vertex: `Σ wᵢ M[jᵢ]` over its weights
/// above zero.
fn blend(palette: &[Mat4], j: &[u16; 4], w: &[f32; 4]) -> Mat4 {
    let mut m = Mat4::ZERO;
    for (i, x) in j.iter().zip(w) {
        if *x > 0.0 {
            m += palette[*i as usize] * *x;
        }
    }
    m
}

/// One vertex skinned by its blended matrix `m` (what `glsl/skin.comp`
/// computes): position by `m`, normal by the cofactor of its 3×3 part,
/// tangent by the part itself, both normalised (left as they are when
/// zero), the handedness sign flipped where the part mirrors.
pub fn skin_vertex(v: &Vertex, m: &Mat4) -> Vertex {
    let m3 = Mat3::from_mat4(*m);
    let cofactor = Mat3::from_cols(
        m3.y_axis.cross(m3.z_axis),
        m3.z_axis.cross(m3.x_axis),
        m3.x_axis.cross(m3.y_axis),
    );
    let sign = if m3.determinant() < 0.0 { -1.0 } else { 1.0 };
    let unit = |x: Vec3| {
        let l = x.length();
        if l > 0.0 {
            x / l
        } else {
            x
        }
    };
    let n = unit(cofactor * Vec3::from(v.normal) * sign);
    let t = Vec4::from(v.tangent);
    let tt = unit(m3 * t.truncate());
    Vertex {
        position: m.transform_point3(Vec3::from(v.position)).to_array(),
        normal: n.to_array(),
        tangent: [tt.x, tt.y, tt.z, t.w * sign],
        uv: v.uv,
    }
}

/// `mesh` posed by `palette` (the joint matrices, [`Skin::matrices_at`])
/// on the CPU: the reference the GPU's skinning is compared with, and what
/// a framing camera or a vertex-range check sees.
pub fn skin_mesh(mesh: &Mesh, weights: &SkinWeights, palette: &[Mat4]) -> Mesh {
    let vertices = mesh
        .vertices
        .iter()
        .zip(weights.joints.iter().zip(&weights.weights))
        .map(|(v, (j, w))| skin_vertex(v, &blend(palette, j, w)))
        .collect();
    Mesh {
        vertices,
        indices: mesh.indices.clone(),
        ..Default::default()
    }
}

/// Per joint, the box (min, max) of the rest positions of the vertices it
/// influences with a weight above zero (`None` for a joint that
/// influences none): a posed vertex lies in the union of the joints'
/// matrices applied to these boxes (see the module header).
pub fn joint_boxes(
    mesh: &Mesh,
    weights: &SkinWeights,
    joints: usize,
) -> Arc<[Option<(Vec3, Vec3)>]> {
    let mut boxes: Vec<Option<(Vec3, Vec3)>> = vec![None; joints];
    for (v, (j, w)) in mesh
        .vertices
        .iter()
        .zip(weights.joints.iter().zip(&weights.weights))
    {
        let p = Vec3::from(v.position);
        for (i, x) in j.iter().zip(w) {
            if *x <= 0.0 {
                continue;
            }
            if let Some(b) = boxes.get_mut(*i as usize) {
                *b = Some(match *b {
                    Some((lo, hi)) => (lo.min(p), hi.max(p)),
                    None => (p, p),
                });
            }
        }
    }
    boxes.into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{NodeMotion, Trs};

    fn joint(t: Vec3) -> Joint {
        Joint {
            name: "j".into(),
            motion: Motion {
                nodes: vec![NodeMotion {
                    rest: Trs {
                        translation: t,
                        ..Default::default()
                    },
                    ..Default::default()
                }],
                local: Mat4::IDENTITY,
            },
            inverse_bind: Mat4::IDENTITY,
        }
    }

    /// Half-and-half weights between a joint at rest and one moved by
    /// (2, 0, 0) move a vertex by (1, 0, 0); the frame stays unit.
    #[test]
    fn blended_vertex() {
        let skin = Skin {
            joints: vec![joint(Vec3::ZERO), joint(Vec3::new(2.0, 0.0, 0.0))],
            morph: None,
        };
        let mut palette = Vec::new();
        skin.matrices_at(0.0, &mut palette);
        let mesh = Mesh::shape(crate::mesh::Shape::Cube, 1.0);
        let n = mesh.vertices.len();
        let w = SkinWeights {
            joints: vec![[0, 1, 0, 0]; n],
            weights: vec![[0.5, 0.5, 0.0, 0.0]; n],
        };
        skin.check(&mesh, &w).unwrap();
        let posed = skin_mesh(&mesh, &w, &palette);
        for (a, b) in mesh.vertices.iter().zip(&posed.vertices) {
            let d = Vec3::from(b.position) - Vec3::from(a.position);
            assert!((d - Vec3::X).length() < 1e-6, "{d}");
            assert!((Vec3::from(b.normal).length() - 1.0).abs() < 1e-5);
        }
        let boxes = joint_boxes(&mesh, &w, 2);
        assert!(boxes.iter().all(|b| b.is_some()));
    }

    /// Broken weights are refused, naming the vertex.
    #[test]
    fn checks() {
        let skin = Skin {
            joints: vec![joint(Vec3::ZERO)],
            morph: None,
        };
        let mesh = Mesh::shape(crate::mesh::Shape::Cube, 1.0);
        let n = mesh.vertices.len();
        let mut w = SkinWeights {
            joints: vec![[0, 0, 0, 0]; n],
            weights: vec![[1.0, 0.0, 0.0, 0.0]; n],
        };
        skin.check(&mesh, &w).unwrap();
        w.joints[3] = [1, 0, 0, 0];
        assert!(skin
            .check(&mesh, &w)
            .unwrap_err()
            .contains("vertex 3: joint 1"));
        w.joints[3] = [0, 0, 0, 0];
        w.weights[5] = [0.5, 0.0, 0.0, 0.0];
        assert!(skin.check(&mesh, &w).unwrap_err().contains("vertex 5"));
        assert_eq!(normalised([0.0; 4]), None);
        assert_eq!(normalised([2.0, 2.0, 0.0, 0.0]), Some([0.5, 0.5, 0.0, 0.0]));
    }
}
