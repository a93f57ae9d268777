//! Material pipelines: the key that selects a variant (method, material features, outputs, target formats)
//! and the cache that creates each pipeline once.
//!
//! Invariant: a pipeline is created only by [`PipelineCache::ensure`],
//! which the renderer calls when a scene is prepared (or when the
//! offscreen path meets a new method); recording only looks pipelines up.

use std::collections::HashMap;

use cobble_scene::{HeightConvention, MaterialParams, NormalConvention};
use cobble_vk::{vk, Device, GraphicsDesc, Pipeline};

use crate::camera::DepthConvention;
use crate::error::{RenderError, Result};
use crate::gpu::{VERTEX_ATTRIBUTES, VERTEX_STRIDE};
use crate::interface::{self, spec, AOV_FORMAT, AOV_TARGETS};
use crate::lights::LightLayout;
use crate::options::Method;
use crate::shaders;

/// Formats of the attachments a frame is recorded into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TargetFormats {
    /// Colour attachment 0 (the shaded image).
    pub color: vk::Format,
    /// Depth attachment; without one there is no depth test and no
    /// displaced depth.
    pub depth: Option<vk::Format>,
    /// Whether the AOV attachments (1..=4, RGBA32F) follow the colour.
    pub aov: bool,
    /// Which way the depth attachment's values run (the depth test and
    /// the displaced depth's direction); the default, standard.
    pub depth_convention: DepthConvention,
}

/// The material features that select specialization constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Features {
    /// Write the displaced depth.
    pub pixel_depth: bool,
    /// Soft self-shadows along the light ray.
    pub shadows: bool,
    /// The material has an albedo map (else a constant grey).
    pub albedo: bool,
    /// The normal map is DirectX-style (green down).
    pub normal_dx: bool,
    /// The height map stores depth (white = deepest).
    pub height_is_depth: bool,
    /// Discard rays whose hit leaves the UV domain.
    pub discard: bool,
    /// The addressing per axis as `Addressing::code` (the exact methods
    /// address texels themselves).
    pub addressing: u32,
    /// The packed layout (heights in the normal texture's alpha).
    pub packed: bool,
    /// The normal map holds X and Y only (BC5, `compression = "bc"`).
    pub normal_rg: bool,
    /// glTF's metallic-roughness BRDF (`brdf = "metallic-roughness"`).
    pub metallic_roughness: bool,
    /// The material has a surface map (`Material::surface`).
    pub surface: bool,
    /// The material has an emission map (`Material::emissive_map`).
    pub emissive_map: bool,
    /// Alpha testing (`alpha_cutoff`, with an albedo map).
    pub alpha_mask: bool,
    /// Some map has its own mapping of the texture coordinates
    /// (`Material::uv_maps`).
    pub uv_maps: bool,
}

impl Features {
    /// The features of a material's parameters.
    pub fn of(
        p: &MaterialParams,
        has_albedo: bool,
        maps: (bool, bool),
        uv_maps: &cobble_scene::UvMaps,
    ) -> Features {
        let (has_surface, has_emissive_map) = maps;
        Features {
            pixel_depth: p.pixel_depth,
            shadows: p.shadows,
            albedo: has_albedo,
            normal_dx: p.normal_convention == NormalConvention::Dx,
            height_is_depth: p.height_convention == HeightConvention::Depth,
            discard: p.discard_outside,
            addressing: p.addressing.code(),
            packed: p.packed,
            normal_rg: p.compression == cobble_scene::Compression::Bc,
            metallic_roughness: p.brdf == cobble_scene::Brdf::MetallicRoughness,
            surface: has_surface && p.brdf == cobble_scene::Brdf::MetallicRoughness,
            emissive_map: has_emissive_map,
            alpha_mask: p.alpha_cutoff.is_some() && has_albedo,
            uv_maps: uv_maps.any(),
        }
    }
}

/// Everything that selects one material pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// The parallax method (the fragment shader variant).
    pub method: Method,
    /// The material features (specialization constants).
    pub features: Features,
    /// Index into [`crate::DEBUG_VIEWS`].
    pub debug_view: u32,
    /// The attachment formats the pipeline renders into.
    pub formats: TargetFormats,
    /// The frame's lights (specialised: count, kinds, shadows).
    pub lights: LightLayout,
    /// A shadow-map caster (depth only, docs/lighting.md).
    pub caster: bool,
}

