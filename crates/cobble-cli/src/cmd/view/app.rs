//! The viewer's event loop: window, input (camera, light, keys), the
//! animation clock, the panel, and when to draw, pause and exit.
//!
//! Invariants: nothing is drawn while the window has a zero extent, and
//! the loop then waits for events (no redraw requests, no spinning); any
//! error ends the loop and is returned by [`run`] after the GPU state is
//! dropped (idle first), so teardown is the same on every exit path. A
//! scene file dropped on the window (or `--set open=`) replaces the scene
//! with its own camera; a change on disk of the scene's files (polled:
//! `watch`) reloads it keeping the camera; a file that fails to load or
//! prepare is reported and the current scene stays.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use cobble::scene::Scene;
use cobble::vk::{InstanceDesc, Surface};
use cobble::{Shading, View};
use glam::Vec3;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, ModifiersState, PhysicalKey};
use winit::window::{Window, WindowId};

use super::camera::{CameraControl, LightControl};
use super::gpu::{write_png, ViewGpu};
use super::panel::{Params, Timings};
use super::watch::Watch;
use super::ViewArgs;
use crate::gpu::{Gpu, LogSlot};

/// The sizes `--resize-storm` steps through after each frame; `None` is a
/// minimise (the window reports a zero extent) for three frames.
fn storm_sizes(w: u32, h: u32) -> Vec<Option<(u32, u32)>> {
    let mut v = vec![
        Some((1, 1)),
        Some((w / 2, h / 3)),
        Some((37, 913)),
        None,
        Some((w, h)),
        Some((913, 37)),
        Some((2, 2)),
        Some((w + 64, h + 32)),
        None,
        Some((333, 222)),
    ];
    for i in 0..12u32 {
        v.push(Some((64 + 41 * i, 300 - 17 * i)));
    }
    v.push(Some((w, h)));
    v
}

struct App<'a> {
    args: &'a ViewArgs,
    desc: &'a InstanceDesc,
    log: LogSlot<'a>,
    scene: Scene,
    /// The scene's file (`None`: a built-in scene) and its watched files.
    scene_path: Option<PathBuf>,
    watch: Option<Watch>,
    last_poll: Instant,
    window: Option<Arc<Window>>,
    gpu: Option<ViewGpu>,
    egui_ctx: egui::Context,
    egui_state: Option<egui_winit::State>,
    params: Params,
    camera: CameraControl,
    light: LightControl,
    light_user: bool,
    timings: Timings,
    keys: HashSet<KeyCode>,
    modifiers: ModifiersState,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    last: Instant,
    fps: f32,
    drawn: u64,
    screenshot_now: bool,
    storm: Vec<Option<(u32, u32)>>,
    storm_step: usize,
    /// Frames left in a simulated minimise.
    minimised_for: u32,
    /// The window is hidden (minimised on X11): draw nothing.
    occluded: bool,
    /// The animation clock: `time = base + elapsed × speed` since the
    /// last edit of the time or speed (steps with `--frames`, wall time
    /// otherwise); `clock_last` is the time it last set.
    clock_base: f32,
    clock_steps: u64,
    clock_wall: f64,
    clock_speed: f32,
    clock_last: f32,
    error: Option<anyhow::Error>,
}

