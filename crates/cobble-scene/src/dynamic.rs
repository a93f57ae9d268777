//! Dynamic height fields (docs/dynamic.md): a material's `dynamic` table,
//! its validation, and the CPU model the GPU update is checked against.
//!
//! The field at time `t` is, per texel centre `uv = ((i + ½)/N, (j + ½)/N)`
//! of an `N × N` texture (`N = size`),
//!
//! ```text
//! h(uv, t) = clamp(rest(uv) + Σ waves + Σ ripples + stamps(uv, t), 0, 1)
//! ```
//!
//! - `rest` is the material's `height` image sampled bilinearly (texel
//!   centres, the material's addressing), or the constant `base`;
//! - a wave adds `A·sin(2π(dot(dir̂, uv) − c·t)/L + p)`;
//! - a ripple adds, with `τ = t − t0` and `r` the distance to its centre on
//!   the unit torus, `A·e^(−decay·τ)/(1 + r/L)·sin(2π(r − c·τ)/L)` where
//!   `τ ≥ 0` and `r ≤ c·τ`, and nothing elsewhere;
//! - the stamp is a state (zero at t = 0) that each press moves toward
//!   `−pressure` by the footprint's weight `w ∈ [0, 1]` under it:
//!   `s ← s + (−pressure − s)·w`. Presses happen at the instants
//!   `k·interval` (k = 0, 1, …) that lie within the path's times, at the
//!   path's position then, in order. The state at `t` is the state after
//!   `floor(t/step)` fixed steps: the presses at instants up to that
//!   simulated time. So a frame at `t` is the same whether it is rendered
//!   alone or after a sequence of earlier frames.
//!
//! Invariants: a [`DynamicHeight`] from [`parse`] has finite parameters in
//! the documented ranges (wavelengths > 0, amplitudes finite, path times
//! strictly increasing, a single-channel footprint), at most
//! [`MAX_WAVES`] waves, [`MAX_RIPPLES`] ripples and [`MAX_PRESSES`] presses
//! (the GPU holds them in one uniform block).

use toml::Value;

use crate::error::SceneError;
use crate::images::HeightMap;

/// Most waves of one material.
pub const MAX_WAVES: usize = 16;
/// Most ripples of one material.
pub const MAX_RIPPLES: usize = 16;
/// Most presses of a stamp over its whole path.
pub const MAX_PRESSES: usize = 512;
/// Smallest and largest texture side.
pub const SIZES: (u32, u32) = (64, 4096);
/// Largest |amplitude| of a wave or ripple, in height units.
pub const MAX_AMPLITUDE: f32 = 1.0;

const TAU: f32 = std::f32::consts::TAU;

/// A travelling sine wave, in UV units.
#[derive(Clone, Debug, PartialEq)]
pub struct Wave {
    /// Unit direction of travel in UV.
    pub direction: [f32; 2],
    /// UV units, > 0.
    pub wavelength: f32,
    /// Height units.
    pub amplitude: f32,
    /// UV units per second.
    pub speed: f32,
    /// Radians.
    pub phase: f32,
}

/// A circular wave starting at `time` from `center`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ripple {
    pub center: [f32; 2],
    /// Start, seconds.
    pub time: f32,
    pub amplitude: f32,
    /// UV units, > 0.
    pub wavelength: f32,
    /// Speed of the front, UV units per second, > 0.
    pub speed: f32,
    /// Per second, ≥ 0.
    pub decay: f32,
}

/// A footprint pressed into the surface along a path.
#[derive(Clone, Debug, PartialEq)]
pub struct Stamp {
    /// Weights in [0, 1] (white = pressed fully), single channel.
    pub footprint: HeightMap,
    /// Footprint size in UV.
    pub size: [f32; 2],
    /// Key times (seconds, strictly increasing) of the path.
    pub times: Vec<f32>,
    /// Path positions (UV) at `times`; linear in between.
    pub values: Vec<[f32; 2]>,
    /// Depth each press moves toward, height units in [0, 1].
    pub pressure: f32,
    /// Seconds between presses, > 0.
    pub interval: f32,
}

