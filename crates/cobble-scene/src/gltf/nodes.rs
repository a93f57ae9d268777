//! The scene graph: each node's parent (at most one, no cycles), the root
//! nodes drawn, each node's rest pose (TRS, or a matrix taken apart), and
//! the walk that flattens every node chain, root first, into
//! [`Motion::nodes`] and gives the objects, camera and lights at their
//! world matrices at t = 0.
//!
//! Invariants: a chain is at most [`MAX_NODE_DEPTH`] nodes; rest poses
//! have translations within ±[`MAX_COORD`], unit rotations and scales of
//! |s| at most `SCALE[1]` per axis (the transform rules of
//! [`crate::validate`], as for a scene file's object: a value outside is
//! an error naming `nodes[k].scale` and so on, never changed; a factor
//! below `SCALE[0]`, 0 included, is used as given with a note, the
//! object flat or invisible); every object's vertices lie
//! within ±[`MAX_COORD`] at t = 0, and all objects together hold at most
//! [`MAX_VERTICES`] vertices and [`MAX_INDICES`] indices (an instanced mesh
//! counted each time).

use std::collections::HashMap;

use glam::{DVec3, Mat3, Mat4, Quat, Vec3, Vec4};

use super::accessors::Components;
use super::animation::{unit_rotation, NodeTracks};
use super::container::Doc;
use crate::anim::{Motion, NodeMotion, Trs};
use crate::error::SceneError;
use crate::limits::{MAX_COORD, MAX_INDICES, MAX_NODE_DEPTH, MAX_VERTICES};
use crate::scene::{Camera, Light, Object};
use crate::skin::{Joint, Skin, SkinWeights, MAX_JOINTS};

/// A node's morph weights: its `weights` and its weights channel's
/// tracks.
type NodeWeights = (Option<Vec<f32>>, Option<Vec<crate::anim::Track<f32>>>);
use crate::validate;
use ::gltf::json;

