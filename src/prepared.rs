//! A scene uploaded to the GPU: meshes, materials with their (shared)
//! textures, the shadow atlas, the CPU layout frames are planned from
//! (`plan::SceneLayout`) and the per-frame state of each frame in
//! flight.
//!
//! Invariants:
//! - Everything a frame needs is created here, once: per frame slot, the
//!   objects' storage buffer (one element per object), the instance list
//!   (sized for the most entries a frame can list), the lights buffer,
//!   timestamp pools and the slot's reused `FramePlan`. Recording a frame writes into the slot's
//!   buffers and allocates nothing once the plan has grown.
//! - A slot's buffers are written only when the GPU is done with that
//!   slot's previous frame: the offscreen path waits for it; a caller
//!   recording into its own command buffers guarantees it by its own frames
//!   in flight (it passes the slot, and waits before reusing one).
//! - `layout.objects[i]` and element `i` of every slot's `objects` buffer
//!   are the same object, `meshes[layout.objects[i].mesh]` its buffers;
//!   `layout.materials[k]` and `gpu_materials[k]` the same material.

use std::sync::Arc;

use cobble_scene::{MaterialParams, Scene};
use cobble_vk::{vk, Buffer, Device, Image, Memory, SubmitIndex, TimestampPool};
use glam::Mat4;

use crate::chunks::{Chunk, MeshLevel};
use crate::error::{RenderError, Result};
use crate::gpu::MaterialUniforms;
use crate::lights::{LightLayout, LIGHT_UNIFORM_BYTES};
use crate::meshes::{GpuMesh, MeshCache, MeshUpload};
use crate::pipelines::{Features, TargetFormats};
use crate::plan::{FramePlan, MaterialLayout, ObjectLayout, SceneLayout};
use crate::shadows::{AtlasLayout, ShadowAtlas};
use crate::texture::{self, image_bytes, MaterialTextures, TextureCache};

pub use crate::plan::FrameStats;

/// Frames that may be in flight at once (slots of per-frame state): the
/// swapchain's, so a swapchain frame's slot indexes this state directly.
pub const FRAMES_IN_FLIGHT: usize = cobble_vk::FRAMES_IN_FLIGHT;

/// The GPU side of one material.
pub(crate) struct GpuMaterial {
    /// The per-frame update of a dynamic height field (`None`: static).
    pub dynamic: Option<crate::dynamic::DynamicGpu>,
    pub textures: MaterialTextures,
    /// The debug label of its per-frame update.
    pub update_label: String,
}

/// Per-frame state of one frame in flight.
pub(crate) struct FrameSlot {
    /// Every object's `Uniforms`, in layout order (`objects` binding).
    pub objects: Buffer,
    /// The instance list of the slot's frame (`instances` binding).
    pub instances: Buffer,
    /// The frame's lights (`glsl/lights.glsl`).
    pub lights: Buffer,
    /// The joint matrices of the slot's frame, every skinned object's
    /// after the other's (`glsl/skin.comp`).
    pub joints: Buffer,
    /// Start and end of the shadow-map pass, when the scene has shadow
    /// maps and the device has timestamps.
    pub shadow_timer: Option<TimestampPool>,
    /// Start and end of the scene pass, when the device has timestamps.
    pub timer: Option<TimestampPool>,
    /// Start and end of the dynamic height updates, when the scene has a
    /// dynamic material and the device has timestamps.
    pub update_timer: Option<TimestampPool>,
    /// The submission that last used this slot (offscreen path).
    pub submitted: Option<SubmitIndex>,
    /// The plan of the slot's last recorded frame (reused).
    pub plan: FramePlan,
}

/// How a scene is prepared.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PrepareSettings {
    /// Wait for every upload (else leave them in flight).
    pub wait: bool,
    /// Split large meshes into chunks for the draw-level LOD.
    pub chunk: bool,
    /// Texels of a shadow-map tile's side unless the scene says otherwise.
    pub shadow_tile: u32,
    /// Shadow maps for the lights that cast shadows.
    pub shadow_maps: bool,
    /// Frame slots (checked by the caller: 1 to
    /// `RenderOptions::MAX_FRAME_SLOTS`).
    pub slots: usize,
}

