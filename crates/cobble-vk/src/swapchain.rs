//! Presenting to a window: the swapchain of a [`Surface`], its images as
//! cobble [`Image`]s, and the frame protocol.
//!
//! A frame is [`Swapchain::acquire`] → record into a [`CommandBuffer`]
//! (the image is [`Swapchain::image`]) → [`Swapchain::present`], which
//! moves the image to [`Access::Present`], submits the buffer and queues
//! the present. `acquire` answers `None` when there is nothing to present
//! to: the swapchain is out of date (recreate it at the window's size) or
//! has no images because the window has a zero size (minimised: pause
//! until it has a size again, then recreate).
//!
//! Invariants:
//! - At most [`FRAMES_IN_FLIGHT`] frames are in flight: frame N uses slot
//!   N mod `FRAMES_IN_FLIGHT`, and `acquire` first waits on the device
//!   timeline for the slot's last submission (frame N−2's).
//! - Each slot's acquire semaphore is waited on by that slot's submission
//!   only, so the same wait guarantees it is unsignalled and unused before
//!   the next acquire signals it. An acquired frame that is never
//!   presented keeps its slot pending until `recreate` or drop, which
//!   consume the signal with an empty submission waiting on it.
//! - There is one render-finished semaphore per swapchain image, not per
//!   slot: presenting image i waits on semaphore i, and i is signalled
//!   again only after image i has been acquired again, i.e. after the
//!   presentation engine is done with that present.
//! - An acquired image's tracked state is [`Access::Acquired`]: whatever
//!   the previous frame left, its contents and layout are undefined now.
//! - Images, views and semaphores of a swapchain are destroyed only after
//!   the queue is idle (`vkQueueWaitIdle`, which covers presents the
//!   device timeline does not), on `recreate` and on drop; the surface
//!   outlives the swapchain (held by `Arc`).

use std::sync::Arc;

use ash::vk;

use crate::access::{info, Access};
use crate::command::{submit_batch, CommandBuffer};
use crate::conv;
use crate::device::{Device, SubmitIndex};
use crate::error::{CallExt, Result, VkError};
use crate::resource::Image;
use crate::surface::{Surface, SurfaceShared};
use crate::sync::create_binary;
pub use crate::types::PresentMode;

/// Frames that may be in flight at once (recorded and submitted, not yet
/// completed on the GPU). [`SwapchainFrame::slot`] is in `0..FRAMES_IN_FLIGHT`.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// How long `acquire` waits for the presentation engine to hand back an
/// image before failing with [`VkError::Timeout`].
const ACQUIRE_TIMEOUT_NS: u64 = 10_000_000_000;

/// Usage of every swapchain image: rendered into, cleared or copied into,
/// and copied from (screenshots).
const IMAGE_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw()
        | vk::ImageUsageFlags::TRANSFER_SRC.as_raw()
        | vk::ImageUsageFlags::TRANSFER_DST.as_raw(),
);

/// An acquired swapchain image, to be recorded into and handed back to
/// [`Swapchain::present`]. Not `Clone`: each acquire is presented once.
#[derive(Debug)]
#[must_use = "an acquired frame must be presented (or the swapchain recreated)"]
pub struct SwapchainFrame {
    index: u32,
    slot: usize,
    suboptimal: bool,
    generation: u64,
}

impl SwapchainFrame {
    /// The swapchain image's index.
    pub fn index(&self) -> u32 {
        self.index
    }

    /// The frame-in-flight slot, in `0..FRAMES_IN_FLIGHT`: state indexed by
    /// it (uniforms, command buffers) is free, its last frame completed.
    pub fn slot(&self) -> usize {
        self.slot
    }

    /// Whether the swapchain no longer matches the surface exactly; the
    /// image can still be presented, and recreating afterwards is advised.
    pub fn suboptimal(&self) -> bool {
        self.suboptimal
    }
}

/// How a present went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresentStatus {
    /// Presented; the swapchain matches the surface.
    Optimal,
    /// Presented, but the swapchain no longer matches the surface exactly.
    Suboptimal,
    /// Not presented: the surface changed (e.g. resized); recreate.
    OutOfDate,
}

