//! A minimal host engine on raw `ash`, shared by
//! `examples/engine_integration.rs` and `tests/engine.rs`: it creates its
//! own instance (validation and synchronization validation optional, a
//! messenger of its own counting messages), device, queue, colour and
//! depth images and a tiny pipeline drawing a box with depth. Each frame it
//! records its box, hands the command buffer to a callback (where cobble
//! records its draws, loading colour and depth), copies colour and depth
//! into a host buffer, submits and waits on a fence.
//!
//! Only `ash` is used here; cobble appears in the caller's callback and in
//! [`Cobble`], which wraps this engine's objects through cobble's public
//! API.

#![allow(dead_code)]

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;

/// Colour and depth formats of the engine's attachments.
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// The engine's own clear colour (linear).
pub const ENGINE_SKY: [f32; 4] = [0.55, 0.62, 0.7, 1.0];

const BOX_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/box_vert.spv"));
const BOX_FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/box_frag.spv"));

/// Validation messages the host's own messenger saw.
#[derive(Default)]
pub struct HostLog {
    pub errors: AtomicUsize,
    pub warnings: AtomicUsize,
    pub text: Mutex<Vec<String>>,
}

impl HostLog {
    pub fn counts(&self) -> (usize, usize) {
        (
            self.errors.load(Ordering::SeqCst),
            self.warnings.load(Ordering::SeqCst),
        )
    }

    pub fn report(&self) -> String {
        self.text.lock().map(|t| t.join("\n")).unwrap_or_default()
    }
}

unsafe extern "system" fn host_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if user.is_null() || data.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `user` is the host's `HostLog`, alive until the messenger is
    // destroyed; `data` is valid during the callback.
    let (log, data) = unsafe { (&*(user as *const HostLog), &*data) };
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        log.errors.fetch_add(1, Ordering::SeqCst);
    } else {
        log.warnings.fetch_add(1, Ordering::SeqCst);
    }
    if !data.p_message.is_null() {
        // SAFETY: NUL-terminated string from the layer.
        let text = unsafe { CStr::from_ptr(data.p_message) }.to_string_lossy();
        if let Ok(mut t) = log.text.lock() {
            t.push(text.into_owned());
        }
    }
    vk::FALSE
}

/// An attachment: image, memory and a view.
struct Attachment {
    image: vk::Image,
    memory: vk::DeviceMemory,
    view: vk::ImageView,
}

/// The engine's frames in flight: each has its own command buffer, fence
/// and readback buffer; the attachments are shared (each frame's first
/// barrier orders it after the previous frame's copies on the queue).
pub const HOST_FRAMES: usize = 2;

/// One frame in flight's resources.
struct Slot {
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    /// Whether a submission on `fence` has not been waited for.
    pending: std::cell::Cell<bool>,
    readback: vk::Buffer,
    readback_memory: vk::DeviceMemory,
}

/// The host engine.
pub struct Host {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue_family: u32,
    pub queue: vk::Queue,
    pub size: u32,
    /// Reverse-Z depth: the box is tested `GREATER` and depth cleared to
    /// 0 (else `LESS`, cleared to 1).
    pub reverse_z: bool,
    /// Where the box is drawn: `[x, y, width, height]` inside the
    /// attachments (the whole image unless set).
    pub viewport: [u32; 4],
    /// Whether the instance has `VK_EXT_debug_utils` (with validation).
    pub validation: bool,
    pub log: Arc<HostLog>,
    utils: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    color: Attachment,
    depth: Attachment,
    pool: vk::CommandPool,
    /// Per frame in flight: command buffer, fence, readback buffer.
    slots: Vec<Slot>,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

/// What a frame read back: sRGB RGBA8 colour and depth, row 0 at the top.
pub struct Output {
    pub rgba: Vec<u8>,
    pub depth: Vec<f32>,
}

/// The box: a cube scaled to `half` extents, turned by `yaw` radians about
/// +Y and centred at `centre` (column-major model matrix).
pub fn box_model(half: [f32; 3], yaw: f32, centre: [f32; 3]) -> [f32; 16] {
    let (s, c) = yaw.sin_cos();
    [
        c * half[0],
        0.0,
        -s * half[0],
        0.0,
        0.0,
        half[1],
        0.0,
        0.0,
        s * half[2],
        0.0,
        c * half[2],
        0.0,
        centre[0],
        centre[1],
        centre[2],
        1.0,
    ]
}

fn check<T>(r: Result<T, vk::Result>, what: &str) -> Result<T, String> {
    r.map_err(|e| format!("{what}: {e:?}"))
}

impl Host {
    /// Creates the engine: a Vulkan 1.3 instance (with the validation
    /// layer, synchronization validation and debug utils when
    /// `validation`), the first physical device with a graphics+compute
    /// queue, a device enabling what cobble requires, `size`² colour and
    /// depth images, and the box pipeline.
    pub fn new(size: u32, validation: bool) -> Result<Host, String> {
        Host::with_depth(size, validation, false)
    }

