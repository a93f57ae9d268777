//! The block-compressed material images of `compression = "bc"`: the
//! height as BC4 and the normal map as BC5 (X and Y; the shader rebuilds
//! Z, specialization constant `NORMAL_RG`), both UNORM, encoded on the CPU
//! at prepare from box-filtered mips (`cobble_scene::bc`) and uploaded
//! level by level. A material without a normal map gets the normals
//! `glsl/normals.comp` would derive, computed here from the uncompressed
//! height (so the compressed normals do not inherit the height's block
//! error).
//!
//! A DDS or KTX2 file's BC4 height or BC5 normal levels
//! (`Material::sources`) are uploaded as they are, the chain continued on
//! the CPU where the file's is shorter.
//!
//! [`missing_support`] is the one device check of block-compressed
//! material images (these and a file's colour-block albedo).
//!
//! Invariants: chains stop at the last level at least one block wide and
//! high ([`cobble_scene::bc::bc_levels`]), so height + normal take at most
//! (0.5 + 1) × 4/3 = 2 bytes per texel; the max pyramid is built from the
//! BC4 image itself, so it bounds the heights the shader samples; a device
//! without sampled, linearly filtered BC4/BC5 is refused before anything is
//! created, naming the material and `compression`.

use cobble_scene::bc::{self, Channel};
use cobble_scene::{HeightConvention, Material};
use cobble_vk::{vk, Device};

use crate::error::{RenderError, Result};

/// The format of a compressed height.
pub const HEIGHT_FORMAT: vk::Format = vk::Format::BC4_UNORM_BLOCK;
/// The format of a compressed normal map.
pub const NORMAL_FORMAT: vk::Format = vk::Format::BC5_UNORM_BLOCK;

/// Refuses `material` where the device cannot sample BC4 and BC5 with
/// linear filtering (or cobble could not enable block compression on it).
pub fn check_support(device: &Device, material: &Material) -> Result<()> {
    match missing_support(device, &[HEIGHT_FORMAT, NORMAL_FORMAT]) {
        None => Ok(()),
        Some(why) => Err(RenderError::Option {
            field: "compression",
            message: format!(
                "material `{}`: compression = \"bc\" needs BC4 and BC5 textures: {why}; \
                 use compression = \"none\"",
                material.name
            ),
        }),
    }
}

/// Why `device` cannot hold `formats` as material images (uploaded,
/// sampled with linear filtering, block compression enabled), or `None`
/// where it can.
pub fn missing_support(device: &Device, formats: &[vk::Format]) -> Option<String> {
    let need = vk::FormatFeatureFlags::SAMPLED_IMAGE
        | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR
        | vk::FormatFeatureFlags::TRANSFER_DST;
    if !device.texture_compression_bc() {
        return Some(
            "the device has no block-compressed textures enabled (textureCompressionBC)".into(),
        );
    }
    formats
        .iter()
        .find(|f| !device.format_features(**f).contains(need))
        .map(|f| format!("the device cannot sample {f:?} with linear filtering"))
}

/// The height of `material` as a channel in [0, 1] (the stored values,
/// before any height convention).
fn height_channel(material: &Material) -> Channel {
    let h = &material.height;
    Channel {
        width: h.width,
        height: h.height,
        values: (0..h.height)
            .flat_map(|j| (0..h.width).map(move |i| h.get(i, j)))
            .collect(),
    }
}

/// The first `count` levels of a `w × h` chain a file held (`two`: BC5,
/// else BC4); where the file's chain is shorter, it is continued from its
/// last level, decoded, box-filtered and encoded as `compression = "bc"`
/// encodes.
fn file_levels(blocks: &[Vec<u8>], (w, h): (u32, u32), count: u32, two: bool) -> Vec<Vec<u8>> {
    let mut levels: Vec<Vec<u8>> = blocks.iter().take(count as usize).cloned().collect();
    while levels.len() < count as usize {
        let l = levels.len() as u32 - 1;
        let (lw, lh) = ((w >> l).max(1), (h >> l).max(1));
        let last = &levels[levels.len() - 1];
        let next = if two {
            let x = bc::bc4_decode(last, lw, lh, 16, 0).half();
            let y = bc::bc4_decode(last, lw, lh, 16, 8).half();
            bc::bc5_encode(&x, &y)
        } else {
            bc::bc4_encode(&bc::bc4_decode(last, lw, lh, 8, 0).half())
        };
        levels.push(next);
    }
    levels
}

