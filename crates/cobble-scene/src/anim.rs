//! Keyframed animation: tracks of keys sampled at a time in seconds, the
//! transform motion of an object (a chain of animated TRS nodes, root
//! first, as a glTF node hierarchy or a scene file's object gives it), the
//! camera path and light motion.
//!
//! Invariants (checked by [`Track::new`] / [`Track::cubic_spline`], so a
//! constructed track samples to finite values): at least one key; times
//! finite, non-negative and strictly increasing; values (and tangents)
//! finite. Sampling is a pure function of the time: the same `t` gives the
//! same bits whether a frame is rendered alone or inside a sequence.
//!
//! Interpolation: `Step` holds a key until the next; `Linear` lerps
//! vectors and slerps rotations (shortest arc); `Cubic` is a cubic Hermite
//! spline — with the tangents given (glTF `CUBICSPLINE`) or, from a scene
//! file, Catmull-Rom tangents from the neighbouring keys (finite
//! differences over the non-uniform key spacing; zero at the ends), the
//! rotation normalised after evaluation.
//!
//! Looping: before the first key a track holds its first value; after the
//! last, `Clamp` holds the last value, `Repeat` wraps the time into
//! `[0, period)` and `PingPong` plays forward then backward with that
//! period. The period defaults to the last key's time and may be set
//! (a glTF animation's channels share the animation's duration).

use glam::{DVec3, Mat4, Quat, Vec3, Vec4};

/// How values between two keys are formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Step,
    Linear,
    Cubic,
}

impl Interpolation {
    /// The names a scene file uses.
    pub const NAMES: [&'static str; 3] = ["step", "linear", "cubic"];

    pub fn from_name(name: &str) -> Option<Interpolation> {
        match name {
            "step" => Some(Interpolation::Step),
            "linear" => Some(Interpolation::Linear),
            "cubic" => Some(Interpolation::Cubic),
            _ => None,
        }
    }
}

/// What a track does after its last key.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Looping {
    #[default]
    Clamp,
    Repeat,
    PingPong,
}

impl Looping {
    /// The names a scene file uses.
    pub const NAMES: [&'static str; 3] = ["clamp", "repeat", "pingpong"];

    pub fn from_name(name: &str) -> Option<Looping> {
        match name {
            "clamp" => Some(Looping::Clamp),
            "repeat" => Some(Looping::Repeat),
            "pingpong" => Some(Looping::PingPong),
            _ => None,
        }
    }
}

/// Why a track was refused; the key index is 0-based.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrackError {
    #[error("a track needs at least one key")]
    Empty,
    #[error("{times} key times but {values} values")]
    LengthMismatch { times: usize, values: usize },
    #[error("key {index}: time {time} is not finite and non-negative")]
    BadTime { index: usize, time: f32 },
    #[error("key {index}: time {time} is not after the previous key's {previous} (times must increase strictly)")]
    NonMonotonic {
        index: usize,
        time: f32,
        previous: f32,
    },
    #[error("key {index}: a value or tangent is not finite")]
    NotFinite { index: usize },
    #[error("key {index}: the cubic tangent is not finite (keys {} and {} are too close in time for the change in value between them)", .index - 1, .index + 1)]
    TangentOverflow { index: usize },
    #[error("period {0} must be finite and positive")]
    BadPeriod(f32),
}

/// A value type keys can hold.
pub trait Keyable: Copy + PartialEq + std::fmt::Debug {
    /// Whether `v` and `-v` are the same value (quaternions): keys are
    /// then stored on one hemisphere so interpolation takes the short arc.
    const ANTIPODAL: bool;
    fn is_finite(&self) -> bool;
    /// Linear blend (slerp for rotations).
    fn blend(a: Self, b: Self, s: f32) -> Self;
    fn to_vec4(self) -> Vec4;
    /// The value from a vector (normalised for rotations).
    fn from_vec4(v: Vec4) -> Self;
    /// A tangent from a vector (never normalised).
    fn tangent(v: Vec4) -> Self;
}

impl Keyable for Vec3 {
    const ANTIPODAL: bool = false;
    fn is_finite(&self) -> bool {
        Vec3::is_finite(*self)
    }
    fn blend(a: Self, b: Self, s: f32) -> Self {
        a.lerp(b, s)
    }
    fn to_vec4(self) -> Vec4 {
        self.extend(0.0)
    }
    fn from_vec4(v: Vec4) -> Self {
        v.truncate()
    }
    fn tangent(v: Vec4) -> Self {
        v.truncate()
    }
}

