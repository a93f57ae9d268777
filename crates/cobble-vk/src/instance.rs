//! The Vulkan instance: loader, debug-utils messenger writing into this
//! instance's [`ValidationLog`], optional validation with synchronization
//! validation, and physical-device enumeration for `cobble info` and
//! adapter choice.
//!
//! An [`Instance`] is either cobble's own ([`Instance::new`]: it enables
//! `VK_EXT_debug_utils` and creates the messenger) or an engine's,
//! borrowed ([`Instance::borrowed`]): cobble then never destroys the
//! `VkInstance`, and uses debug utils (object names, labels, a messenger
//! of its own) only when the engine says it enabled the extension.
//!
//! Invariants: the messenger's user-data pointer is the `Arc<ValidationLog>`
//! held by the same `Instance`, and the messenger is destroyed before the
//! instance and before that `Arc` is released; the `VkInstance` is
//! destroyed only when `owned`.

use std::ffi::{c_void, CStr};
use std::sync::Arc;

use ash::vk;

use crate::conv;
use crate::error::{CallExt, Result, VkError};
use crate::validation::{Message, ValidationLog};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to create an instance.
#[derive(Clone, Debug, Default)]
pub struct InstanceDesc {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation.
    pub validation: bool,
    /// Extra instance extensions (e.g. surface extensions for a window).
    pub extensions: Vec<&'static CStr>,
}

impl InstanceDesc {
    /// Validation from the environment: `COBBLE_VALIDATION=1` turns it on.
    pub fn from_env() -> Self {
        let validation = std::env::var("COBBLE_VALIDATION")
            .map(|v| v != "0" && !v.is_empty())
            .unwrap_or(false);
        InstanceDesc {
            validation,
            extensions: Vec::new(),
        }
    }
}

/// Everything `cobble info` prints about one physical device.
#[derive(Clone, Debug)]
pub struct AdapterInfo {
    /// Position in `vkEnumeratePhysicalDevices` order (what `COBBLE_DEVICE` may name).
    pub index: usize,
    /// `deviceName` from the device properties.
    pub name: String,
    /// Discrete, integrated, virtual, CPU or other.
    pub device_type: vk::PhysicalDeviceType,
    /// Highest supported Vulkan version, packed as `VK_MAKE_API_VERSION`.
    pub api_version: u32,
    /// Driver version in the vendor's own packing.
    pub driver_version: u32,
    /// `driverInfo` of `VkPhysicalDeviceDriverProperties` (e.g. the Mesa version); empty when
    /// unreported.
    pub driver_name: String,
    /// Nanoseconds per timestamp tick (`timestampPeriod`).
    pub timestamp_period_ns: f32,
    /// Whether some graphics queue family has valid timestamp bits (needed by
    /// [`crate::TimestampPool`]).
    pub timestamps_on_graphics: bool,
    /// (feature name, present) for every feature cobble requires.
    pub features: Vec<(&'static str, bool)>,
    /// (size in bytes, device-local) per memory heap.
    pub heaps: Vec<(u64, bool)>,
    /// `maxImageDimension2D`: the largest width or height of a 2D image.
    pub max_image_dimension_2d: u32,
    /// `subPixelPrecisionBits`: the rasterizer snaps vertices to
    /// 1/2^bits of a pixel (Vulkan guarantees at least 4).
    pub sub_pixel_bits: u32,
    /// `vendorID` of the device properties.
    pub vendor_id: u32,
    /// `deviceID` of the device properties.
    pub device_id: u32,
    /// `pipelineCacheUUID`: pipeline cache data is valid only for a device
    /// and driver reporting the same one.
    pub pipeline_cache_uuid: [u8; 16],
    pub(crate) raw: vk::PhysicalDevice,
}

impl AdapterInfo {
    /// The raw physical device handle (for libraries that take it).
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.raw
    }

    /// True when every required feature is present and the API is ≥ 1.3.
    pub fn suitable(&self) -> bool {
        self.api_version >= vk::API_VERSION_1_3 && self.features.iter().all(|(_, ok)| *ok)
    }

