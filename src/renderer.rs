//! The frame renderer: prepare once, record anywhere.
//!
//! Frame flow (docs/architecture.md):
//! 1. [`Renderer::prepare`] uploads a scene ([`PreparedScene`]: meshes,
//!    shared textures, per-frame state) and creates the pipelines it needs
//!    for the given options; [`Renderer::prepare_pipelines`] adds others
//!    (another method, other target formats).
//! 2. [`Renderer::record`] records one frame's passes into a caller's
//!    command buffer and attachments — an offscreen image, a swapchain
//!    image or an engine's own attachments all go through it. It writes
//!    the frame slot's uniforms, creates nothing and submits nothing.
//! 3. The offscreen path ([`Renderer::render`], in `offscreen.rs`) is a
//!    thin layer over `record`: cached targets, record, copy to readback
//!    buffers, submit, wait, read.
//!
//! The recording contract (what `record` expects and leaves) is on
//! [`Targets`] and [`Renderer::record`]; [`Renderer::record_with`] with
//! [`Contents::Load`] draws over what an engine already drew
//! (docs/engine-integration.md).
//!
//! Two modes: *owned* (the tools and tests: `Renderer::new(Device::new(..))`
//! and [`Renderer::render`], which returns pixels and AOVs), and
//! *borrowed* (an engine: a `Device::borrowed` on its own device,
//! [`Renderer::prepare_async`], then `record_with` into its command buffer
//! and attachments, which it submits).

use cobble_scene::{Camera, Light, Scene};
use cobble_vk::{
    vk, Access, ColorTarget, CommandBuffer, Descriptor, Device, Image, ImageDesc, Pipeline,
    SubmitIndex,
};
use glam::Vec3;

use crate::chunks::LodCamera;
use crate::error::{RenderError, Result};
use crate::gpu::{MaterialUniforms, PassConstants};
use crate::lights::{light_data, LightUniforms};
use crate::offscreen::{Offscreen, AOV_TARGETS};
use crate::options::{Method, Quality, RenderOptions};
use crate::pipelines::{PipelineCache, PipelineKey, TargetFormats};
use crate::prepared::{FrameStats, PreparedScene, FRAMES_IN_FLIGHT};
use crate::texture;

/// Background colour (linear), cleared into colour attachment 0.
pub const SKY: [f32; 4] = [0.36, 0.5, 0.72, 1.0];

/// What a frame is seen from and lit by, and when.
#[derive(Clone, Debug)]
pub struct View {
    /// The camera the frame is seen from (at the frame's time).
    pub camera: Camera,
    /// Every light shading the frame, in scene order: the count and kinds
    /// the scene was prepared with ([`crate::lights::LightLayout`]), their
    /// directions, positions, colours and intensities free.
    pub lights: Vec<Light>,
    /// Ambient radiance added to the light term before multiplying by albedo
    /// (the scene's `ambient`).
    pub ambient: f32,
    /// Scale of the linear radiance before the tone map (the scene's
    /// `exposure`, docs/lighting.md).
    pub exposure: f32,
    /// The frame's time in seconds: dynamic height fields are updated to
    /// it (docs/dynamic.md). [`View::at`] sets it; [`View::of`] is time 0.
    pub time: f32,
}

impl View {
    /// The scene's camera and lights at time 0.
    pub fn of(scene: &Scene) -> View {
        View::at(scene, 0.0)
    }

    /// The scene's camera and lights at time `t` (seconds).
    pub fn at(scene: &Scene, t: f32) -> View {
        View {
            camera: scene.camera_at(t),
            lights: scene.lights_at(t),
            ambient: scene.ambient,
            exposure: scene.exposure,
            time: t,
        }
    }
}

/// How a frame is shaded: the method and the knobs that select pipelines
/// and sample counts (everything of [`RenderOptions`] but the outputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// The parallax method every material is shaded with.
    pub method: Method,
    /// The global quality preset scaling sample ranges and LOD distances.
    pub quality: Quality,
    /// Overrides every material's sample range (see [`RenderOptions`]).
    pub samples: Option<u32>,
    /// An index into [`crate::options::DEBUG_VIEWS`] (0 shaded).
    pub debug_view: u32,
    /// Test-only: shadow maps looked up at the flat polygon.
    #[doc(hidden)]
    pub flat_shadow_receiver: bool,
}

