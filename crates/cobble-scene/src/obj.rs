//! OBJ meshes (geometry through `tobj`) and their MTL materials (read
//! here). All models of a file merge into one mesh. The material is the
//! one `usemtl` names at the file's first face, looked up in its `mtllib`
//! libraries in order: `map_Kd` → albedo, `norm` → normal map, `disp` (or
//! `bump`/`map_bump`, with `-bm s` as the depth scale in UV units) →
//! height (the scene loader turns a `bump` image that looks like a normal
//! map into the normal map: docs/material.md). Map paths resolve against
//! the MTL file's directory. OBJ texture
//! coordinates are bottom-up; they are flipped to cobble's top-down `v`.
//!
//! Invariants: OBJ and MTL files are read only when they are regular files
//! and must be UTF-8 text without NUL bytes; every error names the file
//! and, for a statement at fault, its 1-based line. Every vertex position
//! and texture coordinate is finite and within ±[`MAX_COORD`](crate::limits::MAX_COORD). A material
//! library that cannot be used does not fail the mesh: it is reported in
//! [`LoadedObj::material`], for the scene to raise when it needs the
//! material.

use std::io::{self, BufRead, Read};
use std::path::{Path, PathBuf};

use crate::error::SceneError;
use crate::limits::MAX_COORD;
use crate::mesh::{Mesh, Vertex};

/// A map statement of an MTL material.
#[derive(Clone, Debug)]
pub(crate) struct MtlMap {
    /// The image, resolved against the MTL file's directory.
    pub file: PathBuf,
    /// 1-based line of the statement.
    pub line: usize,
    /// The statement's keyword (`disp`, `map_Kd`, ...).
    pub keyword: String,
}

/// The maps of one MTL material.
#[derive(Clone, Debug)]
pub(crate) struct MtlMaterial {
    pub name: String,
    /// The MTL file that defines it.
    pub library: PathBuf,
    pub albedo: Option<MtlMap>,
    pub normal: Option<MtlMap>,
    pub height: Option<MtlMap>,
    /// `-bm` of the height map statement, with that statement's line.
    pub depth_scale: Option<(f32, usize)>,
    /// `Ke` (emitted radiance, linear RGB), with its line.
    pub emissive: Option<([f32; 3], usize)>,
}

pub(crate) struct LoadedObj {
    pub mesh: Mesh,
    /// The first object without texture coordinates (its UVs are then
    /// zero): a parallax material cannot draw it.
    pub untextured: Option<String>,
    /// The first face's MTL material: `Ok(None)` when the OBJ names none,
    /// an error (naming the OBJ line, the MTL and its line) when the one it
    /// names cannot be found or read.
    pub material: Result<Option<MtlMaterial>, SceneError>,
}

