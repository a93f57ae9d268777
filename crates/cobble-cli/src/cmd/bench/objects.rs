//! `cobble bench --objects N,N,…`: the cost of many objects
//! (docs/speed-vs-error.md, "Many objects").
//!
//! For each N, a grid of N small cobbled spheres (the built-in `sphere`,
//! one material, radius 0.1, two units apart, none overlapping, far enough
//! that every pixel is beyond the LOD band) under one sun with shadow
//! maps, written as a scene file would be and parsed, is prepared and
//! rendered **in a process of its own** (this executable again, with the
//! hidden `--objects-one N`), so that its peak resident memory is its own.
//! That process reports: prepare time (upload and pipelines), the first
//! frame's wall time, then over K frames the medians of the scene pass and
//! the shadow-map pass (GPU timestamps) and of the CPU time `record` took
//! (planning and recording), the draw calls, the objects drawn with a
//! coarser mesh level, the fraction of pixels the spheres cover and its
//! peak resident memory. Then the **floor**: the spheres that cover a
//! pixel (read from the `object` AOV) as one mesh, each its coarsest
//! level placed by its transform, drawn as one object: the fewest of the
//! frame's triangles any drawing path must rasterize, with no per-object
//! work at all; its scene pass (median of K frames) says what the device
//! charges for them. The table gives GPU and CPU times as ratios to
//! the first N (on lavapipe only ratios within one run mean anything) and
//! is written to `objects.csv`, `objects.md` and plotted in `objects.svg`.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context};

use super::sweep::median;
use crate::output::Staged;
use cobble::View;
use cobble::{Method, RenderOptions, Renderer};

/// Most objects one configuration may have.
pub const MAX_OBJECTS: u32 = 100_000;

/// One N's figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjectsRow {
    pub objects: u32,
    pub prepare_ms: f64,
    pub first_frame_ms: f64,
    /// GPU times of the first frame (on lavapipe they include compiling
    /// the shaders' variants the frame is the first to need).
    pub first_scene_ms: f64,
    pub first_shadow_ms: f64,
    pub scene_ms: f64,
    pub shadow_ms: f64,
    pub record_ms: f64,
    pub draws: u32,
    pub caster_calls: u32,
    pub coarse: u32,
    /// Chunks the colour pass skips as covering no pixel centre.
    pub empty: u32,
    /// (chunk, tile) pairs the shadow pass skips as covering no texel
    /// centre.
    pub empty_casters: u32,
    /// Fraction of the pixels the spheres cover.
    pub coverage: f64,
    /// Peak resident memory of the whole process, MB.
    pub peak_mb: f64,
    /// Spheres covering at least one pixel.
    pub seen: u32,
    /// Scene pass of the floor (see the module header), ms.
    pub floor_ms: f64,
}

/// The CSV header (and the order of [`ObjectsRow::csv`]).
const HEADER: &str = "objects,prepare_ms,first_frame_ms,first_scene_ms,first_shadow_ms,scene_ms,shadow_ms,record_ms,draws,caster_calls,coarse_objects,empty_chunks,empty_casters,coverage,peak_rss_mb,seen,floor_scene_ms";

impl ObjectsRow {
    fn csv(&self) -> String {
        format!(
            "{},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{},{:.5},{:.1},{},{:.4}",
            self.objects,
            self.prepare_ms,
            self.first_frame_ms,
            self.first_scene_ms,
            self.first_shadow_ms,
            self.scene_ms,
            self.shadow_ms,
            self.record_ms,
            self.draws,
            self.caster_calls,
            self.coarse,
            self.empty,
            self.empty_casters,
            self.coverage,
            self.peak_mb,
            self.seen,
            self.floor_ms
        )
    }