/// The attachments one frame is recorded into.
///
/// Contract: every image has the same size; `aov` is empty or holds
/// [`AOV_TARGETS`] RGBA32F images; the pipelines for [`Targets::formats`]
/// were prepared ([`Renderer::prepare_pipelines`]). Images cobble does not
/// own ([`Image::borrowed`]) are told their state first
/// ([`Image::assume_state`]: the layout and last access the engine left
/// them in).
///
/// | | before | after |
/// |---|---|---|
/// | colour | any state; with [`Contents::Load`] not `Undefined`/`Acquired` | `ColorAttachment` (`COLOR_ATTACHMENT_OPTIMAL`) |
/// | depth | any state; with [`Contents::Load`] not `Undefined`/`Acquired` | `DepthAttachment` (`DEPTH_ATTACHMENT_OPTIMAL`) |
/// | AOVs | any state (always cleared to 0) | `ColorAttachment` |
///
/// With [`Contents::Clear`] (what [`Renderer::record`] does) colour is
/// cleared to [`SKY`] and depth to 1; with [`Contents::Load`] both keep
/// what is there, and cobble's surfaces depth-test (`LESS`, 0 near, 1
/// far) against the loaded depth and write theirs, displaced where the
/// material writes pixel depth. Each image gets one barrier from its
/// tracked state (source: that state's stages and accesses) to the
/// attachment state: destination stages `COLOR_ATTACHMENT_OUTPUT`
/// (accesses colour-attachment read and write) and
/// `EARLY_FRAGMENT_TESTS | LATE_FRAGMENT_TESTS` (depth read and write).
/// Afterwards their writes are complete at those stages: a following
/// use needs a barrier from those stages and accesses, which cobble's own
/// `cmd.barrier` records from the tracked state.
pub struct Targets<'a> {
    /// Colour attachment 0, the shaded image; its size is the frame's size.
    pub color: &'a Image,
    /// Depth attachment; `None` renders without a depth test.
    pub depth: Option<&'a Image>,
    /// The AOV attachments: [`AOV_TARGETS`] RGBA32F images (colour
    /// attachments 1 onwards), or empty for none.
    pub aov: &'a [&'a Image],
}

impl Targets<'_> {
    /// The formats pipelines for these targets are created with.
    pub fn formats(&self) -> TargetFormats {
        TargetFormats {
            color: self.color.format(),
            depth: self.depth.map(|d| d.format()),
            aov: !self.aov.is_empty(),
        }
    }

    fn check(&self) -> Result<()> {
        let size = (self.color.width(), self.color.height());
        let mut all = self.depth.into_iter().chain(self.aov.iter().copied());
        if all.any(|i| (i.width(), i.height()) != size) {
            return Err(RenderError::Targets(
                "every attachment must have the colour target's size".into(),
            ));
        }
        if !self.aov.is_empty() && self.aov.len() != AOV_TARGETS {
            return Err(RenderError::Targets(format!(
                "{} AOV targets given, {AOV_TARGETS} expected",
                self.aov.len()
            )));
        }
        Ok(())
    }
}

/// What [`Renderer::record_with`] does with the colour and depth
/// attachments' existing contents (see [`Targets`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Contents {
    /// Clear colour to [`SKY`] and depth to 1 (`VK_ATTACHMENT_LOAD_OP_CLEAR`).
    #[default]
    Clear,
    /// Keep them (`VK_ATTACHMENT_LOAD_OP_LOAD`): an engine's geometry drawn
    /// earlier in the frame stays, and cobble's surfaces depth-test
    /// against it. Both images must be in a defined state (their tracked
    /// state not `Undefined` or `Acquired`), else `record_with` fails with
    /// [`RenderError::Targets`].
    Load,
}

/// One frame to record: its slot of per-frame state, view (with the
/// frame's time, [`View::time`]) and shading.
pub struct FrameInput<'a> {
    /// Frame-in-flight slot, `0..FRAMES_IN_FLIGHT`. `record` writes the
    /// slot's uniform buffers from the host and resets its timestamp
    /// pools, so the submission that last used slot k must have completed
    /// before slot k is recorded again (an engine with N frames in flight
    /// uses slot `frame % FRAMES_IN_FLIGHT` and waits, as it does for its
    /// own per-frame resources, for frame `frame - FRAMES_IN_FLIGHT`).
    pub slot: usize,
    /// What the frame is seen from and lit by, and its time.
    pub view: &'a View,
    /// How it is shaded; its pipelines must be prepared for the targets'
    /// formats.
    pub shading: &'a Shading,
}

