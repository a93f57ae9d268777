//! RAII buffers, images (with their default view) and samplers, and the
//! tracked [`Access`] state of every image level.
//!
//! Invariants:
//! - Dropping a resource never destroys it immediately; the handle is
//!   queued on the device and destroyed once the timeline passes every
//!   submission made before the drop. Images created with
//!   [`Image::borrowed`] (swapchain or engine images) are never destroyed by
//!   us.
//! - Every image remembers the state of each of its mip levels, starting at
//!   [`Access::Undefined`]. The state is *recording-order* state: it changes
//!   when a barrier is recorded ([`CommandBuffer::barrier`]), not when the
//!   GPU executes it. That is the GPU's state at that point of the command
//!   stream because cobble submits on one queue, in the order command
//!   buffers were recorded. Hence two limits: a command buffer that records
//!   barriers on an image and is then dropped unsubmitted leaves the image's
//!   state wrong, and two command buffers recorded concurrently (or
//!   submitted in another order than recorded) that both use one image are
//!   not supported. Commands recorded through `CommandBuffer::raw` are not
//!   seen; tell the image with [`Image::assume_state`].
//!
//! [`CommandBuffer::barrier`]: crate::CommandBuffer::barrier

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use crate::access::{writes, Access};
use crate::conv::{aspect_of, filter, memory_location};
use crate::device::{Device, DeviceShared, Garbage};
use crate::error::{CallExt, Result, VkError};
pub use crate::types::{ImageDesc, Memory};

fn allocate(
    shared: &DeviceShared,
    name: &str,
    requirements: vk::MemoryRequirements,
    memory: Memory,
    linear: bool,
) -> Result<Allocation> {
    let mut guard = shared
        .allocator
        .lock()
        .map_err(|_| VkError::Invalid("allocator lock poisoned".into()))?;
    let alloc = guard
        .as_mut()
        .ok_or_else(|| VkError::Invalid("allocator already dropped".into()))?;
    let allocation = alloc
        .allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: memory_location(memory),
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map_err(|source| VkError::Alloc {
            name: name.into(),
            source,
        })?;
    shared.allocations.fetch_add(1, Ordering::Relaxed);
    Ok(allocation)
}

/// A buffer or image just created, with no memory bound yet.
#[derive(Clone, Copy)]
enum Fresh {
    Buffer(vk::Buffer),
    Image(vk::Image),
}

/// Allocates memory for `fresh` (buffers linear, images optimal-tiled in
/// `memory`) and binds it. On failure the handle goes to the deferred queue
/// with whatever memory it got, so the caller only returns the error.
fn allocate_and_bind(
    shared: &DeviceShared,
    name: &str,
    fresh: Fresh,
    memory: Memory,
) -> Result<Allocation> {
    let d = &shared.raw;
    let garbage = |a| match fresh {
        Fresh::Buffer(b) => Garbage::Buffer(b, a),
        Fresh::Image(i) => Garbage::Image(i, a),
    };
    // SAFETY: `fresh` was just created on this device.
    let req = unsafe {
        match fresh {
            Fresh::Buffer(b) => d.get_buffer_memory_requirements(b),
            Fresh::Image(i) => d.get_image_memory_requirements(i),
        }
    };
    let linear = matches!(fresh, Fresh::Buffer(_));
    let allocation =
        allocate(shared, name, req, memory, linear).inspect_err(|_| shared.defer(garbage(None)))?;
    // SAFETY: the allocation satisfies `req` and is not freed before the
    // handle is destroyed (both go to the deferred queue together); nothing
    // is bound to the handle yet.
    let bound = unsafe {
        let (mem, offset) = (allocation.memory(), allocation.offset());
        match fresh {
            Fresh::Buffer(b) => d
                .bind_buffer_memory(b, mem, offset)
                .call("vkBindBufferMemory"),
            Fresh::Image(i) => d
                .bind_image_memory(i, mem, offset)
                .call("vkBindImageMemory"),
        }
    };
    match bound {
        Ok(()) => Ok(allocation),
        Err(e) => {
            shared.defer(garbage(Some(allocation)));
            Err(e)
        }
    }
}

/// A buffer with its memory.
pub struct Buffer {
    shared: Arc<DeviceShared>,
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
}

impl Buffer {
    /// Creates a buffer of `size` bytes.
    pub fn new(
        device: &Device,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        memory: Memory,
    ) -> Result<Self> {
        let shared = &device.shared;
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info.
        let raw = unsafe { shared.raw.create_buffer(&info, None) }.call("vkCreateBuffer")?;
        let allocation = allocate_and_bind(shared, name, Fresh::Buffer(raw), memory)?;
        shared.set_name(raw, name);
        Ok(Buffer {
            shared: shared.clone(),
            raw,
            allocation: Some(allocation),
            size,
        })
    }

