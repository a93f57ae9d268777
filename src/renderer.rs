//! The frame recorder: prepare once, plan a frame, record it anywhere.
//!
//! Frame flow (docs/architecture.md):
//! 1. [`Recorder::prepare_async`] (or `Renderer::prepare` offscreen)
//!    uploads a scene ([`PreparedScene`]: meshes, shared textures,
//!    per-frame state) and creates the pipelines it needs;
//!    [`Recorder::prepare_pipelines`] adds others (another method, other
//!    target formats).
//! 2. [`Recorder::record`] plans the frame (`plan::plan_frame`:
//!    lights, tiles, uniforms, LOD classes; no Vulkan call) into the
//!    slot's reused plan, writes the slot's buffers from it (the objects'
//!    storage buffer, the instance list, the lights) and
//!    records its passes into a caller's command buffer and attachments —
//!    an offscreen image, a swapchain image or an engine's own
//!    attachments all go through it. It creates nothing, submits nothing
//!    and, once the plan's vectors have grown, allocates nothing.
//! 3. The offscreen path (`Renderer::render`, in `offscreen.rs`, the layer
//!    above) is a thin layer over `record`: cached targets, record, copy
//!    to readback buffers, submit, wait, read.
//!
//! The recording contract (what `record` expects and leaves) is on
//! [`Targets`] and [`Recorder::record`]; [`Recorder::record_with`] with
//! [`Contents::Load`] draws over what an engine already drew
//! (docs/engine-integration.md).

use cobble_scene::Scene;
use cobble_vk::{
    vk, Access, Buffer, ColorTarget, CommandBuffer, Descriptor, Device, Image, ImageDesc, Pipeline,
    SubmitIndex,
};

use crate::batch::Pipe;
use crate::camera::DepthConvention;
use crate::edit::ObjectId;
use crate::error::{RenderError, Result};
use crate::gpu::PassConstants;
use crate::interface::{binding, AOV_TARGETS};
use crate::options::{Method, RenderOptions};
use crate::pipelines::{PipelineCache, PipelineKey, TargetFormats};
use crate::plan::{color_key, plan_frame, FramePlan};
use crate::prepared::{PrepareSettings, PreparedScene, ShadowTile, FRAMES_IN_FLIGHT};
use crate::shadows::ShadowAtlas;
use crate::texture::LentImages;
use crate::texture::{self, MaterialTextures};

pub use crate::options::Shading;
pub use crate::plan::View;

pub use crate::options::SKY;

/// The attachments one frame is recorded into.
///
/// Contract: every image has the same size; `aov` is empty or holds
/// [`AOV_TARGETS`] RGBA32F images; the pipelines for [`Targets::formats`]
/// were prepared ([`Recorder::prepare_pipelines`]). Images cobble does not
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
/// With [`Contents::Clear`] (what [`Recorder::record`] does) colour is
/// cleared to [`SKY`] and depth to the far plane of
/// [`Targets::depth_convention`] (1 standard, 0 reverse-Z), with
/// [`Contents::ClearTo`] colour to the caller's; with [`Contents::Load`]
/// both keep what is there, and cobble's surfaces depth-test against the
/// loaded depth (`LESS` standard, `GREATER` reverse-Z) and write theirs,
/// displaced where the material writes pixel depth. Each image gets one barrier from its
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
    /// The rectangle `[x, y, width, height]` (pixels, y down) of the
    /// attachments the frame is drawn into — its viewport, scissor and
    /// render area: clears touch only it, and the frame's size (aspect,
    /// LOD) is its size. `None`: the whole attachments. Split screen is
    /// two frames (two slots) into two rectangles of the same images.
    pub area: Option<[u32; 4]>,
    /// Which way the depth attachment's values run: the depth test, the
    /// depth clear and how a host camera's projection is checked
    /// ([`crate::CameraMatrices`]). Pipelines are created per convention
    /// ([`TargetFormats::depth_convention`]).
    pub depth_convention: DepthConvention,
}

