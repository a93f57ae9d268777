//! cobble inside an engine's own frame, as an engine would embed it.
//!
//! The host (`engine_host/host.rs`, raw `ash` only) owns the Vulkan
//! instance, device, queue, colour and depth images and command buffer,
//! its camera (its own view and projection matrices: a reverse-Z
//! infinite perspective by default) and its depth convention, and draws
//! its own box half-sunk into the floor. cobble wraps the engine's
//! objects (`Instance::borrowed`, `Device::borrowed`, `Image::borrowed`,
//! `CommandBuffer::borrowed`), uploads a floor the host built in memory —
//! its mesh (vertex and index data) and its height and albedo pixels, no
//! scene file — without waiting (`Recorder::prepare_async`), and records
//! its draws into the engine's command buffer after the box, loading
//! colour and depth (`Recorder::record_with(.., Contents::Load)`) with
//! the host's matrices (`ViewCamera::Host`): the relief's displaced depth
//! cuts the box. It runs eight frames, two in flight (frame n records
//! into cobble's slot n % 2 once the engine has waited for frame n − 2),
//! adding a stepping stone to the prepared scene before each frame and
//! removing the oldest beyond three (`Recorder::add_object`,
//! `PreparedScene::remove_object`: the stones share the floor's uploaded
//! mesh). The engine submits (waiting on cobble's last upload on the
//! device timeline), reads the last frame back and writes a PNG.
//!
//! ```sh
//! cargo run --example engine_integration -- --out engine.png
//! cargo run --example engine_integration -- --depth standard --out engine.png
//! cargo run --example engine_integration -- --projection off-axis --viewport 32,16,192,224 --out e.png
//! COBBLE_VALIDATION=1 cargo run --example engine_integration -- --out engine.png
//! ```
//!
//! Flags: `--depth reverse-z|standard` (default reverse-z: an infinite
//! far plane), `--projection perspective|off-axis|orthographic` (default
//! perspective), `--viewport X,Y,W,H` (the rectangle of the attachments
//! both the engine and cobble draw into; default the whole image).
//!
//! With `COBBLE_VALIDATION=1` the engine enables the validation layer with
//! synchronization validation on its instance and prints
//! `validation: N errors, M warnings`, exiting 1 when there are any.
//! See docs/engine-integration.md.

use std::sync::Arc;

use cobble::scene::{
    Camera, HeightData, HeightMap, Light, Material, MaterialParams, Mesh, Object, Rgba8Image,
    Scene, ShadowSettings, Vertex,
};
use cobble::vk::{vk, Access, CommandBuffer, Device, Image, Instance, SubmitIndex};
use cobble::{
    CameraMatrices, Contents, DepthConvention, FrameInput, ObjectId, PreparedScene, RenderOptions,
    Renderer, Shading, TargetFormats, Targets, View, ViewCamera, FRAMES_IN_FLIGHT,
};
use glam::{Mat4, Vec3};

#[path = "engine_host/host.rs"]
pub mod host;

use host::{Host, Output, COLOR_FORMAT, DEPTH_FORMAT, HOST_FRAMES};

/// Size of the frame (square).
pub const SIZE: u32 = 256;

/// The engine's projection kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    /// Centred perspective (infinite far plane under reverse-Z).
    Perspective,
    /// A perspective whose window is shifted off the view axis (one part
    /// of a wider frustum, as a split screen or a stereo eye draws).
    OffAxis,
    /// Parallel rays (a map or an editor's side view).
    Orthographic,
}

/// The engine's camera: its own matrices, in its depth convention, for
/// the viewport it draws into.
#[derive(Clone, Copy, Debug)]
pub struct EngineCamera {
    pub depth: DepthConvention,
    pub projection: Projection,
    /// `[x, y, width, height]` inside the attachments.
    pub viewport: [u32; 4],
}

impl Default for EngineCamera {
    fn default() -> Self {
        EngineCamera {
            depth: DepthConvention::ReverseZ,
            projection: Projection::Perspective,
            viewport: [0, 0, SIZE, SIZE],
        }
    }
}

