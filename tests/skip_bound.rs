//! How much of the default cast's linear search a max-height pyramid could
//! skip (docs/speed-vs-error.md, "Empty-space skipping: the measured
//! ceiling"), on the rays of real views: the entry point and parallax
//! offset of every pixel come from `pom-secant`'s AOVs, the first hit from
//! the exact reference (`cobble-truth`), the bounds from a CPU max pyramid
//! over the bilinear cells (each cell bounded by its four corner texels,
//! as `glsl/maxmip.comp` bounds them).
//!
//! Two skips are measured, both conservative by construction and checked
//! to be (no bound may start the search past the exact hit):
//! - **global**: one bound for the whole ray, from the pyramid level whose
//!   nodes span its extent (the exact tier's start level);
//! - **4 segments**: one bound per quarter of the ray's depth; the search
//!   starts in the first quarter whose bound allows a crossing, at the
//!   bound's depth.
//!
//! The figure is the share of the depth before the hit (what the uniform
//! search steps through before it brackets the crossing) that each skip
//! removes.

use crate::common;

use cobble::scene::load::load_scene;
use cobble::{Method, Renderer};
use cobble_truth::metrics::samples;
use cobble_truth::HeightField;

/// Max heights per node, level 0 = bilinear cells, each level the 2×2 max
/// of the one below (sides halved, at least 1).
struct Pyramid {
    levels: Vec<(usize, usize, Vec<f64>)>,
}

impl Pyramid {
    fn new(f: &HeightField) -> Pyramid {
        let (w, h) = (f.width as i64, f.height as i64);
        let texel = |i: i64, j: i64| {
            let (i, j) = f.addressing.texel(i, j, w, h);
            f.data[(j * w + i) as usize]
        };
        let cells: Vec<f64> = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| {
                texel(i, j)
                    .max(texel(i + 1, j))
                    .max(texel(i, j + 1))
                    .max(texel(i + 1, j + 1))
            })
            .collect();
        let mut levels = vec![(f.width, f.height, cells)];
        while levels.last().unwrap().0 > 1 || levels.last().unwrap().1 > 1 {
            let (lw, lh, v) = levels.last().unwrap();
            let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
            let at = |x: usize, y: usize| v[y.min(lh - 1) * lw + x.min(lw - 1)];
            let next: Vec<f64> = (0..nh)
                .flat_map(|y| (0..nw).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let (x0, y0) = (2 * x, 2 * y);
                    at(x0, y0)
                        .max(at(x0 + 1, y0))
                        .max(at(x0, y0 + 1))
                        .max(at(x0 + 1, y0 + 1))
                })
                .collect();
            levels.push((nw, nh, next));
        }
        Pyramid { levels }
    }

    /// The largest height over every level-`k` node the UV segment from `a`
    /// to `b` passes through (the cell lattice has its origin at texel
    /// centres; the segment is walked in quarter-cell steps, ends
    /// included, and each step's node and its neighbours across the
    /// nearest node edges are taken).
    fn max_along(&self, f: &HeightField, a: [f64; 2], b: [f64; 2], k: usize) -> f64 {
        let k = k.min(self.levels.len() - 1);
        let (nw, nh, v) = &self.levels[k];
        let node = (1usize << k) as f64;
        let to_cell = |p: [f64; 2], t: f64| {
            (
                (p[0] + (b[0] - a[0]) * t) * f.width as f64 - 0.5,
                (p[1] + (b[1] - a[1]) * t) * f.height as f64 - 0.5,
            )
        };
        let len = ((b[0] - a[0]) * f.width as f64).abs() + ((b[1] - a[1]) * f.height as f64).abs();
        let steps = (len * 4.0).ceil().max(1.0) as usize;
        let wrap = |i: i64, n: usize| i.rem_euclid(n as i64) as usize;
        let mut m = 0.0f64;
        for s in 0..=steps {
            let (x, y) = to_cell(a, s as f64 / steps as f64);
            let (nx, ny) = ((x / node).floor() as i64, (y / node).floor() as i64);
            for (dx, dy) in [(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)] {
                m = m.max(v[wrap(ny + dy, *nh) * nw + wrap(nx + dx, *nw)]);
            }
        }
        m
    }
}

/// The level whose nodes are at least `texels` cells wide.
fn level_for(texels: f64) -> usize {
    texels.max(1.0).log2().ceil() as usize
}

