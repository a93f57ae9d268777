//! The logical device: one graphics+compute queue, the memory allocator, a
//! timeline semaphore that orders every submission, and the deferred
//! destruction queue. A device made with [`Device::with_surface`] also
//! enables `VK_KHR_swapchain`, on a queue family that can present.
//!
//! A device is cobble's own ([`Device::new`], [`Device::with_adapter`],
//! [`Device::with_surface`]) or an engine's, borrowed
//! ([`Device::borrowed`]): then cobble creates its allocator, timeline
//! semaphore and pools on the engine's `VkDevice` and, on drop, destroys
//! those and nothing else (docs/engine-integration.md).
//!
//! Invariants:
//! - Every submission signals the device timeline with the next value; a
//!   resource dropped by its owner is queued with the last *submitted*
//!   value and destroyed only once the timeline's completed value reaches
//!   it (docs/architecture.md, "Object model and ownership"). Only device
//!   teardown destroys immediately, after `vkDeviceWaitIdle`.
//! - All allocations are freed and the allocator dropped before
//!   `vkDestroyDevice`; the instance outlives the device (it is held by
//!   `Arc`). `vkDestroyDevice` is called only when `owned`.
//! - Only this crate calls `ash::Device` functions; `raw()` is the escape
//!   hatch for engine integration.
//! - Every use of the queue (submission, presentation, waiting for idle)
//!   holds the submit lock (`DeviceShared::lock_queue`).

use std::ffi::CString;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use ash::vk::Handle;
use gpu_allocator::vulkan::{Allocation, Allocator, AllocatorCreateDesc};

use crate::conv;
use crate::error::{CallExt, Result, VkError};
use crate::instance::{AdapterInfo, Instance, InstanceDesc, DEVICE_EXTENSIONS};
use crate::surface::Surface;
use crate::types::ImageDesc;
use crate::validation::ValidationLog;

/// A handle queued for destruction once the GPU passes `value`.
pub(crate) enum Garbage {
    /// A buffer and its memory (`None` when allocation failed).
    Buffer(vk::Buffer, Option<Allocation>),
    /// An image cobble owns and its memory (`None` when allocation failed).
    Image(vk::Image, Option<Allocation>),
    ImageView(vk::ImageView),
    Sampler(vk::Sampler),
    Pipeline(vk::Pipeline),
    PipelineLayout(vk::PipelineLayout),
    DescriptorSetLayout(vk::DescriptorSetLayout),
    CommandPool(vk::CommandPool),
    QueryPool(vk::QueryPool),
}

pub(crate) struct DeviceShared {
    pub(crate) instance: Arc<Instance>,
    pub(crate) adapter: AdapterInfo,
    pub(crate) raw: ash::Device,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    pub(crate) allocator: Mutex<Option<Allocator>>,
    /// Allocations made through `allocator` so far (never decreases).
    pub(crate) allocations: AtomicU64,
    /// `None` when the instance has no debug utils (names and labels are
    /// then skipped).
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Device>,
    pub(crate) push_descriptor: ash::khr::push_descriptor::Device,
    /// `VK_KHR_swapchain`, for devices made with [`Device::with_surface`].
    pub(crate) swapchain: Option<ash::khr::swapchain::Device>,
    pub(crate) timeline: vk::Semaphore,
    /// Serialises every use of the queue (submission, presentation, waits
    /// for idle) and the timeline's next value.
    pub(crate) submit_lock: Mutex<()>,
    pub(crate) submitted: AtomicU64,
    pub(crate) garbage: Mutex<Vec<(u64, Garbage)>>,
    /// Whether cobble created the `VkDevice` (and destroys it).
    pub(crate) owned: bool,
    /// `textureCompressionBC` was enabled (by cobble, on its own device).
    /// (Set once, right after creation.)
    pub(crate) bc: AtomicBool,
    /// The pipeline cache every pipeline is created with (null: none);
    /// set through `cache`'s methods of [`Device`].
    pub(crate) pipeline_cache: Mutex<CacheSlot>,
}

