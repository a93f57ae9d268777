//! Material inputs and parameters, with their units and validation.
//!
//! Invariant: [`MaterialParams::validate`] accepts only finite values in
//! the documented range of each field ([`crate::limits`], applied by the
//! one validation module), and names the field at fault.

use crate::images::{HeightMap, Rgba8Image};

/// How the height texture stores its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeightConvention {
    /// White = top (the reference plane).
    Height,
    /// Black = top (a depth map); flipped in the shader, data untouched.
    Depth,
}

/// Which way the green channel of a normal map points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalConvention {
    /// OpenGL: +Y toward image-up.
    Gl,
    /// DirectX: +Y toward image-down.
    Dx,
}

/// Texture addressing of one axis outside [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wrap {
    Repeat,
    Clamp,
    /// Repeat, every other copy mirrored (glTF's MIRRORED_REPEAT).
    Mirror,
}

impl Wrap {
    /// The axis's code in [`Addressing::code`].
    pub fn code(self) -> u32 {
        match self {
            Wrap::Clamp => 0,
            Wrap::Repeat => 1,
            Wrap::Mirror => 2,
        }
    }

    /// Texel `i` of an axis of `n` texels under this addressing (the rule
    /// of `glsl/texel.glsl`, which the GPU passes share).
    pub fn texel(self, i: i64, n: i64) -> i64 {
        match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let m = i.rem_euclid(2 * n);
                if m < n {
                    m
                } else {
                    2 * n - 1 - m
                }
            }
        }
    }

    /// The name a scene file gives it.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::Clamp => "clamp",
            Wrap::Mirror => "mirror",
        }
    }
}

/// Texture addressing outside [0, 1], per axis (u, v).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Addressing {
    pub u: Wrap,
    pub v: Wrap,
}

impl Addressing {
    /// Repeat on both axes (the default).
    pub const REPEAT: Addressing = Addressing::both(Wrap::Repeat);
    /// Clamp to the edge on both axes.
    pub const CLAMP: Addressing = Addressing::both(Wrap::Clamp);

    /// `w` on both axes.
    pub const fn both(w: Wrap) -> Addressing {
        Addressing { u: w, v: w }
    }

    /// The code the shaders read (specialization constant `ADDRESSING`,
    /// the compute passes' `wrap`): u's [`Wrap::code`] | v's << 2.
    pub fn code(self) -> u32 {
        self.u.code() | self.v.code() << 2
    }

    /// Texel (i, j) of a `w × h` map under this addressing.
    pub fn texel(self, i: i64, j: i64, w: i64, h: i64) -> (i64, i64) {
        (self.u.texel(i, w), self.v.texel(j, h))
    }
}

/// How the colour maps (albedo, normal) are magnified.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    /// Bilinear between texels (trilinear with the mips).
    Linear,
    /// The nearest texel when magnified (pixel art; glTF's NEAREST
    /// `magFilter`); minified trilinearly all the same.
    Nearest,
}

/// How a material's height and normal maps are held on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// As the sources give them: height R8/R16, normal RGBA8.
    None,
    /// Block-compressed on the CPU at prepare: height BC4, normal BC5
    /// (its Z reconstructed in the shader), mips to 4×4 (docs/material.md,
    /// "Memory").
    Bc,
}

pub use crate::limits::{MAX_LOD, MAX_SPECULAR, MAX_SPECULAR_POWER};