impl Keyable for f32 {
    const ANTIPODAL: bool = false;
    fn is_finite(&self) -> bool {
        f32::is_finite(*self)
    }
    fn blend(a: Self, b: Self, s: f32) -> Self {
        a + (b - a) * s
    }
    fn to_vec4(self) -> Vec4 {
        Vec4::new(self, 0.0, 0.0, 0.0)
    }
    fn from_vec4(v: Vec4) -> Self {
        v.x
    }
    fn tangent(v: Vec4) -> Self {
        v.x
    }
}

impl Keyable for Quat {
    const ANTIPODAL: bool = true;
    fn is_finite(&self) -> bool {
        Quat::is_finite(*self)
    }
    fn blend(a: Self, b: Self, s: f32) -> Self {
        a.slerp(b, s)
    }
    fn to_vec4(self) -> Vec4 {
        Vec4::from(self)
    }
    fn from_vec4(v: Vec4) -> Self {
        let n = v.length();
        if n > 0.0 && n.is_finite() {
            Quat::from_vec4(v / n)
        } else {
            Quat::IDENTITY
        }
    }
    fn tangent(v: Vec4) -> Self {
        Quat::from_vec4(v)
    }
}

/// Keys of one animated property.
#[derive(Clone, Debug, PartialEq)]
pub struct Track<T: Keyable> {
    times: Vec<f32>,
    values: Vec<T>,
    /// `Cubic` only: (in, out) tangent per key, in value units per second.
    tangents: Vec<(T, T)>,
    interpolation: Interpolation,
    looping: Looping,
    period: f32,
}

fn check_times(times: &[f32], values: usize) -> Result<(), TrackError> {
    if times.is_empty() {
        return Err(TrackError::Empty);
    }
    if times.len() != values {
        return Err(TrackError::LengthMismatch {
            times: times.len(),
            values,
        });
    }
    for (index, &time) in times.iter().enumerate() {
        if !time.is_finite() || time < 0.0 {
            return Err(TrackError::BadTime { index, time });
        }
        if index > 0 && time <= times[index - 1] {
            return Err(TrackError::NonMonotonic {
                index,
                time,
                previous: times[index - 1],
            });
        }
    }
    Ok(())
}

