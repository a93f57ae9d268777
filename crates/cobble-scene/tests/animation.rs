//! Animated scene files (docs/animation.md, "Tracks"): object, camera and
//! light tracks parse to what the file says; still scenes are unchanged;
//! every bad track is an error naming the scene file and the field; a
//! returned scene stays within the limits at any time (the property the
//! fuzz test below checks over mutated animated scenes); the TRS product
//! keeps normals perpendicular to tangents under the normal matrix; the
//! animated data scenes load and do what their comments say.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use cobble_scene::anim::{Interpolation, Looping};
use cobble_scene::limits::MAX_COORD;
use cobble_scene::{load_scene, parse_scene, Scene, SceneError};
use glam::{EulerRot, Mat3, Quat, Vec3, Vec4Swizzles};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestRunner};

/// An animated scene using every kind of track; the cases below edit it.
const BASE: &str = r#"
[camera]
position = [0.0, 1.0, 3.0]
target = [0.0, 0.0, 0.0]
[camera.path.position]
times = [0.0, 2.0]
values = [[0.0, 1.0, 3.0], [1.0, 1.5, 3.0]]
interpolation = "cubic"
[camera.path.target]
times = [0.0, 1.0, 2.0]
values = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.2, 0.0]]
loop = "pingpong"
[[lights]]
direction = [0.0, 1.0, 0.2]
[lights.motion.direction]
times = [0.0, 1.0]
values = [[0.0, 2.0, 0.4], [1.0, 1.0, 0.0]]
loop = "repeat"
[materials.m]
height = "builtin:cobblestone"
[[objects]]
mesh = "plane"
material = "m"
[[objects]]
mesh = "torus"
material = "m"
translate = [1.0, 0.5, 0.0]
rotate = [10.0, 20.0, 30.0]
scale = [0.5, 0.25, 0.75]
[objects.animation.translation]
times = [0.0, 1.0, 2.5]
values = [[1.0, 0.5, 0.0], [0.0, 0.2, 0.0], [-1.0, 0.5, 0.0]]
interpolation = "cubic"
loop = "repeat"
[objects.animation.rotation]
times = [0.0, 1.0, 2.0, 4.0]
euler_deg = [[0.0, 0.0, 0.0], [0.0, 90.0, 0.0], [0.0, 180.0, 0.0], [0.0, 270.0, 0.0]]
loop = "pingpong"
[objects.animation.scale]
times = [0.0, 3.0]
values = [[0.5, 0.25, 0.75], [0.25, 0.5, 1.0]]
interpolation = "step"
"#;

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("animation.toml")
}

