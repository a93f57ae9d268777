//! `cobble bench`: methods × sample counts × hard cases. Each
//! configuration is warmed up, timed by GPU timestamps (median of K
//! frames), and its AOVs are compared with the exact reference
//! (`cobble-truth`) and its colour with a reference render by FLIP.
//! Writes `results.csv`, `results.md` and one Pareto plot (SVG, time vs
//! p99 texel error) per scene, and prints each scene's Pareto front.
//!
//! Measurement choices (see docs/speed-vs-error.md): the exact reference
//! is computed once per scene from the rays of a pixel-centre (1×) render
//! with AOVs (the geometry, hence every pixel's entry point, parallax offset
//! and light direction, is the same for all methods; each configuration's
//! AOVs are checked against those rays, `ray_diff_max`, `ray_undrawn`);
//! errors cover the pixels of the scene's first object shaded at full
//! effect by every method (LOD below threshold − 1). The FLIP image reference is method-independent
//! by default (`--reference exact-4x`): `exact` rendered at 4× the size in
//! each axis (16 samples per pixel) and box-filtered down in linear light;
//! `--reference exact-soft-4x` the same with `exact-soft`'s penumbra (to
//! tell the shadow model from the geometry in FLIP); `--reference
//! pom-secant-256` the former reference, `pom-secant` at 256 samples and
//! 1×, which favours `pom-secant` by construction.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};

use crate::error::input;
use crate::output::Staged;
use cobble::aov;
use cobble::scene::{load_scene, Scene};
use cobble::SampleRule;
use cobble::View;
use cobble::{Frame, Method, PreparedScene, RenderOptions, Renderer};
use cobble_truth::metrics::{compare, exact, AovView, Exact, Report};
use cobble_truth::HeightField;

/// What to sweep.
pub struct BenchArgs {
    pub scenes: PathBuf,
    pub methods: Vec<Method>,
    /// Largest sample counts to sweep (`--samples`).
    pub samples: Vec<u32>,
    pub size: u32,
    pub frames: usize,
    pub quick: bool,
    pub out: Option<PathBuf>,
    /// The draw-level LOD (`--no-draw-lod` turns it off).
    pub draw_lod: bool,
    /// The FLIP image reference (`--reference`).
    pub reference: Reference,
}

/// The colour image every configuration's FLIP is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Reference {
    /// `exact` at 4× the bench size in each axis (16 samples per pixel, a
    /// 4 × 4 grid), box-filtered down in linear light: method-independent.
    #[default]
    #[value(name = "exact-4x")]
    Exact4x,
    /// `exact-soft` the same way: the exact hits with the soft-shadow
    /// heuristic, for methods with a penumbra.
    #[value(name = "exact-soft-4x")]
    ExactSoft4x,
    /// `pom-secant` at 256 samples at the bench size (the former
    /// reference; favours `pom-secant` by construction).
    #[value(name = "pom-secant-256")]
    PomSecant256,
}

impl Reference {
    pub fn name(self) -> &'static str {
        match self {
            Reference::Exact4x => "exact-4x",
            Reference::ExactSoft4x => "exact-soft-4x",
            Reference::PomSecant256 => "pom-secant-256",
        }
    }

    /// Supersampling factor per axis.
    fn factor(self) -> u32 {
        match self {
            Reference::Exact4x | Reference::ExactSoft4x => 4,
            Reference::PomSecant256 => 1,
        }
    }

    /// The method and sample count of the reference renders (the 1× ray
    /// render and the colour render).
    fn method(self) -> (Method, Option<u32>) {
        match self {
            Reference::Exact4x => (Method::Exact, None),
            Reference::ExactSoft4x => (Method::ExactSoft, None),
            Reference::PomSecant256 => (Method::PomSecant, Some(256)),
        }
    }
}