/// The dynamic part of a material.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicHeight {
    /// The rest field (the material's `height` image), if given.
    pub rest: Option<HeightMap>,
    /// The constant rest height without one, in [0, 1].
    pub base: f32,
    /// Side of the GPU texture (square), in [`SIZES`].
    pub size: u32,
    /// Fixed simulation step of the stateful part, seconds.
    pub step: f32,
    /// Repeat addressing of the rest image (else clamp).
    pub wrap: bool,
    pub waves: Vec<Wave>,
    pub ripples: Vec<Ripple>,
    pub stamp: Option<Stamp>,
}

/// `d` moved onto the unit torus, into [−½, ½).
fn torus(d: f32) -> f32 {
    d - (d + 0.5).floor()
}

impl Stamp {
    /// Path position at time `t` (clamped to the path's ends).
    pub fn position(&self, t: f32) -> [f32; 2] {
        let n = self.times.len();
        if t <= self.times[0] {
            return self.values[0];
        }
        if t >= self.times[n - 1] {
            return self.values[n - 1];
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let f = (t - t0) / (t1 - t0);
        let (a, b) = (self.values[k], self.values[k + 1]);
        [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f]
    }

    /// First and one past the last press index on the path.
    fn press_range(&self) -> (u64, u64) {
        let i = self.interval as f64;
        let first = (self.times[0] as f64 / i - 1e-6).ceil().max(0.0);
        let last = (*self.times.last().unwrap() as f64 / i + 1e-6).floor();
        (first as u64, (last + 1.0).max(first) as u64)
    }

    /// The centres of every press, in order.
    pub fn presses(&self) -> Vec<[f32; 2]> {
        let (a, b) = self.press_range();
        (a..b)
            .map(|k| self.position((k as f64 * self.interval as f64) as f32))
            .collect()
    }

    /// Footprint weight at local coordinates `l` (0..1 over the
    /// footprint): bilinear between texel centres, clamped at the edges,
    /// zero outside.
    pub fn weight(&self, l: [f32; 2]) -> f32 {
        if !(0.0..=1.0).contains(&l[0]) || !(0.0..=1.0).contains(&l[1]) {
            return 0.0;
        }
        let fp = &self.footprint;
        bilinear(fp, l[0], l[1], false)
    }
}

/// Bilinear sample of `m` at `(u, v)`, texel centres at `(i + ½)/N`, in
/// f32 as the update shader computes it.
fn bilinear(m: &HeightMap, u: f32, v: f32, wrap: bool) -> f32 {
    let (w, h) = (m.width as i64, m.height as i64);
    let x = u * w as f32 - 0.5;
    let y = v * h as f32 - 0.5;
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let (i, j) = (x.floor() as i64, y.floor() as i64);
    let at = |i: i64, j: i64| {
        let (i, j) = if wrap {
            (i.rem_euclid(w), j.rem_euclid(h))
        } else {
            (i.clamp(0, w - 1), j.clamp(0, h - 1))
        };
        m.get(i as u32, j as u32)
    };
    let top = at(i, j) + (at(i + 1, j) - at(i, j)) * fx;
    let bot = at(i, j + 1) + (at(i + 1, j + 1) - at(i, j + 1)) * fx;
    top + (bot - top) * fy
}

impl DynamicHeight {
    /// Fixed steps simulated by time `t` (none before 0); a time within
    /// 10⁻⁴ steps of a step's end counts that step (frame times are
    /// multiples of the step written in f32).
    pub fn steps_at(&self, t: f32) -> u64 {
        if t.is_finite() && t > 0.0 {
            (t as f64 / self.step as f64 + 1e-4).floor() as u64
        } else {
            0
        }
    }