/// The device's pipeline cache: a handle (null for none) and whether
/// cobble created it (and destroys it) or the host lent it.
#[derive(Default)]
pub(crate) struct CacheSlot {
    pub(crate) handle: vk::PipelineCache,
    pub(crate) owned: bool,
}

impl CacheSlot {
    /// Destroys the cache if cobble owns it and empties the slot.
    pub(crate) fn release(&mut self, raw: &ash::Device) {
        if self.owned && self.handle != vk::PipelineCache::null() {
            // SAFETY: cobble's own cache; pipeline creation holds the slot's
            // lock, so nothing uses it meanwhile.
            unsafe { raw.destroy_pipeline_cache(self.handle, None) };
        }
        *self = CacheSlot::default();
    }
}

/// A position on the device timeline: the value one submission signals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct SubmitIndex(pub u64);

/// The logical device. Cheap to clone (an `Arc`).
#[derive(Clone)]
pub struct Device {
    pub(crate) shared: Arc<DeviceShared>,
}

impl Device {
    /// Creates an instance from `desc` and a device on the chosen adapter.
    pub fn new(desc: &InstanceDesc) -> Result<Self> {
        let instance = Arc::new(Instance::new(desc)?);
        let adapter = instance.choose_adapter()?;
        Self::with_adapter(instance, adapter)
    }

    /// Creates a device on a specific adapter of `instance`.
    pub fn with_adapter(instance: Arc<Instance>, adapter: AdapterInfo) -> Result<Self> {
        Self::create(instance, adapter, None)
    }

    /// Creates a device on `adapter` that can present to `surface` (and to
    /// other surfaces its queue family supports): `VK_KHR_swapchain` is
    /// enabled besides cobble's other extensions, and the queue is the
    /// first graphics+compute family that can present to `surface`. Fails
    /// naming what is missing: the extension, or such a queue family.
    /// `surface` must come from `instance`.
    pub fn with_surface(
        instance: Arc<Instance>,
        adapter: AdapterInfo,
        surface: &Surface,
    ) -> Result<Self> {
        Self::create(instance, adapter, Some(surface))
    }

