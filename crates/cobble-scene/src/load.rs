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
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DQuat, Vec3};
use serde::Deserialize;

use crate::anim::Trs;
use crate::def::{AddressingDef, MaterialDef, Overrides};
use crate::error::SceneError;
use crate::images::{Bump, HeightMap, Rgba8Image};
use crate::limits::MAX_COORD;
use crate::locate::Spans;
use crate::material::{
    Addressing, BlockLevels, Brdf, Compression, FileBlocks, Filter, HeightConvention,
    ImageSlot as Slot, ImageSource, ImageSources, Material, MaterialParams, NormalConvention, Wrap,
};
use crate::mesh::{Mesh, Shape};
use crate::obj::{self, MtlMap, MtlMaterial};
use crate::scene::{cobblestone_material, Camera, Light, LightKind, Object, Scene, ShadowSettings};
use crate::texfile::TexFormat;
use crate::tracks::{self, AnimationDef, CameraPathDef, FieldError, LightMotionDef, EULER};
use crate::validate;
use crate::vector::{Scale, Vector};

/// The built-in meshes, by the names a scene's `mesh` takes.
pub const BUILTIN_MESHES: [&str; 4] = ["plane", "sphere", "cube", "torus"];

/// The built-in images (`height` and `albedo`; there is no built-in
/// normal map).
pub const BUILTIN_IMAGES: [&str; 1] = ["builtin:cobblestone"];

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
    default_tiling: f32 = 1.0;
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectDef {
    #[serde(default)]
    name: Option<String>,
    /// A name of [`BUILTIN_MESHES`] or a path ending in `.obj`; absent
    /// for a `gltf` object.
    #[serde(default)]
    mesh: Option<String>,
    /// A glTF file (`.gltf`, `.glb`) whose scene this object includes
    /// (docs/gltf.md); excludes `mesh`.
    #[serde(default)]
    gltf: Option<String>,
    #[serde(default)]
    material: Option<String>,
    /// In [`TILING`].
    #[serde(default = "default_tiling")]
    tiling: f32,
    /// Plane side, in (0, [`MAX_SIZE`]].
    #[serde(default)]
    size: Option<f32>,
    /// Torus minor radius, in (0, 1).
    #[serde(default)]
    minor_radius: Option<f32>,
    /// |component| ≤ [`MAX_COORD`].
    #[serde(default = "zero")]
    translate: Vector<3>,
    /// Euler angles in degrees, applied X then Y then Z about the fixed
    /// axes ([`EULER`]); |component| ≤ [`MAX_COORD`].
    #[serde(default = "zero")]
    rotate: Vector<3>,
    /// Per axis |s| at most `SCALE[1]` (below `SCALE[0]`, 0 included:
    /// used as given, a note). Every vertex after translate, rotate and
    /// scale must stay within ±[`MAX_COORD`].
    #[serde(default)]
    scale: Option<Scale>,
    /// Mirror the U coordinate (u -> tiling - u): mirrored tangent frames.
    #[serde(default)]
    mirror_u: bool,
    /// Material keys that override the OBJ's MTL material (e.g. its
    /// depth scale or LOD settings); for a `gltf` object, a table of keys
    /// per glTF material name.
    #[serde(default)]
    overrides: Option<Overrides>,
    /// Tracks overriding `translate`, `rotate` and `scale`
    /// (docs/animation.md); the mesh stays within ±[`MAX_COORD`] at
    /// every time.
    #[serde(default)]
    animation: Option<AnimationDef>,
}

fn zero() -> Vector<3> {
    Vector([0.0; 3])
}

struct Ctx<'a> {
    path: &'a Path,
    dir: PathBuf,
    spans: Spans,
    /// The notes of values used other than as written (see
    /// [`Ctx::fit`]), in the order met.
    notes: RefCell<Vec<String>>,
    /// Built-in meshes made so far, by shape, parameters, tiling and
    /// `mirror_u`: objects with the same ones share one.
    builtins: RefCell<HashMap<BuiltinKey, Arc<Mesh>>>,
}

/// What makes a built-in mesh: its name, the bits of its size (plane) or
/// minor radius (torus), of its tiling, and whether its U is mirrored.
type BuiltinKey = (String, u32, u32, bool);

impl Ctx<'_> {
    /// A field error, with the field's line where the text has one.
    fn field(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        let field = field.into();
        let message = message.into();
        let message = match self.spans.line_of(&field) {
            Some(line) => format!("line {line}: {message}"),
            None => message,
        };
        SceneError::Field {
            path: self.path.to_path_buf(),
            field,
            message,
        }
    }

    /// A path written in field `field`, resolved against the scene's
    /// directory; an empty one is an error.
    fn resolve(&self, field: &str, p: &str) -> Result<PathBuf, SceneError> {
        if p.trim().is_empty() {
            return Err(self.field(field, "the path is empty"));
        }
        let p = Path::new(p);
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir.join(p)
        })
    }

    /// A rule's verdict ([`crate::validate`]) on field `field`.
    fn rule<T>(&self, field: &str, verdict: validate::Rule<T>) -> Result<T, SceneError> {
        verdict.map_err(|m| self.field(field, m))
    }

    /// A fitting rule's verdict ([`crate::validate::Fit`]) on field
    /// `field`: the value to use, with a note when it is not the value
    /// written.
    fn fit<T>(&self, field: &str, verdict: validate::Fit<T>) -> Result<T, SceneError> {
        let (v, adjust) = verdict.map_err(|m| self.field(field, m))?;
        if let Some(a) = adjust {
            self.note(field, a.note());
        }
        Ok(v)
    }

    /// A note on field `field`.
    fn note(&self, field: &str, message: impl std::fmt::Display) {
        self.notes
            .borrow_mut()
            .push(format!("{}: `{field}`: {message}", self.path.display()));
    }

    /// A position, target, `up`, translation or rotation: within
    /// ±[`MAX_COORD`].
    fn coord(&self, field: &str, v: Vector<3>) -> Result<Vec3, SceneError> {
        self.rule(field, validate::coord(Vec3::from(v.0)))
    }

    /// The scene error of a track module's `(field, message)`.
    fn track(&self, (field, message): FieldError) -> SceneError {
        self.field(field, message)
    }
}

