//! The TOML scene format (see docs/material.md, "Scene files", and
//! docs/animation.md for the tracks, which `tracks.rs` parses). Parsing is
//! strict: unknown keys, wrong types, vectors of the wrong length and
//! values invalid in themselves or outside the ranges of
//! [`crate::limits`] are errors that name the file, the field and (where
//! the text has it) the line; a light or camera value a glTF file may
//! also give that is only beyond cobble's limit is brought to it, with a
//! note naming the field. The rules are those of the `validate` module,
//! shared with the glTF loader and [`Scene::validate`], so a field has one
//! rule and one message. Relative paths resolve against the scene file's
//! directory.
//!
//! Invariants: a [`Scene`] returned here satisfies the ranges of
//! [`crate::limits`] (so the renderer's `f32` arithmetic stays finite)
//! and passes [`Scene::validate`];
//! every error names the scene file and a field or line, and an error of a
//! file a field refers to (image, mesh, material library) is wrapped in
//! [`SceneError::Referenced`] naming that field.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use serde::Deserialize;

use crate::def::MaterialDef;
use crate::error::SceneError;
use crate::locate::Spans;
use crate::material::Material;
use crate::mesh::Mesh;
use crate::scene::{Camera, Light, LightKind, Object, Scene, ShadowSettings};
use crate::tracks::{self, CameraPathDef, LightMotionDef};
use crate::validate;
use crate::vector::Vector;

/// The built-in meshes, by the names a scene's `mesh` takes.
mod ctx;
mod material;
mod objects;

use ctx::{read, Ctx};
pub use material::BUILTIN_IMAGES;
use material::{build_material, Source};
pub use objects::BUILTIN_MESHES;
use objects::{gltf_objects, object, ObjectDef, ObjectMaterial};

/// The serde defaults of optional scene keys, one line each.
macro_rules! defaults {
    ($($name:ident: $ty:ty = $value:expr;)*) => { $(fn $name() -> $ty { $value })* };
}

defaults! {
    default_ambient: f32 = 0.1;
    default_up: Vector<3> = Vector([0.0, 1.0, 0.0]);
    default_fov: f32 = 50.0;
    default_near: f32 = 0.05;
    default_far: f32 = 100.0;
    default_color: Vector<3> = Vector([1.0, 1.0, 1.0]);
    default_intensity: f32 = 1.0;
    default_exposure: f32 = 1.0;
    default_true: bool = true;
    default_inner_angle: f32 = 0.0;
    default_outer_angle: f32 = 30.0;
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    camera: CameraDef,
    #[serde(default)]
    lights: Vec<LightDef>,
    /// Ambient level, in [0, [`MAX_RADIANCE`]].
    #[serde(default = "default_ambient")]
    ambient: f32,
    /// Exposure multiplier, in (0, [`MAX_EXPOSURE`]].
    #[serde(default = "default_exposure")]
    exposure: f32,
    /// `relative` (default) or `photometric` (lux, candela).
    light_units: Option<String>,
    /// Photometric units only: the camera's exposure value; absent, the
    /// brightest light's.
    ev100: Option<f32>,
    /// Shadow-map settings.
    #[serde(default)]
    shadows: Option<ShadowsDef>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialDef>,
    #[serde(default)]
    objects: Vec<ObjectDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    /// |component| ≤ [`MAX_COORD`].
    position: Vector<3>,
    /// |component| ≤ [`MAX_COORD`]; not at `position`.
    target: Vector<3>,
    /// |component| ≤ [`MAX_COORD`]; non-zero and not parallel to the view.
    #[serde(default = "default_up")]
    up: Vector<3>,
    /// Degrees, in [`FOV_DEG`].
    #[serde(default = "default_fov")]
    fov: f32,
    /// At least [`MIN_NEAR`].
    #[serde(default = "default_near")]
    near: f32,
    /// Greater than `near`, at most [`MAX_FAR`] and
    /// [`MAX_DEPTH_RATIO`] × `near`.
    #[serde(default = "default_far")]
    far: f32,
    /// Position and target tracks (docs/animation.md).
    #[serde(default)]
    path: Option<CameraPathDef>,
}