impl<T: Keyable> Track<T> {
    /// A track from keys; `Cubic` gets Catmull-Rom tangents.
    pub fn new(
        times: Vec<f32>,
        mut values: Vec<T>,
        interpolation: Interpolation,
        looping: Looping,
    ) -> Result<Self, TrackError> {
        check_times(&times, values.len())?;
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(TrackError::NotFinite { index });
        }
        same_hemisphere(&mut values, None);
        let tangents = if interpolation == Interpolation::Cubic {
            catmull_rom(&times, &values, looping == Looping::Repeat)
        } else {
            Vec::new()
        };
        let bad = |(_, (a, b)): &(usize, &(T, T))| !(a.is_finite() && b.is_finite());
        if let Some((index, _)) = tangents.iter().enumerate().find(bad) {
            return Err(TrackError::TangentOverflow { index });
        }
        let period = *times.last().expect("checked non-empty");
        Ok(Track {
            times,
            values,
            tangents,
            interpolation,
            looping,
            period,
        })
    }

    /// A cubic Hermite track with explicit (in, out) tangents per key, in
    /// value units per second (glTF `CUBICSPLINE`).
    pub fn cubic_spline(
        times: Vec<f32>,
        mut values: Vec<T>,
        mut tangents: Vec<(T, T)>,
        looping: Looping,
    ) -> Result<Self, TrackError> {
        check_times(&times, values.len())?;
        if tangents.len() != values.len() {
            return Err(TrackError::LengthMismatch {
                times: times.len(),
                values: tangents.len(),
            });
        }
        let bad = |(i, (v, (a, b))): (usize, (&T, &(T, T)))| {
            (!(v.is_finite() && a.is_finite() && b.is_finite())).then_some(i)
        };
        if let Some(index) = values.iter().zip(&tangents).enumerate().find_map(bad) {
            return Err(TrackError::NotFinite { index });
        }
        same_hemisphere(&mut values, Some(&mut tangents));
        let period = *times.last().expect("checked non-empty");
        Ok(Track {
            times,
            values,
            tangents,
            interpolation: Interpolation::Cubic,
            looping,
            period,
        })
    }

    /// Sets the looping period (default: the last key's time).
    pub fn with_period(mut self, period: f32) -> Result<Self, TrackError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(TrackError::BadPeriod(period));
        }
        self.period = period;
        Ok(self)
    }

    pub fn times(&self) -> &[f32] {
        &self.times
    }

    pub fn values(&self) -> &[T] {
        &self.values
    }

    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    pub fn looping(&self) -> Looping {
        self.looping
    }

    /// The time of the last key (the end of one pass through the track).
    pub fn end(&self) -> f32 {
        *self.times.last().expect("a track has keys")
    }

    /// The local time within the track for a scene time `t`.
    fn local_time(&self, t: f32) -> f32 {
        let t = if t.is_finite() { t } else { 0.0 };
        let p = self.period;
        match self.looping {
            _ if t <= p || p <= 0.0 => t,
            Looping::Clamp => t,
            Looping::Repeat => t.rem_euclid(p),
            Looping::PingPong => {
                let u = t.rem_euclid(2.0 * p);
                if u <= p {
                    u
                } else {
                    2.0 * p - u
                }
            }
        }
    }

    /// The value at scene time `t` (seconds). Total: any `t`, including
    /// NaN (treated as 0), gives a finite value. At a key's time it is
    /// that key's (stored) value, exactly.
    pub fn sample(&self, t: f32) -> T {
        let t = self.local_time(t);
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.values[0];
        }
        if t >= self.times[n - 1] {
            return self.values[n - 1];
        }
        // The key interval [k, k+1] holding t.
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let (a, b) = (self.values[k], self.values[k + 1]);
        if t == t0 {
            return a;
        }
        let dt = t1 - t0;
        let s = ((t - t0) / dt).clamp(0.0, 1.0);
        match self.interpolation {
            Interpolation::Step => a,
            Interpolation::Linear => T::blend(a, b, s),
            Interpolation::Cubic => {
                let (p0, p1) = (a.to_vec4(), b.to_vec4());
                let m0 = self.tangents[k].1.to_vec4() * dt;
                let m1 = self.tangents[k + 1].0.to_vec4() * dt;
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                T::from_vec4(p0 * h00 + m0 * h10 + p1 * h01 + m1 * h11)
            }
        }
    }
}

impl Track<Vec3> {
    /// A box (per component, in `f64`) holding every value the track
    /// samples to between keys `k` and `k + 1` (`k + 1` must be a key),
    /// up to `f32` rounding: the two keys' box for `Step` and `Linear`.
    /// For `Cubic`, `p(s) = h00 p0 + h01 p1 + h10 m0 + h11 m1` with `h00`
    /// and `h01` blending the keys convexly, `0 <= h10 <= 4/27` and
    /// `-4/27 <= h11 <= 0` on [0, 1] (`m` the tangents scaled to the
    /// interval): the keys' box widened by 4/27 of each tangent, on the
    /// side its sign pushes toward.
    pub fn segment_bounds(&self, k: usize) -> (DVec3, DVec3) {
        let (a, b) = (self.values[k].as_dvec3(), self.values[k + 1].as_dvec3());
        let (lo, hi) = (a.min(b), a.max(b));
        if self.interpolation != Interpolation::Cubic {
            return (lo, hi);
        }
        // Scaled exactly as `sample` scales them.
        let dt = self.times[k + 1] - self.times[k];
        let m0 = (self.tangents[k].1 * dt).as_dvec3() * (4.0 / 27.0);
        let m1 = (self.tangents[k + 1].0 * dt).as_dvec3() * (4.0 / 27.0);
        let (zero, m1) = (DVec3::ZERO, -m1);
        (
            lo + m0.min(zero) + m1.min(zero),
            hi + m0.max(zero) + m1.max(zero),
        )
    }

    /// A box holding every value the track samples to at any time (the
    /// union of [`Track::segment_bounds`] and the keys).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let first = self.values[0].as_dvec3();
        (0..self.values.len() - 1)
            .map(|k| self.segment_bounds(k))
            .fold((first, first), |(lo, hi), (a, b)| (lo.min(a), hi.max(b)))
    }
}