/// GPU memory of one material.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialMemory {
    /// The material's name in the scene.
    pub name: String,
    /// Bytes of every image the material samples (all levels).
    pub bytes: u64,
    /// Of those, bytes of images an earlier material of the scene shares.
    pub shared_bytes: u64,
    /// The earlier materials it shares images with.
    pub shared_with: Vec<String>,
}

/// A scene uploaded to the GPU, renderable from any view.
pub struct PreparedScene {
    /// What frames are planned from (CPU only).
    pub(crate) layout: SceneLayout,
    /// The distinct meshes' buffers (`ObjectLayout::mesh` indexes them).
    pub(crate) meshes: Vec<GpuMesh>,
    /// Per material of the layout: its images and dynamic state.
    pub(crate) gpu_materials: Vec<GpuMaterial>,
    pub(crate) frames: Vec<FrameSlot>,
    pub(crate) next_slot: usize,
    /// What the last recorded frame drew.
    pub(crate) stats: FrameStats,
    /// Builds the max-height pyramids (`glsl/maxmip.comp`; dynamic
    /// materials hold their own reference, this one rebuilds them on
    /// request for the tests).
    pub(crate) maxmip: Arc<cobble_vk::Pipeline>,
    /// The shadow-map atlas's image (1×1 when no light has a map).
    pub(crate) atlas: ShadowAtlas,
    /// The tiles' views of the last recorded frame.
    pub(crate) last_tiles: Vec<ShadowTile>,
    /// The distinct meshes' sources (objects added later share them).
    pub(crate) mesh_cache: MeshCache,
    /// GPU resources replaced or removed while frames that use them may
    /// still be in flight, with the slots not recorded since (see
    /// [`Retired`]).
    pub(crate) retired: Vec<Retired>,
    /// The shadings and target formats pipelines were prepared for: a
    /// change of the scene (a material or light layout added) creates the
    /// pipelines it needs for each, before any frame records it.
    pub(crate) prepared_for: Vec<(crate::options::Shading, TargetFormats)>,
    /// The `object` AOV id the next added object gets.
    pub(crate) next_id: u32,
    /// How the scene was prepared (changes are prepared the same way).
    pub(crate) settings: PrepareSettings,
    /// The skinning pipeline, made with the first skinned object.
    pub(crate) skinning: Option<Arc<cobble_vk::Pipeline>>,
}

/// A GPU resource no frame recorded from now on uses, kept until every
/// frame that may still use it has completed: slot k's previous frame
/// has completed once slot k is recorded again (the frame-slot rule), so
/// once every slot has been recorded since the resource was retired it is
/// dropped (its handles then wait for the device's own completed work).
pub(crate) struct Retired {
    /// What is kept alive (a mesh's buffers, a material's textures, an
    /// atlas).
    pub _keep: Box<dyn std::any::Any>,
    /// Bit k: slot k not yet recorded since.
    pub pending: u32,
}

/// One shadow-map tile as the last recorded frame drew it
/// ([`PreparedScene::shadow_tile_views`]).
#[derive(Clone, Copy, Debug)]
pub struct ShadowTile {
    /// World to clip of the tile's light view (x, y in −1..1 across the
    /// tile, y down; depth 0..1).
    pub view_proj: Mat4,
    /// The tile's pixel rectangle in the atlas: x, y, side.
    pub rect: (u32, u32, u32),
}

