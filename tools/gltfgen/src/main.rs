//! `gltfgen`: writes cobble's small glTF test asset (original work,
//! deterministic) into `data/gltf/`:
//! - `slab.gltf` + `slab.bin`: a bevelled stone slab, its images beside it;
//! - `slab.glb`: the same scene in one file, images in the BIN chunk;
//! - `slab_albedo.png`, `slab_normal.png`: 128² albedo and tangent-space
//!   normal map (OpenGL convention) made from the cobblestone textures of
//!   `tools/texgen`, the normals at depth scale [`DEPTH_SCALE`] as cobble
//!   derives them, so a scene can add the matching height map;
//! - `bar.gltf` + `bar.bin`: a skinned bar of three joints that bends
//!   (see [`bar`]), using the slab's images;
//! - `morph.gltf` + `morph.bin`: a sheet with two animated morph targets
//!   (see [`morph`]), using the slab's images.
//!
//! The scene: node `Root` (translation animated, LINEAR, two keys) with
//! child `Slab` (rotation and translation CUBICSPLINE, scale STEP), whose
//! mesh has a top face with normals and tangents (interleaved, indexed) and
//! a rim without normals or tangents (not indexed); materials `Stone`
//! (albedo × base colour factor, normal map) and `Rim` (factor only); a
//! perspective camera; a directional sun and a point lamp.
//!
//! Run: `cargo run -p gltfgen -- data/gltf` (the default directory).
//! `crates/cobble-scene/tests/gltf.rs` checks what the files hold, and this
//! crate's test that a fresh run writes them byte for byte.

use std::fmt::Write as _;
use std::path::PathBuf;

use glam::{Quat, Vec3};

/// Depth scale (UV units) the normal map is derived with.
const DEPTH_SCALE: f32 = 0.04;
/// Side of the images written.
const SIZE: u32 = 128;

static COBBLE_HEIGHT: &[u8] = include_bytes!("../../../data/textures/cobble_height.png");
static COBBLE_ALBEDO: &[u8] = include_bytes!("../../../data/textures/cobble_albedo.png");

/// A JSON value, written with a fixed layout.
enum J {
    /// A number or literal, as written.
    Raw(String),
    Str(String),
    Arr(Vec<J>),
    Obj(Vec<(&'static str, J)>),
}

fn n(x: f32) -> J {
    J::Raw(format!("{x}"))
}

fn u(x: usize) -> J {
    J::Raw(x.to_string())
}

fn s(x: &str) -> J {
    J::Str(x.to_string())
}

fn nums(xs: &[f32]) -> J {
    J::Arr(xs.iter().map(|&x| n(x)).collect())
}

fn obj(fields: Vec<(&'static str, J)>) -> J {
    J::Obj(fields)
}

impl J {
    /// Writes the value; arrays of plain values stay on one line.
    fn write(&self, out: &mut String, indent: usize) {
        let pad = |out: &mut String, k: usize| out.push_str(&"  ".repeat(k));
        match self {
            J::Raw(r) => out.push_str(r),
            J::Str(t) => {
                let _ = write!(out, "\"{}\"", t.replace('\\', "\\\\").replace('"', "\\\""));
            }
            J::Arr(items) if items.iter().all(|i| matches!(i, J::Raw(_) | J::Str(_))) => {
                out.push('[');
                for (k, i) in items.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    i.write(out, indent);
                }
                out.push(']');
            }
            J::Arr(items) => {
                out.push_str("[\n");
                for (k, i) in items.iter().enumerate() {
                    pad(out, indent + 1);
                    i.write(out, indent + 1);
                    out.push_str(if k + 1 < items.len() { ",\n" } else { "\n" });
                }
                pad(out, indent);
                out.push(']');
            }
            J::Obj(fields) => {
                out.push_str("{\n");
                for (k, (key, v)) in fields.iter().enumerate() {
                    pad(out, indent + 1);
                    let _ = write!(out, "\"{key}\": ");
                    v.write(out, indent + 1);
                    out.push_str(if k + 1 < fields.len() { ",\n" } else { "\n" });
                }
                pad(out, indent);
                out.push('}');
            }
        }
    }
}

/// The binary buffer, built view by view (each view 4-byte aligned).
#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
    views: Vec<J>,
}

impl Bin {
    /// Appends a view of `data` (with `stride` and `target` when given);
    /// returns its index.
    fn view(&mut self, data: &[u8], stride: Option<usize>, target: Option<u32>) -> usize {
        self.bytes.resize(self.bytes.len().next_multiple_of(4), 0);
        let mut f = vec![
            ("buffer", u(0)),
            ("byteOffset", u(self.bytes.len())),
            ("byteLength", u(data.len())),
        ];
        if let Some(st) = stride {
            f.push(("byteStride", u(st)));
        }
        if let Some(t) = target {
            f.push(("target", u(t as usize)));
        }
        self.bytes.extend_from_slice(data);
        self.views.push(obj(f));
        self.views.len() - 1
    }

