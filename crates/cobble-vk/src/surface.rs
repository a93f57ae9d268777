//! A window's Vulkan surface (`VkSurfaceKHR`), made from raw window and
//! display handles through `ash-window`, and the queries a device and a
//! swapchain need about it.
//!
//! Invariants:
//! - The surface holds its `Instance` by `Arc`, so the instance outlives
//!   it; every [`Swapchain`] made on it holds the surface the same way, so
//!   the surface is destroyed only after its last swapchain.
//! - The window and display behind the handles outlive the surface (the
//!   caller's promise to [`Surface::new`]).
//!
//! [`Swapchain`]: crate::Swapchain

use std::ffi::CStr;
use std::sync::Arc;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use crate::error::{CallExt, Result, VkError};
use crate::instance::Instance;

/// A presentable surface of one window.
pub struct Surface {
    pub(crate) shared: Arc<SurfaceShared>,
}

pub(crate) struct SurfaceShared {
    pub(crate) instance: Arc<Instance>,
    pub(crate) loader: ash::khr::surface::Instance,
    pub(crate) raw: vk::SurfaceKHR,
}

impl Surface {
    /// The instance extensions a surface on `display` needs (for
    /// `InstanceDesc::extensions`): `VK_KHR_surface` and the platform's
    /// surface extension. Fails for a display kind Vulkan cannot present to.
    pub fn required_extensions(display: RawDisplayHandle) -> Result<Vec<&'static CStr>> {
        let names = ash_window::enumerate_required_extensions(display)
            .call("ash_window::enumerate_required_extensions")?;
        Ok(names
            .iter()
            // SAFETY: `ash-window` returns pointers to ash's `NAME`
            // constants: static, NUL-terminated strings.
            .map(|&p| unsafe { CStr::from_ptr(p) })
            .collect())
    }

    /// Creates a surface for `window` on `display`. Fails with
    /// [`VkError::Invalid`] when `instance` was created without
    /// [`Surface::required_extensions`] for `display`.
    ///
    /// # Safety
    /// `display` and `window` must be valid handles of one live window and
    /// its display connection, and both must outlive the surface and every
    /// swapchain made on it (each holds the surface alive).
    pub unsafe fn new(
        instance: &Arc<Instance>,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> Result<Surface> {
        let missing: Vec<String> = Self::required_extensions(display)?
            .into_iter()
            .filter(|e| !instance.has_extension(e))
            .map(|e| e.to_string_lossy().into_owned())
            .collect();
        if !missing.is_empty() {
            return Err(VkError::Invalid(format!(
                "the instance was created without {}: add \
                 Surface::required_extensions(display) to InstanceDesc::extensions",
                missing.join(", ")
            )));
        }
        // SAFETY: the extensions are enabled (checked above); the handles
        // are valid and outlive the surface (the caller's contract); the
        // surface is destroyed before the instance, which it holds.
        let raw = unsafe {
            ash_window::create_surface(&instance.entry, &instance.raw, display, window, None)
        }
        .call("vkCreateSurfaceKHR")?;
        Ok(Surface {
            shared: Arc::new(SurfaceShared {
                instance: instance.clone(),
                loader: ash::khr::surface::Instance::new(&instance.entry, &instance.raw),
                raw,
            }),
        })
    }

    /// The raw handle.
    pub fn raw(&self) -> vk::SurfaceKHR {
        self.shared.raw
    }

    /// The instance the surface belongs to.
    pub fn instance(&self) -> &Arc<Instance> {
        &self.shared.instance
    }

    /// Whether queue family `family` of `pd` can present to the surface.
    pub(crate) fn supports(&self, pd: vk::PhysicalDevice, family: u32) -> Result<bool> {
        self.shared.supports(pd, family)
    }
}

impl SurfaceShared {
    pub(crate) fn supports(&self, pd: vk::PhysicalDevice, family: u32) -> Result<bool> {
        // SAFETY: `pd` belongs to this surface's instance (the callers'
        // devices come from it) and the surface is live.
        unsafe {
            self.loader
                .get_physical_device_surface_support(pd, family, self.raw)
        }
        .call("vkGetPhysicalDeviceSurfaceSupportKHR")
    }

    pub(crate) fn capabilities(
        &self,
        pd: vk::PhysicalDevice,
    ) -> Result<vk::SurfaceCapabilitiesKHR> {
        // SAFETY: as for `supports`.
        unsafe {
            self.loader
                .get_physical_device_surface_capabilities(pd, self.raw)
        }
        .call("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")
    }

    pub(crate) fn formats(&self, pd: vk::PhysicalDevice) -> Result<Vec<vk::SurfaceFormatKHR>> {
        // SAFETY: as for `supports`.
        unsafe {
            self.loader
                .get_physical_device_surface_formats(pd, self.raw)
        }
        .call("vkGetPhysicalDeviceSurfaceFormatsKHR")
    }

    pub(crate) fn present_modes(&self, pd: vk::PhysicalDevice) -> Result<Vec<vk::PresentModeKHR>> {
        // SAFETY: as for `supports`.
        unsafe {
            self.loader
                .get_physical_device_surface_present_modes(pd, self.raw)
        }
        .call("vkGetPhysicalDeviceSurfacePresentModesKHR")
    }
}

impl Drop for SurfaceShared {
    fn drop(&mut self) {
        // SAFETY: the last swapchain on the surface held this `Arc` and is
        // gone, so none uses the surface; the instance is still alive.
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}