fn read(path: &Path) -> Result<Vec<u8>, SceneError> {
    crate::file::read_regular(path).map_err(|error| SceneError::Io {
        path: path.to_path_buf(),
        error,
    })
}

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

/// An object's material.
enum ObjectMaterial {
    /// The index of a `[materials.NAME]` material.
    Scene(usize),
    /// The material built from its OBJ's MTL, for the caller to append.
    Mtl(Box<Material>),
}

/// One object, and its material.
fn object(
    ctx: &Ctx,
    i: usize,
    o: &ObjectDef,
    names: &BTreeMap<String, usize>,
    notes: &mut Vec<String>,
) -> Result<(Object, ObjectMaterial), SceneError> {
    let field = |k: &str| format!("objects[{i}].{k}");
    let translate = ctx.coord(&field("translate"), o.translate)?;
    let rotate = ctx.coord(&field("rotate"), o.rotate)?;
    let tiling = ctx.rule(&field("tiling"), validate::tiling(o.tiling))?;
    let scale = object_scale(ctx, &field("scale"), o.scale)?;
    if o.overrides.is_some() && o.material.is_some() {
        return Err(ctx.field(
            field("overrides"),
            "overrides apply to the OBJ's MTL material, and this object names `material`",
        ));
    }
    let overrides = match &o.overrides {
        Some(Overrides::Named(tables)) => {
            let name = tables.keys().next().cloned().unwrap_or_default();
            return Err(ctx.field(
                field(&format!("overrides.{name}")),
                format!(
                    "`{name}` is not a material key (tables per material name are for \
                     `gltf` objects)"
                ),
            ));
        }
        Some(Overrides::Keys(keys)) => Some(&**keys),
        None => None,
    };
    let (mesh, obj_material) = object_mesh(ctx, i, o, tiling)?;
    let rest = Trs {
        translation: translate,
        rotation: tracks::euler_quat(rotate),
        scale,
    };
    let rest_parts = (translate, rotate, scale);
    let motion = match &o.animation {
        Some(a) => tracks::object_motion(&format!("objects[{i}]"), a, rest, &mesh)
            .map_err(|e| ctx.track(e))?,
        None => None,
    };
    // The still pose, or the pose at time 0.
    let transform = motion
        .as_ref()
        .map_or(rest.matrix(), |m| m.transform_at(0.0));
    if motion.is_none() {
        still_in_range(ctx, i, &mesh, rest_parts)?;
    }
    let material = object_material(ctx, i, o, names, (obj_material, overrides), notes)?;
    let object = Object {
        name: o.name.clone().unwrap_or_else(|| format!("object{i}")),
        mesh,
        material: 0,
        transform,
        uv_max: tiling,
        motion,
        skin: None,
    };
    Ok((object, material))
}