impl PreparedScene {
    /// Uploads `scene` with `settings`: materials (textures shared by
    /// source), meshes and the per-frame state of `settings.slots`
    /// slots. With `settings.wait` every upload is waited for; without,
    /// the uploads are left in flight and the returned index is the last
    /// of them (timeline values complete in order, so it covers them all).
    /// Either way each upload ends with a barrier to the reads that follow
    /// on the queue. The scene is validated first ([`Scene::validate`]).
    pub(crate) fn new(
        device: &Device,
        normals: &cobble_vk::Pipeline,
        scene: &Scene,
        settings: &PrepareSettings,
    ) -> Result<(PreparedScene, SubmitIndex)> {
        scene.validate()?;
        let light_layout = LightLayout::of(&scene.lights, settings.shadow_maps)?;
        let tile = scene.shadows.size.unwrap_or(settings.shadow_tile);
        let atlas_layout = AtlasLayout::new(&scene.lights, &light_layout, &scene.shadows, tile);
        let atlas = ShadowAtlas::new(device, &atlas_layout)?;
        let mut last = device.last_submitted();
        // Builds the max pyramids here and, for dynamic materials, every frame.
        let maxmip = Arc::new(texture::maxmip_pipeline(device)?);
        let (materials, gpu_materials) =
            prepare_materials(device, normals, &maxmip, scene, settings.wait, &mut last)?;
        // (Pyramids come with the first method that reads them:
        // `ensure_pyramids`.)
        let (objects, meshes, mesh_cache, skinning) =
            prepare_objects(device, scene, &materials, settings, &mut last)?;
        let any_dynamic = gpu_materials.iter().any(|m| m.dynamic.is_some());
        let frames = (0..settings.slots)
            .map(|slot| frame_slot(device, slot, &objects, atlas_layout.tiles, any_dynamic))
            .collect::<Result<Vec<_>>>()?;
        Ok((
            PreparedScene {
                layout: SceneLayout {
                    objects,
                    materials,
                    light_layout,
                    atlas: atlas_layout,
                    shadow_settings: scene.shadows,
                    test: Default::default(),
                },
                meshes,
                gpu_materials,
                frames,
                next_slot: 0,
                stats: FrameStats::default(),
                maxmip,
                atlas,
                last_tiles: Vec::new(),
                mesh_cache,
                retired: Vec::new(),
                prepared_for: Vec::new(),
                next_id: scene.objects.len() as u32 + 1,
                settings: *settings,
                skinning,
            },
            last,
        ))
    }

    /// GPU memory of each material; an image shared by several materials
    /// is listed under each, and counted as shared after the first.
    pub fn material_memory(&self) -> Vec<MaterialMemory> {
        let mut seen: Vec<(*const Image, usize)> = Vec::new();
        self.layout
            .materials
            .iter()
            .zip(&self.gpu_materials)
            .enumerate()
            .map(|(index, (m, g))| {
                let mut mem = MaterialMemory {
                    name: m.name.clone(),
                    bytes: 0,
                    shared_bytes: 0,
                    shared_with: Vec::new(),
                };
                for img in g.textures.images() {
                    let bytes = image_bytes(img);
                    mem.bytes += bytes;
                    match seen.iter().find(|(p, _)| *p == Arc::as_ptr(img)) {
                        Some(&(_, owner)) if owner != index => {
                            mem.shared_bytes += bytes;
                            let owner = &self.layout.materials[owner].name;
                            if !mem.shared_with.contains(owner) {
                                mem.shared_with.push(owner.clone());
                            }
                        }
                        Some(_) => {}
                        None => seen.push((Arc::as_ptr(img), index)),
                    }
                }
                mem
            })
            .collect()
    }

    /// GPU bytes of every image of the scene, each counted once.
    pub fn texture_bytes(&self) -> u64 {
        let mut seen: Vec<*const Image> = Vec::new();
        let mut total = 0;
        for img in self.gpu_materials.iter().flat_map(|m| m.textures.images()) {
            if !seen.contains(&Arc::as_ptr(img)) {
                seen.push(Arc::as_ptr(img));
                total += image_bytes(img);
            }
        }
        total
    }

    /// Poses every object as it is at time `t` (seconds) of `scene`'s
    /// animation ([`cobble_scene::Object::transform_at`]); `scene` must be
    /// the scene this was prepared from. The next recorded frame uses the
    /// new transforms. Objects added since ([`crate::Recorder::add_object`])
    /// are not the scene's and keep theirs.
    pub fn pose(&mut self, scene: &Scene, t: f32) {
        for o in &mut self.layout.objects {
            if let Some(so) = scene.objects.get(o.scene_index) {
                o.place(so.transform_at(t));
                if let Some(skin) = o.skin.as_mut() {
                    skin.time = t;
                }
            }
        }
    }