/// Renders prepared scenes on one device.
pub struct Renderer {
    device: Device,
    normals: Pipeline,
    /// The per-frame update of dynamic height fields.
    dynamic: Pipeline,
    pipelines: PipelineCache,
    /// 1×1 white sRGB texture bound where a material has no albedo.
    white: Image,
    pub(crate) offscreen: Option<Offscreen>,
    /// The offscreen path's command buffer, reused frame after frame.
    pub(crate) offscreen_cmd: Option<CommandBuffer>,
}

impl Renderer {
    /// Creates a renderer on `device`: the compute pipelines for derived
    /// normals and dynamic height fields and a 1×1 white fallback albedo.
    /// Material pipelines are created by `prepare` and `prepare_pipelines`.
    pub fn new(device: Device) -> Result<Self> {
        let normals = texture::normals_pipeline(&device)?;
        let dynamic = crate::dynamic::pipeline(&device)?;
        let white = white_texture(&device)?;
        Ok(Renderer {
            device,
            normals,
            dynamic,
            pipelines: PipelineCache::default(),
            white,
            offscreen: None,
            offscreen_cmd: None,
        })
    }

    /// The device the renderer uploads and records on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Validates and uploads a scene (meshes, textures shared by source,
    /// derived normals, mips, per-frame state) and creates the pipelines
    /// it needs to be rendered offscreen with `opts`.
    /// Every upload is waited for before it returns.
    pub fn prepare(&mut self, scene: &Scene, opts: &RenderOptions) -> Result<PreparedScene> {
        let (mut prepared, _) = PreparedScene::new(
            &self.device,
            &self.normals,
            scene,
            true,
            opts.chunk_meshes,
            opts.quality.shadow_map_size(),
            opts.shadow_maps,
        )?;
        prepared.set_draw_lod(opts.draw_lod);
        self.prepare_pipelines(&prepared, &opts.shading(), Offscreen::formats(opts))?;
        Ok(prepared)
    }

    /// [`Renderer::prepare`] for an engine: uploads `scene` and creates the
    /// pipelines to draw it with `shading` into targets of `formats`, but
    /// does not wait for the uploads. They are submitted to the device's
    /// queue (cobble's submit path, signalling the device timeline); the
    /// returned [`SubmitIndex`] is the last of them and covers them all.
    ///
    /// Frames recorded into command buffers submitted later *to the same
    /// queue* need nothing more: each upload ends with barriers (images to
    /// `FragmentSampled`, buffers to vertex/index reads) whose scope
    /// reaches later submissions. Work on another queue waits for the index
    /// on [`Device::timeline_semaphore`] in its submission; the host uses
    /// [`Device::wait`]. Staging memory is freed once the timeline passes
    /// the index and [`Device::collect_garbage`] (or any wait) runs.
    pub fn prepare_async(
        &mut self,
        scene: &Scene,
        shading: &Shading,
        formats: TargetFormats,
    ) -> Result<(PreparedScene, SubmitIndex)> {
        let (prepared, done) = PreparedScene::new(
            &self.device,
            &self.normals,
            scene,
            false,
            true,
            shading.quality.shadow_map_size(),
            true,
        )?;
        self.prepare_pipelines(&prepared, shading, formats)?;
        Ok((prepared, done))
    }

    /// Creates the pipelines `scene` needs to be drawn with `shading` into
    /// targets of `formats` (none if they exist): each material's pipeline
    /// of the method and, for the draw-level LOD, of `bump`, specialised
    /// for the scene's lights; and its shadow-map caster when a light has
    /// a map.
    pub fn prepare_pipelines(
        &mut self,
        scene: &PreparedScene,
        shading: &Shading,
        formats: TargetFormats,
    ) -> Result<()> {
        for o in &scene.objects {
            let m = &scene.materials[o.material];
            for method in [shading.method, Method::Bump] {
                let key = color_key(method, m, shading, formats, scene.light_layout);
                self.pipelines.ensure(&self.device, key)?;
            }
            if scene.atlas.tiles > 0 {
                for method in [shading.method, Method::Bump] {
                    let key = PipelineKey::caster(method, m.features);
                    self.pipelines.ensure(&self.device, key)?;
                }
            }
        }
        Ok(())
    }

