//! The TOML scene format (see docs/material.md, "Scene files"). Parsing is
//! strict: unknown keys, wrong types and out-of-range values are errors
//! that name the file, the field and (for syntax errors) the line.
//! Relative paths resolve against the scene file's directory.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use crate::def::MaterialDef;
use crate::error::SceneError;
use crate::images::{HeightMap, Rgba8Image};
use crate::material::{Addressing, HeightConvention, Material, MaterialParams, NormalConvention};
use crate::mesh::{Mesh, Shape};
use crate::obj;
use crate::scene::{cobblestone_material, Camera, DirLight, Object, Scene};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    camera: CameraDef,
    #[serde(default)]
    lights: Vec<LightDef>,
    #[serde(default = "default_ambient")]
    ambient: f32,
    #[serde(default)]
    materials: BTreeMap<String, MaterialDef>,
    #[serde(default)]
    objects: Vec<ObjectDef>,
}

fn default_ambient() -> f32 {
    0.1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    position: [f32; 3],
    target: [f32; 3],
    #[serde(default = "default_up")]
    up: [f32; 3],
    #[serde(default = "default_fov")]
    fov: f32,
    #[serde(default = "default_near")]
    near: f32,
    #[serde(default = "default_far")]
    far: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    50.0
}
fn default_near() -> f32 {
    0.05
}
fn default_far() -> f32 {
    100.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    direction: [f32; 3],
    #[serde(default = "default_color")]
    color: [f32; 3],
    #[serde(default = "default_intensity")]
    intensity: f32,
}

fn default_color() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn default_intensity() -> f32 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectDef {
    #[serde(default)]
    name: Option<String>,
    mesh: String,
    #[serde(default)]
    material: Option<String>,
    #[serde(default = "default_tiling")]
    tiling: f32,
    #[serde(default)]
    size: Option<f32>,
    #[serde(default)]
    minor_radius: Option<f32>,
    #[serde(default)]
    translate: [f32; 3],
    /// Euler angles in degrees, applied X then Y then Z.
    #[serde(default)]
    rotate: [f32; 3],
    #[serde(default)]
    scale: Option<ScaleDef>,
    /// Mirror the U coordinate (u -> tiling - u): mirrored tangent frames.
    #[serde(default)]
    mirror_u: bool,
    /// Material keys that override the OBJ's MTL material (e.g. its
    /// depth scale or LOD settings).
    #[serde(default)]
    overrides: Option<MaterialDef>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum ScaleDef {
    Uniform(f32),
    Axes([f32; 3]),
}

fn default_tiling() -> f32 {
    1.0
}

struct Ctx<'a> {
    path: &'a Path,
    dir: PathBuf,
}

impl Ctx<'_> {
    fn field(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Field {
            path: self.path.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }

    fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir.join(p)
        }
    }

    fn finite(&self, field: &str, v: &[f32]) -> Result<(), SceneError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.field(field, format!("must be finite, got {v:?}")))
        }
    }
}

