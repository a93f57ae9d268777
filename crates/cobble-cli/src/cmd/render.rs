//! `cobble render`: a scene (a file or a built-in) rendered offscreen to a
//! PNG, optionally with its AOVs as EXR, at one time or for a range of
//! animation frames, with per-pass GPU timings on request.
//!
//! Invariants: every output path (all frames' directories, by the first
//! frame's) is checked before the GPU is opened; each frame's files appear
//! together or not at all (`output::Staged`).

use std::path::PathBuf;

use anyhow::{bail, Context};
use cobble::scene::Scene;
use cobble::vk::{Device, InstanceDesc};
use cobble::View;
use cobble::{PreparedScene, RenderOptions, Renderer};

use crate::args::{MethodArg, QualityArg};
use crate::error::input;
use crate::frames::{self, Shots};
use crate::gpu::{Gpu, LogSlot};
use crate::output;
use cobble::{Method, Quality};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML). Without one, the embedded default is rendered.
    scene: Option<PathBuf>,
    /// Built-in scene when no file is given: `sidewalk` (default) or `plane`.
    #[arg(long, default_value = "sidewalk")]
    builtin: String,
    /// Output PNG.
    #[arg(long, default_value = "cobble.png")]
    out: PathBuf,
    #[arg(long, default_value_t = 1024)]
    width: u32,
    #[arg(long, default_value_t = 768)]
    height: u32,
    /// The parallax method.
    #[arg(long, default_value_t = MethodArg(Method::default_method()))]
    method: MethodArg,
    /// Override every material's sample range with the method's range
    /// for this largest sample count (1..=256).
    #[arg(long)]
    samples: Option<u32>,
    /// Quality preset.
    #[arg(long, default_value_t = QualityArg(Quality::High))]
    quality: QualityArg,
    /// Debug view: 0 shaded, 1 LOD weight, 2 steps heat map, 3 hit
    /// depth, 4 the first light's visibility (self-shadow ray and shadow
    /// map).
    #[arg(long, default_value_t = 0)]
    debug_view: u32,
    /// No shadow maps: lights keep their self-shadow rays only
    /// (docs/lighting.md).
    #[arg(long)]
    no_shadow_maps: bool,
    /// Also write the AOVs as a float EXR with named channels.
    #[arg(long)]
    aov: Option<PathBuf>,
    /// Render the scene's animation at this time, in seconds.
    #[arg(long, conflicts_with = "frames")]
    time: Option<f32>,
    /// Render frames A to B inclusive (frame k at time k / fps), to
    /// `--out` (and `--aov`) with a run of `#` replaced by the frame
    /// number, zero-padded: `--frames 0..47 --out shot_####.png`.
    #[arg(long, value_parser = frames::parse_range)]
    frames: Option<frames::FrameRange>,
    /// Frames per second of `--frames`.
    #[arg(long, default_value_t = 24.0)]
    fps: f64,
    /// Print each frame's GPU time per pass (the scene pass and the
    /// dynamic height update, from the frame's timestamps) and the
    /// chunks drawn, one line per frame on stdout.
    #[arg(long)]
    timings: bool,
}

pub fn run(args: &Args, desc: &InstanceDesc, log: LogSlot) -> anyhow::Result<()> {
    let opts = RenderOptions {
        width: args.width,
        height: args.height,
        method: args.method.0,
        samples: args.samples,
        quality: args.quality.0,
        aov: args.aov.is_some(),
        read_depth: false,
        debug_view: args.debug_view,
        shadow_maps: !args.no_shadow_maps,
        ..Default::default()
    };
    opts.validate().map_err(|e| input(format!("{e}")))?;
    let shots = Shots::new(
        args.time,
        args.frames,
        args.fps,
        &args.out,
        args.aov.as_deref(),
    )
    .map_err(input)?;
    check_outputs(&shots)?;
    let scene = super::load_or_builtin(args.scene.as_deref(), &args.builtin)?;
    super::print_notes(&scene);
    let Gpu {
        mut renderer,
        cache,
    } = Gpu::open(desc, log)?;
    let started = std::time::Instant::now();
    let mut prepared = renderer.prepare(&scene, &opts).with_context(|| {
        args.scene
            .as_ref()
            .map_or("the built-in scene".into(), |p| p.display().to_string())
    })?;
    if args.timings {
        println!(
            "prepare {:.1} ms (CPU wall time: uploads, pipelines), pipeline cache {}",
            started.elapsed().as_secs_f64() * 1e3,
            cache.start()
        );
    }
    let progress = shots.progress();
    for shot in shots.iter() {
        let msg = render_shot(
            &mut renderer,
            &mut prepared,
            &scene,
            &opts,
            &shot,
            args.timings,
        )?;
        match &progress {
            // A bar on a terminal; one line per frame otherwise.
            Some(bar) if !bar.is_hidden() => {
                bar.set_message(msg);
                bar.inc(1);
            }
            _ => eprintln!("{msg}"),
        }
    }
    if let Some(bar) = progress {
        bar.finish();
    }
    cache.save(renderer.device());
    Ok(())
}