impl PipelineKey {
    /// The key for a material drawn with `method` into `formats`. The
    /// displaced depth is written only where the material asks for it, the
    /// method can (see the method table) and there is a depth attachment.
    pub fn new(
        method: Method,
        features: Features,
        debug_view: u32,
        formats: TargetFormats,
        lights: LightLayout,
    ) -> Self {
        let mut features = features;
        features.pixel_depth &= method.writes_depth() && formats.depth.is_some();
        PipelineKey {
            method,
            features,
            debug_view,
            formats,
            lights,
            caster: false,
        }
    }

    /// The shadow-map caster of a material drawn with `method`: the
    /// method's ray cast from the light's side where the material writes
    /// its displaced depth, else the flat polygon (bump). Features the
    /// depth does not depend on are cleared so materials share casters.
    pub fn caster(method: Method, features: Features) -> Self {
        let displaced = method.writes_depth() && features.pixel_depth;
        PipelineKey {
            method: if displaced { method } else { Method::Bump },
            features: Features {
                pixel_depth: displaced,
                shadows: false,
                albedo: false,
                normal_dx: false,
                normal_rg: false,
                metallic_roughness: false,
                surface: false,
                emissive_map: false,
                alpha_mask: false,
                uv_maps: false,
                ..features
            },
            debug_view: 0,
            formats: TargetFormats {
                color: vk::Format::UNDEFINED,
                depth: Some(crate::shadows::ATLAS_FORMAT),
                aov: false,
                depth_convention: DepthConvention::Standard,
            },
            lights: LightLayout::default(),
            caster: true,
        }
    }

    /// Whether the colour target stores linear radiance (a float format):
    /// no tone map in the shader (docs/lighting.md).
    pub fn linear_output(&self) -> bool {
        is_float(self.formats.color)
    }
}

/// Most soft-shadow taps every material pipeline is specialised with.
const SHADOW_TAPS: u32 = 24;

/// Pipelines by key, created once.
#[derive(Default)]
pub struct PipelineCache {
    pipelines: HashMap<PipelineKey, Pipeline>,
}

impl PipelineCache {
    /// The pipeline of `key`, if it was created.
    pub fn get(&self, key: &PipelineKey) -> Result<&Pipeline> {
        self.pipelines
            .get(key)
            .ok_or_else(|| RenderError::NotPrepared(format!("{key:?}")))
    }

    /// Number of pipelines created so far.
    pub fn len(&self) -> usize {
        self.pipelines.len()
    }

    /// Creates the pipeline of `key` unless it exists.
    pub fn ensure(&mut self, device: &Device, key: PipelineKey) -> Result<()> {
        if self.pipelines.contains_key(&key) {
            return Ok(());
        }
        let f = key.features;
        let variant = shaders::MATERIAL_VARIANTS
            .iter()
            .find(|v| {
                v.method == key.method.index()
                    && v.pixel_depth == f.pixel_depth
                    && v.aov == (key.formats.aov && !key.caster)
                    && v.caster == key.caster
            })
            .ok_or_else(|| {
                RenderError::Scene(format!("no shader variant for {}", key.method.name()))
            })?;
        let vs = shaders::words(shaders::MATERIAL_VERT);
        let reversed = key.formats.depth.is_some() && key.formats.depth_convention.reversed();
        let mut fs = shaders::words(variant.spirv);
        if reversed {
            reverse_conservative_depth(&mut fs, variant.reverse_z);
        }
        let mut values = vec![
            (spec::SHADOWS, f.shadows as u32),
            (spec::HAS_ALBEDO, f.albedo as u32),
            (spec::NORMAL_DX, f.normal_dx as u32),
            (spec::HEIGHT_IS_DEPTH, f.height_is_depth as u32),
            (spec::DISCARD_OUTSIDE, f.discard as u32),
            (spec::REFINE_STEPS, key.method.refine_steps()),
            (spec::SHADOW_TAPS_MAX, SHADOW_TAPS),
            (spec::DEBUG_VIEW, key.debug_view),
            (spec::ADDRESSING, f.addressing),
            (spec::LINEAR_OUTPUT, key.linear_output() as u32),
            (spec::PACKED, f.packed as u32),
            (spec::NORMAL_RG, f.normal_rg as u32),
            (spec::METALLIC_ROUGHNESS, f.metallic_roughness as u32),
            (spec::HAS_SURFACE, f.surface as u32),
            (spec::HAS_EMISSIVE_MAP, f.emissive_map as u32),
            (spec::ALPHA_MASK, f.alpha_mask as u32),
            (spec::UV_MAPS, f.uv_maps as u32),
            (spec::REVERSED_DEPTH, reversed as u32),
        ];
        values.extend(key.lights.constants());
        let spec = interface::spec_data(&values).map_err(RenderError::Scene)?;
        let mut formats = if key.caster {
            Vec::new()
        } else {
            vec![key.formats.color]
        };
        if key.formats.aov && !key.caster {
            formats.extend([AOV_FORMAT; AOV_TARGETS]);
        }
        let name = format!(
            "material {}{}",
            key.method.name(),
            if key.caster { " caster" } else { "" }
        );
        let p = Pipeline::graphics(
            device,
            &GraphicsDesc {
                name: &name,
                vertex: &vs,
                fragment: &fs,
                specialization: &spec,
                vertex_stride: VERTEX_STRIDE,
                attributes: &VERTEX_ATTRIBUTES,
                color_formats: &formats,
                depth_format: key.formats.depth,
                depth_compare: key.formats.depth_convention.compare_op(),
                cull_back: true,
                bindings: &interface::bindings("material"),
                push_constant_bytes: interface::push_bytes("material"),
            },
        )?;
        self.pipelines.insert(key, p);
        Ok(())
    }
}

