//! Every conversion between cobble's descriptions and Vulkan (or
//! `gpu-allocator`) enums and sizes, in one place.
//!
//! Invariant: these are pure functions of their arguments; no other module
//! matches on a `vk::Format` or maps a cobble enum to a Vulkan one itself.

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::access::info;
use crate::error::{Result, VkError};
use crate::types::{Access, BindingKind, Memory, PresentMode, Severity};

/// The aspects of an image of `format` (depth, depth+stencil or colour).
pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT | vk::Format::X8_D24_UNORM_PACK32 => {
            vk::ImageAspectFlags::DEPTH
        }
        vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Bytes per texel of the formats cobble reads or writes from the host.
pub fn texel_bytes(format: vk::Format) -> Result<usize> {
    Ok(match format {
        vk::Format::R8_UNORM => 1,
        vk::Format::R16_UNORM | vk::Format::R8G8_UNORM => 2,
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::R8G8B8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::B8G8R8A8_SRGB
        | vk::Format::R32_SFLOAT
        | vk::Format::D32_SFLOAT => 4,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT => 16,
        f => {
            return Err(VkError::Invalid(format!(
                "no host transfer for format {f:?}"
            )))
        }
    })
}

/// Bytes of one 4×4 block of the block-compressed formats cobble
/// uploads; `None` for every other format.
pub fn block_bytes(format: vk::Format) -> Option<u64> {
    match format {
        vk::Format::BC1_RGBA_UNORM_BLOCK
        | vk::Format::BC1_RGBA_SRGB_BLOCK
        | vk::Format::BC4_UNORM_BLOCK => Some(8),
        vk::Format::BC2_UNORM_BLOCK
        | vk::Format::BC2_SRGB_BLOCK
        | vk::Format::BC3_UNORM_BLOCK
        | vk::Format::BC3_SRGB_BLOCK
        | vk::Format::BC5_UNORM_BLOCK
        | vk::Format::BC7_UNORM_BLOCK
        | vk::Format::BC7_SRGB_BLOCK => Some(16),
        _ => None,
    }
}

/// Bytes of one `width`×`height` level of `format`, tightly packed (whole
/// blocks for a block-compressed format); `None` for a format neither
/// [`texel_bytes`] nor [`block_bytes`] knows, or on overflow.
pub fn level_bytes(format: vk::Format, width: u32, height: u32) -> Option<u64> {
    let (w, h) = (u64::from(width), u64::from(height));
    match block_bytes(format) {
        Some(b) => w.div_ceil(4).checked_mul(h.div_ceil(4))?.checked_mul(b),
        None => w
            .checked_mul(h)?
            .checked_mul(texel_bytes(format).ok()? as u64),
    }
}

/// Bytes of levels `0..mips` of a `width`×`height` image of `format`,
/// tightly packed (see [`level_bytes`]); `None` for an unknown format, or
/// on overflow.
pub fn image_bytes(format: vk::Format, width: u32, height: u32, mips: u32) -> Option<u64> {
    (0..mips).try_fold(0u64, |sum, l| {
        let w = width.checked_shr(l).unwrap_or(0).max(1);
        let h = height.checked_shr(l).unwrap_or(0).max(1);
        sum.checked_add(level_bytes(format, w, h)?)
    })
}

/// The descriptor type of a set-0 binding.
pub fn descriptor_type(kind: BindingKind) -> vk::DescriptorType {
    match kind {
        BindingKind::SampledImage => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
        BindingKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
    }
}

/// The layout an image bound at a binding of `kind` must be in (the layout
/// of [`Access::FragmentSampled`]/[`Access::ComputeRead`] for sampled images,
/// of [`Access::ComputeWrite`] for storage images).
pub fn descriptor_layout(kind: BindingKind) -> vk::ImageLayout {
    match kind {
        BindingKind::SampledImage => info(Access::FragmentSampled).2,
        BindingKind::StorageImage => info(Access::ComputeWrite).2,
        BindingKind::UniformBuffer | BindingKind::StorageBuffer => vk::ImageLayout::UNDEFINED,
    }
}

/// Where the allocator places a buffer of kind `memory`.
pub(crate) fn memory_location(memory: Memory) -> MemoryLocation {
    match memory {
        Memory::Gpu => MemoryLocation::GpuOnly,
        Memory::Upload => MemoryLocation::CpuToGpu,
        Memory::Readback => MemoryLocation::GpuToCpu,
    }
}

/// Texel filter and mipmap mode of a sampler: the mipmap mode follows the
/// texel filter.
pub fn filter(linear: bool) -> (vk::Filter, vk::SamplerMipmapMode) {
    if linear {
        (vk::Filter::LINEAR, vk::SamplerMipmapMode::LINEAR)
    } else {
        (vk::Filter::NEAREST, vk::SamplerMipmapMode::NEAREST)
    }
}

/// The log's severity of a debug-utils message (the highest bit set).
pub fn severity(flags: vk::DebugUtilsMessageSeverityFlagsEXT) -> Severity {
    if flags.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        Severity::Error
    } else if flags.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        Severity::Warning
    } else {
        Severity::Info
    }
}

/// A packed Vulkan version as "major.minor.patch".
pub fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// The Vulkan present mode of a cobble one.
pub fn present_mode(mode: PresentMode) -> vk::PresentModeKHR {
    match mode {
        PresentMode::Fifo => vk::PresentModeKHR::FIFO,
        PresentMode::Mailbox => vk::PresentModeKHR::MAILBOX,
        PresentMode::Immediate => vk::PresentModeKHR::IMMEDIATE,
    }
}

/// The swapchain format cobble presents with, from what a surface offers:
/// an 8-bit sRGB format (the renderer shades in linear and relies on the
/// store's sRGB encode) in the sRGB non-linear colour space, `B8G8R8A8`
/// first, then `R8G8B8A8`, then `A8B8G8R8`; `None` when none is offered.
pub fn swapchain_format(offered: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    const PREFERRED: [vk::Format; 3] = [
        vk::Format::B8G8R8A8_SRGB,
        vk::Format::R8G8B8A8_SRGB,
        vk::Format::A8B8G8R8_SRGB_PACK32,
    ];
    PREFERRED.iter().find_map(|&format| {
        offered
            .iter()
            .find(|f| f.format == format && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
            .copied()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_bytes_sums_every_level() {
        // 4x2 RGBA8: 4*2 + 2*1 + 1*1 texels.
        assert_eq!(image_bytes(vk::Format::R8G8B8A8_UNORM, 4, 2, 3), Some(44));
        assert_eq!(image_bytes(vk::Format::R8_UNORM, 16, 8, 1), Some(128));
        assert_eq!(image_bytes(vk::Format::R8_UNORM, 16, 8, 0), Some(0));
        assert_eq!(image_bytes(vk::Format::BC1_RGB_UNORM_BLOCK, 4, 4, 1), None);
    }

    #[test]
    fn depth_formats_have_the_depth_aspect() {
        assert_eq!(
            aspect_of(vk::Format::D32_SFLOAT),
            vk::ImageAspectFlags::DEPTH
        );
        assert_eq!(
            aspect_of(vk::Format::R8G8B8A8_SRGB),
            vk::ImageAspectFlags::COLOR
        );
    }
}
