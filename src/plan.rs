//! Frame planning: everything one frame draws, decided on the CPU before
//! a command is recorded — the light block and the shadow-map tiles, every
//! object's uniforms, the draw-level LOD class of every chunk in the
//! colour pass and in every tile, the pass's instanced draws
//! ([`crate::batch`]) and the frame's counts.
//!
//! Invariants:
//! - [`plan_frame`] is pure: it reads only the CPU side of a prepared
//!   scene ([`SceneLayout`]) and the frame's inputs and makes no Vulkan
//!   call, so it is unit-tested without a device;
//! - a [`FramePlan`] is reused frame after frame (one per frame slot):
//!   planning clears and refills its vectors, so once they have grown to
//!   the scene's size a frame allocates nothing;
//! - an object's chunks are classified as a whole first (its box, the
//!   union of its chunks' boxes with their smallest density: a lower
//!   bound of every chunk's bound), one by one only where the whole does
//!   not decide (it straddles the band or the view);
//! - the recorder ([`crate::renderer`]) turns a plan into commands and
//!   decides nothing itself.

use cobble_scene::{MaterialParams, ShadowSettings};
use glam::{Mat4, Vec3};

use crate::batch::{Batcher, Pipe, Run, PIPES};
use crate::camera::{Eye, ViewCamera};
use crate::chunks::{
    ortho_lod_lower_bound, outside_clip_xy, world_box, Chunk, LodCamera, MeshLevel, Placement,
};
use crate::chunks::{SmallMesh, NO_TRIANGLES};
use crate::coverage::SampleGrid;
use crate::gpu::{MaterialUniforms, PassConstants};
use crate::lights::{light_data, LightLayout, LightUniforms};
use crate::options::{Method, Shading, TestSwitches};
use crate::pipelines::{Features, PipelineKey, TargetFormats};
use crate::shadows::{AtlasLayout, Bounds, TileView};

/// What a frame is seen from and lit by, and when.
#[derive(Clone, Debug)]
pub struct View {
    /// The camera the frame is seen through: the scene's (at the frame's
    /// time, made for the viewport's aspect) or the host's matrices
    /// ([`crate::CameraMatrices`], docs/engine-integration.md).
    pub camera: ViewCamera,
    /// Every light shading the frame, in scene order: the count and kinds
    /// the scene was prepared with ([`crate::lights::LightLayout`]), their
    /// directions, positions, colours and intensities free.
    pub lights: Vec<cobble_scene::Light>,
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
    pub fn of(scene: &cobble_scene::Scene) -> View {
        View::at(scene, 0.0)
    }

    /// The scene's camera and lights at time `t` (seconds).
    pub fn at(scene: &cobble_scene::Scene, t: f32) -> View {
        View {
            camera: ViewCamera::Scene(scene.camera_at(t)),
            lights: scene.lights_at(t),
            ambient: scene.ambient,
            exposure: scene.exposure,
            time: t,
        }
    }
}

/// What the last recorded frame drew ([`crate::PreparedScene::last_frame_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Chunks of every object (see docs/material.md, "Draw-level LOD").
    pub chunks: u32,
    /// Of those, chunks the colour pass treats as bump: all of them for the
    /// `bump` method, else those the draw-level LOD proved beyond the band
    /// (drawn with the bump pipeline) or proved to cover no pixel.
    pub bump_chunks: u32,
    /// Of those, chunks the draw-level LOD proved to cover no pixel (outside
    /// the view frustum), which the colour pass does not draw; 0 with the
    /// switch off or the `bump` method.
    pub outside_chunks: u32,
    /// Chunks the colour pass skips (culling on, any method) because
    /// their box, not proved outside the view, is proved to cover no pixel
    /// centre (`src/coverage.rs`): drawing them could produce no fragment.
    pub empty_chunks: u32,
    /// (chunk, shadow-map tile) pairs the caster pass draws: every chunk in
    /// every tile.
    pub caster_draws: u32,
    /// Of those, pairs not drawn: the chunk's box lies outside the tile's
    /// view.
    pub culled_casters: u32,
    /// Of those not drawn, pairs whose box is inside the tile's view
    /// but proved to cover no texel centre of the tile (`coverage`).
    pub empty_casters: u32,
    /// Of those drawn, pairs drawn with the flat caster (the chunk proved
    /// beyond the LOD band in an orthographic tile).
    pub flat_casters: u32,
    /// Draw calls of the colour pass (each draws every object of one
    /// batch: same mesh, material, pipeline, winding and index range).
    pub draws: u32,
    /// Draw calls of the shadow-map pass, every tile together.
    pub caster_calls: u32,
    /// Objects the colour pass draws with a coarser level of their mesh
    /// (its error under half a pixel; docs/material.md, "Mesh levels").
    pub coarse_objects: u32,
    /// (object, tile) pairs drawn with a coarser level (its error under
    /// half a tile texel).
    pub coarse_casters: u32,
}