    /// How many presses of [`Stamp::presses`] have happened by time `t`
    /// (those at instants up to the simulated time `steps_at(t)·step`).
    pub fn presses_at(&self, t: f32) -> usize {
        let Some(s) = &self.stamp else { return 0 };
        let simulated = self.steps_at(t) as f64 * self.step as f64;
        let (a, b) = s.press_range();
        let upto = (simulated / s.interval as f64 + 1e-4).floor() as u64 + 1;
        upto.clamp(a, b).saturating_sub(a) as usize
    }

    /// The rest height at `(u, v)`.
    pub fn rest_at(&self, u: f32, v: f32) -> f32 {
        match &self.rest {
            Some(m) => bilinear(m, u, v, self.wrap),
            None => self.base,
        }
    }

    /// The waves and ripples at `(u, v)` and time `t` (exact).
    pub fn analytic(&self, u: f32, v: f32, t: f32) -> f32 {
        let mut h = 0.0;
        for w in &self.waves {
            let along = w.direction[0] * u + w.direction[1] * v;
            h += w.amplitude * (TAU * (along - w.speed * t) / w.wavelength + w.phase).sin();
        }
        for r in &self.ripples {
            let tau = t - r.time;
            if tau < 0.0 {
                continue;
            }
            let (du, dv) = (torus(u - r.center[0]), torus(v - r.center[1]));
            let dist = (du * du + dv * dv).sqrt();
            let front = r.speed * tau;
            if dist > front {
                continue;
            }
            h += r.amplitude * (-r.decay * tau).exp() / (1.0 + dist / r.wavelength)
                * (TAU * (dist - front) / r.wavelength).sin();
        }
        h
    }

    /// The stamps' state at `(u, v)` after the presses of time `t`.
    pub fn stamped(&self, u: f32, v: f32, t: f32) -> f32 {
        let Some(s) = &self.stamp else { return 0.0 };
        let mut state = 0.0f32;
        for c in s.presses().iter().take(self.presses_at(t)) {
            let l = [
                torus(u - c[0]) / s.size[0] + 0.5,
                torus(v - c[1]) / s.size[1] + 0.5,
            ];
            state += (-s.pressure - state) * s.weight(l);
        }
        state
    }

    /// The height at `(u, v)` and time `t`, in [0, 1] (white = top).
    pub fn sample(&self, u: f32, v: f32, t: f32) -> f32 {
        (self.rest_at(u, v) + self.analytic(u, v, t) + self.stamped(u, v, t)).clamp(0.0, 1.0)
    }

    /// The whole `size × size` field at time `t`, row-major, row 0 at
    /// v = 0 (texel centres), as the GPU update writes it.
    pub fn field(&self, t: f32) -> Vec<f32> {
        let n = self.size;
        (0..n)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .map(|(i, j)| {
                let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                self.sample(u, v, t)
            })
            .collect()
    }
}

/// The material map of a dynamic material without a rest image: 1×1,
/// unused by the update (which rests on `base`).
pub(crate) fn placeholder() -> HeightMap {
    HeightMap {
        width: 1,
        height: 1,
        data: crate::images::HeightData::U8(vec![128]),
    }
}

/// What [`parse`] needs from the scene loader: errors naming a field (with
/// its line), and footprint images read beside the scene file.
pub(crate) trait Loader {
    /// An error at `field` (a full field path).
    fn error(&self, field: &str, message: String) -> SceneError;
    /// Reads and decodes the image a field names; `Some` note when it has
    /// more than one channel.
    fn image(&self, field: &str, spec: &str) -> Result<(HeightMap, Option<String>), SceneError>;
}

/// The keys of a `dynamic` table, and of each source.
const DYNAMIC_KEYS: [&str; 6] = ["base", "size", "step", "waves", "ripples", "stamp"];
const WAVE_KEYS: [&str; 5] = ["direction", "wavelength", "amplitude", "speed", "phase"];
const RIPPLE_KEYS: [&str; 6] = [
    "center",
    "time",
    "amplitude",
    "wavelength",
    "speed",
    "decay",
];
const STAMP_KEYS: [&str; 5] = ["footprint", "size", "path", "pressure", "interval"];
const PATH_KEYS: [&str; 2] = ["times", "values"];

/// A table's entries, every key one of `known`.
fn table<'a>(
    l: &dyn Loader,
    field: &str,
    v: &'a Value,
    known: &[&str],
    what: &str,
) -> Result<&'a toml::Table, SceneError> {
    let t = v
        .as_table()
        .ok_or_else(|| l.error(field, format!("must be a table ({what})")))?;
    for k in t.keys() {
        if !known.contains(&k.as_str()) {
            return Err(l.error(
                &format!("{field}.{k}"),
                format!("unknown key `{k}` in {what} (known: {})", known.join(", ")),
            ));
        }
    }
    Ok(t)
}

