//! `cobble-c`: the C API of cobble's embedding flow (docs/engine-integration.md,
//! "From C"). A C or C++ engine lends its Vulkan instance, device and
//! queue by raw handle, loads (or builds) a scene, prepares it for its
//! attachments' formats and depth convention, records cobble's draws into
//! its own command buffer each frame with its own view and projection
//! matrices, changes the scene between frames, and destroys what it made.
//! The header `include/cobble.h` is generated from this file by cbindgen
//! (`build.rs`).
//!
//! Invariants of the boundary:
//! - no panic crosses it: every entry point runs under `catch_unwind` and
//!   returns [`CobbleStatus::Panic`] with the message;
//! - every failure is a status code (the error's kind) plus a message kept
//!   per thread until the next call ([`cobble_last_error`]);
//! - a null pointer where an object is required is
//!   [`CobbleStatus::NullArgument`], never a dereference;
//! - Vulkan handles cross as `void*` (dispatchable) and `uint64_t`
//!   (non-dispatchable), so the header needs no Vulkan header; the engine's
//!   handles are never destroyed by cobble.

use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::Arc;

use ash::vk::{self, Handle};
use cobble::scene::{
    HeightData, HeightMap, Material, MaterialParams, Mesh, Object, Rgba8Image, Vertex,
};
use cobble::vk::{Access, CommandBuffer, Device, Image, Instance};
use cobble::{
    CameraMatrices, Contents, DepthConvention, ErrorKind, FrameInput, ObjectId, PreparedScene,
    RenderError, RenderOptions, Renderer, Shading, TargetFormats, Targets, View, ViewCamera,
};
use glam::Mat4;

/// The header cbindgen generated from this file at build time (the tests
/// compare it with the committed `include/cobble.h`).
/// cbindgen:ignore
#[doc(hidden)]
pub const GENERATED_HEADER: &str = include_str!(concat!(env!("OUT_DIR"), "/cobble.h"));

/// What a call returned: 0 on success, else the kind of the failure
/// (its message from [`cobble_last_error`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CobbleStatus {
    /// Success.
    Ok = 0,
    /// Bad input: a malformed or missing scene file, a value out of range,
    /// an unknown object (the message names the file and field).
    Input = 2,
    /// The device lacks something cobble needs.
    Unsupported = 3,
    /// A Vulkan call failed (device lost, out of memory, ...).
    Device = 4,
    /// A bug in the calling code or in cobble (targets that do not fit,
    /// a frame slot out of range, ...).
    Internal = 5,
    /// cobble panicked; the call had no effect the caller can rely on.
    Panic = 6,
    /// A required pointer was null.
    NullArgument = 7,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(message: &str) {
    let c = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// A failure: its status and message.
struct Failure(CobbleStatus, String);

impl From<RenderError> for Failure {
    fn from(e: RenderError) -> Self {
        let status = match e.kind() {
            ErrorKind::Input => CobbleStatus::Input,
            ErrorKind::Unsupported => CobbleStatus::Unsupported,
            ErrorKind::Device => CobbleStatus::Device,
            ErrorKind::Internal => CobbleStatus::Internal,
        };
        Failure(status, e.to_string())
    }
}

impl From<cobble::vk::VkError> for Failure {
    fn from(e: cobble::vk::VkError) -> Self {
        RenderError::from(e).into()
    }
}

impl From<cobble::scene::SceneError> for Failure {
    fn from(e: cobble::scene::SceneError) -> Self {
        RenderError::from(e).into()
    }
}

fn null(what: &str) -> Failure {
    Failure(CobbleStatus::NullArgument, format!("{what} is null"))
}

/// Runs `f` at the boundary: its failure or panic becomes a status and
/// the thread's last error.
fn boundary(f: impl FnOnce() -> Result<(), Failure>) -> CobbleStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => {
            set_error("");
            CobbleStatus::Ok
        }
        Ok(Err(Failure(status, message))) => {
            set_error(&message);
            status
        }
        Err(panic) => {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_error(&format!("cobble panicked: {message}"));
            CobbleStatus::Panic
        }
    }
}

