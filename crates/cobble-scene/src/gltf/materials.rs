//! Materials, textures, samplers and images: a glTF material as a cobble
//! [`Material`] (base colour texture × factor → albedo, normal texture →
//! normal map, a flat height and depth scale 0 for the scene file to
//! override; the sampler's wrapS/wrapT → the addressing of u and v), each built once
//! and each image decoded once.
//!
//! Invariants: a material's parameters are [`MaterialParams`]' defaults
//! but for depth scale 0 and the addressing, so they pass
//! [`MaterialParams::validate`]; glTF's metallic-roughness BRDF with the
//! file's factors (clamped to [0, 1]); what is not used (the
//! metallic-roughness, occlusion and emissive textures, alpha) is said in a
//! note. The texture coordinates the
//! textures read (set, `KHR_texture_transform`) are the mesh's: `uvmap`.

use std::path::Path;

use ::gltf::json;
use json::validation::Checked;

use super::container::Doc;
use crate::error::SceneError;
use crate::images::{HeightMap, Rgba8Image};
use crate::material::{
    Addressing, Filter, ImageSource, ImageSources, Material, MaterialParams, Wrap,
};

impl Doc<'_> {
    /// The cobble material for glTF material `index` (None: the default),
    /// built once; for a primitive without texture coordinates
    /// (`textured` false, `item` naming it) a variant without textures
    /// (the base colour factor alone, no normal map), called `NAME
    /// (untextured)`, also built once.
    pub(super) fn material(
        &mut self,
        index: Option<usize>,
        textured: bool,
        item: &str,
    ) -> Result<usize, SceneError> {
        if let Some(&k) = self.material_index.get(&(index, textured)) {
            return Ok(k);
        }
        let mut m = self.build_material(index, textured)?;
        let k = self.materials.len();
        if !textured {
            self.untextured.push((k, m.name.clone(), item.to_string()));
            m.name = format!("{} (untextured)", m.name);
        }
        self.materials.push(m);
        self.material_index.insert((index, textured), k);
        Ok(k)
    }

    pub(super) fn build_material(
        &mut self,
        index: Option<usize>,
        textured: bool,
    ) -> Result<Material, SceneError> {
        let flat = MaterialParams {
            depth_scale: 0.0,
            ..MaterialParams::default()
        };
        let Some(k) = index else {
            return Ok(Material::flat("default"));
        };
        let item = format!("materials[{k}]");
        let Some(m) = self.root.materials.get(k) else {
            return Err(self.err(item, "does not exist"));
        };
        let m = m.clone();
        let name = m.name.clone().unwrap_or_else(|| format!("material{k}"));
        let mut sources = ImageSources::default();
        let mut params = flat;
        let (albedo, normal) =
            self.colour_and_normal(&item, &m, textured, &mut params, &mut sources)?;
        params.emissive = self.emissive(&item, &m)?;
        // glTF's BRDF with the file's factors (the scene file may override).
        let pbr = &m.pbr_metallic_roughness;
        let (metallic, roughness) = (pbr.metallic_factor.0, pbr.roughness_factor.0);
        for (key, v) in [("metallicFactor", metallic), ("roughnessFactor", roughness)] {
            if !v.is_finite() {
                return Err(self.err(format!("{item}.pbrMetallicRoughness.{key}"), "not finite"));
            }
        }
        params.brdf = crate::material::Brdf::MetallicRoughness;
        params.metallic = metallic.clamp(0.0, 1.0);
        params.roughness = roughness.clamp(0.0, 1.0);
        let (surface, emissive_map) =
            self.surface_and_emission(&item, &m, textured, &mut params)?;
        if m.alpha_mode == Checked::Valid(json::material::AlphaMode::Mask) {
            let cutoff = m.alpha_cutoff.map_or(0.5, |c| c.0);
            if !cutoff.is_finite() {
                return Err(self.err(format!("{item}.alphaCutoff"), "not finite"));
            }
            params.alpha_cutoff = Some(cutoff.clamp(0.0, 1.0));
        }
        self.note_ignored(&item, &m);
        // Untextured, no map reads UVs.
        let uv_maps = if textured {
            self.uv_maps(Some(k))?
        } else {
            crate::material::UvMaps::default()
        };
        Ok(Material {
            name,
            height: HeightMap::flat(),
            normal,
            albedo,
            params,
            dynamic: None,
            surface,
            emissive_map,
            sources,
            uv_maps,
        })
    }

    /// The base colour (texture tinted by `baseColorFactor`, or the factor
    /// alone) and normal map of material `item` (`m`), their sources, and
    /// the addressing and magnification of the first one's sampler.
    fn colour_and_normal(
        &mut self,
        item: &str,
        m: &json::Material,
        textured: bool,
        params: &mut MaterialParams,
        sources: &mut ImageSources,
    ) -> Result<(Option<Rgba8Image>, Option<Rgba8Image>), SceneError> {
        let pbr = &m.pbr_metallic_roughness;
        let factor = pbr.base_color_factor.0;
        if factor.iter().any(|x| !x.is_finite()) {
            return Err(self.err(
                format!("{item}.pbrMetallicRoughness.baseColorFactor"),
                "not finite",
            ));
        }
        let factor = factor.map(|x| x.clamp(0.0, 1.0));
        // The texture whose sampler set the addressing and magnification.
        let mut wrapping: Option<(String, (Addressing, Filter))> = None;
        let albedo = match &pbr.base_color_texture {
            Some(info) if textured => {
                let field = format!("{item}.pbrMetallicRoughness.baseColorTexture");
                let (img, file, sampling) =
                    self.texture(&field, info.index.value(), info.tex_coord)?;
                wrapping = Some((field.clone(), sampling));
                (params.addressing, params.magnify) = sampling;
                sources.albedo = Some(ImageSource { field, file });
                Some(tint(img, factor))
            }
            _ if factor != [1.0; 4] => Some(tint(
                Rgba8Image {
                    width: 1,
                    height: 1,
                    data: vec![255; 4],
                },
                factor,
            )),
            _ => None,
        };
        let normal = match &m.normal_texture {
            Some(info) if textured => {
                let field = format!("{item}.normalTexture");
                if info.scale != 1.0 {
                    self.note(&field, format!("scale {} ignored (1 is used)", info.scale));
                }
                let (img, file, sampling) =
                    self.texture(&field, info.index.value(), info.tex_coord)?;
                match &wrapping {
                    Some((first, a)) if *a != sampling => {
                        let first = first.clone();
                        self.note(
                            &field,
                            format!(
                                "its sampler (wrapping, magFilter) differs from {first}'s: drawn \
                                 with that (one sampler per material)"
                            ),
                        );
                    }
                    Some(_) => {}
                    None => (params.addressing, params.magnify) = sampling,
                }
                sources.normal = Some(ImageSource { field, file });
                Some(img)
            }
            _ => None,
        };
        Ok((albedo, normal))
    }

    /// The surface map (metallic-roughness in G and B, occlusion in R) and
    /// emission map of material `item` (`m`), with the occlusion strength.
    fn surface_and_emission(
        &mut self,
        item: &str,
        m: &json::Material,
        textured: bool,
        params: &mut MaterialParams,
    ) -> Result<(Option<Rgba8Image>, Option<Rgba8Image>), SceneError> {
        let pbr = &m.pbr_metallic_roughness;
        // The metallic-roughness (G, B) and occlusion (R) textures as one
        // surface map, read with the material's texture coordinates.
        let mr = match &pbr.metallic_roughness_texture {
            Some(info) if textured => {
                let field = format!("{item}.pbrMetallicRoughness.metallicRoughnessTexture");
                Some(self.texture(&field, info.index.value(), info.tex_coord)?.0)
            }
            _ => None,
        };
        let occlusion = match &m.occlusion_texture {
            Some(info) if textured => {
                let field = format!("{item}.occlusionTexture");
                let strength = info.strength.0;
                if !strength.is_finite() {
                    return Err(self.err(format!("{field}.strength"), "not finite"));
                }
                params.occlusion_strength = strength.clamp(0.0, 1.0);
                Some(self.texture(&field, info.index.value(), info.tex_coord)?.0)
            }
            _ => None,
        };
        let surface = surface_map(mr.as_ref(), occlusion.as_ref());
        let emissive_map = match &m.emissive_texture {
            Some(info) if textured && params.emissive != [0.0; 3] => {
                let field = format!("{item}.emissiveTexture");
                Some(self.texture(&field, info.index.value(), info.tex_coord)?.0)
            }
            _ => None,
        };
        if let (Some(a), Some(b)) = (&mr, &occlusion) {
            if (a.width, a.height) != (b.width, b.height) {
                self.note(
                    &format!("{item}.occlusionTexture"),
                    format!(
                        "{}×{} resampled (nearest) to the metallicRoughnessTexture's {}×{}",
                        b.width, b.height, a.width, a.height
                    ),
                );
            }
        }
        Ok((surface, emissive_map))
    }

    /// Material `item`'s emitted radiance: `emissiveFactor` ×
    /// `KHR_materials_emissive_strength` (1 without it); a negative or
    /// non-finite value is an error, a component above cobble's radiance
    /// limit is lowered to it (a note).
    fn emissive(&mut self, item: &str, m: &json::Material) -> Result<[f32; 3], SceneError> {
        let strength = m
            .extensions
            .as_ref()
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| s.emissive_strength.0);
        let field = format!("{item}.extensions.KHR_materials_emissive_strength");
        if !(strength.is_finite() && strength >= 0.0) {
            return Err(self.err(
                field,
                format!("emissiveStrength {strength} must be finite and ≥ 0"),
            ));
        }
        let factor = m.emissive_factor.0;
        if factor
            .iter()
            .any(|x| !(x.is_finite() && (0.0..=1.0).contains(x)))
        {
            return Err(self.err(
                format!("{item}.emissiveFactor"),
                format!("{factor:?}: each component must be in [0, 1]"),
            ));
        }
        let e = factor.map(|x| x * strength);
        let max = crate::limits::MAX_RADIANCE;
        if e.iter().any(|x| *x > max) {
            self.note(
                &field,
                format!("emitted radiance {e:?} beyond cobble's limit: at most {max} is used"),
            );
        }
        Ok(e.map(|x| x.min(max)))
    }

    /// The note of what material `item` sets that cobble does not use.
    fn note_ignored(&mut self, item: &str, m: &json::Material) {
        let mut ignored = Vec::new();
        if m.alpha_mode == Checked::Valid(json::material::AlphaMode::Blend) {
            ignored.push("alphaMode BLEND (drawn opaque)");
        }
        if m.double_sided {
            ignored.push("doubleSided");
        }
        if !ignored.is_empty() {
            self.note(item, format!("ignored: {}", ignored.join(", ")));
        }
    }

    /// Texture `t`'s image, its file (for messages) and its sampler's
    /// wrapping per axis (`wrapS` u, `wrapT` v; REPEAT without a sampler)
    /// and magnification (`magFilter`; minification is trilinear, with a
    /// note where the file asks for another).
    pub(super) fn texture(
        &mut self,
        field: &str,
        t: usize,
        tex_coord: u32,
    ) -> Result<(Rgba8Image, String, (Addressing, Filter)), SceneError> {
        use json::texture::WrappingMode as W;
        // The set (and KHR_texture_transform) is applied to the mesh's
        // UVs (`uvmap`).
        let _ = tex_coord;
        let Some(tex) = self.root.textures.get(t) else {
            return Err(self.err(field, format!("texture {t} does not exist")));
        };
        let source = tex.source.value();
        let wrap = |w: Checked<W>| match w {
            Checked::Valid(W::ClampToEdge) => Wrap::Clamp,
            Checked::Valid(W::MirroredRepeat) => Wrap::Mirror,
            _ => Wrap::Repeat,
        };
        let mut addressing = Addressing::REPEAT;
        let mut magnify = Filter::Linear;
        if let Some(si) = tex.sampler {
            let Some(s) = self.root.samplers.get(si.value()).cloned() else {
                return Err(self.err(format!("textures[{t}].sampler"), "does not exist"));
            };
            addressing = Addressing {
                u: wrap(s.wrap_s),
                v: wrap(s.wrap_t),
            };
            if s.mag_filter == Some(Checked::Valid(json::texture::MagFilter::Nearest)) {
                magnify = Filter::Nearest;
            }
            let trilinear = Checked::Valid(json::texture::MinFilter::LinearMipmapLinear);
            if let Some(m) = s.min_filter.filter(|m| *m != trilinear) {
                let m = match m {
                    Checked::Valid(f) => format!("{f:?}"),
                    Checked::Invalid => "an unknown filter".into(),
                };
                self.note(
                    &format!("samplers[{}].minFilter", si.value()),
                    format!(
                        "{m}: minified trilinearly (LINEAR_MIPMAP_LINEAR: the LOD and the \
                         parallax search read the mip chain)"
                    ),
                );
            }
        }
        let (img, file) = self.image(source)?;
        Ok((img, file, (addressing, magnify)))
    }

    /// Image `i` decoded (once), with its file for messages.
    pub(super) fn image(&mut self, i: usize) -> Result<(Rgba8Image, String), SceneError> {
        if let Some(done) = self.images.get(&i) {
            return Ok(done.clone());
        }
        let item = format!("images[{i}]");
        let Some(img) = self.root.images.get(i) else {
            return Err(self.err(item, "does not exist"));
        };
        let (uri, view) = (img.uri.clone(), img.buffer_view.map(|v| v.value()));
        let (bytes, file) = match (uri, view) {
            (Some(uri), _) => self.uri_bytes(&format!("{item}.uri"), &uri)?,
            (None, Some(v)) => {
                let (b, _) = self.view(&format!("{item}.bufferView"), v, None)?;
                (b.to_vec(), format!("{} {item}", self.path.display()))
            }
            (None, None) => return Err(self.err(item, "has neither uri nor bufferView")),
        };
        let decoded = Rgba8Image::decode(Path::new(&file), &bytes)
            .map_err(|e| self.err(&item, e.to_string()))?;
        self.images.insert(i, (decoded.clone(), file.clone()));
        Ok((decoded, file))
    }
}

