//! `cobble bench`: methods × sample counts × hard cases. Each
//! configuration is warmed up, timed by GPU timestamps (median of K
//! frames), and its AOVs are compared with the exact reference
//! (`cobble-truth`) and its colour with a reference render by FLIP.
//! Writes `results.csv`, `results.md` and one Pareto plot (SVG, time vs
//! p99 texel error) per scene, and prints each scene's Pareto front.
//!
//! Measurement choices (see docs/speed-vs-error.md): the exact reference
//! is computed once per scene from the rays of the reference render (the
//! geometry, hence every pixel's entry point and parallax offset, is the
//! same for all methods); errors cover the pixels of the scene's first
//! object shaded at full effect by every method (LOD below threshold − 1);
//! the FLIP reference is `pom-secant` at 256 samples.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};

use crate::input;
use crate::output::Staged;
use cobble::options::SampleRule;
use cobble::renderer::View;
use cobble::scene::load_scene;
use cobble::{Frame, Method, RenderOptions, Renderer};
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
    pub flip_mean: f64,
}

pub const CSV_HEADER: &str = "scene,method,samples,width,height,gpu_ms,ns_per_pixel,steps_mean,pixels,texel_p50,texel_p95,texel_p99,texel_max,wrong_layer,depth_p99,visibility_mean,visibility_p99,flip_mean,update_ms";

