//! `texgen`: writes cobble's procedural textures (original work, fixed
//! seeds) into `data/textures/`:
//! - `cobble_height.png` 16-bit height (white = top), tileable Voronoi
//!   cobblestones with rounded tops and deep mortar joints;
//! - `cobble_albedo.png` sRGB albedo matching the stones.
//!
//! - `../meshes/vase.obj` + `vase.mtl`: a lathed vase with UVs and
//!   normals whose MTL points at the textures (`map_Kd`, `disp -bm`).
//!
//! Run: `cargo run -p texgen -- data/textures` (output is deterministic).

use std::path::PathBuf;

const SIZE: u32 = 512;
const CELLS: i32 = 6;
const SEED: u32 = 0x00c0_bb1e;

fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

fn rand(a: i32, b: i32, k: u32) -> f32 {
    let h = hash(
        (a as u32).wrapping_mul(73_856_093) ^ (b as u32).wrapping_mul(19_349_663) ^ hash(k ^ SEED),
    );
    (h & 0x00ff_ffff) as f32 / 16_777_216.0
}

/// Periodic value noise with `period` lattice cells over [0,1).
fn noise(u: f32, v: f32, period: i32, k: u32) -> f32 {
    let (x, y) = (u * period as f32, v * period as f32);
    let (i, j) = (x.floor() as i32, y.floor() as i32);
    let (fx, fy) = (x - i as f32, y - j as f32);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let g = |a: i32, b: i32| rand(a.rem_euclid(period), b.rem_euclid(period), k);
    let top = g(i, j) + (g(i + 1, j) - g(i, j)) * s(fx);
    let bot = g(i, j + 1) + (g(i + 1, j + 1) - g(i, j + 1)) * s(fx);
    top + (bot - top) * s(fy)
}

fn fbm(u: f32, v: f32, k: u32) -> f32 {
    let mut sum = 0.0;
    let mut amp = 0.5;
    let mut period = 8;
    for o in 0..4 {
        sum += amp * noise(u, v, period, k + o);
        amp *= 0.5;
        period *= 2;
    }
    sum
}

/// Feature point of cell (a, b) in [0,1)² units (periodic).
fn feature(a: i32, b: i32) -> (f32, f32) {
    let (ca, cb) = (a.rem_euclid(CELLS), b.rem_euclid(CELLS));
    // Rows are offset by half a cell like a laid pavement.
    let off = if cb % 2 == 1 { 0.5 } else { 0.0 };
    let jx = 0.5 + off + 0.5 * (rand(ca, cb, 1) - 0.5);
    let jy = 0.5 + 0.4 * (rand(ca, cb, 2) - 0.5);
    (
        (a as f32 + jx) / CELLS as f32,
        (b as f32 + jy) / CELLS as f32,
    )
}

struct Sample {
    height: f32,
    cell: (i32, i32),
    edge: f32,
}

