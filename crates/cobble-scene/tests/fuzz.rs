//! Property tests over bad input: mutated scene TOML (values, types,
//! vector arity, keys, nesting, truncation), mutated image bytes (PNG,
//! 16-bit PNG, JPEG and EXR: truncations, byte flips, sizes that lie),
//! mutated OBJ/MTL text and mutated glTF (JSON values, keys and array
//! elements; `.bin` and `.glb` bytes), through `parse_scene`,
//! `load_scene` and the image decoders.
//!
//! Every case must finish without a panic, within [`CASE_LIMIT`], and an
//! error must name the scene file and a field or line (scene errors) or
//! the file at fault (image decoders, OBJ, MTL and glTF files).
//!
//! The default case count keeps the whole file near 30 s in a debug build
//! on two cores. To run it longer locally:
//!
//! ```text
//! PROPTEST_CASES=100000 cargo test -p cobble-scene --test suite fuzz:: --release
//! ```

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use cobble_scene::{load_scene, parse_scene, HeightMap, Rgba8Image, SceneError};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestRunner};

/// Longest a single case may take: a guard against hangs (a loaded 2-core
/// machine runs a case in well under a second), not a speed claim.
const CASE_LIMIT: Duration = Duration::from_secs(10);

/// Cases per property unless `PROPTEST_CASES` says otherwise.
fn runner(default_cases: u32) -> TestRunner {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default_cases);
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

/// A fresh directory for one property.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fuzz")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const QUAD_OBJ: &str = "# quad\nmtllib m.mtl\no quad\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl stone\nf 1/1/1 4/4/1 3/3/1 2/2/1\n";

const MTL: &str = "# stone\nnewmtl stone\nKd 0.8 0.8 0.8\nmap_Kd -s 1 1 1 a.png\n\
disp -bm 0.04 h.png\nnorm n.png\n";

/// Valid scenes the TOML mutations start from.
const SEEDS: [&str; 4] = [
    r#"ambient = 0.1
[camera]
position = [0.0, 1.0, 1.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov = 50
near = 0.05
far = 100
[[lights]]
direction = [0.0, 1.0, 0.2]
color = [1.0, 0.9, 0.8]
intensity = 1.0
[materials.m]
height = "builtin:cobblestone"
albedo = "h.png"
depth_scale = 0.05
n_min = 8
n_max = 32
lod_threshold = 3
lod_band = 1.5
shadow_softening = 0.1
addressing = "clamp"
specular = 0.2
[[objects]]
mesh = "plane"
size = 2
tiling = 2
material = "m"
translate = [0.0, 0.0, 0.0]
rotate = [10.0, 0.0, 0.0]
scale = [1.0, 1.0, 1.0]
"#,
    r#"[camera]
position = [0.0, 1.0, 2.0]
target = [0.0, 0.5, 0.0]
[[lights]]
direction = [0.5, 1.0, 0.0]
[materials.m]
height = "h.png"
normal = "n.png"
[[objects]]
mesh = "m.obj"
overrides = { depth_scale = 0.07, shadows = false }
[[objects]]
mesh = "torus"
minor_radius = 0.3
scale = 0.5
material = "m"
"#,
    r#"exposure = 1.5
[shadows]
size = 1024
cascades = 3
distance = 40
[camera]
position = [0.0, 1.0, 2.0]
target = [0.0, 0.0, 0.0]
[[lights]]
kind = "directional"
direction = [0.5, 1.0, 0.0]
shadows = false
[[lights]]
kind = "point"
position = [-0.6, 0.55, 1.3]
range = 3.0
color = [1.0, 0.62, 0.32]
intensity = 0.9
shadows = true
[[lights]]
kind = "spot"
position = [0.0, 2.0, 0.0]
target = [0.0, 0.0, 0.5]
range = 5
inner_angle = 20
outer_angle = 30
[materials.m]
height = "builtin:cobblestone"
[[objects]]
mesh = "plane"
material = "m"
"#,
    r#"[camera]
position = [1.0, 1.0, 1.0]
target = [0.0, 0.0, 0.0]
[materials.e]
height = "h.exr"
height_convention = "depth"
[[objects]]
mesh = "cube"
tiling = 1
mirror_u = true
material = "e"
"#,
];

fn png(w: u32, h: u32, sixteen: bool) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    if sixteen {
        image::ImageBuffer::<image::Luma<u16>, _>::from_fn(w, h, |i, j| {
            image::Luma([((i * 7919 + j * 104729) % 65536) as u16])
        })
        .write_to(&mut out, image::ImageFormat::Png)
        .unwrap();
    } else {
        image::RgbImage::from_fn(w, h, |i, j| {
            image::Rgb([(i * 30) as u8, (j * 30) as u8, 128])
        })
        .write_to(&mut out, image::ImageFormat::Png)
        .unwrap();
    }
    out.into_inner()
}

