//! Images as cobble uses them: single-channel height maps (8 or 16 bit,
//! precision kept) and RGBA8 colour/normal maps. Decoding validates size
//! and content and names the file on failure. EXR files are read through
//! one reader, [`exr_channels`] (height maps here, AOVs in `aov`), which
//! bounds the decoded size before allocating. MTL `bump` images are told
//! apart as height or normal maps by their statistics
//! ([`looks_like_normal_map`]).
//!
//! Invariant: no decode allocates for a size its file cannot hold: PNG and
//! JPEG headers are checked against [`IMAGE_MAX_SIDE`] and the file's
//! length ([`IMAGE_MAX_PIXELS_PER_BYTE`]) before decoding, EXR headers
//! against the `EXR_MAX_*` limits.

use std::path::Path;

use crate::error::SceneError;
use crate::texfile::{TexFile, TexFormat};

/// Height samples, row-major, row 0 at v = 0 (the top of the image file).
#[derive(Clone, Debug, PartialEq)]
pub enum HeightData {
    U8(Vec<u8>),
    U16(Vec<u16>),
}

/// A single-channel height (or depth) map.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    pub width: u32,
    pub height: u32,
    pub data: HeightData,
}

impl HeightMap {
    /// Sample (i, j) normalised to [0, 1].
    pub fn get(&self, i: u32, j: u32) -> f32 {
        let k = (j * self.width + i) as usize;
        match &self.data {
            HeightData::U8(d) => d[k] as f32 / 255.0,
            HeightData::U16(d) => d[k] as f32 / 65535.0,
        }
    }

