//! Texture preparation on the GPU: uploads level 0, derives the normal map
//! from height with a compute pass when the material has none, and builds
//! every mip chain with linear blits. Every prepared image ends in the
//! `FragmentSampled` state.
//!
//! Images are cached by source within a scene ([`TextureCache`]): two
//! materials with the same height (or normal, or albedo) data share one GPU
//! image, found by the content of the source and, for derived normals, the
//! parameters the derivation reads (depth scale, height convention,
//! addressing). Shared images are `Arc`s; memory reports count each once.
//!
//! A material gets a max-height pyramid ([`MaxMip`], `glsl/maxmip.comp`),
//! read by the exact tier's hierarchical traversal, only once a method that
//! reads it is prepared ([`build_pyramid`], called by
//! `PreparedScene::ensure_pyramids`).
//!
//! Memory: height is single-channel (R8 or R16, the source's precision);
//! normals and albedo are RGBA8 with full mip chains; the max pyramid is
//! R32F over the levels that halve exactly.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use cobble_scene::images::HeightData;
use cobble_scene::{Compression, Filter, HeightConvention, ImageSlot as Slot, Material, Wrap};
use cobble_vk::transfer::{upload_level0, upload_levels};
use cobble_vk::{
    vk, Access, CommandBuffer, ComputeDesc, Descriptor, Device, Image, ImageDesc, Pipeline,
    Sampler, SamplerDesc, SubmitIndex,
};

use crate::compressed;
use crate::error::{RenderError, Result};
use crate::interface::{self, binding, MaxMipPush, NormalsPush};
use crate::shaders;

/// GPU images of one material (shared with other materials of the scene
/// where their sources are the same).
pub struct MaterialTextures {
    /// Height map with a full mip chain: R8 or R16 UNORM from the source,
    /// or the `R32_SFLOAT` texture of a dynamic height field; for the
    /// packed layout the RGBA8 texture that is also `normal` (height in
    /// alpha).
    pub height: Arc<Image>,
    /// RGBA8 UNORM normal map with a full mip chain, given or derived from
    /// the height.
    pub normal: Arc<Image>,
    /// RGBA8 sRGB albedo with a full mip chain; `None` samples the
    /// renderer's white texture.
    pub albedo: Option<Arc<Image>>,
    /// RGBA8 UNORM surface map (occlusion, roughness, metalness) with a
    /// full mip chain, for the metallic-roughness BRDF; `None` samples the
    /// renderer's white texture (the factors alone).
    pub surface: Option<Arc<Image>>,
    /// RGBA8 sRGB emission map with a full mip chain; `None` samples the
    /// renderer's white texture (the factor alone).
    pub emissive: Option<Arc<Image>>,
    /// The max-height pyramid of `height` (mip 0); `None` until a method
    /// that reads it (`Method::reads_pyramid`) is prepared for the scene.
    pub maxmip: Option<Arc<MaxMip>>,
    /// Trilinear sampler with the material's addressing, no anisotropy
    /// (the height, the pyramid).
    pub sampler: Sampler,
    /// The albedo and normal maps' sampler where it magnifies otherwise
    /// (`magnify = "nearest"`); `None`: `sampler`.
    pub colour_sampler: Option<Sampler>,
}

/// Images an engine lends a material instead of its pixels
/// ([`crate::Recorder::add_lent_material`]): 2D images of the engine's,
/// each with its full mip chain filled and in state `FragmentSampled`
/// (`SHADER_READ_ONLY_OPTIMAL`, declared with `Image::assume_state`),
/// created with `SAMPLED` usage, alive as long as the prepared scene. The
/// height is `R8_UNORM`, `R16_UNORM` or `R32_SFLOAT` (white = the reference
/// plane); without a normal map one is derived from it; without an albedo
/// the material is grey.
#[derive(Clone)]
pub struct LentImages {
    /// The height map.
    pub height: Arc<Image>,
    /// A tangent-space normal map (RGBA8 UNORM), or derived.
    pub normal: Option<Arc<Image>>,
    /// The albedo (RGBA8 sRGB), or none.
    pub albedo: Option<Arc<Image>>,
}