/// One configuration's figures.
#[derive(Clone, Debug)]
pub struct Row {
    pub scene: String,
    pub method: Method,
    /// The largest sample count (1 for methods that take none).
    pub samples: u32,
    pub width: u32,
    pub height: u32,
    pub gpu_ms: f64,
    /// GPU time of the dynamic height update before the pass (median, ms;
    /// 0 for a static scene).
    pub update_ms: f64,
    pub ns_per_pixel: f64,
    pub steps_mean: f64,
    pub report: Report,
    /// Mean FLIP against the reference image (`flip_reference`).
    pub flip_mean: f64,
    pub flip_reference: Reference,
    /// Largest difference, over the measured pixels, of this
    /// configuration's ray AOVs (entry UV, parallax offset per depth, light
    /// direction) from those of the ray render the truth was computed
    /// from, on the pixels both drew: 0 when the rays are
    /// method-independent.
    pub ray_diff_max: f64,
    /// Measured pixels (shaded by the ray render) this configuration did
    /// not shade: discarded (`discard_outside`, where the method's hit
    /// decides) or covered by another object. They count in the errors with
    /// the AOVs drawn there.
    pub ray_undrawn: usize,
}

pub const CSV_HEADER: &str = "scene,method,samples,width,height,gpu_ms,ns_per_pixel,steps_mean,pixels,texel_p50,texel_p95,texel_p99,texel_max,wrong_layer,depth_p99,visibility_mean,visibility_p99,flip_mean,update_ms,ray_diff_max,ray_undrawn,flip_reference";

impl Row {
    fn csv(&self) -> String {
        let r = &self.report;
        format!(
            "{},{},{},{},{},{:.4},{:.3},{:.2},{},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.4},{:.4},{:.5},{:.4},{:e},{},{}",
            self.scene,
            self.method.name(),
            self.samples,
            self.width,
            self.height,
            self.gpu_ms,
            self.ns_per_pixel,
            self.steps_mean,
            r.pixels,
            r.texel.p50,
            r.texel.p95,
            r.texel.p99,
            r.texel.max,
            r.wrong_layer,
            r.depth.p99,
            r.visibility.mean,
            r.visibility.p99,
            self.flip_mean,
            self.update_ms,
            self.ray_diff_max,
            self.ray_undrawn,
            self.flip_reference.name()
        )
    }
}

fn channel<'a>(f: &'a Frame, name: &str) -> &'a [f32] {
    f.aov.as_ref().and_then(|a| a.channel(name)).unwrap_or(&[])
}

fn aov_view(f: &Frame) -> anyhow::Result<AovView<'_>> {
    AovView::new(f.aov.as_ref().context("frame has no AOVs")?).context("an AOV channel is missing")
}

