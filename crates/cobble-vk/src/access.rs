//! The one access table every barrier comes from (sync2). A resource is
//! always in one of these states between commands; a barrier is the pair
//! (from, to) looked up here, never hand-written stage/access masks. For
//! images `from` is the level's tracked state (`Image::state`), for buffers
//! the caller names it.

use ash::vk;

pub use crate::types::Access;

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
