//! Every class of bad input gets a clear message naming the file and the
//! field, exit status 2, no panic, and no output file.

use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad_input");
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GOOD: &str = r#"
[camera]
position = [0.0, 1.0, 1.0]
target = [0.0, 0.0, 0.0]
[[lights]]
direction = [0.0, 1.0, 0.2]
[materials.m]
height = "builtin:cobblestone"
depth_scale = 0.05
[[objects]]
mesh = "plane"
material = "m"
"#;

/// Whether anything was written for the output `out`: the file itself or
/// a temporary sibling (`.NAME.partial`, `crates/cobble-cli/src/output.rs`).
fn written(out: &Path) -> bool {
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    let parent = out.parent().unwrap();
    out.exists()
        || std::fs::read_dir(parent)
            .unwrap()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().contains(name.as_str()))
}

/// Renders `scene_text` (written as `name`) and returns (status, stderr,
/// whether anything was written for the output).
fn render(name: &str, scene_text: &str) -> (Option<i32>, String, bool) {
    let d = dir();
    let scene = d.join(name);
    std::fs::write(&scene, scene_text).unwrap();
    let out = d.join(format!("{name}.png"));
    let _ = std::fs::remove_file(&out);
    let o = crate::common::cobble()
        .args([
            "render",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--width", "32", "--height", "32"])
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        written(&out),
    )
}

fn expect_error(name: &str, text: &str, needles: &[&str]) {
    let (code, err, wrote) = render(name, text);
    assert_eq!(code, Some(2), "{name}: {err}");
    assert!(
        err.contains(name),
        "{name}: message does not name the file: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{name}: missing `{n}` in: {err}");
    }
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(!wrote, "{name}: wrote an output file");
}

#[test]
fn good_scene_renders() {
    let (code, err, wrote) = render("good.toml", GOOD);
    assert_eq!(code, Some(0), "{err}");
    assert!(wrote);
}

#[test]
fn missing_scene_file() {
    let out = dir().join("missing.png");
    let o = crate::common::cobble()
        .args([
            "render",
            "/nonexistent/scene.toml",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("/nonexistent/scene.toml") && err.contains("cannot read"),
        "{err}"
    );
    assert!(!written(&out), "an output was written: {}", out.display());
}

#[test]
fn malformed_toml_names_the_line() {
    expect_error("malformed.toml", "[camera\nposition = [0, 1", &["line 1"]);
}

#[test]
fn unknown_key() {
    let t = GOOD.replace(
        "direction = [0.0, 1.0, 0.2]",
        "direction = [0.0, 1.0, 0.2]\ncolour = [1, 1, 1]",
    );
    expect_error("unknown_key.toml", &t, &["unknown field `colour`", "line"]);
}

#[test]
fn wrong_type() {
    let t = GOOD.replace("depth_scale = 0.05", "depth_scale = \"deep\"");
    expect_error("wrong_type.toml", &t, &["invalid type", "line"]);
}

#[test]
fn out_of_range_parameters() {
    for (name, from, to, field) in [
        (
            "negative_depth.toml",
            "depth_scale = 0.05",
            "depth_scale = -0.1",
            "materials.m.depth_scale",
        ),
        (
            "nan_depth.toml",
            "depth_scale = 0.05",
            "depth_scale = nan",
            "materials.m.depth_scale",
        ),
        (
            "inf_depth.toml",
            "depth_scale = 0.05",
            "depth_scale = inf",
            "materials.m.depth_scale",
        ),
        (
            "nmin_gt_nmax.toml",
            "depth_scale = 0.05",
            "depth_scale = 0.05\nn_min = 64\nn_max = 32",
            "materials.m.n_min",
        ),
        (
            "nmax_big.toml",
            "depth_scale = 0.05",
            "depth_scale = 0.05\nn_max = 300",
            "materials.m.n_max",
        ),
        (
            "bad_convention.toml",
            "depth_scale = 0.05",
            "depth_scale = 0.05\nnormal_convention = \"up\"",
            "materials.m.normal_convention",
        ),
        (
            "zero_light.toml",
            "direction = [0.0, 1.0, 0.2]",
            "direction = [0.0, 0.0, 0.0]",
            "lights[0].direction",
        ),
        (
            "bad_fov.toml",
            "target = [0.0, 0.0, 0.0]",
            "target = [0.0, 0.0, 0.0]\nfov = 0",
            "camera.fov",
        ),
        (
            "bad_material_ref.toml",
            "material = \"m\"",
            "material = \"nope\"",
            "objects[0].material",
        ),
    ] {
        expect_error(name, &GOOD.replace(from, to), &[field]);
    }
}

#[test]
fn missing_and_unreadable_images() {
    let t = GOOD.replace("builtin:cobblestone", "nothere.png");
    let (code, err, _) = render("missing_image.toml", &t);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("nothere.png") && err.contains("cannot read"),
        "{err}"
    );

    std::fs::write(dir().join("garbage.png"), b"this is not a png").unwrap();
    let t = GOOD.replace("builtin:cobblestone", "garbage.png");
    let (code, err, _) = render("garbage_image.toml", &t);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("garbage.png"), "{err}");
    assert!(err.contains("materials.m.height"), "names the field: {err}");
}