/// Checks the output paths; the first frame's paths check the
/// directories of all.
fn check_outputs(shots: &Shots) -> anyhow::Result<()> {
    for shot in shots.iter().take(1) {
        output::check_extension(&shot.out, "png").map_err(|m| input(format!("--out: {m}")))?;
        output::check_writable(&shot.out, "--out").map_err(input)?;
        if let Some(a) = &shot.aov {
            output::check_extension(a, "exr").map_err(|m| input(format!("--aov: {m}")))?;
            output::check_writable(a, "--aov").map_err(input)?;
            if *a == shot.out {
                bail!(input("--aov and --out name the same file"));
            }
        }
    }
    Ok(())
}

/// Renders and writes one shot (printing its timings when asked); returns
/// the line that reports it.
fn render_shot(
    renderer: &mut Renderer,
    prepared: &mut PreparedScene,
    scene: &Scene,
    opts: &RenderOptions,
    shot: &frames::Shot,
    timings: bool,
) -> anyhow::Result<String> {
    prepared.pose(scene, shot.time);
    let frame = renderer
        .render(prepared, &View::at(scene, shot.time), opts)
        .with_context(|| format!("rendering {}", shot.out.display()))?;
    // Each frame's files appear together or not at all.
    let mut files = output::Staged::default();
    files.png(&shot.out, frame.width, frame.height, &frame.rgba8)?;
    if let (Some(path), Some(a)) = (&shot.aov, frame.aov.as_ref()) {
        files.aov_exr(path, a)?;
    }
    files.commit()?;
    let msg = format!(
        "wrote {} ({}x{}, t {:.4} s, {} on {}, GPU {:.2} ms)",
        shot.out.display(),
        frame.width,
        frame.height,
        shot.time,
        opts.method.name(),
        renderer.device().adapter().name,
        frame.gpu_ms
    );
    if timings {
        println!(
            "{}",
            timing_line(&shot.out, &frame, prepared, renderer.device())
        );
    }
    Ok(msg)
}

/// `render --timings`: the GPU time of each pass of `frame` and the chunks
/// the frame drew (how many with the bump pipeline, docs/material.md,
/// "Draw-level LOD").
fn timing_line(
    out: &std::path::Path,
    frame: &cobble::Frame,
    prepared: &cobble::PreparedScene,
    device: &Device,
) -> String {
    let stats = prepared.last_frame_stats();
    let (scene, update) = if !device.adapter().timestamps_on_graphics {
        ("unavailable".to_string(), "unavailable".to_string())
    } else if prepared.is_dynamic() {
        (
            format!("{:.3} ms", frame.gpu_ms),
            format!("{:.3} ms", frame.update_ms),
        )
    } else {
        (
            format!("{:.3} ms", frame.gpu_ms),
            "none (static)".to_string(),
        )
    };
    let (tiles, size) = prepared.shadow_tiles();
    let shadows = if tiles == 0 {
        "none".to_string()
    } else if !device.adapter().timestamps_on_graphics {
        "unavailable".to_string()
    } else {
        format!("{:.3} ms ({tiles} tiles of {size}²)", frame.shadow_ms)
    };
    format!(
        "timings {}: scene pass {scene}, shadow maps {shadows}, dynamic update {update}, chunks {} ({} bump), draws {} (shadow maps {})",
        out.display(),
        stats.chunks,
        stats.bump_chunks,
        stats.draws,
        stats.caster_calls
    )
}
