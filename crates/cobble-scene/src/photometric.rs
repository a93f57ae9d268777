//! Photometric light units: lux (directional) and candela (point, spot),
//! as glTF's `KHR_lights_punctual` and a scene file with
//! `light_units = "photometric"` give them, mapped to cobble's relative
//! radiance by a camera exposure in EV100 (docs/lighting.md, "Photometric units").
//!
//! A white Lambertian surface lit head-on by E lux has luminance E / π
//! (cd/m²); a camera at exposure value EV100 (ISO 100) maps the luminance
//! 1.2 · 2^EV100 to the top of its range (the saturation-based sensitivity
//! of ISO 12232 with a lens and vignetting factor of 0.65, as physically
//! based renderers commonly take it). cobble's shading is
//! albedo × N·L × (colour × intensity), so a light's relative intensity is
//! its lux (or candela, before the 1/d² cobble applies) times
//! [`scale`]`(EV100)` = 1 / (π · 1.2 · 2^EV100).
//!
//! Invariants: [`scale`] is finite and positive over the EV100 range
//! [`EV100`]; [`auto_ev100`] returns a value in it; the conversion keeps
//! every ratio between lights.

use glam::DVec3;

use crate::scene::{Light, LightKind};

pub use crate::limits::{EV100, MAX_PHOTOMETRIC};

/// Relative intensity per lux (or candela at 1 unit) at exposure `ev100`.
pub fn scale(ev100: f32) -> f32 {
    1.0 / (std::f32::consts::PI * 1.2 * 2f32.powf(ev100))
}

/// Illuminance (lux) `l` brings at `p`: a directional light's intensity,
/// a point or spot light's intensity / d² (d at least 0.01; a spot's cone
/// is not applied: the exposure follows the brightest light, not where it
/// aims).
fn illuminance_at(l: &Light, p: DVec3) -> f64 {
    let i = f64::from(l.intensity);
    match l.kind {
        LightKind::Directional => i,
        LightKind::Point | LightKind::Spot => {
            let d = (l.position.as_dvec3() - p).length().max(0.01);
            i / (d * d)
        }
    }
}

/// The EV100 at which the brightest of `lights` (photometric intensities)
/// brings relative intensity 1 at `centre` (the scene's centre): a white
/// surface facing it is at the tone map's knee. `None` without a light
/// that brings any. Clamped to [`EV100`].
pub fn auto_ev100(lights: &[Light], centre: DVec3) -> Option<(f32, usize, f64)> {
    let (i, e) = lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            (
                i,
                illuminance_at(l, centre) * f64::from(l.color.max_element()),
            )
        })
        .filter(|(_, e)| *e > 0.0 && e.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let ev = (e / (std::f64::consts::PI * 1.2)).log2() as f32;
    Some((ev.clamp(EV100[0], EV100[1]), i, e))
}

/// `lights` with their photometric intensities converted to relative
/// ones at `ev100`.
pub fn to_relative(lights: &mut [Light], ev100: f32) {
    let k = scale(ev100);
    for l in lights {
        l.intensity *= k;
    }
}

/// What [`expose`] did.
pub(crate) struct Exposed {
    /// The EV100 used.
    pub ev100: f32,
    /// Without a given EV100: the light that set it and the lux it brings
    /// to the objects' centre (`None`: no light brings any; EV100 0).
    pub brightest: Option<(usize, f64)>,
    /// Lights whose relative intensity was lowered to the relative rule's
    /// limit, with the note's text.
    pub lowered: Vec<(usize, String)>,
}

/// `lights` (photometric intensities) mapped to relative ones at `ev100`,
/// or without one at [`auto_ev100`] of the objects' centre; each result
/// then obeys the relative rule (`crate::validate::intensity`: above the
/// limit lowered, said in `lowered`). The error is a light's index and
/// the rule's message.
pub(crate) fn expose(
    lights: &mut [Light],
    ev100: Option<f32>,
    objects: &[crate::scene::Object],
) -> Result<Exposed, (usize, String)> {
    let (ev, brightest) = match ev100 {
        Some(v) => (v, None),
        None => {
            let c = centre(crate::scene::framing_bounds(objects));
            match auto_ev100(lights, c) {
                Some((ev, i, e)) => (ev, Some((i, e))),
                None => (0.0, None),
            }
        }
    };
    to_relative(lights, ev);
    let mut lowered = Vec::new();
    for (i, l) in lights.iter_mut().enumerate() {
        let (v, adjust) = crate::validate::intensity(l.intensity).map_err(|m| (i, m))?;
        if let Some(a) = adjust {
            lowered.push((i, format!("{} (relative, after the exposure)", a.note())));
        }
        l.intensity = v;
    }
    Ok(Exposed {
        ev100: ev,
        brightest,
        lowered,
    })
}

/// The centre of the box `(lo, hi)`, or the origin for an empty one.
pub fn centre((lo, hi): (DVec3, DVec3)) -> DVec3 {
    let c = (lo + hi) * 0.5;
    if c.is_finite() {
        c
    } else {
        DVec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn sunlight_at_ev15_is_about_one() {
        // 100 000 lux at EV100 15 ("sunny 16"): 100000 / (π 1.2 32768).
        let k = scale(15.0) * 100_000.0;
        assert!((k - 0.8095).abs() < 1e-3, "{k}");
    }

    #[test]
    fn the_brightest_light_sets_the_exposure() {
        let sun = Light::directional(Vec3::Y, Vec3::ONE, 100_000.0);
        let lamp = Light::point(Vec3::new(0.0, 2.0, 0.0), 10.0, Vec3::ONE, 800.0);
        let (ev, i, e) = auto_ev100(&[lamp.clone(), sun.clone()], DVec3::ZERO).unwrap();
        assert_eq!(i, 1);
        assert_eq!(e, 100_000.0);
        let mut lights = [lamp, sun];
        to_relative(&mut lights, ev);
        assert!(
            (lights[1].intensity - 1.0).abs() < 1e-4,
            "{}",
            lights[1].intensity
        );
        // The lamp keeps its ratio: 800 cd at 2 m is 200 lux.
        assert!((lights[0].intensity / 4.0 - 200.0 / 100_000.0).abs() < 1e-7);
        assert!(auto_ev100(&[], DVec3::ZERO).is_none());
    }
}