/// Object `i`'s material: the scene material it names, or the one built
/// from its OBJ's MTL material (with the object's `overrides`).
fn object_material(
    ctx: &Ctx,
    i: usize,
    o: &ObjectDef,
    names: &BTreeMap<String, usize>,
    (obj_material, overrides): (Option<(PathBuf, ObjMaterial)>, Option<&MaterialDef>),
    notes: &mut Vec<String>,
) -> Result<ObjectMaterial, SceneError> {
    let field = |k: &str| format!("objects[{i}].{k}");
    Ok(match (&o.material, obj_material) {
        (Some(name), _) => ObjectMaterial::Scene(*names.get(name).ok_or_else(|| {
            ctx.field(
                field("material"),
                format!(
                    "no material `{name}` (defined: {})",
                    names.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })?),
        (None, Some((obj_path, mtl))) => {
            let mtl = mtl.map_err(|e| e.referenced(ctx.path, field("material")))?;
            let Some(mtl) = mtl else {
                return Err(ctx.field(
                    field("material"),
                    format!(
                        "missing, and {} names no MTL material (`usemtl`)",
                        obj_path.display()
                    ),
                ));
            };
            let source = Source::Mtl {
                object: i,
                mtl: &mtl,
                overrides,
            };
            let material = build_material(ctx, &mtl.name, &source, None, notes)?;
            ObjectMaterial::Mtl(Box::new(material))
        }
        (None, None) => {
            return Err(ctx.field(
                field("material"),
                "missing (a built-in mesh has no MTL material)",
            ))
        }
    })
}

/// An object's mesh (built-in, or an OBJ file with its MTL material's
/// result and path), UVs × `tiling`, U mirrored with `mirror_u`. Built-in
/// meshes are made once per shape, parameters, tiling and mirroring and
/// shared.
fn object_mesh(ctx: &Ctx, i: usize, o: &ObjectDef, tiling: f32) -> Result<ObjectMesh, SceneError> {
    let finish = |mut mesh: Mesh| {
        if o.mirror_u {
            mesh.map_uv(|uv| [tiling - uv[0], uv[1]]);
        }
        Arc::new(mesh)
    };
    let (mesh, obj) = built_or_obj(ctx, i, o, tiling)?;
    let Some(shape) = mesh else {
        let (mesh, path, material) = obj.expect("an OBJ when not built in");
        return Ok((finish(mesh), Some((path, material))));
    };
    let param = match shape {
        Shape::Plane { size } => size.to_bits(),
        Shape::Torus { minor } => minor.to_bits(),
        _ => 0,
    };
    let key = (
        o.mesh.clone().unwrap_or_default(),
        param,
        tiling.to_bits(),
        o.mirror_u,
    );
    if let Some(m) = ctx.builtins.borrow().get(&key) {
        return Ok((m.clone(), None));
    }
    let mesh = finish(Mesh::shape(shape, tiling));
    ctx.builtins.borrow_mut().insert(key, mesh.clone());
    Ok((mesh, None))
}

/// An object's (shared) mesh, and for an OBJ file its path and MTL
/// material's result.
type ObjectMesh = (Arc<Mesh>, Option<(PathBuf, ObjMaterial)>);

/// A built-in object's shape, or an OBJ object's mesh with its path and
/// MTL material's result.
type BuiltOrObj = (Option<Shape>, Option<(Mesh, PathBuf, ObjMaterial)>);

/// The shape of a built-in mesh, or the loaded OBJ file (see
/// [`object_mesh`]).
fn built_or_obj(ctx: &Ctx, i: usize, o: &ObjectDef, tiling: f32) -> Result<BuiltOrObj, SceneError> {
    let field = |k: &str| format!("objects[{i}].{k}");
    let Some(mesh_spec) = o.mesh.as_deref() else {
        return Err(ctx.field(
            field("mesh"),
            "missing: a built-in mesh, an OBJ file, or `gltf = \"FILE\"` instead",
        ));
    };
    // A key of one built-in's shape on another mesh would be ignored:
    // refused instead, as unknown keys are.
    for (key, given, applies) in [
        ("size", o.size.is_some(), "plane"),
        ("minor_radius", o.minor_radius.is_some(), "torus"),
    ] {
        if given && mesh_spec != applies {
            return Err(ctx.field(
                field(key),
                format!("applies only to `mesh = \"{applies}\"`, not to `{mesh_spec}`"),
            ));
        }
    }
    Ok(match mesh_spec {
        "plane" => {
            let size = ctx.rule(&field("size"), validate::plane_size(o.size.unwrap_or(2.0)))?;
            (Some(Shape::Plane { size }), None)
        }
        "sphere" => (Some(Shape::Sphere), None),
        "cube" => (Some(Shape::Cube), None),
        "torus" => {
            let minor = o.minor_radius.unwrap_or(0.4);
            let minor = ctx.rule(&field("minor_radius"), validate::minor_radius(minor))?;
            (Some(Shape::Torus { minor }), None)
        }
        spec => {
            let p = ctx.resolve(&field("mesh"), spec)?;
            let is_obj = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj"));
            if !is_obj {
                return Err(ctx.field(
                    field("mesh"),
                    format!(
                        "`{spec}` is neither a built-in mesh ({}) nor an OBJ file (`.obj`)",
                        BUILTIN_MESHES.join(", ")
                    ),
                ));
            }
            let loaded =
                obj::load(&p, tiling).map_err(|e| e.referenced(ctx.path, field("mesh")))?;
            if let Some(object) = &loaded.untextured {
                let e = SceneError::Mesh {
                    path: p.clone(),
                    message: obj::no_uvs_message(object),
                };
                return Err(e.referenced(ctx.path, field("mesh")));
            }
            (None, Some((loaded.mesh, p, loaded.material)))
        }
    })
}

/// What an OBJ file says of its material ([`obj::LoadedObj::material`]).
type ObjMaterial = Result<Option<MtlMaterial>, SceneError>;

/// Object `i` at rest (translate, rotate in degrees, scale) places every
/// vertex of `mesh` within ±[`MAX_COORD`].
fn still_in_range(
    ctx: &Ctx,
    i: usize,
    mesh: &Mesh,
    (translate, rotate, scale): (Vec3, Vec3, Vec3),
) -> Result<(), SceneError> {
    // Every vertex of a still object where the renderer will put it, in
    // f64 so that the check itself cannot overflow. (`object_motion` has
    // checked a moving object's bound over all times.)
    let (z, y, x) = tracks::euler_radians(rotate);
    let exact = DMat4::from_scale_rotation_translation(
        scale.as_dvec3(),
        DQuat::from_euler(EULER, z as f64, y as f64, x as f64),
        translate.as_dvec3(),
    );
    validate::placed_in_range(exact, mesh, validate::mesh_box(mesh)).map_err(|(v, p)| {
        ctx.field(
            format!("objects[{i}]"),
            format!(
                "translate, rotate and scale place the vertex {v:?} at {p:?}, outside ±{MAX_COORD:e}"
            ),
        )
    })?;
    Ok(())
}

/// Where a material's keys come from.
enum Source<'a> {
    /// A `[materials.NAME]` table.
    Scene {
        prefix: String,
        def: &'a MaterialDef,
    },
    /// An OBJ's MTL material, with the object's `overrides`.
    Mtl {
        object: usize,
        mtl: &'a MtlMaterial,
        overrides: Option<&'a MaterialDef>,
    },
}

/// An image a material names: written in a scene field, or in an MTL
/// statement.
enum MapRef<'a> {
    Scene {
        field: String,
        spec: &'a str,
    },
    Mtl {
        field: String,
        map: &'a MtlMap,
        library: &'a Path,
    },
}

impl MapRef<'_> {
    /// The field and file this map was named by.
    fn origin(&self) -> ImageSource {
        match self {
            MapRef::Scene { field, spec } => ImageSource {
                field: field.clone(),
                file: spec.to_string(),
            },
            MapRef::Mtl { field, map, .. } => ImageSource {
                field: field.clone(),
                file: map.file.display().to_string(),
            },
        }
    }
}

