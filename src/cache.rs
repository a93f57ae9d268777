//! cobble's envelope for pipeline cache data kept between runs: a header
//! that says which device, driver and shaders the data was made for, its
//! length and a checksum, then the driver's data
//! (`Device::pipeline_cache_data`). Files are the host's business (the
//! CLI keeps one in the user's cache directory); this module only wraps
//! and checks bytes.
//!
//! Invariant: [`unwrap_pipeline_cache`] returns data only when every
//! header field matches this device and this build's SPIR-V and the
//! checksum holds; anything else (another GPU or driver, a rebuilt
//! shader set, a truncated or corrupt file, not a cache at all) is a
//! [`StaleCache`] reason, and the caller starts with an empty cache.
//! Nothing here panics on any input.

use cobble_vk::Device;

use crate::shaders;

/// The first bytes of every file.
const MAGIC: &[u8; 8] = b"COBBLEPC";
/// The envelope's format.
const VERSION: u32 = 1;
/// Bytes before the data: magic, version, vendor, device, driver version,
/// pipeline cache UUID, SPIR-V hash, data length, checksum.
const HEADER: usize = 8 + 4 * 4 + 16 + 8 + 8 + 8;

/// Why saved cache data was not used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StaleCache {
    /// The bytes do not start with cobble's header.
    #[error("not a cobble pipeline cache")]
    NotCobble,
    /// Written by another version of the envelope.
    #[error("envelope version {0}, this build writes {VERSION}")]
    Version(u32),
    /// Made on another GPU or driver (vendor, device, driver version or
    /// `pipelineCacheUUID` differ).
    #[error("made on another device or driver")]
    OtherDevice,
    /// Made for another build's shaders.
    #[error("made for another build's shaders")]
    OtherShaders,
    /// Shorter (or longer) than its header says.
    #[error("{have} bytes of data where the header says {want}")]
    Length {
        /// Data bytes present.
        have: u64,
        /// Data bytes the header promises.
        want: u64,
    },
    /// The data's checksum does not match the header's.
    #[error("checksum mismatch (corrupt data)")]
    Checksum,
}

/// FNV-1a, 64 bits.
fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

/// A hash of every SPIR-V module this build embeds (a cache made for other
/// shaders holds nothing this build can use).
pub fn spirv_hash() -> u64 {
    static HASH: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *HASH.get_or_init(|| {
        shaders::MODULES
            .iter()
            .fold(FNV_START, |h, m| fnv(m.spirv, fnv(m.name.as_bytes(), h)))
    })
}

/// The header fields that identify the device and the build.
fn identity(device: &Device) -> Vec<u8> {
    let a = device.adapter();
    let mut v = Vec::with_capacity(HEADER);
    v.extend_from_slice(MAGIC);
    v.extend_from_slice(&VERSION.to_le_bytes());
    for w in [a.vendor_id, a.device_id, a.driver_version] {
        v.extend_from_slice(&w.to_le_bytes());
    }
    v.extend_from_slice(&a.pipeline_cache_uuid);
    v.extend_from_slice(&spirv_hash().to_le_bytes());
    v
}

/// `data` (from `Device::pipeline_cache_data` on `device`) behind cobble's
/// header, ready to be written to a file.
pub fn wrap_pipeline_cache(device: &Device, data: &[u8]) -> Vec<u8> {
    let mut v = identity(device);
    v.extend_from_slice(&(data.len() as u64).to_le_bytes());
    v.extend_from_slice(&fnv(data, FNV_START).to_le_bytes());
    v.extend_from_slice(data);
    v
}

/// The driver's data inside `bytes` (a file [`wrap_pipeline_cache`]
/// wrote), if it was made on this device and driver for this build and is
/// whole; else why not.
pub fn unwrap_pipeline_cache<'a>(device: &Device, bytes: &'a [u8]) -> Result<&'a [u8], StaleCache> {
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(StaleCache::NotCobble);
    }
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap_or_default());
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap_or_default());
    if version != VERSION {
        return Err(StaleCache::Version(version));
    }
    let id = identity(device);
    let hash_at = id.len() - 8;
    if bytes[12..hash_at] != id[12..hash_at] {
        return Err(StaleCache::OtherDevice);
    }
    if bytes[hash_at..id.len()] != id[hash_at..] {
        return Err(StaleCache::OtherShaders);
    }
    let (want, sum) = (u64_at(id.len()), u64_at(id.len() + 8));
    let data = &bytes[HEADER..];
    if data.len() as u64 != want {
        return Err(StaleCache::Length {
            have: data.len() as u64,
            want,
        });
    }
    if fnv(data, FNV_START) != sum {
        return Err(StaleCache::Checksum);
    }
    Ok(data)
}