impl Targets<'_> {
    /// The formats pipelines for these targets are created with.
    pub fn formats(&self) -> TargetFormats {
        TargetFormats {
            color: self.color.format(),
            depth: self.depth.map(|d| d.format()),
            aov: !self.aov.is_empty(),
            depth_convention: self.depth_convention,
        }
    }

    /// The frame's rectangle: [`Targets::area`] or the whole attachments.
    pub fn rect(&self) -> [u32; 4] {
        self.area
            .unwrap_or([0, 0, self.color.width(), self.color.height()])
    }

    fn check(&self) -> Result<()> {
        let size = (self.color.width(), self.color.height());
        let [x, y, w, h] = self.rect();
        let inside = x.checked_add(w).is_some_and(|r| r <= size.0)
            && y.checked_add(h).is_some_and(|b| b <= size.1);
        if w == 0 || h == 0 || !inside {
            return Err(RenderError::Targets(format!(
                "area [{x}, {y}, {w}, {h}] is not a non-empty rectangle inside the {}×{} attachments",
                size.0, size.1
            )));
        }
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

/// What [`Recorder::record_with`] does with the colour and depth
/// attachments' existing contents (see [`Targets`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Contents {
    /// Clear colour to [`SKY`] and depth to the far plane
    /// (`VK_ATTACHMENT_LOAD_OP_CLEAR`).
    #[default]
    Clear,
    /// Clear colour to this linear RGBA (the caller's background; encoded
    /// by the attachment's format like any colour) and depth to the far
    /// plane.
    ClearTo([f32; 4]),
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
    /// Frame-in-flight slot, `0..`[`PreparedScene::frame_slots`]
    /// ([`FRAMES_IN_FLIGHT`] unless chosen at prepare). `record` writes the
    /// slot's buffers from the host and resets its timestamp
    /// pools, so the submission that last used slot k must have completed
    /// before slot k is recorded again (an engine with N frames in flight
    /// uses slot `frame % slots` and waits, as it does for its own
    /// per-frame resources, for frame `frame - slots`).
    pub slot: usize,
    /// What the frame is seen from and lit by, and its time.
    pub view: &'a View,
    /// How it is shaded; its pipelines must be prepared for the targets'
    /// formats.
    pub shading: &'a Shading,
}

/// Records frames of prepared scenes on one device: the compute
/// pipelines of the GPU passes, the material pipelines (created by
/// `prepare_*`, looked up by `record`) and a white fallback albedo.
pub struct Recorder {
    device: Device,
    normals: Pipeline,
    /// The per-frame update of dynamic height fields.
    dynamic: Pipeline,
    pipelines: PipelineCache,
    /// 1×1 white sRGB texture bound where a material has no albedo.
    white: Image,
}

impl Recorder {
    /// Creates a recorder on `device`: the compute pipelines for derived
    /// normals and dynamic height fields and a 1×1 white fallback albedo.
    /// Material pipelines are created by `prepare_*`.
    pub fn new(device: Device) -> Result<Self> {
        let normals = texture::normals_pipeline(&device)?;
        let dynamic = crate::dynamic::pipeline(&device)?;
        let white = white_texture(&device)?;
        Ok(Recorder {
            device,
            normals,
            dynamic,
            pipelines: PipelineCache::default(),
            white,
        })
    }

    /// The device the recorder uploads and records on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Uploads `scene` with `settings` and creates the pipelines to draw
    /// it with `shading` into targets of `formats` (the offscreen layer's
    /// `prepare` and [`Recorder::prepare_async`]).
    pub(crate) fn prepare_with(
        &mut self,
        scene: &Scene,
        settings: &PrepareSettings,
        shading: &Shading,
        formats: TargetFormats,
    ) -> Result<(PreparedScene, SubmitIndex)> {
        let (mut prepared, done) =
            PreparedScene::new(&self.device, &self.normals, scene, settings)?;
        self.prepare_pipelines(&mut prepared, shading, formats)?;
        // The pyramids' builds, if the method reads them, come last.
        Ok((prepared, done.max(self.device.last_submitted())))
    }

