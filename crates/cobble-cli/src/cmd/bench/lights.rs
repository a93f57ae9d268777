//! `cobble bench --lights`: the cost of lights. One scene (the default
//! scene, or the `--scenes` file) rendered with 1, 2, 4 and 8 lights —
//! its first light, then point lights in a ring around the camera's target,
//! every one casting self-shadow rays — with shadow maps on and off. Each
//! configuration is warmed up and timed by GPU timestamps (median of K
//! frames: the scene pass and the shadow-map pass apart) and reported as a
//! ratio to the 1-light, maps-off frame of the same run (docs/lighting.md).
//! Writes `lights.csv` and `lights.md` when an output directory is given.

use std::path::Path;

use anyhow::Context;

use super::sweep::median;
use crate::output::Staged;
use cobble::scene::{Light, Scene};
use cobble::View;
use cobble::{Method, RenderOptions, Renderer};
use glam::Vec3;

/// Light counts swept.
pub const COUNTS: [usize; 4] = [1, 2, 4, 8];

/// One configuration's figures.
#[derive(Clone, Debug)]
pub struct LightsRow {
    pub lights: usize,
    pub maps: bool,
    /// Shadow-map tiles drawn per frame.
    pub tiles: u32,
    pub scene_ms: f64,
    pub shadow_ms: f64,
}

impl LightsRow {
    fn total(&self) -> f64 {
        self.scene_ms + self.shadow_ms
    }
}

/// `scene` with `n` lights: its own first light (a sun if it has none),
/// then warm point lights on a ring around the camera's target.
pub fn with_lights(scene: &Scene, n: usize) -> Scene {
    let mut s = scene.clone();
    let first = scene
        .lights
        .first()
        .cloned()
        .unwrap_or_else(|| Light::directional(Vec3::new(-0.6, 0.5, -0.3), Vec3::ONE, 1.0));
    let target = scene.camera.target;
    let reach = (scene.camera.position - target).length().max(0.5);
    s.lights = std::iter::once(first)
        .chain((1..n).map(|k| {
            let a = k as f32 * std::f32::consts::TAU / (n - 1).max(1) as f32;
            let p = target + Vec3::new(a.cos(), 0.0, a.sin()) * (0.6 * reach) + Vec3::Y * 0.5;
            Light::point(p, reach, Vec3::new(1.0, 0.7, 0.45), 0.4)
        }))
        .collect();
    s
}

/// Runs the sweep; prints the table and writes it under `out`.
pub fn run(
    renderer: &mut Renderer,
    scene: &Scene,
    name: &str,
    size: u32,
    frames: usize,
    out: Option<&Path>,
) -> anyhow::Result<Vec<LightsRow>> {
    let mut rows = Vec::new();
    for maps in [false, true] {
        for n in COUNTS {
            let s = with_lights(scene, n);
            let opts = RenderOptions {
                width: size,
                height: size,
                method: Method::default_method(),
                shadow_maps: maps,
                ..Default::default()
            };
            let mut p = renderer.prepare(&s, &opts)?;
            let view = View::of(&s);
            renderer.render(&mut p, &view, &opts)?;
            let (mut scene_ms, mut shadow_ms) = (Vec::new(), Vec::new());
            for _ in 0..frames {
                let f = renderer.render(&mut p, &view, &opts)?;
                scene_ms.push(f.gpu_ms);
                shadow_ms.push(f.shadow_ms);
            }
            rows.push(LightsRow {
                lights: n,
                maps,
                tiles: p.shadow_tiles().0,
                scene_ms: median(scene_ms),
                shadow_ms: median(shadow_ms),
            });
        }
    }
    let table = table(&rows, name, size);
    let table = table.as_str();
    println!("{table}");
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut csv = String::from("scene,lights,maps,tiles,scene_ms,shadow_ms,ratio\n");
        let base = rows[0].total().max(1e-9);
        for r in &rows {
            csv.push_str(&format!(
                "{name},{},{},{},{:.4},{:.4},{:.3}\n",
                r.lights,
                r.maps,
                r.tiles,
                r.scene_ms,
                r.shadow_ms,
                r.total() / base
            ));
        }
        let mut files = Staged::default();
        files.text(&dir.join("lights.csv"), &csv)?;
        files.text(&dir.join("lights.md"), table)?;
        files.commit()?;
    }
    Ok(rows)
}

/// The markdown table: GPU times and the ratio to the first row.
fn table(rows: &[LightsRow], name: &str, size: u32) -> String {
    let base = rows[0].total().max(1e-9);
    let mut t = format!(
        "lights on {name} at {size}², {} (ratio to 1 light, maps off)\n\n\
         | lights | shadow maps | tiles | scene pass (ms) | shadow pass (ms) | ratio |\n\
         |---|---|---|---|---|---|\n",
        Method::default_method().name()
    );
    for r in rows {
        t.push_str(&format!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.2}× |\n",
            r.lights,
            if r.maps { "on" } else { "off" },
            r.tiles,
            r.scene_ms,
            r.shadow_ms,
            r.total() / base
        ));
    }
    t
}