    /// Wraps an engine's device so cobble can work on it.
    ///
    /// Checked here, with an error naming what is missing: the physical
    /// device belongs to `instance`, its API version is at least 1.3, it
    /// supports every feature and extension cobble needs
    /// ([`AdapterInfo::check`]), and `queue_family` exists and supports
    /// graphics and compute. Whether the features and extensions were
    /// *enabled* on `device` cannot be queried: that is the caller's part
    /// of the contract below.
    ///
    /// cobble creates its allocator (`gpu-allocator`), its timeline
    /// semaphore ([`Device::timeline_semaphore`]), and later its command
    /// pools, resources and pipelines on `device`. Dropping the last clone
    /// waits for cobble's timeline, destroys all of those, and never calls
    /// `vkDestroyDevice` or `vkDeviceWaitIdle`.
    ///
    /// # Safety
    /// - `device` was created from `physical_device` of `instance`'s
    ///   `VkInstance` with API 1.3 and these enabled: the Vulkan 1.3
    ///   features `dynamicRendering`, `synchronization2` and
    ///   `shaderDemoteToHelperInvocation`, the Vulkan 1.2 feature
    ///   `timelineSemaphore`, the core feature `samplerAnisotropy`, and
    ///   the extension `VK_KHR_push_descriptor`.
    /// - `queue` is a queue of `queue_family` on `device`. cobble submits
    ///   to it (uploads, [`crate::CommandBuffer::submit`]) holding only its
    ///   own lock: the engine must not use the queue from another thread
    ///   while a cobble call that submits or waits is running.
    /// - `device` outlives every cobble object made from this `Device`;
    ///   before dropping a cobble object the engine's submissions that use
    ///   it must have completed (cobble's deferred destruction follows
    ///   only its own timeline, not the engine's submissions).
    pub unsafe fn borrowed(
        instance: Arc<Instance>,
        physical_device: vk::PhysicalDevice,
        device: ash::Device,
        queue_family: u32,
        queue: vk::Queue,
    ) -> Result<Self> {
        let adapter = instance.adapter_of(physical_device)?;
        adapter.check()?;
        // SAFETY: `physical_device` belongs to `instance` (checked above).
        let families = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(physical_device)
        };
        let flags = families
            .get(queue_family as usize)
            .map(|f| f.queue_flags)
            .ok_or_else(|| {
                VkError::Invalid(format!(
                    "queue family {queue_family} of {} (it has {})",
                    adapter.name,
                    families.len()
                ))
            })?;
        if !flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE) {
            return Err(VkError::NoSuitableDevice(format!(
                "{}: queue family {queue_family} lacks graphics+compute ({flags:?})",
                adapter.name
            )));
        }
        Self::finish(instance, adapter, device, queue, queue_family, None, false)
    }

    fn create(
        instance: Arc<Instance>,
        adapter: AdapterInfo,
        surface: Option<&Surface>,
    ) -> Result<Self> {
        adapter.check()?;
        let pd = adapter.raw;
        // SAFETY: `pd` belongs to `instance`.
        let families = unsafe { instance.raw.get_physical_device_queue_family_properties(pd) };
        let graphics: Vec<u32> = (0u32..)
            .zip(&families)
            .filter(|(_, q)| {
                q.queue_flags
                    .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
            })
            .map(|(i, _)| i)
            .collect();
        if graphics.is_empty() {
            return Err(VkError::NoSuitableDevice(format!(
                "{} has no graphics+compute queue",
                adapter.name
            )));
        }
        let mut exts: Vec<_> = DEVICE_EXTENSIONS.iter().map(|e| e.as_ptr()).collect();
        let queue_family = match surface {
            None => graphics[0],
            Some(surface) => {
                if !Arc::ptr_eq(surface.instance(), &instance) {
                    return Err(VkError::Invalid(
                        "the surface belongs to another instance than the device".into(),
                    ));
                }
                // SAFETY: `pd` belongs to `instance`.
                let available = unsafe { instance.raw.enumerate_device_extension_properties(pd) }
                    .call("vkEnumerateDeviceExtensionProperties")?;
                let swapchain = ash::khr::swapchain::NAME;
                if !available
                    .iter()
                    .any(|e| e.extension_name_as_c_str().ok() == Some(swapchain))
                {
                    return Err(VkError::MissingFeature {
                        device: adapter.name.clone(),
                        what: "extension",
                        name: "VK_KHR_swapchain",
                    });
                }
                exts.push(swapchain.as_ptr());
                let mut presenting = None;
                for &family in &graphics {
                    if surface.supports(pd, family)? {
                        presenting = Some(family);
                        break;
                    }
                }
                presenting.ok_or_else(|| {
                    VkError::NoSuitableDevice(format!(
                        "{}: no graphics+compute queue family (of {graphics:?}) can present \
                         to the surface (vkGetPhysicalDeviceSurfaceSupportKHR)",
                        adapter.name
                    ))
                })?
            }
        };
        let priorities = [1.0f32];
        let queue_infos = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(true);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .shader_demote_to_helper_invocation(true);
        // Block-compressed textures where the device has them (materials
        // with `compression = "bc"`; optional).
        // SAFETY: `pd` belongs to `instance`.
        let bc = unsafe { instance.raw.get_physical_device_features(pd) }.texture_compression_bc
            == vk::TRUE;
        let base = vk::PhysicalDeviceFeatures::default()
            .sampler_anisotropy(true)
            .texture_compression_bc(bc);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_infos)
            .enabled_extension_names(&exts)
            .enabled_features(&base)
            .push_next(&mut f12)
            .push_next(&mut f13);
        // SAFETY: features were checked present on `pd`; pointers outlive the call.
        let raw = unsafe { instance.raw.create_device(pd, &info, None) }.call("vkCreateDevice")?;
        // SAFETY: queue 0 of a family we created.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        let device = Self::finish(instance, adapter, raw, queue, queue_family, surface, true)?;
        device.shared.bc.store(bc, Ordering::Relaxed);
        Ok(device)
    }

    /// Creates cobble's timeline and allocator on `raw` and the device
    /// wrapper; on failure destroys what it created (and `raw` if `owned`).
    fn finish(
        instance: Arc<Instance>,
        adapter: AdapterInfo,
        raw: ash::Device,
        queue: vk::Queue,
        queue_family: u32,
        surface: Option<&Surface>,
        owned: bool,
    ) -> Result<Self> {
        let pd = adapter.raw;
        let timeline = create_timeline(&raw).inspect_err(|_| {
            if owned {
                // SAFETY: nothing else was created on this device.
                unsafe { raw.destroy_device(None) }
            }
        })?;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: pd,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: only the semaphore was created.
                unsafe {
                    raw.destroy_semaphore(timeline, None);
                    if owned {
                        raw.destroy_device(None);
                    }
                }
                return Err(VkError::Alloc {
                    name: "allocator".into(),
                    source,
                });
            }
        };
        let debug_utils = instance
            .debug_utils
            .is_some()
            .then(|| ash::ext::debug_utils::Device::new(&instance.raw, &raw));
        let push_descriptor = ash::khr::push_descriptor::Device::new(&instance.raw, &raw);
        let swapchain = surface.map(|_| ash::khr::swapchain::Device::new(&instance.raw, &raw));
        let device = Device {
            shared: Arc::new(DeviceShared {
                instance,
                adapter,
                raw,
                queue,
                queue_family,
                allocator: Mutex::new(Some(allocator)),
                allocations: AtomicU64::new(0),
                debug_utils,
                push_descriptor,
                swapchain,
                timeline,
                submit_lock: Mutex::new(()),
                submitted: AtomicU64::new(0),
                garbage: Mutex::new(Vec::new()),
                pipeline_cache: Mutex::new(Default::default()),
                owned,
                bc: AtomicBool::new(false),
            }),
        };
        device.set_name(device.shared.timeline, "device timeline");
        device.set_name(device.shared.queue, "main queue");
        Ok(device)
    }

    /// Whether block-compressed (BC1–BC7) textures may be used: cobble
    /// enabled `textureCompressionBC` on its own device where the adapter
    /// has it. A borrowed device answers false (whether the engine enabled
    /// the feature cannot be queried).
    pub fn texture_compression_bc(&self) -> bool {
        self.shared.bc.load(Ordering::Relaxed)
    }

    /// Whether cobble created the `VkDevice` (and will destroy it).
    pub fn owned(&self) -> bool {
        self.shared.owned
    }

    /// The device timeline semaphore: every cobble submission signals its
    /// next value (the [`SubmitIndex`] it returns). An engine may wait on
    /// it in its own submissions (e.g. at `ALL_COMMANDS` for the value of
    /// an upload) or on the host; it must never signal it or destroy it.
    pub fn timeline_semaphore(&self) -> vk::Semaphore {
        self.shared.timeline
    }

    /// The adapter this device runs on.
    pub fn adapter(&self) -> &AdapterInfo {
        &self.shared.adapter
    }

    /// The instance's validation log.
    pub fn log(&self) -> &Arc<ValidationLog> {
        self.shared.instance.log()
    }

    /// The instance.
    pub fn instance(&self) -> &Arc<Instance> {
        &self.shared.instance
    }

    /// Escape hatch for engine integration: the raw `ash::Device`.
    ///
    /// # Safety
    /// The caller must not destroy objects owned by cobble and must
    /// externally synchronise queue access with cobble's submissions.
    pub unsafe fn raw(&self) -> &ash::Device {
        &self.shared.raw
    }

    /// The queue family of cobble's one queue (for a caller's command
    /// pools).
    pub fn queue_family(&self) -> u32 {
        self.shared.queue_family
    }

    /// Runs `f` with the raw queue while holding the submission lock, so
    /// a library submitting on its own (a UI renderer uploading its
    /// textures) is externally synchronised with cobble's submissions and
    /// presents.
    ///
    /// # Safety
    /// Work `f` submits is not ordered on cobble's timeline: `f` must
    /// wait for it (e.g. `vkQueueWaitIdle`) before returning, and not
    /// touch resources cobble uses.
    pub unsafe fn with_queue<R>(&self, f: impl FnOnce(vk::Queue) -> R) -> Result<R> {
        let _guard = self
            .shared
            .submit_lock
            .lock()
            .map_err(|_| VkError::Invalid("submit lock poisoned".into()))?;
        Ok(f(self.shared.queue))
    }

    /// Names a Vulkan object for debuggers and validation messages.
    pub fn set_name<H: Handle + Copy>(&self, handle: H, name: &str) {
        self.shared.set_name(handle, name);
    }

    /// The last value submitted to the timeline.
    pub fn last_submitted(&self) -> SubmitIndex {
        SubmitIndex(self.shared.submitted.load(Ordering::SeqCst))
    }

    /// The timeline's completed value.
    pub fn completed(&self) -> Result<SubmitIndex> {
        self.shared.completed().map(SubmitIndex)
    }

    /// Blocks until the timeline reaches `index`, then collects garbage.
    pub fn wait(&self, index: SubmitIndex) -> Result<()> {
        let sems = [self.shared.timeline];
        let values = [index.0];
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&sems)
            .values(&values);
        // 60 s: a CPU driver rendering a large frame is slow, never that slow.
        // SAFETY: live semaphore.
        match unsafe { self.shared.raw.wait_semaphores(&info, 60_000_000_000) } {
            Err(vk::Result::TIMEOUT) => return Err(VkError::Timeout("vkWaitSemaphores")),
            waited => waited.call("vkWaitSemaphores")?,
        }
        self.collect_garbage()
    }

    /// Waits for every submission so far.
    pub fn wait_idle(&self) -> Result<()> {
        self.wait(self.last_submitted())
    }

    /// Destroys every queued handle whose submission has completed.
    pub fn collect_garbage(&self) -> Result<()> {
        self.shared.collect(self.shared.completed()?);
        Ok(())
    }

    /// Checks that the device can create the image `desc` describes, before
    /// anything is allocated: a non-zero size within `maxImageDimension2D`,
    /// a format supported for its usage with this extent and level count,
    /// and a size within the format's `maxResourceSize` and the largest
    /// device-local heap. A driver handed an image beyond its limits may
    /// crash; this is the one place every image is checked.
    pub fn check_image(&self, desc: &ImageDesc) -> Result<()> {
        let limit = |limit: String| VkError::ImageLimit {
            name: desc.name.to_string(),
            width: desc.width,
            height: desc.height,
            format: desc.format,
            limit,
        };
        if desc.width == 0 || desc.height == 0 || desc.mips == 0 {
            return Err(VkError::Invalid(format!(
                "image `{}` has zero size ({}x{}, {} mips)",
                desc.name, desc.width, desc.height, desc.mips
            )));
        }
        let a = &self.shared.adapter;
        let max = a.max_image_dimension_2d;
        if desc.width > max || desc.height > max {
            return Err(limit(format!("maxImageDimension2D ({max})")));
        }
        // SAFETY: the physical device belongs to this instance.
        let props = unsafe {
            self.shared
                .instance
                .raw
                .get_physical_device_image_format_properties(
                    a.raw,
                    desc.format,
                    vk::ImageType::TYPE_2D,
                    vk::ImageTiling::OPTIMAL,
                    desc.usage,
                    vk::ImageCreateFlags::empty(),
                )
        }
        .map_err(|_| limit("supported formats (not supported for this usage)".into()))?;
        let e = props.max_extent;
        if desc.width > e.width || desc.height > e.height {
            return Err(limit(format!(
                "largest {:?} extent ({}×{})",
                desc.format, e.width, e.height
            )));
        }
        if desc.mips > props.max_mip_levels {
            return Err(limit(format!("maxMipLevels ({})", props.max_mip_levels)));
        }
        let bytes = conv::image_bytes(desc.format, desc.width, desc.height, desc.mips);
        if let Some(bytes) = bytes {
            if bytes > props.max_resource_size {
                return Err(limit(format!(
                    "maxResourceSize ({} bytes)",
                    props.max_resource_size
                )));
            }
            let heap = a
                .heaps
                .iter()
                .filter(|(_, local)| *local)
                .map(|(s, _)| *s)
                .max();
            if let Some(heap) = heap.filter(|h| bytes > *h) {
                return Err(limit(format!("largest device-local heap ({heap} bytes)")));
            }
        }
        Ok(())
    }

    /// The features of `format` for optimally tiled images on this device
    /// (storage, linear filtering, blits, ...).
    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: the physical device belongs to this instance.
        unsafe {
            self.shared
                .instance
                .raw
                .get_physical_device_format_properties(self.shared.adapter.raw, format)
        }
        .optimal_tiling_features
    }

    /// Number of handles waiting for the GPU before destruction.
    pub fn pending_destruction(&self) -> usize {
        self.shared.garbage.lock().map(|g| g.len()).unwrap_or(0)
    }

    /// How many memory allocations (buffers and images) have been made
    /// through the allocator since the device was created. Monotonic: frees
    /// do not lower it, so the difference over a span of frames counts the
    /// allocations those frames made.
    pub fn allocations_made(&self) -> u64 {
        self.shared.allocations.load(Ordering::Relaxed)
    }
}