    /// Sets the model matrix of the scene's object `object` (an engine
    /// driving its own animation); objects without triangles are ignored,
    /// and so are skinned ones (their joints place them: [`Self::pose`]).
    pub fn set_transform(&mut self, object: usize, transform: Mat4) {
        for o in self
            .layout
            .objects
            .iter_mut()
            .filter(|o| o.scene_index == object)
        {
            o.place(transform);
        }
    }

    /// What the last recorded frame drew: chunks, and chunks drawn with
    /// the bump pipeline.
    pub fn last_frame_stats(&self) -> FrameStats {
        self.stats
    }

    /// Distinct GPU meshes (vertex and index buffer pairs): objects that
    /// draw the same mesh share one.
    pub fn mesh_count(&self) -> usize {
        self.meshes.len()
    }

    /// Chunks of every object's mesh (draws per frame).
    pub fn chunk_count(&self) -> usize {
        self.layout.objects.iter().map(|o| o.chunks.len()).sum()
    }

    /// The materials' names and current parameters, in scene order.
    pub fn materials(&self) -> impl Iterator<Item = (&str, &MaterialParams)> {
        self.layout
            .materials
            .iter()
            .map(|m| (m.name.as_str(), &m.params))
    }

    /// Replaces material `material`'s parameters (live editing). They are
    /// validated as at load time. A change of a feature parameter (shadows,
    /// pixel depth, conventions, discard) selects other pipelines: call
    /// [`crate::Recorder::prepare_pipelines`] before the next record.
    pub fn set_params(&mut self, material: usize, params: MaterialParams) -> Result<()> {
        let (Some(m), Some(g)) = (
            self.layout.materials.get_mut(material),
            self.gpu_materials.get(material),
        ) else {
            return Err(RenderError::Scene(format!("no material {material}")));
        };
        validate(&m.name, &params)?;
        m.features = Features::of(
            &params,
            g.textures.albedo.is_some(),
            g.textures.maps(),
            &m.uv_maps,
        );
        m.params = params;
        Ok(())
    }

    /// The slot the next offscreen frame uses (round robin).
    pub(crate) fn take_slot(&mut self) -> usize {
        let slot = self.next_slot;
        self.next_slot = (self.next_slot + 1) % self.frames.len();
        slot
    }

    /// Its frame slots: a frame is recorded into slot `0..frame_slots()`
    /// (chosen at prepare: [`crate::Recorder::prepare_async_with_slots`],
    /// [`crate::RenderOptions::frame_slots`]).
    pub fn frame_slots(&self) -> usize {
        self.frames.len()
    }

    /// Whether any material has a dynamic height field (updated by every
    /// recorded frame).
    pub fn is_dynamic(&self) -> bool {
        self.gpu_materials.iter().any(|m| m.dynamic.is_some())
    }

    /// Dynamic height updates recorded so far, over all materials: a frame
    /// whose field equals the one last written records none (docs/dynamic.md).
    pub fn dynamic_writes(&self) -> u64 {
        self.gpu_materials
            .iter()
            .filter_map(|m| m.dynamic.as_ref())
            .map(|d| d.writes)
            .sum()
    }

    /// GPU time of the dynamic height updates (compute, normals and mips of
    /// every dynamic material) last recorded in `slot`, in milliseconds;
    /// call once that frame's submission has completed. `None` for a
    /// static scene or a device without timestamps.
    pub fn update_ms(&self, slot: usize) -> Result<Option<f64>> {
        let Some(timer) = self.frames.get(slot).and_then(|f| f.update_timer.as_ref()) else {
            return Ok(None);
        };
        let ts = timer.read_ns()?;
        Ok(Some((ts[1] - ts[0]) / 1e6))
    }

    /// Turns planning optimisations off (culling, mesh levels, the
    /// casters' draw-level LOD) for the frames recorded from now on, for
    /// the tests that prove each changes no picture. With the `testing`
    /// feature.
    #[cfg(feature = "testing")]
    pub fn set_test_switches(&mut self, switches: crate::options::TestSwitches) {
        self.layout.test = switches;
    }