    /// Number of material pipelines created so far.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Records one frame of `scene` into `cmd` and `targets`: writes the
    /// slot's uniforms; for a scene with dynamic height fields, records
    /// their update to `frame.view.time` first (compute, normals, mips;
    /// outside rendering, timed by the slot's update timestamps, see
    /// [`PreparedScene::update_ms`]; a static scene records nothing
    /// there); resets and writes the slot's two timestamps (when
    /// the device has them) around the scene pass, transitions the targets
    /// (see [`Targets`]), then one dynamic-rendering pass drawing every
    /// object. It creates no Vulkan object and fails with
    /// [`RenderError::NotPrepared`] if a pipeline is missing (see
    /// [`Renderer::prepare_pipelines`]). Nothing is submitted; the caller
    /// submits `cmd` and keeps the slot's resources unused until it is done.
    ///
    /// The targets are cleared ([`Contents::Clear`]); see
    /// [`Renderer::record_with`] to draw over an engine's frame.
    pub fn record(
        &self,
        cmd: &mut CommandBuffer,
        scene: &mut PreparedScene,
        frame: &FrameInput,
        targets: &Targets,
    ) -> Result<()> {
        self.record_with(cmd, scene, frame, targets, Contents::Clear)
    }

    /// [`Renderer::record`], with the colour and depth attachments cleared
    /// or loaded as `contents` says.
    ///
    /// Contract for a caller's command buffer ([`CommandBuffer::borrowed`]
    /// in an engine): it is recording and *outside* any rendering —
    /// cobble records barriers, query resets, compute dispatches (dynamic
    /// height fields), a depth-only rendering into its own shadow atlas
    /// (lights with shadow maps, docs/lighting.md) and its own
    /// `vkCmdBeginRendering` … `vkCmdEndRendering` over the full target
    /// area, and sets viewport, scissor, front face, pipeline, push
    /// descriptors and push constants, which the
    /// caller must set again for its own later draws. States before and
    /// after, stages and accesses: see [`Targets`]. Sampled textures are
    /// cobble's own, in `FragmentSampled`.
    pub fn record_with(
        &self,
        cmd: &mut CommandBuffer,
        scene: &mut PreparedScene,
        frame: &FrameInput,
        targets: &Targets,
        contents: Contents,
    ) -> Result<()> {
        targets.check()?;
        if contents == Contents::Load {
            let undefined = |i: &Image| matches!(i.state(0), Access::Undefined | Access::Acquired);
            if undefined(targets.color) || targets.depth.is_some_and(undefined) {
                return Err(RenderError::Targets(
                    "loading an attachment whose state is Undefined (declare the engine's \
                     state with Image::assume_state, or clear)"
                        .into(),
                ));
            }
        }
        if frame.slot >= FRAMES_IN_FLIGHT {
            return Err(RenderError::Targets(format!(
                "frame slot {} of {FRAMES_IN_FLIGHT}",
                frame.slot
            )));
        }
        scene.light_layout.check(&frame.view.lights)?;
        let formats = targets.formats();
        let (w, h) = (targets.color.width(), targets.color.height());
        let aspect = w as f32 / h as f32;
        let view_proj = frame.view.camera.view_proj(aspect);
        let (light_block, tiles) = light_block(scene, frame.view, aspect);
        scene.last_tiles = tiles
            .iter()
            .enumerate()
            .map(|(t, v)| crate::prepared::ShadowTile {
                view_proj: v.view_proj,
                rect: scene.atlas.tile_rect(t as u32),
            })
            .collect();
        scene.frames[frame.slot]
            .lights
            .write(bytemuck::bytes_of(&light_block))?;
        // Per object: its caster, its flat caster, and the LOD band's end.
        let casters = if tiles.is_empty() {
            Vec::new()
        } else {
            scene
                .objects
                .iter()
                .map(|o| {
                    let m = &scene.materials[o.material];
                    let get = |method| self.pipelines.get(&PipelineKey::caster(method, m.features));
                    let (_, qoff) = frame.shading.quality.scaling();
                    let band_end = m.params.lod_threshold + qoff + m.params.lod_band;
                    Ok((get(frame.shading.method)?, get(Method::Bump)?, band_end))
                })
                .collect::<Result<Vec<_>>>()?
        };
        let lod_camera = LodCamera::new(&frame.view.camera, view_proj, w, h);
        let lod_on = scene.draw_lod && frame.shading.method != Method::Bump;
        let mut draws = Vec::with_capacity(scene.objects.len());
        let mut stats = FrameStats::default();
        for (i, o) in scene.objects.iter().enumerate() {
            let m = &scene.materials[o.material];
            let layout = scene.light_layout;
            let key = |method| color_key(method, m, frame.shading, formats, layout);
            let pipeline = self.pipelines.get(&key(frame.shading.method))?;
            let u = uniforms(frame, o, m);
            scene.frames[frame.slot].uniforms[i].write(bytemuck::bytes_of(&u))?;
            // Draw-level LOD: a chunk whose every pixel is proved at or
            // beyond the band's end is drawn with the bump pipeline, which
            // computes what the method computes there (docs/material.md).
            let band_end = u.lod_threshold + u.lod_band;
            let bump = if lod_on {
                Some(self.pipelines.get(&key(Method::Bump))?)
            } else {
                None
            };
            let chunks: Vec<&Pipeline> = o
                .chunks
                .iter()
                .map(|c| match bump {
                    Some(b) => {
                        let lod = lod_camera.lod_lower_bound(c, &o.transform);
                        stats.outside_chunks += (lod == f32::INFINITY) as u32;
                        if lod >= band_end {
                            b
                        } else {
                            pipeline
                        }
                    }
                    None => pipeline,
                })
                .collect();
            stats.chunks += chunks.len() as u32;
            stats.bump_chunks += if frame.shading.method == Method::Bump {
                chunks.len() as u32
            } else {
                chunks
                    .iter()
                    .filter(|p| bump.is_some_and(|b| std::ptr::eq(**p, b)))
                    .count() as u32
            };
            draws.push(chunks);
        }
        scene.stats = stats;

        cmd.begin_label("frame");
        if scene.is_dynamic() {
            let timer = scene.frames[frame.slot].update_timer.as_ref();
            if let Some(timer) = timer {
                cmd.reset_queries(timer);
                cmd.timestamp(timer, 0);
            }
            for m in scene.materials.iter_mut() {
                if let Some(d) = m.dynamic.as_mut() {
                    cmd.begin_label(&format!("update {}", m.name));
                    d.record(
                        cmd,
                        (&self.dynamic, &self.normals),
                        &m.textures,
                        &m.params,
                        frame.view.time,
                    );
                    cmd.end_label();
                }
            }
            if let Some(timer) = timer {
                cmd.timestamp(timer, 1);
            }
        }
        let slot = &scene.frames[frame.slot];
        self.record_shadows(cmd, scene, slot, &tiles, &casters);
        if let Some(timer) = &slot.timer {
            cmd.reset_queries(timer);
        }
        cmd.barrier(targets.color, Access::ColorAttachment);
        if let Some(depth) = targets.depth {
            cmd.barrier(depth, Access::DepthAttachment);
        }
        for a in targets.aov {
            cmd.barrier(a, Access::ColorAttachment);
        }
        if let Some(timer) = &slot.timer {
            cmd.timestamp(timer, 0);
        }
        let load = contents == Contents::Load;
        let mut colors = vec![ColorTarget {
            image: targets.color,
            clear: (!load).then_some(SKY),
        }];
        colors.extend(targets.aov.iter().map(|a| ColorTarget {
            image: a,
            clear: Some([0.0; 4]),
        }));
        cmd.begin_rendering(&colors, targets.depth.map(|d| (d, (!load).then_some(1.0))));
        let camera_pass = PassConstants::perspective(view_proj, frame.view.camera.position);
        for ((o, pipes), ub) in scene.objects.iter().zip(draws).zip(&slot.uniforms) {
            let t = &scene.materials[o.material].textures;
            let albedo = t.albedo.as_deref().unwrap_or(&self.white);
            let shadow = Some((&slot.lights, &scene.atlas));
            cmd.begin_label(&format!("draw {}", o.name));
            // Chunks grouped by pipeline (bump first): each pipeline is
            // bound once per object.
            let mut order: Vec<usize> = (0..pipes.len()).collect();
            order.sort_by_key(|&k| !std::ptr::eq(pipes[k], pipes[0]));
            let mut bound: Option<&Pipeline> = None;
            for k in order {
                let (c, pipe) = (&o.chunks[k], pipes[k]);
                if !bound.is_some_and(|b| std::ptr::eq(b, pipe)) {
                    bind_material(cmd, pipe, ub, t, albedo, shadow);
                    cmd.push_constants(pipe, bytemuck::bytes_of(&camera_pass));
                    bound = Some(pipe);
                    // A mirroring transform reverses the winding of every triangle.
                    cmd.set_front_face(glam::Mat3::from_mat4(o.transform).determinant() < 0.0);
                    cmd.bind_mesh(&o.vertices, &o.indices);
                }
                cmd.draw_indexed_range(c.first, c.count);
            }
            cmd.end_label();
        }
        cmd.end_rendering();
        if let Some(timer) = &slot.timer {
            cmd.timestamp(timer, 1);
        }
        cmd.end_label();
        Ok(())
    }
}