/// The text of a regular file, refused when binary (NUL bytes or not UTF-8).
pub(crate) fn read_text(path: &Path) -> Result<String, SceneError> {
    let bytes = crate::file::read_regular(path).map_err(|error| SceneError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let bad_at = match std::str::from_utf8(&bytes) {
        Ok(s) => s.find('\0'),
        Err(e) => Some(e.valid_up_to()),
    };
    if let Some(at) = bad_at {
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        return Err(SceneError::Syntax {
            path: path.to_path_buf(),
            line,
            message: "not a text file (binary data)".into(),
        });
    }
    // Checked above: valid UTF-8.
    String::from_utf8(bytes).map_err(|_| SceneError::Syntax {
        path: path.to_path_buf(),
        line: 1,
        message: "not UTF-8 text".into(),
    })
}

/// Splits an MTL map statement's options from its file name; returns
/// (file, `-bm` value) or what is wrong with it.
fn map_spec(s: &str) -> Result<(String, Option<f32>), String> {
    let words: Vec<&str> = s.split_whitespace().collect();
    let mut bm = None;
    let mut i = 0;
    while i < words.len() && words[i].starts_with('-') {
        let opt = words[i];
        // (fewest, most) values, and whether they are numbers.
        let (min, max, numeric) = match opt {
            "-bm" | "-boost" => (1, 1, true),
            "-mm" => (2, 2, true),
            "-o" | "-s" | "-t" => (1, 3, true),
            "-blendu" | "-blendv" | "-cc" | "-clamp" | "-texres" | "-imfchan" | "-type" => {
                (1, 1, false)
            }
            _ => return Err(format!("unknown option `{opt}`")),
        };
        let mut values = Vec::new();
        while values.len() < max {
            let Some(w) = words.get(i + 1 + values.len()) else {
                break;
            };
            if numeric {
                match w.parse::<f32>() {
                    Ok(v) if v.is_finite() => values.push(v),
                    _ if values.len() >= min => break,
                    _ => return Err(format!("option `{opt}` needs a number, got `{w}`")),
                }
            } else {
                values.push(0.0);
            }
        }
        if values.len() < min {
            return Err(format!(
                "option `{opt}` needs {min} value{}",
                if min == 1 { "" } else { "s" }
            ));
        }
        if opt == "-bm" {
            bm = values.first().copied();
        }
        i += 1 + values.len();
    }
    let file = words[i..].join(" ");
    if file.is_empty() {
        return Err("no file name".into());
    }
    Ok((file, bm))
}

/// The materials of an MTL file.
/// The colour of an MTL `Ke` statement: three numbers (or one, grey),
/// finite and not negative.
fn emission(rest: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = rest
        .split_whitespace()
        .map(|w| {
            w.parse::<f32>()
                .map_err(|_| format!("`{w}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let c = match v.as_slice() {
        [g] => [*g; 3],
        [r, g, b] => [*r, *g, *b],
        _ => return Err(format!("{} numbers; one or three expected", v.len())),
    };
    if c.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(format!("{c:?}: every component must be finite and ≥ 0"));
    }
    Ok(c)
}

fn read_mtl(path: &Path) -> Result<Vec<MtlMaterial>, SceneError> {
    let text = read_text(path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let at = |line: usize, message: String| SceneError::Syntax {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut out: Vec<MtlMaterial> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let raw = raw.trim();
        let (key, rest) = raw.split_once(char::is_whitespace).unwrap_or((raw, ""));
        let rest = rest.trim();
        if key.is_empty() || key.starts_with('#') {
            continue;
        }
        if key == "newmtl" {
            if rest.is_empty() {
                return Err(at(line, "`newmtl` without a name".into()));
            }
            out.push(MtlMaterial {
                name: rest.to_string(),
                library: path.to_path_buf(),
                albedo: None,
                normal: None,
                height: None,
                depth_scale: None,
                emissive: None,
            });
            continue;
        }
        let lower = key.to_ascii_lowercase();
        if lower == "ke" {
            let Some(m) = out.last_mut() else {
                return Err(at(line, format!("`{key}` before any `newmtl`")));
            };
            m.emissive = Some((
                emission(rest).map_err(|e| at(line, format!("`{key}`: {e}")))?,
                line,
            ));
            continue;
        }
        let slot = match lower.as_str() {
            "map_kd" | "norm" | "disp" | "bump" | "map_bump" => lower.as_str(),
            _ => continue,
        };
        let Some(m) = out.last_mut() else {
            return Err(at(line, format!("`{key}` before any `newmtl`")));
        };
        let (file, bm) = map_spec(rest).map_err(|e| at(line, format!("`{key}`: {e}")))?;
        let map = Some(MtlMap {
            file: dir.join(file),
            line,
            keyword: key.to_string(),
        });
        match slot {
            "map_kd" => m.albedo = map,
            "norm" => m.normal = map,
            // `disp` wins over `bump`, whichever comes first.
            "disp" => {
                m.height = map;
                m.depth_scale = bm.map(|b| (b, line));
            }
            _ => {
                if !matches!(&m.height, Some(h) if h.keyword.eq_ignore_ascii_case("disp")) {
                    m.height = map;
                    m.depth_scale = bm.map(|b| (b, line));
                }
            }
        }
    }
    Ok(out)
}

/// What the OBJ text itself says beyond its geometry: the `mtllib`
/// libraries and the `usemtl` at the first face (with their lines).
struct Scan {
    libraries: Vec<(String, usize)>,
    first_material: Option<(String, usize)>,
}

/// Scans the OBJ text: material statements, the range of every
/// coordinate that parses as a number and every face index that parses as
/// an integer (tobj reports what does not parse, with its line).
fn scan(path: &Path, text: &str) -> Result<Scan, SceneError> {
    let at = |line: usize, message: String| SceneError::Syntax {
        path: path.to_path_buf(),
        line,
        message,
    };
    let statements = || {
        text.lines().enumerate().map(|(k, raw)| {
            let raw = raw.trim();
            let (key, rest) = raw.split_once(char::is_whitespace).unwrap_or((raw, ""));
            (k + 1, key, rest.trim())
        })
    };
    // Positive indices may refer to elements defined later in the file.
    let mut total = [0usize; 3];
    for (_, key, _) in statements() {
        match key {
            "v" => total[0] += 1,
            "vt" => total[1] += 1,
            "vn" => total[2] += 1,
            _ => {}
        }
    }
    let mut seen = [0usize; 3];
    let mut libraries = Vec::new();
    let mut current: Option<(String, usize)> = None;
    let mut first_material = None;
    let mut seen_face = false;
    for (line, key, rest) in statements() {
        match key {
            "mtllib" if !rest.is_empty() => libraries.push((rest.to_string(), line)),
            "usemtl" if !rest.is_empty() => current = Some((rest.to_string(), line)),
            "f" | "l" => {
                if key == "f" && !seen_face {
                    seen_face = true;
                    first_material = current.clone();
                }
                let corners: Vec<&str> = rest.split_whitespace().collect();
                let fewest = if key == "f" { 3 } else { 2 };
                if corners.len() < fewest {
                    return Err(at(
                        line,
                        format!(
                            "`{key}` needs at least {fewest} vertices, got {}",
                            corners.len()
                        ),
                    ));
                }
                for c in corners {
                    for (slot, part) in c.split('/').take(3).enumerate() {
                        let Ok(i) = part.parse::<i64>() else { continue };
                        let ok = match i {
                            0 => false,
                            i if i > 0 => i as u64 <= total[slot] as u64,
                            i => i.unsigned_abs() <= seen[slot] as u64,
                        };
                        if !ok {
                            let what = ["vertex", "texture coordinate", "normal"][slot];
                            return Err(at(
                                line,
                                format!(
                                    "`{key}`: {what} index {i} is out of range ({} defined)",
                                    if i > 0 { total[slot] } else { seen[slot] }
                                ),
                            ));
                        }
                    }
                }
            }
            "v" | "vt" | "vn" => {
                seen[["v", "vt", "vn"]
                    .iter()
                    .position(|k| *k == key)
                    .unwrap_or(0)] += 1;
                for w in rest.split_whitespace() {
                    let Ok(x) = w.parse::<f32>() else { continue };
                    if !x.is_finite() || x.abs() > MAX_COORD {
                        return Err(at(
                            line,
                            format!(
                                "`{key}`: coordinate {w} is not finite or outside ±{MAX_COORD:e}"
                            ),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(Scan {
        libraries,
        first_material,
    })
}

/// Counts the lines `tobj` has read, so its errors get a line number.
struct LineCounter<R> {
    inner: R,
    lines: usize,
    at_end: bool,
}

impl<R: BufRead> Read for LineCounter<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.inner.read(buf)
    }
}

impl<R: BufRead> BufRead for LineCounter<R> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        self.inner.fill_buf()
    }
    fn consume(&mut self, amt: usize) {
        self.inner.consume(amt)
    }
    fn read_line(&mut self, buf: &mut String) -> io::Result<usize> {
        let n = self.inner.read_line(buf)?;
        if n == 0 {
            self.at_end = true;
        } else {
            self.lines += 1;
        }
        Ok(n)
    }
}

/// The material `scan` found, looked up in the libraries.
fn find_material(obj: &Path, scan: &Scan) -> Result<Option<MtlMaterial>, SceneError> {
    let Some((name, use_line)) = &scan.first_material else {
        return Ok(None);
    };
    let dir = obj.parent().unwrap_or(Path::new(""));
    let mut searched = Vec::new();
    for (lib, line) in &scan.libraries {
        let p = dir.join(lib);
        let mats = read_mtl(&p).map_err(|e| SceneError::Syntax {
            path: obj.to_path_buf(),
            line: *line,
            message: format!("`mtllib {lib}`: {e}"),
        })?;
        if let Some(m) = mats.into_iter().find(|m| &m.name == name) {
            return Ok(Some(m));
        }
        searched.push(p.display().to_string());
    }
    Err(SceneError::Syntax {
        path: obj.to_path_buf(),
        line: *use_line,
        message: if searched.is_empty() {
            format!("`usemtl {name}`: the file has no `mtllib` material library")
        } else {
            format!(
                "`usemtl {name}`: no material `{name}` in {}",
                searched.join(", ")
            )
        },
    })
}

pub(crate) fn load(path: &Path, tiling: f32) -> Result<LoadedObj, SceneError> {
    let err = |m: String| SceneError::Mesh {
        path: path.to_path_buf(),
        message: m,
    };
    let text = read_text(path)?;
    let scan = scan(path, &text)?;
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let mut reader = LineCounter {
        inner: io::Cursor::new(text.as_bytes()),
        lines: 0,
        at_end: false,
    };
    // Material libraries are read by `find_material`, with line numbers.
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Ok((Vec::new(), Default::default()))).map_err(
            |e| {
                if reader.at_end {
                    err(format!("OBJ: {e} (at the end of the file)"))
                } else {
                    SceneError::Syntax {
                        path: path.to_path_buf(),
                        line: reader.lines.max(1),
                        message: format!("OBJ: {e}"),
                    }
                }
            },
        )?;
    if models.is_empty() {
        return Err(err("no geometry".into()));
    }
    let mut mesh = Mesh::default();
    let mut untextured = None;
    for m in &models {
        if append_model(&mut mesh, m, tiling).map_err(err)? == Uvs::Missing {
            untextured.get_or_insert_with(|| m.name.clone());
        }
    }
    if mesh.indices.is_empty() {
        return Err(err("no triangles".into()));
    }
    for v in &mut mesh.vertices {
        v.normal = crate::mesh::unit_normal(v.normal);
    }
    mesh.generate_tangents();
    let material = find_material(path, &scan);
    Ok(LoadedObj {
        mesh,
        untextured,
        material,
    })
}

/// Whether a model has texture coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Uvs {
    Given,
    /// None in the file: zero.
    Missing,
}

/// The message for an OBJ object without texture coordinates drawn with
/// a parallax material.
pub(crate) fn no_uvs_message(object: &str) -> String {
    format!("object `{object}` has no texture coordinates (vt); a parallax material needs a tangent frame")
}

/// Model `m`'s vertices (UVs × `tiling`, `v` flipped to top-down; zero
/// where the model has none) and triangles appended to `mesh`, smooth
/// normals where it has none; the error is the OBJ's mesh error message.
fn append_model(mesh: &mut Mesh, m: &tobj::Model, tiling: f32) -> Result<Uvs, String> {
    let g = &m.mesh;
    let n = g.positions.len() / 3;
    if n == 0 {
        return Ok(Uvs::Given);
    }
    let uvs = if g.texcoords.len() / 2 == n {
        Uvs::Given
    } else {
        Uvs::Missing
    };
    let zeros = vec![0.0f32; 2 * n];
    let texcoords = if uvs == Uvs::Given {
        &g.texcoords
    } else {
        &zeros
    };
    if g.positions
        .iter()
        .chain(texcoords.iter())
        .chain(g.normals.iter())
        .any(|x| !x.is_finite())
    {
        return Err(format!("object `{}` has non-finite coordinates", m.name));
    }
    let base = mesh.vertices.len() as u32;
    let has_normals = g.normals.len() / 3 == n;
    for k in 0..n {
        let uv = [
            texcoords[2 * k] * tiling,
            (1.0 - texcoords[2 * k + 1]) * tiling,
        ];
        if uv.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORD) {
            return Err(format!(
                "texture coordinate ({}, {}) times tiling {tiling} is outside ±{MAX_COORD:e}",
                texcoords[2 * k],
                texcoords[2 * k + 1]
            ));
        }
        mesh.vertices.push(Vertex {
            position: [
                g.positions[3 * k],
                g.positions[3 * k + 1],
                g.positions[3 * k + 2],
            ],
            normal: if has_normals {
                [g.normals[3 * k], g.normals[3 * k + 1], g.normals[3 * k + 2]]
            } else {
                [0.0; 3]
            },
            tangent: [0.0; 4],
            uv,
        });
    }
    if g.indices.iter().any(|&i| i as usize >= n) {
        return Err(format!("object `{}` has an index out of range", m.name));
    }
    mesh.indices.extend(g.indices.iter().map(|i| i + base));
    if !has_normals {
        smooth_normals(mesh, base as usize);
    }
    Ok(uvs)
}

/// Area-weighted vertex normals for vertices from `first` on.
fn smooth_normals(mesh: &mut Mesh, first: usize) {
    let tris: Vec<[usize; 3]> = mesh
        .indices
        .chunks(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .filter(|t| t[0] >= first)
        .collect();
    for t in tris {
        let p = t.map(|i| mesh.vertices[i].position);
        let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
        let c = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        for i in t {
            let n = &mut mesh.vertices[i].normal;
            n[0] += c[0];
            n[1] += c[1];
            n[2] += c[2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::map_spec;

    #[test]
    fn map_options_are_split_from_the_file() {
        assert_eq!(
            map_spec("-bm 0.04 stones.png"),
            Ok(("stones.png".into(), Some(0.04)))
        );
        assert_eq!(map_spec("albedo.png"), Ok(("albedo.png".into(), None)));
        assert_eq!(
            map_spec("-o 1 1 1 -bm 2 a b.png"),
            Ok(("a b.png".into(), Some(2.0)))
        );
        assert_eq!(map_spec("-s 2 -clamp on x.png"), Ok(("x.png".into(), None)));
    }

    #[test]
    fn map_options_without_values_are_errors() {
        for (s, want) in [
            ("-bm", "option `-bm` needs 1 value"),
            (
                "-bm stones.png",
                "option `-bm` needs a number, got `stones.png`",
            ),
            ("-bm 0.03", "no file name"),
            ("-mm 1", "option `-mm` needs 2 values"),
            ("-clamp", "option `-clamp` needs 1 value"),
            ("-zz 1 x.png", "unknown option `-zz`"),
            ("", "no file name"),
        ] {
            assert_eq!(map_spec(s), Err(want.to_string()), "{s}");
        }
    }
}