    /// [`Host::new`] with the depth convention chosen: reverse-Z when
    /// `reverse_z`.
    pub fn with_depth(size: u32, validation: bool, reverse_z: bool) -> Result<Host, String> {
        // SAFETY: loading the system's Vulkan loader.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| format!("Vulkan loader: {e}"))?;
        let app = vk::ApplicationInfo::default()
            .application_name(c"engine")
            .api_version(vk::API_VERSION_1_3);
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let exts = [ash::ext::debug_utils::NAME.as_ptr()];
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default().application_info(&app);
        if validation {
            info = info
                .enabled_layer_names(&layers)
                .enabled_extension_names(&exts)
                .push_next(&mut features);
        }
        // SAFETY: pointers in `info` outlive the call.
        let instance = check(
            unsafe { entry.create_instance(&info, None) },
            "vkCreateInstance",
        )?;
        let log = Arc::new(HostLog::default());
        let utils = if validation {
            let utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(host_callback))
                .user_data(Arc::as_ptr(&log) as *mut c_void);
            // SAFETY: `log` outlives the messenger (destroyed in Drop first).
            let m = check(
                unsafe { utils.create_debug_utils_messenger(&info, None) },
                "vkCreateDebugUtilsMessengerEXT",
            )?;
            Some((utils, m))
        } else {
            None
        };