    fn parse(line: &str) -> Option<ObjectsRow> {
        let f: Vec<&str> = line.trim().split(',').collect();
        if f.len() != 17 {
            return None;
        }
        let n = |i: usize| f[i].parse::<f64>().ok();
        let u = |i: usize| f[i].parse::<u32>().ok();
        Some(ObjectsRow {
            objects: u(0)?,
            prepare_ms: n(1)?,
            first_frame_ms: n(2)?,
            first_scene_ms: n(3)?,
            first_shadow_ms: n(4)?,
            scene_ms: n(5)?,
            shadow_ms: n(6)?,
            record_ms: n(7)?,
            draws: u(8)?,
            caster_calls: u(9)?,
            coarse: u(10)?,
            empty: u(11)?,
            empty_casters: u(12)?,
            coverage: n(13)?,
            peak_mb: n(14)?,
            seen: u(15)?,
            floor_ms: n(16)?,
        })
    }
}

/// The scene file of `n` spheres (see the module header).
pub fn grid_scene(n: u32) -> String {
    let side = (n as f64).sqrt().ceil() as u32;
    let mut s = String::from(
        "[camera]\nposition = [0.0, 60.0, 80.0]\ntarget = [0.0, 0.0, 0.0]\nfar = 500\n\n\
         [[lights]]\ndirection = [0.3, 1.0, 0.2]\n\n\
         [materials.m]\nheight = \"builtin:cobblestone\"\ndepth_scale = 0.05\n",
    );
    let half = side as f32 / 2.0;
    for k in 0..n {
        let x = ((k % side) as f32 - half) * 2.0;
        let z = ((k / side) as f32 - half) * 2.0;
        s.push_str(&format!(
            "\n[[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\ntranslate = [{x}, 0.1, {z}]\nscale = 0.1\n"
        ));
    }
    s
}

/// Peak resident memory of this process in MB (`VmHWM`; 0 where the
/// system does not report it).
fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// One N in this process (`--objects-one`): prints its CSV row.
pub fn run_one(renderer: &mut Renderer, n: u32, size: u32, frames: usize) -> anyhow::Result<()> {
    let text = grid_scene(n);
    let scene = cobble::scene::load::parse_scene(Path::new("objects.toml"), &text)?;
    let opts = RenderOptions {
        width: size,
        height: size,
        method: Method::default_method(),
        ..Default::default()
    };
    let started = Instant::now();
    let mut p = renderer.prepare(&scene, &opts)?;
    let prepare_ms = started.elapsed().as_secs_f64() * 1e3;
    let view = View::of(&scene);
    let started = Instant::now();
    let first = renderer.render(&mut p, &view, &opts)?;
    let first_frame_ms = started.elapsed().as_secs_f64() * 1e3;
    let (mut scene_ms, mut shadow_ms, mut record_ms) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..frames {
        let f = renderer.render(&mut p, &view, &opts)?;
        scene_ms.push(f.gpu_ms);
        shadow_ms.push(f.shadow_ms);
        record_ms.push(f.record_ms);
    }
    let stats = p.last_frame_stats();
    let depth_opts = RenderOptions {
        read_depth: true,
        ..opts.clone()
    };
    let f = renderer.render(&mut p, &view, &depth_opts)?;
    let depth = f.depth.unwrap_or_default();
    let covered = depth.iter().filter(|d| **d < 1.0).count();
    // Before the AOV targets of the floor's frame.
    let peak_mb = peak_rss_mb();
    let aov_opts = RenderOptions {
        aov: true,
        ..opts.clone()
    };
    let f = renderer.render(&mut p, &view, &aov_opts)?;
    drop(p);
    // The floor: the spheres covering a pixel, as one mesh.
    let mut seen = vec![false; scene.objects.len()];
    let ids = f
        .aov
        .as_ref()
        .and_then(|a| a.channel(cobble::scene::aov::OBJECT));
    for id in ids.unwrap_or_default() {
        if let Some(s) = seen.get_mut((*id as usize).wrapping_sub(1)) {
            *s = true;
        }
    }
    let floor_ms = match merged(&scene, &seen) {
        Some(one) => {
            let mut p = renderer.prepare(&one, &opts)?;
            renderer.render(&mut p, &view, &opts)?;
            let mut ms = Vec::new();
            for _ in 0..frames {
                ms.push(renderer.render(&mut p, &view, &opts)?.gpu_ms);
            }
            median(ms)
        }
        None => 0.0,
    };
    let row = ObjectsRow {
        objects: n,
        prepare_ms,
        first_frame_ms,
        first_scene_ms: first.gpu_ms,
        first_shadow_ms: first.shadow_ms,
        scene_ms: median(scene_ms),
        shadow_ms: median(shadow_ms),
        record_ms: median(record_ms),
        draws: stats.draws,
        caster_calls: stats.caster_calls,
        coarse: stats.coarse_objects,
        empty: stats.empty_chunks,
        empty_casters: stats.empty_casters,
        coverage: covered as f64 / depth.len().max(1) as f64,
        peak_mb,
        seen: seen.iter().filter(|s| **s).count() as u32,
        floor_ms,
    };
    println!("objects-row {}", row.csv());
    Ok(())
}

