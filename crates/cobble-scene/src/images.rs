//! Images as cobble uses them: single-channel height maps (8 or 16 bit,
//! precision kept) and RGBA8 colour/normal maps. Decoding validates size
//! and content and names the file on failure. EXR files are read through
//! one reader, [`exr_channels`] (height maps here, AOVs in `aov`), which
//! bounds the decoded size before allocating.

use std::path::Path;

use crate::error::SceneError;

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

    /// Decodes an image file's bytes. Colour images use the red channel
    /// (said in `note`); 16-bit sources keep 16 bits; float (EXR) sources
    /// are checked for NaN/Inf and quantised to 16 bits after clamping to
    /// [0, 1].
    pub fn decode(path: &Path, bytes: &[u8]) -> Result<(Self, Option<String>), SceneError> {
        let err = |m: String| SceneError::Image {
            path: path.to_path_buf(),
            message: m,
        };
        if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
            return decode_exr(bytes).map_err(err);
        }
        let img = image::load_from_memory(bytes).map_err(|e| err(e.to_string()))?;
        let (w, h) = (img.width(), img.height());
        if w == 0 || h == 0 {
            return Err(err("image has zero size".into()));
        }
        use image::DynamicImage as D;
        let channels = img.color().channel_count();
        let note = (channels > 2).then(|| {
            format!("{channels}-channel image used as a height map: the red channel is used")
        });
        let data = match &img {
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
                        return Err(err(format!(
                            "height is not finite ({v}) at pixel ({}, {})",
                            k as u32 % w,
                            k as u32 / w
                        )));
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
        let img = image::load_from_memory(bytes).map_err(|e| SceneError::Image {
            path: path.to_path_buf(),
            message: e.to_string(),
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

    fn exr_height(w: usize, h: usize) -> Vec<u8> {
        use exr::prelude::*;
        let channel = AnyChannel::new("Y", FlatSamples::F32(vec![0.5; w * h]));
        let layer = Layer::new(
            (w, h),
            LayerAttributes::default(),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(vec![channel])),
        );
        let mut out = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer)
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