/// A finite number (integer or float).
fn number(l: &dyn Loader, field: &str, v: &Value) -> Result<f32, SceneError> {
    let x = match v {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        _ => return Err(l.error(field, format!("must be a number, got {}", v.type_str()))),
    };
    if !x.is_finite() || x.abs() > 1e30 {
        return Err(l.error(field, format!("must be finite, got {x}")));
    }
    Ok(x as f32)
}

/// A wave's or ripple's `amplitude` (required): within ±[`MAX_AMPLITUDE`].
fn amplitude(l: &dyn Loader, t: &toml::Table, field: &str) -> Result<f32, SceneError> {
    key_in(
        l,
        t,
        field,
        "amplitude",
        None,
        -MAX_AMPLITUDE,
        MAX_AMPLITUDE,
        false,
    )
}

/// Key `k` of `t` as a number in `[lo, hi]` (or `(lo, hi]` when `open`);
/// `default` when absent (absent and no default: missing).
#[allow(clippy::too_many_arguments)]
fn key_in(
    l: &dyn Loader,
    t: &toml::Table,
    field: &str,
    k: &str,
    default: Option<f32>,
    lo: f32,
    hi: f32,
    open: bool,
) -> Result<f32, SceneError> {
    let f = format!("{field}.{k}");
    let x = match (t.get(k), default) {
        (Some(v), _) => number(l, &f, v)?,
        (None, Some(d)) => return Ok(d),
        (None, None) => return Err(l.error(&f, "missing".into())),
    };
    let ok = if open {
        x > lo && x <= hi
    } else {
        (lo..=hi).contains(&x)
    };
    if !ok {
        let open_b = if open { "(" } else { "[" };
        return Err(l.error(&f, format!("must be in {open_b}{lo}, {hi}], got {x}")));
    }
    Ok(x)
}

/// A pair of finite numbers.
fn pair(l: &dyn Loader, field: &str, v: &Value) -> Result<[f32; 2], SceneError> {
    match v.as_array().map(Vec::as_slice) {
        Some([a, b]) => Ok([
            number(l, &format!("{field}[0]"), a)?,
            number(l, &format!("{field}[1]"), b)?,
        ]),
        _ => Err(l.error(field, "must be an array of 2 numbers".into())),
    }
}

fn required<'a>(
    l: &dyn Loader,
    t: &'a toml::Table,
    field: &str,
    k: &str,
) -> Result<&'a Value, SceneError> {
    t.get(k)
        .ok_or_else(|| l.error(&format!("{field}.{k}"), "missing".into()))
}

/// An array of at most `max` entries.
fn array<'a>(
    l: &dyn Loader,
    field: &str,
    v: &'a Value,
    max: usize,
) -> Result<&'a [Value], SceneError> {
    let a = v
        .as_array()
        .ok_or_else(|| l.error(field, format!("must be an array, got {}", v.type_str())))?;
    if a.len() > max {
        return Err(l.error(field, format!("at most {max} entries, got {}", a.len())));
    }
    Ok(a)
}

