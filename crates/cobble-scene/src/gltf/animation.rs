//! Animation: the first animation's translation, rotation and scale
//! channels as per-node tracks, looping with the animation's duration.
//!
//! Invariants: every track's keys are finite, with translations within
//! ±[`MAX_COORD`], unit rotations and scales of |s| at most
//! `SCALE[1]` per axis, keys of 0 included (the rules of
//! [`crate::validate`]: a key outside is an error naming the sampler's
//! output and the key; a scale key of 0 hides the node at that time);
//! a `weights` channel gives one track per morph target of the node's
//! mesh; further animations are said in a note.

use std::collections::HashMap;

use ::gltf::json;
use glam::{Quat, Vec3, Vec4};
use json::validation::Checked;

use super::accessors::Components;
use super::container::Doc;
use crate::anim::{Interpolation, Keyable, Looping, Track};
use crate::error::SceneError;
use crate::validate;

/// The tracks animating one node.
#[derive(Default)]
pub(super) struct NodeTracks {
    pub(super) translation: Option<Track<Vec3>>,
    pub(super) rotation: Option<Track<Quat>>,
    pub(super) scale: Option<Track<Vec3>>,
    /// Per morph target of the node's mesh, its weight.
    pub(super) weights: Option<Vec<Track<f32>>>,
}

/// A sampler's keys, for a channel's track.
struct Keys<'s> {
    /// The sampler's JSON path.
    sitem: &'s str,
    times: Vec<f32>,
    /// The output accessor.
    output: usize,
    interpolation: Interpolation,
}