/// Creates a timeline semaphore at value 0 on `device` (the device's own
/// timeline and every [`crate::Semaphore`]).
pub(crate) fn create_timeline(device: &ash::Device) -> Result<vk::Semaphore> {
    let mut ty = vk::SemaphoreTypeCreateInfo::default()
        .semaphore_type(vk::SemaphoreType::TIMELINE)
        .initial_value(0);
    let info = vk::SemaphoreCreateInfo::default().push_next(&mut ty);
    // SAFETY: `device` is live; the chain outlives the call.
    unsafe { device.create_semaphore(&info, None) }.call("vkCreateSemaphore")
}

impl DeviceShared {
    /// The pipeline cache pipelines are created with (null for none).
    pub(crate) fn pipeline_cache_handle(&self) -> vk::PipelineCache {
        self.with_pipeline_cache(|cache| cache)
    }

    /// Runs `f` with the pipeline cache (null for none) while the slot is
    /// locked, so the cache cannot be replaced, and an owned one
    /// destroyed, while `f` creates pipelines with it. (Vulkan synchronises
    /// concurrent pipeline creation through one cache itself.)
    pub(crate) fn with_pipeline_cache<T>(&self, f: impl FnOnce(vk::PipelineCache) -> T) -> T {
        match self.pipeline_cache.lock() {
            Ok(slot) => f(slot.handle),
            Err(_) => f(vk::PipelineCache::null()),
        }
    }