    /// The closing entries of a document whose one buffer this is, at
    /// `uri`: `accessors`, the views (taken) and the buffer.
    fn entries(&mut self, accessors: Vec<J>, uri: &str) -> [(&'static str, J); 3] {
        [
            ("accessors", J::Arr(accessors)),
            ("bufferViews", J::Arr(std::mem::take(&mut self.views))),
            (
                "buffers",
                J::Arr(vec![obj(vec![
                    ("byteLength", u(self.bytes.len())),
                    ("uri", s(uri)),
                ])]),
            ),
        ]
    }
}

fn floats(xs: &[f32]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: usize = 5126;
const UNSIGNED_SHORT: usize = 5123;

/// An accessor (with `min`/`max` for positions and times).
fn accessor(
    view: usize,
    offset: usize,
    ty: &str,
    component: usize,
    count: usize,
    bounds: Option<(Vec<f32>, Vec<f32>)>,
) -> J {
    let mut f = vec![
        ("bufferView", u(view)),
        ("byteOffset", u(offset)),
        ("componentType", u(component)),
        ("count", u(count)),
        ("type", s(ty)),
    ];
    if let Some((lo, hi)) = bounds {
        f.push(("min", nums(&lo)));
        f.push(("max", nums(&hi)));
    }
    obj(f)
}

fn min_max(points: &[[f32; 3]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = [f32::MAX; 3];
    let mut hi = [f32::MIN; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    (lo.to_vec(), hi.to_vec())
}

/// The rim: for each side (outward `d`), a bevel quad from the top face's
/// edge down to the outer edge and a side quad down to the bottom; two
/// triangles per quad, counter-clockwise seen from outside, `u` along the
/// edge and `v` down.
fn rim() -> (Vec<[f32; 3]>, Vec<[f32; 2]>) {
    let (mut p, mut t) = (Vec::new(), Vec::new());
    let up = Vec3::Y;
    for d in [Vec3::Z, Vec3::X, -Vec3::Z, -Vec3::X] {
        let a = up.cross(d);
        let rows = [(0.45, 0.1, 0.0), (0.5, 0.05, 0.07), (0.5, -0.1, 0.22)];
        for k in 0..2 {
            let (r0, y0, v0) = rows[k];
            let (r1, y1, v1) = rows[k + 1];
            let corner = |r: f32, y: f32, side: f32| (d * r + a * (r * side) + up * y).to_array();
            let p00 = (corner(r0, y0, -1.0), [0.0, v0]);
            let p10 = (corner(r0, y0, 1.0), [1.0, v0]);
            let p01 = (corner(r1, y1, -1.0), [0.0, v1]);
            let p11 = (corner(r1, y1, 1.0), [1.0, v1]);
            for (q, uv) in [p00, p01, p10, p10, p01, p11] {
                p.push(q);
                t.push(uv);
            }
        }
    }
    (p, t)
}

/// The albedo and normal map, 128² from the 512² cobblestone textures.
fn images() -> anyhow::Result<(Vec<u8>, Vec<u8>)> {
    let height = image::load_from_memory(COBBLE_HEIGHT)?.to_luma16();
    let albedo = image::load_from_memory(COBBLE_ALBEDO)?.to_rgb8();
    let k = height.width() / SIZE;
    anyhow::ensure!(k >= 1 && height.width() == SIZE * k && albedo.width() == SIZE * k);
    // Box-filtered heights in [0, 1].
    let h: Vec<f32> = (0..SIZE * SIZE)
        .map(|p| {
            let (i, j) = (p % SIZE, p / SIZE);
            let mut sum = 0u64;
            for y in 0..k {
                for x in 0..k {
                    sum += height.get_pixel(i * k + x, j * k + y).0[0] as u64;
                }
            }
            sum as f32 / (k * k) as f32 / 65535.0
        })
        .collect();
    let at = |i: i64, j: i64| {
        let w = SIZE as i64;
        h[(j.rem_euclid(w) * w + i.rem_euclid(w)) as usize]
    };
    let normal = image::RgbImage::from_fn(SIZE, SIZE, |i, j| {
        let (i, j) = (i as i64, j as i64);
        let dhdu = 0.5 * (at(i + 1, j) - at(i - 1, j)) * SIZE as f32;
        let dhdv = 0.5 * (at(i, j + 1) - at(i, j - 1)) * SIZE as f32;
        let n = Vec3::new(-DEPTH_SCALE * dhdu, DEPTH_SCALE * dhdv, 1.0).normalize();
        let c = |x: f32| ((x * 0.5 + 0.5) * 255.0).round() as u8;
        image::Rgb([c(n.x), c(n.y), c(n.z)])
    });
    let albedo = image::RgbImage::from_fn(SIZE, SIZE, |i, j| {
        let mut sum = [0u32; 3];
        for y in 0..k {
            for x in 0..k {
                let p = albedo.get_pixel(i * k + x, j * k + y).0;
                for c in 0..3 {
                    sum[c] += p[c] as u32;
                }
            }
        }
        let kk = k * k;
        image::Rgb(sum.map(|v| ((v + kk / 2) / kk) as u8))
    });
    let png = |img: &image::RgbImage| -> anyhow::Result<Vec<u8>> {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png)?;
        Ok(out.into_inner())
    };
    Ok((png(&albedo)?, png(&normal)?))
}

/// A unit quaternion as glTF writes it (x, y, z, w), rounded so that the
/// file does not depend on the last bit of the platform's sin and cos.
fn quat(q: Quat) -> [f32; 4] {
    q.to_array().map(|x| (x * 1e7).round() / 1e7)
}

/// The JSON of the scene (`glb`: buffer and images in the BIN chunk) and
/// the buffer's bytes.
fn scene(glb: bool, albedo_png: &[u8], normal_png: &[u8]) -> (String, Vec<u8>) {
    let mut bin = Bin::default();
    // Top face: interleaved position, normal, tangent, uv (48 bytes).
    let top: [[f32; 3]; 4] = [
        [-0.45, 0.1, -0.45],
        [0.45, 0.1, -0.45],
        [-0.45, 0.1, 0.45],
        [0.45, 0.1, 0.45],
    ];
    let mut inter = Vec::new();
    for p in &top {
        let uv = [(p[0] + 0.45) / 0.9, (p[2] + 0.45) / 0.9];
        // glTF's tangent frame: T = dP/du = +x; B = cross(N, T) * w is the
        // normal map's +Y, image-up, toward decreasing v: -dP/dv = -z.
        // cross(+y, +x) = -z, so w = +1.
        inter.extend(floats(p));
        inter.extend(floats(&[0.0, 1.0, 0.0]));
        inter.extend(floats(&[1.0, 0.0, 0.0, 1.0]));
        inter.extend(floats(&uv));
    }
    let v_top = bin.view(&inter, Some(48), Some(ARRAY_BUFFER));
    let idx: Vec<u8> = [0u16, 2, 1, 1, 2, 3]
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let v_idx = bin.view(&idx, None, Some(ELEMENT_ARRAY_BUFFER));
    let (rim_p, rim_t) = rim();
    let v_rim_p = bin.view(&floats(rim_p.as_flattened()), None, Some(ARRAY_BUFFER));
    let v_rim_t = bin.view(&floats(rim_t.as_flattened()), None, Some(ARRAY_BUFFER));
    // Animation: key times, then the outputs of each sampler.
    let v_times = bin.view(&floats(&[0.0, 2.0, 0.0, 1.0]), None, None);
    let v_root_t = bin.view(&floats(&[0.0, 0.1, 0.0, 0.0, 0.3, 0.0]), None, None);
    let quarter = quat(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2));
    let zero4 = [0.0f32; 4];
    let rot: Vec<f32> = [zero4, [0.0, 0.0, 0.0, 1.0], zero4, zero4, quarter, zero4].concat();
    let v_rot = bin.view(&floats(&rot), None, None);
    // (in-tangent, value, out-tangent) per key, tangents in units per second.
    let slide: [f32; 18] = [
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, //
        0.5, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let v_slide = bin.view(&floats(&slide), None, None);
    let v_scale = bin.view(&floats(&[1.0, 1.0, 1.0, 1.2, 1.0, 1.2]), None, None);
    let images = if glb {
        let a = bin.view(albedo_png, None, None);
        let m = bin.view(normal_png, None, None);
        let img = |v: usize, name: &str| {
            obj(vec![
                ("name", s(name)),
                ("bufferView", u(v)),
                ("mimeType", s("image/png")),
            ])
        };
        J::Arr(vec![img(a, "albedo"), img(m, "normal")])
    } else {
        let img = |uri: &str, name: &str| obj(vec![("name", s(name)), ("uri", s(uri))]);
        J::Arr(vec![
            img("slab_albedo.png", "albedo"),
            img("slab_normal.png", "normal"),
        ])
    };
    bin.bytes.resize(bin.bytes.len().next_multiple_of(4), 0);
    let mut buffer = vec![("byteLength", u(bin.bytes.len()))];
    if !glb {
        buffer.insert(0, ("uri", s("slab.bin")));
    }
    let accessors = vec![
        accessor(v_top, 0, "VEC3", FLOAT, 4, Some(min_max(&top))),
        accessor(v_top, 12, "VEC3", FLOAT, 4, None),
        accessor(v_top, 24, "VEC4", FLOAT, 4, None),
        accessor(v_top, 40, "VEC2", FLOAT, 4, None),
        accessor(v_idx, 0, "SCALAR", UNSIGNED_SHORT, 6, None),
        accessor(
            v_rim_p,
            0,
            "VEC3",
            FLOAT,
            rim_p.len(),
            Some(min_max(&rim_p)),
        ),
        accessor(v_rim_t, 0, "VEC2", FLOAT, rim_t.len(), None),
        accessor(v_times, 0, "SCALAR", FLOAT, 2, Some((vec![0.0], vec![2.0]))),
        accessor(v_times, 8, "SCALAR", FLOAT, 2, Some((vec![0.0], vec![1.0]))),
        accessor(v_root_t, 0, "VEC3", FLOAT, 2, None),
        accessor(v_rot, 0, "VEC4", FLOAT, 6, None),
        accessor(v_slide, 0, "VEC3", FLOAT, 6, None),
        accessor(v_scale, 0, "VEC3", FLOAT, 2, None),
    ];
    let sampler = |input: usize, output: usize, interpolation: &str| {
        obj(vec![
            ("input", u(input)),
            ("output", u(output)),
            ("interpolation", s(interpolation)),
        ])
    };
    let channel = |sampler: usize, node: usize, path: &str| {
        obj(vec![
            ("sampler", u(sampler)),
            ("target", obj(vec![("node", u(node)), ("path", s(path))])),
        ])
    };
    // The camera at (0, 1.2, 2.4) looks at the origin: a turn about x.
    let camera_turn = quat(Quat::from_rotation_x(-(1.2f32 / 2.4).atan()));
    // The sun's +z (toward the light) points to (-0.5, 0.8, 0.6).
    let sun = quat(Quat::from_rotation_arc(
        Vec3::Z,
        Vec3::new(-0.5, 0.8, 0.6).normalize(),
    ));
    let texture_info = |index: usize| obj(vec![("index", u(index))]);
    let root = obj(vec![
        asset(),
        ("extensionsUsed", J::Arr(vec![s("KHR_lights_punctual")])),
        (
            "extensions",
            obj(vec![(
                "KHR_lights_punctual",
                obj(vec![(
                    "lights",
                    J::Arr(vec![
                        obj(vec![
                            ("name", s("Sun")),
                            ("type", s("directional")),
                            ("color", nums(&[1.0, 0.95, 0.85])),
                            ("intensity", n(1.1)),
                        ]),
                        obj(vec![
                            ("name", s("Lamp")),
                            ("type", s("point")),
                            ("intensity", n(5.0)),
                        ]),
                    ]),
                )]),
            )]),
        ),
        ("scene", u(0)),
        (
            "scenes",
            J::Arr(vec![obj(vec![
                ("name", s("Slab")),
                ("nodes", J::Arr(vec![u(0), u(2), u(3), u(4)])),
            ])]),
        ),
        (
            "nodes",
            J::Arr(vec![
                obj(vec![
                    ("name", s("Root")),
                    ("translation", nums(&[0.0, 0.1, 0.0])),
                    ("children", J::Arr(vec![u(1)])),
                ]),
                obj(vec![("name", s("Slab")), ("mesh", u(0))]),
                obj(vec![
                    ("name", s("Camera")),
                    ("camera", u(0)),
                    ("translation", nums(&[0.0, 1.2, 2.4])),
                    ("rotation", nums(&camera_turn)),
                ]),
                obj(vec![
                    ("name", s("Sun")),
                    ("rotation", nums(&sun)),
                    (
                        "extensions",
                        obj(vec![("KHR_lights_punctual", obj(vec![("light", u(0))]))]),
                    ),
                ]),
                obj(vec![
                    ("name", s("Lamp")),
                    ("translation", nums(&[1.0, 1.0, 1.0])),
                    (
                        "extensions",
                        obj(vec![("KHR_lights_punctual", obj(vec![("light", u(1))]))]),
                    ),
                ]),
            ]),
        ),
        (
            "cameras",
            J::Arr(vec![obj(vec![
                ("name", s("View")),
                ("type", s("perspective")),
                (
                    "perspective",
                    obj(vec![
                        ("aspectRatio", n(1.0)),
                        ("yfov", n(0.7)),
                        ("znear", n(0.05)),
                        ("zfar", n(50.0)),
                    ]),
                ),
            ])]),
        ),
        (
            "meshes",
            J::Arr(vec![obj(vec![
                ("name", s("Slab")),
                (
                    "primitives",
                    J::Arr(vec![
                        obj(vec![
                            textured_attributes(Vec::new()),
                            ("indices", u(4)),
                            ("material", u(0)),
                        ]),
                        obj(vec![
                            (
                                "attributes",
                                obj(vec![("POSITION", u(5)), ("TEXCOORD_0", u(6))]),
                            ),
                            ("material", u(1)),
                        ]),
                    ]),
                ),
            ])]),
        ),
        (
            "materials",
            J::Arr(vec![
                obj(vec![
                    ("name", s("Stone")),
                    (
                        "pbrMetallicRoughness",
                        obj(vec![
                            ("baseColorFactor", nums(&[0.9, 0.85, 0.8, 1.0])),
                            ("baseColorTexture", texture_info(0)),
                            ("metallicFactor", n(0.0)),
                        ]),
                    ),
                    ("normalTexture", texture_info(1)),
                ]),
                obj(vec![
                    ("name", s("Rim")),
                    (
                        "pbrMetallicRoughness",
                        obj(vec![
                            ("baseColorFactor", nums(&[0.35, 0.33, 0.3, 1.0])),
                            ("metallicFactor", n(0.0)),
                        ]),
                    ),
                ]),
            ]),
        ),
        (
            "textures",
            J::Arr(vec![
                obj(vec![("sampler", u(0)), ("source", u(0))]),
                obj(vec![("sampler", u(0)), ("source", u(1))]),
            ]),
        ),
        (
            "samplers",
            J::Arr(vec![obj(vec![
                ("magFilter", u(9729)),
                ("minFilter", u(9987)),
                ("wrapS", u(10497)),
                ("wrapT", u(10497)),
            ])]),
        ),
        ("images", images),
        (
            "animations",
            J::Arr(vec![obj(vec![
                ("name", s("Move")),
                (
                    "samplers",
                    J::Arr(vec![
                        sampler(7, 9, "LINEAR"),
                        sampler(7, 10, "CUBICSPLINE"),
                        sampler(7, 11, "CUBICSPLINE"),
                        sampler(8, 12, "STEP"),
                    ]),
                ),
                (
                    "channels",
                    J::Arr(vec![
                        channel(0, 0, "translation"),
                        channel(1, 1, "rotation"),
                        channel(2, 1, "translation"),
                        channel(3, 1, "scale"),
                    ]),
                ),
            ])]),
        ),
        ("accessors", J::Arr(accessors)),
        ("bufferViews", J::Arr(std::mem::take(&mut bin.views))),
        ("buffers", J::Arr(vec![obj(buffer)])),
    ]);
    (written(&root), bin.bytes)
}

/// A document's JSON text, with a final newline.
fn written(root: &J) -> String {
    let mut text = String::new();
    root.write(&mut text, 0);
    text.push('\n');
    text
}

/// The `attributes` of a primitive whose first four accessors are its
/// POSITION, NORMAL, TANGENT and TEXCOORD_0, then `more`.
fn textured_attributes(more: Vec<(&'static str, J)>) -> (&'static str, J) {
    let mut f = vec![
        ("POSITION", u(0)),
        ("NORMAL", u(1)),
        ("TANGENT", u(2)),
        ("TEXCOORD_0", u(3)),
    ];
    f.extend(more);
    ("attributes", obj(f))
}

/// The `asset` entry every file written here starts with.
fn asset() -> (&'static str, J) {
    (
        "asset",
        obj(vec![
            ("version", s("2.0")),
            ("generator", s("cobble tools/gltfgen")),
        ]),
    )
}

/// The `materials`, `textures`, `samplers` and `images` of an asset whose
/// one material, `Stone`, uses the slab's images (by file name): albedo
/// times a base colour factor and the normal map, repeating, trilinear.
fn stone_material() -> [(&'static str, J); 4] {
    [
        (
            "materials",
            J::Arr(vec![obj(vec![
                ("name", s("Stone")),
                (
                    "pbrMetallicRoughness",
                    obj(vec![
                        ("baseColorFactor", nums(&[0.9, 0.85, 0.8, 1.0])),
                        ("baseColorTexture", obj(vec![("index", u(0))])),
                        ("metallicFactor", n(0.0)),
                    ]),
                ),
                ("normalTexture", obj(vec![("index", u(1))])),
            ])]),
        ),
        (
            "textures",
            J::Arr(vec![
                obj(vec![("sampler", u(0)), ("source", u(0))]),
                obj(vec![("sampler", u(0)), ("source", u(1))]),
            ]),
        ),
        (
            "samplers",
            J::Arr(vec![obj(vec![
                ("magFilter", u(9729)),
                ("minFilter", u(9987)),
                ("wrapS", u(10497)),
                ("wrapT", u(10497)),
            ])]),
        ),
        (
            "images",
            J::Arr(vec![
                obj(vec![("name", s("albedo")), ("uri", s("slab_albedo.png"))]),
                obj(vec![("name", s("normal")), ("uri", s("slab_normal.png"))]),
            ]),
        ),
    ]
}

/// Length of the bar of [`bar`] (along +y).
const BAR_LENGTH: f32 = 2.0;
/// Half its square cross-section's side.
const BAR_HALF: f32 = 0.15;
/// Rings of vertices along it, minus one.
const BAR_SEGMENTS: usize = 16;
/// Joints of its skin, evenly up the bar from its foot.
const BAR_JOINTS: usize = 3;

/// The skinned bar (`bar.gltf` + `bar.bin`): a square bar standing on the
/// origin, four sides of [`BAR_SEGMENTS`] quads each and a top cap, with
/// normals, tangents (glTF's convention), UVs (texels square, `v` running
/// down the bar), and JOINTS_0/WEIGHTS_0 blending linearly between the
/// nearest two of [`BAR_JOINTS`] chained joints (the top third on the last
/// alone); the upper two joints bend about z, ±35° over 4 s (LINEAR,
/// keys at whole seconds). Material `Stone` uses the slab's images.
fn bar() -> (String, Vec<u8>) {
    let (h, l) = (BAR_HALF, BAR_LENGTH);
    let step = l / BAR_JOINTS as f32;
    let (mut pos, mut nrm, mut tan, mut uv) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut joints, mut weights, mut idx) =
        (Vec::<u16>::new(), Vec::<f32>::new(), Vec::<u16>::new());
    let influence = |y: f32, joints: &mut Vec<u16>, weights: &mut Vec<f32>| {
        let t = (y / step).min(BAR_JOINTS as f32 - 1.0);
        let k = (t.floor() as usize).min(BAR_JOINTS - 1);
        let f = t - k as f32;
        let next = (k + 1).min(BAR_JOINTS - 1);
        joints.extend([k as u16, next as u16, 0, 0]);
        weights.extend([1.0 - f, f, 0.0, 0.0]);
    };
    // (outward normal, u direction): u runs right seen from outside.
    let faces = [
        (Vec3::Z, Vec3::X),
        (Vec3::X, -Vec3::Z),
        (-Vec3::Z, -Vec3::X),
        (-Vec3::X, Vec3::Z),
    ];
    for (n, a) in faces {
        let base = pos.len() as u16;
        for r in 0..=BAR_SEGMENTS {
            let y = l * r as f32 / BAR_SEGMENTS as f32;
            for c in 0..2 {
                let p = n * h + a * h * (2.0 * c as f32 - 1.0) + Vec3::Y * y;
                pos.push(p.to_array());
                nrm.push(n.to_array());
                // B = cross(N, T) w is image-up, -dP/dv = +y.
                let w = n.cross(a).dot(Vec3::Y).signum();
                tan.push([a.x, a.y, a.z, w]);
                uv.push([c as f32, (l - y) / (2.0 * h)]);
                influence(y, &mut joints, &mut weights);
            }
        }
        for r in 0..BAR_SEGMENTS as u16 {
            let at = |r: u16, c: u16| base + r * 2 + c;
            idx.extend([at(r, 0), at(r, 1), at(r + 1, 0)]);
            idx.extend([at(r, 1), at(r + 1, 1), at(r + 1, 0)]);
        }
    }
    // The top cap, seen from above: u along +x, v along +z.
    let base = pos.len() as u16;
    for (x, z) in [(-h, -h), (h, -h), (-h, h), (h, h)] {
        pos.push([x, l, z]);
        nrm.push([0.0, 1.0, 0.0]);
        tan.push([1.0, 0.0, 0.0, 1.0]);
        uv.push([(x + h) / (2.0 * h), (z + h) / (2.0 * h)]);
        influence(l, &mut joints, &mut weights);
    }
    idx.extend([base, base + 2, base + 1, base + 1, base + 2, base + 3]);
    let mut bin = Bin::default();
    let v_pos = bin.view(&floats(pos.as_flattened()), None, Some(ARRAY_BUFFER));
    let v_nrm = bin.view(&floats(nrm.as_flattened()), None, Some(ARRAY_BUFFER));
    let v_tan = bin.view(&floats(tan.as_flattened()), None, Some(ARRAY_BUFFER));
    let v_uv = bin.view(&floats(uv.as_flattened()), None, Some(ARRAY_BUFFER));
    let shorts = |xs: &[u16]| -> Vec<u8> { xs.iter().flat_map(|i| i.to_le_bytes()).collect() };
    let v_joints = bin.view(&shorts(&joints), None, Some(ARRAY_BUFFER));
    let v_weights = bin.view(&floats(&weights), None, Some(ARRAY_BUFFER));
    let v_idx = bin.view(&shorts(&idx), None, Some(ELEMENT_ARRAY_BUFFER));
    let ibm: Vec<f32> = (0..BAR_JOINTS)
        .flat_map(|k| glam::Mat4::from_translation(-Vec3::Y * step * k as f32).to_cols_array())
        .collect();
    let v_ibm = bin.view(&floats(&ibm), None, None);
    let times = [0.0f32, 1.0, 2.0, 3.0, 4.0];
    let v_times = bin.view(&floats(&times), None, None);
    let bend = |deg: f32| quat(Quat::from_rotation_z(deg.to_radians()));
    let swing = |a: f32| -> Vec<f32> {
        [0.0, a, 0.0, -a, 0.0]
            .iter()
            .flat_map(|d| bend(*d))
            .collect()
    };
    let v_rot1 = bin.view(&floats(&swing(35.0)), None, None);
    let v_rot2 = bin.view(&floats(&swing(35.0)), None, None);
    let nv = pos.len();
    let accessors = vec![
        accessor(v_pos, 0, "VEC3", FLOAT, nv, Some(min_max(&pos))),
        accessor(v_nrm, 0, "VEC3", FLOAT, nv, None),
        accessor(v_tan, 0, "VEC4", FLOAT, nv, None),
        accessor(v_uv, 0, "VEC2", FLOAT, nv, None),
        accessor(v_joints, 0, "VEC4", UNSIGNED_SHORT, nv, None),
        accessor(v_weights, 0, "VEC4", FLOAT, nv, None),
        accessor(v_idx, 0, "SCALAR", UNSIGNED_SHORT, idx.len(), None),
        accessor(v_ibm, 0, "MAT4", FLOAT, BAR_JOINTS, None),
        accessor(
            v_times,
            0,
            "SCALAR",
            FLOAT,
            times.len(),
            Some((vec![0.0], vec![4.0])),
        ),
        accessor(v_rot1, 0, "VEC4", FLOAT, times.len(), None),
        accessor(v_rot2, 0, "VEC4", FLOAT, times.len(), None),
    ];
    bin.bytes.resize(bin.bytes.len().next_multiple_of(4), 0);
    let joint_node = |k: usize| {
        let mut f = vec![("name", s(&format!("Joint{k}")))];
        if k > 0 {
            f.push(("translation", nums(&[0.0, step, 0.0])));
        }
        if k + 1 < BAR_JOINTS {
            f.push(("children", J::Arr(vec![u(2 + k)])));
        }
        obj(f)
    };
    let mut nodes = vec![obj(vec![
        ("name", s("Bar")),
        ("mesh", u(0)),
        ("skin", u(0)),
    ])];
    nodes.extend((0..BAR_JOINTS).map(joint_node));
    let sampler = |output: usize| {
        obj(vec![
            ("input", u(8)),
            ("output", u(output)),
            ("interpolation", s("LINEAR")),
        ])
    };
    let channel = |sampler: usize, node: usize| {
        obj(vec![
            ("sampler", u(sampler)),
            (
                "target",
                obj(vec![("node", u(node)), ("path", s("rotation"))]),
            ),
        ])
    };
    let [materials, textures, samplers, images] = stone_material();
    let mut fields = vec![
        asset(),
        ("scene", u(0)),
        (
            "scenes",
            J::Arr(vec![obj(vec![("nodes", J::Arr(vec![u(0), u(1)]))])]),
        ),
        ("nodes", J::Arr(nodes)),
        (
            "skins",
            J::Arr(vec![obj(vec![
                ("inverseBindMatrices", u(7)),
                (
                    "joints",
                    J::Arr((0..BAR_JOINTS).map(|k| u(1 + k)).collect()),
                ),
            ])]),
        ),
        (
            "meshes",
            J::Arr(vec![obj(vec![
                ("name", s("Bar")),
                (
                    "primitives",
                    J::Arr(vec![obj(vec![
                        textured_attributes(vec![("JOINTS_0", u(4)), ("WEIGHTS_0", u(5))]),
                        ("indices", u(6)),
                        ("material", u(0)),
                    ])]),
                ),
            ])]),
        ),
        materials,
        textures,
        samplers,
        images,
        (
            "animations",
            J::Arr(vec![obj(vec![
                ("name", s("Bend")),
                ("samplers", J::Arr(vec![sampler(9), sampler(10)])),
                ("channels", J::Arr(vec![channel(0, 2), channel(1, 3)])),
            ])]),
        ),
    ];
    fields.extend(bin.entries(accessors, "bar.bin"));
    let root = obj(fields);
    (written(&root), bin.bytes)
}

/// Quads per side of the sheet of [`morph`].
const SHEET_CELLS: usize = 16;

/// The morphing sheet (`morph.gltf` + `morph.bin`): a square sheet of
/// side 2 in the xz plane, lifted 0.25 by its node, with normals,
/// tangents and UVs, and two morph targets — a dome of height 0.4
/// (POSITION and the NORMAL change to the dome's normal) and a sideways
/// shear of the far half (POSITION, TANGENT) — whose weights the node
/// animates over 2 s (LINEAR: (0, 0), (1, 0.5), (0, 1), back to (0, 0)
/// at 3 s; the mesh's default weights are (0, 0)). Material `Stone` uses
/// the slab's images.
fn morph() -> (String, Vec<u8>) {
    let side = SHEET_CELLS + 1;
    let (mut pos, mut nrm, mut tan, mut uv) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut d_dome, mut d_dome_n, mut d_shear, mut d_shear_t) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let dome = |x: f32, z: f32| 0.4 * (1.0 - (x * x + z * z).min(1.0));
    for j in 0..side {
        for i in 0..side {
            let (u, v) = (i as f32 / SHEET_CELLS as f32, j as f32 / SHEET_CELLS as f32);
            let (x, z) = (2.0 * u - 1.0, 2.0 * v - 1.0);
            pos.push([x, 0.0, z]);
            nrm.push([0.0, 1.0, 0.0]);
            // T = +x; B = cross(N, T) w is image-up (-z, v runs +z): w = +1.
            tan.push([1.0, 0.0, 0.0, 1.0]);
            uv.push([2.0 * u, 2.0 * v]);
            let h = dome(x, z);
            d_dome.push([0.0, h, 0.0]);
            // The dome's normal: (-dh/dx, 1, -dh/dz), normalised.
            let inside = x * x + z * z < 1.0;
            let g = if inside {
                Vec3::new(0.8 * x, 1.0, 0.8 * z).normalize()
            } else {
                Vec3::Y
            };
            d_dome_n.push((g - Vec3::Y).to_array());
            d_shear.push([0.3 * v * v, 0.0, 0.0]);
            d_shear_t.push([0.0, 0.0, 0.0]);
        }
    }
    let mut idx = Vec::<u16>::new();
    for j in 0..SHEET_CELLS as u16 {
        for i in 0..SHEET_CELLS as u16 {
            let at = |i: u16, j: u16| j * side as u16 + i;
            // Counter-clockwise seen from +y.
            idx.extend([at(i, j), at(i, j + 1), at(i + 1, j)]);
            idx.extend([at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)]);
        }
    }
    let mut bin = Bin::default();
    let mut view3 = |v: &[[f32; 3]]| bin.view(&floats(v.as_flattened()), None, Some(ARRAY_BUFFER));
    let v_pos = view3(&pos);
    let v_nrm = view3(&nrm);
    let v_dome = view3(&d_dome);
    let v_dome_n = view3(&d_dome_n);
    let v_shear = view3(&d_shear);
    let v_shear_t = view3(&d_shear_t);
    let v_tan = bin.view(&floats(tan.as_flattened()), None, Some(ARRAY_BUFFER));
    let v_uv = bin.view(&floats(uv.as_flattened()), None, Some(ARRAY_BUFFER));
    let shorts: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
    let v_idx = bin.view(&shorts, None, Some(ELEMENT_ARRAY_BUFFER));
    let times = [0.0f32, 1.0, 2.0, 3.0];
    let v_times = bin.view(&floats(&times), None, None);
    let v_weights = bin.view(
        &floats(&[0.0, 0.0, 1.0, 0.5, 0.0, 1.0, 0.0, 0.0]),
        None,
        None,
    );
    let nv = pos.len();
    let accessors = vec![
        accessor(v_pos, 0, "VEC3", FLOAT, nv, Some(min_max(&pos))),
        accessor(v_nrm, 0, "VEC3", FLOAT, nv, None),
        accessor(v_tan, 0, "VEC4", FLOAT, nv, None),
        accessor(v_uv, 0, "VEC2", FLOAT, nv, None),
        accessor(v_idx, 0, "SCALAR", UNSIGNED_SHORT, idx.len(), None),
        accessor(v_dome, 0, "VEC3", FLOAT, nv, Some(min_max(&d_dome))),
        accessor(v_dome_n, 0, "VEC3", FLOAT, nv, None),
        accessor(v_shear, 0, "VEC3", FLOAT, nv, Some(min_max(&d_shear))),
        accessor(v_shear_t, 0, "VEC3", FLOAT, nv, None),
        accessor(
            v_times,
            0,
            "SCALAR",
            FLOAT,
            times.len(),
            Some((vec![0.0], vec![3.0])),
        ),
        accessor(v_weights, 0, "SCALAR", FLOAT, 8, None),
    ];
    bin.bytes.resize(bin.bytes.len().next_multiple_of(4), 0);
    let [materials, textures, samplers, images] = stone_material();
    let mut fields = vec![
        asset(),
        ("scene", u(0)),
        (
            "scenes",
            J::Arr(vec![obj(vec![("nodes", J::Arr(vec![u(0)]))])]),
        ),
        (
            "nodes",
            J::Arr(vec![obj(vec![
                ("name", s("Sheet")),
                ("mesh", u(0)),
                ("translation", nums(&[0.0, 0.25, 0.0])),
            ])]),
        ),
        (
            "meshes",
            J::Arr(vec![obj(vec![
                ("name", s("Sheet")),
                (
                    "primitives",
                    J::Arr(vec![obj(vec![
                        textured_attributes(Vec::new()),
                        ("indices", u(4)),
                        ("material", u(0)),
                        (
                            "targets",
                            J::Arr(vec![
                                obj(vec![("POSITION", u(5)), ("NORMAL", u(6))]),
                                obj(vec![("POSITION", u(7)), ("TANGENT", u(8))]),
                            ]),
                        ),
                    ])]),
                ),
                ("weights", nums(&[0.0, 0.0])),
            ])]),
        ),
        materials,
        textures,
        samplers,
        images,
        (
            "animations",
            J::Arr(vec![obj(vec![
                ("name", s("Swell")),
                (
                    "samplers",
                    J::Arr(vec![obj(vec![
                        ("input", u(9)),
                        ("output", u(10)),
                        ("interpolation", s("LINEAR")),
                    ])]),
                ),
                (
                    "channels",
                    J::Arr(vec![obj(vec![
                        ("sampler", u(0)),
                        ("target", obj(vec![("node", u(0)), ("path", s("weights"))])),
                    ])]),
                ),
            ])]),
        ),
    ];
    fields.extend(bin.entries(accessors, "morph.bin"));
    let root = obj(fields);
    (written(&root), bin.bytes)
}

/// A GLB file: header, JSON chunk (padded with spaces), BIN chunk.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    j.resize(j.len().next_multiple_of(4), b' ');
    let mut b = bin.to_vec();
    b.resize(b.len().next_multiple_of(4), 0);
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(b);
    out
}

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "data/gltf".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let (albedo, normal) = images()?;
    let (text, bin) = scene(false, &albedo, &normal);
    let (glb_text, glb_bin) = scene(true, &albedo, &normal);
    let (bar_text, bar_bin) = bar();
    let (morph_text, morph_bin) = morph();
    let files: [(&str, Vec<u8>); 9] = [
        ("slab.gltf", text.into_bytes()),
        ("slab.bin", bin),
        ("slab.glb", glb(&glb_text, &glb_bin)),
        ("slab_albedo.png", albedo),
        ("slab_normal.png", normal),
        ("bar.gltf", bar_text.into_bytes()),
        ("bar.bin", bar_bin),
        ("morph.gltf", morph_text.into_bytes()),
        ("morph.bin", morph_bin),
    ];
    for (name, bytes) in &files {
        std::fs::write(dir.join(name), bytes)?;
    }
    println!(
        "wrote {} into {}",
        files.map(|f| f.0).join(", "),
        dir.display()
    );
    Ok(())
}