impl Source<'_> {
    /// The image for `slot`, if any.
    fn map(&self, slot: Slot) -> Option<MapRef<'_>> {
        fn scene<'d>(slot: Slot, prefix: &str, def: &'d MaterialDef) -> Option<(String, &'d str)> {
            let spec = match slot {
                Slot::Height => def.height.as_deref(),
                Slot::Normal => def.normal.as_deref(),
                Slot::Albedo => def.albedo.as_deref(),
            };
            spec.map(|spec| (format!("{prefix}.{}", slot.key()), spec))
        }
        match self {
            Source::Scene { prefix, def } => {
                scene(slot, prefix, def).map(|(field, spec)| MapRef::Scene { field, spec })
            }
            Source::Mtl {
                object,
                mtl,
                overrides,
            } => {
                if let Some((field, spec)) =
                    overrides.and_then(|d| scene(slot, &format!("objects[{object}].overrides"), d))
                {
                    return Some(MapRef::Scene { field, spec });
                }
                let map = match slot {
                    Slot::Height => mtl.height.as_ref(),
                    Slot::Normal => mtl.normal.as_ref(),
                    Slot::Albedo => mtl.albedo.as_ref(),
                }?;
                Some(MapRef::Mtl {
                    field: format!("objects[{object}].material"),
                    map,
                    library: &mtl.library,
                })
            }
        }
    }

    /// The keys as one definition (overrides applied; MTL paths are
    /// carried by [`Source::map`], not here).
    fn def(&self) -> MaterialDef {
        match self {
            Source::Scene { def, .. } => (*def).clone(),
            Source::Mtl { mtl, overrides, .. } => {
                let base = MaterialDef {
                    depth_scale: mtl.depth_scale.map(|(v, _)| v),
                    emissive: mtl.emissive.map(|(v, _)| v),
                    ..Default::default()
                };
                match overrides {
                    Some(over) => base.overridden_by(over),
                    None => base,
                }
            }
        }
    }

    /// The depth scale a scene key sets (not an MTL `-bm`).
    fn scene_depth_scale(&self) -> Option<f32> {
        match self {
            Source::Scene { def, .. } => def.depth_scale,
            Source::Mtl { overrides, .. } => overrides.and_then(|d| d.depth_scale),
        }
    }

    /// An error for parameter `key` of this material.
    fn param_error(&self, ctx: &Ctx, key: &str, message: String) -> SceneError {
        match self {
            Source::Scene { prefix, .. } => ctx.field(format!("{prefix}.{key}"), message),
            Source::Mtl {
                object,
                mtl,
                overrides,
            } => {
                if overrides.is_some_and(|d| d.sets(key)) {
                    return ctx.field(format!("objects[{object}].overrides.{key}"), message);
                }
                let error = match (key, mtl.depth_scale, mtl.emissive) {
                    ("depth_scale", Some((bm, line)), _) => SceneError::Syntax {
                        path: mtl.library.clone(),
                        line,
                        message: format!("`-bm {bm}`: depth_scale {message}"),
                    },
                    ("emissive", _, Some((_, line))) => SceneError::Syntax {
                        path: mtl.library.clone(),
                        line,
                        message: format!("`Ke`: emissive {message}"),
                    },
                    _ => SceneError::Syntax {
                        path: mtl.library.clone(),
                        line: 1,
                        message: format!("material `{}`: {key} {message}", mtl.name),
                    },
                };
                error.referenced(ctx.path, format!("objects[{object}].material"))
            }
        }
    }
}

/// The image of `slot` for a material: a built-in, or a file read and
/// decoded; errors name the field (and the MTL statement) and the file.
/// An MTL `bump`/`map_Bump` image that looks like a normal map
/// ([`crate::images::looks_like_normal_map`]) comes back as the normal
/// map (the second part) with no height, and a note. A DDS or KTX2 file
/// is read by [`crate::texfile`]; its BC4 height, BC5 normal or BC1/2/3/7
/// albedo levels are put in `blocks` (an albedo in blocks comes back as no
/// image).
fn load_map(
    ctx: &Ctx,
    slot: Slot,
    r: &MapRef,
    notes: &mut Vec<String>,
    blocks: &mut Option<BlockLevels>,
) -> Result<(Option<HeightMap>, Option<Rgba8Image>), SceneError> {
    let (field, path) = match r {
        MapRef::Scene { field, spec } => {
            if let Some(name) = spec.strip_prefix("builtin:") {
                return builtin(ctx, slot, field, name);
            }
            (field, ctx.resolve(field, spec)?)
        }
        MapRef::Mtl { field, map, .. } => (field, map.file.clone()),
    };
    let wrap = |e: SceneError| match r {
        MapRef::Scene { field, .. } => e.referenced(ctx.path, field.as_str()),
        MapRef::Mtl {
            field,
            map,
            library,
        } => SceneError::Syntax {
            path: library.to_path_buf(),
            line: map.line,
            message: format!("`{}`: {e}", map.keyword),
        }
        .referenced(ctx.path, field.as_str()),
    };
    let bytes = read(&path).map_err(wrap)?;
    if crate::texfile::is_container(&bytes) {
        return container_map(slot, &path, &bytes, field, blocks, notes).map_err(wrap);
    }
    match slot {
        Slot::Height => {
            if let MapRef::Mtl { map, library, .. } = r {
                if !map.keyword.eq_ignore_ascii_case("disp") {
                    if let Bump::Normal(img) =
                        crate::images::decode_bump(&path, &bytes).map_err(wrap)?
                    {
                        notes.push(format!(
                            "{}:{}: `{}` {} looks like a tangent-space normal map: `{field}` \
                             uses it as its normal map, with a flat height (depth_scale 0, \
                             `-bm` not used); a scene `overrides.height` is taken as heights",
                            library.display(),
                            map.line,
                            map.keyword,
                            path.display()
                        ));
                        return Ok((None, Some(img)));
                    }
                }
            }
            let (map, note) = HeightMap::decode(&path, &bytes).map_err(wrap)?;
            if let Some(n) = note {
                notes.push(format!("{}: `{field}`: {n}", path.display()));
            }
            Ok((Some(map), None))
        }
        Slot::Normal | Slot::Albedo => {
            let img = Rgba8Image::decode(&path, &bytes).map_err(wrap)?;
            Ok((None, Some(img)))
        }
    }
}

