//! DDS and KTX2 texture containers: the header, the format and the mip
//! levels' bytes, read without decoding, so block-compressed levels can be
//! uploaded as they are; and writers for the formats cobble reads (test
//! files and `texgen`'s art-pipeline output).
//!
//! Read: BC4 and BC5 UNORM (a height and a normal map as blocks), BC1,
//! BC2, BC3 and BC7 (an albedo as blocks), R8 and R16 UNORM (heights) and
//! RGBA8 (UNORM or sRGB), 2D only (no arrays, cube maps or volumes), no
//! supercompression. Everything else is refused
//! with a message that names the format (Basis Universal and zstd
//! supercompression by name).
//!
//! Invariants: a [`TexFile`] has at least one level; level `l` is
//! `max(1, w >> l) × max(1, h >> l)` and holds exactly
//! [`TexFormat::level_bytes`] bytes, all inside the file (so nothing is
//! allocated for a size the file cannot hold); both sides are at most
//! [`IMAGE_MAX_SIDE`](crate::limits::IMAGE_MAX_SIDE).

use crate::limits::IMAGE_MAX_SIDE;

/// The formats cobble reads from a container.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexFormat {
    /// One channel in BC4 blocks (8 bytes per 4×4).
    Bc4,
    /// Two channels in BC5 blocks (16 bytes per 4×4).
    Bc5,
    /// One 8-bit channel.
    R8,
    /// One 16-bit channel, little-endian.
    R16,
    /// Four 8-bit channels (`srgb`: the colour is sRGB-encoded).
    Rgba8 { srgb: bool },
    /// Colour in BC1 blocks (8 bytes per 4×4; RGB and RGBA files alike).
    Bc1 { srgb: bool },
    /// Colour in BC2 blocks (16 bytes per 4×4).
    Bc2 { srgb: bool },
    /// Colour in BC3 blocks (16 bytes per 4×4).
    Bc3 { srgb: bool },
    /// Colour in BC7 blocks (16 bytes per 4×4).
    Bc7 { srgb: bool },
}

impl TexFormat {
    /// Bytes of a `w × h` level.
    pub fn level_bytes(self, w: u32, h: u32) -> usize {
        let blocks = (w.div_ceil(4) as usize) * (h.div_ceil(4) as usize);
        let texels = w as usize * h as usize;
        match self {
            TexFormat::Bc4 | TexFormat::Bc1 { .. } => blocks * 8,
            TexFormat::Bc5
            | TexFormat::Bc2 { .. }
            | TexFormat::Bc3 { .. }
            | TexFormat::Bc7 { .. } => blocks * 16,
            TexFormat::R8 => texels,
            TexFormat::R16 => texels * 2,
            TexFormat::Rgba8 { .. } => texels * 4,
        }
    }