/// The message of the calling thread's last failed call ("" after a
/// success); valid until the thread's next cobble call.
#[no_mangle]
pub extern "C" fn cobble_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The engine's Vulkan objects cobble borrows. The instance must be
/// Vulkan 1.3 and the device must have enabled what cobble requires
/// (docs/engine-integration.md, "Requirements": dynamic rendering,
/// synchronization2, timeline semaphores, shader demote to helper
/// invocation, sampler anisotropy, `VK_KHR_push_descriptor`).
#[repr(C)]
pub struct CobbleDeviceInfo {
    /// `VkInstance`.
    pub instance: *mut c_void,
    /// `VkPhysicalDevice` of the instance.
    pub physical_device: *mut c_void,
    /// `VkDevice` created on it.
    pub device: *mut c_void,
    /// A queue family with graphics and compute.
    pub queue_family: u32,
    /// `VkQueue` of that family (cobble submits its uploads to it).
    pub queue: *mut c_void,
    /// Nonzero if the instance enabled `VK_EXT_debug_utils`: cobble names
    /// its objects, labels its commands and listens to validation too.
    pub debug_utils: u32,
    /// `VkPipelineCache` of the device that every pipeline cobble creates
    /// goes through (the engine's own, saved and destroyed by the engine
    /// after the context), or 0 for none.
    pub pipeline_cache: u64,
}

/// cobble on the engine's device: a renderer and the engine's images it
/// has wrapped (by handle).
pub struct CobbleContext {
    renderer: Renderer,
    images: HashMap<u64, Image>,
}

/// A prepared scene: what frames draw, and the view it is lit by.
pub struct CobbleScene {
    prepared: PreparedScene,
    view: View,
    shading: Shading,
    formats: TargetFormats,
}

/// The attachments a scene's pipelines are created for.
#[repr(C)]
pub struct CobbleTargets {
    /// `VkFormat` of the colour attachment (an sRGB or UNORM format gets
    /// cobble's tone map, a float format linear radiance).
    pub color_format: u32,
    /// `VkFormat` of the depth attachment; 0 for none.
    pub depth_format: u32,
    /// Nonzero: the depth attachment is reverse-Z (1 near, 0 far, test
    /// `GREATER`); zero: standard (0 near, 1 far, `LESS`).
    pub reverse_z: u32,
}

/// One frame recorded into the engine's command buffer.
#[repr(C)]
pub struct CobbleFrame {
    /// `VkCommandBuffer`, recording, outside any rendering.
    pub command_buffer: *mut c_void,
    /// `VkImage` of the colour attachment (the scene's colour format).
    pub color_image: u64,
    /// `VkImage` of the depth attachment (the scene's depth format), or 0.
    pub depth_image: u64,
    /// Size of both attachments in pixels.
    pub width: u32,
    /// Height of both attachments.
    pub height: u32,
    /// `[x, y, width, height]` the frame is drawn into; a zero width draws
    /// into the whole attachments.
    pub viewport: [u32; 4],
    /// World to view, column-major (right-handed, looking down −Z).
    pub view: [f32; 16],
    /// View to Vulkan clip space (y down), column-major, in the scene's
    /// depth convention.
    pub proj: [f32; 16],
    /// Frame slot, `0..` the scene's slots (2): slot k's previous frame
    /// must have completed.
    pub slot: u32,
    /// Nonzero: keep what the engine drew (colour must be in
    /// `COLOR_ATTACHMENT_OPTIMAL` and depth in `DEPTH_ATTACHMENT_OPTIMAL`,
    /// written at the attachment stages); zero: clear both.
    pub load: u32,
    /// The frame's time in seconds (animated and dynamic scenes).
    pub time: f32,
}

/// A vertex of a mesh given from memory (tangents are generated).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CobbleVertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Texture coordinates.
    pub uv: [f32; 2],
}