/// Rewrites a fragment module's conservative depth `DepthGreater` (the
/// displaced depth is never nearer than the polygon, standard depth) to
/// `DepthLess` (the same promise under reverse-Z), so one compiled
/// variant serves both conventions; the shader picks the nearer-or-equal
/// side with `REVERSED_DEPTH`. `patch` is the variant's
/// [`shaders::Variant::reverse_z`] (found by build.rs with rspirv).
pub(crate) fn reverse_conservative_depth(words: &mut [u32], patch: &[(u32, u32)]) {
    for &(at, word) in patch {
        words[at as usize] = word;
    }
}

/// Whether `f` is a floating-point colour format.
pub fn is_float(f: vk::Format) -> bool {
    matches!(
        f,
        vk::Format::R16G16B16A16_SFLOAT
            | vk::Format::R32G32B32A32_SFLOAT
            | vk::Format::B10G11R11_UFLOAT_PACK32
            | vk::Format::R16G16B16_SFLOAT
            | vk::Format::R32G32B32_SFLOAT
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// There is one variant per (method, depth write where the method can,
    /// AOV), a caster per depth-writing method and the flat one.
    #[test]
    fn one_variant_per_method_and_output_set() {
        let expected: usize = Method::ALL
            .iter()
            .map(|m| if m.writes_depth() { 5 } else { 2 })
            .sum::<usize>()
            + 1;
        assert_eq!(shaders::MATERIAL_VARIANTS.len(), expected);
    }

    /// Every displaced-depth variant's reverse-Z patch changes exactly one
    /// word (build.rs checks with rspirv that it turns `DepthGreater` into
    /// `DepthLess` and nothing else), the same word value in every
    /// variant; variants without depth have none.
    #[test]
    fn reverse_z_rewrites_the_conservative_depth_of_depth_variants() {
        let mut values = Vec::new();
        for v in shaders::MATERIAL_VARIANTS {
            let before = shaders::words(v.spirv);
            let mut w = before.clone();
            reverse_conservative_depth(&mut w, v.reverse_z);
            assert_eq!(
                v.reverse_z.len(),
                v.pixel_depth as usize,
                "method {}",
                v.method
            );
            let changed: Vec<(u32, u32)> = w
                .iter()
                .zip(&before)
                .filter(|(a, b)| a != b)
                .map(|(a, b)| (*b, *a))
                .collect();
            assert_eq!(changed.len(), v.reverse_z.len(), "method {}", v.method);
            values.extend(changed);
        }
        values.dedup();
        assert_eq!(values.len(), 1, "one mode, one replacement: {values:?}");
    }
}