/// The CPU side of one prepared object.
pub(crate) struct ObjectLayout {
    /// Contiguous ranges of the (reordered) index buffer, for the
    /// draw-level LOD; one covering everything for a small mesh. Shared
    /// by every object drawing the same mesh.
    pub chunks: std::sync::Arc<[Chunk]>,
    /// The union of the chunks' boxes with their smallest density: a
    /// bound no larger than any chunk's (for classifying the whole first).
    pub bound: Chunk,
    /// Index of its mesh among the prepared scene's distinct meshes.
    pub mesh: usize,
    /// The mesh's coarser levels, finest first (shared like `chunks`).
    pub levels: std::sync::Arc<[MeshLevel]>,
    /// Index into [`SceneLayout::materials`].
    pub material: usize,
    /// Object to world, as posed now.
    pub transform: Mat4,
    /// Upper corner of the UV domain (the lower is 0).
    pub uv_max: f32,
    /// Index of the object in the scene + 1 (the `object` AOV).
    pub id: f32,
    /// Index of the object in the scene.
    pub scene_index: usize,
    /// A skinned object's skeleton and pose (then `transform` is not
    /// applied: the joints place its vertices in the world).
    pub skin: Option<ObjectSkin>,
    /// The world box of its chunks (least and greatest corner) under the
    /// transform it was computed for ([`ObjectLayout::place`] keeps it;
    /// a transform set otherwise makes [`SceneLayout::bounds`] compute it
    /// afresh).
    pub world: (Mat4, Vec3, Vec3),
}

impl ObjectLayout {
    /// Sets its transform, and its world box if the transform changed.
    pub fn place(&mut self, transform: Mat4) {
        if transform != self.world.0 {
            let (lo, hi) = world_box(&self.chunks, &transform);
            self.world = (transform, lo, hi);
        }
        self.transform = transform;
    }

    /// Its world box as [`SceneLayout::bounds`] takes it.
    fn world_box(&self) -> (Vec3, Vec3) {
        if self.world.0 == self.transform {
            (self.world.1, self.world.2)
        } else {
            world_box(&self.chunks, &self.transform)
        }
    }
}

/// What planning reads of a skinned object.
pub(crate) struct ObjectSkin {
    /// The skeleton.
    pub skin: std::sync::Arc<cobble_scene::skin::Skin>,
    /// The time it is posed at ([`crate::PreparedScene::pose`]).
    pub time: f32,
    /// Per joint, the rest box of the vertices it influences
    /// (`cobble_scene::skin::joint_boxes`).
    pub boxes: std::sync::Arc<[Option<(Vec3, Vec3)>]>,
    /// Per morph target, the largest displacement per axis
    /// (`cobble_scene::skin::Morph::extents`); empty without targets.
    pub extents: std::sync::Arc<[Vec3]>,
}

impl ObjectSkin {
    /// Matrices of the joints buffer the object takes: its joints', then
    /// its morph weights, 16 per matrix.
    pub fn matrices(&self) -> usize {
        self.skin.joints.len() + self.extents.len().div_ceil(16)
    }
}

/// The CPU side of one prepared material.
pub(crate) struct MaterialLayout {
    /// The material's name in the scene.
    pub name: String,
    /// Its current parameters.
    pub params: MaterialParams,
    /// The features selecting its pipelines.
    pub features: Features,
    /// Height map size in texels.
    pub tex_size: [f32; 2],
    /// The colour maps' own mappings of the texture coordinates.
    pub uv_maps: cobble_scene::UvMaps,
    /// The debug label of its draws (made once).
    pub label: String,
}

/// The CPU side of a prepared scene: what planning reads.
pub(crate) struct SceneLayout {
    /// Objects with triangles, in scene order.
    pub objects: Vec<ObjectLayout>,
    /// Materials, in scene order.
    pub materials: Vec<MaterialLayout>,
    /// The lights as the pipelines are specialised for them.
    pub light_layout: LightLayout,
    /// The shadow-map atlas's tiles.
    pub atlas: AtlasLayout,
    /// The scene's shadow-map settings.
    pub shadow_settings: ShadowSettings,
    /// Switches that turn a planning optimisation off, for the tests that
    /// prove it changes nothing (`PreparedScene::set_test_switches` with
    /// the `testing` feature); always the default otherwise.
    pub test: TestSwitches,
}