/// Binds `pipe` and pushes its descriptors: the object's uniforms and the
/// material's textures, and for a colour pass the frame's lights and the
/// shadow atlas (a caster pass renders into the atlas and binds neither).
fn bind_material(
    cmd: &mut CommandBuffer,
    pipe: &Pipeline,
    ub: &cobble_vk::Buffer,
    t: &crate::texture::MaterialTextures,
    albedo: &Image,
    shadow: Option<(&cobble_vk::Buffer, &crate::shadows::ShadowAtlas)>,
) {
    cmd.bind_pipeline(pipe);
    let mut d = vec![
        Descriptor::Uniform {
            binding: 0,
            buffer: ub,
        },
        Descriptor::Sampled {
            binding: 1,
            view: t.height.view(),
            sampler: t.sampler.raw(),
        },
        Descriptor::Sampled {
            binding: 2,
            view: t.normal.view(),
            sampler: t.sampler.raw(),
        },
        Descriptor::Sampled {
            binding: 3,
            view: albedo.view(),
            sampler: t.sampler.raw(),
        },
        Descriptor::Sampled {
            binding: 4,
            view: t.maxmip.image.view(),
            sampler: t.sampler.raw(),
        },
    ];
    if let Some((lights, atlas)) = shadow {
        d.push(Descriptor::Uniform {
            binding: 5,
            buffer: lights,
        });
        d.push(Descriptor::Sampled {
            binding: 6,
            view: atlas.image.view(),
            sampler: atlas.sampler.raw(),
        });
    }
    cmd.push_descriptors(pipe, &d);
}