impl App<'_> {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn init(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let attrs = Window::default_attributes()
            .with_title(self.args.title.clone())
            .with_inner_size(PhysicalSize::new(self.args.width, self.args.height));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("creating the window")?,
        );
        let display = event_loop.display_handle()?.as_raw();
        let instance = Gpu::instance(self.desc, Some(display), self.log)?;
        // SAFETY: the window outlives the surface: the surface is dropped
        // with `gpu`, which is dropped before `window` (see `run`).
        let surface =
            unsafe { Surface::new(&instance, display, window.window_handle()?.as_raw())? };
        let size = window.inner_size();
        let opened = Gpu::on(instance, Some(&surface))?;
        let gpu = ViewGpu::new(
            opened,
            surface,
            &self.scene,
            &self.params,
            (size.width, size.height),
            self.args.present,
        )?;
        let max_side = gpu.device().adapter().max_image_dimension_2d as usize;
        self.egui_state = Some(egui_winit::State::new(
            self.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        ));
        self.gpu = Some(gpu);
        self.window = Some(window);
        Ok(())
    }

    fn size(&self) -> (u32, u32) {
        if self.minimised_for > 0 || self.occluded {
            return (0, 0);
        }
        let s = self
            .window
            .as_ref()
            .map_or(PhysicalSize::new(0, 0), |w| w.inner_size());
        (s.width, s.height)
    }

    /// The clock step: fixed with `--frames` (deterministic), wall time
    /// otherwise.
    fn advance_clock(&mut self) {
        let now = Instant::now();
        let wall = now.duration_since(self.last).as_secs_f32().min(0.25);
        self.last = now;
        if wall > 0.0 {
            self.fps = 0.9 * self.fps + 0.1 / wall;
        }
        self.fly(wall);
        // An edit of the time (panel, script) restarts the clock there.
        if self.params.time != self.clock_last || self.params.speed != self.clock_speed {
            self.clock_base = self.params.time;
            self.clock_steps = 0;
            self.clock_wall = 0.0;
            self.clock_speed = self.params.speed;
        }
        if !self.params.paused && self.drawn > 0 {
            self.clock_wall += wall as f64;
        }
        // Fixed steps with `--frames`: frame k of a run is at exactly
        // base + k · speed / fps (no accumulated rounding), the instant
        // `render --time` gives for the same k.
        let elapsed = match self.args.frames {
            Some(_) => self.clock_steps as f64 / self.args.fps,
            None => self.clock_wall,
        };
        let mut t = (self.clock_base as f64 + elapsed * self.params.speed as f64) as f32;
        let d = self.params.duration;
        if d > 0.0 && !(0.0..=d).contains(&t) {
            t = t.rem_euclid(d);
            self.clock_base = t;
            self.clock_steps = 0;
            self.clock_wall = 0.0;
        }
        self.params.time = t;
        self.clock_last = t;
    }

    fn fly(&mut self, dt: f32) {
        if self.camera.mode != super::camera::Mode::Fly {
            return;
        }
        let k = |c| self.keys.contains(&c) as i32 as f32;
        let local = Vec3::new(
            k(KeyCode::KeyD) - k(KeyCode::KeyA),
            k(KeyCode::KeyE) - k(KeyCode::KeyQ),
            k(KeyCode::KeyW) - k(KeyCode::KeyS),
        );
        let boost = if self.modifiers.shift_key() { 4.0 } else { 1.0 };
        let speed = self.camera.fly_speed() * boost;
        self.camera.fly(local, speed, dt);
    }

    fn key(&mut self, code: KeyCode, event_loop: &ActiveEventLoop) {
        let p = &mut self.params;
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::F1 => p.show_panel = !p.show_panel,
            KeyCode::F12 => self.screenshot_now = true,
            KeyCode::KeyO if self.modifiers.control_key() => self.open_dialog(),
            KeyCode::Space => p.paused = !p.paused,
            KeyCode::ArrowRight if p.paused => p.time += 1.0 / 60.0,
            KeyCode::ArrowLeft if p.paused => p.time = (p.time - 1.0 / 60.0).max(0.0),
            KeyCode::KeyM => p.next_method(self.modifiers.shift_key()),
            KeyCode::KeyG => p.next_quality(),
            KeyCode::KeyV => p.next_debug_view(),
            KeyCode::KeyH => p.toggle_shadows(),
            KeyCode::KeyR => {
                self.camera.reset();
                self.light_user = false;
            }
            KeyCode::Tab => self.camera.toggle_mode(),
            _ => {}
        }
    }

    /// Asks for a scene file (TOML, glTF, GLB, OBJ) with the desktop's
    /// file dialog (on Linux the XDG desktop portal, over D-Bus) and opens
    /// it as a drop on the window does; a cancelled dialog, or a desktop
    /// without a portal, leaves the scene as it is (with a line on
    /// stderr).
    fn open_dialog(&mut self) {
        let start = self
            .watch
            .as_ref()
            .and_then(|w| w.scene().parent().map(Path::to_path_buf));
        let mut dialog = rfd::FileDialog::new()
            .set_title("Open a scene")
            .add_filter("scenes", &["toml", "gltf", "glb", "obj"]);
        if let Some(dir) = start {
            dialog = dialog.set_directory(dir);
        }
        match dialog.pick_file() {
            Some(path) => self.load(&path, true),
            None => eprintln!(
                "viewer: no file opened (the dialog was cancelled, or the desktop has no file \
                 dialog portal: drop a file on the window instead)"
            ),
        }
    }

    /// Loads `path` and makes it the scene: its own camera and light when
    /// `fresh` (an opened file), the current ones otherwise (a reload).
    /// A file that fails to load or prepare is reported on stderr and the
    /// current scene stays.
    fn load(&mut self, path: &Path, fresh: bool) {
        let loaded = cobble::scene::load_scene(path)
            .map_err(anyhow::Error::from)
            .and_then(|scene| {
                let mut params = super::probe_params(self.args, &scene);
                // The viewer's own state carries over; the materials and
                // the exposure are the file's.
                params.method = self.params.method;
                params.quality = self.params.quality;
                params.debug_view = self.params.debug_view;
                params.show_panel = self.params.show_panel;
                params.paused = self.params.paused;
                params.speed = self.params.speed;
                params.time = self.params.time;
                if let Some(gpu) = self.gpu.as_mut() {
                    gpu.replace_scene(&scene, &params)?;
                }
                Ok((scene, params))
            });
        let (scene, params) = match loaded {
            Ok(l) => l,
            Err(e) => {
                eprintln!("viewer: {} not loaded: {e:#}", path.display());
                return;
            }
        };
        super::super::print_notes(&scene);
        self.watch = Some(Watch::of_scene(path, &scene));
        if fresh {
            self.camera = CameraControl::new(&scene.camera_at(0.0));
            self.light_user = false;
            if let Some(w) = &self.window {
                w.set_title(&format!("cobble — {}", path.display()));
            }
        }
        eprintln!(
            "viewer: {} {} ({} files watched)",
            if fresh { "opened" } else { "reloaded" },
            path.display(),
            self.watch.as_ref().map_or(0, Watch::count)
        );
        self.scene = scene;
        self.scene_path = Some(path.to_path_buf());
        self.params = params;
    }

    /// Reloads the scene when its files changed on disk: polled every
    /// frame with `--frames` (deterministic runs), else twice a second.
    fn poll_files(&mut self) {
        let due =
            self.args.frames.is_some() || self.last_poll.elapsed() >= Duration::from_millis(500);
        if !due {
            return;
        }
        self.last_poll = Instant::now();
        let changed = self.watch.as_mut().is_some_and(Watch::changed);
        if let (true, Some(p)) = (changed, self.scene_path.clone()) {
            self.load(&p, false);
        }
    }

    /// Applies the `--set` script's edits for frame `frame_no`.
    fn apply_script(&mut self, frame_no: u64) -> anyhow::Result<()> {
        let edits: Vec<(String, String)> = (self.args.script.iter())
            .filter(|(at, ..)| *at == frame_no)
            .map(|(_, k, v)| (k.clone(), v.clone()))
            .collect();
        for (k, v) in edits {
            match k.as_str() {
                "open" => self.load(Path::new(&v), true),
                "dialog" => self.open_dialog(),
                "reload" => {
                    if let Some(p) = self.scene_path.clone() {
                        self.load(&p, false);
                    }
                }
                _ => self.params.set(&k, &v).map_err(crate::error::input)?,
            }
        }
        Ok(())
    }

    /// The view at time `t`: the scene's lights, the viewer's camera and
    /// exposure, and the first directional light steered by the drag (or
    /// the drag following it).
    fn view_at(&mut self, t: f32) -> View {
        self.camera.follow(&self.scene.camera_at(t));
        let mut view = View::at(&self.scene, t);
        view.camera = self.camera.camera().into();
        view.exposure = self.params.exposure;
        let sun = view
            .lights
            .iter_mut()
            .find(|l| l.kind == cobble::scene::LightKind::Directional);
        if let Some(sun) = sun {
            if self.light_user {
                sun.direction = self.light.direction();
            } else {
                self.light = LightControl::from_direction(sun.direction);
            }
        }
        view
    }

    fn frame(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let frame_no = self.drawn;
        self.apply_script(frame_no)?;
        self.poll_files();
        self.advance_clock();
        let t = self.params.time;
        let (Some(window), Some(state)) = (self.window.clone(), self.egui_state.as_mut()) else {
            return Ok(());
        };
        let raw = state.take_egui_input(&window);
        let (timings, fps) = (&self.timings, self.fps);
        let params = &mut self.params;
        let mut out = self.egui_ctx.run_ui(raw, |ui| {
            params.ui(ui, timings, fps);
        });
        state.handle_platform_output(&window, std::mem::take(&mut out.platform_output));
        if self.params.take_open() {
            self.open_dialog();
        }

        let size = self.size();
        let view = self.view_at(t);
        let gpu = self.gpu.as_mut().expect("initialised with the window");
        gpu.queue_ui_textures(&mut out);
        if self.params.take_dirty() {
            for (i, (_, p)) in self.params.materials.iter().enumerate() {
                gpu.prepared.set_params(i, p.clone())?;
            }
        }
        gpu.prepared.pose(&self.scene, t);
        let shading = Shading {
            method: self.params.method,
            quality: self.params.quality,
            samples: None,
            debug_view: self.params.debug_view,
            draw_lod: true,
        };
        let last_frame = self.args.frames.is_some_and(|n| frame_no + 1 >= n)
            && self.storm_step >= self.storm.len();
        let want_shot = self.screenshot_now || (last_frame && self.args.screenshot.is_some());
        // The scene's viewport sits beside the panel.
        let left = (self.params.panel_right * out.pixels_per_point).ceil() as u32;
        let drawn = gpu.draw(size, left, &view, &shading, out, &self.egui_ctx, want_shot)?;
        let Some(super::gpu::Drawn {
            scene_ms,
            ui_ms,
            update_ms,
            shadow_ms,
            shot,
        }) = drawn
        else {
            // Nothing drawn: a simulated minimise counts down; a real one
            // waits for the resize event.
            if self.minimised_for > 0 {
                self.minimised_for -= 1;
                self.storm_next(&window);
            }
            return Ok(());
        };
        self.timings.push(scene_ms, ui_ms, update_ms, shadow_ms);
        self.drawn += 1;
        // The fixed clock counts frames drawn, not frames tried: a frame
        // the swapchain could not take does not move the animation.
        if !self.params.paused {
            self.clock_steps += 1;
        }
        if let Some(shot) = shot {
            self.screenshot_now = false;
            let path = self
                .args
                .screenshot
                .clone()
                .unwrap_or_else(|| format!("cobble-view-{}.png", self.drawn).into());
            write_png(&path, &shot)?;
            eprintln!("wrote {}", path.display());
        }
        self.storm_next(&window);
        if last_frame {
            event_loop.exit();
        }
        Ok(())
    }

    fn storm_next(&mut self, window: &Window) {
        if !self.args.resize_storm || self.minimised_for > 0 {
            return;
        }
        let Some(step) = self.storm.get(self.storm_step).copied() else {
            return;
        };
        self.storm_step += 1;
        match step {
            Some((w, h)) => {
                let _ = window.request_inner_size(PhysicalSize::new(w.max(1), h.max(1)));
                if let Some(g) = self.gpu.as_mut() {
                    g.resized();
                }
            }
            None => self.minimised_for = 3,
        }
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.init(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(window) = self.window.clone() else {
            return;
        };
        let consumed = self
            .egui_state
            .as_mut()
            .is_some_and(|s| s.on_window_event(&window, &event).consumed);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::DroppedFile(path) => self.load(&path, true),
            WindowEvent::Resized(_) => {
                if let Some(g) = self.gpu.as_mut() {
                    g.resized();
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            // X11 keeps a minimised window's size: its occlusion is the
            // signal to stop drawing.
            WindowEvent::Occluded(o) => self.occluded = o,
            WindowEvent::KeyboardInput { event, .. } if !consumed => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    match event.state {
                        ElementState::Pressed => {
                            if !event.repeat {
                                self.key(code, event_loop);
                            }
                            self.keys.insert(code);
                        }
                        ElementState::Released => {
                            self.keys.remove(&code);
                        }
                    }
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                if matches!(button, MouseButton::Left | MouseButton::Right) {
                    self.dragging = down && !consumed;
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = (position.x, position.y);
                if let (true, Some(last)) = (self.dragging, self.cursor) {
                    let (dx, dy) = ((p.0 - last.0) as f32, (p.1 - last.1) as f32);
                    if self.modifiers.control_key() || self.modifiers.alt_key() {
                        self.light.drag(dx, dy);
                        self.light_user = true;
                    } else {
                        self.camera.drag(dx, dy);
                    }
                }
                self.cursor = Some(p);
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                self.camera.zoom(steps);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(window) = &self.window else {
            return;
        };
        let (w, h) = self.size();
        if (w == 0 || h == 0) && self.minimised_for == 0 {
            // Minimised: wait for the next event instead of spinning.
            event_loop.set_control_flow(ControlFlow::Wait);
        } else {
            event_loop.set_control_flow(ControlFlow::Poll);
            window.request_redraw();
        }
    }
}

/// Opens the viewer on `scene` (loaded from `path`, if any: its files are
/// watched) and runs until the window closes, Escape, or `--frames`
/// frames were drawn.
pub fn run(
    args: &ViewArgs,
    scene: Scene,
    path: Option<PathBuf>,
    desc: &InstanceDesc,
    log: LogSlot,
) -> anyhow::Result<()> {
    let event_loop = EventLoop::new().map_err(|e| {
        crate::error::input(format!(
            "cannot open a window ({e}); is a display available (DISPLAY / WAYLAND_DISPLAY)? \
             Headless: run under xvfb-run (./tools/setup-debian.sh installs it)"
        ))
    })?;
    let params = super::probe_params(args, &scene);
    let light = scene
        .lights_at(0.0)
        .iter()
        .find(|l| l.kind == cobble::scene::LightKind::Directional)
        .map_or(Vec3::Y, |l| l.direction);
    let watch = path.as_deref().map(|p| Watch::of_scene(p, &scene));
    if let (Some(w), Some(p)) = (&watch, &path) {
        eprintln!("viewer: watching {} files of {}", w.count(), p.display());
    }
    let camera = CameraControl::new(&scene.camera_at(0.0));
    let mut app = App {
        args,
        desc,
        log,
        scene,
        scene_path: path,
        watch,
        last_poll: Instant::now(),
        window: None,
        gpu: None,
        egui_ctx: egui::Context::default(),
        egui_state: None,
        params,
        camera,
        light: LightControl::from_direction(light),
        light_user: false,
        timings: Timings::default(),
        keys: HashSet::new(),
        modifiers: ModifiersState::empty(),
        dragging: false,
        cursor: None,
        last: Instant::now(),
        fps: 60.0,
        drawn: 0,
        screenshot_now: false,
        storm: if args.resize_storm {
            storm_sizes(args.width, args.height)
        } else {
            Vec::new()
        },
        storm_step: 0,
        minimised_for: 0,
        occluded: false,
        clock_base: 0.0,
        clock_steps: 0,
        clock_wall: 0.0,
        clock_speed: 1.0,
        clock_last: 0.0,
        error: None,
    };
    let result = event_loop.run_app(&mut app);
    // Teardown in order: GPU state (idle first), then the window.
    let idle = app.gpu.as_ref().map(|g| g.idle());
    app.egui_state = None;
    app.gpu = None;
    app.window = None;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    result.context("event loop")?;
    if let Some(Err(e)) = idle {
        return Err(e);
    }
    Ok(())
}