fn jpeg(w: u32, h: u32) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    image::RgbImage::from_fn(w, h, |i, j| {
        image::Rgb([(i * 30) as u8, (j * 30) as u8, 128])
    })
    .write_to(&mut out, image::ImageFormat::Jpeg)
    .unwrap();
    out.into_inner()
}

fn exr(w: usize, h: usize) -> Vec<u8> {
    use exr::prelude::*;
    let data: Vec<f32> = (0..w * h).map(|k| (k % 7) as f32 / 7.0).collect();
    let channel = AnyChannel::new("Y", FlatSamples::F32(data));
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(vec![channel])),
    );
    let mut out = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut out)
        .unwrap();
    out.into_inner()
}

/// Writes the files the seed scenes refer to.
fn write_assets(d: &Path) {
    std::fs::write(d.join("h.png"), png(8, 8, true)).unwrap();
    std::fs::write(d.join("a.png"), png(8, 8, false)).unwrap();
    std::fs::write(d.join("n.png"), png(4, 4, false)).unwrap();
    std::fs::write(d.join("h.exr"), exr(8, 8)).unwrap();
    std::fs::write(d.join("m.obj"), QUAD_OBJ).unwrap();
    std::fs::write(d.join("m.mtl"), MTL).unwrap();
}

/// A TOML value of any type, shape and size class.
fn value() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        prop::sample::select(vec![
            "0",
            "-0.0",
            "1",
            "-1",
            "0.5",
            "2",
            "179",
            "180",
            "1e-4",
            "1e-10",
            "1e-40",
            "1e6",
            "1.5e6",
            "1e20",
            "3e38",
            "3.5e38",
            "1e39",
            "1e308",
            "nan",
            "-nan",
            "inf",
            "-inf",
            "9223372036854775807",
            "-9223372036854775808",
            "4294967296",
            "256",
            "257",
            "89",
            "89.0001",
            "90",
            "64",
            "65",
            "8192",
            "16384",
        ])
        .prop_map(String::from),
        (-1e4f64..1e4).prop_map(|x| format!("{x}")),
        any::<i64>().prop_map(|x| x.to_string()),
    ];
    let scalar = prop_oneof![
        4 => number,
        1 => prop::sample::select(vec![
            "\"\"", "\"builtin:cobblestone\"", "\"builtin:cobble\"", "\"builtin:\"", "\"plane\"",
            "\"sphere\"", "\"cone\"", "\"m.obj\"", "\"h.png\"", "\"h.exr\"", "\"n.png\"",
            "\"missing.png\"", "\".\"", "\"/\"", "\"m.mtl\"", "\"depth\"", "\"dx\"", "\"m\"",
            "\"directional\"", "\"point\"", "\"spot\"", "\"area\"",
            "true", "false", "1979-05-27T07:32:00Z", "'lit'", "\"\\u0000\"",
        ])
        .prop_map(String::from),
    ];
    scalar.prop_recursive(3, 24, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(("[a-z_]{1,8}", inner), 0..4).prop_map(|v| {
                let kv: Vec<String> = v.into_iter().map(|(k, v)| format!("{k} = {v}")).collect();
                format!("{{ {} }}", kv.join(", "))
            }),
        ]
    })
}

/// One edit of a text, line- or byte-wise.
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the value of a `key = value` line.
    Value(Index, String),
    /// Replace the key of a `key = value` line.
    Key(Index, String),
    Delete(Index),
    Duplicate(Index),
    Swap(Index, Index),
    /// Wrap a value in an array or a table.
    Nest(Index, bool),
    /// Insert a line.
    Line(Index, String),
    /// Insert a character at a byte position.
    Char(Index, char),
    Truncate(Index),
}