impl Doc<'_> {
    /// Each node's parent; refuses nodes with two parents and cycles.
    pub(super) fn parents(&self) -> Result<Vec<Option<usize>>, SceneError> {
        let n = self.root.nodes.len();
        let mut parent = vec![None; n];
        for (p, node) in self.root.nodes.iter().enumerate() {
            for (i, c) in node.children.iter().flatten().enumerate() {
                let c = c.value();
                let item = format!("nodes[{p}].children[{i}]");
                let Some(slot) = parent.get_mut(c) else {
                    return Err(self.err(item, format!("node {c} does not exist ({n} nodes)")));
                };
                if let Some(q) = *slot {
                    return Err(self.err(
                        item,
                        format!(
                            "node {c} is already a child of nodes[{q}] (a node has one parent)"
                        ),
                    ));
                }
                *slot = Some(p);
            }
        }
        // 0: not seen, 1: on the current walk up, 2: reaches a root.
        let mut state = vec![0u8; n];
        for start in 0..n {
            let mut walk = Vec::new();
            let mut at = Some(start);
            while let Some(k) = at {
                match state[k] {
                    2 => break,
                    1 => {
                        let p = parent[k].unwrap_or(k);
                        return Err(self.err(
                            format!("nodes[{p}].children"),
                            format!("node {k} is its own ancestor (the children form a cycle)"),
                        ));
                    }
                    _ => {
                        state[k] = 1;
                        walk.push(k);
                        at = parent[k];
                    }
                }
            }
            for k in walk {
                state[k] = 2;
            }
        }
        Ok(parent)
    }

    /// The root nodes drawn: the default scene's, else the first scene's,
    /// else every node without a parent.
    pub(super) fn roots(&mut self, parents: &[Option<usize>]) -> Result<Vec<usize>, SceneError> {
        let scene = match self.root.scene {
            Some(s) => Some(s.value()),
            None if !self.root.scenes.is_empty() => Some(0),
            None => None,
        };
        let Some(s) = scene else {
            self.note("scenes", "none: every node without a parent is drawn");
            return Ok((0..parents.len())
                .filter(|&k| parents[k].is_none())
                .collect());
        };
        if self.root.scenes.len() > 1 {
            self.note(
                "scenes",
                format!(
                    "only scenes[{s}] is drawn ({} scenes)",
                    self.root.scenes.len()
                ),
            );
        }
        let Some(scene) = self.root.scenes.get(s) else {
            return Err(self.err("scene", format!("scene {s} does not exist")));
        };
        let roots: Vec<usize> = scene.nodes.iter().map(|n| n.value()).collect();
        for (i, &r) in roots.iter().enumerate() {
            let item = format!("scenes[{s}].nodes[{i}]");
            match parents.get(r) {
                None => return Err(self.err(item, format!("node {r} does not exist"))),
                Some(Some(p)) => {
                    return Err(self.err(
                        item,
                        format!("node {r} is not a root: it is a child of nodes[{p}]"),
                    ))
                }
                Some(None) => {}
            }
            if roots[..i].contains(&r) {
                return Err(self.err(item, format!("node {r} is listed twice")));
            }
        }
        Ok(roots)
    }

    /// A rest pose's parts checked by the transform rules of
    /// [`validate`]: translation within ±[`MAX_COORD`], a unit rotation,
    /// scales of |s| at most `SCALE[1]` per axis (smaller than
    /// `SCALE[0]`: a note). `item` is the node's JSON path; with `matrix`,
    /// the parts were taken from its `matrix`.
    pub(super) fn check_trs(
        &mut self,
        item: &str,
        matrix: bool,
        (t, r, s): (Vec3, Vec4, Vec3),
    ) -> Result<Trs, SceneError> {
        let at = |part: &str, m: String| match matrix {
            true => self.err(format!("{item}.matrix"), format!("its {part}: {m}")),
            false => self.err(format!("{item}.{part}"), m),
        };
        let translation = validate::coord(t).map_err(|m| at("translation", m))?;
        let rotation = unit_rotation(r)
            .ok_or_else(|| at("rotation", format!("{:?} is not a rotation", r.to_array())))?;
        let scale = validate::scale(s).map_err(|m| at("scale", m))?;
        if let Some(n) = validate::scale_note(scale) {
            match matrix {
                true => self.note(&format!("{item}.matrix"), format!("its scale {n}")),
                false => self.note(&format!("{item}.scale"), n),
            }
        }
        Ok(Trs {
            translation,
            rotation,
            scale,
        })
    }

    /// A node's rest pose (its TRS, or its matrix taken apart).
    pub(super) fn rest(&mut self, n: usize) -> Result<Trs, SceneError> {
        let item = format!("nodes[{n}]");
        let Some(node) = self.root.nodes.get(n) else {
            return Err(self.err(item, "does not exist"));
        };
        if let Some(m) = node.matrix {
            let item = format!("{item}.matrix");
            let mat = Mat4::from_cols_array(&m);
            let (s, r, t) = match mat.to_scale_rotation_translation() {
                (s, r, t) if r.is_finite() => (s, r, t),
                // A zero scale leaves glam no rotation to find.
                _ => take_apart(mat),
            };
            let back = Mat4::from_scale_rotation_translation(s, r, t).to_cols_array();
            let tol = 1e-4 * m.iter().fold(1.0f32, |a, x| a.max(x.abs()));
            let apart = m.iter().all(|x| x.is_finite())
                && s.is_finite()
                && r.is_finite()
                && back.iter().zip(&m).all(|(a, b)| (a - b).abs() <= tol);
            if !apart {
                return Err(self.err(
                    item,
                    "not made of a translation, rotation and scale (a shear or projection, \
                     or not finite)",
                ));
            }
            return self.check_trs(&format!("nodes[{n}]"), true, (t, Vec4::from(r), s));
        }
        let t = Vec3::from(node.translation.unwrap_or([0.0; 3]));
        let r = Vec4::from(node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |q| q.0));
        let s = Vec3::from(node.scale.unwrap_or([1.0; 3]));
        self.check_trs(&item, false, (t, r, s))
    }
}