    /// Raw little-endian bytes for upload.
    pub fn bytes(&self) -> Vec<u8> {
        match &self.data {
            HeightData::U8(d) => d.clone(),
            HeightData::U16(d) => d.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }

    /// A 1×1 map at the reference plane (white = top): a material
    /// without relief. With `depth_scale` 0 it is a bump/normal-mapped
    /// surface; at any depth scale the ray hits at depth 0, so the UVs do
    /// not shift (a constant mid-grey would shift them with the view).
    pub fn flat() -> Self {
        HeightMap {
            width: 1,
            height: 1,
            data: HeightData::U8(vec![255]),
        }
    }

    /// Decodes an image file's bytes. Colour images use the red channel
    /// (said in `note`); 16-bit sources keep 16 bits; float (EXR) sources
    /// are checked for NaN/Inf and quantised to 16 bits after clamping to
    /// [0, 1].
    pub fn decode(path: &Path, bytes: &[u8]) -> Result<(Self, Option<String>), SceneError> {
        let err = |m: String| SceneError::Image {
            path: path.to_path_buf(),
            message: m,
        };
        if bytes.starts_with(EXR_MAGIC) {
            return decode_exr(bytes).map_err(err);
        }
        let img = decode_image(bytes).map_err(err)?;
        Self::from_image(&img).map_err(err)
    }

    /// A decoded (non-zero-sized or not) image as heights: see [`decode`](Self::decode).
    fn from_image(img: &image::DynamicImage) -> Result<(Self, Option<String>), String> {
        let (w, h) = (img.width(), img.height());
        if w == 0 || h == 0 {
            return Err("image has zero size".into());
        }
        use image::DynamicImage as D;
        let channels = img.color().channel_count();
        let note = (channels > 2).then(|| {
            format!("{channels}-channel image used as a height map: the red channel is used")
        });
        let data = match img {
            D::ImageLuma8(_) | D::ImageLumaA8(_) => HeightData::U8(img.to_luma8().into_raw()),
            D::ImageRgb8(_) | D::ImageRgba8(_) => {
                HeightData::U8(img.to_rgba8().pixels().map(|p| p.0[0]).collect())
            }
            D::ImageLuma16(_) | D::ImageLumaA16(_) => HeightData::U16(img.to_luma16().into_raw()),
            D::ImageRgb16(_) | D::ImageRgba16(_) => {
                HeightData::U16(img.to_rgba16().pixels().map(|p| p.0[0]).collect())
            }
            _ => {
                let f = img.to_rgba32f();
                let mut out = Vec::with_capacity((w * h) as usize);
                for (k, p) in f.pixels().enumerate() {
                    let v = p.0[0];
                    if !v.is_finite() {
                        return Err(format!(
                            "height is not finite ({v}) at pixel ({}, {})",
                            k as u32 % w,
                            k as u32 / w
                        ));
                    }
                    out.push((v.clamp(0.0, 1.0) * 65535.0).round() as u16);
                }
                HeightData::U16(out)
            }
        };
        Ok((
            HeightMap {
                width: w,
                height: h,
                data,
            },
            note,
        ))
    }
}

const EXR_MAGIC: &[u8] = &[0x76, 0x2f, 0x31, 0x01];

impl HeightMap {
    /// The height of a DDS or KTX2 texture's level 0: R8 and R16 as they
    /// are, BC4 decoded as the format specifies (to 16 bits).
    pub fn from_texfile(t: &TexFile) -> Result<Self, String> {
        let level = &t.levels[0];
        let data = match t.format {
            TexFormat::R8 => HeightData::U8(level.clone()),
            TexFormat::R16 => HeightData::U16(
                level
                    .chunks_exact(2)
                    .map(|b| u16::from_le_bytes([b[0], b[1]]))
                    .collect(),
            ),
            TexFormat::Bc4 => HeightData::U16(
                crate::bc::bc4_decode(level, t.width, t.height, 8, 0)
                    .values
                    .iter()
                    .map(|v| (v * 65535.0).round() as u16)
                    .collect(),
            ),
            other => {
                return Err(format!(
                    "{} holds {}: a height map needs one channel (BC4, R8 or R16)",
                    t.container,
                    other.name()
                ))
            }
        };
        Ok(HeightMap {
            width: t.width,
            height: t.height,
            data,
        })
    }
}

impl Rgba8Image {
    /// The colour or normal map of a DDS or KTX2 texture's level 0: RGBA8
    /// as it is; for a normal map (`normal`) also BC5, decoded as the
    /// format specifies with Z rebuilt from X and Y, alpha 1. (An albedo in
    /// colour blocks is not decoded: the loader keeps its blocks.)
    pub fn from_texfile(t: &TexFile, normal: bool) -> Result<Self, String> {
        let level = &t.levels[0];
        let data = match t.format {
            TexFormat::Rgba8 { .. } => level.clone(),
            TexFormat::Bc5 if normal => {
                let x = crate::bc::bc4_decode(level, t.width, t.height, 16, 0);
                let y = crate::bc::bc4_decode(level, t.width, t.height, 16, 8);
                let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                x.values
                    .iter()
                    .zip(&y.values)
                    .flat_map(|(&u, &v)| {
                        let (nx, ny) = (2.0 * u - 1.0, 2.0 * v - 1.0);
                        let nz = (1.0 - nx * nx - ny * ny).max(0.0).sqrt();
                        [byte(u), byte(v), byte(nz * 0.5 + 0.5), 255]
                    })
                    .collect()
            }
            other => {
                return Err(format!(
                    "{} holds {}: {}",
                    t.container,
                    other.name(),
                    if normal {
                        "a normal map is read from BC5 or R8G8B8A8"
                    } else {
                        "an albedo is read from BC1, BC2, BC3, BC7 or R8G8B8A8"
                    }
                ))
            }
        };
        Ok(Rgba8Image {
            width: t.width,
            height: t.height,
            data,
        })
    }
}

/// What an MTL `bump` map turned out to be.
#[derive(Debug)]
pub enum Bump {
    /// A height map (with the note of [`HeightMap::decode`]).
    Height(HeightMap, Option<String>),
    /// A tangent-space normal map ([`looks_like_normal_map`]).
    Normal(Rgba8Image),
}

/// Decodes an MTL `bump`/`map_Bump` image: a normal map when it has at
/// least 3 channels and [`looks_like_normal_map`], else a height map as
/// [`HeightMap::decode`] makes it. EXR files are always heights.
pub fn decode_bump(path: &Path, bytes: &[u8]) -> Result<Bump, SceneError> {
    if bytes.starts_with(EXR_MAGIC) {
        let (map, note) = HeightMap::decode(path, bytes)?;
        return Ok(Bump::Height(map, note));
    }
    let err = |m: String| SceneError::Image {
        path: path.to_path_buf(),
        message: m,
    };
    let img = decode_image(bytes).map_err(err)?;
    if img.color().channel_count() >= 3 && img.width() > 0 && img.height() > 0 {
        let rgba = img.to_rgba8();
        let rgba = Rgba8Image {
            width: rgba.width(),
            height: rgba.height(),
            data: rgba.into_raw(),
        };
        if looks_like_normal_map(&rgba) {
            return Ok(Bump::Normal(rgba));
        }
    }
    let (map, note) = HeightMap::from_image(&img).map_err(err)?;
    Ok(Bump::Height(map, note))
}

/// Largest distance of the mean red and green of a normal map from 0.5
/// (in [0, 1] units) for [`looks_like_normal_map`].
pub const NORMAL_MAP_RG_TOLERANCE: f32 = 0.1;
/// Smallest mean blue of a normal map (1.0 is a flat one).
pub const NORMAL_MAP_MIN_MEAN_BLUE: f32 = 0.75;
/// Smallest share of pixels whose blue is at least 0.5 (normals facing
/// out of the surface).
pub const NORMAL_MAP_MIN_BLUE_SHARE: f32 = 0.95;

/// Whether an RGBA8 image's statistics are those of a tangent-space
/// normal map: mean red and green within [`NORMAL_MAP_RG_TOLERANCE`] of
/// 0.5, mean blue at least [`NORMAL_MAP_MIN_MEAN_BLUE`], and at least
/// [`NORMAL_MAP_MIN_BLUE_SHARE`] of the pixels with blue ≥ 0.5 (128).
/// A grey height map fails the blue test, a colour photograph the red
/// and green one. Alpha is ignored.
pub fn looks_like_normal_map(img: &Rgba8Image) -> bool {
    let n = img.data.len() / 4;
    if n == 0 {
        return false;
    }
    let mut sum = [0u64; 3];
    let mut blue_up = 0usize;
    for p in img.data.chunks_exact(4) {
        for c in 0..3 {
            sum[c] += p[c] as u64;
        }
        blue_up += usize::from(p[2] >= 128);
    }
    let mean = sum.map(|s| s as f32 / (n as f32 * 255.0));
    (mean[0] - 0.5).abs() <= NORMAL_MAP_RG_TOLERANCE
        && (mean[1] - 0.5).abs() <= NORMAL_MAP_RG_TOLERANCE
        && mean[2] >= NORMAL_MAP_MIN_MEAN_BLUE
        && blue_up as f32 >= NORMAL_MAP_MIN_BLUE_SHARE * n as f32
}

pub use crate::limits::IMAGE_MAX_SIDE;

/// Most pixels a PNG or JPEG may claim per byte of its file (plus
/// [`IMAGE_MIN_CLAIM`]): far above what their compression reaches (deflate
/// stays below 1032:1, a JPEG block needs several bits), so only a header
/// that lies about its size is refused, before any pixel is decoded.
pub const IMAGE_MAX_PIXELS_PER_BYTE: u64 = 2048;

/// Pixels any image may claim whatever its file's size.
pub const IMAGE_MIN_CLAIM: u64 = 1 << 16;

/// Decodes a PNG or JPEG (or any format `image` knows) after checking the
/// size its header claims against [`IMAGE_MAX_SIDE`] and the file's
/// length, with the decoder's allocations bounded as well.
fn decode_image(bytes: &[u8]) -> Result<image::DynamicImage, String> {
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| e.to_string())
    };
    let (w, h) = reader()?.into_dimensions().map_err(|e| e.to_string())?;
    let pixels = w as u64 * h as u64;
    let plausible = (bytes.len() as u64)
        .saturating_mul(IMAGE_MAX_PIXELS_PER_BYTE)
        .saturating_add(IMAGE_MIN_CLAIM);
    if w > IMAGE_MAX_SIDE || h > IMAGE_MAX_SIDE {
        return Err(format!(
            "image of {w}×{h} pixels is larger than accepted ({IMAGE_MAX_SIDE} per side)"
        ));
    }
    if pixels > plausible {
        return Err(format!(
            "header claims {w}×{h} pixels, more than a {}-byte file can hold",
            bytes.len()
        ));
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(IMAGE_MAX_SIDE);
    limits.max_image_height = Some(IMAGE_MAX_SIDE);
    // RGBA with 32-bit float samples of the largest accepted image.
    limits.max_alloc = Some(pixels.saturating_mul(16).max(1 << 20));
    let mut r = reader()?;
    r.limits(limits);
    r.decode().map_err(|e| e.to_string())
}

