//! The objects of a scene file: a built-in shape, an OBJ file (with its
//! MTL material or the scene's) or a glTF file's objects with per-material
//! overrides, each placed by its transform within cobble's limits.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DQuat, Vec3};
use serde::Deserialize;

use crate::anim::Trs;
use crate::def::{MaterialDef, Overrides};
use crate::error::SceneError;
use crate::limits::MAX_COORD;
use crate::material::Material;
use crate::mesh::{Mesh, Shape};
use crate::obj::{self, MtlMaterial};
use crate::scene::Object;
use crate::tracks::{self, AnimationDef, EULER};
use crate::validate;
use crate::vector::{Scale, Vector};

/// The built-in meshes, by the names a scene's `mesh` takes.
use super::ctx::Ctx;
use super::material::{build_material, Source};

pub const BUILTIN_MESHES: [&str; 4] = ["plane", "sphere", "cube", "torus"];

fn default_tiling() -> f32 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ObjectDef {
    #[serde(default)]
    pub(super) name: Option<String>,
    /// A name of [`BUILTIN_MESHES`] or a path ending in `.obj`; absent
    /// for a `gltf` object.
    #[serde(default)]
    pub(super) mesh: Option<String>,
    /// A glTF file (`.gltf`, `.glb`) whose scene this object includes
    /// (docs/gltf.md); excludes `mesh`.
    #[serde(default)]
    pub(super) gltf: Option<String>,
    #[serde(default)]
    pub(super) material: Option<String>,
    /// In [`TILING`].
    #[serde(default = "default_tiling")]
    pub(super) tiling: f32,
    /// Plane side, in (0, [`MAX_SIZE`]].
    #[serde(default)]
    pub(super) size: Option<f32>,
    /// Torus minor radius, in (0, 1).
    #[serde(default)]
    pub(super) minor_radius: Option<f32>,
    /// |component| ≤ [`MAX_COORD`].
    #[serde(default = "zero")]
    pub(super) translate: Vector<3>,
    /// Euler angles in degrees, applied X then Y then Z about the fixed
    /// axes ([`EULER`]); |component| ≤ [`MAX_COORD`].
    #[serde(default = "zero")]
    pub(super) rotate: Vector<3>,
    /// Per axis |s| at most `SCALE[1]` (below `SCALE[0]`, 0 included:
    /// used as given, a note). Every vertex after translate, rotate and
    /// scale must stay within ±[`MAX_COORD`].
    #[serde(default)]
    pub(super) scale: Option<Scale>,
    /// Mirror the U coordinate (u -> tiling - u): mirrored tangent frames.
    #[serde(default)]
    pub(super) mirror_u: bool,
    /// Material keys that override the OBJ's MTL material (e.g. its
    /// depth scale or LOD settings); for a `gltf` object, a table of keys
    /// per glTF material name.
    #[serde(default)]
    pub(super) overrides: Option<Overrides>,
    /// Tracks overriding `translate`, `rotate` and `scale`
    /// (docs/animation.md); the mesh stays within ±[`MAX_COORD`] at
    /// every time.
    #[serde(default)]
    pub(super) animation: Option<AnimationDef>,
}

fn zero() -> Vector<3> {
    Vector([0.0; 3])
}

/// An object's material.
pub(super) enum ObjectMaterial {
    /// The index of a `[materials.NAME]` material.
    Scene(usize),
    /// The material built from its OBJ's MTL, for the caller to append.
    Mtl(Box<Material>),
}

/// One object, and its material.
pub(super) fn object(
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
pub(super) fn gltf_objects(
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
