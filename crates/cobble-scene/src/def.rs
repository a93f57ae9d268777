//! The material keys of a scene file or an MTL, before validation: every
//! key optional, so a definition can be overridden key by key. Owned here
//! so both the scene parser (`load`) and the OBJ/MTL reader (`obj`) depend
//! on it and not on each other. Holds no paths resolved and no values
//! checked; `load` does both.

use serde::Deserialize;

/// One material's keys as written (docs/material.md, "Parameters").
#[derive(Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialDef {
    pub height: Option<String>,
    pub normal: Option<String>,
    pub albedo: Option<String>,
    pub depth_scale: Option<f32>,
    pub n_min: Option<i64>,
    pub n_max: Option<i64>,
    pub lod_threshold: Option<f32>,
    pub lod_band: Option<f32>,
    pub shadows: Option<bool>,
    pub shadow_softening: Option<f32>,
    pub height_convention: Option<String>,
    pub normal_convention: Option<String>,
    pub addressing: Option<String>,
    pub pixel_depth: Option<bool>,
    pub discard_outside: Option<bool>,
    pub specular: Option<f32>,
    pub specular_power: Option<f32>,
    /// The `dynamic` table, parsed and checked by `crate::dynamic`.
    pub dynamic: Option<toml::Value>,
}

/// Calls the macro `$m!` with every field of [`MaterialDef`], in order
/// (one list for every per-field operation).
macro_rules! every_field {
    ($m:ident) => {
        $m!(
            height,
            normal,
            albedo,
            depth_scale,
            n_min,
            n_max,
            lod_threshold,
            lod_band,
            shadows,
            shadow_softening,
            height_convention,
            normal_convention,
            addressing,
            pixel_depth,
            discard_outside,
            specular,
            specular_power,
            dynamic
        )
    };
}

impl MaterialDef {
    /// Whether this definition sets key `name` (a field name as written).
    pub(crate) fn sets(&self, name: &str) -> bool {
        macro_rules! sets {
            ($($f:ident),*) => {
                match name {
                    $(stringify!($f) => self.$f.is_some(),)*
                    _ => false,
                }
            };
        }
        every_field!(sets)
    }

    /// This definition with every key `over` sets replacing ours.
    pub(crate) fn overridden_by(&self, over: &MaterialDef) -> MaterialDef {
        macro_rules! pick {
            ($($f:ident),*) => {
                MaterialDef { $($f: over.$f.clone().or_else(|| self.$f.clone()),)* }
            };
        }
        every_field!(pick)
    }
}
