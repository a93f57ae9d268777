//! The offscreen path for the CLI, tests and bench, the top layer of the
//! crate: [`Renderer`] is a [`Recorder`] (which it dereferences to) plus
//! the targets and readback buffers of [`Renderer::render`], which
//! records a frame with [`Recorder::record`], copies what was asked for
//! into host-visible buffers in the same command buffer, submits, waits
//! and reads. Nothing below this module knows it exists.
//!
//! Invariants: targets and readback buffers are created once per size and
//! output set and reused, so rendering the same view again allocates
//! nothing; depth is copied back only when asked for. The path is
//! synchronous (it waits for its frame), so one set of targets serves every
//! frame slot.

use cobble_scene::aov::Aov;
use cobble_vk::{vk, Access, Buffer, CommandBuffer, Image, ImageDesc, Memory};

use cobble_scene::Scene;
use cobble_vk::Device;

use crate::error::{RenderError, Result};
use crate::interface::AOV_FORMAT;
use crate::options::RenderOptions;
use crate::pipelines::TargetFormats;
use crate::prepared::{PrepareSettings, PreparedScene};
use crate::renderer::{FrameInput, Recorder, Targets, View};

pub use crate::interface::AOV_TARGETS;

/// Colour format of the offscreen frame (linear shading, sRGB encoding on
/// store).
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
/// Colour format of an HDR offscreen frame (exposed linear radiance).
pub const HDR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Depth format of the offscreen frame.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// A rendered frame on the host.
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// sRGB-encoded RGBA8, row 0 at the top (for an HDR frame, its
    /// radiance clamped to [0, 1] and encoded).
    pub rgba8: Vec<u8>,
    /// With [`RenderOptions::hdr`]: the exposed linear radiance, RGBA32F,
    /// row 0 at the top (no tone map).
    pub hdr: Option<Vec<f32>>,
    /// Depth buffer, when asked for: 0 near .. 1 far, or 1 near .. 0 far
    /// with [`RenderOptions::depth_convention`] reverse-Z.
    pub depth: Option<Vec<f32>>,
    /// The per-pixel AOVs, when the options asked for them.
    pub aov: Option<Aov>,
    /// GPU time of the scene pass in milliseconds (0 without timestamps).
    pub gpu_ms: f64,
    /// GPU time of the dynamic height updates before the pass, in
    /// milliseconds (0 for a static scene or without timestamps).
    pub update_ms: f64,
    /// GPU time of the shadow-map pass, in milliseconds (0 without shadow
    /// maps or timestamps).
    pub shadow_ms: f64,
    /// CPU time of recording the frame (planning it and recording its
    /// commands, [`crate::Recorder::record`]), in milliseconds.
    pub record_ms: f64,
}

/// An image and the host buffer it is copied into.
struct Readback {
    image: Image,
    buffer: Option<Buffer>,
}

/// Offscreen targets of one size and output set.
pub(crate) struct Offscreen {
    width: u32,
    height: u32,
    aov: bool,
    read_depth: bool,
    hdr: bool,
    color: Readback,
    depth: Readback,
    aovs: Vec<Readback>,
}

impl Offscreen {
    /// Formats of the offscreen targets.
    pub fn formats(opts: &RenderOptions) -> TargetFormats {
        TargetFormats {
            color: if opts.hdr { HDR_FORMAT } else { COLOR_FORMAT },
            depth: Some(DEPTH_FORMAT),
            aov: opts.aov,
            depth_convention: opts.depth_convention,
        }
    }

    fn new(d: &Device, opts: &RenderOptions) -> Result<Offscreen> {
        let (w, h) = (opts.width, opts.height);
        let target = |name: &str, format, usage, read: bool| -> Result<Readback> {
            let image = Image::new(
                d,
                &ImageDesc {
                    name,
                    width: w,
                    height: h,
                    mips: 1,
                    format,
                    usage: usage | vk::ImageUsageFlags::TRANSFER_SRC,
                },
            )?;
            let buffer = if read {
                let bytes = w as u64 * h as u64 * cobble_vk::conv::texel_bytes(format)? as u64;
                Some(Buffer::new(
                    d,
                    &format!("{name} readback"),
                    bytes,
                    vk::BufferUsageFlags::TRANSFER_DST,
                    Memory::Readback,
                )?)
            } else {
                None
            };
            Ok(Readback { image, buffer })
        };
        let color_usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        Ok(Offscreen {
            width: w,
            height: h,
            aov: opts.aov,
            read_depth: opts.read_depth,
            hdr: opts.hdr,
            color: target(
                "frame colour",
                Offscreen::formats(opts).color,
                color_usage,
                true,
            )?,
            depth: target(
                "frame depth",
                DEPTH_FORMAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                opts.read_depth,
            )?,
            aovs: if opts.aov {
                (0..AOV_TARGETS)
                    .map(|i| target(&format!("aov {i}"), AOV_FORMAT, color_usage, true))
                    .collect::<Result<Vec<_>>>()?
            } else {
                Vec::new()
            },
        })
    }

