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
