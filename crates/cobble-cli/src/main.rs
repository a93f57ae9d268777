//! The `cobble` command: `info` and `render`. It parses arguments, loads
//! scenes through `cobble-scene`, drives `cobble`'s renderer and writes
//! files; it holds no rendering logic.
//!
//! Exit codes: 0 success; 1 validation messages (with `--validation`) or a
//! failure while rendering; 2 usage errors, bad input and a missing Vulkan
//! driver.

mod bench;
mod output;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use cobble::renderer::View;
use cobble::scene::Scene;
use cobble::vk::{Device, Instance, InstanceDesc, ValidationLog, VkError};
use cobble::{Method, Quality, RenderOptions, Renderer};

#[derive(Parser)]
#[command(
    name = "cobble",
    version,
    about = "Practical dynamic parallax occlusion mapping on Vulkan"
)]
struct Cli {
    /// Enable the Vulkan validation layer with synchronization validation
    /// (also COBBLE_VALIDATION=1); any message makes the exit status 1.
    #[arg(long, global = true)]
    validation: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List Vulkan devices, their features and memory; with a scene, the
    /// GPU memory of each of its materials.
    Info {
        /// Scene file (TOML) to measure.
        scene: Option<PathBuf>,
    },
    /// Sweep methods × quality settings × hard cases: GPU time against
    /// error measured by the exact reference.
    Bench {
        /// A scene file or a directory of them.
        #[arg(long, default_value = "data/hardcases")]
        scenes: PathBuf,
        /// Comma-separated methods (default: all).
        #[arg(long)]
        methods: Option<String>,
        /// Comma-separated largest sample counts to sweep.
        #[arg(long, default_value = "8,16,32,64")]
        qualities: String,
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
    },
    /// Error metrics of an AOV EXR (from `render --aov`) against the exact
    /// reference, for the scene's first object.
    Evaluate {
        /// The scene the AOVs were rendered from.
        scene: PathBuf,
        /// The AOV EXR.
        #[arg(long)]
        aov: PathBuf,
    },
    /// Render a scene offscreen to a PNG.
    Render {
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
        /// Method: bump, pom, parallax, steep, relief, pom-dxsdk, pom-secant.
        #[arg(long, default_value = "pom-secant")]
        method: String,
        /// Override every material's sample range with the method's range
        /// for this largest sample count (1..=256).
        #[arg(long)]
        samples: Option<u32>,
        /// Quality preset: low, medium, high or ultra.
        #[arg(long, default_value = "high")]
        quality: String,
        /// Debug view: 0 shaded, 1 LOD weight, 2 steps, 3 hit depth.
        #[arg(long, default_value_t = 0)]
        debug_view: u32,
        /// Also write the AOVs as a float EXR with named channels.
        #[arg(long)]
        aov: Option<PathBuf>,
    },
}

/// An error that should exit with status 2 (bad input or environment).
#[derive(Debug)]
struct InputError(String);
impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

fn input(msg: impl Into<String>) -> anyhow::Error {
    InputError(msg.into()).into()
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let mut desc = InstanceDesc::from_env();
    desc.validation |= cli.validation;
    let mut log: Option<Arc<ValidationLog>> = None;
    let result = run(&cli, &desc, &mut log);
    let mut code = match &result {
        Ok(()) => 0u8,
        Err(e) => {
            eprintln!("error: {e:#}");
            if is_input_error(e) {
                2
            } else {
                1
            }
        }
    };
    if desc.validation {
        if let Some(log) = log {
            let (errors, warnings) = log.counts();
            if errors + warnings > 0 {
                eprintln!("{}", log.report());
                code = code.max(1);
            }
            eprintln!("validation: {errors} errors, {warnings} warnings");
        }
    }
    ExitCode::from(code)
}

fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<InputError>()
            || c.is::<cobble::scene::SceneError>()
            || matches!(
                c.downcast_ref::<VkError>(),
                Some(
                    VkError::NoLoader(_)
                        | VkError::NoDriver(_)
                        | VkError::NoSuitableDevice(_)
                        | VkError::DeviceNotFound(..)
                        | VkError::MissingFeature { .. }
                        | VkError::NoValidationLayer
                )
            )
            || matches!(
                c.downcast_ref::<cobble::RenderError>(),
                Some(cobble::RenderError::Material { .. } | cobble::RenderError::Option { .. })
            )
    })
}

