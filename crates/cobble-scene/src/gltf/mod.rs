//! glTF 2.0 files as cobble content (docs/gltf.md): `.gltf` with external
//! or `data:` buffers and images, `.glb` with its BIN chunk.
//!
//! Owns the entry points: [`load_gltf_scene`] (a glTF file as a whole
//! scene) and `include` (a glTF file's objects and materials for a scene
//! file's `gltf` object). The work is split by concern: `container`
//! (JSON, GLB, buffers, URIs), `accessors`, `nodes` (scene graph,
//! transforms, the walk), `meshes`, `materials` (with textures,
//! samplers and images), `cameras`, `lights` and `animation`. What
//! is not loaded is said in a note.
//!
//! Invariants: every index into the document, a buffer or a vertex array
//! is checked before use, so no input panics, and every error is a
//! [`SceneError::Gltf`] (or, for valid glTF that cobble does not read, a
//! [`SceneError::Unsupported`]) naming the file and the JSON path of the
//! item at fault. Objects satisfy the [`Mesh`](crate::mesh::Mesh) invariants,
//! `transform` is their world matrix at t = 0 and every vertex lies within
//! ±[`MAX_COORD`](crate::limits::MAX_COORD) there; the tracks' keys are
//! finite with translations within ±`MAX_COORD` and scales of |s| at
//! most `SCALE[1]` per axis (0 allowed). Values with a counterpart in a
//! scene file (light colour, intensity, range and cone angles, camera
//! field of view, near and far, translations and scales) obey the same
//! rules (`crate::validate`): a value invalid in itself is an error here
//! as there, and one only beyond cobble's limits is brought to them with
//! a note here as there; so a [`Scene`] returned passes
//! [`Scene::validate`].

mod accessors;
mod animation;
mod cameras;
mod container;
mod lights;
mod materials;
mod meshes;
mod nodes;
mod uvmap;

use std::fmt::Display;
use std::path::{Path, PathBuf};

use self::container::Doc;
use crate::anim::Trs;
use crate::error::SceneError;
use crate::material::Material;
use crate::scene::{Camera, Light, Object, Scene, ShadowSettings};

/// Whether `path` names a glTF file by its extension (`.gltf`, `.glb`).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// A glTF file as a whole scene: its objects and materials, its first
/// perspective camera (or one framing the objects) and its lights (or a
/// default sun; at most [`MAX_LIGHTS`](crate::limits::MAX_LIGHTS)), ambient 0.1, exposure 1 and the
/// default shadow settings.
pub fn load_gltf_scene(path: &Path) -> Result<Scene, SceneError> {
    let mut l = load(path, 1.0, None)?;
    let camera = match l.camera.take() {
        Some(c) => c,
        None => {
            l.note(
                "cameras",
                "no perspective camera: one framing the scene is used",
            );
            Camera::framing_checked(crate::scene::framing_bounds(&l.objects)).map_err(|m| {
                SceneError::Gltf {
                    path: l.path.clone(),
                    item: "cameras".into(),
                    message: format!("no perspective camera, and {m}"),
                }
            })?
        }
    };
    if let Err(m) = crate::validate::light_count(l.lights.len()) {
        return Err(SceneError::Gltf {
            path: l.path.clone(),
            item: "KHR_lights_punctual".into(),
            message: format!("{m} (one per node that places a light)"),
        });
    }
    l.expose()?;
    if l.lights.is_empty() {
        l.note("KHR_lights_punctual", "no light: a default sun is used");
        l.lights.push(Light::default_sun());
    }
    let names = textured_names(&l.materials, &l.untextured);
    if let Some(n) = flat_note(path, &names) {
        l.notes.push(n);
    }
    Ok(Scene {
        camera,
        lights: l.lights,
        ambient: 0.1,
        exposure: 1.0,
        shadows: ShadowSettings::default(),
        objects: l.objects,
        materials: l.materials,
        notes: l.notes,
        camera_path: None,
    })
}

/// The note for glTF materials left without a height map (the format has
/// none): flat, normal mapping only.
pub(crate) fn flat_note(path: &Path, names: &[&str]) -> Option<String> {
    (!names.is_empty()).then(|| {
        format!(
            "{}: materials {}: no height map (glTF has none): a flat surface with normal \
             mapping only; a scene file's `overrides.NAME.height` adds one",
            path.display(),
            names.join(", ")
        )
    })
}