fn edit(lines: impl Strategy<Value = String> + 'static) -> impl Strategy<Value = Edit> {
    let key = prop::sample::select(vec![
        "position",
        "target",
        "up",
        "fov",
        "near",
        "far",
        "direction",
        "color",
        "intensity",
        "height",
        "normal",
        "albedo",
        "depth_scale",
        "n_min",
        "n_max",
        "mesh",
        "material",
        "tiling",
        "size",
        "scale",
        "translate",
        "rotate",
        "overrides",
        "kind",
        "range",
        "inner_angle",
        "outer_angle",
        "shadows",
        "motion",
        "exposure",
        "cascades",
        "distance",
        "colour",
        "x",
    ])
    .prop_map(String::from);
    prop_oneof![
        6 => (any::<Index>(), value()).prop_map(|(i, v)| Edit::Value(i, v)),
        1 => (any::<Index>(), key).prop_map(|(i, k)| Edit::Key(i, k)),
        1 => any::<Index>().prop_map(Edit::Delete),
        1 => any::<Index>().prop_map(Edit::Duplicate),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::Swap(a, b)),
        1 => (any::<Index>(), any::<bool>()).prop_map(|(i, t)| Edit::Nest(i, t)),
        1 => (any::<Index>(), lines).prop_map(|(i, l)| Edit::Line(i, l)),
        1 => (any::<Index>(), prop::sample::select(vec!['[', ']', '{', '"', '=', '\n', ',', '\0', 'é', '.']))
            .prop_map(|(i, c)| Edit::Char(i, c)),
        1 => any::<Index>().prop_map(Edit::Truncate),
    ]
}

/// Applies edits to `text`; keys and values split at the first `=` (TOML)
/// or the first space (OBJ, MTL).
fn apply(text: &str, edits: &[Edit], sep: char) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for e in edits {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let n = lines.len();
        match e {
            Edit::Value(i, v) => {
                let l = &mut lines[i.index(n)];
                if let Some((k, _)) = l.split_once(sep) {
                    *l = format!("{k}{sep}{}{v}", if sep == '=' { " " } else { "" });
                }
            }
            Edit::Key(i, k) => {
                let l = &mut lines[i.index(n)];
                if let Some((_, v)) = l.split_once(sep) {
                    *l = format!("{k}{}{sep}{v}", if sep == '=' { " " } else { "" });
                }
            }
            Edit::Delete(i) => {
                lines.remove(i.index(n));
            }
            Edit::Duplicate(i) => {
                let l = lines[i.index(n)].clone();
                lines.insert(i.index(n), l);
            }
            Edit::Swap(a, b) => lines.swap(a.index(n), b.index(n)),
            Edit::Nest(i, table) => {
                let l = &mut lines[i.index(n)];
                if let Some((k, v)) = l.split_once(sep) {
                    *l = if *table {
                        format!("{k}{sep} {{ a = {v} }}")
                    } else {
                        format!("{k}{sep} [{v}]")
                    };
                }
            }
            Edit::Line(i, l) => lines.insert(i.index(n + 1), l.clone()),
            Edit::Char(i, c) => {
                let mut t = lines.join("\n");
                let mut at = i.index(t.len() + 1);
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                t.insert(at, *c);
                lines = t.lines().map(String::from).collect();
            }
            Edit::Truncate(i) => {
                let t = lines.join("\n");
                let mut at = i.index(t.len() + 1);
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                lines = t[..at].lines().map(String::from).collect();
            }
        }
    }
    lines.join("\n")
}

/// Loads a scene within the time limit and checks what its error names.
fn check_scene(scene: &Path, text: &str) -> Result<(), TestCaseError> {
    let start = Instant::now();
    let result = parse_scene(scene, text);
    let took = start.elapsed();
    prop_assert!(took < CASE_LIMIT, "took {took:?}:\n{text}");
    if let Err(e) = result {
        check_scene_error(scene, &e, text)?;
    }
    Ok(())
}

fn check_scene_error(scene: &Path, e: &SceneError, text: &str) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(
        msg.starts_with(&scene.display().to_string()),
        "does not name the scene file: {msg}\n{text}"
    );
    match e {
        SceneError::Field { field, .. } => {
            prop_assert!(!field.is_empty(), "{msg}")
        }
        SceneError::Parse { message, .. } => {
            prop_assert!(
                message.contains("line ") || message.contains('`'),
                "neither line nor field: {msg}\n{text}"
            )
        }
        SceneError::Referenced { field, error, .. } => {
            prop_assert!(!field.is_empty(), "{msg}");
            let inner = error.to_string();
            prop_assert!(
                [".png", ".exr", ".obj", ".mtl", "/"]
                    .iter()
                    .any(|x| inner.contains(x)),
                "the referenced file is not named: {msg}"
            );
        }
        other => prop_assert!(false, "a scene error without a field: {other}\n{text}"),
    }
    Ok(())
}