/// Parses and validates a material's `dynamic` table written at `field`
/// (e.g. `materials.puddle.dynamic`); `rest` is the material's `height`
/// image if it has one, `wrap` its addressing.
pub(crate) fn parse(
    l: &dyn Loader,
    field: &str,
    v: &Value,
    rest: Option<HeightMap>,
    wrap: bool,
) -> Result<DynamicHeight, SceneError> {
    let t = table(l, field, v, &DYNAMIC_KEYS, "a dynamic height field")?;
    let base = key_in(l, t, field, "base", Some(0.5), 0.0, 1.0, false)?;
    let size = match t.get("size") {
        None => 512,
        Some(Value::Integer(n)) if (SIZES.0 as i64..=SIZES.1 as i64).contains(n) => *n as u32,
        Some(v) => {
            return Err(l.error(
                &format!("{field}.size"),
                format!("must be an integer in [{}, {}], got {v}", SIZES.0, SIZES.1),
            ))
        }
    };
    let step = key_in(l, t, field, "step", Some(1.0 / 60.0), 0.0, 1.0, true)?;
    let mut waves = Vec::new();
    if let Some(a) = t.get("waves") {
        let wf = format!("{field}.waves");
        for (i, w) in array(l, &wf, a, MAX_WAVES)?.iter().enumerate() {
            let f = format!("{wf}[{i}]");
            let w = table(l, &f, w, &WAVE_KEYS, "a wave")?;
            let d = pair(
                l,
                &format!("{f}.direction"),
                required(l, w, &f, "direction")?,
            )?;
            let len = (d[0] as f64).hypot(d[1] as f64);
            if len < 1e-6 {
                return Err(l.error(&format!("{f}.direction"), "must not be zero".into()));
            }
            waves.push(Wave {
                direction: [(d[0] as f64 / len) as f32, (d[1] as f64 / len) as f32],
                wavelength: key_in(l, w, &f, "wavelength", None, 0.0, 1e3, true)?,
                amplitude: amplitude(l, w, &f)?,
                speed: key_in(l, w, &f, "speed", Some(0.0), -1e3, 1e3, false)?,
                phase: key_in(l, w, &f, "phase", Some(0.0), -1e3, 1e3, false)?,
            });
        }
    }
    let mut ripples = Vec::new();
    if let Some(a) = t.get("ripples") {
        let rf = format!("{field}.ripples");
        for (i, r) in array(l, &rf, a, MAX_RIPPLES)?.iter().enumerate() {
            let f = format!("{rf}[{i}]");
            let r = table(l, &f, r, &RIPPLE_KEYS, "a ripple")?;
            ripples.push(Ripple {
                center: pair(l, &format!("{f}.center"), required(l, r, &f, "center")?)?,
                time: key_in(l, r, &f, "time", Some(0.0), -1e6, 1e6, false)?,
                amplitude: amplitude(l, r, &f)?,
                wavelength: key_in(l, r, &f, "wavelength", None, 0.0, 1e3, true)?,
                speed: key_in(l, r, &f, "speed", None, 0.0, 1e3, true)?,
                decay: key_in(l, r, &f, "decay", Some(0.0), 0.0, 1e3, false)?,
            });
        }
    }
    let stamp = match t.get("stamp") {
        None => None,
        Some(s) => Some(stamp(l, &format!("{field}.stamp"), s)?),
    };
    Ok(DynamicHeight {
        rest,
        base,
        size,
        step,
        wrap,
        waves,
        ripples,
        stamp,
    })
}

