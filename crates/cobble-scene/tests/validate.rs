//! `Scene::validate`: every scene the loaders return passes it, and a
//! scene built in code with a bad field fails naming that field.

use std::path::{Path, PathBuf};

use cobble_scene::scene::BUILT_IN_CODE;
use cobble_scene::{load_scene, ErrorKind, Light, LightKind, Scene, SceneError};
use glam::{Mat4, Vec3};

fn data(dir: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(dir)
}

/// Every scene file and glTF file the repository ships, loaded, passes.
#[test]
fn loaded_scenes_pass() {
    let mut seen = 0;
    for dir in ["scenes", "gltf"] {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(data(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
                ["toml", "gltf", "glb"].contains(&ext)
            })
            .collect();
        paths.sort();
        for path in paths {
            let scene = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
            if let Err(e) = scene.validate() {
                panic!("{}: {e}", path.display());
            }
            seen += 1;
        }
    }
    assert!(seen >= 10, "{seen} files");
    for scene in [Scene::plane(), Scene::sidewalk()] {
        scene.validate().unwrap();
    }
}

/// A scene built in code, changed by `edit`, fails naming `field`.
fn fails(edit: impl FnOnce(&mut Scene), field: &str, needle: &str) {
    let mut scene = Scene::sidewalk();
    scene.lights.push(Light {
        kind: LightKind::Spot,
        direction: Vec3::NEG_Y,
        inner_deg: 10.0,
        outer_deg: 30.0,
        ..Light::point(Vec3::new(0.0, 2.0, 0.0), 5.0, Vec3::ONE, 1.0)
    });
    scene.validate().unwrap();
    edit(&mut scene);
    let e = scene.validate().expect_err(field);
    assert_eq!(e.kind(), ErrorKind::Input);
    let text = e.to_string();
    match &e {
        SceneError::Field { path, field: f, .. } => {
            assert_eq!(path, Path::new(BUILT_IN_CODE), "{text}");
            assert_eq!(f, field, "{text}");
        }
        other => panic!("not a field error: {other:?}"),
    }
    assert!(text.starts_with("<scene built in code>: `"), "{text}");
    assert!(text.contains(needle), "`{needle}` not in: {text}");
}