/// An inserted scene line: a key of any kind of light, the `[shadows]`
/// table, a top-level key or a table header, with any value.
fn line() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "x",
        "kind",
        "position",
        "target",
        "direction",
        "range",
        "inner_angle",
        "outer_angle",
        "shadows",
        "exposure",
        "size",
        "cascades",
        "distance",
        "motion",
    ]);
    prop_oneof![
        4 => (key, value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => prop::sample::select(vec![
            "[[lights]]",
            "[shadows]",
            "[lights.motion.direction]",
            "kind = \"point\"",
            "kind = \"spot\"",
            "kind = \"directional\"",
        ])
        .prop_map(String::from),
    ]
}

/// Mutated scene TOML through `parse_scene`.
#[test]
fn mutated_scenes() {
    let d = dir("scenes");
    write_assets(&d);
    let scene = d.join("s.toml");
    let strategy = (
        prop::sample::select(SEEDS.to_vec()),
        prop::collection::vec(edit(line()), 1..6),
    );
    runner(6_000)
        .run(&strategy, |(seed, edits)| {
            let text = apply(seed, &edits, '=');
            check_scene(&scene, &text)
        })
        .unwrap();
}

/// One mutation of an image file's bytes.
#[derive(Clone, Debug)]
enum ByteEdit {
    Truncate(Index),
    Flip(Index, u8),
    /// Overwrite four bytes (a size field, a length, a marker) with a
    /// big-endian value.
    Word(Index, u32),
    /// Claim another size in the format's own header.
    Claim(u32, u32),
}

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    let side = prop_oneof![
        Just(0u32),
        Just(1),
        1u32..64,
        Just(16_385),
        Just(65_535),
        Just(100_000),
        Just(i32::MAX as u32),
        any::<u32>(),
    ];
    prop_oneof![
        2 => any::<Index>().prop_map(ByteEdit::Truncate),
        3 => (any::<Index>(), 1u8..=255).prop_map(|(i, x)| ByteEdit::Flip(i, x)),
        1 => (any::<Index>(), any::<u32>()).prop_map(|(i, x)| ByteEdit::Word(i, x)),
        2 => (side.clone(), side).prop_map(|(w, h)| ByteEdit::Claim(w, h)),
    ]
}

/// Small PNG and JPEG files whose headers claim huge sizes are refused
/// from the header, at once.
#[test]
fn png_and_jpeg_with_lying_headers_are_refused() {
    let encode = |format| {
        let mut out = std::io::Cursor::new(Vec::new());
        image::RgbImage::from_fn(8, 8, |i, j| image::Rgb([i as u8 * 30, j as u8 * 30, 9]))
            .write_to(&mut out, format)
            .unwrap();
        out.into_inner()
    };
    let mut png = encode(image::ImageFormat::Png);
    claim(&mut png, 16000, 16000);
    let mut jpeg = encode(image::ImageFormat::Jpeg);
    claim(&mut jpeg, 0xffff, 0xffff);
    for (name, bytes, want) in [
        ("h.png", &png, "more than a"),
        ("h.jpg", &jpeg, "65535×65535 pixels is larger than accepted"),
    ] {
        let start = Instant::now();
        let e = HeightMap::decode(Path::new(name), bytes)
            .unwrap_err()
            .to_string();
        assert!(e.contains(name) && e.contains(want), "{e}");
        let e = Rgba8Image::decode(Path::new(name), bytes)
            .unwrap_err()
            .to_string();
        assert!(e.contains(name) && e.contains(want), "{e}");
        assert!(start.elapsed() < Duration::from_secs(10));
    }
}