/// Wraps the engine's instance, device and queue.
///
/// # Safety
/// `info` points at valid handles of a live instance and device that
/// outlive the context (see [`CobbleDeviceInfo`]); `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn cobble_context_create(
    info: *const CobbleDeviceInfo,
    out: *mut *mut CobbleContext,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: the caller's contract: readable or null.
        let info = unsafe { info.as_ref() }.ok_or_else(|| null("info"))?;
        if out.is_null() || info.instance.is_null() || info.device.is_null() {
            return Err(null("out, info.instance or info.device"));
        }
        // SAFETY: the system's loader (the engine's own); the handles are
        // the engine's live instance and device (caller's contract), whose
        // function pointers are loaded from that loader.
        let device = unsafe {
            let entry = ash::Entry::load()
                .map_err(|e| Failure(CobbleStatus::Unsupported, format!("Vulkan loader: {e}")))?;
            let instance = ash::Instance::load(
                entry.static_fn(),
                vk::Instance::from_raw(info.instance as u64),
            );
            let device =
                ash::Device::load(instance.fp_v1_0(), vk::Device::from_raw(info.device as u64));
            let instance = Instance::borrowed(entry, instance, info.debug_utils != 0)?;
            Device::borrowed(
                Arc::new(instance),
                vk::PhysicalDevice::from_raw(info.physical_device as u64),
                device,
                info.queue_family,
                vk::Queue::from_raw(info.queue as u64),
            )?
        };
        if info.pipeline_cache != 0 {
            // SAFETY: the engine's live cache of this device, which
            // outlives the context (caller's contract).
            unsafe { device.use_pipeline_cache(vk::PipelineCache::from_raw(info.pipeline_cache)) };
        }
        let renderer = Renderer::new(device)?;
        let ctx = Box::new(CobbleContext {
            renderer,
            images: HashMap::new(),
        });
        // SAFETY: checked non-null, writable (caller's contract).
        unsafe { *out = Box::into_raw(ctx) };
        Ok(())
    })
}

/// Destroys a context (after every scene made with it, and once the
/// engine's submissions that used it have completed). Null is ignored.
///
/// # Safety
/// `ctx` is null or from [`cobble_context_create`], not used again.
#[no_mangle]
pub unsafe extern "C" fn cobble_context_destroy(ctx: *mut CobbleContext) {
    if !ctx.is_null() {
        // SAFETY: from Box::into_raw (caller's contract); dropped once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(ctx) })));
    }
}

/// cobble's timeline semaphore (`VkSemaphore`): an engine submission that
/// uses a scene waits on it for the upload value a call returned.
///
/// # Safety
/// `ctx` is a live context or null (then 0 is returned).
#[no_mangle]
pub unsafe extern "C" fn cobble_timeline_semaphore(ctx: *const CobbleContext) -> u64 {
    // SAFETY: live or null (caller's contract).
    unsafe { ctx.as_ref() }.map_or(0, |c| c.renderer.device().timeline_semaphore().as_raw())
}

/// Loads the scene file `path` (TOML, glTF or OBJ, as `cobble render`
/// takes) and prepares it for `targets` without waiting: `*upload` gets
/// the timeline value the first frame must wait for.
///
/// # Safety
/// `ctx` is live, `path` a NUL-terminated string, `targets` readable,
/// `out` and `upload` writable.
#[no_mangle]
pub unsafe extern "C" fn cobble_scene_load(
    ctx: *mut CobbleContext,
    path: *const c_char,
    targets: *const CobbleTargets,
    out: *mut *mut CobbleScene,
    upload: *mut u64,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: the caller's contract for each pointer (or null).
        let (ctx, targets) = unsafe { (ctx.as_mut(), targets.as_ref()) };
        let (ctx, targets) = (
            ctx.ok_or_else(|| null("ctx"))?,
            targets.ok_or_else(|| null("targets"))?,
        );
        if path.is_null() || out.is_null() || upload.is_null() {
            return Err(null("path, out or upload"));
        }
        // SAFETY: NUL-terminated (caller's contract).
        let path = unsafe { CStr::from_ptr(path) }
            .to_string_lossy()
            .into_owned();
        let scene = cobble::scene::load_scene(Path::new(&path))?;
        let formats = TargetFormats {
            color: vk::Format::from_raw(targets.color_format as i32),
            depth: (targets.depth_format != 0)
                .then(|| vk::Format::from_raw(targets.depth_format as i32)),
            aov: false,
            depth_convention: if targets.reverse_z != 0 {
                DepthConvention::ReverseZ
            } else {
                DepthConvention::Standard
            },
        };
        let shading = RenderOptions::default().shading();
        let (prepared, done) = ctx.renderer.prepare_async(&scene, &shading, formats)?;
        let s = Box::new(CobbleScene {
            prepared,
            view: View::of(&scene),
            shading,
            formats,
        });
        // SAFETY: checked non-null, writable.
        unsafe {
            *upload = done.0;
            *out = Box::into_raw(s);
        }
        Ok(())
    })
}