#[test]
fn nan_heights_in_exr() {
    use exr::prelude::*;
    let path = dir().join("nan.exr");
    let mut data = vec![0.5f32; 16];
    data[5] = f32::NAN;
    let ch = AnyChannel::new("R", FlatSamples::F32(data));
    let layer = Layer::new(
        (4, 4),
        LayerAttributes::named("h"),
        Encoding::UNCOMPRESSED,
        AnyChannels::sort(smallvec::smallvec![ch]),
    );
    Image::from_layer(layer).write().to_file(&path).unwrap();
    let t = GOOD.replace("builtin:cobblestone", "nan.exr");
    let (code, err, _) = render("nan_exr.toml", &t);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("nan.exr") && err.contains("not finite"),
        "{err}"
    );
}

#[test]
fn colour_height_map_uses_red_and_says_so() {
    let path = dir().join("rgb_height.png");
    image::RgbImage::from_fn(8, 6, |i, _| image::Rgb([(i * 30) as u8, 0, 255]))
        .save(&path)
        .unwrap();
    let t = GOOD.replace("builtin:cobblestone", "rgb_height.png");
    let (code, err, wrote) = render("rgb_height.toml", &t);
    assert_eq!(code, Some(0), "{err}");
    assert!(wrote);
    assert!(
        err.contains("red channel is used") && err.contains("rgb_height.png"),
        "{err}"
    );
}

#[test]
fn obj_without_uvs() {
    let obj = dir().join("nouv.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n").unwrap();
    let t = GOOD.replace("mesh = \"plane\"", "mesh = \"nouv.obj\"");
    let (code, err, _) = render("nouv.toml", &t);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("nouv.obj") && err.contains("no texture coordinates"),
        "{err}"
    );
}

#[test]
fn scene_path_that_is_a_directory() {
    let out = dir().join("dir.png");
    let (code, err, wrote) = {
        let o = crate::common::cobble()
            .args([
                "render",
                dir().to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
            written(&out),
        )
    };
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains(dir().to_str().unwrap()), "{err}");
    assert!(!wrote, "an output was written: {}", out.display());
}

/// Images wider than any device this runs on holds (16384, lavapipe's
/// `maxImageDimension2D` and the loader's own bound) are refused before any
/// image is created, for every image field, with exit 2 naming the scene
/// file, the field, the file, the size and the limit: the driver never sees
/// them. (The renderer's own device check, for devices with smaller
/// limits, is tested in `tests/render.rs` and `cobble-vk`'s tests.)
#[test]
fn images_beyond_device_limits() {
    let d = dir();
    for w in [16385u32, 70000] {
        image::GrayImage::from_pixel(w, 1, image::Luma([128]))
            .save(d.join(format!("wide{w}.png")))
            .unwrap();
    }
    image::RgbaImage::from_pixel(70000, 1, image::Rgba([128, 128, 255, 255]))
        .save(d.join("wide-rgba.png"))
        .unwrap();
    let with_map = |key: &str| {
        GOOD.replace(
            "depth_scale = 0.05",
            &format!("depth_scale = 0.05\n{key} = \"wide-rgba.png\""),
        )
    };
    let cases = [
        (
            "limit_height_16385.toml",
            GOOD.replace("builtin:cobblestone", "wide16385.png"),
            "materials.m.height",
            "16385×1",
        ),
        (
            "limit_height_70000.toml",
            GOOD.replace("builtin:cobblestone", "wide70000.png"),
            "materials.m.height",
            "70000×1",
        ),
        (
            "limit_normal.toml",
            with_map("normal"),
            "materials.m.normal",
            "70000×1",
        ),
        (
            "limit_albedo.toml",
            with_map("albedo"),
            "materials.m.albedo",
            "70000×1",
        ),
    ];
    for (name, text, field, size) in cases {
        expect_error(name, &text, &[field, size, "16384", ".png"]);
    }
}

