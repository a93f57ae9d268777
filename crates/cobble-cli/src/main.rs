//! The `cobble` command: `info`, `render`, `bench` and `evaluate`. It
//! parses arguments, loads scenes through `cobble-scene`, drives `cobble`'s
//! renderer and writes files; it holds no rendering logic.
//!
//! Exit codes: 0 success; 1 validation messages (with `--validation`) or a
//! failure while rendering; 2 usage errors, bad input and a missing Vulkan
//! driver.

mod bench;
mod bench_lights;
mod frames;
mod output;
mod view;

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
    /// Sweep methods × sample counts × hard cases: GPU time against
    /// error measured by the exact reference.
    Bench {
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
        /// The FLIP image reference: `exact-4x` (`exact` at 4× the size in
        /// each axis, box-filtered down in linear light; method-independent),
        /// `exact-soft-4x` (the same with `exact-soft`'s penumbra) or
        /// `pom-secant-256` (the former one, at the bench size).
        #[arg(long, value_enum, default_value_t = bench::Reference::Exact4x)]
        reference: bench::Reference,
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
    /// Open the desktop viewer (docs/viewer.md): orbit/fly camera, light
    /// drag, a parameter panel, animation playback, GPU timings.
    View {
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
        #[arg(long, value_enum, default_value_t = view::PresentArg::Fifo)]
        present: view::PresentArg,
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
        /// `method=pom`, `panel=off`. Repeatable.
        #[arg(long = "set", value_parser = view::parse_set)]
        set: Vec<(u64, String, String)>,
        /// Resize (and minimise) the window through 20+ sizes, one per
        /// frame: a swapchain recreation test.
        #[arg(long)]
        resize_storm: bool,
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
    },
}

/// Implements clap's `ValueEnum` for a newtype over one of `cobble`'s
/// enums (which stay free of clap): the values and their help come from
/// the enum's own `ALL`, `name` and `summary`, so `--help` lists them and a
/// typo is answered with the list.
macro_rules! value_enum {
    ($arg:ident, $inner:ty) => {
        #[derive(Clone, Copy, Debug)]
        struct $arg($inner);

        impl clap::ValueEnum for $arg {
            fn value_variants<'a>() -> &'a [Self] {
                static ALL: std::sync::LazyLock<Vec<$arg>> =
                    std::sync::LazyLock::new(|| <$inner>::ALL.iter().map(|v| $arg(*v)).collect());
                &ALL
            }

            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(self.0.name()).help(self.0.summary()))
            }
        }

        impl std::fmt::Display for $arg {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.0.name())
            }
        }
    };
}

value_enum!(MethodArg, Method);
value_enum!(QualityArg, Quality);

/// An error that should exit with status 2 (bad input or environment).
#[derive(Debug)]
struct InputError(String);
impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

