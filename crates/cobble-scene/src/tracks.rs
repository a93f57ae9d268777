//! The keyframe tracks of a scene file (docs/animation.md, "Tracks"): the
//! serde definitions of an object's `animation`, the camera's `path` and
//! a light's `motion`, and their conversion into [`crate::anim`] types.
//!
//! Invariants: what is returned here satisfies the ranges of
//! [`crate::limits`] at every time, not only at the keys: translations
//! and camera positions and targets within ±[`MAX_COORD`] (the overshoot
//! of cubic interpolation included); scales with |s| at most `SCALE[1]`
//! per axis (0, and a sign change through it, allowed: the object is flat
//! or invisible there); an object's mesh within
//! ±[`MAX_COORD`] in any pose its tracks can reach (a conservative bound,
//! [`object_motion`]). Camera-path keys satisfy the camera rule
//! ([`view_fault`]) at every key time; light-direction keys are non-zero
//! and stored normalised. Errors are `(field, message)` pairs naming the
//! full dotted field (`objects[0].animation.rotation.times[2]`); the scene
//! parser adds the file and the line. No input the TOML parser accepts
//! makes anything here panic.

use glam::{DMat3, DVec3, DVec4, EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use crate::anim::{
    CameraPath, Interpolation, Keyable, Looping, Motion, NodeMotion, Track, TrackError, Trs,
};
use crate::limits::{MAX_COORD, SCALE};
use crate::mesh::Mesh;
use crate::scene::{view_fault, Camera, ViewFault};
use crate::validate::{self, scale_ok};
use crate::vector::Vector;

/// The Euler convention of a scene file's `rotate` and `euler_deg`:
/// `[x, y, z]` in degrees, applied about the fixed X, then Y, then Z axis
/// (the rotation `Rz · Ry · Rx`). [`euler_radians`] gives the angles in
/// the order this takes them.
pub(crate) const EULER: EulerRot = EulerRot::ZYX;

/// `[x, y, z]` degrees as the radians [`EULER`] takes: `(z, y, x)`.
pub(crate) fn euler_radians(deg: Vec3) -> (f32, f32, f32) {
    (deg.z.to_radians(), deg.y.to_radians(), deg.x.to_radians())
}

/// The rotation of `[x, y, z]` degrees ([`EULER`]).
pub(crate) fn euler_quat(deg: Vec3) -> Quat {
    let (a, b, c) = euler_radians(deg);
    Quat::from_euler(EULER, a, b, c)
}

/// A field (full dotted path) and what is wrong with it.
pub(crate) type FieldError = (String, String);

/// A track of 3-vectors: `times`, `values`, `interpolation`, `loop`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TrackDef {
    times: Vec<f64>,
    values: Vec<Vector<3>>,
    #[serde(default)]
    interpolation: Option<String>,
    #[serde(default, rename = "loop")]
    looping: Option<String>,
}

impl TrackDef {
    /// The track of `values` (checked from this table's `values`) at this
    /// table's times, with its interpolation and looping.
    fn track<T: Keyable>(&self, prefix: &str, values: Vec<T>) -> Result<Track<T>, FieldError> {
        build(
            prefix,
            "values",
            &self.times,
            values,
            &self.interpolation,
            &self.looping,
        )
    }
}

/// A rotation track: keys as Euler angles or as quaternions, exactly one.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RotationDef {
    times: Vec<f64>,
    /// `[x, y, z]` degrees per key ([`EULER`]).
    #[serde(default)]
    euler_deg: Option<Vec<Vector<3>>>,
    /// `[x, y, z, w]` per key, non-zero (normalised here).
    #[serde(default)]
    quat: Option<Vec<Vector<4>>>,
    #[serde(default)]
    interpolation: Option<String>,
    #[serde(default, rename = "loop")]
    looping: Option<String>,
}

/// An object's `animation` table: tracks that override the parts of its
/// `translate`, `rotate` and `scale`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AnimationDef {
    #[serde(default)]
    translation: Option<TrackDef>,
    #[serde(default)]
    rotation: Option<RotationDef>,
    #[serde(default)]
    scale: Option<TrackDef>,
}

/// The camera's `path` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CameraPathDef {
    #[serde(default)]
    position: Option<TrackDef>,
    #[serde(default)]
    target: Option<TrackDef>,
}

/// A light's `motion` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LightMotionDef {
    direction: TrackDef,
}

