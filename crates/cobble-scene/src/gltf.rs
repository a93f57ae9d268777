//! glTF 2.0 files as cobble content (docs/gltf.md): `.gltf` with external
//! or `data:` buffers and images, `.glb` with its BIN chunk.
//!
//! Owns: reading the container and every buffer and image the file refers
//! to; decoding accessors; one [`Object`] per triangle primitive of every
//! node of the scene, its node chain flattened root first into
//! [`Motion::nodes`] (each node's TRS as [`NodeMotion::rest`]) with the
//! first animation's TRS channels as tracks; materials (base colour
//! texture × factor → albedo, normal texture → normal map, a flat height
//! for the scene file to override); the first perspective camera and the
//! `KHR_lights_punctual` directional lights. What is not loaded is said in
//! a note.
//!
//! Invariants: the `gltf` crate only parses and validates the JSON; it
//! opens no file. Every file is read through [`crate::file`] with the
//! [`MAX_GLTF_BYTES`] budget for the glTF and all it refers to. Every
//! index into the document, a buffer or a vertex array is checked before
//! use, so no input panics, and every error is a [`SceneError::Gltf`]
//! naming the file and the JSON path of the item at fault. Accessor counts
//! are checked against the limits and against the bytes that hold them
//! before anything is allocated for them. Objects satisfy the [`Mesh`]
//! invariants, `transform` is their world matrix at t = 0 and every vertex
//! lies within ±[`MAX_COORD`] there; the tracks' keys are finite with
//! translations within ±[`MAX_COORD`] and scales of at least
//! [`SCALE`]`[0]` per axis.

use std::collections::HashMap;
use std::fmt::Display;
use std::path::{Path, PathBuf};

use ::gltf::json;
use glam::{DVec3, Mat4, Quat, Vec3, Vec4};
use json::accessor::{ComponentType, Type};
use json::validation::{Checked, Validate};

use crate::anim::{Interpolation, Keyable, Looping, Motion, NodeMotion, Track, Trs};
use crate::error::SceneError;
use crate::images::{HeightMap, Rgba8Image};
use crate::limits::{
    MAX_COORD, MAX_DEPTH_RATIO, MAX_FAR, MAX_GLTF_BYTES, MAX_INDICES, MAX_LIGHTS, MAX_NODE_DEPTH,
    MAX_RADIANCE, MAX_SPOT_DEG, MAX_VERTICES, MIN_NEAR, SCALE,
};
use crate::material::{Addressing, ImageSource, ImageSources, Material, MaterialParams};
use crate::mesh::{Mesh, Vertex};
use crate::scene::{Camera, Light, LightKind, Object, Scene, ShadowSettings};

/// Whether `path` names a glTF file by its extension (`.gltf`, `.glb`).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// A glTF file as a whole scene: its objects and materials, its first
/// perspective camera (or one framing the objects) and its lights (or a
/// default sun; at most [`MAX_LIGHTS`]), ambient 0.1, exposure 1 and the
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
            framing(l.bounds)
        }
    };
    if l.lights.len() > MAX_LIGHTS {
        return Err(SceneError::Gltf {
            path: l.path.clone(),
            item: "KHR_lights_punctual".into(),
            message: format!(
                "at most {MAX_LIGHTS} lights, got {} (one per node that places a light)",
                l.lights.len()
            ),
        });
    }
    if l.lights.is_empty() {
        l.note("KHR_lights_punctual", "no light: a default sun is used");
        l.lights.push(Light::directional(
            Vec3::new(-0.5, 0.8, 0.6).normalize(),
            Vec3::new(1.0, 0.95, 0.85),
            1.0,
        ));
    }
    let names: Vec<&str> = l.materials.iter().map(|m| m.name.as_str()).collect();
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
    pub notes: Vec<String>,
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
        notes: l.notes,
    })
}

/// Everything loaded from one file.
struct Loaded {
    path: PathBuf,
    objects: Vec<Object>,
    materials: Vec<Material>,
    camera: Option<Camera>,
    lights: Vec<Light>,
    /// World bounds of the objects at t = 0.
    bounds: (DVec3, DVec3),
    notes: Vec<String>,
}

impl Loaded {
    fn note(&mut self, item: &str, message: impl Display) {
        self.notes
            .push(format!("{}: {item}: {message}", self.path.display()));
    }
}

/// The tracks animating one node.
#[derive(Default)]
struct NodeTracks {
    translation: Option<Track<Vec3>>,
    rotation: Option<Track<Quat>>,
    scale: Option<Track<Vec3>>,
}

/// A primitive's mesh and its glTF material (None: the default).
type Primitive = (Mesh, Option<usize>);

/// A GLB file's JSON and BIN chunks.
type Chunks<'b> = (&'b [u8], Option<&'b [u8]>);

/// A glTF document with its buffers, being turned into objects.
struct Doc<'a> {
    path: &'a Path,
    dir: PathBuf,
    root: json::Root,
    /// The GLB BIN chunk.
    bin: Option<Vec<u8>>,
    buffers: Vec<Vec<u8>>,
    /// Bytes read so far (the glTF itself, buffers, images).
    read: u64,
    tiling: f32,
    notes: Vec<String>,
    /// Per (mesh, primitive): the mesh and glTF material, or `None` when
    /// the primitive is skipped.
    primitives: HashMap<(usize, usize), Option<Primitive>>,
    images: HashMap<usize, (Rgba8Image, String)>,
    /// glTF material (None: the default) → index into `materials`.
    material_index: HashMap<Option<usize>, usize>,
    materials: Vec<Material>,
}

fn load(path: &Path, tiling: f32, placement: Option<Trs>) -> Result<Loaded, SceneError> {
    let mut doc = Doc::open(path, tiling)?;
    doc.validate()?;
    doc.read_buffers()?;
    doc.note_extensions();
    let parents = doc.parents()?;
    let roots = doc.roots(&parents)?;
    let tracks = doc.animation()?;
    let rests = (0..doc.root.nodes.len())
        .map(|n| doc.rest(n))
        .collect::<Result<Vec<_>, _>>()?;
    let motion_of = |chain: &[usize]| -> (Vec<NodeMotion>, bool) {
        let mut animated = false;
        let mut nodes: Vec<NodeMotion> = placement
            .iter()
            .map(|&rest| NodeMotion {
                rest,
                ..Default::default()
            })
            .collect();
        for &n in chain {
            let t = tracks.get(&n);
            animated |= t.is_some();
            nodes.push(NodeMotion {
                rest: rests[n],
                translation: t.and_then(|t| t.translation.clone()),
                rotation: t.and_then(|t| t.rotation.clone()),
                scale: t.and_then(|t| t.scale.clone()),
            });
        }
        (nodes, animated)
    };

    let mut objects = Vec::new();
    let mut camera = None;
    let mut lights = Vec::new();
    let mut counted = (0usize, 0usize);
    let mut bounds = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    let mut stack: Vec<(usize, Vec<usize>)> = roots.iter().rev().map(|&r| (r, vec![])).collect();
    let mut cameras_seen = 0usize;
    while let Some((n, mut chain)) = stack.pop() {
        chain.push(n);
        let item = format!("nodes[{n}]");
        if chain.len() > MAX_NODE_DEPTH {
            return Err(doc.err(
                item,
                format!("deeper than {MAX_NODE_DEPTH} nodes below its scene's root"),
            ));
        }
        let Some(node) = doc.root.nodes.get(n) else {
            return Err(doc.err(item, "does not exist"));
        };
        let node_name = node.name.clone().unwrap_or_else(|| item.clone());
        let (mesh, cam, light, skin, children) = (
            node.mesh.map(|m| m.value()),
            node.camera.map(|c| c.value()),
            node.extensions
                .as_ref()
                .and_then(|e| e.khr_lights_punctual.as_ref())
                .map(|l| l.light.value()),
            node.skin.is_some(),
            node.children.clone().unwrap_or_default(),
        );
        let (nodes, animated) = motion_of(&chain);
        let motion = Motion {
            nodes,
            local: Mat4::IDENTITY,
        };
        let world = motion.transform_at(0.0);
        if skin {
            doc.note(&item, "skin ignored: the mesh is drawn unskinned");
        }
        if let Some(m) = mesh {
            let Some(count) = doc.root.meshes.get(m).map(|x| x.primitives.len()) else {
                return Err(doc.err(format!("{item}.mesh"), format!("mesh {m} does not exist")));
            };
            for p in 0..count {
                let Some((mesh, material)) = doc.primitive(m, p)? else {
                    continue;
                };
                counted.0 += mesh.vertices.len();
                counted.1 += mesh.indices.len();
                if counted.0 > MAX_VERTICES || counted.1 > MAX_INDICES {
                    return Err(doc.err(
                        item,
                        format!(
                            "the scene's objects hold more than {MAX_VERTICES} vertices or \
                             {MAX_INDICES} indices (instances counted each time)"
                        ),
                    ));
                }
                let exact = world.as_dmat4();
                for v in &mesh.vertices {
                    let q = exact.transform_point3(DVec3::from(v.position.map(f64::from)));
                    if !q.is_finite() || q.abs().max_element() > MAX_COORD as f64 {
                        return Err(doc.err(
                            item,
                            format!(
                                "its transforms place the vertex {:?} of meshes[{m}] at {:?}, \
                                 outside ±{MAX_COORD:e}",
                                v.position,
                                q.to_array()
                            ),
                        ));
                    }
                    bounds = (bounds.0.min(q), bounds.1.max(q));
                }
                let material = doc.material(material)?;
                let name = if count > 1 {
                    format!("{node_name}/{p}")
                } else {
                    node_name.clone()
                };
                objects.push(Object {
                    name,
                    mesh,
                    material,
                    transform: world,
                    uv_max: tiling,
                    motion: animated.then(|| motion.clone()),
                });
            }
        }
        if let Some(c) = cam {
            cameras_seen += 1;
            if camera.is_none() {
                camera = doc.camera(&item, c, world, animated)?;
            }
        }
        if let Some(l) = light {
            if let Some(light) = doc.light(&item, l, world, animated)? {
                lights.push(light);
            }
        }
        for c in children.iter().rev() {
            stack.push((c.value(), chain.clone()));
        }
    }
    if cameras_seen > 1 && camera.is_some() {
        doc.note("cameras", "only the first perspective camera is used");
    }
    if objects.is_empty() {
        return Err(doc.err("scenes", "no triangle primitive to draw"));
    }
    Ok(Loaded {
        path: path.to_path_buf(),
        objects,
        materials: doc.materials,
        camera,
        lights,
        bounds,
        notes: doc.notes,
    })
}