/// `scene` with its objects marked in `keep` as one object: one mesh
/// holding each one's coarsest level (its mesh where it has none), placed
/// by its transform (normals by the inverse transpose, tangents by the
/// transform); `None` when none is kept.
fn merged(scene: &cobble::scene::Scene, keep: &[bool]) -> Option<cobble::scene::Scene> {
    use cobble::scene::Mesh;
    use glam::{Mat4, Vec3};
    let mut mesh = Mesh::default();
    let kept = scene.objects.iter().zip(keep).filter(|(_, k)| **k);
    for (o, _) in kept {
        let m = o.mesh.lods.last().map_or(&*o.mesh, |l| &l.mesh);
        let base = mesh.vertices.len() as u32;
        let normals = o.transform.inverse().transpose();
        for v in &m.vertices {
            let mut v = *v;
            let t = o
                .transform
                .transform_vector3(Vec3::from_slice(&v.tangent[..3]));
            v.position = o.transform.transform_point3(v.position.into()).into();
            v.normal = normals
                .transform_vector3(v.normal.into())
                .normalize_or_zero()
                .into();
            let t = t.normalize_or_zero();
            v.tangent = [t.x, t.y, t.z, v.tangent[3]];
            mesh.vertices.push(v);
        }
        mesh.indices.extend(m.indices.iter().map(|i| i + base));
    }
    if mesh.indices.is_empty() {
        return None;
    }
    let mut one = scene.objects.first()?.clone();
    one.name = "floor".into();
    one.mesh = std::sync::Arc::new(mesh);
    one.transform = Mat4::IDENTITY;
    let mut out = scene.clone();
    out.objects = vec![one];
    Some(out)
}