/// Rewrites the size a PNG, JPEG or EXR header claims.
fn claim(bytes: &mut [u8], w: u32, h: u32) {
    if bytes.starts_with(b"\x89PNG") && bytes.len() >= 24 {
        bytes[16..20].copy_from_slice(&w.to_be_bytes());
        bytes[20..24].copy_from_slice(&h.to_be_bytes());
        // The IHDR CRC over its type and data, so that only the size lies.
        if bytes.len() >= 33 {
            let crc = bytes[12..29].iter().fold(!0u32, |mut c, &b| {
                c ^= b as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 {
                        0xedb8_8320 ^ (c >> 1)
                    } else {
                        c >> 1
                    };
                }
                c
            });
            bytes[29..33].copy_from_slice(&(!crc).to_be_bytes());
        }
    } else if bytes.starts_with(&[0xff, 0xd8]) {
        if let Some(at) = bytes.windows(2).position(|m| m == [0xff, 0xc0]) {
            if at + 9 <= bytes.len() {
                bytes[at + 5..at + 7].copy_from_slice(&(h as u16).to_be_bytes());
                bytes[at + 7..at + 9].copy_from_slice(&(w as u16).to_be_bytes());
            }
        }
    } else {
        let key = b"dataWindow\0box2i\0";
        if let Some(at) = bytes.windows(key.len()).position(|k| k == key) {
            let at = at + key.len() + 4;
            let box2i = [0i32, 0, w as i32 - 1, h as i32 - 1];
            for (k, v) in box2i.into_iter().enumerate() {
                if at + 4 * k + 4 <= bytes.len() {
                    bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
}

fn mutate(mut bytes: Vec<u8>, edits: &[ByteEdit]) -> Vec<u8> {
    for e in edits {
        match e {
            ByteEdit::Truncate(i) => bytes.truncate(i.index(bytes.len() + 1)),
            ByteEdit::Flip(i, x) if !bytes.is_empty() => {
                let n = bytes.len();
                bytes[i.index(n)] ^= x;
            }
            ByteEdit::Word(i, x) if bytes.len() >= 4 => {
                let at = i.index(bytes.len() - 3);
                bytes[at..at + 4].copy_from_slice(&x.to_be_bytes());
            }
            ByteEdit::Claim(w, h) => claim(&mut bytes, *w, *h),
            _ => {}
        }
    }
    bytes
}

/// Mutated PNG, JPEG and EXR bytes through both decoders, and as a
/// scene's height map.
#[test]
fn mutated_images() {
    let d = dir("images");
    let seeds = [
        ("h.png", png(8, 8, true)),
        ("c.png", png(8, 6, false)),
        ("c.jpg", jpeg(8, 8)),
        ("h.exr", exr(8, 8)),
    ];
    let scene = d.join("s.toml");
    let strategy = (
        prop::sample::select(vec![0usize, 1, 2, 3]),
        prop::collection::vec(byte_edit(), 1..4),
    );
    runner(6_000)
        .run(&strategy, |(k, edits)| {
            let (name, seed) = &seeds[k];
            let bytes = mutate(seed.clone(), &edits);
            let path = d.join(name);
            let start = Instant::now();
            let h = HeightMap::decode(&path, &bytes);
            let c = Rgba8Image::decode(&path, &bytes);
            let took = start.elapsed();
            prop_assert!(took < CASE_LIMIT, "{name} took {took:?}: {edits:?}");
            for e in [h.err(), c.err()].into_iter().flatten() {
                let msg = e.to_string();
                prop_assert!(msg.contains(&path.display().to_string()), "{msg}");
            }
            std::fs::write(&path, &bytes).unwrap();
            let text = format!(
                "[camera]\nposition = [0.0, 1.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
                 [materials.m]\nheight = \"{name}\"\n\
                 [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n"
            );
            check_scene(&scene, &text)?;
            if let Err(e) = parse_scene(&scene, &text) {
                let msg = e.to_string();
                prop_assert!(msg.contains("`materials.m.height`"), "{msg}");
                prop_assert!(msg.contains(&path.display().to_string()), "{msg}");
            }
            Ok(())
        })
        .unwrap();
}

/// An OBJ or MTL line, valid or not.
fn text_line() -> impl Strategy<Value = String> {
    let number = prop::sample::select(vec![
        "0", "1", "-1", "0.5", "1e6", "1e7", "3e38", "1e39", "nan", "inf", "x", "", "-0",
    ]);
    let index = prop::sample::select(vec!["1", "2", "4", "5", "-1", "-9", "0", "x", "", "99999"]);
    prop_oneof![
        prop::collection::vec(number.clone(), 0..5).prop_map(|v| format!("v {}", v.join(" "))),
        prop::collection::vec(number.clone(), 0..4).prop_map(|v| format!("vt {}", v.join(" "))),
        prop::collection::vec(number, 0..4).prop_map(|v| format!("vn {}", v.join(" "))),
        prop::collection::vec((index.clone(), index.clone(), index), 0..6).prop_map(|v| {
            let c: Vec<String> = v
                .into_iter()
                .map(|(a, b, c)| format!("{a}/{b}/{c}"))
                .collect();
            format!("f {}", c.join(" "))
        }),
        prop::sample::select(vec![
            "usemtl stone",
            "usemtl other",
            "usemtl",
            "mtllib m.mtl",
            "mtllib gone.mtl",
            "mtllib .",
            "mtllib",
            "o x",
            "g",
            "s 1",
            "l 1 2",
            "newmtl stone",
            "newmtl",
            "disp -bm",
            "disp -bm 0.1",
            "disp -bm x h.png",
            "disp -bm 2 h.png",
            "disp h.png",
            "disp",
            "bump -bm 0.02 h.png",
            "map_Kd",
            "map_Kd -o 1 a.png",
            "map_Kd missing.png",
            "map_Kd -clamp",
            "norm n.png",
            "norm -zz 1 n.png",
            "norm .",
            "# comment",
        ])
        .prop_map(String::from),
    ]
}

/// Mutated OBJ and MTL text behind a scene that uses the MTL material.
#[test]
fn mutated_obj_and_mtl() {
    let d = dir("obj");
    write_assets(&d);
    let scene = d.join("s.toml");
    let text = "[camera]\nposition = [0.0, 2.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [[objects]]\nmesh = \"m.obj\"\ntiling = 2\n";
    let obj_value = prop::sample::select(vec![
        "0 0 0",
        "1e7 0 0",
        "3e38 3e38 3e38",
        "nan 0 0",
        "1 2",
        "1/1/1 2/2/2",
        "stone",
        "",
        "-bm",
        "-bm 0.5 h.png",
        "gone.mtl",
        "x y z w",
    ])
    .prop_map(String::from);
    let edits = || {
        prop::collection::vec(
            prop_oneof![
                3 => (any::<Index>(), obj_value.clone()).prop_map(|(i, v)| Edit::Value(i, v)),
                3 => edit(text_line()),
            ],
            0..5,
        )
    };
    runner(6_000)
        .run(&(edits(), edits()), |(obj_edits, mtl_edits)| {
            let obj = apply(QUAD_OBJ, &obj_edits, ' ');
            let mtl = apply(MTL, &mtl_edits, ' ');
            std::fs::write(d.join("m.obj"), &obj).unwrap();
            std::fs::write(d.join("m.mtl"), &mtl).unwrap();
            let start = Instant::now();
            let result = parse_scene(&scene, text);
            let took = start.elapsed();
            prop_assert!(took < CASE_LIMIT, "took {took:?}:\n{obj}\n--\n{mtl}");
            if let Err(e) = result {
                check_scene_error(&scene, &e, &format!("{obj}\n--\n{mtl}"))?;
                let msg = e.to_string();
                prop_assert!(
                    msg.contains("`objects[0].mesh`")
                        || msg.contains("`objects[0].material`")
                        || msg.contains("`objects[0]`"),
                    "{msg}\n{obj}\n--\n{mtl}"
                );
                prop_assert!(msg.contains(".obj") || msg.contains(".mtl"), "{msg}");
            }
            Ok(())
        })
        .unwrap();
}

/// One structural edit of a JSON document.
#[derive(Clone, Debug)]
enum JsonEdit {
    /// Replace the value at a leaf (or any node) with another.
    Set(Index, String),
    /// Remove a key of an object or an element of an array.
    Remove(Index),
    /// Copy one node's value over another's.
    Copy(Index, Index),
}

fn json_value() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "0",
        "1",
        "-1",
        "2",
        "3",
        "4",
        "5",
        "12",
        "255",
        "65535",
        "4294967295",
        "4294967296",
        "18446744073709551615",
        "1e6",
        "1e30",
        "-1e6",
        "0.5",
        "1e-9",
        "5120",
        "5121",
        "5122",
        "5123",
        "5125",
        "5126",
        "null",
        "true",
        "\"\"",
        "\"x\"",
        "\"VEC3\"",
        "\"VEC4\"",
        "\"SCALAR\"",
        "\"MAT4\"",
        "\"STEP\"",
        "\"CUBICSPLINE\"",
        "\"rotation\"",
        "\"weights\"",
        "\"slab.bin\"",
        "\"../slab.bin\"",
        "\"/\"",
        "\"data:application/octet-stream;base64,AAAA\"",
        "\"data:,\"",
        "\"http://x\"",
        "[]",
        "{}",
        "[0, 0, 0, 0]",
        "[1e30, 0, 0]",
        "[0, 1, 2]",
        "[1]",
        "{\"index\": 7}",
        "{\"node\": 0, \"path\": \"scale\"}",
        "\"point\"",
        "\"spot\"",
        "\"directional\"",
        "1.5708",
        "3.2",
        "1e39",
        "{\"innerConeAngle\": 0.5, \"outerConeAngle\": 0.5}",
        "{\"outerConeAngle\": 2}",
        "{\"light\": 3}",
    ])
    .prop_map(String::from)
}

