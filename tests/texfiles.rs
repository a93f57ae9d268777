//! Block-compressed maps from DDS and KTX2 files (docs/material.md,
//! "Texture containers"): a BC4 height and a BC5 normal map are uploaded
//! as the files hold them, so a scene whose maps are those files renders
//! bit for bit as the same scene with PNG maps and `compression = "bc"`
//! (which encodes the same blocks); a file with only its base level gets
//! the rest of the chain on the CPU; formats and options that cannot work
//! are refused naming the field, the file and the format.

use crate::common;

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
        let (mean, _) = common::colour_difference(&a, &c);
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
    let bc7 = TexFormat::Bc7 { srgb: true };
    dir.write("bc7.dds", &write_dds(bc7, 8, 8, &levels(bc7)));
    let mut bc6 = write_dds(bc7, 8, 8, &levels(bc7));
    bc6[128..132].copy_from_slice(&95u32.to_le_bytes());
    dir.write("bc6.dds", &bc6);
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
            vec!["bc7.dds", "BC7_SRGB", "one channel"],
        ),
        (
            "height = \"bc6.dds\"",
            "materials.m.height",
            vec!["bc6.dds", "BC6H"],
        ),
        (
            "height = \"builtin:cobblestone\"\nnormal = \"bc7.dds\"",
            "materials.m.normal",
            vec!["bc7.dds", "BC7_SRGB", "BC5"],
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
            vec!["bc4.ktx2", "BC4_UNORM", "an albedo is read from BC1"],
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

/// A 16×16 albedo of 4×4 blocks, each one colour, as RGBA8 and as BC1
/// blocks (both endpoints the colour in RGB565) and BC7 mode-6 blocks
/// (both endpoints the colour in 7 bits plus a shared odd bit).
fn block_albedo() -> (Vec<u8>, Vec<u8>, Vec<u8>, Vec<u8>) {
    let (mut rgba_bc1, mut rgba_bc7) = (vec![0u8; 16 * 16 * 4], vec![0u8; 16 * 16 * 4]);
    let (mut bc1, mut bc7) = (Vec::new(), Vec::new());
    for b in 0..16u32 {
        let (r, g, bl) = (
            (b * 53 + 17) % 256,
            (b * 97 + 80) % 256,
            (b * 29 + 200) % 256,
        );
        // BC1: 565, expanded by bit replication.
        let (r5, g6, b5) = (r >> 3, g >> 2, bl >> 3);
        let c = ((r5 << 11) | (g6 << 5) | b5) as u16;
        bc1.extend_from_slice(&c.to_le_bytes());
        bc1.extend_from_slice(&c.to_le_bytes());
        bc1.extend_from_slice(&[0; 4]);
        let e1 = [
            (r5 << 3) | (r5 >> 2),
            (g6 << 2) | (g6 >> 4),
            (b5 << 3) | (b5 >> 2),
        ];
        // BC7 mode 6: 7-bit endpoints and p bit 1, so each channel is odd.
        let q = [r >> 1, g >> 1, bl >> 1, 127];
        let mut bits: u128 = 1 << 6;
        let mut at = 7;
        for ch in q {
            for _ in 0..2 {
                bits |= (ch as u128) << at;
                at += 7;
            }
        }
        bits |= 0b11 << at; // p0 = p1 = 1; the 63 index bits stay 0
        bc7.extend_from_slice(&bits.to_le_bytes());
        let e7 = [q[0] * 2 + 1, q[1] * 2 + 1, q[2] * 2 + 1];
        let (bx, by) = (b % 4, b / 4);
        for y in 0..4 {
            for x in 0..4 {
                let k = (((by * 4 + y) * 16 + bx * 4 + x) * 4) as usize;
                for c in 0..3 {
                    rgba_bc1[k + c] = e1[c] as u8;
                    rgba_bc7[k + c] = e7[c] as u8;
                }
                rgba_bc1[k + 3] = 255;
                rgba_bc7[k + 3] = 255;
            }
        }
    }
    (rgba_bc1, bc1, rgba_bc7, bc7)
}

/// An albedo in BC1 (DDS) or BC7 (KTX2) blocks is uploaded as it is and
/// renders as the PNG of the colours the blocks decode to (the view
/// magnifies the 16×16 map, so only its base level is sampled); the
/// missing mip levels are noted; `cobble info`'s arithmetic counts the
/// blocks.
#[test]
fn colour_block_albedo_renders_as_its_decoded_png() {
    let dir = Dir::new("albedo");
    let (rgba1, bc1, rgba7, bc7) = block_albedo();
    dir.write(
        "a1.dds",
        &write_dds(TexFormat::Bc1 { srgb: true }, 16, 16, &[bc1]),
    );
    dir.write(
        "a7.ktx2",
        &write_ktx2(TexFormat::Bc7 { srgb: false }, 16, 16, &[bc7]),
    );
    for (name, rgba) in [("a1.png", &rgba1), ("a7.png", &rgba7)] {
        image::RgbaImage::from_raw(16, 16, rgba.clone())
            .unwrap()
            .save(dir.0.join(name))
            .unwrap();
    }
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let o = common::layout_options(Method::PomSecant);
    let load = |material: &str| {
        load_scene(&dir.scene(
            "s.toml",
            &format!("height = \"builtin:cobblestone\"\n{material}"),
        ))
        .unwrap()
    };
    let (plain, _) = common::render_with_bytes(&mut r, &load(""), &o);
    for (file, png) in [("a1.dds", "a1.png"), ("a7.ktx2", "a7.png")] {
        let blocks = load(&format!("albedo = \"{file}\""));
        let m = &blocks.materials[0];
        assert!(
            m.albedo.is_none() && m.sources.albedo_blocks.is_some(),
            "{file}"
        );
        assert!(
            blocks
                .notes
                .iter()
                .any(|n| n.contains(file) && n.contains("1 of 5 mip levels")),
            "{file}: {:?}",
            blocks.notes
        );
        let (a, bytes_a) = common::render_with_bytes(&mut r, &blocks, &o);
        let (b, bytes_b) =
            common::render_with_bytes(&mut r, &load(&format!("albedo = \"{png}\"")), &o);
        let (mean, worst) = common::colour_difference(&a, &b);
        let from_plain = a
            .rgba8
            .iter()
            .zip(&plain.rgba8)
            .filter(|(x, y)| x != y)
            .count();
        eprintln!(
            "{file}: against the PNG mean {mean:.4}, largest {worst}; {from_plain} bytes differ \
             from the material without albedo; texture bytes {bytes_a} vs {bytes_b}"
        );
        assert!(worst <= 1, "{file}: a colour differs by {worst}");
        assert!(
            from_plain > a.rgba8.len() / 4,
            "{file}: the albedo is not applied"
        );
        // The blocks (8 or 16 bytes per 4×4, one level) replace an RGBA8
        // full chain (16×16 down to 1×1).
        let rgba_chain: u64 = (0..5).map(|l| (16u64 >> l).pow(2) * 4).sum();
        let block = if file.ends_with("dds") { 8 } else { 16 };
        assert_eq!(bytes_b - bytes_a, rgba_chain - 16 * block, "{file}");
    }
    common::assert_clean(&d);
}