    /// The stamp state image of material `material` (tests: read it back
    /// with `cobble_vk::transfer::read_image`), `None` for a static
    /// material. With the `testing` feature.
    #[cfg(feature = "testing")]
    pub fn stamp_state(&self, material: usize) -> Option<&Image> {
        self.gpu_materials
            .get(material)?
            .dynamic
            .as_ref()
            .map(|d| &d.state)
    }

    /// The height texture material `material` samples (the dynamic one
    /// for a dynamic material): mip 0 holds the field of the last recorded
    /// frame once it has completed.
    pub fn height_image(&self, material: usize) -> Option<&Image> {
        self.gpu_materials
            .get(material)
            .map(|m| &*m.textures.height)
    }

    /// The max-height pyramid material `material` traverses with the exact
    /// methods (docs/material.md, "The exact tier"): level 0 holds the max
    /// of each bilinear cell's corners (read it back with
    /// `cobble_vk::transfer::read_image`). With the `testing` feature.
    #[cfg(feature = "testing")]
    pub fn maxmip_image(&self, material: usize) -> Option<&Image> {
        self.gpu_materials
            .get(material)
            .and_then(|m| m.textures.maxmip.as_ref())
            .map(|m| &*m.image)
    }

    /// Gives every material that has none its max-height pyramid (read by
    /// the methods of `Method::reads_pyramid`): materials whose sampled
    /// height, convention, addressing and layout are the same share one.
    /// A static material's is built in one submission each (waited for
    /// when the scene was prepared waiting; `Device::last_submitted`
    /// covers them otherwise); a dynamic field's is written by its next
    /// update, which the frame then records whatever the time. Nothing
    /// when every material has one.
    pub(crate) fn ensure_pyramids(&mut self, device: &Device) -> Result<()> {
        // (sampled height, height is depth, addressing, packed) → its pyramid.
        type Key = (*const Image, bool, u32, bool);
        let mut made: Vec<(Key, Arc<texture::MaxMip>)> = Vec::new();
        for (i, g) in self.gpu_materials.iter_mut().enumerate() {
            if g.textures.maxmip.is_some() {
                continue;
            }
            let l = &self.layout.materials[i];
            let p = &l.params;
            let key = (
                Arc::as_ptr(&g.textures.height),
                p.height_convention == cobble_scene::HeightConvention::Depth,
                p.addressing.code(),
                p.packed,
            );
            if let Some((_, m)) = made.iter().find(|(k, _)| *k == key) {
                g.textures.maxmip = Some(m.clone());
                continue;
            }
            let record = g.dynamic.is_none();
            let m = texture::build_pyramid(
                device,
                &self.maxmip,
                (&l.name, p),
                &g.textures,
                record,
                self.settings.wait,
            )?;
            let m = Arc::new(m);
            if let Some(d) = g.dynamic.as_mut() {
                d.pyramid_added();
            }
            g.textures.maxmip = Some(m.clone());
            made.push((key, m));
        }
        Ok(())
    }

    /// Records a rebuild of every material's max-height pyramid from its
    /// current mip 0 (what a dynamic material's per-frame update records
    /// after its height; a static one builds it once at prepare). For
    /// measuring its cost (`tests/exact.rs`); frames never need it.
    /// Each distinct pyramid once (materials share them by source). With
    /// the `testing` feature.
    #[cfg(feature = "testing")]
    pub fn record_pyramid_rebuilds(&self, cmd: &mut cobble_vk::CommandBuffer) {
        let mut done: Vec<*const texture::MaxMip> = Vec::new();
        for (m, g) in self.layout.materials.iter().zip(&self.gpu_materials) {
            let t = &g.textures;
            let Some(pyramid) = &t.maxmip else {
                continue;
            };
            if done.contains(&Arc::as_ptr(pyramid)) {
                continue;
            }
            done.push(Arc::as_ptr(pyramid));
            pyramid.record(cmd, &self.maxmip, &t.height, &t.sampler, &m.params);
            cmd.barrier(&t.height, cobble_vk::Access::FragmentSampled);
        }
    }