/// The value of an `interpolation` or `loop` key (or its default).
fn choice<T>(
    field: String,
    given: &Option<String>,
    from_name: fn(&str) -> Option<T>,
    names: &[&str],
    default: T,
) -> Result<T, FieldError> {
    match given {
        None => Ok(default),
        Some(s) => from_name(s).ok_or_else(|| {
            (
                field,
                format!("must be one of {}, got `{s}`", quoted(names)),
            )
        }),
    }
}

fn quoted(names: &[&str]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    q.join(", ")
}

/// Builds a track from checked values; a [`TrackError`] names its key.
fn build<T: Keyable>(
    prefix: &str,
    values_key: &str,
    times: &[f64],
    values: Vec<T>,
    interpolation: &Option<String>,
    looping: &Option<String>,
) -> Result<Track<T>, FieldError> {
    let interpolation = choice(
        format!("{prefix}.interpolation"),
        interpolation,
        Interpolation::from_name,
        &Interpolation::NAMES,
        Interpolation::Linear,
    )?;
    let looping = choice(
        format!("{prefix}.loop"),
        looping,
        Looping::from_name,
        &Looping::NAMES,
        Looping::Clamp,
    )?;
    // Finite times beyond f32 would round to infinity: say what was written.
    if let Some((k, t)) = times
        .iter()
        .enumerate()
        .find(|(_, t)| t.is_finite() && t.abs() > f32::MAX as f64)
    {
        return Err((
            format!("{prefix}.times[{k}]"),
            format!("key {k}: time {t:e} is too large for f32"),
        ));
    }
    let times = times.iter().map(|&t| t as f32).collect();
    Track::new(times, values, interpolation, looping).map_err(|e| {
        let field = match &e {
            TrackError::Empty => format!("{prefix}.times"),
            TrackError::LengthMismatch { .. } => format!("{prefix}.{values_key}"),
            TrackError::BadTime { index, .. }
            | TrackError::NonMonotonic { index, .. }
            | TrackError::TangentOverflow { index } => format!("{prefix}.times[{index}]"),
            TrackError::NotFinite { index } => format!("{prefix}.{values_key}[{index}]"),
            TrackError::BadPeriod(_) => prefix.to_string(),
        };
        (field, e.to_string())
    })
}

/// Each value checked (and converted) by `check`, an error naming its key.
fn each<const N: usize, T>(
    field: &str,
    values: &[Vector<N>],
    check: impl Fn([f32; N]) -> Result<T, String>,
) -> Result<Vec<T>, FieldError> {
    values
        .iter()
        .enumerate()
        .map(|(k, v)| check(v.0).map_err(|m| (format!("{field}[{k}]"), m)))
        .collect()
}

/// A vector within ±[`MAX_COORD`].
fn coord(v: [f32; 3]) -> Result<Vec3, String> {
    validate::coord(Vec3::from(v))
}

/// A track of positions within ±[`MAX_COORD`] at every time.
fn coord_track(prefix: &str, def: &TrackDef) -> Result<Track<Vec3>, FieldError> {
    let values = each(&format!("{prefix}.values"), &def.values, coord)?;
    let track = def.track(prefix, values)?;
    for k in 0..track.times().len() - 1 {
        let (lo, hi) = track.segment_bounds(k);
        let reach = lo.abs().max(hi.abs()).max_element();
        if reach > MAX_COORD as f64 {
            return Err((
                format!("{prefix}.values[{}]", k + 1),
                format!(
                    "cubic interpolation between keys {k} and {} can reach {:e}, \
                     outside ±{MAX_COORD:e}",
                    k + 1,
                    reach as f32
                ),
            ));
        }
    }
    Ok(track)
}

/// A scale track: every key and every value between keys with |s| at
/// most `SCALE[1]` per axis. Keys of 0, and values passing through 0
/// between keys, are allowed (the object is flat or invisible there; a
/// change of sign mirrors it).
fn scale_track(prefix: &str, def: &TrackDef) -> Result<Track<Vec3>, FieldError> {
    let values = each(&format!("{prefix}.values"), &def.values, |v| {
        validate::scale(Vec3::from(v))
    })?;
    let track = def.track(prefix, values)?;
    if track.interpolation() != Interpolation::Step {
        for k in 0..track.times().len() - 1 {
            let (lo, hi) = track.segment_bounds(k);
            for axis in 0..3 {
                if !(scale_ok(lo[axis]) && scale_ok(hi[axis])) {
                    return Err((
                        format!("{prefix}.values[{}]", k + 1),
                        format!(
                            "between keys {k} and {} the {} scale on axis {} spans [{}, {}], \
                             which leaves |s| at most {:e}",
                            k + 1,
                            name(track.interpolation()),
                            ["x", "y", "z"][axis],
                            lo[axis] as f32,
                            hi[axis] as f32,
                            SCALE[1]
                        ),
                    ));
                }
            }
        }
    }
    Ok(track)
}