/// Largest EXR side accepted, in pixels.
pub const EXR_MAX_SIDE: usize = 16384;
/// Largest EXR layer accepted, in pixels (16384²).
pub const EXR_MAX_PIXELS: usize = 1 << 28;
/// Largest EXR layer accepted, in samples over all its channels (4 GiB of
/// f32; a 15-channel AOV file of up to about 8400² pixels).
pub const EXR_MAX_SAMPLES: usize = 1 << 30;

/// The named float channels of an EXR's first layer, with its size.
pub type ExrChannels = (usize, usize, Vec<(String, Vec<f32>)>);

/// Reads every channel of an EXR's first layer as f32 (any sample type).
/// The headers are read first and a layer larger than [`EXR_MAX_SIDE`],
/// [`EXR_MAX_PIXELS`] or [`EXR_MAX_SAMPLES`] is refused before any pixel
/// storage is allocated, whatever the file's size.
pub fn exr_channels(bytes: &[u8]) -> Result<ExrChannels, String> {
    use exr::prelude::*;
    check_exr_size(bytes)?;
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| format!("EXR: {e}"))?;
    let layer = &img.layer_data;
    let list = layer
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    Ok((layer.size.width(), layer.size.height(), list))
}

/// Refuses an EXR any of whose layers the size limits exclude.
fn check_exr_size(bytes: &[u8]) -> Result<(), String> {
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .map_err(|e| format!("EXR: {e}"))?;
    for h in &meta.headers {
        let (w, ht) = (h.layer_size.width(), h.layer_size.height());
        let pixels = w.saturating_mul(ht);
        let samples = pixels.saturating_mul(h.channels.list.len());
        if w > EXR_MAX_SIDE
            || ht > EXR_MAX_SIDE
            || pixels > EXR_MAX_PIXELS
            || samples > EXR_MAX_SAMPLES
        {
            return Err(format!(
                "EXR layer of {w}×{ht} pixels with {} channels is larger than accepted \
                 ({EXR_MAX_SIDE} per side, {EXR_MAX_PIXELS} pixels, {EXR_MAX_SAMPLES} samples)",
                h.channels.list.len()
            ));
        }
    }
    Ok(())
}

