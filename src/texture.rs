//! Texture preparation on the GPU: uploads level 0, derives the normal map
//! from height with a compute pass when the material has none, and builds
//! every mip chain with linear blits. Every prepared image ends in the
//! `FragmentSampled` state.
//!
//! Memory: height is single-channel (R8 or R16, the source's precision);
//! normals and albedo are RGBA8 with full mip chains.

use cobble_scene::images::HeightData;
use cobble_scene::{Addressing, HeightConvention, Material};
use cobble_vk::transfer::upload_level0;
use cobble_vk::{
    vk, Access, Binding, BindingKind, CommandBuffer, ComputeDesc, Descriptor, Device, Image,
    ImageDesc, Pipeline, Sampler, SamplerDesc,
};

use crate::error::Result;
use crate::shaders;

/// GPU images of one material.
pub struct MaterialTextures {
    pub height: Image,
    pub normal: Image,
    pub albedo: Option<Image>,
    pub sampler: Sampler,
}

impl MaterialTextures {
    /// Bytes of GPU memory the material's images use (all levels).
    pub fn bytes(&self) -> u64 {
        let mut imgs = vec![&self.height, &self.normal];
        imgs.extend(self.albedo.as_ref());
        imgs.iter().map(|i| image_bytes(i)).sum()
    }
}

fn image_bytes(i: &Image) -> u64 {
    let texel = cobble_vk::transfer::texel_bytes(i.format()).unwrap_or(4) as u64;
    (0..i.mips())
        .map(|l| ((i.width() >> l).max(1) as u64) * ((i.height() >> l).max(1) as u64) * texel)
        .sum()
}

/// Push constants of `glsl/normals.comp`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct NormalsPush {
    depth_scale: f32,
    height_is_depth: i32,
    wrap: i32,
    pad: i32,
}

/// The compute pipeline deriving normals from height.
pub fn normals_pipeline(device: &Device) -> Result<Pipeline> {
    let words = shaders::words(shaders::NORMALS_COMP);
    Ok(Pipeline::compute(
        device,
        &ComputeDesc {
            name: "normals from height",
            shader: &words,
            specialization: &[],
            bindings: &NORMALS_BINDINGS,
            push_constant_bytes: std::mem::size_of::<NormalsPush>() as u32,
        },
    )?)
}

/// Set-0 layout of `normals.comp`.
pub const NORMALS_BINDINGS: [Binding; 2] = [
    Binding {
        binding: 0,
        kind: BindingKind::SampledImage,
        stages: vk::ShaderStageFlags::COMPUTE,
    },
    Binding {
        binding: 1,
        kind: BindingKind::StorageImage,
        stages: vk::ShaderStageFlags::COMPUTE,
    },
];

/// Builds mips 1.. of `image` whose level 0 is in state `level0`; leaves
/// every level in state `last`.
fn build_mips(cmd: &mut CommandBuffer, image: &Image, level0: Access, last: Access) {
    let mips = image.mips();
    if mips > 1 {
        cmd.image_barrier(
            image,
            Access::Undefined,
            Access::TransferWrite,
            Some((1, mips - 1)),
        );
    }
    cmd.image_barrier(image, level0, Access::TransferRead, Some((0, 1)));
    for l in 1..mips {
        cmd.blit_down(image, l);
        cmd.image_barrier(
            image,
            Access::TransferWrite,
            Access::TransferRead,
            Some((l, 1)),
        );
    }
    cmd.image_barrier(image, Access::TransferRead, last, None);
}

/// An RGBA8 image with a full mip chain; `storage` for compute writes
/// (UNORM only: sRGB formats are not storage-capable).
fn color_image(
    device: &Device,
    name: &str,
    w: u32,
    h: u32,
    srgb: bool,
    storage: bool,
) -> Result<Image> {
    let mut usage = vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::TRANSFER_DST
        | vk::ImageUsageFlags::TRANSFER_SRC;
    if storage {
        usage |= vk::ImageUsageFlags::STORAGE;
    }
    Ok(Image::new(
        device,
        &ImageDesc {
            name,
            width: w,
            height: h,
            mips: ImageDesc::full_mips(w, h),
            format: if srgb {
                vk::Format::R8G8B8A8_SRGB
            } else {
                vk::Format::R8G8B8A8_UNORM
            },
            usage,
        },
    )?)
}

