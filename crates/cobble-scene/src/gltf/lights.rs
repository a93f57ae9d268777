//! `KHR_lights_punctual` lights: directional, point and spot lights at
//! their node's world pose at t = 0.
//!
//! Invariants: a light returned has its colour, intensity, range and cone
//! within [`crate::limits`] (values above them are lowered, with a note);
//! what glTF lets a light leave unsaid (no range, no spot cone) is filled
//! in with a note, and a light its node gives no direction or position
//! in range is ignored (a note).

use ::gltf::json;
use glam::{Mat4, Vec3};
use json::validation::Checked;

use super::container::Doc;
use crate::error::SceneError;
use crate::limits::{MAX_COORD, MAX_RADIANCE, MAX_SPOT_DEG};
use crate::scene::{Light, LightKind};

impl Doc<'_> {
    /// Light `l` on node `item` with world matrix `world` at t = 0: a
    /// directional light toward the node's +z, or a point or spot light at
    /// its origin (a spot's cone along its -z). A light its node gives no
    /// direction or a position outside ±[`MAX_COORD`] is ignored (a note).
    pub(super) fn light(
        &mut self,
        item: &str,
        l: usize,
        world: Mat4,
        animated: bool,
    ) -> Result<Option<Light>, SceneError> {
        use json::extensions::scene::khr_lights_punctual::Type as L;
        let litem = format!("KHR_lights_punctual.lights[{l}]");
        let light = self
            .root
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .and_then(|k| k.lights.get(l))
            .cloned();
        let Some(light) = light else {
            return Err(self.err(
                format!("{item}.extensions.KHR_lights_punctual.light"),
                format!("light {l} does not exist"),
            ));
        };
        let kind = match light.type_ {
            Checked::Valid(L::Directional) => LightKind::Directional,
            Checked::Valid(L::Point) => LightKind::Point,
            Checked::Valid(L::Spot) => LightKind::Spot,
            Checked::Invalid => return Err(self.err(format!("{litem}.type"), "unknown type")),
        };
        if light
            .color
            .iter()
            .chain([&light.intensity])
            .any(|x| !x.is_finite() || *x < 0.0)
        {
            return Err(self.err(litem, "color and intensity must be finite and non-negative"));
        }
        // +z toward a directional light; a spot's cone along -z.
        let z = world.z_axis.truncate().normalize_or_zero();
        let position = world.w_axis.truncate();
        if kind != LightKind::Point && (!z.is_finite() || z == Vec3::ZERO) {
            self.note(
                &litem,
                format!("ignored: its node {item} gives it no direction"),
            );
            return Ok(None);
        }
        if kind != LightKind::Directional
            && !(position.is_finite() && position.abs().max_element() <= MAX_COORD)
        {
            self.note(
                &litem,
                format!(
                    "ignored: its node {item} places it at {:?}, outside ±{MAX_COORD:e}",
                    position.to_array()
                ),
            );
            return Ok(None);
        }
        if animated {
            self.note(&litem, "its node's animation is not applied to the light");
        }
        let mut intensity = light.intensity;
        if intensity > MAX_RADIANCE {
            self.note(
                &litem,
                format!("intensity {intensity} lowered to {MAX_RADIANCE}"),
            );
            intensity = MAX_RADIANCE;
        }
        let color = Vec3::from(light.color).min(Vec3::splat(MAX_RADIANCE));
        if kind == LightKind::Directional {
            return Ok(Some(Light::directional(z, color, intensity)));
        }
        let range = self.light_range(&litem, light.range, intensity)?;
        let point = Light::point(position, range, color, intensity);
        if kind == LightKind::Point {
            return Ok(Some(point));
        }
        let (inner_deg, outer_deg) = self.cone(&litem, light.spot.as_ref())?;
        Ok(Some(Light {
            kind,
            direction: -z,
            inner_deg,
            outer_deg,
            ..point
        }))
    }

    /// A point or spot light's range (`None`: infinite in glTF, replaced
    /// by the distance where `intensity` / distance² falls to 0.005).
    fn light_range(
        &mut self,
        litem: &str,
        range: Option<f32>,
        intensity: f32,
    ) -> Result<f32, SceneError> {
        Ok(match range {
            Some(r) if !(r.is_finite() && r > 0.0) => {
                return Err(self.err(
                    format!("{litem}.range"),
                    format!("must be finite and greater than 0, got {r}"),
                ))
            }
            Some(r) if r > MAX_COORD => {
                self.note(litem, format!("range {r} lowered to {MAX_COORD:e}"));
                MAX_COORD
            }
            Some(r) => r,
            None => {
                let r = (intensity / 0.005).sqrt().clamp(0.01, MAX_COORD);
                self.note(
                    litem,
                    format!(
                        "no range (infinite): {r} is used, where intensity / distance² falls \
                     to 0.005"
                    ),
                );
                r
            }
        })
    }

    /// A spot light's cone half-angles in degrees (inner, outer).
    fn cone(
        &mut self,
        litem: &str,
        spot: Option<&json::extensions::scene::khr_lights_punctual::Spot>,
    ) -> Result<(f32, f32), SceneError> {
        let (inner, outer) = spot.map_or((0.0, std::f32::consts::FRAC_PI_4), |s| {
            (s.inner_cone_angle, s.outer_cone_angle)
        });
        if !(inner.is_finite() && inner >= 0.0) {
            return Err(self.err(
                format!("{litem}.spot.innerConeAngle"),
                format!("must be finite and at least 0, got {inner}"),
            ));
        }
        if !(outer.is_finite() && outer > 0.0) {
            return Err(self.err(
                format!("{litem}.spot.outerConeAngle"),
                format!("must be finite and greater than 0, got {outer}"),
            ));
        }
        let mut outer_deg = outer.to_degrees();
        if outer_deg > MAX_SPOT_DEG {
            self.note(
                litem,
                format!("outerConeAngle {outer_deg}° lowered to {MAX_SPOT_DEG}°"),
            );
            outer_deg = MAX_SPOT_DEG;
        }
        let mut inner_deg = inner.to_degrees();
        if inner_deg >= outer_deg {
            let was = inner_deg;
            inner_deg = 0.9 * outer_deg;
            self.note(
                litem,
                format!(
                    "innerConeAngle {was}° not below the outer angle {outer_deg}°: \
                 {inner_deg}° is used"
                ),
            );
        }
        Ok((inner_deg, outer_deg))
    }
}