/// A camera looking at the bounds from the front (+z) and above, the
/// whole box in view.
fn framing((lo, hi): (DVec3, DVec3)) -> Camera {
    let (lo, hi) = if lo.cmple(hi).all() {
        (lo, hi)
    } else {
        (DVec3::ZERO, DVec3::ZERO)
    };
    let centre = (lo + hi) / 2.0;
    let radius = ((hi - lo).length() / 2.0).max(1e-3);
    let fov = 45.0f64;
    let dist = radius / (fov.to_radians() / 2.0).sin() * 1.1;
    let position = centre + DVec3::new(0.0, 0.5, 1.0).normalize() * dist;
    let near = ((dist - radius) * 0.5)
        .max(dist * 1e-3)
        .max(MIN_NEAR as f64);
    let far = ((dist + radius) * 2.0)
        .min(MAX_FAR as f64)
        .min(near * MAX_DEPTH_RATIO as f64);
    Camera {
        position: position.as_vec3(),
        target: centre.as_vec3(),
        up: Vec3::Y,
        fov_y_deg: fov as f32,
        near: near as f32,
        far: far as f32,
    }
}

/// The accepted component types of an accessor use.
#[derive(Clone, Copy, PartialEq)]
enum Components {
    /// FLOAT.
    Float,
    /// FLOAT, or normalized UNSIGNED_BYTE/UNSIGNED_SHORT (texture
    /// coordinates).
    Unsigned,
    /// FLOAT, or normalized BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT
    /// (rotations).
    Signed,
    /// UNSIGNED_BYTE/UNSIGNED_SHORT/UNSIGNED_INT (indices).
    Index,
}

impl Components {
    fn accepts(self, ct: ComponentType, normalized: bool) -> bool {
        use ComponentType::*;
        match self {
            Components::Float => ct == F32,
            Components::Unsigned => ct == F32 || (normalized && matches!(ct, U8 | U16)),
            Components::Signed => ct == F32 || (normalized && matches!(ct, I8 | U8 | I16 | U16)),
            Components::Index => matches!(ct, U8 | U16 | U32),
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Components::Float => "FLOAT",
            Components::Unsigned => "FLOAT or normalized UNSIGNED_BYTE/UNSIGNED_SHORT",
            Components::Signed => "FLOAT or normalized BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT",
            Components::Index => "UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
        }
    }
}

fn component_name(ct: ComponentType) -> &'static str {
    use ComponentType::*;
    match ct {
        I8 => "BYTE",
        U8 => "UNSIGNED_BYTE",
        I16 => "SHORT",
        U16 => "UNSIGNED_SHORT",
        U32 => "UNSIGNED_INT",
        F32 => "FLOAT",
    }
}

fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

/// One component's value (normalized integers mapped to [0, 1] or
/// [-1, 1]); `b` holds exactly the component's bytes.
fn component(ct: ComponentType, normalized: bool, b: &[u8]) -> f64 {
    use ComponentType::*;
    let v = match (ct, b) {
        (F32, &[a, b, c, d]) => f32::from_le_bytes([a, b, c, d]) as f64,
        (U32, &[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]) as f64,
        (U16, &[a, b]) => u16::from_le_bytes([a, b]) as f64,
        (I16, &[a, b]) => i16::from_le_bytes([a, b]) as f64,
        (U8, &[a]) => a as f64,
        (I8, &[a]) => a as i8 as f64,
        _ => 0.0,
    };
    if !normalized {
        return v;
    }
    match ct {
        U8 => v / 255.0,
        U16 => v / 65535.0,
        I8 => (v / 127.0).max(-1.0),
        I16 => (v / 32767.0).max(-1.0),
        _ => v,
    }
}

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// The JSON and BIN chunks of a GLB file, or (part, message).
fn glb(bytes: &[u8]) -> Result<Chunks<'_>, (String, String)> {
    let header = |m: String| ("GLB header".to_string(), m);
    let (Some(version), Some(length)) = (le_u32(bytes, 4), le_u32(bytes, 8)) else {
        return Err(header(format!(
            "{} bytes, shorter than the 12-byte header",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(header(format!("version {version}; only 2 is supported")));
    }
    if length as usize != bytes.len() {
        return Err(header(format!(
            "length {length}, but the file has {} bytes",
            bytes.len()
        )));
    }
    const JSON: u32 = 0x4E4F_534A;
    const BIN: u32 = 0x004E_4942;
    let (mut at, mut k) = (12usize, 0usize);
    let (mut json, mut bin) = (None, None);
    while at < bytes.len() {
        let chunk = |m: String| (format!("GLB chunk {k}"), m);
        let (Some(len), Some(ty)) = (le_u32(bytes, at), le_u32(bytes, at + 4)) else {
            return Err(chunk(format!(
                "its header at byte {at} runs past the end of the file"
            )));
        };
        let start = at + 8;
        let Some(data) = start
            .checked_add(len as usize)
            .and_then(|end| bytes.get(start..end))
        else {
            return Err(chunk(format!(
                "length {len} at byte {at} runs past the end of the file ({} bytes)",
                bytes.len()
            )));
        };
        match (ty, k) {
            (JSON, 0) => json = Some(data),
            (BIN, 1) => bin = Some(data),
            (JSON, _) | (BIN, _) => {
                return Err(chunk(
                    "out of place: the JSON chunk comes first, an optional BIN chunk second".into(),
                ))
            }
            // Chunks of other types are skipped, as the format asks.
            _ if k == 0 => return Err(chunk("the first chunk must be JSON".into())),
            _ => {}
        }
        at = start + data.len();
        k += 1;
    }
    match json {
        Some(j) => Ok((j, bin)),
        None => Err(("GLB".into(), "no JSON chunk".into())),
    }
}

/// Base64 (standard alphabet, padding optional) to bytes.
fn base64(text: &str) -> Result<Vec<u8>, String> {
    let text = text.trim_end_matches('=');
    let mut out = Vec::with_capacity(text.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for (i, c) in text.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return Err(format!("not base64: byte {c:#04x} at {i}")),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("base64 text of an impossible length".into());
    }
    Ok(out)
}

/// A relative URI's percent escapes decoded.
fn percent_decode(uri: &str) -> Result<String, String> {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "not UTF-8 after percent decoding".into())
}

/// The scheme of an absolute URI (`http` of `http://x`), if it has one.
fn scheme(uri: &str) -> Option<&str> {
    let (s, _) = uri.split_once(':')?;
    let ok = s.len() > 1
        && s.starts_with(|c: char| c.is_ascii_alphabetic())
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c));
    ok.then_some(s)
}