/// The image of `slot` from a DDS or KTX2 file's bytes (see
/// [`load_map`]).
fn container_map(
    slot: Slot,
    path: &Path,
    bytes: &[u8],
    field: &str,
    blocks: &mut Option<BlockLevels>,
    notes: &mut Vec<String>,
) -> Result<(Option<HeightMap>, Option<Rgba8Image>), SceneError> {
    let err = |message: String| SceneError::Image {
        path: path.to_path_buf(),
        message,
    };
    let t = crate::texfile::parse(bytes).map_err(err)?;
    let uploaded = match slot {
        Slot::Height => t.format == TexFormat::Bc4,
        Slot::Normal => t.format == TexFormat::Bc5,
        Slot::Albedo => t.format.is_colour_blocks(),
    };
    if uploaded {
        *blocks = Some(BlockLevels {
            format: t.format,
            width: t.width,
            height: t.height,
            levels: t.levels.clone().into(),
        });
    }
    if slot == Slot::Albedo && uploaded {
        let full = crate::texfile::full_chain(t.width, t.height);
        if !t.format.is_srgb() || (t.levels.len() as u32) < full {
            notes.push(format!(
                "{}: `{field}`: {} {}: sampled as sRGB colour{}",
                path.display(),
                t.container,
                t.format.name(),
                if (t.levels.len() as u32) < full {
                    format!(
                        ", with the file's {} of {full} mip levels (no further levels are made \
                         from colour blocks: minified beyond them, it aliases)",
                        t.levels.len()
                    )
                } else {
                    String::new()
                }
            ));
        }
        return Ok((None, None));
    }
    match slot {
        Slot::Height => Ok((Some(HeightMap::from_texfile(&t).map_err(err)?), None)),
        Slot::Normal | Slot::Albedo => Ok((
            None,
            Some(Rgba8Image::from_texfile(&t, slot == Slot::Normal).map_err(err)?),
        )),
    }
}

/// A `builtin:NAME` image.
fn builtin(
    ctx: &Ctx,
    slot: Slot,
    field: &str,
    name: &str,
) -> Result<(Option<HeightMap>, Option<Rgba8Image>), SceneError> {
    match (slot, name) {
        (Slot::Height, "cobblestone") => Ok((Some(cobblestone_material().height), None)),
        (Slot::Albedo, "cobblestone") => Ok((None, cobblestone_material().albedo)),
        (Slot::Normal, _) => Err(ctx.field(
            field,
            format!(
                "`builtin:{name}` is not a known built-in normal map: there are none \
                 (leave `normal` unset to derive normals from the height map)"
            ),
        )),
        _ => Err(ctx.field(
            field,
            format!(
                "`builtin:{name}` is not a known built-in (known: {})",
                BUILTIN_IMAGES.join(", ")
            ),
        )),
    }
}

/// A material from `source`. With a `base` (a glTF material), the images
/// `source` does not name are base's. A material without a height map of
/// its own (an MTL bump that is a normal map, a base without one in
/// `source`) has a flat height and depth scale 0 unless `source` sets one.
fn build_material(
    ctx: &Ctx,
    name: &str,
    source: &Source,
    base: Option<Material>,
    notes: &mut Vec<String>,
) -> Result<Material, SceneError> {
    let (mut height_blocks, mut normal_blocks, mut albedo_blocks) = (None, None, None);
    let (height, bump_normal) = match source.map(Slot::Height) {
        Some(r) => load_map(ctx, Slot::Height, &r, notes, &mut height_blocks)?,
        None => (None, None),
    };
    let flat = height.is_none();
    let height = match (height, &base) {
        (Some(h), _) => Some(h),
        (None, _) if bump_normal.is_some() => Some(HeightMap::flat()),
        (None, base) => base.as_ref().map(|b| b.height.clone()),
    };
    let dynamic_def = source.def().dynamic;
    // A dynamic field without a `height` image rests on its constant
    // `base` (crate::dynamic); the material's map is then a placeholder.
    let rest = height.clone();
    let height = height.or_else(|| dynamic_def.as_ref().map(|_| crate::dynamic::placeholder()));
    let Some(height) = height else {
        return Err(missing_height(ctx, source));
    };
    let base = base.unwrap_or_else(blank_base);
    let (normal, normal_origin) = match (source.map(Slot::Normal), bump_normal) {
        (Some(r), bump) => {
            if bump.is_some() {
                notes.push(format!(
                    "{}: `{}` names the normal map, so the bump image that looks like one is \
                     not used",
                    ctx.path.display(),
                    r.origin().field
                ));
            }
            let map = load_map(ctx, Slot::Normal, &r, notes, &mut normal_blocks)?.1;
            (map, Some(r.origin()))
        }
        (None, Some(bump)) => (Some(bump), source.map(Slot::Height).map(|r| r.origin())),
        (None, None) => (base.normal, base.sources.normal),
    };
    let albedo = match source.map(Slot::Albedo) {
        Some(r) => load_map(ctx, Slot::Albedo, &r, notes, &mut albedo_blocks)?.1,
        None => base.albedo,
    };
    let mut m = source.def();
    if flat {
        m.depth_scale = Some(source.scene_depth_scale().unwrap_or(0.0));
    }
    // A glTF base's sampler wrapping holds unless `source` sets one.
    let mut params = material_params(ctx, source, &m, &base.params)?;
    let (height_blocks, normal_blocks) =
        files_compression(ctx, source, &m, &mut params, (height_blocks, normal_blocks))?;
    check_params(ctx, source, &params, dynamic_def.is_some())?;
    let dynamic = match &dynamic_def {
        Some(v) => Some(dynamic_material(
            ctx,
            source,
            v,
            rest,
            &params,
            normal.is_some(),
        )?),
        None => None,
    };
    let sizes = normal.as_ref().map(|n| (n.width, n.height));
    validate::packed_sizes(params.packed, sizes, (height.width, height.height))
        .map_err(|m| source.param_error(ctx, "packed", m))?;
    let origin = |slot: Slot| source.map(slot).map(|r| r.origin());
    // An albedo the scene file names replaces the base material's, and
    // its mapping with it.
    let uv_maps = overridden_uv_maps(base.uv_maps, origin(Slot::Albedo).is_some());
    Ok(Material {
        name: name.to_string(),
        height,
        normal,
        albedo,
        params,
        dynamic,
        surface: base.surface,
        emissive_map: base.emissive_map,
        uv_maps,
        sources: ImageSources {
            height: if flat {
                base.sources.height
            } else {
                origin(Slot::Height)
            },
            normal: normal_origin,
            albedo: origin(Slot::Albedo).or(base.sources.albedo),
            height_blocks,
            normal_blocks,
            albedo_blocks,
        },
    })
}