#[test]
fn bad_fields_are_named() {
    fails(
        |s| s.camera.fov_y_deg = 0.0,
        "camera.fov_y_deg",
        "must be in (0, 180) degrees",
    );
    // Values a loader would adjust (with a note) are refused here: a
    // scene built in code is used as it is.
    fails(
        |s| s.camera.fov_y_deg = 0.5,
        "camera.fov_y_deg",
        "must be in [1, 179] degrees (cobble's limit), got 0.5",
    );
    fails(|s| s.camera.near = 0.0, "camera.near", "must be in");
    fails(|s| s.camera.near = 1e-5, "camera.near", "at least 1e-4");
    fails(|s| s.camera.far = 1e9, "camera.far", "at most 1e7");
    fails(|s| s.camera.far = 0.01, "camera.far", "near < far");
    fails(
        |s| s.camera.target = s.camera.position,
        "camera.target",
        "must differ",
    );
    fails(
        |s| s.camera.up = Vec3::ZERO,
        "camera.up",
        "must not be zero",
    );
    fails(
        |s| s.camera.position.x = f32::NAN,
        "camera.position",
        "within ±1e6",
    );
    // Lights: index 0 directional, 1 point, 2 spot.
    fails(
        |s| s.lights[0].intensity = 2000.0,
        "lights[0].intensity",
        "must be at most 1000 (cobble's limit), got 2000.0",
    );
    fails(
        |s| s.lights[0].intensity = f32::NAN,
        "lights[0].intensity",
        "must be finite and at least 0, got NaN",
    );
    fails(
        |s| s.lights[1].color = Vec3::new(-1.0, 0.0, 0.0),
        "lights[1].color",
        "components must be finite and at least 0",
    );
    fails(
        |s| s.lights[0].direction = Vec3::ZERO,
        "lights[0].direction",
        "must not be zero",
    );
    fails(
        |s| s.lights[0].direction = Vec3::new(0.0, 2.0, 0.0),
        "lights[0].direction",
        "unit vector",
    );
    fails(
        |s| s.lights[1].range = 0.0,
        "lights[1].range",
        "must be finite and greater than 0",
    );
    fails(
        |s| s.lights[1].position.y = 2e6,
        "lights[1].position",
        "within ±1e6",
    );
    fails(
        |s| s.lights[2].outer_deg = 90.0,
        "lights[2].outer_deg",
        "must be at most 89 degrees (cobble's limit), got 90.0",
    );
    fails(
        |s| s.lights[2].outer_deg = 100.0,
        "lights[2].outer_deg",
        "must be in (0, 90] degrees, got 100.0",
    );
    fails(
        |s| s.lights[2].inner_deg = 30.0,
        "lights[2].inner_deg",
        "less than outer_angle (30)",
    );
    fails(
        |s| {
            let sun = s.lights[0].clone();
            s.lights.resize(17, sun);
        },
        "lights",
        "at most 16 lights, got 17",
    );
    fails(|s| s.ambient = -0.5, "ambient", "must be in [0, 1000]");
    fails(|s| s.exposure = 0.0, "exposure", "(0, 64]");
    fails(
        |s| s.shadows.size = Some(1000),
        "shadows.size",
        "power of two",
    );
    fails(
        |s| s.shadows.cascades = 9,
        "shadows.cascades",
        "from 2 to 4",
    );
    fails(
        |s| s.shadows.distance = Some(-1.0),
        "shadows.distance",
        "must be in (0,",
    );
    fails(
        |s| s.materials[1].params.depth_scale = 2.0,
        "materials[1].depth_scale",
        "must be in [0, 1] UV units",
    );
    fails(
        |s| s.materials[0].params.n_max = 1000,
        "materials[0].n_max",
        "at most 256",
    );
    fails(
        |s| s.materials[0].params.lod_band = f32::INFINITY,
        "materials[0].lod_band",
        "must be finite",
    );
    fails(
        |s| s.materials[0].params.specular = -1.0,
        "materials[0].specular",
        "must be in [0, 1000]",
    );
    fails(
        |s| s.objects[1].material = 7,
        "objects[1].material",
        "material 7 does not exist (2 materials)",
    );
    fails(
        |s| s.objects[0].transform.x_axis.x = f32::NAN,
        "objects[0].transform",
        "finite",
    );
    fails(
        |s| s.objects[1].transform = Mat4::from_translation(Vec3::splat(2e6)),
        "objects[1].transform",
        "outside ±1e6",
    );
    fails(
        |s| std::sync::Arc::make_mut(&mut s.objects[0].mesh).indices[0] = 1 << 30,
        "objects[0].mesh",
        "out of range",
    );
    fails(
        |s| {
            std::sync::Arc::make_mut(&mut s.objects[0].mesh)
                .indices
                .pop();
        },
        "objects[0].mesh",
        "multiple of 3",
    );
    fails(
        |s| s.objects[0].uv_max = 0.0,
        "objects[0].uv_max",
        "must be in",
    );
    fails(|s| s.objects.clear(), "objects", "at least one object");
    // The sphere's coarser levels follow the mesh's rules.
    let sphere = Scene::sidewalk()
        .objects
        .iter()
        .position(|o| !o.mesh.lods.is_empty())
        .expect("the default scene's sphere has levels");
    let field = format!("objects[{sphere}].mesh");
    fn lods(s: &mut Scene, k: usize) -> &mut Vec<cobble_scene::Lod> {
        &mut std::sync::Arc::make_mut(&mut s.objects[k].mesh).lods
    }
    fails(
        |s| lods(s, sphere)[0].mesh.indices[0] = 1 << 30,
        &field,
        "lods[0]: index",
    );
    fails(
        |s| lods(s, sphere)[1].error = f32::NAN,
        &field,
        "lods[1].error",
    );
    fails(
        |s| lods(s, sphere)[2].mesh.vertices[0].position[1] = f32::INFINITY,
        &field,
        "lods[2]: vertex 0 is not finite",
    );
    fails(
        |s| lods(s, sphere)[3].mesh.vertices[3].position = [4e6, 0.0, 0.0],
        &format!("objects[{sphere}].transform"),
        "outside ±1e6",
    );
}

/// A singular transform (a zero scale: the object flat or invisible) is
/// accepted.
#[test]
fn zero_scales_pass() {
    for scale in [Vec3::new(1.0, 0.0, 1.0), Vec3::ZERO] {
        let mut s = Scene::sidewalk();
        s.objects[0].transform = Mat4::from_scale(scale);
        s.validate().unwrap();
    }
}