/// Flips antipodal keys (and their tangents) so that consecutive keys
/// are on the same hemisphere; the values they stand for are unchanged.
fn same_hemisphere<T: Keyable>(values: &mut [T], mut tangents: Option<&mut [(T, T)]>) {
    if !T::ANTIPODAL {
        return;
    }
    for i in 1..values.len() {
        if values[i].to_vec4().dot(values[i - 1].to_vec4()) < 0.0 {
            values[i] = T::tangent(-values[i].to_vec4());
            if let Some(t) = tangents.as_deref_mut() {
                t[i] = (T::tangent(-t[i].0.to_vec4()), T::tangent(-t[i].1.to_vec4()));
            }
        }
    }
}

/// Catmull-Rom tangents over non-uniform keys (zero at the ends); the
/// keys are already on one hemisphere ([`same_hemisphere`]). A closed
/// repeating loop — `repeat`, the first key at 0, at least three keys and
/// the last value equal to the first — takes its end tangents across the
/// seam (the neighbours either side of it), so the loop wraps with C1
/// continuity instead of easing to a stop.
fn catmull_rom<T: Keyable>(times: &[f32], values: &[T], repeat: bool) -> Vec<(T, T)> {
    let n = values.len();
    let v: Vec<Vec4> = values.iter().map(|x| x.to_vec4()).collect();
    let closed = repeat && n >= 3 && times[0] == 0.0 && v[0] == v[n - 1];
    let seam = || (v[1] - v[n - 2]) / ((times[1] - times[0]) + (times[n - 1] - times[n - 2]));
    (0..n)
        .map(|i| {
            let m = if i == 0 || i + 1 == n {
                if closed {
                    seam()
                } else {
                    Vec4::ZERO
                }
            } else {
                (v[i + 1] - v[i - 1]) / (times[i + 1] - times[i - 1])
            };
            let t = T::tangent(m);
            (t, t)
        })
        .collect()
}

/// Translation, rotation, scale; the matrix is `T * R * S`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Default for Trs {
    fn default() -> Self {
        Trs {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        }
    }
}

impl Trs {
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// One node of a motion chain: a rest pose and the tracks that override
/// its parts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeMotion {
    pub rest: Trs,
    pub translation: Option<Track<Vec3>>,
    pub rotation: Option<Track<Quat>>,
    pub scale: Option<Track<Vec3>>,
}

impl NodeMotion {
    pub fn at(&self, t: f32) -> Trs {
        Trs {
            translation: self
                .translation
                .as_ref()
                .map_or(self.rest.translation, |k| k.sample(t)),
            rotation: self
                .rotation
                .as_ref()
                .map_or(self.rest.rotation, |k| k.sample(t)),
            scale: self.scale.as_ref().map_or(self.rest.scale, |k| k.sample(t)),
        }
    }

    /// The last key time over its tracks (0 when it has none).
    pub fn end(&self) -> f32 {
        let ends = [
            self.translation.as_ref().map(Track::end),
            self.rotation.as_ref().map(Track::end),
            self.scale.as_ref().map(Track::end),
        ];
        ends.into_iter().flatten().fold(0.0, f32::max)
    }
}

/// How an object moves: its transform at `t` is the product of the nodes'
/// matrices, root first, times `local` (a fixed mesh-to-node transform).
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub nodes: Vec<NodeMotion>,
    pub local: Mat4,
}

impl Motion {
    pub fn transform_at(&self, t: f32) -> Mat4 {
        self.nodes
            .iter()
            .fold(Mat4::IDENTITY, |m, n| m * n.at(t).matrix())
            * self.local
    }

    pub fn end(&self) -> f32 {
        self.nodes.iter().map(NodeMotion::end).fold(0.0, f32::max)
    }
}

/// A camera path: tracks for the eye position and the look-at target
/// (either may be absent; the scene camera's value holds then).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraPath {
    pub position: Option<Track<Vec3>>,
    pub target: Option<Track<Vec3>>,
}