    /// GPU time of the shadow-map pass last recorded in `slot`, in
    /// milliseconds; call once that frame's submission has completed.
    /// `None` without shadow maps or timestamps.
    pub fn shadow_ms(&self, slot: usize) -> Result<Option<f64>> {
        let Some(timer) = self.frames.get(slot).and_then(|f| f.shadow_timer.as_ref()) else {
            return Ok(None);
        };
        let ts = timer.read_ns()?;
        Ok(Some((ts[1] - ts[0]) / 1e6))
    }

    /// The shadow-map tiles of the last recorded frame, in atlas order
    /// (tests: compare the atlas with a CPU reference).
    pub fn shadow_tile_views(&self) -> &[ShadowTile] {
        &self.last_tiles
    }

    /// The scene's lights as the pipelines are specialised for them.
    pub fn light_layout(&self) -> LightLayout {
        self.layout.light_layout
    }

    /// Shadow-map tiles in use and the texels of one tile's side.
    pub fn shadow_tiles(&self) -> (u32, u32) {
        (self.layout.atlas.tiles, self.layout.atlas.tile)
    }

    /// The shadow-map atlas (tests and debugging: read it back with
    /// `cobble_vk::transfer::read_image` once a frame has completed).
    pub fn shadow_atlas(&self) -> &Image {
        &self.atlas.image
    }

    /// GPU time of the scene pass last recorded in `slot`, in
    /// milliseconds; call once that frame's submission has completed.
    /// `None` when the device has no timestamps.
    pub fn gpu_ms(&self, slot: usize) -> Result<Option<f64>> {
        let Some(timer) = self.frames.get(slot).and_then(|f| f.timer.as_ref()) else {
            return Ok(None);
        };
        let ts = timer.read_ns()?;
        Ok(Some((ts[1] - ts[0]) / 1e6))
    }
}

/// A material's parameters checked as at load time, the error naming it.
fn validate(material: &str, params: &MaterialParams) -> Result<()> {
    params
        .validate()
        .map_err(|(field, message)| RenderError::Material {
            material: material.to_string(),
            field,
            message,
        })
}

/// Uploads every material of `scene` (textures through one cache, shared
/// by source; dynamic state), raising `last` to the last submission.
fn prepare_materials(
    device: &Device,
    normals: &cobble_vk::Pipeline,
    maxmip: &Arc<cobble_vk::Pipeline>,
    scene: &Scene,
    wait: bool,
    last: &mut SubmitIndex,
) -> Result<(Vec<MaterialLayout>, Vec<GpuMaterial>)> {
    let mut cache = TextureCache::default();
    let mut layouts = Vec::new();
    let mut gpu = Vec::new();
    for m in &scene.materials {
        let (l, g) = prepare_material(device, normals, maxmip, m, None, &mut cache, wait, last)?;
        layouts.push(l);
        gpu.push(g);
    }
    Ok((layouts, gpu))
}

/// Uploads material `m` (its textures through `cache`, or the engine's
/// `lent` images; its dynamic state), raising `last` to the last
/// submission.
#[allow(clippy::too_many_arguments)]
pub(crate) fn prepare_material(
    device: &Device,
    normals: &cobble_vk::Pipeline,
    maxmip: &Arc<cobble_vk::Pipeline>,
    m: &cobble_scene::Material,
    lent: Option<&texture::LentImages>,
    cache: &mut TextureCache,
    wait: bool,
    last: &mut SubmitIndex,
) -> Result<(MaterialLayout, GpuMaterial)> {
    validate(&m.name, &m.params)?;
    let (mut textures, done) = texture::prepare_upload(device, normals, m, lent, cache, wait)?;
    *last = (*last).max(done);
    let dynamic = match &m.dynamic {
        Some(def) => {
            let (d, done) =
                crate::dynamic::prepare(device, m, def, &mut textures, maxmip.clone(), wait)?;
            *last = (*last).max(done);
            Some(d)
        }
        None => None,
    };
    let ht = &textures.height;
    let layout = MaterialLayout {
        name: m.name.clone(),
        params: m.params.clone(),
        features: Features::of(
            &m.params,
            textures.albedo.is_some(),
            textures.maps(),
            &m.uv_maps,
        ),
        tex_size: [ht.width() as f32, ht.height() as f32],
        uv_maps: m.uv_maps,
        label: format!("draw material {}", m.name),
    };
    let gpu = GpuMaterial {
        dynamic,
        textures,
        update_label: format!("update {}", m.name),
    };
    Ok((layout, gpu))
}