/// The uniform block of object `o` for one frame.
fn uniforms(
    frame: &FrameInput,
    o: &crate::prepared::GpuObject,
    m: &crate::prepared::GpuMaterial,
) -> MaterialUniforms {
    let view = frame.view;
    let shading = frame.shading;
    let p = &m.params;
    let (qf, qoff) = shading.quality.scaling();
    let (n_min, n_max) = match shading.samples {
        Some(q) => shading.method.samples_for(q),
        None => {
            let n_min = (p.n_min as f32 * qf).clamp(1.0, 256.0);
            (n_min, (p.n_max as f32 * qf).clamp(n_min, 256.0))
        }
    };
    let ht = &m.textures.height;
    MaterialUniforms {
        ambient: view.ambient,
        depth_scale: p.depth_scale,
        n_min,
        n_max,
        lod_threshold: p.lod_threshold + qoff,
        lod_band: p.lod_band,
        shadow_softening: p.shadow_softening,
        tex_size: [ht.width() as f32, ht.height() as f32],
        uv_min: [0.0, 0.0],
        uv_max: [o.uv_max, o.uv_max],
        specular: p.specular,
        specular_power: p.specular_power,
        object_id: o.id,
        ..MaterialUniforms::mats(o.transform)
    }
}

/// The colour-pass pipeline key of material `m` drawn with `method`.
fn color_key(
    method: Method,
    m: &crate::prepared::GpuMaterial,
    shading: &Shading,
    formats: TargetFormats,
    lights: crate::lights::LightLayout,
) -> PipelineKey {
    let mut key = PipelineKey::new(method, m.features, shading.debug_view, formats, lights);
    key.flat_receiver = shading.flat_shadow_receiver;
    key
}