fn read(path: &Path) -> Result<Vec<u8>, SceneError> {
    crate::file::read_regular(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Loads a scene file.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let bytes = read(path)?;
    let text = String::from_utf8(bytes).map_err(|_| SceneError::Parse {
        path: path.to_path_buf(),
        message: "not UTF-8 text".into(),
    })?;
    parse_scene(path, &text)
}

/// Parses scene text as if read from `path` (paths resolve beside it).
pub fn parse_scene(path: &Path, text: &str) -> Result<Scene, SceneError> {
    let def: SceneFile = toml::from_str(text).map_err(|e| SceneError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let ctx = Ctx {
        path,
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let c = &def.camera;
    ctx.finite("camera.position", &c.position)?;
    ctx.finite("camera.target", &c.target)?;
    ctx.finite("camera.up", &c.up)?;
    if !(c.fov > 0.0 && c.fov < 180.0) {
        return Err(ctx.field(
            "camera.fov",
            format!("must be in (0, 180) degrees, got {}", c.fov),
        ));
    }
    if !(c.near > 0.0 && c.far > c.near && c.far.is_finite()) {
        return Err(ctx.field(
            "camera.near",
            format!("need 0 < near < far, got near {} far {}", c.near, c.far),
        ));
    }
    let (pos, target, up) = (
        Vec3::from(c.position),
        Vec3::from(c.target),
        Vec3::from(c.up),
    );
    if (target - pos).length() < 1e-6 {
        return Err(ctx.field("camera.target", "must differ from camera.position"));
    }
    if (target - pos)
        .normalize()
        .cross(up.normalize_or_zero())
        .length()
        < 1e-6
    {
        return Err(ctx.field("camera.up", "must not be parallel to the view direction"));
    }
    let camera = Camera {
        position: pos,
        target,
        up,
        fov_y_deg: c.fov,
        near: c.near,
        far: c.far,
    };
    let mut lights = Vec::new();
    for (i, l) in def.lights.iter().enumerate() {
        let f = format!("lights[{i}].direction");
        ctx.finite(&f, &l.direction)?;
        let d = Vec3::from(l.direction);
        if d.length() < 1e-6 {
            return Err(ctx.field(f, "must not be zero"));
        }
        ctx.finite(&format!("lights[{i}].color"), &l.color)?;
        if !(l.intensity.is_finite() && l.intensity >= 0.0) {
            return Err(ctx.field(format!("lights[{i}].intensity"), "must be finite and >= 0"));
        }
        lights.push(DirLight {
            direction: d.normalize(),
            color: Vec3::from(l.color),
            intensity: l.intensity,
        });
    }
    if !(def.ambient.is_finite() && def.ambient >= 0.0) {
        return Err(ctx.field("ambient", "must be finite and >= 0"));
    }

    let mut notes = Vec::new();
    let mut materials: Vec<Material> = Vec::new();
    let mut names: BTreeMap<String, usize> = BTreeMap::new();
    for (name, m) in &def.materials {
        let mat = build_material(
            &ctx,
            &format!("materials.{name}"),
            name,
            m,
            None,
            &mut notes,
        )?;
        names.insert(name.clone(), materials.len());
        materials.push(mat);
    }

    let mut objects = Vec::new();
    for (i, o) in def.objects.iter().enumerate() {
        let field = |k: &str| format!("objects[{i}].{k}");
        ctx.finite(&field("translate"), &o.translate)?;
        ctx.finite(&field("rotate"), &o.rotate)?;
        if !(o.tiling.is_finite() && o.tiling > 0.0) {
            return Err(ctx.field(field("tiling"), format!("must be > 0, got {}", o.tiling)));
        }
        let scale = match o.scale {
            None => Vec3::ONE,
            Some(ScaleDef::Uniform(s)) => Vec3::splat(s),
            Some(ScaleDef::Axes(a)) => Vec3::from(a),
        };
        if !scale.is_finite() || scale.abs().min_element() < 1e-6 {
            return Err(ctx.field(
                field("scale"),
                format!("must be finite and non-zero, got {scale:?}"),
            ));
        }
        let (mesh, obj_material) = match o.mesh.as_str() {
            "plane" => {
                let size = o.size.unwrap_or(2.0);
                if !(size.is_finite() && size > 0.0) {
                    return Err(ctx.field(field("size"), "must be > 0"));
                }
                (Mesh::shape(Shape::Plane { size }, o.tiling), None)
            }
            "sphere" => (Mesh::shape(Shape::Sphere, o.tiling), None),
            "cube" => (Mesh::shape(Shape::Cube, o.tiling), None),
            "torus" => {
                let minor = o.minor_radius.unwrap_or(0.4);
                if !(minor > 0.0 && minor < 1.0) {
                    return Err(ctx.field(field("minor_radius"), "must be in (0, 1)"));
                }
                (Mesh::shape(Shape::Torus { minor }, o.tiling), None)
            }
            path => {
                let p = ctx.resolve(path);
                let loaded = obj::load(&p, o.tiling)?;
                (loaded.mesh, loaded.material)
            }
        };
        let mut mesh = mesh;
        if o.mirror_u {
            for v in &mut mesh.vertices {
                v.uv[0] = o.tiling - v.uv[0];
            }
            mesh.generate_tangents();
        }
        let material = match (&o.material, obj_material) {
            (Some(name), _) => *names.get(name).ok_or_else(|| {
                ctx.field(
                    field("material"),
                    format!(
                        "no material `{name}` (defined: {})",
                        names.keys().cloned().collect::<Vec<_>>().join(", ")
                    ),
                )
            })?,
            (None, Some((mtl_name, def))) => {
                let def = match &o.overrides {
                    Some(over) => def.overridden_by(over),
                    None => def,
                };
                let mat = build_material(
                    &ctx,
                    &field("mesh"),
                    &mtl_name,
                    &def,
                    Some(&o.mesh),
                    &mut notes,
                )?;
                materials.push(mat);
                materials.len() - 1
            }
            (None, None) => {
                return Err(ctx.field(
                    field("material"),
                    "missing (and the mesh has no MTL material)",
                ))
            }
        };
        let transform = Mat4::from_scale_rotation_translation(
            scale,
            Quat::from_euler(
                EulerRot::ZYX,
                o.rotate[2].to_radians(),
                o.rotate[1].to_radians(),
                o.rotate[0].to_radians(),
            ),
            Vec3::from(o.translate),
        );
        objects.push(Object {
            name: o.name.clone().unwrap_or_else(|| format!("object{i}")),
            mesh,
            material,
            transform,
            uv_max: o.tiling,
        });
    }
    if objects.is_empty() {
        return Err(ctx.field("objects", "a scene needs at least one object"));
    }
    Ok(Scene {
        camera,
        lights,
        ambient: def.ambient,
        objects,
        materials,
        notes,
    })
}

fn load_height(
    ctx: &Ctx,
    field: &str,
    spec: &str,
    notes: &mut Vec<String>,
) -> Result<HeightMap, SceneError> {
    if spec == "builtin:cobblestone" {
        return Ok(cobblestone_material().height);
    }
    let p = ctx.resolve(spec);
    let bytes = read(&p)?;
    let (map, note) = HeightMap::decode(&p, &bytes).map_err(|e| match e {
        SceneError::Image { path, message } => SceneError::Image {
            path,
            message: format!("{message} (from `{field}`)"),
        },
        other => other,
    })?;
    if let Some(n) = note {
        notes.push(format!("{}: `{field}`: {n}", p.display()));
    }
    Ok(map)
}

fn load_rgba(ctx: &Ctx, spec: &str) -> Result<Rgba8Image, SceneError> {
    if spec == "builtin:cobblestone" {
        return cobblestone_material()
            .albedo
            .ok_or_else(|| ctx.field("albedo", "no built-in albedo"));
    }
    let p = ctx.resolve(spec);
    let bytes = read(&p)?;
    Rgba8Image::decode(&p, &bytes)
}

fn build_material(
    ctx: &Ctx,
    prefix: &str,
    name: &str,
    m: &MaterialDef,
    mesh: Option<&str>,
    notes: &mut Vec<String>,
) -> Result<Material, SceneError> {
    let f = |k: &str| format!("{prefix}.{k}");
    let spec = m.height.as_deref().ok_or_else(|| {
        ctx.field(
            f("height"),
            match mesh {
                Some(mesh) => {
                    format!("material `{name}` of {mesh} has no height map (MTL `disp` or `bump`)")
                }
                None => "missing: every parallax material needs a height map".to_string(),
            },
        )
    })?;
    let height = load_height(ctx, &f("height"), spec, notes)?;
    let normal = m.normal.as_deref().map(|s| load_rgba(ctx, s)).transpose()?;
    let albedo = m.albedo.as_deref().map(|s| load_rgba(ctx, s)).transpose()?;
    let d = MaterialParams::default();
    let count = |k: &str, v: Option<i64>, dv: u32| -> Result<u32, SceneError> {
        match v {
            None => Ok(dv),
            Some(x) if (0..=u32::MAX as i64).contains(&x) => Ok(x as u32),
            Some(x) => Err(ctx.field(f(k), format!("must be a non-negative integer, got {x}"))),
        }
    };
    let choice = |k: &str,
                  v: &Option<String>,
                  options: &[&str]|
     -> Result<Option<usize>, SceneError> {
        match v {
            None => Ok(None),
            Some(s) => options
                .iter()
                .position(|o| o == s)
                .map(Some)
                .ok_or_else(|| ctx.field(f(k), format!("must be one of {options:?}, got `{s}`"))),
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
        addressing: match choice("addressing", &m.addressing, &["repeat", "clamp"])? {
            Some(1) => Addressing::Clamp,
            Some(_) => Addressing::Repeat,
            None => d.addressing,
        },
        pixel_depth: m.pixel_depth.unwrap_or(d.pixel_depth),
        discard_outside: m.discard_outside.unwrap_or(d.discard_outside),
        specular: m.specular.unwrap_or(d.specular),
        specular_power: m.specular_power.unwrap_or(d.specular_power),
    };
    params
        .validate()
        .map_err(|(field, message)| ctx.field(f(field), message))?;
    Ok(Material {
        name: name.to_string(),
        height,
        normal,
        albedo,
        params,
    })
}