impl LentImages {
    /// Checks what [`LentImages`] requires of the height (format, mips).
    fn check(&self) -> Result<()> {
        let h = &self.height;
        let formats = [
            vk::Format::R8_UNORM,
            vk::Format::R16_UNORM,
            vk::Format::R32_SFLOAT,
        ];
        let full = ImageDesc::full_mips(h.width(), h.height());
        if !formats.contains(&h.format()) || h.mips() != full {
            return Err(RenderError::Option {
                field: "height",
                message: format!(
                    "a lent height map must be R8_UNORM, R16_UNORM or R32_SFLOAT with {full} mip levels, got {:?} with {}",
                    h.format(),
                    h.mips()
                ),
            });
        }
        Ok(())
    }
}

impl MaterialTextures {
    /// The material's images, each once (the packed layout's one texture
    /// is both height and normal).
    pub fn images(&self) -> impl Iterator<Item = &Arc<Image>> {
        let normal = (!Arc::ptr_eq(&self.height, &self.normal)).then_some(&self.normal);
        [&self.height]
            .into_iter()
            .chain(normal)
            .chain(self.maxmip.as_ref().map(|m| &m.image))
            .chain(self.albedo.as_ref())
            .chain(self.surface.as_ref())
            .chain(self.emissive.as_ref())
    }

    /// Whether the surface and emission maps exist (the features they
    /// switch on).
    pub fn maps(&self) -> (bool, bool) {
        (self.surface.is_some(), self.emissive.is_some())
    }
}

/// Format of the max-height pyramid: exact for 8-, 16-bit and float heights.
pub const MAXMIP_FORMAT: vk::Format = vk::Format::R32_SFLOAT;

/// The max-height pyramid of a height map (`glsl/maxmip.comp`): level 0
/// is `width × height`, texel (i, j) the max of the four corner heights of
/// bilinear cell (i, j) (the square between texel centres i..i+1 and
/// j..j+1, with the material's addressing and height convention); level k
/// the max of its four children. Levels stop where the size would not halve
/// exactly (a 512² map has all 10; a 300² map 3), so every node covers
/// exactly 2^k × 2^k cells and repeat addressing wraps node indices
/// consistently.
pub struct MaxMip {
    /// The pyramid: R32_SFLOAT heights, one level per halving.
    pub image: Arc<Image>,
    /// One view per level (storage writes, and the reads of the next level).
    levels: Vec<cobble_vk::ImageView>,
}

/// Levels of the max pyramid of a `w × h` map: level k exists while
/// 2^k divides both sides.
pub fn maxmip_levels(w: u32, h: u32) -> u32 {
    w.trailing_zeros().min(h.trailing_zeros()).min(31) + 1
}

/// The compute pipeline building one level of a max pyramid.
pub fn maxmip_pipeline(device: &Device) -> Result<Pipeline> {
    let words = shaders::words(shaders::MAXMIP_COMP);
    Ok(Pipeline::compute(
        device,
        &ComputeDesc {
            name: "max-height pyramid",
            shader: &words,
            specialization: &[],
            bindings: &interface::bindings("maxmip"),
            push_constant_bytes: interface::push_bytes("maxmip"),
        },
    )?)
}

impl MaxMip {
    /// The (unwritten) pyramid of a `w × h` height map.
    pub(crate) fn new(device: &Device, name: &str, w: u32, h: u32) -> cobble_vk::Result<MaxMip> {
        let image = Image::new(
            device,
            &ImageDesc {
                name: &format!("{name} max pyramid"),
                width: w,
                height: h,
                mips: maxmip_levels(w, h),
                format: MAXMIP_FORMAT,
                usage: vk::ImageUsageFlags::STORAGE
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC,
            },
        )?;
        let levels = (0..image.mips())
            .map(|l| image.level_view(l))
            .collect::<cobble_vk::Result<Vec<_>>>()?;
        Ok(MaxMip {
            image: Arc::new(image),
            levels,
        })
    }