impl<'a> Doc<'a> {
    fn err(&self, item: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Gltf {
            path: self.path.to_path_buf(),
            item: item.into(),
            message: message.into(),
        }
    }

    fn note(&mut self, item: &str, message: impl Display) {
        self.notes
            .push(format!("{}: {item}: {message}", self.path.display()));
    }

    fn open(path: &'a Path, tiling: f32) -> Result<Self, SceneError> {
        let bytes = crate::file::read_regular_max(path, MAX_GLTF_BYTES).map_err(|error| {
            SceneError::Io {
                path: path.to_path_buf(),
                error,
            }
        })?;
        let err = |item: String, message: String| SceneError::Gltf {
            path: path.to_path_buf(),
            item,
            message,
        };
        let (text, bin) = if bytes.starts_with(b"glTF") {
            glb(&bytes).map_err(|(item, m)| err(item, m))?
        } else {
            (&bytes[..], None)
        };
        let root: json::Root = json::deserialize::from_slice(text)
            .map_err(|e| err("JSON".into(), format!("not a glTF document: {e}")))?;
        Ok(Doc {
            path,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            bin: bin.map(<[u8]>::to_vec),
            root,
            buffers: Vec::new(),
            read: bytes.len() as u64,
            tiling,
            notes: Vec::new(),
            primitives: HashMap::new(),
            images: HashMap::new(),
            material_index: HashMap::new(),
            materials: Vec::new(),
        })
    }

    /// The glTF schema's rules (references in range, enumerations, required
    /// extensions known), the first broken one as the error.
    fn validate(&self) -> Result<(), SceneError> {
        if !self.root.asset.version.starts_with("2.") {
            return Err(self.err(
                "asset.version",
                format!("`{}`; only glTF 2.x is read", self.root.asset.version),
            ));
        }
        // The crate's own check reads the POSITION accessor unchecked.
        for (m, mesh) in self.root.meshes.iter().enumerate() {
            for (p, prim) in mesh.primitives.iter().enumerate() {
                for (semantic, a) in &prim.attributes {
                    if a.value() >= self.root.accessors.len() {
                        let name = match semantic {
                            Checked::Valid(s) => s.to_string(),
                            Checked::Invalid => "?".into(),
                        };
                        return Err(self.err(
                            format!("meshes[{m}].primitives[{p}].attributes.{name}"),
                            format!(
                                "accessor {} does not exist ({} accessors)",
                                a.value(),
                                self.root.accessors.len()
                            ),
                        ));
                    }
                }
            }
        }
        let mut first = None;
        self.root
            .validate(&self.root, json::Path::new, &mut |path, error| {
                if first.is_none() {
                    first = Some((path().to_string(), error));
                }
            });
        use json::validation::Error as E;
        match first {
            None => Ok(()),
            Some((path, E::Unsupported)) => Err(self.err(
                path,
                "a required extension cobble does not support (only KHR_lights_punctual is)",
            )),
            Some((path, e)) => Err(self.err(
                path,
                match e {
                    E::IndexOutOfBounds => "refers to an item that does not exist",
                    E::Invalid => "invalid value",
                    E::Missing => "missing",
                    E::Oversize => "larger than this machine can address",
                    E::Unsupported => "unsupported",
                },
            )),
        }
    }