    pub(crate) fn set_name<H: Handle + Copy>(&self, handle: H, name: &str) {
        if handle.as_raw() == 0 {
            return;
        }
        let Ok(name) = CString::new(name) else { return };
        let Some(utils) = &self.debug_utils else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: the handle belongs to this device; naming has no other effect.
        let _ = unsafe { utils.set_debug_utils_object_name(&info) };
    }

    /// Takes the submit lock: the queue's external synchronisation, held
    /// for every submission, presentation and wait for idle.
    pub(crate) fn lock_queue(&self) -> Result<MutexGuard<'_, ()>> {
        self.submit_lock
            .lock()
            .map_err(|_| VkError::Invalid("submit lock poisoned".into()))
    }

    /// Waits until the queue is idle, presentations included (which the
    /// timeline does not cover), then destroys every queued handle.
    pub(crate) fn queue_idle(&self) -> Result<()> {
        {
            let _queue = self.lock_queue()?;
            // SAFETY: the queue is externally synchronised by the lock.
            unsafe { self.raw.queue_wait_idle(self.queue) }.call("vkQueueWaitIdle")?;
        }
        self.collect(self.completed()?);
        Ok(())
    }

    /// The timeline's completed value.
    pub(crate) fn completed(&self) -> Result<u64> {
        // SAFETY: the timeline semaphore is alive while the device is.
        unsafe { self.raw.get_semaphore_counter_value(self.timeline) }
            .call("vkGetSemaphoreCounterValue")
    }

    /// Queues `g` for destruction after everything submitted so far.
    pub(crate) fn defer(&self, g: Garbage) {
        let value = self.submitted.load(Ordering::SeqCst);
        if let Ok(mut list) = self.garbage.lock() {
            list.push((value, g));
        }
    }

    pub(crate) fn collect(&self, done: u64) {
        let ready: Vec<Garbage> = match self.garbage.lock() {
            Ok(mut list) => {
                let (ready, keep): (Vec<_>, Vec<_>) = list.drain(..).partition(|(v, _)| *v <= done);
                *list = keep;
                ready.into_iter().map(|(_, g)| g).collect()
            }
            Err(_) => return,
        };
        for g in ready {
            self.destroy(g);
        }
    }

    fn destroy(&self, g: Garbage) {
        let d = &self.raw;
        let free = |a: Option<Allocation>| {
            if let (Some(a), Ok(mut guard)) = (a, self.allocator.lock()) {
                if let Some(alloc) = guard.as_mut() {
                    let _ = alloc.free(a);
                }
            }
        };
        // SAFETY: `g` was queued after its last use and the timeline has
        // passed that submission (or the device is idle at teardown).
        unsafe {
            match g {
                Garbage::Buffer(b, a) => {
                    d.destroy_buffer(b, None);
                    free(a);
                }
                Garbage::Image(i, a) => {
                    d.destroy_image(i, None);
                    free(a);
                }
                Garbage::ImageView(v) => d.destroy_image_view(v, None),
                Garbage::Sampler(s) => d.destroy_sampler(s, None),
                Garbage::Pipeline(p) => d.destroy_pipeline(p, None),
                Garbage::PipelineLayout(l) => d.destroy_pipeline_layout(l, None),
                Garbage::DescriptorSetLayout(l) => d.destroy_descriptor_set_layout(l, None),
                Garbage::CommandPool(p) => d.destroy_command_pool(p, None),
                Garbage::QueryPool(p) => d.destroy_query_pool(p, None),
            }
        }
    }
}

impl Drop for DeviceShared {
    fn drop(&mut self) {
        if self.owned {
            // SAFETY: last owner; after idle nothing is in flight.
            unsafe {
                let _ = self.raw.device_wait_idle();
            }
        } else {
            // The engine's queue is not ours to wait on: wait for cobble's
            // own submissions (the engine's that used cobble objects have
            // completed, by `Device::borrowed`'s contract).
            let sems = [self.timeline];
            let values = [self.submitted.load(Ordering::SeqCst)];
            let info = vk::SemaphoreWaitInfo::default()
                .semaphores(&sems)
                .values(&values);
            // SAFETY: live semaphore.
            let _ = unsafe { self.raw.wait_semaphores(&info, 60_000_000_000) };
        }
        self.collect(u64::MAX);
        if let Ok(mut a) = self.allocator.lock() {
            a.take();
        }
        if let Ok(mut slot) = self.pipeline_cache.lock() {
            slot.release(&self.raw);
        }
        // SAFETY: all children are destroyed and the allocator is dropped;
        // a borrowed device is its engine's to destroy.
        unsafe {
            self.raw.destroy_semaphore(self.timeline, None);
            if self.owned {
                self.raw.destroy_device(None);
            }
        }
    }
}
