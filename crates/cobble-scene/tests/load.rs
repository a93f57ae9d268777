//! Scene loading from the data files: MTL materials and per-object overrides.

use std::path::Path;

#[test]
fn obj_mtl_material_with_overrides() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes");
    let text = r#"
[camera]
position = [0.0, 1.0, 2.0]
target = [0.0, 0.5, 0.0]
[[lights]]
direction = [0.0, 1.0, 0.0]
[[objects]]
mesh = "../meshes/vase.obj"
overrides = { depth_scale = 0.07, shadows = false }
"#;
    let scene = cobble_scene::parse_scene(&dir.join("inline.toml"), text).unwrap();
    let m = &scene.materials[scene.objects[0].material];
    assert_eq!(m.name, "vase");
    assert_eq!(
        m.params.depth_scale, 0.07,
        "override replaces the MTL's -bm 0.03"
    );
    assert!(!m.params.shadows);
    assert!(m.albedo.is_some(), "map_Kd kept from the MTL");
    assert_eq!(
        (m.height.width, m.height.height),
        (512, 512),
        "disp map loaded"
    );
    let mesh = &scene.objects[0].mesh;
    assert!(mesh.vertices.iter().all(|v| v.tangent[3].abs() == 1.0));
}

#[test]
fn every_data_scene_loads() {
    for dir in [
        "../../data/scenes",
        "../../data/hardcases",
        "../../data/scaling",
    ] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let s = cobble_scene::load_scene(&p).unwrap_or_else(|e| panic!("{e}"));
                assert!(!s.objects.is_empty());
            }
        }
    }
}

/// A key of one built-in shape on another mesh (`size` is the plane's,
/// `minor_radius` the torus's) is refused naming the key, as unknown keys
/// are, instead of being ignored.
#[test]
fn shape_keys_of_another_mesh_name_the_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes");
    let scene = |object: &str| {
        format!(
            "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [[lights]]\ndirection = [0.0, 1.0, 0.0]\n\
             [materials.m]\nheight = \"builtin:cobblestone\"\n\
             [[objects]]\nmaterial = \"m\"\n{object}\n"
        )
    };
    for (object, field) in [
        ("mesh = \"sphere\"\nsize = 3", "objects[0].size"),
        ("mesh = \"cube\"\nsize = 3", "objects[0].size"),
        (
            "mesh = \"plane\"\nminor_radius = 0.2",
            "objects[0].minor_radius",
        ),
        (
            "mesh = \"sphere\"\nminor_radius = 0.2",
            "objects[0].minor_radius",
        ),
    ] {
        let err = cobble_scene::parse_scene(&dir.join("shape-keys.toml"), &scene(object))
            .err()
            .unwrap_or_else(|| panic!("{object}: accepted"))
            .to_string();
        assert!(
            err.contains("shape-keys.toml") && err.contains(field) && err.contains("applies only"),
            "{object}: {err}"
        );
    }
    for object in [
        "mesh = \"plane\"\nsize = 3",
        "mesh = \"torus\"\nminor_radius = 0.2",
    ] {
        cobble_scene::parse_scene(&dir.join("shape-keys.toml"), &scene(object))
            .unwrap_or_else(|e| panic!("{object}: {e}"));
    }
}

