//! `render --time` and `--frames`: a frame is the same whether rendered
//! alone or inside a range (what lets a render farm split a sequence), the
//! frame number lands in the file name, and bad ranges exit 2 before any
//! work.

use std::path::{Path, PathBuf};
use std::process::Output;

const SCENE: &str = "data/scenes/animated-sidewalk.toml";

fn cobble(args: &[&str]) -> Output {
    crate::common::cobble()
        .current_dir(root())
        .args(args)
        .output()
        .expect("run cobble")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dir(name: &str) -> PathBuf {
    crate::common::fresh_dir("animation", name)
}

fn pixels(p: &Path) -> Vec<u8> {
    image::open(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .to_rgba8()
        .into_raw()
}

fn ok(o: &Output) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
}

fn render(extra: &[&str]) -> Output {
    let mut args = vec![
        "render",
        SCENE,
        "--validation",
        "--width",
        "160",
        "--height",
        "120",
        "--fps",
        "10",
    ];
    args.extend(extra);
    cobble(&args)
}

#[test]
fn a_frame_alone_equals_the_frame_in_a_range() {
    let range = dir("range");
    let pattern = range.join("f_###.png");
    ok(&render(&[
        "--frames",
        "0..5",
        "--out",
        pattern.to_str().unwrap(),
    ]));
    for k in 0..=5 {
        assert!(
            range.join(format!("f_{k:03}.png")).exists(),
            "frame {k} missing"
        );
    }
    let alone = dir("alone");
    let single = alone.join("f_###.png");
    ok(&render(&[
        "--frames",
        "3..3",
        "--out",
        single.to_str().unwrap(),
    ]));
    let at = alone.join("t.png");
    ok(&render(&["--time", "0.3", "--out", at.to_str().unwrap()]));
    let in_range = pixels(&range.join("f_003.png"));
    assert!(
        pixels(&alone.join("f_003.png")) == in_range,
        "frame 3 alone differs"
    );
    assert!(
        pixels(&at) == in_range,
        "--time 0.3 differs from frame 3 at 10 fps"
    );
    assert!(
        pixels(&range.join("f_000.png")) != in_range,
        "the animated scene did not move"
    );
    // No temporaries left behind.
    let stray: Vec<_> = std::fs::read_dir(&range)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

#[test]
fn bad_ranges_exit_2_before_rendering() {
    let d = dir("bad");
    let numbered = d.join("f_##.png");
    let plain = d.join("f.png");
    let n = numbered.to_str().unwrap();
    let p = plain.to_str().unwrap();
    for args in [
        vec!["--frames", "0..3", "--out", p],
        vec!["--frames", "5..2", "--out", n],
        vec!["--frames", "x..2", "--out", n],
        vec!["--frames", "0..2", "--time", "1", "--out", n],
        vec!["--time", "nan", "--out", p],
        vec!["--time", "-1", "--out", p],
        vec!["--frames", "0..2", "--fps", "0", "--out", n],
        vec!["--frames", "0..2", "--out", n, "--aov", p],
    ] {
        let o = render(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert_eq!(
        std::fs::read_dir(&d).unwrap().count(),
        0,
        "files were written"
    );
}

/// The glTF written by tools/gltfgen renders, its node animation moves it,
/// and as an include with a height override it renders too.
#[test]
fn gltf_scenes_render_and_animate() {
    let d = dir("gltf");
    let shot = |scene: &str, t: &str, name: &str| {
        let out = d.join(name);
        let o = cobble(&[
            "render",
            scene,
            "--validation",
            "--time",
            t,
            "--width",
            "160",
            "--height",
            "120",
            "--out",
            out.to_str().unwrap(),
        ]);
        ok(&o);
        pixels(&out)
    };
    let a = shot("data/gltf/slab.glb", "0", "a.png");
    let b = shot("data/gltf/slab.glb", "0.5", "b.png");
    assert!(a != b, "the glTF animation moved nothing");
    assert!(
        a == shot("data/gltf/slab.gltf", "0", "c.png"),
        ".gltf and .glb differ"
    );
    shot("data/scenes/gltf-slab.toml", "0", "include.png");
}

#[test]
fn malformed_gltf_exits_2_naming_the_file() {
    let d = dir("badgltf");
    let text = std::fs::read_to_string(root().join("data/gltf/slab.gltf")).unwrap();
    let bad = d.join("bad.gltf");
    std::fs::write(&bad, text.replace("slab.bin", "missing.bin")).unwrap();
    let out = d.join("x.png");
    let o = cobble(&[
        "render",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.gltf") && err.contains("missing.bin"),
        "{err}"
    );
    assert!(!out.exists());
}
