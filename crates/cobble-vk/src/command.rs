//! Command recording. A [`CommandBuffer`] owns a transient pool and one
//! primary buffer, created in the recording state;
//! [`CommandBuffer::submit`] ends and submits it, signalling the next
//! timeline value, which it remembers; [`CommandBuffer::restart`], once the
//! timeline has passed that value, resets the pool and begins recording
//! again, so a frame loop reuses one buffer and creates no Vulkan objects.
//! Dropping it queues the pool for deferred destruction. A buffer from
//! [`CommandBuffer::borrowed`] wraps an engine's buffer: cobble records
//! into it but neither submits, resets nor frees it.
//!
//! Image barriers name only the new [`Access`] state: the old one is the
//! image's tracked state (see `resource`), and commands that use an image
//! take their layouts from it too.
//!
//! Invariant: every command is recorded through this type (no other crate
//! calls `vkCmd*`), and every region is labelled for debuggers.

use std::sync::atomic::Ordering;
use std::sync::Arc;

use ash::vk;

use crate::access::{enterable, info, Access};
use crate::conv::{aspect_of, descriptor_layout, descriptor_type};
use crate::device::{Device, DeviceShared, Garbage, SubmitIndex};
use crate::error::{CallExt, Result, VkError};
use crate::pipeline::Pipeline;
use crate::query::TimestampPool;
use crate::resource::{Buffer, Image, MAX_LEVELS};
use crate::sync::Semaphore;
use crate::types::BindingKind;

/// One resource binding for a push-descriptor update.
pub enum Descriptor<'a> {
    /// A combined image sampler.
    Sampled {
        /// Binding number in set 0.
        binding: u32,
        /// View of the sampled image, which must be in `SHADER_READ_ONLY_OPTIMAL` layout
        /// (state `FragmentSampled` or `ComputeRead`) when the commands run.
        view: vk::ImageView,
        /// Sampler paired with `view`.
        sampler: vk::Sampler,
    },
    /// A storage image in GENERAL layout.
    Storage {
        /// Binding number in set 0.
        binding: u32,
        /// View of the storage image (often one level, from `Image::level_view`).
        view: vk::ImageView,
    },
    /// A whole uniform buffer.
    Uniform {
        /// Binding number in set 0.
        binding: u32,
        /// The buffer, bound from offset 0 to its end.
        buffer: &'a Buffer,
    },
    /// A whole storage buffer (created with `STORAGE_BUFFER` usage).
    StorageBuffer {
        /// Binding number in set 0.
        binding: u32,
        /// The buffer, bound from offset 0 to its end.
        buffer: &'a Buffer,
    },
}

impl Descriptor<'_> {
    /// The binding this descriptor fills.
    pub fn binding(&self) -> u32 {
        match self {
            Descriptor::Sampled { binding, .. }
            | Descriptor::Storage { binding, .. }
            | Descriptor::Uniform { binding, .. }
            | Descriptor::StorageBuffer { binding, .. } => *binding,
        }
    }

    /// The kind of binding this descriptor fills.
    pub fn kind(&self) -> BindingKind {
        match self {
            Descriptor::Sampled { .. } => BindingKind::SampledImage,
            Descriptor::Storage { .. } => BindingKind::StorageImage,
            Descriptor::Uniform { .. } => BindingKind::UniformBuffer,
            Descriptor::StorageBuffer { .. } => BindingKind::StorageBuffer,
        }
    }
}

/// A colour attachment for [`CommandBuffer::begin_rendering`].
pub struct ColorTarget<'a> {
    /// The image rendered into through its view; level 0 must be in state `ColorAttachment` or
    /// `General`.
    pub image: &'a Image,
    /// `Some` clears to this colour, `None` loads.
    pub clear: Option<[f32; 4]>,
}

/// A primary command buffer: recording, or submitted and waiting for
/// [`CommandBuffer::restart`].
pub struct CommandBuffer {
    shared: Arc<DeviceShared>,
    /// Null for a borrowed buffer (the engine owns its pool).
    pool: vk::CommandPool,
    raw: vk::CommandBuffer,
    /// `None` while recording; after `submit`, the timeline value that
    /// signals its completion (0 when the submission failed, so nothing of
    /// it runs).
    last_submit: Option<u64>,
}