impl SceneLayout {
    /// World bounds of every object as posed now (zero when there is
    /// none); `posed[i]` is object `i`'s world box when it is skinned.
    pub fn bounds(&self, posed: &[Option<Chunk>]) -> Bounds {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        let mut finite = true;
        for (i, o) in self.objects.iter().enumerate() {
            let (lo, hi) = match posed.get(i) {
                Some(Some(b)) => (b.min, b.max),
                _ => o.world_box(),
            };
            // A box with no chunk is (∞, −∞): it adds nothing.
            finite &= !lo.is_nan() && !hi.is_nan();
            min = min.min(lo);
            max = max.max(hi);
        }
        if !finite || !min.is_finite() || !max.is_finite() {
            return Bounds {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
            };
        }
        Bounds { min, max }
    }
}

/// One object's part of a frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ObjectPlan {
    /// Whether its transform mirrors (reversing every triangle's winding).
    pub mirrored: bool,
    /// Its transform, inverse and stretch.
    pub placed: Placement,
}

/// Everything one frame draws (see the module header).
pub(crate) struct FramePlan {
    /// World to clip of the camera.
    pub view_proj: Mat4,
    /// The colour pass's push constants.
    pub camera_pass: PassConstants,
    /// The frame's light block.
    pub lights: Box<LightUniforms>,
    /// The shadow-map tiles' views, in atlas order (empty without maps).
    pub tiles: Vec<TileView>,
    /// Per object, in [`SceneLayout::objects`] order.
    pub objects: Vec<ObjectPlan>,
    /// Per object (same order): its element of the `objects` buffer.
    pub uniforms: Vec<MaterialUniforms>,
    /// Per object (same order): a skinned object's world box as posed
    /// (one chunk covering all its indices, density 0: never proved
    /// beyond the LOD band); `None` for a rigid object.
    pub posed: Vec<Option<Chunk>>,
    /// The frame's joint matrices, column-major (the `joints` buffer).
    pub joints: Vec<[f32; 16]>,
    /// Per skinned object: its index, its first matrix in `joints` and
    /// the first holding its morph weights.
    pub skins: Vec<(u32, u32, u32)>,
    /// Scratch: the morph weights of one object.
    pub weights: Vec<f32>,
    /// Per material, its pipelines (indexed by `Pipe as usize`).
    pub pipelines: Vec<[PipelineKey; PIPES]>,
    /// The draws of the colour pass (pass 0) and of each tile (pass
    /// 1 + tile), and their instance list.
    pub batch: Batcher,
    /// Per chunk of every object (see [`ObjectPlan::first_chunk`]):
    /// whether the colour pass draws it with the bump pipeline.
    pub chunk_bump: Vec<bool>,
    /// Per chunk of every object (as `chunk_bump`): whether the colour
    /// pass skips it, the draw-level LOD having proved it covers no pixel
    /// (outside the view frustum).
    pub chunk_culled: Vec<bool>,
    /// Per tile, per chunk of every object (tile-major): whether the tile
    /// draws it with the flat caster.
    pub caster_flat: Vec<bool>,
    /// Per tile, per chunk (as `caster_flat`): whether the tile skips it
    /// (its box is outside the tile's view).
    pub caster_culled: Vec<bool>,
    /// What the frame draws.
    pub stats: FrameStats,
    /// Pixels the device's rasterizer may move a vertex by when it snaps
    /// it to its sub-pixel grid ([`crate::coverage::snap_px`]; set with
    /// the frame slot, Vulkan's least grid by default).
    pub snap_px: f32,
}

impl Default for FramePlan {
    fn default() -> Self {
        FramePlan {
            view_proj: Mat4::IDENTITY,
            camera_pass: PassConstants::default(),
            lights: Box::default(),
            tiles: Vec::new(),
            objects: Vec::new(),
            uniforms: Vec::new(),
            posed: Vec::new(),
            joints: Vec::new(),
            skins: Vec::new(),
            weights: Vec::new(),
            pipelines: Vec::new(),
            batch: Batcher::default(),
            chunk_bump: Vec::new(),
            chunk_culled: Vec::new(),
            caster_flat: Vec::new(),
            caster_culled: Vec::new(),
            stats: FrameStats::default(),
            snap_px: crate::coverage::snap_px(crate::coverage::MIN_SUB_PIXEL_BITS),
        }
    }
}

/// The colour-pass pipeline key of a material with `features` drawn with
/// `method`.
pub(crate) fn color_key(
    method: Method,
    features: Features,
    shading: &Shading,
    formats: TargetFormats,
    lights: LightLayout,
) -> PipelineKey {
    PipelineKey::new(method, features, shading.debug_view, formats, lights)
}