    /// The bytes a URI names: a `data:` URI's, or a file's relative to the
    /// glTF; with the file's name (or the glTF's and `item`) for messages.
    fn uri_bytes(&mut self, item: &str, uri: &str) -> Result<(Vec<u8>, String), SceneError> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((meta, data)) = rest.split_once(',') else {
                return Err(self.err(item, "a data URI without `,`"));
            };
            if !meta.ends_with(";base64") {
                return Err(self.err(item, "only base64 data URIs are read"));
            }
            let bytes = base64(data).map_err(|m| self.err(item, m))?;
            return Ok((bytes, format!("{} {item}", self.path.display())));
        }
        if let Some(s) = scheme(uri) {
            return Err(self.err(
                item,
                format!("URI scheme `{s}:` not read (only relative paths and data: URIs)"),
            ));
        }
        let rel = percent_decode(uri).map_err(|m| self.err(item, format!("`{uri}`: {m}")))?;
        if rel.is_empty() {
            return Err(self.err(item, "the URI is empty"));
        }
        let file = self.dir.join(rel);
        let left = MAX_GLTF_BYTES.saturating_sub(self.read);
        let bytes = crate::file::read_regular_max(&file, left).map_err(|e| {
            self.err(
                item,
                format!(
                    "{}: cannot read: {e} (all files of a glTF together: at most {MAX_GLTF_BYTES} bytes)",
                    file.display()
                ),
            )
        })?;
        self.read += bytes.len() as u64;
        Ok((bytes, file.display().to_string()))
    }

    fn read_buffers(&mut self) -> Result<(), SceneError> {
        for k in 0..self.root.buffers.len() {
            let b = &self.root.buffers[k];
            let (uri, need) = (b.uri.clone(), b.byte_length.0);
            let item = format!("buffers[{k}]");
            let (mut data, from) = match uri {
                Some(uri) => self.uri_bytes(&format!("{item}.uri"), &uri)?,
                None if k == 0 && self.bin.is_some() => (
                    self.bin.take().unwrap_or_default(),
                    "the GLB BIN chunk".into(),
                ),
                None => {
                    return Err(self.err(
                        item,
                        "has no uri, and only buffers[0] of a GLB file can be its BIN chunk",
                    ))
                }
            };
            if (data.len() as u64) < need {
                return Err(self.err(
                    item,
                    format!(
                        "byteLength is {need}, but {from} has only {} bytes",
                        data.len()
                    ),
                ));
            }
            data.truncate(need as usize);
            self.buffers.push(data);
        }
        Ok(())
    }

    fn note_extensions(&mut self) {
        let ignored: Vec<String> = self
            .root
            .extensions_used
            .iter()
            .filter(|e| *e != "KHR_lights_punctual")
            .cloned()
            .collect();
        if !ignored.is_empty() {
            let list = ignored.join(", ");
            self.note("extensionsUsed", format!("ignored: {list}"));
        }
    }

    /// Each node's parent; refuses nodes with two parents and cycles.
    fn parents(&self) -> Result<Vec<Option<usize>>, SceneError> {
        let n = self.root.nodes.len();
        let mut parent = vec![None; n];
        for (p, node) in self.root.nodes.iter().enumerate() {
            for (i, c) in node.children.iter().flatten().enumerate() {
                let c = c.value();
                let item = format!("nodes[{p}].children[{i}]");
                let Some(slot) = parent.get_mut(c) else {
                    return Err(self.err(item, format!("node {c} does not exist ({n} nodes)")));
                };
                if let Some(q) = *slot {
                    return Err(self.err(
                        item,
                        format!(
                            "node {c} is already a child of nodes[{q}] (a node has one parent)"
                        ),
                    ));
                }
                *slot = Some(p);
            }
        }
        // 0: not seen, 1: on the current walk up, 2: reaches a root.
        let mut state = vec![0u8; n];
        for start in 0..n {
            let mut walk = Vec::new();
            let mut at = Some(start);
            while let Some(k) = at {
                match state[k] {
                    2 => break,
                    1 => {
                        let p = parent[k].unwrap_or(k);
                        return Err(self.err(
                            format!("nodes[{p}].children"),
                            format!("node {k} is its own ancestor (the children form a cycle)"),
                        ));
                    }
                    _ => {
                        state[k] = 1;
                        walk.push(k);
                        at = parent[k];
                    }
                }
            }
            for k in walk {
                state[k] = 2;
            }
        }
        Ok(parent)
    }

    /// The root nodes drawn: the default scene's, else the first scene's,
    /// else every node without a parent.
    fn roots(&mut self, parents: &[Option<usize>]) -> Result<Vec<usize>, SceneError> {
        let scene = match self.root.scene {
            Some(s) => Some(s.value()),
            None if !self.root.scenes.is_empty() => Some(0),
            None => None,
        };
        let Some(s) = scene else {
            self.note("scenes", "none: every node without a parent is drawn");
            return Ok((0..parents.len())
                .filter(|&k| parents[k].is_none())
                .collect());
        };
        if self.root.scenes.len() > 1 {
            self.note(
                "scenes",
                format!(
                    "only scenes[{s}] is drawn ({} scenes)",
                    self.root.scenes.len()
                ),
            );
        }
        let Some(scene) = self.root.scenes.get(s) else {
            return Err(self.err("scene", format!("scene {s} does not exist")));
        };
        let roots: Vec<usize> = scene.nodes.iter().map(|n| n.value()).collect();
        for (i, &r) in roots.iter().enumerate() {
            let item = format!("scenes[{s}].nodes[{i}]");
            match parents.get(r) {
                None => return Err(self.err(item, format!("node {r} does not exist"))),
                Some(Some(p)) => {
                    return Err(self.err(
                        item,
                        format!("node {r} is not a root: it is a child of nodes[{p}]"),
                    ))
                }
                Some(None) => {}
            }
            if roots[..i].contains(&r) {
                return Err(self.err(item, format!("node {r} is listed twice")));
            }
        }
        Ok(roots)
    }

    /// A rest pose's parts checked: translation within ±[`MAX_COORD`], a
    /// unit rotation, scales of at least `SCALE[0]` (smaller ones are
    /// raised, with a note) and at most `SCALE[1]`.
    fn check_trs(&mut self, item: &str, t: Vec3, r: Vec4, s: Vec3) -> Result<Trs, SceneError> {
        if !t.is_finite() || t.abs().max_element() > MAX_COORD {
            return Err(self.err(
                item,
                format!(
                    "translation {:?} is not finite or outside ±{MAX_COORD:e}",
                    t.to_array()
                ),
            ));
        }
        let rotation = unit_rotation(r).ok_or_else(|| {
            self.err(
                item,
                format!("rotation {:?} is not a rotation", r.to_array()),
            )
        })?;
        let scale = self.scale(item, s)?;
        Ok(Trs {
            translation: t,
            rotation,
            scale,
        })
    }

    fn scale(&mut self, item: &str, s: Vec3) -> Result<Vec3, SceneError> {
        if !s.is_finite() || s.abs().max_element() > SCALE[1] {
            return Err(self.err(
                item,
                format!(
                    "scale {:?} is not finite or larger than {:e}",
                    s.to_array(),
                    SCALE[1]
                ),
            ));
        }
        if s.abs().min_element() < SCALE[0] {
            self.note(
                item,
                format!(
                    "scale {:?} raised to at least {:e} per axis",
                    s.to_array(),
                    SCALE[0]
                ),
            );
            return Ok(s.map(|x| {
                if x.abs() < SCALE[0] {
                    SCALE[0].copysign(if x == 0.0 { 1.0 } else { x })
                } else {
                    x
                }
            }));
        }
        Ok(s)
    }

    /// A node's rest pose (its TRS, or its matrix taken apart).
    fn rest(&mut self, n: usize) -> Result<Trs, SceneError> {
        let item = format!("nodes[{n}]");
        let Some(node) = self.root.nodes.get(n) else {
            return Err(self.err(item, "does not exist"));
        };
        if let Some(m) = node.matrix {
            let item = format!("{item}.matrix");
            let mat = Mat4::from_cols_array(&m);
            let (s, r, t) = mat.to_scale_rotation_translation();
            let back = Mat4::from_scale_rotation_translation(s, r, t).to_cols_array();
            let tol = 1e-4 * m.iter().fold(1.0f32, |a, x| a.max(x.abs()));
            let apart = m.iter().all(|x| x.is_finite())
                && s.is_finite()
                && r.is_finite()
                && back.iter().zip(&m).all(|(a, b)| (a - b).abs() <= tol);
            if !apart {
                return Err(self.err(
                    item,
                    "not made of a translation, rotation and scale (a shear, projection or \
                     zero scale, or not finite)",
                ));
            }
            return self.check_trs(&item, t, Vec4::from(r), s);
        }
        let t = Vec3::from(node.translation.unwrap_or([0.0; 3]));
        let r = Vec4::from(node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |q| q.0));
        let s = Vec3::from(node.scale.unwrap_or([1.0; 3]));
        self.check_trs(&item, t, r, s)
    }

    /// Where accessor `index` (used as `user`) keeps its elements: after
    /// checking its type, component type, count and byte range.
    fn plan(
        &self,
        user: &str,
        index: usize,
        ty: Type,
        accept: Components,
    ) -> Result<Plan<'_>, SceneError> {
        let aitem = format!("accessors[{index}]");
        let Some(a) = self.root.accessors.get(index) else {
            return Err(self.err(
                user,
                format!(
                    "accessor {index} does not exist ({} accessors)",
                    self.root.accessors.len()
                ),
            ));
        };
        let at = format!("{user} ({aitem})");
        let ct = match a.component_type {
            Checked::Valid(json::accessor::GenericComponentType(ct)) => ct,
            Checked::Invalid => return Err(self.err(aitem, "unknown componentType")),
        };
        let Checked::Valid(aty) = a.type_ else {
            return Err(self.err(aitem, "unknown type"));
        };
        if aty != ty {
            return Err(self.err(
                at,
                format!("needs {} elements, got {}", type_name(ty), type_name(aty)),
            ));
        }
        if !accept.accepts(ct, a.normalized) {
            return Err(self.err(
                at,
                format!(
                    "needs {} components, got {}{}",
                    accept.describe(),
                    if a.normalized { "normalized " } else { "" },
                    component_name(ct)
                ),
            ));
        }
        let count = a.count.0;
        if count > MAX_INDICES as u64 {
            return Err(self.err(
                aitem,
                format!("count {count} is more than the {MAX_INDICES} accepted"),
            ));
        }
        let count = count as usize;
        let size = ct.size();
        let ncomp = ty.multiplicity();
        let elem = size * ncomp;
        let data = match a.buffer_view {
            None => None,
            Some(v) => {
                let (bytes, stride) = self.view(&aitem, v.value(), Some(elem))?;
                let offset = a.byte_offset.map_or(0, |o| o.0);
                let stride = stride.unwrap_or(elem);
                let need = if count == 0 {
                    Some(0)
                } else {
                    (stride as u64)
                        .checked_mul(count as u64 - 1)
                        .and_then(|x| x.checked_add(elem as u64))
                        .and_then(|x| x.checked_add(offset))
                };
                let fits = need.is_some_and(|n| n <= bytes.len() as u64);
                if !fits {
                    return Err(self.err(
                        aitem,
                        format!(
                            "byteOffset {offset} and {count} elements of {elem} bytes every \
                             {stride} bytes run past the end of bufferViews[{}] ({} bytes)",
                            v.value(),
                            bytes.len()
                        ),
                    ));
                }
                bytes.get(offset as usize..).map(|b| (b, stride))
            }
        };
        let mut sparse = Vec::new();
        if let Some(s) = &a.sparse {
            let item = format!("{aitem}.sparse");
            let n = s.count.0;
            if n > count as u64 {
                return Err(self.err(
                    item,
                    format!("count {n} is more than the accessor's {count} elements"),
                ));
            }
            let n = n as usize;
            let ict = match s.indices.component_type {
                Checked::Valid(json::accessor::IndexComponentType(ct)) => ct,
                Checked::Invalid => {
                    return Err(self.err(format!("{item}.indices"), "unknown componentType"))
                }
            };
            if !Components::Index.accepts(ict, false) {
                return Err(self.err(
                    format!("{item}.indices"),
                    format!(
                        "needs {} components, got {}",
                        Components::Index.describe(),
                        component_name(ict)
                    ),
                ));
            }
            let ibytes = self.range(
                &format!("{item}.indices"),
                s.indices.buffer_view.value(),
                s.indices.byte_offset.0,
                n * ict.size(),
            )?;
            let vbytes = self.range(
                &format!("{item}.values"),
                s.values.buffer_view.value(),
                s.values.byte_offset.0,
                n * elem,
            )?;
            for k in 0..n {
                let i = component(
                    ict,
                    false,
                    ibytes
                        .get(k * ict.size()..(k + 1) * ict.size())
                        .unwrap_or(&[]),
                ) as usize;
                if i >= count {
                    return Err(self.err(
                        format!("{item}.indices"),
                        format!("index {i} out of range for {count} elements"),
                    ));
                }
                let v = vbytes.get(k * elem..(k + 1) * elem).unwrap_or(&[]);
                sparse.push((i, v));
            }
        }
        Ok(Plan {
            data,
            count,
            ncomp,
            size,
            ct,
            normalized: a.normalized,
            sparse,
        })
    }

    /// The bytes of buffer view `v` and its stride, checked against its
    /// buffer (and the stride against `elem`, the element size).
    fn view(
        &self,
        user: &str,
        v: usize,
        elem: Option<usize>,
    ) -> Result<(&[u8], Option<usize>), SceneError> {
        let vitem = format!("bufferViews[{v}]");
        let Some(view) = self.root.buffer_views.get(v) else {
            return Err(self.err(user, format!("buffer view {v} does not exist")));
        };
        let b = view.buffer.value();
        let Some(buffer) = self.buffers.get(b) else {
            return Err(self.err(vitem, format!("buffer {b} does not exist")));
        };
        let offset = view.byte_offset.map_or(0, |o| o.0);
        let len = view.byte_length.0;
        let bytes = offset
            .checked_add(len)
            .filter(|&end| end <= buffer.len() as u64)
            .and_then(|end| buffer.get(offset as usize..end as usize));
        let Some(bytes) = bytes else {
            return Err(self.err(
                vitem,
                format!(
                    "byteOffset {offset} + byteLength {len} runs past the end of buffers[{b}] \
                     ({} bytes)",
                    buffer.len()
                ),
            ));
        };
        let stride = view.byte_stride.map(|s| s.0);
        if let (Some(s), Some(e)) = (stride, elem) {
            if s < e {
                return Err(self.err(
                    format!("{vitem}.byteStride"),
                    format!("{s} is less than the {e}-byte elements of {user}"),
                ));
            }
        }
        Ok((bytes, stride))
    }

    /// `len` tightly packed bytes at `offset` in buffer view `v`.
    fn range(&self, item: &str, v: usize, offset: u64, len: usize) -> Result<&[u8], SceneError> {
        let (bytes, _) = self.view(item, v, None)?;
        offset
            .checked_add(len as u64)
            .filter(|&end| end <= bytes.len() as u64)
            .and_then(|end| bytes.get(offset as usize..end as usize))
            .ok_or_else(|| {
                self.err(
                    item,
                    format!(
                        "byteOffset {offset} and {len} bytes run past the end of \
                         bufferViews[{v}] ({} bytes)",
                        bytes.len()
                    ),
                )
            })
    }

    /// Accessor `index`'s components as f32, element after element.
    fn floats(
        &self,
        user: &str,
        index: usize,
        ty: Type,
        accept: Components,
    ) -> Result<Vec<f32>, SceneError> {
        let p = self.plan(user, index, ty, accept)?;
        let mut out = Vec::with_capacity(p.count * p.ncomp);
        p.each(|v| out.push(v as f32));
        if let Some(k) = out.iter().position(|x| !x.is_finite()) {
            return Err(self.err(
                format!("{user} (accessors[{index}])"),
                format!("element {} is not finite", k / p.ncomp),
            ));
        }
        Ok(out)
    }

    /// Accessor `index`'s elements as `N`-vectors.
    fn vectors<const N: usize>(
        &self,
        user: &str,
        index: usize,
        accept: Components,
    ) -> Result<Vec<[f32; N]>, SceneError> {
        let ty = match N {
            1 => Type::Scalar,
            2 => Type::Vec2,
            3 => Type::Vec3,
            _ => Type::Vec4,
        };
        let f = self.floats(user, index, ty, accept)?;
        Ok(f.chunks_exact(N)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect())
    }

    fn indices(&self, user: &str, index: usize) -> Result<Vec<u32>, SceneError> {
        let p = self.plan(user, index, Type::Scalar, Components::Index)?;
        let mut out = Vec::with_capacity(p.count);
        p.each(|v| out.push(v as u32));
        Ok(out)
    }

    /// Mesh `m`'s primitive `p` (cached): `None` when it is skipped.
    fn primitive(&mut self, m: usize, p: usize) -> Result<Option<Primitive>, SceneError> {
        if let Some(done) = self.primitives.get(&(m, p)) {
            return Ok(done.clone());
        }
        let built = self.build_primitive(m, p)?;
        self.primitives.insert((m, p), built.clone());
        Ok(built)
    }

    fn build_primitive(&mut self, m: usize, p: usize) -> Result<Option<Primitive>, SceneError> {
        use json::mesh::{Mode, Semantic};
        let item = format!("meshes[{m}].primitives[{p}]");
        let Some(mesh) = self.root.meshes.get(m) else {
            return Err(self.err(format!("meshes[{m}]"), "does not exist"));
        };
        let name = mesh.name.clone().unwrap_or_else(|| format!("meshes[{m}]"));
        let Some(prim) = mesh.primitives.get(p) else {
            return Err(self.err(item, "does not exist"));
        };
        let prim = prim.clone();
        match prim.mode {
            Checked::Valid(Mode::Triangles) => {}
            Checked::Valid(mode) => {
                self.note(
                    &item,
                    format!("skipped: mode {mode:?}; only triangle lists are drawn"),
                );
                return Ok(None);
            }
            Checked::Invalid => return Err(self.err(format!("{item}.mode"), "unknown mode")),
        }
        let attr = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
        let attr_item = |s: &str| format!("{item}.attributes.{s}");
        let Some(pos) = attr(Semantic::Positions) else {
            self.note(&item, "skipped: no POSITION");
            return Ok(None);
        };
        let Some(uv) = attr(Semantic::TexCoords(0)) else {
            return Err(self.err(
                format!("{item}.attributes"),
                format!(
                    "mesh `{name}` has no TEXCOORD_0: a parallax material needs texture \
                     coordinates for its tangent frame"
                ),
            ));
        };
        let positions: Vec<[f32; 3]> =
            self.vectors(&attr_item("POSITION"), pos, Components::Float)?;
        let n = positions.len();
        if n > MAX_VERTICES {
            return Err(self.err(
                attr_item("POSITION"),
                format!("{n} vertices, more than the {MAX_VERTICES} accepted"),
            ));
        }
        let same = |s: &str, len: usize| -> Result<(), SceneError> {
            if len == n {
                Ok(())
            } else {
                Err(self.err(
                    attr_item(s),
                    format!("{len} elements, but POSITION has {n}"),
                ))
            }
        };
        let uvs: Vec<[f32; 2]> =
            self.vectors(&attr_item("TEXCOORD_0"), uv, Components::Unsigned)?;
        same("TEXCOORD_0", uvs.len())?;
        let normals = match attr(Semantic::Normals) {
            Some(a) => {
                let v: Vec<[f32; 3]> = self.vectors(&attr_item("NORMAL"), a, Components::Float)?;
                same("NORMAL", v.len())?;
                Some(v)
            }
            None => None,
        };
        let tangents = match (attr(Semantic::Tangents), &normals) {
            (Some(a), Some(_)) => {
                let v: Vec<[f32; 4]> = self.vectors(&attr_item("TANGENT"), a, Components::Float)?;
                same("TANGENT", v.len())?;
                Some(v)
            }
            (Some(_), None) => {
                self.note(
                    &item,
                    "TANGENT ignored: without NORMAL, flat normals and MikkTSpace tangents are computed",
                );
                None
            }
            (None, _) => None,
        };
        let indices = match prim.indices {
            Some(i) => {
                let idx = self.indices(&format!("{item}.indices"), i.value())?;
                if let Some((k, &x)) = idx.iter().enumerate().find(|(_, &x)| x as usize >= n) {
                    return Err(self.err(
                        format!("{item}.indices"),
                        format!("index {x} (element {k}) out of range for {n} vertices"),
                    ));
                }
                idx
            }
            None => (0..n as u32).collect(),
        };
        if indices.len() % 3 != 0 {
            return Err(self.err(
                if prim.indices.is_some() {
                    format!("{item}.indices")
                } else {
                    attr_item("POSITION")
                },
                format!(
                    "{} vertices of triangles is not a multiple of 3",
                    indices.len()
                ),
            ));
        }
        if indices.is_empty() {
            self.note(&item, "skipped: no triangles");
            return Ok(None);
        }
        let tiling = self.tiling;
        for (k, q) in positions.iter().enumerate() {
            if q.iter().any(|x| x.abs() > MAX_COORD) {
                return Err(self.err(
                    attr_item("POSITION"),
                    format!("vertex {k} ({q:?}) is outside ±{MAX_COORD:e}"),
                ));
            }
        }
        for (k, t) in uvs.iter().enumerate() {
            if t.iter()
                .any(|x| !(x * tiling).is_finite() || (x * tiling).abs() > MAX_COORD)
            {
                return Err(self.err(
                    attr_item("TEXCOORD_0"),
                    format!("element {k} ({t:?}) times tiling {tiling} is outside ±{MAX_COORD:e}"),
                ));
            }
        }
        if prim.targets.is_some() {
            self.note(&item, "morph targets ignored");
        }
        if attr(Semantic::Colors(0)).is_some() {
            self.note(&item, "COLOR_0 ignored");
        }
        let vertex = |k: usize, normal: [f32; 3]| Vertex {
            position: positions[k],
            normal,
            tangent: [0.0; 4],
            uv: [uvs[k][0] * tiling, uvs[k][1] * tiling],
        };
        let mut out = Mesh::default();
        match &normals {
            Some(ns) => {
                out.vertices = (0..n).map(|k| vertex(k, unit_normal(ns[k]))).collect();
                out.indices = indices;
            }
            None => {
                // Flat normals (the format's rule): each triangle its own
                // corners, with the normal of its winding.
                for t in indices.chunks_exact(3) {
                    let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i as usize]));
                    let face = unit_normal((b - a).cross(c - a).to_array());
                    for &i in t {
                        out.indices.push(out.vertices.len() as u32);
                        out.vertices.push(vertex(i as usize, face));
                    }
                }
            }
        }
        let usable = tangents.as_ref().and_then(|ts| {
            ts.iter()
                .map(|t| {
                    let v = Vec3::new(t[0], t[1], t[2]);
                    let l = v.length();
                    (t[3].is_finite() && l.is_finite() && l > 1e-6).then(|| {
                        let v = v / l;
                        [v.x, v.y, v.z, if t[3] < 0.0 { -1.0 } else { 1.0 }]
                    })
                })
                .collect::<Option<Vec<_>>>()
        });
        match usable {
            Some(ts) => {
                for (v, t) in out.vertices.iter_mut().zip(ts) {
                    v.tangent = t;
                }
            }
            None => {
                if tangents.is_some() {
                    self.note(
                        &attr_item("TANGENT"),
                        "a tangent of zero length: MikkTSpace tangents are computed instead",
                    );
                }
                out.generate_tangents();
            }
        }
        Ok(Some((out, prim.material.map(|i| i.value()))))
    }

    /// The cobble material for glTF material `index` (None: the default),
    /// built once.
    fn material(&mut self, index: Option<usize>) -> Result<usize, SceneError> {
        if let Some(&k) = self.material_index.get(&index) {
            return Ok(k);
        }
        let m = self.build_material(index)?;
        self.materials.push(m);
        let k = self.materials.len() - 1;
        self.material_index.insert(index, k);
        Ok(k)
    }

    fn build_material(&mut self, index: Option<usize>) -> Result<Material, SceneError> {
        let flat = MaterialParams {
            depth_scale: 0.0,
            ..MaterialParams::default()
        };
        let Some(k) = index else {
            return Ok(Material {
                name: "default".into(),
                height: HeightMap::flat(),
                normal: None,
                albedo: None,
                params: flat,
                dynamic: None,
                sources: ImageSources::default(),
            });
        };
        let item = format!("materials[{k}]");
        let Some(m) = self.root.materials.get(k) else {
            return Err(self.err(item, "does not exist"));
        };
        let m = m.clone();
        let name = m.name.clone().unwrap_or_else(|| format!("material{k}"));
        let pbr = &m.pbr_metallic_roughness;
        let factor = pbr.base_color_factor.0;
        if factor.iter().any(|x| !x.is_finite()) {
            return Err(self.err(
                format!("{item}.pbrMetallicRoughness.baseColorFactor"),
                "not finite",
            ));
        }
        let factor = factor.map(|x| x.clamp(0.0, 1.0));
        let mut sources = ImageSources::default();
        let mut params = flat;
        let albedo = match &pbr.base_color_texture {
            Some(info) => {
                let field = format!("{item}.pbrMetallicRoughness.baseColorTexture");
                let (img, file, clamp) =
                    self.texture(&field, info.index.value(), info.tex_coord)?;
                if clamp {
                    params.addressing = Addressing::Clamp;
                }
                sources.albedo = Some(ImageSource { field, file });
                Some(tint(img, factor))
            }
            None if factor != [1.0; 4] => Some(tint(
                Rgba8Image {
                    width: 1,
                    height: 1,
                    data: vec![255; 4],
                },
                factor,
            )),
            None => None,
        };
        let normal = match &m.normal_texture {
            Some(info) => {
                let field = format!("{item}.normalTexture");
                if info.scale != 1.0 {
                    self.note(&field, format!("scale {} ignored (1 is used)", info.scale));
                }
                let (img, file, clamp) =
                    self.texture(&field, info.index.value(), info.tex_coord)?;
                if clamp {
                    params.addressing = Addressing::Clamp;
                }
                sources.normal = Some(ImageSource { field, file });
                Some(img)
            }
            None => None,
        };
        let mut ignored = Vec::new();
        if pbr.metallic_roughness_texture.is_some() {
            ignored.push("metallicRoughnessTexture");
        }
        if m.occlusion_texture.is_some() {
            ignored.push("occlusionTexture");
        }
        if m.emissive_texture.is_some() || m.emissive_factor.0 != [0.0; 3] {
            ignored.push("emission");
        }
        if m.alpha_mode != Checked::Valid(json::material::AlphaMode::Opaque) {
            ignored.push("alphaMode (drawn opaque)");
        }
        if m.double_sided {
            ignored.push("doubleSided");
        }
        if !ignored.is_empty() {
            self.note(&item, format!("ignored: {}", ignored.join(", ")));
        }
        Ok(Material {
            name,
            height: HeightMap::flat(),
            normal,
            albedo,
            params,
            dynamic: None,
            sources,
        })
    }

    /// Texture `t`'s image, its file (for messages) and whether its sampler
    /// clamps.
    fn texture(
        &mut self,
        field: &str,
        t: usize,
        tex_coord: u32,
    ) -> Result<(Rgba8Image, String, bool), SceneError> {
        use json::texture::WrappingMode as W;
        if tex_coord != 0 {
            self.note(
                field,
                format!("texCoord {tex_coord} not read: TEXCOORD_0 is used"),
            );
        }
        let Some(tex) = self.root.textures.get(t) else {
            return Err(self.err(field, format!("texture {t} does not exist")));
        };
        let source = tex.source.value();
        let (mut clamp, mut mirrored) = (false, false);
        if let Some(s) = tex.sampler {
            let Some(s) = self.root.samplers.get(s.value()) else {
                return Err(self.err(format!("textures[{t}].sampler"), "does not exist"));
            };
            for w in [s.wrap_s, s.wrap_t] {
                clamp |= w == Checked::Valid(W::ClampToEdge);
                mirrored |= w == Checked::Valid(W::MirroredRepeat);
            }
        }
        if mirrored {
            self.note(
                &format!("textures[{t}].sampler"),
                "MIRRORED_REPEAT not supported: REPEAT is used",
            );
        }
        let (img, file) = self.image(source)?;
        Ok((img, file, clamp))
    }

    /// Image `i` decoded (once), with its file for messages.
    fn image(&mut self, i: usize) -> Result<(Rgba8Image, String), SceneError> {
        if let Some(done) = self.images.get(&i) {
            return Ok(done.clone());
        }
        let item = format!("images[{i}]");
        let Some(img) = self.root.images.get(i) else {
            return Err(self.err(item, "does not exist"));
        };
        let (uri, view) = (img.uri.clone(), img.buffer_view.map(|v| v.value()));
        let (bytes, file) = match (uri, view) {
            (Some(uri), _) => self.uri_bytes(&format!("{item}.uri"), &uri)?,
            (None, Some(v)) => {
                let (b, _) = self.view(&format!("{item}.bufferView"), v, None)?;
                (b.to_vec(), format!("{} {item}", self.path.display()))
            }
            (None, None) => return Err(self.err(item, "has neither uri nor bufferView")),
        };
        let decoded = Rgba8Image::decode(Path::new(&file), &bytes)
            .map_err(|e| self.err(&item, e.to_string()))?;
        self.images.insert(i, (decoded.clone(), file.clone()));
        Ok((decoded, file))
    }

    /// Camera `c` on node `item` with world matrix `world`, when it is a
    /// perspective camera (others are noted).
    fn camera(
        &mut self,
        item: &str,
        c: usize,
        world: Mat4,
        animated: bool,
    ) -> Result<Option<Camera>, SceneError> {
        let citem = format!("cameras[{c}]");
        let Some(cam) = self.root.cameras.get(c) else {
            return Err(self.err(
                format!("{item}.camera"),
                format!("camera {c} does not exist"),
            ));
        };
        let Some(p) = cam.perspective.clone() else {
            self.note(&citem, "orthographic camera ignored");
            return Ok(None);
        };
        let position = world.w_axis.truncate();
        let forward = (-world.z_axis.truncate()).normalize_or_zero();
        let up = world.y_axis.truncate().normalize_or_zero();
        if !position.is_finite()
            || position.abs().max_element() > MAX_COORD
            || forward == Vec3::ZERO
            || up == Vec3::ZERO
            || forward.cross(up).length() < 1e-3
        {
            self.note(
                &citem,
                format!("ignored: its node {item} gives no usable position and orientation"),
            );
            return Ok(None);
        }
        if animated {
            self.note(&citem, "its node's animation is not applied to the camera");
        }
        let mut fov = p.yfov.to_degrees();
        if !(1.0..=179.0).contains(&fov) {
            let was = fov;
            fov = if fov.is_finite() {
                fov.clamp(1.0, 179.0)
            } else {
                50.0
            };
            self.note(&citem, format!("yfov of {was}° brought to {fov}°"));
        }
        let mut near = p.znear;
        if !(near.is_finite() && near >= MIN_NEAR) {
            self.note(&citem, format!("znear {near} raised to {MIN_NEAR}"));
            near = MIN_NEAR;
        }
        let mut far = p.zfar.unwrap_or(near * 1e4);
        let most = MAX_FAR.min(near * MAX_DEPTH_RATIO);
        if !(far.is_finite() && far > near && far <= most) {
            let was = far;
            far = if far.is_finite() && far > near {
                most
            } else {
                (near * 1e4).min(most)
            };
            self.note(&citem, format!("zfar {was} brought to {far}"));
        }
        if p.zfar.is_none() {
            self.note(&citem, format!("infinite zfar: {far} is used"));
        }
        Ok(Some(Camera {
            position,
            target: position + forward,
            up,
            fov_y_deg: fov,
            near,
            far,
        }))
    }

    /// Light `l` on node `item` with world matrix `world` at t = 0: a
    /// directional light toward the node's +z, or a point or spot light at
    /// its origin (a spot's cone along its -z). A light its node gives no
    /// direction or a position outside ±[`MAX_COORD`] is ignored (a note).
    fn light(
        &mut self,
        item: &str,
        l: usize,
        world: Mat4,
        animated: bool,
    ) -> Result<Option<Light>, SceneError> {
        use json::extensions::scene::khr_lights_punctual::Type as L;
        let litem = format!("KHR_lights_punctual.lights[{l}]");
        let light = self
            .root
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .and_then(|k| k.lights.get(l))
            .cloned();
        let Some(light) = light else {
            return Err(self.err(
                format!("{item}.extensions.KHR_lights_punctual.light"),
                format!("light {l} does not exist"),
            ));
        };
        let kind = match light.type_ {
            Checked::Valid(L::Directional) => LightKind::Directional,
            Checked::Valid(L::Point) => LightKind::Point,
            Checked::Valid(L::Spot) => LightKind::Spot,
            Checked::Invalid => return Err(self.err(format!("{litem}.type"), "unknown type")),
        };
        if light
            .color
            .iter()
            .chain([&light.intensity])
            .any(|x| !x.is_finite() || *x < 0.0)
        {
            return Err(self.err(litem, "color and intensity must be finite and non-negative"));
        }
        // +z toward a directional light; a spot's cone along -z.
        let z = world.z_axis.truncate().normalize_or_zero();
        let position = world.w_axis.truncate();
        if kind != LightKind::Point && (!z.is_finite() || z == Vec3::ZERO) {
            self.note(
                &litem,
                format!("ignored: its node {item} gives it no direction"),
            );
            return Ok(None);
        }
        if kind != LightKind::Directional
            && !(position.is_finite() && position.abs().max_element() <= MAX_COORD)
        {
            self.note(
                &litem,
                format!(
                    "ignored: its node {item} places it at {:?}, outside ±{MAX_COORD:e}",
                    position.to_array()
                ),
            );
            return Ok(None);
        }
        if animated {
            self.note(&litem, "its node's animation is not applied to the light");
        }
        let mut intensity = light.intensity;
        if intensity > MAX_RADIANCE {
            self.note(
                &litem,
                format!("intensity {intensity} lowered to {MAX_RADIANCE}"),
            );
            intensity = MAX_RADIANCE;
        }
        let color = Vec3::from(light.color).min(Vec3::splat(MAX_RADIANCE));
        if kind == LightKind::Directional {
            return Ok(Some(Light::directional(z, color, intensity)));
        }
        let range = match light.range {
            Some(r) if !(r.is_finite() && r > 0.0) => {
                return Err(self.err(
                    format!("{litem}.range"),
                    format!("must be finite and greater than 0, got {r}"),
                ))
            }
            Some(r) if r > MAX_COORD => {
                self.note(&litem, format!("range {r} lowered to {MAX_COORD:e}"));
                MAX_COORD
            }
            Some(r) => r,
            None => {
                let r = (intensity / 0.005).sqrt().clamp(0.01, MAX_COORD);
                self.note(
                    &litem,
                    format!(
                        "no range (infinite): {r} is used, where intensity / distance² falls \
                         to 0.005"
                    ),
                );
                r
            }
        };
        let point = Light::point(position, range, color, intensity);
        if kind == LightKind::Point {
            return Ok(Some(point));
        }
        let (inner, outer) = light
            .spot
            .as_ref()
            .map_or((0.0, std::f32::consts::FRAC_PI_4), |s| {
                (s.inner_cone_angle, s.outer_cone_angle)
            });
        if !(inner.is_finite() && inner >= 0.0) {
            return Err(self.err(
                format!("{litem}.spot.innerConeAngle"),
                format!("must be finite and at least 0, got {inner}"),
            ));
        }
        if !(outer.is_finite() && outer > 0.0) {
            return Err(self.err(
                format!("{litem}.spot.outerConeAngle"),
                format!("must be finite and greater than 0, got {outer}"),
            ));
        }
        let mut outer_deg = outer.to_degrees();
        if outer_deg > MAX_SPOT_DEG {
            self.note(
                &litem,
                format!("outerConeAngle {outer_deg}° lowered to {MAX_SPOT_DEG}°"),
            );
            outer_deg = MAX_SPOT_DEG;
        }
        let mut inner_deg = inner.to_degrees();
        if inner_deg >= outer_deg {
            let was = inner_deg;
            inner_deg = 0.9 * outer_deg;
            self.note(
                &litem,
                format!(
                    "innerConeAngle {was}° not below the outer angle {outer_deg}°: \
                     {inner_deg}° is used"
                ),
            );
        }
        Ok(Some(Light {
            kind,
            direction: -z,
            inner_deg,
            outer_deg,
            ..point
        }))
    }

    /// The first animation's TRS channels as tracks per node, looping
    /// with the animation's duration.
    fn animation(&mut self) -> Result<HashMap<usize, NodeTracks>, SceneError> {
        use json::animation::{Interpolation as I, Property};
        let mut out: HashMap<usize, NodeTracks> = HashMap::new();
        let Some(anim) = self.root.animations.first().cloned() else {
            return Ok(out);
        };
        if self.root.animations.len() > 1 {
            self.note(
                "animations",
                format!(
                    "only the first animation is played ({} ignored)",
                    self.root.animations.len() - 1
                ),
            );
        }
        let mut duration = 0.0f32;
        for (c, ch) in anim.channels.iter().enumerate() {
            let item = format!("animations[0].channels[{c}]");
            let node = ch.target.node.value();
            if node >= self.root.nodes.len() {
                return Err(self.err(
                    format!("{item}.target.node"),
                    format!(
                        "node {node} does not exist ({} nodes)",
                        self.root.nodes.len()
                    ),
                ));
            }
            let s = ch.sampler.value();
            let Some(sampler) = anim.samplers.get(s) else {
                return Err(self.err(
                    format!("{item}.sampler"),
                    format!(
                        "sampler {s} does not exist ({} samplers)",
                        anim.samplers.len()
                    ),
                ));
            };
            let sitem = format!("animations[0].samplers[{s}]");
            let property = match ch.target.path {
                Checked::Valid(Property::MorphTargetWeights) => {
                    self.note(&item, "morph target weights ignored");
                    continue;
                }
                Checked::Valid(p) => p,
                Checked::Invalid => {
                    return Err(self.err(format!("{item}.target.path"), "unknown path"))
                }
            };
            let interpolation = match sampler.interpolation {
                Checked::Valid(I::Linear) => Interpolation::Linear,
                Checked::Valid(I::Step) => Interpolation::Step,
                Checked::Valid(I::CubicSpline) => Interpolation::Cubic,
                Checked::Invalid => {
                    return Err(self.err(format!("{sitem}.interpolation"), "unknown interpolation"))
                }
            };
            let times: Vec<[f32; 1]> = self.vectors(
                &format!("{sitem}.input"),
                sampler.input.value(),
                Components::Float,
            )?;
            let times: Vec<f32> = times.into_iter().map(|[t]| t).collect();
            if let Some(&t) = times.last() {
                duration = duration.max(t);
            }
            let output = format!("{sitem}.output");
            let o = sampler.output.value();
            let tracks = out.entry(node).or_default();
            let taken = match property {
                Property::Translation => tracks.translation.is_some(),
                Property::Rotation => tracks.rotation.is_some(),
                _ => tracks.scale.is_some(),
            };
            if taken {
                return Err(self.err(
                    item,
                    format!("a second channel for the {property:?} of node {node}"),
                ));
            }
            match property {
                Property::Rotation => {
                    let v: Vec<[f32; 4]> = self.vectors(&output, o, Components::Signed)?;
                    let v: Vec<Vec4> = v.into_iter().map(Vec4::from).collect();
                    if interpolation != Interpolation::Cubic {
                        if let Some(k) = v.iter().position(|q| unit_rotation(*q).is_none()) {
                            return Err(self.err(output, format!("key {k} is not a rotation")));
                        }
                    }
                    let track = self.track(
                        &sitem,
                        times,
                        v,
                        interpolation,
                        |q| unit_rotation(q).unwrap_or(Quat::from_vec4(q)),
                        Quat::from_vec4,
                    )?;
                    out.entry(node).or_default().rotation = Some(track);
                }
                Property::Translation | Property::Scale => {
                    let v: Vec<[f32; 3]> = self.vectors(&output, o, Components::Float)?;
                    let mut v: Vec<Vec4> =
                        v.into_iter().map(|x| Vec3::from(x).extend(0.0)).collect();
                    if property == Property::Translation {
                        if let Some(k) = v.iter().position(|x| x.abs().max_element() > MAX_COORD) {
                            return Err(
                                self.err(output, format!("key {k} is outside ±{MAX_COORD:e}"))
                            );
                        }
                    } else {
                        let cubic = interpolation == Interpolation::Cubic;
                        // Cubic outputs are (in-tangent, value, out-tangent).
                        for (k, x) in v.iter_mut().enumerate() {
                            if !cubic || k % 3 == 1 {
                                *x = self.scale(&output, x.truncate())?.extend(0.0);
                            }
                        }
                    }
                    let track = self.track(
                        &sitem,
                        times,
                        v,
                        interpolation,
                        Vec4::truncate,
                        Vec4::truncate,
                    )?;
                    let t = out.entry(node).or_default();
                    if property == Property::Translation {
                        t.translation = Some(track);
                    } else {
                        t.scale = Some(track);
                    }
                }
                Property::MorphTargetWeights => {}
            }
        }
        if duration > 0.0 {
            let period = |e: crate::anim::TrackError| SceneError::Gltf {
                path: self.path.to_path_buf(),
                item: "animations[0]".into(),
                message: e.to_string(),
            };
            for t in out.values_mut() {
                if let Some(k) = t.translation.take() {
                    t.translation = Some(k.with_period(duration).map_err(period)?);
                }
                if let Some(k) = t.rotation.take() {
                    t.rotation = Some(k.with_period(duration).map_err(period)?);
                }
                if let Some(k) = t.scale.take() {
                    t.scale = Some(k.with_period(duration).map_err(period)?);
                }
            }
        }
        out.retain(|_, t| t.translation.is_some() || t.rotation.is_some() || t.scale.is_some());
        Ok(out)
    }

    /// A track from a sampler's times and outputs (for `Cubic`, the
    /// outputs are in-tangent, value, out-tangent per key).
    fn track<T: Keyable>(
        &self,
        sitem: &str,
        times: Vec<f32>,
        outputs: Vec<Vec4>,
        interpolation: Interpolation,
        value: impl Fn(Vec4) -> T,
        tangent: impl Fn(Vec4) -> T,
    ) -> Result<Track<T>, SceneError> {
        let (n, m) = (times.len(), outputs.len());
        let per_key = if interpolation == Interpolation::Cubic {
            3
        } else {
            1
        };
        if m != per_key * n {
            return Err(self.err(
                format!("{sitem}.output"),
                format!(
                    "{m} outputs for {n} input times (needs {per_key} per key{})",
                    if per_key == 3 {
                        ": in-tangent, value, out-tangent"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let made = if interpolation == Interpolation::Cubic {
            let (mut values, mut tangents) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for k in outputs.chunks_exact(3) {
                values.push(value(k[1]));
                tangents.push((tangent(k[0]), tangent(k[2])));
            }
            Track::cubic_spline(times, values, tangents, Looping::Repeat)
        } else {
            let values = outputs.into_iter().map(value).collect();
            Track::new(times, values, interpolation, Looping::Repeat)
        };
        made.map_err(|e| self.err(format!("{sitem}.input"), e.to_string()))
    }
}

/// Where an accessor's elements are: the bytes from its first element
/// with the stride (None: all zeros), then sparse replacements.
struct Plan<'b> {
    data: Option<(&'b [u8], usize)>,
    count: usize,
    ncomp: usize,
    size: usize,
    ct: ComponentType,
    normalized: bool,
    sparse: Vec<(usize, &'b [u8])>,
}

impl Plan<'_> {
    /// Calls `f` with every component, element after element. The byte
    /// ranges were checked by [`Doc::plan`]; a component it could not
    /// find would read as 0.
    fn each(&self, mut f: impl FnMut(f64)) {
        let elem = self.size * self.ncomp;
        let replaced: HashMap<usize, &[u8]> = self.sparse.iter().copied().collect();
        for i in 0..self.count {
            let bytes: Option<&[u8]> = match replaced.get(&i) {
                Some(v) => Some(v),
                None => self
                    .data
                    .and_then(|(d, stride)| d.get(i * stride..i * stride + elem)),
            };
            for c in 0..self.ncomp {
                let v = bytes
                    .and_then(|b| b.get(c * self.size..(c + 1) * self.size))
                    .map_or(0.0, |b| component(self.ct, self.normalized, b));
                f(v);
            }
        }
    }
}

/// A normal of unit length (`+y` for a zero one).
fn unit_normal(n: [f32; 3]) -> [f32; 3] {
    let [x, y, z] = n.map(f64::from);
    let l = (x * x + y * y + z * z).sqrt();
    if l > 1e-12 && l.is_finite() {
        [(x / l) as f32, (y / l) as f32, (z / l) as f32]
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// `q` (x, y, z, w) normalised, or `None` when it is zero or not finite.
fn unit_rotation(q: Vec4) -> Option<Quat> {
    let l = q.length();
    (q.is_finite() && l > 1e-6 && l.is_finite()).then(|| Quat::from_vec4(q / l))
}

/// An sRGB image times a linear RGBA factor (colour in linear light).
fn tint(mut img: Rgba8Image, factor: [f32; 4]) -> Rgba8Image {
    if factor == [1.0; 4] {
        return img;
    }
    let to_linear = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let to_srgb = |l: f32| {
        let s = if l <= 0.003_130_8 {
            l * 12.92
        } else {
            1.055 * l.powf(1.0 / 2.4) - 0.055
        };
        (s.clamp(0.0, 1.0) * 255.0).round() as u8
    };
    let table: Vec<f32> = (0..=255u8).map(to_linear).collect();
    for p in img.data.chunks_exact_mut(4) {
        for c in 0..3 {
            p[c] = to_srgb(table[p[c] as usize] * factor[c]);
        }
        p[3] = (p[3] as f32 * factor[3]).round().clamp(0.0, 255.0) as u8;
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes() {
        assert_eq!(base64("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64("aGVsbG8").unwrap(), b"hello");
        assert_eq!(base64("").unwrap(), b"");
        assert_eq!(base64("AAEC/w==").unwrap(), [0, 1, 2, 255]);
        assert!(base64("a").is_err());
        assert!(base64("a*bc").is_err());
    }

    #[test]
    fn uris_decode() {
        assert_eq!(percent_decode("a%20b.bin").unwrap(), "a b.bin");
        assert!(percent_decode("a%2").is_err());
        assert_eq!(scheme("http://x"), Some("http"));
        assert_eq!(scheme("file:///x"), Some("file"));
        assert_eq!(scheme("dir/a.bin"), None);
        assert_eq!(scheme("a:b"), None);
    }

    #[test]
    fn glb_chunks_are_checked() {
        let mut f = b"glTF".to_vec();
        f.extend(2u32.to_le_bytes());
        f.extend(0u32.to_le_bytes());
        let json = b"{}  ";
        f.extend((json.len() as u32).to_le_bytes());
        f.extend(0x4E4F_534Au32.to_le_bytes());
        f.extend(json);
        let n = f.len() as u32;
        f[8..12].copy_from_slice(&n.to_le_bytes());
        assert_eq!(glb(&f).unwrap(), (&json[..], None));
        for cut in 0..f.len() {
            assert!(glb(&f[..cut]).is_err(), "cut at {cut}");
        }
        let mut long = f.clone();
        long[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(glb(&long).unwrap_err().1.contains("past the end"));
    }
}