    /// Records the build of every level from mip 0 of `height` with `p`'s
    /// addressing and convention: `height` ends in `ComputeRead` (every
    /// level), the pyramid in `FragmentSampled`. One dispatch per level,
    /// each level's writes made visible to the next one's reads.
    pub(crate) fn record(
        &self,
        cmd: &mut CommandBuffer,
        pipeline: &Pipeline,
        height: &Image,
        sampler: &Sampler,
        p: &cobble_scene::MaterialParams,
    ) {
        let img = &*self.image;
        cmd.begin_label("max-height pyramid");
        cmd.barrier(height, Access::ComputeRead);
        cmd.bind_pipeline(pipeline);
        for l in 0..img.mips() {
            cmd.barrier_levels(img, Access::ComputeWrite, l, 1);
            let src = if l == 0 {
                height.view()
            } else {
                cmd.barrier_levels(img, Access::ComputeRead, l - 1, 1);
                self.levels[l as usize - 1].raw()
            };
            cmd.push_descriptors(
                pipeline,
                &[
                    Descriptor::Sampled {
                        binding: binding::maxmip::SOURCE,
                        view: src,
                        sampler: sampler.raw(),
                    },
                    Descriptor::Storage {
                        binding: binding::maxmip::DESTINATION,
                        view: self.levels[l as usize].raw(),
                    },
                ],
            );
            let push = MaxMipPush {
                from_height: (l == 0) as i32,
                height_is_depth: (p.height_convention == HeightConvention::Depth) as i32,
                wrap: p.addressing.code() as i32,
                channel: if p.packed { 3 } else { 0 },
            };
            cmd.push_constants(pipeline, bytemuck::bytes_of(&push));
            let (w, h) = ((img.width() >> l).max(1), (img.height() >> l).max(1));
            let (gx, gy) = interface::workgroups(w, h);
            cmd.dispatch(gx, gy, 1);
        }
        cmd.barrier(img, Access::FragmentSampled);
        cmd.end_label();
    }
}

/// What identifies a prepared image: its source's content and the
/// parameters its preparation reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Source {
    /// A height map: (width, height, 16-bit, content hash, BC4).
    Height(u32, u32, bool, u64, bool),
    /// Normals given as an image: (width, height, content hash, BC5).
    Normal(u32, u32, u64, bool),
    /// Normals derived from a height source with (depth scale bits,
    /// height is depth, addressing code, BC5).
    Derived(u32, u32, bool, u64, u32, bool, u32, bool),
    /// An albedo image: (width, height, content hash).
    Albedo(u32, u32, u64),
}

fn content_hash(bytes: &[u8]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut h);
    h.finish()
}

/// Prepared images of one scene, by source.
#[derive(Default)]
pub struct TextureCache {
    images: HashMap<Source, Arc<Image>>,
}

/// Bytes of GPU memory an image uses (all levels).
/// (Every format this module creates has a known texel size.)
pub fn image_bytes(i: &Image) -> u64 {
    cobble_vk::conv::image_bytes(i.format(), i.width(), i.height(), i.mips()).unwrap_or(0)
}

/// Push constants of `glsl/normals.comp`.
/// The compute pipeline deriving normals from height.
pub fn normals_pipeline(device: &Device) -> Result<Pipeline> {
    let words = shaders::words(shaders::NORMALS_COMP);
    Ok(Pipeline::compute(
        device,
        &ComputeDesc {
            name: "normals from height",
            shader: &words,
            specialization: &[],
            bindings: &interface::bindings("normals"),
            push_constant_bytes: interface::push_bytes("normals"),
        },
    )?)
}

/// Records the derivation of `out`'s level 0 (`level0`, a view of it) from
/// mip 0 of `height` with `p`'s depth scale, convention and addressing
/// (`glsl/normals.comp`): moves every level of `height` to `ComputeRead`
/// and level 0 of `out` to `ComputeWrite`. Used at prepare for static
/// materials and every frame for dynamic ones.
pub(crate) fn record_normals(
    cmd: &mut CommandBuffer,
    normals: &Pipeline,
    height: &Image,
    sampler: &Sampler,
    out: &Image,
    level0: &cobble_vk::ImageView,
    p: &cobble_scene::MaterialParams,
) {
    cmd.begin_label("normals from height");
    cmd.barrier(height, Access::ComputeRead);
    cmd.barrier_levels(out, Access::ComputeWrite, 0, 1);
    cmd.bind_pipeline(normals);
    cmd.push_descriptors(
        normals,
        &[
            Descriptor::Sampled {
                binding: binding::normals::HEIGHT,
                view: height.view(),
                sampler: sampler.raw(),
            },
            Descriptor::Storage {
                binding: binding::normals::NORMAL_OUT,
                view: level0.raw(),
            },
        ],
    );
    let push = NormalsPush {
        depth_scale: p.depth_scale,
        height_is_depth: (p.height_convention == HeightConvention::Depth) as i32,
        wrap: p.addressing.code() as i32,
        pad: 0,
    };
    cmd.push_constants(normals, bytemuck::bytes_of(&push));
    let (gx, gy) = interface::workgroups(out.width(), out.height());
    cmd.dispatch(gx, gy, 1);
    cmd.end_label();
}

