//! Extra timeline semaphores, used to gate submissions on host or external
//! events, and the creation of the binary semaphores a swapchain owns
//! (`swapchain`). The device's own timeline, and the function that creates
//! every timeline, live in `device`, below this module.

use std::sync::Arc;

use ash::vk;

use crate::device::{create_timeline, Device, DeviceShared};
use crate::error::{CallExt, Result};

/// Creates a binary semaphore named `name`; its owner destroys it.
pub(crate) fn create_binary(device: &Device, name: &str) -> Result<vk::Semaphore> {
    let info = vk::SemaphoreCreateInfo::default();
    // SAFETY: the device is live.
    let raw =
        unsafe { device.shared.raw.create_semaphore(&info, None) }.call("vkCreateSemaphore")?;
    device.shared.set_name(raw, name);
    Ok(raw)
}

/// A timeline semaphore owned by cobble.
pub struct Semaphore {
    shared: Arc<DeviceShared>,
    raw: vk::Semaphore,
}

impl Semaphore {
    /// Creates a timeline semaphore at value 0.
    pub fn timeline(device: &Device, name: &str) -> Result<Self> {
        let raw = create_timeline(&device.shared.raw)?;
        device.shared.set_name(raw, name);
        Ok(Semaphore {
            shared: device.shared.clone(),
            raw,
        })
    }

    /// The raw semaphore handle.
    pub fn raw(&self) -> vk::Semaphore {
        self.raw
    }

    /// Signals `value` from the host.
    pub fn signal(&self, value: u64) -> Result<()> {
        let info = vk::SemaphoreSignalInfo::default()
            .semaphore(self.raw)
            .value(value);
        // SAFETY: live semaphore, value increases (caller's contract).
        unsafe { self.shared.raw.signal_semaphore(&info) }.call("vkSignalSemaphore")
    }
}

impl Drop for Semaphore {
    fn drop(&mut self) {
        // Semaphores may be waited on by in-flight work: wait for the device
        // timeline to pass everything submitted so far, then destroy.
        let value = self
            .shared
            .submitted
            .load(std::sync::atomic::Ordering::SeqCst);
        let sems = [self.shared.timeline];
        let values = [value];
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&sems)
            .values(&values);
        // SAFETY: live handles; after the wait no submission references `raw`.
        unsafe {
            let _ = self.shared.raw.wait_semaphores(&info, 60_000_000_000);
            self.shared.raw.destroy_semaphore(self.raw, None);
        }
    }
}