impl Doc<'_> {
    /// The first animation's TRS channels as tracks per node, looping
    /// with the animation's duration.
    pub(super) fn animation(&mut self) -> Result<HashMap<usize, NodeTracks>, SceneError> {
        let mut out: HashMap<usize, NodeTracks> = HashMap::new();
        let Some(anim) = self.root.animations.first().cloned() else {
            return Ok(out);
        };
        if self.root.animations.len() > 1 {
            self.note(
                "animations",
                format!(
                    "only the first animation is played ({} ignored)",
                    self.root.animations.len() - 1
                ),
            );
        }
        let mut duration = 0.0f32;
        for c in 0..anim.channels.len() {
            if let Some(end) = self.channel(&anim, c, &mut out)? {
                duration = duration.max(end);
            }
        }
        if duration > 0.0 {
            let period = |e: crate::anim::TrackError| SceneError::Gltf {
                path: self.path.to_path_buf(),
                item: "animations[0]".into(),
                message: e.to_string(),
            };
            for t in out.values_mut() {
                if let Some(k) = t.translation.take() {
                    t.translation = Some(k.with_period(duration).map_err(period)?);
                }
                if let Some(k) = t.rotation.take() {
                    t.rotation = Some(k.with_period(duration).map_err(period)?);
                }
                if let Some(k) = t.scale.take() {
                    t.scale = Some(k.with_period(duration).map_err(period)?);
                }
                if let Some(w) = t.weights.take() {
                    let w = w.into_iter().map(|k| k.with_period(duration));
                    t.weights = Some(w.collect::<Result<_, _>>().map_err(period)?);
                }
            }
        }
        out.retain(|_, t| {
            t.translation.is_some()
                || t.rotation.is_some()
                || t.scale.is_some()
                || t.weights.is_some()
        });
        Ok(out)
    }

    /// Channel `c` of `anim` as a track of its node in `out`; the time of
    /// its last key (None: a channel ignored, with a note).
    fn channel(
        &mut self,
        anim: &json::Animation,
        c: usize,
        out: &mut HashMap<usize, NodeTracks>,
    ) -> Result<Option<f32>, SceneError> {
        use json::animation::{Interpolation as I, Property};
        let ch = &anim.channels[c];
        let item = format!("animations[0].channels[{c}]");
        let node = ch.target.node.value();
        if node >= self.root.nodes.len() {
            return Err(self.err(
                format!("{item}.target.node"),
                format!(
                    "node {node} does not exist ({} nodes)",
                    self.root.nodes.len()
                ),
            ));
        }
        let s = ch.sampler.value();
        let Some(sampler) = anim.samplers.get(s) else {
            return Err(self.err(
                format!("{item}.sampler"),
                format!(
                    "sampler {s} does not exist ({} samplers)",
                    anim.samplers.len()
                ),
            ));
        };
        let sitem = format!("animations[0].samplers[{s}]");
        let property = match ch.target.path {
            Checked::Valid(p) => p,
            Checked::Invalid => return Err(self.err(format!("{item}.target.path"), "unknown path")),
        };
        let interpolation = match sampler.interpolation {
            Checked::Valid(I::Linear) => Interpolation::Linear,
            Checked::Valid(I::Step) => Interpolation::Step,
            Checked::Valid(I::CubicSpline) => Interpolation::Cubic,
            Checked::Invalid => {
                return Err(self.err(format!("{sitem}.interpolation"), "unknown interpolation"))
            }
        };
        let times: Vec<[f32; 1]> = self.vectors(
            &format!("{sitem}.input"),
            sampler.input.value(),
            Components::Float,
        )?;
        let times: Vec<f32> = times.into_iter().map(|[t]| t).collect();
        let end = times.last().copied();
        let tracks = out.entry(node).or_default();
        let taken = match property {
            Property::Translation => tracks.translation.is_some(),
            Property::Rotation => tracks.rotation.is_some(),
            Property::Scale => tracks.scale.is_some(),
            Property::MorphTargetWeights => tracks.weights.is_some(),
        };
        if taken {
            return Err(self.err(
                item,
                format!("a second channel for the {property:?} of node {node}"),
            ));
        }
        let keys = Keys {
            sitem: &sitem,
            times,
            output: sampler.output.value(),
            interpolation,
        };
        let t = out.entry(node).or_default();
        match property {
            Property::Rotation => t.rotation = Some(self.rotation_keys(keys)?),
            Property::Translation => t.translation = Some(self.vector_keys(keys, false)?),
            Property::Scale => t.scale = Some(self.vector_keys(keys, true)?),
            Property::MorphTargetWeights => {
                let targets = self.node_targets(node);
                if targets == 0 {
                    self.note(
                        &item,
                        "weights channel ignored: the node's mesh has no morph targets",
                    );
                    return Ok(None);
                }
                let w = self.weight_keys(keys, targets)?;
                out.entry(node).or_default().weights = Some(w);
            }
        }
        Ok(end)
    }

    /// Morph targets of node `node`'s mesh (its first primitive's; 0
    /// without a mesh).
    pub(super) fn node_targets(&self, node: usize) -> usize {
        self.root
            .nodes
            .get(node)
            .and_then(|n| n.mesh)
            .and_then(|m| self.root.meshes.get(m.value()))
            .and_then(|m| m.primitives.first())
            .and_then(|p| p.targets.as_ref())
            .map_or(0, Vec::len)
    }

    /// A weights channel's tracks, one per target of `targets`: the
    /// output holds, per key, every target's weight (for `Cubic`: every
    /// in-tangent, then every value, then every out-tangent).
    fn weight_keys(&mut self, k: Keys, targets: usize) -> Result<Vec<Track<f32>>, SceneError> {
        let output = format!("{}.output", k.sitem);
        let v: Vec<[f32; 1]> = self.vectors(&output, k.output, Components::Signed)?;
        let per_key = if k.interpolation == Interpolation::Cubic {
            3
        } else {
            1
        };
        if v.len() != k.times.len() * per_key * targets {
            return Err(self.err(
                output,
                format!(
                    "{} outputs for {} keys of {targets} morph targets (needs {})",
                    v.len(),
                    k.times.len(),
                    k.times.len() * per_key * targets
                ),
            ));
        }
        (0..targets)
            .map(|t| {
                let outputs: Vec<Vec4> = v
                    .chunks_exact(targets)
                    .map(|c| Vec4::new(c[t][0], 0.0, 0.0, 0.0))
                    .collect();
                self.track(
                    k.sitem,
                    k.times.clone(),
                    outputs,
                    k.interpolation,
                    |x| x.x,
                    |x| x.x,
                )
            })
            .collect()
    }

    /// A rotation channel's track: unit keys (tangents as they are).
    fn rotation_keys(&mut self, k: Keys) -> Result<Track<Quat>, SceneError> {
        let output = format!("{}.output", k.sitem);
        let v: Vec<[f32; 4]> = self.vectors(&output, k.output, Components::Signed)?;
        let v: Vec<Vec4> = v.into_iter().map(Vec4::from).collect();
        if k.interpolation != Interpolation::Cubic {
            if let Some(i) = v.iter().position(|q| unit_rotation(*q).is_none()) {
                return Err(self.err(output, format!("key {i} is not a rotation")));
            }
        }
        self.track(
            k.sitem,
            k.times,
            v,
            k.interpolation,
            |q| unit_rotation(q).unwrap_or(Quat::from_vec4(q)),
            Quat::from_vec4,
        )
    }

    /// A translation channel's track (keys within ±[`MAX_COORD`]), or a
    /// scale channel's (`scale`: each key checked as a node's scale).
    fn vector_keys(&mut self, k: Keys, scale: bool) -> Result<Track<Vec3>, SceneError> {
        let output = format!("{}.output", k.sitem);
        let v: Vec<[f32; 3]> = self.vectors(&output, k.output, Components::Float)?;
        let v: Vec<Vec4> = v.into_iter().map(|x| Vec3::from(x).extend(0.0)).collect();
        let rule = if scale {
            validate::scale
        } else {
            validate::coord
        };
        let cubic = k.interpolation == Interpolation::Cubic;
        // Cubic outputs are (in-tangent, value, out-tangent): a scale's
        // tangents are not scales; a translation's stay within range too.
        for (i, x) in v.iter().enumerate() {
            if !scale || !cubic || i % 3 == 1 {
                rule(x.truncate()).map_err(|m| self.err(&output, format!("key {i}: {m}")))?;
            }
        }
        self.track(
            k.sitem,
            k.times,
            v,
            k.interpolation,
            Vec4::truncate,
            Vec4::truncate,
        )
    }

    /// A track from a sampler's times and outputs (for `Cubic`, the
    /// outputs are in-tangent, value, out-tangent per key).
    pub(super) fn track<T: Keyable>(
        &self,
        sitem: &str,
        times: Vec<f32>,
        outputs: Vec<Vec4>,
        interpolation: Interpolation,
        value: impl Fn(Vec4) -> T,
        tangent: impl Fn(Vec4) -> T,
    ) -> Result<Track<T>, SceneError> {
        let (n, m) = (times.len(), outputs.len());
        let per_key = if interpolation == Interpolation::Cubic {
            3
        } else {
            1
        };
        if m != per_key * n {
            return Err(self.err(
                format!("{sitem}.output"),
                format!(
                    "{m} outputs for {n} input times (needs {per_key} per key{})",
                    if per_key == 3 {
                        ": in-tangent, value, out-tangent"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let made = if interpolation == Interpolation::Cubic {
            let (mut values, mut tangents) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for k in outputs.chunks_exact(3) {
                values.push(value(k[1]));
                tangents.push((tangent(k[0]), tangent(k[2])));
            }
            Track::cubic_spline(times, values, tangents, Looping::Repeat)
        } else {
            let values = outputs.into_iter().map(value).collect();
            Track::new(times, values, interpolation, Looping::Repeat)
        };
        made.map_err(|e| self.err(format!("{sitem}.input"), e.to_string()))
    }
}

/// `q` (x, y, z, w) normalised, or `None` when it is zero or not finite.
pub(super) fn unit_rotation(q: Vec4) -> Option<Quat> {
    let l = q.length();
    (q.is_finite() && l > 1e-6 && l.is_finite()).then(|| Quat::from_vec4(q / l))
}