/// Destroys a scene (once the engine's submissions that drew it have
/// completed). Null is ignored.
///
/// # Safety
/// `scene` is null or from [`cobble_scene_load`], not used again.
#[no_mangle]
pub unsafe extern "C" fn cobble_scene_destroy(scene: *mut CobbleScene) {
    if !scene.is_null() {
        // SAFETY: from Box::into_raw; dropped once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(scene) })));
    }
}

/// Adds an object to a prepared scene between frames: a mesh from memory
/// (`vertex_count` vertices, `index_count` indices, triangles; tangents
/// generated) drawn with the scene's material `material` under the
/// column-major `transform`. `*id` gets its id (the `object` AOV value),
/// `*upload` the timeline value a frame drawing it waits for.
///
/// # Safety
/// `ctx` and `scene` are live; `vertices`, `indices` and `transform` are
/// readable for their counts (16 floats); `id` and `upload` writable.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn cobble_scene_add_object(
    ctx: *mut CobbleContext,
    scene: *mut CobbleScene,
    vertices: *const CobbleVertex,
    vertex_count: u32,
    indices: *const u32,
    index_count: u32,
    material: u32,
    transform: *const f32,
    id: *mut u32,
    upload: *mut u64,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: live or null (caller's contract).
        let (ctx, scene) = unsafe { (ctx.as_mut(), scene.as_mut()) };
        let (ctx, scene) = (
            ctx.ok_or_else(|| null("ctx"))?,
            scene.ok_or_else(|| null("scene"))?,
        );
        if vertices.is_null()
            || indices.is_null()
            || transform.is_null()
            || id.is_null()
            || upload.is_null()
        {
            return Err(null("vertices, indices, transform, id or upload"));
        }
        // SAFETY: readable for the given counts (caller's contract).
        let (v, i, t) = unsafe {
            (
                std::slice::from_raw_parts(vertices, vertex_count as usize),
                std::slice::from_raw_parts(indices, index_count as usize),
                std::slice::from_raw_parts(transform, 16),
            )
        };
        let mut mesh = Mesh {
            vertices: v
                .iter()
                .map(|v| Vertex {
                    position: v.position,
                    normal: v.normal,
                    tangent: [0.0; 4],
                    uv: v.uv,
                })
                .collect(),
            indices: i.to_vec(),
            lods: Vec::new(),
            skin_weights: None,
            morph: None,
        };
        if i.iter().any(|&k| k >= vertex_count) || i.len() % 3 != 0 {
            return Err(Failure(
                CobbleStatus::Input,
                format!("object.mesh: {index_count} indices must be whole triangles of {vertex_count} vertices"),
            ));
        }
        mesh.generate_tangents();
        let object = Object {
            name: format!("object {}", scene.prepared.object_ids().count()),
            mesh: Arc::new(mesh),
            material: material as usize,
            transform: Mat4::from_cols_slice(t),
            uv_max: 1.0,
            motion: None,
            skin: None,
        };
        let (added, done) = ctx.renderer.add_object(&mut scene.prepared, &object)?;
        // SAFETY: checked non-null, writable.
        unsafe {
            *id = added.0;
            *upload = done.0;
        }
        Ok(())
    })
}

/// A material given from memory.
#[repr(C)]
pub struct CobbleMaterialDesc {
    /// Its name (for messages), NUL-terminated; may be null.
    pub name: *const c_char,
    /// Size of the height map (and of the albedo, when given), 1 to
    /// 16384 texels a side.
    pub width: u32,
    /// Height of the maps in texels.
    pub height: u32,
    /// `width · height` 16-bit heights, row-major from v = 0, white
    /// (65535) = the reference plane, 0 = `depth_scale` below it.
    pub heights: *const u16,
    /// `4 · width · height` bytes of sRGB RGBA8 albedo, or null for grey.
    pub albedo: *const u8,
    /// Relief depth in UV units (0 to 0.5).
    pub depth_scale: f32,
    /// Nonzero: write the displaced depth (the relief cuts the engine's
    /// geometry).
    pub pixel_depth: u32,
}