/// An sRGB image times a linear RGBA factor (colour in linear light).
pub(super) fn tint(mut img: Rgba8Image, factor: [f32; 4]) -> Rgba8Image {
    if factor == [1.0; 4] {
        return img;
    }
    let to_linear = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let to_srgb = |l: f32| {
        let s = if l <= 0.003_130_8 {
            l * 12.92
        } else {
            1.055 * l.powf(1.0 / 2.4) - 0.055
        };
        (s.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    let table: Vec<f32> = (0..=255u8).map(to_linear).collect();
    for p in img.data.chunks_exact_mut(4) {
        for c in 0..3 {
            p[c] = to_srgb(table[p[c] as usize] * factor[c]);
        }
        p[3] = (p[3] as f32 * factor[3]).round().clamp(0.0, 255.0) as u8;
    }
    img
}

/// The surface map of a metallic-roughness texture (green roughness, blue
/// metalness) and an occlusion texture (red), at the former's size (the
/// occlusion resampled to it, nearest, where they differ): occlusion in
/// red, roughness in green, metalness in blue, 255 where a texture is
/// absent; `None` without either.
fn surface_map(mr: Option<&Rgba8Image>, occlusion: Option<&Rgba8Image>) -> Option<Rgba8Image> {
    let base = mr.or(occlusion)?;
    let (w, h) = (base.width, base.height);
    let at = |img: &Rgba8Image, x: u32, y: u32, c: usize| {
        let (sx, sy) = (
            (x as u64 * img.width as u64 / w as u64) as u32,
            (y as u64 * img.height as u64 / h as u64) as u32,
        );
        img.data[4 * (sy * img.width + sx) as usize + c]
    };
    let mut data = Vec::with_capacity(4 * (w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            data.push(occlusion.map_or(255, |o| at(o, x, y, 0)));
            data.push(mr.map_or(255, |m| at(m, x, y, 1)));
            data.push(mr.map_or(255, |m| at(m, x, y, 2)));
            data.push(255);
        }
    }
    Some(Rgba8Image {
        width: w,
        height: h,
        data,
    })
}