/// A matrix taken apart as (scale, rotation, translation) when a column
/// of its 3×3 part is zero (a zero scale): the rotation's axes are the
/// other columns' directions, completed to a right-handed frame (any
/// completion gives the same matrix). The caller checks that the parts
/// give the matrix back (no shear).
fn take_apart(m: Mat4) -> (Vec3, Quat, Vec3) {
    let cols = [m.x_axis, m.y_axis, m.z_axis].map(|c| c.truncate());
    let mut s = Vec3::from(cols.map(Vec3::length));
    let mut u = cols.map(Vec3::normalize_or_zero);
    let zero: Vec<usize> = (0..3).filter(|&i| u[i] == Vec3::ZERO).collect();
    match zero[..] {
        [] => {}
        [i] => u[i] = u[(i + 1) % 3].cross(u[(i + 2) % 3]).normalize_or_zero(),
        [i, j] => {
            let k = 3 - i - j;
            let a = u[k].any_orthonormal_vector();
            u[(k + 1) % 3] = a;
            u[(k + 2) % 3] = u[k].cross(a);
        }
        _ => u = [Vec3::X, Vec3::Y, Vec3::Z],
    }
    let mut r = Mat3::from_cols(u[0], u[1], u[2]);
    if r.determinant() < 0.0 {
        s.x = -s.x;
        r.x_axis = -r.x_axis;
    }
    let q = Quat::from_mat3(&r).normalize();
    (s, q, m.w_axis.truncate())
}

/// What the walk of the scene's nodes gives.
pub(super) struct Walked {
    pub(super) objects: Vec<Object>,
    pub(super) camera: Option<Camera>,
    pub(super) lights: Vec<Light>,
    /// Each light's JSON path (`extensions.KHR_lights_punctual.lights[i]`).
    pub(super) light_items: Vec<String>,
    /// Vertices and indices of the objects so far.
    counted: (usize, usize),
}

/// Every node's rest pose and tracks, and the placement of the whole
/// scene (a scene file's `gltf` object), for building node chains.
struct Poses {
    placement: Option<Trs>,
    rests: Vec<Trs>,
    tracks: HashMap<usize, NodeTracks>,
}

impl Poses {
    /// The motion of a node chain (root first, after the placement), and
    /// whether any of its nodes is animated.
    fn motion_of(&self, chain: &[usize]) -> (Vec<NodeMotion>, bool) {
        let mut animated = false;
        let mut nodes: Vec<NodeMotion> = self
            .placement
            .iter()
            .map(|&rest| NodeMotion {
                rest,
                ..Default::default()
            })
            .collect();
        for &n in chain {
            let t = self.tracks.get(&n);
            animated |= t.is_some();
            nodes.push(NodeMotion {
                rest: self.rests[n],
                translation: t.and_then(|t| t.translation.clone()),
                rotation: t.and_then(|t| t.rotation.clone()),
                scale: t.and_then(|t| t.scale.clone()),
            });
        }
        (nodes, animated)
    }
}