/// Float EXR heights: channel `Y`, `H`, `R` or else the first, checked
/// for NaN/Inf, clamped to [0, 1] and kept at 16 bits.
fn decode_exr(bytes: &[u8]) -> Result<(HeightMap, Option<String>), String> {
    let (w, h, list) = exr_channels(bytes)?;
    if w == 0 || h == 0 {
        return Err("image has zero size".into());
    }
    let pick = ["Y", "H", "R"]
        .iter()
        .find_map(|n| list.iter().find(|c| c.0 == *n))
        .or(list.first())
        .ok_or("EXR has no channels")?;
    let note = (list.len() > 1).then(|| {
        format!(
            "{}-channel EXR used as a height map: channel `{}` is used",
            list.len(),
            pick.0
        )
    });
    let mut out = Vec::with_capacity(w * h);
    for (k, &v) in pick.1.iter().enumerate() {
        if !v.is_finite() {
            return Err(format!(
                "height is not finite ({v}) at pixel ({}, {})",
                k % w,
                k / w
            ));
        }
        out.push((v.clamp(0.0, 1.0) * 65535.0).round() as u16);
    }
    Ok((
        HeightMap {
            width: w as u32,
            height: h as u32,
            data: HeightData::U16(out),
        },
        note,
    ))
}

/// An RGBA8 image (albedo in sRGB, or a tangent-space normal map).
#[derive(Clone, Debug, PartialEq)]
pub struct Rgba8Image {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Rgba8Image {
    /// Decodes any supported image to RGBA8.
    pub fn decode(path: &Path, bytes: &[u8]) -> Result<Self, SceneError> {
        let img = decode_image(bytes).map_err(|message| SceneError::Image {
            path: path.to_path_buf(),
            message,
        })?;
        if img.width() == 0 || img.height() == 0 {
            return Err(SceneError::Image {
                path: path.to_path_buf(),
                message: "image has zero size".into(),
            });
        }
        let rgba = img.to_rgba8();
        Ok(Rgba8Image {
            width: rgba.width(),
            height: rgba.height(),
            data: rgba.into_raw(),
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Rewrites an EXR's `dataWindow` to claim `w × h` pixels, its data
    /// left as it is.
    pub(crate) fn claim_size(bytes: &mut [u8], w: i32, h: i32) {
        let key = b"dataWindow\0box2i\0";
        let at = bytes
            .windows(key.len())
            .position(|k| k == key)
            .expect("a data window attribute")
            + key.len()
            + 4;
        // xMin, yMin, xMax, yMax (i32, little-endian) after the size field.
        for (k, v) in [0, 0, w - 1, h - 1].into_iter().enumerate() {
            bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
    }

    /// A `w × h` EXR of one `Y` channel, all 0.5.
    fn exr_height(w: usize, h: usize) -> Vec<u8> {
        use exr::prelude::*;
        let channels = SpecificChannels::build()
            .with_channel("Y")
            .with_pixel_fn(|_| (0.5f32,));
        let mut out = std::io::Cursor::new(Vec::new());
        Image::from_channels((w, h), channels)
            .write()
            .to_buffered(&mut out)
            .unwrap();
        out.into_inner()
    }

    #[test]
    fn exr_height_decodes() {
        let (map, note) = HeightMap::decode(Path::new("h.exr"), &exr_height(8, 8)).unwrap();
        assert_eq!((map.width, map.height, note), (8, 8, None));
        assert!((map.get(3, 3) - 0.5).abs() < 1e-4);
    }

    /// An 8×8 file claiming 100000×100000 pixels is refused from its
    /// header, before the decoder allocates for the claim.
    #[test]
    fn exr_height_with_a_lying_header_is_refused() {
        let mut bytes = exr_height(8, 8);
        claim_size(&mut bytes, 100_000, 100_000);
        let start = std::time::Instant::now();
        let e = HeightMap::decode(Path::new("h.exr"), &bytes).unwrap_err();
        assert!(start.elapsed() < std::time::Duration::from_secs(1));
        let e = e.to_string();
        assert!(e.contains("h.exr") && e.contains("100000×100000"), "{e}");
    }
}