impl CommandBuffer {
    /// Begins a one-time-submit command buffer.
    pub fn new(device: &Device, name: &str) -> Result<Self> {
        let shared = device.shared.clone();
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(shared.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid device and family.
        let pool =
            unsafe { shared.raw.create_command_pool(&info, None) }.call("vkCreateCommandPool")?;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: `pool` is live.
        let raw = unsafe { shared.raw.allocate_command_buffers(&alloc) }
            .call("vkAllocateCommandBuffers")
            .and_then(|v| begin(&shared, v[0]).map(|()| v[0]))
            .inspect_err(|_| shared.defer(Garbage::CommandPool(pool)))?;
        shared.set_name(pool, &format!("{name} pool"));
        shared.set_name(raw, name);
        Ok(CommandBuffer {
            shared,
            pool,
            raw,
            last_submit: None,
        })
    }

    /// Wraps a command buffer owned by an engine, already in the recording
    /// state, so that cobble can record into it. [`submit`] and [`restart`]
    /// return [`VkError::Invalid`]: the engine ends, submits and resets it.
    /// Dropping the wrapper frees nothing.
    ///
    /// # Safety
    /// `raw` must be a primary command buffer of `device`, from a pool of
    /// the device's queue family, in the recording state and outside a
    /// render pass, for as long as the wrapper lives; nothing else may
    /// record into it (or use its pool) meanwhile. The engine must submit it
    /// to the device's queue, externally synchronised with cobble's
    /// submissions, before cobble records or submits anything else that
    /// uses the same images (image states are tracked in recording order),
    /// and must keep every resource it references alive until it completes.
    ///
    /// [`submit`]: CommandBuffer::submit
    /// [`restart`]: CommandBuffer::restart
    pub unsafe fn borrowed(device: &Device, raw: vk::CommandBuffer) -> CommandBuffer {
        CommandBuffer {
            shared: device.shared.clone(),
            pool: vk::CommandPool::null(),
            raw,
            last_submit: None,
        }
    }

    fn own_pool(&self, what: &str) -> Result<vk::CommandPool> {
        if self.pool == vk::CommandPool::null() {
            return Err(VkError::Invalid(format!(
                "{what} of a borrowed command buffer (its engine does that)"
            )));
        }
        Ok(self.pool)
    }

    /// Resets the buffer and begins recording again, reusing its pool and
    /// memory. Fails with [`VkError::Invalid`] while the buffer is still
    /// recording (submit it first: restarting would drop commands whose
    /// image states are already recorded) or while the device timeline has
    /// not completed its last submission (wait on the [`SubmitIndex`] that
    /// `submit` returned), and for a borrowed buffer.
    pub fn restart(&mut self) -> Result<()> {
        let pool = self.own_pool("restart")?;
        let Some(value) = self.last_submit else {
            return Err(VkError::Invalid(
                "restart of a command buffer still recording (submit it first)".into(),
            ));
        };
        let completed = self.shared.completed()?;
        if completed < value {
            return Err(VkError::Invalid(format!(
                "restart of a command buffer in flight (submission {value}, \
                 the timeline has completed {completed})"
            )));
        }
        // SAFETY: the pool is ours and externally synchronised by `&mut
        // self`; its one buffer's last submission has completed.
        unsafe {
            self.d()
                .reset_command_pool(pool, vk::CommandPoolResetFlags::empty())
        }
        .call("vkResetCommandPool")?;
        begin(&self.shared, self.raw)?;
        self.last_submit = None;
        Ok(())
    }

    /// The raw handle (engine integration).
    ///
    /// # Safety
    /// Commands recorded through it bypass cobble's state tracking.
    pub unsafe fn raw(&self) -> vk::CommandBuffer {
        self.raw
    }

    fn d(&self) -> &ash::Device {
        &self.shared.raw
    }

    /// Opens a named region (a debug utils label; nothing when the
    /// instance has no debug utils).
    pub fn begin_label(&mut self, name: &str) {
        let Some(utils) = &self.shared.debug_utils else {
            return;
        };
        // On the stack (a frame's labels allocate nothing): the name cut
        // at its first nul or at LABEL_BYTES - 1 bytes, nul-terminated.
        let mut buf = [0u8; LABEL_BYTES];
        let bytes = name.as_bytes();
        let n = bytes
            .iter()
            .position(|b| *b == 0)
            .unwrap_or(bytes.len())
            .min(LABEL_BYTES - 1);
        buf[..n].copy_from_slice(&bytes[..n]);
        let Ok(name) = std::ffi::CStr::from_bytes_until_nul(&buf) else {
            return;
        };
        let label = vk::DebugUtilsLabelEXT::default().label_name(name);
        // SAFETY: recording state.
        unsafe { utils.cmd_begin_debug_utils_label(self.raw, &label) };
    }

    /// Closes the innermost region (nothing without debug utils).
    pub fn end_label(&mut self) {
        let Some(utils) = &self.shared.debug_utils else {
            return;
        };
        // SAFETY: paired with `begin_label`.
        unsafe { utils.cmd_end_debug_utils_label(self.raw) };
    }

    /// Moves every level of `image` to state `to` (see [`barrier_levels`]).
    ///
    /// [`barrier_levels`]: CommandBuffer::barrier_levels
    pub fn barrier(&mut self, image: &Image, to: Access) {
        self.barrier_levels(image, to, 0, image.mips());
    }

    /// Moves levels `[base, base+count)` of `image` from their tracked
    /// states to `to`: one `vkCmdPipelineBarrier2` with one image barrier
    /// per run of consecutive levels that share an old state. Levels
    /// already in `to` are skipped unless `to` writes (write after write
    /// still needs a barrier); nothing is recorded when every level is
    /// skipped. `to` must not be `Undefined` or `Acquired` (see
    /// [`enterable`]), and the range must lie within
    /// the image (both checked in debug builds; a range past the last
    /// level is cut there).
    pub fn barrier_levels(&mut self, image: &Image, to: Access, base: u32, count: u32) {
        debug_assert!(enterable(to), "no barrier can go to {to:?}");
        debug_assert!(
            base.checked_add(count)
                .is_some_and(|end| end <= image.mips()),
            "levels {base}..{base}+{count} of a {}-level image",
            image.mips()
        );
        if !enterable(to) {
            return;
        }
        let base = base.min(image.mips());
        let count = count.min(image.mips() - base);
        let (dst_stage, dst_access, new_layout) = info(to);
        let runs = image.transition(base, count, to);
        let mut barriers = [vk::ImageMemoryBarrier2::default(); MAX_LEVELS];
        for (b, run) in barriers.iter_mut().zip(runs.iter()) {
            *b = {
                let (src_stage, src_access, old_layout) = info(run.from);
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(src_stage)
                    .src_access_mask(src_access)
                    .dst_stage_mask(dst_stage)
                    .dst_access_mask(dst_access)
                    .old_layout(old_layout)
                    .new_layout(new_layout)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .image(image.raw())
                    .subresource_range(
                        vk::ImageSubresourceRange::default()
                            .aspect_mask(aspect_of(image.format()))
                            .base_mip_level(run.base)
                            .level_count(run.count)
                            .layer_count(1),
                    )
            };
        }
        if runs.is_empty() {
            return;
        }
        let dep = vk::DependencyInfo::default().image_memory_barriers(&barriers[..runs.len()]);
        // SAFETY: recording state; the image is live and each run's old
        // layout is its tracked state (module invariant of `resource`).
        unsafe { self.d().cmd_pipeline_barrier2(self.raw, &dep) };
    }

    /// Makes `from` accesses visible to `to` accesses for every buffer: a
    /// global memory barrier (on cobble's one queue a per-buffer barrier
    /// orders nothing more).
    pub fn memory_barrier(&mut self, from: Access, to: Access) {
        let (src_stage, src_access, _) = info(from);
        let (dst_stage, dst_access, _) = info(to);
        let b = [vk::MemoryBarrier2::default()
            .src_stage_mask(src_stage)
            .src_access_mask(src_access)
            .dst_stage_mask(dst_stage)
            .dst_access_mask(dst_access)];
        let dep = vk::DependencyInfo::default().memory_barriers(&b);
        // SAFETY: recording state.
        unsafe { self.d().cmd_pipeline_barrier2(self.raw, &dep) };
    }

    /// Begins dynamic rendering into `colors` (in state `ColorAttachment`)
    /// and optional `depth` (in state `DepthAttachment`; `Some(value)`
    /// clears to the value, `None` loads); `General` is accepted for
    /// either. Every attachment is stored.
    /// Sets a full-target viewport (y down, depth 0..1) and scissor.
    pub fn begin_rendering(
        &mut self,
        colors: &[ColorTarget],
        depth: Option<(&Image, Option<f32>)>,
    ) {
        let (w, h) = colors
            .first()
            .map(|c| (c.image.width(), c.image.height()))
            .or(depth.map(|(d, _)| (d.width(), d.height())))
            .unwrap_or((1, 1));
        self.begin_rendering_in(colors, depth, [0, 0, w, h]);
    }

    /// [`CommandBuffer::begin_rendering`] restricted to the rectangle
    /// `[x, y, w, h]` of the attachments (which must hold it): the render
    /// area (clears touch only it), the viewport (y down, depth 0..1) and
    /// the scissor.
    pub fn begin_rendering_in(
        &mut self,
        colors: &[ColorTarget],
        depth: Option<(&Image, Option<f32>)>,
        rect: [u32; 4],
    ) {
        let [x, y, w, h] = rect;
        debug_assert!(
            colors.len() <= MAX_COLOR_TARGETS,
            "{} colour targets",
            colors.len()
        );
        let colors = &colors[..colors.len().min(MAX_COLOR_TARGETS)];
        let mut atts = [vk::RenderingAttachmentInfo::default(); MAX_COLOR_TARGETS];
        for (a, c) in atts.iter_mut().zip(colors) {
            let clear = c.clear.map(|float32| vk::ClearValue {
                color: vk::ClearColorValue { float32 },
            });
            let allowed = [Access::ColorAttachment, Access::General];
            *a = attachment(c.image, &allowed, "colour attachment", clear);
        }
        let atts = &atts[..colors.len()];
        let depth_att = depth.map(|(img, clear)| {
            let clear = clear.map(|depth| vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue { depth, stencil: 0 },
            });
            let allowed = [Access::DepthAttachment, Access::General];
            attachment(img, &allowed, "depth attachment", clear)
        });
        let area = vk::Rect2D {
            offset: vk::Offset2D {
                x: x as i32,
                y: y as i32,
            },
            extent: vk::Extent2D {
                width: w,
                height: h,
            },
        };
        let mut ri = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(atts);
        if let Some(d) = depth_att.as_ref() {
            ri = ri.depth_attachment(d);
        }
        let viewport = [vk::Viewport {
            x: x as f32,
            y: y as f32,
            width: w as f32,
            height: h as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        // SAFETY: attachments are live and in their tracked layouts.
        unsafe {
            self.d().cmd_begin_rendering(self.raw, &ri);
            self.d().cmd_set_viewport(self.raw, 0, &viewport);
            self.d().cmd_set_scissor(self.raw, 0, &[area]);
        }
    }

    /// Restricts the following draws to the rectangle at (`x`, `y`) of
    /// `w` × `h` pixels of the current rendering area (viewport and
    /// scissor), e.g. one tile of an atlas.
    pub fn set_viewport(&mut self, x: u32, y: u32, w: u32, h: u32) {
        let viewport = [vk::Viewport {
            x: x as f32,
            y: y as f32,
            width: w as f32,
            height: h as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let rect = vk::Rect2D {
            offset: vk::Offset2D {
                x: x as i32,
                y: y as i32,
            },
            extent: vk::Extent2D {
                width: w,
                height: h,
            },
        };
        // SAFETY: recording state; viewport and scissor are dynamic.
        unsafe {
            self.d().cmd_set_viewport(self.raw, 0, &viewport);
            self.d().cmd_set_scissor(self.raw, 0, &[rect]);
        }
    }

    /// Ends dynamic rendering.
    pub fn end_rendering(&mut self) {
        // SAFETY: paired with `begin_rendering`.
        unsafe { self.d().cmd_end_rendering(self.raw) };
    }

    /// Binds a graphics or compute pipeline.
    pub fn bind_pipeline(&mut self, p: &Pipeline) {
        // SAFETY: recording state; pipeline live.
        unsafe {
            self.d()
                .cmd_bind_pipeline(self.raw, p.bind_point(), p.raw())
        };
    }

    /// Pushes set 0 of `p`'s layout.
    pub fn push_descriptors(&mut self, p: &Pipeline, descriptors: &[Descriptor]) {
        // One image and one buffer info per descriptor, so write `i` points
        // at entry `i` of whichever it uses.
        // On the stack (binding a draw allocates nothing).
        debug_assert!(
            descriptors.len() <= MAX_DESCRIPTORS,
            "{} descriptors",
            descriptors.len()
        );
        let descriptors = &descriptors[..descriptors.len().min(MAX_DESCRIPTORS)];
        let mut images = [vk::DescriptorImageInfo::default(); MAX_DESCRIPTORS];
        let mut buffers = [vk::DescriptorBufferInfo::default(); MAX_DESCRIPTORS];
        for ((d, image), buffer) in descriptors.iter().zip(&mut images).zip(&mut buffers) {
            let (view, sampler) = match d {
                Descriptor::Sampled { view, sampler, .. } => (*view, *sampler),
                Descriptor::Storage { view, .. } => (*view, vk::Sampler::null()),
                Descriptor::Uniform { .. } | Descriptor::StorageBuffer { .. } => {
                    (vk::ImageView::null(), vk::Sampler::null())
                }
            };
            *image = vk::DescriptorImageInfo::default()
                .image_view(view)
                .sampler(sampler)
                .image_layout(descriptor_layout(d.kind()));
            if let Descriptor::Uniform { buffer: b, .. }
            | Descriptor::StorageBuffer { buffer: b, .. } = d
            {
                *buffer = vk::DescriptorBufferInfo::default()
                    .buffer(b.raw())
                    .offset(0)
                    .range(vk::WHOLE_SIZE);
            }
        }
        let mut writes = [vk::WriteDescriptorSet::default(); MAX_DESCRIPTORS];
        for (i, (w, d)) in writes.iter_mut().zip(descriptors).enumerate() {
            let base = vk::WriteDescriptorSet::default()
                .dst_binding(d.binding())
                .descriptor_type(descriptor_type(d.kind()));
            *w = match d {
                Descriptor::Uniform { .. } | Descriptor::StorageBuffer { .. } => {
                    base.buffer_info(std::slice::from_ref(&buffers[i]))
                }
                _ => base.image_info(std::slice::from_ref(&images[i])),
            };
        }
        let writes = &writes[..descriptors.len()];
        // SAFETY: layout has the push-descriptor flag; resources are live.
        unsafe {
            self.shared.push_descriptor.cmd_push_descriptor_set(
                self.raw,
                p.bind_point(),
                p.layout(),
                0,
                writes,
            )
        };
    }

    /// Sets push constants (all stages of the layout) from `bytes`.
    pub fn push_constants(&mut self, p: &Pipeline, bytes: &[u8]) {
        // SAFETY: the layout's range covers `bytes` for these stages.
        unsafe {
            self.d()
                .cmd_push_constants(self.raw, p.layout(), p.push_stages(), 0, bytes)
        };
    }

    /// Sets which winding is front-facing for the following draws:
    /// counter-clockwise normally, clockwise for a mirroring transform (a
    /// model matrix with a negative determinant reverses every triangle).
    pub fn set_front_face(&mut self, clockwise: bool) {
        let face = if clockwise {
            vk::FrontFace::CLOCKWISE
        } else {
            vk::FrontFace::COUNTER_CLOCKWISE
        };
        // SAFETY: recording state; graphics pipelines make it dynamic.
        unsafe { self.d().cmd_set_front_face(self.raw, face) };
    }

    /// Binds a vertex buffer at binding 0 and an index buffer (u32).
    pub fn bind_mesh(&mut self, vertices: &Buffer, indices: &Buffer) {
        // SAFETY: live buffers with the right usage flags.
        unsafe {
            self.d()
                .cmd_bind_vertex_buffers(self.raw, 0, &[vertices.raw()], &[0]);
            self.d()
                .cmd_bind_index_buffer(self.raw, indices.raw(), 0, vk::IndexType::UINT32);
        }
    }

    /// Indexed draw of `count` indices.
    pub fn draw_indexed(&mut self, count: u32) {
        // SAFETY: a graphics pipeline and mesh are bound.
        unsafe { self.d().cmd_draw_indexed(self.raw, count, 1, 0, 0, 0) };
    }

    /// Indexed draw of `count` indices starting at index `first` of the
    /// bound index buffer.
    pub fn draw_indexed_range(&mut self, first: u32, count: u32) {
        // SAFETY: a graphics pipeline and mesh are bound.
        unsafe { self.d().cmd_draw_indexed(self.raw, count, 1, first, 0, 0) };
    }

    /// Instanced indexed draw: `count` indices from index `first` of the
    /// bound index buffer, instances `first_instance ..
    /// first_instance + instances` (`gl_InstanceIndex` counts from
    /// `first_instance`).
    pub fn draw_indexed_instanced(
        &mut self,
        first: u32,
        count: u32,
        first_instance: u32,
        instances: u32,
    ) {
        // SAFETY: a graphics pipeline and mesh are bound.
        unsafe {
            self.d()
                .cmd_draw_indexed(self.raw, count, instances, first, 0, first_instance)
        };
    }

    /// Compute dispatch.
    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) {
        // SAFETY: a compute pipeline is bound.
        unsafe { self.d().cmd_dispatch(self.raw, x, y, z) };
    }

    /// Copies the whole of `src` to the start of `dst`.
    pub fn copy_buffer(&mut self, src: &Buffer, dst: &Buffer) {
        let region = [vk::BufferCopy {
            src_offset: 0,
            dst_offset: 0,
            size: src.size().min(dst.size()),
        }];
        // SAFETY: live buffers with TRANSFER usage.
        unsafe {
            self.d()
                .cmd_copy_buffer(self.raw, src.raw(), dst.raw(), &region)
        };
    }

    /// Copies a whole buffer into mip `level` of `image`, which must be in
    /// state `TransferWrite` (or `General`).
    pub fn copy_buffer_to_image(&mut self, buffer: &Buffer, image: &Image, level: u32) {
        let region = [image_copy(image, level)];
        let layout = layout_in(image, level, TRANSFER_DST, "copy destination");
        // SAFETY: the image is live and in its tracked layout.
        unsafe {
            self.d()
                .cmd_copy_buffer_to_image(self.raw, buffer.raw(), image.raw(), layout, &region)
        };
    }

    /// Copies every level of `image` from `buffer`, level l tightly packed
    /// at `offsets[l]`; every level must be in state `TransferWrite` (or
    /// `General`).
    pub fn copy_buffer_to_levels(&mut self, buffer: &Buffer, image: &Image, offsets: &[u64]) {
        let regions: Vec<_> = offsets
            .iter()
            .enumerate()
            .map(|(l, o)| image_copy(image, l as u32).buffer_offset(*o))
            .collect();
        let layout = layout_in(image, 0, TRANSFER_DST, "copy destination");
        debug_assert!(
            (1..image.mips()).all(|l| image.state(l) == image.state(0)),
            "copy: the levels of an image are in different states"
        );
        // SAFETY: the image is live and every level in its tracked layout;
        // each region lies inside the buffer (the caller's offsets).
        unsafe {
            self.d()
                .cmd_copy_buffer_to_image(self.raw, buffer.raw(), image.raw(), layout, &regions)
        };
    }

    /// Copies mip 0 of `image` into `buffer`, tightly packed. Level 0 must
    /// be in state `TransferRead` (or `General`): the barrier there, and
    /// any after, are the caller's.
    pub fn copy_image_to_buffer(&mut self, image: &Image, buffer: &Buffer) {
        let region = [image_copy(image, 0)];
        let layout = layout_in(image, 0, TRANSFER_SRC, "copy source");
        // SAFETY: the image is live and in its tracked layout.
        unsafe {
            self.d()
                .cmd_copy_image_to_buffer(self.raw, image.raw(), layout, buffer.raw(), &region)
        };
    }

    /// Clears every level of a colour `image`; every level must be in state
    /// `TransferWrite` (or `General`), all in the same one.
    pub fn clear_color(&mut self, image: &Image, color: [f32; 4]) {
        let layout = layout_in(image, 0, TRANSFER_DST, "clear");
        debug_assert!(
            (1..image.mips()).all(|l| image.state(l) == image.state(0)),
            "clear: the levels of an image are in different states"
        );
        let range = [vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(image.mips())
            .layer_count(1)];
        // SAFETY: colour image, live, in its tracked transfer-capable layout.
        unsafe {
            self.d().cmd_clear_color_image(
                self.raw,
                image.raw(),
                layout,
                &vk::ClearColorValue { float32: color },
                &range,
            )
        };
    }

    /// Linear blit of level `level-1` (state `TransferRead`) into `level`
    /// (state `TransferWrite`); `General` is accepted for either.
    pub fn blit_down(&mut self, image: &Image, level: u32) {
        let dim = |v: u32, l: u32| (v >> l).max(1) as i32;
        let sub = |l: u32| {
            vk::ImageSubresourceLayers::default()
                .aspect_mask(vk::ImageAspectFlags::COLOR)
                .mip_level(l)
                .layer_count(1)
        };
        let (w, h) = (image.width(), image.height());
        let region = [vk::ImageBlit::default()
            .src_subresource(sub(level - 1))
            .src_offsets([
                vk::Offset3D::default(),
                vk::Offset3D {
                    x: dim(w, level - 1),
                    y: dim(h, level - 1),
                    z: 1,
                },
            ])
            .dst_subresource(sub(level))
            .dst_offsets([
                vk::Offset3D::default(),
                vk::Offset3D {
                    x: dim(w, level),
                    y: dim(h, level),
                    z: 1,
                },
            ])];
        let src = layout_in(image, level - 1, TRANSFER_SRC, "blit source");
        let dst = layout_in(image, level, TRANSFER_DST, "blit destination");
        // SAFETY: both levels are live and in their tracked layouts.
        unsafe {
            self.d().cmd_blit_image(
                self.raw,
                image.raw(),
                src,
                image.raw(),
                dst,
                &region,
                vk::Filter::LINEAR,
            )
        };
    }

    /// Resets every query of `pool` (must precede its timestamps).
    pub fn reset_queries(&mut self, pool: &TimestampPool) {
        // SAFETY: live pool, outside rendering.
        unsafe {
            self.d()
                .cmd_reset_query_pool(self.raw, pool.raw(), 0, pool.count())
        };
    }

    /// Writes timestamp `index` after all prior work completes.
    pub fn timestamp(&mut self, pool: &TimestampPool, index: u32) {
        // SAFETY: index < count, reset earlier in this buffer.
        unsafe {
            self.d().cmd_write_timestamp2(
                self.raw,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                pool.raw(),
                index,
            )
        };
    }

    /// Ends recording and submits, signalling the next timeline value after
    /// waiting for `waits` (timeline semaphore, value) at all stages. The
    /// buffer remembers the value; [`CommandBuffer::restart`] reuses it once
    /// the value has completed. Fails with [`VkError::Invalid`] when the
    /// buffer was already submitted since it last began, or is borrowed.
    pub fn submit(&mut self, waits: &[(&Semaphore, u64)]) -> Result<SubmitIndex> {
        self.submit_with(waits, &[], &[])
    }

    /// Fails with [`VkError::Invalid`] unless the buffer is cobble's own and
    /// recording, i.e. unless it can take more commands and be submitted;
    /// `what` names the operation in the error.
    pub(crate) fn check_recording(&self, what: &str) -> Result<()> {
        self.own_pool(what)?;
        if self.last_submit.is_some() {
            return Err(VkError::Invalid(format!(
                "{what} of a command buffer already submitted (restart it first)"
            )));
        }
        Ok(())
    }

    /// [`CommandBuffer::submit`] with binary semaphores too (the swapchain's
    /// acquire and render-finished semaphores): waits for each of
    /// `binary_waits` at its stages and signals each of `binary_signals`
    /// once every command has completed, besides the timeline.
    pub(crate) fn submit_with(
        &mut self,
        waits: &[(&Semaphore, u64)],
        binary_waits: &[(vk::Semaphore, vk::PipelineStageFlags2)],
        binary_signals: &[vk::Semaphore],
    ) -> Result<SubmitIndex> {
        self.check_recording("submit")?;
        // From here on the buffer is no longer recording; until the queue
        // accepts it, nothing of it will run.
        self.last_submit = Some(0);
        // SAFETY: recording state.
        unsafe { self.d().end_command_buffer(self.raw) }.call("vkEndCommandBuffer")?;
        let wait: Vec<_> = waits
            .iter()
            .map(|(s, v)| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(s.raw())
                    .value(*v)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .chain(binary_waits.iter().map(|(s, stages)| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(*s)
                    .stage_mask(*stages)
            }))
            .collect();
        let signal: Vec<_> = binary_signals
            .iter()
            .map(|s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(*s)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .collect();
        let value = submit_batch(&self.shared, Some(self.raw), &wait, &signal)?;
        self.last_submit = Some(value);
        Ok(SubmitIndex(value))
    }
}

/// Submits one batch to the device's queue: `cmd` (or no commands) after
/// `waits`, signalling `signals` and the device timeline's next value,
/// which it returns. The one place cobble calls `vkQueueSubmit2`; the
/// submit lock makes the queue access and the timeline's order one.
pub(crate) fn submit_batch(
    shared: &DeviceShared,
    cmd: Option<vk::CommandBuffer>,
    waits: &[vk::SemaphoreSubmitInfo],
    signals: &[vk::SemaphoreSubmitInfo],
) -> Result<u64> {
    let _guard = shared.lock_queue()?;
    let value = shared.submitted.load(Ordering::SeqCst) + 1;
    let cbi: Vec<_> = cmd
        .iter()
        .map(|c| vk::CommandBufferSubmitInfo::default().command_buffer(*c))
        .collect();
    let mut signal = signals.to_vec();
    signal.push(
        vk::SemaphoreSubmitInfo::default()
            .semaphore(shared.timeline)
            .value(value)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS),
    );
    let submit = [vk::SubmitInfo2::default()
        .command_buffer_infos(&cbi)
        .wait_semaphore_infos(waits)
        .signal_semaphore_infos(&signal)];
    // SAFETY: the queue is externally synchronised by the submit lock; the
    // caller passes live semaphores and an executable command buffer.
    unsafe {
        shared
            .raw
            .queue_submit2(shared.queue, &submit, vk::Fence::null())
    }
    .call("vkQueueSubmit2")?;
    shared.submitted.store(value, Ordering::SeqCst);
    Ok(value)
}

/// States a transfer may read an image level in.
/// Bytes of a debug label's name, nul included (longer names are cut).
const LABEL_BYTES: usize = 256;
/// Colour attachments one rendering may have.
pub const MAX_COLOR_TARGETS: usize = 8;
/// Descriptors one push may carry.
pub const MAX_DESCRIPTORS: usize = 16;

const TRANSFER_SRC: &[Access] = &[Access::TransferRead, Access::General];
/// States a transfer may write an image level in.
const TRANSFER_DST: &[Access] = &[Access::TransferWrite, Access::General];

/// The layout of `level` of `image` by its tracked state, which must be one
/// of `allowed` for the command `what` (checked in debug builds; in release
/// a wrong state reaches validation as a wrong layout).
fn layout_in(image: &Image, level: u32, allowed: &[Access], what: &str) -> vk::ImageLayout {
    let state = image.state(level);
    debug_assert!(
        allowed.contains(&state),
        "{what}: level {level} of image {:?} is in {state:?}, not one of {allowed:?}",
        image.raw()
    );
    info(state).2
}

/// An attachment of level 0 of `image` in its tracked layout (one of
/// `allowed`, debug-asserted as `what`), cleared to `clear` or loaded,
/// and stored.
fn attachment(
    image: &Image,
    allowed: &[Access],
    what: &str,
    clear: Option<vk::ClearValue>,
) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(image.view())
        .image_layout(layout_in(image, 0, allowed, what))
        .load_op(if clear.is_some() {
            vk::AttachmentLoadOp::CLEAR
        } else {
            vk::AttachmentLoadOp::LOAD
        })
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(clear.unwrap_or_default())
}

fn image_copy(image: &Image, level: u32) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(aspect_of(image.format()))
                .mip_level(level)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D {
            width: (image.width() >> level).max(1),
            height: (image.height() >> level).max(1),
            depth: 1,
        })
}

/// Begins recording `raw` (fresh, or its pool just reset) for one submission.
fn begin(shared: &DeviceShared, raw: vk::CommandBuffer) -> Result<()> {
    let info =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: `raw` is in the initial state and its pool is not in use.
    unsafe { shared.raw.begin_command_buffer(raw, &info) }.call("vkBeginCommandBuffer")
}

impl Drop for CommandBuffer {
    fn drop(&mut self) {
        // A borrowed buffer's pool is its engine's.
        if self.pool == vk::CommandPool::null() {
            return;
        }
        // Submitted or not, the pool goes through the deferred queue: after
        // submission the pool's value covers this buffer's execution.
        self.shared.defer(Garbage::CommandPool(self.pool));
    }
}
