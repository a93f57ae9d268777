//! cobble inside an engine's own frame.
//!
//! The host (`engine_host/host.rs`, raw `ash` only) owns the Vulkan
//! instance, device, queue, colour and depth images and command buffer,
//! and draws its own box half-sunk into the floor. cobble wraps the
//! engine's objects (`Instance::borrowed`, `Device::borrowed`,
//! `Image::borrowed`, `CommandBuffer::borrowed`), uploads a parallax-mapped
//! floor without waiting (`Renderer::prepare_async`), and records its draws
//! into the engine's command buffer after the box, loading colour and depth
//! (`Renderer::record_with(.., Contents::Load)`): the relief's displaced
//! depth cuts the box. The engine submits (waiting on cobble's upload on
//! the device timeline), reads back and writes a PNG.
//!
//! ```sh
//! cargo run --example engine_integration -- --out engine.png
//! COBBLE_VALIDATION=1 cargo run --example engine_integration -- --out engine.png
//! ```
//!
//! With `COBBLE_VALIDATION=1` the engine enables the validation layer with
//! synchronization validation on its instance and prints
//! `validation: N errors, M warnings`, exiting 1 when there are any.
//! See docs/engine-integration.md.

use std::path::Path;
use std::sync::Arc;

use cobble::scene::{parse_scene, Scene};
use cobble::vk::{vk, Access, CommandBuffer, Device, Image, Instance, SubmitIndex};
use cobble::{
    Contents, FrameInput, PreparedScene, RenderOptions, Renderer, Shading, TargetFormats, Targets,
    View, FRAMES_IN_FLIGHT,
};

#[path = "engine_host/host.rs"]
pub mod host;

use host::{Host, Output, COLOR_FORMAT, DEPTH_FORMAT};

/// Size of the frame (square).
pub const SIZE: u32 = 256;

/// cobble's part of the frame: a parallax-mapped cobblestone floor whose
/// displaced depth is written (`pixel_depth`), under the engine's camera.
pub const FLOOR: &str = r#"
[camera]
position = [1.2, 1.05, 1.75]
target = [0.0, -0.1, 0.0]
fov = 38
[[lights]]
direction = [-0.3, 0.9, -0.2]
[materials.stone]
height = "builtin:cobblestone"
albedo = "builtin:cobblestone"
depth_scale = 0.06
pixel_depth = true
[[objects]]
name = "floor"
mesh = "plane"
size = 4
tiling = 2
material = "stone"
"#;

/// The engine's box: 0.6 units wide, centred on the floor's plane (half of
/// it below y = 0, where the relief spans y ∈ [-0.12, 0]), turned -0.2 rad.
pub fn box_model() -> [f32; 16] {
    host::box_model([0.3, 0.3, 0.3], -0.2, [0.0, 0.0, 0.0])
}

/// The floor scene (`pixel_depth` as given: false draws the flat plane's
/// depth, for comparison).
pub fn floor(pixel_depth: bool) -> Scene {
    let text = FLOOR.replace(
        "pixel_depth = true",
        &format!("pixel_depth = {pixel_depth}"),
    );
    parse_scene(Path::new("engine-floor.toml"), &text).expect("the floor scene parses")
}

/// cobble on the engine's device: its renderer, the uploaded floor, and
/// wrappers of the engine's attachments.
pub struct Cobble {
    pub renderer: Renderer,
    pub scene: PreparedScene,
    pub view: View,
    pub shading: Shading,
    /// The floor's upload on the device timeline (the engine's first frame
    /// waits for it).
    pub uploaded: SubmitIndex,
    color: Image,
    depth: Image,
    frame: usize,
}

impl Cobble {
    /// Wraps the engine's instance, device and attachments, and uploads
    /// `scene` without waiting.
    pub fn new(host: &Host, scene: &Scene) -> Result<Cobble, String> {
        let err = |e: cobble::vk::VkError| e.to_string();
        // SAFETY: the host created the instance from this entry with API
        // 1.3 (and debug utils when validating), the device with every
        // feature and extension cobble requires, and keeps them, the queue
        // and the images alive until this is dropped; it uses the queue
        // only from this thread.
        let device = unsafe {
            let instance =
                Instance::borrowed(host.entry.clone(), host.instance.clone(), host.validation)
                    .map_err(err)?;
            Device::borrowed(
                Arc::new(instance),
                host.physical_device,
                host.device.clone(),
                host.queue_family,
                host.queue,
            )
            .map_err(err)?
        };
        // SAFETY: the engine's images, of these sizes and formats, outlive
        // the wrappers.
        let s = host.size;
        let (color, depth) = unsafe {
            (
                Image::borrowed(&device, host.color_image(), s, s, 1, COLOR_FORMAT).map_err(err)?,
                Image::borrowed(&device, host.depth_image(), s, s, 1, DEPTH_FORMAT).map_err(err)?,
            )
        };
        let mut renderer = Renderer::new(device).map_err(|e| e.to_string())?;
        let shading = RenderOptions::default().shading();
        let formats = TargetFormats {
            color: COLOR_FORMAT,
            depth: Some(DEPTH_FORMAT),
            aov: false,
        };
        let (prepared, uploaded) = renderer
            .prepare_async(scene, &shading, formats)
            .map_err(|e| e.to_string())?;
        Ok(Cobble {
            renderer,
            scene: prepared,
            view: View::of(scene),
            shading,
            uploaded,
            color,
            depth,
            frame: 0,
        })
    }

