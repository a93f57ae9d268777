//! Bad scene input, class by class: vectors of the wrong length, negative
//! or absurd colours, unknown built-ins, errors that say where (scene
//! file, field, referenced file and line), OS errors printed once under
//! chain-walking formats, and values that would overflow the renderer's
//! `f32` arithmetic. Each error is checked for what it names.

use std::error::Error;
use std::path::{Path, PathBuf};

use cobble_scene::{parse_scene, Scene, SceneError};

/// A scene that loads; the cases below edit it.
const GOOD: &str = r#"
[camera]
position = [0.0, 1.0, 1.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
[[lights]]
direction = [0.0, 1.0, 0.2]
color = [1.0, 1.0, 1.0]
intensity = 1.0
[materials.m]
height = "builtin:cobblestone"
depth_scale = 0.05
[[objects]]
mesh = "plane"
material = "m"
translate = [0.0, 0.0, 0.0]
rotate = [0.0, 0.0, 0.0]
scale = [1.0, 1.0, 1.0]
"#;

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("reliability")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The error and every `source()` below it, joined as anyhow's `{:#}`
/// prints them.
fn chain(e: &dyn Error) -> String {
    let mut s = e.to_string();
    let mut next = e.source();
    while let Some(c) = next {
        s.push_str(": ");
        s.push_str(&c.to_string());
        next = c.source();
    }
    s
}

/// Parses `text` as `dir/s.toml`, expecting an error whose full message
/// contains every needle; returns the message.
fn expect_error(dir: &Path, text: &str, needles: &[&str]) -> String {
    let scene = dir.join("s.toml");
    let err = match parse_scene(&scene, text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => chain(&e),
    };
    assert!(
        err.contains(&scene.display().to_string()),
        "does not name the scene file: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "missing `{n}` in: {err}");
    }
    err
}

fn replace(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1)
}

#[test]
fn good_scene_loads() {
    parse_scene(Path::new("s.toml"), GOOD).unwrap();
}

/// Every vector field takes exactly three numbers, and says so naming
/// the field and its line.
#[test]
fn vectors_have_exact_arity() {
    let d = dir("arity");
    let fields = [
        ("position = [0.0, 1.0, 1.0]", "position", "camera.position"),
        ("target = [0.0, 0.0, 0.0]", "target", "camera.target"),
        ("up = [0.0, 1.0, 0.0]", "up", "camera.up"),
        (
            "direction = [0.0, 1.0, 0.2]",
            "direction",
            "lights[0].direction",
        ),
        ("color = [1.0, 1.0, 1.0]", "color", "lights[0].color"),
        (
            "translate = [0.0, 0.0, 0.0]",
            "translate",
            "objects[0].translate",
        ),
        ("rotate = [0.0, 0.0, 0.0]", "rotate", "objects[0].rotate"),
        ("scale = [1.0, 1.0, 1.0]", "scale", "objects[0].scale"),
    ];
    for (line, key, field) in fields {
        for (value, want) in [
            (
                "[0.0, 1.0, 1.0, \"junk\", {a = 1}]",
                "expected 3 numbers, got 5",
            ),
            ("[0.5, 1.0]", "expected 3 numbers, got 2"),
            ("[0.5, 1.0, 1.0, 2.0]", "expected 3 numbers, got 4"),
            ("[0.5, \"x\", 1.0]", "element 1 is a string"),
            ("[0.5, nan, 1.0]", "element 1 is not finite"),
        ] {
            let text = replace(line, &format!("{key} = {value}"));
            expect_error(&d, &text, &[&format!("`{field}`"), want, "line "]);
        }
    }
    // A uniform scale is still a number.
    parse_scene(
        &d.join("s.toml"),
        &replace("scale = [1.0, 1.0, 1.0]", "scale = 2"),
    )
    .unwrap();
    // Integers are numbers.
    parse_scene(&d.join("s.toml"), &replace("[0.0, 1.0, 1.0]", "[0, 1, 1]")).unwrap();
}

