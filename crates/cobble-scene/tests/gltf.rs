//! glTF loading from the committed asset (`data/gltf/`, written by
//! `tools/gltfgen`): the same scene from `.gltf` + `.bin`, `.glb` and
//! `data:` URIs; the node hierarchy and the animation sampled at chosen
//! times against values worked out by hand; materials, camera and lights;
//! a TOML scene including the asset with a height override; and the
//! normal-map reading of OBJ/MTL `bump` maps.

use std::path::{Path, PathBuf};

use cobble_scene::anim::Interpolation;
use cobble_scene::{load_scene, parse_scene, LightKind, Mesh, Scene};
use glam::{Mat4, Quat, Vec3};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(rel)
}

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("gltf")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn close(a: f32, b: f32, what: &str) {
    assert!((a - b).abs() < 1e-5, "{what}: {a} vs {b}");
}

fn close_mat(a: Mat4, b: Mat4, what: &str) {
    for (x, y) in a.to_cols_array().iter().zip(b.to_cols_array()) {
        assert!((x - y).abs() < 1e-5, "{what}:\n{a}\nvs\n{b}");
    }
}

fn slab(scene: &Scene) -> (&cobble_scene::Object, &cobble_scene::Object) {
    let find = |name: &str| {
        scene
            .objects
            .iter()
            .find(|o| o.name == name || o.name.ends_with(&format!("/{name}")))
            .unwrap_or_else(|| panic!("no object {name}"))
    };
    (find("Slab/0"), find("Slab/1"))
}

/// The cubic Hermite basis at s (h00, h10, h01, h11).
fn hermite(s: f32) -> [f32; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}

/// The slab's world matrix at `t`, from the keys in tools/gltfgen.
fn expected_world(t: f32) -> Mat4 {
    let u = t.rem_euclid(2.0);
    let u = if t > 0.0 && u == 0.0 { 2.0 } else { u };
    // Root: LINEAR translation (0, 0.1, 0) → (0, 0.3, 0) over 2 s.
    let root = Mat4::from_translation(Vec3::new(0.0, 0.1 + 0.1 * u, 0.0));
    // Slab: CUBICSPLINE rotation from identity to 90° about y, zero
    // tangents; CUBICSPLINE translation x from 0 to 0.4 with out-tangent
    // 0.5/s at the first key and in-tangent 0.5/s at the second (× 2 s);
    // STEP scale (1, 1, 1) then (1.2, 1, 1.2) from 1 s.
    let [h00, h10, h01, h11] = hermite(u / 2.0);
    let q1 = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let q = (Quat::IDENTITY * h00 + q1 * h01).normalize();
    let x = h10 * 0.5 * 2.0 + h01 * 0.4 + h11 * 0.5 * 2.0;
    let s = if u < 1.0 {
        Vec3::ONE
    } else {
        Vec3::new(1.2, 1.0, 1.2)
    };
    root * Mat4::from_scale_rotation_translation(s, q, Vec3::new(x, 0.0, 0.0))
}