    /// The format's name as the Vulkan specification spells it.
    pub fn name(self) -> &'static str {
        match self {
            TexFormat::Bc4 => "BC4_UNORM",
            TexFormat::Bc5 => "BC5_UNORM",
            TexFormat::R8 => "R8_UNORM",
            TexFormat::R16 => "R16_UNORM",
            TexFormat::Rgba8 { srgb: false } => "R8G8B8A8_UNORM",
            TexFormat::Rgba8 { srgb: true } => "R8G8B8A8_SRGB",
            TexFormat::Bc1 { srgb: false } => "BC1_RGBA_UNORM",
            TexFormat::Bc1 { srgb: true } => "BC1_RGBA_SRGB",
            TexFormat::Bc2 { srgb: false } => "BC2_UNORM",
            TexFormat::Bc2 { srgb: true } => "BC2_SRGB",
            TexFormat::Bc3 { srgb: false } => "BC3_UNORM",
            TexFormat::Bc3 { srgb: true } => "BC3_SRGB",
            TexFormat::Bc7 { srgb: false } => "BC7_UNORM",
            TexFormat::Bc7 { srgb: true } => "BC7_SRGB",
        }
    }

    /// Whether this is a colour format in blocks (BC1, BC2, BC3, BC7).
    pub fn is_colour_blocks(self) -> bool {
        matches!(
            self,
            TexFormat::Bc1 { .. }
                | TexFormat::Bc2 { .. }
                | TexFormat::Bc3 { .. }
                | TexFormat::Bc7 { .. }
        )
    }

    /// Whether the file marks the colour as sRGB-encoded.
    pub fn is_srgb(self) -> bool {
        matches!(
            self,
            TexFormat::Rgba8 { srgb: true }
                | TexFormat::Bc1 { srgb: true }
                | TexFormat::Bc2 { srgb: true }
                | TexFormat::Bc3 { srgb: true }
                | TexFormat::Bc7 { srgb: true }
        )
    }

    /// Whether levels are 4×4 blocks.
    pub fn is_block_compressed(self) -> bool {
        matches!(self, TexFormat::Bc4 | TexFormat::Bc5) || self.is_colour_blocks()
    }

    /// Every format cobble reads, the one list the readers look codes up
    /// in (each format's codes are [`TexFormat::vk_format`] and
    /// [`TexFormat::dxgi_format`]).
    const ALL: [TexFormat; 14] = [
        TexFormat::Bc4,
        TexFormat::Bc5,
        TexFormat::R8,
        TexFormat::R16,
        TexFormat::Rgba8 { srgb: false },
        TexFormat::Rgba8 { srgb: true },
        TexFormat::Bc1 { srgb: false },
        TexFormat::Bc1 { srgb: true },
        TexFormat::Bc2 { srgb: false },
        TexFormat::Bc2 { srgb: true },
        TexFormat::Bc3 { srgb: false },
        TexFormat::Bc3 { srgb: true },
        TexFormat::Bc7 { srgb: false },
        TexFormat::Bc7 { srgb: true },
    ];

    /// The format of a KTX2 `vkFormat` (BC1's RGB variants, 131 and 132,
    /// read as BC1: an albedo's alpha is not used).
    fn of_vk(vk: u32) -> Option<TexFormat> {
        let vk = if matches!(vk, 131 | 132) { vk + 2 } else { vk };
        Self::ALL.into_iter().find(|f| f.vk_format() == vk)
    }

    /// The format of a DDS DX10 header's `dxgiFormat`.
    fn of_dxgi(dxgi: u32) -> Option<TexFormat> {
        Self::ALL.into_iter().find(|f| f.dxgi_format() == dxgi)
    }

    fn vk_format(self) -> u32 {
        match self {
            TexFormat::Bc4 => 139,
            TexFormat::Bc5 => 141,
            TexFormat::R8 => 9,
            TexFormat::R16 => 70,
            TexFormat::Rgba8 { srgb: false } => 37,
            TexFormat::Rgba8 { srgb: true } => 43,
            TexFormat::Bc1 { srgb } => 133 + u32::from(srgb),
            TexFormat::Bc2 { srgb } => 135 + u32::from(srgb),
            TexFormat::Bc3 { srgb } => 137 + u32::from(srgb),
            TexFormat::Bc7 { srgb } => 145 + u32::from(srgb),
        }
    }

    fn dxgi_format(self) -> u32 {
        match self {
            TexFormat::Bc4 => 80,
            TexFormat::Bc5 => 83,
            TexFormat::R8 => 61,
            TexFormat::R16 => 56,
            TexFormat::Rgba8 { srgb: false } => 28,
            TexFormat::Rgba8 { srgb: true } => 29,
            TexFormat::Bc1 { srgb } => 71 + u32::from(srgb),
            TexFormat::Bc2 { srgb } => 74 + u32::from(srgb),
            TexFormat::Bc3 { srgb } => 77 + u32::from(srgb),
            TexFormat::Bc7 { srgb } => 98 + u32::from(srgb),
        }
    }
}

/// A texture read from a container: its format, base size and levels
/// (level 0 first).
#[derive(Clone, Debug, PartialEq)]
pub struct TexFile {
    /// `"DDS"` or `"KTX2"`.
    pub container: &'static str,
    pub format: TexFormat,
    pub width: u32,
    pub height: u32,
    pub levels: Vec<Vec<u8>>,
}

