//! `cobble view`: the desktop viewer. A winit window, a swapchain from
//! `cobble-vk`, the scene recorded by the same `Renderer::record` as the
//! offscreen path, an egui panel drawn over it, and the controls of
//! docs/viewer.md.
//!
//! Invariants: at most [`cobble::FRAMES_IN_FLIGHT`] frames are in flight
//! (the swapchain's acquire waits for the frame two back; the frame slot,
//! command buffer and timestamp pools are indexed by the same counter); a
//! zero-sized (minimised) window records nothing and the loop waits for
//! events instead of spinning; with `--frames` the animation clock
//! advances by exactly `1 / fps` per frame, so a screenshot is a pure
//! function of the arguments.

mod app;
mod camera;
mod gpu;
mod panel;
mod watch;

use std::path::PathBuf;

use anyhow::bail;
use cobble::vk::InstanceDesc;
use cobble::{Method, Quality};

use crate::args::{MethodArg, QualityArg};
use crate::error::input;
use crate::gpu::LogSlot;
use crate::output;

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML, glTF). Without one, the embedded default.
    scene: Option<PathBuf>,
    /// Built-in scene when no file is given: `sidewalk` (default) or `plane`.
    #[arg(long, default_value = "sidewalk")]
    builtin: String,
    /// Window width in pixels.
    #[arg(long, default_value_t = 1280)]
    width: u32,
    /// Window height in pixels.
    #[arg(long, default_value_t = 800)]
    height: u32,
    /// The parallax method to start with.
    #[arg(long, default_value_t = MethodArg(Method::default_method()))]
    method: MethodArg,
    /// Quality preset to start with.
    #[arg(long, default_value_t = QualityArg(Quality::High))]
    quality: QualityArg,
    /// Presentation mode (an unsupported one is an error listing the
    /// supported).
    #[arg(long, value_enum, default_value_t = PresentArg::Fifo)]
    present: PresentArg,
    /// Draw N frames then exit (the animation clock then steps by
    /// exactly 1/fps per frame).
    #[arg(long)]
    frames: Option<u64>,
    /// Animation frames per second of the fixed clock of `--frames`.
    #[arg(long, default_value_t = 60.0)]
    fps: f64,
    /// Write the last frame to this PNG (with `--frames`; F12 writes
    /// one at any time).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// A panel edit, applied before frame FRAME (default 0):
    /// `[MATERIAL.]KEY=VALUE[@FRAME]`, e.g. `depth_scale=0.1@10`,
    /// `method=pom`, `panel=off`; `open=FILE` opens a scene file as a drop
    /// on the window does, `reload=1` reloads the current one, `dialog=1`
    /// shows the file dialog as Ctrl+O and the panel's `open…` do.
    /// Repeatable.
    #[arg(long = "set", value_parser = parse_set)]
    set: Vec<(u64, String, String)>,
    /// Resize (and minimise) the window through 20+ sizes, one per
    /// frame: a swapchain recreation test.
    #[arg(long)]
    resize_storm: bool,
}