/// What [`Swapchain::present`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PresentResult {
    /// The submission of the frame's command buffer (wait on it before
    /// reading anything the frame copied out, or restarting the buffer).
    pub submit: SubmitIndex,
    /// Whether the image was presented and whether the swapchain still matches the surface.
    pub status: PresentStatus,
}

impl PresentResult {
    /// Whether the swapchain should be recreated before the next frame.
    pub fn needs_recreate(&self) -> bool {
        self.status != PresentStatus::Optimal
    }
}

/// One frame-in-flight slot.
struct Slot {
    /// Signalled by the acquire of this slot's frame, waited on by its
    /// submission.
    acquired: vk::Semaphore,
    /// Timeline value of the slot's last submission (0: none).
    submitted: u64,
}

/// The frame acquired and not yet presented.
struct Pending {
    index: u32,
    slot: usize,
}

/// A swapchain on a [`Surface`] with its images, or none while the window
/// has a zero size.
pub struct Swapchain {
    device: Device,
    loader: ash::khr::swapchain::Device,
    surface: Arc<SurfaceShared>,
    /// Null while there is nothing to present to (zero size).
    raw: vk::SwapchainKHR,
    format: vk::SurfaceFormatKHR,
    /// Zero while `raw` is null.
    extent: vk::Extent2D,
    mode: PresentMode,
    /// The size last asked for (`new`, `recreate`), for `set_mode`.
    requested: (u32, u32),
    images: Vec<Image>,
    /// One per image: signalled by the frame's submission, waited on by
    /// its present.
    render_finished: Vec<vk::Semaphore>,
    slots: Vec<Slot>,
    /// Frames acquired so far; the next frame's slot is this mod
    /// `FRAMES_IN_FLIGHT`.
    frames: u64,
    /// Bumped by every (re)creation, so a frame from before is refused.
    generation: u64,
    pending: Option<Pending>,
}

impl Swapchain {
    /// The present modes `surface` supports on `device`, in
    /// [`PresentMode::ALL`] order (FIFO is always among them).
    pub fn supported_modes(device: &Device, surface: &Surface) -> Result<Vec<PresentMode>> {
        modes(device, &surface.shared)
    }

    /// Creates a swapchain of `width`×`height` (clamped to what the surface
    /// allows; where the surface has a fixed size, that size) presenting
    /// with `mode`. The format is 8-bit sRGB in the sRGB non-linear colour
    /// space (see [`conv::swapchain_format`]); images can be colour
    /// attachments and transfer sources and destinations; there is one
    /// more image than the surface's minimum, within its maximum.
    ///
    /// A zero width or height (or a surface of zero size) creates no
    /// swapchain: the result has no images and `acquire` answers `None`
    /// until [`Swapchain::recreate`] gets a size.
    ///
    /// Fails with [`VkError::UnsupportedPresentMode`] (listing the
    /// supported modes) for a mode the surface lacks, and with
    /// [`VkError::Invalid`] for a device not made with
    /// [`Device::with_surface`].
    pub fn new(
        device: &Device,
        surface: &Surface,
        width: u32,
        height: u32,
        mode: PresentMode,
    ) -> Result<Swapchain> {
        let shared = &device.shared;
        let loader = shared.swapchain.clone().ok_or_else(|| {
            VkError::Invalid(
                "the device was created without VK_KHR_swapchain: make it with \
                 Device::with_surface"
                    .into(),
            )
        })?;
        if !Arc::ptr_eq(&surface.shared.instance, &shared.instance) {
            return Err(VkError::Invalid(
                "the surface belongs to another instance than the device".into(),
            ));
        }
        let pd = shared.adapter.raw;
        if !surface.shared.supports(pd, shared.queue_family)? {
            return Err(VkError::NoSuitableDevice(format!(
                "{}: the device's queue family {} cannot present to this surface",
                shared.adapter.name, shared.queue_family
            )));
        }
        check_mode(device, &surface.shared, mode)?;
        let offered = surface.shared.formats(pd)?;
        let format = conv::swapchain_format(&offered).ok_or_else(|| {
            VkError::NoSuitableDevice(format!(
                "the surface offers no 8-bit sRGB format in the sRGB non-linear colour \
                 space (it offers {:?})",
                offered
                    .iter()
                    .map(|f| (f.format, f.color_space))
                    .collect::<Vec<_>>()
            ))
        })?;
        let mut swapchain = Swapchain {
            device: device.clone(),
            loader,
            surface: surface.shared.clone(),
            raw: vk::SwapchainKHR::null(),
            format,
            extent: vk::Extent2D::default(),
            mode,
            requested: (width, height),
            images: Vec::new(),
            render_finished: Vec::new(),
            slots: Vec::new(),
            frames: 0,
            generation: 0,
            pending: None,
        };
        // Pushed one by one so that drop destroys whatever was created.
        for i in 0..FRAMES_IN_FLIGHT {
            let acquired = create_binary(device, &format!("swapchain acquire {i}"))?;
            swapchain.slots.push(Slot {
                acquired,
                submitted: 0,
            });
        }
        swapchain.build(width, height)?;
        Ok(swapchain)
    }