/// Builds mips 1.. of `image` from its level 0 (written by the commands
/// before); leaves every level in state `last`.
pub(crate) fn build_mips(cmd: &mut CommandBuffer, image: &Image, last: Access) {
    let mips = image.mips();
    if mips > 1 {
        cmd.barrier_levels(image, Access::TransferWrite, 1, mips - 1);
    }
    cmd.barrier_levels(image, Access::TransferRead, 0, 1);
    for l in 1..mips {
        cmd.blit_down(image, l);
        cmd.barrier_levels(image, Access::TransferRead, l, 1);
    }
    cmd.barrier(image, last);
}

/// Records the packed texture of `material` (`glsl/pack.comp`): RGBA8, the
/// normal's RGB and the height's stored value in alpha, full mips, ending
/// in `FragmentSampled`; `height` and `normal` are left `FragmentSampled`.
/// Returns it with the level view and pipeline the submission uses.
fn pack(
    device: &Device,
    cmd: &mut CommandBuffer,
    material: &Material,
    height: &Image,
    normal: &Image,
    sampler: &Sampler,
) -> Result<(Arc<Image>, cobble_vk::ImageView, Pipeline)> {
    let words = shaders::words(shaders::PACK_COMP);
    let pipe = Pipeline::compute(
        device,
        &ComputeDesc {
            name: "pack normal and height",
            shader: &words,
            specialization: &[],
            bindings: &interface::bindings("pack"),
            push_constant_bytes: interface::push_bytes("pack"),
        },
    )?;
    let (w, h) = (height.width(), height.height());
    let img = Image::new(
        device,
        &ImageDesc {
            name: &format!("{} packed normal+height", material.name),
            width: w,
            height: h,
            mips: ImageDesc::full_mips(w, h),
            format: vk::Format::R8G8B8A8_UNORM,
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST,
        },
    )
    .map_err(|e| texture_error(material, Slot::Height, e))?;
    let level0 = img.level_view(0)?;
    cmd.begin_label("pack normal and height");
    cmd.barrier(height, Access::ComputeRead);
    cmd.barrier(normal, Access::ComputeRead);
    cmd.barrier_levels(&img, Access::ComputeWrite, 0, 1);
    cmd.bind_pipeline(&pipe);
    cmd.push_descriptors(
        &pipe,
        &[
            Descriptor::Sampled {
                binding: binding::pack::HEIGHT,
                view: height.view(),
                sampler: sampler.raw(),
            },
            Descriptor::Sampled {
                binding: binding::pack::NORMAL,
                view: normal.view(),
                sampler: sampler.raw(),
            },
            Descriptor::Storage {
                binding: binding::pack::PACKED_OUT,
                view: level0.raw(),
            },
        ],
    );
    let (gx, gy) = interface::workgroups(w, h);
    cmd.dispatch(gx, gy, 1);
    build_mips(cmd, &img, Access::FragmentSampled);
    cmd.barrier(height, Access::FragmentSampled);
    cmd.barrier(normal, Access::FragmentSampled);
    cmd.end_label();
    Ok((Arc::new(img), level0, pipe))
}

/// Records the upload of `data` into level 0 of `image` (its staging buffer
/// kept in `staging` until the submission) and its mip chain; the image
/// ends in `FragmentSampled`.
fn upload(
    cmd: &mut CommandBuffer,
    device: &Device,
    image: Image,
    data: &[u8],
    staging: &mut Vec<cobble_vk::Buffer>,
) -> Result<Arc<Image>> {
    staging.push(upload_level0(cmd, device, &image, data)?);
    build_mips(cmd, &image, Access::FragmentSampled);
    Ok(Arc::new(image))
}

/// Records the upload of every level of the block-compressed `image`
/// (its staging buffer kept in `staging`); the image ends in
/// `FragmentSampled`.
fn upload_compressed(
    cmd: &mut CommandBuffer,
    device: &Device,
    image: Image,
    levels: &[Vec<u8>],
    staging: &mut Vec<cobble_vk::Buffer>,
) -> Result<Arc<Image>> {
    staging.push(upload_levels(cmd, device, &image, levels)?);
    cmd.barrier(&image, Access::FragmentSampled);
    Ok(Arc::new(image))
}