/// The uniform block of object `o` (material `m`) drawn with `model` for
/// one frame.
fn uniforms(
    view: &View,
    shading: &Shading,
    (o, model): (&ObjectLayout, Mat4),
    m: &MaterialLayout,
) -> MaterialUniforms {
    let p = &m.params;
    let (qf, qoff) = shading.quality.scaling();
    let (n_min, n_max) = match shading.samples {
        Some(q) => shading.method.samples_for(q),
        None => {
            let n_min = (p.n_min as f32 * qf).clamp(1.0, 256.0);
            (n_min, (p.n_max as f32 * qf).clamp(n_min, 256.0))
        }
    };
    MaterialUniforms {
        ambient: view.ambient,
        depth_scale: p.depth_scale,
        n_min,
        n_max,
        lod_threshold: p.lod_threshold + qoff,
        lod_band: p.lod_band,
        shadow_softening: p.shadow_softening,
        tex_size: m.tex_size,
        uv_min: [0.0, 0.0],
        uv_max: [o.uv_max, o.uv_max],
        specular: p.specular,
        specular_power: p.specular_power,
        metallic: p.metallic,
        alpha_cutoff: p.alpha_cutoff.unwrap_or(0.0),
        roughness: p.roughness,
        object_id: o.id,
        emissive: [
            p.emissive[0],
            p.emissive[1],
            p.emissive[2],
            p.occlusion_strength,
        ],
        albedo_uv: linear(m.uv_maps.albedo),
        surface_uv: linear(m.uv_maps.surface),
        emissive_uv: linear(m.uv_maps.emissive),
        uv_offsets: {
            let [a, b] = offset(m.uv_maps.albedo);
            let [c, d] = offset(m.uv_maps.surface);
            [a, b, c, d]
        },
        emissive_uv_offset: {
            let [e, f] = offset(m.uv_maps.emissive);
            [e, f, 0.0, 0.0]
        },
        normal_uv: linear(m.uv_maps.normal),
        normal_uv_offset: {
            let [e, f] = offset(m.uv_maps.normal);
            [e, f, 0.0, 0.0]
        },
        normal_frame: normal_frame(m.uv_maps.normal),
        ..MaterialUniforms::mats(model)
    }
}

/// The linear part of a colour map's mapping (identity without one).
fn linear(map: Option<cobble_scene::UvAffine>) -> [f32; 4] {
    map.map_or([1.0, 0.0, 0.0, 1.0], |[a, b, c, d, _, _]| [a, b, c, d])
}

/// The normal map's texture axes in the height map's tangent frame: the
/// unit columns of the inverse of its mapping's linear part L (the map's
/// u axis is `∂P/∂uv · L⁻¹ e₁`), identity without one (or a singular L).
fn normal_frame(map: Option<cobble_scene::UvAffine>) -> [f32; 4] {
    let Some([a, b, c, d, _, _]) = map else {
        return [1.0, 0.0, 0.0, 1.0];
    };
    let det = a * d - b * c;
    // L⁻¹ = [d −b; −c a] / det, columns (d, −c) / det and (−b, a) / det.
    let unit = |x: f32, y: f32| {
        let l = (x * x + y * y).sqrt();
        (l > 0.0 && l.is_finite()).then(|| [x / l, y / l])
    };
    match (det != 0.0, unit(d / det, -c / det), unit(-b / det, a / det)) {
        (true, Some([p, q]), Some([r, s])) => [p, q, r, s],
        _ => [1.0, 0.0, 0.0, 1.0],
    }
}

/// The offset of a colour map's mapping (zero without one).
fn offset(map: Option<cobble_scene::UvAffine>) -> [f32; 2] {
    map.map_or([0.0; 2], |[.., e, f]| [e, f])
}