/// Every tunable of a parallax material (the artist's). The ranges are
/// those [`MaterialParams::validate`] accepts.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialParams {
    /// Depth of d = 1 in UV units of the tangent frame; in [0, 1].
    pub depth_scale: f32,
    /// Fewest ray-cast samples (head-on views); at least 1, at most `n_max`.
    pub n_min: u32,
    /// Most ray-cast samples (grazing views). At most 256.
    pub n_max: u32,
    /// Mip level (of the height map) where the fade to bump mapping starts;
    /// |value| at most [`MAX_LOD`].
    pub lod_threshold: f32,
    /// Width of the fade in mip levels; bump mapping beyond it. From 0 to
    /// [`MAX_LOD`].
    pub lod_band: f32,
    /// Soft self-shadows on/off.
    pub shadows: bool,
    /// Angular radius of the light in radians (penumbra size); in (0, 1].
    pub shadow_softening: f32,
    pub height_convention: HeightConvention,
    pub normal_convention: NormalConvention,
    pub addressing: Addressing,
    /// Write the displaced depth (interpenetration).
    pub pixel_depth: bool,
    /// Discard rays whose hit leaves the UV domain [0, tiling]² (silhouettes).
    pub discard_outside: bool,
    /// Specular factor, from 0 to [`MAX_SPECULAR`].
    pub specular: f32,
    /// Specular (Blinn-Phong) exponent, from 1 to [`MAX_SPECULAR_POWER`].
    pub specular_power: f32,
    /// The paper's packed layout: normal (RGB) and height (alpha, 8 bits)
    /// in one RGBA8 texture, one fetch for both at the hit (static
    /// materials whose normal map, if given, has the height map's size).
    pub packed: bool,
    /// Radiance the surface emits, linear RGB, each component from 0 to
    /// [`MAX_RADIANCE`](crate::limits::MAX_RADIANCE): added to the lit
    /// colour before exposure (glTF's `emissiveFactor` ×
    /// `KHR_materials_emissive_strength`). Default black.
    pub emissive: [f32; 3],
    /// How height and normal are held on the GPU (static materials, not
    /// with `packed`). Default none.
    pub compression: Compression,
    /// Magnification of the albedo and normal maps; the height is always
    /// sampled bilinearly (the surface the parallax search and the exact
    /// tier intersect). Default linear.
    pub magnify: Filter,
    /// The shading model (docs/lighting.md, "Shading models"): the paper's
    /// Lambert + Blinn–Phong (default for scene files), or glTF's
    /// metallic-roughness BRDF (glTF materials).
    pub brdf: Brdf,
    /// Metalness for [`Brdf::MetallicRoughness`], in [0, 1]. Default 0.
    pub metallic: f32,
    /// Perceptual roughness for [`Brdf::MetallicRoughness`], in [0, 1]
    /// (α = roughness²). Default 0.5.
    pub roughness: f32,
    /// How much the surface map's occlusion darkens the ambient term, in
    /// [0, 1] (glTF's `occlusionTexture.strength`). Default 1.
    pub occlusion_strength: f32,
    /// Alpha testing: pixels whose albedo alpha is below the cutoff are
    /// not drawn (glTF's `alphaMode` MASK with its `alphaCutoff`); `None`
    /// draws the material opaque. In [0, 1].
    pub alpha_cutoff: Option<f32>,
}

/// A material's shading model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Brdf {
    /// Lambert diffuse + Blinn–Phong specular (`specular`, `specular_power`).
    #[default]
    BlinnPhong,
    /// glTF 2.0's metallic-roughness BRDF (`metallic`, `roughness`): GGX
    /// distribution, height-correlated Smith visibility, Schlick Fresnel
    /// from F0 = mix(0.04, base colour, metallic).
    MetallicRoughness,
}

impl Default for MaterialParams {
    fn default() -> Self {
        MaterialParams {
            depth_scale: 0.05,
            n_min: 8,
            n_max: 48,
            lod_threshold: 3.0,
            lod_band: 1.5,
            shadows: true,
            shadow_softening: 0.08,
            height_convention: HeightConvention::Height,
            normal_convention: NormalConvention::Gl,
            addressing: Addressing::REPEAT,
            pixel_depth: true,
            discard_outside: false,
            specular: 0.15,
            specular_power: 32.0,
            packed: false,
            emissive: [0.0; 3],
            compression: Compression::None,
            magnify: Filter::Linear,
            brdf: Brdf::BlinnPhong,
            metallic: 0.0,
            roughness: 0.5,
            occlusion_strength: 1.0,
            alpha_cutoff: None,
        }
    }
}

/// A parallax material: maps plus parameters.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub height: HeightMap,
    /// Tangent-space normal map; derived from height on the GPU when absent.
    pub normal: Option<Rgba8Image>,
    /// Albedo in sRGB.
    pub albedo: Option<Rgba8Image>,
    /// Per-texel factors of the metallic-roughness BRDF (RGBA8 UNORM, the
    /// albedo's texture coordinates): occlusion in red, roughness in green,
    /// metalness in blue, multiplying `params.roughness` and
    /// `params.metallic`, and the ambient term by `occlusion_strength`
    /// (glTF's `metallicRoughnessTexture` and `occlusionTexture`); `None`:
    /// the factors alone.
    pub surface: Option<Rgba8Image>,
    /// Emission per texel (RGBA8 sRGB, the albedo's texture coordinates),
    /// multiplying `params.emissive` (glTF's `emissiveTexture`); `None`:
    /// the factor alone.
    pub emissive_map: Option<Rgba8Image>,
    pub params: MaterialParams,
    /// The height field that changes over time (docs/dynamic.md); `None`
    /// for a static material. When set, `height` is its rest field (or a
    /// 1×1 placeholder of its constant `base`).
    pub dynamic: Option<crate::dynamic::DynamicHeight>,
    /// Where the images came from (for messages about them later, e.g. an
    /// image the GPU cannot hold); empty for materials built in code.
    pub sources: ImageSources,
    /// How the maps other than the height read the texture coordinates:
    /// their own mappings of the UVs the height map reads (a glTF
    /// texture's `KHR_texture_transform` differing from the base colour's).
    pub uv_maps: UvMaps,
}