        // SAFETY: plain queries on a live instance.
        let pds = check(
            unsafe { instance.enumerate_physical_devices() },
            "vkEnumeratePhysicalDevices",
        )?;
        let (physical_device, queue_family) = pds
            .iter()
            .find_map(|&pd| {
                // SAFETY: `pd` is from this instance.
                let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
                families
                    .iter()
                    .position(|f| {
                        f.queue_flags
                            .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
                    })
                    .map(|i| (pd, i as u32))
            })
            .ok_or("no graphics+compute queue")?;
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        // What cobble requires (docs/engine-integration.md, "Requirements").
        let device_exts = [ash::khr::push_descriptor::NAME.as_ptr()];
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(true);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .shader_demote_to_helper_invocation(true);
        let base = vk::PhysicalDeviceFeatures::default().sampler_anisotropy(true);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_extension_names(&device_exts)
            .enabled_features(&base)
            .push_next(&mut f12)
            .push_next(&mut f13);
        // SAFETY: pointers outlive the call.
        let device = check(
            unsafe { instance.create_device(physical_device, &info, None) },
            "vkCreateDevice",
        )?;
        // SAFETY: queue 0 of the family created above.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        // SAFETY: the physical device is this instance's.
        let mem = unsafe { instance.get_physical_device_memory_properties(physical_device) };
        let memory_type = |bits: u32, flags: vk::MemoryPropertyFlags| {
            (0..mem.memory_type_count)
                .find(|&i| {
                    bits & (1 << i) != 0
                        && mem.memory_types[i as usize].property_flags.contains(flags)
                })
                .ok_or_else(|| format!("no memory type {flags:?}"))
        };
        let attachment = |format, usage, aspect| -> Result<Attachment, String> {
            let info = vk::ImageCreateInfo::default()
                .image_type(vk::ImageType::TYPE_2D)
                .format(format)
                .extent(vk::Extent3D {
                    width: size,
                    height: size,
                    depth: 1,
                })
                .mip_levels(1)
                .array_layers(1)
                .samples(vk::SampleCountFlags::TYPE_1)
                .tiling(vk::ImageTiling::OPTIMAL)
                .usage(usage | vk::ImageUsageFlags::TRANSFER_SRC)
                .initial_layout(vk::ImageLayout::UNDEFINED);
            // SAFETY: valid create infos; the memory is bound once.
            unsafe {
                let image = check(device.create_image(&info, None), "vkCreateImage")?;
                let req = device.get_image_memory_requirements(image);
                let alloc = vk::MemoryAllocateInfo::default()
                    .allocation_size(req.size)
                    .memory_type_index(memory_type(
                        req.memory_type_bits,
                        vk::MemoryPropertyFlags::DEVICE_LOCAL,
                    )?);
                let memory = check(device.allocate_memory(&alloc, None), "vkAllocateMemory")?;
                check(
                    device.bind_image_memory(image, memory, 0),
                    "vkBindImageMemory",
                )?;
                let view_info = vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(range(aspect));
                let view = check(
                    device.create_image_view(&view_info, None),
                    "vkCreateImageView",
                )?;
                Ok(Attachment {
                    image,
                    memory,
                    view,
                })
            }
        };
        let color = attachment(
            COLOR_FORMAT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT,
            vk::ImageAspectFlags::COLOR,
        )?;
        let depth = attachment(
            DEPTH_FORMAT,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
        )?;
        let pixels = size as u64 * size as u64;
        // SAFETY: valid create infos on a live device.
        let (pool, slots, layout, pipeline) = unsafe {
            let pool_info = vk::CommandPoolCreateInfo::default()
                .queue_family_index(queue_family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
            let pool = check(
                device.create_command_pool(&pool_info, None),
                "vkCreateCommandPool",
            )?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(HOST_FRAMES as u32);
            let cmds = check(
                device.allocate_command_buffers(&alloc),
                "vkAllocateCommandBuffers",
            )?;
            let mut slots = Vec::new();
            for cmd in cmds {
                let info = vk::BufferCreateInfo::default()
                    .size(pixels * 8)
                    .usage(vk::BufferUsageFlags::TRANSFER_DST);
                let buffer = check(device.create_buffer(&info, None), "vkCreateBuffer")?;
                let req = device.get_buffer_memory_requirements(buffer);
                let alloc = vk::MemoryAllocateInfo::default()
                    .allocation_size(req.size)
                    .memory_type_index(memory_type(
                        req.memory_type_bits,
                        vk::MemoryPropertyFlags::HOST_VISIBLE
                            | vk::MemoryPropertyFlags::HOST_COHERENT,
                    )?);
                let memory = check(device.allocate_memory(&alloc, None), "vkAllocateMemory")?;
                check(
                    device.bind_buffer_memory(buffer, memory, 0),
                    "vkBindBufferMemory",
                )?;
                let fence = check(
                    device.create_fence(&vk::FenceCreateInfo::default(), None),
                    "vkCreateFence",
                )?;
                slots.push(Slot {
                    cmd,
                    fence,
                    pending: std::cell::Cell::new(false),
                    readback: buffer,
                    readback_memory: memory,
                });
            }
            let (layout, pipeline) = box_pipeline(&device, reverse_z)?;
            (pool, slots, layout, pipeline)
        };
        Ok(Host {
            entry,
            instance,
            physical_device,
            device,
            queue_family,
            queue,
            size,
            reverse_z,
            viewport: [0, 0, size, size],
            validation,
            log,
            utils,
            color,
            depth,
            pool,
            slots,
            layout,
            pipeline,
        })
    }

    /// The engine's colour image (`COLOR_FORMAT`, `size`², one level).
    pub fn color_image(&self) -> vk::Image {
        self.color.image
    }

    /// The engine's depth image (`DEPTH_FORMAT`, `size`², one level).
    pub fn depth_image(&self) -> vk::Image {
        self.depth.image
    }