/// The (empty) block-compressed height (BC4) or normal map (BC5, at the
/// given map's size or the height's) of `material`, with the compressed
/// chain's levels.
fn compressed_image(device: &Device, material: &Material, slot: Slot) -> Result<Image> {
    let h = &material.height;
    let (label, format, (w, ht)) = match (slot, &material.normal) {
        (Slot::Height, _) => (
            "height (BC4)",
            compressed::HEIGHT_FORMAT,
            (h.width, h.height),
        ),
        (_, Some(n)) => (
            "normal (BC5)",
            compressed::NORMAL_FORMAT,
            (n.width, n.height),
        ),
        (_, None) => (
            "normal (derived, BC5)",
            compressed::NORMAL_FORMAT,
            (h.width, h.height),
        ),
    };
    Image::new(
        device,
        &ImageDesc {
            name: &format!("{} {label}", material.name),
            width: w,
            height: ht,
            mips: cobble_scene::bc::bc_levels(w, ht),
            format,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        },
    )
    .map_err(|e| texture_error(material, slot, e))
}

/// The Vulkan format an albedo in colour blocks is sampled as: the
/// format's sRGB variant (an albedo is sRGB colour, whatever the file's
/// tag says).
fn albedo_block_format(format: cobble_scene::texfile::TexFormat) -> Option<vk::Format> {
    use cobble_scene::texfile::TexFormat as T;
    match format {
        T::Bc1 { .. } => Some(vk::Format::BC1_RGBA_SRGB_BLOCK),
        T::Bc2 { .. } => Some(vk::Format::BC2_SRGB_BLOCK),
        T::Bc3 { .. } => Some(vk::Format::BC3_SRGB_BLOCK),
        T::Bc7 { .. } => Some(vk::Format::BC7_SRGB_BLOCK),
        _ => None,
    }
}

/// Uploads a file's colour-block albedo levels as they are (see
/// [`albedo_block_format`]); refused, naming the scene field and the
/// file, where the device cannot sample the format with linear filtering.
fn block_albedo(
    cmd: &mut CommandBuffer,
    device: &Device,
    material: &Material,
    b: &cobble_scene::BlockLevels,
    staging: &mut Vec<cobble_vk::Buffer>,
) -> Result<Arc<Image>> {
    let source = material.sources.get(Slot::Albedo);
    let field = source.map_or_else(|| "albedo".to_string(), |s| s.field.clone());
    let file = source.map_or_else(String::new, |s| format!(" ({})", s.file));
    let format = albedo_block_format(b.format).ok_or_else(|| RenderError::Limit {
        field: field.clone(),
        message: format!("{}{file} is not a colour block format", b.format.name()),
    })?;
    if let Some(why) = compressed::missing_support(device, &[format]) {
        return Err(RenderError::Limit {
            field,
            message: format!(
                "material `{}`: the albedo{file} holds {}: {why}; store it as PNG or RGBA8",
                material.name,
                b.format.name()
            ),
        });
    }
    let img = Image::new(
        device,
        &ImageDesc {
            name: &format!("{} albedo ({})", material.name, b.format.name()),
            width: b.width,
            height: b.height,
            mips: b.levels.len() as u32,
            format,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        },
    )
    .map_err(|e| texture_error(material, Slot::Albedo, e))?;
    upload_compressed(cmd, device, img, &b.levels, staging)
}

/// What an RGBA8 material image holds.
#[derive(Clone, Copy, PartialEq, Eq)]
enum ColorKind {
    /// A normal map given as an image (UNORM).
    Normal,
    /// A normal map written by the compute pass (UNORM: sRGB formats are
    /// not storage-capable).
    Derived,
    /// Albedo (sRGB).
    Albedo,
    /// The surface map (UNORM; the albedo's coordinates).
    Surface,
    /// The emission map (sRGB).
    Emissive,
}

/// Uploads the RGBA8 source `src` of `material` as a new `kind` image with
/// its mip chain (see [`upload`]).
fn upload_color(
    cmd: &mut CommandBuffer,
    device: &Device,
    material: &Material,
    src: &cobble_scene::images::Rgba8Image,
    kind: ColorKind,
    staging: &mut Vec<cobble_vk::Buffer>,
) -> Result<Arc<Image>> {
    let img = color_image(device, material, src.width, src.height, kind)?;
    upload(cmd, device, img, &src.data, staging)
}