    /// The raw handle.
    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// Size in bytes as requested.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Copies `data` to the start of a mapped buffer.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        self.write_at(0, data)
    }

    /// Copies `data` at byte `offset` of a mapped buffer.
    pub fn write_at(&mut self, offset: usize, data: &[u8]) -> Result<()> {
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| VkError::Invalid("buffer is not host-visible".into()))?;
        let end = offset
            .checked_add(data.len())
            .filter(|e| *e <= slice.len())
            .ok_or_else(|| VkError::Invalid("write past the end of the buffer".into()))?;
        slice[offset..end].copy_from_slice(data);
        Ok(())
    }

    /// The mapped contents (readback and upload buffers).
    pub fn read(&self) -> Result<&[u8]> {
        let size = self.size as usize;
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..size.min(s.len())])
            .ok_or_else(|| VkError::Invalid("buffer is not host-visible".into()))
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        self.shared
            .defer(Garbage::Buffer(self.raw, self.allocation.take()));
    }
}

/// A 2D image with memory and a view of all its levels.
pub struct Image {
    shared: Arc<DeviceShared>,
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
    width: u32,
    height: u32,
    mips: u32,
    format: vk::Format,
    owned: bool,
    /// Recording-order state of each level (see the module invariants).
    state: Mutex<Vec<Access>>,
}

/// Consecutive levels `[base, base+count)` of an image that were all in
/// state `from` before a transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LevelRun {
    pub(crate) from: Access,
    pub(crate) base: u32,
    pub(crate) count: u32,
}

/// Most mip levels an image can have (a 2D image of u32 sides).
pub(crate) const MAX_LEVELS: usize = 32;

/// The runs of one transition, on the stack (recording a barrier
/// allocates nothing); at most one run per level.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LevelRuns {
    runs: [LevelRun; MAX_LEVELS],
    len: usize,
}

impl Default for LevelRuns {
    fn default() -> Self {
        let empty = LevelRun {
            from: Access::Undefined,
            base: 0,
            count: 0,
        };
        LevelRuns {
            runs: [empty; MAX_LEVELS],
            len: 0,
        }
    }
}

impl LevelRuns {
    fn push(&mut self, run: LevelRun) {
        // An image has at most MAX_LEVELS levels, so there is room.
        if self.len < MAX_LEVELS {
            self.runs[self.len] = run;
            self.len += 1;
        }
    }

    fn last_mut(&mut self) -> Option<&mut LevelRun> {
        self.runs[..self.len].last_mut()
    }
}

impl std::ops::Deref for LevelRuns {
    type Target = [LevelRun];
    fn deref(&self) -> &[LevelRun] {
        &self.runs[..self.len]
    }
}

fn create_view(
    shared: &DeviceShared,
    image: vk::Image,
    format: vk::Format,
    base_mip: u32,
    mips: u32,
) -> Result<vk::ImageView> {
    let info = vk::ImageViewCreateInfo::default()
        .image(image)
        .view_type(vk::ImageViewType::TYPE_2D)
        .format(format)
        .subresource_range(
            vk::ImageSubresourceRange::default()
                .aspect_mask(aspect_of(format))
                .base_mip_level(base_mip)
                .level_count(mips)
                .layer_count(1),
        );
    // SAFETY: `image` is a live image of this device with these levels.
    unsafe { shared.raw.create_image_view(&info, None) }.call("vkCreateImageView")
}

/// Usages that allow an image view; transfer-only images get none.
const VIEW_USAGES: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::SAMPLED.as_raw()
        | vk::ImageUsageFlags::STORAGE.as_raw()
        | vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw()
        | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT.as_raw()
        | vk::ImageUsageFlags::INPUT_ATTACHMENT.as_raw(),
);