    /// One frame, waited for and read back: [`Host::submit`] into slot 0,
    /// then [`Host::finish`].
    pub fn frame(
        &self,
        view_proj: [f32; 16],
        model: Option<[f32; 16]>,
        wait: Option<(vk::Semaphore, u64)>,
        between: impl FnOnce(vk::CommandBuffer),
    ) -> Result<Output, String> {
        self.submit(0, view_proj, model, wait, between)?;
        self.finish(0)
    }

    /// Records and submits one frame into frame slot `slot` (0 to
    /// [`HOST_FRAMES`]), waiting first for that slot's previous frame (so
    /// up to [`HOST_FRAMES`] frames are in flight): clears colour to
    /// [`ENGINE_SKY`] and depth to the far plane, draws the box (`model`)
    /// with depth when `model` is given, leaving colour in
    /// `COLOR_ATTACHMENT_OPTIMAL` and depth in `DEPTH_ATTACHMENT_OPTIMAL`
    /// with their writes done at the attachment stages; then calls
    /// `between` with the command buffer (still recording, outside
    /// rendering), which must leave both images in those layouts and
    /// stages; then copies both into the slot's readback buffer and
    /// submits (after `wait`: a timeline semaphore and the value to wait
    /// for, at all stages) without waiting.
    pub fn submit(
        &self,
        slot: usize,
        view_proj: [f32; 16],
        model: Option<[f32; 16]>,
        wait: Option<(vk::Semaphore, u64)>,
        between: impl FnOnce(vk::CommandBuffer),
    ) -> Result<(), String> {
        self.wait_slot(slot)?;
        let d = &self.device;
        let s = &self.slots[slot];
        let cmd = s.cmd;
        let size = self.size;
        // SAFETY: the command buffer is idle (the slot's previous frame's
        // fence was waited on); every handle is live.
        unsafe {
            check(
                d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty()),
                "vkResetCommandBuffer",
            )?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            check(d.begin_command_buffer(cmd, &begin), "vkBeginCommandBuffer")?;
            // Contents discarded: from the previous frame's copy (transfer
            // read) to the attachment writes.
            let to_attachments = [
                image_barrier(
                    self.color.image,
                    vk::ImageAspectFlags::COLOR,
                    (
                        vk::PipelineStageFlags2::ALL_TRANSFER,
                        vk::AccessFlags2::NONE,
                    ),
                    (
                        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                    ),
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                ),
                image_barrier(
                    self.depth.image,
                    vk::ImageAspectFlags::DEPTH,
                    (
                        vk::PipelineStageFlags2::ALL_TRANSFER,
                        vk::AccessFlags2::NONE,
                    ),
                    (
                        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
                            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                    ),
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                ),
            ];
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_attachments),
            );
            let color_att = [vk::RenderingAttachmentInfo::default()
                .image_view(self.color.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: ENGINE_SKY,
                    },
                })];
            let depth_att = vk::RenderingAttachmentInfo::default()
                .image_view(self.depth.view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: if self.reverse_z { 0.0 } else { 1.0 },
                        stencil: 0,
                    },
                });
            let area = vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: vk::Extent2D {
                    width: size,
                    height: size,
                },
            };
            let rendering = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&color_att)
                .depth_attachment(&depth_att);
            d.cmd_begin_rendering(cmd, &rendering);
            if let Some(model) = model {
                let [x, y, w, h] = self.viewport;
                d.cmd_set_viewport(
                    cmd,
                    0,
                    &[vk::Viewport {
                        x: x as f32,
                        y: y as f32,
                        width: w as f32,
                        height: h as f32,
                        min_depth: 0.0,
                        max_depth: 1.0,
                    }],
                );
                let scissor = vk::Rect2D {
                    offset: vk::Offset2D {
                        x: x as i32,
                        y: y as i32,
                    },
                    extent: vk::Extent2D {
                        width: w,
                        height: h,
                    },
                };
                d.cmd_set_scissor(cmd, 0, &[scissor]);
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
                let mut push = [0u8; 128];
                for (k, v) in view_proj.iter().chain(model.iter()).enumerate() {
                    push[k * 4..k * 4 + 4].copy_from_slice(&v.to_le_bytes());
                }
                d.cmd_push_constants(cmd, self.layout, vk::ShaderStageFlags::VERTEX, 0, &push);
                d.cmd_draw(cmd, 36, 1, 0, 0);
            }
            d.cmd_end_rendering(cmd);
        }

        between(cmd);

        // SAFETY: as above; `between` left the images in the attachment
        // layouts (its contract).
        unsafe {
            let to_copy = [
                image_barrier(
                    self.color.image,
                    vk::ImageAspectFlags::COLOR,
                    (
                        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                    ),
                    (
                        vk::PipelineStageFlags2::ALL_TRANSFER,
                        vk::AccessFlags2::TRANSFER_READ,
                    ),
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
                image_barrier(
                    self.depth.image,
                    vk::ImageAspectFlags::DEPTH,
                    (
                        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
                    ),
                    (
                        vk::PipelineStageFlags2::ALL_TRANSFER,
                        vk::AccessFlags2::TRANSFER_READ,
                    ),
                    vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
            ];
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_copy),
            );
            let region = |aspect, offset| {
                vk::BufferImageCopy::default()
                    .buffer_offset(offset)
                    .image_subresource(
                        vk::ImageSubresourceLayers::default()
                            .aspect_mask(aspect)
                            .layer_count(1),
                    )
                    .image_extent(vk::Extent3D {
                        width: size,
                        height: size,
                        depth: 1,
                    })
            };
            let pixels = size as u64 * size as u64;
            d.cmd_copy_image_to_buffer(
                cmd,
                self.color.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                s.readback,
                &[region(vk::ImageAspectFlags::COLOR, 0)],
            );
            d.cmd_copy_image_to_buffer(
                cmd,
                self.depth.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                s.readback,
                &[region(vk::ImageAspectFlags::DEPTH, pixels * 4)],
            );
            let host = [vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)];
            d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&host));
            check(d.end_command_buffer(cmd), "vkEndCommandBuffer")?;
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let waits: Vec<_> = wait
                .iter()
                .map(|(sem, value)| {
                    vk::SemaphoreSubmitInfo::default()
                        .semaphore(*sem)
                        .value(*value)
                        .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
                })
                .collect();
            let submit = [vk::SubmitInfo2::default()
                .command_buffer_infos(&cmds)
                .wait_semaphore_infos(&waits)];
            check(
                d.queue_submit2(self.queue, &submit, s.fence),
                "vkQueueSubmit2",
            )?;
            s.pending.set(true);
        }
        Ok(())
    }

    /// Waits for slot `slot`'s last submission, if any.
    fn wait_slot(&self, slot: usize) -> Result<(), String> {
        let s = &self.slots[slot];
        if s.pending.get() {
            // SAFETY: the fence is live and was submitted.
            unsafe {
                check(
                    self.device
                        .wait_for_fences(&[s.fence], true, 60_000_000_000),
                    "vkWaitForFences",
                )?;
                check(self.device.reset_fences(&[s.fence]), "vkResetFences")?;
            }
            s.pending.set(false);
        }
        Ok(())
    }

    /// Waits for slot `slot`'s frame and reads its colour and depth back.
    pub fn finish(&self, slot: usize) -> Result<Output, String> {
        self.wait_slot(slot)?;
        let s = &self.slots[slot];
        let d = &self.device;
        let pixels = self.size as u64 * self.size as u64;
        // SAFETY: the slot's copies completed (its fence); the memory is
        // host-visible and coherent, mapped only here.
        unsafe {
            let ptr = check(
                d.map_memory(
                    s.readback_memory,
                    0,
                    pixels * 8,
                    vk::MemoryMapFlags::empty(),
                ),
                "vkMapMemory",
            )? as *const u8;
            let bytes = std::slice::from_raw_parts(ptr, (pixels * 8) as usize);
            let (color, depth) = bytes.split_at((pixels * 4) as usize);
            let out = Output {
                rgba: color.to_vec(),
                depth: depth
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect(),
            };
            d.unmap_memory(s.readback_memory);
            Ok(out)
        }
    }

    /// A buffer created and destroyed on the engine's device: it must still
    /// work after cobble's wrappers are gone.
    pub fn device_still_usable(&self) -> Result<(), String> {
        let info = vk::BufferCreateInfo::default()
            .size(256)
            .usage(vk::BufferUsageFlags::TRANSFER_DST);
        // SAFETY: live device; the buffer is destroyed right away.
        unsafe {
            let b = check(self.device.create_buffer(&info, None), "vkCreateBuffer")?;
            self.device.destroy_buffer(b, None);
            let s = check(
                self.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None),
                "vkCreateSemaphore",
            )?;
            self.device.destroy_semaphore(s, None);
            check(self.device.device_wait_idle(), "vkDeviceWaitIdle")?;
        }
        Ok(())
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        let d = &self.device;
        // SAFETY: after idle nothing is in flight; children go before the
        // device, the messenger before the instance. cobble's wrappers
        // (dropped earlier) destroyed only what cobble created: a leak of
        // theirs is reported by the layer at vkDestroyDevice.
        unsafe {
            let _ = d.device_wait_idle();
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            for s in &self.slots {
                d.destroy_fence(s.fence, None);
                d.destroy_buffer(s.readback, None);
                d.free_memory(s.readback_memory, None);
            }
            d.destroy_command_pool(self.pool, None);
            for a in [&self.color, &self.depth] {
                d.destroy_image_view(a.view, None);
                d.destroy_image(a.image, None);
                d.free_memory(a.memory, None);
            }
            d.destroy_device(None);
            if let Some((utils, m)) = &self.utils {
                utils.destroy_debug_utils_messenger(*m, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .level_count(1)
        .layer_count(1)
}

fn image_barrier(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
    old: vk::ImageLayout,
    new: vk::ImageLayout,
) -> vk::ImageMemoryBarrier2<'static> {
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range(aspect))
}