/// The frame's light block and its shadow-map tiles' views.
fn light_block(
    scene: &PreparedScene,
    view: &View,
    aspect: f32,
) -> (LightUniforms, Vec<crate::shadows::TileView>) {
    let mut block = LightUniforms::default();
    for (i, l) in view.lights.iter().enumerate() {
        block.light[i] = light_data(l);
    }
    let cam = &view.camera;
    let forward = (cam.target - cam.position).normalize_or(Vec3::NEG_Z);
    block.camera = cam.position.extend(view.exposure).to_array();
    block.forward = forward.extend(0.0).to_array();
    let tiles = if scene.atlas.tiles > 0 {
        crate::shadows::plan(
            &scene.atlas,
            &view.lights,
            cam,
            aspect,
            &scene.shadow_settings,
            &scene.bounds(),
            &mut block,
        )
    } else {
        Vec::new()
    };
    (block, tiles)
}

impl Renderer {
    /// The shadow-map pass: every tile of the atlas cleared and drawn with
    /// every object's caster from the tile's light view, then the atlas
    /// made readable by the colour pass. Without tiles only the first
    /// frame clears the (1×1) atlas, so it has a defined state to bind.
    fn record_shadows(
        &self,
        cmd: &mut CommandBuffer,
        scene: &PreparedScene,
        slot: &crate::prepared::FrameSlot,
        tiles: &[crate::shadows::TileView],
        casters: &[(&Pipeline, &Pipeline, f32)],
    ) {
        let atlas = &scene.atlas;
        if tiles.is_empty() && atlas.image.state(0) != Access::Undefined {
            return;
        }
        cmd.begin_label("shadow maps");
        if let Some(timer) = &slot.shadow_timer {
            cmd.reset_queries(timer);
        }
        cmd.barrier(&atlas.image, Access::DepthAttachment);
        if let Some(timer) = &slot.shadow_timer {
            cmd.timestamp(timer, 0);
        }
        cmd.begin_rendering(&[], Some((&atlas.image, Some(1.0))));
        for (t, tv) in tiles.iter().enumerate() {
            let (x, y, size) = atlas.tile_rect(t as u32);
            cmd.set_viewport(x, y, size, size);
            let pass = if tv.perspective {
                PassConstants::perspective(tv.view_proj, tv.eye)
            } else {
                PassConstants::orthographic(tv.view_proj, tv.eye)
            };
            for ((o, &(pipe, flat, band_end)), ub) in
                scene.objects.iter().zip(casters).zip(&slot.uniforms)
            {
                let tex = &scene.materials[o.material].textures;
                let albedo = tex.albedo.as_deref().unwrap_or(&self.white);
                // The draw-level LOD of the caster pass: in an orthographic
                // tile a chunk proved beyond the band casts its flat
                // polygon, which is what the ray cast writes there.
                let beyond: Vec<bool> = o
                    .chunks
                    .iter()
                    .map(|c| {
                        !tv.perspective
                            && crate::chunks::ortho_lod_lower_bound(c, &o.transform, tv.texel)
                                >= band_end
                    })
                    .collect();
                for (p, flat_pass) in [(flat, true), (pipe, false)] {
                    let mut bound = false;
                    let chunks = o.chunks.iter().zip(&beyond);
                    for (c, _) in chunks.filter(|(_, b)| **b == flat_pass) {
                        if !bound {
                            bind_material(cmd, p, ub, tex, albedo, None);
                            cmd.push_constants(p, bytemuck::bytes_of(&pass));
                            cmd.set_front_face(
                                glam::Mat3::from_mat4(o.transform).determinant() < 0.0,
                            );
                            cmd.bind_mesh(&o.vertices, &o.indices);
                            bound = true;
                        }
                        cmd.draw_indexed_range(c.first, c.count);
                    }
                }
            }
        }
        cmd.end_rendering();
        if let Some(timer) = &slot.shadow_timer {
            cmd.timestamp(timer, 1);
        }
        cmd.barrier(&atlas.image, Access::FragmentSampled);
        cmd.end_label();
    }
}

/// A 1×1 white sRGB texture in `FragmentSampled` state.
fn white_texture(device: &Device) -> Result<Image> {
    let image = Image::new(
        device,
        &ImageDesc {
            name: "white",
            width: 1,
            height: 1,
            mips: 1,
            format: vk::Format::R8G8B8A8_SRGB,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        },
    )?;
    let mut cmd = CommandBuffer::new(device, "white texture")?;
    let staging = cobble_vk::transfer::upload_level0(&mut cmd, device, &image, &[255; 4])?;
    cmd.barrier(&image, Access::FragmentSampled);
    let done = cmd.submit(&[])?;
    drop(staging);
    device.wait(done)?;
    Ok(image)
}