    /// The first missing requirement, if any.
    pub fn missing(&self) -> Option<&'static str> {
        if self.api_version < vk::API_VERSION_1_3 {
            return Some("Vulkan 1.3");
        }
        self.features.iter().find(|(_, ok)| !*ok).map(|(n, _)| *n)
    }

    /// Every requirement cobble checks on a physical device: API ≥ 1.3,
    /// the features `dynamicRendering`, `synchronization2`,
    /// `timelineSemaphore`, `shaderDemoteToHelperInvocation`,
    /// `samplerAnisotropy`, and the extension `VK_KHR_push_descriptor`.
    /// Fails with [`VkError::MissingFeature`] naming the first one missing
    /// (`what` is "API version", "extension" or "feature").
    pub fn check(&self) -> Result<()> {
        match self.missing() {
            None => Ok(()),
            Some(name) => Err(VkError::MissingFeature {
                device: self.name.clone(),
                what: if name == "Vulkan 1.3" {
                    "API version"
                } else if name.starts_with("VK_") {
                    "extension"
                } else {
                    "feature"
                },
                name,
            }),
        }
    }

    /// "major.minor.patch" of the API version.
    pub fn api_string(&self) -> String {
        conv::version_string(self.api_version)
    }

    /// Preference rank for adapter choice: discrete > integrated > virtual > CPU.
    fn rank(&self) -> u32 {
        match self.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        }
    }
}

/// Required device extensions (beyond Vulkan 1.3 core).
pub(crate) const DEVICE_EXTENSIONS: &[&CStr] = &[ash::khr::push_descriptor::NAME];

/// Owner of the loader, the `VkInstance` and its messenger.
pub struct Instance {
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    /// `None` when debug utils are not enabled (a borrowed instance
    /// without them): then nothing is named or labelled and no messenger
    /// exists.
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Instance>,
    /// Null when there is no messenger.
    messenger: vk::DebugUtilsMessengerEXT,
    log: Arc<ValidationLog>,
    validation: bool,
    /// The extensions of `InstanceDesc::extensions` (debug utils aside).
    extensions: Vec<&'static CStr>,
    /// Whether cobble created the `VkInstance` (and destroys it).
    owned: bool,
}

unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `user` is the `ValidationLog` owned by the Instance that owns
    // this messenger (see the module invariant); `data` is valid for the
    // duration of the callback per the Vulkan spec.
    let (log, data) = unsafe { (&*(user as *const ValidationLog), &*data) };
    let cstr = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-null strings from the layer are NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    log.push(Message {
        severity: conv::severity(severity),
        id_name: cstr(data.p_message_id_name),
        text: cstr(data.p_message),
    });
    vk::FALSE
}

/// The messenger cobble creates: errors and warnings of every type, into
/// `log` (which must outlive the messenger).
fn messenger_info(log: &Arc<ValidationLog>) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(messenger_callback))
        .user_data(Arc::as_ptr(log) as *mut c_void)
}

/// Loads the Vulkan library, turning failure into an install hint.
pub fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading the system loader runs its initialisers; nothing else
    // in this process depends on the loader's global state.
    unsafe { ash::Entry::load() }.map_err(|e| VkError::NoLoader(e.to_string()))
}

/// Fails unless the loader of `entry` speaks Vulkan 1.3.
fn check_loader_version(entry: &ash::Entry) -> Result<()> {
    // SAFETY: plain query on a loaded entry.
    let version = unsafe { entry.try_enumerate_instance_version() }
        .call("vkEnumerateInstanceVersion")?
        .unwrap_or(vk::API_VERSION_1_0);
    if version < vk::API_VERSION_1_3 {
        return Err(VkError::NoSuitableDevice(format!(
            "the Vulkan loader is {}.{}, cobble needs 1.3",
            vk::api_version_major(version),
            vk::api_version_minor(version)
        )));
    }
    Ok(())
}

impl Instance {
    /// Creates an instance. Fails with an install hint when the loader or
    /// the validation layer is missing.
    pub fn new(desc: &InstanceDesc) -> Result<Self> {
        let entry = load_entry()?;
        check_loader_version(&entry)?;
        // SAFETY: plain query.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .call("vkEnumerateInstanceLayerProperties")?;
        let has_layer = layers
            .iter()
            .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
        if desc.validation && !has_layer {
            return Err(VkError::NoValidationLayer);
        }

        let log = Arc::new(ValidationLog::default());
        let mut messenger_info = messenger_info(&log);

        let app = vk::ApplicationInfo::default()
            .application_name(c"cobble")
            .engine_name(c"cobble")
            .api_version(vk::API_VERSION_1_3);
        let mut exts: Vec<*const std::ffi::c_char> = vec![ash::ext::debug_utils::NAME.as_ptr()];
        exts.extend(desc.extensions.iter().map(|e| e.as_ptr()));
        let layer_ptrs = [VALIDATION_LAYER.as_ptr()];
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_extension_names(&exts)
            .push_next(&mut messenger_info);
        if desc.validation {
            // VK_EXT_validation_features is provided by the layer itself, so
            // it is chained only when the layer is enabled.
            info = info
                .enabled_layer_names(&layer_ptrs)
                .push_next(&mut features);
        }
        // SAFETY: every pointer in `info` outlives the call.
        let raw = match unsafe { entry.create_instance(&info, None) } {
            Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => {
                return Err(VkError::NoDriver(
                    "vkCreateInstance: ERROR_INCOMPATIBLE_DRIVER".into(),
                ))
            }
            created => created.call("vkCreateInstance")?,
        };
        let debug_utils = ash::ext::debug_utils::Instance::new(&entry, &raw);
        // SAFETY: `messenger_info`'s user data points at `log`, which this
        // Instance keeps alive until after the messenger is destroyed.
        let messenger = unsafe { debug_utils.create_debug_utils_messenger(&messenger_info, None) }
            .call("vkCreateDebugUtilsMessengerEXT")
            // SAFETY: nothing was created from the instance yet.
            .inspect_err(|_| unsafe { raw.destroy_instance(None) })?;
        Ok(Instance {
            entry,
            raw,
            debug_utils: Some(debug_utils),
            messenger,
            log,
            validation: desc.validation,
            extensions: desc.extensions.clone(),
            owned: true,
        })
    }