fn name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Step => "step",
        Interpolation::Linear => "linear",
        Interpolation::Cubic => "cubic",
    }
}

/// A rotation track from `euler_deg` or `quat` keys.
fn rotation_track(prefix: &str, def: &RotationDef) -> Result<Track<Quat>, FieldError> {
    let (key, values) = match (&def.euler_deg, &def.quat) {
        (Some(e), None) => {
            let key = "euler_deg";
            let field = format!("{prefix}.{key}");
            (key, each(&field, e, |v| coord(v).map(euler_quat))?)
        }
        (None, Some(q)) => {
            let key = "quat";
            let field = format!("{prefix}.{key}");
            let values = each(&field, q, |v| {
                // In f64: the length of any finite f32 components is
                // representable, so normalising cannot overflow or divide
                // by an underflowed zero.
                let d = DVec4::from(v.map(f64::from));
                if d.length() < 1e-6 {
                    Err(format!(
                        "a rotation quaternion [x, y, z, w] must not be zero, got {v:?}"
                    ))
                } else {
                    let n = (d / d.length()).as_vec4();
                    Ok(Quat::from_vec4(n))
                }
            })?;
            (key, values)
        }
        (Some(_), Some(_)) => {
            return Err((
                prefix.to_string(),
                "gives both `euler_deg` and `quat`; give exactly one".into(),
            ))
        }
        (None, None) => {
            return Err((
                prefix.to_string(),
                "needs its keys as `euler_deg = [[x, y, z], ..]` (degrees) or \
                 `quat = [[x, y, z, w], ..]`"
                    .into(),
            ))
        }
    };
    build(
        prefix,
        key,
        &def.times,
        values,
        &def.interpolation,
        &def.looping,
    )
}

/// An object's motion from its `animation` table, `prefix` its field
/// (`objects[3]`), `rest` its `translate`, `rotate` and `scale`; `None`
/// when the table has no track.
///
/// The mesh must stay within ±[`MAX_COORD`] at every time. That is
/// checked with a bound over all times: the translation's range (the
/// track's [`Track::bounds`], or `rest`) plus the mesh's reach — the exact
/// box of the rotated, scaled vertices when neither rotation nor scale is
/// animated; otherwise, in every direction, the largest vertex distance
/// from the origin times the largest |scale| the tracks reach (any
/// rotation keeps that distance).
pub(crate) fn object_motion(
    prefix: &str,
    def: &AnimationDef,
    rest: Trs,
    mesh: &Mesh,
) -> Result<Option<Motion>, FieldError> {
    let field = |k: &str| format!("{prefix}.animation.{k}");
    let node = NodeMotion {
        rest,
        translation: def
            .translation
            .as_ref()
            .map(|d| coord_track(&field("translation"), d))
            .transpose()?,
        rotation: def
            .rotation
            .as_ref()
            .map(|d| rotation_track(&field("rotation"), d))
            .transpose()?,
        scale: def
            .scale
            .as_ref()
            .map(|d| scale_track(&field("scale"), d))
            .transpose()?,
    };
    if node.translation.is_none() && node.rotation.is_none() && node.scale.is_none() {
        return Ok(None);
    }
    let point = |v: Vec3| (v.as_dvec3(), v.as_dvec3());
    let (tlo, thi) = node
        .translation
        .as_ref()
        .map_or(point(rest.translation), Track::bounds);
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| DVec3::from(v.position.map(f64::from)));
    let (blo, bhi) = match (&node.rotation, &node.scale) {
        (None, None) => {
            let rs = DMat3::from_quat(rest.rotation.as_dquat())
                * DMat3::from_diagonal(rest.scale.as_dvec3());
            vertices
                .map(|p| rs * p)
                .fold((DVec3::ZERO, DVec3::ZERO), |(lo, hi), p| {
                    (lo.min(p), hi.max(p))
                })
        }
        (_, None) => {
            let s = rest.scale.as_dvec3();
            let r = vertices.map(|p| (s * p).length()).fold(0.0, f64::max);
            (DVec3::splat(-r), DVec3::splat(r))
        }
        (_, Some(k)) => {
            let (lo, hi) = k.bounds();
            let s = lo.abs().max(hi.abs()).max_element();
            let r = s * vertices.map(|p| p.length()).fold(0.0, f64::max);
            (DVec3::splat(-r), DVec3::splat(r))
        }
    };
    let reach = (tlo + blo).abs().max((thi + bhi).abs()).max_element();
    if !reach.is_finite() || reach > MAX_COORD as f64 {
        return Err((
            format!("{prefix}.animation"),
            format!(
                "the tracks can carry the mesh to {:e}, outside ±{MAX_COORD:e} (a bound over \
                 all times: the translation's range plus the extent of the scaled, rotated \
                 mesh)",
                reach as f32
            ),
        ));
    }
    Ok(Some(Motion {
        nodes: vec![node],
        local: Mat4::IDENTITY,
    }))
}

