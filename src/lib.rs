//! `cobble`: the material system and renderer of Practical Dynamic Parallax
//! Occlusion Mapping on raw Vulkan.
//!
//! It owns the GLSL (compiled by `build.rs`, its interface generated from
//! one table: [`interface`]), pipelines and descriptor layouts, material parameters, texture preparation on the GPU (mip
//! chains, normals from height) and the frame renderer. It never parses
//! files (that is `cobble-scene`) and never calls `ash::Device` directly
//! (that is `cobble-vk`).

#![warn(missing_docs)]

// Layers, bottom to top (docs/architecture.md, "Layers"); a module imports
// only modules of its own layer listed before it or of layers below
// (`tests/layers.rs` checks it):
//   interface: error, shaders, interface, options, gpu, lights
//   GPU passes and resources: texture, dynamic, shadows, chunks, pipelines
//   frame: batch, plan, prepared, renderer
//   offscreen (on top, optional): offscreen
mod batch;
mod chunks;
pub mod dynamic;
pub mod error;
pub mod gpu;
pub mod interface;
pub mod lights;
pub mod offscreen;
pub mod options;
pub mod pipelines;
mod plan;
pub mod prepared;
pub mod renderer;
pub mod shaders;
pub mod shadows;
pub mod texture;

pub use cobble_scene as scene;
pub use cobble_scene::aov::{self, Aov};
pub use cobble_vk as vk;
pub use cobble_vk::ErrorKind;
pub use error::RenderError;
pub use offscreen::{Frame, Renderer};
pub use options::{Method, Quality, RenderOptions, Shading, DEBUG_VIEWS};
pub use pipelines::TargetFormats;
pub use plan::{FrameStats, View};
pub use prepared::{MaterialMemory, PreparedScene, ShadowTile, FRAMES_IN_FLIGHT};
pub use renderer::{Contents, FrameInput, Recorder, Targets};
