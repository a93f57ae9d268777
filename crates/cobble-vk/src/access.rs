//! The one access table every barrier comes from (sync2). A resource is
//! always in one of these states between commands; a barrier is the pair
//! (from, to) looked up here, never hand-written stage/access masks. For
//! images `from` is the level's tracked state (`Image::state`), for buffers
//! the caller names it.

use ash::vk;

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

/// (stages, access, layout) of a state. One row per state, kept as a table.
#[rustfmt::skip]
pub fn info(a: Access) -> (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout) {
    use vk::AccessFlags2 as A;
    use vk::ImageLayout as L;
    use vk::PipelineStageFlags2 as S;
    match a {
        Access::Undefined       => (S::NONE, A::NONE, L::UNDEFINED),
        Access::TransferRead    => (S::ALL_TRANSFER, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
        Access::TransferWrite   => (S::ALL_TRANSFER, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL),
        Access::ColorAttachment => (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE | A::COLOR_ATTACHMENT_READ, L::COLOR_ATTACHMENT_OPTIMAL),
        Access::DepthAttachment => (S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE, L::DEPTH_ATTACHMENT_OPTIMAL),
        Access::FragmentSampled => (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL),
        Access::VertexInput     => (S::VERTEX_ATTRIBUTE_INPUT | S::INDEX_INPUT, A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ, L::UNDEFINED),
        Access::ComputeRead     => (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ | A::SHADER_STORAGE_READ, L::SHADER_READ_ONLY_OPTIMAL),
        Access::ComputeWrite    => (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL),
        Access::ComputeReadWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, L::GENERAL),
        Access::HostRead        => (S::HOST, A::HOST_READ, L::GENERAL),
        Access::General         => (S::ALL_COMMANDS, A::MEMORY_READ | A::MEMORY_WRITE, L::GENERAL),
        Access::Acquired        => (S::COLOR_ATTACHMENT_OUTPUT | S::ALL_TRANSFER, A::NONE, L::UNDEFINED),
        Access::Present         => (S::NONE, A::NONE, L::PRESENT_SRC_KHR),
    }
}

/// Whether a barrier may move an image into `a`: not into `Undefined` or
/// `Acquired`, which only describe where a resource starts, nor into the
/// buffer-only `VertexInput`.
pub fn enterable(a: Access) -> bool {
    !matches!(
        a,
        Access::Undefined | Access::Acquired | Access::VertexInput
    )
}

/// Whether `a` writes (a write→anything or anything→write pair needs a barrier).
pub fn writes(a: Access) -> bool {
    matches!(
        a,
        Access::TransferWrite
            | Access::ColorAttachment
            | Access::DepthAttachment
            | Access::ComputeWrite
            | Access::ComputeReadWrite
            | Access::General
    )
}
