//! `texgen`: writes cobble's procedural textures (original work, fixed
//! seeds) into `data/textures/`:
//! - `cobble_height.png` 16-bit height (white = top), tileable Voronoi
//!   cobblestones with rounded tops and deep mortar joints;
//! - `cobble_albedo.png` sRGB albedo matching the stones.
//!
//! - `../meshes/vase.obj` + `vase.mtl`: a lathed vase with UVs and
//!   normals whose MTL points at the textures (`map_Kd`, `disp -bm`).
//!
//! - `../hardcases/`: the hard-case suite (docs/material.md, "Hard cases"): height maps that
//!   stress the methods and one scene per case.
//!
//! - `../scaling/`: scenes for how cost grows with depth scale and with
//!   texture size (the same field at 128² to 1024²).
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
    write_hardcases(&dir.join("../hardcases"))?;
    write_scaling(&dir.join("../scaling"))?;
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

fn save16(path: &std::path::Path, n: u32, f: impl Fn(u32, u32) -> f32) -> anyhow::Result<()> {
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(n, n, |i, j| {
        image::Luma([(f(i, j).clamp(0.0, 1.0) * 65535.0).round() as u16])
    });
    img.save(path)?;
    Ok(())
}

fn save8(path: &std::path::Path, n: u32, f: impl Fn(u32, u32) -> f32) -> anyhow::Result<()> {
    let img = image::GrayImage::from_fn(n, n, |i, j| {
        image::Luma([(f(i, j).clamp(0.0, 1.0) * 255.0).round() as u8])
    });
    img.save(path)?;
    Ok(())
}

/// The hard cases measure the intersection itself, so they keep the full
/// effect at every distance (only `minify` exercises the LOD fade).
const LOD_OFF: &str = "lod_threshold = 10\n";