/// An RGBA8 image of `kind` for `material`, with a full mip chain.
fn color_image(
    device: &Device,
    material: &Material,
    w: u32,
    h: u32,
    kind: ColorKind,
) -> Result<Image> {
    let mut usage = vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::TRANSFER_DST
        | vk::ImageUsageFlags::TRANSFER_SRC;
    if kind == ColorKind::Derived {
        usage |= vk::ImageUsageFlags::STORAGE;
    }
    // A derived normal map has the height map's size: its source is that.
    let (label, slot, format) = match kind {
        ColorKind::Normal => ("normal", Slot::Normal, vk::Format::R8G8B8A8_UNORM),
        ColorKind::Derived => ("normal (derived)", Slot::Height, vk::Format::R8G8B8A8_UNORM),
        ColorKind::Albedo => ("albedo", Slot::Albedo, vk::Format::R8G8B8A8_SRGB),
        ColorKind::Surface => ("surface", Slot::Albedo, vk::Format::R8G8B8A8_UNORM),
        ColorKind::Emissive => ("emission", Slot::Albedo, vk::Format::R8G8B8A8_SRGB),
    };
    Image::new(
        device,
        &ImageDesc {
            name: &format!("{} {label}", material.name),
            width: w,
            height: h,
            mips: ImageDesc::full_mips(w, h),
            format,
            usage,
        },
    )
    .map_err(|e| texture_error(material, slot, e))
}

/// A material image's creation error, naming the material, the scene field
/// and the file the image came from.
fn texture_error(material: &Material, slot: Slot, error: cobble_vk::VkError) -> RenderError {
    let source = material.sources.get(slot);
    RenderError::Texture {
        material: material.name.clone(),
        field: source.map_or_else(|| slot.key().to_string(), |s| s.field.clone()),
        file: source.map(|s| s.file.clone()),
        error: Box::new(error),
    }
}

/// The cache keys of `material`'s height (whose bytes are
/// `height_bytes`), normal (given, or derived from the height with the
/// parameters the derivation reads) and albedo.
fn source_keys(material: &Material, height_bytes: &[u8]) -> (Source, Source, Option<Source>) {
    let h = &material.height;
    let p = &material.params;
    let wide = matches!(h.data, HeightData::U16(_));
    let height_hash = content_hash(height_bytes);
    let bc = p.compression == Compression::Bc;
    let height_key = Source::Height(h.width, h.height, wide, height_hash, bc);
    let normal_key = match &material.normal {
        Some(n) => Source::Normal(n.width, n.height, content_hash(&n.data), bc),
        None => Source::Derived(
            h.width,
            h.height,
            wide,
            height_hash,
            p.depth_scale.to_bits(),
            p.height_convention == HeightConvention::Depth,
            p.addressing.code(),
            bc,
        ),
    };
    let albedo_key = material
        .albedo
        .as_ref()
        .map(|a| Source::Albedo(a.width, a.height, content_hash(&a.data)))
        .or_else(|| {
            material.sources.albedo_blocks.as_ref().map(|b| {
                let mut h = std::collections::hash_map::DefaultHasher::new();
                b.format.name().hash(&mut h);
                b.levels.hash(&mut h);
                Source::Albedo(b.width, b.height, h.finish())
            })
        });
    (height_key, normal_key, albedo_key)
}

/// The trilinear sampler of `material`, with its addressing; with
/// `colour`, magnifying as its `magnify` says (the albedo and normal maps'
/// sampler).
fn material_sampler(device: &Device, material: &Material, colour: bool) -> Result<Sampler> {
    let mode = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::Clamp => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        Wrap::Mirror => vk::SamplerAddressMode::MIRRORED_REPEAT,
    };
    let a = material.params.addressing;
    let address = [mode(a.u), mode(a.v)];
    Ok(Sampler::new(
        device,
        &format!(
            "{} {}sampler",
            material.name,
            if colour { "colour " } else { "" }
        ),
        &SamplerDesc {
            address,
            linear: true,
            magnify_nearest: colour && material.params.magnify == Filter::Nearest,
            mipmaps: true,
            anisotropy: 1.0,
        },
    )?)
}

/// The (empty) height image of `material`: R16 for `wide` sources, else
/// R8, with a full mip chain.
fn height_image(device: &Device, material: &Material, wide: bool) -> Result<Image> {
    let h = &material.height;
    let format = if wide {
        vk::Format::R16_UNORM
    } else {
        vk::Format::R8_UNORM
    };
    Image::new(
        device,
        &ImageDesc {
            name: &format!("{} height", material.name),
            width: h.width,
            height: h.height,
            mips: ImageDesc::full_mips(h.width, h.height),
            format,
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC,
        },
    )
    .map_err(|e| texture_error(material, Slot::Height, e))
}