impl Image {
    /// Creates a device-local image and, when its usage allows one, a view
    /// of all its levels (`view()` is null for transfer-only images).
    pub fn new(device: &Device, desc: &ImageDesc) -> Result<Self> {
        let shared = &device.shared;
        device.check_image(desc)?;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })
            .mip_levels(desc.mips)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info.
        let raw = unsafe { shared.raw.create_image(&info, None) }.call("vkCreateImage")?;
        let allocation = allocate_and_bind(shared, desc.name, Fresh::Image(raw), Memory::Gpu)?;
        let view = if desc.usage.intersects(VIEW_USAGES) {
            create_view(shared, raw, desc.format, 0, desc.mips)
        } else {
            Ok(vk::ImageView::null())
        };
        let view = match view {
            Ok(v) => v,
            Err(e) => {
                shared.defer(Garbage::Image(raw, Some(allocation)));
                return Err(e);
            }
        };
        shared.set_name(raw, desc.name);
        shared.set_name(view, &format!("{} view", desc.name));
        Ok(Image {
            shared: shared.clone(),
            raw,
            view,
            allocation: Some(allocation),
            width: desc.width,
            height: desc.height,
            mips: desc.mips,
            format: desc.format,
            owned: true,
            state: Mutex::new(vec![Access::Undefined; desc.mips as usize]),
        })
    }

    /// Wraps an image cobble does not own (a swapchain or engine image).
    /// A view is created (and destroyed by us); the image never is.
    ///
    /// # Safety
    /// `raw` must be a live 2D image of `device` with at least `mips` levels
    /// of `format`, outliving this wrapper and every submission using it.
    pub unsafe fn borrowed(
        device: &Device,
        raw: vk::Image,
        width: u32,
        height: u32,
        mips: u32,
        format: vk::Format,
    ) -> Result<Self> {
        let view = create_view(&device.shared, raw, format, 0, mips)?;
        Ok(Image {
            shared: device.shared.clone(),
            raw,
            view,
            allocation: None,
            width,
            height,
            mips,
            format,
            owned: false,
            state: Mutex::new(vec![Access::Undefined; mips as usize]),
        })
    }

    /// A view of one mip level (for storage writes per level). The caller
    /// owns the returned view.
    pub fn level_view(&self, level: u32) -> Result<ImageView> {
        let view = create_view(&self.shared, self.raw, self.format, level, 1)?;
        Ok(ImageView {
            shared: self.shared.clone(),
            raw: view,
        })
    }

    /// The raw image handle.
    pub fn raw(&self) -> vk::Image {
        self.raw
    }
    /// View of all levels; null for a transfer-only image.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }
    /// Width of level 0 in texels.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Height of level 0 in texels.
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Number of mip levels.
    pub fn mips(&self) -> u32 {
        self.mips
    }
    /// Texel format.
    pub fn format(&self) -> vk::Format {
        self.format
    }
    /// Whether cobble owns (and will destroy) the image.
    pub fn owned(&self) -> bool {
        self.owned
    }

    /// The state level `level` is in after every command recorded so far
    /// (see the module invariants). Panics if `level >= mips()`.
    pub fn state(&self, level: u32) -> Access {
        let state = self.lock_state();
        assert!(
            level < self.mips,
            "level {level} of a {}-level image",
            self.mips
        );
        state[level as usize]
    }

    /// Declares that every level is in state `state` at this point of the
    /// command stream, without recording anything.
    ///
    /// For images cobble does not own ([`Image::borrowed`]: swapchain or
    /// engine images), which start as [`Access::Undefined`] here whatever
    /// their real layout: call it before recording anything on the image,
    /// with the state (layout and last access) the engine left it in, and
    /// again whenever the engine has used the image outside cobble. A wrong
    /// state makes cobble's next barrier name the wrong old layout or miss a
    /// dependency; validation reports both.
    pub fn assume_state(&self, state: Access) {
        self.lock_state().fill(state);
    }

    /// Moves levels `[base, base+count)` to `to` in the tracked state and
    /// returns the runs of levels that need a barrier, each with the state
    /// it leaves. A level needs none when it is already in `to` and `to`
    /// does not write (a read after the same read, in the same layout);
    /// a repeated write state still needs one (write after write).
    pub(crate) fn transition(&self, base: u32, count: u32, to: Access) -> LevelRuns {
        let mut state = self.lock_state();
        let levels = &mut state[base as usize..(base + count) as usize];
        let mut runs = LevelRuns::default();
        for (level, from) in (base..).zip(levels.iter_mut()) {
            if *from != to || writes(to) {
                match runs.last_mut() {
                    Some(r) if r.from == *from && r.base + r.count == level => r.count += 1,
                    _ => runs.push(LevelRun {
                        from: *from,
                        base: level,
                        count: 1,
                    }),
                }
            }
            *from = to;
        }
        runs
    }

    fn lock_state(&self) -> MutexGuard<'_, Vec<Access>> {
        // The state is plain data, whole after any panic: poisoning is moot.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        if self.view != vk::ImageView::null() {
            self.shared.defer(Garbage::ImageView(self.view));
        }
        // A borrowed image is its owner's to destroy.
        if self.owned {
            self.shared
                .defer(Garbage::Image(self.raw, self.allocation.take()));
        }
    }
}

/// An extra image view (e.g. one mip level) with deferred destruction.
pub struct ImageView {
    shared: Arc<DeviceShared>,
    raw: vk::ImageView,
}

