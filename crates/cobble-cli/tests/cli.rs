//! End-to-end tests of the `cobble` binary: exit codes, messages, outputs.

use std::path::PathBuf;
use std::process::Output;

fn cobble(args: &[&str]) -> Output {
    crate::common::cobble()
        .args(args)
        .output()
        .expect("run cobble")
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_with_validation_reports_zero_messages() {
    let out = tmp("plane.png");
    let o = cobble(&[
        "render",
        "--builtin",
        "plane",
        "--validation",
        "--out",
        out.to_str().unwrap(),
        "--width",
        "256",
        "--height",
        "256",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
    let img = image::open(&out).expect("output PNG decodes");
    assert_eq!((img.width(), img.height()), (256, 256));
}

#[test]
fn default_scene_renders_with_aov() {
    let out = tmp("default.png");
    let aov = tmp("default.exr");
    let o = cobble(&[
        "render",
        "--validation",
        "--out",
        out.to_str().unwrap(),
        "--aov",
        aov.to_str().unwrap(),
        "--width",
        "128",
        "--height",
        "96",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
    let exr = exr::prelude::read_all_flat_layers_from_file(&aov).expect("AOV EXR reads");
    let names: Vec<String> = exr.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in cobble::aov::CHANNELS {
        assert!(
            names.iter().any(|n| n == want),
            "missing channel {want} in {names:?}"
        );
    }
}

#[test]
fn missing_driver_is_a_clear_error_with_exit_2() {
    let out = tmp("nodriver.png");
    let o = crate::common::cobble()
        .args(["render", "--out", out.to_str().unwrap()])
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no Vulkan driver"), "{err}");
    assert!(
        err.contains("mesa-vulkan-drivers"),
        "names what to install: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "no output file on failure");
}

#[test]
fn bad_arguments_exit_2_and_name_the_field() {
    let out = tmp("bad.png");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["render", "--out", o, "--width", "0"], "width"),
        (vec!["render", "--out", o, "--height", "99999"], "height"),
        (vec!["render", "--out", o, "--method", "magic"], "--method"),
        (
            vec!["render", "--out", o, "--quality", "insane"],
            "--quality",
        ),
        (vec!["render", "--out", o, "--builtin", "moon"], "--builtin"),
        (vec!["render", "--out", "/tmp/x.jpg"], "--out"),
        (vec!["render", "--out", o, "--width", "abc"], "width"),
        (
            vec!["render", "--out", o, "--debug-view", "9"],
            "debug_view",
        ),
        (vec!["frobnicate"], "frobnicate"),
    ] {
        let r = cobble(&args);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote an output");
    }
}

#[test]
fn info_lists_devices_and_features() {
    let o = cobble(&["info", "--validation"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(text.contains("Vulkan loader"), "{text}");
    for f in [
        "dynamicRendering",
        "synchronization2",
        "timelineSemaphore",
        "timestamp period",
        "heap 0",
    ] {
        assert!(text.contains(f), "missing {f}: {text}");
    }
    assert!(text.contains("suitable for cobble     yes"), "{text}");
}

/// `cobble bench --quick`: the CSV has the documented columns and every
/// configuration produced finite figures; the Markdown and plots exist.
#[test]
fn bench_quick_writes_finite_results() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench-quick");
    let _ = std::fs::remove_dir_all(&out);
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/hardcases");
    let o = cobble(&[
        "bench",
        "--quick",
        "--validation",
        "--scenes",
        scenes,
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "scene",
        "method",
        "samples",
        "gpu_ms",
        "texel_p99",
        "wrong_layer",
        "visibility_mean",
        "flip_mean",
        "ray_diff_max",
        "ray_undrawn",
        "flip_reference",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    // The one text column: the FLIP reference, by default the
    // method-independent supersampled `exact`.
    assert_eq!(header.last(), Some(&"flip_reference"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 3 scenes × (bump, parallax at one setting + 7 methods at q 16:
    // steep, relief, pom, pom-dxsdk, pom-secant, exact, exact-soft).
    assert_eq!(rows.len(), 3 * 9, "{csv}");
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert_eq!(r.last(), Some(&"exact-4x"), "{r:?}");
        // The rays the truth is computed from are the same for every method.
        let ray = header.iter().position(|c| *c == "ray_diff_max").unwrap();
        assert_eq!(r[ray].parse::<f64>().unwrap(), 0.0, "{r:?}");
        for (name, v) in header.iter().zip(r).skip(2).take(header.len() - 3) {
            let x: f64 = v
                .parse()
                .unwrap_or_else(|_| panic!("{name} = {v} is not a number"));
            assert!(x.is_finite(), "{name} = {v} in {r:?}");
        }
    }
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("| method |"));
    assert!(out.join("pareto-steps.svg").exists());
}

#[test]
fn info_with_a_scene_reports_memory_per_material() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/scenes/sidewalk.toml"
    );
    let o = cobble(&["info", scene, "--validation"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    for m in ["material stone:", "material ball:"] {
        let line = text
            .lines()
            .find(|l| l.contains(m))
            .unwrap_or_else(|| panic!("no {m}: {text}"));
        let mib: f64 = line.split_whitespace().nth(2).unwrap().parse().unwrap();
        // 512² R16 height + RGBA8 normal + RGBA8 albedo, full mip chains
        // (no max pyramid: the default method does not read one):
        // (2 + 4 + 4) bytes × 512² × 4/3 = 3.33 MiB.
        assert!((mib - 3.33).abs() < 0.01, "{line}");
    }
    // Both materials use the same height and albedo (shared, 2.00 MiB);
    // their derived normals differ with the depth scale: 3.33 + 1.33.
    let shared: Vec<&str> = text.lines().filter(|l| l.contains("shared with")).collect();
    assert_eq!(shared.len(), 1, "{text}");
    assert!(shared[0].contains("2.00 MiB shared with"), "{text}");
    let total = text
        .lines()
        .find(|l| l.contains("textures in all:"))
        .unwrap_or_else(|| panic!("no total: {text}"));
    assert!(total.contains("4.67 MiB"), "{total}");
}

/// `cobble evaluate` reads an AOV EXR and reports the exact-reference
/// metrics. Bump mapping never moves the hit, so nearly every pixel is on
/// the wrong layer; the paper's ray cast must do far better on the same
/// pixels.
#[test]
fn evaluate_reports_metrics_of_an_aov_file() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/hardcases/grazing-60.toml"
    );
    let wrong_layer = |method: &str| -> f64 {
        let (png, exr) = (
            tmp(&format!("eval-{method}.png")),
            tmp(&format!("eval-{method}.exr")),
        );
        let o = cobble(&[
            "render",
            scene,
            "--method",
            method,
            "--out",
            png.to_str().unwrap(),
            "--aov",
            exr.to_str().unwrap(),
            "--width",
            "128",
            "--height",
            "128",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = cobble(&["evaluate", scene, "--aov", exr.to_str().unwrap()]);
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{}", stderr(&o));
        let num = |key: &str| -> f64 {
            let line = text
                .lines()
                .find(|l| l.starts_with(key))
                .unwrap_or_else(|| panic!("{key}: {text}"));
            line.split_whitespace().last().unwrap().parse().unwrap()
        };
        assert!(num("pixels") > 1000.0, "{text}");
        num("wrong layer")
    };
    let (bump, pom) = (wrong_layer("bump"), wrong_layer("pom"));
    assert!(bump > 0.9, "bump mapping found the hit? {bump}");
    assert!(pom < 0.5 * bump, "pom {pom} vs bump {bump}");

    // An EXR without the AOV channels is an input error naming the file
    // and the channel.
    let plain = tmp("plain-rgb.exr");
    image::Rgb32FImage::new(4, 4).save(&plain).unwrap();
    let o = cobble(&["evaluate", scene, "--aov", plain.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("plain-rgb.exr") && err.contains("missing AOV channel"),
        "{err}"
    );
}