/// Height maps and scenes of the hard-case suite.
fn write_hardcases(dir: &std::path::Path) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir)?;
    let n = 256;
    // Vertical steps: four terraces.
    save16(&dir.join("steps.png"), n, |i, _| {
        1.0 - (i * 4 / n) as f32 / 3.0
    })?;
    // Binary mask: random 16-texel squares at 0 or 1.
    save16(&dir.join("binary.png"), n, |i, j| {
        if rand((i / 16) as i32, (j / 16) as i32, 50) > 0.5 {
            1.0
        } else {
            0.0
        }
    })?;
    // One-texel spikes on a low floor, every 16 texels.
    save16(&dir.join("spikes.png"), n, |i, j| {
        if i % 16 == 8 && j % 16 == 8 {
            1.0
        } else {
            0.1
        }
    })?;
    // One-texel thin walls on a grid of 32.
    save16(&dir.join("walls.png"), n, |i, j| {
        if i % 32 == 0 || j % 32 == 0 {
            1.0
        } else {
            0.2
        }
    })?;
    // Smooth ridges (rays skim just above their crests at grazing views).
    save16(&dir.join("ridges.png"), n, |i, _| {
        let x = i as f32 / n as f32 * 8.0 * std::f32::consts::TAU;
        0.5 + 0.5 * x.cos()
    })?;
    // Gaussian bumps in 16 and 8 bits (the same field).
    let bumps = |i: u32, j: u32| {
        let (x, y) = ((i % 64) as f32 - 31.5, (j % 64) as f32 - 31.5);
        (-(x * x + y * y) / 200.0).exp()
    };
    save16(&dir.join("bumps16.png"), n, bumps)?;
    save8(&dir.join("bumps8.png"), n, bumps)?;
    std::fs::write(
        dir.join("degenerate.obj"),
        "# A quad whose left triangle has all three UVs equal (degenerate).\n\
         v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n\
         vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\nvn 0 1 0\n\
         f 1/4/1 4/4/1 3/4/1\nf 1/1/1 3/3/1 2/2/1\n",
    )?;

    // (name, height, depth scale, camera angle from the normal in degrees,
    //  light elevation in degrees, extra material keys, object keys)
    let cob = "builtin:cobblestone";
    let cases: &[(&str, &str, f32, f32, f32, &str, &str)] = &[
        ("grazing-60", cob, 0.05, 60.0, 35.0, "", ""),
        ("grazing-80", cob, 0.05, 80.0, 35.0, "", ""),
        ("grazing-85", cob, 0.05, 85.0, 35.0, "", ""),
        ("grazing-88", cob, 0.05, 88.0, 35.0, "", ""),
        ("grazing-89", cob, 0.05, 89.0, 35.0, "", ""),
        ("deep", cob, 0.2, 60.0, 35.0, "", ""),
        ("steps", "steps.png", 0.08, 70.0, 35.0, "", ""),
        ("binary", "binary.png", 0.05, 70.0, 35.0, "", ""),
        ("spikes", "spikes.png", 0.05, 70.0, 30.0, "", ""),
        ("thin-walls", "walls.png", 0.05, 75.0, 30.0, "", ""),
        ("ridge-skim", "ridges.png", 0.03, 86.0, 30.0, "", ""),
        ("light-1", cob, 0.05, 45.0, 1.0, "", ""),
        ("light-3", cob, 0.05, 45.0, 3.0, "", ""),
        ("light-5", cob, 0.05, 45.0, 5.0, "", ""),
        ("bits-8", "bumps8.png", 0.05, 70.0, 30.0, "", ""),
        ("bits-16", "bumps16.png", 0.05, 70.0, 30.0, "", ""),
        (
            "outside-uv",
            cob,
            0.1,
            70.0,
            35.0,
            "addressing = \"clamp\"\ndiscard_outside = true\n",
            "",
        ),
        (
            "mirrored",
            cob,
            0.05,
            60.0,
            35.0,
            "",
            "mesh = \"../meshes/mirrored_quad.obj\"\n",
        ),
        (
            "non-uniform",
            cob,
            0.05,
            60.0,
            35.0,
            "",
            "scale = [1.6, 1.0, 0.6]\n",
        ),
        (
            "degenerate-uv",
            cob,
            0.05,
            50.0,
            35.0,
            "",
            "mesh = \"degenerate.obj\"\n",
        ),
    ];
    for (name, height, ds, view, light, mat, obj) in cases {
        let (va, la) = (view.to_radians(), light.to_radians());
        let dist = 1.6;
        let mut t = String::new();
        writeln!(t, "# Hard case `{name}` (generated by tools/texgen).")?;
        writeln!(t, "[camera]")?;
        writeln!(
            t,
            "position = [0.0, {:.6}, {:.6}]",
            dist * va.cos(),
            dist * va.sin()
        )?;
        writeln!(
            t,
            "target = [0.0, 0.0, 0.0]\nfov = 40\nnear = 0.01\nfar = 50"
        )?;
        writeln!(
            t,
            "[[lights]]\ndirection = [{:.6}, {:.6}, {:.6}]",
            -0.8 * la.cos(),
            la.sin(),
            -0.6 * la.cos()
        )?;
        writeln!(
            t,
            "[materials.m]\nheight = \"{height}\"\ndepth_scale = {ds}\n{LOD_OFF}{mat}"
        )?;
        writeln!(t, "[[objects]]")?;
        if obj.contains("mesh =") {
            write!(t, "{obj}")?;
        } else {
            write!(t, "mesh = \"plane\"\nsize = 2\n{obj}")?;
        }
        let tiling = if *name == "outside-uv" { 1 } else { 2 };
        writeln!(t, "tiling = {tiling}\nmaterial = \"m\"")?;
        std::fs::write(dir.join(format!("{name}.toml")), t)?;
    }
    // Magnification (one texel over ~50 px at 512²) and minification
    // through the LOD band.
    std::fs::write(
        dir.join("magnify.toml"),
        "# Hard case `magnify`: one texel over ~50 pixels at 512x512.\n\
         [camera]\nposition = [-0.0606, 0.05, 0.0732]\ntarget = [-0.0606, 0.0, 0.0332]\nfov = 32\nnear = 0.001\nfar = 10\n\
         [[lights]]\ndirection = [-0.7, 0.45, -0.3]\n\
         [materials.m]\nheight = \"builtin:cobblestone\"\ndepth_scale = 0.02\nlod_threshold = 10\n\
         [[objects]]\nmesh = \"plane\"\nsize = 2\ntiling = 1\nmaterial = \"m\"\n",
    )?;
    std::fs::write(
        dir.join("minify.toml"),
        "# Hard case `minify`: a long plane through the LOD band to bump mapping.\n\
         [camera]\nposition = [0.0, 0.8, 2.0]\ntarget = [0.0, 0.0, -4.0]\nfov = 50\nnear = 0.05\nfar = 100\n\
         [[lights]]\ndirection = [-0.7, 0.35, -0.45]\n\
         [materials.m]\nheight = \"builtin:cobblestone\"\ndepth_scale = 0.06\n\
         [[objects]]\nmesh = \"plane\"\nsize = 40\ntiling = 20\ntranslate = [0.0, 0.0, -16.0]\nmaterial = \"m\"\n",
    )?;
    Ok(())
}

/// Scaling scenes: the cobblestones at four depth scales, and a bump field
/// at four texture sizes (same content, feature size proportional).
fn write_scaling(dir: &std::path::Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let scene = |height: &str, ds: f32| {
        format!(
            "# Scaling scene (generated by tools/texgen).\n[camera]\nposition = [0.0, 0.8, 1.386]\ntarget = [0.0, 0.0, 0.0]\nfov = 40\n\
             [[lights]]\ndirection = [-0.655, 0.574, -0.491]\n\
             [materials.m]\nheight = \"{height}\"\ndepth_scale = {ds}\n{LOD_OFF}\n\
             [[objects]]\nmesh = \"plane\"\nsize = 2\ntiling = 2\nmaterial = \"m\"\n"
        )
    };
    for ds in [0.025f32, 0.05, 0.1, 0.2] {
        std::fs::write(
            dir.join(format!("depth-{ds}.toml")),
            scene("builtin:cobblestone", ds),
        )?;
    }
    for n in [128u32, 256, 512, 1024] {
        let period = n / 4;
        save16(&dir.join(format!("bumps-{n}.png")), n, |i, j| {
            let c = period as f32 / 2.0 - 0.5;
            let (x, y) = ((i % period) as f32 - c, (j % period) as f32 - c);
            let r = period as f32 / 5.0;
            (-(x * x + y * y) / (2.0 * r * r)).exp()
        })?;
        std::fs::write(
            dir.join(format!("texture-{n:04}.toml")),
            scene(&format!("bumps-{n}.png"), 0.05),
        )?;
    }
    Ok(())
}