impl Doc<'_> {
    /// The objects, first perspective camera and lights of the scene's
    /// node chains, each chain placed by `placement` first.
    pub(super) fn walk(&mut self, placement: Option<Trs>) -> Result<Walked, SceneError> {
        let parents = self.parents()?;
        let roots = self.roots(&parents)?;
        let tracks = self.animation()?;
        let rests = (0..self.root.nodes.len())
            .map(|n| self.rest(n))
            .collect::<Result<Vec<_>, _>>()?;
        let poses = Poses {
            placement,
            rests,
            tracks,
        };
        let mut w = Walked {
            objects: Vec::new(),
            camera: None,
            lights: Vec::new(),
            light_items: Vec::new(),
            counted: (0, 0),
        };
        let mut stack: Vec<(usize, Vec<usize>)> =
            roots.iter().rev().map(|&r| (r, vec![])).collect();
        let mut cameras_seen = 0usize;
        let mut skins: HashMap<usize, std::sync::Arc<Skin>> = HashMap::new();
        while let Some((n, mut chain)) = stack.pop() {
            chain.push(n);
            let item = format!("nodes[{n}]");
            if chain.len() > MAX_NODE_DEPTH {
                return Err(self.err(
                    item,
                    format!("deeper than {MAX_NODE_DEPTH} nodes below its scene's root"),
                ));
            }
            let Some(node) = self.root.nodes.get(n) else {
                return Err(self.err(item, "does not exist"));
            };
            let node_name = node.name.clone().unwrap_or_else(|| item.clone());
            let (mesh, cam, light, skin_index, children) = (
                node.mesh.map(|m| m.value()),
                node.camera.map(|c| c.value()),
                node.extensions
                    .as_ref()
                    .and_then(|e| e.khr_lights_punctual.as_ref())
                    .map(|l| l.light.value()),
                node.skin.map(|s| s.value()),
                node.children.clone().unwrap_or_default(),
            );
            let node_weights = node.weights.clone();
            let (nodes, animated) = poses.motion_of(&chain);
            let motion = Motion {
                nodes,
                local: Mat4::IDENTITY,
            };
            let world = motion.transform_at(0.0);
            let skin = match (skin_index, mesh) {
                (Some(k), Some(_)) => Some(match skins.get(&k) {
                    Some(s) => s.clone(),
                    None => {
                        let s = std::sync::Arc::new(self.skin(k, &parents, &poses)?);
                        skins.insert(k, s.clone());
                        s
                    }
                }),
                _ => None,
            };
            if let Some(m) = mesh {
                let weights = (
                    node_weights.clone(),
                    poses.tracks.get(&n).and_then(|t| t.weights.clone()),
                );
                let placed = (&motion, animated);
                self.node_objects(&mut w, &item, &node_name, m, placed, (skin, &weights))?;
            }
            if let Some(c) = cam {
                cameras_seen += 1;
                if w.camera.is_none() {
                    w.camera = self.camera(&item, c, world, animated)?;
                }
            }
            if let Some(l) = light {
                if let Some((light, litem)) = self.light(&item, l, world, animated)? {
                    w.lights.push(light);
                    w.light_items.push(litem);
                }
            }
            for c in children.iter().rev() {
                stack.push((c.value(), chain.clone()));
            }
        }
        if cameras_seen > 1 && w.camera.is_some() {
            self.note("cameras", "only the first perspective camera is used");
        }
        if w.objects.is_empty() {
            return Err(self.err("scenes", "no triangle primitive to draw"));
        }
        Ok(w)
    }

    /// Primitive `p` of mesh `m` (`mesh`, drawn by node `item` with the
    /// node chain's `motion`) with its morph targets given their weights:
    /// the node's `weights` (else the mesh's, else zeros) and its weights
    /// channel. A skinned primitive's skin gets them; a rigid one becomes
    /// a skin of one joint (the node chain) that every vertex follows.
    /// Targets whose weights are all zero and not animated leave the
    /// primitive as it is.
    #[allow(clippy::type_complexity)]
    fn morphed(
        &mut self,
        item: &str,
        (m, p): (usize, usize),
        mesh: std::sync::Arc<crate::mesh::Mesh>,
        skin: Option<(std::sync::Arc<Skin>, std::sync::Arc<SkinWeights>)>,
        (node_weights, tracks): &NodeWeights,
        motion: &Motion,
    ) -> Result<
        (
            std::sync::Arc<crate::mesh::Mesh>,
            Option<(std::sync::Arc<Skin>, std::sync::Arc<SkinWeights>)>,
        ),
        SceneError,
    > {
        let Some(targets) = mesh
            .morph
            .as_ref()
            .map(|x| x.targets.len())
            .filter(|n| *n > 0)
        else {
            return Ok((mesh, skin));
        };
        let mesh_weights = self.root.meshes.get(m).and_then(|x| x.weights.clone());
        let (default, from) = match (node_weights, mesh_weights) {
            (Some(w), _) => (w.clone(), format!("{item}.weights")),
            (None, Some(w)) => (w, format!("meshes[{m}].weights")),
            (None, None) => (vec![0.0; targets], String::new()),
        };
        if default.len() != targets {
            return Err(self.err(
                from,
                format!(
                    "{} weights for the {targets} morph targets of meshes[{m}].primitives[{p}]",
                    default.len()
                ),
            ));
        }
        if let Some(t) = tracks.as_ref().filter(|t| t.len() != targets) {
            return Err(self.err(
                format!("meshes[{m}].primitives[{p}].targets"),
                format!(
                    "{targets} morph targets, but the node's weights channel animates {} \
                     (every primitive of a mesh has the same targets)",
                    t.len()
                ),
            ));
        }
        if tracks.is_none() && default.iter().all(|w| *w == 0.0) {
            return Ok((mesh, skin));
        }
        let weights = crate::skin::MorphWeights {
            default,
            tracks: match tracks {
                Some(t) => t.iter().cloned().map(Some).collect(),
                None => vec![None; targets],
            },
        };
        Ok(match skin {
            Some((s, w)) => (
                mesh,
                Some((
                    std::sync::Arc::new(Skin {
                        joints: s.joints.clone(),
                        morph: Some(weights),
                    }),
                    w,
                )),
            ),
            None => {
                let n = mesh.vertices.len();
                let w = std::sync::Arc::new(SkinWeights {
                    joints: vec![[0; 4]; n],
                    weights: vec![[1.0, 0.0, 0.0, 0.0]; n],
                });
                let mesh = std::sync::Arc::new(crate::mesh::Mesh {
                    skin_weights: Some(w.clone()),
                    ..(*mesh).clone()
                });
                let joint = Joint {
                    name: item.to_string(),
                    motion: motion.clone(),
                    inverse_bind: Mat4::IDENTITY,
                };
                let skin = Skin {
                    joints: vec![joint],
                    morph: Some(weights),
                };
                (mesh, Some((std::sync::Arc::new(skin), w)))
            }
        })
    }

    /// Skin `k`: each joint's world motion (its node chain from its root,
    /// after the placement) and inverse bind matrix (identity without
    /// `inverseBindMatrices`).
    fn skin(
        &mut self,
        k: usize,
        parents: &[Option<usize>],
        poses: &Poses,
    ) -> Result<Skin, SceneError> {
        let item = format!("skins[{k}]");
        let Some(def) = self.root.skins.get(k) else {
            return Err(self.err(item, "does not exist"));
        };
        let def = def.clone();
        let joints: Vec<usize> = def.joints.iter().map(|j| j.value()).collect();
        if joints.is_empty() || joints.len() > MAX_JOINTS {
            return Err(self.err(
                format!("{item}.joints"),
                format!("{} joints (1 to {MAX_JOINTS})", joints.len()),
            ));
        }
        let inverse_binds = match def.inverse_bind_matrices {
            Some(a) => {
                let user = format!("{item}.inverseBindMatrices");
                let f = self.floats(
                    &user,
                    a.value(),
                    json::accessor::Type::Mat4,
                    Components::Float,
                )?;
                if f.len() < 16 * joints.len() {
                    return Err(self.err(
                        user,
                        format!("{} matrices for {} joints", f.len() / 16, joints.len()),
                    ));
                }
                f.chunks_exact(16).map(Mat4::from_cols_slice).collect()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        let mut out = Skin::default();
        for (i, &n) in joints.iter().enumerate() {
            let jitem = format!("{item}.joints[{i}]");
            if n >= parents.len() {
                return Err(self.err(jitem, format!("node {n} does not exist")));
            }
            let mut chain = vec![n];
            while let Some(p) = parents[*chain.last().unwrap_or(&n)] {
                chain.push(p);
            }
            if chain.len() > MAX_NODE_DEPTH {
                return Err(self.err(
                    jitem,
                    format!("node {n} is deeper than {MAX_NODE_DEPTH} nodes below its root"),
                ));
            }
            chain.reverse();
            let (nodes, _) = poses.motion_of(&chain);
            let name = self.root.nodes[n]
                .name
                .clone()
                .unwrap_or_else(|| format!("nodes[{n}]"));
            out.joints.push(Joint {
                name,
                motion: Motion {
                    nodes,
                    local: Mat4::IDENTITY,
                },
                inverse_bind: inverse_binds[i],
            });
        }
        Ok(out)
    }

    /// The objects of node `item` (named `node_name`) drawing mesh `m`, one
    /// per triangle primitive, with the node chain's motion (and whether
    /// it is animated), posed by `skin` where the primitive has joint
    /// weights.
    fn node_objects(
        &mut self,
        w: &mut Walked,
        item: &str,
        node_name: &str,
        m: usize,
        (motion, animated): (&Motion, bool),
        (skin, morph): (Option<std::sync::Arc<Skin>>, &NodeWeights),
    ) -> Result<(), SceneError> {
        let world = motion.transform_at(0.0);
        let Some(count) = self.root.meshes.get(m).map(|x| x.primitives.len()) else {
            return Err(self.err(format!("{item}.mesh"), format!("mesh {m} does not exist")));
        };
        for p in 0..count {
            let Some((mesh, material, textured)) = self.primitive(m, p)? else {
                continue;
            };
            w.counted.0 += mesh.vertices.len();
            w.counted.1 += mesh.indices.len();
            if w.counted.0 > MAX_VERTICES || w.counted.1 > MAX_INDICES {
                return Err(self.err(
                    item,
                    format!(
                        "the scene's objects hold more than {MAX_VERTICES} vertices or \
                         {MAX_INDICES} indices (instances counted each time)"
                    ),
                ));
            }
            let skin = match (&skin, &mesh.skin_weights) {
                (Some(s), Some(weights)) => Some((s.clone(), weights.clone())),
                (Some(_), None) => {
                    self.note(
                        item,
                        format!(
                            "meshes[{m}].primitives[{p}] has no JOINTS_0/WEIGHTS_0: drawn \
                             unskinned at the node's transform"
                        ),
                    );
                    None
                }
                (None, _) => None,
            };
            let (mesh, skin) = self.morphed(item, (m, p), mesh, skin, morph, motion)?;
            if let Some((s, weights)) = &skin {
                s.check(&mesh, weights)
                    .map_err(|e| self.err(format!("meshes[{m}].primitives[{p}]"), e))?;
            }
            // The positions at t = 0: posed by the skin, or placed by the
            // node's transform.
            let posed = skin
                .as_ref()
                .map(|(s, weights)| crate::skin::pose(&mesh, weights, s, 0.0));
            let (exact, checked) = match &posed {
                Some(p) => (glam::DMat4::IDENTITY, &p.vertices),
                None => (world.as_dmat4(), &mesh.vertices),
            };
            for v in checked {
                let q = exact.transform_point3(DVec3::from(v.position.map(f64::from)));
                if !q.is_finite() || q.abs().max_element() > MAX_COORD as f64 {
                    return Err(self.err(
                        item,
                        format!(
                            "its transforms place the vertex {:?} of meshes[{m}] at {:?}, \
                             outside ±{MAX_COORD:e}",
                            v.position,
                            q.to_array()
                        ),
                    ));
                }
            }
            let material =
                self.material(material, textured, &format!("meshes[{m}].primitives[{p}]"))?;
            let name = if count > 1 {
                format!("{node_name}/{p}")
            } else {
                node_name.to_string()
            };
            let skinned = skin.is_some();
            w.objects.push(Object {
                name,
                mesh,
                material,
                transform: if skinned { Mat4::IDENTITY } else { world },
                uv_max: self.tiling,
                motion: (animated && !skinned).then(|| motion.clone()),
                skin: skin.map(|(s, _)| s),
            });
        }
        Ok(())
    }
}