/// Runs every N in a process of its own; prints the table and writes it
/// (CSV, Markdown, SVG) under `out`.
pub fn run(
    counts: &[u32],
    size: u32,
    frames: usize,
    validation: bool,
    out: Option<&Path>,
) -> anyhow::Result<Vec<ObjectsRow>> {
    let exe = std::env::current_exe().context("locating the cobble executable")?;
    let mut rows = Vec::new();
    for &n in counts {
        let mut cmd = Command::new(&exe);
        if validation {
            cmd.arg("--validation");
        }
        cmd.args(["bench", "--objects-one", &n.to_string()]).args([
            "--size",
            &size.to_string(),
            "--frames",
            &frames.to_string(),
        ]);
        let output = cmd
            .output()
            .with_context(|| format!("running {} for {n} objects", exe.display()))?;
        let stdout = String::from_utf8_lossy(&output.stdout);
        if !output.status.success() {
            bail!(
                "{n} objects: the measuring process failed ({}):\n{}{}",
                output.status,
                stdout,
                String::from_utf8_lossy(&output.stderr)
            );
        }
        let row = stdout
            .lines()
            .find_map(|l| l.strip_prefix("objects-row "))
            .and_then(ObjectsRow::parse)
            .with_context(|| format!("{n} objects: no figures in its output:\n{stdout}"))?;
        // The process's own validation summary (it fails on any message).
        let stderr = String::from_utf8_lossy(&output.stderr);
        let validation = stderr
            .lines()
            .find(|l| l.starts_with("validation: "))
            .map(|l| format!(" ({l})"))
            .unwrap_or_default();
        eprintln!("{n} objects{validation}: {}", row.csv());
        rows.push(row);
    }
    let table = table(&rows, size);
    println!("{table}");
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut csv = format!("{HEADER}\n");
        for r in &rows {
            csv.push_str(&r.csv());
            csv.push('\n');
        }
        let mut files = Staged::default();
        files.text(&dir.join("objects.csv"), &csv)?;
        files.text(&dir.join("objects.md"), &table)?;
        files.text(&dir.join("objects.svg"), &svg(&rows))?;
        files.commit()?;
    }
    Ok(rows)
}

/// `x / base` as a ratio (`-` without a base).
fn ratio(x: f64, base: f64) -> String {
    if base > 0.0 {
        format!("{:.2}×", x / base)
    } else {
        "-".into()
    }
}

/// The markdown table: GPU and CPU times as ratios to the first row.
fn table(rows: &[ObjectsRow], size: u32) -> String {
    let mut t = format!(
        "{} spheres of radius 0.1 at {size}², {}, one sun with shadow maps; times as ratios to the first row\n\n\
         | objects | covered | scene pass | shadow maps | first frame: scene pass | shadow maps | record (CPU) | prepare + first frame | draws (shadow) | coarse | no sample (shadow) | peak RSS | seen | floor: scene pass |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        rows.iter().map(|r| r.objects.to_string()).collect::<Vec<_>>().join(", "),
        Method::default_method().name()
    );
    let Some(b) = rows.first() else {
        return t;
    };
    for r in rows {
        t.push_str(&format!(
            "| {} | {:.1}% | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} ({}) | {:.0} MB | {} | {} |\n",
            r.objects,
            r.coverage * 100.0,
            ratio(r.scene_ms, b.scene_ms),
            ratio(r.shadow_ms, b.shadow_ms),
            ratio(r.first_scene_ms, b.first_scene_ms),
            ratio(r.first_shadow_ms, b.first_shadow_ms),
            ratio(r.record_ms, b.record_ms),
            ratio(
                r.prepare_ms + r.first_frame_ms,
                b.prepare_ms + b.first_frame_ms
            ),
            r.draws,
            r.caster_calls,
            r.coarse,
            r.empty,
            r.empty_casters,
            r.peak_mb,
            r.seen,
            ratio(r.floor_ms, b.scene_ms)
        ));
    }
    t
}

/// One series of the plot: (name, colour, figure, what it is a ratio to:
/// its own N = first figure, the floor the first scene pass).
type Figure = (
    &'static str,
    &'static str,
    fn(&ObjectsRow) -> f64,
    fn(&ObjectsRow) -> f64,
);

/// The plot's figures.
fn series() -> [Figure; 6] {
    [
        ("scene pass", "#1f77b4", |r| r.scene_ms, |r| r.scene_ms),
        (
            "floor: scene pass",
            "#17becf",
            |r| r.floor_ms,
            |r| r.scene_ms,
        ),
        ("shadow maps", "#d62728", |r| r.shadow_ms, |r| r.shadow_ms),
        ("record (CPU)", "#2ca02c", |r| r.record_ms, |r| r.record_ms),
        (
            "prepare + first frame",
            "#9467bd",
            |r| r.prepare_ms + r.first_frame_ms,
            |r| r.prepare_ms + r.first_frame_ms,
        ),
        ("peak RSS", "#7f7f7f", |r| r.peak_mb, |r| r.peak_mb),
    ]
}

