//! `cobble`: Practical Dynamic Parallax Occlusion Mapping on raw Vulkan,
//! as an offscreen renderer or inside an engine's own frame.
//!
//! A scene (`cobble::scene`, from a file or built in code) is prepared
//! once on a device — meshes, textures, pipelines, per-frame state — and
//! each frame is planned on the CPU and recorded into a command buffer.
//! cobble owns its GLSL, pipelines, textures and frame plan; it never
//! parses files (that is [`scene`]) and never calls `ash::Device` directly
//! (that is [`vk`]).
//!
//! # Offscreen
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use cobble::{RenderOptions, Renderer, View};
//! let device = cobble::vk::Device::new(&cobble::vk::InstanceDesc::from_env())?;
//! let scene = cobble::scene::load_scene(std::path::Path::new("data/scenes/sidewalk.toml"))?;
//! let opts = RenderOptions { width: 512, height: 512, ..Default::default() };
//! let mut renderer = Renderer::new(device)?;
//! let mut prepared = renderer.prepare(&scene, &opts)?;
//! let frame = renderer.render(&mut prepared, &View::of(&scene), &opts)?;
//! assert_eq!(frame.rgba8.len(), 512 * 512 * 4);
//! # Ok(()) }
//! ```
//!
//! # In an engine's frame
//!
//! A [`Recorder`] records into the engine's command buffer and
//! attachments ([`Targets`], borrowed with `cobble::vk::Image::borrowed`):
//! [`Recorder::prepare_async`] uploads a scene and creates the pipelines
//! for the attachments' formats ([`TargetFormats`]); each frame,
//! [`Recorder::record`] (or [`Recorder::record_with`] and
//! [`Contents::Load`] to draw over what the engine drew) takes a
//! [`FrameInput`] — the frame slot (`0..`[`FRAMES_IN_FLIGHT`], or the
//! count given to [`Recorder::prepare_async_with_slots`]), the
//! [`View`] and the [`Shading`] — and records the shadow maps and the
//! scene pass; the engine submits. The recording contract (states before
//! and after, synchronisation, what is cleared) is on [`Targets`] and
//! [`Recorder::record_with`]; docs/engine-integration.md walks through it.
//!
//! The view is seen through the engine's own camera:
//! [`View::camera`] is a [`ViewCamera::Host`] of its view and projection
//! matrices ([`CameraMatrices`]; perspective, off-axis or orthographic),
//! and [`Targets::depth_convention`] says whether its depth buffer is
//! standard or reverse-Z ([`DepthConvention`]; [`projection`] builds
//! matrices for either). Between frames the engine may change the
//! prepared scene: [`Recorder::add_object`], [`Recorder::add_material`],
//! [`Recorder::set_lights`], [`PreparedScene::move_object`],
//! [`PreparedScene::remove_object`] ([`ObjectId`]). A C or C++ engine uses
//! the same flow through the `cobble-c` crate's C API.
//!
//! # What a frame reports
//!
//! [`PreparedScene::last_frame_stats`] ([`FrameStats`]: chunks, draws,
//! coarser mesh levels, culled casters), GPU times per pass
//! ([`PreparedScene::gpu_ms`], [`PreparedScene::shadow_ms`]) and memory
//! ([`PreparedScene::material_memory`]).

#![warn(missing_docs)]

// Layers, bottom to top (docs/architecture.md, "Layers"); a module imports
// only modules of its own layer listed before it or of layers below
// (`tests/layers.rs` checks it):
//   interface: error, shaders, interface, options, gpu, camera, lights
//   GPU passes and resources: texture, dynamic, shadows, chunks, pipelines,
//     cache
//   frame: batch, plan, meshes, prepared, edit, renderer
//   offscreen (on top, optional): offscreen
mod batch;
mod cache;
mod camera;
mod chunks;
mod compressed;
mod coverage;
mod dynamic;
mod edit;
mod error;
mod gpu;
mod interface;
mod lights;
mod meshes;
mod offscreen;
mod options;
mod pipelines;
mod plan;
mod prepared;
mod renderer;
mod shaders;
mod shadows;
mod skinning;
mod texture;

pub use cache::{spirv_hash, unwrap_pipeline_cache, wrap_pipeline_cache, StaleCache};
pub use camera::{projection, CameraMatrices, DepthConvention, ViewCamera};
pub use cobble_scene as scene;
pub use cobble_scene::aov::{self, Aov};
pub use cobble_vk as vk;
pub use cobble_vk::ErrorKind;
pub use edit::ObjectId;
pub use error::RenderError;
pub use error::Result;
pub use gpu::{VERTEX_ATTRIBUTES, VERTEX_STRIDE};
pub use interface::{AOV_FORMAT, AOV_TARGETS};
pub use lights::{LightLayout, MAX_MAP_LIGHTS};
pub use offscreen::{Frame, Renderer};
pub use offscreen::{COLOR_FORMAT, DEPTH_FORMAT};
pub use options::SampleRule;
pub use options::{Method, Quality, RenderOptions, Shading, DEBUG_VIEWS, SKY};
pub use pipelines::TargetFormats;
pub use plan::{FrameStats, View};
pub use prepared::{MaterialMemory, PreparedScene, ShadowTile, FRAMES_IN_FLIGHT};
pub use renderer::{Contents, FrameInput, Recorder, Targets};
pub use texture::{maxmip_levels, LentImages, MAXMIP_FORMAT};

/// Hooks for cobble's own tests (the `testing` feature): switches that
/// prove a frame's optimisations change nothing, and internals the tests
/// check against independent models. Not part of the embedding API.
#[cfg(feature = "testing")]
pub mod testing {
    pub use crate::options::TestSwitches;

    /// The ray-cast library's header as build.rs generated it (the tests
    /// compare the committed `glsl/interface_library.glsl` with it).
    pub const LIBRARY_HEADER: &str =
        include_str!(concat!(env!("OUT_DIR"), "/interface_library.glsl"));
}