/// Objects drawing the same built-in mesh (shape, parameters, tiling and
/// `mirror_u`) share one `Mesh`; any difference makes its own.
#[test]
fn equal_builtin_meshes_are_shared() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes");
    let mut text = String::from(
        "[camera]\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n\
         [[lights]]\ndirection = [0.0, 1.0, 0.0]\n\
         [materials.m]\nheight = \"builtin:cobblestone\"\n",
    );
    for object in [
        "mesh = \"sphere\"\ntranslate = [-1.0, 0.0, 0.0]",
        "mesh = \"sphere\"\ntranslate = [1.0, 0.0, 0.0]\nscale = 0.5",
        "mesh = \"sphere\"\nmirror_u = true",
        "mesh = \"sphere\"\ntiling = 3",
        "mesh = \"plane\"\nsize = 4",
        "mesh = \"plane\"\nsize = 5",
    ] {
        text.push_str(&format!("[[objects]]\nmaterial = \"m\"\n{object}\n"));
    }
    let scene = cobble_scene::parse_scene(&dir.join("shared.toml"), &text).unwrap();
    let m: Vec<_> = scene.objects.iter().map(|o| &o.mesh).collect();
    assert!(
        std::sync::Arc::ptr_eq(m[0], m[1]),
        "two plain spheres share"
    );
    for (a, b) in [(0, 2), (0, 3), (4, 5), (2, 3)] {
        assert!(
            !std::sync::Arc::ptr_eq(m[a], m[b]),
            "objects {a} and {b} differ"
        );
    }
    // The mirrored one is mirrored: its U runs the other way.
    assert_ne!(m[0].vertices[1].uv, m[2].vertices[1].uv);
}

/// Every vertex of every object at time `t`, projected by the scene's
/// camera into a square view: the largest |x| and |y| in clip space over
/// w (1 is the view's edge), and whether every vertex is in front.
fn extent_in_view(scene: &cobble_scene::Scene, t: f32) -> (f32, bool) {
    let vp = scene.camera.view_proj(1.0);
    let mut most = 0.0f32;
    let mut in_front = true;
    for o in &scene.objects {
        let m = o.transform_at(t);
        for v in &o.mesh.vertices {
            let c = vp * m * glam::Vec3::from(v.position).extend(1.0);
            in_front &= c.w > 0.0 && c.z >= 0.0 && c.z <= c.w;
            most = most.max((c.x / c.w).abs()).max((c.y / c.w).abs());
        }
    }
    (most, in_front)
}