const DDS_MAGIC: &[u8] = b"DDS ";
const KTX2_MAGIC: &[u8] = &[
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

/// Whether `bytes` start like a DDS or KTX2 file.
pub fn is_container(bytes: &[u8]) -> bool {
    bytes.starts_with(DDS_MAGIC) || bytes.starts_with(KTX2_MAGIC)
}

/// Reads a DDS or KTX2 file (see the module header for what is accepted).
pub fn parse(bytes: &[u8]) -> Result<TexFile, String> {
    if bytes.starts_with(DDS_MAGIC) {
        parse_dds(bytes)
    } else if bytes.starts_with(KTX2_MAGIC) {
        parse_ktx2(bytes)
    } else {
        Err("not a DDS or KTX2 file".into())
    }
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes(s.try_into().unwrap()))
        .ok_or_else(|| format!("the file ends inside its header (at byte {at})"))
}

fn u64_at(b: &[u8], at: usize) -> Result<u64, String> {
    b.get(at..at + 8)
        .map(|s| u64::from_le_bytes(s.try_into().unwrap()))
        .ok_or_else(|| format!("the file ends inside its header (at byte {at})"))
}

fn check_size(w: u32, h: u32) -> Result<(), String> {
    if w == 0 || h == 0 {
        return Err(format!("image has zero size ({w}×{h})"));
    }
    if w > IMAGE_MAX_SIDE || h > IMAGE_MAX_SIDE {
        return Err(format!(
            "{w}×{h} is larger than cobble reads (at most {IMAGE_MAX_SIDE} on a side)"
        ));
    }
    Ok(())
}

/// Level count of a full chain down to 1×1.
pub fn full_chain(w: u32, h: u32) -> u32 {
    32 - w.max(h).leading_zeros()
}

fn level_size(w: u32, h: u32, l: u32) -> (u32, u32) {
    ((w >> l).max(1), (h >> l).max(1))
}

/// Names of the DXGI formats a DDS file commonly holds that cobble does
/// not read.
fn dxgi_name(f: u32) -> String {
    let name = match f {
        81 => "BC4_SNORM",
        84 => "BC5_SNORM",
        95 | 96 => "BC6H",
        2 => "R32G32B32A32_FLOAT",
        10 => "R16G16B16A16_FLOAT",
        41 => "R32_FLOAT",
        54 => "R16_FLOAT",
        49 => "R8G8_UNORM",
        87 | 91 => "B8G8R8A8",
        _ => return format!("DXGI format {f}"),
    };
    name.to_string()
}

/// Names of the Vulkan formats a KTX2 file commonly holds that cobble does
/// not read.
fn vk_name(f: u32) -> String {
    let name = match f {
        140 => "BC4_SNORM",
        142 => "BC5_SNORM",
        143 | 144 => "BC6H",
        147..=156 => "ETC2/EAC",
        157..=184 => "ASTC",
        16 => "R8G8_UNORM",
        23 | 29 => "R8G8B8",
        44 | 50 => "B8G8R8A8",
        76 => "R16_SFLOAT",
        97 => "R16G16B16A16_SFLOAT",
        100 => "R32_SFLOAT",
        109 => "R32G32B32A32_SFLOAT",
        _ => return format!("VkFormat {f}"),
    };
    name.to_string()
}

const READS: &str =
    "cobble reads BC1, BC2, BC3, BC4, BC5 (UNORM) and BC7, R8 and R16 UNORM and R8G8B8A8";