/// The base of a material that overrides none: no maps, default
/// parameters.
fn blank_base() -> Material {
    Material {
        name: String::new(),
        height: HeightMap::flat(),
        normal: None,
        albedo: None,
        params: MaterialParams::default(),
        dynamic: None,
        surface: None,
        emissive_map: None,
        sources: ImageSources::default(),
        uv_maps: Default::default(),
    }
}

/// Maps read from texture files that hold BC blocks are uploaded as they
/// are, so they make the material compressed; a scene file that asks for
/// `compression = "none"` then is an error naming the file. Returns the
/// height's and normal's block levels.
fn files_compression(
    ctx: &Ctx,
    source: &Source,
    m: &MaterialDef,
    params: &mut MaterialParams,
    (height_blocks, normal_blocks): (Option<BlockLevels>, Option<BlockLevels>),
) -> Result<(Option<FileBlocks>, Option<FileBlocks>), SceneError> {
    let (height_blocks, normal_blocks) = (
        height_blocks.map(|b: BlockLevels| b.levels),
        normal_blocks.map(|b: BlockLevels| b.levels),
    );
    let files_blocks = [
        (Slot::Height, &height_blocks),
        (Slot::Normal, &normal_blocks),
    ];
    if let Some((slot, _)) = files_blocks.iter().find(|(_, b)| b.is_some()) {
        let file = source
            .map(*slot)
            .map(|r| r.origin().file)
            .unwrap_or_default();
        let format = if *slot == Slot::Height { "BC4" } else { "BC5" };
        if params.compression == Compression::None && m.compression.is_some() {
            return Err(source.param_error(
                ctx,
                "compression",
                format!(
                    "`{}` ({file}) holds {format} blocks, which are uploaded as they are: \
                     remove `compression = \"none\"`, or give an uncompressed image",
                    slot.key()
                ),
            ));
        }
        params.compression = Compression::Bc;
    }
    Ok((height_blocks, normal_blocks))
}

/// The parameters' ranges, and what a dynamic material cannot be (packed,
/// compressed), as errors naming the field.
fn check_params(
    ctx: &Ctx,
    source: &Source,
    params: &MaterialParams,
    dynamic: bool,
) -> Result<(), SceneError> {
    params
        .validate()
        .map_err(|(field, message)| source.param_error(ctx, field, message))?;
    validate::packed_static(params.packed, dynamic)
        .map_err(|m| source.param_error(ctx, "packed", m))?;
    validate::compression(params, dynamic)
        .map_err(|m| source.param_error(ctx, "compression", m))?;
    Ok(())
}

/// A base material's colour-map mappings when a scene file's override
/// replaces its albedo (`replaced`): the new image reads the material's
/// own texture coordinates.
fn overridden_uv_maps(base: crate::material::UvMaps, replaced: bool) -> crate::material::UvMaps {
    crate::material::UvMaps {
        albedo: base.albedo.filter(|_| !replaced),
        ..base
    }
}

/// The error of a material without a height map, for its source.
fn missing_height(ctx: &Ctx, source: &Source) -> SceneError {
    match source {
        Source::Scene { prefix, .. } => ctx.field(
            format!("{prefix}.height"),
            "missing: every parallax material needs a height map",
        ),
        Source::Mtl { object, mtl, .. } => SceneError::Syntax {
            path: mtl.library.clone(),
            line: 1,
            message: format!(
                "material `{}` has no height map (`disp` or `bump`)",
                mtl.name
            ),
        }
        .referenced(ctx.path, format!("objects[{object}].material")),
    }
}

