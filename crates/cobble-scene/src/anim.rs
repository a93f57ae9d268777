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

use glam::{Mat4, Quat, Vec3, Vec4};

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
            catmull_rom(&times, &values)
        } else {
            Vec::new()
        };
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
    /// NaN (treated as 0), gives a finite value.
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
        let dt = t1 - t0;
        let s = ((t - t0) / dt).clamp(0.0, 1.0);
        let (a, b) = (self.values[k], self.values[k + 1]);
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
/// keys are already on one hemisphere ([`same_hemisphere`]).
fn catmull_rom<T: Keyable>(times: &[f32], values: &[T]) -> Vec<(T, T)> {
    let n = values.len();
    let v: Vec<Vec4> = values.iter().map(|x| x.to_vec4()).collect();
    (0..n)
        .map(|i| {
            let m = if i == 0 || i + 1 == n {
                Vec4::ZERO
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
