//! `render --timings`: one line per frame on stdout with the GPU time of
//! the scene pass and of the dynamic height update, and the chunks drawn.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn render(scene: &str, out: &str) -> (String, String) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("timings");
    std::fs::create_dir_all(&dir).unwrap();
    let o = crate::common::cobble()
        .current_dir(root())
        .args([
            "render",
            scene,
            "--validation",
            "--width",
            "96",
            "--height",
            "64",
            "--timings",
            "--out",
        ])
        .arg(dir.join(out))
        .output()
        .expect("run cobble");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
    (String::from_utf8_lossy(&o.stdout).into_owned(), err)
}

/// A number of milliseconds after `key` in `line`.
fn ms(line: &str, key: &str) -> f64 {
    let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
    rest.split(" ms").next().unwrap().trim().parse().unwrap()
}

#[test]
fn static_scene_times_the_scene_pass() {
    let (out, _) = render("data/perf/far.toml", "far.png");
    let line = out.lines().find(|l| l.starts_with("timings ")).expect(&out);
    assert!(ms(line, "scene pass ") > 0.0, "{line}");
    assert!(line.contains("dynamic update none (static)"), "{line}");
    assert!(line.contains("chunks 64 ("), "{line}");
}

#[test]
fn dynamic_scene_times_both_passes() {
    let (out, _) = render("data/scenes/puddle-ripples.toml", "puddle.png");
    let line = out.lines().find(|l| l.starts_with("timings ")).expect(&out);
    assert!(ms(line, "scene pass ") > 0.0, "{line}");
    assert!(ms(line, "dynamic update ") > 0.0, "{line}");
}