/// The box pipeline: push constants (view-projection, model), no vertex
/// input, no culling, depth test `LESS` (`GREATER` when `reverse_z`) with
/// writes, dynamic rendering into `COLOR_FORMAT` + `DEPTH_FORMAT`.
unsafe fn box_pipeline(
    d: &ash::Device,
    reverse_z: bool,
) -> Result<(vk::PipelineLayout, vk::Pipeline), String> {
    let module = |bytes: &[u8]| {
        let words: Vec<u32> = bytes
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: valid SPIR-V from build.rs.
        check(
            unsafe { d.create_shader_module(&info, None) },
            "vkCreateShaderModule",
        )
    };
    let (vert, frag) = (module(BOX_VERT)?, module(BOX_FRAG)?);
    let push = [vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::VERTEX)
        .size(128)];
    let layout_info = vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&push);
    // SAFETY: live device.
    let layout = check(
        unsafe { d.create_pipeline_layout(&layout_info, None) },
        "vkCreatePipelineLayout",
    )?;
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main"),
    ];
    let vertex = vk::PipelineVertexInputStateCreateInfo::default();
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let ms = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let ds = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(if reverse_z {
            vk::CompareOp::GREATER
        } else {
            vk::CompareOp::LESS
        });
    let blend_att = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_att);
    let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dyn_info = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
    let formats = [COLOR_FORMAT];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&formats)
        .depth_attachment_format(DEPTH_FORMAT);
    let info = [vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&ms)
        .depth_stencil_state(&ds)
        .color_blend_state(&blend)
        .dynamic_state(&dyn_info)
        .layout(layout)
        .push_next(&mut rendering)];
    // SAFETY: every pointer in `info` outlives the call.
    let pipeline = unsafe { d.create_graphics_pipelines(vk::PipelineCache::null(), &info, None) }
        .map_err(|(_, e)| format!("vkCreateGraphicsPipelines: {e:?}"))?[0];
    // SAFETY: the modules are no longer needed once the pipeline exists.
    unsafe {
        d.destroy_shader_module(vert, None);
        d.destroy_shader_module(frag, None);
    }
    Ok((layout, pipeline))
}