/// The levels of a `w × h` `format` texture at `spans` (byte offset and
/// length, level 0 first), each checked against its expected size.
fn levels_at(
    bytes: &[u8],
    format: TexFormat,
    (w, h): (u32, u32),
    spans: impl Iterator<Item = (u64, u64)>,
) -> Result<Vec<Vec<u8>>, String> {
    let mut levels = Vec::new();
    for (l, (offset, length)) in spans.enumerate() {
        let (lw, lh) = level_size(w, h, l as u32);
        let want = format.level_bytes(lw, lh) as u64;
        if length != want {
            return Err(format!(
                "level {l} ({lw}×{lh} {}) holds {length} bytes, not {want}",
                format.name()
            ));
        }
        let data = offset
            .checked_add(length)
            .and_then(|end| Some((usize::try_from(offset).ok()?, usize::try_from(end).ok()?)))
            .and_then(|(a, b)| bytes.get(a..b))
            .ok_or_else(|| {
                format!(
                    "level {l} ({length} bytes from byte {offset}) lies beyond the end of the \
                     file ({} bytes)",
                    bytes.len()
                )
            })?;
        levels.push(data.to_vec());
    }
    Ok(levels)
}

fn parse_dds(b: &[u8]) -> Result<TexFile, String> {
    if u32_at(b, 4)? != 124 || u32_at(b, 76)? != 32 {
        return Err("DDS header size is not 124 (or its pixel format's not 32)".into());
    }
    let flags = u32_at(b, 8)?;
    let (h, w) = (u32_at(b, 12)?, u32_at(b, 16)?);
    let depth_flag = flags & 0x0080_0000 != 0;
    let mips = if flags & 0x0002_0000 != 0 {
        u32_at(b, 28)?.max(1)
    } else {
        1
    };
    let pf_flags = u32_at(b, 80)?;
    let four_cc = b.get(84..88).ok_or("the file ends inside its header")?;
    let caps2 = u32_at(b, 112)?;
    if caps2 & 0x200 != 0 {
        return Err("a cube map: cobble reads 2D textures".into());
    }
    if depth_flag && u32_at(b, 24)? > 1 {
        return Err("a volume texture: cobble reads 2D textures".into());
    }
    let mut data_start = 128usize;
    let format = if pf_flags & 0x4 != 0 {
        match four_cc {
            b"DX10" => {
                data_start = 148;
                let dxgi = u32_at(b, 128)?;
                let dimension = u32_at(b, 132)?;
                let misc = u32_at(b, 136)?;
                let array = u32_at(b, 140)?;
                if dimension != 3 || misc & 0x4 != 0 || array > 1 {
                    return Err(format!(
                        "resource dimension {dimension}, array size {array}{}: cobble reads \
                         single 2D textures",
                        if misc & 0x4 != 0 { ", a cube map" } else { "" }
                    ));
                }
                TexFormat::of_dxgi(dxgi)
                    .ok_or_else(|| format!("holds {}: {READS}", dxgi_name(dxgi)))?
            }
            b"ATI1" | b"BC4U" => TexFormat::Bc4,
            b"ATI2" | b"BC5U" => TexFormat::Bc5,
            b"DXT1" => TexFormat::Bc1 { srgb: false },
            b"DXT2" | b"DXT3" => TexFormat::Bc2 { srgb: false },
            b"DXT4" | b"DXT5" => TexFormat::Bc3 { srgb: false },
            other => {
                let name = match other {
                    b"BC4S" => "BC4_SNORM".to_string(),
                    b"BC5S" => "BC5_SNORM".to_string(),
                    _ => format!("FourCC {:?}", String::from_utf8_lossy(other)),
                };
                return Err(format!("holds {name}: {READS}"));
            }
        }
    } else {
        let bits = u32_at(b, 88)?;
        let masks = [
            u32_at(b, 92)?,
            u32_at(b, 96)?,
            u32_at(b, 100)?,
            u32_at(b, 104)?,
        ];
        match (bits, masks) {
            (8, [0xff, 0, 0, _]) => TexFormat::R8,
            (16, [0xffff, 0, 0, _]) => TexFormat::R16,
            (32, [0xff, 0xff00, 0xff_0000, 0xff00_0000]) => TexFormat::Rgba8 { srgb: false },
            _ => {
                return Err(format!(
                    "holds {bits}-bit uncompressed texels with masks {masks:08x?}: {READS}"
                ))
            }
        }
    };
    check_size(w, h)?;
    let count = mips.min(full_chain(w, h));
    let mut offset = data_start as u64;
    let spans = (0..count).map(|l| {
        let (lw, lh) = level_size(w, h, l);
        let len = format.level_bytes(lw, lh) as u64;
        let span = (offset, len);
        offset += len;
        span
    });
    let levels = levels_at(b, format, (w, h), spans)?;
    Ok(TexFile {
        container: "DDS",
        format,
        width: w,
        height: h,
        levels,
    })
}