/// The camera path from `camera.path`, `camera` the still camera (whose
/// values hold where a track is absent); `None` when it has no track.
/// Positions and targets are within ±[`MAX_COORD`] at every time, and at
/// every key time of either track the view satisfies the camera rule.
pub(crate) fn camera_path(
    def: &CameraPathDef,
    camera: &Camera,
) -> Result<Option<CameraPath>, FieldError> {
    let position = def
        .position
        .as_ref()
        .map(|d| coord_track("camera.path.position", d))
        .transpose()?;
    let target = def
        .target
        .as_ref()
        .map(|d| coord_track("camera.path.target", d))
        .transpose()?;
    if position.is_none() && target.is_none() {
        return Ok(None);
    }
    fn keys<'a>(
        name: &'static str,
        k: &'a Option<Track<Vec3>>,
    ) -> impl Iterator<Item = (&'static str, usize, f32)> + 'a {
        let times = k.as_ref().map_or(&[][..], |k| k.times());
        times.iter().enumerate().map(move |(i, &t)| (name, i, t))
    }
    let sample =
        |k: &Option<Track<Vec3>>, t: f32, still: Vec3| k.as_ref().map_or(still, |k| k.sample(t));
    for (name, index, t) in keys("position", &position).chain(keys("target", &target)) {
        let p = sample(&position, t, camera.position);
        let q = sample(&target, t, camera.target);
        let what = match view_fault(p, q, camera.up) {
            None => continue,
            Some(ViewFault::TargetAtPosition) => "the target is at the position",
            Some(ViewFault::UpParallel) => "the view direction is parallel to camera.up",
            // The still camera's `up` is checked before its path.
            Some(ViewFault::UpZero) => "camera.up is zero",
        };
        return Err((
            format!("camera.path.{name}.values[{index}]"),
            format!(
                "at t = {t} s (key {index}) {what}: position {:?}, target {:?}",
                p.to_array(),
                q.to_array()
            ),
        ));
    }
    Ok(Some(CameraPath { position, target }))
}

/// A light's direction track from its `motion` table, `prefix` its field
/// (`lights[0].motion`): keys non-zero, stored normalised, and (unless
/// stepped) no two consecutive keys pointing in opposite directions, where
/// the interpolated direction would pass through zero.
pub(crate) fn light_motion(prefix: &str, def: &LightMotionDef) -> Result<Track<Vec3>, FieldError> {
    let prefix = format!("{prefix}.direction");
    let def = &def.direction;
    let values = each(&format!("{prefix}.values"), &def.values, |v| {
        let d = coord(v)?.as_dvec3();
        if d.length() < 1e-6 {
            Err(format!("a light direction must not be zero, got {v:?}"))
        } else {
            Ok(d.normalize().as_vec3())
        }
    })?;
    let track = def.track(&prefix, values)?;
    if track.interpolation() != Interpolation::Step {
        for (k, w) in track.values().windows(2).enumerate() {
            // The closest a linear blend of unit keys comes to zero.
            if (w[0] + w[1]).length() / 2.0 < 1e-3 {
                return Err((
                    format!("{prefix}.values[{}]", k + 1),
                    format!(
                        "keys {k} and {} point in opposite directions: the direction between \
                         them would pass through zero",
                        k + 1
                    ),
                ));
            }
        }
    }
    Ok(track)
}