    fn fits(&self, opts: &RenderOptions) -> bool {
        (self.width, self.height, self.aov, self.read_depth, self.hdr)
            == (opts.width, opts.height, opts.aov, opts.read_depth, opts.hdr)
    }
}

/// Renders prepared scenes offscreen: a [`Recorder`] (every recording
/// method is its, through `Deref`) with the cached targets, readback
/// buffers and command buffer of [`Renderer::render`].
///
/// Two modes: *owned* (the tools and tests: `Renderer::new(Device::new(..))`,
/// [`Renderer::prepare`] and [`Renderer::render`], which returns pixels
/// and AOVs), and *borrowed* (an engine: a `Device::borrowed` on its own
/// device, [`Recorder::prepare_async`], then [`Recorder::record_with`]
/// into its command buffer and attachments, which it submits; a bare
/// [`Recorder`] serves as well).
pub struct Renderer {
    recorder: Recorder,
    offscreen: Option<Offscreen>,
    /// The offscreen path's command buffer, reused frame after frame.
    cmd: Option<CommandBuffer>,
}

impl std::ops::Deref for Renderer {
    type Target = Recorder;
    fn deref(&self) -> &Recorder {
        &self.recorder
    }
}

impl std::ops::DerefMut for Renderer {
    fn deref_mut(&mut self) -> &mut Recorder {
        &mut self.recorder
    }
}

impl Renderer {
    /// Creates a renderer on `device` ([`Recorder::new`]); the offscreen
    /// targets are created by the first [`Renderer::render`].
    pub fn new(device: Device) -> Result<Self> {
        Ok(Renderer {
            recorder: Recorder::new(device)?,
            offscreen: None,
            cmd: None,
        })
    }

    /// Validates and uploads a scene (meshes, textures shared by source,
    /// derived normals, mips, per-frame state) and creates the pipelines
    /// it needs to be rendered offscreen with `opts`.
    /// Every upload is waited for before it returns.
    pub fn prepare(&mut self, scene: &Scene, opts: &RenderOptions) -> Result<PreparedScene> {
        RenderOptions::check_frame_slots(opts.frame_slots)?;
        let settings = PrepareSettings {
            wait: true,
            chunk: opts.chunk_meshes,
            shadow_tile: opts.quality.shadow_map_size(),
            shadow_maps: opts.shadow_maps,
            slots: opts.frame_slots,
        };
        let formats = Offscreen::formats(opts);
        let (prepared, _) = self.prepare_with(scene, &settings, &opts.shading(), formats)?;
        Ok(prepared)
    }