impl EngineCamera {
    /// World to view and view to Vulkan clip (y down), as the engine
    /// computes them for its own draws.
    pub fn matrices(&self) -> CameraMatrices {
        let view = Mat4::look_at_rh(
            Vec3::new(1.2, 1.05, 1.75),
            Vec3::new(0.0, -0.1, 0.0),
            Vec3::Y,
        );
        let [_, _, w, h] = self.viewport;
        let aspect = w as f32 / h as f32;
        let (fov, near, far) = (38f32.to_radians(), 0.05, 50.0);
        let reverse = self.depth == DepthConvention::ReverseZ;
        let proj = match self.projection {
            Projection::Perspective => {
                let mut p = if reverse {
                    Mat4::perspective_infinite_reverse_rh(fov, aspect, near)
                } else {
                    Mat4::perspective_rh(fov, aspect, near, far)
                };
                p.y_axis.y = -p.y_axis.y; // Vulkan clip: y down
                p
            }
            Projection::OffAxis => {
                // The right part of a frustum 1.6 times as wide.
                let t = (0.5 * fov).tan() * near;
                let (l, r) = (-0.45 * t * aspect, 1.15 * t * aspect);
                let far = if reverse { f32::INFINITY } else { far };
                cobble::projection::off_axis(l, r, -t, t, near, far, self.depth)
            }
            Projection::Orthographic => {
                let half = 0.95;
                let (hx, hy) = (half * aspect, half);
                cobble::projection::orthographic(-hx, hx, -hy, hy, 0.5, 8.0, self.depth)
            }
        };
        CameraMatrices { view, proj }
    }

    /// The matrix the engine draws its own geometry with.
    pub fn view_proj(&self) -> [f32; 16] {
        let m = self.matrices();
        (m.proj * m.view).to_cols_array()
    }
}

/// The engine's box: 0.6 units wide, centred on the floor's plane (half of
/// it below y = 0, where the relief spans y ∈ [-0.06, 0]), turned -0.2 rad.
pub fn box_model() -> [f32; 16] {
    host::box_model([0.3, 0.3, 0.3], -0.2, [0.0, 0.0, 0.0])
}

/// Texels per side of the floor's height and albedo images.
const TEXELS: u32 = 256;

/// The floor's height field, computed in memory: bevelled square stones
/// (4 per texture) rising from their joints, 16-bit, white = top.
fn stone_heights() -> HeightMap {
    let n = TEXELS;
    let data = (0..n * n)
        .map(|k| {
            let (u, v) = ((k % n) as f32 / n as f32, (k / n) as f32 / n as f32);
            // Distance to the nearest joint of a 2×2 grid, 0 at a joint.
            let edge = |x: f32| ((x * 2.0).fract() - 0.5).abs();
            let d = 0.5 - edge(u).max(edge(v));
            let h = (d / 0.3).clamp(0.0, 1.0);
            let h = h * (2.0 - h);
            (h * 65535.0).round() as u16
        })
        .collect();
    HeightMap {
        width: n,
        height: n,
        data: HeightData::U16(data),
    }
}

/// The floor's albedo, sRGB: a warm grey per stone, darker mortar.
fn stone_albedo() -> Rgba8Image {
    let n = TEXELS;
    let mut data = Vec::with_capacity((n * n * 4) as usize);
    for k in 0..n * n {
        let (u, v) = ((k % n) as f32 / n as f32, (k / n) as f32 / n as f32);
        let stone = ((u * 2.0) as u32) * 2 + (v * 2.0) as u32;
        let edge = |x: f32| ((x * 2.0).fract() - 0.5).abs();
        let mortar = edge(u).max(edge(v)) > 0.44;
        let shade = if mortar {
            70.0
        } else {
            150.0 + 18.0 * stone as f32
        };
        data.extend([shade as u8, (shade * 0.94) as u8, (shade * 0.86) as u8, 255]);
    }
    Rgba8Image {
        width: n,
        height: n,
        data,
    }
}

/// The floor mesh, built from vertex and index data: a 4 × 4 grid of
/// 16 × 16 quads on y = 0, facing +Y, texture tiled twice; tangents
/// generated (MikkTSpace).
fn floor_mesh() -> Mesh {
    const N: u32 = 16;
    let mut mesh = Mesh::default();
    for j in 0..=N {
        for i in 0..=N {
            let (s, t) = (i as f32 / N as f32, j as f32 / N as f32);
            mesh.vertices.push(Vertex {
                position: [(s - 0.5) * 4.0, 0.0, (t - 0.5) * 4.0],
                normal: [0.0, 1.0, 0.0],
                tangent: [0.0; 4],
                uv: [2.0 * s, 2.0 * t],
            });
        }
    }
    for j in 0..N {
        for i in 0..N {
            let a = j * (N + 1) + i;
            let (b, c, d) = (a + 1, a + N + 1, a + N + 2);
            mesh.indices.extend([a, c, b, b, c, d]);
        }
    }
    mesh.generate_tangents();
    mesh
}