impl CameraPath {
    pub fn end(&self) -> f32 {
        let ends = [
            self.position.as_ref().map(Track::end),
            self.target.as_ref().map(Track::end),
        ];
        ends.into_iter().flatten().fold(0.0, f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Interpolation; 3] = [
        Interpolation::Step,
        Interpolation::Linear,
        Interpolation::Cubic,
    ];

    /// Non-uniformly spaced keys.
    fn vec_track(interpolation: Interpolation, looping: Looping) -> Track<Vec3> {
        Track::new(
            vec![0.0, 0.4, 1.5, 2.0, 3.25],
            vec![
                Vec3::new(0.0, 1.0, -2.0),
                Vec3::new(1.0, 3.0, 0.5),
                Vec3::new(-0.5, 2.0, 4.0),
                Vec3::new(2.0, -1.0, 1.0),
                Vec3::new(0.3, 0.0, 0.0),
            ],
            interpolation,
            looping,
        )
        .unwrap()
    }

    fn quat_track(interpolation: Interpolation) -> Track<Quat> {
        Track::new(
            vec![0.0, 1.0, 1.5, 3.0],
            vec![
                Quat::IDENTITY,
                Quat::from_rotation_y(1.2),
                Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), 2.0),
                // Given on the far hemisphere: stored flipped.
                -Quat::from_rotation_z(-0.5),
            ],
            interpolation,
            Looping::Clamp,
        )
        .unwrap()
    }

    /// The rotation angle between two unit quaternions (from the
    /// relative rotation's vector part: accurate for small angles too).
    fn angle(a: Quat, b: Quat) -> f32 {
        let r = a.inverse() * b;
        2.0 * r.xyz().length().atan2(r.w.abs())
    }

    #[test]
    fn keys_are_hit_exactly_at_key_times() {
        for i in ALL {
            let k = vec_track(i, Looping::Clamp);
            for (t, v) in k.times().iter().zip(k.values()) {
                assert_eq!(k.sample(*t).to_array(), v.to_array(), "{i:?} at {t}");
            }
            let q = quat_track(i);
            for (t, v) in q.times().iter().zip(q.values()) {
                assert_eq!(q.sample(*t), *v, "{i:?} at {t}");
            }
        }
        // The flipped key is the same rotation as the one given.
        let q = quat_track(Interpolation::Linear);
        assert!(angle(q.sample(3.0), Quat::from_rotation_z(-0.5)) < 1e-6);
        assert!(q.values()[3].dot(q.values()[2]) >= 0.0);
    }

    #[test]
    fn step_holds_and_linear_blends() {
        let s = vec_track(Interpolation::Step, Looping::Clamp);
        assert_eq!(s.sample(1.4999), s.values()[1]);
        let l = vec_track(Interpolation::Linear, Looping::Clamp);
        let mid = l.sample(0.2);
        assert!((mid - (l.values()[0] + l.values()[1]) / 2.0).length() < 1e-6);
    }

    /// One-sided finite-difference slopes (second order) just before and
    /// just after `t`, from samples on one side only.
    fn slopes(k: &Track<Vec3>, t: f32, h: f32) -> (Vec3, Vec3) {
        let f = |d: f32| k.sample(t + d);
        (
            (3.0 * f(0.0) - 4.0 * f(-h) + f(-2.0 * h)) / (2.0 * h),
            (-3.0 * f(0.0) + 4.0 * f(h) - f(2.0 * h)) / (2.0 * h),
        )
    }

    #[test]
    fn cubic_is_c1_across_keys() {
        let h = 3e-3;
        let c = vec_track(Interpolation::Cubic, Looping::Clamp);
        let l = vec_track(Interpolation::Linear, Looping::Clamp);
        for k in 1..c.times().len() - 1 {
            let t = c.times()[k];
            let (before, after) = slopes(&c, t, h);
            assert!(
                (before - after).length() < 0.01,
                "cubic slope jumps at key {k}: {before} vs {after}"
            );
            // The slope there is the Catmull-Rom tangent.
            let (v, ts) = (c.values(), c.times());
            let tangent = (v[k + 1] - v[k - 1]) / (ts[k + 1] - ts[k - 1]);
            assert!((before - tangent).length() < 0.01, "{before} vs {tangent}");
            // The same probe sees the linear track's kink.
            let (lb, la) = slopes(&l, t, h);
            assert!((lb - la).length() > 0.5, "linear at key {k}: {lb} vs {la}");
        }
        // Zero slope at the end keys.
        let (_, first) = slopes(&c, 0.0, h);
        assert!(first.length() < 0.01, "{first}");
        // Rotations too: the angular speed is continuous at a key.
        let q = quat_track(Interpolation::Cubic);
        let t = q.times()[1];
        let h = 1e-3;
        let before = angle(q.sample(t - h), q.sample(t)) / h;
        let after = angle(q.sample(t), q.sample(t + h)) / h;
        assert!((before - after).abs() < 0.05, "{before} vs {after}");
    }

    #[test]
    fn slerp_takes_the_short_arc() {
        // 270° about z is the same rotation as -90°: halfway is -45°.
        let k = Track::new(
            vec![0.0, 1.0],
            vec![Quat::IDENTITY, Quat::from_rotation_z(270f32.to_radians())],
            Interpolation::Linear,
            Looping::Clamp,
        )
        .unwrap();
        let mid = k.sample(0.5);
        assert!(angle(mid, Quat::from_rotation_z(-45f32.to_radians())) < 1e-5);
        assert!(angle(mid, Quat::IDENTITY) < 46f32.to_radians());
        // q and -q are one rotation: nothing turns between them.
        let q = Quat::from_rotation_x(1.0);
        for i in [Interpolation::Linear, Interpolation::Cubic] {
            let k = Track::new(vec![0.0, 1.0, 2.0], vec![q, -q, q], i, Looping::Clamp).unwrap();
            for t in [0.25, 0.5, 1.3, 1.9] {
                assert!(angle(k.sample(t), q) < 1e-5, "{i:?} at {t}");
            }
        }
    }

    #[test]
    fn repeat_and_pingpong_periods() {
        let r = vec_track(Interpolation::Linear, Looping::Repeat);
        let p = vec_track(Interpolation::Linear, Looping::PingPong);
        let c = vec_track(Interpolation::Linear, Looping::Clamp);
        let end = r.end();
        assert_eq!(end, 3.25);
        for x in [0.1f32, 0.7, 1.6, 2.9] {
            let near = |a: Vec3, b: Vec3| (a - b).length() < 1e-4;
            assert!(near(r.sample(x + end), r.sample(x)), "repeat at {x}");
            assert!(
                near(r.sample(x + 3.0 * end), r.sample(x)),
                "repeat x3 at {x}"
            );
            assert!(
                near(p.sample(end + x), p.sample(end - x)),
                "pingpong back at {x}"
            );
            assert!(
                near(p.sample(2.0 * end + x), p.sample(x)),
                "pingpong period at {x}"
            );
            assert_eq!(c.sample(end + x), c.values()[4], "clamp holds the last key");
        }
        // Before the first key every track holds it.
        for k in [&r, &p, &c] {
            assert_eq!(k.sample(-1.0), k.values()[0]);
        }
        let q = r.clone().with_period(4.0).unwrap();
        assert!((q.sample(4.0 + 0.4) - r.values()[1]).length() < 1e-5);
        assert_eq!(
            q.sample(3.6),
            r.values()[4],
            "holds the last key up to the period"
        );
        assert!(r.clone().with_period(0.0).is_err());
        assert!(r.with_period(f32::NAN).is_err());
    }

    #[test]
    fn any_time_samples_to_a_finite_value() {
        let times = [
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -1e30,
            -0.0,
            1e-40,
            1e30,
            f32::MAX,
            f32::MIN_POSITIVE,
        ];
        for i in ALL {
            for l in [Looping::Clamp, Looping::Repeat, Looping::PingPong] {
                let k = vec_track(i, l);
                for t in times {
                    assert!(k.sample(t).is_finite(), "{i:?} {l:?} at {t}");
                }
                assert_eq!(k.sample(f32::NAN), k.sample(0.0), "NaN is time 0");
            }
            let q = quat_track(i);
            for t in times {
                let s = q.sample(t);
                assert!(
                    s.is_finite() && (s.length() - 1.0).abs() < 1e-5,
                    "{i:?} at {t}"
                );
            }
        }
    }

    #[test]
    fn bad_keys_are_refused() {
        let v = |n: usize| vec![Vec3::ONE; n];
        let new = |t: Vec<f32>, v: Vec<Vec3>| {
            Track::new(t, v, Interpolation::Cubic, Looping::Clamp).unwrap_err()
        };
        assert_eq!(new(vec![], v(0)), TrackError::Empty);
        assert_eq!(
            new(vec![0.0, 1.0], v(3)),
            TrackError::LengthMismatch {
                times: 2,
                values: 3
            }
        );
        assert!(matches!(
            new(vec![0.0, f32::NAN], v(2)),
            TrackError::BadTime { index: 1, .. }
        ));
        assert!(matches!(
            new(vec![-0.5, 1.0], v(2)),
            TrackError::BadTime { index: 0, .. }
        ));
        assert!(matches!(
            new(vec![0.0, 2.0, 2.0], v(3)),
            TrackError::NonMonotonic { index: 2, .. }
        ));
        assert_eq!(
            new(vec![0.0, 1.0], vec![Vec3::ONE, Vec3::NAN]),
            TrackError::NotFinite { index: 1 }
        );
        // Keys 1e-44 s apart with values 1e6 apart: the tangent would be inf.
        let e = new(
            vec![0.0, 1e-44, 2e-44],
            vec![Vec3::ZERO, Vec3::ONE, Vec3::splat(1e6)],
        );
        assert_eq!(e, TrackError::TangentOverflow { index: 1 });
        assert!(e.to_string().contains("keys 0 and 2"), "{e}");
    }

    #[test]
    fn samples_stay_in_the_bounds() {
        // A small deterministic generator: keys with uneven spacing and
        // large jumps, where Catmull-Rom overshoots most.
        let mut x = 0x2545_f491_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..50 {
            let n = 2 + (next() * 6.0) as usize;
            let mut t = 0.0;
            let mut times = Vec::new();
            let mut values = Vec::new();
            for _ in 0..n {
                times.push(t);
                t += 0.01 + next() * next() * 3.0;
                values.push(Vec3::new(next(), next(), next()) * 20.0 - 10.0);
            }
            for i in ALL {
                let k = Track::new(times.clone(), values.clone(), i, Looping::Clamp).unwrap();
                let (lo, hi) = k.bounds();
                for j in 0..=2000 {
                    let s = k.sample(t * j as f32 / 2000.0).as_dvec3();
                    let slack = 1e-5;
                    assert!(
                        s.cmpge(lo - slack).all() && s.cmple(hi + slack).all(),
                        "{i:?}: {s} outside {lo}..{hi}"
                    );
                }
            }
        }
    }

    #[test]
    fn motion_is_the_product_of_its_nodes() {
        let spin = Track::new(
            vec![0.0, 1.0],
            vec![Quat::IDENTITY, Quat::from_rotation_y(1.0)],
            Interpolation::Linear,
            Looping::Clamp,
        )
        .unwrap();
        let parent = NodeMotion {
            rest: Trs {
                translation: Vec3::new(1.0, 0.0, 0.0),
                ..Trs::default()
            },
            rotation: Some(spin),
            ..NodeMotion::default()
        };
        let child = NodeMotion {
            rest: Trs {
                scale: Vec3::splat(2.0),
                ..Trs::default()
            },
            ..NodeMotion::default()
        };
        let m = Motion {
            nodes: vec![parent.clone(), child.clone()],
            local: Mat4::from_translation(Vec3::Z),
        };
        let t = 0.5;
        let want = parent.at(t).matrix() * child.at(t).matrix() * Mat4::from_translation(Vec3::Z);
        assert_eq!(m.transform_at(t), want);
        assert_eq!(m.end(), 1.0);
        assert_eq!(child.end(), 0.0);
    }
}

#[cfg(test)]
mod seam_tests {
    use super::*;

    /// A closed cubic loop with `repeat` has the same velocity on both
    /// sides of its seam; an open one (or `clamp`) eases to zero there.
    #[test]
    fn closed_repeat_loops_wrap_smoothly() {
        let times = vec![0.0, 1.0, 2.0, 3.0];
        let values = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::ZERO,
        ];
        let k = Track::new(
            times.clone(),
            values.clone(),
            Interpolation::Cubic,
            Looping::Repeat,
        )
        .unwrap();
        let h = 1e-3;
        let before = (k.sample(3.0 - h) - k.sample(3.0 - 2.0 * h)) / h;
        let after = (k.sample(3.0 + 2.0 * h) - k.sample(3.0 + h)) / h;
        assert!(
            before.length() > 0.1,
            "the loop stops at its seam: {before}"
        );
        assert!((before - after).length() < 0.02, "{before} vs {after}");
        let clamped = Track::new(times, values, Interpolation::Cubic, Looping::Clamp).unwrap();
        let v = (clamped.sample(3.0 - h) - clamped.sample(3.0 - 2.0 * h)) / h;
        assert!(v.length() < 0.05, "{v}");
    }
}