impl ImageView {
    /// The raw view handle.
    pub fn raw(&self) -> vk::ImageView {
        self.raw
    }
}

impl Drop for ImageView {
    fn drop(&mut self) {
        self.shared.defer(Garbage::ImageView(self.raw));
    }
}

/// Sampler settings cobble uses.
#[derive(Clone, Copy, Debug)]
pub struct SamplerDesc {
    /// Address modes for u and v (w takes u's).
    pub address: [vk::SamplerAddressMode; 2],
    /// Linear filtering (and linear mip blending); `false` for nearest.
    pub linear: bool,
    /// The nearest texel when magnified whatever `linear` says
    /// (minification keeps `linear`'s filter).
    pub magnify_nearest: bool,
    /// Sample the whole mip chain; `false` clamps to level 0.
    pub mipmaps: bool,
    /// 1.0 disables anisotropic filtering.
    pub anisotropy: f32,
}

/// A sampler.
pub struct Sampler {
    shared: Arc<DeviceShared>,
    raw: vk::Sampler,
}

impl Sampler {
    /// Creates a sampler from `desc`.
    pub fn new(device: &Device, name: &str, desc: &SamplerDesc) -> Result<Self> {
        let (filter, mipmap_mode) = filter(desc.linear);
        let mag = if desc.magnify_nearest {
            vk::Filter::NEAREST
        } else {
            filter
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(mag)
            .min_filter(filter)
            .mipmap_mode(mipmap_mode)
            .address_mode_u(desc.address[0])
            .address_mode_v(desc.address[1])
            .address_mode_w(desc.address[0])
            .anisotropy_enable(desc.anisotropy > 1.0)
            .max_anisotropy(desc.anisotropy.max(1.0))
            .min_lod(0.0)
            .max_lod(if desc.mipmaps {
                vk::LOD_CLAMP_NONE
            } else {
                0.0
            });
        // Anisotropy was enabled at device creation.
        Self::create(device, name, &info)
    }

    fn create(device: &Device, name: &str, info: &vk::SamplerCreateInfo) -> Result<Self> {
        // SAFETY: a valid create info (the callers' settings are supported).
        let raw =
            unsafe { device.shared.raw.create_sampler(info, None) }.call("vkCreateSampler")?;
        device.shared.set_name(raw, name);
        Ok(Sampler {
            shared: device.shared.clone(),
            raw,
        })
    }

    /// A depth-comparison sampler for shadow maps (`sampler2DShadow`):
    /// bilinear filtering of the comparison results (`LESS_OR_EQUAL`: 1
    /// where the reference is at or in front of the stored depth), clamped
    /// to the edge, level 0 only.
    pub fn shadow(device: &Device, name: &str) -> Result<Self> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL)
            .min_lod(0.0)
            .max_lod(0.0);
        Self::create(device, name, &info)
    }

    /// The raw sampler handle.
    pub fn raw(&self) -> vk::Sampler {
        self.raw
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        self.shared.defer(Garbage::Sampler(self.raw));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::InstanceDesc;

    fn run(from: Access, base: u32, count: u32) -> LevelRun {
        LevelRun { from, base, count }
    }

    #[test]
    fn transition_groups_levels_by_old_state_and_skips_repeated_reads() {
        use Access::*;
        let device = Device::new(&InstanceDesc {
            validation: true,
            extensions: Vec::new(),
        })
        .unwrap();
        let image = Image::new(
            &device,
            &ImageDesc {
                name: "runs",
                width: 64,
                height: 64,
                mips: 6,
                format: vk::Format::R8G8B8A8_UNORM,
                usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            },
        )
        .unwrap();
        assert_eq!(
            *image.transition(0, 6, TransferWrite),
            [run(Undefined, 0, 6)]
        );
        // Write after the same write: every level, one run.
        assert_eq!(
            *image.transition(2, 2, TransferWrite),
            [run(TransferWrite, 2, 2)]
        );
        assert_eq!(
            *image.transition(1, 2, FragmentSampled),
            [run(TransferWrite, 1, 2)]
        );
        // Levels 1 and 2 are already FragmentSampled: they split the rest.
        assert_eq!(
            *image.transition(0, 6, FragmentSampled),
            [run(TransferWrite, 0, 1), run(TransferWrite, 3, 3)]
        );
        assert_eq!(*image.transition(0, 6, FragmentSampled), []);
        image.assume_state(ComputeRead);
        assert_eq!(*image.transition(4, 2, General), [run(ComputeRead, 4, 2)]);
        assert_eq!(
            *image.transition(0, 6, TransferRead),
            [run(ComputeRead, 0, 4), run(General, 4, 2)]
        );
        assert_eq!(device.log().counts(), (0, 0), "{}", device.log().report());
    }
}