pub(crate) fn input(msg: impl Into<String>) -> anyhow::Error {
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
                c.downcast_ref::<VkError>(),
                Some(VkError::ImageLimit { .. })
            )
            || match c.downcast_ref::<cobble::RenderError>() {
                Some(
                    cobble::RenderError::Material { .. }
                    | cobble::RenderError::Option { .. }
                    | cobble::RenderError::Limit { .. },
                ) => true,
                Some(cobble::RenderError::Texture { error, .. }) => {
                    matches!(**error, VkError::ImageLimit { .. })
                }
                _ => false,
            }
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
                let mut renderer = Renderer::new(device)?;
                let prepared = renderer
                    .prepare(&scene, &RenderOptions::default())
                    .with_context(|| path.display().to_string())?;
                let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
                println!("scene {}", path.display());
                for m in prepared.material_memory() {
                    let shared = if m.shared_with.is_empty() {
                        String::new()
                    } else {
                        format!(
                            " ({:.2} MiB shared with {})",
                            mib(m.shared_bytes),
                            m.shared_with.join(", ")
                        )
                    };
                    println!(
                        "  material {}: {:.2} MiB GPU memory{shared}",
                        m.name,
                        mib(m.bytes)
                    );
                    if let Some(mat) = scene.materials.iter().find(|x| x.name == m.name) {
                        print_texel_memory(mat, m.bytes);
                    }
                }
                println!(
                    "  textures in all: {:.2} MiB (shared images counted once)",
                    mib(prepared.texture_bytes())
                );
            }
            Ok(())
        }
        Command::Bench {
            scenes,
            methods,
            samples,
            size,
            frames,
            quick,
            out,
            no_draw_lod,
            lights,
            reference,
        } => {
            let methods = if methods.is_empty() {
                Method::ALL.to_vec()
            } else {
                methods.iter().map(|m| m.0).collect()
            };
            let mut samples = samples.clone();
            let (mut size, mut frames) = (*size, *frames);
            if *quick {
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
            let instance = Arc::new(Instance::new(desc)?);
            *log = Some(instance.log().clone());
            let adapter = instance.choose_adapter()?;
            let device = Device::with_adapter(instance, adapter)?;
            let mut renderer = Renderer::new(device)?;
            if *lights {
                let (scene, name) = if scenes.is_file() {
                    let name = scenes.file_stem().unwrap_or_default().to_string_lossy();
                    (cobble::scene::load_scene(scenes)?, name.into_owned())
                } else {
                    (Scene::sidewalk(), "sidewalk".to_string())
                };
                return bench_lights::run(
                    &mut renderer,
                    &scene,
                    &name,
                    size,
                    frames,
                    out.as_deref(),
                )
                .map(|_| ());
            }
            let args = bench::BenchArgs {
                scenes: scenes.clone(),
                methods,
                samples,
                size,
                frames,
                quick: *quick,
                out: out.clone(),
                draw_lod: !*no_draw_lod,
                reference: *reference,
            };
            bench::run(&args, &mut renderer).map(|_| ())
        }
        Command::Evaluate { scene, aov } => {
            let scene = cobble::scene::load_scene(scene)?;
            let aov_path = aov;
            let aov = cobble::Aov::read_exr(aov_path).map_err(|e| input(e.to_string()))?;
            let material = &scene.materials[scene.objects[0].material];
            let px = cobble_truth::metrics::samples(&aov, 1.0, material.params.lod_threshold);
            check_aov_matches(&scene, &aov, &px)
                .map_err(|m| input(format!("{}: {m}", aov_path.display())))?;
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
            if r.skipped > 0 {
                println!(
                    "skipped {} (non-finite rays, or rays the exact walk cannot bound)",
                    r.skipped
                );
            }
            Ok(())
        }
        Command::View {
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
        } => {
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
                output::check_extension(s, "png")
                    .map_err(|m| input(format!("--screenshot: {m}")))?;
                output::check_writable(s, "--screenshot").map_err(input)?;
            }
            let scene = load_or_builtin(scene_path.as_deref(), builtin)?;
            for n in &scene.notes {
                eprintln!("note: {n}");
            }
            let args = view::ViewArgs {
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
            let mut probe = view::probe_params(&args, &scene);
            for (_, k, v) in &args.script {
                probe.set(k, v).map_err(input)?;
            }
            view::run(&args, &scene, desc, log)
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
            no_shadow_maps,
            aov,
            time,
            frames,
            fps,
            timings,
        } => {
            let opts = RenderOptions {
                width: *width,
                height: *height,
                method: method.0,
                samples: *samples,
                quality: quality.0,
                aov: aov.is_some(),
                read_depth: false,
                debug_view: *debug_view,
                shadow_maps: !*no_shadow_maps,
                ..Default::default()
            };
            opts.validate().map_err(|e| input(format!("{e}")))?;
            let shots =
                frames::Shots::new(*time, *frames, *fps, out, aov.as_deref()).map_err(input)?;
            for shot in shots.iter().take(1) {
                // Checking the first frame's paths checks the directories of all.
                output::check_extension(&shot.out, "png")
                    .map_err(|m| input(format!("--out: {m}")))?;
                output::check_writable(&shot.out, "--out").map_err(input)?;
                if let Some(a) = &shot.aov {
                    output::check_extension(a, "exr").map_err(|m| input(format!("--aov: {m}")))?;
                    output::check_writable(a, "--aov").map_err(input)?;
                    if *a == shot.out {
                        bail!(input("--aov and --out name the same file"));
                    }
                }
            }
            let scene = load_or_builtin(scene_path.as_deref(), builtin)?;
            for n in &scene.notes {
                eprintln!("note: {n}");
            }
            let instance = Arc::new(Instance::new(desc)?);
            *log = Some(instance.log().clone());
            let adapter = instance.choose_adapter()?;
            let device = Device::with_adapter(instance, adapter)?;
            let mut renderer = Renderer::new(device)?;
            let mut prepared = renderer.prepare(&scene, &opts).with_context(|| {
                scene_path
                    .as_ref()
                    .map_or("the built-in scene".into(), |p| p.display().to_string())
            })?;
            let progress = shots.progress();
            for shot in shots.iter() {
                prepared.pose(&scene, shot.time);
                let frame = renderer
                    .render(&mut prepared, &View::at(&scene, shot.time), &opts)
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
                if *timings {
                    println!(
                        "{}",
                        timing_line(&shot.out, &frame, &prepared, renderer.device())
                    );
                }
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
            Ok(())
        }
    }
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
        "timings {}: scene pass {scene}, shadow maps {shadows}, dynamic update {update}, chunks {} ({} bump)",
        out.display(),
        stats.chunks,
        stats.bump_chunks
    )
}