/// The joint matrices of every skinned object at its time into
/// `plan.joints`, with `plan.skins` and each object's posed world box in
/// `plan.posed`: the union of every joint's matrix applied to the box of
/// the vertices it influences, which holds every posed vertex (a convex
/// combination of those; `cobble_scene::skin`).
fn plan_skins(scene: &SceneLayout, plan: &mut FramePlan) {
    plan.posed.clear();
    plan.joints.clear();
    plan.skins.clear();
    for (i, o) in scene.objects.iter().enumerate() {
        let Some(s) = &o.skin else {
            plan.posed.push(None);
            continue;
        };
        let base = plan.joints.len();
        let weight_base = base + s.skin.joints.len();
        plan.skins.push((i as u32, base as u32, weight_base as u32));
        // A morphed vertex moves at most Σ |wₖ| extentₖ from rest.
        let mut reach = Vec3::ZERO;
        plan.weights.clear();
        if let Some(m) = &s.skin.morph {
            m.at(s.time, &mut plan.weights);
            for (w, e) in plan.weights.iter().zip(s.extents.iter()) {
                reach += *e * w.abs();
            }
        }
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for (j, b) in s.skin.joints.iter().zip(s.boxes.iter()) {
            let m = j.motion.transform_at(s.time) * j.inverse_bind;
            plan.joints.push(m.to_cols_array());
            if let Some((lo, hi)) = b {
                let corners = crate::shadows::Bounds {
                    min: *lo - reach,
                    max: *hi + reach,
                }
                .corners();
                for c in corners {
                    let w = m.transform_point3(c);
                    min = min.min(w);
                    max = max.max(w);
                }
            }
        }
        for w in plan.weights.chunks(16) {
            let mut m = [0.0f32; 16];
            m[..w.len()].copy_from_slice(w);
            plan.joints.push(m);
        }
        let whole = crate::chunks::union(&o.chunks);
        plan.posed.push(Some(Chunk {
            min,
            max,
            density: 0.0,
            ..whole
        }));
    }
}

/// The mip level where a material's LOD band ends under `shading`'s
/// quality (the shader's `lod_threshold + lod_band`): a chunk proved at or
/// beyond it is drawn flat (bump) by the draw-level LOD.
fn band_end(p: &MaterialParams, shading: &Shading) -> f32 {
    let (_, qoff) = shading.quality.scaling();
    p.lod_threshold + qoff + p.lod_band
}

/// Fills `block` with the frame's lights and camera and `tiles` with the
/// shadow-map tiles' views.
fn plan_lights(
    scene: &SceneLayout,
    view: &View,
    eye: &Eye,
    posed: &[Option<Chunk>],
    block: &mut LightUniforms,
    tiles: &mut Vec<TileView>,
) {
    *block = LightUniforms::default();
    for (i, l) in view.lights.iter().enumerate() {
        block.light[i] = light_data(l);
    }
    block.camera = eye.position.extend(view.exposure).to_array();
    block.forward = eye.forward.extend(0.0).to_array();
    tiles.clear();
    if scene.atlas.tiles > 0 {
        crate::shadows::plan(
            &scene.atlas,
            &view.lights,
            eye,
            &scene.shadow_settings,
            &scene.bounds(posed),
            block,
            tiles,
        );
    }
}

/// Plans one frame of `scene` seen by `view`, shaded by `shading`, into
/// targets of `formats` and `size` (pixels): fills `plan` (see the module
/// header). The light layout must have been checked against the view;
/// a camera that cannot be drawn is an error naming `view.camera`
/// ([`Eye::new`]) and leaves `plan` as it was.
pub(crate) fn plan_frame(
    scene: &SceneLayout,
    view: &View,
    shading: &Shading,
    formats: TargetFormats,
    size: (u32, u32),
    plan: &mut FramePlan,
) -> crate::error::Result<()> {
    let (w, h) = size;
    let eye = Eye::new(&view.camera, w as f32 / h as f32, formats.depth_convention)?;
    plan.view_proj = eye.view_proj;
    plan.camera_pass = eye.pass_constants();
    plan_skins(scene, plan);
    plan_lights(
        scene,
        view,
        &eye,
        &plan.posed,
        &mut plan.lights,
        &mut plan.tiles,
    );
    let lod_camera = LodCamera::new(&eye, w, h);
    let lod_on = shading.draw_lod && shading.method != Method::Bump;
    plan.objects.clear();
    plan.uniforms.clear();
    plan.chunk_bump.clear();
    plan.chunk_culled.clear();
    plan.batch.clear();
    let chunk_total = scene.objects.iter().map(|o| o.chunks.len()).sum();
    plan.batch
        .reserve(chunk_total, 1 + scene.atlas.tiles as usize);
    plan_pipelines(scene, shading, formats, plan);
    let mut stats = FrameStats::default();
    let pass = ColorPass {
        view,
        shading,
        lod_camera: &lod_camera,
        lod_on,
        size,
    };
    for (i, o) in scene.objects.iter().enumerate() {
        plan_object(scene, &pass, (i, o), plan, &mut stats);
    }
    plan.batch.finish_pass();
    stats.draws = plan.batch.pass(0).len() as u32;
    plan.stats = stats;
    plan_casters(scene, shading, plan);
    Ok(())
}