/// What a glTF file adds to a scene file's objects: objects whose
/// `material` indexes `materials`, and notes.
pub(crate) struct Included {
    pub objects: Vec<Object>,
    /// One per glTF material used (named as in the file, `material{k}`
    /// when unnamed, `default` for primitives without one), with a flat
    /// height and depth scale 0.
    pub materials: Vec<Material>,
    /// The materials built without textures for primitives without
    /// TEXCOORD_0: (index in `materials`, the glTF material's name, the
    /// first such primitive's item).
    pub untextured: Vec<(usize, String, String)>,
    pub notes: Vec<String>,
}

/// The names of `materials` but for the untextured variants listed in
/// `untextured` (`Included::untextured`): the materials a scene file's
/// override table may name.
pub(crate) fn textured_names<'a>(
    materials: &'a [Material],
    untextured: &[(usize, String, String)],
) -> Vec<&'a str> {
    (materials.iter().enumerate())
        .filter(|(k, _)| !untextured.iter().any(|(u, ..)| u == k))
        .map(|(_, m)| m.name.as_str())
        .collect()
}

/// The objects and materials of a glTF file for a scene file's object:
/// UVs × `tiling` (the objects' `uv_max`), the whole scene placed by
/// `placement` (the first node of every chain). Its cameras and lights
/// are not used (said in a note).
pub(crate) fn include(path: &Path, tiling: f32, placement: Trs) -> Result<Included, SceneError> {
    let mut l = load(path, tiling, Some(placement))?;
    if l.camera.is_some() || !l.lights.is_empty() {
        l.note(
            "cameras, lights",
            "not used: the scene file's camera and lights are",
        );
    }
    Ok(Included {
        objects: l.objects,
        materials: l.materials,
        untextured: l.untextured,
        notes: l.notes,
    })
}

/// Everything loaded from one file.
struct Loaded {
    path: PathBuf,
    objects: Vec<Object>,
    materials: Vec<Material>,
    camera: Option<Camera>,
    /// Intensities in lux and candela, undefined ranges infinite (see
    /// `expose`).
    lights: Vec<Light>,
    light_items: Vec<String>,
    untextured: Vec<(usize, String, String)>,
    notes: Vec<String>,
}

impl Loaded {
    /// Maps the lights' photometric intensities to relative ones at the
    /// EV100 that brings the brightest to 1 at the objects' centre
    /// (`crate::photometric`; glTF gives no exposure), with a note; then
    /// each intensity obeys a scene file's rule (above 1000 lowered, a
    /// note) and each undefined range is filled in (a note).
    fn expose(&mut self) -> Result<(), SceneError> {
        let intensity = |items: &[String], k: usize| format!("{}.intensity", items[k]);
        let done = crate::photometric::expose(&mut self.lights, None, &self.objects)
            .map_err(|(k, m)| self.error(&intensity(&self.light_items, k), m))?;
        if let Some((i, e)) = done.brightest {
            let (ev, item) = (done.ev100, self.light_items[i].clone());
            self.note(
                "KHR_lights_punctual",
                format!(
                    "intensities in lux and candela, exposed at EV100 {ev:.2}: the brightest \
                     light ({item}, {e:.4} lux at the scene's centre) brings 1 there \
                     (docs/lighting.md, \"Photometric units\")"
                ),
            );
        }
        for (k, note) in done.lowered {
            let item = intensity(&self.light_items, k);
            self.note(&item, note);
        }
        for k in 0..self.lights.len() {
            let v = self.lights[k].intensity;
            if self.lights[k].kind != crate::scene::LightKind::Directional
                && self.lights[k].range.is_infinite()
            {
                let r = lights::range_for(v);
                let litem = self.light_items[k].clone();
                self.note(
                    &litem,
                    format!(
                        "no range (infinite): {r} is used, where the exposed intensity / distance² falls to 0.005"
                    ),
                );
                self.lights[k].range = r;
            }
        }
        Ok(())
    }

    fn error(&self, item: &str, message: String) -> SceneError {
        SceneError::Gltf {
            path: self.path.clone(),
            item: item.to_string(),
            message,
        }
    }

    fn note(&mut self, item: &str, message: impl Display) {
        self.notes
            .push(format!("{}: {item}: {message}", self.path.display()));
    }
}

fn load(path: &Path, tiling: f32, placement: Option<Trs>) -> Result<Loaded, SceneError> {
    let mut doc = Doc::open(path, tiling)?;
    doc.validate()?;
    doc.read_buffers()?;
    doc.note_extensions();
    let walked = doc.walk(placement)?;
    Ok(Loaded {
        path: path.to_path_buf(),
        objects: walked.objects,
        materials: doc.materials,
        camera: walked.camera,
        lights: walked.lights,
        light_items: walked.light_items,
        untextured: doc.untextured,
        notes: doc.notes,
    })
}