impl Row {
    fn csv(&self) -> String {
        let r = &self.report;
        format!(
            "{},{},{},{},{},{:.4},{:.3},{:.2},{},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.4},{:.4},{:.5},{:.4}",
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
            self.update_ms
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

/// The method's errors on the reference's pixels, and its mean samples.
fn errors(
    frame: &Frame,
    mask: &[usize],
    truth: &[Option<Exact>],
    field: &HeightField,
) -> anyhow::Result<(Report, f64)> {
    let v = aov_view(frame)?;
    let pixels: Vec<_> = mask.iter().map(|&k| v.sample(k)).collect();
    let steps = channel(frame, cobble::aov::STEPS);
    let mean = mask.iter().map(|&k| steps[k] as f64).sum::<f64>() / mask.len().max(1) as f64;
    Ok((compare(field, &pixels, truth), mean))
}

fn flip_mean(reference: &Frame, test: &Frame) -> f64 {
    let rgb =
        |f: &Frame| -> Vec<u8> { f.rgba8.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let a = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &rgb(reference));
    let b = nv_flip::FlipImageRgb8::with_data(test.width, test.height, &rgb(test));
    let err = nv_flip::flip(a, b, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&err).mean() as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    v[v.len() / 2]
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

pub fn run(args: &BenchArgs, renderer: &mut Renderer) -> anyhow::Result<Vec<Row>> {
    let scenes = scene_files(&args.scenes, args.quick)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("bench").join(today()));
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
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let base = RenderOptions {
            width: args.size,
            height: args.size,
            aov: true,
            draw_lod: args.draw_lod,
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
                wrap: material.params.addressing == cobble::scene::Addressing::Repeat,
            },
            None => HeightField::of_material(material),
        };
        let ds = material.params.depth_scale as f64;
        let reference = renderer.render(
            &mut prepared,
            &view,
            &RenderOptions {
                method: Method::PomSecant,
                samples: Some(256),
                ..base.clone()
            },
        )?;
        let lod_max = material.params.lod_threshold - 1.0;
        let refv = aov_view(&reference)?;
        let mask: Vec<usize> = (0..refv.len())
            .filter(|&k| refv.selected(k, 1.0, lod_max))
            .collect();
        let truth = truths(&field, ds, &refv, &mask);
        for &method in &args.methods {
            for q in samples_of(method, &args.samples) {
                bar.set_message(format!("{name} {} {q}", method.name()));
                let opts = RenderOptions {
                    method,
                    samples: (q > 1).then_some(q),
                    aov: false,
                    ..base.clone()
                };
                // Warm-up: the first draw pays the driver's shader compile.
                renderer.render(&mut prepared, &view, &opts)?;
                let mut times = Vec::with_capacity(args.frames);
                let mut updates = Vec::with_capacity(args.frames);
                let mut last = None;
                for _ in 0..args.frames.max(1) {
                    let f = renderer.render(&mut prepared, &view, &opts)?;
                    times.push(f.gpu_ms);
                    updates.push(f.update_ms);
                    last = Some(f);
                }
                let colour = last.context("no frame")?;
                let aov = renderer.render(
                    &mut prepared,
                    &view,
                    &RenderOptions {
                        aov: true,
                        ..opts.clone()
                    },
                )?;
                let (report, steps_mean) = errors(&aov, &mask, &truth, &field)?;
                let gpu_ms = median(times);
                rows.push(Row {
                    scene: name.clone(),
                    method,
                    samples: q,
                    width: args.size,
                    height: args.size,
                    gpu_ms,
                    update_ms: median(updates),
                    ns_per_pixel: gpu_ms * 1e6 / (args.size as f64 * args.size as f64),
                    steps_mean,
                    report,
                    flip_mean: flip_mean(&reference, &colour),
                });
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
    let mut md = format!(
        "# cobble bench\n\nDevice: {} · {}×{} · {:.0} s\n\n",
        renderer.device().adapter().name,
        rows.first().map(|r| r.width).unwrap_or(0),
        rows.first().map(|r| r.height).unwrap_or(0),
        secs
    );
    for scene in scenes_of(rows) {
        let rs: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
        let front = pareto(&rs);
        let fastest = rs
            .iter()
            .map(|r| r.gpu_ms)
            .fold(f64::INFINITY, f64::min)
            .max(1e-9);
        md.push_str(&format!(
            "## {scene}\n\n![pareto](pareto-{scene}.svg)\n\n| method | samples | time (× fastest) | update (ms) | steps | texel p50 | p95 | p99 | max | wrong layer | depth p99 | vis. err | FLIP | front |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
        ));
        for (i, r) in rs.iter().enumerate() {
            let e = &r.report;
            md.push_str(&format!(
                "| {} | {} | {:.2} | {} | {:.1} | {:.3} | {:.3} | {:.3} | {:.2} | {:.2}% | {:.4} | {:.3} | {:.4} | {} |\n",
                r.method.name(),
                r.samples,
                r.gpu_ms / fastest,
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
    let (w, h, l, r, t, b) = (640.0, 420.0, 70.0, 150.0, 40.0, 50.0);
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
    let px = |x: f64| l + (w - l - r) * x / xmax;
    let py = |y: f64| t + (h - t - b) * (1.0 - (y.max(1e-3).log10() - ymin) / (ymax - ymin));
    let colours = [
        "#444444", "#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd", "#8c564b",
    ];
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" font-size=\"15\">{scene}: GPU time vs p99 hit error</text>\n",
        l
    );
    s.push_str(&format!(
        "<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/><line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/>\n",
        h - b, w - r, h - b, h - b
    ));
    for k in 0..=4 {
        let x = xmax * k as f64 / 4.0;
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{x:.1}</text>\n",
            px(x),
            h - b + 16.0
        ));
    }
    let mut e = ymin;
    while e <= ymax + 1e-9 {
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text><line x1=\"{l}\" y1=\"{:.1}\" x2=\"{}\" y2=\"{:.1}\" stroke=\"#eeeeee\"/>\n",
            l - 6.0,
            py(10f64.powf(e)) + 4.0,
            10f64.powf(e),
            py(10f64.powf(e)),
            w - r,
            py(10f64.powf(e))
        ));
        e += 1.0;
    }
    s.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">GPU time per frame (ms, median)</text>\n<text transform=\"translate(16 {}) rotate(-90)\" text-anchor=\"middle\">p99 hit error (texels of mip 0)</text>\n",
        (l + w - r) / 2.0,
        h - 12.0,
        (t + h - b) / 2.0
    ));
    for (mi, m) in Method::ALL.iter().enumerate() {
        let pts: Vec<&Row> = rows.iter().copied().filter(|r| r.method == *m).collect();
        if pts.is_empty() {
            continue;
        }
        let c = colours[mi % colours.len()];
        let path: Vec<String> = pts
            .iter()
            .map(|r| format!("{:.1},{:.1}", px(r.gpu_ms), py(r.report.texel.p99)))
            .collect();
        s.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{c}\"/>\n",
            path.join(" ")
        ));
        for r in &pts {
            s.push_str(&format!(
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"{c}\"><title>{} {}</title></circle>\n",
                px(r.gpu_ms),
                py(r.report.texel.p99),
                m.name(),
                r.samples
            ));
        }
        let ly = t + 16.0 * mi as f64 + 10.0;
        s.push_str(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"{c}\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
            w - r + 12.0,
            ly - 9.0,
            w - r + 28.0,
            ly,
            m.name()
        ));
    }
    let path: Vec<String> = front
        .iter()
        .map(|&i| rows[i])
        .map(|r| format!("{:.1},{:.1}", px(r.gpu_ms), py(r.report.texel.p99)))
        .collect();
    s.push_str(&format!(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"black\" stroke-dasharray=\"4 3\"/>\n<text x=\"{}\" y=\"{}\">- - Pareto front</text>\n</svg>\n",
        path.join(" "),
        w - r + 12.0,
        t + 16.0 * 8.0 + 10.0
    ));
    s
}