/// The `[shadows]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShadowsDef {
    /// Texels per side, a power of two in [`SHADOW_MAP_SIZE`].
    #[serde(default)]
    size: Option<i64>,
    /// In [`SHADOW_CASCADES`]; default 3.
    #[serde(default)]
    cascades: Option<i64>,
    /// In (0, [`MAX_COORD`]].
    #[serde(default)]
    distance: Option<f32>,
}

/// One `[[lights]]` entry. Which keys a light takes depends on its kind
/// ([`LIGHT_KEYS`]); the others are errors naming them.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    /// One of [`LightKind::NAMES`]; default `directional`.
    #[serde(default)]
    kind: Option<String>,
    /// Directional: toward the light; |component| ≤ [`MAX_COORD`],
    /// non-zero.
    #[serde(default)]
    direction: Option<Vector<3>>,
    /// Point and spot: |component| ≤ [`MAX_COORD`].
    #[serde(default)]
    position: Option<Vector<3>>,
    /// Spot: the point the cone aims at; |component| ≤ [`MAX_COORD`],
    /// not at `position`.
    #[serde(default)]
    target: Option<Vector<3>>,
    /// Point and spot: in (0, [`MAX_COORD`]].
    #[serde(default)]
    range: Option<f32>,
    /// Spot: degrees, in [0, `outer_angle`).
    #[serde(default)]
    inner_angle: Option<f32>,
    /// Spot: degrees, in (0, [`MAX_SPOT_DEG`]].
    #[serde(default)]
    outer_angle: Option<f32>,
    /// Components in [0, [`MAX_RADIANCE`]].
    #[serde(default = "default_color")]
    color: Vector<3>,
    /// In [0, [`MAX_RADIANCE`]].
    #[serde(default = "default_intensity")]
    intensity: f32,
    /// Whether the light casts shadows.
    #[serde(default = "default_true")]
    shadows: bool,
    /// Directional: a direction track (docs/animation.md).
    #[serde(default)]
    motion: Option<LightMotionDef>,
}

/// The keys each kind of light takes (besides `kind`), in the order of
/// [`LightKind::NAMES`].
const LIGHT_KEYS: [&[&str]; 3] = [
    &["direction", "color", "intensity", "shadows", "motion"],
    &["position", "range", "color", "intensity", "shadows"],
    &[
        "position",
        "range",
        "target",
        "inner_angle",
        "outer_angle",
        "color",
        "intensity",
        "shadows",
    ],
];

/// Loads a scene file, or a glTF file (`.gltf`, `.glb`) or an OBJ file
/// (`.obj`, [`load_obj_scene`]) as a whole scene.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    if crate::gltf::is_gltf(path) {
        return crate::gltf::load_gltf_scene(path);
    }
    if is_obj(path) {
        return load_obj_scene(path);
    }
    let bytes = read(path)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        SceneError::Parse {
            path: path.to_path_buf(),
            message: format!("line {line}: not UTF-8 text"),
        }
    })?;
    parse_scene(path, &text)
}

/// Whether `path` names an OBJ file (by its extension).
pub fn is_obj(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
}

/// An OBJ file as a whole scene, as a scene file with one object of that
/// mesh would load it (the same rules and errors, which name the OBJ):
/// its MTL material, or without one the built-in cobblestone material (a
/// note); a camera framing the mesh from the front and above (a note);
/// a default sun (a note); ambient 0.1, exposure 1.
pub fn load_obj_scene(path: &Path) -> Result<Scene, SceneError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let loaded = crate::obj::load(path, 1.0)?;
    if let Some(object) = loaded.untextured {
        return untextured_obj_scene(path, &name, loaded.mesh, &object);
    }
    let mtl = loaded.material?.is_some();
    let mesh = toml::Value::String(name).to_string();
    let text = if mtl {
        format!("[camera]\nposition = [0.0, 0.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\n[[objects]]\nmesh = {mesh}\n")
    } else {
        format!(
            "[camera]\nposition = [0.0, 0.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\n[materials.cobblestone]\nheight = \"builtin:cobblestone\"\n\n\
             [[objects]]\nmesh = {mesh}\nmaterial = \"cobblestone\"\n"
        )
    };
    let mut scene = parse_scene(path, &text)?;
    if !mtl {
        scene.notes.push(format!(
            "{}: no MTL material: the built-in cobblestone material is used",
            path.display()
        ));
    }
    framed_and_lit(path, scene)
}

