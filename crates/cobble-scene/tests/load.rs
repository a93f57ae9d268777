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