#[test]
fn the_asset_loads_as_a_whole_scene() {
    let scene = load_scene(&data("gltf/slab.gltf")).unwrap();
    let (top, rim) = slab(&scene);
    assert_eq!(scene.objects.len(), 2);

    // Hierarchy: Root → Slab, flattened root first.
    for o in [top, rim] {
        let m = o.motion.as_ref().expect("animated");
        assert_eq!(m.nodes.len(), 2);
        assert_eq!(m.nodes[0].rest.translation, Vec3::new(0.0, 0.1, 0.0));
        assert_eq!(m.nodes[1].rest.translation, Vec3::ZERO);
        assert!(m.nodes[0].translation.is_some() && m.nodes[0].rotation.is_none());
        let slab = &m.nodes[1];
        assert_eq!(
            slab.rotation.as_ref().unwrap().interpolation(),
            Interpolation::Cubic
        );
        assert_eq!(
            slab.scale.as_ref().unwrap().interpolation(),
            Interpolation::Step
        );
        assert_eq!(
            o.transform,
            o.transform_at(0.0),
            "transform is the t = 0 pose"
        );
    }
    assert_eq!(scene.duration(), 2.0);
    assert!(scene.is_animated());

    // Samples worked out by hand (see `expected_world`), and the loop:
    // every channel repeats with the animation's 2 s, the 1 s scale track
    // included.
    let m = top.motion.as_ref().unwrap();
    close(m.nodes[0].at(1.0).translation.y, 0.2, "root y at 1 s");
    close(m.nodes[1].at(0.5).translation.x, 0.15625, "slab x at 0.5 s");
    close(m.nodes[1].at(1.0).translation.x, 0.2, "slab x at 1 s");
    close(m.nodes[1].at(1.5).translation.x, 0.24375, "slab x at 1.5 s");
    let half = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
    assert!(m.nodes[1].at(1.0).rotation.dot(half).abs() > 1.0 - 1e-6);
    close(m.nodes[1].at(2.5).scale.x, 1.0, "scale wraps at 2 s");
    close(m.nodes[1].at(3.5).scale.x, 1.2, "scale at 3.5 s");
    for t in [0.0, 0.25, 0.5, 1.0, 1.5, 1.999, 2.0, 2.5, 3.0, 4.75] {
        close_mat(top.transform_at(t), expected_world(t), &format!("t = {t}"));
        close_mat(rim.transform_at(t), expected_world(t), &format!("t = {t}"));
    }

    // The top keeps the file's tangents, which are MikkTSpace's.
    assert_eq!(top.mesh.vertices.len(), 4);
    assert!(top
        .mesh
        .vertices
        .iter()
        .all(|v| v.tangent == [1.0, 0.0, 0.0, -1.0] && v.normal == [0.0, 1.0, 0.0]));
    let mut mikk = Mesh {
        vertices: top.mesh.vertices.clone(),
        indices: top.mesh.indices.clone(),
        ..Default::default()
    };
    mikk.generate_tangents();
    for v in &mikk.vertices {
        for c in 0..4 {
            close(v.tangent[c], [1.0, 0.0, 0.0, -1.0][c], "MikkTSpace tangent");
        }
    }
    // The rim has neither: flat normals facing out, MikkTSpace tangents.
    assert_eq!(rim.mesh.indices.len(), 48);
    for t in rim.mesh.indices.chunks(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| rim.mesh.vertices[i as usize]);
        let face = (Vec3::from(b.position) - Vec3::from(a.position))
            .cross(Vec3::from(c.position) - Vec3::from(a.position))
            .normalize();
        let centre =
            (Vec3::from(a.position) + Vec3::from(b.position) + Vec3::from(c.position)) / 3.0;
        for v in [a, b, c] {
            let n = Vec3::from(v.normal);
            assert!(n.dot(face) > 1.0 - 1e-5, "flat normal");
            assert!(n.dot(Vec3::new(centre.x, 0.0, centre.z)) > 0.0, "faces out");
            let tn = Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
            assert!(tn.dot(n).abs() < 1e-4 && v.tangent[3].abs() == 1.0);
        }
    }

    // Materials: Stone = albedo × factor and the normal map; Rim = its
    // factor as a 1×1 albedo; both flat (depth scale 0).
    let stone = &scene.materials[top.material];
    let rim_m = &scene.materials[rim.material];
    assert_eq!((stone.name.as_str(), rim_m.name.as_str()), ("Stone", "Rim"));
    for m in [stone, rim_m] {
        assert_eq!((m.height.width, m.height.height), (1, 1));
        assert_eq!(m.heights(), vec![1.0]);
        assert_eq!(m.params.depth_scale, 0.0);
    }
    let normal = stone.normal.as_ref().unwrap();
    assert_eq!((normal.width, normal.height), (128, 128));
    let albedo = stone.albedo.as_ref().unwrap();
    let raw = image::load_from_memory(&std::fs::read(data("gltf/slab_albedo.png")).unwrap())
        .unwrap()
        .to_rgba8();
    let srgb = |c: u8, f: f32| {
        let l = c as f32 / 255.0;
        let l = if l <= 0.04045 {
            l / 12.92
        } else {
            ((l + 0.055) / 1.055).powf(2.4)
        } * f;
        let s = if l <= 0.0031308 {
            l * 12.92
        } else {
            1.055 * l.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    for (k, f) in [0.9f32, 0.85, 0.8].iter().enumerate() {
        assert_eq!(
            albedo.data[k],
            srgb(raw.as_raw()[k], *f),
            "tinted channel {k}"
        );
    }
    let rim_albedo = rim_m.albedo.as_ref().unwrap();
    assert_eq!(
        (rim_albedo.width, &rim_albedo.data[..]),
        (
            1,
            &[srgb(255, 0.35), srgb(255, 0.33), srgb(255, 0.3), 255][..]
        )
    );
    assert!(rim_m.normal.is_none());

    // Camera: the node at (0, 1.2, 2.4) turned to look at the origin.
    let c = &scene.camera;
    assert!((c.position - Vec3::new(0.0, 1.2, 2.4)).length() < 1e-5);
    let view = (c.target - c.position).normalize();
    assert!(view.dot(-c.position.normalize()) > 1.0 - 1e-5, "{view}");
    close(c.fov_y_deg, 0.7f32.to_degrees(), "fov");
    assert_eq!((c.near, c.far), (0.05, 50.0));

    // The sun, and the point lamp at its node's (1, 1, 1); the lamp has
    // no range, so one is derived from its exposed intensity (a note).
    // Intensities are lux and candela, exposed together: their ratio is
    // the file's (docs/lighting.md, "Photometric units").
    assert_eq!(scene.lights.len(), 2);
    let sun = &scene.lights[0];
    assert_eq!(sun.kind, LightKind::Directional);
    assert!(sun.direction.dot(Vec3::new(-0.5, 0.8, 0.6).normalize()) > 1.0 - 1e-5);
    assert_eq!(
        (sun.color, sun.range, sun.shadows),
        (Vec3::new(1.0, 0.95, 0.85), f32::INFINITY, true)
    );
    let lamp = &scene.lights[1];
    assert_eq!(lamp.kind, LightKind::Point);
    assert_eq!((lamp.position, lamp.color), (Vec3::ONE, Vec3::ONE));
    close(sun.intensity / lamp.intensity, 1.1 / 5.0, "sun / lamp");
    close(lamp.range, (lamp.intensity / 0.005).sqrt(), "lamp range");
    let notes = scene.notes.join("\n");
    assert!(
        notes.contains("intensities in lux and candela, exposed at EV100"),
        "{notes}"
    );
    assert!(notes.contains("no range (infinite)"), "{notes}");
    assert!(notes.contains("slab.gltf"), "{notes}");
    assert!(
        notes.contains("materials Stone, Rim: no height map"),
        "{notes}"
    );
}

/// The three ways to hold the same bytes give the same scene.
#[test]
fn gltf_glb_and_data_uris_agree() {
    let a = load_scene(&data("gltf/slab.gltf")).unwrap();
    let b = load_scene(&data("gltf/slab.glb")).unwrap();
    let d = dir("data-uri");
    let encode = |bytes: &[u8]| {
        const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes.chunks(3) {
            let n = (c[0] as u32) << 16
                | (*c.get(1).unwrap_or(&0) as u32) << 8
                | *c.get(2).unwrap_or(&0) as u32;
            for k in 0..4 {
                if k <= c.len() {
                    out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    };
    let mut text = std::fs::read_to_string(data("gltf/slab.gltf")).unwrap();
    for (file, mime) in [
        ("slab.bin", "application/octet-stream"),
        ("slab_albedo.png", "image/png"),
        ("slab_normal.png", "image/png"),
    ] {
        let bytes = std::fs::read(data(&format!("gltf/{file}"))).unwrap();
        let uri = format!("data:{mime};base64,{}", encode(&bytes));
        text = text.replace(&format!("\"{file}\""), &format!("\"{uri}\""));
    }
    std::fs::write(d.join("embedded.gltf"), &text).unwrap();
    let c = load_scene(&d.join("embedded.gltf")).unwrap();
    for other in [&b, &c] {
        assert_eq!(a.objects.len(), other.objects.len());
        for (x, y) in a.objects.iter().zip(&other.objects) {
            assert_eq!(x.name, y.name);
            assert_eq!(x.mesh.vertices, y.mesh.vertices);
            assert_eq!(x.mesh.indices, y.mesh.indices);
            assert_eq!(x.transform, y.transform);
            assert_eq!(x.motion, y.motion);
        }
        for (x, y) in a.materials.iter().zip(&other.materials) {
            assert_eq!(
                (&x.name, &x.albedo, &x.normal),
                (&y.name, &y.albedo, &y.normal)
            );
        }
        assert_eq!(a.camera, other.camera);
        assert_eq!(a.lights, other.lights);
    }
}

#[test]
fn a_scene_file_includes_the_asset_with_a_height_override() {
    let scene = load_scene(&data("scenes/gltf-slab.toml")).unwrap();
    let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["ground", "slab/Slab/0", "slab/Slab/1"]);
    let (top, rim) = slab(&scene);
    let stone = &scene.materials[top.material];
    assert_eq!(stone.name, "Stone");
    assert_eq!((stone.height.width, stone.height.height), (512, 512));
    assert_eq!(stone.params.depth_scale, 0.04);
    assert!(
        stone.normal.is_some() && stone.albedo.is_some(),
        "kept from the glTF"
    );
    let src = stone.sources.height.as_ref().unwrap();
    assert_eq!(
        (src.field.as_str(), src.file.as_str()),
        ("objects[1].overrides.Stone.height", "builtin:cobblestone")
    );
    assert!(stone
        .sources
        .normal
        .as_ref()
        .unwrap()
        .field
        .contains("normalTexture"));
    let rim_m = &scene.materials[rim.material];
    assert_eq!(
        (rim_m.name.as_str(), rim_m.params.depth_scale),
        ("Rim", 0.0)
    );
    // The scene's camera and light, not the file's.
    assert_eq!(scene.camera.position, Vec3::new(0.0, 1.1, 2.0));
    assert_eq!(scene.lights.len(), 1);
    assert!(scene.notes.iter().any(|n| n.contains("not used")));
    assert!(
        scene
            .notes
            .iter()
            .any(|n| n.contains("materials Rim: no height map")),
        "{:?}",
        scene.notes
    );
}

/// `translate`, `rotate`, `scale` and `tiling` place the whole glTF scene.
#[test]
fn an_included_asset_is_placed_by_its_object() {
    let d = data("scenes");
    let text = r#"
[camera]
position = [0.0, 1.0, 2.0]
target = [0.0, 0.0, 0.0]
[[objects]]
gltf = "../gltf/slab.gltf"
translate = [1.0, 0.0, -2.0]
rotate = [0.0, 90.0, 0.0]
scale = 2.0
tiling = 3
"#;
    let scene = parse_scene(&d.join("inline.toml"), text).unwrap();
    let (top, _) = slab(&scene);
    let place = Mat4::from_scale_rotation_translation(
        Vec3::splat(2.0),
        Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        Vec3::new(1.0, 0.0, -2.0),
    );
    for t in [0.0, 0.7, 1.5] {
        close_mat(top.transform_at(t), place * expected_world(t), "placed");
    }
    assert_eq!(top.uv_max, 3.0);
    assert_eq!(top.mesh.vertices[3].uv, [3.0, 3.0]);
    // Without overrides, every material is the glTF's, flat.
    assert!(scene.materials.iter().all(|m| m.params.depth_scale == 0.0));
}

#[test]
fn include_errors_name_the_field() {
    let d = data("scenes");
    let base = "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n[[objects]]\n";
    for (object, want) in [
        (
            "gltf = \"../gltf/slab.glb\"\n[objects.overrides.Nope]\nheight = \"builtin:cobblestone\"\n",
            &["`objects[0].overrides.Nope`", "no material `Nope` is used", "Stone, Rim"][..],
        ),
        (
            "gltf = \"../gltf/slab.glb\"\noverrides = { depth_scale = 0.1 }\n",
            &["`objects[0].overrides`", "tables per glTF material name"],
        ),
        (
            "gltf = \"../gltf/slab.glb\"\nmesh = \"plane\"\n",
            &["`objects[0].mesh`", "not for a `gltf` object"],
        ),
        (
            "mesh = \"../meshes/vase.obj\"\n[objects.overrides.Stone]\nheight = \"h.png\"\n",
            &["`objects[0].overrides.Stone`", "not a material key"],
        ),
        (
            "gltf = \"../gltf/slab.glb\"\n[objects.overrides.Stone]\ndepth_scale = 7.0\n",
            &["`objects[0].overrides.Stone.depth_scale`", "must be in [0, 1]"],
        ),
        (
            "gltf = \"../gltf/slab.glb\"\n[objects.overrides.Stone]\nheight = \"gone.png\"\n",
            &["`objects[0].overrides.Stone.height`", "gone.png"],
        ),
        (
            "gltf = \"../gltf/gone.glb\"\n",
            &["`objects[0].gltf`", "gone.glb", "cannot read"],
        ),
        (
            "overrides = { depht_scale = 0.1 }\nmesh = \"../meshes/vase.obj\"\n",
            &["objects[0].overrides.depht_scale", "not a material key"],
        ),
        (
            "name = \"x\"\n",
            &["`objects[0].mesh`", "missing"],
        ),
    ] {
        let text = format!("{base}{object}");
        let e = parse_scene(&d.join("inline.toml"), &text)
            .err()
            .unwrap_or_else(|| panic!("accepted:\n{text}"))
            .to_string();
        assert!(e.contains("inline.toml"), "{e}");
        for w in want {
            assert!(e.contains(w), "`{w}` not in: {e}");
        }
    }
}

/// A tangent-space normal map as PNG bytes: bumps in the OpenGL convention.
fn normal_png(d: &Path, name: &str) -> PathBuf {
    let img = image::RgbImage::from_fn(32, 32, |i, j| {
        let (x, y) = (
            (i as f32 / 32.0 * std::f32::consts::TAU).sin() * 0.4,
            (j as f32 / 32.0 * std::f32::consts::TAU).cos() * 0.4,
        );
        let n = Vec3::new(x, y, 1.0).normalize();
        let c = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
        image::Rgb([c(n.x), c(n.y), c(n.z)])
    });
    let p = d.join(name);
    img.save(&p).unwrap();
    p
}

const QUAD_OBJ: &str = "mtllib m.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\nusemtl m\nf 1/1/1 4/4/1 3/3/1 2/2/1\n";

fn obj_scene(d: &Path, mtl: &str, overrides: &str) -> Result<Scene, cobble_scene::SceneError> {
    std::fs::write(d.join("q.obj"), QUAD_OBJ).unwrap();
    std::fs::write(d.join("m.mtl"), mtl).unwrap();
    let text = format!(
        "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
         [[objects]]\nmesh = \"q.obj\"\n{overrides}"
    );
    parse_scene(&d.join("s.toml"), &text)
}

/// Blender's OBJ exporter writes a normal map as `map_Bump -bm 1.0`: it is
/// taken as the normal map (height flat, depth scale 0, a note), while a
/// grey bump stays a height map and explicit keys win.
#[test]
fn obj_bump_maps_that_are_normal_maps() {
    let d = dir("bump");
    normal_png(&d, "n.png");
    image::GrayImage::from_fn(16, 16, |i, _| image::Luma([(i * 16) as u8]))
        .save(d.join("h.png"))
        .unwrap();

    let s = obj_scene(&d, "newmtl m\nmap_Bump -bm 1.0 n.png\n", "").unwrap();
    let m = &s.materials[0];
    assert_eq!((m.normal.as_ref().unwrap().width, m.height.width), (32, 1));
    assert_eq!((m.heights(), m.params.depth_scale), (vec![1.0], 0.0));
    let src = m.sources.normal.as_ref().unwrap();
    assert!(src.file.ends_with("n.png") && m.sources.height.is_none());
    let notes = s.notes.join("\n");
    assert!(
        notes.contains("m.mtl:2") && notes.contains("looks like a tangent-space normal map"),
        "{notes}"
    );

    // A grey bump is a height map, with its -bm.
    let s = obj_scene(&d, "newmtl m\nbump -bm 0.03 h.png\n", "").unwrap();
    let m = &s.materials[0];
    assert_eq!((m.height.width, m.params.depth_scale), (16, 0.03));
    assert!(m.normal.is_none());

    // `disp` is a height map whatever it looks like.
    let s = obj_scene(&d, "newmtl m\ndisp n.png\n", "").unwrap();
    assert_eq!(s.materials[0].height.width, 32);
    assert!(s.materials[0].normal.is_none());

    // `norm` names the normal map: the normal-looking bump is not used.
    normal_png(&d, "other.png");
    let s = obj_scene(&d, "newmtl m\nnorm other.png\nmap_Bump n.png\n", "").unwrap();
    let m = &s.materials[0];
    assert!(m
        .sources
        .normal
        .as_ref()
        .unwrap()
        .file
        .ends_with("other.png"));
    assert_eq!(m.height.width, 1);
    assert!(s.notes.join("\n").contains("names the normal map"));

    // Scene keys are authoritative: overrides.height is a height map, as
    // written, and an overridden depth scale holds on a flat height.
    let s = obj_scene(
        &d,
        "newmtl m\nmap_Bump n.png\n",
        "overrides = { height = \"n.png\" }\n",
    )
    .unwrap();
    assert_eq!(s.materials[0].height.width, 32);
    assert!(s.materials[0].normal.is_none());
    let s = obj_scene(
        &d,
        "newmtl m\nmap_Bump -bm 0.5 n.png\n",
        "overrides = { depth_scale = 0.02 }\n",
    )
    .unwrap();
    assert_eq!(s.materials[0].params.depth_scale, 0.02);
}

/// The statistics rule on its own.
#[test]
fn normal_map_statistics() {
    use cobble_scene::images::looks_like_normal_map;
    use cobble_scene::Rgba8Image;
    let solid = |rgb: [u8; 3]| Rgba8Image {
        width: 2,
        height: 2,
        data: [rgb[0], rgb[1], rgb[2], 255].repeat(4),
    };
    assert!(looks_like_normal_map(&solid([128, 128, 255])));
    assert!(looks_like_normal_map(&solid([150, 110, 230])));
    assert!(!looks_like_normal_map(&solid([128, 128, 128])), "grey");
    assert!(!looks_like_normal_map(&solid([255, 255, 255])), "white");
    assert!(
        !looks_like_normal_map(&solid([128, 128, 180])),
        "blue too low"
    );
    assert!(!looks_like_normal_map(&solid([200, 128, 255])), "red off");
}

/// A file's tangents, written as the glTF specification defines them
/// (`T = ∂P/∂u`; the bitangent `cross(N, T) · w` is the normal map's +Y,
/// image-up, i.e. toward decreasing `v`), load as the same tangent frame
/// MikkTSpace gives the same mesh without them: two quads, the left one's
/// `u` mirrored (u = |x|), so both handednesses occur. The tangents are
/// derived here from each triangle's positions and UVs, independently of
/// the loader and of MikkTSpace.
#[test]
fn file_tangents_are_the_generated_frame() {
    let d = dir("tangents");
    // Two quads on y = 0 (normal +y), x in [-1, 0] and [0, 1], z in [0, 1];
    // u = |x|, v = z.
    let mut pos: Vec<[f32; 3]> = Vec::new();
    let mut uv: Vec<[f32; 2]> = Vec::new();
    let mut idx: Vec<u16> = Vec::new();
    for side in [-1.0f32, 1.0] {
        let base = pos.len() as u16;
        for (x, z) in [(0.0, 0.0), (side, 0.0), (0.0, 1.0), (side, 1.0)] {
            pos.push([x, 0.0, z]);
            uv.push([x * side, z]);
        }
        // Counter-clockwise seen from +y for both quads.
        let tri = if side > 0.0 {
            [0, 2, 1, 1, 2, 3]
        } else {
            [0, 1, 2, 1, 3, 2]
        };
        idx.extend(tri.iter().map(|k| base + k));
    }
    let n = Vec3::Y;
    let mut tangents = vec![[0.0f32; 4]; pos.len()];
    for t in idx.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let (p0, p1, p2) = (Vec3::from(pos[a]), Vec3::from(pos[b]), Vec3::from(pos[c]));
        let (e1, e2) = (p1 - p0, p2 - p0);
        let (du1, dv1) = (uv[b][0] - uv[a][0], uv[b][1] - uv[a][1]);
        let (du2, dv2) = (uv[c][0] - uv[a][0], uv[c][1] - uv[a][1]);
        let r = 1.0 / (du1 * dv2 - du2 * dv1);
        let dpdu = (e1 * dv2 - e2 * dv1) * r;
        let dpdv = (e2 * du1 - e1 * du2) * r;
        let tn = dpdu.normalize();
        let w = if n.cross(tn).dot(-dpdv) > 0.0 {
            1.0
        } else {
            -1.0
        };
        for k in [a, b, c] {
            tangents[k] = [tn.x, tn.y, tn.z, w];
        }
    }
    let mut bin: Vec<u8> = Vec::new();
    let mut view = |bytes: Vec<u8>| {
        let offset = bin.len();
        bin.extend(bytes);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        (offset, bin.len() - offset)
    };
    let f = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let views = [
        view(f(pos.as_flattened())),
        view(f(&vec![[0.0f32, 1.0, 0.0]; pos.len()].concat())),
        view(f(tangents.as_flattened())),
        view(f(uv.as_flattened())),
        view(idx.iter().flat_map(|i| i.to_le_bytes()).collect()),
    ];
    std::fs::write(d.join("quads.bin"), &bin).unwrap();
    let views_json: Vec<serde_json::Value> = views
        .iter()
        .map(|(o, l)| serde_json::json!({"buffer": 0, "byteOffset": o, "byteLength": l}))
        .collect();
    let count = pos.len();
    let doc = |with_tangents: bool| {
        let mut attributes = serde_json::json!({"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 3});
        if with_tangents {
            attributes["TANGENT"] = serde_json::json!(2);
        }
        serde_json::json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "name": "quads"}],
            "meshes": [{"primitives": [{"attributes": attributes, "indices": 4}]}],
            "buffers": [{"uri": "quads.bin", "byteLength": bin.len()}],
            "bufferViews": views_json,
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
                 "min": [-1.0, 0.0, 0.0], "max": [1.0, 0.0, 1.0]},
                {"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC3"},
                {"bufferView": 2, "componentType": 5126, "count": count, "type": "VEC4"},
                {"bufferView": 3, "componentType": 5126, "count": count, "type": "VEC2"},
                {"bufferView": 4, "componentType": 5123, "count": idx.len(), "type": "SCALAR"}
            ]
        })
    };
    let load = |name: &str, with: bool| {
        let path = d.join(name);
        std::fs::write(&path, doc(with).to_string()).unwrap();
        let scene = load_scene(&path).unwrap();
        scene.objects[0].mesh.clone()
    };
    let (file, mikk) = (load("with.gltf", true), load("without.gltf", false));
    assert!(
        file.vertices.iter().any(|v| v.tangent[3] > 0.0)
            && file.vertices.iter().any(|v| v.tangent[3] < 0.0),
        "both handednesses"
    );
    // The vertices on the mirror seam (x = 0, u = 0) exist once per quad,
    // with opposite tangents: a vertex is matched by position, UV and
    // tangent direction, and then its handedness must agree.
    for v in &file.vertices {
        let m = mikk
            .vertices
            .iter()
            .find(|m| {
                m.position == v.position
                    && m.uv == v.uv
                    && (0..3).all(|c| (m.tangent[c] - v.tangent[c]).abs() < 1e-5)
            })
            .unwrap_or_else(|| panic!("no MikkTSpace vertex with the file's tangent: {v:?}"));
        assert_eq!(v.tangent[3], m.tangent[3], "handedness at {:?}", v.position);
    }
}

