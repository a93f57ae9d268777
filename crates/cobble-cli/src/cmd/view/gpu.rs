//! The viewer's GPU side: the swapchain for the window (on the device
//! `crate::gpu::Gpu` opens to present to it), the
//! prepared scene, the egui renderer, and one frame = scene pass (through
//! `Renderer::record`) + UI pass + optional screenshot copy + present.
//!
//! Invariants: the frame counter picks the frame slot, the command buffer
//! and the UI timestamp pool together, and the swapchain's acquire waits
//! for the frame two back, so a slot is reused only once its GPU work is
//! done. egui textures are changed only with the device idle (a font
//! atlas update must not race a frame in flight that samples it); frees
//! are deferred to the next frame's idle point. Drop order: egui's
//! renderer, the swapchain and depth target, then the renderer's device,
//! then the surface.

use std::mem::ManuallyDrop;
use std::path::Path;
use std::sync::{Arc, Mutex};

use anyhow::{bail, Context};
use cobble::scene::Scene;
use cobble::vk::{
    vk, Access, Buffer, ColorTarget, CommandBuffer, Device, Image, ImageDesc, Memory, PresentMode,
    Surface, Swapchain, TimestampPool,
};
use cobble::DEPTH_FORMAT;
use cobble::{FrameInput, Shading, Targets, View};
use cobble::{PreparedScene, Renderer, TargetFormats, FRAMES_IN_FLIGHT};

use super::panel::Params;
use super::PresentArg;

/// egui's renderer, on memory from its own `gpu-allocator`.
type EguiRenderer = egui_ash_renderer::Renderer<egui_ash_renderer::allocator::GpuAllocator>;

/// What a drawn frame reports: the GPU milliseconds of the scene and UI
/// passes of the slot's previous frame, and the screenshot if asked.
pub struct Drawn {
    pub scene_ms: f32,
    pub ui_ms: f32,
    /// Dynamic height updates (compute, normals, mips); `None` for a
    /// static scene.
    pub update_ms: Option<f32>,
    /// GPU time of the shadow-map pass, without shadow maps `None`.
    pub shadow_ms: Option<f32>,
    pub shot: Option<Shot>,
}

/// A finished screenshot request: RGBA8 pixels.
pub struct Shot {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

pub struct ViewGpu {
    egui: ManuallyDrop<EguiRenderer>,
    egui_pool: vk::CommandPool,
    /// egui texture changes not yet applied (kept across frames that draw
    /// nothing, so a minimised window loses no upload).
    egui_pending: egui::TexturesDelta,
    /// egui texture ids to free at the next idle point.
    egui_free: Vec<egui::TextureId>,
    swapchain: ManuallyDrop<Swapchain>,
    depth: Option<Image>,
    cmds: Vec<Option<CommandBuffer>>,
    ui_timers: Vec<Option<TimestampPool>>,
    pub prepared: PreparedScene,
    pub renderer: Renderer,
    /// The pipeline cache's file, saved at teardown.
    cache: crate::pipeline_disk::DiskCache,
    surface: ManuallyDrop<Surface>,
    frame: u64,
    /// Set on resize, out-of-date or suboptimal: recreate before the next
    /// acquire.
    stale: bool,
    /// The scene's viewport of the last frame (`None`: the whole image).
    area: Option<[u32; 4]>,
}

fn present_mode(p: PresentArg) -> PresentMode {
    match p {
        PresentArg::Fifo => PresentMode::Fifo,
        PresentArg::Mailbox => PresentMode::Mailbox,
        PresentArg::Immediate => PresentMode::Immediate,
    }
}

impl ViewGpu {
    pub fn new(
        opened: crate::gpu::Gpu,
        surface: Surface,
        scene: &Scene,
        params: &Params,
        size: (u32, u32),
        present: PresentArg,
    ) -> anyhow::Result<ViewGpu> {
        let crate::gpu::Gpu {
            mut renderer,
            cache,
        } = opened;
        let opts = cobble::RenderOptions {
            method: params.method,
            quality: params.quality,
            ..Default::default()
        };
        let prepared = renderer.prepare(&scene.clone(), &opts)?;
        let device = renderer.device();
        let swapchain = Swapchain::new(device, &surface, size.0, size.1, present_mode(present))?;

        // SAFETY: the raw handles are the live device's; egui's renderer
        // and allocator are dropped (after an idle wait) before it.
        let (raw_device, allocator) = unsafe {
            let raw = device.raw().clone();
            let allocator = gpu_allocator::vulkan::Allocator::new(
                &gpu_allocator::vulkan::AllocatorCreateDesc {
                    instance: device.instance().raw().clone(),
                    device: raw.clone(),
                    physical_device: device.adapter().physical_device(),
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                },
            )?;
            (raw, allocator)
        };
        let egui = egui_ash_renderer::Renderer::with_gpu_allocator(
            Arc::new(Mutex::new(allocator)),
            raw_device.clone(),
            egui_ash_renderer::RenderMode::DynamicRendering(egui_ash_renderer::DynamicRendering {
                color_attachment_format: swapchain.format(),
                depth_attachment_format: None,
                stencil_attachment_format: None,
            }),
            egui_ash_renderer::Options {
                in_flight_frames: FRAMES_IN_FLIGHT,
                srgb_framebuffer: is_srgb(swapchain.format()),
                ..Default::default()
            },
        )
        .context("creating the UI renderer")?;
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::TRANSIENT)
            .queue_family_index(device.queue_family());
        // SAFETY: plain creation on the live device; destroyed in drop.
        let egui_pool = unsafe { raw_device.create_command_pool(&info, None) }?;
        let ui_timers = (0..FRAMES_IN_FLIGHT)
            .map(|i| {
                device
                    .adapter()
                    .timestamps_on_graphics
                    .then(|| TimestampPool::new(device, &format!("ui timer {i}"), 2))
                    .transpose()
            })
            .collect::<cobble::vk::Result<Vec<_>>>()?;
        let mut gpu = ViewGpu {
            egui: ManuallyDrop::new(egui),
            egui_pool,
            egui_pending: egui::TexturesDelta::default(),
            egui_free: Vec::new(),
            swapchain: ManuallyDrop::new(swapchain),
            depth: None,
            cmds: (0..FRAMES_IN_FLIGHT).map(|_| None).collect(),
            ui_timers,
            prepared,
            renderer,
            cache,
            surface: ManuallyDrop::new(surface),
            frame: 0,
            stale: false,
            area: None,
        };
        gpu.make_depth()?;
        Ok(gpu)
    }