/// The BC4 levels of `material`'s height: a DDS or KTX2 file's blocks as
/// they are, or encoded from the height.
pub fn height_levels(material: &Material) -> Vec<Vec<u8>> {
    let h = &material.height;
    if let Some(blocks) = &material.sources.height_blocks {
        let count = bc::bc_levels(h.width, h.height);
        return file_levels(blocks, (h.width, h.height), count, false);
    }
    height_channel(material)
        .chain(bc::bc_levels(h.width, h.height))
        .iter()
        .map(bc::bc4_encode)
        .collect()
}

/// The normal's stored X and Y (in [0, 1], OpenGL green) that
/// `glsl/normals.comp` derives from the uncompressed height: central
/// differences with the material's depth scale, convention and
/// addressing.
fn derived_xy(material: &Material) -> (Channel, Channel) {
    let src = height_channel(material);
    let p = &material.params;
    let (w, h) = (src.width as i64, src.height as i64);
    let at = |x: i64, y: i64| {
        let (x, y) = p.addressing.texel(x, y, w, h);
        let t = src.values[(y * w + x) as usize];
        if p.height_convention == HeightConvention::Depth {
            1.0 - t
        } else {
            t
        }
    };
    let mut xs = Vec::with_capacity(src.values.len());
    let mut ys = Vec::with_capacity(src.values.len());
    for y in 0..h {
        for x in 0..w {
            let dhdu = 0.5 * (at(x + 1, y) - at(x - 1, y)) * w as f32;
            let dhdv = 0.5 * (at(x, y + 1) - at(x, y - 1)) * h as f32;
            let n = glam::Vec3::new(-p.depth_scale * dhdu, -p.depth_scale * dhdv, 1.0).normalize();
            // Internal +v is image-down; the stored (GL) green is image-up.
            xs.push(n.x * 0.5 + 0.5);
            ys.push(-n.y * 0.5 + 0.5);
        }
    }
    let c = |values| Channel {
        width: src.width,
        height: src.height,
        values,
    };
    (c(xs), c(ys))
}

/// The BC5 levels of `material`'s normal map (a DDS or KTX2 file's blocks
/// as they are, encoded from the given map, or derived from the height),
/// at the given map's size or the height's.
pub fn normal_levels(material: &Material) -> Vec<Vec<u8>> {
    if let (Some(blocks), Some(n)) = (&material.sources.normal_blocks, &material.normal) {
        let count = bc::bc_levels(n.width, n.height);
        return file_levels(blocks, (n.width, n.height), count, true);
    }
    let (x, y) = match &material.normal {
        Some(n) => {
            let channel = |c: usize| Channel {
                width: n.width,
                height: n.height,
                values: n
                    .data
                    .chunks_exact(4)
                    .map(|t| f32::from(t[c]) / 255.0)
                    .collect(),
            };
            (channel(0), channel(1))
        }
        None => derived_xy(material),
    };
    let count = bc::bc_levels(x.width, x.height);
    x.chain(count)
        .iter()
        .zip(&y.chain(count))
        .map(|(a, b)| bc::bc5_encode(a, b))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use cobble_scene::images::HeightData;
    use cobble_scene::{Addressing, HeightMap};

    /// Derived normals of a ramp tilt against it by the depth scale's
    /// slope, and a flat field's are straight up (0.5, 0.5).
    #[test]
    fn derived_normals_follow_the_slope() {
        let w = 8u32;
        let data = (0..w * w).map(|i| ((i % w) * 1000) as u16).collect();
        let mut m = Material::flat("ramp");
        m.height = HeightMap {
            width: w,
            height: w,
            data: HeightData::U16(data),
        };
        m.params.depth_scale = 0.1;
        m.params.addressing = Addressing::CLAMP;
        let (x, y) = derived_xy(&m);
        // Inside: dh/du = 1000/65535 per texel × 8 texels per UV unit.
        let s = 0.1 * 1000.0 / 65535.0 * 8.0;
        let nx = -s / (s * s + 1.0f32).sqrt();
        assert!((x.values[3 * 8 + 3] - (nx * 0.5 + 0.5)).abs() < 1e-6);
        assert!((y.values[3 * 8 + 3] - 0.5).abs() < 1e-6);
        m.params.depth_scale = 0.0;
        let (x, _) = derived_xy(&m);
        assert!(x.values.iter().all(|v| *v == 0.5));
    }
}
