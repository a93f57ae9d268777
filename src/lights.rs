//! The frame's lights on the GPU: the block `Lights` ([`LightUniforms`],
//! generated from the interface table), and the light layout of a scene
//! ([`LightLayout`]: how many lights, their kinds and shadows) that is
//! specialised into every material pipeline.
//!
//! Invariants: a scene has at most [`MAX_LIGHTS`] lights (the scene loader
//! refuses more); the layout is fixed when a scene is prepared, and a
//! frame's [`crate::View`] must have lights of the same kinds in the same
//! order (their directions, positions, colours and intensities are free).

use cobble_scene::{Light, LightKind, MAX_LIGHTS};

use crate::interface::spec;
use glam::Vec3;

use crate::error::{RenderError, Result};

pub use crate::interface::{LightData, LightUniforms, MAX_TILES};

/// Lights that get shadow maps (directional and spot, in scene order); the
/// others keep their self-shadow rays only (docs/lighting.md).
pub const MAX_MAP_LIGHTS: usize = 4;

/// Bytes of [`LightUniforms`].
pub const LIGHT_UNIFORM_BYTES: u64 = std::mem::size_of::<LightUniforms>() as u64;

/// The lights of a scene as the pipelines are specialised for them
/// (the light constants of the interface table).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LightLayout {
    /// Lights shaded, at most [`MAX_LIGHTS`].
    pub count: u32,
    /// Bit i: light i is a point light.
    pub point_mask: u32,
    /// Bit i: light i is a spot light.
    pub spot_mask: u32,
    /// Bit i: light i casts shadows (self-shadow rays, and its map if any).
    pub shadow_mask: u32,
    /// Bit i: light i has a shadow map.
    pub map_mask: u32,
}

impl LightLayout {
    /// The layout of `lights`: shadow maps for the first
    /// [`MAX_MAP_LIGHTS`](crate::MAX_MAP_LIGHTS) directional or spot lights that cast shadows
    /// when `maps` is on.
    pub fn of(lights: &[Light], maps: bool) -> Result<LightLayout> {
        if lights.len() > MAX_LIGHTS {
            return Err(RenderError::Scene(format!(
                "at most {MAX_LIGHTS} lights, got {}",
                lights.len()
            )));
        }
        let mut l = LightLayout {
            count: lights.len() as u32,
            ..Default::default()
        };
        let mut map_lights = 0;
        for (i, light) in lights.iter().enumerate() {
            let bit = 1 << i;
            match light.kind {
                LightKind::Point => l.point_mask |= bit,
                LightKind::Spot => l.spot_mask |= bit,
                LightKind::Directional => {}
            }
            if light.shadows {
                l.shadow_mask |= bit;
                if maps && light.kind != LightKind::Point && map_lights < MAX_MAP_LIGHTS {
                    l.map_mask |= bit;
                    map_lights += 1;
                }
            }
        }
        Ok(l)
    }

    /// Whether `lights` have this layout's count and kinds.
    pub fn check(&self, lights: &[Light]) -> Result<()> {
        let kinds = |l: &LightLayout| (l.count, l.point_mask, l.spot_mask);
        let other = LightLayout::of(lights, false)?;
        if kinds(&other) != kinds(self) {
            return Err(RenderError::Scene(format!(
                "the view has {} lights of other kinds than the {} the scene was prepared with \
                 (a frame's lights keep the prepared scene's count and kinds)",
                other.count, self.count
            )));
        }
        Ok(())
    }

    /// The specialization constants (id, value) of this layout.
    pub fn constants(&self) -> [(u32, u32); 5] {
        [
            (spec::LIGHT_COUNT, self.count),
            (spec::POINT_MASK, self.point_mask),
            (spec::SPOT_MASK, self.spot_mask),
            (spec::SHADOW_MASK, self.shadow_mask),
            (spec::MAP_MASK, self.map_mask),
        ]
    }
}

/// The block's entry for `light` (its shadow-map tiles set by the caller).
pub fn light_data(light: &Light) -> LightData {
    let radiance = light.color * light.intensity;
    let (direction, range) = match light.kind {
        LightKind::Directional => (light.direction.normalize_or(Vec3::Y), 0.0),
        LightKind::Point => (Vec3::NEG_Y, light.range),
        LightKind::Spot => (light.direction.normalize_or(Vec3::NEG_Y), light.range),
    };
    let (cos_outer, inv) = if light.kind == LightKind::Spot {
        let co = light.outer_deg.to_radians().cos();
        let ci = light.inner_deg.to_radians().cos();
        (co, 1.0 / (ci - co).max(1e-6))
    } else {
        (-1.0, 1.0)
    };
    LightData {
        position: light.position.extend(1.0).to_array(),
        direction: direction.extend(range.max(1e-6)).to_array(),
        radiance: radiance.extend(-1.0).to_array(),
        cone: [cos_outer, inv, 0.0, 0.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_size_is_the_glsl_one() {
        // 16 lights × 64 B, 16 matrices × 64 B, 2 × 16 vec4, 4 vec4.
        assert_eq!(
            LIGHT_UNIFORM_BYTES,
            16 * 64 + 16 * 64 + 2 * 16 * 16 + 4 * 16
        );
    }
}