    /// Uploads `scene` for an engine and creates the pipelines to draw it
    /// with `shading` into targets of `formats`, but does not wait for the
    /// uploads. They are submitted to the device's queue (cobble's submit
    /// path, signalling the device timeline); the returned
    /// [`SubmitIndex`] is the last of them and covers them all.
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
        self.prepare_async_with_slots(scene, shading, formats, FRAMES_IN_FLIGHT)
    }

    /// [`Recorder::prepare_async`] with `slots` frame slots (1 to
    /// [`RenderOptions::MAX_FRAME_SLOTS`]; [`RenderError::Option`]
    /// naming `frame_slots` otherwise): an engine that keeps three frames
    /// in flight prepares three, and records frame `n` into slot `n %
    /// slots` once frame `n - slots` has completed.
    pub fn prepare_async_with_slots(
        &mut self,
        scene: &Scene,
        shading: &Shading,
        formats: TargetFormats,
        slots: usize,
    ) -> Result<(PreparedScene, SubmitIndex)> {
        RenderOptions::check_frame_slots(slots)?;
        let settings = PrepareSettings {
            wait: false,
            chunk: true,
            shadow_tile: shading.quality.shadow_map_size(),
            shadow_maps: true,
            slots,
        };
        self.prepare_with(scene, &settings, shading, formats)
    }

    /// Creates the pipelines `scene` needs to be drawn with `shading` into
    /// targets of `formats` (none if they exist): each material's pipeline
    /// of the method and, for the draw-level LOD, of `bump`, specialised
    /// for the scene's lights; and its shadow-map caster when a light has
    /// a map. The scene remembers the pair: later changes
    /// ([`Recorder::add_object`], [`Recorder::add_material`],
    /// [`Recorder::set_lights`]) create what they need for it too.
    pub fn prepare_pipelines(
        &mut self,
        scene: &mut PreparedScene,
        shading: &Shading,
        formats: TargetFormats,
    ) -> Result<()> {
        if !scene.prepared_for.contains(&(*shading, formats)) {
            scene.prepared_for.push((*shading, formats));
        }
        if shading.method.reads_pyramid() {
            scene.ensure_pyramids(&self.device)?;
        }
        let layout = &scene.layout;
        // Per material some object draws (not per object: thousands of
        // objects share a few materials).
        let mut used = vec![false; layout.materials.len()];
        for o in &layout.objects {
            used[o.material] = true;
        }
        for (m, _) in layout.materials.iter().zip(used).filter(|(_, u)| *u) {
            for method in [shading.method, Method::Bump] {
                let key = color_key(method, m.features, shading, formats, layout.light_layout);
                self.pipelines.ensure(&self.device, key)?;
            }
            if layout.atlas.tiles > 0 {
                for method in [shading.method, Method::Bump] {
                    let key = PipelineKey::caster(method, m.features);
                    self.pipelines.ensure(&self.device, key)?;
                }
            }
        }
        Ok(())
    }

    /// The pipelines of every shading and format set `scene` was
    /// prepared for, after a change.
    fn prepare_changed(&mut self, scene: &mut PreparedScene) -> Result<()> {
        for (shading, formats) in scene.prepared_for.clone() {
            self.prepare_pipelines(scene, &shading, formats)?;
        }
        Ok(())
    }

    /// Adds `object` to the prepared scene between frames (its `material`
    /// an index of the prepared materials; validated as a scene file's
    /// object, errors naming `object.…`): uploads its mesh unless an
    /// object already prepared draws the same one, and creates any
    /// pipeline it needs. Returns its id ([`PreparedScene::move_object`],
    /// [`PreparedScene::remove_object`], the `object` AOV) and the last
    /// upload's index, which the first frame drawing it must wait for as
    /// for [`Recorder::prepare_async`]'s.
    pub fn add_object(
        &mut self,
        scene: &mut PreparedScene,
        object: &cobble_scene::Object,
    ) -> Result<(ObjectId, SubmitIndex)> {
        let added = scene.insert_object(&self.device, object)?;
        self.prepare_changed(scene)?;
        Ok(added)
    }

    /// Adds `material` to the prepared scene between frames (validated as a
    /// scene file's material, errors naming `material.…`): uploads its
    /// images and creates its pipelines. Returns its index (for objects
    /// added after) and the last upload's index.
    pub fn add_material(
        &mut self,
        scene: &mut PreparedScene,
        material: &cobble_scene::Material,
    ) -> Result<(usize, SubmitIndex)> {
        let added = scene.insert_material(&self.device, &self.normals, material, None)?;
        self.prepare_changed(scene)?;
        Ok(added)
    }

    /// Adds a material named `name` with `params` that samples the
    /// engine's own images instead of uploading pixels
    /// ([`LentImages`]: the height map, and optionally a normal map
    /// and an albedo; a missing normal map is derived from the height on
    /// the GPU into cobble's own image, and the max pyramid is cobble's).
    /// The images must stay alive and in `FragmentSampled` state (as
    /// declared) while frames draw the material. Returns its index and the
    /// last submission's index (the derivations).
    pub fn add_lent_material(
        &mut self,
        scene: &mut PreparedScene,
        name: &str,
        params: &cobble_scene::MaterialParams,
        images: &LentImages,
    ) -> Result<(usize, SubmitIndex)> {
        let h = &images.height;
        // The material as the loaders would give it, its pixels the
        // engine's images (only their size is read from it).
        let material = cobble_scene::Material {
            name: name.to_string(),
            height: cobble_scene::HeightMap {
                width: h.width(),
                height: h.height(),
                data: cobble_scene::HeightData::U8(Vec::new()),
            },
            normal: None,
            albedo: None,
            params: params.clone(),
            dynamic: None,
            surface: None,
            emissive_map: None,
            sources: Default::default(),
            uv_maps: Default::default(),
        };
        let added = scene.insert_material(&self.device, &self.normals, &material, Some(images))?;
        self.prepare_changed(scene)?;
        Ok(added)
    }

    /// Replaces the prepared scene's lights between frames (validated as a
    /// scene file's, errors naming `lights[i].…`): a new light layout
    /// (count, kinds, which cast shadows) and shadow atlas, and the
    /// pipelines specialised for them. Frames from now on take views
    /// whose lights have the new layout. The old atlas is kept until every
    /// frame slot has been recorded again (frames in flight may read it).
    pub fn set_lights(
        &mut self,
        scene: &mut PreparedScene,
        lights: &[cobble_scene::Light],
    ) -> Result<()> {
        scene.replace_lights(&self.device, lights)?;
        self.prepare_changed(scene)
    }

    /// Number of material pipelines created so far.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Records one frame of `scene` into `cmd` and `targets`: plans it
    /// into the slot's plan and writes the slot's uniforms; for a scene
    /// with dynamic height fields, records their update to
    /// `frame.view.time` first (compute, normals, mips; outside rendering,
    /// timed by the slot's update timestamps, see
    /// [`PreparedScene::update_ms`]; a static scene records nothing
    /// there); resets and writes the slot's two timestamps (when the
    /// device has them) around the scene pass, transitions the targets
    /// (see [`Targets`]), then one dynamic-rendering pass drawing every
    /// object. It creates no Vulkan object and fails with
    /// [`RenderError::NotPrepared`], before recording anything, if a
    /// pipeline is missing (see [`Recorder::prepare_pipelines`]). Nothing
    /// is submitted; the caller submits `cmd` and keeps the slot's
    /// resources unused until it is done.
    ///
    /// The targets are cleared ([`Contents::Clear`]); see
    /// [`Recorder::record_with`] to draw over an engine's frame.
    pub fn record(
        &self,
        cmd: &mut CommandBuffer,
        scene: &mut PreparedScene,
        frame: &FrameInput,
        targets: &Targets,
    ) -> Result<()> {
        self.record_with(cmd, scene, frame, targets, Contents::Clear)
    }

    /// [`Recorder::record`], with the colour and depth attachments cleared
    /// or loaded as `contents` says.
    ///
    /// Contract for a caller's command buffer ([`CommandBuffer::borrowed`]
    /// in an engine): it is recording and *outside* any rendering —
    /// cobble records barriers, query resets, compute dispatches (dynamic
    /// height fields), a depth-only rendering into its own shadow atlas
    /// (lights with shadow maps, docs/lighting.md) and its own
    /// `vkCmdBeginRendering` … `vkCmdEndRendering` over the targets'
    /// area ([`Targets::area`]), and sets viewport, scissor, front face, pipeline, push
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
        check_frame(scene, frame, targets, contents)?;
        let formats = targets.formats();
        let [_, _, w, h] = targets.rect();
        let size = (w, h);
        plan_frame(
            &scene.layout,
            frame.view,
            frame.shading,
            formats,
            size,
            &mut scene.frames[frame.slot].plan,
        )?;
        self.check_pipelines(scene, &scene.frames[frame.slot].plan)?;
        // Only a frame that is recorded grows the slot's buffers and
        // releases what the slot's previous frame may have used.
        scene.before_record(&self.device, frame.slot)?;
        let slot = &mut scene.frames[frame.slot];
        let plan = &slot.plan;
        slot.objects.write(bytemuck::cast_slice(&plan.uniforms))?;
        slot.instances
            .write(bytemuck::cast_slice(plan.batch.instances()))?;
        slot.lights.write(bytemuck::bytes_of(&*plan.lights))?;
        if !plan.joints.is_empty() {
            slot.joints.write(bytemuck::cast_slice(&plan.joints))?;
        }
        scene.stats = plan.stats;
        scene.last_tiles.clear();
        let atlas = &scene.layout.atlas;
        scene
            .last_tiles
            .extend(plan.tiles.iter().enumerate().map(|(t, v)| ShadowTile {
                view_proj: v.view_proj,
                rect: atlas.tile_rect(t as u32),
            }));

        cmd.begin_label("frame");
        self.record_updates(cmd, scene, frame);
        record_skinning(cmd, scene, frame.slot);
        let slot = &scene.frames[frame.slot];
        self.record_shadows(cmd, scene, frame.slot)?;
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
        self.record_scene_pass(cmd, scene, frame.slot, targets, contents)?;
        if let Some(timer) = &slot.timer {
            cmd.timestamp(timer, 1);
        }
        cmd.end_label();
        Ok(())
    }

    /// Every pipeline `plan` draws with exists (so recording cannot fail
    /// half-way).
    fn check_pipelines(&self, scene: &PreparedScene, plan: &FramePlan) -> Result<()> {
        for d in plan.batch.draws() {
            let m = d.run.material as usize;
            let key = &plan.pipelines[m][d.run.pipe as usize];
            self.pipelines.get(key)?;
            if key.method.reads_pyramid() && scene.gpu_materials[m].textures.maxmip.is_none() {
                return Err(RenderError::Option {
                    field: "shading.method",
                    message: format!(
                        "{} reads the max pyramid, which this scene's material `{}` does not have yet: \
                         call prepare_pipelines for this shading first",
                        key.method.name(),
                        scene.layout.materials[m].name
                    ),
                });
            }
        }
        Ok(())
    }

    /// The dynamic height updates of the frame's time (timed by the slot's
    /// update timestamps); nothing for a static scene.
    fn record_updates(
        &self,
        cmd: &mut CommandBuffer,
        scene: &mut PreparedScene,
        frame: &FrameInput,
    ) {
        if !scene.is_dynamic() {
            return;
        }
        let timer = scene.frames[frame.slot].update_timer.as_ref();
        if let Some(timer) = timer {
            cmd.reset_queries(timer);
            cmd.timestamp(timer, 0);
        }
        for (g, m) in scene.gpu_materials.iter_mut().zip(&scene.layout.materials) {
            if let Some(d) = g.dynamic.as_mut() {
                cmd.begin_label(&g.update_label);
                d.record(
                    cmd,
                    (&self.dynamic, &self.normals),
                    &g.textures,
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

    /// The shadow-map pass: every tile of the atlas cleared and drawn with
    /// its batches of casters from the tile's light view, then the atlas
    /// made readable by the colour pass. Without tiles only the first
    /// frame clears the (1×1) atlas, so it has a defined state to bind.
    fn record_shadows(
        &self,
        cmd: &mut CommandBuffer,
        scene: &PreparedScene,
        slot: usize,
    ) -> Result<()> {
        let atlas = &scene.atlas;
        let s = &scene.frames[slot];
        let plan = &s.plan;
        if plan.tiles.is_empty() && atlas.image.state(0) != Access::Undefined {
            return Ok(());
        }
        cmd.begin_label("shadow maps");
        if let Some(timer) = &s.shadow_timer {
            cmd.reset_queries(timer);
        }
        cmd.barrier(&atlas.image, Access::DepthAttachment);
        if let Some(timer) = &s.shadow_timer {
            cmd.timestamp(timer, 0);
        }
        cmd.begin_rendering(&[], Some((&atlas.image, Some(1.0))));
        for (t, tv) in plan.tiles.iter().enumerate() {
            let (x, y, size) = scene.layout.atlas.tile_rect(t as u32);
            cmd.set_viewport(x, y, size, size);
            let pass = if tv.perspective {
                PassConstants::perspective(tv.view_proj, tv.eye)
            } else {
                PassConstants::orthographic(tv.view_proj, tv.eye)
            };
            self.record_batches(cmd, scene, slot, 1 + t, &pass, false)?;
        }
        cmd.end_rendering();
        if let Some(timer) = &s.shadow_timer {
            cmd.timestamp(timer, 1);
        }
        cmd.barrier(&atlas.image, Access::FragmentSampled);
        cmd.end_label();
        Ok(())
    }

    /// The colour pass: one dynamic rendering drawing the plan's batches.
    fn record_scene_pass(
        &self,
        cmd: &mut CommandBuffer,
        scene: &PreparedScene,
        slot: usize,
        targets: &Targets,
        contents: Contents,
    ) -> Result<()> {
        let load = contents == Contents::Load;
        let clear = match contents {
            Contents::Clear => Some(SKY),
            Contents::ClearTo(rgba) => Some(rgba),
            Contents::Load => None,
        };
        // Colour, then the AOVs (cleared to 0); on the stack.
        let colors: [ColorTarget; 1 + AOV_TARGETS] = std::array::from_fn(|i| match i {
            0 => ColorTarget {
                image: targets.color,
                clear,
            },
            _ => ColorTarget {
                image: targets.aov.get(i - 1).copied().unwrap_or(targets.color),
                clear: Some([0.0; 4]),
            },
        });
        let colors = &colors[..1 + targets.aov.len()];
        cmd.begin_rendering_in(
            colors,
            targets.depth.map(|d| {
                let far = targets.depth_convention.clear_depth();
                (d, (!load).then_some(far))
            }),
            targets.rect(),
        );
        let plan = &scene.frames[slot].plan;
        self.record_batches(cmd, scene, slot, 0, &plan.camera_pass, true)?;
        cmd.end_rendering();
        Ok(())
    }

    /// Draws pass `pass` of the slot's plan (0: colour, 1 + t: tile t)
    /// with `constants`: per batch one instanced draw, binding only what
    /// changes from the batch before — pipeline, descriptors and push
    /// constants when the pipeline or material does (with `shadow` the
    /// colour pass's lights and atlas too), the mesh, the winding (a
    /// mirroring transform reverses every triangle). Each material's
    /// draws are under its debug label.
    fn record_batches(
        &self,
        cmd: &mut CommandBuffer,
        scene: &PreparedScene,
        slot: usize,
        pass: usize,
        constants: &PassConstants,
        shadow: bool,
    ) -> Result<()> {
        let s = &scene.frames[slot];
        let plan = &s.plan;
        let mut bound: Option<(Pipe, u32)> = None;
        let mut mesh: Option<u32> = None;
        let mut mirrored: Option<bool> = None;
        for d in plan.batch.pass(pass) {
            let r = d.run;
            if bound != Some((r.pipe, r.material)) {
                if bound.is_some() {
                    cmd.end_label();
                }
                let m = r.material as usize;
                let pipe = self.pipelines.get(&plan.pipelines[m][r.pipe as usize])?;
                cmd.begin_label(&scene.layout.materials[m].label);
                let textures = &scene.gpu_materials[m].textures;
                let binds = Binds {
                    objects: &s.objects,
                    instances: &s.instances,
                    textures,
                    albedo: textures.albedo.as_deref().unwrap_or(&self.white),
                    surface: textures.surface.as_deref().unwrap_or(&self.white),
                    emissive: textures.emissive.as_deref().unwrap_or(&self.white),
                    // Read only by the exact tier, whose pipelines are not
                    // drawn without it (`check_pipelines`).
                    maxmip: textures.maxmip.as_ref().map_or(&self.white, |m| &*m.image),
                    shadow: shadow.then_some((&s.lights, &scene.atlas)),
                };
                binds.bind(cmd, pipe, constants);
                bound = Some((r.pipe, r.material));
            }
            if mesh != Some(r.mesh) {
                let m = &scene.meshes[r.mesh as usize];
                cmd.bind_mesh(m.drawn(slot), &m.indices);
                mesh = Some(r.mesh);
            }
            if mirrored != Some(r.mirrored) {
                cmd.set_front_face(r.mirrored);
                mirrored = Some(r.mirrored);
            }
            cmd.draw_indexed_instanced(r.first, r.count, d.first_instance, d.instances);
        }
        if bound.is_some() {
            cmd.end_label();
        }
        Ok(())
    }
}

/// The skinning pass of the frame recorded in `slot`: every skinned
/// object's posed vertices from the slot's joint matrices, between the
/// barriers of `crate::skinning`; nothing without a skinned object.
fn record_skinning(cmd: &mut CommandBuffer, scene: &PreparedScene, slot: usize) {
    let s = &scene.frames[slot];
    let (Some(pipeline), false) = (&scene.skinning, s.plan.skins.is_empty()) else {
        return;
    };
    cmd.begin_label("skinning");
    crate::skinning::barrier_before(cmd);
    for &(object, base, weights) in &s.plan.skins {
        let m = &scene.meshes[scene.layout.objects[object as usize].mesh];
        if let Some(skin) = &m.skin {
            skin.record(cmd, pipeline, &m.vertices, &s.joints, (slot, base, weights));
        }
    }
    crate::skinning::barrier_after(cmd);
    cmd.end_label();
}

/// The checks of [`Recorder::record_with`] before anything is planned.
fn check_frame(
    scene: &PreparedScene,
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
    if frame.slot >= scene.frame_slots() {
        return Err(RenderError::Targets(format!(
            "frame slot {} of {}",
            frame.slot,
            scene.frame_slots()
        )));
    }
    scene.layout.light_layout.check(&frame.view.lights)
}

/// What a batch binds besides the pipeline.
struct Binds<'a> {
    /// Every object's `Uniforms`.
    objects: &'a Buffer,
    /// The frame's instance list.
    instances: &'a Buffer,
    textures: &'a MaterialTextures,
    albedo: &'a Image,
    /// The surface map, or white (the factors alone).
    surface: &'a Image,
    /// The emission map, or white (the factor alone).
    emissive: &'a Image,
    /// The material's max pyramid, or a stand-in where it has none.
    maxmip: &'a Image,
    /// The frame's lights and the shadow atlas (colour pass only).
    shadow: Option<(&'a Buffer, &'a ShadowAtlas)>,
}

impl Binds<'_> {
    /// Binds `pipe`, pushes set 0 and the pass's push constants.
    fn bind(&self, cmd: &mut CommandBuffer, pipe: &Pipeline, constants: &PassConstants) {
        let t = self.textures;
        let colour = t.colour_sampler.as_ref().unwrap_or(&t.sampler);
        cmd.bind_pipeline(pipe);
        let d = [
            Descriptor::StorageBuffer {
                binding: binding::material::OBJECTS,
                buffer: self.objects,
            },
            Descriptor::StorageBuffer {
                binding: binding::material::INSTANCES,
                buffer: self.instances,
            },
            Descriptor::Sampled {
                binding: binding::material::HEIGHT,
                view: t.height.view(),
                sampler: t.sampler.raw(),
            },
            Descriptor::Sampled {
                binding: binding::material::NORMAL,
                view: t.normal.view(),
                sampler: colour.raw(),
            },
            Descriptor::Sampled {
                binding: binding::material::ALBEDO,
                view: self.albedo.view(),
                sampler: colour.raw(),
            },
            Descriptor::Sampled {
                binding: binding::material::MAXMIP,
                view: self.maxmip.view(),
                sampler: t.sampler.raw(),
            },
            Descriptor::Sampled {
                binding: binding::material::SURFACE,
                view: self.surface.view(),
                sampler: colour.raw(),
            },
            Descriptor::Sampled {
                binding: binding::material::EMISSIVE,
                view: self.emissive.view(),
                sampler: colour.raw(),
            },
        ];
        match self.shadow {
            Some((lights, atlas)) => {
                let shadow = [
                    Descriptor::Uniform {
                        binding: binding::material::LIGHTS,
                        buffer: lights,
                    },
                    Descriptor::Sampled {
                        binding: binding::material::SHADOW_ATLAS,
                        view: atlas.image.view(),
                        sampler: atlas.sampler.raw(),
                    },
                ];
                let [a, b, c, e, f, g, k, l] = d;
                let [h, i] = shadow;
                cmd.push_descriptors(pipe, &[a, b, c, e, f, g, k, l, h, i]);
            }
            None => cmd.push_descriptors(pipe, &d),
        }
        cmd.push_constants(pipe, bytemuck::bytes_of(constants));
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
