//! The glTF container: the JSON document (a `.gltf` file, or a `.glb`
//! file's JSON chunk), its buffers (external files, `data:` URIs, the GLB
//! BIN chunk), the URIs buffers and images name, and the glTF schema's own
//! checks. Owns [`Doc`], the document being turned into cobble content,
//! and the functions that make its errors and notes.
//!
//! Invariants: the `gltf` crate only parses and validates the JSON; it
//! opens no file. Every file is read through [`crate::file`] with the
//! [`MAX_GLTF_BYTES`] budget for the glTF and all it refers to, and only
//! relative paths and base64 `data:` URIs are read. After
//! [`Doc::read_buffers`], `buffers[k]` holds exactly buffer `k`'s
//! `byteLength` bytes. Every error is a [`SceneError::Gltf`] (a
//! [`SceneError::Unsupported`] for a glTF version, required extension or
//! URI cobble does not read) naming the file and the JSON path of the
//! item (or the part of the file) at fault.

use std::collections::HashMap;
use std::fmt::Display;
use std::path::{Path, PathBuf};

use ::gltf::json;
use json::validation::{Checked, Validate};

use crate::error::SceneError;
use crate::images::Rgba8Image;
use crate::limits::MAX_GLTF_BYTES;
use crate::material::Material;
use crate::mesh::Mesh;

pub(super) struct Doc<'a> {
    pub(super) path: &'a Path,
    pub(super) dir: PathBuf,
    pub(super) root: json::Root,
    /// The GLB BIN chunk.
    pub(super) bin: Option<Vec<u8>>,
    pub(super) buffers: Vec<Vec<u8>>,
    /// Bytes read so far (the glTF itself, buffers, images).
    pub(super) read: u64,
    pub(super) tiling: f32,
    pub(super) notes: Vec<String>,
    /// Per (mesh, primitive): the mesh and glTF material, or `None` when
    /// the primitive is skipped.
    pub(super) primitives: HashMap<(usize, usize), Option<Primitive>>,
    pub(super) images: HashMap<usize, (Rgba8Image, String)>,
    /// glTF material (None: the default) → index into `materials`.
    /// Built materials by (glTF material, textured).
    pub(super) material_index: HashMap<(Option<usize>, bool), usize>,
    /// The UV mapping of each glTF material read so far (`uvmap`).
    pub(super) uv_mappings: HashMap<usize, UvMapping>,
    /// The colour maps' own mappings of each glTF material read so far.
    pub(super) uv_maps: HashMap<usize, crate::material::UvMaps>,
    /// Materials built without textures for primitives without
    /// TEXCOORD_0: (index among the built, the glTF material's name, the
    /// first primitive's item).
    pub(super) untextured: Vec<(usize, String, String)>,
    pub(super) materials: Vec<Material>,
}

/// A primitive's mesh, its glTF material (None: the default) and whether
/// it has texture coordinates (without, its material is drawn without
/// textures: docs/gltf.md).
pub(super) type Primitive = (std::sync::Arc<Mesh>, Option<usize>, bool);

/// The UVs a material's textures read.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) struct UvMapping {
    /// The TEXCOORD_n set.
    pub set: u32,
    /// `uv' = [a b; c d] uv + (e, f)` as `[a, b, c, d, e, f]`; `None` for
    /// the identity.
    pub affine: Option<[f32; 6]>,
}

/// A GLB file's JSON and BIN chunks.
pub(super) type Chunks<'b> = (&'b [u8], Option<&'b [u8]>);

impl<'a> Doc<'a> {
    pub(super) fn err(&self, item: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Gltf {
            path: self.path.to_path_buf(),
            item: item.into(),
            message: message.into(),
        }
    }

    /// An error for a feature of `item` that cobble does not read.
    pub(super) fn unsupported(
        &self,
        item: impl Into<String>,
        message: impl Into<String>,
    ) -> SceneError {
        SceneError::Unsupported {
            path: self.path.to_path_buf(),
            item: item.into(),
            message: message.into(),
        }
    }

