//! `cobble`: the material system and renderer of Practical Dynamic Parallax
//! Occlusion Mapping on raw Vulkan.
//!
//! It owns the GLSL (compiled by `build.rs`), pipelines and descriptor
//! layouts, material parameters, texture preparation on the GPU (mip
//! chains, normals from height) and the frame renderer. It never parses
//! files (that is `cobble-scene`) and never calls `ash::Device` directly
//! (that is `cobble-vk`).

pub mod error;
pub mod gpu;
pub mod options;
pub mod renderer;
pub mod shaders;
pub mod texture;

pub use cobble_scene as scene;
pub use cobble_vk as vk;
pub use error::RenderError;
pub use options::{Method, Quality, RenderOptions};
pub use renderer::{Aov, Frame, PreparedScene, Renderer, AOV_CHANNELS};