/// The parameters `m` sets (from `source`), cobble's defaults for the
/// others (`base`'s addressing and magnification: a glTF material's
/// sampler);
/// integers and names checked, the ranges checked by the caller.
fn material_params(
    ctx: &Ctx,
    source: &Source,
    m: &MaterialDef,
    base: &MaterialParams,
) -> Result<MaterialParams, SceneError> {
    let d = MaterialParams {
        addressing: base.addressing,
        magnify: base.magnify,
        ..MaterialParams::default()
    };
    let count = |k: &str, v: Option<i64>, dv: u32| -> Result<u32, SceneError> {
        match v {
            None => Ok(dv),
            Some(x) if (0..=u32::MAX as i64).contains(&x) => Ok(x as u32),
            Some(x) => {
                Err(source.param_error(ctx, k, format!("must be a non-negative integer, got {x}")))
            }
        }
    };
    let choice =
        |k: &str, v: &Option<String>, options: &[&str]| -> Result<Option<usize>, SceneError> {
            match v {
                None => Ok(None),
                Some(s) => options
                    .iter()
                    .position(|o| o == s)
                    .map(Some)
                    .ok_or_else(|| {
                        source.param_error(ctx, k, format!("must be one of {options:?}, got `{s}`"))
                    }),
            }
        };
    let params = MaterialParams {
        depth_scale: m.depth_scale.unwrap_or(d.depth_scale),
        n_min: count("n_min", m.n_min, d.n_min)?,
        n_max: count("n_max", m.n_max, d.n_max)?,
        lod_threshold: m.lod_threshold.unwrap_or(d.lod_threshold),
        lod_band: m.lod_band.unwrap_or(d.lod_band),
        shadows: m.shadows.unwrap_or(d.shadows),
        shadow_softening: m.shadow_softening.unwrap_or(d.shadow_softening),
        height_convention: match choice(
            "height_convention",
            &m.height_convention,
            &["height", "depth"],
        )? {
            Some(1) => HeightConvention::Depth,
            Some(_) => HeightConvention::Height,
            None => d.height_convention,
        },
        normal_convention: match choice("normal_convention", &m.normal_convention, &["gl", "dx"])? {
            Some(1) => NormalConvention::Dx,
            Some(_) => NormalConvention::Gl,
            None => d.normal_convention,
        },
        addressing: match &m.addressing {
            None => d.addressing,
            Some(a) => {
                let names = ["repeat", "clamp", "mirror"];
                let wraps = [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror];
                let one = |s: &String| -> Result<Wrap, SceneError> {
                    Ok(wraps[choice("addressing", &Some(s.clone()), &names)?.unwrap_or(0)])
                };
                match a {
                    AddressingDef::Both(s) => Addressing::both(one(s)?),
                    AddressingDef::Axes([u, v]) => Addressing {
                        u: one(u)?,
                        v: one(v)?,
                    },
                }
            }
        },
        pixel_depth: m.pixel_depth.unwrap_or(d.pixel_depth),
        discard_outside: m.discard_outside.unwrap_or(d.discard_outside),
        specular: m.specular.unwrap_or(d.specular),
        specular_power: m.specular_power.unwrap_or(d.specular_power),
        packed: m.packed.unwrap_or(d.packed),
        emissive: m.emissive.unwrap_or(d.emissive),
        compression: match choice("compression", &m.compression, &["none", "bc"])? {
            Some(1) => Compression::Bc,
            Some(_) => Compression::None,
            None => d.compression,
        },
        magnify: match choice("magnify", &m.magnify, &["linear", "nearest"])? {
            Some(1) => Filter::Nearest,
            Some(_) => Filter::Linear,
            None => d.magnify,
        },
        brdf: match choice("brdf", &m.brdf, &["blinn-phong", "metallic-roughness"])? {
            Some(1) => Brdf::MetallicRoughness,
            Some(_) => Brdf::BlinnPhong,
            None => d.brdf,
        },
        metallic: m.metallic.unwrap_or(d.metallic),
        roughness: m.roughness.unwrap_or(d.roughness),
        occlusion_strength: d.occlusion_strength,
        alpha_cutoff: m.alpha_cutoff.or(d.alpha_cutoff),
    };
    Ok(params)
}

/// An object's `scale` as three factors, each |s| at most `SCALE[1]`
/// (smaller than `SCALE[0]`, 0 included: used as given, with a note).
fn object_scale(ctx: &Ctx, field: &str, scale: Option<Scale>) -> Result<Vec3, SceneError> {
    let scale = match scale {
        None => Vec3::ONE,
        Some(Scale::Uniform(s)) => Vec3::splat(s),
        Some(Scale::Axes(a)) => Vec3::from(a),
    };
    let scale = ctx.rule(field, validate::scale(scale))?;
    if let Some(n) = validate::scale_note(scale) {
        ctx.note(field, n);
    }
    Ok(scale)
}

/// The overrides of glTF object `i` (the file at `path`, `included`): a
/// table per material name the file's scene uses with textures (a height
/// map needs texture coordinates). Returns the materials no table gives a
/// height (drawn flat).
fn check_overrides<'a>(
    ctx: &Ctx,
    i: usize,
    path: &Path,
    included: &'a crate::gltf::Included,
    tables: &BTreeMap<String, MaterialDef>,
) -> Result<Vec<&'a str>, SceneError> {
    let field = |k: &str| format!("objects[{i}].{k}");
    // A height map needs texture coordinates: not on a material that a
    // primitive without them also draws.
    for (_, base, item) in &included.untextured {
        if tables.get(base).and_then(|d| d.height.as_ref()).is_some() {
            return Err(ctx.field(
                field(&format!("overrides.{base}.height")),
                format!(
                    "material `{base}` of {} is also drawn by {item}, which has no TEXCOORD_0: \
                     a height map needs texture coordinates",
                    path.display()
                ),
            ));
        }
    }
    // The materials a table may name: not the untextured variants.
    let names = crate::gltf::textured_names(&included.materials, &included.untextured);
    if let Some(name) = tables.keys().find(|k| !names.contains(&k.as_str())) {
        return Err(ctx.field(
            field(&format!("overrides.{name}")),
            format!(
                "no material `{name}` is used by the scene of {} (its materials: {})",
                path.display(),
                names.join(", ")
            ),
        ));
    }
    let flat: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| tables.get(*n).and_then(|d| d.height.as_ref()).is_none())
        .collect();
    Ok(flat)
}