/// The asset's glTF JSON in a fresh directory with its buffer and images,
/// changed by `edit`, loaded as a whole scene.
fn edited_asset(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> Result<Scene, String> {
    let d = dir(name);
    for f in ["slab.bin", "slab_albedo.png", "slab_normal.png"] {
        std::fs::copy(data(&format!("gltf/{f}")), d.join(f)).unwrap();
    }
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("gltf/slab.gltf")).unwrap()).unwrap();
    edit(&mut doc);
    let path = d.join("t.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    load_scene(&path).map_err(|e| e.to_string())
}

/// KHR_texture_transform's T · R · S on a UV, in f64 (the specification's
/// matrix, independent of the loader's).
fn transformed(uv: [f32; 2], offset: [f64; 2], rotation: f64, scale: [f64; 2]) -> [f64; 2] {
    let (s, c) = rotation.sin_cos();
    let (u, v) = (uv[0] as f64 * scale[0], uv[1] as f64 * scale[1]);
    [c * u + s * v + offset[0], -s * u + c * v + offset[1]]
}

/// `KHR_texture_transform` on both of Stone's textures maps the slab
/// top's UVs (offset, rotation, scale; `texCoord` picks the set), and the
/// tangents become MikkTSpace's of the mapped UVs (the file's follow the
/// unmapped ones); textures that disagree keep the base colour's mapping
/// with a note; a set the primitive lacks draws it untextured.
#[test]
fn texture_transform_and_tex_coord_map_the_uvs() {
    let plain = load_scene(&data("gltf/slab.gltf")).unwrap();
    let (top, _) = slab(&plain);
    let xf = serde_json::json!({"offset": [0.1, 0.2], "rotation": 0.3, "scale": [2.0, 0.5]});
    let both = |doc: &mut serde_json::Value, a: serde_json::Value, b: serde_json::Value| {
        let m = &mut doc["materials"][0];
        m["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
            serde_json::json!({"KHR_texture_transform": a});
        m["normalTexture"]["extensions"] = serde_json::json!({"KHR_texture_transform": b});
        doc["extensionsUsed"]
            .as_array_mut()
            .unwrap()
            .push("KHR_texture_transform".into());
    };
    // Required by the file: cobble reads it, so it loads.
    let s = edited_asset("uv-transform", |d| {
        both(d, xf.clone(), xf.clone());
        d["extensionsRequired"] = serde_json::json!(["KHR_texture_transform"]);
    })
    .unwrap();
    let (t, _) = slab(&s);
    // (Generating tangents may order the vertices differently: matched
    // by position.)
    let maps_to = |f: &dyn Fn([f32; 2]) -> [f64; 2], t: &cobble_scene::Object| {
        assert_eq!(t.mesh.vertices.len(), top.mesh.vertices.len());
        for b in &t.mesh.vertices {
            let ok = top.mesh.vertices.iter().any(|a| {
                let want = f(a.uv);
                a.position == b.position && (0..2).all(|k| (b.uv[k] as f64 - want[k]).abs() < 1e-5)
            });
            assert!(ok, "{:?} at {:?}", b.uv, b.position);
        }
    };
    maps_to(&|uv| transformed(uv, [0.1, 0.2], 0.3, [2.0, 0.5]), t);
    let mut mikk = (*t.mesh).clone();
    mikk.generate_tangents();
    assert_eq!(mikk.vertices, t.mesh.vertices, "tangents of the mapped UVs");
    let notes = s.notes.join("\n");
    assert!(
        notes.contains("KHR_texture_transform turns the texture axes"),
        "{notes}"
    );
    assert!(!notes.contains("extensionsUsed: ignored"), "{notes}");

    // Different mappings of one set: the mesh's UVs follow the base
    // colour's; the normal map gets its own mapping of them, which takes
    // the mesh's UVs to its own transform of the file's, without a note.
    let other = serde_json::json!({"offset": [0.5, 0.0]});
    let s = edited_asset("uv-differ", |d| both(d, other.clone(), xf.clone())).unwrap();
    let (t, _) = slab(&s);
    maps_to(&|uv| [uv[0] as f64 + 0.5, uv[1] as f64], t);
    let notes = s.notes.join("\n");
    assert!(
        !notes.contains("normalTexture: its texture coordinates"),
        "{notes}"
    );
    let stone = s.materials.iter().find(|m| m.name == "Stone").unwrap();
    let [a, b, c, d, e, f] = stone.uv_maps.normal.expect("the normal map's own mapping");
    for uv in [[0.0f32, 0.0], [1.0, 0.0], [0.25, 0.75]] {
        let mesh = [uv[0] + 0.5, uv[1]];
        let got = [a * mesh[0] + b * mesh[1] + e, c * mesh[0] + d * mesh[1] + f];
        let want = transformed(uv, [0.1, 0.2], 0.3, [2.0, 0.5]);
        for k in 0..2 {
            assert!(
                (got[k] as f64 - want[k]).abs() < 1e-5,
                "{uv:?}: {got:?} vs {want:?}"
            );
        }
    }

    // texCoord 1 (set by the extension over the reference's 0) reads
    // TEXCOORD_1, here the same accessor as TEXCOORD_0.
    let set1 = serde_json::json!({"texCoord": 1, "offset": [0.0, 0.25]});
    let s = edited_asset("uv-set1", |d| {
        both(d, set1.clone(), set1.clone());
        let attrs = &mut d["meshes"][0]["primitives"][0]["attributes"];
        attrs["TEXCOORD_1"] = attrs["TEXCOORD_0"].clone();
        attrs.as_object_mut().unwrap().remove("TEXCOORD_0");
    })
    .unwrap();
    let (t, _) = slab(&s);
    maps_to(&|uv| [uv[0] as f64, uv[1] as f64 + 0.25], t);
    // Without TEXCOORD_1 the primitive has no texture coordinates.
    let s = edited_asset("uv-set1-missing", |d| both(d, set1.clone(), set1.clone())).unwrap();
    let notes = s.notes.join("\n");
    assert!(notes.contains("has no TEXCOORD_1"), "{notes}");
    assert!(s.materials.iter().any(|m| m.name == "Stone (untextured)"));

    // A malformed transform is an error naming it.
    let e = edited_asset("uv-bad", |d| {
        both(d, serde_json::json!({"rotation": "x"}), xf.clone())
    })
    .expect_err("refused");
    assert!(
        e.contains(
            "materials[0].pbrMetallicRoughness.baseColorTexture.extensions.KHR_texture_transform"
        ),
        "{e}"
    );
}
