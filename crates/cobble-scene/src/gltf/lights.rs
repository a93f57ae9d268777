//! `KHR_lights_punctual` lights: directional, point and spot lights at
//! their node's world pose at t = 0.
//!
//! Invariants: a light returned satisfies the light rules of
//! [`crate::validate`], the same as a scene file's light: a colour,
//! intensity, range or cone angle invalid in itself (not finite,
//! negative, a cone beyond 90°, an inner angle not below the outer) is an
//! error naming the glTF value by its JSON path
//! (`extensions.KHR_lights_punctual.lights[0].intensity`); one only
//! beyond cobble's limit (a range above 1e6, a cone above 89°, an
//! intensity above [`MAX_PHOTOMETRIC`](crate::photometric::MAX_PHOTOMETRIC)
//! lux or candela) is brought to it with a note naming the value, as in a
//! scene file; a position outside ±[`MAX_COORD`] is an error naming the
//! node. Intensities are returned as the file gives them, in lux and
//! candela, and an undefined range as infinite: `load_gltf_scene` exposes
//! them (`crate::photometric`) and then fills the ranges in. A spot
//! without a cone gets glTF's default (a note), and a light its node gives
//! no direction is ignored (a note).

use ::gltf::json;
use glam::{Mat4, Vec3};
use json::extensions::scene::khr_lights_punctual::{Light as JsonLight, Spot};
use json::validation::Checked;

use super::container::Doc;
use crate::error::SceneError;
use crate::limits::MAX_COORD;
use crate::scene::{Light, LightKind};
use crate::validate;

impl Doc<'_> {
    /// Light `l` on node `item` with world matrix `world` at t = 0: a
    /// directional light toward the node's +z, or a point or spot light at
    /// its origin (a spot's cone along its -z). A light its node gives no
    /// direction is ignored (a note); one it places outside ±[`MAX_COORD`]
    /// is an error naming the node.
    pub(super) fn light(
        &mut self,
        item: &str,
        l: usize,
        world: Mat4,
        animated: bool,
    ) -> Result<Option<(Light, String)>, SceneError> {
        use json::extensions::scene::khr_lights_punctual::Type as L;
        let litem = format!("extensions.KHR_lights_punctual.lights[{l}]");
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
        let at = |key: &str| format!("{litem}.{key}");
        let color = self.fit(&at("color"), validate::color(Vec3::from(light.color)), id)?;
        let intensity = self.fit(
            &at("intensity"),
            validate::photometric_intensity(light.intensity),
            id,
        )?;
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
        if kind != LightKind::Directional {
            validate::coord(position)
                .map_err(|m| self.err(item, format!("the position of {litem}: {m}")))?;
        }
        if animated {
            self.note(&litem, "its node's animation is not applied to the light");
        }
        if kind == LightKind::Directional {
            return Ok(Some((Light::directional(z, color, intensity), litem)));
        }
        let range = match light.range {
            Some(r) => self.fit(&at("range"), validate::light_range(r), id)?,
            // Filled in once the intensity is exposed (`range_for`).
            None => f32::INFINITY,
        };
        let point = Light::point(position, range, color, intensity);
        if kind == LightKind::Point {
            return Ok(Some((point, litem)));
        }
        let (inner_deg, outer_deg) = self.cone(&litem, &light)?;
        let spot = Light {
            kind,
            direction: -z,
            inner_deg,
            outer_deg,
            ..point
        };
        Ok(Some((spot, litem)))
    }

    /// A spot light's cone half-angles in degrees (inner, outer), by the
    /// rules of a scene file's `inner_angle` and `outer_angle` (glTF's
    /// defaults, 0 and π/4, without a `spot`); the messages add the value
    /// in radians as the file has it.
    fn cone(&mut self, litem: &str, light: &JsonLight) -> Result<(f32, f32), SceneError> {
        let default = Spot {
            inner_cone_angle: 0.0,
            outer_cone_angle: std::f32::consts::FRAC_PI_4,
        };
        let spot = light.spot.as_ref().unwrap_or(&default);
        let (inner, outer) = (spot.inner_cone_angle, spot.outer_cone_angle);
        let radians = |r: f32| move |m: String| format!("{m} ({r} radians in the file)");
        let given = outer.to_degrees();
        let outer_deg = self.fit(
            &format!("{litem}.spot.outerConeAngle"),
            validate::outer_angle(given),
            radians(outer),
        )?;
        let inner_deg = self.fit(
            &format!("{litem}.spot.innerConeAngle"),
            validate::inner_angle(inner.to_degrees(), given, outer_deg),
            radians(inner),
        )?;
        Ok((inner_deg, outer_deg))
    }
}

/// A message as it is (for [`Doc::fit`]).
pub(super) fn id(m: String) -> String {
    m
}

/// The range cobble gives a point or spot light of relative `intensity`
/// whose glTF range is undefined (infinite): the distance where
/// intensity / distance² falls to 0.005, within [0.01, [`MAX_COORD`]].
pub(super) fn range_for(intensity: f32) -> f32 {
    (intensity / 0.005).sqrt().clamp(0.01, MAX_COORD)
}
