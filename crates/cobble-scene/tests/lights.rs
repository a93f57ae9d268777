//! Lights of every kind, exposure and the `[shadows]` table: what each key
//! parses to, the defaults (old files without `kind` give directional
//! lights), every bad value or misplaced key an error naming the scene
//! file, the field and its line; glTF point and spot lights (built into a
//! copy of the committed asset) with their positions, axes and cone
//! angles; and the built-in sidewalk equal to its scene file.

use std::path::{Path, PathBuf};

use cobble_scene::{
    load_scene, parse_scene, Light, LightKind, Scene, SceneError, ShadowSettings, MAX_LIGHTS,
};
use glam::{Mat4, Quat, Vec3};
use serde_json::{json, Value};

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("lights")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The camera and an object; lights and top-level keys go before it.
const HEAD: &str = r#"[camera]
position = [0.0, 1.0, 1.0]
target = [0.0, 0.0, 0.0]
[materials.m]
height = "builtin:cobblestone"
[[objects]]
mesh = "plane"
material = "m"
"#;

/// A scene of `rest` followed by `HEAD`.
fn scene(rest: &str) -> String {
    format!("{rest}{HEAD}")
}

fn parse(text: &str) -> Scene {
    parse_scene(Path::new("s.toml"), text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Parses `text` as `dir/s.toml`, expecting an error naming the scene
/// file, `` `field` `` and every needle; returns the message.
fn fails(text: &str, field: &str, needles: &[&str]) -> String {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("lights-s.toml");
    let e = match parse_scene(&path, text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(
        msg.starts_with(&path.display().to_string()),
        "does not name the scene file: {msg}"
    );
    match &e {
        SceneError::Field { field: f, .. } => assert_eq!(f, field, "{msg}\n{text}"),
        other => panic!("not a field error: {other}\n{text}"),
    }
    for n in needles {
        assert!(msg.contains(n), "missing `{n}` in: {msg}\n{text}");
    }
    msg
}

fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn every_kind_parses() {
    let s = parse(&scene(
        r#"exposure = 2.5
[shadows]
size = 2048
cascades = 4
distance = 40.0
[[lights]]
direction = [0.0, 2.0, 0.0]
color = [1.0, 0.5, 0.25]
intensity = 1.5
shadows = false
[[lights]]
kind = "point"
position = [1.0, 2.0, -3.0]
range = 4.0
intensity = 0.7
[[lights]]
kind = "spot"
position = [0.0, 3.0, 0.0]
target = [0.0, 0.0, 3.0]
range = 10
inner_angle = 20
outer_angle = 30
shadows = false
[[lights]]
kind = "directional"
direction = [1.0, 0.0, 0.0]
"#,
    ));
    assert_eq!(s.exposure, 2.5);
    assert_eq!(
        s.shadows,
        ShadowSettings {
            size: Some(2048),
            cascades: 4,
            distance: Some(40.0),
        }
    );
    assert_eq!(s.lights.len(), 4);
    assert_eq!(
        s.lights[0],
        Light {
            kind: LightKind::Directional,
            direction: Vec3::Y,
            position: Vec3::ZERO,
            range: f32::INFINITY,
            inner_deg: 0.0,
            outer_deg: 0.0,
            color: Vec3::new(1.0, 0.5, 0.25),
            intensity: 1.5,
            shadows: false,
            direction_track: None,
        }
    );
    assert_eq!(
        s.lights[1],
        Light {
            kind: LightKind::Point,
            direction: Vec3::NEG_Y,
            position: Vec3::new(1.0, 2.0, -3.0),
            range: 4.0,
            inner_deg: 0.0,
            outer_deg: 0.0,
            color: Vec3::ONE,
            intensity: 0.7,
            shadows: true,
            direction_track: None,
        }
    );
    let spot = &s.lights[2];
    assert_eq!(spot.kind, LightKind::Spot);
    assert_eq!(
        (spot.position, spot.range),
        (Vec3::new(0.0, 3.0, 0.0), 10.0)
    );
    assert!(
        near(spot.direction, Vec3::new(0.0, -1.0, 1.0).normalize()),
        "the axis points from the position at the target: {}",
        spot.direction
    );
    assert_eq!((spot.inner_deg, spot.outer_deg), (20.0, 30.0));
    assert!(!spot.shadows);
    assert_eq!(s.lights[3].kind, LightKind::Directional);
    assert_eq!(s.lights[3].direction, Vec3::X);
    // Sampling keeps every field but the track.
    assert_eq!(s.lights_at(1.0), s.lights);
}

#[test]
fn defaults() {
    // An old file: no `kind`, no exposure, no [shadows].
    let s = parse(&scene("[[lights]]\ndirection = [0.0, 1.0, 0.0]\n"));
    assert_eq!(s.exposure, 1.0);
    assert_eq!(s.shadows, ShadowSettings::default());
    assert_eq!(
        ShadowSettings::default(),
        ShadowSettings {
            size: None,
            cascades: 3,
            distance: None,
        }
    );
    let l = &s.lights[0];
    assert_eq!(l.kind, LightKind::Directional);
    assert_eq!((l.color, l.intensity, l.shadows), (Vec3::ONE, 1.0, true));
    assert_eq!(
        (l.position, l.range, l.inner_deg, l.outer_deg),
        (Vec3::ZERO, f32::INFINITY, 0.0, 0.0)
    );
    // An empty [shadows] table is the defaults.
    let s = parse(&scene("[shadows]\n"));
    assert_eq!(s.shadows, ShadowSettings::default());
    assert!(s.lights.is_empty());
    // A spot's angles default to 0 and 30 degrees.
    let s = parse(&scene(
        "[[lights]]\nkind = \"spot\"\nposition = [0, 1, 0]\ntarget = [0, 0, 0]\nrange = 2\n",
    ));
    let spot = &s.lights[0];
    assert_eq!((spot.inner_deg, spot.outer_deg), (0.0, 30.0));
    assert!(near(spot.direction, Vec3::NEG_Y));
    assert!(spot.shadows);
    // A directional light's motion still works.
    let s = parse(&scene(
        "[[lights]]\ndirection = [0, 1, 0]\n[lights.motion.direction]\ntimes = [0, 1]\n\
         values = [[0, 1, 0], [1, 1, 0]]\n",
    ));
    assert!(s.lights[0].direction_track.is_some());
    assert!(s.lights_at(0.5)[0].direction_track.is_none());
    // The limits themselves are accepted.
    let s = parse(&scene(
        "exposure = 64\n[shadows]\nsize = 8192\ncascades = 2\ndistance = 1e6\n\
         [[lights]]\nkind = \"spot\"\nposition = [1e6, 0, 0]\ntarget = [-1e6, 0, 0]\n\
         range = 1e6\ninner_angle = 88.9\nouter_angle = 89\n",
    ));
    assert_eq!(s.shadows.size, Some(8192));
    assert_eq!(s.lights[0].direction, Vec3::NEG_X);
    parse(&scene("[shadows]\nsize = 256\n"));
}

const POINT: &str = "[[lights]]\nkind = \"point\"\nposition = [0.0, 1.0, 0.0]\nrange = 4.0\n";
const SPOT: &str = "[[lights]]\nkind = \"spot\"\nposition = [0.0, 1.0, 0.0]\n\
                    target = [0.0, 0.0, 0.0]\nrange = 4.0\ninner_angle = 10\nouter_angle = 30\n";
const SUN: &str = "[[lights]]\ndirection = [0.0, 1.0, 0.0]\n";

/// Every bad value names its field (and its line).
#[test]
fn bad_values_name_the_field() {
    let three = format!("{SUN}{POINT}{SPOT}");
    let edit = |from: &str, to: &str| {
        assert!(three.contains(from), "{from}");
        scene(&three.replacen(from, to, 1))
    };
    let spot_edit = |from: &str, to: &str| {
        let s = SPOT.replacen(from, to, 1);
        assert_ne!(s, SPOT, "{from}");
        scene(&format!("{SUN}{POINT}{s}"))
    };
    let cases: Vec<(String, &str, &str)> = vec![
        (
            edit("kind = \"point\"", "kind = \"area\""),
            "lights[1].kind",
            "must be one of \"directional\", \"point\", \"spot\", got `area`",
        ),
        (
            edit("kind = \"point\"", "kind = \"Point\""),
            "lights[1].kind",
            "got `Point`",
        ),
        (
            edit("range = 4.0", "range = 0"),
            "lights[1].range",
            "must be finite and greater than 0, got 0.0",
        ),
        (
            edit("range = 4.0", "range = -1"),
            "lights[1].range",
            "must be finite and greater than 0",
        ),
        (
            edit("range = 4.0", "range = inf"),
            "lights[1].range",
            "got inf",
        ),
        (
            edit("range = 4.0", "range = nan"),
            "lights[1].range",
            "got NaN",
        ),
        (
            edit("range = 4.0", "range = \"far\""),
            "lights[1].range",
            "line 6, column 9",
        ),
        (
            edit("position = [0.0, 1.0, 0.0]", "position = [0.0, 2e6, 0.0]"),
            "lights[1].position",
            "within ±1e6",
        ),
        (
            edit("position = [0.0, 1.0, 0.0]", "position = [0.0, nan, 0.0]"),
            "lights[1].position",
            "element 1 is not finite",
        ),
        (
            edit("position = [0.0, 1.0, 0.0]", "position = [0.0, 1.0]"),
            "lights[1].position",
            "expected 3 numbers, got 2",
        ),
        (
            spot_edit("target = [0.0, 0.0, 0.0]", "target = [0.0, 1.0, 0.0]"),
            "lights[2].target",
            "must differ from the light's position",
        ),
        (
            spot_edit("target = [0.0, 0.0, 0.0]", "target = [-3e38, 0.0, 0.0]"),
            "lights[2].target",
            "within ±1e6",
        ),
        (
            spot_edit("outer_angle = 30", "outer_angle = 100"),
            "lights[2].outer_angle",
            "must be in (0, 90] degrees, got 100.0",
        ),
        (
            spot_edit("outer_angle = 30", "outer_angle = 0"),
            "lights[2].outer_angle",
            "must be in (0, 90] degrees",
        ),
        (
            spot_edit("outer_angle = 30", "outer_angle = nan"),
            "lights[2].outer_angle",
            "got NaN",
        ),
        (
            spot_edit("inner_angle = 10", "inner_angle = 30"),
            "lights[2].inner_angle",
            "less than outer_angle (30)",
        ),
        (
            spot_edit("inner_angle = 10", "inner_angle = 40"),
            "lights[2].inner_angle",
            "got 40.0",
        ),
        (
            spot_edit("inner_angle = 10", "inner_angle = -1"),
            "lights[2].inner_angle",
            "at least 0",
        ),
        (
            spot_edit("inner_angle = 10\nouter_angle = 30", "inner_angle = 30"),
            "lights[2].inner_angle",
            "less than outer_angle (30)",
        ),
        (
            edit("direction = [0.0, 1.0, 0.0]", "direction = [0.0, 0.0, 0.0]"),
            "lights[0].direction",
            "must not be zero",
        ),
        (
            edit("[[lights]]\n", "[[lights]]\nshadows = 1\n"),
            "lights[0].shadows",
            "line ",
        ),
        (
            edit("range = 4.0", "range = 4.0\nintensity = -1"),
            "lights[1].intensity",
            "must be finite and at least 0, got -1.0",
        ),
        (
            edit("range = 4.0", "range = 4.0\nintensity = nan"),
            "lights[1].intensity",
            "must be finite and at least 0, got NaN",
        ),
        (
            edit("range = 4.0", "range = 4.0\ncolor = [-1, 0, 0]"),
            "lights[1].color",
            "components must be finite and at least 0",
        ),
        (
            scene(&format!("exposure = 0\n{SUN}")),
            "exposure",
            "must be in (0, 64], got 0.0",
        ),
        (
            scene(&format!("exposure = 65\n{SUN}")),
            "exposure",
            "must be in (0, 64]",
        ),
        (
            scene(&format!("exposure = nan\n{SUN}")),
            "exposure",
            "got NaN",
        ),
        (
            scene(&format!("exposure = -inf\n{SUN}")),
            "exposure",
            "must be in (0, 64]",
        ),
        (
            scene("[shadows]\nsize = 1000\n"),
            "shadows.size",
            "must be a power of two from 256 to 8192, got 1000",
        ),
        (
            scene("[shadows]\nsize = 128\n"),
            "shadows.size",
            "power of two",
        ),
        (
            scene("[shadows]\nsize = 16384\n"),
            "shadows.size",
            "got 16384",
        ),
        (
            scene("[shadows]\nsize = -2048\n"),
            "shadows.size",
            "got -2048",
        ),
        (
            scene("[shadows]\nsize = 2048.0\n"),
            "shadows.size",
            "line 2",
        ),
        (
            scene("[shadows]\ncascades = 1\n"),
            "shadows.cascades",
            "must be an integer from 2 to 4, got 1",
        ),
        (
            scene("[shadows]\ncascades = 5\n"),
            "shadows.cascades",
            "got 5",
        ),
        (
            scene("[shadows]\ndistance = 0\n"),
            "shadows.distance",
            "must be in (0, 1000000], got 0.0",
        ),
        (
            scene("[shadows]\ndistance = inf\n"),
            "shadows.distance",
            "got inf",
        ),
        (
            scene("[shadows]\ndistance = nan\n"),
            "shadows.distance",
            "got NaN",
        ),
        (
            scene("[shadows]\nradius = 2\n"),
            "shadows.radius",
            "unknown field `radius`",
        ),
        (scene("shadows = true\n"), "shadows", "line 1"),
    ];
    for (text, field, want) in cases {
        let msg = fails(&text, field, &[want]);
        if !["shadows", "exposure"].contains(&field) {
            // Each of these is written on a line of its own.
            assert!(msg.contains("line "), "no line: {msg}");
        }
    }
}

/// The line an error gives is the line of the field at fault.
#[test]
fn errors_give_the_fields_line() {
    let text = scene(&format!(
        "{SUN}{POINT}{}",
        SPOT.replace("outer_angle = 30", "outer_angle = 95")
    ));
    let line = 1 + text
        .lines()
        .position(|l| l.starts_with("outer_angle"))
        .unwrap();
    fails(&text, "lights[2].outer_angle", &[&format!("line {line}: ")]);
    let text = scene("\n\n[shadows]\nsize = 2048\n\ncascades = 9\n");
    fails(&text, "shadows.cascades", &["line 6: "]);
    let text = format!("{HEAD}exposure = 100\n");
    // `exposure` after [[objects]] belongs to the object.
    fails(&text, "objects[0].exposure", &["unknown field `exposure`"]);
}

/// A key that does not belong to the light's kind is an error naming it.
#[test]
fn keys_of_another_kind_are_errors() {
    let motion = "[lights.motion.direction]\ntimes = [0, 1]\nvalues = [[0, 1, 0], [1, 1, 0]]\n";
    let cases: Vec<(String, &str, &str)> = vec![
        (
            format!("{SUN}position = [0, 1, 0]\n"),
            "lights[0].position",
            "not for a directional light (its keys: kind, direction, color, intensity, shadows, \
             motion)",
        ),
        (
            format!("{SUN}range = 3\n"),
            "lights[0].range",
            "not for a directional light",
        ),
        (
            format!("{SUN}target = [0, 0, 0]\n"),
            "lights[0].target",
            "not for a directional light",
        ),
        (
            format!("{SUN}outer_angle = 30\n"),
            "lights[0].outer_angle",
            "not for a directional light",
        ),
        (
            format!("{SUN}kind = \"directional\"\ninner_angle = 3\n"),
            "lights[0].inner_angle",
            "not for a directional light",
        ),
        (
            format!("{POINT}direction = [0, 1, 0]\n"),
            "lights[0].direction",
            "not for a point light (its keys: kind, position, range, color, intensity, shadows)",
        ),
        (
            format!("{POINT}target = [0, 0, 0]\n"),
            "lights[0].target",
            "not for a point light",
        ),
        (
            format!("{POINT}inner_angle = 10\n"),
            "lights[0].inner_angle",
            "not for a point light",
        ),
        (
            format!("{POINT}outer_angle = 10\n"),
            "lights[0].outer_angle",
            "not for a point light",
        ),
        (
            format!("{POINT}{motion}"),
            "lights[0].motion",
            "not for a point light",
        ),
        (
            format!("{SPOT}direction = [0, 1, 0]\n"),
            "lights[0].direction",
            "not for a spot light (its keys: kind, position, range, target, inner_angle, \
             outer_angle, color, intensity, shadows)",
        ),
        (
            format!("{SPOT}{motion}"),
            "lights[0].motion",
            "not for a spot light",
        ),
        (
            format!("{SPOT}radius = 1\n"),
            "lights[0].radius",
            "unknown field `radius`",
        ),
        // Missing keys name the key.
        (
            "[[lights]]\ncolor = [1, 1, 1]\n".into(),
            "lights[0].direction",
            "missing: a directional light needs `direction`",
        ),
        (
            "[[lights]]\nkind = \"point\"\nrange = 2\n".into(),
            "lights[0].position",
            "missing: a point light needs `position`",
        ),
        (
            "[[lights]]\nkind = \"point\"\nposition = [0, 1, 0]\n".into(),
            "lights[0].range",
            "missing: a point light needs `range`",
        ),
        (
            "[[lights]]\nkind = \"spot\"\nposition = [0, 1, 0]\nrange = 2\n".into(),
            "lights[0].target",
            "missing: a spot light needs `target`",
        ),
        (
            "[[lights]]\nkind = \"spot\"\ntarget = [0, 1, 0]\nrange = 2\n".into(),
            "lights[0].position",
            "missing: a spot light needs `position`",
        ),
    ];
    for (lights, field, want) in cases {
        let text = scene(&lights);
        let msg = fails(&text, field, &[want]);
        if !want.starts_with("missing") {
            assert!(msg.contains("line "), "no line: {msg}");
        }
    }
}

#[test]
fn at_most_sixteen_lights() {
    assert_eq!(MAX_LIGHTS, 16);
    let sixteen = format!("{SUN}{}", POINT.repeat(15));
    assert_eq!(parse(&scene(&sixteen)).lights.len(), 16);
    let text = scene(&format!("{sixteen}{SPOT}"));
    let line = 1 + text.lines().position(|l| l == "[[lights]]").unwrap();
    fails(
        &text,
        "lights",
        &["at most 16 lights, got 17", &format!("line {line}: ")],
    );
    fails(
        &scene(&SUN.repeat(40)),
        "lights",
        &["at most 16 lights, got 40"],
    );
}

/// `data/scenes/sidewalk.toml` is `Scene::sidewalk()`.
#[test]
fn the_sidewalk_file_is_the_builtin() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes/sidewalk.toml");
    let file = load_scene(&path).unwrap();
    let builtin = Scene::sidewalk();
    assert_eq!(file.camera, builtin.camera);
    assert_eq!(file.lights, builtin.lights);
    assert_eq!(
        (file.ambient, file.exposure, file.shadows),
        (builtin.ambient, builtin.exposure, builtin.shadows)
    );
    assert_eq!(file.objects.len(), builtin.objects.len());
    for (a, b) in file.objects.iter().zip(&builtin.objects) {
        assert_eq!((&a.name, a.uv_max), (&b.name, b.uv_max));
        for (x, y) in a
            .transform
            .to_cols_array()
            .iter()
            .zip(b.transform.to_cols_array())
        {
            assert!((x - y).abs() < 1e-6, "{}", a.name);
        }
        assert_eq!(a.mesh.vertices, b.mesh.vertices, "{}", a.name);
        assert_eq!(a.mesh.indices, b.mesh.indices, "{}", a.name);
        let (ma, mb) = (&file.materials[a.material], &builtin.materials[b.material]);
        assert_eq!(ma.params, mb.params, "{}", a.name);
        assert_eq!(ma.height.data, mb.height.data, "{}", a.name);
        assert_eq!(ma.albedo, mb.albedo, "{}", a.name);
    }
    let lamp = &builtin.lights[1];
    assert_eq!(
        (
            lamp.kind,
            lamp.position,
            lamp.range,
            lamp.color,
            lamp.intensity,
            lamp.shadows
        ),
        (
            LightKind::Point,
            Vec3::new(0.7, 0.5, 1.4),
            3.0,
            Vec3::new(1.0, 0.62, 0.32),
            0.9,
            true
        )
    );
    let plane = Scene::plane();
    assert_eq!(plane.lights.len(), 1);
    assert_eq!(plane.lights[0].kind, LightKind::Directional);
    assert_eq!(plane.exposure, 1.0);
}

// glTF.

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/gltf")
        .join(rel)
}

/// The committed asset's JSON, in a directory holding its buffer and
/// images.
fn asset(name: &str) -> (PathBuf, Value) {
    let d = dir(name);
    for f in ["slab.bin", "slab_albedo.png", "slab_normal.png"] {
        std::fs::copy(data(f), d.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(data("slab.gltf")).unwrap();
    (d, serde_json::from_str(&text).unwrap())
}

/// Adds a light and a node placing it (child of the scene's root list).
fn add_light(doc: &mut Value, light: Value, node: Value) -> usize {
    let lights = doc["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array_mut()
        .unwrap();
    lights.push(light);
    let l = lights.len() - 1;
    let mut node = node;
    node["extensions"] = json!({"KHR_lights_punctual": {"light": l}});
    let nodes = doc["nodes"].as_array_mut().unwrap();
    nodes.push(node);
    let n = nodes.len() - 1;
    doc["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!(n));
    l
}

fn write(d: &Path, doc: &Value) -> PathBuf {
    let path = d.join("lit.gltf");
    std::fs::write(&path, serde_json::to_string_pretty(doc).unwrap()).unwrap();
    path
}

#[test]
fn gltf_point_and_spot_lights_load() {
    let (d, mut doc) = asset("gltf-lights");
    // A point light with a range at (2, 3, -1).
    add_light(
        &mut doc,
        json!({"type": "point", "color": [1.0, 0.5, 0.25], "intensity": 2.0, "range": 6.0}),
        json!({"translation": [2.0, 3.0, -1.0]}),
    );
    // A spot at (0, 4, 0) turned -90° about x: its -z points down.
    let q = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    add_light(
        &mut doc,
        json!({"type": "spot", "intensity": 3.0, "range": 8.0,
               "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}),
        json!({"translation": [0.0, 4.0, 0.0], "rotation": [q.x, q.y, q.z, q.w]}),
    );
    // A spot under a parent: world transform = parent × child; the child
    // turned 90° about y points its -z along -x, the parent's scale does
    // not change the axis's length.
    let qy = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let l = add_light(
        &mut doc,
        json!({"type": "spot", "range": 2.0, "spot": {"outerConeAngle": 1.5}}),
        json!({"translation": [1.0, 0.0, 0.0], "rotation": [qy.x, qy.y, qy.z, qy.w]}),
    );
    let child = doc["nodes"].as_array().unwrap().len() - 1;
    doc["scenes"][0]["nodes"].as_array_mut().unwrap().pop();
    doc["nodes"].as_array_mut().unwrap().push(
        json!({"translation": [0.0, 1.0, 0.0], "scale": [2.0, 2.0, 2.0], "children": [child]}),
    );
    let parent = doc["nodes"].as_array().unwrap().len() - 1;
    doc["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!(parent));
    let s = load_scene(&write(&d, &doc)).unwrap();
    let notes = s.notes.join("\n");
    // The asset's sun and lamp come first.
    assert_eq!(s.lights.len(), 5, "{:?}", s.lights);
    let kinds: Vec<LightKind> = s.lights.iter().map(|l| l.kind).collect();
    use LightKind::*;
    assert_eq!(kinds, [Directional, Point, Point, Spot, Spot]);

    // Lux and candela exposed together: every light keeps its ratio to
    // the asset's 1.1 lux sun.
    let k = s.lights[0].intensity / 1.1;
    let p = &s.lights[2];
    assert!(
        near(p.position, Vec3::new(2.0, 3.0, -1.0)),
        "{}",
        p.position
    );
    assert_eq!((p.range, p.color), (6.0, Vec3::new(1.0, 0.5, 0.25)));
    assert!((p.intensity / k - 2.0).abs() < 1e-4, "{}", p.intensity / k);
    assert_eq!((p.inner_deg, p.outer_deg, p.shadows), (0.0, 0.0, true));

    let spot = &s.lights[3];
    assert!(near(spot.position, Vec3::new(0.0, 4.0, 0.0)));
    assert!(near(spot.direction, Vec3::NEG_Y), "{}", spot.direction);
    assert_eq!(spot.range, 8.0);
    assert!(
        (spot.intensity / k - 3.0).abs() < 1e-4,
        "{}",
        spot.intensity / k
    );
    assert!((spot.inner_deg - 0.2f32.to_degrees()).abs() < 1e-4);
    assert!((spot.outer_deg - 0.5f32.to_degrees()).abs() < 1e-4);

    let nested = &s.lights[4];
    let world = Mat4::from_scale_rotation_translation(Vec3::splat(2.0), Quat::IDENTITY, Vec3::Y)
        * Mat4::from_rotation_translation(qy, Vec3::X);
    assert!(near(nested.position, world.transform_point3(Vec3::ZERO)));
    assert!(near(nested.position, Vec3::new(2.0, 1.0, 0.0)));
    assert!(near(nested.direction, Vec3::NEG_X), "{}", nested.direction);
    // 1.5 rad is 85.9°: kept; inner defaults to 0.
    assert!((nested.outer_deg - 1.5f32.to_degrees()).abs() < 1e-4);
    assert_eq!(nested.inner_deg, 0.0);
    assert!(
        !notes.contains(&format!("lights[{l}]: outerConeAngle")),
        "{notes}"
    );
}

/// What glTF lets a light leave unsaid is filled in, with a note: the
/// default cone (outer π/4, inner 0) and, for an infinite range, the
/// distance where the light falls to 0.005.
#[test]
fn gltf_cone_and_range_defaults_are_notes() {
    let (d, mut doc) = asset("gltf-fixes");
    let default = add_light(
        &mut doc,
        json!({"type": "spot", "intensity": 0.5, "spot": {}}),
        json!({"translation": [0.0, 1.0, 0.0]}),
    );
    let s = load_scene(&write(&d, &doc)).unwrap();
    let notes = s.notes.join("\n");
    let def = &s.lights[2];
    assert!((def.outer_deg - 45.0).abs() < 1e-4);
    assert_eq!(def.inner_deg, 0.0);
    // No range: the exposed intensity / distance² reaches 0.005 at
    // sqrt(intensity / 0.005).
    let want = (def.intensity / 0.005).sqrt();
    assert!(
        (def.range - want).abs() < 1e-4 * want,
        "{} vs {want}",
        def.range
    );
    assert!(
        notes.contains(&format!("lights[{default}]: no range (infinite)")),
        "{notes}"
    );
    // A zero intensity without range gives the smallest range.
    let (d, mut doc) = asset("gltf-dark");
    add_light(
        &mut doc,
        json!({"type": "point", "intensity": 0.0}),
        json!({}),
    );
    let s = load_scene(&write(&d, &doc)).unwrap();
    assert_eq!(s.lights[2].range, 0.01);
}

#[test]
fn bad_gltf_lights_are_errors() {
    let cases: Vec<(Value, &str)> = vec![
        (json!({"type": "point", "range": 0.0}), "range"),
        (json!({"type": "point", "range": -2.0}), "range"),
        (
            json!({"type": "spot", "range": 1.0, "spot": {"outerConeAngle": 0.0}}),
            "outerConeAngle",
        ),
        (
            json!({"type": "spot", "range": 1.0, "spot": {"innerConeAngle": -0.1}}),
            "innerConeAngle",
        ),
        (
            json!({"type": "spot", "intensity": -1.0, "spot": {}}),
            "intensity",
        ),
        // Invalid in themselves: errors, as in a scene file (the same
        // rules and messages).
        (
            json!({"type": "point", "range": -2.0}),
            "].range: must be finite and greater than 0, got -2.0",
        ),
        (
            json!({"type": "point", "range": 1.0, "intensity": -3.0}),
            "].intensity: must be finite and at least 0, got -3.0",
        ),
        // 1.75 rad is about 100°, beyond the hemisphere glTF allows.
        (
            json!({"type": "spot", "range": 2.0, "spot": {"outerConeAngle": 1.75}}),
            "spot.outerConeAngle: must be in (0, 90] degrees, got 100.2",
        ),
        // The inner angle must be below the outer.
        (
            json!({"type": "spot", "range": 2.0,
                   "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.3}}),
            "spot.innerConeAngle: must be at least 0 and less than outer_angle",
        ),
    ];
    for (light, want) in cases {
        let (d, mut doc) = asset("gltf-bad");
        let l = add_light(&mut doc, light.clone(), json!({}));
        let path = write(&d, &doc);
        let e = load_scene(&path)
            .err()
            .unwrap_or_else(|| panic!("{light}"))
            .to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(
            e.contains(&format!("KHR_lights_punctual.lights[{l}]")),
            "{e}"
        );
        assert!(e.contains(want), "{want}: {e}");
    }
    // 17 lights: an error naming the file and the count.
    let (d, mut doc) = asset("gltf-many");
    for k in 0..15 {
        add_light(
            &mut doc,
            json!({"type": "point", "range": 1.0}),
            json!({"translation": [k as f32, 0.0, 0.0]}),
        );
    }
    let path = write(&d, &doc);
    let e = load_scene(&path).expect_err("17 lights").to_string();
    assert!(e.contains(&path.display().to_string()), "{e}");
    assert!(e.contains("at most 16 lights, got 17"), "{e}");
    // Sixteen are fine.
    doc["scenes"][0]["nodes"].as_array_mut().unwrap().pop();
    assert_eq!(load_scene(&write(&d, &doc)).unwrap().lights.len(), 16);
}

/// A glTF included by a scene file adds none of its lights, however many.
#[test]
fn included_gltf_lights_stay_unused() {
    let (d, mut doc) = asset("gltf-included");
    for _ in 0..20 {
        add_light(&mut doc, json!({"type": "point", "range": 1.0}), json!({}));
    }
    write(&d, &doc);
    let text = format!("{SUN}[camera]\nposition = [0, 1, 2]\ntarget = [0, 0, 0]\n[[objects]]\ngltf = \"lit.gltf\"\n");
    let s = parse_scene(&d.join("s.toml"), &text).unwrap();
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.lights[0].kind, LightKind::Directional);
    assert!(s.notes.iter().any(|n| n.contains("not used")));
}

/// Values glTF allows and exporters write that are only beyond cobble's
/// limits load, lowered to them with a note naming the value: an
/// intensity above 1e9 (candela, lux), a colour component above 1000,
/// a range above 1e6, a cone of up to 90°.
#[test]
fn gltf_values_beyond_cobbles_limits_are_notes() {
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            json!({"type": "point", "range": 1.0, "intensity": 2e9}),
            "].intensity: 2000000000.0 is beyond cobble's limit (at most 1e9 (lux or candela)): \
             1000000000.0 is used",
            "intensity",
        ),
        (
            json!({"type": "directional", "color": [1.0, 2000.0, 0.0]}),
            "].color: [1.0, 2000.0, 0.0] is beyond cobble's limit (components at most 1000): \
             [1.0, 1000.0, 0.0] is used",
            "color",
        ),
        (
            json!({"type": "point", "range": 2e6}),
            "].range: 2000000.0 is beyond cobble's limit (at most 1e6): 1000000.0 is used",
            "range",
        ),
        (
            json!({"type": "spot", "range": 2.0, "spot": {"outerConeAngle": 1.57}}),
            "].spot.outerConeAngle: 89.95438 is beyond cobble's limit (at most 89 degrees): \
             89.0 is used (1.57 radians in the file)",
            "outer",
        ),
        // A cone of 90° and an inner angle of 89.5°: both lowered, the
        // inner in proportion, so it stays below the outer.
        (
            json!({"type": "spot", "range": 2.0,
                   "spot": {"innerConeAngle": 89.5f32.to_radians(),
                            "outerConeAngle": std::f32::consts::FRAC_PI_2}}),
            "].spot.innerConeAngle: 89.5 is beyond cobble's limit (less than the outer angle \
             used, 89 degrees): 88.505554 is used",
            "inner",
        ),
    ];
    for (light, want, what) in cases {
        let (d, mut doc) = asset("gltf-fit");
        add_light(&mut doc, light.clone(), json!({}));
        let s = load_scene(&write(&d, &doc)).unwrap_or_else(|e| panic!("{light}: {e}"));
        let notes = s.notes.join("\n");
        assert!(notes.contains(want), "{want}:\n{notes}");
        let l = &s.lights[2];
        match what {
            // The brightest light, exposed to 1 at the scene's centre
            // (1e9 cd at the origin, 1e-2 from it at the least).
            "intensity" => assert!(l.intensity > 0.0 && l.intensity <= 1000.0, "{l:?}"),
            "color" => assert_eq!(l.color, Vec3::new(1.0, 1000.0, 0.0)),
            "range" => assert_eq!(l.range, 1e6),
            "outer" => assert_eq!(l.outer_deg, 89.0),
            _ => assert!(l.inner_deg < l.outer_deg && l.outer_deg == 89.0, "{l:?}"),
        }
        s.validate().unwrap();
    }
}

/// The same values in a glTF file and a scene file: a 90° spot, a zero
/// scale, an intensity of 2e9 candela (glTF's unit; a scene file with
/// `light_units = "photometric"`) and a near plane of 1e-5 load in both,
/// each with a note of the same text; invalid values
/// (a NaN intensity, a negative range, a 100° cone) are errors in both.
#[test]
fn both_formats_fit_and_refuse_alike() {
    let (d, mut doc) = asset("gltf-both");
    add_light(
        &mut doc,
        json!({"type": "spot", "intensity": 2e9, "range": 4.0,
               "spot": {"outerConeAngle": std::f32::consts::FRAC_PI_2}}),
        json!({"translation": [0.0, 2.0, 0.0]}),
    );
    doc["nodes"][1]["scale"] = json!([0.0, 0.0, 0.0]);
    // The node's scale animated from 0 (hidden) at t = 0 to 1 at t = 1:
    // keys of 0 load, as a zero rest scale does.
    let keys: Vec<u8> = [0.0f32, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    std::fs::write(d.join("scale0.bin"), &keys).unwrap();
    let push = |doc: &mut Value, key: &str, v: Value| {
        let a = doc[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    };
    let buffer = push(
        &mut doc,
        "buffers",
        json!({"uri": "scale0.bin", "byteLength": 32}),
    );
    let view = push(
        &mut doc,
        "bufferViews",
        json!({"buffer": buffer, "byteOffset": 0, "byteLength": 32}),
    );
    let input = push(
        &mut doc,
        "accessors",
        json!({"bufferView": view, "byteOffset": 0, "componentType": 5126, "count": 2,
               "type": "SCALAR", "min": [0.0], "max": [1.0]}),
    );
    let output = push(
        &mut doc,
        "accessors",
        json!({"bufferView": view, "byteOffset": 8, "componentType": 5126, "count": 2,
               "type": "VEC3"}),
    );
    let anim = &mut doc["animations"][0];
    let channel = anim["channels"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c["target"] == json!({"node": 1, "path": "scale"}))
        .unwrap();
    let sampler = anim["samplers"].as_array().unwrap().len();
    anim["samplers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
    anim["channels"][channel]["sampler"] = json!(sampler);
    doc["cameras"][0]["perspective"]["znear"] = json!(1e-5);
    let g = load_scene(&write(&d, &doc)).unwrap_or_else(|e| panic!("{e}"));
    g.validate().unwrap();
    let gnotes = g.notes.join("\n");
    let spot = "KHR_lights_punctual.lights[2]";
    let gltf_wants = [
        format!("{spot}.spot.outerConeAngle: 90.0 is beyond cobble's limit (at most 89 degrees): 89.0 is used"),
        format!("{spot}.intensity: 2000000000.0 is beyond cobble's limit (at most 1e9 (lux or candela)): 1000000000.0 is used"),
        "nodes[1].scale: [0.0, 0.0, 0.0] has a factor below 1e-6: used as given".into(),
        "cameras[0].perspective.znear: 1e-5 is beyond cobble's limit (at least 1e-4): 0.0001 is used".into(),
    ];
    for w in &gltf_wants {
        assert!(gnotes.contains(w.as_str()), "{w}:\n{gnotes}");
    }
    assert_eq!(g.lights[2].outer_deg, 89.0);
    assert!(g.lights[2].intensity > 0.0);
    assert_eq!(g.camera.near, 1e-4);
    let slab = g.objects.iter().find(|o| o.name == "Slab/0").unwrap();
    assert_eq!(slab.transform.x_axis.x, 0.0);
    assert!(slab.transform.is_finite());
    let later = slab.transform_at(0.5);
    assert!(later.is_finite() && later.x_axis.length() > 0.1, "{later}");

    // The scene file.
    let spot_toml = "[[lights]]\nkind = \"spot\"\nposition = [0.0, 2.0, 0.0]\n\
                     target = [0.0, 0.0, 0.0]\nrange = 4.0\nintensity = 2e9\nouter_angle = 90\n";
    let text = format!(
        "light_units = \"photometric\"\n{spot_toml}[camera]\nposition = [0.0, 1.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
         near = 1e-5\n[materials.m]\nheight = \"builtin:cobblestone\"\n[[objects]]\n\
         mesh = \"plane\"\nmaterial = \"m\"\nscale = 0\n"
    );
    let t = parse(&text);
    t.validate().unwrap();
    let tnotes = t.notes.join("\n");
    for (field, w) in [
        ("lights[0].outer_angle", &gltf_wants[0]),
        ("lights[0].intensity", &gltf_wants[1]),
        ("objects[0].scale", &gltf_wants[2]),
        ("camera.near", &gltf_wants[3]),
    ] {
        // The same text after the field's name.
        let (_, text) = w.split_once(": ").unwrap();
        let want = format!("`{field}`: {text}");
        assert!(tnotes.contains(&want), "{want}:\n{tnotes}");
    }
    assert_eq!(t.lights[0].outer_deg, 89.0);
    // The one light sets the exposure: 1e9 cd at 2 from the plane's
    // centre would bring relative 1 there at EV100 26, beyond the range's
    // top, 24, where it is taken.
    use cobble_scene::photometric;
    let ev = ((1e9f64 / 4.0) / (std::f64::consts::PI * 1.2)).log2() as f32;
    assert!(ev > photometric::EV100[1]);
    let want = 1e9 * photometric::scale(photometric::EV100[1]);
    let got = t.lights[0].intensity;
    assert!((got / want - 1.0).abs() < 1e-4, "{got} vs {want}");
    assert_eq!(t.camera.near, 1e-4);
    assert_eq!(t.objects[0].transform, Mat4::from_scale(Vec3::ZERO));

    // Invalid values: errors in both, with the same message.
    let gltf_error = |light: Value| {
        let (d, mut doc) = asset("gltf-both-bad");
        add_light(&mut doc, light, json!({}));
        load_scene(&write(&d, &doc))
            .expect_err("invalid")
            .to_string()
    };
    let pairs = [
        (
            gltf_error(json!({"type": "spot", "range": -1.0, "spot": {}})),
            ("range = 4.0", "range = -1", "lights[0].range"),
            "must be finite and greater than 0, got -1.0",
        ),
        (
            gltf_error(json!({"type": "spot", "range": 1.0,
                              "spot": {"outerConeAngle": 100f32.to_radians()}})),
            (
                "outer_angle = 90",
                "outer_angle = 100",
                "lights[0].outer_angle",
            ),
            "must be in (0, 90] degrees, got 100.0",
        ),
    ];
    for (g, (from, to, field), want) in pairs {
        assert!(g.contains(want), "{want}: {g}");
        fails(&scene(&spot_toml.replacen(from, to, 1)), field, &[want]);
    }
    // JSON has no NaN: a glTF file writing one is not JSON, an error; in
    // a scene file, the intensity's rule refuses it.
    let (d, mut doc) = asset("gltf-nan");
    add_light(
        &mut doc,
        json!({"type": "point", "range": 1.0, "intensity": 12345.0}),
        json!({}),
    );
    let path = write(&d, &doc);
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("12345.0", "NaN");
    std::fs::write(&path, text).unwrap();
    let e = load_scene(&path).expect_err("NaN");
    assert_eq!(e.kind(), cobble_scene::ErrorKind::Input, "{e}");
    fails(
        &scene(&spot_toml.replacen("intensity = 2e9", "intensity = nan", 1)),
        "lights[0].intensity",
        &["must be finite and at least 0, got NaN"],
    );
}

/// Relative intensity per lux (candela at unit distance) at `ev100`, by
/// the formula of docs/lighting.md ("Photometric units"), in f64.
fn per_lux(ev100: f64) -> f64 {
    1.0 / (std::f64::consts::PI * 1.2 * 2f64.powf(ev100))
}

/// `light_units = "photometric"`: lux and candela become relative
/// intensities at the given EV100 by the documented formula, and without
/// one at the EV100 where the brightest light brings 1 at the objects'
/// centre, whatever the absolute level (every intensity × 10 gives the
/// same scene).
#[test]
fn photometric_scene_files_expose_lux_and_candela() {
    let lights = |sun: f64, lamp: f64, ev: &str| {
        format!(
            "light_units = \"photometric\"\n{ev}\n[[lights]]\ndirection = [0, 1, 0]\nintensity = {sun}\n\
             [[lights]]\nkind = \"point\"\nposition = [0.0, 2.0, 0.0]\nrange = 10.0\nintensity = {lamp}\n"
        )
    };
    let s = parse(&scene(&lights(100_000.0, 800.0, "ev100 = 15")));
    for (l, phys) in s.lights.iter().zip([100_000.0, 800.0]) {
        let want = phys * per_lux(15.0);
        assert!(
            (f64::from(l.intensity) / want - 1.0).abs() < 1e-6,
            "{} vs {want}",
            l.intensity
        );
    }
    // Sunlight at EV100 15 is a little under the knee: 0.81.
    assert!((s.lights[0].intensity - 0.8095).abs() < 1e-3);
    let auto = parse(&scene(&lights(100_000.0, 800.0, "")));
    // The sun (100 000 lux) outshines the lamp (800 cd at 2: 200 lux).
    assert!(
        (auto.lights[0].intensity - 1.0).abs() < 1e-5,
        "{:?}",
        auto.lights
    );
    let ratio = auto.lights[1].intensity / auto.lights[0].intensity;
    assert!((ratio - 800.0 / 100_000.0).abs() < 1e-7, "{ratio}");
    assert!(
        auto.notes.iter().any(|n| n.contains("`ev100`: none given")),
        "{:?}",
        auto.notes
    );
    let brighter = parse(&scene(&lights(1_000_000.0, 8000.0, "")));
    for (a, b) in auto.lights.iter().zip(&brighter.lights) {
        assert!((a.intensity / b.intensity - 1.0).abs() < 1e-5);
    }
    // Relative units (the default) take intensities as they are.
    let rel = parse(&scene(
        "[[lights]]\ndirection = [0, 1, 0]\nintensity = 0.5\n",
    ));
    assert_eq!(rel.lights[0].intensity, 0.5);
}

/// A glTF file's lights are photometric: a 100 000 lux sun added to the
/// asset becomes the brightest light and brings relative 1, the others
/// keep their ratios to it.
#[test]
fn gltf_lux_and_candela_are_exposed_by_the_brightest_light() {
    let (d, mut doc) = asset("gltf-lux");
    let sun = add_light(
        &mut doc,
        json!({"type": "directional", "intensity": 100000.0}),
        json!({}),
    );
    let s = load_scene(&write(&d, &doc)).unwrap();
    assert!(
        (s.lights[sun].intensity - 1.0).abs() < 1e-5,
        "{:?}",
        s.lights
    );
    // The asset's own sun is 1.1 lux.
    let ratio = s.lights[0].intensity / s.lights[sun].intensity;
    assert!((ratio - 1.1 / 100_000.0).abs() < 1e-9, "{ratio}");
    let notes = s.notes.join("\n");
    assert!(
        notes.contains(&format!(
            "exposed at EV100 {:.2}",
            (100_000.0 / (std::f64::consts::PI * 1.2)).log2()
        )),
        "{notes}"
    );
    s.validate().unwrap();
}

/// `light_units` names one of two units; `ev100` is for photometric
/// lights only and lies in [-10, 24].
#[test]
fn light_units_and_ev100_are_checked() {
    fails(
        &scene("light_units = \"lumens\"\n"),
        "light_units",
        &["\"relative\", \"photometric\"", "lumens"],
    );
    fails(
        &scene("ev100 = 12\n"),
        "ev100",
        &["light_units = \"photometric\""],
    );
    fails(
        &scene("light_units = \"photometric\"\nev100 = 40\n"),
        "ev100",
        &["must be in [-10, 24]", "40"],
    );
}

/// `addressing`: one mode for both axes or `[u, v]`, each `repeat`,
/// `clamp` or `mirror`; another name is an error listing them, and a
/// dynamic height field takes only `repeat` or `clamp` on both axes.
#[test]
fn addressing_is_read_per_axis() {
    use cobble_scene::{Addressing, Wrap};
    let with = |a: &str| {
        format!(
            "[camera]\nposition = [0.0, 1.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [materials.m]\nheight = \"builtin:cobblestone\"\naddressing = {a}\n\
             [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n"
        )
    };
    let s = parse(&with("[\"mirror\", \"clamp\"]"));
    assert_eq!(
        s.materials[0].params.addressing,
        Addressing {
            u: Wrap::Mirror,
            v: Wrap::Clamp
        }
    );
    let s = parse(&with("\"mirror\""));
    assert_eq!(
        s.materials[0].params.addressing,
        Addressing::both(Wrap::Mirror)
    );
    fails(
        &with("\"mirrored\""),
        "materials.m.addressing",
        &["\"repeat\", \"clamp\", \"mirror\"", "mirrored"],
    );
    let dynamic = with("\"mirror\"").replace(
        "[[objects]]",
        "[materials.m.dynamic]\nsize = 64\n[[materials.m.dynamic.waves]]\namplitude = 0.1\n\
         wavelength = 0.5\ndirection = [1, 0]\nspeed = 1\n[[objects]]",
    );
    fails(&dynamic, "materials.m.addressing", &["repeat` or `clamp"]);
}