fn parse_ktx2(b: &[u8]) -> Result<TexFile, String> {
    let vk = u32_at(b, 12)?;
    let (w, h, depth) = (u32_at(b, 20)?, u32_at(b, 24)?, u32_at(b, 28)?);
    let (layers, faces, level_count) = (u32_at(b, 32)?, u32_at(b, 36)?, u32_at(b, 40)?);
    let scheme = u32_at(b, 44)?;
    match scheme {
        0 => {}
        1 => {
            return Err(
                "Basis Universal supercompression (BasisLZ/ETC1S) is not read: \
                 transcode it to BC4/BC5 or store PNG"
                    .into(),
            )
        }
        2 => return Err("zstd supercompression is not read: store the levels uncompressed".into()),
        3 => return Err("zlib supercompression is not read: store the levels uncompressed".into()),
        s => return Err(format!("unknown supercompression scheme {s}")),
    }
    if vk == 0 {
        return Err(
            "VK_FORMAT_UNDEFINED (Basis Universal UASTC or another format the data \
             format descriptor names) is not read: transcode it to BC4/BC5 or store PNG"
                .into(),
        );
    }
    if h == 0 || depth > 1 || layers > 1 || faces > 1 {
        return Err(format!(
            "{w}×{h}×{depth}, {layers} layer(s), {faces} face(s): cobble reads single 2D textures"
        ));
    }
    let format = TexFormat::of_vk(vk).ok_or_else(|| format!("holds {}: {READS}", vk_name(vk)))?;
    check_size(w, h)?;
    let count = level_count.max(1);
    if count > full_chain(w, h) {
        return Err(format!(
            "levelCount {count} exceeds the {} levels of a {w}×{h} chain",
            full_chain(w, h)
        ));
    }
    let spans = (0..count as usize)
        .map(|l| Ok((u64_at(b, 80 + 24 * l)?, u64_at(b, 88 + 24 * l)?)))
        .collect::<Result<Vec<_>, String>>()?;
    let levels = levels_at(b, format, (w, h), spans.into_iter())?;
    Ok(TexFile {
        container: "KTX2",
        format,
        width: w,
        height: h,
        levels,
    })
}