/// Checks the arguments, loads the scene, checks the `--set` script
/// against it, then opens the window.
pub fn run(cli: &Args, desc: &InstanceDesc, log: LogSlot) -> anyhow::Result<()> {
    let Args {
        scene: scene_path,
        builtin,
        width,
        height,
        method,
        quality,
        present,
        frames,
        fps,
        screenshot,
        set,
        resize_storm,
    } = cli;
    if !(1..=16384).contains(width) || !(1..=16384).contains(height) {
        bail!(input(format!(
            "--width/--height: must be in 1..=16384, got {width}x{height}"
        )));
    }
    if !(fps.is_finite() && *fps > 0.0 && *fps <= 1000.0) {
        bail!(input(format!("--fps: must be in (0, 1000], got {fps}")));
    }
    if frames == &Some(0) {
        bail!(input("--frames: must be at least 1"));
    }
    if let Some(s) = screenshot {
        output::check_extension(s, "png").map_err(|m| input(format!("--screenshot: {m}")))?;
        output::check_writable(s, "--screenshot").map_err(input)?;
    }
    let scene = super::load_or_builtin(scene_path.as_deref(), builtin)?;
    super::print_notes(&scene);
    let args = ViewArgs {
        title: match scene_path {
            Some(p) => format!("cobble — {}", p.display()),
            None => format!("cobble — {builtin}"),
        },
        width: *width,
        height: *height,
        method: method.0,
        quality: quality.0,
        present: *present,
        frames: *frames,
        fps: *fps,
        screenshot: screenshot.clone(),
        script: set.clone(),
        resize_storm: *resize_storm,
    };
    // Check the script against the scene before opening a window.
    let mut probe = probe_params(&args, &scene);
    for (_, k, v) in &args.script {
        match k.as_str() {
            "open" if !std::path::Path::new(v).is_file() => {
                bail!(input(format!("--set open={v}: no such file")))
            }
            "reload" if scene_path.is_none() => {
                bail!(input(
                    "--set reload: the built-in scene has no file to reload"
                ))
            }
            "open" | "reload" | "dialog" => {}
            _ => probe.set(k, v).map_err(input)?,
        }
    }
    app::run(&args, scene, scene_path.clone(), desc, log)
}

/// Presentation modes `--present` accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PresentArg {
    /// Vsync, never tears (always supported).
    Fifo,
    /// Vsync without blocking: the newest frame replaces a queued one.
    Mailbox,
    /// No vsync (may tear).
    Immediate,
}

/// What `cobble view` was asked for.
pub struct ViewArgs {
    /// The window title (the scene's name).
    pub title: String,
    pub width: u32,
    pub height: u32,
    pub method: Method,
    pub quality: Quality,
    pub present: PresentArg,
    /// Render this many frames, then exit.
    pub frames: Option<u64>,
    /// Animation frames per second of `--frames` (the fixed clock step).
    pub fps: f64,
    /// Write the last frame (or an F12 frame) here.
    pub screenshot: Option<PathBuf>,
    /// `(frame, key, value)` panel edits applied before that frame; the
    /// keys `open` (a file, as if dropped on the window) and `reload` (the
    /// current file, as when it changes on disk) act on the scene.
    pub script: Vec<(u64, String, String)>,
    /// Resize the window programmatically through a list of sizes.
    pub resize_storm: bool,
}

/// The `--set [MATERIAL.]KEY=VALUE[@FRAME]` syntax.
pub fn parse_set(s: &str) -> Result<(u64, String, String), String> {
    let (assign, frame) = match s.rsplit_once('@') {
        Some((a, f)) => (
            a,
            f.parse::<u64>()
                .map_err(|_| format!("`{f}` is not a frame number (KEY=VALUE@FRAME)"))?,
        ),
        None => (s, 0),
    };
    let (k, v) = assign
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not KEY=VALUE[@FRAME]"))?;
    if k.is_empty() {
        return Err(format!("`{s}`: empty key"));
    }
    Ok((frame, k.to_string(), v.to_string()))
}

/// The panel model the viewer starts with.
pub fn probe_params(args: &ViewArgs, scene: &cobble::scene::Scene) -> panel::Params {
    let materials = scene
        .materials
        .iter()
        .map(|m| (m.name.clone(), m.params.clone()))
        .collect();
    let mut params = panel::Params::new(args.method, args.quality, materials, scene.duration());
    params.exposure = scene.exposure;
    params
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_syntax() {
        assert_eq!(
            parse_set("sphere.depth_scale=0.1@12").unwrap(),
            (12, "sphere.depth_scale".into(), "0.1".into())
        );
        assert_eq!(
            parse_set("method=pom").unwrap(),
            (0, "method".into(), "pom".into())
        );
        assert!(parse_set("method").is_err());
        assert!(parse_set("=3").is_err());
        assert!(parse_set("a=b@x").is_err());
    }
}