fn parse(text: &str) -> Scene {
    parse_scene(&scene_path(), text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// `BASE` with `from` (which must occur) replaced by `to`.
fn replace(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

/// Parses `text`, expecting an error that names the scene file, the field
/// (in backticks) and contains `needle`.
fn expect_error(text: &str, field: &str, needle: &str) {
    let path = scene_path();
    let e = match parse_scene(&path, text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(
        msg.starts_with(&path.display().to_string()),
        "does not name the scene file: {msg}"
    );
    assert!(
        msg.contains(&format!("`{field}`")),
        "does not name `{field}`: {msg}"
    );
    assert!(msg.contains(needle), "missing `{needle}` in: {msg}");
    assert!(
        matches!(e, SceneError::Field { .. }),
        "not a field error: {msg}"
    );
}

/// The rotation angle between two unit quaternions (accurate for small
/// angles too, unlike the arccosine of their dot product).
fn angle(a: Quat, b: Quat) -> f32 {
    let r = a.inverse() * b;
    2.0 * r.xyz().length().atan2(r.w.abs())
}

fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).length() <= 1e-5 * (1.0 + a.length().max(b.length()))
}

#[test]
fn tracks_parse_to_what_the_file_says() {
    let s = parse(BASE);
    assert!(s.is_animated());
    assert_eq!(s.duration(), 4.0);

    let torus = &s.objects[1];
    let m = torus.motion.as_ref().expect("the torus moves");
    assert_eq!(m.nodes.len(), 1);
    let n = &m.nodes[0];
    assert_eq!(n.rest.translation, Vec3::new(1.0, 0.5, 0.0));
    assert_eq!(n.rest.scale, Vec3::new(0.5, 0.25, 0.75));
    let t = n.translation.as_ref().unwrap();
    assert_eq!(t.times(), [0.0, 1.0, 2.5]);
    assert_eq!(t.values()[1], Vec3::new(0.0, 0.2, 0.0));
    assert_eq!(t.interpolation(), Interpolation::Cubic);
    assert_eq!(t.looping(), Looping::Repeat);
    let r = n.rotation.as_ref().unwrap();
    assert_eq!(r.interpolation(), Interpolation::Linear, "the default");
    assert_eq!(r.looping(), Looping::PingPong);
    assert!(angle(r.sample(1.0), Quat::from_rotation_y(90f32.to_radians())) < 1e-5);
    let k = n.scale.as_ref().unwrap();
    assert_eq!(k.interpolation(), Interpolation::Step);
    assert_eq!(k.looping(), Looping::Clamp, "the default");
    assert_eq!(k.sample(2.9), Vec3::new(0.5, 0.25, 0.75));
    assert_eq!(k.sample(3.0), Vec3::new(0.25, 0.5, 1.0));

    // The still transform is the pose at time 0.
    assert_eq!(torus.transform, torus.transform_at(0.0));
    assert_eq!(torus.transform, m.transform_at(0.0));
    // Between keys the tracks move it; the plane has no motion.
    assert_ne!(torus.transform_at(0.5), torus.transform);
    assert!(s.objects[0].motion.is_none());
    assert_eq!(s.objects[0].transform_at(1.0), s.objects[0].transform);

    let path = s.camera_path.as_ref().unwrap();
    assert_eq!(path.position.as_ref().unwrap().times(), [0.0, 2.0]);
    assert_eq!(s.camera_at(2.0).position, Vec3::new(1.0, 1.5, 3.0));
    assert_eq!(s.camera_at(1.0).target, Vec3::new(0.5, 0.0, 0.0));
    // Ping-pong: the target comes back by the same way.
    assert!(near(s.camera_at(3.0).target, Vec3::new(0.5, 0.0, 0.0)));
    assert_eq!(s.camera_at(0.0).position, s.camera.position);

    let light = &s.lights[0];
    let d = light.direction_track.as_ref().unwrap();
    // Keys are stored normalised.
    assert!(near(d.values()[0], Vec3::new(0.0, 2.0, 0.4).normalize()));
    let at = s.lights_at(0.5)[0].direction;
    assert!((at.length() - 1.0).abs() < 1e-6);
    let halfway =
        (Vec3::new(0.0, 2.0, 0.4).normalize() + Vec3::new(1.0, 1.0, 0.0).normalize()) / 2.0;
    assert!(near(at, halfway.normalize()), "{at}");
    assert!(near(s.lights_at(1.5)[0].direction, at), "repeat");
    assert!(s.lights_at(0.5)[0].direction_track.is_none());
}

#[test]
fn quaternion_keys_are_x_y_z_w() {
    let text = replace(
        "euler_deg = [[0.0, 0.0, 0.0], [0.0, 90.0, 0.0], [0.0, 180.0, 0.0], [0.0, 270.0, 0.0]]",
        // 90° about y, not normalised; and 180° about z.
        "quat = [[0, 0, 0, 1], [0, 2, 0, 2], [0, 0, 1, 0], [0, 0, -1, 0]]",
    );
    let s = parse(&text);
    let r = s.objects[1].motion.as_ref().unwrap().nodes[0]
        .rotation
        .clone()
        .unwrap();
    assert!(angle(r.sample(1.0), Quat::from_rotation_y(90f32.to_radians())) < 1e-5);
    assert!(angle(r.sample(2.0), Quat::from_rotation_z(180f32.to_radians())) < 1e-5);
    // [0, 0, -1, 0] is the same rotation: nothing turns after t = 2.
    assert!(angle(r.sample(3.0), r.sample(2.0)) < 1e-5);
}

/// `euler_deg` keys use the convention of `rotate`: X, then Y, then Z
/// about the fixed axes.
#[test]
fn euler_keys_use_the_rotate_convention() {
    let still = "[camera]\nposition = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\
                 [materials.m]\nheight = \"builtin:cobblestone\"\n\
                 [[objects]]\nmesh = \"cube\"\nmaterial = \"m\"\n\
                 rotate = [30.0, 45.0, 60.0]\nscale = [1.0, 2.0, 0.5]\n";
    let animated = format!(
        "{still}[objects.animation.rotation]\ntimes = [0.0, 1.0]\n\
         euler_deg = [[0.0, 0.0, 0.0], [30.0, 45.0, 60.0]]\n"
    );
    let a = parse(still);
    let b = parse(&animated);
    assert_eq!(a.objects[0].transform, b.objects[0].transform_at(1.0));
    let q = Quat::from_rotation_z(60f32.to_radians())
        * Quat::from_rotation_y(45f32.to_radians())
        * Quat::from_rotation_x(30f32.to_radians());
    let r = b.objects[0].motion.as_ref().unwrap().nodes[0]
        .rotation
        .as_ref()
        .unwrap()
        .sample(1.0);
    assert!(angle(r, q) < 1e-5);
    let (z, y, x) = r.to_euler(EulerRot::ZYX);
    assert!(near(
        Vec3::new(x, y, z),
        Vec3::new(30.0, 45.0, 60.0) * (std::f32::consts::PI / 180.0)
    ));
    // At t = 0 the track's first key (no rotation) overrides `rotate`.
    let s = b.objects[0].transform_at(0.0);
    assert!(near(s.transform_vector3(Vec3::Y), Vec3::new(0.0, 2.0, 0.0)));
}

/// Objects without tracks, and tracks that repeat the rest pose, give the
/// still transform bit for bit; the data scenes without tracks are still.
#[test]
fn still_scenes_are_unchanged() {
    let still = BASE
        .split("[objects.animation.translation]")
        .next()
        .unwrap();
    let still = still
        .split("[camera.path.position]")
        .next()
        .unwrap()
        .to_string()
        + &still[still.find("[[lights]]").unwrap()..];
    let still = still.replace(
        "[lights.motion.direction]\ntimes = [0.0, 1.0]\nvalues = [[0.0, 2.0, 0.4], [1.0, 1.0, 0.0]]\nloop = \"repeat\"\n",
        "",
    );
    let a = parse(&still);
    assert!(!a.is_animated(), "{still}");
    assert_eq!(a.duration(), 0.0);
    let one_key = format!(
        "{still}[objects.animation.translation]\ntimes = [0.0]\nvalues = [[1.0, 0.5, 0.0]]\n\
         [objects.animation.rotation]\ntimes = [0.5]\neuler_deg = [[10.0, 20.0, 30.0]]\n\
         [objects.animation.scale]\ntimes = [1.0]\nvalues = [[0.5, 0.25, 0.75]]\n"
    );
    let b = parse(&one_key);
    assert_eq!(a.objects[1].transform, b.objects[1].transform);
    for t in [0.0, 0.7, 5.0, f32::NAN] {
        assert_eq!(b.objects[1].transform_at(t), a.objects[1].transform);
    }
    assert_eq!(a.camera_at(1.0), a.camera);
    assert_eq!(a.lights_at(1.0)[0].direction, a.lights[0].direction);
    // An empty animation table is no motion.
    let empty = format!("{still}animation = {{}}\n");
    assert!(parse(&empty).objects[1].motion.is_none());

    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes");
    for name in ["sidewalk", "closeup", "mirrored", "obj-mesh"] {
        let s = load_scene(&dir.join(format!("{name}.toml"))).unwrap();
        assert!(!s.is_animated(), "{name}");
        for o in &s.objects {
            assert_eq!(o.transform_at(2.0), o.transform, "{name}");
        }
    }
}

/// Every bad track is an error naming the scene file and the field.
#[test]
fn bad_tracks_name_the_field() {
    let o = "objects[1].animation";
    let tt = "times = [0.0, 1.0, 2.5]";
    let tv = "values = [[1.0, 0.5, 0.0], [0.0, 0.2, 0.0], [-1.0, 0.5, 0.0]]";
    let euler =
        "euler_deg = [[0.0, 0.0, 0.0], [0.0, 90.0, 0.0], [0.0, 180.0, 0.0], [0.0, 270.0, 0.0]]";
    let sv = "values = [[0.5, 0.25, 0.75], [0.25, 0.5, 1.0]]";
    let lv = "values = [[0.0, 2.0, 0.4], [1.0, 1.0, 0.0]]";
    let cases: Vec<(String, String, &str)> = vec![
        // Times.
        (
            replace(tt, "times = [0.0, 1.0, 1.0]"),
            format!("{o}.translation.times[2]"),
            "increase strictly",
        ),
        (
            replace(tt, "times = [0.0, 2.0, 1.0]"),
            format!("{o}.translation.times[2]"),
            "not after",
        ),
        (
            replace(tt, "times = [0.0, nan, 2.5]"),
            format!("{o}.translation.times[1]"),
            "not finite",
        ),
        (
            replace(tt, "times = [0.0, 1.0, inf]"),
            format!("{o}.translation.times[2]"),
            "not finite",
        ),
        (
            replace(tt, "times = [0.0, 1.0, 1e39]"),
            format!("{o}.translation.times[2]"),
            "time 1e39 is too large",
        ),
        (
            replace(tt, "times = [-1.0, 1.0, 2.5]"),
            format!("{o}.translation.times[0]"),
            "non-negative",
        ),
        (
            replace(tt, "times = []").replacen(tv, "values = []", 1),
            format!("{o}.translation.times"),
            "at least one key",
        ),
        (
            replace(tt, "times = [0.0, 1.0]"),
            format!("{o}.translation.values"),
            "2 key times but 3 values",
        ),
        (
            replace(tt, "times = [0.0, 1.0, 2.0, 3.0]"),
            format!("{o}.translation.values"),
            "4 key times but 3 values",
        ),
        // Values.
        (
            replace(tv, "values = [[1.0, 0.5, 0.0], [0.0, nan, 0.0], [-1.0, 0.5, 0.0]]"),
            format!("{o}.translation.values[1]"),
            "element 1 is not finite",
        ),
        (
            replace(tv, "values = [[1.0, 0.5, 0.0], [0.0, 0.2, -inf], [-1.0, 0.5, 0.0]]"),
            format!("{o}.translation.values[1]"),
            "element 2 is not finite",
        ),
        (
            replace(tv, "values = [[1.0, 0.5, 0.0], [0.0, 0.2], [-1.0, 0.5, 0.0]]"),
            format!("{o}.translation.values[1]"),
            "expected 3 numbers, got 2",
        ),
        (
            replace(tv, "values = [[1.0, 0.5, 0.0], [0.0, 2e6, 0.0], [-1.0, 0.5, 0.0]]"),
            format!("{o}.translation.values[1]"),
            "within ±1e6",
        ),
        // Cubic overshoot beyond the limit between keys in range.
        (
            replace(
                tv,
                "values = [[0.0, 0.5, 0.0], [9.9e5, 0.2, 0.0], [9.9e5, 0.5, 0.0]]",
            ),
            format!("{o}.translation.values[2]"),
            "cubic interpolation between keys 1 and 2",
        ),
        // Keys in range, the mesh not.
        (
            replace(
                &format!("{tv}\ninterpolation = \"cubic\""),
                "values = [[1.0, 0.5, 0.0], [0.0, 0.2, 0.0], [-999999.5, 0.5, 0.0]]",
            ),
            o.to_string(),
            "outside ±1e6",
        ),
        // Names.
        (
            replace("interpolation = \"cubic\"\nloop = \"repeat\"", "interpolation = \"smooth\"\nloop = \"repeat\""),
            format!("{o}.translation.interpolation"),
            "must be one of \"step\", \"linear\", \"cubic\", got `smooth`",
        ),
        (
            replace("loop = \"pingpong\"\n[objects", "loop = \"bounce\"\n[objects"),
            format!("{o}.rotation.loop"),
            "must be one of \"clamp\", \"repeat\", \"pingpong\", got `bounce`",
        ),
        (
            replace("loop = \"repeat\"\n[objects", "loop = 1\n[objects"),
            format!("{o}.translation.loop"),
            "invalid type",
        ),
        (
            replace(tt, "ease = 1.0"),
            format!("{o}.translation.ease"),
            "unknown field `ease`",
        ),
        (
            replace(tt, ""),
            format!("{o}.translation"),
            "missing field `times`",
        ),
        // Rotation keys.
        (
            replace(
                euler,
                &format!("{euler}\nquat = [[0, 0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 1]]"),
            ),
            format!("{o}.rotation"),
            "both `euler_deg` and `quat`",
        ),
        (
            replace(euler, ""),
            format!("{o}.rotation"),
            "`euler_deg = [[x, y, z], ..]`",
        ),
        (
            replace(euler, "quat = [[0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 1]]"),
            format!("{o}.rotation.quat[1]"),
            "must not be zero",
        ),
        (
            replace(euler, "quat = [[0, 0, 0, 1], [0, 0, 1e-30, 0], [0, 0, 0, 1], [0, 0, 0, 1]]"),
            format!("{o}.rotation.quat[1]"),
            "must not be zero",
        ),
        (
            replace(euler, "quat = [[0, 0, 0, 1], [0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 1]]"),
            format!("{o}.rotation.quat[1]"),
            "expected 4 numbers, got 3",
        ),
        (
            replace(euler, "quat = [[0, 0, 0, 1], [0, 0, 0, 1], [0, nan, 0, 1], [0, 0, 0, 1]]"),
            format!("{o}.rotation.quat[2]"),
            "not finite",
        ),
        (
            replace(euler, "euler_deg = [[0.0, 0.0, 0.0], [0.0, 90.0, 0.0], [0.0, 1e7, 0.0], [0.0, 270.0, 0.0]]"),
            format!("{o}.rotation.euler_deg[2]"),
            "within ±1e6",
        ),
        (
            replace(euler, "euler_deg = [[0.0, 0.0, 0.0], [0.0, 90.0, 0.0], [0.0, 180.0, 0.0]]"),
            format!("{o}.rotation.euler_deg"),
            "4 key times but 3 values",
        ),
        // Scale keys.
        (
            replace(sv, "values = [[0.5, 0.25, 0.75], [0.25, 0.5, 2e6]]"),
            format!("{o}.scale.values[1]"),
            "|s| at most 1e6",
        ),
        (
            replace(sv, "values = [[0.5, 0.25, 0.75], [0.25, nan, 1.0]]"),
            format!("{o}.scale.values[1]"),
            "not finite",
        ),
        // In range at the keys, but the cubic overshoots past 1e6.
        (
            replace(
                "times = [0.0, 3.0]\nvalues = [[0.5, 0.25, 0.75], [0.25, 0.5, 1.0]]\ninterpolation = \"step\"",
                "times = [0.0, 1.0, 2.0]\nvalues = [[1.0, 1.0, 1.0], [1.0, 9.5e5, 1.0], [1.0, 9.5e5, 1.0]]\ninterpolation = \"cubic\"",
            ),
            format!("{o}.scale.values[2]"),
            "axis y",
        ),
        // Camera path.
        (
            replace(
                "values = [[0.0, 1.0, 3.0], [1.0, 1.5, 3.0]]",
                "values = [[0.0, 1.0, 3.0], [0.0, 0.2, 0.0]]",
            ),
            "camera.path.position.values[1]".into(),
            "at t = 2 s (key 1) the target is at the position",
        ),
        (
            replace(
                "values = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.2, 0.0]]",
                "values = [[0.0, -4.0, 3.0], [0.5, 0.0, 0.0], [0.0, 0.2, 0.0]]",
            ),
            "camera.path.position.values[0]".into(),
            "parallel to camera.up",
        ),
        (
            replace(
                "values = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.2, 0.0]]",
                "values = [[0.0, 0.0, 0.0], [0.5, 0.0, 1e7], [0.0, 0.2, 0.0]]",
            ),
            "camera.path.target.values[1]".into(),
            "within ±1e6",
        ),
        (
            replace("loop = \"pingpong\"\n[[lights]]", "loop = \"boomerang\"\n[[lights]]"),
            "camera.path.target.loop".into(),
            "got `boomerang`",
        ),
        (
            replace("[camera.path.target]", "[camera.path.look]"),
            "camera.path.look".into(),
            "unknown field `look`",
        ),
        // Light motion.
        (
            replace(lv, "values = [[0.0, 2.0, 0.4], [0.0, 0.0, 0.0]]"),
            "lights[0].motion.direction.values[1]".into(),
            "must not be zero",
        ),
        (
            replace(lv, "values = [[0.0, 2.0, 0.4], [0.0, -1.0, -0.2]]"),
            "lights[0].motion.direction.values[1]".into(),
            "opposite directions",
        ),
        (
            replace("times = [0.0, 1.0]\nvalues = [[0.0, 2.0", "times = [1.0, 0.5]\nvalues = [[0.0, 2.0"),
            "lights[0].motion.direction.times[1]".into(),
            "increase strictly",
        ),
        (
            replace("[lights.motion.direction]", "[lights.motion.colour]"),
            "lights[0].motion.colour".into(),
            "unknown field `colour`",
        ),
    ];
    for (text, field, needle) in &cases {
        expect_error(text, field, needle);
    }
    // Stepped scales may flip sign; stepped light keys may be opposite.
    parse(&replace(
        sv,
        "values = [[0.5, 0.25, 0.75], [0.25, -0.5, 1.0]]",
    ));
    parse(
        &replace(
            "loop = \"repeat\"\n[materials",
            "interpolation = \"step\"\nloop = \"repeat\"\n[materials",
        )
        .replace(lv, "values = [[0.0, 2.0, 0.4], [0.0, -1.0, -0.2]]"),
    );
}

/// The error's line is the field's line in the text.
#[test]
fn track_errors_give_the_line() {
    let text = replace("times = [0.0, 1.0, 2.5]", "times = [0.0, 1.0, 1.0]");
    let line = 1 + text[..text.find("times = [0.0, 1.0, 1.0]").unwrap()]
        .matches('\n')
        .count();
    let e = parse_scene(&scene_path(), &text).unwrap_err().to_string();
    assert!(e.contains(&format!("line {line}:")), "{e}");
}

/// The model matrix of a rotating, non-uniformly scaled object: its
/// normal matrix (inverse-transpose) keeps every normal perpendicular to
/// the transformed tangents, which the matrix itself would not.
#[test]
fn normal_matrix_keeps_normals_perpendicular() {
    let s = parse(BASE);
    let torus = &s.objects[1];
    let mut worst_naive = 0.0f32;
    for i in 0..40 {
        let t = i as f32 * 0.1;
        let m = torus.transform_at(t);
        let m3 = Mat3::from_mat4(m);
        let normal_matrix = m3.inverse().transpose();
        assert!(m3.determinant().abs() > 1e-6, "singular at {t}");
        for v in &torus.mesh.vertices {
            let n = Vec3::from(v.normal);
            let tangent = glam::Vec4::from(v.tangent).xyz();
            let bitangent = n.cross(tangent) * v.tangent[3];
            for edge in [tangent, bitangent] {
                let e = m3 * edge;
                let nn = normal_matrix * n;
                let cos = nn.dot(e) / (nn.length() * e.length());
                assert!(cos.abs() < 1e-4, "t = {t}: cos {cos}");
                let naive = m3 * n;
                worst_naive = worst_naive.max((naive.dot(e) / (naive.length() * e.length())).abs());
            }
        }
    }
    assert!(
        worst_naive > 0.1,
        "the scale is non-uniform: the plain matrix bends normals ({worst_naive})"
    );
}

/// Every time a check samples a scene at: 0, the key times and midpoints
/// of every track, points through two periods, and times beyond.
fn times(s: &Scene) -> Vec<f32> {
    let mut t = vec![0.0, f32::NAN, f32::INFINITY, -1.0, 1e9];
    let mut keys = Vec::new();
    for o in &s.objects {
        for n in o.motion.iter().flat_map(|m| &m.nodes) {
            keys.extend(n.translation.iter().flat_map(|k| k.times()));
            keys.extend(n.rotation.iter().flat_map(|k| k.times()));
            keys.extend(n.scale.iter().flat_map(|k| k.times()));
        }
    }
    if let Some(p) = &s.camera_path {
        keys.extend(p.position.iter().flat_map(|k| k.times()));
        keys.extend(p.target.iter().flat_map(|k| k.times()));
    }
    for l in &s.lights {
        keys.extend(l.direction_track.iter().flat_map(|k| k.times()));
    }
    keys.sort_by(f32::total_cmp);
    keys.truncate(64);
    for w in keys.windows(2) {
        t.push((w[0] + w[1]) / 2.0);
    }
    t.extend(keys);
    let d = s.duration();
    t.extend((0..=16).map(|i| d * i as f32 / 8.0));
    t
}

/// What a returned scene promises at any time: finite model matrices
/// (singular where a scale is 0: the object flat or invisible) placing
/// every vertex within ±MAX_COORD, a usable camera and unit light
/// directions.
fn check_at_all_times(s: &Scene) -> Result<(), String> {
    for t in times(s) {
        for (i, o) in s.objects.iter().enumerate() {
            let m = o.transform_at(t);
            if !m.is_finite() {
                return Err(format!("object {i} at {t}: {m}"));
            }
            for v in &o.mesh.vertices {
                let p = m.transform_point3(Vec3::from(v.position));
                if !p.is_finite() || p.abs().max_element() > MAX_COORD * (1.0 + 1e-6) {
                    return Err(format!("object {i} at {t}: vertex at {p}"));
                }
            }
        }
        let c = s.camera_at(t);
        let vp = c.view_proj(16.0 / 9.0);
        let far = |v: Vec3| !v.is_finite() || v.abs().max_element() > MAX_COORD;
        if !vp.is_finite() || far(c.position) || far(c.target) {
            return Err(format!("camera at {t}: {c:?}"));
        }
        for l in s.lights_at(t) {
            if !l.direction.is_finite() || (l.direction.length() - 1.0).abs() > 1e-5 {
                return Err(format!("light at {t}: {:?}", l.direction));
            }
        }
    }
    Ok(())
}

#[test]
fn base_scene_is_within_limits_at_all_times() {
    check_at_all_times(&parse(BASE)).unwrap();
}

fn data(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/scenes")
        .join(name);
    load_scene(&p).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn animated_sidewalk_loads_and_loops() {
    let s = data("animated-sidewalk.toml");
    assert!(s.is_animated());
    assert_eq!(s.duration(), 4.0);
    assert!(s.camera_path.is_none(), "the camera is still");
    let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["sidewalk", "sphere", "block", "torus"]);
    assert!(s.objects[0].motion.is_none());
    assert!(s.objects[1..].iter().all(|o| o.motion.is_some()));
    assert!(s.lights[0].direction_track.is_some());
    check_at_all_times(&s).unwrap();

    // The loop closes: every pose, and the light, at 4 s is the one at 0.
    for o in &s.objects {
        let (a, b) = (o.transform_at(0.0), o.transform_at(4.0));
        assert!(a.abs_diff_eq(b, 1e-4), "{}: {a} vs {b}", o.name);
    }
    let (a, b) = (s.lights_at(0.0)[0].direction, s.lights_at(4.0)[0].direction);
    assert!(near(a, b));

    // The sphere rolls without slipping: its turn about -z is the
    // distance it moved over its radius.
    let sphere = &s.objects[1];
    let x0 = sphere.transform_at(0.0).w_axis.x;
    for i in 0..=40 {
        let t = i as f32 * 0.05;
        let m = sphere.transform_at(t);
        let moved = m.w_axis.x - x0;
        let (_, rotation, _) = m.to_scale_rotation_translation();
        let want = Quat::from_rotation_z(-moved / 0.55);
        assert!(
            angle(rotation, want) < 0.01,
            "t = {t}: turned {rotation:?}, moved {moved}"
        );
    }
    // It stays at its height; the block sinks and rises.
    let block = &s.objects[2];
    let y = |t: f32| block.transform_at(t).w_axis.y;
    assert_eq!((y(0.0), y(2.0), y(4.0)), (0.25, 0.0, 0.25));
    assert!((y(1.0) - 0.125).abs() < 1e-6);
}

#[test]
fn animated_flyover_loads_and_moves_the_camera() {
    let s = data("animated-flyover.toml");
    assert!(s.is_animated());
    assert_eq!(s.duration(), 6.0);
    let path = s.camera_path.as_ref().unwrap();
    assert_eq!(
        path.position.as_ref().unwrap().interpolation(),
        Interpolation::Cubic
    );
    check_at_all_times(&s).unwrap();
    let (a, b) = (s.camera_at(0.0), s.camera_at(6.0));
    assert_eq!(a.position, Vec3::new(-2.5, 1.4, 3.0));
    assert_eq!(b.position, Vec3::new(2.5, 1.4, 3.0));
    // Ping-pong: back where it started after 12 s.
    assert!(near(s.camera_at(12.0).position, a.position));
    assert!(near(s.camera_at(9.0).position, s.camera_at(3.0).position));
}

/// The example of docs/animation.md loads (with the material it names).
#[test]
fn the_documented_example_loads() {
    let doc = include_str!("../../../docs/animation.md");
    let start = doc.find("```toml\n").expect("an example") + "```toml\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let text = format!(
        "{}[materials.ball]\nheight = \"builtin:cobblestone\"\n",
        &doc[start..end]
    );
    let s = parse(&text);
    let m = s.objects[0].motion.as_ref().unwrap();
    let n = &m.nodes[0];
    assert!(n.translation.is_some() && n.rotation.is_some() && n.scale.is_some());
    assert!(s.camera_path.is_some() && s.lights[0].direction_track.is_some());
    assert_eq!(s.duration(), 6.0);
    check_at_all_times(&s).unwrap();
}

/// Where a camera path would make the view undefined between its keys
/// (the checks hold at the keys), `camera_at` gives the still camera.
#[test]
fn camera_between_keys_is_always_usable() {
    let text = "[camera]\nposition = [0.0, 1.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [camera.path.position]\ntimes = [0.0, 2.0]\n\
                values = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]\n\
                [materials.m]\nheight = \"builtin:cobblestone\"\n\
                [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n";
    let s = parse(text);
    // Halfway the eye passes through the target.
    let c = s.camera_at(1.0);
    assert_eq!(c, s.camera);
    assert!(s.camera_at(0.5).position.x < 0.0);
    check_at_all_times(&s).unwrap();
}

/// Longest a single fuzz case may take.
const CASE_LIMIT: Duration = Duration::from_secs(10);

/// One edit of the animated scene's text.
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the `n`-th number of a line.
    Number(Index, Index, String),
    /// Replace the value of a `key = value` line.
    Value(Index, String),
    /// Replace the key of a `key = value` line.
    Key(Index, String),
    Delete(Index),
    Duplicate(Index),
    Swap(Index, Index),
    Truncate(Index),
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(vec![
            "0", "-0.0", "1", "-1", "0.5", "2", "2.5", "4", "90", "180", "360", "1e-7", "1e-30",
            "1e-44", "1e6", "9.9e5", "999999.9", "1.5e6", "1e20", "3e38", "1e39", "nan", "-nan",
            "inf", "-inf", "9223372036854775807",
        ])
        .prop_map(String::from),
        1 => (-1e3f64..1e3).prop_map(|x| format!("{x}")),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    let value = prop_oneof![
        number(),
        prop::sample::select(vec![
            "\"step\"",
            "\"linear\"",
            "\"cubic\"",
            "\"clamp\"",
            "\"repeat\"",
            "\"pingpong\"",
            "\"Cubic\"",
            "\"\"",
            "[]",
            "[0.0]",
            "[0.0, 0.0]",
            "[1.0, 0.0]",
            "[[0, 0, 0]]",
            "[[0, 0, 0, 0]]",
            "[[1, 0, 0, 1], [0, 1, 0, 0]]",
            "[[1, 2, 3], [1, 2]]",
            "[nan]",
            "[[nan, 0, 0]]",
            "{}",
            "{ times = [0], values = [[0, 1, 0]] }",
            "true",
        ])
        .prop_map(String::from),
    ];
    let key = prop::sample::select(vec![
        "times",
        "values",
        "euler_deg",
        "quat",
        "interpolation",
        "loop",
        "direction",
        "position",
        "target",
        "translate",
        "scale",
        "x",
    ])
    .prop_map(String::from);
    prop_oneof![
        6 => (any::<Index>(), any::<Index>(), number()).prop_map(|(l, n, v)| Edit::Number(l, n, v)),
        2 => (any::<Index>(), value).prop_map(|(i, v)| Edit::Value(i, v)),
        1 => (any::<Index>(), key).prop_map(|(i, k)| Edit::Key(i, k)),
        1 => any::<Index>().prop_map(Edit::Delete),
        1 => any::<Index>().prop_map(Edit::Duplicate),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::Swap(a, b)),
        1 => any::<Index>().prop_map(Edit::Truncate),
    ]
}

