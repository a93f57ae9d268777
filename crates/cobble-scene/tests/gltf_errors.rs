//! Malformed glTF: broken variants of the committed asset
//! (`data/gltf/slab.gltf`, `.bin`, `.glb`), each an error that names the
//! glTF file and the item at fault, never a panic; loaded directly and
//! through a scene file's `gltf` object.

use std::path::{Path, PathBuf};

use cobble_scene::{load_scene, parse_scene};
use serde_json::{json, Value};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/gltf")
        .join(rel)
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("gltf-errors")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The slab's JSON, and a directory `name` holding its buffer and images.
fn asset(name: &str) -> (PathBuf, Value) {
    asset_of("slab", name)
}

/// The JSON of `data/gltf/{file}.gltf` (one of tools/gltfgen's assets,
/// which all use the slab's images), and a directory `name` holding its
/// buffer and the images.
fn asset_of(file: &str, name: &str) -> (PathBuf, Value) {
    let d = dir(name);
    let bin = format!("{file}.bin");
    for f in [bin.as_str(), "slab_albedo.png", "slab_normal.png"] {
        std::fs::copy(data(f), d.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(data(&format!("{file}.gltf"))).unwrap();
    (d, serde_json::from_str(&text).unwrap())
}

/// Loads `doc` written into `d` and returns the error's text, checking it
/// names the file and each of `want`.
fn fails(d: &Path, doc: &Value, want: &[&str]) -> String {
    let path = d.join("bad.gltf");
    std::fs::write(&path, serde_json::to_string_pretty(doc).unwrap()).unwrap();
    fails_at(&path, want)
}

fn fails_at(path: &Path, want: &[&str]) -> String {
    let e = load_scene(path)
        .err()
        .unwrap_or_else(|| panic!("{} loaded", path.display()))
        .to_string();
    assert!(
        e.contains(&path.display().to_string()),
        "file not named: {e}"
    );
    for w in want {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // The same through a scene file: wrapped with the field.
    let scene = path.with_file_name("s.toml");
    let name = path.file_name().unwrap().to_string_lossy();
    let text = format!(
        "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
         [[objects]]\ngltf = \"{name}\"\n"
    );
    let e2 = parse_scene(&scene, &text)
        .expect_err("scene fails too")
        .to_string();
    assert!(
        e2.starts_with(&format!("{}: `objects[0].gltf`: ", scene.display())),
        "{e2}"
    );
    assert!(e2.ends_with(&e), "{e2}");
    e
}

#[test]
fn broken_buffers() {
    let (d, mut doc) = asset("buffers");
    doc["buffers"][0]["uri"] = json!("missing.bin");
    fails(&d, &doc, &["buffers[0].uri", "missing.bin", "cannot read"]);

    let (d, doc) = asset("truncated");
    let bin = std::fs::read(d.join("slab.bin")).unwrap();
    std::fs::write(d.join("slab.bin"), &bin[..100]).unwrap();
    fails(
        &d,
        &doc,
        &["buffers[0]", "byteLength is 1396", "only 100 bytes"],
    );

    let (d, mut doc) = asset("scheme");
    doc["buffers"][0]["uri"] = json!("https://example.invalid/slab.bin");
    fails(&d, &doc, &["buffers[0].uri", "scheme `https:`"]);

    let (d, mut doc) = asset("base64");
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,AA*A");
    fails(&d, &doc, &["buffers[0].uri", "not base64"]);

    let (d, mut doc) = asset("view");
    doc["bufferViews"][2]["byteOffset"] = json!(1300);
    fails(&d, &doc, &["bufferViews[2]", "past the end of buffers[0]"]);

    let (d, mut doc) = asset("image");
    doc["images"][0]["uri"] = json!("gone.png");
    fails(&d, &doc, &["images[0].uri", "gone.png"]);

    let (d, doc) = asset("image-bytes");
    std::fs::write(d.join("slab_normal.png"), b"not a png").unwrap();
    fails(&d, &doc, &["images[1]", "slab_normal.png"]);
}

#[test]
fn broken_accessors() {
    let (d, mut doc) = asset("offset");
    doc["accessors"][5]["byteOffset"] = json!(100_000);
    fails(
        &d,
        &doc,
        &[
            "accessors[5]",
            "byteOffset 100000",
            "past the end of bufferViews[2]",
        ],
    );

    let (d, mut doc) = asset("count");
    doc["accessors"][6]["count"] = json!(1_000_000_000_000u64);
    fails(&d, &doc, &["accessors[6]", "count 1000000000000"]);

    let (d, mut doc) = asset("stride");
    doc["bufferViews"][0]["byteStride"] = json!(8);
    fails(
        &d,
        &doc,
        &[
            "bufferViews[0].byteStride",
            "8 is less than the 12-byte elements",
        ],
    );

    let (d, mut doc) = asset("component");
    doc["accessors"][0]["componentType"] = json!(5123);
    fails(
        &d,
        &doc,
        &[
            "meshes[0].primitives[0].attributes.POSITION (accessors[0])",
            "needs FLOAT components, got UNSIGNED_SHORT",
        ],
    );

    let (d, mut doc) = asset("type");
    doc["accessors"][1]["type"] = json!("VEC2");
    fails(
        &d,
        &doc,
        &[
            "attributes.NORMAL (accessors[1])",
            "needs VEC3 elements, got VEC2",
        ],
    );

    let (d, mut doc) = asset("index-type");
    doc["accessors"][4]["componentType"] = json!(5126);
    fails(&d, &doc, &["meshes[0].primitives[0].indices", "got FLOAT"]);

    let (d, mut doc) = asset("no-accessor");
    doc["meshes"][0]["primitives"][1]["attributes"]["POSITION"] = json!(99);
    fails(
        &d,
        &doc,
        &[
            "meshes[0].primitives[1].attributes.POSITION",
            "accessor 99 does not exist",
        ],
    );

    let (d, mut doc) = asset("uv-count");
    doc["accessors"][3]["count"] = json!(3);
    fails(
        &d,
        &doc,
        &["attributes.TEXCOORD_0", "3 elements, but POSITION has 4"],
    );
}

#[test]
fn broken_meshes() {
    let (d, doc) = asset("index");
    let mut bin = std::fs::read(d.join("slab.bin")).unwrap();
    // The top face's first index (bufferViews[1] starts at byte 192).
    bin[192..194].copy_from_slice(&12u16.to_le_bytes());
    std::fs::write(d.join("slab.bin"), &bin).unwrap();
    fails(
        &d,
        &doc,
        &[
            "meshes[0].primitives[0].indices",
            "index 12 (element 0) out of range for 4 vertices",
        ],
    );

    let (d, mut doc) = asset("triangles");
    doc["accessors"][4]["count"] = json!(5);
    fails(
        &d,
        &doc,
        &["meshes[0].primitives[0].indices", "not a multiple of 3"],
    );

    let (d, mut doc) = asset("nan");
    let mut bin = std::fs::read(d.join("slab.bin")).unwrap();
    bin[204..208].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(d.join("slab.bin"), &bin).unwrap();
    doc["accessors"][5]["min"] = json!([-1, -1, -1]);
    fails(
        &d,
        &doc,
        &[
            "attributes.POSITION (accessors[5])",
            "element 0 is not finite",
        ],
    );

    let (d, mut doc) = asset("far");
    // (Without the animation, whose keys would place the root.)
    doc.as_object_mut().unwrap().remove("animations");
    doc["nodes"][0]["translation"] = json!([1e6, 0, 0]);
    fails(&d, &doc, &["nodes[1]", "outside ±1e6"]);
    doc["nodes"][0]["scale"] = json!([3e6, 1, 1]);
    fails(&d, &doc, &["nodes[0].scale", "|s| at most 1e6 per axis"]);

    // Other modes are skipped with a note; nothing left to draw is an error.
    let (d, mut doc) = asset("lines");
    doc["meshes"][0]["primitives"][0]["mode"] = json!(1);
    let path = d.join("lines.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = load_scene(&path).unwrap();
    assert_eq!(s.objects.len(), 1);
    assert!(s
        .notes
        .iter()
        .any(|n| n.contains("primitives[0]: skipped: mode Lines")));
    doc["meshes"][0]["primitives"][1]["mode"] = json!(0);
    fails(&d, &doc, &["scenes", "no triangle primitive"]);
}

#[test]
fn broken_nodes() {
    let (d, mut doc) = asset("cycle");
    doc["nodes"][1]["children"] = json!([0]);
    fails(&d, &doc, &["nodes[", "is its own ancestor"]);

    let (d, mut doc) = asset("self");
    doc["nodes"][2]["children"] = json!([2]);
    fails(
        &d,
        &doc,
        &["nodes[2].children", "node 2 is its own ancestor"],
    );

    let (d, mut doc) = asset("child-range");
    doc["nodes"][1]["children"] = json!([42]);
    fails(&d, &doc, &["nodes[1].children[0]", "does not exist"]);

    let (d, mut doc) = asset("two-parents");
    doc["nodes"][2]["children"] = json!([1]);
    fails(
        &d,
        &doc,
        &["nodes[2].children[0]", "already a child of nodes[0]"],
    );

    let (d, mut doc) = asset("scene-root");
    doc["scenes"][0]["nodes"] = json!([1]);
    fails(&d, &doc, &["scenes[0].nodes[0]", "not a root"]);

    let (d, mut doc) = asset("matrix");
    doc["nodes"][1]["matrix"] = json!([1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
    fails(&d, &doc, &["nodes[1].matrix", "shear"]);
    // A zero scale is not a shear: a matrix with a zero column, or a zero
    // 3×3 part, loads (the object flat or hidden), with a note.
    for (m, zero) in [
        (
            json!([0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0.1, 0, 1]),
            1,
        ),
        (json!([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.1, 0, 1]), 3),
    ] {
        let (d, mut doc) = asset("matrix-zero");
        doc["nodes"][0]["matrix"] = m.clone();
        doc["nodes"][0]
            .as_object_mut()
            .unwrap()
            .remove("translation");
        let path = d.join("zero.gltf");
        std::fs::write(&path, doc.to_string()).unwrap();
        let s = load_scene(&path).unwrap_or_else(|e| panic!("{m}: {e}"));
        s.validate().unwrap();
        let note = s
            .notes
            .iter()
            .find(|n| n.contains("nodes[0].matrix: its scale"));
        assert!(
            note.is_some_and(|n| n.contains("used as given")),
            "{:?}",
            s.notes
        );
        let t = glam::Mat3::from_mat4(s.objects[0].transform);
        assert!(t.is_finite(), "{t}");
        let cols = [t.x_axis, t.y_axis, t.z_axis];
        assert_eq!(
            cols.iter().filter(|c| c.length() < 1e-6).count(),
            zero,
            "{t}"
        );
    }

    let (d, mut doc) = asset("rotation");
    doc["nodes"][0]["rotation"] = json!([0, 0, 0, 0]);
    fails(&d, &doc, &["nodes[0]", "is not a rotation"]);

    let (d, mut doc) = asset("deep");
    let mut nodes = doc["nodes"].as_array().unwrap().clone();
    let start = nodes.len();
    for k in 0..300 {
        nodes.push(json!({ "children": [start + k + 1] }));
    }
    nodes.push(json!({ "mesh": 0 }));
    doc["nodes"] = Value::Array(nodes);
    doc["scenes"][0]["nodes"] = json!([start]);
    fails(&d, &doc, &["deeper than 256 nodes"]);
}

#[test]
fn broken_animations() {
    let (d, mut doc) = asset("input-type");
    doc["animations"][0]["samplers"][0]["input"] = json!(9);
    fails(
        &d,
        &doc,
        &[
            "animations[0].samplers[0].input (accessors[9])",
            "needs SCALAR elements, got VEC3",
        ],
    );

    let (d, mut doc) = asset("outputs");
    doc["animations"][0]["samplers"][2]["interpolation"] = json!("LINEAR");
    fails(
        &d,
        &doc,
        &[
            "animations[0].samplers[2].output",
            "6 outputs for 2 input times",
        ],
    );

    let (d, mut doc) = asset("target");
    doc["animations"][0]["channels"][0]["target"]["node"] = json!(42);
    fails(
        &d,
        &doc,
        &[
            "animations[0].channels[0].target.node",
            "node 42 does not exist",
        ],
    );

    let (d, mut doc) = asset("twice");
    doc["animations"][0]["channels"][3]["target"]["path"] = json!("translation");
    fails(&d, &doc, &["animations[0].channels[3]", "a second channel"]);

    let (d, doc) = asset("times");
    let mut bin = std::fs::read(d.join("slab.bin")).unwrap();
    // The second key time of accessors[7] (bufferViews[4] at 1164): 0.
    bin[1168..1172].copy_from_slice(&0f32.to_le_bytes());
    std::fs::write(d.join("slab.bin"), &bin).unwrap();
    fails(
        &d,
        &doc,
        &["animations[0].samplers[0].input", "times must increase"],
    );
}

#[test]
fn broken_documents() {
    let (d, _) = asset("json");
    let path = d.join("bad.gltf");
    let text = std::fs::read_to_string(data("slab.gltf")).unwrap();
    std::fs::write(&path, &text[..text.len() / 2]).unwrap();
    fails_at(&path, &["JSON", "not a glTF document"]);
    std::fs::write(&path, "[1, 2]").unwrap();
    fails_at(&path, &["JSON"]);

    let (d, mut doc) = asset("required");
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    fails(&d, &doc, &["extensionsRequired[0]", "required extension"]);

    let (d, mut doc) = asset("version");
    doc["asset"]["version"] = json!("1.0");
    fails(&d, &doc, &["asset.version", "only glTF 2.x"]);

    let glb = std::fs::read(data("slab.glb")).unwrap();
    let d = dir("glb");
    for (k, (cut, want)) in [
        (8, "GLB header"),
        (100, "GLB header"),
        (glb.len() - 1, "GLB header"),
    ]
    .into_iter()
    .enumerate()
    {
        let p = d.join(format!("cut{k}.glb"));
        std::fs::write(&p, &glb[..cut]).unwrap();
        fails_at(&p, &[want]);
    }
    let mut chunk = glb.clone();
    chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    let p = d.join("chunk.glb");
    std::fs::write(&p, &chunk).unwrap();
    fails_at(&p, &["GLB chunk 0", "runs past the end"]);
    let mut version = glb.clone();
    version[4] = 1;
    let p = d.join("version.glb");
    std::fs::write(&p, &version).unwrap();
    fails_at(&p, &["GLB header", "version 1"]);
}

/// What is not drawn is said in a note, and the file still loads.
#[test]
fn ignored_features_are_notes() {
    let (d, mut doc) = asset("notes");
    doc["animations"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "channels": [], "samplers": [] }));
    doc["materials"][0]["alphaMode"] = json!("BLEND");
    doc["materials"][0]["normalTexture"]["scale"] = json!(0.5);
    doc["samplers"][0]["wrapS"] = json!(33071);
    doc["cameras"][0] = json!({ "type": "orthographic",
        "orthographic": { "xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10 } });
    // A custom attribute and an extension used but not required load.
    doc["meshes"][0]["primitives"][0]["attributes"]["_TEMPERATURE"] = json!(1);
    doc["materials"][0]["extensions"] =
        json!({ "KHR_materials_emissive_strength": { "emissiveStrength": 2 } });
    doc["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_materials_emissive_strength"]);
    let path = d.join("notes.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = load_scene(&path).unwrap();
    let notes = s.notes.join("\n");
    for want in [
        "only the first animation is played (1 ignored)",
        "materials[0]: ignored: alphaMode",
        "normalTexture: scale 0.5 ignored",
        "orthographic camera ignored",
        "no perspective camera: one framing the scene is used",
    ] {
        assert!(notes.contains(want), "`{want}` not in:\n{notes}");
    }
    // wrapS CLAMP_TO_EDGE, wrapT REPEAT (unset): per axis.
    assert_eq!(
        s.materials[0].params.addressing,
        cobble_scene::Addressing {
            u: cobble_scene::Wrap::Clamp,
            v: cobble_scene::Wrap::Repeat
        }
    );
    // The framing camera looks at the slab (over its animation: see
    // tests/load.rs, `a_framing_camera_follows_the_animation`).
    let c = &s.camera;
    assert!((c.target - glam::Vec3::new(0.0, 0.1, 0.0)).length() < 0.5);
    assert!(c.position.z > 0.5 && c.near > 0.0 && c.far > c.near);
}

/// A file without a camera whose objects are too large for any valid
/// camera to frame (the camera would stand beyond ±1e6) is an error
/// naming the file, the cameras and the box, not a loaded scene that
/// fails validation; the same file loads under a scene file's camera, and
/// an OBJ file so large fails the same way.
#[test]
fn too_large_to_frame() {
    let (d, mut doc) = asset("huge");
    doc["cameras"] = json!([]);
    if let Some(nodes) = doc["nodes"].as_array_mut() {
        for n in nodes.iter_mut() {
            n.as_object_mut().unwrap().remove("camera");
        }
    }
    doc["nodes"][0]["scale"] = json!([9e5, 9e5, 9e5]);
    let path = d.join("huge.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let e = load_scene(&path)
        .expect_err("no camera frames it")
        .to_string();
    for want in [
        path.display().to_string().as_str(),
        "cameras",
        "no perspective camera",
        "camera.position",
        "±1e6",
    ] {
        assert!(e.contains(want), "`{want}` not in: {e}");
    }
    let scene = d.join("s.toml");
    let text = "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [[objects]]\ngltf = \"huge.gltf\"\n";
    let s = parse_scene(&scene, text).expect("a scene file's camera");
    assert!(s.validate().is_ok());
    let obj = d.join("huge.obj");
    std::fs::write(
        &obj,
        "v -9e5 0 -9e5\nv 9e5 0 -9e5\nv 0 0 9e5\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let e = load_scene(&obj)
        .expect_err("no camera frames it")
        .to_string();
    for want in [
        obj.display().to_string().as_str(),
        "no camera",
        "camera.position",
    ] {
        assert!(e.contains(want), "`{want}` not in: {e}");
    }
}

/// Malformed files are input errors; valid glTF that cobble does not
/// read is unsupported, also when a scene file refers to it.
#[test]
fn error_kinds() {
    use cobble_scene::ErrorKind;
    let kind = |d: &Path, doc: &Value| {
        let path = d.join("kind.gltf");
        std::fs::write(&path, doc.to_string()).unwrap();
        load_scene(&path).unwrap_err().kind()
    };
    let (d, mut doc) = asset("kind-input");
    doc["meshes"][0]["primitives"][0]["indices"] = json!(99);
    assert_eq!(kind(&d, &doc), ErrorKind::Input);

    let (d, mut doc) = asset("kind-unsupported");
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    assert_eq!(kind(&d, &doc), ErrorKind::Unsupported);
    doc.as_object_mut().unwrap().remove("extensionsRequired");
    doc["buffers"][0]["uri"] = json!("https://example.com/slab.bin");
    assert_eq!(kind(&d, &doc), ErrorKind::Unsupported);

    let text = "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [[objects]]\ngltf = \"kind.gltf\"\n";
    let e = parse_scene(&d.join("s.toml"), text).unwrap_err();
    assert!(
        matches!(e, cobble_scene::SceneError::Referenced { .. }),
        "{e}"
    );
    assert_eq!(e.kind(), ErrorKind::Unsupported);
    let e = parse_scene(&d.join("s.toml"), "[camera]\n").unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
}

/// A primitive without TEXCOORD_0 loads (real files often have none) and
/// is drawn with its material's factors only: a variant of the material
/// without textures, said in a note, the other primitives keeping their
/// maps; a scene file's height override on that material is an error
/// naming the primitive, since a height map needs texture coordinates.
#[test]
fn primitives_without_uvs_draw_untextured() {
    let (d, mut doc) = asset("uvs");
    doc["meshes"][0]["primitives"][1]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("TEXCOORD_0");
    let path = d.join("nouv.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = load_scene(&path).unwrap();
    let notes = s.notes.join("\n");
    assert!(
        notes.contains("meshes[0].primitives[1].attributes")
            && notes.contains("mesh `Slab` has no TEXCOORD_0"),
        "{notes}"
    );
    let rim = s.objects.iter().find(|o| o.name.ends_with("/1")).unwrap();
    let top = s.objects.iter().find(|o| !o.name.ends_with("/1")).unwrap();
    let (m_rim, m_top) = (&s.materials[rim.material], &s.materials[top.material]);
    assert!(m_rim.name.ends_with("(untextured)"), "{}", m_rim.name);
    assert!(m_rim.normal.is_none() && m_rim.sources.albedo.is_none());
    assert!(rim.mesh.vertices.iter().all(|v| v.uv == [0.0, 0.0]));
    assert!(
        m_top.normal.is_some(),
        "the textured primitive keeps its maps"
    );
    // A height override on the material: an error naming the primitive.
    let base = m_rim.name.trim_end_matches(" (untextured)").to_string();
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        format!(
            "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [[objects]]\ngltf = \"nouv.gltf\"\n\
             [objects.overrides.{base}]\nheight = \"builtin:cobblestone\"\n"
        ),
    )
    .unwrap();
    let e = match load_scene(&scene) {
        Ok(_) => panic!("a height override on `{base}` loaded"),
        Err(e) => e.to_string(),
    };
    for want in [
        format!("overrides.{base}.height"),
        "meshes[0].primitives[1]".to_string(),
        "no TEXCOORD_0".to_string(),
        "s.toml".to_string(),
    ] {
        assert!(e.contains(&want), "`{want}` not in: {e}");
    }
}

/// A sampler's wrapping, per axis (MIRRORED_REPEAT on S, CLAMP_TO_EDGE on
/// T), is the material's addressing, and holds through a scene file's
/// override table (the override sets a height, not the addressing).
#[test]
fn wrapping_survives_overrides() {
    use cobble_scene::{Addressing, Wrap};
    let mixed = Addressing {
        u: Wrap::Mirror,
        v: Wrap::Clamp,
    };
    let (d, mut doc) = asset("wrap");
    doc["samplers"][0]["wrapS"] = json!(33648); // MIRRORED_REPEAT
    doc["samplers"][0]["wrapT"] = json!(33071); // CLAMP_TO_EDGE
    std::fs::write(d.join("wrap.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("wrap.gltf")).unwrap();
    let notes = s.notes.join("\n");
    assert!(!notes.contains("not supported"), "{notes}");
    let clamped: Vec<&str> = s
        .materials
        .iter()
        .filter(|m| m.params.addressing == mixed)
        .map(|m| m.name.as_str())
        .collect();
    assert!(!clamped.is_empty(), "a clamped material");
    let scene = d.join("s.toml");
    let mut text = String::from(
        "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
         [[objects]]\ngltf = \"wrap.gltf\"\n",
    );
    for name in &clamped {
        text.push_str(&format!(
            "[objects.overrides.{name}]\nheight = \"builtin:cobblestone\"\n"
        ));
    }
    std::fs::write(&scene, text).unwrap();
    let with = load_scene(&scene).unwrap();
    for name in &clamped {
        let m = with.materials.iter().find(|m| m.name == *name).unwrap();
        assert_eq!(
            m.params.addressing, mixed,
            "`{name}` keeps the sampler's wrapping under an override"
        );
        assert!(
            m.params.depth_scale > 0.0,
            "the override's height has relief"
        );
    }
}

/// glTF emission: `emissiveFactor` × `KHR_materials_emissive_strength`
/// is the material's emitted radiance; beyond cobble's limit it is
/// lowered (a note); a negative strength is an error naming it.
#[test]
fn emissive_factor_and_strength() {
    let (d, mut doc) = asset("emissive");
    doc["materials"][0]["emissiveFactor"] = json!([1.0, 0.5, 0.0]);
    doc["materials"][0]["extensions"] =
        json!({ "KHR_materials_emissive_strength": { "emissiveStrength": 4.0 } });
    doc["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_materials_emissive_strength"]);
    let path = d.join("glow.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = load_scene(&path).unwrap();
    let name = doc["materials"][0]["name"].as_str().unwrap().to_string();
    let m = s.materials.iter().find(|m| m.name == name).unwrap();
    assert_eq!(m.params.emissive, [4.0, 2.0, 0.0]);
    assert!(!s
        .notes
        .join("\n")
        .contains("ignored: KHR_materials_emissive_strength"));
    doc["materials"][0]["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] =
        json!(5000.0);
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = load_scene(&path).unwrap();
    let m = s.materials.iter().find(|m| m.name == name).unwrap();
    assert_eq!(m.params.emissive, [1000.0, 1000.0, 0.0]);
    assert!(
        s.notes.join("\n").contains("beyond cobble's limit"),
        "{:?}",
        s.notes
    );
    doc["materials"][0]["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] =
        json!(-1.0);
    fails(
        &d,
        &doc,
        &[
            "materials[0].extensions.KHR_materials_emissive_strength",
            "≥ 0",
        ],
    );
}

/// A sampler's `magFilter` NEAREST magnifies the colour maps by the
/// nearest texel; a `minFilter` other than LINEAR_MIPMAP_LINEAR is noted
/// (minification stays trilinear); a scene file's `magnify` sets the same.
#[test]
fn sampler_filters_are_read() {
    let (d, mut doc) = asset("filters");
    doc["samplers"][0]["magFilter"] = json!(9728); // NEAREST
    doc["samplers"][0]["minFilter"] = json!(9984); // NEAREST_MIPMAP_NEAREST
    std::fs::write(d.join("f.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("f.gltf")).unwrap();
    let notes = s.notes.join("\n");
    assert!(
        notes.contains("samplers[0].minFilter: NearestMipmapNearest: minified trilinearly"),
        "{notes}"
    );
    let nearest: Vec<&str> = (s.materials.iter())
        .filter(|m| m.params.magnify == cobble_scene::Filter::Nearest)
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(nearest, ["Stone"], "the textured material");
    let toml = "[camera]\nposition = [0.0, 1.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [materials.m]\nheight = \"builtin:cobblestone\"\nmagnify = \"nearest\"\n\
                [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n";
    let t = cobble_scene::parse_scene(&d.join("s.toml"), toml).unwrap();
    assert_eq!(t.materials[0].params.magnify, cobble_scene::Filter::Nearest);
    let e = cobble_scene::parse_scene(&d.join("s.toml"), &toml.replace("\"nearest\"", "\"cubic\""))
        .expect_err("cubic");
    assert!(e.to_string().contains("materials.m.magnify"), "{e}");
}

/// glTF materials are shaded with the metallic-roughness BRDF and the
/// file's factors (clamped to [0, 1]; glTF's defaults 1 and 1 where
/// absent); a non-finite factor is an error naming it; a scene file picks
/// the model with `brdf` and checks `metallic`/`roughness` ranges.
#[test]
fn metallic_roughness_factors_are_read() {
    let (d, mut doc) = asset("pbr");
    doc["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] = json!(0.25);
    doc["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = json!(0.6);
    doc["materials"][1]["pbrMetallicRoughness"]
        .as_object_mut()
        .unwrap()
        .remove("metallicFactor");
    std::fs::write(d.join("p.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("p.gltf")).unwrap();
    let by_name = |n: &str| {
        let m = s.materials.iter().find(|m| m.name == n).unwrap();
        (m.params.brdf, m.params.metallic, m.params.roughness)
    };
    use cobble_scene::Brdf::MetallicRoughness as Mr;
    assert_eq!(by_name("Stone"), (Mr, 0.25, 0.6));
    assert_eq!(by_name("Rim"), (Mr, 1.0, 1.0));
    assert!(s.materials.iter().all(|m| m.surface.is_none()));

    // The metallic-roughness texture (here the normal map's image: green
    // roughness, blue metalness) and the occlusion texture (the albedo's:
    // red) become one surface map; the strength is read.
    doc["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = json!({"index": 1});
    doc["materials"][0]["occlusionTexture"] = json!({"index": 0, "strength": 0.7});
    std::fs::write(d.join("q.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("q.gltf")).unwrap();
    let m = s.materials.iter().find(|m| m.name == "Stone").unwrap();
    let surface = m.surface.as_ref().expect("a surface map");
    let decode = |f: &str| {
        let p = d.join(f);
        cobble_scene::Rgba8Image::decode(&p, &std::fs::read(&p).unwrap()).unwrap()
    };
    let (albedo, normal) = (decode("slab_albedo.png"), decode("slab_normal.png"));
    assert_eq!(
        (surface.width, surface.height),
        (normal.width, normal.height)
    );
    for k in (0..surface.data.len() / 4).step_by(97) {
        let t = &surface.data[4 * k..4 * k + 4];
        assert_eq!(
            t,
            [
                albedo.data[4 * k],
                normal.data[4 * k + 1],
                normal.data[4 * k + 2],
                255
            ],
            "texel {k}"
        );
    }
    assert_eq!(m.params.occlusion_strength, 0.7);
    // The surface map shares the material's one UV mapping: a texture
    // whose coordinates differ from the base colour's is drawn with the
    // base colour's, and said so.
    doc["materials"][0]["occlusionTexture"]["texCoord"] = json!(1);
    std::fs::write(d.join("t.gltf"), doc.to_string()).unwrap();
    let t = load_scene(&d.join("t.gltf")).unwrap();
    let notes = t.notes.join("\n");
    assert!(
        notes.contains(
            "occlusionTexture: its texture coordinates (set or KHR_texture_transform) differ"
        ),
        "{notes}"
    );
    doc["materials"][0]["occlusionTexture"]["texCoord"] = json!(0);
    // An emissive texture is read where the factor makes it count.
    assert!(m.emissive_map.is_none());
    doc["materials"][0]["emissiveTexture"] = json!({"index": 0});
    std::fs::write(d.join("e.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("e.gltf")).unwrap();
    let m = s.materials.iter().find(|m| m.name == "Stone").unwrap();
    assert!(m.emissive_map.is_none(), "a black emissiveFactor: no map");
    doc["materials"][0]["emissiveFactor"] = json!([1.0, 0.5, 0.25]);
    std::fs::write(d.join("e.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("e.gltf")).unwrap();
    let m = s.materials.iter().find(|m| m.name == "Stone").unwrap();
    assert_eq!(m.emissive_map.as_ref().map(|e| &e.data), Some(&albedo.data));
    assert_eq!(m.params.emissive, [1.0, 0.5, 0.25]);
    assert!(!s.notes.join("\n").contains("emissiveTexture"));
    assert_eq!(m.uv_maps, cobble_scene::UvMaps::default());
    // A map's own KHR_texture_transform over the same set: its own
    // mapping of the mesh's UVs (here a shift, and a scale for the normal
    // map), without a note.
    doc["materials"][0]["emissiveTexture"]["extensions"] =
        json!({"KHR_texture_transform": {"offset": [0.5, 0.25]}});
    doc["materials"][0]["normalTexture"]["extensions"] =
        json!({"KHR_texture_transform": {"scale": [2.0, 2.0]}});
    std::fs::write(d.join("m.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("m.gltf")).unwrap();
    let m = s.materials.iter().find(|m| m.name == "Stone").unwrap();
    assert_eq!(m.uv_maps.emissive, Some([1.0, 0.0, 0.0, 1.0, 0.5, 0.25]));
    assert_eq!(m.uv_maps.normal, Some([2.0, 0.0, 0.0, 2.0, 0.0, 0.0]));
    assert_eq!((m.uv_maps.albedo, m.uv_maps.surface), (None, None));
    let notes = s.notes.join("\n");
    assert!(
        !notes.contains("emissiveTexture") && !notes.contains("normalTexture"),
        "{notes}"
    );
    doc["materials"][0]["emissiveTexture"]
        .as_object_mut()
        .unwrap()
        .remove("extensions");
    doc["materials"][0]["normalTexture"]
        .as_object_mut()
        .unwrap()
        .remove("extensions");
    // alphaMode MASK is alpha testing at its cutoff (0.5 by default);
    // BLEND is drawn opaque, with a note.
    doc["materials"][0]["alphaMode"] = json!("MASK");
    doc["materials"][1]["alphaMode"] = json!("BLEND");
    std::fs::write(d.join("a.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("a.gltf")).unwrap();
    let cutoff = |n: &str| {
        s.materials
            .iter()
            .find(|m| m.name == n)
            .unwrap()
            .params
            .alpha_cutoff
    };
    assert_eq!((cutoff("Stone"), cutoff("Rim")), (Some(0.5), None));
    assert!(s
        .notes
        .join("\n")
        .contains("alphaMode BLEND (drawn opaque)"));
    doc["materials"][0]["alphaCutoff"] = json!(0.3);
    std::fs::write(d.join("a.gltf"), doc.to_string()).unwrap();
    let s = load_scene(&d.join("a.gltf")).unwrap();
    assert_eq!(
        s.materials
            .iter()
            .find(|m| m.name == "Stone")
            .unwrap()
            .params
            .alpha_cutoff,
        Some(0.3)
    );
    let notes = s.notes.join("\n");
    assert!(!notes.contains("metallicRoughnessTexture"), "{notes}");
    let toml = "[camera]\nposition = [0.0, 1.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [materials.m]\nheight = \"builtin:cobblestone\"\nbrdf = \"metallic-roughness\"\n\
                metallic = 0.5\nroughness = 0.2\n[[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n";
    let t = cobble_scene::parse_scene(&d.join("s.toml"), toml).unwrap();
    let p = &t.materials[0].params;
    assert_eq!((p.brdf, p.metallic, p.roughness), (Mr, 0.5, 0.2));
    for (src, field) in [
        (
            toml.replace("\"metallic-roughness\"", "\"ggx\""),
            "materials.m.brdf",
        ),
        (
            toml.replace("metallic = 0.5", "metallic = 1.5"),
            "materials.m.metallic",
        ),
        (
            toml.replace("roughness = 0.2", "roughness = -0.1"),
            "materials.m.roughness",
        ),
    ] {
        let e = cobble_scene::parse_scene(&d.join("s.toml"), &src).expect_err(field);
        assert!(e.to_string().contains(field), "{e}");
    }
}

/// The skinned bar's JSON (`data/gltf/bar.gltf`), and a directory holding
/// its buffer and images.
fn bar_asset(name: &str) -> (PathBuf, Value) {
    asset_of("bar", name)
}

/// The skinned bar loads as one skinned object: the node's transform is
/// not applied, its three joints follow their node chains (the bend at
/// 1 s is 35° at each upper joint), the weights are normalised and posed
/// on the CPU the bar's top moves sideways; a framing camera sees it at
/// every time of the bend.
#[test]
fn skins_are_read() {
    let s = load_scene(&data("bar.gltf")).unwrap();
    assert_eq!(s.objects.len(), 1);
    let o = &s.objects[0];
    let skin = o.skin.as_ref().expect("skinned");
    let w = o.mesh.skin_weights.as_ref().expect("weights");
    assert_eq!(skin.joints.len(), 3);
    assert_eq!(o.transform, glam::Mat4::IDENTITY);
    assert!(o.motion.is_none());
    skin.check(&o.mesh, w).unwrap();
    assert!((s.duration() - 4.0).abs() < 1e-6, "{}", s.duration());
    let mut palette = Vec::new();
    let top = |t: f32, palette: &mut Vec<glam::Mat4>| {
        skin.matrices_at(t, palette);
        let posed = cobble_scene::skin::skin_mesh(&o.mesh, w, palette);
        posed
            .vertices
            .iter()
            .map(|v| glam::Vec3::from(v.position))
            .fold(
                glam::Vec3::splat(f32::MIN),
                |a, p| if p.y > a.y { p } else { a },
            )
    };
    let rest = top(0.0, &mut palette);
    assert!((rest.y - 2.0).abs() < 1e-5, "{rest}");
    // At rest every joint matrix is the identity (bind pose).
    for m in &palette {
        assert!(m.abs_diff_eq(glam::Mat4::IDENTITY, 1e-6), "{m}");
    }
    let bent = top(1.0, &mut palette);
    // Two joints of 35° bend the top third by 70° about z: toward -x.
    assert!(bent.x < -0.5 && bent.y < 1.9, "{bent}");
    let other = top(3.0, &mut palette);
    assert!(other.x > 0.5, "{other}");
    assert!(s.is_animated());
}

/// Broken skins are errors naming the glTF item; a skinned node whose
/// primitive has no weights is drawn rigid with a note.
#[test]
fn broken_skins() {
    let (d, mut doc) = bar_asset("skin-joint");
    doc["skins"][0]["joints"] = json!([1, 2]);
    // Vertices name joint 2 of a skin of two.
    fails(
        &d,
        &doc,
        &["meshes[0].primitives[0]", "joint 2 of a skin of 2 joints"],
    );

    let (d, mut doc) = bar_asset("skin-node");
    doc["skins"][0]["joints"] = json!([1, 2, 99]);
    fails(&d, &doc, &["skins[0].joints[2]", "does not exist"]);

    let (d, mut doc) = bar_asset("skin-missing");
    doc["nodes"][0]["skin"] = json!(3);
    fails(&d, &doc, &["nodes[0].skin", "does not exist"]);

    let (d, mut doc) = bar_asset("skin-ibm");
    // Two matrices for three joints.
    doc["accessors"][7]["count"] = json!(2);
    fails(
        &d,
        &doc,
        &["skins[0].inverseBindMatrices", "2 matrices for 3 joints"],
    );

    let (d, mut doc) = bar_asset("skin-weights");
    doc["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("WEIGHTS_0");
    fails(
        &d,
        &doc,
        &["attributes.JOINTS_0", "JOINTS_0 without WEIGHTS_0"],
    );

    let (d, mut doc) = bar_asset("skin-type");
    // Weights as signed bytes are not among glTF's types.
    doc["accessors"][5]["componentType"] = json!(5120);
    doc["accessors"][5]["normalized"] = json!(true);
    fails(&d, &doc, &["attributes.WEIGHTS_0"]);

    let (d, mut doc) = bar_asset("skin-rigid");
    let attrs = doc["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap();
    attrs.remove("WEIGHTS_0");
    attrs.remove("JOINTS_0");
    let path = d.join("rigid.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = load_scene(&path).unwrap();
    assert!(s.objects[0].skin.is_none());
    let notes = s.notes.join("\n");
    assert!(
        notes.contains("has no JOINTS_0/WEIGHTS_0: drawn unskinned"),
        "{notes}"
    );
}

/// The morphing sheet (`data/gltf/morph.gltf`): a rigid node whose mesh's
/// two targets are animated becomes a skin of one joint (the node, at
/// its translation) with the targets' weights over time; posed on the CPU
/// the dome rises by its weight.
#[test]
fn morph_targets_are_read() {
    let s = load_scene(&data("morph.gltf")).unwrap();
    let o = &s.objects[0];
    let skin = o.skin.as_ref().expect("morphed objects are posed");
    assert_eq!(skin.joints.len(), 1);
    let morph = o.mesh.morph.as_ref().expect("targets");
    assert_eq!(morph.targets.len(), 2);
    let weights = skin.morph.as_ref().expect("weights");
    let mut w = Vec::new();
    for (t, want) in [
        (0.0, [0.0, 0.0]),
        (1.0, [1.0, 0.5]),
        (1.5, [0.5, 0.75]),
        (2.0, [0.0, 1.0]),
    ] {
        weights.at(t, &mut w);
        assert!(
            (w[0] - want[0]).abs() < 1e-6 && (w[1] - want[1]).abs() < 1e-6,
            "t {t}: {w:?}"
        );
    }
    assert!((s.duration() - 3.0).abs() < 1e-6);
    let sw = o.mesh.skin_weights.as_ref().unwrap();
    let top = |t: f32| {
        cobble_scene::skin::pose(&o.mesh, sw, skin, t)
            .vertices
            .iter()
            .map(|v| v.position[1])
            .fold(f32::MIN, f32::max)
    };
    // The node lifts the sheet by 0.25; the dome adds 0.4 at weight 1.
    assert!((top(0.0) - 0.25).abs() < 1e-5, "{}", top(0.0));
    assert!((top(1.0) - 0.65).abs() < 1e-5, "{}", top(1.0));
    assert!((top(0.5) - 0.45).abs() < 1e-5, "{}", top(0.5));
}

/// Malformed morph targets are errors naming the glTF item.
#[test]
fn broken_morph_targets() {
    let asset = |name: &str| asset_of("morph", name);
    let (d, mut doc) = asset("morph-weights");
    doc["meshes"][0]["weights"] = json!([0.5]);
    fails(
        &d,
        &doc,
        &["meshes[0].weights", "1 weights for the 2 morph targets"],
    );

    let (d, mut doc) = asset("morph-count");
    // The dome's displacements for fewer vertices than the sheet has.
    doc["accessors"][5]["count"] = json!(10);
    fails(&d, &doc, &["targets[0].POSITION", "10 elements"]);

    let (d, mut doc) = asset("morph-keys");
    // Seven weight outputs for four keys of two targets.
    doc["accessors"][10]["count"] = json!(7);
    fails(&d, &doc, &["animations[0].samplers[0].output", "7 outputs"]);

    let (d, mut doc) = asset("morph-node");
    doc["nodes"][0]["weights"] = json!([1.0, 2.0, 3.0]);
    fails(&d, &doc, &["nodes[0].weights", "3 weights"]);
}
