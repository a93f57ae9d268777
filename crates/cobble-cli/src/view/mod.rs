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

use std::path::PathBuf;
use std::sync::Arc;

use cobble::vk::{InstanceDesc, ValidationLog};
use cobble::{Method, Quality};

pub use app::run;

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
    /// `(frame, key, value)` panel edits applied before that frame.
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

/// Where the validation log of the run goes (set once the instance exists).
pub type LogSlot<'a> = &'a mut Option<Arc<ValidationLog>>;

/// The instance description for a window on `display`.
fn instance_desc(
    base: &InstanceDesc,
    display: raw_window_handle::RawDisplayHandle,
) -> anyhow::Result<InstanceDesc> {
    let mut desc = base.clone();
    desc.extensions
        .extend(cobble::vk::Surface::required_extensions(display)?);
    Ok(desc)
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