/// Adds a material given from memory (normals derived from the heights on
/// the GPU); `*index` gets its index (the `material` of objects added
/// after), `*upload` the timeline value a frame drawing it waits for.
///
/// # Safety
/// `ctx` and `scene` are live; `desc` is readable and its pointers are
/// readable for the sizes it gives; `index` and `upload` are writable.
#[no_mangle]
pub unsafe extern "C" fn cobble_scene_add_material(
    ctx: *mut CobbleContext,
    scene: *mut CobbleScene,
    desc: *const CobbleMaterialDesc,
    index: *mut u32,
    upload: *mut u64,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: live or null (caller's contract).
        let (ctx, scene, d) = unsafe { (ctx.as_mut(), scene.as_mut(), desc.as_ref()) };
        let ctx = ctx.ok_or_else(|| null("ctx"))?;
        let scene = scene.ok_or_else(|| null("scene"))?;
        let d = d.ok_or_else(|| null("desc"))?;
        if d.heights.is_null() || index.is_null() || upload.is_null() {
            return Err(null("desc.heights, index or upload"));
        }
        if !(1..=16384).contains(&d.width) || !(1..=16384).contains(&d.height) {
            return Err(Failure(
                CobbleStatus::Input,
                format!(
                    "material.size: {}×{} is not 1 to 16384 texels a side",
                    d.width, d.height
                ),
            ));
        }
        let n = d.width as usize * d.height as usize;
        let name = if d.name.is_null() {
            format!("material {}", scene.prepared.materials().count())
        } else {
            // SAFETY: NUL-terminated (caller's contract).
            unsafe { CStr::from_ptr(d.name) }
                .to_string_lossy()
                .into_owned()
        };
        // SAFETY: readable for the sizes given (caller's contract).
        let (heights, albedo) = unsafe {
            (
                std::slice::from_raw_parts(d.heights, n).to_vec(),
                (!d.albedo.is_null()).then(|| std::slice::from_raw_parts(d.albedo, 4 * n).to_vec()),
            )
        };
        let material = Material {
            name,
            height: HeightMap {
                width: d.width,
                height: d.height,
                data: HeightData::U16(heights),
            },
            normal: None,
            albedo: albedo.map(|data| Rgba8Image {
                width: d.width,
                height: d.height,
                data,
            }),
            params: MaterialParams {
                depth_scale: d.depth_scale,
                pixel_depth: d.pixel_depth != 0,
                ..Default::default()
            },
            dynamic: None,
            surface: None,
            emissive_map: None,
            sources: Default::default(),
            uv_maps: Default::default(),
        };
        let (k, done) = ctx.renderer.add_material(&mut scene.prepared, &material)?;
        // SAFETY: checked non-null, writable.
        unsafe {
            *index = k as u32;
            *upload = done.0;
        }
        Ok(())
    })
}

/// Moves object `id` (column-major `transform`).
///
/// # Safety
/// `scene` is live and `transform` readable for 16 floats.
#[no_mangle]
pub unsafe extern "C" fn cobble_scene_move_object(
    scene: *mut CobbleScene,
    id: u32,
    transform: *const f32,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: live or null.
        let scene = unsafe { scene.as_mut() }.ok_or_else(|| null("scene"))?;
        if transform.is_null() {
            return Err(null("transform"));
        }
        // SAFETY: readable for 16 floats.
        let t = unsafe { std::slice::from_raw_parts(transform, 16) };
        Ok(scene
            .prepared
            .move_object(ObjectId(id), Mat4::from_cols_slice(t))?)
    })
}

/// Removes object `id` from the frames recorded from now on.
///
/// # Safety
/// `scene` is live.
#[no_mangle]
pub unsafe extern "C" fn cobble_scene_remove_object(
    scene: *mut CobbleScene,
    id: u32,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: live or null.
        let scene = unsafe { scene.as_mut() }.ok_or_else(|| null("scene"))?;
        Ok(scene.prepared.remove_object(ObjectId(id))?)
    })
}

/// The wrapper of the engine's image `raw` (made on first use).
fn wrapped(
    ctx: &mut CobbleContext,
    raw: u64,
    w: u32,
    h: u32,
    format: vk::Format,
) -> Result<(), Failure> {
    if let Some(i) = ctx.images.get(&raw) {
        if (i.width(), i.height(), i.format()) == (w, h, format) {
            return Ok(());
        }
    }
    // SAFETY: the engine's live 2D image of this size and format that
    // outlives the context (cobble_record's contract).
    let image = unsafe {
        Image::borrowed(
            ctx.renderer.device(),
            vk::Image::from_raw(raw),
            w,
            h,
            1,
            format,
        )?
    };
    ctx.images.insert(raw, image);
    Ok(())
}