/// The pipelines of every material this frame: colour with the method and
/// with bump, the method's caster and the flat one.
fn plan_pipelines(
    scene: &SceneLayout,
    shading: &Shading,
    formats: TargetFormats,
    plan: &mut FramePlan,
) {
    plan.pipelines.clear();
    for m in &scene.materials {
        let key = |method| color_key(method, m.features, shading, formats, scene.light_layout);
        plan.pipelines.push([
            key(shading.method),
            key(Method::Bump),
            PipelineKey::caster(shading.method, m.features),
            PipelineKey::caster(Method::Bump, m.features),
        ]);
    }
}

/// What the colour pass's planning of each object reads.
struct ColorPass<'a> {
    view: &'a View,
    shading: &'a Shading,
    lod_camera: &'a LodCamera,
    lod_on: bool,
    size: (u32, u32),
}

/// Plans object `i` (`o`) in the colour pass: its uniforms, its placement,
/// its mesh level and the class of each chunk (method or bump, culled),
/// counted in `stats`.
fn plan_object(
    scene: &SceneLayout,
    pass_of: &ColorPass,
    (i, o): (usize, &ObjectLayout),
    plan: &mut FramePlan,
    stats: &mut FrameStats,
) {
    let ColorPass {
        view,
        shading,
        lod_camera,
        lod_on,
        size,
    } = *pass_of;
    let m = &scene.materials[o.material];
    // A skinned object is drawn in world space, judged by its posed box.
    let posed = plan.posed[i];
    let transform = if posed.is_some() {
        Mat4::IDENTITY
    } else {
        o.transform
    };
    plan.uniforms
        .push(uniforms(view, shading, (o, transform), m));
    let mirrored = glam::Mat3::from_mat4(transform).determinant() < 0.0;
    let placed = Placement::new(transform);
    plan.objects.push(ObjectPlan { mirrored, placed });
    // Draw-level LOD: a chunk whose every pixel is proved at or
    // beyond the band's end is drawn with the bump pipeline, which
    // computes what the method computes there (docs/material.md).
    let band_end = band_end(&m.params, shading);
    let level = scene
        .test
        .mesh_lod
        .then(|| {
            let px = lod_camera.pixels_per_unit(&o.bound, &o.transform);
            coarsest(&o.levels, placed.stretch * px)
        })
        .flatten();
    // The whole mesh first: beyond the band (or outside the view) as
    // a whole, so is every chunk (a level is one chunk of its own).
    let whole = (lod_on && level.is_none() && o.chunks.len() > 1)
        .then(|| lod_camera.lod_lower_bound(&o.bound, &placed))
        .filter(|lod| *lod >= band_end);
    let lod_class = |c: &Chunk| match (lod_on, whole) {
        // Density 0: never beyond the band; outside when its box is.
        _ if posed.is_some() => (false, outside_clip_xy(c, &plan.view_proj)),
        (false, _) => (false, false),
        (true, Some(lod)) => (true, lod == f32::INFINITY),
        (true, None) => {
            let lod = lod_camera.lod_lower_bound(c, &placed);
            (lod >= band_end, lod == f32::INFINITY)
        }
    };
    // Culling also skips what is proved to cover no pixel centre.
    let grid = scene
        .test
        .cull
        .then(|| SampleGrid::new(&plan.view_proj, &transform, size, plan.snap_px));
    let whole_empty =
        level.is_none() && o.chunks.len() > 1 && grid.is_some_and(|g| g.covers_no_sample(&o.bound));
    let class = |c: &Chunk, triangles: &SmallMesh| {
        let (alt, outside) = lod_class(c);
        let empty = || whole_empty || grid.is_some_and(|g| g.covers_no_sample_of(c, triangles));
        (alt, Cover::of(outside, empty))
    };
    let pass = ObjectPass::new(
        i,
        o,
        level,
        posed,
        mirrored,
        [Pipe::Color, Pipe::Bump],
        &scene.test,
    );
    let n = pass.push(
        &mut plan.batch,
        &mut plan.chunk_bump,
        &mut plan.chunk_culled,
        class,
    );
    stats.chunks += o.chunks.len() as u32;
    stats.outside_chunks += n.outside;
    stats.empty_chunks += n.empty;
    stats.bump_chunks += if shading.method == Method::Bump {
        o.chunks.len() as u32
    } else {
        n.alt
    };
    stats.coarse_objects += pass.level.is_some() as u32;
}

/// Largest error, in pixels (or shadow-map texels), of a coarser mesh
/// level drawn instead of the mesh (docs/material.md, "Mesh levels").
pub(crate) const LEVEL_ERROR_PX: f32 = 0.5;