/// Records the normal map of `material` derived from `height` (mip 0,
/// then its mips; see [`record_normals`]); returns it with the level view
/// the submission writes through (kept until it is submitted).
fn derive_normals(
    device: &Device,
    cmd: &mut CommandBuffer,
    normals: &Pipeline,
    material: &Material,
    height: &Image,
    sampler: &Sampler,
) -> Result<(Arc<Image>, cobble_vk::ImageView)> {
    let h = &material.height;
    let img = color_image(device, material, h.width, h.height, ColorKind::Derived)?;
    let level0 = img.level_view(0)?;
    record_normals(
        cmd,
        normals,
        height,
        sampler,
        &img,
        &level0,
        &material.params,
    );
    cmd.barrier(height, Access::FragmentSampled);
    build_mips(cmd, &img, Access::FragmentSampled);
    Ok((Arc::new(img), level0))
}

/// The max pyramid of `textures.height` (the material's sampled height:
/// packed, block-compressed or a dynamic field's), created at its size.
/// Static heights: built in one submission (waited for if `wait`; the
/// device's last submission otherwise); the height is left
/// `FragmentSampled`. A dynamic
/// field's (`record` false) is only created: its per-frame update writes
/// it.
pub(crate) fn build_pyramid(
    device: &Device,
    maxmip: &Pipeline,
    (name, params): (&str, &cobble_scene::MaterialParams),
    textures: &MaterialTextures,
    record: bool,
    wait: bool,
) -> Result<MaxMip> {
    let height = &*textures.height;
    let m = MaxMip::new(device, name, height.width(), height.height()).map_err(|e| {
        RenderError::Texture {
            material: name.to_string(),
            field: format!("materials.{name}.height (its max pyramid)"),
            file: None,
            error: Box::new(e),
        }
    })?;
    if !record {
        return Ok(m);
    }
    let mut cmd = CommandBuffer::new(device, &format!("pyramid {name}"))?;
    m.record(&mut cmd, maxmip, height, &textures.sampler, params);
    cmd.barrier(height, Access::FragmentSampled);
    let done = cmd.submit(&[])?;
    if wait {
        device.wait(done)?;
    }
    Ok(m)
}

/// [`prepare`], waiting for the submission only if `wait`; returns the
/// submission's index either way. Every image ends in `FragmentSampled`
/// by a barrier in that submission, so later submissions on the queue
/// need no further synchronisation to sample them.
pub(crate) fn prepare_upload(
    device: &Device,
    normals: &Pipeline,
    material: &Material,
    lent: Option<&LentImages>,
    cache: &mut TextureCache,
    wait: bool,
) -> Result<(MaterialTextures, SubmitIndex)> {
    let bc = material.params.compression == Compression::Bc;
    check_sources(device, material, lent, bc)?;
    let h = &material.height;
    let name = &material.name;
    let p = &material.params;
    let height_bytes = h.bytes();
    let wide = matches!(h.data, HeightData::U16(_));
    let (height_key, normal_key, albedo_key) = source_keys(material, &height_bytes);
    let sampler = material_sampler(device, material, false)?;
    let colour_sampler = match material.params.magnify {
        Filter::Nearest => Some(material_sampler(device, material, true)?),
        Filter::Linear => None,
    };
    let mut cmd = CommandBuffer::new(device, &format!("prepare {name}"))?;
    cmd.begin_label(&format!("prepare material {name}"));
    // Views and staging buffers used by this submission live until it is
    // submitted, so their deferred destruction waits for it.
    let mut staging = Vec::new();
    let mut keep_view = None;
    let (c, st) = (&mut cmd, &mut staging);

    let height = match (lent, cache.images.get(&height_key)) {
        (Some(l), _) => l.height.clone(),
        (None, Some(img)) => img.clone(),
        (None, None) if bc => {
            let img = compressed_image(device, material, Slot::Height)?;
            upload_compressed(c, device, img, &compressed::height_levels(material), st)?
        }
        (None, None) => {
            let img = height_image(device, material, wide)?;
            upload(c, device, img, &height_bytes, st)?
        }
    };

    let lent_normal = lent.and_then(|l| l.normal.clone());
    let normal = match (lent_normal, cache.images.get(&normal_key), &material.normal) {
        (Some(img), ..) => img,
        (None, Some(img), _) => img.clone(),
        (None, None, _) if bc => {
            let img = compressed_image(device, material, Slot::Normal)?;
            upload_compressed(c, device, img, &compressed::normal_levels(material), st)?
        }
        (None, None, Some(n)) => upload_color(c, device, material, n, ColorKind::Normal, st)?,
        (None, None, None) => {
            let (img, level0) = derive_normals(device, c, normals, material, &height, &sampler)?;
            keep_view = Some(level0);
            img
        }
    };
    let (albedo, surface, emissive) =
        upload_colour_maps(c, device, material, (lent, cache, albedo_key), st)?;
    // The packed layout: normal and height in one RGBA8 texture, which
    // then serves as both (the separate images are dropped unless another
    // material uses them).
    let mut keep_packed = None;
    let (height, normal) = if p.packed {
        let (packed, view, pipe) = pack(device, c, material, &height, &normal, &sampler)?;
        keep_packed = Some((view, pipe));
        (packed.clone(), packed)
    } else {
        (height, normal)
    };
    cmd.end_label();
    let done = cmd.submit(&[])?;
    drop((staging, keep_view, keep_packed));
    if wait {
        device.wait(done)?;
    }
    let textures = MaterialTextures {
        height,
        normal,
        albedo,
        surface,
        emissive,
        maxmip: None,
        sampler,
        colour_sampler,
    };
    cache.remember((height_key, normal_key, albedo_key), &textures, p.packed);
    Ok((textures, done))
}