    pub(super) fn note(&mut self, item: &str, message: impl Display) {
        self.notes
            .push(format!("{}: {item}: {message}", self.path.display()));
    }

    /// A fitting rule's verdict on the value at JSON path `item`: an
    /// error, or the value to use, with a note when it is not the value
    /// the file gives. `how` adds to either message (the value in the
    /// file's units).
    pub(super) fn fit<T>(
        &mut self,
        item: &str,
        verdict: crate::validate::Fit<T>,
        how: impl Fn(String) -> String,
    ) -> Result<T, SceneError> {
        let (v, adjust) = verdict.map_err(|m| self.err(item, how(m)))?;
        if let Some(a) = adjust {
            self.note(item, how(a.note()));
        }
        Ok(v)
    }

    pub(super) fn open(path: &'a Path, tiling: f32) -> Result<Self, SceneError> {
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
            uv_mappings: HashMap::new(),
            uv_maps: HashMap::new(),
            untextured: Vec::new(),
            materials: Vec::new(),
        })
    }
}

impl Doc<'_> {
    /// The glTF schema's rules (references in range, enumerations, required
    /// extensions known), the first broken one as the error.
    pub(super) fn validate(&self) -> Result<(), SceneError> {
        if !self.root.asset.version.starts_with("2.") {
            return Err(self.unsupported(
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
        // Extensions cobble reads itself (from the JSON, `uvmap`) are not
        // the crate's to refuse when a file requires them.
        let mut root = self.root.clone();
        root.extensions_required
            .retain(|e| !READ_HERE.contains(&e.as_str()));
        root.validate(&root, json::Path::new, &mut |path, error| {
            if first.is_none() {
                first = Some((path().to_string(), error));
            }
        });
        use json::validation::Error as E;
        match first {
            None => Ok(()),
            Some((path, E::Unsupported)) => Err(self.unsupported(
                path,
                "a required extension cobble does not support (only KHR_lights_punctual, \
                 KHR_materials_emissive_strength and KHR_texture_transform are)",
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
    pub(super) fn uri_bytes(
        &mut self,
        item: &str,
        uri: &str,
    ) -> Result<(Vec<u8>, String), SceneError> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((meta, data)) = rest.split_once(',') else {
                return Err(self.err(item, "a data URI without `,`"));
            };
            if !meta.ends_with(";base64") {
                return Err(self.unsupported(item, "only base64 data URIs are read"));
            }
            let bytes = base64(data).map_err(|m| self.err(item, m))?;
            return Ok((bytes, format!("{} {item}", self.path.display())));
        }
        if let Some(s) = scheme(uri) {
            return Err(self.unsupported(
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

    pub(super) fn read_buffers(&mut self) -> Result<(), SceneError> {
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

    pub(super) fn note_extensions(&mut self) {
        let ignored: Vec<String> = self
            .root
            .extensions_used
            .iter()
            .filter(|e| {
                ![
                    "KHR_lights_punctual",
                    "KHR_materials_emissive_strength",
                    "KHR_texture_transform",
                ]
                .contains(&e.as_str())
            })
            .cloned()
            .collect();
        if !ignored.is_empty() {
            let list = ignored.join(", ");
            self.note("extensionsUsed", format!("ignored: {list}"));
        }
    }
}

/// Extensions cobble reads from the JSON itself (not through the `gltf`
/// crate's typed extensions).
const READ_HERE: &[&str] = &["KHR_texture_transform"];

pub(super) fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// The JSON and BIN chunks of a GLB file, or (part, message).
pub(super) fn glb(bytes: &[u8]) -> Result<Chunks<'_>, (String, String)> {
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
pub(super) fn base64(text: &str) -> Result<Vec<u8>, String> {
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
pub(super) fn percent_decode(uri: &str) -> Result<String, String> {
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
pub(super) fn scheme(uri: &str) -> Option<&str> {
    let (s, _) = uri.split_once(':')?;
    let ok = s.len() > 1
        && s.starts_with(|c: char| c.is_ascii_alphabetic())
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c));
    ok.then_some(s)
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