/// The curves: each figure as a ratio to the first row against N, both
/// axes logarithmic.
fn svg(rows: &[ObjectsRow]) -> String {
    let (w, h, m) = (640.0, 400.0, 60.0);
    let Some(b) = rows.first() else {
        return String::new();
    };
    let series = series();
    let lg = |v: f64| v.max(1e-9).log10();
    let (x0, x1) = (
        lg(b.objects as f64),
        lg(rows.iter().map(|r| r.objects).max().unwrap_or(1) as f64)
            .max(lg(b.objects as f64) + 1.0),
    );
    let ratios: Vec<f64> = series
        .iter()
        .flat_map(|(_, _, f, base)| rows.iter().map(move |r| f(r) / base(b).max(1e-9)))
        .collect();
    let top = lg(ratios.iter().copied().fold(10.0, f64::max)).ceil();
    let px = |x: f64| m + (lg(x) - x0) / (x1 - x0) * (w - 2.0 * m);
    let py = |y: f64| h - m - lg(y).clamp(-1.0, top) / top * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{m}\" y=\"22\" font-size=\"15\">Cost of N objects, ratio to N = {} (log–log)</text>\n",
        b.objects
    );
    for k in 0..=(top as i32) {
        let y = py(10f64.powi(k));
        s.push_str(&format!(
            "<line x1=\"{m}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\n<text x=\"8\" y=\"{:.1}\">{}×</text>\n",
            w - m,
            y + 4.0,
            10f64.powi(k)
        ));
    }
    for r in rows {
        let x = px(r.objects as f64);
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\n",
            x,
            h - m + 18.0,
            r.objects
        ));
    }
    // Cost proportional to N, for reference (clipped at the top).
    let last = rows.iter().map(|r| r.objects).max().unwrap_or(1) as f64;
    let reach = (last / b.objects as f64).min(10f64.powf(top));
    s.push_str(&format!(
        "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\n\
         <text x=\"{:.1}\" y=\"{:.1}\" fill=\"#999\">∝ N</text>\n<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">objects</text>\n",
        px(b.objects as f64),
        py(1.0),
        px(b.objects as f64 * reach),
        py(reach),
        px(b.objects as f64 * reach) + 4.0,
        py(reach) + 12.0,
        w / 2.0,
        h - m + 36.0
    ));
    for (i, (name, colour, f, base)) in series.iter().enumerate() {
        let points: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{:.1},{:.1}",
                    px(r.objects as f64),
                    py(f(r) / base(b).max(1e-9))
                )
            })
            .collect();
        s.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>\n\
             <text x=\"{:.1}\" y=\"{:.1}\" fill=\"{colour}\">{name}</text>\n",
            points.join(" "),
            m + 10.0,
            m + 16.0 * i as f64
        ));
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row survives its CSV line; the scene has N objects.
    #[test]
    fn rows_and_scene() {
        let r = ObjectsRow {
            objects: 100,
            prepare_ms: 1.5,
            first_frame_ms: 2.0,
            first_scene_ms: 9.0,
            first_shadow_ms: 8.5,
            scene_ms: 3.25,
            shadow_ms: 4.0,
            record_ms: 0.5,
            draws: 2,
            caster_calls: 3,
            coarse: 100,
            empty: 40,
            empty_casters: 250,
            coverage: 0.0125,
            peak_mb: 120.0,
            seen: 60,
            floor_ms: 2.5,
        };
        assert_eq!(ObjectsRow::parse(&r.csv()), Some(r.clone()));
        assert_eq!(HEADER.split(',').count(), r.csv().split(',').count());
        assert_eq!(grid_scene(37).matches("[[objects]]").count(), 37);
        assert!(svg(&[r.clone(), ObjectsRow { objects: 1000, ..r }]).contains("polyline"));
    }
}