    /// Wraps an engine's instance. cobble never destroys it: dropping the
    /// wrapper destroys only what cobble created (its messenger).
    ///
    /// `debug_utils` says whether the engine enabled `VK_EXT_debug_utils`
    /// on `instance`. With it, cobble names its objects, labels its
    /// command regions and creates a messenger of its own (errors and
    /// warnings) writing into [`Instance::log`], so a validation layer the
    /// engine enabled is counted there; without it, cobble uses no debug
    /// utils function at all and the log stays empty.
    ///
    /// Checked here: the loader's instance version is at least 1.3.
    ///
    /// # Safety
    /// `instance` must have been created from `entry` with
    /// `apiVersion` ≥ 1.3, with `VK_EXT_debug_utils` enabled if
    /// `debug_utils` is true, and must outlive this wrapper and every
    /// `Device` made from it (destroy it only after dropping every cobble
    /// object). [`Instance::validation`] reports false: whether a layer is
    /// enabled is the engine's business.
    pub unsafe fn borrowed(
        entry: ash::Entry,
        instance: ash::Instance,
        debug_utils: bool,
    ) -> Result<Self> {
        check_loader_version(&entry)?;
        let log = Arc::new(ValidationLog::default());
        let (utils, messenger) = if debug_utils {
            let utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = messenger_info(&log);
            // SAFETY: the extension is enabled (caller's contract); the
            // user data points at `log`, which this Instance keeps alive
            // until after the messenger is destroyed.
            let messenger = unsafe { utils.create_debug_utils_messenger(&info, None) }
                .call("vkCreateDebugUtilsMessengerEXT")?;
            (Some(utils), messenger)
        } else {
            (None, vk::DebugUtilsMessengerEXT::null())
        };
        Ok(Instance {
            entry,
            raw: instance,
            debug_utils: utils,
            messenger,
            log,
            validation: false,
            extensions: Vec::new(),
            owned: false,
        })
    }

    /// Whether cobble created the `VkInstance` (and will destroy it).
    pub fn owned(&self) -> bool {
        self.owned
    }

    /// Whether debug utils are in use (always for an owned instance).
    pub fn debug_utils(&self) -> bool {
        self.debug_utils.is_some()
    }

    /// What cobble needs to know about `physical_device` (which must
    /// belong to this instance), with the requirements checked by
    /// [`AdapterInfo::check`]. Fails when the device is not among this
    /// instance's.
    pub fn adapter_of(&self, physical_device: vk::PhysicalDevice) -> Result<AdapterInfo> {
        // SAFETY: plain query on a live instance.
        let devices =
            unsafe { self.raw.enumerate_physical_devices() }.call("vkEnumeratePhysicalDevices")?;
        let index = devices
            .iter()
            .position(|pd| *pd == physical_device)
            .ok_or_else(|| {
                VkError::Invalid(format!(
                    "physical device {physical_device:?} is not one of this instance's"
                ))
            })?;
        Ok(self.adapter_info(index, physical_device))
    }

    /// Escape hatch for libraries that take raw handles (a UI renderer's
    /// allocator).
    ///
    /// # Safety
    /// The caller must not destroy the instance or objects cobble owns.
    pub unsafe fn raw(&self) -> &ash::Instance {
        &self.raw
    }

    /// The log the messenger writes into.
    pub fn log(&self) -> &Arc<ValidationLog> {
        &self.log
    }

    /// Whether `name` was among the extensions the instance was created with.
    pub fn has_extension(&self, name: &CStr) -> bool {
        self.extensions.contains(&name)
    }

    /// Whether the validation layer is enabled.
    pub fn validation(&self) -> bool {
        self.validation
    }

    /// The loader's instance version as "major.minor.patch".
    pub fn loader_version(&self) -> String {
        // SAFETY: plain query.
        let v = unsafe { self.entry.try_enumerate_instance_version() }
            .ok()
            .flatten()
            .unwrap_or(vk::API_VERSION_1_0);
        conv::version_string(v)
    }

