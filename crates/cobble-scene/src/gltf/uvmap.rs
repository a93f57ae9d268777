//! Which texture coordinates a glTF material's textures read, and how:
//! the set (`texCoord`, or `KHR_texture_transform`'s `texCoord` over it)
//! and the extension's affine transform (offset, rotation, scale), both
//! applied to the primitive's UVs when its mesh is read (cobble has one UV
//! set per material, which every map and the parallax search share).
//!
//! Invariants: the transform's values are finite (else an error naming
//! the JSON path); a material whose textures disagree gets the mapping of
//! the first of `baseColorTexture`, `normalTexture`, `metallicRoughnessTexture`,
//! `occlusionTexture`, `emissiveTexture` that has one, with a
//! note naming the other; a material without textures maps nothing
//! (TEXCOORD_0, identity).

use ::gltf::json;
use serde::Deserialize;

use super::container::{Doc, UvMapping};
use crate::error::SceneError;
use crate::material::{UvAffine, UvMaps};

/// `KHR_texture_transform` as written (defaults of the extension).
#[derive(Deserialize, Clone, Copy, PartialEq, Debug)]
#[serde(rename_all = "camelCase")]
struct Transform {
    #[serde(default)]
    offset: [f32; 2],
    #[serde(default)]
    rotation: f32,
    #[serde(default = "unit_scale")]
    scale: [f32; 2],
    tex_coord: Option<u32>,
}

fn unit_scale() -> [f32; 2] {
    [1.0, 1.0]
}

impl UvMapping {
    const PLAIN: UvMapping = UvMapping {
        set: 0,
        affine: None,
    };

    /// `uv` mapped.
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        match self.affine {
            None => uv,
            Some([a, b, c, d, e, f]) => [a * uv[0] + b * uv[1] + e, c * uv[0] + d * uv[1] + f],
        }
    }

    /// Whether the transform turns or mirrors the UV axes or scales them
    /// unequally (tangents given for the untransformed UVs then no longer
    /// follow the mapped ones).
    pub fn turns_axes(&self) -> bool {
        self.affine
            .is_some_and(|[a, b, c, d, ..]| b != 0.0 || c != 0.0 || a != d || a <= 0.0)
    }
}

/// Which of a material's maps a texture is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Albedo,
    Normal,
    Surface,
    Emissive,
}