    pub fn device(&self) -> &Device {
        self.renderer.device()
    }

    fn make_depth(&mut self) -> anyhow::Result<()> {
        let vk::Extent2D {
            width: w,
            height: h,
        } = self.swapchain.extent();
        self.depth = None;
        if w > 0 && h > 0 {
            self.depth = Some(Image::new(
                self.renderer.device(),
                &ImageDesc {
                    name: "viewer depth",
                    width: w,
                    height: h,
                    mips: 1,
                    format: DEPTH_FORMAT,
                    usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                },
            )?);
        }
        Ok(())
    }

    /// Takes egui's texture changes into the pending set (applied by the
    /// next frame that draws; dropped with `self` otherwise).
    pub fn queue_ui_textures(&mut self, ui: &mut egui::FullOutput) {
        self.egui_pending
            .append(std::mem::take(&mut ui.textures_delta));
    }

    /// Marks the swapchain for recreation before the next frame.
    pub fn resized(&mut self) {
        self.stale = true;
    }

    pub fn formats(&self) -> TargetFormats {
        TargetFormats {
            color: self.swapchain.format(),
            depth: Some(DEPTH_FORMAT),
            aov: false,
            depth_convention: Default::default(),
        }
    }

    /// GPU milliseconds of the scene and UI passes of the frame last
    /// recorded in the slot the next frame will use (complete by then).
    fn timings(&self, slot: usize) -> (f32, f32, Option<f32>, Option<f32>) {
        fn ms<E>(v: Result<Option<f64>, E>) -> Option<f32> {
            v.ok().flatten().map(|v| v as f32)
        }
        let scene = ms(self.prepared.gpu_ms(slot)).unwrap_or(0.0);
        let update = ms(self.prepared.update_ms(slot));
        let ui = self.ui_timers[slot]
            .as_ref()
            .and_then(|t| t.read_ns().ok())
            .map_or(0.0, |ts| ((ts[1] - ts[0]) / 1e6) as f32);
        let shadow = ms(self.prepared.shadow_ms(slot));
        (scene, ui, update, shadow)
    }

    /// The scene beside the panel (`left` pixels wide; the whole image
    /// without it, or when it leaves no room); a change is logged.
    fn scene_area(&mut self, size: (u32, u32), left: u32) -> Option<[u32; 4]> {
        let area = (left > 0 && left < size.0).then_some([left, 0, size.0 - left, size.1]);
        if area != self.area {
            let [x, y, w, h] = area.unwrap_or([0, 0, size.0, size.1]);
            eprintln!("viewer: scene viewport [{x}, {y}, {w}, {h}]");
            self.area = area;
        }
        area
    }

