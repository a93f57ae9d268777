//! A material's `dynamic` table through the scene loader: bad inputs are
//! errors naming the field (and its line), never panics; a good one loads
//! with its CPU model.

use std::path::{Path, PathBuf};

use cobble_scene::{parse_scene, SceneError};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/scenes/x.toml")
}

fn scene(material: &str) -> String {
    format!(
        "[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n[materials.puddle]\n{material}\n\
         [[objects]]\nmesh = \"plane\"\nmaterial = \"puddle\"\n"
    )
}

/// The field an error names and its message.
fn error(material: &str) -> (String, String) {
    match parse_scene(&scenes(), &scene(material)) {
        Err(SceneError::Field { field, message, .. }) => (field, message),
        Err(SceneError::Referenced { field, error, .. }) => (field, error.to_string()),
        other => panic!("expected a field error, got {:?}", other.map(|_| ())),
    }
}

const STAMP: &str = "[materials.puddle.dynamic.stamp]\nfootprint = \"../textures/footprint.png\"\n\
                     size = [0.1, 0.2]\ninterval = 0.5\n\
                     path = { times = [0.0, 2.0], values = [[0.1, 0.5], [0.9, 0.5]] }\n";

#[test]
fn a_dynamic_material_loads_without_a_height_map() {
    let s = parse_scene(&scenes(), &scene(STAMP)).unwrap();
    let d = s.materials[0].dynamic.as_ref().unwrap();
    assert_eq!((d.base, d.size), (0.5, 512));
    let st = d.stamp.as_ref().unwrap();
    assert_eq!((st.footprint.width, st.footprint.height), (32, 64));
    assert!(d.sample(0.1, 0.5, 0.0) < 0.5, "the first press is at t = 0");
    assert_eq!(d.sample(0.5, 0.1, 0.0), 0.5);
}

#[test]
fn bad_inputs_name_the_field() {
    let waves = "dynamic = { waves = [{ direction = [1, 0], wavelength = 0.1, amplitude = 0.1 }, \
                 { direction = [1, 0], wavelength = -0.5, amplitude = 0.1 }] }";
    let (field, message) = error(waves);
    assert_eq!(field, "materials.puddle.dynamic.waves[1].wavelength");
    assert!(message.contains("line 5"), "{message}");
    let (field, _) = error("dynamic = { foam = [] }");
    assert_eq!(field, "materials.puddle.dynamic.foam");
    let (field, _) = error(
        "dynamic = { ripples = [{ center = [0, 0], amplitude = nan, wavelength = 1, speed = 1 }] }",
    );
    assert_eq!(field, "materials.puddle.dynamic.ripples[0].amplitude");
    let (field, _) = error(&STAMP.replace("[0.0, 2.0]", "[2.0, 1.0]"));
    assert_eq!(field, "materials.puddle.dynamic.stamp.path.times[1]");
    let (field, message) = error(&STAMP.replace("footprint.png", "missing.png"));
    assert_eq!(field, "materials.puddle.dynamic.stamp.footprint");
    assert!(message.contains("missing.png"), "{message}");
    let (field, message) = error(&STAMP.replace("footprint.png", "cobble_albedo.png"));
    assert_eq!(field, "materials.puddle.dynamic.stamp.footprint");
    assert!(message.contains("single-channel"), "{message}");
    let (field, _) = error(&format!(
        "normal = \"../textures/cobble_albedo.png\"\n{STAMP}"
    ));
    assert_eq!(field, "materials.puddle.normal");
    let (field, _) = error(&format!("height_convention = \"depth\"\n{STAMP}"));
    assert_eq!(field, "materials.puddle.height_convention");
}