    /// Every physical device with what cobble needs to know about it.
    pub fn adapters(&self) -> Result<Vec<AdapterInfo>> {
        // SAFETY: plain query on a live instance.
        let devices =
            unsafe { self.raw.enumerate_physical_devices() }.call("vkEnumeratePhysicalDevices")?;
        if devices.is_empty() {
            return Err(VkError::NoDriver(
                "vkEnumeratePhysicalDevices returned no devices".into(),
            ));
        }
        Ok(devices
            .into_iter()
            .enumerate()
            .map(|(index, pd)| self.adapter_info(index, pd))
            .collect())
    }

    fn adapter_info(&self, index: usize, pd: vk::PhysicalDevice) -> AdapterInfo {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default()
            .push_next(&mut f12)
            .push_next(&mut f13);
        // SAFETY: `pd` comes from this instance; the chains are well formed.
        let (exts, mem, queues) = unsafe {
            self.raw.get_physical_device_properties2(pd, &mut props2);
            self.raw.get_physical_device_features2(pd, &mut f2);
            (
                self.raw
                    .enumerate_device_extension_properties(pd)
                    .unwrap_or_default(),
                self.raw.get_physical_device_memory_properties(pd),
                self.raw.get_physical_device_queue_family_properties(pd),
            )
        };
        let props = props2.properties;
        let has_ext = |name: &CStr| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().ok() == Some(name))
        };
        let f2 = f2.features;
        let features = vec![
            ("dynamicRendering", f13.dynamic_rendering == vk::TRUE),
            ("synchronization2", f13.synchronization2 == vk::TRUE),
            ("timelineSemaphore", f12.timeline_semaphore == vk::TRUE),
            (
                "shaderDemoteToHelperInvocation",
                f13.shader_demote_to_helper_invocation == vk::TRUE,
            ),
            ("samplerAnisotropy", f2.sampler_anisotropy == vk::TRUE),
            (
                "VK_KHR_push_descriptor",
                has_ext(ash::khr::push_descriptor::NAME),
            ),
        ];
        let heaps = mem.memory_heaps[..mem.memory_heap_count as usize]
            .iter()
            .map(|h| (h.size, h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL)))
            .collect();
        let timestamps_on_graphics = queues.iter().any(|q| {
            q.queue_flags.contains(vk::QueueFlags::GRAPHICS) && q.timestamp_valid_bits > 0
        });
        AdapterInfo {
            index,
            name: props
                .device_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            device_type: props.device_type,
            api_version: props.api_version,
            driver_version: props.driver_version,
            driver_name: driver
                .driver_info_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            timestamp_period_ns: props.limits.timestamp_period,
            timestamps_on_graphics,
            features,
            heaps,
            max_image_dimension_2d: props.limits.max_image_dimension2_d,
            sub_pixel_bits: props.limits.sub_pixel_precision_bits,
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            pipeline_cache_uuid: props.pipeline_cache_uuid,
            raw: pd,
        }
    }

    /// Chooses an adapter: `COBBLE_DEVICE` (index or case-insensitive name
    /// substring) if set, else the best suitable by type
    /// (discrete > integrated > CPU).
    pub fn choose_adapter(&self) -> Result<AdapterInfo> {
        let adapters = self.adapters()?;
        let names = adapters
            .iter()
            .map(|a| format!("{}: {}", a.index, a.name))
            .collect::<Vec<_>>()
            .join(", ");
        if let Ok(want) = std::env::var("COBBLE_DEVICE") {
            let found = match want.parse::<usize>() {
                Ok(i) => adapters.iter().find(|a| a.index == i),
                Err(_) => adapters
                    .iter()
                    .find(|a| a.name.to_lowercase().contains(&want.to_lowercase())),
            };
            let a = found.ok_or_else(|| VkError::DeviceNotFound(want.clone(), names))?;
            a.check()?;
            return Ok(a.clone());
        }
        let mut suitable: Vec<&AdapterInfo> = adapters.iter().filter(|a| a.suitable()).collect();
        suitable.sort_by_key(|a| (a.rank(), a.index));
        match suitable.first() {
            Some(a) => Ok((*a).clone()),
            None => {
                let a = &adapters[0];
                a.check()?;
                Err(VkError::NoSuitableDevice(a.name.clone()))
            }
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: devices created from this instance hold an Arc to it and
        // are therefore already gone; the messenger goes before the
        // instance, which is destroyed only if cobble created it.
        unsafe {
            if let Some(utils) = &self.debug_utils {
                if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                    utils.destroy_debug_utils_messenger(self.messenger, None);
                }
            }
            if self.owned {
                self.raw.destroy_instance(None);
            }
        }
    }
}