fn json_edit() -> impl Strategy<Value = JsonEdit> {
    prop_oneof![
        6 => (any::<Index>(), json_value()).prop_map(|(i, v)| JsonEdit::Set(i, v)),
        2 => any::<Index>().prop_map(JsonEdit::Remove),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| JsonEdit::Copy(a, b)),
    ]
}

/// JSON pointers of every node below the root.
fn pointers(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        _ => {}
    }
}

fn apply_json(doc: &mut serde_json::Value, edits: &[JsonEdit]) {
    for e in edits {
        let mut all = Vec::new();
        pointers(doc, String::new(), &mut all);
        if all.is_empty() {
            return;
        }
        match e {
            JsonEdit::Set(i, v) => {
                if let Some(x) = doc.pointer_mut(&all[i.index(all.len())]) {
                    *x = serde_json::from_str(v).unwrap();
                }
            }
            JsonEdit::Remove(i) => {
                let p = &all[i.index(all.len())];
                let (parent, last) = p.rsplit_once('/').unwrap();
                match doc.pointer_mut(parent) {
                    Some(serde_json::Value::Object(m)) => {
                        m.remove(&last.replace("~1", "/").replace("~0", "~"));
                    }
                    Some(serde_json::Value::Array(a)) => {
                        if let Ok(k) = last.parse::<usize>() {
                            if k < a.len() {
                                a.remove(k);
                            }
                        }
                    }
                    _ => {}
                }
            }
            JsonEdit::Copy(a, b) => {
                let from = doc.pointer(&all[a.index(all.len())]).cloned();
                if let (Some(v), Some(x)) = (from, doc.pointer_mut(&all[b.index(all.len())])) {
                    *x = v;
                }
            }
        }
    }
}