struct Ceiling {
    pixels: usize,
    hit_depth: f64,
    global: f64,
    segments: f64,
}

fn ceiling(scene_file: &str) -> Ceiling {
    let scene = load_scene(scene_file.as_ref()).unwrap();
    let m = &scene.materials[0];
    let field = HeightField::of_material(m);
    let pyramid = Pyramid::new(&field);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let o = cobble::RenderOptions {
        width: 256,
        height: 256,
        method: Method::PomSecant,
        aov: true,
        ..Default::default()
    };
    let mut p = r.prepare(&scene, &o).unwrap();
    let frame = r.render(&mut p, &cobble::View::of(&scene), &o).unwrap();
    common::assert_clean(&d);
    let px = samples(frame.aov.as_ref().unwrap(), 1.0, f32::INFINITY);
    let (mut n, mut hit, mut global, mut segments) = (0, 0.0, 0.0, 0.0);
    for s in &px {
        let Some(t) = field.intersect_checked(s.entry, s.ppd) else {
            continue;
        };
        let at = |d: f64| [s.entry[0] + s.ppd[0] * d, s.entry[1] + s.ppd[1] * d];
        let extent = (s.ppd[0] * field.width as f64)
            .abs()
            .max((s.ppd[1] * field.height as f64).abs());
        let g = 1.0 - pyramid.max_along(&field, at(0.0), at(1.0), level_for(extent));
        let mut start = 1.0;
        for q in 0..4 {
            let (d0, d1) = (q as f64 / 4.0, (q + 1) as f64 / 4.0);
            let bound = 1.0 - pyramid.max_along(&field, at(d0), at(d1), level_for(extent / 4.0));
            if bound <= d1 {
                start = bound.max(d0);
                break;
            }
        }
        assert!(
            g <= t + 1e-9,
            "{scene_file}: global bound {g} past the hit {t}"
        );
        assert!(
            start <= t + 1e-9,
            "{scene_file}: segment bound {start} past the hit {t}"
        );
        n += 1;
        hit += t;
        global += g.max(0.0);
        segments += start.max(0.0);
    }
    Ceiling {
        pixels: n,
        hit_depth: hit / n as f64,
        global: global / hit,
        segments: segments / hit,
    }
}

/// The ceilings on the performance set's typical and grazing views and a
/// close-up, printed; the bounds never pass the exact hit (asserted per
/// pixel above), and a field whose top is below the reference plane (a
/// case where skipping must pay) has its global bound found.
#[test]
fn skip_ceilings_on_real_views() {
    for file in [
        "data/perf/typical.toml",
        "data/perf/grazing.toml",
        "data/scenes/closeup.toml",
    ] {
        let c = ceiling(file);
        eprintln!(
            "{file}: {} px, mean exact hit depth {:.3}; of the depth before the hit, the global \
             bound skips {:.1}%, the 4-segment bound {:.1}%",
            c.pixels,
            c.hit_depth,
            100.0 * c.global,
            100.0 * c.segments
        );
        assert!(c.pixels > 1000, "{file}: {} pixels", c.pixels);
        assert!(c.segments >= c.global - 1e-9);
    }
    // A field lowered to at most 0.5: every ray's first half is empty, and
    // both bounds know it.
    let dir = std::env::temp_dir().join(format!("cobble-skip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let low: Vec<u16> = (0..64 * 64).map(|k| ((k * 37 % 97) as u16) * 337).collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(64, 64, low)
        .unwrap()
        .save(dir.join("low.png"))
        .unwrap();
    let scene = dir.join("low.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0.0, 1.1314, 1.1314]\ntarget = [0.0, 0.0, 0.0]\nfov = 40\n\
         [[lights]]\ndirection = [-0.655, 0.574, -0.491]\n\
         [materials.m]\nheight = \"low.png\"\ndepth_scale = 0.05\n\
         [[objects]]\nmesh = \"plane\"\nsize = 2\nmaterial = \"m\"\n",
    )
    .unwrap();
    let c = ceiling(scene.to_str().unwrap());
    eprintln!(
        "a field below 0.5: mean hit depth {:.3}, global {:.1}%, 4 segments {:.1}%",
        c.hit_depth,
        100.0 * c.global,
        100.0 * c.segments
    );
    assert!(
        c.global > 0.5 / c.hit_depth - 0.01 && c.global <= 1.0,
        "{}",
        c.global
    );
    std::fs::remove_dir_all(&dir).ok();
}