/// cobble's part of the frame, built in code: the parallax floor (its
/// displaced depth written when `pixel_depth`; false draws the flat
/// plane's depth, for comparison) and a sun.
pub fn floor(pixel_depth: bool) -> Scene {
    let material = Material {
        name: "stone".into(),
        height: stone_heights(),
        normal: None,
        albedo: Some(stone_albedo()),
        params: MaterialParams {
            depth_scale: 0.06,
            pixel_depth,
            ..Default::default()
        },
        dynamic: None,
        surface: None,
        emissive_map: None,
        sources: Default::default(),
        uv_maps: Default::default(),
    };
    Scene {
        // Unused: the engine's camera draws every frame.
        camera: Camera {
            position: Vec3::new(0.0, 2.0, 2.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 40.0,
            near: 0.05,
            far: 50.0,
        },
        lights: vec![Light::directional(
            Vec3::new(-0.3, 0.9, -0.2).normalize(),
            Vec3::ONE,
            1.0,
        )],
        ambient: 0.15,
        exposure: 1.0,
        shadows: ShadowSettings::default(),
        objects: vec![Object {
            name: "floor".into(),
            mesh: Arc::new(floor_mesh()),
            material: 0,
            transform: Mat4::IDENTITY,
            uv_max: 2.0,
            motion: None,
            skin: None,
        }],
        materials: vec![material],
        notes: Vec::new(),
        camera_path: None,
    }
}

/// The view cobble draws `scene` with under the engine's camera.
pub fn engine_view(scene: &Scene, camera: &EngineCamera) -> View {
    View {
        camera: ViewCamera::Host(camera.matrices()),
        ..View::of(scene)
    }
}

/// cobble on the engine's device: its recorder, the uploaded floor, and
/// wrappers of the engine's attachments.
pub struct Cobble {
    pub renderer: Renderer,
    pub scene: PreparedScene,
    pub view: View,
    pub shading: Shading,
    pub camera: EngineCamera,
    /// The last upload on the device timeline (the floor's, then any added
    /// object's): the engine's next frame waits for it.
    pub uploaded: SubmitIndex,
    /// The stepping stones added while running, oldest first.
    pub stones: Vec<ObjectId>,
    /// Their mesh (the floor's: uploaded once, shared by every stone).
    stone_mesh: Arc<Mesh>,
    color: Image,
    depth: Image,
    frame: usize,
}

impl Cobble {
    /// Wraps the engine's instance, device and attachments, and uploads
    /// `scene` without waiting, with pipelines for the engine's formats
    /// and depth convention.
    pub fn new(host: &Host, scene: &Scene, camera: EngineCamera) -> Result<Cobble, String> {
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
            depth_convention: camera.depth,
        };
        let (prepared, uploaded) = renderer
            .prepare_async(scene, &shading, formats)
            .map_err(|e| e.to_string())?;
        Ok(Cobble {
            renderer,
            scene: prepared,
            view: engine_view(scene, &camera),
            shading,
            camera,
            uploaded,
            stones: Vec::new(),
            stone_mesh: scene.objects[0].mesh.clone(),
            color,
            depth,
            frame: 0,
        })
    }

    /// Adds stepping stone `n` (the floor's mesh, scaled down and raised,
    /// drawn with the floor's material) and removes the oldest when more
    /// than three are down: a scene changed while it runs.
    pub fn step(&mut self, n: usize) -> Result<(), String> {
        let err = |e: cobble::RenderError| e.to_string();
        let a = n as f32 * 1.3;
        let stone = Object {
            name: format!("stepping stone {n}"),
            mesh: self.stone_mesh.clone(),
            material: 0,
            transform: Mat4::from_scale_rotation_translation(
                Vec3::new(0.07, 1.0, 0.07),
                glam::Quat::from_rotation_y(a),
                Vec3::new(0.55 * a.cos() - 0.2, 0.02, 0.55 * a.sin() + 0.45),
            ),
            uv_max: 2.0,
            motion: None,
            skin: None,
        };
        let (id, uploaded) = self
            .renderer
            .add_object(&mut self.scene, &stone)
            .map_err(err)?;
        self.uploaded = self.uploaded.max(uploaded);
        self.stones.push(id);
        if self.stones.len() > 3 {
            let old = self.stones.remove(0);
            self.scene.remove_object(old).map_err(err)?;
        }
        Ok(())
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
        // Frame n uses slot n % FRAMES_IN_FLIGHT (the engine's own frames
        // in flight are as many): the engine waited for frame n - 2, the
        // slot's previous user, before recording this one.
        let frame = FrameInput {
            slot: self.frame % FRAMES_IN_FLIGHT,
            view: &self.view,
            shading: &self.shading,
        };
        let targets = Targets {
            color: &self.color,
            depth: Some(&self.depth),
            aov: &[],
            area: Some(self.camera.viewport),
            depth_convention: self.camera.depth,
        };
        self.frame += 1;
        self.renderer
            .record_with(&mut cmd, &mut self.scene, &frame, &targets, Contents::Load)
            .map_err(|e| e.to_string())
        // cobble leaves colour in ColorAttachment and depth in
        // DepthAttachment: the layouts and stages the host expects.
    }
}