fn sample(u: f32, v: f32) -> Sample {
    let (cx, cy) = (
        (u * CELLS as f32).floor() as i32,
        (v * CELLS as f32).floor() as i32,
    );
    let mut best = (f32::MAX, (0, 0), (0.0, 0.0));
    let mut second = f32::MAX;
    let mut pts = Vec::with_capacity(25);
    for dy in -2..=2 {
        for dx in -2..=2 {
            let (a, b) = (cx + dx, cy + dy);
            let (px, py) = feature(a, b);
            // Anisotropic metric: stones a little wider than deep.
            let d = ((u - px) * 0.9).hypot(v - py);
            pts.push((d, (a, b), (px, py)));
        }
    }
    for &(d, c, p) in &pts {
        if d < best.0 {
            second = best.0;
            best = (d, c, p);
        } else if d < second {
            second = d;
        }
    }
    let cell_size = 1.0 / CELLS as f32;
    let edge = (second - best.0) / cell_size; // 0 on the joint
    let r = best.0 / cell_size;
    let (ca, cb) = (best.1 .0.rem_euclid(CELLS), best.1 .1.rem_euclid(CELLS));
    let gap = 0.06;
    let bevel = 0.35;
    let t = ((edge - gap) / bevel).clamp(0.0, 1.0);
    let shoulder = (1.0 - (1.0 - t) * (1.0 - t)).sqrt();
    let dome = 1.0 - 0.55 * r * r;
    let stone_h = 0.82 + 0.18 * rand(ca, cb, 3);
    let rough = 0.06 * (fbm(u, v, 10) - 0.5);
    let mortar = 0.08 + 0.04 * fbm(u, v, 20);
    let height = (mortar + (stone_h * dome + rough - mortar) * shoulder).clamp(0.0, 1.0);
    Sample {
        height,
        cell: (ca, cb),
        edge,
    }
}

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "data/textures".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let mut height = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(SIZE, SIZE);
    let mut albedo = image::RgbImage::new(SIZE, SIZE);
    for j in 0..SIZE {
        for i in 0..SIZE {
            let (u, v) = (
                (i as f32 + 0.5) / SIZE as f32,
                (j as f32 + 0.5) / SIZE as f32,
            );
            let s = sample(u, v);
            height.put_pixel(i, j, image::Luma([(s.height * 65535.0).round() as u16]));
            let (a, b) = s.cell;
            let tone = 0.55 + 0.8 * rand(a, b, 4);
            let warm = rand(a, b, 5);
            let speck = 0.85 + 0.3 * fbm(u * 1.0, v * 1.0, 30);
            let stone = [
                (0.30 + 0.08 * warm) * tone * speck,
                (0.27 + 0.03 * warm) * tone * speck,
                (0.24 - 0.03 * warm) * tone * speck,
            ];
            let grit = 0.8 + 0.4 * fbm(u, v, 40);
            let mortar = [0.16 * grit, 0.15 * grit, 0.13 * grit];
            let m = ((s.edge - 0.04) / 0.08).clamp(0.0, 1.0);
            let px: Vec<u8> = (0..3)
                .map(|c| {
                    let lin = (mortar[c] + (stone[c] - mortar[c]) * m).clamp(0.0, 1.0);
                    let srgb = if lin <= 0.003_130_8 {
                        lin * 12.92
                    } else {
                        1.055 * lin.powf(1.0 / 2.4) - 0.055
                    };
                    (srgb * 255.0).round() as u8
                })
                .collect();
            albedo.put_pixel(i, j, image::Rgb([px[0], px[1], px[2]]));
        }
    }
    write_vase(&dir.join("../meshes"))?;
    height.save(dir.join("cobble_height.png"))?;
    albedo.save(dir.join("cobble_albedo.png"))?;
    println!(
        "wrote {}/cobble_height.png and cobble_albedo.png ({SIZE}x{SIZE})",
        dir.display()
    );
    Ok(())
}

/// A surface of revolution: radius r(y) over y in [0, 1.2], 48 segments
/// around (u in [0, 3]) and 24 up (v in [0, 1], top-down in the file).
fn write_vase(dir: &std::path::Path) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir)?;
    let (nu, nv) = (48usize, 24usize);
    let r = |y: f32| 0.35 + 0.18 * (y * 4.2).sin() + 0.08 * y;
    let mut o = String::from("# Lathed vase generated by tools/texgen\nmtllib vase.mtl\no vase\n");
    for j in 0..=nv {
        let y = 1.2 * j as f32 / nv as f32;
        for i in 0..=nu {
            let a = std::f32::consts::TAU * i as f32 / nu as f32;
            writeln!(o, "v {:.6} {:.6} {:.6}", r(y) * a.cos(), y, -r(y) * a.sin())?;
        }
    }
    for j in 0..=nv {
        for i in 0..=nu {
            writeln!(
                o,
                "vt {:.6} {:.6}",
                3.0 * i as f32 / nu as f32,
                j as f32 / nv as f32
            )?;
        }
    }
    for j in 0..=nv {
        let y = 1.2 * j as f32 / nv as f32;
        let dr = (r(y + 1e-3) - r(y - 1e-3)) / 2e-3;
        for i in 0..=nu {
            let a = std::f32::consts::TAU * i as f32 / nu as f32;
            let (nx, ny, nz) = (a.cos(), -dr, -a.sin());
            let l = (nx * nx + ny * ny + nz * nz).sqrt();
            writeln!(o, "vn {:.6} {:.6} {:.6}", nx / l, ny / l, nz / l)?;
        }
    }
    o.push_str("usemtl vase\n");
    let row = nu + 1;
    for j in 0..nv {
        for i in 0..nu {
            let a = j * row + i + 1;
            let (b, c, d) = (a + 1, a + row, a + row + 1);
            writeln!(o, "f {a}/{a}/{a} {b}/{b}/{b} {d}/{d}/{d} {c}/{c}/{c}")?;
        }
    }
    std::fs::write(dir.join("vase.obj"), o)?;
    std::fs::write(
        dir.join("vase.mtl"),
        "# Material of vase.obj: cobble's textures\nnewmtl vase\nKd 0.8 0.8 0.8\nmap_Kd ../textures/cobble_albedo.png\ndisp -bm 0.03 ../textures/cobble_height.png\n",
    )?;
    Ok(())
}