/// Records one frame of `scene` into the engine's command buffer (see
/// [`CobbleFrame`]): shadow maps, dynamic updates and the scene pass,
/// with the engine's matrices. Afterwards colour is in
/// `COLOR_ATTACHMENT_OPTIMAL` and depth in `DEPTH_ATTACHMENT_OPTIMAL`,
/// written at the attachment stages.
///
/// # Safety
/// `ctx` and `scene` are live; `frame` is readable and its handles are the
/// engine's live command buffer (of the context's device and queue
/// family) and images, which outlive every submission that uses them.
#[no_mangle]
pub unsafe extern "C" fn cobble_record(
    ctx: *mut CobbleContext,
    scene: *mut CobbleScene,
    frame: *const CobbleFrame,
) -> CobbleStatus {
    boundary(|| {
        // SAFETY: live or null (caller's contract).
        let (ctx, scene, f) = unsafe { (ctx.as_mut(), scene.as_mut(), frame.as_ref()) };
        let ctx = ctx.ok_or_else(|| null("ctx"))?;
        let scene = scene.ok_or_else(|| null("scene"))?;
        let f = f.ok_or_else(|| null("frame"))?;
        if f.command_buffer.is_null() || f.color_image == 0 {
            return Err(null("frame.command_buffer or frame.color_image"));
        }
        let formats = scene.formats;
        wrapped(ctx, f.color_image, f.width, f.height, formats.color)?;
        if let (Some(format), true) = (formats.depth, f.depth_image != 0) {
            wrapped(ctx, f.depth_image, f.width, f.height, format)?;
        }
        let load = f.load != 0;
        let state = |ctx: &mut CobbleContext, raw: u64, access: Access| {
            if let Some(i) = ctx.images.get_mut(&raw) {
                i.assume_state(if load { access } else { Access::Undefined });
            }
        };
        state(ctx, f.color_image, Access::ColorAttachment);
        state(ctx, f.depth_image, Access::DepthAttachment);
        scene.view.camera = ViewCamera::Host(CameraMatrices {
            view: Mat4::from_cols_array(&f.view),
            proj: Mat4::from_cols_array(&f.proj),
        });
        scene.view.time = f.time;
        let color = &ctx.images[&f.color_image];
        let depth =
            (f.depth_image != 0 && formats.depth.is_some()).then(|| &ctx.images[&f.depth_image]);
        let targets = Targets {
            color,
            depth,
            aov: &[],
            area: (f.viewport[2] > 0).then_some(f.viewport),
            depth_convention: formats.depth_convention,
        };
        let input = FrameInput {
            slot: f.slot as usize,
            view: &scene.view,
            shading: &scene.shading,
        };
        // SAFETY: the engine's recording command buffer (caller's contract).
        let mut cmd = unsafe {
            CommandBuffer::borrowed(
                ctx.renderer.device(),
                vk::CommandBuffer::from_raw(f.command_buffer as u64),
            )
        };
        let contents = if load {
            Contents::Load
        } else {
            Contents::Clear
        };
        ctx.renderer
            .record_with(&mut cmd, &mut scene.prepared, &input, &targets, contents)?;
        Ok(())
    })
}

/// Writes `width` × `height` sRGB RGBA8 pixels (row 0 at the top) to the
/// PNG file `path`, through a temporary file renamed when complete.
///
/// # Safety
/// `path` is NUL-terminated; `rgba` readable for `4 · width · height`
/// bytes.
#[no_mangle]
pub unsafe extern "C" fn cobble_write_png(
    path: *const c_char,
    rgba: *const u8,
    width: u32,
    height: u32,
) -> CobbleStatus {
    boundary(|| {
        if path.is_null() || rgba.is_null() {
            return Err(null("path or rgba"));
        }
        // SAFETY: the caller's contract.
        let (path, pixels) = unsafe {
            (
                CStr::from_ptr(path).to_string_lossy().into_owned(),
                std::slice::from_raw_parts(rgba, 4 * width as usize * height as usize),
            )
        };
        let input = |m: String| Failure(CobbleStatus::Input, m);
        let img = image::RgbaImage::from_raw(width, height, pixels.to_vec())
            .ok_or_else(|| input(format!("{path}: {width}×{height} does not fit the pixels")))?;
        let partial = format!("{path}.partial");
        img.save_with_format(&partial, image::ImageFormat::Png)
            .map_err(|e| input(format!("{path}: {e}")))?;
        std::fs::rename(&partial, &path).map_err(|e| input(format!("{path}: {e}")))
    })
}