/// A DDS file (the DX10 header, so every format is named by DXGI) holding
/// `levels` of a `w × h` `format` texture.
pub fn write_dds(format: TexFormat, w: u32, h: u32, levels: &[Vec<u8>]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(DDS_MAGIC);
    let mut header = [0u32; 31];
    header[0] = 124;
    // CAPS | HEIGHT | WIDTH | PIXELFORMAT | MIPMAPCOUNT
    header[1] = 0x1 | 0x2 | 0x4 | 0x1000 | 0x2_0000;
    header[2] = h;
    header[3] = w;
    header[4] = levels.first().map_or(0, |l| l.len() as u32);
    header[6] = levels.len() as u32;
    header[18] = 32; // pixel format size
    header[19] = 0x4; // FOURCC
    header[20] = u32::from_le_bytes(*b"DX10");
    header[26] = 0x1000 | 0x40_0000 | 0x8; // TEXTURE | MIPMAP | COMPLEX
    for v in header {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [format.dxgi_format(), 3, 0, 1, 0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for l in levels {
        out.extend_from_slice(l);
    }
    out
}

/// A KTX2 file holding `levels` of a `w × h` `format` texture, with a
/// minimal data format descriptor and no key/value data.
pub fn write_ktx2(format: TexFormat, w: u32, h: u32, levels: &[Vec<u8>]) -> Vec<u8> {
    let n = levels.len();
    let index_end = 80 + 24 * n;
    // A basic DFD block header with no samples: total size, then the block.
    let dfd: [u32; 7] = [28, 0, 2 | (24 << 16), 0, 0, 0, 0];
    let dfd_offset = index_end;
    let mut data_start = dfd_offset + dfd.len() * 4;
    let align = if format.is_block_compressed() { 16 } else { 4 };
    data_start = data_start.div_ceil(align) * align;
    let mut out = Vec::new();
    out.extend_from_slice(KTX2_MAGIC);
    let type_size = match format {
        TexFormat::R16 => 2,
        _ => 1,
    };
    for v in [format.vk_format(), type_size, w, h, 0, 0, 1, n as u32, 0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [dfd_offset as u32, (dfd.len() * 4) as u32, 0, 0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&0u64.to_le_bytes());
    // Levels are stored smallest first, as the specification orders them.
    let mut offsets = vec![0usize; n];
    let mut at = data_start;
    for l in (0..n).rev() {
        at = at.div_ceil(align) * align;
        offsets[l] = at;
        at += levels[l].len();
    }
    for (l, level) in levels.iter().enumerate() {
        let len = level.len() as u64;
        for v in [offsets[l] as u64, len, len] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    for v in dfd {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for l in (0..n).rev() {
        out.resize(offsets[l], 0);
        out.extend_from_slice(&levels[l]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_levels(format: TexFormat, w: u32, h: u32, count: u32) -> Vec<Vec<u8>> {
        (0..count)
            .map(|l| {
                let (lw, lh) = level_size(w, h, l);
                (0..format.level_bytes(lw, lh))
                    .map(|i| (i * 7 + l as usize) as u8)
                    .collect()
            })
            .collect()
    }

    /// Every format, written to either container with full and partial
    /// chains (sides not multiples of 4 included), reads back unchanged.
    #[test]
    fn both_containers_round_trip_every_format() {
        for format in TexFormat::ALL {
            for (w, h, count) in [(16, 8, 5), (13, 6, 3), (4, 4, 1), (1, 1, 1)] {
                let levels = sample_levels(format, w, h, count);
                for bytes in [
                    write_dds(format, w, h, &levels),
                    write_ktx2(format, w, h, &levels),
                ] {
                    assert!(is_container(&bytes));
                    let t = parse(&bytes).unwrap();
                    assert_eq!((t.format, t.width, t.height), (format, w, h));
                    assert_eq!(t.levels, levels, "{format:?} {w}×{h}");
                }
            }
        }
    }

    /// KTX2's BC1 RGB variants read as BC1, keeping the sRGB tag.
    #[test]
    fn ktx2_bc1_rgb_reads_as_bc1() {
        let format = TexFormat::Bc1 { srgb: false };
        let levels = sample_levels(format, 8, 8, 1);
        for (vk, srgb) in [(131u32, false), (132, true)] {
            let mut k = write_ktx2(format, 8, 8, &levels);
            k[12..16].copy_from_slice(&vk.to_le_bytes());
            assert_eq!(parse(&k).unwrap().format, TexFormat::Bc1 { srgb });
        }
    }

    /// Legacy DDS headers (FourCC ATI1/ATI2, 8-bit luminance, RGBA masks).
    #[test]
    fn legacy_dds_headers_are_read() {
        let levels = sample_levels(TexFormat::Bc4, 8, 8, 1);
        let mut bytes = write_dds(TexFormat::Bc4, 8, 8, &levels);
        // Drop the DX10 header and name the format by FourCC.
        bytes.drain(128..148);
        bytes[84..88].copy_from_slice(b"ATI1");
        assert_eq!(parse(&bytes).unwrap().format, TexFormat::Bc4);
        let levels = sample_levels(TexFormat::Bc5, 8, 8, 1);
        let mut bytes = write_dds(TexFormat::Bc5, 8, 8, &levels);
        bytes.drain(128..148);
        bytes[84..88].copy_from_slice(b"ATI2");
        assert_eq!(parse(&bytes).unwrap().levels, levels);
        for (cc, format) in [
            (b"DXT1", TexFormat::Bc1 { srgb: false }),
            (b"DXT3", TexFormat::Bc2 { srgb: false }),
            (b"DXT5", TexFormat::Bc3 { srgb: false }),
        ] {
            let levels = sample_levels(format, 8, 8, 1);
            let mut bytes = write_dds(format, 8, 8, &levels);
            bytes.drain(128..148);
            bytes[84..88].copy_from_slice(cc);
            assert_eq!(parse(&bytes).unwrap().format, format);
        }
        let levels = sample_levels(TexFormat::R8, 8, 8, 1);
        let mut bytes = write_dds(TexFormat::R8, 8, 8, &levels);
        bytes.drain(128..148);
        bytes[80..84].copy_from_slice(&0x2_0000u32.to_le_bytes());
        bytes[88..92].copy_from_slice(&8u32.to_le_bytes());
        bytes[92..96].copy_from_slice(&0xffu32.to_le_bytes());
        assert_eq!(parse(&bytes).unwrap().format, TexFormat::R8);
    }

    /// Formats and layouts cobble does not read are refused by name.
    #[test]
    fn unread_formats_and_layouts_are_named() {
        let levels = sample_levels(TexFormat::Bc4, 8, 8, 1);
        let msg = |bytes: &[u8]| parse(bytes).unwrap_err();
        let mut dds = write_dds(TexFormat::Bc4, 8, 8, &levels);
        dds[128..132].copy_from_slice(&95u32.to_le_bytes());
        assert!(msg(&dds).contains("BC6H"), "{}", msg(&dds));
        let mut dds = write_dds(TexFormat::Bc4, 8, 8, &levels);
        dds.drain(128..148);
        dds[84..88].copy_from_slice(b"BC5S");
        assert!(msg(&dds).contains("BC5_SNORM"));
        let mut dds = write_dds(TexFormat::Bc4, 8, 8, &levels);
        dds[112..116].copy_from_slice(&0x200u32.to_le_bytes());
        assert!(msg(&dds).contains("cube map"));
        let ktx = write_ktx2(TexFormat::Bc4, 8, 8, &levels);
        let mut k = ktx.clone();
        k[12..16].copy_from_slice(&147u32.to_le_bytes());
        assert!(msg(&k).contains("ETC2"));
        let mut k = ktx.clone();
        k[44..48].copy_from_slice(&1u32.to_le_bytes());
        assert!(msg(&k).contains("Basis Universal"));
        let mut k = ktx.clone();
        k[44..48].copy_from_slice(&2u32.to_le_bytes());
        assert!(msg(&k).contains("zstd"));
        let mut k = ktx.clone();
        k[12..16].copy_from_slice(&0u32.to_le_bytes());
        assert!(msg(&k).contains("UASTC"));
        let mut k = ktx.clone();
        k[32..36].copy_from_slice(&6u32.to_le_bytes());
        assert!(msg(&k).contains("single 2D"));
        let mut k = ktx;
        k[20..24].copy_from_slice(&(IMAGE_MAX_SIDE + 1).to_le_bytes());
        assert!(msg(&k).contains("larger"));
    }

    /// Every truncation and every single corrupted header byte gives an
    /// error or a texture that keeps the invariants, never a panic.
    #[test]
    fn truncated_and_corrupted_files_never_panic() {
        for format in [TexFormat::Bc5, TexFormat::R16] {
            let levels = sample_levels(format, 12, 8, 4);
            for bytes in [
                write_dds(format, 12, 8, &levels),
                write_ktx2(format, 12, 8, &levels),
            ] {
                for n in 0..bytes.len() {
                    assert!(parse(&bytes[..n]).is_err(), "{n} of {} bytes", bytes.len());
                }
                for at in 0..bytes.len().min(200) {
                    for v in [0u8, 1, 0x7f, 0xff] {
                        let mut b = bytes.clone();
                        b[at] = v;
                        if let Ok(t) = parse(&b) {
                            assert!(!t.levels.is_empty());
                            for (l, level) in t.levels.iter().enumerate() {
                                let (lw, lh) = level_size(t.width, t.height, l as u32);
                                assert_eq!(level.len(), t.format.level_bytes(lw, lh));
                            }
                        }
                    }
                }
            }
        }
    }
}