    /// Replaces the swapchain with one of `width`×`height` (as in
    /// [`Swapchain::new`]), e.g. after a resize or an out-of-date result.
    /// Returns whether it now has images: `false` for a zero size, where
    /// nothing is created and `acquire` answers `None`.
    ///
    /// It waits for the queue to be idle before destroying the old images,
    /// views and semaphores: simple and always correct, at the cost of a
    /// stall on every resize. The old swapchain is passed as
    /// `oldSwapchain` and destroyed once the new one exists. A frame
    /// acquired and not presented is dropped (its image is never shown).
    pub fn recreate(&mut self, width: u32, height: u32) -> Result<bool> {
        self.build(width, height)
    }

    /// Switches to `mode`, recreating at the size last asked for; returns
    /// as [`Swapchain::recreate`]. An unsupported mode fails as in
    /// [`Swapchain::new`] and changes nothing.
    pub fn set_mode(&mut self, mode: PresentMode) -> Result<bool> {
        check_mode(&self.device, &self.surface, mode)?;
        self.mode = mode;
        let (width, height) = self.requested;
        self.build(width, height)
    }

    /// The images' format.
    pub fn format(&self) -> vk::Format {
        self.format.format
    }

    /// The images' size; zero while there are none.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The present mode.
    pub fn mode(&self) -> PresentMode {
        self.mode
    }

    /// Number of swapchain images (0 while the window has a zero size).
    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    /// Whether there is a swapchain to present to (false while the window
    /// has a zero size).
    pub fn has_images(&self) -> bool {
        !self.images.is_empty()
    }

    /// The image of an acquired frame, to record into. Its tracked state
    /// starts at [`Access::Acquired`]: move it to the state of its first
    /// use (e.g. `ColorAttachment`, `TransferWrite`) with a barrier.
    /// Panics for a frame of an earlier swapchain (before `recreate`).
    pub fn image(&self, frame: &SwapchainFrame) -> &Image {
        assert_eq!(
            frame.generation, self.generation,
            "a frame acquired before the swapchain was recreated"
        );
        &self.images[frame.index as usize]
    }

    /// Acquires the next image, after waiting until at most
    /// `FRAMES_IN_FLIGHT - 1` frames are in flight. `None` when there is
    /// nothing to present to: no images (zero size) or out of date (call
    /// [`Swapchain::recreate`] with the window's size). A suboptimal image
    /// is returned, flagged ([`SwapchainFrame::suboptimal`]).
    ///
    /// Fails with [`VkError::Invalid`] while the frame acquired before is
    /// not presented, and with [`VkError::Timeout`] when no image comes
    /// back within 10 s.
    pub fn acquire(&mut self) -> Result<Option<SwapchainFrame>> {
        if self.raw == vk::SwapchainKHR::null() {
            return Ok(None);
        }
        if let Some(p) = &self.pending {
            return Err(VkError::Invalid(format!(
                "acquire while image {} is acquired and not presented \
                 (present it, or recreate the swapchain)",
                p.index
            )));
        }
        let slot = (self.frames % FRAMES_IN_FLIGHT as u64) as usize;
        // Frame N-2's submission: it waited on this slot's semaphore.
        self.device.wait(SubmitIndex(self.slots[slot].submitted))?;
        // SAFETY: the swapchain and semaphore are live and externally
        // synchronised by `&mut self`; the semaphore is unsignalled with no
        // pending operation (its last waiter completed, just above).
        let acquired = unsafe {
            self.loader.acquire_next_image(
                self.raw,
                ACQUIRE_TIMEOUT_NS,
                self.slots[slot].acquired,
                vk::Fence::null(),
            )
        };
        let (index, suboptimal) = match acquired {
            Ok(acquired) => acquired,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => return Ok(None),
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => {
                return Err(VkError::Timeout("vkAcquireNextImageKHR"))
            }
            failed => failed.call("vkAcquireNextImageKHR")?,
        };
        self.images[index as usize].assume_state(Access::Acquired);
        self.pending = Some(Pending { index, slot });
        self.frames += 1;
        Ok(Some(SwapchainFrame {
            index,
            slot,
            suboptimal,
            generation: self.generation,
        }))
    }