    /// The camera's view-projection for the engine's own draws (the same
    /// matrix cobble draws with).
    pub fn view_proj(&self) -> [f32; 16] {
        self.view.camera.view_proj(1.0).to_cols_array()
    }

    /// Records cobble's draws into the engine's command buffer `cmd`
    /// (recording, outside rendering), over the engine's colour and depth
    /// as the host leaves them: colour in `COLOR_ATTACHMENT_OPTIMAL`, depth
    /// in `DEPTH_ATTACHMENT_OPTIMAL`, written at the attachment stages.
    pub fn record(&mut self, cmd: vk::CommandBuffer) -> Result<(), String> {
        // SAFETY: `cmd` is the engine's primary buffer of this device's
        // queue family, recording and outside rendering; the engine submits
        // it to the same queue and waits before recording again.
        let mut cmd = unsafe { CommandBuffer::borrowed(self.renderer.device(), cmd) };
        self.color.assume_state(Access::ColorAttachment);
        self.depth.assume_state(Access::DepthAttachment);
        // The engine waits for each frame before the next, so any slot is
        // free; with frames in flight it would pass its frame index.
        let frame = FrameInput {
            slot: self.frame % FRAMES_IN_FLIGHT,
            view: &self.view,
            shading: &self.shading,
        };
        let targets = Targets {
            color: &self.color,
            depth: Some(&self.depth),
            aov: &[],
            area: None,
        };
        self.frame += 1;
        self.renderer
            .record_with(&mut cmd, &mut self.scene, &frame, &targets, Contents::Load)
            .map_err(|e| e.to_string())
        // cobble leaves colour in ColorAttachment and depth in
        // DepthAttachment: the layouts and stages the host expects.
    }
}

/// One engine frame: the box, then cobble's floor over it (when `cobble`
/// is given), waiting on cobble's upload on the device timeline.
pub fn frame(host: &Host, cobble: Option<&mut Cobble>, draw_box: bool) -> Result<Output, String> {
    let model = draw_box.then(box_model);
    let view_proj = match &cobble {
        Some(c) => c.view_proj(),
        None => View::of(&floor(true)).camera.view_proj(1.0).to_cols_array(),
    };
    let wait = cobble
        .as_ref()
        .map(|c| (c.renderer.device().timeline_semaphore(), c.uploaded.0));
    let mut recorded = Ok(());
    let out = host.frame(view_proj, model, wait, |cmd| {
        if let Some(c) = cobble {
            recorded = c.record(cmd);
        }
    })?;
    recorded.map(|()| out)
}

#[allow(dead_code)]
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = match args.iter().position(|a| a == "--out") {
        Some(i) if i + 1 < args.len() => args[i + 1].clone(),
        _ => {
            eprintln!("usage: engine_integration --out FILE.png");
            std::process::exit(2);
        }
    };
    let validation = std::env::var("COBBLE_VALIDATION")
        .map(|v| !v.is_empty() && v != "0")
        .unwrap_or(false);
    let run = || -> Result<Arc<host::HostLog>, String> {
        let host = Host::new(SIZE, validation)?;
        let log = host.log.clone();
        let mut cobble = Cobble::new(&host, &floor(true))?;
        let frame = frame(&host, Some(&mut cobble), true)?;
        // cobble's wrappers go first; the engine's device stays usable.
        drop(cobble);
        host.device_still_usable()?;
        image::RgbaImage::from_raw(SIZE, SIZE, frame.rgba)
            .ok_or("frame size")?
            .save(&out)
            .map_err(|e| format!("{out}: {e}"))?;
        eprintln!("wrote {out}");
        Ok(log)
    };
    match run() {
        Ok(log) => {
            if validation {
                let (e, w) = log.counts();
                println!("validation: {e} errors, {w} warnings");
                if e + w > 0 {
                    eprintln!("{}", log.report());
                    std::process::exit(1);
                }
            }
        }
        Err(e) => {
            eprintln!("engine_integration: {e}");
            std::process::exit(1);
        }
    }
}