/// Negative or absurd light colour, intensity, ambient and specular are
/// range errors naming the field.
#[test]
fn colours_and_intensities_are_in_range() {
    let d = dir("colour");
    for (from, to, field) in [
        (
            "color = [1.0, 1.0, 1.0]",
            "color = [-1.0, 1.0, 1.0]",
            "lights[0].color",
        ),
        ("intensity = 1.0", "intensity = -0.5", "lights[0].intensity"),
        ("intensity = 1.0", "intensity = inf", "lights[0].intensity"),
        ("[camera]", "ambient = -0.1\n[camera]", "ambient"),
        ("[camera]", "ambient = 1e20\n[camera]", "ambient"),
        (
            "depth_scale = 0.05",
            "specular = -1",
            "materials.m.specular",
        ),
        (
            "depth_scale = 0.05",
            "specular = 3e38",
            "materials.m.specular",
        ),
        (
            "depth_scale = 0.05",
            "specular_power = 0.5",
            "materials.m.specular_power",
        ),
        (
            "depth_scale = 0.05",
            "specular_power = 3e38",
            "materials.m.specular_power",
        ),
        (
            "depth_scale = 0.05",
            "lod_threshold = 3e38",
            "materials.m.lod_threshold",
        ),
        (
            "depth_scale = 0.05",
            "emissive = [0.0, inf, 0.0]",
            "materials.m.emissive",
        ),
        (
            "depth_scale = 0.05",
            "emissive = [0.0, 0.0, -1e-3]",
            "materials.m.emissive",
        ),
        (
            "depth_scale = 0.05",
            "lod_band = -1",
            "materials.m.lod_band",
        ),
    ] {
        let e = expect_error(&d, &replace(from, to), &[&format!("`{field}`")]);
        assert!(e.contains("must be"), "{e}");
    }
    // Beyond cobble's radiance bound only: lowered to it, with a note.
    expect_note(
        &d,
        &replace("color = [1.0, 1.0, 1.0]", "color = [1.0, 1e9, 1.0]"),
        "lights[0].color",
        &[
            "[1.0, 1000000000.0, 1.0] is beyond cobble's limit",
            "[1.0, 1000.0, 1.0] is used",
        ],
    );
    expect_note(
        &d,
        &replace("intensity = 1.0", "intensity = 1e30"),
        "lights[0].intensity",
        &[
            "1e30 is beyond cobble's limit (at most 1000)",
            "1000.0 is used",
        ],
    );
}