/// Exact hits and hard visibility for the pixels in `mask`, on all cores.
fn truths(field: &HeightField, ds: f64, reference: &AovView, mask: &[usize]) -> Vec<Option<Exact>> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2);
    let chunk = mask.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = mask
            .chunks(chunk)
            .map(|part| {
                s.spawn(move || {
                    part.iter()
                        .map(|&k| exact(field, ds, &reference.sample(k)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    })
}

/// The AOV channels that make a pixel's ray (what `cobble-truth` reads).
const RAY_CHANNELS: [&str; 7] = [
    aov::ENTRY_U,
    aov::ENTRY_V,
    aov::PPD_U,
    aov::PPD_V,
    aov::LIGHT_X,
    aov::LIGHT_Y,
    aov::LIGHT_Z,
];

/// The method's figures on the ray render's pixels.
struct Errors {
    report: Report,
    steps_mean: f64,
    /// Largest difference of its rays from the ray render's, on the pixels
    /// both shaded.
    ray_diff_max: f64,
    /// Pixels of the mask it did not shade.
    ray_undrawn: usize,
}

fn errors(
    frame: &Frame,
    rays: &Frame,
    mask: &[usize],
    truth: &[Option<Exact>],
    field: &HeightField,
) -> anyhow::Result<Errors> {
    let v = aov_view(frame)?;
    let pixels: Vec<_> = mask.iter().map(|&k| v.sample(k)).collect();
    let steps = channel(frame, aov::STEPS);
    let mean = mask.iter().map(|&k| steps[k] as f64).sum::<f64>() / mask.len().max(1) as f64;
    let (cov, obj) = (channel(frame, aov::COVERAGE), channel(frame, aov::OBJECT));
    let (rcov, robj) = (channel(rays, aov::COVERAGE), channel(rays, aov::OBJECT));
    let drawn: Vec<usize> = mask
        .iter()
        .copied()
        .filter(|&k| cov[k] == rcov[k] && obj[k] == robj[k])
        .collect();
    let mut diff = 0.0f64;
    for name in RAY_CHANNELS {
        let (a, b) = (channel(frame, name), channel(rays, name));
        for &k in &drawn {
            let d = (a[k] as f64 - b[k] as f64).abs();
            // A NaN counts as the largest difference.
            diff = if d.is_nan() {
                f64::INFINITY
            } else {
                diff.max(d)
            };
        }
    }
    Ok(Errors {
        report: compare(field, &pixels, truth),
        steps_mean: mean,
        ray_diff_max: diff,
        ray_undrawn: mask.len() - drawn.len(),
    })
}

/// An RGB8 image (sRGB-encoded) for FLIP.
struct Rgb8 {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Rgb8 {
    fn of(f: &Frame) -> Rgb8 {
        Rgb8 {
            width: f.width,
            height: f.height,
            data: f.rgba8.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect(),
        }
    }

    /// Box-filters `f` down by `k` in each axis, averaging each k × k block
    /// in linear light (sRGB decoded, averaged, encoded back to 8 bits).
    fn box_filtered(f: &Frame, k: u32) -> Rgb8 {
        let decode: Vec<f64> = (0..256)
            .map(|i| {
                let c = i as f64 / 255.0;
                if c <= 0.04045 {
                    c / 12.92
                } else {
                    ((c + 0.055) / 1.055).powf(2.4)
                }
            })
            .collect();
        let encode = |l: f64| -> u8 {
            let l = l.clamp(0.0, 1.0);
            let c = if l <= 0.003_130_8 {
                12.92 * l
            } else {
                1.055 * l.powf(1.0 / 2.4) - 0.055
            };
            (c * 255.0).round().clamp(0.0, 255.0) as u8
        };
        let (w, h) = (f.width / k, f.height / k);
        let mut data = Vec::with_capacity((w * h * 3) as usize);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0.0f64; 3];
                for dy in 0..k {
                    for dx in 0..k {
                        let i = (((y * k + dy) * f.width + x * k + dx) * 4) as usize;
                        for (c, s) in sum.iter_mut().enumerate() {
                            *s += decode[f.rgba8[i + c] as usize];
                        }
                    }
                }
                let n = (k * k) as f64;
                data.extend(sum.map(|s| encode(s / n)));
            }
        }
        Rgb8 {
            width: w,
            height: h,
            data,
        }
    }
}

fn flip_mean(reference: &Rgb8, test: &Frame) -> f64 {
    let t = Rgb8::of(test);
    let a = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &reference.data);
    let b = nv_flip::FlipImageRgb8::with_data(t.width, t.height, &t.data);
    let err = nv_flip::flip(a, b, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&err).mean() as f64
}

/// Non-finite values in the AOVs of the covered pixels of `f`.
fn non_finite(f: &Frame) -> usize {
    let Some(a) = f.aov.as_ref() else { return 0 };
    let cov = a.channel(aov::COVERAGE).unwrap_or(&[]);
    aov::CHANNELS
        .iter()
        .filter_map(|n| a.channel(n))
        .map(|c| {
            c.iter()
                .zip(cov)
                .filter(|(v, m)| **m == 1.0 && !v.is_finite())
                .count()
        })
        .sum()
}

/// The median of `v` (the upper one for an even count).
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    v[v.len() / 2]
}

/// The output directory without `--out`: `bench/<date>`.
pub fn default_out() -> PathBuf {
    PathBuf::from("bench").join(today())
}

fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0) as i64;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!("{y:04}-{m:02}-{d:02}")
}

