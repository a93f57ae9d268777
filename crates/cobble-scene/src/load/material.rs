//! A material as a scene file (or an object's overrides, or an OBJ's MTL)
//! describes it: its maps read from image files, texture containers or
//! the built-in images, its parameters merged over a base material (a
//! glTF material or the defaults), checked, with notes for what is used
//! other than as written.

use std::path::Path;

use crate::def::{AddressingDef, MaterialDef};
use crate::error::SceneError;
use crate::images::{Bump, HeightMap, Rgba8Image};
use crate::material::{
    Addressing, BlockLevels, Brdf, Compression, FileBlocks, Filter, HeightConvention,
    ImageSlot as Slot, ImageSource, ImageSources, Material, MaterialParams, NormalConvention, Wrap,
};
use crate::obj::{MtlMap, MtlMaterial};
use crate::scene::cobblestone_material;
use crate::texfile::TexFormat;
use crate::validate;

/// The built-in meshes, by the names a scene's `mesh` takes.
use super::ctx::{read, Ctx};

/// The built-in images (`height` and `albedo`; there is no built-in
/// normal map).
pub const BUILTIN_IMAGES: [&str; 1] = ["builtin:cobblestone"];
/// Where a material's keys come from.
pub(super) enum Source<'a> {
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
pub(super) fn build_material(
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