/// An OBJ file is a whole scene (`cobble render model.obj`): its mesh with
/// its MTL material, or the built-in cobblestone without one, each with a
/// note; a camera that frames it closely (every vertex inside 90% of a
/// square view, at least one beyond half of it) and a default sun.
#[test]
fn an_obj_file_is_a_scene() {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes");
    let vase = cobble_scene::load_scene(&meshes.join("vase.obj")).unwrap();
    assert_eq!(vase.objects.len(), 1);
    assert_eq!(vase.materials[vase.objects[0].material].name, "vase");
    let quad = cobble_scene::load_scene(&meshes.join("mirrored_quad.obj")).unwrap();
    assert!(
        quad.notes
            .iter()
            .any(|n| n.contains("built-in cobblestone")),
        "{:?}",
        quad.notes
    );
    for s in [&vase, &quad] {
        assert_eq!(s.lights.len(), 1);
        assert!(s.notes.iter().any(|n| n.contains("one framing the mesh")));
        let (most, in_front) = extent_in_view(s, 0.0);
        assert!(in_front && most <= 0.9 + 1e-4 && most > 0.5, "{most}");
    }
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("obj-scene");
    std::fs::create_dir_all(&d).unwrap();
    // Without texture coordinates: drawn flat and grey (a note), framed;
    // as a scene file's mesh with a parallax material it stays an error.
    let nouv = d.join("nouv.obj");
    std::fs::write(&nouv, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let s = cobble_scene::load_scene(&nouv).unwrap();
    assert!(
        s.notes.iter().any(|n| n.contains("no texture coordinates")),
        "{:?}",
        s.notes
    );
    let m = &s.materials[s.objects[0].material];
    assert!(m.normal.is_none() && m.albedo.is_none() && m.params.depth_scale == 0.0);
    s.validate().unwrap();
    let (most, in_front) = extent_in_view(&s, 0.0);
    assert!(in_front && most <= 0.9 + 1e-4 && most > 0.5, "{most}");
    let text = "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [materials.m]\nheight = \"builtin:cobblestone\"\n\
                [[objects]]\nmesh = \"nouv.obj\"\nmaterial = \"m\"\n";
    let e = cobble_scene::parse_scene(&d.join("s.toml"), text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("nouv.obj") && e.contains("no texture coordinates"),
        "{e}"
    );
    // A broken OBJ is an error naming it.
    let bad = d.join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
    let e = cobble_scene::load_scene(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.obj"), "{e}");
}

/// A glTF file without a camera is framed over its animation: the slab
/// (its camera removed) stays inside the view at every time of its loop.
#[test]
fn a_framing_camera_follows_the_animation() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/gltf");
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("framing");
    std::fs::create_dir_all(&d).unwrap();
    for f in ["slab.bin", "slab_albedo.png", "slab_normal.png"] {
        std::fs::copy(data.join(f), d.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(data.join("slab.gltf")).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    for node in doc["nodes"].as_array_mut().unwrap() {
        node.as_object_mut().unwrap().remove("camera");
    }
    let path = d.join("slab.gltf");
    std::fs::write(&path, doc.to_string()).unwrap();
    let s = cobble_scene::load_scene(&path).unwrap();
    assert!(s.objects.iter().any(|o| o.motion.is_some()));
    for k in 0..=40 {
        let t = k as f32 * 0.1;
        let (most, in_front) = extent_in_view(&s, t);
        assert!(in_front && most <= 0.9 + 1e-3, "t = {t}: {most}");
    }
}

/// A scene file's `emissive` key: linear RGB radiance, each component in
/// [0, 1000]; outside, an error naming the key.
#[test]
fn emissive_materials() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes");
    let scene = |e: &str| {
        let text = format!(
            "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [materials.m]\nheight = \"builtin:cobblestone\"\nemissive = {e}\n\
             [[objects]]\nmesh = \"plane\"\nmaterial = \"m\"\n"
        );
        cobble_scene::parse_scene(&dir.join("inline.toml"), &text)
    };
    let s = scene("[0.5, 0.25, 0.0]").unwrap();
    assert_eq!(s.materials[0].params.emissive, [0.5, 0.25, 0.0]);
    for bad in ["[-0.1, 0.0, 0.0]", "[0.0, 2000.0, 0.0]"] {
        let e = scene(bad).unwrap_err().to_string();
        assert!(e.contains("materials.m.emissive"), "{bad}: {e}");
    }
    assert!(scene("[1.0, 2.0]").is_err(), "three components");
}

/// An MTL material's `Ke` is its emitted radiance (one number is grey);
/// a bad or out-of-range `Ke` is an error naming the MTL line.
#[test]
fn mtl_emission() {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mtl-ke");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("q.obj"),
        "mtllib q.mtl\nusemtl glow\nv 0 0 0\nv 1 0 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    let load = |ke: &str| {
        std::fs::write(
            d.join("q.mtl"),
            format!("newmtl glow\nmap_Kd q.png\ndisp q.png\n{ke}\n"),
        )
        .unwrap();
        let mut img = image::RgbaImage::new(2, 2);
        img.fill(200);
        img.save(d.join("q.png")).unwrap();
        cobble_scene::load_scene(&d.join("q.obj"))
    };
    let s = load("Ke 0.5 0.25 0").unwrap();
    assert_eq!(
        s.materials[s.objects[0].material].params.emissive,
        [0.5, 0.25, 0.0]
    );
    let s = load("Ke 0.2").unwrap();
    assert_eq!(s.materials[s.objects[0].material].params.emissive, [0.2; 3]);
    for (bad, want) in [
        ("Ke -1 0 0", "q.mtl:4"),
        ("Ke a b c", "q.mtl:4"),
        ("Ke 1 2", "q.mtl:4"),
        ("Ke 5000 0 0", "q.mtl:4"),
    ] {
        let e = match load(bad) {
            Ok(_) => panic!("`{bad}` loaded"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(want) && e.contains("Ke"), "{bad}: {e}");
    }
}
