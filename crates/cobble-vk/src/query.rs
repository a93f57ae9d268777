//! Timestamp query pools: GPU time per pass, in nanoseconds.

use std::sync::Arc;

use ash::vk;

use crate::device::{Device, DeviceShared, Garbage};
use crate::error::{CallExt, Result, VkError};

/// A pool of `count` timestamp queries.
pub struct TimestampPool {
    shared: Arc<DeviceShared>,
    raw: vk::QueryPool,
    count: u32,
    period_ns: f64,
}

impl TimestampPool {
    /// Creates a pool of `count` timestamp queries. Fails with [`VkError::Invalid`] when the
    /// device's graphics queue has no timestamps.
    pub fn new(device: &Device, name: &str, count: u32) -> Result<Self> {
        if !device.adapter().timestamps_on_graphics {
            return Err(VkError::Invalid(format!(
                "{} has no timestamps on its graphics queue",
                device.adapter().name
            )));
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: valid device.
        let raw = unsafe { device.shared.raw.create_query_pool(&info, None) }
            .call("vkCreateQueryPool")?;
        device.shared.set_name(raw, name);
        Ok(TimestampPool {
            shared: device.shared.clone(),
            raw,
            count,
            period_ns: device.adapter().timestamp_period_ns as f64,
        })
    }

    /// The raw query pool handle.
    pub fn raw(&self) -> vk::QueryPool {
        self.raw
    }
    /// Number of queries in the pool.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Every timestamp in nanoseconds (waits for availability). Call after
    /// the submission that wrote them has completed.
    pub fn read_ns(&self) -> Result<Vec<f64>> {
        let mut ticks = vec![0u64; self.count as usize];
        // SAFETY: every query was reset and written by a completed submission.
        unsafe {
            self.shared.raw.get_query_pool_results(
                self.raw,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .call("vkGetQueryPoolResults")?;
        Ok(ticks.iter().map(|t| *t as f64 * self.period_ns).collect())
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        self.shared.defer(Garbage::QueryPool(self.raw));
    }
}
