//! The material keys of a scene file or an MTL, before validation: every
//! key optional, so a definition can be overridden key by key. Owned here
//! so both the scene parser (`load`) and the OBJ/MTL reader (`obj`) depend
//! on it and not on each other. Holds no paths resolved and no values
//! checked; `load` does both.
//!
//! An object's `overrides` ([`Overrides`]) are either material keys (over
//! an OBJ's MTL material) or one table of keys per glTF material name:
//! each key of the table is read as a material key when it is one, and as
//! a glTF material's name otherwise, so errors keep the TOML spans of the
//! values at fault.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, DeserializeSeed, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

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
    pub addressing: Option<AddressingDef>,
    pub pixel_depth: Option<bool>,
    pub discard_outside: Option<bool>,
    pub specular: Option<f32>,
    pub specular_power: Option<f32>,
    pub packed: Option<bool>,
    pub compression: Option<String>,
    pub magnify: Option<String>,
    pub brdf: Option<String>,
    pub metallic: Option<f32>,
    pub roughness: Option<f32>,
    pub alpha_cutoff: Option<f32>,
    /// Emitted radiance, linear RGB.
    pub emissive: Option<[f32; 3]>,
    /// The `dynamic` table, parsed and checked by `crate::dynamic`.
    pub dynamic: Option<toml::Value>,
}

/// `addressing`: one mode for both axes, or `[u, v]`.
#[derive(Deserialize, Clone)]
#[serde(untagged)]
pub(crate) enum AddressingDef {
    Both(String),
    Axes([String; 2]),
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
            packed,
            compression,
            magnify,
            brdf,
            metallic,
            roughness,
            alpha_cutoff,
            emissive,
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

/// An object's `overrides`.
#[derive(Clone)]
pub(crate) enum Overrides {
    /// Material keys: `overrides = { depth_scale = 0.04 }` (OBJ objects).
    Keys(Box<MaterialDef>),
    /// A table of keys per glTF material name: `[objects.overrides.Stone]`.
    Named(BTreeMap<String, MaterialDef>),
}

impl<'de> Deserialize<'de> for Overrides {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(OverridesVisitor)
    }
}

struct OverridesVisitor;

impl<'de> Visitor<'de> for OverridesVisitor {
    type Value = Overrides;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a table of material keys, or a table per glTF material name")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Overrides, A::Error> {
        let mut keys = MaterialDef::default();
        let mut first_key: Option<String> = None;
        let mut named = BTreeMap::new();
        while let Some(key) = map.next_key::<String>()? {
            macro_rules! key {
                ($($f:ident),*) => {
                    match key.as_str() {
                        $(stringify!($f) => {
                            keys.$f = Some(map.next_value()?);
                            true
                        })*
                        _ => false,
                    }
                };
            }
            if every_field!(key) {
                first_key.get_or_insert_with(|| key.clone());
            } else {
                let def = map.next_value_seed(NamedSeed(&key))?;
                named.insert(key, def);
            }
            if let (Some(k), Some(name)) = (&first_key, named.keys().next()) {
                return Err(de::Error::custom(format!(
                    "mixes a material key (`{k}`) with a table for a glTF material (`{name}`)"
                )));
            }
        }
        Ok(if named.is_empty() {
            Overrides::Keys(Box::new(keys))
        } else {
            Overrides::Named(named)
        })
    }
}

/// The table of a key that is not a material key: a glTF material's.
struct NamedSeed<'a>(&'a str);

impl<'de> DeserializeSeed<'de> for NamedSeed<'_> {
    type Value = MaterialDef;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<MaterialDef, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for NamedSeed<'_> {
    type Value = MaterialDef;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a table of material keys (`{}` is not a material key, so it names a glTF material)",
            self.0
        )
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MaterialDef, A::Error> {
        MaterialDef::deserialize(de::value::MapAccessDeserializer::new(map))
    }
}