/// The byte ranges of the numbers in a line.
fn numbers(line: &str) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in line.char_indices().chain([(line.len(), ' ')]) {
        let part = c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e');
        match (start, part) {
            (None, true) => start = Some(i),
            (Some(s), false) => {
                if line[s..i].bytes().any(|b| b.is_ascii_digit()) {
                    out.push(s..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for e in edits {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let n = lines.len();
        match e {
            Edit::Number(l, k, v) => {
                let line = &mut lines[l.index(n)];
                let found = numbers(line);
                if !found.is_empty() {
                    let r = found[k.index(found.len())].clone();
                    line.replace_range(r, v);
                }
            }
            Edit::Value(i, v) => {
                let l = &mut lines[i.index(n)];
                if let Some((k, _)) = l.split_once('=') {
                    *l = format!("{k}= {v}");
                }
            }
            Edit::Key(i, k) => {
                let l = &mut lines[i.index(n)];
                if let Some((_, v)) = l.split_once('=') {
                    *l = format!("{k} ={v}");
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

/// Mutated animated scenes through `parse_scene`: no panic, within the
/// time limit; an error names the scene file and a field, and a scene
/// that loads keeps the limits at any time.
#[test]
fn mutated_animated_scenes() {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_500);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let path = scene_path();
    runner
        .run(&prop::collection::vec(edit(), 1..5), |edits| {
            let text = apply(BASE, &edits);
            let start = Instant::now();
            let result = parse_scene(&path, &text);
            let took = start.elapsed();
            prop_assert!(took < CASE_LIMIT, "took {took:?}:\n{text}");
            match result {
                Ok(s) => {
                    if let Err(e) = check_at_all_times(&s) {
                        prop_assert!(false, "{e}\n{text}");
                    }
                }
                Err(e) => {
                    let msg = e.to_string();
                    prop_assert!(
                        msg.starts_with(&path.display().to_string()),
                        "does not name the scene file: {msg}\n{text}"
                    );
                    match &e {
                        SceneError::Field { field, .. } => prop_assert!(!field.is_empty(), "{msg}"),
                        SceneError::Parse { message, .. } => {
                            prop_assert!(message.contains("line "), "no line: {msg}\n{text}")
                        }
                        // A mutated image path: the file is named.
                        SceneError::Referenced { field, .. } => {
                            prop_assert!(field.starts_with("materials."), "{msg}")
                        }
                        other => prop_assert!(false, "unexpected error kind: {other}\n{text}"),
                    }
                }
            }
            Ok(())
        })
        .unwrap();
}

/// Scale keys of 0 (hiding an object) and scales passing through 0
/// between keys load: the object is flat or invisible there, and every
/// pose stays finite.
#[test]
fn scale_keys_through_zero_load() {
    let sv = "values = [[0.5, 0.25, 0.75], [0.25, 0.5, 1.0]]\ninterpolation = \"step\"";
    for values in [
        "values = [[0.5, 0.25, 0.75], [0.0, 0.0, 0.0]]\ninterpolation = \"linear\"",
        "values = [[0.5, 0.25, 0.75], [0.25, -0.5, 1.0]]\ninterpolation = \"linear\"",
        "values = [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]\ninterpolation = \"cubic\"",
    ] {
        let s = parse(&replace(sv, values));
        check_at_all_times(&s).unwrap();
        let torus = &s.objects[1];
        let end = torus.transform_at(3.0);
        assert!(end.is_finite(), "{end}");
        if values.contains("[0.0, 0.0, 0.0]]") {
            let det = |i: i32| Mat3::from_mat4(torus.transform_at(i as f32 * 0.01)).determinant();
            assert!((0..=300).any(|i| det(i).abs() < 1e-9), "{values}");
        }
    }
}
