//! The plain types every layer of `cobble-vk` shares: descriptions and
//! enums with no behaviour beyond constants, so that the conversions
//! (`conv`), the error type (`error`) and the modules that take them as
//! arguments can all name them without importing each other.
//!
//! Invariant: this module imports nothing from the rest of the crate (it
//! is the bottom layer; `tests/layers.rs` checks it).

use ash::vk;

/// Whose problem a [`crate::VkError`] is (shared by every cobble library).
pub use cobble_error::ErrorKind;

/// What a command did (or will do) with a resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Contents discarded (first use, or don't-care).
    Undefined,
    /// Source of a copy or blit.
    TransferRead,
    /// Destination of a copy, blit or clear.
    TransferWrite,
    /// Written as a colour attachment.
    ColorAttachment,
    /// Read and written as a depth attachment.
    DepthAttachment,
    /// Sampled by fragment shaders.
    FragmentSampled,
    /// Read as vertex attributes or indices (buffers only).
    VertexInput,
    /// Sampled or read by compute shaders.
    ComputeRead,
    /// Written as a storage image/buffer by compute shaders.
    ComputeWrite,
    /// Read and written in place as a storage image by compute shaders
    /// (state that a pass updates from its previous value).
    ComputeReadWrite,
    /// Read by the host after the GPU wrote it.
    HostRead,
    /// General layout, any shader/transfer use (test and debug paths).
    General,
    /// A swapchain image just acquired: contents undefined, and its first
    /// use must wait for the acquire semaphore. The swapchain waits on that
    /// semaphore at exactly this state's stages, so the first barrier out
    /// of it (whose source scope they are) chains after the wait; a
    /// barrier from `Undefined` (source scope empty) would not. Never a
    /// barrier's destination.
    Acquired,
    /// Handed to the presentation engine (`PRESENT_SRC_KHR`). As a
    /// destination no stage or access follows: the render-finished
    /// semaphore signal after the barrier is what orders the present.
    Present,
}

/// The kind of resource at a binding of set 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// Combined image sampler ([`crate::Descriptor::Sampled`]).
    SampledImage,
    /// Storage image in `GENERAL` layout ([`crate::Descriptor::Storage`]).
    StorageImage,
    /// Uniform buffer, bound whole ([`crate::Descriptor::Uniform`]).
    UniformBuffer,
    /// Storage buffer, bound whole ([`crate::Descriptor::StorageBuffer`]).
    StorageBuffer,
}

/// Where a buffer lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Memory {
    /// Device-local, not mapped.
    Gpu,
    /// Host-visible, mapped, written by the CPU (uploads, uniforms).
    Upload,
    /// Host-visible, mapped, read by the CPU (readback).
    Readback,
}

/// Description of a 2D image.
#[derive(Clone, Debug)]
pub struct ImageDesc<'a> {
    /// Debug name (also names the allocation and the view).
    pub name: &'a str,
    /// Width of level 0 in texels; nonzero.
    pub width: u32,
    /// Height of level 0 in texels; nonzero.
    pub height: u32,
    /// Number of mip levels, at least 1 (see [`ImageDesc::full_mips`]).
    pub mips: u32,
    /// Texel format.
    pub format: vk::Format,
    /// Usage flags; a view is made only if they include a view usage (sampled, storage or
    /// attachment).
    pub usage: vk::ImageUsageFlags,
}

impl ImageDesc<'_> {
    /// Number of levels of a full mip chain for `w`×`h`.
    pub fn full_mips(w: u32, h: u32) -> u32 {
        32 - w.max(h).max(1).leading_zeros()
    }
}

/// How presented images reach the screen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PresentMode {
    /// Wait for vertical blank, never tear (always supported).
    #[default]
    Fifo,
    /// Wait for vertical blank, replacing a queued image with a newer one.
    Mailbox,
    /// Present at once; may tear.
    Immediate,
}

impl PresentMode {
    /// Every mode, in this order.
    pub const ALL: [PresentMode; 3] = [
        PresentMode::Fifo,
        PresentMode::Mailbox,
        PresentMode::Immediate,
    ];
}

/// Severity of a validation message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// `VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT`.
    Error,
    /// `VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT`.
    Warning,
    /// Informational or verbose (not requested by default; never counted).
    Info,
}