fn stamp(l: &dyn Loader, f: &str, v: &Value) -> Result<Stamp, SceneError> {
    let s = table(l, f, v, &STAMP_KEYS, "a stamp")?;
    let ff = format!("{f}.footprint");
    let spec = required(l, s, f, "footprint")?
        .as_str()
        .ok_or_else(|| l.error(&ff, "must be a path (string)".into()))?;
    let (footprint, note) = l.image(&ff, spec)?;
    if note.is_some() {
        return Err(l.error(
            &ff,
            format!(
                "`{spec}` is not a single-channel image (a footprint is one channel of weights)"
            ),
        ));
    }
    let sf = format!("{f}.size");
    let size = pair(l, &sf, required(l, s, f, "size")?)?;
    if !size.iter().all(|x| *x > 0.0 && *x <= 1.0) {
        return Err(l.error(
            &sf,
            format!("components must be in (0, 1] UV, got {size:?}"),
        ));
    }
    let pf = format!("{f}.path");
    let p = table(l, &pf, required(l, s, f, "path")?, &PATH_KEYS, "a path")?;
    let tf = format!("{pf}.times");
    let times = array(l, &tf, required(l, p, &pf, "times")?, 4096)?
        .iter()
        .enumerate()
        .map(|(i, x)| number(l, &format!("{tf}[{i}]"), x))
        .collect::<Result<Vec<f32>, _>>()?;
    if times.is_empty() {
        return Err(l.error(&tf, "needs at least one time".into()));
    }
    if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(l.error(
            &format!("{tf}[{}]", i + 1),
            format!(
                "times must increase strictly, got {} after {}",
                times[i + 1],
                times[i]
            ),
        ));
    }
    if times[0] < 0.0 {
        return Err(l.error(
            &format!("{tf}[0]"),
            format!("must be ≥ 0, got {}", times[0]),
        ));
    }
    let vf = format!("{pf}.values");
    let values = array(l, &vf, required(l, p, &pf, "values")?, 4096)?
        .iter()
        .enumerate()
        .map(|(i, x)| pair(l, &format!("{vf}[{i}]"), x))
        .collect::<Result<Vec<_>, _>>()?;
    if values.len() != times.len() {
        return Err(l.error(
            &vf,
            format!("{} values for {} times", values.len(), times.len()),
        ));
    }
    let stamp = Stamp {
        footprint,
        size,
        times,
        values,
        pressure: key_in(l, s, f, "pressure", Some(0.1), 0.0, 1.0, false)?,
        interval: key_in(l, s, f, "interval", None, 0.0, 1e6, true)?,
    };
    let (a, b) = stamp.press_range();
    if b - a > MAX_PRESSES as u64 {
        return Err(l.error(
            &format!("{f}.interval"),
            format!(
                "{} presses along the path; at most {MAX_PRESSES} (a longer interval or a shorter path)",
                b - a
            ),
        ));
    }
    Ok(stamp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::images::HeightData;

    struct Test;
    impl Loader for Test {
        fn error(&self, field: &str, message: String) -> SceneError {
            SceneError::Field {
                path: "t.toml".into(),
                field: field.into(),
                message,
            }
        }
        fn image(&self, _: &str, spec: &str) -> Result<(HeightMap, Option<String>), SceneError> {
            let map = HeightMap {
                width: 2,
                height: 2,
                data: HeightData::U8(vec![255; 4]),
            };
            Ok((map, (spec == "rgb.png").then(|| "3 channels".to_string())))
        }
    }

    fn parsed(text: &str) -> Result<DynamicHeight, SceneError> {
        let v: Value = toml::from_str::<toml::Table>(text).unwrap().into();
        parse(&Test, "materials.p.dynamic", &v, None, true)
    }

    fn field_of(text: &str) -> String {
        match parsed(text) {
            Err(SceneError::Field { field, .. }) => field,
            other => panic!("expected a field error, got {other:?}"),
        }
    }

    const STAMP: &str = "[stamp]\nfootprint = \"f.png\"\nsize = [0.1, 0.2]\ninterval = 0.5\n\
                         path = { times = [0.0, 2.0], values = [[0.1, 0.5], [0.9, 0.5]] }\n";

    #[test]
    fn defaults_and_sources() {
        let d =
            parsed("waves = [{ direction = [3, 4], wavelength = 0.25, amplitude = 0.1 }]").unwrap();
        assert_eq!((d.base, d.size, d.step), (0.5, 512, 1.0 / 60.0));
        assert_eq!(d.waves[0].direction, [0.6, 0.8]);
        let d = parsed(STAMP).unwrap();
        let s = d.stamp.as_ref().unwrap();
        assert_eq!(s.presses().len(), 5, "presses at 0, 0.5, 1, 1.5, 2");
        assert!((s.presses()[1][0] - 0.3).abs() < 1e-6);
        assert_eq!(d.presses_at(0.0), 1);
        assert_eq!(d.presses_at(0.49), 1);
        assert_eq!(d.presses_at(0.5), 2);
        assert_eq!(d.presses_at(100.0), 5);
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let w = "waves = [{ direction = [1, 0], wavelength = 0.1, amplitude = 0.1 }, ";
        assert_eq!(
            field_of(&format!(
                "{w}{{ direction = [1, 0], wavelength = 0, amplitude = 0.1 }}]"
            )),
            "materials.p.dynamic.waves[1].wavelength"
        );
        assert_eq!(
            field_of(&format!(
                "{w}{{ direction = [1, 0], wavelength = -1, amplitude = 0.1 }}]"
            )),
            "materials.p.dynamic.waves[1].wavelength"
        );
        assert_eq!(
            field_of(&format!(
                "{w}{{ direction = [1, 0], wavelength = 1, amplitude = nan }}]"
            )),
            "materials.p.dynamic.waves[1].amplitude"
        );
        assert_eq!(
            field_of("ripples = [{ center = [0, 0], amplitude = inf, wavelength = 1, speed = 1 }]"),
            "materials.p.dynamic.ripples[0].amplitude"
        );
        assert_eq!(field_of("foam = 1"), "materials.p.dynamic.foam");
        assert_eq!(
            field_of(
                "waves = [{ direction = [1, 0], wavelength = 1, amplitude = 0.1, colour = 2 }]"
            ),
            "materials.p.dynamic.waves[0].colour"
        );
        assert_eq!(field_of("size = 32"), "materials.p.dynamic.size");
        assert_eq!(
            field_of(&STAMP.replace("[0.0, 2.0]", "[1.0, 1.0]")),
            "materials.p.dynamic.stamp.path.times[1]"
        );
        assert_eq!(
            field_of(&STAMP.replace("f.png", "rgb.png")),
            "materials.p.dynamic.stamp.footprint"
        );
        assert_eq!(
            field_of(&STAMP.replace("interval = 0.5", "interval = 0.001")),
            "materials.p.dynamic.stamp.interval"
        );
    }

    #[test]
    fn ripples_start_at_their_time_and_stay_inside_the_front() {
        let d = parsed(
            "ripples = [{ center = [0.5, 0.5], time = 1.0, amplitude = 0.2, wavelength = 0.1, speed = 0.2 }]",
        )
        .unwrap();
        assert_eq!(d.analytic(0.5, 0.5, 0.5), 0.0, "before its time");
        assert_eq!(
            d.analytic(0.8, 0.5, 2.0),
            0.0,
            "outside the front (r 0.3 > 0.2)"
        );
        assert!(d.analytic(0.55, 0.52, 2.0) != 0.0, "inside the front");
        // The torus: a ripple near an edge reaches across it.
        let e = parsed(
            "ripples = [{ center = [0.98, 0.5], amplitude = 0.2, wavelength = 0.1, speed = 0.2 }]",
        )
        .unwrap();
        assert!(e.analytic(0.03, 0.5, 0.5) != 0.0);
    }

    #[test]
    fn stamps_accumulate_in_order() {
        let d = parsed(STAMP).unwrap();
        // The footprint is all ones: a press sets the state to −pressure.
        assert_eq!(d.stamped(0.1, 0.5, 0.0), -0.1);
        assert_eq!(d.stamped(0.3, 0.5, 0.2), 0.0, "second press not yet");
        assert_eq!(d.stamped(0.3, 0.5, 0.5), -0.1);
        assert_eq!(d.sample(0.3, 0.5, 0.5), 0.4);
    }
}