/// The scene file, or the built-in scene `builtin` without one.
fn load_or_builtin(path: Option<&std::path::Path>, builtin: &str) -> anyhow::Result<Scene> {
    Ok(match (path, builtin) {
        (Some(p), _) => cobble::scene::load_scene(p)?,
        (None, "sidewalk") => Scene::sidewalk(),
        (None, "plane") => Scene::plane(),
        (None, other) => bail!(input(format!(
            "--builtin: unknown scene `{other}` (expected sidewalk or plane)"
        ))),
    })
}

/// Whether an AOV file can have been rendered from `scene`: every object id
/// it holds is one of the scene's, its first object covers pixels, and
/// their (finite) entry UVs lie in the range of that object's mesh UVs.
fn check_aov_matches(
    scene: &Scene,
    aov: &cobble::Aov,
    first: &[cobble_truth::metrics::PixelSample],
) -> Result<(), String> {
    let ids = aov.channel(cobble::aov::OBJECT).unwrap_or(&[]);
    let objects = scene.objects.len();
    if let Some(bad) = ids
        .iter()
        .find(|&&id| !(id >= 0.0 && id <= objects as f32 && id.fract() == 0.0))
    {
        return Err(format!(
            "holds object id {bad}, but the scene has {objects} object(s): rendered from another scene?"
        ));
    }
    if first.is_empty() {
        return Err("no pixel shows the scene's first object below its LOD threshold: rendered from another scene or view?".into());
    }
    // Entry UVs interpolate the mesh's vertex UVs: they lie in their box.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &scene.objects[0].mesh.vertices {
        for k in 0..2 {
            lo[k] = lo[k].min(v.uv[k] as f64);
            hi[k] = hi[k].max(v.uv[k] as f64);
        }
    }
    let slack = 1e-3 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    let outside = first
        .iter()
        // Non-finite rays are the exact walk's to skip and count.
        .filter(|p| p.entry.iter().all(|t| t.is_finite()))
        .filter(|p| (0..2).any(|k| !(p.entry[k] >= lo[k] - slack && p.entry[k] <= hi[k] + slack)))
        .count();
    if outside > 0 {
        return Err(format!(
            "{outside} pixel(s) of the first object enter outside its mesh's UV range: rendered from another scene?"
        ));
    }
    Ok(())
}

/// One GPU image of a material, as `cobble::texture` and `cobble::dynamic`
/// create it (formats documented there: height R8 or R16 UNORM from the
/// source, R32F for a dynamic field; normal RGBA8 UNORM, derived at the
/// height map's size when absent; albedo RGBA8 sRGB; all with full mip
/// chains; the max pyramid R32F over the levels that halve exactly).
struct TexelImage {
    label: &'static str,
    format: &'static str,
    bytes: u64,
    /// Mip-0 size.
    size: (u32, u32),
}