/// Parses `text` as `dir/s.toml`, expecting it to load with a note on
/// `field` that contains every needle; returns the scene.
fn expect_note(dir: &Path, text: &str, field: &str, needles: &[&str]) -> Scene {
    let scene = dir.join("s.toml");
    let s = parse_scene(&scene, text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let prefix = format!("{}: `{field}`: ", scene.display());
    let note = s
        .notes
        .iter()
        .find(|n| n.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no note on `{field}`: {:?}", s.notes));
    for n in needles {
        assert!(note.contains(n), "missing `{n}` in: {note}");
    }
    s
}

/// An unknown `builtin:` name, or a mesh name that is neither built in
/// nor an OBJ file, lists what is known.
#[test]
fn unknown_builtins_list_the_known_ones() {
    let d = dir("builtin");
    let e = expect_error(
        &d,
        &replace("builtin:cobblestone", "builtin:cobble"),
        &[
            "`materials.m.height`",
            "`builtin:cobble` is not a known built-in",
            "builtin:cobblestone",
        ],
    );
    assert!(!e.contains("cannot read"), "{e}");
    expect_error(
        &d,
        &replace("depth_scale = 0.05", "albedo = \"builtin:\""),
        &[
            "`materials.m.albedo`",
            "not a known built-in",
            "builtin:cobblestone",
        ],
    );
    expect_error(
        &d,
        &replace("depth_scale = 0.05", "normal = \"builtin:cobblestone\""),
        &["`materials.m.normal`", "not a known built-in normal map"],
    );
    for mesh in ["cone", "Plane", "builtin:plane", "sphere.png"] {
        let e = expect_error(
            &d,
            &replace("mesh = \"plane\"", &format!("mesh = \"{mesh}\"")),
            &[
                "`objects[0].mesh`",
                &format!("`{mesh}` is neither a built-in mesh"),
                "plane, sphere, cube, torus",
            ],
        );
        assert!(!e.contains("cannot read"), "{e}");
    }
}

/// Errors of referenced files name the scene, the field, the file and
/// (for OBJ and MTL text) the line.
#[test]
fn file_errors_say_where() {
    let d = dir("where");
    let scene = d.join("s.toml");
    let name = |f: &str| d.join(f).display().to_string();

    // A missing or undecodable image.
    expect_error(
        &d,
        &replace("builtin:cobblestone", "nothere.png"),
        &["`materials.m.height`", &name("nothere.png"), "cannot read"],
    );
    std::fs::write(d.join("garbage.png"), b"not a png").unwrap();
    expect_error(
        &d,
        &replace("depth_scale = 0.05", "albedo = \"garbage.png\""),
        &["`materials.m.albedo`", &name("garbage.png"), "image"],
    );
    // An empty path says so (and is not read as the directory).
    for key in ["height", "normal", "albedo"] {
        let text = if key == "height" {
            replace("\"builtin:cobblestone\"", "\"\"")
        } else {
            replace("depth_scale = 0.05", &format!("{key} = \"  \""))
        };
        let e = expect_error(
            &d,
            &text,
            &[&format!("`materials.m.{key}`"), "path is empty"],
        );
        assert!(!e.contains("regular file"), "{e}");
    }
    expect_error(
        &d,
        &replace("mesh = \"plane\"", "mesh = \"\""),
        &["`objects[0].mesh`", "path is empty"],
    );

    // OBJ errors: missing file, a parse error with its line, a vertex out
    // of range with its line, and no UVs.
    let obj = |text: &str| {
        replace("mesh = \"plane\"", "mesh = \"m.obj\"").replace("material = \"m\"", text)
    };
    expect_error(
        &d,
        &obj("material = \"m\""),
        &["`objects[0].mesh`", &name("m.obj"), "cannot read"],
    );
    let quad = "v 0 0 0\nv 1 0 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\n";
    std::fs::write(
        d.join("m.obj"),
        format!("# a comment\n{quad}v 1 x 2\nf 1/1 2/2 3/3\n"),
    )
    .unwrap();
    expect_error(
        &d,
        &obj("material = \"m\""),
        &[
            "`objects[0].mesh`",
            &format!("{}:8:", name("m.obj")),
            "position",
        ],
    );
    std::fs::write(
        d.join("m.obj"),
        format!("{quad}f 1/1 2/2 3/3\nf 1/1 2/2 9/9\n"),
    )
    .unwrap();
    expect_error(
        &d,
        &obj("material = \"m\""),
        &[
            "`objects[0].mesh`",
            &format!("{}:8:", name("m.obj")),
            "index 9 is out of range",
        ],
    );
    std::fs::write(d.join("m.obj"), "v 0 0 0\nv 3e38 0 0\n").unwrap();
    expect_error(
        &d,
        &obj("material = \"m\""),
        &[
            "`objects[0].mesh`",
            &format!("{}:2:", name("m.obj")),
            "3e38",
        ],
    );
    std::fs::write(d.join("m.obj"), b"v 0 0 0\n\0\x01\x02binary").unwrap();
    expect_error(
        &d,
        &obj("material = \"m\""),
        &[
            "`objects[0].mesh`",
            &format!("{}:2:", name("m.obj")),
            "binary",
        ],
    );

    // MTL errors, reported when the MTL material is used: missing, a
    // directory, binary, a map statement missing its values, a missing
    // image, an unknown material.
    let with_mtl = |lib: &str, mtl: Option<&[u8]>| {
        std::fs::write(
            d.join("m.obj"),
            format!("mtllib {lib}\nusemtl stone\n{quad}f 1/1 2/2 3/3\n"),
        )
        .unwrap();
        if let Some(bytes) = mtl {
            std::fs::write(d.join(lib), bytes).unwrap();
        }
    };
    let uses_mtl = obj("");
    with_mtl("gone.mtl", None);
    let e = expect_error(
        &d,
        &uses_mtl,
        &[
            "`objects[0].material`",
            &format!("{}:1:", name("m.obj")),
            &name("gone.mtl"),
            "cannot read",
        ],
    );
    assert!(!e.contains("missing ("), "{e}");
    // The scene naming a material does not need the library.
    parse_scene(&scene, &obj("material = \"m\"")).unwrap();

    std::fs::create_dir_all(d.join("dir.mtl")).unwrap();
    with_mtl("dir.mtl", None);
    expect_error(
        &d,
        &uses_mtl,
        &[
            "`objects[0].material`",
            &name("dir.mtl"),
            "not a regular file",
        ],
    );
    with_mtl("bin.mtl", Some(b"newmtl stone\n\xff\xfe\x00\x01"));
    expect_error(
        &d,
        &uses_mtl,
        &[
            "`objects[0].material`",
            &format!("{}:2:", name("bin.mtl")),
            "binary",
        ],
    );
    with_mtl("nobm.mtl", Some(b"# stone\nnewmtl stone\ndisp -bm\n"));
    let e = expect_error(
        &d,
        &uses_mtl,
        &[
            "`objects[0].material`",
            &format!("{}:3:", name("nobm.mtl")),
            "option `-bm` needs",
        ],
    );
    assert!(!e.contains(&name("-bm")), "-bm read as a file: {e}");
    with_mtl("bmfile.mtl", Some(b"newmtl stone\ndisp -bm h.png\n"));
    expect_error(
        &d,
        &uses_mtl,
        &[
            &format!("{}:2:", name("bmfile.mtl")),
            "needs a number, got `h.png`",
        ],
    );
    with_mtl(
        "img.mtl",
        Some(b"newmtl stone\n\ndisp -bm 0.03 nothere.png\n"),
    );
    expect_error(
        &d,
        &uses_mtl,
        &[
            "`objects[0].material`",
            &format!("{}:3:", name("img.mtl")),
            &name("nothere.png"),
            "cannot read",
        ],
    );
    with_mtl("bigbm.mtl", Some(b"newmtl stone\ndisp -bm 5 h.png\n"));
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/textures/cobble_height.png"),
        d.join("h.png"),
    )
    .unwrap();
    expect_error(
        &d,
        &uses_mtl,
        &[&format!("{}:2:", name("bigbm.mtl")), "-bm 5", "depth_scale"],
    );
    with_mtl("other.mtl", Some(b"newmtl brick\ndisp h.png\n"));
    expect_error(
        &d,
        &uses_mtl,
        &[
            "`objects[0].material`",
            &format!("{}:2:", name("m.obj")),
            "no material `stone`",
        ],
    );
    with_mtl("ok.mtl", Some(b"newmtl stone\ndisp -bm 0.03 h.png\n"));
    let s = parse_scene(&scene, &uses_mtl).unwrap();
    assert_eq!(s.materials.last().unwrap().params.depth_scale, 0.03);
    // Overrides name their own field.
    expect_error(
        &d,
        &obj("overrides = { depth_scale = 7 }"),
        &["`objects[0].overrides.depth_scale`", "must be in [0, 1]"],
    );
}

/// No error prints an OS message twice when its chain is walked, and no
/// variant both prints and returns its source.
#[test]
fn os_errors_print_once() {
    let d = dir("chain");
    let os = std::fs::read(d.join("x")).unwrap_err().to_string();
    let missing = d.join("nothere.toml");
    let e = cobble_scene::load_scene(&missing).unwrap_err();
    let text = chain(&e);
    assert_eq!(text.matches(&os).count(), 1, "{text}");
    for text in [
        replace("builtin:cobblestone", "nothere.png"),
        replace("mesh = \"plane\"", "mesh = \"nothere.obj\""),
    ] {
        let e = parse_scene(&d.join("s.toml"), &text).unwrap_err();
        let full = chain(&e);
        assert_eq!(full.matches(&os).count(), 1, "{full}");
        assert_eq!(full, e.to_string());
    }
    let io = || std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
    let p = PathBuf::from("f");
    let variants = [
        SceneError::Io {
            path: p.clone(),
            error: io(),
        },
        SceneError::Parse {
            path: p.clone(),
            message: "m".into(),
        },
        SceneError::Field {
            path: p.clone(),
            field: "x".into(),
            message: "m".into(),
        },
        SceneError::Image {
            path: p.clone(),
            message: "m".into(),
        },
        SceneError::Mesh {
            path: p.clone(),
            message: "m".into(),
        },
        SceneError::Syntax {
            path: p.clone(),
            line: 3,
            message: "m".into(),
        },
        SceneError::Gltf {
            path: p.clone(),
            item: "nodes[0]".into(),
            message: "m".into(),
        },
        SceneError::Unsupported {
            path: p.clone(),
            item: "asset.version".into(),
            message: "m".into(),
        },
        SceneError::Referenced {
            path: p.clone(),
            field: "x".into(),
            error: Box::new(SceneError::Io {
                path: p.clone(),
                error: io(),
            }),
        },
    ];
    for e in &variants {
        // Exhaustive: a new variant must be added to this test.
        match e {
            SceneError::Io { .. }
            | SceneError::Parse { .. }
            | SceneError::Field { .. }
            | SceneError::Image { .. }
            | SceneError::Mesh { .. }
            | SceneError::Syntax { .. }
            | SceneError::Gltf { .. }
            | SceneError::Unsupported { .. }
            | SceneError::Referenced { .. } => {}
        }
        assert!(e.source().is_none(), "{e}");
        let full = chain(e);
        assert!(full.matches("gone").count() <= 1, "{full}");
    }
    let aov = cobble_scene::aov::AovError::Io {
        path: p,
        error: io(),
    };
    assert_eq!(chain(&aov).matches("gone").count(), 1);
}

/// Values that would overflow `f32` in the loader or the renderer are
/// range errors naming the field, and large in-range values are handled
/// exactly (no squared length overflows).
#[test]
fn no_overflow_or_silent_wrong_output() {
    let d = dir("overflow");
    for (from, to, field) in [
        (
            "position = [0.0, 1.0, 1.0]",
            "position = [0.0, 1e20, 1e20]",
            "camera.position",
        ),
        (
            "target = [0.0, 0.0, 0.0]",
            "target = [3e38, 0.0, 0.0]",
            "camera.target",
        ),
        ("up = [0.0, 1.0, 0.0]", "up = [0.0, 1e30, 0.0]", "camera.up"),
        (
            "direction = [0.0, 1.0, 0.2]",
            "direction = [0.0, 1e20, 1e20]",
            "lights[0].direction",
        ),
        ("[[lights]]", "near = 0\n[[lights]]", "camera.near"),
        (
            "[[lights]]",
            "near = 2e7\nfar = 3e7\n[[lights]]",
            "camera.near",
        ),
        ("[[lights]]", "far = inf\n[[lights]]", "camera.far"),
        ("[[lights]]", "near = 2\nfar = 1\n[[lights]]", "camera.far"),
        ("[[lights]]", "fov = 0\n[[lights]]", "camera.fov"),
        ("[[lights]]", "fov = 180\n[[lights]]", "camera.fov"),
        (
            "material = \"m\"",
            "material = \"m\"\ntiling = 3e38",
            "objects[0].tiling",
        ),
        (
            "material = \"m\"",
            "material = \"m\"\ntiling = 1e-30",
            "objects[0].tiling",
        ),
        (
            "material = \"m\"",
            "material = \"m\"\nsize = 3e38",
            "objects[0].size",
        ),
        (
            "scale = [1.0, 1.0, 1.0]",
            "scale = 1e20",
            "objects[0].scale",
        ),
        (
            "translate = [0.0, 0.0, 0.0]",
            "translate = [3e38, 0.0, 0.0]",
            "objects[0].translate",
        ),
        (
            "rotate = [0.0, 0.0, 0.0]",
            "rotate = [1e30, 0.0, 0.0]",
            "objects[0].rotate",
        ),
        // In range one by one, out of range together.
        (
            "translate = [0.0, 0.0, 0.0]",
            "translate = [1e6, 0.0, 0.0]",
            "objects[0]",
        ),
        (
            "scale = [1.0, 1.0, 1.0]",
            "scale = [1e6, 1.0, 1.0]\nsize = 4",
            "objects[0]",
        ),
    ] {
        let e = expect_error(&d, &replace(from, to), &[&format!("`{field}`")]);
        assert!(!e.contains("parallel"), "{e}");
    }
    // Beyond cobble's camera limits only: brought to them, with a note.
    for (camera, field, want) in [
        (
            "near = 1e-10",
            "camera.near",
            "1e-10 is beyond cobble's limit (at least 1e-4): 0.0001 is used",
        ),
        (
            "far = 1e30",
            "camera.far",
            "1e30 is beyond cobble's limit (at most 1e7",
        ),
        (
            "near = 1e-3\nfar = 1e5",
            "camera.far",
            "100000.0 is beyond cobble's limit (at most 1e7 and 1e7 × near (0.001)",
        ),
        (
            "fov = 1e-40",
            "camera.fov",
            "is beyond cobble's limit (in [1, 179] degrees): 1.0 is used",
        ),
        (
            "fov = 179.9",
            "camera.fov",
            "179.9 is beyond cobble's limit (in [1, 179] degrees): 179.0 is used",
        ),
    ] {
        let text = replace("[[lights]]", &format!("{camera}\n[[lights]]"));
        expect_note(&d, &text, field, &[want]);
    }
    let s = expect_note(
        &d,
        &replace(
            "[[lights]]",
            "near = 1e-10\nfar = 1e30\nfov = 179.9\n[[lights]]",
        ),
        "camera.far",
        &["1e30"],
    );
    assert_eq!(
        (s.camera.near, s.camera.far, s.camera.fov_y_deg),
        (1e-4, 1e3, 179.0)
    );
    // A far plane beyond the near plane written but not the near plane
    // used moves with it.
    let s = expect_note(
        &d,
        &replace("[[lights]]", "near = 1e-6\nfar = 5e-5\n[[lights]]"),
        "camera.far",
        &["5e-5"],
    );
    assert!(s.camera.far > s.camera.near, "{:?}", s.camera);
    s.validate().unwrap();
    // A scale below 1e-6, or 0, is used as given (the object is flat or
    // invisible), with a note.
    let s = expect_note(
        &d,
        &replace("scale = [1.0, 1.0, 1.0]", "scale = [1.0, 1e-20, 1.0]"),
        "objects[0].scale",
        &["[1.0, 1e-20, 1.0] has a factor below 1e-6: used as given"],
    );
    assert_eq!(s.objects[0].transform.y_axis.y, 1e-20);
    s.validate().unwrap();
    // Large but accepted values give exact results.
    let s = parse_scene(
        &d.join("s.toml"),
        &replace("direction = [0.0, 1.0, 0.2]", "direction = [0.0, 1e6, 1e6]")
            .replace("position = [0.0, 1.0, 1.0]", "position = [0.0, 1e6, 1e6]")
            .replace("[[lights]]", "far = 1e7\nnear = 1\n[[lights]]"),
    )
    .unwrap();
    let l = s.lights[0].direction;
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert!((l.y - h).abs() < 1e-6 && (l.z - h).abs() < 1e-6, "{l}");
    // The documented limits themselves are accepted.
    parse_scene(
        &d.join("s.toml"),
        &replace("[[lights]]", "fov = 1\nnear = 1e-4\nfar = 1e3\n[[lights]]").replace(
            "material = \"m\"",
            "material = \"m\"\ntiling = 1e4\nsize = 2",
        ),
    )
    .unwrap();
    parse_scene(
        &d.join("s.toml"),
        &replace("[[lights]]", "fov = 179\n[[lights]]"),
    )
    .unwrap();
}
