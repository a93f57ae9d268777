//! Mutated scene files and images through the whole `cobble render` error
//! path: every case ends within a time bound, never panics, and either
//! renders (exit 0, the PNG written) or is refused as bad input (exit 2, a
//! message naming the scene file or the image, nothing written).
//!
//! Deterministic (a fixed seed); `COBBLE_FUZZ_CASES=2000 cargo test -p
//! cobble-cli --test suite fuzz::` runs longer, `COBBLE_FUZZ_SEED=n` another
//! sequence. The loader's own, faster property tests live in
//! `crates/cobble-scene/tests/`.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// xorshift64*: small, deterministic, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a>(&mut self, v: &[&'a str]) -> &'a str {
        v[self.below(v.len())]
    }
}

const SEED_SCENE: &str = r#"ambient = 0.1
[camera]
position = [0.0, 1.0, 1.0]
target = [0.0, 0.0, 0.0]
fov = 50
[[lights]]
direction = [0.0, 1.0, 0.2]
color = [1.0, 0.9, 0.8]
intensity = 1.0
[materials.m]
height = "height.png"
depth_scale = 0.05
n_min = 4
n_max = 32
[[objects]]
mesh = "plane"
tiling = 2
scale = [1.0, 1.0, 1.0]
translate = [0.0, 0.0, 0.0]
material = "m"
"#;

/// Values a mutation may put in place of a value.
const VALUES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e39",
    "-1e-40",
    "3e38",
    "1e20",
    "\"\"",
    "\"junk\"",
    "[]",
    "[1.0]",
    "[1.0, 2.0, 3.0, \"x\", {a = 1}]",
    "{}",
    "true",
    "\"builtin:cobble\"",
    "\"missing.png\"",
    "\"height.png\"",
    "\"/dev/null\"",
    "\".\"",
    "[0.0, 1e20, 1e20]",
    "4294967296",
    "-0.0",
];

fn mutate_scene(rng: &mut Rng) -> String {
    let mut lines: Vec<String> = SEED_SCENE.lines().map(String::from).collect();
    for _ in 0..1 + rng.below(3) {
        let k = rng.below(lines.len());
        match rng.below(6) {
            0 | 1 => {
                // Replace a value.
                if let Some((key, _)) = lines[k].split_once('=') {
                    lines[k] = format!("{key}= {}", rng.pick(VALUES));
                }
            }
            2 => {
                lines.remove(k);
            }
            3 => {
                let l = lines[k].clone();
                lines.insert(k, l);
            }
            4 => {
                // Truncate the line at a random byte (on a char boundary).
                let l = &lines[k];
                let mut cut = rng.below(l.len() + 1);
                while !l.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines[k] = l[..cut].to_string();
            }
            _ => {
                let key = rng.pick(&["extra", "position", "[camera]", "[[objects]]", "mesh"]);
                lines.insert(k, format!("{key} = {}", rng.pick(VALUES)));
            }
        }
    }
    lines.join("\n")
}

/// A valid 16×16 grey PNG, then maybe byte flips, a truncation or a lying
/// header width.
fn mutate_png(rng: &mut Rng) -> Vec<u8> {
    let img = image::GrayImage::from_fn(16, 16, |x, y| image::Luma([(x * 13 + y * 7) as u8]));
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .unwrap();
    match rng.below(6) {
        0..=2 => {}
        3 => {
            for _ in 0..1 + rng.below(8) {
                let k = rng.below(bytes.len());
                bytes[k] ^= 1 << rng.below(8);
            }
        }
        4 => bytes.truncate(rng.below(bytes.len())),
        _ => bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes()),
    }
    bytes
}

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cobble render scene` with a deadline: (exit code, stderr).
fn render(scene: &Path, out: &Path, deadline: Duration) -> (Option<i32>, String) {
    let mut child = crate::common::cobble()
        .args([
            "render",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--width", "16", "--height", "16"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run cobble");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code(), err);
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            panic!("{}: no answer within {deadline:?}", scene.display());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn mutated_scenes_and_images_fail_cleanly() {
    let cases: usize = std::env::var("COBBLE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(120);
    let seed: u64 = std::env::var("COBBLE_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5eed_c0bb1e);
    let mut rng = Rng(seed | 1);
    let d = dir();
    let (mut ok, mut refused) = (0, 0);
    for case in 0..cases {
        let scene = d.join(format!("case{case}.toml"));
        let out = d.join(format!("case{case}.png"));
        let _ = std::fs::remove_file(&out);
        std::fs::write(d.join("height.png"), mutate_png(&mut rng)).unwrap();
        let text = mutate_scene(&mut rng);
        std::fs::write(&scene, &text).unwrap();
        let (code, err) = render(&scene, &out, Duration::from_secs(30));
        assert!(
            !err.contains("panicked"),
            "case {case}: panic\n{text}\n{err}"
        );
        match code {
            Some(0) => {
                assert!(out.exists(), "case {case}: exit 0 without output\n{text}");
                ok += 1;
            }
            Some(2) => {
                assert!(
                    err.contains(&format!("case{case}.toml")) || err.contains("height.png"),
                    "case {case}: the message names neither the scene nor the image\n{text}\n{err}"
                );
                assert!(!out.exists(), "case {case}: refused but wrote an output");
                refused += 1;
            }
            other => panic!("case {case}: exit {other:?}\n{text}\n{err}"),
        }
    }
    eprintln!("{cases} cases: {ok} rendered, {refused} refused");
    assert!(refused > 0, "the mutations never produced bad input");
}