/// The images of `m` and the height map's mip-0 texel count. Computed
/// here from the loaded material and those formats, since the prepared
/// scene exposes only each material's byte total
/// (`PreparedScene::material_memory`), not its images.
fn texel_images(m: &cobble::scene::Material) -> (u64, Vec<TexelImage>) {
    use cobble::scene::images::HeightData;
    use cobble::vk::{vk, ImageDesc};
    let bytes = |format: vk::Format, w: u32, h: u32, mips: u32| {
        cobble::vk::conv::image_bytes(format, w, h, mips).unwrap_or(0)
    };
    let full = |format, w, h| bytes(format, w, h, ImageDesc::full_mips(w, h));
    let (w, h, height) = match &m.dynamic {
        Some(d) => (
            d.size,
            d.size,
            TexelImage {
                label: "height",
                format: "R32F",
                bytes: full(vk::Format::R32_SFLOAT, d.size, d.size),
                size: (d.size, d.size),
            },
        ),
        None => {
            let (format, name) = match m.height.data {
                HeightData::U8(_) => (vk::Format::R8_UNORM, "R8"),
                HeightData::U16(_) => (vk::Format::R16_UNORM, "R16"),
            };
            let (w, h) = (m.height.width, m.height.height);
            let bytes = full(format, w, h);
            (
                w,
                h,
                TexelImage {
                    label: "height",
                    format: name,
                    bytes,
                    size: (w, h),
                },
            )
        }
    };
    let (nw, nh) = match (&m.normal, &m.dynamic) {
        (Some(n), None) => (n.width, n.height),
        _ => (w, h),
    };
    let mut v = if m.params.packed {
        // One RGBA8 texture holds both (docs/material.md, "Memory").
        vec![
            TexelImage {
                label: "height",
                format: "packed with the normal in RGBA8",
                bytes: full(vk::Format::R8G8B8A8_UNORM, w, h),
                size: (w, h),
            },
            TexelImage {
                label: "normal",
                format: "in the packed texture",
                bytes: 0,
                size: (w, h),
            },
        ]
    } else {
        vec![
            height,
            TexelImage {
                label: "normal",
                format: "RGBA8",
                bytes: full(vk::Format::R8G8B8A8_UNORM, nw, nh),
                size: (nw, nh),
            },
        ]
    };
    if let Some(a) = &m.albedo {
        v.push(TexelImage {
            label: "albedo",
            format: "RGBA8 sRGB",
            bytes: full(vk::Format::R8G8B8A8_SRGB, a.width, a.height),
            size: (a.width, a.height),
        });
    }
    v.push(TexelImage {
        label: "max pyramid",
        format: "R32F",
        bytes: bytes(
            cobble::texture::MAXMIP_FORMAT,
            w,
            h,
            cobble::texture::maxmip_levels(w, h),
        ),
        size: (w, h),
    });
    (w as u64 * h as u64, v)
}

/// Bytes per texel of the height map (mip 0), with mips: height + normal
/// (what every parallax fetch reads), albedo and the max pyramid apart,
/// and the total; `renderer_bytes` is the renderer's figure for the
/// material, printed beside ours where they differ.
fn print_texel_memory(m: &cobble::scene::Material, renderer_bytes: u64) {
    let (texels, images) = texel_images(m);
    let per = |b: u64| b as f64 / texels.max(1) as f64;
    let find = |l: &str| images.iter().find(|i| i.label == l);
    let size = images.first().map(|i| i.size).unwrap_or_default();
    // An image of another size than the height map says so after its figure.
    let part = |i: &TexelImage| {
        let t = format!("{} {} {:.2}", i.label, i.format, per(i.bytes));
        if i.size != size {
            format!("{t} B/texel ({}×{})", i.size.0, i.size.1)
        } else {
            format!("{t} B/texel")
        }
    };
    let (Some(height), Some(normal)) = (find("height"), find("normal")) else {
        return;
    };
    let mut line = format!(
        "    bytes per texel of the {}×{} ({}-texel) height map, with mips: {} + {} = {:.2} B/texel (height + normal)",
        size.0,
        size.1,
        texels,
        part(height),
        part(normal),
        per(height.bytes + normal.bytes)
    );
    for l in ["albedo", "max pyramid"] {
        if let Some(i) = find(l) {
            line.push_str(&format!("; {}", part(i)));
        }
    }
    let total: u64 = images.iter().map(|i| i.bytes).sum();
    line.push_str(&format!("; total {:.2} B/texel", per(total)));
    if total != renderer_bytes {
        line.push_str(&format!(
            " ({} B computed from the formats, the renderer reports {} B)",
            total, renderer_bytes
        ));
    }
    println!("{line}");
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