/// `scene` (an OBJ file's) with a camera framing its objects and the
/// default sun, each said in a note; an error naming the file where no
/// valid camera frames them.
fn framed_and_lit(path: &Path, mut scene: Scene) -> Result<Scene, SceneError> {
    let shown = path.display();
    scene.camera =
        Camera::framing_checked(crate::scene::framing_bounds(&scene.objects)).map_err(|m| {
            SceneError::Mesh {
                path: path.to_path_buf(),
                message: format!("no camera, and {m}"),
            }
        })?;
    scene
        .notes
        .push(format!("{shown}: no camera: one framing the mesh is used"));
    scene.lights = vec![Light::default_sun()];
    scene
        .notes
        .push(format!("{shown}: no light: a default sun is used"));
    Ok(scene)
}

/// The scene of an OBJ file without texture coordinates (`object` the
/// first such object): its mesh with a flat grey material (no maps, no
/// relief: nothing needs a tangent frame), a framing camera and a default
/// sun, each said in a note.
fn untextured_obj_scene(
    path: &Path,
    name: &str,
    mut mesh: Mesh,
    object: &str,
) -> Result<Scene, SceneError> {
    mesh.generate_tangents();
    let scene = Scene {
        // Replaced by the framing camera (as the scene file's placeholder is).
        camera: Camera {
            position: Vec3::Z,
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 45.0,
            near: 0.05,
            far: 100.0,
        },
        lights: Vec::new(),
        ambient: 0.1,
        exposure: 1.0,
        shadows: ShadowSettings::default(),
        objects: vec![Object {
            name: name.to_string(),
            mesh: Arc::new(mesh),
            material: 0,
            transform: glam::Mat4::IDENTITY,
            uv_max: 1.0,
            motion: None,
            skin: None,
        }],
        materials: vec![Material::flat("untextured")],
        notes: vec![format!(
            "{}: object `{object}` has no texture coordinates (vt): drawn with a flat grey \
             material (no maps, no relief)",
            path.display()
        )],
        camera_path: None,
    };
    framed_and_lit(path, scene)
}

/// A TOML error as a scene error: its line and column, and the field at
/// that place when there is one.
fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> SceneError {
    let message = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    let Some(span) = e.span() else {
        return SceneError::Parse {
            path: path.to_path_buf(),
            message,
        };
    };
    let spans = Spans::new(text);
    let (line, col) = spans.line_col(span.start.min(text.len()));
    let message = format!("line {line}, column {col}: {message}");
    match spans.field_at(span.start) {
        Some(field) => SceneError::Field {
            path: path.to_path_buf(),
            field: field.to_string(),
            message,
        },
        None => SceneError::Parse {
            path: path.to_path_buf(),
            message,
        },
    }
}

