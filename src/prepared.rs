//! A scene uploaded to the GPU: meshes, materials with their (shared)
//! textures, and the per-frame state of each frame in flight.
//!
//! Invariants:
//! - Everything a frame needs is created here, once: per frame slot, one
//!   uniform buffer per object and a timestamp pool. Recording a frame
//!   writes into the slot's buffers and allocates nothing.
//! - A slot's buffers are written only when the GPU is done with that
//!   slot's previous frame: the offscreen path waits for it; a caller
//!   recording into its own command buffers guarantees it by its own frames
//!   in flight (it passes the slot, and waits before reusing one).

use std::sync::Arc;

use cobble_scene::{MaterialParams, Scene, ShadowSettings, Vertex};
use cobble_vk::transfer::upload_buffer_async;
use cobble_vk::{vk, Buffer, Device, Image, Memory, SubmitIndex, TimestampPool};
use glam::Mat4;

use crate::error::{RenderError, Result};
use crate::gpu::MaterialUniforms;
use crate::lights::{LightLayout, LIGHT_UNIFORM_BYTES};
use crate::pipelines::Features;
use crate::shadows::ShadowAtlas;
use crate::texture::{self, image_bytes, MaterialTextures, TextureCache};

/// Frames that may be in flight at once (slots of per-frame state): the
/// swapchain's, so a swapchain frame's slot indexes this state directly.
pub const FRAMES_IN_FLIGHT: usize = cobble_vk::FRAMES_IN_FLIGHT;

pub(crate) struct GpuObject {
    pub name: String,
    pub vertices: Buffer,
    pub indices: Buffer,
    /// Contiguous ranges of the (reordered) index buffer, for the
    /// draw-level LOD; one covering everything for a small mesh.
    pub chunks: Vec<crate::chunks::Chunk>,
    pub material: usize,
    pub transform: Mat4,
    pub uv_max: f32,
    /// Index of the object in the scene + 1 (the `object` AOV).
    pub id: f32,
    /// Index of the object in the scene.
    pub scene_index: usize,
}

pub(crate) struct GpuMaterial {
    pub name: String,
    /// The per-frame update of a dynamic height field (`None`: static).
    pub dynamic: Option<crate::dynamic::DynamicGpu>,
    pub textures: MaterialTextures,
    pub params: MaterialParams,
    pub features: Features,
}

/// Per-frame state of one frame in flight.
pub(crate) struct FrameSlot {
    /// One uniform buffer per object (same order).
    pub uniforms: Vec<Buffer>,
    /// The frame's lights (`glsl/lights.glsl`).
    pub lights: Buffer,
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

/// What the last recorded frame drew ([`PreparedScene::last_frame_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Chunks drawn (every object's, see docs/material.md, "Draw-level LOD").
    pub chunks: u32,
    /// Of those, chunks drawn with the bump pipeline: all of them for the
    /// `bump` method, else those the draw-level LOD proved beyond the band
    /// or proved to cover no pixel.
    pub bump_chunks: u32,
    /// Of those, chunks the draw-level LOD proved to cover no pixel (outside
    /// the view frustum); 0 with the switch off or the `bump` method.
    pub outside_chunks: u32,
}