/// The coarsest of `levels` whose error, at `px_per_unit` pixels per
/// object unit, is at most [`LEVEL_ERROR_PX`]; `None`: the mesh itself.
fn coarsest(levels: &[MeshLevel], px_per_unit: f32) -> Option<&MeshLevel> {
    levels
        .iter()
        .rev()
        .find(|l| l.error * px_per_unit <= LEVEL_ERROR_PX)
}

/// One object's part of one pass (the colour pass or a tile).
struct ObjectPass<'a> {
    /// Its index (its element of the objects buffer).
    object: u32,
    layout: &'a ObjectLayout,
    /// The coarser level it draws instead of its mesh, if any.
    level: Option<&'a MeshLevel>,
    /// Material, mesh and winding of its runs.
    template: Run,
    /// The pass's pipelines: the method's and the alternative (bump,
    /// flat caster).
    pipes: [Pipe; 2],
    /// Whether chunks outside the pass's view are skipped.
    cull: bool,
    /// Whether a small level is tested triangle by triangle for the
    /// samples it covers.
    triangles: bool,
    /// A skinned object's posed box: what every chunk of it is judged
    /// by (its triangles are not where its mesh has them).
    posed: Option<Chunk>,
}

/// What a chunk is proved to cover in a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cover {
    /// Nothing proved: it is drawn.
    Seen,
    /// Outside the pass's view.
    Outside,
    /// Inside the view, but no pixel (or texel) centre of it.
    NoSample,
}

impl Cover {
    /// Outside first; else no sample (`empty`, asked only then); else
    /// seen.
    fn of(outside: bool, empty: impl FnOnce() -> bool) -> Cover {
        if outside {
            Cover::Outside
        } else if empty() {
            Cover::NoSample
        } else {
            Cover::Seen
        }
    }
}

/// What [`ObjectPass::push`] classified, counted per chunk of the mesh.
struct PassCounts {
    /// Chunks of the alternative pipeline.
    alt: u32,
    /// Of those, drawn (not culled).
    alt_drawn: u32,
    /// Chunks proved outside the pass's view.
    outside: u32,
    /// Chunks proved to cover no sample (inside the view).
    empty: u32,
    /// Chunks skipped (outside or covering no sample, with culling on).
    culled: u32,
}

impl PassCounts {
    /// Counts `times` chunks of class (`alt`, `cover`); returns whether
    /// they are skipped (culling on and not seen).
    fn tally(&mut self, alt: bool, cover: Cover, cull: bool, times: u32) -> bool {
        let skip = cover != Cover::Seen && cull;
        self.alt += alt as u32 * times;
        self.alt_drawn += (alt && !skip) as u32 * times;
        self.outside += (cover == Cover::Outside) as u32 * times;
        self.empty += (cover == Cover::NoSample) as u32 * times;
        self.culled += skip as u32 * times;
        skip
    }
}

impl<'a> ObjectPass<'a> {
    /// Object `i` (`o`) drawn with `level` (or its mesh), judged by its
    /// `posed` box when it is skinned, its runs with `pipes` and culled as
    /// the `test` switches say.
    fn new(
        i: usize,
        o: &'a ObjectLayout,
        level: Option<&'a MeshLevel>,
        posed: Option<Chunk>,
        mirrored: bool,
        pipes: [Pipe; 2],
        test: &TestSwitches,
    ) -> Self {
        ObjectPass {
            object: i as u32,
            layout: o,
            level,
            template: run_of(o, mirrored),
            pipes,
            cull: test.cull,
            triangles: test.cull_triangles,
            posed,
        }
    }