/// Parses scene text as if read from `path` (paths resolve beside it).
pub fn parse_scene(path: &Path, text: &str) -> Result<Scene, SceneError> {
    let def: SceneFile = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    let ctx = Ctx {
        path,
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        spans: Spans::new(text),
        notes: RefCell::new(Vec::new()),
        builtins: RefCell::new(HashMap::new()),
    };
    let camera = camera(&ctx, &def.camera)?;
    let camera_path = match &def.camera.path {
        Some(p) => tracks::camera_path(p, &camera).map_err(|e| ctx.track(e))?,
        None => None,
    };
    ctx.rule("lights", validate::light_count(def.lights.len()))?;
    let photometric = match def.light_units.as_deref() {
        None | Some("relative") => false,
        Some("photometric") => true,
        Some(other) => {
            return Err(ctx.field(
                "light_units",
                format!("must be one of [\"relative\", \"photometric\"], got `{other}`"),
            ))
        }
    };
    if def.ev100.is_some() && !photometric {
        return Err(ctx.field(
            "ev100",
            "an exposure value is for photometric lights: set `light_units = \"photometric\"`",
        ));
    }
    let mut lights = def
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| light(&ctx, i, l, photometric))
        .collect::<Result<Vec<_>, _>>()?;
    let ambient = ctx.rule("ambient", validate::radiance(def.ambient))?;
    let exposure = ctx.rule("exposure", validate::exposure(def.exposure))?;
    let shadows = match &def.shadows {
        Some(d) => shadow_settings(&ctx, d)?,
        None => ShadowSettings::default(),
    };

    let mut notes = Vec::new();
    let mut materials: Vec<Material> = Vec::new();
    let mut names: BTreeMap<String, usize> = BTreeMap::new();
    for (name, m) in &def.materials {
        let prefix = format!("materials.{name}");
        let source = Source::Scene { prefix, def: m };
        let mat = build_material(&ctx, name, &source, None, &mut notes)?;
        names.insert(name.clone(), materials.len());
        materials.push(mat);
    }

    let mut objects = Vec::new();
    for (i, o) in def.objects.iter().enumerate() {
        if let Some(spec) = &o.gltf {
            gltf_objects(&ctx, i, o, spec, &mut materials, &mut objects, &mut notes)?;
            continue;
        }
        let (object, material) = object(&ctx, i, o, &names, &mut notes)?;
        let material = match material {
            ObjectMaterial::Scene(index) => index,
            ObjectMaterial::Mtl(mtl) => {
                materials.push(*mtl);
                materials.len() - 1
            }
        };
        objects.push(Object { material, ..object });
    }
    if objects.is_empty() {
        return Err(ctx.field("objects", "a scene needs at least one object"));
    }
    if photometric {
        expose_lights(&ctx, def.ev100, &mut lights, &objects)?;
    }
    notes.splice(0..0, ctx.notes.take());
    Ok(Scene {
        camera,
        lights,
        ambient,
        exposure,
        shadows,
        objects,
        materials,
        notes,
        camera_path,
    })
}

/// The `[shadows]` table.
fn shadow_settings(ctx: &Ctx, d: &ShadowsDef) -> Result<ShadowSettings, SceneError> {
    let size = d
        .size
        .map(|s| ctx.rule("shadows.size", validate::shadow_size(s)))
        .transpose()?;
    let cascades = match d.cascades {
        None => ShadowSettings::default().cascades,
        Some(c) => ctx.rule("shadows.cascades", validate::shadow_cascades(c))?,
    };
    let distance = d
        .distance
        .map(|v| ctx.rule("shadows.distance", validate::shadow_distance(v)))
        .transpose()?;
    Ok(ShadowSettings {
        size,
        cascades,
        distance,
    })
}

/// Light `i`: its kind, the keys that kind takes and their ranges.
/// Photometric `lights` (lux, candela) mapped to relative intensities at
/// `ev100`, or without one at the EV100 that brings the brightest to 1 at
/// the objects' centre (a note; `crate::photometric`); each result then
/// obeys the relative rule (above 1000 lowered, a note).
fn expose_lights(
    ctx: &Ctx,
    ev100: Option<f32>,
    lights: &mut [Light],
    objects: &[Object],
) -> Result<(), SceneError> {
    let ev100 = ev100
        .map(|v| ctx.rule("ev100", validate::ev100(v)))
        .transpose()?;
    let field = |i: usize| format!("lights[{i}].intensity");
    let done = crate::photometric::expose(lights, ev100, objects)
        .map_err(|(i, m)| ctx.field(field(i), m))?;
    if let Some((i, e)) = done.brightest {
        let ev = done.ev100;
        ctx.note(
            "ev100",
            format!(
                "none given: {ev:.2}, where the brightest light (lights[{i}], {e:.4} lux \
                 at the objects' centre) brings 1"
            ),
        );
    }
    for (i, note) in done.lowered {
        ctx.note(&field(i), note);
    }
    Ok(())
}