/// An affine map of texture coordinates, `uv' = [a b; c d] uv + (e, f)`,
/// as `[a, b, c, d, e, f]`.
pub type UvAffine = [f32; 6];

/// Per map, its mapping of the material's texture coordinates (`None`: it
/// reads them as the height map does). Every value
/// finite.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UvMaps {
    pub albedo: Option<UvAffine>,
    /// The normal map: the tangent-space normal it holds is turned from
    /// its own texture axes into the height map's (docs/gltf.md).
    pub normal: Option<UvAffine>,
    /// The surface map (occlusion, roughness, metalness).
    pub surface: Option<UvAffine>,
    pub emissive: Option<UvAffine>,
}

impl UvMaps {
    /// Whether any map has a mapping of its own.
    pub fn any(&self) -> bool {
        self.albedo.is_some()
            || self.normal.is_some()
            || self.surface.is_some()
            || self.emissive.is_some()
    }
}

/// The scene field and file an image was loaded from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImageSource {
    /// The scene field, e.g. `materials.m.height` or `objects[0].material`.
    pub field: String,
    /// The file as written (or `builtin:name`).
    pub file: String,
}

/// A material's image slots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageSlot {
    Height,
    Normal,
    Albedo,
}

impl ImageSlot {
    /// The slot's key in a scene's material table.
    pub fn key(self) -> &'static str {
        match self {
            ImageSlot::Height => "height",
            ImageSlot::Normal => "normal",
            ImageSlot::Albedo => "albedo",
        }
    }
}

/// The sources of a material's images.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ImageSources {
    pub height: Option<ImageSource>,
    pub normal: Option<ImageSource>,
    pub albedo: Option<ImageSource>,
    /// The BC4 levels (level 0 first) a DDS or KTX2 height file held,
    /// uploaded as they are; `height` is their decoded level 0. A material
    /// with file blocks is block-compressed (`compression = "bc"`).
    pub height_blocks: Option<FileBlocks>,
    /// The BC5 levels a DDS or KTX2 normal map file held; `normal` is
    /// their decoded level 0 (Z rebuilt).
    pub normal_blocks: Option<FileBlocks>,
    /// The BC1, BC2, BC3 or BC7 levels a DDS or KTX2 albedo file held,
    /// uploaded as they are in the format's sRGB variant; the material's
    /// `albedo` is then `None` (cobble keeps no CPU copy of colour blocks).
    pub albedo_blocks: Option<BlockLevels>,
}

/// Block-compressed mip levels as a file held them, level 0 first.
pub type FileBlocks = std::sync::Arc<[Vec<u8>]>;

/// A file's block-compressed levels with their format and base size.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockLevels {
    pub format: crate::texfile::TexFormat,
    pub width: u32,
    pub height: u32,
    pub levels: FileBlocks,
}

impl ImageSources {
    /// The source of one slot's image.
    pub fn get(&self, slot: ImageSlot) -> Option<&ImageSource> {
        match slot {
            ImageSlot::Height => self.height.as_ref(),
            ImageSlot::Normal => self.normal.as_ref(),
            ImageSlot::Albedo => self.albedo.as_ref(),
        }
    }
}

impl Material {
    /// A material called `name` with no maps and no relief (flat height,
    /// depth scale 0): cobble's grey, bump lighting of the polygon.
    pub fn flat(name: &str) -> Material {
        Material {
            name: name.to_string(),
            height: HeightMap::flat(),
            normal: None,
            albedo: None,
            params: MaterialParams {
                depth_scale: 0.0,
                ..MaterialParams::default()
            },
            dynamic: None,
            surface: None,
            emissive_map: None,
            sources: ImageSources::default(),
            uv_maps: UvMaps::default(),
        }
    }

    /// Mip-0 heights in [0, 1] (white = top) as the shader sees them, with
    /// the height convention applied; row-major, row 0 at v = 0.
    pub fn heights(&self) -> Vec<f64> {
        let h = &self.height;
        let depth = self.params.height_convention == HeightConvention::Depth;
        (0..h.height)
            .flat_map(|j| (0..h.width).map(move |i| (i, j)))
            .map(|(i, j)| {
                let v = h.get(i, j) as f64;
                if depth {
                    1.0 - v
                } else {
                    v
                }
            })
            .collect()
    }
}