#[test]
fn bad_dynamic_height_sources() {
    let with = |table: &str| {
        GOOD.replace(
            "depth_scale = 0.05\n",
            &format!("depth_scale = 0.05\n{table}\n"),
        )
    };
    let cases = [
        (
            "dyn_kind.toml",
            "[materials.m.dynamic]\nvortex = []",
            "materials.m.dynamic",
        ),
        (
            "dyn_wavelength.toml",
            "[materials.m.dynamic]\nwaves = [{ direction = [1.0, 0.0], wavelength = -0.5, amplitude = 0.1, speed = 0.1 }]",
            "wavelength",
        ),
        (
            "dyn_nan.toml",
            "[materials.m.dynamic]\nwaves = [{ direction = [1.0, 0.0], wavelength = 0.5, amplitude = nan, speed = 0.1 }]",
            "amplitude",
        ),
        (
            "dyn_brush.toml",
            "[materials.m.dynamic.stamp]\nfootprint = \"no_such_foot.png\"\nsize = [0.1, 0.1]\ninterval = 0.5\npath = { times = [0.0, 1.0], values = [[0.1, 0.1], [0.9, 0.9]] }",
            "no_such_foot.png",
        ),
    ];
    for (name, table, needle) in cases {
        expect_error(name, &with(table), &[needle]);
    }
}

/// Lights and shadow settings: wrong kinds, keys of another kind, too many
/// lights and out-of-range values name the field and exit 2 with no
/// output (an atlas larger than the device: `tests/lighting.rs`; the CLI
/// treats its `RenderError::Limit` as an input error).
#[test]
fn bad_lights_and_shadow_settings() {
    let light = |l: &str| GOOD.replace("[[lights]]\ndirection = [0.0, 1.0, 0.2]\n", l);
    let many: String = (0..17)
        .map(|_| "[[lights]]\ndirection = [0.0, 1.0, 0.2]\n")
        .collect();
    let cases = [
        (
            "light_kind.toml",
            light("[[lights]]\nkind = \"area\"\ndirection = [0.0, 1.0, 0.2]\n"),
            "lights[0].kind",
        ),
        (
            "light_foreign_key.toml",
            light("[[lights]]\nkind = \"point\"\nposition = [0.0, 1.0, 0.0]\nrange = 2.0\ndirection = [0.0, 1.0, 0.0]\n"),
            "lights[0].direction",
        ),
        (
            "light_range.toml",
            light("[[lights]]\nkind = \"point\"\nposition = [0.0, 1.0, 0.0]\nrange = -1.0\n"),
            "lights[0].range",
        ),
        (
            "light_cone.toml",
            light("[[lights]]\nkind = \"spot\"\nposition = [0.0, 1.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nrange = 3.0\ninner_angle = 40\nouter_angle = 30\n"),
            "lights[0].inner_angle",
        ),
        ("light_count.toml", light(&many), "lights"),
        (
            "exposure.toml",
            format!("exposure = 0.0\n{GOOD}"),
            "exposure",
        ),
        (
            "cascades.toml",
            format!("{GOOD}\n[shadows]\ncascades = 7\n"),
            "shadows.cascades",
        ),
    ];
    for (name, text, needle) in cases {
        expect_error(name, &text, &[needle]);
    }
}