    /// Draws one frame of size `size` (the window's). Returns `Ok(None)`
    /// when nothing was drawn (zero size, or the swapchain was out of date
    /// and is recreated next time), else the previous use of this slot's
    /// timings and, when asked, the screenshot.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        size: (u32, u32),
        left: u32,
        view: &View,
        shading: &Shading,
        ui: egui::FullOutput,
        egui_ctx: &egui::Context,
        screenshot: bool,
    ) -> anyhow::Result<Option<Drawn>> {
        let mut ui = ui;
        self.queue_ui_textures(&mut ui);
        if size.0 == 0 || size.1 == 0 {
            return Ok(None);
        }
        let extent = self.swapchain.extent();
        if self.stale || (extent.width, extent.height) != size {
            self.swapchain.recreate(size.0, size.1)?;
            self.make_depth()?;
            self.stale = false;
        }
        let Some(acquired) = self.swapchain.acquire()? else {
            self.stale = true;
            return Ok(None);
        };
        if acquired.suboptimal() {
            self.stale = true;
        }
        // The swapchain's slot: its previous frame has completed.
        let slot = acquired.slot();
        let timings = if self.frame >= FRAMES_IN_FLIGHT as u64 {
            self.timings(slot)
        } else {
            (0.0, 0.0, None, None)
        };
        let formats = self.formats();
        self.renderer
            .prepare_pipelines(&mut self.prepared, shading, formats)?;
        self.apply_ui_textures()?;
        self.egui_free
            .extend(ui.textures_delta.free.iter().copied());
        let primitives = egui_ctx.tessellate(ui.shapes.clone(), ui.pixels_per_point);

        let mut cmd = self.command_buffer(slot)?;
        let area = self.scene_area(size, left);
        let image = self.swapchain.image(&acquired);
        let targets = Targets {
            color: image,
            depth: self.depth.as_ref(),
            aov: &[],
            area,
            depth_convention: Default::default(),
        };
        let input = FrameInput {
            slot,
            view,
            shading,
        };
        self.renderer
            .record(&mut cmd, &mut self.prepared, &input, &targets)?;
        let timer = self.ui_timers[slot].as_ref();
        record_ui(
            &mut self.egui,
            timer,
            &mut cmd,
            image,
            ui.pixels_per_point,
            &primitives,
        )?;
        let readback = if screenshot {
            Some(Readback::record(&mut cmd, self.renderer.device(), image)?)
        } else {
            None
        };
        let presented = self.swapchain.present(&mut cmd, acquired)?;
        if presented.needs_recreate() {
            self.stale = true;
        }
        self.cmds[slot] = Some(cmd);
        self.frame += 1;
        let shot = match readback {
            Some(r) => {
                self.device().wait_idle()?;
                Some(r.shot()?)
            }
            None => None,
        };
        Ok(Some(Drawn {
            scene_ms: timings.0,
            ui_ms: timings.1,
            update_ms: timings.2,
            shadow_ms: timings.3,
            shot,
        }))
    }

    /// Applies the pending egui texture changes and frees, with the device
    /// idle (nothing in flight samples them).
    fn apply_ui_textures(&mut self) -> anyhow::Result<()> {
        if self.egui_pending.set.is_empty() && self.egui_free.is_empty() {
            return Ok(());
        }
        self.device().wait_idle()?;
        for id in std::mem::take(&mut self.egui_free) {
            self.egui.free_texture(id)?;
        }
        let (egui, pool, pending) = (&mut self.egui, self.egui_pool, &self.egui_pending);
        // SAFETY: egui's upload waits for its queue to idle before it
        // returns, and its images are its own.
        unsafe {
            self.renderer.device().with_queue(|queue| {
                for (id, deltas) in &pending.set {
                    for delta in deltas {
                        egui.set_texture(queue, pool, *id, delta)?;
                    }
                }
                Ok::<_, egui_ash_renderer::RendererError>(())
            })??
        };
        Ok(())
    }

    /// The slot's command buffer, restarted (its previous frame completed).
    fn command_buffer(&mut self, slot: usize) -> anyhow::Result<CommandBuffer> {
        Ok(match self.cmds[slot].take() {
            Some(mut c) => {
                c.restart()?;
                c
            }
            None => CommandBuffer::new(self.renderer.device(), &format!("view frame {slot}"))?,
        })
    }

    /// Waits for the GPU (before dropping, or before replacing the scene).
    pub fn idle(&self) -> anyhow::Result<()> {
        Ok(self.device().wait_idle()?)
    }

    /// Prepares `scene` in place of the current one (an opened or reloaded
    /// file) for `params`' method and quality, after every frame in flight
    /// has finished; on an error the current scene stays.
    pub fn replace_scene(&mut self, scene: &Scene, params: &Params) -> anyhow::Result<()> {
        let opts = cobble::RenderOptions {
            method: params.method,
            quality: params.quality,
            ..Default::default()
        };
        self.idle()?;
        let prepared = self.renderer.prepare(scene, &opts)?;
        self.prepared = prepared;
        Ok(())
    }
}

