//! Block-compressed maps from DDS and KTX2 files (docs/material.md,
//! "Texture containers"): a BC4 height and a BC5 normal map are uploaded
//! as the files hold them, so a scene whose maps are those files renders
//! bit for bit as the same scene with PNG maps and `compression = "bc"`
//! (which encodes the same blocks); a file with only its base level gets
//! the rest of the chain on the CPU; formats and options that cannot work
//! are refused naming the field, the file and the format.

mod common;

use std::path::{Path, PathBuf};

use cobble::scene::bc::{self, Channel};
use cobble::scene::load::load_scene;
use cobble::scene::texfile::{write_dds, write_ktx2, TexFormat};
use cobble::scene::{Compression, Scene};
use cobble::{Method, Renderer};

struct Dir(PathBuf);

impl Dir {
    fn new(tag: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("cobble-texfiles-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
    fn write(&self, name: &str, bytes: &[u8]) {
        std::fs::write(self.0.join(name), bytes).unwrap();
    }
    /// A plane scene file whose material has `material` (TOML lines).
    fn scene(&self, name: &str, material: &str) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(
            &path,
            format!(
                "[camera]\nposition = [0.0, 0.9, 0.9]\ntarget = [0.0, 0.0, 0.0]\nfov = 40\n\
                 [[lights]]\ndirection = [-0.655, 0.574, -0.491]\n\
                 [materials.m]\ndepth_scale = 0.05\n{material}\n\
                 [[objects]]\nmesh = \"plane\"\nsize = 2\ntiling = 2\nmaterial = \"m\"\n"
            ),
        )
        .unwrap();
        path
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// The built-in cobblestone height as one channel in [0, 1].
fn cobble_height() -> Channel {
    let h = Scene::plane().materials[0].height.clone();
    Channel {
        width: h.width,
        height: h.height,
        values: (0..h.height)
            .flat_map(|j| (0..h.width).map(move |i| (i, j)))
            .map(|(i, j)| h.get(i, j))
            .collect(),
    }
}

/// A wavy RGBA8 normal map, `w × w`.
fn normal_map(w: u32) -> Vec<u8> {
    (0..w * w)
        .flat_map(|k| {
            let (x, y) = ((k % w) as f32, (k / w) as f32);
            let n =
                glam::Vec3::new((x * 0.21).sin() * 0.4, (y * 0.13).cos() * 0.4, 1.0).normalize();
            let b = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
            [b(n.x), b(-n.y), b(n.z), 255]
        })
        .collect()
}

/// The BC4 chain `compression = "bc"` encodes from `c`.
fn bc4_chain(c: &Channel) -> Vec<Vec<u8>> {
    c.clone()
        .chain(bc::bc_levels(c.width, c.height))
        .iter()
        .map(bc::bc4_encode)
        .collect()
}

/// The BC5 chain `compression = "bc"` encodes from an RGBA8 map.
fn bc5_chain(rgba: &[u8], w: u32) -> Vec<Vec<u8>> {
    let channel = |c: usize| Channel {
        width: w,
        height: w,
        values: rgba
            .chunks_exact(4)
            .map(|t| f32::from(t[c]) / 255.0)
            .collect(),
    };
    let n = bc::bc_levels(w, w);
    let (x, y) = (channel(0).chain(n), channel(1).chain(n));
    x.iter()
        .zip(&y)
        .map(|(a, b)| bc::bc5_encode(a, b))
        .collect()
}

fn write_png16(path: &Path, c: &Channel) {
    let data: Vec<u16> = c
        .values
        .iter()
        .map(|v| (v * 65535.0).round() as u16)
        .collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(c.width, c.height, data)
        .unwrap()
        .save(path)
        .unwrap();
}

/// Files holding the blocks render exactly as the PNGs compressed by
/// cobble (pom-secant and exact, colour, depth and every AOV), and the
/// material is block-compressed without asking; a DDS with its base level
/// only renders within a small colour difference of the full chain (the
/// same picture for `exact`, which reads level 0 only).
#[test]
fn dds_and_ktx2_blocks_render_as_compression_bc() {
    let dir = Dir::new("render");
    let height = cobble_height();
    let nw = 256;
    let normal = normal_map(nw);
    write_png16(&dir.0.join("h.png"), &height);
    image::RgbaImage::from_raw(nw, nw, normal.clone())
        .unwrap()
        .save(dir.0.join("n.png"))
        .unwrap();
    let (w, h) = (height.width, height.height);
    let h_levels = bc4_chain(&height);
    let n_levels = bc5_chain(&normal, nw);
    dir.write("h.dds", &write_dds(TexFormat::Bc4, w, h, &h_levels));
    dir.write("n.ktx2", &write_ktx2(TexFormat::Bc5, nw, nw, &n_levels));
    dir.write("h0.dds", &write_dds(TexFormat::Bc4, w, h, &h_levels[..1]));
    let pngs = load_scene(&dir.scene(
        "png.toml",
        "height = \"h.png\"\nnormal = \"n.png\"\ncompression = \"bc\"",
    ))
    .unwrap();
    let files =
        load_scene(&dir.scene("files.toml", "height = \"h.dds\"\nnormal = \"n.ktx2\"")).unwrap();
    let base =
        load_scene(&dir.scene("base.toml", "height = \"h0.dds\"\nnormal = \"n.ktx2\"")).unwrap();
    let m = &files.materials[0];
    assert_eq!(m.params.compression, Compression::Bc);
    assert_eq!(
        m.sources.height_blocks.as_deref().map(<[_]>::len),
        Some(h_levels.len())
    );
    assert_eq!(
        m.sources.normal_blocks.as_deref().map(<[_]>::len),
        Some(n_levels.len())
    );
    // The CPU copy is the blocks' level 0 decoded.
    let decoded = bc::bc4_decode(&h_levels[0], w, h, 8, 0);
    let worst = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| (m.height.get(i, j) - decoded.values[(j * w + i) as usize]).abs())
        .fold(0.0f32, f32::max);
    assert!(worst <= 0.5 / 65535.0 + 1e-7, "CPU height off by {worst}");

    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    for method in [Method::PomSecant, Method::Exact] {
        let o = common::layout_options(method);
        let (a, bytes_a) = common::render_with_bytes(&mut r, &pngs, &o);
        let (b, bytes_b) = common::render_with_bytes(&mut r, &files, &o);
        common::assert_same_frame(&a, &b, method.name());
        assert_eq!(bytes_a, bytes_b, "{}: texture bytes", method.name());
        let (c, _) = common::render_with_bytes(&mut r, &base, &o);
        let diff: u64 = a
            .rgba8
            .iter()
            .zip(&c.rgba8)
            .map(|(x, y)| u64::from(x.abs_diff(*y)))
            .sum();
        let mean = diff as f64 / a.rgba8.len() as f64;
        eprintln!(
            "{}: the full chain and the base level only differ by {mean:.3}/255 on average",
            method.name()
        );
        if method == Method::Exact {
            // The exact tier reads level 0 only.
            assert!(
                a.rgba8 == c.rgba8,
                "exact: the base level alone changed the picture"
            );
        } else {
            // The continued chain is encoded from decoded blocks, not from
            // the source: close, not equal.
            assert!(
                a.rgba8 != c.rgba8,
                "pom-secant: the file's levels 1.. were not used"
            );
            assert!(
                mean < 1.5,
                "{}: mean colour difference {mean}",
                method.name()
            );
        }
    }
    common::assert_clean(&d);
}

/// What cannot work is refused naming the field and the file, and why.
#[test]
fn unreadable_texture_files_are_refused_by_name() {
    let dir = Dir::new("errors");
    let levels = |format: TexFormat| {
        vec![(0..format.level_bytes(8, 8))
            .map(|i| i as u8)
            .collect::<Vec<u8>>()]
    };
    dir.write(
        "bc5.dds",
        &write_dds(TexFormat::Bc5, 8, 8, &levels(TexFormat::Bc5)),
    );
    dir.write(
        "bc4.ktx2",
        &write_ktx2(TexFormat::Bc4, 8, 8, &levels(TexFormat::Bc4)),
    );
    dir.write(
        "r16.ktx2",
        &write_ktx2(TexFormat::R16, 8, 8, &levels(TexFormat::R16)),
    );
    let mut bc7 = write_dds(TexFormat::Bc4, 8, 8, &levels(TexFormat::Bc4));
    bc7[128..132].copy_from_slice(&98u32.to_le_bytes());
    dir.write("bc7.dds", &bc7);
    let mut basis = write_ktx2(TexFormat::Bc4, 8, 8, &levels(TexFormat::Bc4));
    basis[44..48].copy_from_slice(&1u32.to_le_bytes());
    dir.write("basis.ktx2", &basis);
    let rgba = write_ktx2(TexFormat::Bc4, 8, 8, &levels(TexFormat::Bc4));
    dir.write("short.ktx2", &rgba[..rgba.len() - 3]);
    let load =
        |material: &str| load_scene(&dir.scene("s.toml", material)).map_err(|e| e.to_string());
    for (material, field, words) in [
        (
            "height = \"bc5.dds\"",
            "materials.m.height",
            vec!["bc5.dds", "BC5_UNORM", "one channel"],
        ),
        (
            "height = \"bc7.dds\"",
            "materials.m.height",
            vec!["bc7.dds", "BC7"],
        ),
        (
            "height = \"basis.ktx2\"",
            "materials.m.height",
            vec!["basis.ktx2", "Basis Universal"],
        ),
        (
            "height = \"short.ktx2\"",
            "materials.m.height",
            vec!["short.ktx2", "beyond the end"],
        ),
        (
            "height = \"builtin:cobblestone\"\nnormal = \"bc4.ktx2\"",
            "materials.m.normal",
            vec!["bc4.ktx2", "BC4_UNORM", "BC5"],
        ),
        (
            "height = \"builtin:cobblestone\"\nalbedo = \"bc4.ktx2\"",
            "materials.m.albedo",
            vec!["bc4.ktx2", "block-compressed albedo"],
        ),
        (
            "height = \"bc4.ktx2\"\ncompression = \"none\"",
            "materials.m.compression",
            vec!["bc4.ktx2", "BC4"],
        ),
        (
            "height = \"bc4.ktx2\"\npacked = true",
            "materials.m.compression",
            vec!["packed"],
        ),
    ] {
        let err = load(material).expect_err(material);
        assert!(err.contains(field), "{material}: {err}");
        for w in words {
            assert!(err.contains(w), "{material}: `{w}` missing from: {err}");
        }
    }
    // Uncompressed levels are read as images: a 16-bit height.
    let s = load("height = \"r16.ktx2\"").unwrap();
    let m = &s.materials[0];
    assert_eq!(
        (m.height.width, m.params.compression),
        (8, Compression::None)
    );
    assert!((m.height.get(1, 0) - f32::from(u16::from_le_bytes([2, 3])) / 65535.0).abs() < 1e-7);
}
