//! `cobble bench`: the sweep of methods × sample counts × hard cases
//! (`sweep`) or, with `--lights`, the cost of lights (`lights`), or with
//! `--objects`, the cost of many objects (`objects`). This module checks
//! the arguments and opens the GPU for them.
//!
//! Invariant: arguments are checked before the GPU is opened; `--quick`
//! replaces the sample counts, size and frame count before the checks.
//! The output directory is among them: it is created and removed again
//! (`probe_out`), so one that cannot be created is a usage error (exit 2)
//! naming the path, and nothing is left behind.

pub mod lights;
pub mod objects;
pub mod sweep;

use std::path::{Path, PathBuf};

use anyhow::bail;
use cobble::scene::Scene;
use cobble::vk::InstanceDesc;
use cobble::Method;

use crate::args::MethodArg;
use crate::error::input;
use crate::gpu::{Gpu, LogSlot};

#[derive(clap::Args)]
pub struct Args {
    /// A scene file or a directory of them.
    #[arg(long, default_value = "data/hardcases")]
    scenes: PathBuf,
    /// Comma-separated methods (default: all).
    #[arg(long, value_delimiter = ',')]
    methods: Vec<MethodArg>,
    /// Comma-separated largest sample counts to sweep (each 2..=256;
    /// the same meaning as `render --samples`).
    #[arg(long, value_delimiter = ',', default_value = "8,16,32,64",
          value_parser = clap::value_parser!(u32).range(2..=256))]
    samples: Vec<u32>,
    /// Width and height of every render.
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Timed frames per configuration (the median is reported).
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// A CI-sized smoke run: 64², one timed frame, three scenes, q 16.
    #[arg(long)]
    quick: bool,
    /// Output directory (default bench/<date>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Turn the draw-level LOD off (docs/material.md, "Draw-level
    /// LOD"): every chunk is drawn with the method's pipeline.
    #[arg(long)]
    no_draw_lod: bool,
    /// The cost of lights instead (docs/lighting.md): the default scene
    /// (or the `--scenes` file) with 1, 2, 4 and 8 lights, shadow maps
    /// on and off, as ratios to 1 light without maps.
    #[arg(long)]
    lights: bool,
    /// The cost of many objects instead (docs/speed-vs-error.md, "Many
    /// objects"): for each comma-separated count (1..=100000), a grid of
    /// that many small spheres, measured in a process of its own.
    #[arg(long, value_delimiter = ',',
          value_parser = clap::value_parser!(u32).range(1..=objects::MAX_OBJECTS as i64))]
    objects: Vec<u32>,
    /// One count of `--objects`, measured in this process (what each of
    /// its processes runs).
    #[arg(long, hide = true,
          value_parser = clap::value_parser!(u32).range(1..=objects::MAX_OBJECTS as i64))]
    objects_one: Option<u32>,
    /// The FLIP image reference: `exact-4x` (`exact` at 4× the size in
    /// each axis, box-filtered down in linear light; method-independent),
    /// `exact-soft-4x` (the same with `exact-soft`'s penumbra) or
    /// `pom-secant-256` (the former one, at the bench size).
    #[arg(long, value_enum, default_value_t = sweep::Reference::Exact4x)]
    reference: sweep::Reference,
}

pub fn run(args: &Args, desc: &InstanceDesc, log: LogSlot) -> anyhow::Result<()> {
    let methods = if args.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        args.methods.iter().map(|m| m.0).collect()
    };
    let (mut samples, mut size, mut frames) = (args.samples.clone(), args.size, args.frames);
    if args.quick {
        samples = vec![16];
        size = 64;
        frames = 1;
    }
    if !(16..=4096).contains(&size) {
        bail!(input(format!("--size: must be in 16..=4096, got {size}")));
    }
    if frames == 0 || frames > 1000 {
        bail!(input(format!(
            "--frames: must be in 1..=1000, got {frames}"
        )));
    }
    let own_table = args.lights || !args.objects.is_empty() || args.objects_one.is_some();
    let out = match (&args.out, own_table) {
        (Some(dir), _) => Some(dir.clone()),
        (None, false) => Some(sweep::default_out()),
        (None, true) => None,
    };
    if let Some(dir) = &out {
        probe_out(dir)?;
    }
    if !args.objects.is_empty() && args.objects_one.is_none() {
        return objects::run(
            &args.objects,
            size,
            frames,
            desc.validation,
            args.out.as_deref(),
        )
        .map(|_| ());
    }
    let Gpu {
        mut renderer,
        cache,
    } = Gpu::open(desc, log)?;
    let run = on_gpu(&mut renderer, args, (size, frames), methods, samples, out);
    cache.save(renderer.device());
    run
}

/// The benchmarks that run on the one device `renderer` holds.
fn on_gpu(
    renderer: &mut cobble::Renderer,
    args: &Args,
    (size, frames): (u32, usize),
    methods: Vec<Method>,
    samples: Vec<u32>,
    out: Option<PathBuf>,
) -> anyhow::Result<()> {
    if let Some(n) = args.objects_one {
        return objects::run_one(renderer, n, size, frames);
    }
    if args.lights {
        let (scene, name) = if args.scenes.is_file() {
            let name = args
                .scenes
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy();
            (cobble::scene::load_scene(&args.scenes)?, name.into_owned())
        } else {
            (Scene::sidewalk(), "sidewalk".to_string())
        };
        return lights::run(renderer, &scene, &name, size, frames, args.out.as_deref()).map(|_| ());
    }
    let sweep = sweep::BenchArgs {
        scenes: args.scenes.clone(),
        methods,
        samples,
        size,
        frames,
        quick: args.quick,
        out,
        draw_lod: !args.no_draw_lod,
        reference: args.reference,
    };
    sweep::run(&sweep, renderer).map(|_| ())
}

/// Checks that the output directory `dir` can be created: creates it (and
/// any missing parents) and removes again what it created, so that a run
/// that fails later leaves nothing. An input error naming the path if not.
fn probe_out(dir: &Path) -> anyhow::Result<()> {
    crate::output::check_dir_creatable(dir, "--out").map_err(input)?;
    let mut missing = Vec::new();
    let mut p = dir;
    while !p.as_os_str().is_empty() && std::fs::symlink_metadata(p).is_err() {
        missing.push(p.to_path_buf());
        match p.parent() {
            Some(up) => p = up,
            None => break,
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        input(format!(
            "--out: {}: cannot create the directory: {e}",
            dir.display()
        ))
    })?;
    // Deepest first: each was created empty by this probe.
    for p in &missing {
        let _ = std::fs::remove_dir(p);
    }
    Ok(())
}