/// Records the UI pass over `image`, timed by `timer` when there is one.
fn record_ui(
    egui: &mut EguiRenderer,
    timer: Option<&TimestampPool>,
    cmd: &mut CommandBuffer,
    image: &Image,
    pixels_per_point: f32,
    primitives: &[egui::ClippedPrimitive],
) -> anyhow::Result<()> {
    if let Some(t) = timer {
        cmd.reset_queries(t);
        cmd.timestamp(t, 0);
    }
    cmd.begin_label("ui");
    cmd.begin_rendering(&[ColorTarget { image, clear: None }], None);
    let extent = vk::Extent2D {
        width: image.width(),
        height: image.height(),
    };
    // SAFETY: egui draws inside the rendering begun above and leaves
    // the image in its colour-attachment layout, as tracked.
    unsafe { egui.cmd_draw(cmd.raw(), extent, pixels_per_point, primitives)? };
    cmd.end_rendering();
    cmd.end_label();
    if let Some(t) = timer {
        cmd.timestamp(t, 1);
    }
    Ok(())
}

/// A screenshot's copy of the swapchain image, read once the frame is done.
struct Readback {
    buffer: Buffer,
    width: u32,
    height: u32,
    format: vk::Format,
}

impl Readback {
    /// Records the copy of `image` into a new host-readable buffer.
    fn record(cmd: &mut CommandBuffer, device: &Device, image: &Image) -> anyhow::Result<Self> {
        let (w, h) = (image.width(), image.height());
        let buffer = Buffer::new(
            device,
            "screenshot",
            w as u64 * h as u64 * 4,
            vk::BufferUsageFlags::TRANSFER_DST,
            Memory::Readback,
        )?;
        cmd.barrier(image, Access::TransferRead);
        cmd.copy_image_to_buffer(image, &buffer);
        cmd.memory_barrier(Access::TransferWrite, Access::HostRead);
        Ok(Readback {
            buffer,
            width: w,
            height: h,
            format: image.format(),
        })
    }

    /// The pixels as RGBA8 (the device must be idle).
    fn shot(self) -> anyhow::Result<Shot> {
        let mut rgba8 = self.buffer.read()?.to_vec();
        match self.format {
            vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM => {
                rgba8.chunks_exact_mut(4).for_each(|p| p.swap(0, 2))
            }
            vk::Format::R8G8B8A8_SRGB | vk::Format::R8G8B8A8_UNORM => {}
            f => bail!("screenshot of a {f:?} swapchain is not supported"),
        }
        Ok(Shot {
            width: self.width,
            height: self.height,
            rgba8,
        })
    }
}

fn is_srgb(f: vk::Format) -> bool {
    matches!(f, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB)
}

impl Drop for ViewGpu {
    fn drop(&mut self) {
        let _ = self.device().wait_idle();
        self.cache.save(self.renderer.device());
        self.egui_pending.clear();
        // SAFETY: the device is idle; each field is dropped exactly once,
        // egui's resources and the swapchain before the device (dropped
        // with `renderer` after this body), the surface after it below.
        unsafe {
            for id in std::mem::take(&mut self.egui_free) {
                let _ = self.egui.free_texture(id);
            }
            ManuallyDrop::drop(&mut self.egui);
            self.device()
                .raw()
                .destroy_command_pool(self.egui_pool, None);
            ManuallyDrop::drop(&mut self.swapchain);
        }
        self.depth = None;
        for c in &mut self.cmds {
            *c = None;
        }
        // The surface outlives the swapchain; it needs only the instance,
        // which its Arc keeps alive past the device.
        // SAFETY: dropped once; the swapchain using it is gone.
        unsafe { ManuallyDrop::drop(&mut self.surface) };
    }
}

/// Writes a screenshot as a PNG, all or nothing.
pub fn write_png(path: &Path, shot: &Shot) -> anyhow::Result<()> {
    let mut files = crate::output::Staged::default();
    files.png(path, shot.width, shot.height, &shot.rgba8)?;
    files.commit()
}