fn scene_files(dir: &Path, quick: bool) -> anyhow::Result<Vec<PathBuf>> {
    if dir.is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| {
            input(format!(
                "--scenes: {}: cannot read the scene directory: {e}",
                dir.display()
            ))
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    if quick {
        let pick = ["grazing-85", "steps", "light-3"];
        let chosen: Vec<PathBuf> = v
            .iter()
            .filter(|p| p.file_stem().is_some_and(|s| pick.iter().any(|k| s == *k)))
            .cloned()
            .collect();
        if !chosen.is_empty() {
            v = chosen;
        } else {
            v.truncate(3);
        }
    }
    if v.is_empty() {
        bail!(input(format!(
            "--scenes: {}: no scene files (*.toml)",
            dir.display()
        )));
    }
    Ok(v)
}

/// Methods that take no sample count sweep a single setting.
fn samples_of(m: Method, counts: &[u32]) -> Vec<u32> {
    match m.sample_rule() {
        SampleRule::Fixed => vec![1],
        _ => counts.to_vec(),
    }
}

/// Runs the sweep over every scene; writes and prints the results.
pub fn run(args: &BenchArgs, renderer: &mut Renderer) -> anyhow::Result<Vec<Row>> {
    let scenes = scene_files(&args.scenes, args.quick)?;
    let out = args.out.clone().unwrap_or_else(default_out);
    // Nothing is written before the end: check the output directory now,
    // and load every scene before the first render.
    crate::output::check_dir_creatable(&out, "--out").map_err(input)?;
    let scenes = scenes
        .into_iter()
        .map(|p| load_scene(&p).map(|s| (p, s)))
        .collect::<Result<Vec<_>, _>>()?;
    let per_scene: usize = args
        .methods
        .iter()
        .map(|m| samples_of(*m, &args.samples).len())
        .sum();
    let bar = indicatif::ProgressBar::new((per_scene * scenes.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} {msg} [{elapsed_precise}, ETA {eta}]",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    let mut rows = Vec::new();
    for (path, scene) in &scenes {
        let mut truth = SceneTruth::new(args, renderer, path, scene)?;
        for &method in &args.methods {
            for q in samples_of(method, &args.samples) {
                bar.set_message(format!("{} {} {q}", truth.name, method.name()));
                rows.push(truth.measure(args, renderer, method, q)?);
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    write_outputs(&out, &rows, renderer, started.elapsed().as_secs_f64())?;
    print_fronts(&rows);
    eprintln!(
        "wrote {}/results.csv, results.md and pareto-*.svg",
        out.display()
    );
    Ok(rows)
}

/// What every configuration of one scene is measured against: the ray
/// render, the colour reference, the mask of pixels measured and the
/// exact hits there.
struct SceneTruth {
    name: String,
    prepared: PreparedScene,
    view: View,
    /// Options every configuration shares (size, AOVs, shadow maps off).
    base: RenderOptions,
    field: HeightField,
    rays: Frame,
    reference: Rgb8,
    mask: Vec<usize>,
    truth: Vec<Option<Exact>>,
}

impl SceneTruth {
    fn new(
        args: &BenchArgs,
        renderer: &mut Renderer,
        path: &Path,
        scene: &Scene,
    ) -> anyhow::Result<Self> {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        // Shadow maps off: they cost the same for every method (their
        // cost is `bench --lights`'), and a method's self-shadow ray is what
        // the exact reference measures.
        let base = RenderOptions {
            width: args.size,
            height: args.size,
            aov: true,
            draw_lod: args.draw_lod,
            shadow_maps: false,
            ..Default::default()
        };
        let mut prepared = renderer
            .prepare(scene, &base)
            .with_context(|| path.display().to_string())?;
        let view = View::of(scene);
        let object = &scene.objects[0];
        let material = &scene.materials[object.material];
        // A dynamic material is checked against its field at the view's
        // time (the CPU model equals the GPU's texels to f32 rounding).
        let field = match &material.dynamic {
            Some(d) => HeightField {
                width: d.size as usize,
                height: d.size as usize,
                data: d.field(view.time).iter().map(|h| *h as f64).collect(),
                addressing: material.params.addressing,
            },
            None => HeightField::of_material(material),
        };
        let ds = material.params.depth_scale as f64;
        // The rays the truth is computed from: a pixel-centre render at the
        // bench size, with AOVs. Entry UV, parallax offset per depth, light
        // direction and LOD come from the rasterised geometry and the view,
        // not from the method's search, so any method gives the same rays
        // on the pixels it shades (each configuration's AOVs are checked
        // against these: `ray_diff_max`, 0 on every hard case). Which pixels
        // are shaded can depend on the hit where a material discards
        // (`discard_outside`): those are counted, `ray_undrawn`.
        let (ref_method, ref_samples) = args.reference.method();
        let at = |k: u32| RenderOptions {
            width: args.size * k,
            height: args.size * k,
            method: ref_method,
            samples: ref_samples,
            ..base.clone()
        };
        let rays = renderer.render(&mut prepared, &view, &at(1))?;
        // The colour reference: the same render at k× the size, every
        // AOV of the covered pixels finite, box-filtered down.
        let k = args.reference.factor();
        let reference = if k == 1 {
            Rgb8::of(&rays)
        } else {
            let big = renderer.render(&mut prepared, &view, &at(k))?;
            let bad = non_finite(&big);
            if bad > 0 {
                bail!(
                    "{name}: the {} reference has {bad} non-finite AOV value(s)",
                    args.reference.name()
                );
            }
            Rgb8::box_filtered(&big, k)
        };
        let lod_max = material.params.lod_threshold - 1.0;
        let refv = aov_view(&rays)?;
        let mask: Vec<usize> = (0..refv.len())
            .filter(|&k| refv.selected(k, 1.0, lod_max))
            .collect();
        let truth = truths(&field, ds, &refv, &mask);
        Ok(SceneTruth {
            name,
            prepared,
            view,
            base,
            field,
            rays,
            reference,
            mask,
            truth,
        })
    }

    /// Times `method` at `q` samples (median of the frames after a
    /// warm-up) and measures its errors.
    fn measure(
        &mut self,
        args: &BenchArgs,
        renderer: &mut Renderer,
        method: Method,
        q: u32,
    ) -> anyhow::Result<Row> {
        let opts = RenderOptions {
            method,
            samples: (q > 1).then_some(q),
            aov: false,
            ..self.base.clone()
        };
        let (prepared, view) = (&mut self.prepared, &self.view);
        // Warm-up: the first draw pays the driver's shader compile.
        renderer.render(prepared, view, &opts)?;
        let mut times = Vec::with_capacity(args.frames);
        let mut updates = Vec::with_capacity(args.frames);
        let mut last = None;
        for _ in 0..args.frames.max(1) {
            let f = renderer.render(prepared, view, &opts)?;
            times.push(f.gpu_ms);
            updates.push(f.update_ms);
            last = Some(f);
        }
        let colour = last.context("no frame")?;
        let aov = renderer.render(
            prepared,
            view,
            &RenderOptions {
                aov: true,
                ..opts.clone()
            },
        )?;
        let e = errors(&aov, &self.rays, &self.mask, &self.truth, &self.field)?;
        let gpu_ms = median(times);
        Ok(Row {
            scene: self.name.clone(),
            method,
            samples: q,
            width: args.size,
            height: args.size,
            gpu_ms,
            update_ms: median(updates),
            ns_per_pixel: gpu_ms * 1e6 / (args.size as f64 * args.size as f64),
            steps_mean: e.steps_mean,
            report: e.report,
            flip_mean: flip_mean(&self.reference, &colour),
            flip_reference: args.reference,
            ray_diff_max: e.ray_diff_max,
            ray_undrawn: e.ray_undrawn,
        })
    }
}

/// Indices of the rows of one scene on the time / p99-error Pareto front,
/// fastest first.
pub fn pareto(rows: &[&Row]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..rows.len())
        .filter(|&i| {
            let a = rows[i];
            !rows.iter().any(|b| {
                b.gpu_ms <= a.gpu_ms
                    && b.report.texel.p99 <= a.report.texel.p99
                    && (b.gpu_ms < a.gpu_ms || b.report.texel.p99 < a.report.texel.p99)
            })
        })
        .collect();
    front.sort_by(|&a, &b| {
        rows[a]
            .gpu_ms
            .partial_cmp(&rows[b].gpu_ms)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    front
}

fn scenes_of(rows: &[Row]) -> Vec<String> {
    let mut s: Vec<String> = rows.iter().map(|r| r.scene.clone()).collect();
    s.dedup();
    s
}

fn print_fronts(rows: &[Row]) {
    for scene in scenes_of(rows) {
        let rs: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
        let front: Vec<&Row> = pareto(&rs).into_iter().map(|i| rs[i]).collect();
        let list: Vec<String> = front
            .iter()
            .map(|r| {
                format!(
                    "{} {} ({:.2} ms, p99 {:.2} tx)",
                    r.method.name(),
                    r.samples,
                    r.gpu_ms,
                    r.report.texel.p99
                )
            })
            .collect();
        println!("{scene}: {}", list.join(" | "));
    }
}

fn write_outputs(out: &Path, rows: &[Row], renderer: &Renderer, secs: f64) -> anyhow::Result<()> {
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    for r in rows {
        csv.push_str(&r.csv());
        csv.push('\n');
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut files = Staged::default();
    files.text(&out.join("results.csv"), &csv)?;
    let reference = match rows.first().map(|r| r.flip_reference) {
        Some(Reference::PomSecant256) => {
            "`pom-secant` at 256 samples at the bench size (favours `pom-secant` by construction)"
        }
        Some(Reference::ExactSoft4x) => "`exact-soft` at 4× the size in each axis (16 samples per pixel), box-filtered down in linear light",
        _ => "`exact` at 4× the size in each axis (16 samples per pixel), box-filtered down in linear light",
    };
    let mut md = format!(
        "# cobble bench\n\nDevice: {} · {}×{} · {:.0} s\n\nTexel, wrong-layer, depth and visibility errors: per ray, against the exact reference (`cobble-truth`) on the pixel-centre rays. FLIP: mean over the image against {reference}.\n\n",
        renderer.device().adapter().name,
        rows.first().map(|r| r.width).unwrap_or(0),
        rows.first().map(|r| r.height).unwrap_or(0),
        secs
    );
    for scene in scenes_of(rows) {
        let rs: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
        let front = pareto(&rs);
        // Time as a ratio to bump in the same run (to the fastest row
        // when bump was not run).
        let bump = rs.iter().find(|r| r.method == Method::Bump);
        let (base, unit) = match bump {
            Some(b) => (b.gpu_ms.max(1e-9), "bump"),
            None => (
                rs.iter()
                    .map(|r| r.gpu_ms)
                    .fold(f64::INFINITY, f64::min)
                    .max(1e-9),
                "fastest",
            ),
        };
        md.push_str(&format!(
            "## {scene}\n\n![pareto](pareto-{scene}.svg)\n\n| method | samples | time (× {unit}) | update (ms) | steps | texel p50 | p95 | p99 | max | wrong layer | depth p99 | vis. err | FLIP | front |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
        ));
        for (i, r) in rs.iter().enumerate() {
            let e = &r.report;
            md.push_str(&format!(
                "| {} | {} | {:.2} | {} | {:.1} | {:.3} | {:.3} | {:.3} | {:.2} | {:.2}% | {:.4} | {:.3} | {:.4} | {} |\n",
                r.method.name(),
                r.samples,
                r.gpu_ms / base,
                // Empty for a static scene (no update recorded).
                if r.update_ms > 0.0 {
                    format!("{:.3}", r.update_ms)
                } else {
                    String::new()
                },
                r.steps_mean,
                e.texel.p50,
                e.texel.p95,
                e.texel.p99,
                e.texel.max,
                100.0 * e.wrong_layer,
                e.depth.p99,
                e.visibility.mean,
                r.flip_mean,
                if front.contains(&i) { "●" } else { "" }
            ));
        }
        md.push('\n');
        files.text(
            &out.join(format!("pareto-{scene}.svg")),
            &svg(&scene, &rs, &front),
        )?;
    }
    files.text(&out.join("results.md"), &md)?;
    files.commit()
}

/// A scatter of GPU time (x) against p99 texel error (y, log scale), one
/// colour per method, points of a method joined in sample-count order, the
/// Pareto front dashed.
fn svg(scene: &str, rows: &[&Row], front: &[usize]) -> String {
    let p = Plot::of(rows);
    let mut s = p.axes(scene);
    for (mi, m) in Method::ALL.iter().enumerate() {
        let pts: Vec<&Row> = rows.iter().copied().filter(|r| r.method == *m).collect();
        if !pts.is_empty() {
            s.push_str(&p.series(mi, *m, &pts));
        }
    }
    let path: Vec<String> = front.iter().map(|&i| p.point(rows[i])).collect();
    s.push_str(&format!(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"black\" stroke-dasharray=\"4 3\"/>\n<text x=\"{}\" y=\"{}\">- - Pareto front</text>\n</svg>\n",
        path.join(" "),
        p.w - p.r + 12.0,
        p.t + 16.0 * 8.0 + 10.0
    ));
    s
}

/// The frame of the bench's plot: its size, margins (left, right, top,
/// bottom) and ranges (x from 0 ms, y in whole decades of texels).
struct Plot {
    w: f64,
    h: f64,
    l: f64,
    r: f64,
    t: f64,
    b: f64,
    xmax: f64,
    ymin: f64,
    ymax: f64,
}

impl Plot {
    fn of(rows: &[&Row]) -> Plot {
        let xmax = rows.iter().map(|r| r.gpu_ms).fold(0.0, f64::max).max(1e-6) * 1.05;
        let ys: Vec<f64> = rows.iter().map(|r| r.report.texel.p99.max(1e-3)).collect();
        let (ymin, ymax) = (
            ys.iter()
                .cloned()
                .fold(f64::INFINITY, f64::min)
                .log10()
                .floor(),
            ys.iter()
                .cloned()
                .fold(0.0, f64::max)
                .log10()
                .ceil()
                .max(-2.0),
        );
        let ymax = if ymax <= ymin { ymin + 1.0 } else { ymax };
        Plot {
            w: 640.0,
            h: 420.0,
            l: 70.0,
            r: 150.0,
            t: 40.0,
            b: 50.0,
            xmax,
            ymin,
            ymax,
        }
    }

    fn px(&self, x: f64) -> f64 {
        self.l + (self.w - self.l - self.r) * x / self.xmax
    }

    fn py(&self, y: f64) -> f64 {
        let (t, h, b) = (self.t, self.h, self.b);
        t + (h - t - b) * (1.0 - (y.max(1e-3).log10() - self.ymin) / (self.ymax - self.ymin))
    }

    /// A row's point, `x,y`.
    fn point(&self, r: &Row) -> String {
        format!(
            "{:.1},{:.1}",
            self.px(r.gpu_ms),
            self.py(r.report.texel.p99)
        )
    }

    /// The document's start: title, axes, ticks, grid and axis labels.
    fn axes(&self, scene: &str) -> String {
        let (w, h, l, r, t, b) = (self.w, self.h, self.l, self.r, self.t, self.b);
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" font-size=\"15\">{scene}: GPU time vs p99 hit error</text>\n",
            l
        );
        s.push_str(&format!(
            "<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/><line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/>\n",
            h - b, w - r, h - b, h - b
        ));
        for k in 0..=4 {
            let x = self.xmax * k as f64 / 4.0;
            s.push_str(&format!(
                "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{x:.1}</text>\n",
                self.px(x),
                h - b + 16.0
            ));
        }
        let mut e = self.ymin;
        while e <= self.ymax + 1e-9 {
            let y = self.py(10f64.powf(e));
            s.push_str(&format!(
                "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text><line x1=\"{l}\" y1=\"{:.1}\" x2=\"{}\" y2=\"{:.1}\" stroke=\"#eeeeee\"/>\n",
                l - 6.0,
                y + 4.0,
                10f64.powf(e),
                y,
                w - r,
                y
            ));
            e += 1.0;
        }
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">GPU time per frame (ms, median)</text>\n<text transform=\"translate(16 {}) rotate(-90)\" text-anchor=\"middle\">p99 hit error (texels of mip 0)</text>\n",
            (l + w - r) / 2.0,
            h - 12.0,
            (t + h - b) / 2.0
        ));
        s
    }

    /// Method `m`'s points `pts` (the `mi`-th method): line, dots with
    /// their sample counts, and its legend entry.
    fn series(&self, mi: usize, m: Method, pts: &[&Row]) -> String {
        const COLOURS: [&str; 7] = [
            "#444444", "#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd", "#8c564b",
        ];
        let c = COLOURS[mi % COLOURS.len()];
        let path: Vec<String> = pts.iter().map(|r| self.point(r)).collect();
        let mut s = format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{c}\"/>\n",
            path.join(" ")
        );
        for r in pts {
            s.push_str(&format!(
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"{c}\"><title>{} {}</title></circle>\n",
                self.px(r.gpu_ms),
                self.py(r.report.texel.p99),
                m.name(),
                r.samples
            ));
        }
        let ly = self.t + 16.0 * mi as f64 + 10.0;
        let x = self.w - self.r;
        s.push_str(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"{c}\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
            x + 12.0,
            ly - 9.0,
            x + 28.0,
            ly,
            m.name()
        ));
        s
    }
}