    /// The triangles of `level` to test for samples (none when that is
    /// switched off).
    fn triangles_of(&self, level: &'a MeshLevel) -> &'a SmallMesh {
        if self.triangles {
            &level.triangles
        } else {
            &NO_TRIANGLES
        }
    }

    /// Classifies the object's chunks with `class` (→ alternative
    /// pipeline, what it covers) — with a coarser level, the level's one
    /// chunk for all of them — pushes each chunk's classes to `alt` and
    /// `culled`, and the runs it draws to `batch`.
    fn push(
        &self,
        batch: &mut Batcher,
        alt: &mut Vec<bool>,
        culled: &mut Vec<bool>,
        class: impl Fn(&Chunk, &SmallMesh) -> (bool, Cover),
    ) -> PassCounts {
        let class = |c: &Chunk, triangles: &SmallMesh| match &self.posed {
            Some(p) => class(p, &NO_TRIANGLES),
            None => class(c, triangles),
        };
        let chunks = &self.layout.chunks;
        let first = alt.len();
        // A level is tested triangle by triangle where it is small.
        let level = self
            .level
            .map(|l| (&l.chunk, class(&l.chunk, self.triangles_of(l))));
        let mut n = PassCounts {
            alt: 0,
            alt_drawn: 0,
            outside: 0,
            empty: 0,
            culled: 0,
        };
        let pipe = |a: bool, skip: bool| (!skip).then_some(self.pipes[a as usize]);
        match level {
            // One class for every chunk.
            Some((c, (a, cover))) => {
                let skip = n.tally(a, cover, self.cull, chunks.len() as u32);
                alt.resize(first + chunks.len(), a);
                culled.resize(first + chunks.len(), skip);
                batch.push_chunks(
                    self.object,
                    self.template,
                    std::iter::once((c.first, c.count)),
                    |_| pipe(a, skip),
                )
            }
            None => {
                for c in chunks.iter() {
                    let (a, cover) = class(c, &NO_TRIANGLES);
                    alt.push(a);
                    culled.push(n.tally(a, cover, self.cull, 1));
                }
                let (a, skip) = (&alt[first..], &culled[first..]);
                batch.push_chunks(
                    self.object,
                    self.template,
                    chunks.iter().map(|c| (c.first, c.count)),
                    |k| pipe(a[k], skip[k]),
                )
            }
        }
        n
    }
}

/// The run template of object `o` (pipeline and indices to be set).
fn run_of(o: &ObjectLayout, mirrored: bool) -> Run {
    Run {
        pipe: Pipe::Color,
        material: o.material as u32,
        mesh: o.mesh as u32,
        mirrored,
        first: 0,
        count: 0,
    }
}

/// The caster class of every chunk in every tile: in an orthographic
/// tile a chunk proved beyond the band casts its flat polygon, which is
/// what the ray cast writes there.
fn plan_casters(scene: &SceneLayout, shading: &Shading, plan: &mut FramePlan) {
    let side = scene.atlas.tile;
    plan.caster_flat.clear();
    plan.caster_culled.clear();
    for tv in &plan.tiles {
        for (i, o) in scene.objects.iter().enumerate() {
            let band_end = band_end(&scene.materials[o.material].params, shading);
            let ObjectPlan { mirrored, placed } = &plan.objects[i];
            let (mirrored, placed) = (*mirrored, *placed);
            // A skinned object: world space, judged by its posed box.
            let posed = plan.posed[i];
            let to_clip = tv.view_proj * placed.transform;
            let flat_lod = |c: &Chunk| {
                scene.test.caster_lod
                    && !tv.perspective
                    && ortho_lod_lower_bound(c, &placed, tv.texel) >= band_end
            };
            // A coarser level where its error is under a texel of an
            // orthographic tile: one chunk.
            let level = (scene.test.mesh_lod && !tv.perspective)
                .then(|| coarsest(&o.levels, placed.stretch / tv.texel))
                .flatten();
            // The whole mesh first (its box contains every chunk's, its
            // density is their smallest; a level is one chunk of its own).
            let split = level.is_none() && o.chunks.len() > 1;
            let whole_outside = split && scene.test.cull && outside_clip_xy(&o.bound, &to_clip);
            let whole_flat = split && flat_lod(&o.bound);
            let grid = scene.test.cull.then(|| {
                SampleGrid::new(&tv.view_proj, &placed.transform, (side, side), plan.snap_px)
            });
            let whole_empty = split && grid.is_some_and(|g| g.covers_no_sample(&o.bound));
            let class = |c: &Chunk, triangles: &SmallMesh| {
                let outside = whole_outside || (scene.test.cull && outside_clip_xy(c, &to_clip));
                let empty =
                    || whole_empty || grid.is_some_and(|g| g.covers_no_sample_of(c, triangles));
                (whole_flat || flat_lod(c), Cover::of(outside, empty))
            };
            let pipes = [Pipe::Caster, Pipe::FlatCaster];
            let pass = ObjectPass::new(i, o, level, posed, mirrored, pipes, &scene.test);
            let (flat, culled) = (&mut plan.caster_flat, &mut plan.caster_culled);
            let n = pass.push(&mut plan.batch, flat, culled, class);
            let stats = &mut plan.stats;
            stats.caster_draws += o.chunks.len() as u32;
            stats.culled_casters += n.culled;
            stats.empty_casters += n.empty;
            stats.flat_casters += n.alt_drawn;
            stats.coarse_casters += level.is_some() as u32;
        }
        plan.batch.finish_pass();
    }
    plan.stats.caster_calls = (plan.batch.draws().len() - plan.batch.pass(0).len()) as u32;
}

#[cfg(test)]
mod tests;