/// `texture`'s mapping as a map of the mesh's UVs, which are `tiling`
/// times `base` of the same set: `tiling · M_t(M_b⁻¹(uv / tiling))`, the
/// linear part `A_t A_b⁻¹`, the offset `tiling (t_t − A_t A_b⁻¹ t_b)`.
/// `None` for another set, or a base that is not invertible.
fn relative(base: &UvMapping, texture: &UvMapping, tiling: f32) -> Option<UvAffine> {
    if base.set != texture.set {
        return None;
    }
    let full = |m: &UvMapping| m.affine.unwrap_or([1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let ([a, b, c, d, e, f], [p, q, r, s, g, h]) = (full(base), full(texture));
    let det = a * d - b * c;
    if !(det.is_finite() && det.abs() > 1e-12) {
        return None;
    }
    // A_b⁻¹ = [d −b; −c a] / det; L = A_t A_b⁻¹.
    let (ia, ib, ic, id) = (d / det, -b / det, -c / det, a / det);
    let l = [
        p * ia + q * ic,
        p * ib + q * id,
        r * ia + s * ic,
        r * ib + s * id,
    ];
    let off = [
        tiling * (g - (l[0] * e + l[1] * f)),
        tiling * (h - (l[2] * e + l[3] * f)),
    ];
    let out = [l[0], l[1], l[2], l[3], off[0], off[1]];
    out.iter().all(|x| x.is_finite()).then_some(out)
}

/// The extension's matrix T · R · S (the specification's order): for
/// rotation r, u' = cos r · sx · u + sin r · sy · v + ox and
/// v' = −sin r · sx · u + cos r · sy · v + oy.
fn affine(t: &Transform) -> Option<[f32; 6]> {
    let identity = t.offset == [0.0, 0.0] && t.rotation == 0.0 && t.scale == [1.0, 1.0];
    if identity {
        return None;
    }
    let (s, c) = t.rotation.sin_cos();
    let [sx, sy] = t.scale;
    Some([c * sx, s * sy, -s * sx, c * sy, t.offset[0], t.offset[1]])
}

impl Doc<'_> {
    /// The mapping of the textures of glTF material `index` (see the
    /// module doc); errors name the JSON path of a non-finite value.
    pub(super) fn uv_mapping(&mut self, index: Option<usize>) -> Result<UvMapping, SceneError> {
        let Some(k) = index else {
            return Ok(UvMapping::PLAIN);
        };
        if let Some(done) = self.uv_mappings.get(&k) {
            return Ok(*done);
        }
        let mapping = self.build_uv_mapping(k)?;
        self.uv_mappings.insert(k, mapping);
        Ok(mapping)
    }

    fn build_uv_mapping(&mut self, k: usize) -> Result<UvMapping, SceneError> {
        let Some(m) = self.root.materials.get(k).cloned() else {
            return Ok(UvMapping::PLAIN);
        };
        let item = format!("materials[{k}]");
        let pbr = &m.pbr_metallic_roughness;
        let key = "KHR_texture_transform";
        let info = |field: String, i: &json::texture::Info| {
            let ext = i.extensions.as_ref().and_then(|e| e.others.get(key));
            (field, i.tex_coord, ext.cloned())
        };
        let base = (pbr.base_color_texture.as_ref())
            .map(|i| info(format!("{item}.pbrMetallicRoughness.baseColorTexture"), i));
        let normal = m.normal_texture.as_ref().map(|i| {
            let ext = i.extensions.as_ref().and_then(|e| e.others.get(key));
            (format!("{item}.normalTexture"), i.tex_coord, ext.cloned())
        });
        let surface = pbr.metallic_roughness_texture.as_ref().map(|i| {
            info(
                format!("{item}.pbrMetallicRoughness.metallicRoughnessTexture"),
                i,
            )
        });
        let occlusion = m.occlusion_texture.as_ref().map(|i| {
            let ext = i.extensions.as_ref().and_then(|e| e.others.get(key));
            (
                format!("{item}.occlusionTexture"),
                i.tex_coord,
                ext.cloned(),
            )
        });
        let emissive =
            (m.emissive_texture.as_ref()).map(|i| info(format!("{item}.emissiveTexture"), i));
        // The mesh's UVs are the first texture's mapping (the base
        // colour's where it has one): the height map reads them. A map
        // whose mapping differs but reads the same set gets its own
        // mapping of those UVs.
        let mut chosen: Option<(String, UvMapping)> = None;
        let mut maps = UvMaps::default();
        let mut surface_first: Option<(String, UvMapping)> = None;
        let textures = [
            (Kind::Albedo, base),
            (Kind::Normal, normal),
            (Kind::Surface, surface),
            (Kind::Surface, occlusion),
            (Kind::Emissive, emissive),
        ];
        for (kind, texture) in textures {
            let Some((field, tex_coord, ext)) = texture else {
                continue;
            };
            let mapping = self.texture_mapping(&field, tex_coord, ext.as_ref())?;
            if kind == Kind::Surface {
                // Metallic-roughness and occlusion are one image: one mapping.
                match &surface_first {
                    None => surface_first = Some((field.clone(), mapping)),
                    Some((first, used)) if *used != mapping => {
                        let first = first.clone();
                        self.note(
                            &field,
                            format!(
                                "its texture coordinates (set or KHR_texture_transform) differ \
                                 from {first}'s, with which it makes one surface map: drawn \
                                 with those"
                            ),
                        );
                        continue;
                    }
                    Some(_) => continue,
                }
            }
            let Some((first, used)) = &chosen else {
                chosen = Some((field, mapping));
                continue;
            };
            if *used == mapping {
                continue;
            }
            let Some(own) = relative(used, &mapping, self.tiling) else {
                let first = first.clone();
                self.note(
                    &field,
                    format!(
                        "its texture coordinates (set or KHR_texture_transform) differ from \
                         {first}'s: drawn with those (another UV set)"
                    ),
                );
                continue;
            };
            match kind {
                Kind::Albedo => maps.albedo = Some(own),
                Kind::Normal => maps.normal = Some(own),
                Kind::Surface => maps.surface = Some(own),
                Kind::Emissive => maps.emissive = Some(own),
            }
        }
        self.uv_maps.insert(k, maps);
        Ok(chosen.map_or(UvMapping::PLAIN, |(_, m)| m))
    }

    /// The colour maps' own mappings of glTF material `index`'s texture
    /// coordinates (see [`relative`]); none without a material.
    pub(super) fn uv_maps(&mut self, index: Option<usize>) -> Result<UvMaps, SceneError> {
        let Some(k) = index else {
            return Ok(UvMaps::default());
        };
        self.uv_mapping(Some(k))?;
        Ok(self.uv_maps.get(&k).copied().unwrap_or_default())
    }

    /// One texture reference's mapping: its `texCoord` and its
    /// `KHR_texture_transform` (`ext`, the extension's object).
    fn texture_mapping(
        &mut self,
        field: &str,
        tex_coord: u32,
        ext: Option<&json::Value>,
    ) -> Result<UvMapping, SceneError> {
        let key = "KHR_texture_transform";
        let Some(v) = ext else {
            return Ok(UvMapping {
                set: tex_coord,
                affine: None,
            });
        };
        let path = format!("{field}.extensions.{key}");
        let t: Transform =
            json::deserialize::from_value(v.clone()).map_err(|e| self.err(&path, e.to_string()))?;
        let values = [t.offset[0], t.offset[1], t.rotation, t.scale[0], t.scale[1]];
        if values.iter().any(|x| !x.is_finite()) {
            return Err(self.err(
                &path,
                format!(
                    "not finite: offset {:?}, rotation {}, scale {:?}",
                    t.offset, t.rotation, t.scale
                ),
            ));
        }
        Ok(UvMapping {
            set: t.tex_coord.unwrap_or(tex_coord),
            affine: affine(&t),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A texture's mapping relative to the base's, applied to the mesh's
    /// UVs (tiling × the base mapping of the file's), gives tiling × the
    /// texture's own mapping of the file's UVs; another set or a base
    /// that flattens the UVs gives none.
    #[test]
    fn relative_mappings_compose_to_the_textures_own() {
        let base = UvMapping {
            set: 0,
            affine: affine(&Transform {
                offset: [0.2, -0.4],
                rotation: 0.7,
                scale: [1.5, 0.8],
                tex_coord: None,
            }),
        };
        let texture = UvMapping {
            set: 0,
            affine: affine(&Transform {
                offset: [-0.3, 0.9],
                rotation: -1.2,
                scale: [0.6, 2.0],
                tex_coord: None,
            }),
        };
        let tiling = 3.0;
        let rel = relative(&base, &texture, tiling).unwrap();
        let apply = |[a, b, c, d, e, f]: [f32; 6], uv: [f32; 2]| {
            [a * uv[0] + b * uv[1] + e, c * uv[0] + d * uv[1] + f]
        };
        for uv in [[0.0, 0.0], [1.0, 0.0], [0.3, 0.7], [-2.0, 5.0]] {
            let mesh = base.apply(uv).map(|x| x * tiling);
            let got = apply(rel, mesh);
            let want = texture.apply(uv).map(|x| x * tiling);
            for k in 0..2 {
                assert!(
                    (got[k] - want[k]).abs() < 1e-4,
                    "{uv:?}: {got:?} vs {want:?}"
                );
            }
        }
        let other = UvMapping { set: 1, ..texture };
        assert_eq!(relative(&base, &other, 1.0), None);
        let flat = UvMapping {
            set: 0,
            affine: Some([1.0, 2.0, 2.0, 4.0, 0.0, 0.0]),
        };
        assert_eq!(relative(&flat, &texture, 1.0), None);
        // The plain mapping relative to itself is the identity.
        let same = relative(&UvMapping::PLAIN, &UvMapping::PLAIN, 2.0).unwrap();
        assert_eq!(same, [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn the_transform_is_translation_rotation_scale() {
        // A quarter turn with scale (2, 3) and offset (0.5, 0.25): u axis
        // (1, 0) → (0, -2) + offset, v axis (0, 1) → (3, 0) + offset.
        let t = Transform {
            offset: [0.5, 0.25],
            rotation: std::f32::consts::FRAC_PI_2,
            scale: [2.0, 3.0],
            tex_coord: None,
        };
        let m = UvMapping {
            set: 0,
            affine: affine(&t),
        };
        let close =
            |a: [f32; 2], b: [f32; 2]| (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6;
        assert!(
            close(m.apply([1.0, 0.0]), [0.5, -1.75]),
            "{:?}",
            m.apply([1.0, 0.0])
        );
        assert!(
            close(m.apply([0.0, 1.0]), [3.5, 0.25]),
            "{:?}",
            m.apply([0.0, 1.0])
        );
        assert!(m.turns_axes());
        let plain = Transform {
            offset: [0.0; 2],
            rotation: 0.0,
            scale: [1.0; 2],
            tex_coord: None,
        };
        assert_eq!(affine(&plain), None);
        let uniform = UvMapping {
            set: 0,
            affine: affine(&Transform {
                scale: [2.0, 2.0],
                ..plain
            }),
        };
        assert!(!uniform.turns_axes());
    }
}
