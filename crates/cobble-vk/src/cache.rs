//! The device's pipeline cache: one `VkPipelineCache` that every pipeline
//! cobble creates goes through, either cobble's own (made from data a
//! previous run saved, or empty) or one the host lends (an engine's own
//! cache, never destroyed by cobble).
//!
//! Invariants: data handed to Vulkan always starts with a
//! `VkPipelineCacheHeaderVersionOne` naming this device's vendor, device
//! and `pipelineCacheUUID` (anything else starts an empty cache instead,
//! so stale or foreign data never reaches the driver); the device's slot
//! holds at most one cache, and an owned one is destroyed when it is
//! replaced or the device is torn down.

use ash::vk;

use crate::device::{CacheSlot, Device};
use crate::error::{CallExt as _, Result};

/// Bytes of `VkPipelineCacheHeaderVersionOne`.
const VK_HEADER_BYTES: usize = 32;

/// Whether `data` starts with a Vulkan pipeline cache header (version
/// one) for this device: its vendor, device and `pipelineCacheUUID`.
pub fn data_matches(device: &Device, data: &[u8]) -> bool {
    let a = device.adapter();
    let word = |i: usize| {
        data.get(i * 4..i * 4 + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    data.len() >= VK_HEADER_BYTES
        && word(0).is_some_and(|n| n as usize >= VK_HEADER_BYTES && n as usize <= data.len())
        && word(1) == Some(vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32)
        && word(2) == Some(a.vendor_id)
        && word(3) == Some(a.device_id)
        && data[16..32] == a.pipeline_cache_uuid
}

impl Device {
    /// Gives the device a pipeline cache of its own, seeded with `initial`
    /// when that is cache data for this device (see [`data_matches`]),
    /// else empty; every pipeline created from now on goes through it.
    /// Returns whether `initial` was used. Replaces (and destroys, if it
    /// was cobble's) any cache the device had.
    pub fn create_pipeline_cache(&self, initial: &[u8]) -> Result<bool> {
        let used = data_matches(self, initial);
        let data: &[u8] = if used { initial } else { &[] };
        let info = vk::PipelineCacheCreateInfo::default().initial_data(data);
        // SAFETY: `data` outlives the call and is this device's cache data
        // (checked header) or empty.
        let handle = unsafe { self.shared.raw.create_pipeline_cache(&info, None) }
            .call("vkCreatePipelineCache")?;
        self.set_name(handle, "cobble pipeline cache");
        self.replace_cache(CacheSlot {
            handle,
            owned: true,
        });
        Ok(used)
    }

    /// Makes every pipeline created from now on go through the host's
    /// `cache`, which cobble never destroys; a null handle removes the
    /// device's cache.
    ///
    /// # Safety
    /// `cache` is null or a live pipeline cache of this `VkDevice` that
    /// outlives every pipeline creation of this device (in practice: the
    /// device and everything made from it).
    pub unsafe fn use_pipeline_cache(&self, cache: vk::PipelineCache) {
        self.replace_cache(CacheSlot {
            handle: cache,
            owned: false,
        });
    }

    /// The device's pipeline cache handle (null when it has none), for a
    /// host that saves it itself.
    pub fn pipeline_cache(&self) -> vk::PipelineCache {
        self.shared.pipeline_cache_handle()
    }

    /// The device's pipeline cache data (`vkGetPipelineCacheData`), to be
    /// saved and handed to [`Device::create_pipeline_cache`] next time;
    /// empty when the device has no cache.
    pub fn pipeline_cache_data(&self) -> Result<Vec<u8>> {
        let Ok(slot) = self.shared.pipeline_cache.lock() else {
            return Ok(Vec::new());
        };
        if slot.handle == vk::PipelineCache::null() {
            return Ok(Vec::new());
        }
        // SAFETY: a live cache of this device: the slot's lock, held here,
        // is what replacing or destroying it takes.
        unsafe { self.shared.raw.get_pipeline_cache_data(slot.handle) }
            .call("vkGetPipelineCacheData")
    }

    fn replace_cache(&self, new: CacheSlot) {
        if let Ok(mut slot) = self.shared.pipeline_cache.lock() {
            slot.release(&self.shared.raw);
            *slot = new;
        }
    }
}