/// Mutated glTF through `load_scene` and a scene's `gltf` object: the
/// JSON of `slab.gltf` edited structurally, the bytes of `slab.bin` and of
/// `slab.glb` mutated. Every error names the glTF file.
#[test]
fn mutated_gltf() {
    let d = dir("gltf");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/gltf");
    for f in ["slab_albedo.png", "slab_normal.png"] {
        std::fs::copy(src.join(f), d.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(src.join("slab.gltf")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    // A spot and a ranged point light besides the asset's sun and lamp.
    let lights = json["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array_mut()
        .unwrap();
    lights.push(
        serde_json::json!({"type": "spot", "intensity": 2.0, "range": 4.0,
        "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}),
    );
    lights.push(serde_json::json!({"type": "point", "range": 2.0}));
    let nodes = json["nodes"].as_array_mut().unwrap();
    let first = nodes.len();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    nodes.push(serde_json::json!({"translation": [0.0, 2.0, 0.0],
        "rotation": [-h, 0.0, 0.0, h],
        "extensions": {"KHR_lights_punctual": {"light": 2}}}));
    nodes.push(serde_json::json!({"translation": [1.0, 0.5, 0.0],
        "extensions": {"KHR_lights_punctual": {"light": 3}}}));
    let roots = json["scenes"][0]["nodes"].as_array_mut().unwrap();
    roots.extend([serde_json::json!(first), serde_json::json!(first + 1)]);
    let bin = std::fs::read(src.join("slab.bin")).unwrap();
    let glb = std::fs::read(src.join("slab.glb")).unwrap();
    // The seed loads, with its four lights.
    std::fs::write(d.join("slab.gltf"), json.to_string()).unwrap();
    std::fs::write(d.join("slab.bin"), &bin).unwrap();
    assert_eq!(load_scene(&d.join("slab.gltf")).unwrap().lights.len(), 4);
    let scene = d.join("s.toml");
    let strategy = (
        prop::sample::select(vec![0usize, 0, 1, 2]),
        prop::collection::vec(json_edit(), 1..4),
        prop::collection::vec(byte_edit(), 1..3),
        any::<bool>(),
    );
    runner(1_500)
        .run(
            &strategy,
            |(kind, json_edits, byte_edits, through_scene)| {
                let mut doc = json.clone();
                let mut b = bin.clone();
                let file = if kind == 2 { "slab.glb" } else { "slab.gltf" };
                match kind {
                    0 => apply_json(&mut doc, &json_edits),
                    1 => b = mutate(b, &byte_edits),
                    _ => {}
                }
                std::fs::write(d.join("slab.gltf"), doc.to_string()).unwrap();
                std::fs::write(d.join("slab.bin"), &b).unwrap();
                std::fs::write(d.join("slab.glb"), mutate(glb.clone(), &byte_edits)).unwrap();
                let path = d.join(file);
                let start = Instant::now();
                let result = if through_scene {
                    let text = format!(
                        "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
                     [[objects]]\ngltf = \"{file}\"\n"
                    );
                    parse_scene(&scene, &text)
                } else {
                    load_scene(&path)
                };
                let took = start.elapsed();
                prop_assert!(took < CASE_LIMIT, "{file} took {took:?}");
                if let Err(e) = result {
                    let msg = e.to_string();
                    prop_assert!(msg.contains(&path.display().to_string()), "{msg}");
                    if through_scene {
                        prop_assert!(msg.contains("`objects[0].gltf`"), "{msg}");
                    }
                }
                Ok(())
            },
        )
        .unwrap();
}

/// Mutated deforming glTF: the skinned bar and the morphing sheet of
/// `tools/gltfgen`, their JSON edited structurally or their buffers'
/// bytes mutated. Loading never panics or hangs and every error names
/// the file; what loads validates, and posing it on the CPU at a few
/// times (the reference the GPU reproduces) does not panic either.
#[test]
fn mutated_deforming_gltf() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/gltf");
    for name in ["bar", "morph"] {
        let d = dir(&format!("deforming-{name}"));
        for f in ["slab_albedo.png", "slab_normal.png"] {
            std::fs::copy(src.join(f), d.join(f)).unwrap();
        }
        let (gltf, bin_name) = (format!("{name}.gltf"), format!("{name}.bin"));
        let text = std::fs::read_to_string(src.join(&gltf)).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        let bin = std::fs::read(src.join(&bin_name)).unwrap();
        let strategy = (
            any::<bool>(),
            prop::collection::vec(json_edit(), 1..4),
            prop::collection::vec(byte_edit(), 1..3),
        );
        runner(1_000)
            .run(&strategy, |(json_side, json_edits, byte_edits)| {
                let mut doc = json.clone();
                let mut b = bin.clone();
                if json_side {
                    apply_json(&mut doc, &json_edits);
                } else {
                    b = mutate(b, &byte_edits);
                }
                std::fs::write(d.join(&gltf), doc.to_string()).unwrap();
                std::fs::write(d.join(&bin_name), &b).unwrap();
                let path = d.join(&gltf);
                let start = Instant::now();
                match load_scene(&path) {
                    Err(e) => {
                        let msg = e.to_string();
                        prop_assert!(msg.contains(&path.display().to_string()), "{msg}");
                    }
                    Ok(scene) => {
                        prop_assert!(scene.validate().is_ok(), "a loaded scene validates");
                        for o in &scene.objects {
                            if let (Some(s), Some(w)) = (&o.skin, &o.mesh.skin_weights) {
                                for t in [0.0, 0.7, 2.5] {
                                    let _ = cobble_scene::skin::pose(&o.mesh, w, s, t);
                                }
                            }
                        }
                    }
                }
                let took = start.elapsed();
                prop_assert!(took < CASE_LIMIT, "{gltf} took {took:?}");
                Ok(())
            })
            .unwrap();
    }
}
