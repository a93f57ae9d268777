//! `cobble-vk`: the only owner of `ash::Device` calls in cobble.
//!
//! It owns the instance and its validation log, adapter choice, the device
//! and its queue, memory through `gpu-allocator` (with a count of
//! allocations made), RAII buffers, images and samplers with deferred
//! destruction keyed to a timeline semaphore, the tracked state of every
//! image level, reusable command buffers, sync2 barriers from one access
//! table, timestamp queries, host transfers, the format and enum
//! conversions (`conv`), and presenting to a window (`surface`,
//! `swapchain`). It knows nothing about materials or scenes.
//!
//! Invariant: image states are tracked in recording order, which is
//! submission order because everything goes through one queue; see
//! `resource` for what that rules out.
//!
//! The modules form layers, each importing only from layers below it (no
//! cycles; `tests/layers.rs` checks it against this list, bottom first):
//!
//! 1. `types`: plain descriptions and enums (`Access`, `BindingKind`,
//!    `Memory`, `ImageDesc`, `PresentMode`, `Severity`, `ErrorKind`);
//! 2. `access`: the barrier table of `Access`;
//! 3. `error`: `VkError` and its `ErrorKind`;
//! 4. `conv`: conversions to Vulkan and `gpu-allocator` values;
//! 5. `validation`, then `instance`, then `surface`, then `device`;
//! 6. resources: `resource` (buffers, images, samplers), `sync`,
//!    `pipeline`, `query`, `cache` (the device's pipeline cache), which do
//!    not import each other;
//! 7. `command`, then `transfer`, then `swapchain`.
//!
//! Each type is defined in its layer and re-exported where it was always
//! found (`resource::Memory`, `swapchain::PresentMode`, …) and at the root.

#![warn(missing_docs)]

pub mod access;
pub mod cache;
pub mod command;
pub mod conv;
pub mod device;
pub mod error;
pub mod instance;
pub mod pipeline;
pub mod query;
pub mod resource;
pub mod surface;
pub mod swapchain;
pub mod sync;
pub mod transfer;
pub mod types;
pub mod validation;

pub use access::Access;
pub use ash;
pub use ash::vk;
pub use command::{ColorTarget, CommandBuffer, Descriptor};
pub use device::{Device, SubmitIndex};
pub use error::{Result, VkError};
pub use instance::{AdapterInfo, Instance, InstanceDesc};
pub use pipeline::{Binding, BindingKind, ComputeDesc, GraphicsDesc, Pipeline, VertexAttribute};
pub use query::TimestampPool;
pub use resource::{Buffer, Image, ImageDesc, ImageView, Memory, Sampler, SamplerDesc};
pub use surface::Surface;
pub use swapchain::{
    PresentMode, PresentResult, PresentStatus, Swapchain, SwapchainFrame, FRAMES_IN_FLIGHT,
};
pub use sync::Semaphore;
pub use types::ErrorKind;
pub use validation::{Message, Severity, ValidationLog};