/// Light `i`'s kind (`kind`, directional by default), with every key it
/// sets being one of that kind's.
fn light_kind(ctx: &Ctx, i: usize, l: &LightDef) -> Result<LightKind, SceneError> {
    let f = |k: &str| format!("lights[{i}].{k}");
    let kind = match &l.kind {
        None => LightKind::Directional,
        Some(name) => LightKind::from_name(name).ok_or_else(|| {
            let names: Vec<String> = LightKind::NAMES
                .iter()
                .map(|n| format!("\"{n}\""))
                .collect();
            ctx.field(
                f("kind"),
                format!("must be one of {}, got `{name}`", names.join(", ")),
            )
        })?,
    };
    let keys = LIGHT_KEYS[kind as usize];
    let set = [
        ("direction", l.direction.is_some()),
        ("position", l.position.is_some()),
        ("target", l.target.is_some()),
        ("range", l.range.is_some()),
        ("inner_angle", l.inner_angle.is_some()),
        ("outer_angle", l.outer_angle.is_some()),
        ("motion", l.motion.is_some()),
    ];
    if let Some((key, _)) = set.iter().find(|(k, s)| *s && !keys.contains(k)) {
        return Err(ctx.field(
            f(key),
            format!(
                "not for a {} light (its keys: kind, {})",
                kind.name(),
                keys.join(", ")
            ),
        ));
    }
    Ok(kind)
}

fn light(ctx: &Ctx, i: usize, l: &LightDef, photometric: bool) -> Result<Light, SceneError> {
    let f = |k: &str| format!("lights[{i}].{k}");
    let kind = light_kind(ctx, i, l)?;
    let color = ctx.fit(&f("color"), validate::color(Vec3::from(l.color.0)))?;
    let intensity = if photometric {
        ctx.fit(
            &f("intensity"),
            validate::photometric_intensity(l.intensity),
        )?
    } else {
        ctx.fit(&f("intensity"), validate::intensity(l.intensity))?
    };
    let missing = |key: &str, what: &str| {
        ctx.field(
            f(key),
            format!("missing: a {} light needs `{key}` ({what})", kind.name()),
        )
    };
    if kind == LightKind::Directional {
        let d = l
            .direction
            .ok_or_else(|| missing("direction", "toward the light"))?;
        let d = ctx.coord(&f("direction"), d)?;
        let d = ctx.rule(&f("direction"), validate::nonzero(d))?.as_dvec3();
        let direction_track = l
            .motion
            .as_ref()
            .map(|m| tracks::light_motion(&f("motion"), m))
            .transpose()
            .map_err(|e| ctx.track(e))?;
        return Ok(Light {
            shadows: l.shadows,
            direction_track,
            ..Light::directional(d.normalize().as_vec3(), color, intensity)
        });
    }
    let position = l
        .position
        .ok_or_else(|| missing("position", "where the light is"))?;
    let position = ctx.coord(&f("position"), position)?;
    let range = l
        .range
        .ok_or_else(|| missing("range", "the distance at which its light fades to zero"))?;
    let range = ctx.fit(&f("range"), validate::light_range(range))?;
    let mut light = Light {
        shadows: l.shadows,
        ..Light::point(position, range, color, intensity)
    };
    if kind == LightKind::Spot {
        let target = l
            .target
            .ok_or_else(|| missing("target", "the point the cone aims at"))?;
        let target = ctx.coord(&f("target"), target)?;
        let axis = target.as_dvec3() - position.as_dvec3();
        if axis.length() < 1e-6 {
            return Err(ctx.field(f("target"), "must differ from the light's position"));
        }
        let given = l.outer_angle.unwrap_or_else(default_outer_angle);
        let outer = ctx.fit(&f("outer_angle"), validate::outer_angle(given))?;
        let inner = l.inner_angle.unwrap_or_else(default_inner_angle);
        let inner = ctx.fit(
            &f("inner_angle"),
            validate::inner_angle(inner, given, outer),
        )?;
        light = Light {
            kind,
            direction: axis.normalize().as_vec3(),
            inner_deg: inner,
            outer_deg: outer,
            ..light
        };
    }
    Ok(light)
}

fn camera(ctx: &Ctx, c: &CameraDef) -> Result<Camera, SceneError> {
    let pos = ctx.coord("camera.position", c.position)?;
    let target = ctx.coord("camera.target", c.target)?;
    let up = ctx.coord("camera.up", c.up)?;
    let fov = ctx.fit("camera.fov", validate::fov(c.fov))?;
    let near = ctx.fit("camera.near", validate::near(c.near))?;
    let far = ctx.fit("camera.far", validate::far(c.near, near, c.far))?;
    validate::view(pos, target, up).map_err(|(k, m)| ctx.field(format!("camera.{k}"), m))?;
    Ok(Camera {
        position: pos,
        target,
        up,
        fov_y_deg: fov,
        near,
        far,
    })
}