    /// Renders `scene` from `view` (at `view.time`, which dynamic height
    /// fields follow) with `opts` offscreen and reads the result back: prepares any pipeline `opts` needs that is missing,
    /// reuses (or, for a new size or output set, creates) the targets,
    /// records the frame, copies colour (and depth and AOVs when asked
    /// for) into readback buffers, submits and waits.
    pub fn render(
        &mut self,
        scene: &mut PreparedScene,
        view: &View,
        opts: &RenderOptions,
    ) -> Result<Frame> {
        opts.validate()?;
        let shading = opts.shading();
        self.prepare_pipelines(scene, &shading, Offscreen::formats(opts))?;
        // The cached targets if they fit (put back once the frame is read),
        // else new ones (the old are destroyed after their last use).
        let off = match self.offscreen.take() {
            Some(o) if o.fits(opts) => o,
            _ => Offscreen::new(self.device(), opts)?,
        };
        let slot = scene.take_slot();
        if let Some(done) = scene.frames[slot].submitted.take() {
            self.device().wait(done)?;
        }
        let aov_images: Vec<&Image> = off.aovs.iter().map(|a| &a.image).collect();
        let targets = Targets {
            color: &off.color.image,
            depth: Some(&off.depth.image),
            aov: &aov_images,
            area: None,
            depth_convention: opts.depth_convention,
        };
        // One command buffer, reset and reused for every frame (the previous
        // frame was waited for); a new one only if the last recording was
        // abandoned before its submission.
        let reused = self
            .cmd
            .take()
            .and_then(|mut c| c.restart().is_ok().then_some(c));
        let mut cmd = match reused {
            Some(c) => c,
            None => CommandBuffer::new(self.device(), "offscreen frame")?,
        };
        let frame = FrameInput {
            slot,
            view,
            shading: &shading,
        };
        let started = std::time::Instant::now();
        let contents = crate::renderer::Contents::ClearTo(opts.background);
        self.record_with(&mut cmd, scene, &frame, &targets, contents)?;
        let record_ms = started.elapsed().as_secs_f64() * 1e3;
        cmd.begin_label("readback");
        for r in [&off.color, &off.depth].into_iter().chain(&off.aovs) {
            if let Some(buffer) = &r.buffer {
                cmd.barrier(&r.image, Access::TransferRead);
                cmd.copy_image_to_buffer(&r.image, buffer);
            }
        }
        cmd.memory_barrier(Access::TransferWrite, Access::HostRead);
        cmd.end_label();
        let done = cmd.submit(&[])?;
        scene.frames[slot].submitted = Some(done);
        self.device().wait(done)?;
        self.cmd = Some(cmd);
        let gpu_ms = scene.gpu_ms(slot)?.unwrap_or(0.0);
        let update_ms = scene.update_ms(slot)?.unwrap_or(0.0);
        let shadow_ms = scene.shadow_ms(slot)?.unwrap_or(0.0);

        let frame = off.read(opts, [gpu_ms, update_ms, shadow_ms, record_ms]);
        self.offscreen = Some(off);
        frame
    }
}

impl Offscreen {
    /// The frame the readback buffers hold for `opts` (the frame was
    /// waited for), with its times in ms (GPU: scene, update, shadow; CPU:
    /// recording).
    fn read(&self, opts: &RenderOptions, times: [f64; 4]) -> Result<Frame> {
        let [gpu_ms, update_ms, shadow_ms, record_ms] = times;
        let off = self;
        let read = |r: &Readback| -> Result<Vec<u8>> {
            Ok(r.buffer
                .as_ref()
                .map(|b| b.read())
                .transpose()?
                .unwrap_or_default()
                .to_vec())
        };
        let (rgba8, hdr) = if opts.hdr {
            let hdr = bytemuck::pod_collect_to_vec::<u8, f32>(&read(&off.color)?);
            let rgba8 = hdr
                .chunks_exact(4)
                .flat_map(|p| {
                    let e = |c: f32| (srgb_encode(c.clamp(0.0, 1.0)) * 255.0).round() as u8;
                    [e(p[0]), e(p[1]), e(p[2]), 255]
                })
                .collect();
            (rgba8, Some(hdr))
        } else {
            (read(&off.color)?, None)
        };
        let depth = if opts.read_depth {
            Some(bytemuck::pod_collect_to_vec::<u8, f32>(&read(&off.depth)?))
        } else {
            None
        };
        let aov = if opts.aov {
            let planes = off
                .aovs
                .iter()
                .map(|a| Ok(bytemuck::pod_collect_to_vec::<u8, f32>(&read(a)?)))
                .collect::<Result<Vec<Vec<f32>>>>()?;
            let planes: Vec<&[f32]> = planes.iter().map(|p| p.as_slice()).collect();
            Some(
                Aov::from_targets(opts.width, opts.height, &planes)
                    .map_err(|e| RenderError::Targets(e.to_string()))?,
            )
        } else {
            None
        };
        Ok(Frame {
            width: opts.width,
            height: opts.height,
            rgba8,
            hdr,
            depth,
            aov,
            gpu_ms,
            update_ms,
            shadow_ms,
            record_ms,
        })
    }
}

/// The sRGB transfer function (linear 0..1 to encoded 0..1).
fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
