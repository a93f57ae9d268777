//! Outputs are all or nothing: an output path that cannot be written is a
//! usage error (exit 2) found before any work, and a failing command
//! leaves no file, partial file or directory behind.

use std::path::{Path, PathBuf};
use std::process::Output;

fn cobble(args: &[&str]) -> Output {
    crate::common::cobble()
        .args(args)
        .output()
        .expect("run cobble")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh, empty directory for one test.
fn fresh(name: &str) -> PathBuf {
    crate::common::fresh_dir("outputs", name)
}

/// Every entry below `dir`, for "nothing was left" assertions.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn data(p: &str) -> String {
    format!("{}/../../data/{p}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn unwritable_outputs_exit_2_and_leave_nothing() {
    let d = fresh("unwritable");
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    std::fs::create_dir_all(d.join("isdir.png")).unwrap();
    let good = d.join("good.png");
    let s = |p: PathBuf| p.to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        // --out in a missing directory, a directory, under a file.
        (vec![s(d.join("missing/x.png"))], "--out"),
        (vec![s(d.join("isdir.png"))], "--out"),
        (vec![s(file.join("x.png"))], "--out"),
        // A writable --out with an unwritable --aov: not even the PNG.
        (
            vec![s(good.clone()), "--aov".into(), s(d.join("missing/x.exr"))],
            "--aov",
        ),
        (
            vec![s(good.clone()), "--aov".into(), s(file.join("x.exr"))],
            "--aov",
        ),
    ];
    for (args, flag) in cases {
        let mut all = vec![
            "render",
            "--builtin",
            "plane",
            "--width",
            "32",
            "--height",
            "32",
            "--out",
        ];
        all.extend(args.iter().map(|a| a.as_str()));
        let o = cobble(&all);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: names {flag}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(
            entries(&d),
            vec!["a-file", "isdir.png"],
            "{args:?} left something behind"
        );
    }
    // The same command with writable paths writes both, and only them.
    let o = cobble(&[
        "render",
        "--builtin",
        "plane",
        "--width",
        "32",
        "--height",
        "32",
        "--out",
        &s(good.clone()),
        "--aov",
        &s(d.join("good.exr")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        entries(&d),
        vec!["a-file", "good.exr", "good.png", "isdir.png"]
    );
}

#[test]
fn bench_input_errors_exit_2_and_create_nothing() {
    let d = fresh("bench");
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let bad = d.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(data("hardcases/steps.toml"), bad.join("a.toml")).unwrap();
    std::fs::copy(data("hardcases/steps.png"), bad.join("steps.png")).unwrap();
    std::fs::write(bad.join("b.toml"), "[camera\nposition = 1").unwrap();
    let out = d.join("out");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    for (scenes, needle) in [
        (d.join("missing"), "--scenes"),
        (empty.clone(), "no scene files"),
        (bad.clone(), "b.toml"),
    ] {
        let o = cobble(&[
            "bench",
            "--quick",
            "--scenes",
            &s(&scenes),
            "--out",
            &s(&out),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{scenes:?}: {err}");
        assert!(err.contains(needle), "{scenes:?}: {err}");
        assert!(!out.exists(), "{scenes:?}: created {}", out.display());
    }
    // An output "directory" that is a file is refused before any work.
    let file = d.join("file");
    std::fs::write(&file, "x").unwrap();
    let o = cobble(&[
        "bench",
        "--quick",
        "--scenes",
        &s(&bad.join("a.toml")),
        "--out",
        &s(&file.join("sub")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
}

/// `cobble evaluate` refuses AOVs that cannot come from the scene given:
/// object ids the scene lacks, or entry UVs outside its mesh's UV range.
#[test]
fn evaluate_rejects_aovs_of_another_scene() {
    let d = fresh("evaluate");
    let exr = d.join("sidewalk.exr");
    let o = cobble(&[
        "render",
        "--width",
        "64",
        "--height",
        "64",
        "--out",
        d.join("sidewalk.png").to_str().unwrap(),
        "--aov",
        exr.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = cobble(&[
        "evaluate",
        &data("hardcases/grazing-60.toml"),
        "--aov",
        exr.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sidewalk.exr") && err.contains("object id 2"),
        "{err}"
    );
}

/// Odd rays in an AOV file take a defined path through `cobble evaluate`:
/// non-finite entries or offsets and absurd offsets (1e30, 1e12 UV per
/// unit depth) are skipped and counted, quickly, never a panic or a spin;
/// a file whose rays are all unusable is refused (exit 2, no report), one
/// with some is evaluated and says on its first line what fraction was
/// skipped.
#[test]
fn evaluate_skips_and_counts_odd_rays() {
    let d = fresh("odd-rays");
    let scene = data("hardcases/grazing-60.toml");
    let good = d.join("good.exr");
    let o = cobble(&[
        "render",
        &scene,
        "--width",
        "32",
        "--height",
        "32",
        "--out",
        d.join("good.png").to_str().unwrap(),
        "--aov",
        good.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let aov = cobble::Aov::read_exr(&good).unwrap();
    let index = |name: &str| {
        cobble::aov::CHANNELS
            .iter()
            .position(|c| *c == name)
            .unwrap()
    };
    for (name, channel, value) in [
        ("nan-entry", cobble::aov::ENTRY_U, f32::NAN),
        ("nan-ppd", cobble::aov::PPD_V, f32::NAN),
        ("ppd-1e30", cobble::aov::PPD_U, 1e30),
        ("ppd-1e12", cobble::aov::PPD_U, 1e12),
    ] {
        let mut odd = cobble::Aov {
            width: aov.width,
            height: aov.height,
            channels: aov.channels.clone(),
        };
        // Every ray unusable: no metric means anything, an input error.
        odd.channels[index(channel)].fill(value);
        let path = d.join(format!("{name}.exr"));
        odd.write_exr(&path).unwrap();
        let start = std::time::Instant::now();
        let o = cobble(&["evaluate", &scene, "--aov", path.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(path.to_str().unwrap()) && err.contains("can be evaluated"),
            "{name}: {err}"
        );
        assert!(o.stdout.is_empty(), "{name}: printed a report");
        assert!(
            start.elapsed() < std::time::Duration::from_secs(20),
            "{name}: took {:?}",
            start.elapsed()
        );
        // Every other pixel unusable: evaluated, and the first line says
        // what fraction was skipped.
        let mut half = cobble::Aov {
            width: aov.width,
            height: aov.height,
            channels: aov.channels.clone(),
        };
        for v in half.channels[index(channel)].iter_mut().step_by(2) {
            *v = value;
        }
        let path = d.join(format!("{name}-half.exr"));
        half.write_exr(&path).unwrap();
        let o = cobble(&["evaluate", &scene, "--aov", path.to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{name}-half: {}", stderr(&o));
        let first = out.lines().next().unwrap_or("");
        assert!(
            first.starts_with("skipped ") && first.contains(" of ") && first.contains('%'),
            "{name}-half: the first line does not say what was skipped: {out}"
        );
    }
}