    /// Finishes `frame`: records the image's move to [`Access::Present`]
    /// into `cmd`, submits `cmd` (waiting for the acquire at the stages of
    /// [`Access::Acquired`], signalling the device timeline and the image's
    /// render-finished semaphore), then queues the present, which waits on
    /// that semaphore. Out of date and suboptimal are results, not errors.
    ///
    /// Fails with [`VkError::Invalid`], submitting nothing, for a frame
    /// that is not the one acquired last or for a `cmd` that is not
    /// recording (already submitted, or borrowed).
    pub fn present(
        &mut self,
        cmd: &mut CommandBuffer,
        frame: SwapchainFrame,
    ) -> Result<PresentResult> {
        let current = matches!(
            &self.pending,
            Some(p) if p.index == frame.index && p.slot == frame.slot
        ) && frame.generation == self.generation;
        if !current {
            return Err(VkError::Invalid(format!(
                "present of image {} that is not this swapchain's acquired frame \
                 (acquired before a recreate, or already presented)",
                frame.index
            )));
        }
        cmd.check_recording("present")?;
        let index = frame.index as usize;
        cmd.barrier(&self.images[index], Access::Present);
        let acquired = self.slots[frame.slot].acquired;
        let finished = self.render_finished[index];
        let submit = cmd.submit_with(&[], &[(acquired, info(Access::Acquired).0)], &[finished])?;
        self.slots[frame.slot].submitted = submit.0;
        self.pending = None;

        let waits = [finished];
        let swapchains = [self.raw];
        let indices = [frame.index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let shared = &self.device.shared;
        let presented = {
            let _queue = shared.lock_queue()?;
            // SAFETY: the queue is externally synchronised by the lock, the
            // swapchain by `&mut self`; the image was acquired and the
            // semaphore is signalled by the submission just made.
            unsafe { self.loader.queue_present(shared.queue, &present) }
        };
        let status = match presented {
            Ok(false) => PresentStatus::Optimal,
            Ok(true) => PresentStatus::Suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => PresentStatus::OutOfDate,
            Err(result) => {
                return Err(VkError::Call {
                    call: "vkQueuePresentKHR",
                    result,
                })
            }
        };
        Ok(PresentResult { submit, status })
    }

    /// Retires the current images and creates the swapchain anew at
    /// `width`×`height` (none for a zero size), passing the old one as
    /// `oldSwapchain` and destroying it afterwards, whatever the outcome.
    fn build(&mut self, width: u32, height: u32) -> Result<bool> {
        self.retire()?;
        self.requested = (width, height);
        self.generation += 1;
        self.extent = vk::Extent2D::default();
        let old = std::mem::replace(&mut self.raw, vk::SwapchainKHR::null());
        let built = self.create(width, height, old);
        if old != vk::SwapchainKHR::null() {
            // SAFETY: `retire` waited for the queue to be idle and destroyed
            // the old images' views; `old` is retired (passed to the create
            // above, which retires it even when it fails) and unused.
            unsafe { self.loader.destroy_swapchain(old, None) };
        }
        built
    }

    fn create(&mut self, width: u32, height: u32, old: vk::SwapchainKHR) -> Result<bool> {
        if width == 0 || height == 0 {
            return Ok(false);
        }
        let pd = self.device.shared.adapter.raw;
        let caps = self.surface.capabilities(pd)?;
        let extent = clamp_extent(&caps, width, height);
        if extent.width == 0 || extent.height == 0 {
            return Ok(false);
        }
        if !caps.supported_usage_flags.contains(IMAGE_USAGE) {
            return Err(VkError::NoSuitableDevice(format!(
                "the surface's images lack usage {:?} (they support {:?})",
                IMAGE_USAGE & !caps.supported_usage_flags,
                caps.supported_usage_flags
            )));
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface.raw)
            .min_image_count(count)
            .image_format(self.format.format)
            .image_color_space(self.format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(IMAGE_USAGE)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(conv::present_mode(self.mode))
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: the surface is live and supported by the device's queue
        // family (checked in `new`); the values come from its capabilities;
        // `old` is this surface's previous swapchain or null.
        let raw =
            unsafe { self.loader.create_swapchain(&info, None) }.call("vkCreateSwapchainKHR")?;
        self.raw = raw;
        self.extent = extent;
        self.device.set_name(raw, "swapchain");
        // SAFETY: `raw` is live.
        let images =
            unsafe { self.loader.get_swapchain_images(raw) }.call("vkGetSwapchainImagesKHR")?;
        for (i, raw_image) in images.into_iter().enumerate() {
            // SAFETY: a single-level 2D image of the swapchain, in its
            // format and extent, living until the swapchain is destroyed,
            // which happens only after this wrapper is dropped and the
            // queue is idle (`retire`).
            let image = unsafe {
                Image::borrowed(
                    &self.device,
                    raw_image,
                    extent.width,
                    extent.height,
                    1,
                    self.format.format,
                )
            }?;
            self.device
                .set_name(image.raw(), &format!("swapchain image {i}"));
            self.device
                .set_name(image.view(), &format!("swapchain image {i} view"));
            self.images.push(image);
            let finished = create_binary(&self.device, &format!("swapchain render finished {i}"))?;
            self.render_finished.push(finished);
        }
        Ok(true)
    }

    /// Makes the current images, views and render-finished semaphores
    /// unused and destroys them: consumes a pending acquire, waits for the
    /// queue to be idle, drops the image wrappers and collects their views.
    /// The swapchain handle itself is left to the caller.
    fn retire(&mut self) -> Result<()> {
        let shared = self.device.shared.clone();
        if let Some(pending) = self.pending.take() {
            // Acquired, never presented: the acquire semaphore is (or will
            // be) signalled with nothing waiting. An empty submission waits
            // on it, so it is unsignalled once the queue is idle.
            let slot = &mut self.slots[pending.slot];
            let wait = [vk::SemaphoreSubmitInfo::default()
                .semaphore(slot.acquired)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            slot.submitted = submit_batch(&shared, None, &wait, &[])?;
        }
        if self.images.is_empty() && self.render_finished.is_empty() {
            return Ok(());
        }
        shared.queue_idle()?;
        // The views go to the deferred queue at the last submitted value,
        // which has completed: collecting destroys them now.
        self.images.clear();
        shared.collect(shared.completed()?);
        for semaphore in self.render_finished.drain(..) {
            // SAFETY: the queue is idle, so no submission or present waits
            // on or signals the semaphore.
            unsafe { shared.raw.destroy_semaphore(semaphore, None) };
        }
        Ok(())
    }
}

/// The modes `surface` supports on `device`, in [`PresentMode::ALL`] order.
fn modes(device: &Device, surface: &SurfaceShared) -> Result<Vec<PresentMode>> {
    let offered = surface.present_modes(device.shared.adapter.raw)?;
    Ok(PresentMode::ALL
        .into_iter()
        .filter(|m| offered.contains(&conv::present_mode(*m)))
        .collect())
}

/// Fails unless `surface` supports `mode` on `device`.
fn check_mode(device: &Device, surface: &SurfaceShared, mode: PresentMode) -> Result<()> {
    require(mode, modes(device, surface)?)
}

/// Fails with [`VkError::UnsupportedPresentMode`] unless `mode` is one of
/// `supported`.
fn require(mode: PresentMode, supported: Vec<PresentMode>) -> Result<()> {
    if supported.contains(&mode) {
        Ok(())
    } else {
        Err(VkError::UnsupportedPresentMode { mode, supported })
    }
}

/// The image extent for a request of `width`×`height`: the surface's
/// current extent where it has one (the window's size on most platforms),
/// else the request, clamped to the surface's limits.
fn clamp_extent(caps: &vk::SurfaceCapabilitiesKHR, width: u32, height: u32) -> vk::Extent2D {
    let wanted = if caps.current_extent.width != u32::MAX {
        caps.current_extent
    } else {
        vk::Extent2D { width, height }
    };
    let (min, max) = (caps.min_image_extent, caps.max_image_extent);
    vk::Extent2D {
        width: wanted.width.max(min.width).min(max.width),
        height: wanted.height.max(min.height).min(max.height),
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        if let Err(e) = self.retire() {
            log::error!("swapchain teardown: {e}");
        }
        let shared = &self.device.shared;
        // SAFETY: `retire` left the queue idle with no image, view or
        // render-finished semaphore left; nothing uses the swapchain or the
        // acquire semaphores (a pending acquire was consumed).
        unsafe {
            if self.raw != vk::SwapchainKHR::null() {
                self.loader.destroy_swapchain(self.raw, None);
            }
            for slot in &self.slots {
                shared.raw.destroy_semaphore(slot.acquired, None);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps(current: (u32, u32), min: (u32, u32), max: (u32, u32)) -> vk::SurfaceCapabilitiesKHR {
        let e = |(width, height)| vk::Extent2D { width, height };
        vk::SurfaceCapabilitiesKHR {
            current_extent: e(current),
            min_image_extent: e(min),
            max_image_extent: e(max),
            ..Default::default()
        }
    }

    #[test]
    fn extent_follows_the_surface_or_clamps_the_request() {
        let fixed = caps((640, 480), (1, 1), (4096, 4096));
        assert_eq!(
            clamp_extent(&fixed, 800, 600),
            vk::Extent2D {
                width: 640,
                height: 480
            }
        );
        let free = caps((u32::MAX, u32::MAX), (16, 16), (1024, 512));
        assert_eq!(
            clamp_extent(&free, 800, 600),
            vk::Extent2D {
                width: 800,
                height: 512
            }
        );
        assert_eq!(
            clamp_extent(&free, 1, 1),
            vk::Extent2D {
                width: 16,
                height: 16
            }
        );
        // A minimised window on some platforms: every extent is zero.
        let zero = caps((0, 0), (0, 0), (0, 0));
        assert_eq!(clamp_extent(&zero, 800, 600), vk::Extent2D::default());
    }

    #[test]
    fn an_unsupported_mode_is_refused_with_the_supported_ones() {
        use PresentMode::*;
        assert!(require(Mailbox, vec![Fifo, Mailbox]).is_ok());
        let err = require(Immediate, vec![Fifo, Mailbox]).unwrap_err();
        assert!(
            matches!(
                &err,
                VkError::UnsupportedPresentMode { mode: Immediate, supported }
                    if *supported == [Fifo, Mailbox]
            ),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            "present mode Immediate is not supported by the surface (supported: [Fifo, Mailbox])"
        );
    }

    #[test]
    fn the_format_is_srgb_in_the_preferred_order() {
        let f = |format, color_space| vk::SurfaceFormatKHR {
            format,
            color_space,
        };
        let linear = vk::ColorSpaceKHR::EXTENDED_SRGB_LINEAR_EXT;
        let srgb = vk::ColorSpaceKHR::SRGB_NONLINEAR;
        let offered = [
            f(vk::Format::B8G8R8A8_UNORM, srgb),
            f(vk::Format::B8G8R8A8_SRGB, linear),
            f(vk::Format::R8G8B8A8_SRGB, srgb),
            f(vk::Format::B8G8R8A8_SRGB, srgb),
        ];
        assert_eq!(conv::swapchain_format(&offered), Some(offered[3]));
        assert_eq!(conv::swapchain_format(&offered[..3]), Some(offered[2]));
        assert_eq!(conv::swapchain_format(&offered[..2]), None);
    }
}