/// Object `o` prepared as scene object `index` with AOV id `id`, for a
/// height map of `size` texels and `slots` frame slots: a rigid object
/// draws its distinct mesh (`cache`); a skinned one gets buffers of its
/// own — its rest vertices (also read by the skinning pass), its
/// influences and a posed buffer per slot — drawn as one chunk, without
/// coarser levels (`skinning` is made with the first).
#[allow(clippy::too_many_arguments)]
pub(crate) fn prepare_object(
    up: &mut MeshUpload,
    meshes: &mut Vec<GpuMesh>,
    cache: &mut MeshCache,
    skinning: &mut Option<Arc<cobble_vk::Pipeline>>,
    slots: usize,
    (index, id): (usize, u32),
    o: &cobble_scene::Object,
    size: [f32; 2],
) -> Result<ObjectLayout> {
    let (Some(skin), Some(weights)) = (&o.skin, &o.mesh.skin_weights) else {
        let (mesh, chunks, levels) = cache.get(up, meshes, &o.name, &o.mesh, size)?;
        return Ok(object_layout(index, id, o, mesh, chunks, levels));
    };
    if skinning.is_none() {
        *skinning = Some(Arc::new(crate::skinning::pipeline(up.device)?));
    }
    let (chunks, indices) = crate::chunks::split(&o.mesh, size, false);
    let (vertices, indices) = up.mesh(
        &o.name,
        &o.mesh.vertices,
        &indices,
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?;
    let joints = skin.joints.len();
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let floats = crate::skinning::influence_floats(weights);
    let influences = up.buffer(
        &o.name,
        "joint influences",
        bytemuck::cast_slice(&floats),
        storage,
    )?;
    // The targets only where the skin has weights for them.
    let morph = o
        .mesh
        .morph
        .as_ref()
        .filter(|m| skin.morph.is_some() && !m.targets.is_empty());
    let targets = match morph {
        Some(m) => {
            let floats = crate::skinning::target_floats(m, o.mesh.vertices.len());
            let b = up.buffer(
                &o.name,
                "morph targets",
                bytemuck::cast_slice(&floats),
                storage,
            )?;
            Some((b, m.targets.len()))
        }
        None => None,
    };
    let gpu = crate::skinning::SkinGpu::new(
        up.device,
        &o.name,
        &o.mesh,
        (influences, targets),
        (joints, slots),
    )?;
    meshes.push(GpuMesh {
        vertices,
        indices,
        skin: Some(gpu),
    });
    let mut layout = object_layout(
        index,
        id,
        o,
        meshes.len() - 1,
        chunks.into(),
        Vec::new().into(),
    );
    layout.skin = Some(crate::plan::ObjectSkin {
        skin: skin.clone(),
        time: 0.0,
        boxes: cobble_scene::skin::joint_boxes(&o.mesh, weights, joints),
        extents: morph.map_or_else(Vec::new, |m| m.extents()).into(),
    });
    Ok(layout)
}

/// The objects of a prepared scene, their GPU meshes, the distinct
/// meshes' cache and the skinning pipeline (with a skinned object).
type PreparedObjects = (
    Vec<ObjectLayout>,
    Vec<GpuMesh>,
    MeshCache,
    Option<Arc<cobble_vk::Pipeline>>,
);

/// Uploads the mesh of every object of `scene` that has triangles (split
/// into chunks with `settings.chunk`), once per distinct mesh (see
/// [`MeshCache`]; a skinned object's its own: [`prepare_object`]). Raises
/// `last` to the last submission.
fn prepare_objects(
    device: &Device,
    scene: &Scene,
    materials: &[MaterialLayout],
    settings: &PrepareSettings,
    last: &mut SubmitIndex,
) -> Result<PreparedObjects> {
    let mut objects = Vec::new();
    let mut meshes = Vec::new();
    let mut cache = MeshCache::default();
    let mut skinning = None;
    let mut up = MeshUpload {
        device,
        chunk: settings.chunk,
        wait: settings.wait,
        last,
    };
    for (index, o) in scene.objects.iter().enumerate() {
        let Some(m) = materials.get(o.material) else {
            return Err(RenderError::Scene(format!(
                "object `{}` uses material {} of {}",
                o.name,
                o.material,
                materials.len()
            )));
        };
        if o.mesh.indices.is_empty() {
            continue;
        }
        objects.push(prepare_object(
            &mut up,
            &mut meshes,
            &mut cache,
            &mut skinning,
            settings.slots,
            (index, index as u32 + 1),
            o,
            m.tex_size,
        )?);
    }
    Ok((objects, meshes, cache, skinning))
}

/// The CPU side of scene object `index` drawing `chunks` (and coarser
/// `levels`) of distinct mesh `mesh`.
pub(crate) fn object_layout(
    index: usize,
    id: u32,
    o: &cobble_scene::Object,
    mesh: usize,
    chunks: Arc<[Chunk]>,
    levels: Arc<[MeshLevel]>,
) -> ObjectLayout {
    let (lo, hi) = crate::chunks::world_box(&chunks, &o.transform);
    ObjectLayout {
        world: (o.transform, lo, hi),
        bound: crate::chunks::union(&chunks),
        mesh,
        levels,
        chunks,
        material: o.material,
        transform: o.transform,
        uv_max: o.uv_max,
        id: id as f32,
        scene_index: index,
        skin: None,
    }
}

/// Joint matrices the joints buffer of one frame holds: every skinned
/// object's.
pub(crate) fn joint_capacity(objects: &[ObjectLayout]) -> usize {
    objects
        .iter()
        .filter_map(|o| o.skin.as_ref())
        .map(|s| s.matrices())
        .sum()
}

/// Entries the instance list of one frame can hold: each pass (the colour
/// pass and each of `tiles` tiles) lists an object at most once per chunk.
pub(crate) fn instance_capacity(objects: &[ObjectLayout], tiles: u32) -> usize {
    let chunks: usize = objects.iter().map(|o| o.chunks.len()).sum();
    chunks * (1 + tiles as usize)
}

/// The per-frame state of frame slot `slot`: the objects' storage buffer
/// and the instance list, the lights buffer, timestamp pools (scene pass;
/// shadow pass with `tiles`; dynamic updates with `dynamic`) where the
/// device has them.
fn frame_slot(
    device: &Device,
    slot: usize,
    objects: &[ObjectLayout],
    tiles: u32,
    dynamic: bool,
) -> Result<FrameSlot> {
    let shadows = tiles > 0;
    let storage = |what: &str, bytes: usize| {
        Buffer::new(
            device,
            &format!("{what} (frame {slot})"),
            bytes.max(16) as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Memory::Upload,
        )
    };
    let objects_buffer = storage(
        "objects",
        objects.len() * std::mem::size_of::<MaterialUniforms>(),
    )?;
    let instances = storage(
        "instances",
        instance_capacity(objects, tiles) * std::mem::size_of::<u32>(),
    )?;
    let joints = storage("joints", joint_capacity(objects) * 64)?;
    let timestamps = device.adapter().timestamps_on_graphics;
    let pool = |on: bool, what: &str| {
        (timestamps && on)
            .then(|| TimestampPool::new(device, &format!("frame {slot} {what}"), 2))
            .transpose()
    };
    Ok(FrameSlot {
        objects: objects_buffer,
        instances,
        joints,
        lights: Buffer::new(
            device,
            &format!("lights (frame {slot})"),
            LIGHT_UNIFORM_BYTES,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            Memory::Upload,
        )?,
        shadow_timer: pool(shadows, "shadow timer")?,
        timer: pool(true, "timer")?,
        update_timer: pool(dynamic, "update timer")?,
        submitted: None,
        // The device's sub-pixel grid, for the plan's coverage proofs.
        plan: FramePlan {
            snap_px: crate::coverage::snap_px(device.adapter().sub_pixel_bits),
            ..FramePlan::default()
        },
    })
}