/// One engine frame: the box (when `draw_box`), then cobble's floor over
/// it (when `cobble` is given), waiting on cobble's last upload on the
/// device timeline; the engine's camera is `camera` (cobble's, when given).
pub fn frame(
    host: &Host,
    cobble: Option<&mut Cobble>,
    camera: &EngineCamera,
    draw_box: bool,
) -> Result<Output, String> {
    submit(host, 0, cobble, camera, draw_box)?;
    host.finish(0)
}

/// [`frame`] submitted into the engine's frame slot `slot` without waiting
/// for it (the engine waits for the slot's previous frame first).
pub fn submit(
    host: &Host,
    slot: usize,
    cobble: Option<&mut Cobble>,
    camera: &EngineCamera,
    draw_box: bool,
) -> Result<(), String> {
    let model = draw_box.then(box_model);
    let wait = cobble
        .as_ref()
        .map(|c| (c.renderer.device().timeline_semaphore(), c.uploaded.0));
    let mut recorded = Ok(());
    host.submit(slot, camera.view_proj(), model, wait, |cmd| {
        if let Some(c) = cobble {
            recorded = c.record(cmd);
        }
    })?;
    recorded
}

/// Frames the example runs, two in flight.
pub const FRAMES: usize = 8;

/// The example's run: [`FRAMES`] frames with [`HOST_FRAMES`] in flight,
/// adding a stepping stone before each frame after the first (and
/// removing the oldest beyond three); returns the last frame.
pub fn run(host: &Host, cobble: &mut Cobble, camera: &EngineCamera) -> Result<Output, String> {
    for n in 0..FRAMES {
        if n > 0 {
            cobble.step(n)?;
        }
        submit(host, n % HOST_FRAMES, Some(&mut *cobble), camera, true)?;
    }
    // The other slot's frame (the one before the last) completes first.
    host.finish((FRAMES - 2) % HOST_FRAMES)?;
    host.finish((FRAMES - 1) % HOST_FRAMES)
}

/// The flags (see the header).
fn parse_args(args: &[String]) -> Result<(String, EngineCamera), String> {
    let mut out = None;
    let mut camera = EngineCamera::default();
    let mut it = args.iter().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--out" => out = Some(value()?.clone()),
            "--depth" => {
                camera.depth = match value()?.as_str() {
                    "reverse-z" => DepthConvention::ReverseZ,
                    "standard" => DepthConvention::Standard,
                    v => return Err(format!("--depth: reverse-z or standard, got {v}")),
                }
            }
            "--projection" => {
                camera.projection = match value()?.as_str() {
                    "perspective" => Projection::Perspective,
                    "off-axis" => Projection::OffAxis,
                    "orthographic" => Projection::Orthographic,
                    v => {
                        return Err(format!(
                            "--projection: perspective, off-axis or orthographic, got {v}"
                        ))
                    }
                }
            }
            "--viewport" => {
                let v = value()?;
                let parts: Vec<u32> = v
                    .split(',')
                    .map(|p| p.trim().parse::<u32>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| format!("--viewport: X,Y,W,H in pixels, got {v}"))?;
                let [x, y, w, h] = parts[..] else {
                    return Err(format!("--viewport: X,Y,W,H in pixels, got {v}"));
                };
                if w == 0 || h == 0 || x + w > SIZE || y + h > SIZE {
                    return Err(format!(
                        "--viewport: {v} is not a non-empty rectangle inside {SIZE}×{SIZE}"
                    ));
                }
                camera.viewport = [x, y, w, h];
            }
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    Ok((out.ok_or("--out FILE.png is required")?, camera))
}

#[allow(dead_code)]
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (out, camera) = match parse_args(&args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!(
                "engine_integration: {e}\nusage: engine_integration --out FILE.png \
                 [--depth reverse-z|standard] [--projection perspective|off-axis|orthographic] \
                 [--viewport X,Y,W,H]"
            );
            std::process::exit(2);
        }
    };
    let validation = std::env::var("COBBLE_VALIDATION")
        .map(|v| !v.is_empty() && v != "0")
        .unwrap_or(false);
    let run = || -> Result<Arc<host::HostLog>, String> {
        let mut host =
            Host::with_depth(SIZE, validation, camera.depth == DepthConvention::ReverseZ)?;
        host.viewport = camera.viewport;
        let log = host.log.clone();
        let mut cobble = Cobble::new(&host, &floor(true), camera)?;
        let frame = run(&host, &mut cobble, &camera)?;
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