/// Uploads and prepares one material's textures in one submission.
pub fn prepare(
    device: &Device,
    normals: &Pipeline,
    material: &Material,
) -> Result<MaterialTextures> {
    let h = &material.height;
    let name = &material.name;
    let format = match h.data {
        HeightData::U8(_) => vk::Format::R8_UNORM,
        HeightData::U16(_) => vk::Format::R16_UNORM,
    };
    let height = Image::new(
        device,
        &ImageDesc {
            name: &format!("{name} height"),
            width: h.width,
            height: h.height,
            mips: ImageDesc::full_mips(h.width, h.height),
            format,
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC,
        },
    )?;
    let p = &material.params;
    let address = match p.addressing {
        Addressing::Repeat => vk::SamplerAddressMode::REPEAT,
        Addressing::Clamp => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let sampler = Sampler::new(
        device,
        &format!("{name} sampler"),
        &SamplerDesc {
            address,
            linear: true,
            mipmaps: true,
            anisotropy: 1.0,
        },
    )?;
    let mut cmd = CommandBuffer::new(device, &format!("prepare {name}"))?;
    cmd.begin_label(&format!("prepare material {name}"));
    let mut staging = vec![upload_level0(&mut cmd, device, &height, &h.bytes())?];
    let derive = material.normal.is_none();
    let height_state = if derive {
        Access::ComputeRead
    } else {
        Access::FragmentSampled
    };
    build_mips(&mut cmd, &height, Access::TransferWrite, height_state);

    // Views and staging buffers used by this submission live until it is
    // submitted, so their deferred destruction waits for it.
    let mut keep_view = None;
    let normal = match &material.normal {
        Some(n) => {
            let img = color_image(
                device,
                &format!("{name} normal"),
                n.width,
                n.height,
                false,
                false,
            )?;
            staging.push(upload_level0(&mut cmd, device, &img, &n.data)?);
            build_mips(
                &mut cmd,
                &img,
                Access::TransferWrite,
                Access::FragmentSampled,
            );
            img
        }
        None => {
            let img = color_image(
                device,
                &format!("{name} normal (derived)"),
                h.width,
                h.height,
                false,
                true,
            )?;
            let level0 = keep_view.insert(img.level_view(0)?);
            cmd.begin_label("normals from height");
            cmd.image_barrier(&img, Access::Undefined, Access::ComputeWrite, Some((0, 1)));
            cmd.bind_pipeline(normals);
            cmd.push_descriptors(
                normals,
                &[
                    Descriptor::Sampled {
                        binding: 0,
                        view: height.view(),
                        sampler: sampler.raw(),
                    },
                    Descriptor::Storage {
                        binding: 1,
                        view: level0.raw(),
                    },
                ],
            );
            let push = NormalsPush {
                depth_scale: p.depth_scale,
                height_is_depth: (p.height_convention == HeightConvention::Depth) as i32,
                wrap: (p.addressing == Addressing::Repeat) as i32,
                pad: 0,
            };
            cmd.push_constants(normals, bytemuck::bytes_of(&push));
            cmd.dispatch(h.width.div_ceil(8), h.height.div_ceil(8), 1);
            cmd.end_label();
            cmd.image_barrier(&height, Access::ComputeRead, Access::FragmentSampled, None);
            build_mips(
                &mut cmd,
                &img,
                Access::ComputeWrite,
                Access::FragmentSampled,
            );
            img
        }
    };
    let albedo = match &material.albedo {
        Some(a) => {
            let img = color_image(
                device,
                &format!("{name} albedo"),
                a.width,
                a.height,
                true,
                false,
            )?;
            staging.push(upload_level0(&mut cmd, device, &img, &a.data)?);
            build_mips(
                &mut cmd,
                &img,
                Access::TransferWrite,
                Access::FragmentSampled,
            );
            Some(img)
        }
        None => None,
    };
    cmd.end_label();
    let done = cmd.submit(&[])?;
    drop((staging, keep_view));
    device.wait(done)?;
    Ok(MaterialTextures {
        height,
        normal,
        albedo,
        sampler,
    })
}