/// A lent material's images are checked (and it cannot be compressed);
/// compression needs the device's BC formats.
fn check_sources(
    device: &Device,
    material: &Material,
    lent: Option<&LentImages>,
    bc: bool,
) -> Result<()> {
    if let Some(l) = lent {
        l.check()?;
        if bc {
            return Err(RenderError::Option {
                field: "compression",
                message: format!(
                    "material `{}`: a lent material samples the engine's images as they are: \
                     compression = \"bc\" does not apply",
                    material.name
                ),
            });
        }
    }
    if bc {
        compressed::check_support(device, material)?;
    }
    Ok(())
}

/// A material's albedo, surface and emission images, where it has them.
type ColourMaps = (Option<Arc<Image>>, Option<Arc<Image>>, Option<Arc<Image>>);

/// The colour maps of `material` (albedo, surface, emission): the lent or
/// cached image, else uploaded by `c`; `None` where the material has none
/// (or, for the surface map, its BRDF does not read one).
fn upload_colour_maps(
    c: &mut CommandBuffer,
    device: &Device,
    material: &Material,
    (lent, cache, albedo_key): (Option<&LentImages>, &TextureCache, Option<Source>),
    st: &mut Vec<cobble_vk::Buffer>,
) -> Result<ColourMaps> {
    let p = &material.params;
    let cached_albedo = match lent {
        Some(l) => l.albedo.clone(),
        None => albedo_key.and_then(|k| cache.images.get(&k)).cloned(),
    };
    let albedo = match (
        cached_albedo,
        &material.albedo,
        &material.sources.albedo_blocks,
    ) {
        (Some(img), _, _) => Some(img),
        (None, Some(a), _) => Some(upload_color(c, device, material, a, ColorKind::Albedo, st)?),
        (None, None, Some(b)) => Some(block_albedo(c, device, material, b, st)?),
        (None, None, None) => None,
    };
    // The surface map only where the BRDF reads it.
    let surface = match &material.surface {
        Some(s) if p.brdf == cobble_scene::Brdf::MetallicRoughness => Some(upload_color(
            c,
            device,
            material,
            s,
            ColorKind::Surface,
            st,
        )?),
        _ => None,
    };
    let emissive = match &material.emissive_map {
        Some(e) => Some(upload_color(
            c,
            device,
            material,
            e,
            ColorKind::Emissive,
            st,
        )?),
        None => None,
    };
    Ok((albedo, surface, emissive))
}

impl TextureCache {
    /// Keeps the images of `t` under their sources' keys (height, normal,
    /// albedo); a packed texture is the material's own (its separate
    /// sources are not cached as it).
    fn remember(
        &mut self,
        keys: (Source, Source, Option<Source>),
        t: &MaterialTextures,
        packed: bool,
    ) {
        let (height, normal, albedo) = keys;
        if !packed {
            self.images.insert(height, t.height.clone());
            self.images.insert(normal, t.normal.clone());
        }
        if let (Some(k), Some(img)) = (albedo, &t.albedo) {
            self.images.insert(k, img.clone());
        }
    }
}