/// A `gltf = "FILE"` object (docs/gltf.md): the file's objects placed by
/// `translate`, `rotate` and `scale`, with UVs × `tiling` (named
/// `NAME/NODE` when the object has a `name`), and its materials, each
/// with the `overrides` table of its name over it.
fn gltf_objects(
    ctx: &Ctx,
    i: usize,
    o: &ObjectDef,
    spec: &str,
    materials: &mut Vec<Material>,
    objects: &mut Vec<Object>,
    notes: &mut Vec<String>,
) -> Result<(), SceneError> {
    let field = |k: &str| format!("objects[{i}].{k}");
    let not_here = [
        ("mesh", o.mesh.is_some()),
        ("material", o.material.is_some()),
        ("size", o.size.is_some()),
        ("minor_radius", o.minor_radius.is_some()),
        ("mirror_u", o.mirror_u),
        ("animation", o.animation.is_some()),
    ];
    if let Some((key, _)) = not_here.iter().find(|(_, set)| *set) {
        return Err(ctx.field(
            field(key),
            "not for a `gltf` object: its meshes, materials and animation come from the file \
             (`overrides.NAME` changes a glTF material)",
        ));
    }
    let tiling = ctx.rule(&field("tiling"), validate::tiling(o.tiling))?;
    let translation = ctx.coord(&field("translate"), o.translate)?;
    let r = ctx.coord(&field("rotate"), o.rotate)?;
    let scale = object_scale(ctx, &field("scale"), o.scale)?;
    let placement = Trs {
        translation,
        rotation: tracks::euler_quat(r),
        scale,
    };
    let path = ctx.resolve(&field("gltf"), spec)?;
    let mut included = crate::gltf::include(&path, tiling, placement)
        .map_err(|e| e.referenced(ctx.path, field("gltf")))?;
    notes.append(&mut included.notes);
    let tables = match &o.overrides {
        None => Default::default(),
        Some(Overrides::Named(tables)) => tables.clone(),
        Some(Overrides::Keys(_)) => {
            return Err(ctx.field(
                field("overrides"),
                "a `gltf` object's overrides are tables per glTF material name, \
                 e.g. `[objects.overrides.Stone]` with `height = \"stone.png\"`",
            ))
        }
    };
    let flat = check_overrides(ctx, i, &path, &included, &tables)?;
    notes.extend(crate::gltf::flat_note(&path, &flat));
    let first = materials.len();
    for (k, base) in included.materials.into_iter().enumerate() {
        let table = (!included.untextured.iter().any(|(u, ..)| *u == k))
            .then(|| tables.get(&base.name))
            .flatten();
        let material = match table {
            Some(def) => {
                let name = base.name.clone();
                let prefix = field(&format!("overrides.{name}"));
                let source = Source::Scene { prefix, def };
                build_material(ctx, &name, &source, Some(base), notes)?
            }
            None => base,
        };
        materials.push(material);
    }
    objects.extend(included.objects.into_iter().map(|object| Object {
        name: match &o.name {
            Some(n) => format!("{n}/{}", object.name),
            None => object.name,
        },
        material: first + object.material,
        ..object
    }));
    Ok(())
}

/// The scene side of `crate::dynamic`: field errors with their lines, and
/// footprint images resolved beside the scene file.
struct DynamicLoader<'a, 'c> {
    ctx: &'a Ctx<'c>,
}

impl crate::dynamic::Loader for DynamicLoader<'_, '_> {
    fn error(&self, field: &str, message: String) -> SceneError {
        self.ctx.field(field, message)
    }

    fn image(&self, field: &str, spec: &str) -> Result<(HeightMap, Option<String>), SceneError> {
        let path = self.ctx.resolve(field, spec)?;
        let wrap = |e: SceneError| e.referenced(self.ctx.path, field);
        let bytes = read(&path).map_err(wrap)?;
        HeightMap::decode(&path, &bytes).map_err(wrap)
    }
}

/// A material's `dynamic` table (written in a scene material or an
/// object's `overrides`), checked against the rest of the material.
fn dynamic_material(
    ctx: &Ctx,
    source: &Source,
    v: &toml::Value,
    rest: Option<HeightMap>,
    params: &MaterialParams,
    has_normal: bool,
) -> Result<crate::dynamic::DynamicHeight, SceneError> {
    let prefix = match source {
        Source::Scene { prefix, .. } => prefix.clone(),
        Source::Mtl { object, .. } => format!("objects[{object}].overrides"),
    };
    validate::dynamic_inputs(has_normal, params.height_convention)
        .map_err(|(key, m)| ctx.field(format!("{prefix}.{key}"), m))?;
    let wrap = match params.addressing {
        Addressing::REPEAT => true,
        Addressing::CLAMP => false,
        _ => {
            return Err(ctx.field(
                format!("{prefix}.addressing"),
                "a dynamic height field repeats or clamps on both axes: `repeat` or `clamp`",
            ))
        }
    };
    crate::dynamic::parse(
        &DynamicLoader { ctx },
        &format!("{prefix}.dynamic"),
        v,
        rest,
        wrap,
    )
}
