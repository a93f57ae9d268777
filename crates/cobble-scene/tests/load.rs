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

/// A FIFO or a directory where a file is expected is an error naming the
/// path, at once: nothing is opened that is not a regular file.
#[test]
fn non_regular_files_are_refused_without_blocking() {
    let dir = std::env::temp_dir().join(format!("cobble-scene-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("height.png");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo failed");
    let scene = |mesh: &str, height: &str| {
        format!(
            "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
             [materials.m]\nheight = \"{height}\"\n\
             [[objects]]\nmesh = \"{mesh}\"\nmaterial = \"m\"\n"
        )
    };
    let start = std::time::Instant::now();
    for (text, culprit) in [
        (scene("plane", "height.png"), fifo.clone()),
        (scene("plane", "."), dir.clone()),
        (scene("height.png", "builtin:cobblestone"), fifo.clone()),
    ] {
        let Err(err) = cobble_scene::parse_scene(&dir.join("s.toml"), &text) else {
            panic!("{} accepted", culprit.display());
        };
        let err = err.to_string();
        let name = culprit.display().to_string();
        assert!(err.contains(name.trim_end_matches('/')), "{err}");
        assert!(err.contains("not a regular file"), "{err}");
    }
    let Err(err) = cobble_scene::load_scene(&fifo) else {
        panic!("a FIFO scene accepted");
    };
    assert!(err.to_string().contains("not a regular file"), "{err}");
    assert!(start.elapsed() < std::time::Duration::from_secs(1));
}