fn run(cli: &Cli, desc: &InstanceDesc, log: &mut Option<Arc<ValidationLog>>) -> anyhow::Result<()> {
    match &cli.command {
        Command::Info { scene } => {
            let instance = Arc::new(Instance::new(desc)?);
            *log = Some(instance.log().clone());
            info(&instance)?;
            if let Some(path) = scene {
                let scene = cobble::scene::load_scene(path)?;
                let adapter = instance.choose_adapter()?;
                let device = Device::with_adapter(instance, adapter)?;
                let renderer = Renderer::new(device)?;
                let prepared = renderer.prepare(&scene)?;
                println!("scene {}", path.display());
                for (name, bytes) in prepared.material_memory() {
                    println!(
                        "  material {name}: {:.2} MiB GPU memory",
                        bytes as f64 / (1024.0 * 1024.0)
                    );
                }
            }
            Ok(())
        }
        Command::Bench {
            scenes,
            methods,
            qualities,
            size,
            frames,
            quick,
            out,
        } => {
            let methods = match methods {
                None => Method::ALL.to_vec(),
                Some(list) => list
                    .split(',')
                    .map(|m| {
                        Method::parse(m.trim())
                            .ok_or_else(|| input(format!("--methods: unknown method `{m}`")))
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?,
            };
            let mut qualities = qualities
                .split(',')
                .map(|q| match q.trim().parse::<u32>() {
                    Ok(v) if (2..=256).contains(&v) => Ok(v),
                    _ => Err(input(format!(
                        "--qualities: `{q}` is not a sample count in 2..=256"
                    ))),
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            let (mut size, mut frames) = (*size, *frames);
            if *quick {
                qualities = vec![16];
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
            let instance = Arc::new(Instance::new(desc)?);
            *log = Some(instance.log().clone());
            let adapter = instance.choose_adapter()?;
            let device = Device::with_adapter(instance, adapter)?;
            let mut renderer = Renderer::new(device)?;
            let args = bench::BenchArgs {
                scenes: scenes.clone(),
                methods,
                qualities,
                size,
                frames,
                quick: *quick,
                out: out.clone(),
            };
            bench::run(&args, &mut renderer).map(|_| ())
        }
        Command::Evaluate { scene, aov } => {
            let scene = cobble::scene::load_scene(scene)?;
            let channels = cobble_truth::metrics::read_exr_channels(aov).map_err(input)?;
            let get = |n: &str| {
                channels
                    .iter()
                    .find(|(c, _)| c == n)
                    .map(|(_, v)| v.as_slice())
            };
            for n in cobble::AOV_CHANNELS {
                if get(n).is_none() {
                    bail!(input(format!(
                        "{}: missing AOV channel `{n}`",
                        aov.display()
                    )));
                }
            }
            let material = &scene.materials[scene.objects[0].material];
            let px = cobble_truth::metrics::samples_from_channels(
                get,
                1.0,
                material.params.lod_threshold,
            );
            let field = cobble_truth::HeightField::of_material(material);
            let r =
                cobble_truth::metrics::evaluate(&field, material.params.depth_scale as f64, &px);
            println!("pixels {}", r.pixels);
            for (name, s) in [
                ("texel", r.texel),
                ("depth", r.depth),
                ("visibility", r.visibility),
            ] {
                println!(
                    "{name:<10} p50 {:.4} p95 {:.4} p99 {:.4} max {:.4} mean {:.4}",
                    s.p50, s.p95, s.p99, s.max, s.mean
                );
            }
            println!("wrong layer {:.4}", r.wrong_layer);
            Ok(())
        }
        Command::Render {
            scene: scene_path,
            builtin,
            out,
            width,
            height,
            method,
            samples,
            quality,
            debug_view,
            aov,
        } => {
            let opts = RenderOptions {
                width: *width,
                height: *height,
                method: Method::parse(method).ok_or_else(|| {
                    let names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
                    input(format!(
                        "--method: unknown method `{method}` (expected one of {})",
                        names.join(", ")
                    ))
                })?,
                samples: *samples,
                quality: Quality::parse(quality).ok_or_else(|| {
                    input(format!(
                        "--quality: unknown preset `{quality}` (expected low, medium, high or ultra)"
                    ))
                })?,
                aov: aov.is_some(),
                debug_view: *debug_view,
            };
            opts.validate().map_err(|e| input(format!("{e}")))?;
            output::check_extension(out, "png").map_err(|m| input(format!("--out: {m}")))?;
            if let Some(a) = aov {
                output::check_extension(a, "exr").map_err(|m| input(format!("--aov: {m}")))?;
            }
            let scene = match (scene_path, builtin.as_str()) {
                (Some(p), _) => cobble::scene::load_scene(p)?,
                (None, "sidewalk") => Scene::sidewalk(),
                (None, "plane") => Scene::plane(),
                (None, other) => bail!(input(format!(
                    "--builtin: unknown scene `{other}` (expected sidewalk or plane)"
                ))),
            };
            for n in &scene.notes {
                eprintln!("note: {n}");
            }
            let instance = Arc::new(Instance::new(desc)?);
            *log = Some(instance.log().clone());
            let adapter = instance.choose_adapter()?;
            let device = Device::with_adapter(instance, adapter)?;
            let mut renderer = Renderer::new(device)?;
            let prepared = renderer.prepare(&scene)?;
            let frame = renderer
                .render(&prepared, &View::of(&scene), &opts)
                .context("rendering")?;
            output::write_png(out, frame.width, frame.height, &frame.rgba8)?;
            if let (Some(path), Some(a)) = (aov, frame.aov.as_ref()) {
                output::write_aov_exr(path, a)?;
            }
            eprintln!(
                "wrote {} ({}x{}, {} on {}, GPU {:.2} ms)",
                out.display(),
                frame.width,
                frame.height,
                opts.method.name(),
                renderer.device().adapter().name,
                frame.gpu_ms
            );
            Ok(())
        }
    }
}

fn info(instance: &Instance) -> anyhow::Result<()> {
    println!("Vulkan loader {}", instance.loader_version());
    for a in instance.adapters()? {
        println!(
            "device {}: {} ({:?}), Vulkan {}, driver {} ({:#x})",
            a.index,
            a.name,
            a.device_type,
            a.api_string(),
            a.driver_name,
            a.driver_version
        );
        for (name, ok) in &a.features {
            println!("  {:<24} {}", name, if *ok { "present" } else { "ABSENT" });
        }
        println!(
            "  timestamp period        {} ns{}",
            a.timestamp_period_ns,
            if a.timestamps_on_graphics {
                ""
            } else {
                " (no timestamps on graphics)"
            }
        );
        for (i, (size, local)) in a.heaps.iter().enumerate() {
            println!(
                "  heap {i}: {:.1} MiB{}",
                *size as f64 / (1024.0 * 1024.0),
                if *local { " device-local" } else { "" }
            );
        }
        println!(
            "  suitable for cobble     {}",
            if a.suitable() { "yes" } else { "no" }
        );
    }
    Ok(())
}