/// A scene uploaded to the GPU, renderable from any view.
pub struct PreparedScene {
    pub(crate) objects: Vec<GpuObject>,
    pub(crate) materials: Vec<GpuMaterial>,
    pub(crate) frames: Vec<FrameSlot>,
    pub(crate) next_slot: usize,
    /// Whether the draw-level LOD is on (docs/material.md, "Draw-level LOD").
    pub(crate) draw_lod: bool,
    /// What the last recorded frame drew.
    pub(crate) stats: FrameStats,
    /// Builds the max-height pyramids (`glsl/maxmip.comp`).
    maxmip: Arc<cobble_vk::Pipeline>,
    /// The scene's lights as the pipelines are specialised for them.
    pub(crate) light_layout: LightLayout,
    /// The shadow-map atlas (1×1 when no light has a map).
    pub(crate) atlas: ShadowAtlas,
    /// The scene's shadow-map settings.
    pub(crate) shadow_settings: ShadowSettings,
    /// The tiles' views of the last recorded frame.
    pub(crate) last_tiles: Vec<ShadowTile>,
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
    /// Uploads `scene`: materials (textures through `cache`), meshes and
    /// the per-frame state of [`FRAMES_IN_FLIGHT`] slots. With `wait`
    /// every upload is waited for; without, the uploads are left in
    /// flight and the returned index is the last of them (timeline values
    /// complete in order, so it covers them all). Either way each upload
    /// ends with a barrier to the reads that follow on the queue. With
    /// `chunk` large meshes are split into chunks for the draw-level LOD.
    /// Shadow-map tiles have `shadow_tile` texels a side unless the scene
    /// says otherwise; without `shadow_maps` no light gets a map.
    pub(crate) fn new(
        device: &Device,
        normals: &cobble_vk::Pipeline,
        scene: &Scene,
        wait: bool,
        chunk: bool,
        shadow_tile: u32,
        shadow_maps: bool,
    ) -> Result<(PreparedScene, SubmitIndex)> {
        let light_layout = LightLayout::of(&scene.lights, shadow_maps)?;
        let tile = scene.shadows.size.unwrap_or(shadow_tile);
        let atlas = ShadowAtlas::new(device, &scene.lights, &light_layout, &scene.shadows, tile)?;
        let mut last = device.last_submitted();
        let mut cache = TextureCache::default();
        let mut materials = Vec::new();
        // Builds the max pyramids here and, for dynamic materials, every frame.
        let maxmip = Arc::new(texture::maxmip_pipeline(device)?);
        for m in &scene.materials {
            validate(&m.name, &m.params)?;
            let (mut textures, done) =
                texture::prepare_upload(device, normals, &maxmip, m, &mut cache, wait)?;
            last = last.max(done);
            let dynamic = match &m.dynamic {
                Some(def) => {
                    let (d, done) = crate::dynamic::prepare(
                        device,
                        m,
                        def,
                        &mut textures,
                        maxmip.clone(),
                        wait,
                    )?;
                    last = last.max(done);
                    Some(d)
                }
                None => None,
            };
            materials.push(GpuMaterial {
                name: m.name.clone(),
                dynamic,
                textures,
                params: m.params.clone(),
                features: Features::of(&m.params, m.albedo.is_some()),
            });
        }
        let mut objects = Vec::new();
        for (index, o) in scene.objects.iter().enumerate() {
            if o.material >= materials.len() {
                return Err(RenderError::Scene(format!(
                    "object `{}` uses material {} of {}",
                    o.name,
                    o.material,
                    materials.len()
                )));
            }
            if o.mesh.indices.is_empty() {
                continue;
            }
            let mut upload = |what: &str, bytes: &[u8], usage| {
                let (buffer, done) =
                    upload_buffer_async(device, &format!("{} {what}", o.name), bytes, usage)?;
                if wait {
                    device.wait(done)?;
                }
                last = last.max(done);
                Ok::<_, RenderError>(buffer)
            };
            let vertices = upload(
                "vertices",
                Vertex::as_bytes(&o.mesh.vertices),
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )?;
            let ht = &materials[o.material].textures.height;
            let (chunks, reordered) =
                crate::chunks::split(&o.mesh, [ht.width() as f32, ht.height() as f32], chunk);
            let indices = upload(
                "indices",
                bytemuck::cast_slice(&reordered),
                vk::BufferUsageFlags::INDEX_BUFFER,
            )?;
            objects.push(GpuObject {
                name: o.name.clone(),
                vertices,
                indices,
                chunks,
                material: o.material,
                transform: o.transform,
                uv_max: o.uv_max,
                id: (index + 1) as f32,
                scene_index: index,
            });
        }
        let timestamps = device.adapter().timestamps_on_graphics;
        let any_dynamic = materials.iter().any(|m| m.dynamic.is_some());
        let frames = (0..FRAMES_IN_FLIGHT)
            .map(|slot| {
                let uniforms = objects
                    .iter()
                    .map(|o| {
                        Buffer::new(
                            device,
                            &format!("{} uniforms (frame {slot})", o.name),
                            std::mem::size_of::<MaterialUniforms>() as u64,
                            vk::BufferUsageFlags::UNIFORM_BUFFER,
                            Memory::Upload,
                        )
                    })
                    .collect::<cobble_vk::Result<Vec<_>>>()?;
                let timer = timestamps
                    .then(|| TimestampPool::new(device, &format!("frame {slot} timer"), 2))
                    .transpose()?;
                let shadow_timer = (timestamps && atlas.tiles > 0)
                    .then(|| TimestampPool::new(device, &format!("frame {slot} shadow timer"), 2))
                    .transpose()?;
                let lights = Buffer::new(
                    device,
                    &format!("lights (frame {slot})"),
                    LIGHT_UNIFORM_BYTES,
                    vk::BufferUsageFlags::UNIFORM_BUFFER,
                    Memory::Upload,
                )?;
                let update_timer = (timestamps && any_dynamic)
                    .then(|| TimestampPool::new(device, &format!("frame {slot} update timer"), 2))
                    .transpose()?;
                Ok(FrameSlot {
                    uniforms,
                    lights,
                    shadow_timer,
                    timer,
                    update_timer,
                    submitted: None,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok((
            PreparedScene {
                objects,
                materials,
                frames,
                next_slot: 0,
                draw_lod: true,
                stats: FrameStats::default(),
                maxmip,
                light_layout,
                atlas,
                shadow_settings: scene.shadows,
                last_tiles: Vec::new(),
            },
            last,
        ))
    }

    /// GPU memory of each material; an image shared by several materials
    /// is listed under each, and counted as shared after the first.
    pub fn material_memory(&self) -> Vec<MaterialMemory> {
        let mut seen: Vec<(*const Image, usize)> = Vec::new();
        self.materials
            .iter()
            .enumerate()
            .map(|(index, m)| {
                let mut mem = MaterialMemory {
                    name: m.name.clone(),
                    bytes: 0,
                    shared_bytes: 0,
                    shared_with: Vec::new(),
                };
                for img in m.textures.images() {
                    let bytes = image_bytes(img);
                    mem.bytes += bytes;
                    match seen.iter().find(|(p, _)| *p == Arc::as_ptr(img)) {
                        Some(&(_, owner)) if owner != index => {
                            mem.shared_bytes += bytes;
                            let owner = &self.materials[owner].name;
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
        for img in self.materials.iter().flat_map(|m| m.textures.images()) {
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
    /// new transforms.
    pub fn pose(&mut self, scene: &Scene, t: f32) {
        for o in &mut self.objects {
            if let Some(so) = scene.objects.get(o.scene_index) {
                o.transform = so.transform_at(t);
            }
        }
    }

    /// Sets the model matrix of the scene's object `object` (an engine
    /// driving its own animation); objects without triangles are ignored.
    pub fn set_transform(&mut self, object: usize, transform: Mat4) {
        for o in self.objects.iter_mut().filter(|o| o.scene_index == object) {
            o.transform = transform;
        }
    }

    /// Turns the draw-level LOD on (the default) or off: with it on, a
    /// chunk whose every pixel is proved beyond the LOD band is drawn with
    /// the bump pipeline of its material, which computes the same picture
    /// (docs/material.md, "Draw-level LOD").
    pub fn set_draw_lod(&mut self, on: bool) {
        self.draw_lod = on;
    }

    /// Whether the draw-level LOD is on.
    pub fn draw_lod(&self) -> bool {
        self.draw_lod
    }

    /// What the last recorded frame drew: chunks, and chunks drawn with
    /// the bump pipeline.
    pub fn last_frame_stats(&self) -> FrameStats {
        self.stats
    }

    /// Chunks of every object's mesh (draws per frame).
    pub fn chunk_count(&self) -> usize {
        self.objects.iter().map(|o| o.chunks.len()).sum()
    }

    /// The materials' names and current parameters, in scene order.
    pub fn materials(&self) -> impl Iterator<Item = (&str, &MaterialParams)> {
        self.materials.iter().map(|m| (m.name.as_str(), &m.params))
    }

    /// Replaces material `material`'s parameters (live editing). They are
    /// validated as at load time. A change of a feature parameter (shadows,
    /// pixel depth, conventions, discard) selects other pipelines: call
    /// [`crate::Renderer::prepare_pipelines`] before the next record.
    pub fn set_params(&mut self, material: usize, params: MaterialParams) -> Result<()> {
        let m = self
            .materials
            .get_mut(material)
            .ok_or_else(|| RenderError::Scene(format!("no material {material}")))?;
        validate(&m.name, &params)?;
        m.features = Features::of(&params, m.textures.albedo.is_some());
        m.params = params;
        Ok(())
    }

    /// The slot the next offscreen frame uses (round robin).
    pub(crate) fn take_slot(&mut self) -> usize {
        let slot = self.next_slot;
        self.next_slot = (self.next_slot + 1) % FRAMES_IN_FLIGHT;
        slot
    }

    /// Whether any material has a dynamic height field (updated by every
    /// recorded frame).
    pub fn is_dynamic(&self) -> bool {
        self.materials.iter().any(|m| m.dynamic.is_some())
    }

    /// Dynamic height updates recorded so far, over all materials: a frame
    /// whose field equals the one last written records none (docs/dynamic.md).
    pub fn dynamic_writes(&self) -> u64 {
        self.materials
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

    /// The stamp state image of material `material` (tests and debugging:
    /// read it back with `cobble_vk::transfer::read_image`), `None` for a
    /// static material.
    pub fn stamp_state(&self, material: usize) -> Option<&Image> {
        self.materials
            .get(material)?
            .dynamic
            .as_ref()
            .map(|d| &d.state)
    }

    /// The height texture material `material` samples (the dynamic one
    /// for a dynamic material): mip 0 holds the field of the last recorded
    /// frame once it has completed.
    pub fn height_image(&self, material: usize) -> Option<&Image> {
        self.materials.get(material).map(|m| &*m.textures.height)
    }

    /// The max-height pyramid material `material` traverses with the exact
    /// methods (docs/material.md, "The exact tier"): level 0 holds the max
    /// of each bilinear cell's corners (read it back with
    /// `cobble_vk::transfer::read_image`).
    pub fn maxmip_image(&self, material: usize) -> Option<&Image> {
        self.materials
            .get(material)
            .map(|m| &*m.textures.maxmip.image)
    }

    /// Records a rebuild of every material's max-height pyramid from its
    /// current mip 0 (what a dynamic material's per-frame update records
    /// after its height; a static one builds it once at prepare). For
    /// measuring its cost (`tests/exact.rs`); frames never need it.
    /// Each distinct pyramid once (materials share them by source).
    pub fn record_pyramid_rebuilds(&self, cmd: &mut cobble_vk::CommandBuffer) {
        let mut done: Vec<*const texture::MaxMip> = Vec::new();
        for m in &self.materials {
            let t = &m.textures;
            if done.contains(&Arc::as_ptr(&t.maxmip)) {
                continue;
            }
            done.push(Arc::as_ptr(&t.maxmip));
            t.maxmip
                .record(cmd, &self.maxmip, &t.height, &t.sampler, &m.params);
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
        self.light_layout
    }

    /// Shadow-map tiles in use and the texels of one tile's side.
    pub fn shadow_tiles(&self) -> (u32, u32) {
        (self.atlas.tiles, self.atlas.tile)
    }

    /// The shadow-map atlas (tests and debugging: read it back with
    /// `cobble_vk::transfer::read_image` once a frame has completed).
    pub fn shadow_atlas(&self) -> &Image {
        &self.atlas.image
    }

    /// World bounds of every object as posed now.
    pub(crate) fn bounds(&self) -> crate::shadows::Bounds {
        let mut min = glam::Vec3::splat(f32::INFINITY);
        let mut max = glam::Vec3::splat(f32::NEG_INFINITY);
        for o in &self.objects {
            for c in &o.chunks {
                for i in 0..8 {
                    let p = glam::Vec3::new(
                        if i & 1 == 0 { c.min.x } else { c.max.x },
                        if i & 2 == 0 { c.min.y } else { c.max.y },
                        if i & 4 == 0 { c.min.z } else { c.max.z },
                    );
                    let w = o.transform.transform_point3(p);
                    min = min.min(w);
                    max = max.max(w);
                }
            }
        }
        if !min.is_finite() || !max.is_finite() {
            return crate::shadows::Bounds {
                min: glam::Vec3::ZERO,
                max: glam::Vec3::ZERO,
            };
        }
        crate::shadows::Bounds { min, max }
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
