//! Uploads and readbacks through staging buffers: one submission each,
//! waited on before returning (setup and test paths, not per-frame paths).

use ash::vk;

use crate::access::Access;
use crate::command::CommandBuffer;
use crate::conv::texel_bytes;
use crate::device::{Device, SubmitIndex};
use crate::error::{Result, VkError};
use crate::resource::{Buffer, Image};
use crate::types::Memory;

/// Creates a device-local buffer holding `data` (one submission, waited
/// on).
pub fn upload_buffer(
    device: &Device,
    name: &str,
    data: &[u8],
    usage: vk::BufferUsageFlags,
) -> Result<Buffer> {
    let (buffer, done) = upload_buffer_async(device, name, data, usage)?;
    device.wait(done)?;
    Ok(buffer)
}

/// [`upload_buffer`] without the wait: returns the buffer and the
/// submission that fills it. The copy is followed, in that submission, by
/// a barrier to every later vertex and index read on the queue (and, for a
/// uniform buffer, shader reads), so later submissions on the same queue
/// may use the buffer at once; work elsewhere waits on the returned value
/// of [`Device::timeline_semaphore`], and the host on [`Device::wait`].
/// The staging buffer's destruction is deferred past the submission.
pub fn upload_buffer_async(
    device: &Device,
    name: &str,
    data: &[u8],
    usage: vk::BufferUsageFlags,
) -> Result<(Buffer, SubmitIndex)> {
    let mut staging = Buffer::new(
        device,
        &format!("{name} staging"),
        data.len() as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        Memory::Upload,
    )?;
    staging.write(data)?;
    let buffer = Buffer::new(
        device,
        name,
        data.len() as u64,
        usage | vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Gpu,
    )?;
    let mut cmd = CommandBuffer::new(device, &format!("upload {name}"))?;
    cmd.copy_buffer(&staging, &buffer);
    cmd.memory_barrier(Access::TransferWrite, Access::VertexInput);
    if usage.intersects(vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER)
    {
        cmd.memory_barrier(Access::TransferWrite, Access::General);
    }
    let done = cmd.submit(&[])?;
    Ok((buffer, done))
}

/// Records a write of `data` (tightly packed mip 0) into `image`: moves
/// every level to `TransferWrite` and copies level 0, leaving every level
/// in `TransferWrite` state. Record the following barrier yourself; keep
/// the returned staging buffer until the submission completes (dropping it
/// defers its destruction, so dropping it right away is also safe).
pub fn upload_level0(
    cmd: &mut CommandBuffer,
    device: &Device,
    image: &Image,
    data: &[u8],
) -> Result<Buffer> {
    let expect = image.width() as usize * image.height() as usize * texel_bytes(image.format())?;
    if data.len() != expect {
        return Err(VkError::Invalid(format!(
            "upload of {} bytes into a {}x{} {:?} image (expects {expect})",
            data.len(),
            image.width(),
            image.height(),
            image.format()
        )));
    }
    let mut staging = Buffer::new(
        device,
        "image staging",
        data.len() as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        Memory::Upload,
    )?;
    staging.write(data)?;
    cmd.barrier(image, Access::TransferWrite);
    cmd.copy_buffer_to_image(&staging, image, 0);
    Ok(staging)
}

/// Records a write of every level of `image` from `levels` (level l
/// tightly packed, whole blocks for a block-compressed format; one slice
/// per level): moves every level to `TransferWrite` (where they are left)
/// and copies them from one staging buffer, returned to be kept until the
/// submission completes (as [`upload_level0`]'s).
pub fn upload_levels(
    cmd: &mut CommandBuffer,
    device: &Device,
    image: &Image,
    levels: &[Vec<u8>],
) -> Result<Buffer> {
    if levels.len() != image.mips() as usize {
        return Err(VkError::Invalid(format!(
            "upload of {} levels into an image of {}",
            levels.len(),
            image.mips()
        )));
    }
    let mut offsets = Vec::with_capacity(levels.len());
    let mut total = 0u64;
    for (l, data) in levels.iter().enumerate() {
        let (w, h) = ((image.width() >> l).max(1), (image.height() >> l).max(1));
        let expect = crate::conv::level_bytes(image.format(), w, h);
        if expect != Some(data.len() as u64) {
            return Err(VkError::Invalid(format!(
                "upload of {} bytes into level {l} ({w}x{h}) of a {:?} image (expects {expect:?})",
                data.len(),
                image.format()
            )));
        }
        // Offsets of a block-compressed copy are multiples of the block
        // size; 16 serves every format.
        total = total.next_multiple_of(16);
        offsets.push(total);
        total += data.len() as u64;
    }
    let mut staging = Buffer::new(
        device,
        "image staging",
        total.max(1),
        vk::BufferUsageFlags::TRANSFER_SRC,
        Memory::Upload,
    )?;
    for (data, o) in levels.iter().zip(&offsets) {
        staging.write_at(*o as usize, data)?;
    }
    cmd.barrier(image, Access::TransferWrite);
    cmd.copy_buffer_to_levels(&staging, image, &offsets);
    Ok(staging)
}

/// Reads mip 0 of `image` into tightly packed bytes, in one submission
/// waited on: moves level 0 from its tracked state to `TransferRead` (where
/// it is left) and copies it; the other levels keep their states.
pub fn read_image(device: &Device, image: &Image) -> Result<Vec<u8>> {
    let size = image.width() as u64 * image.height() as u64 * texel_bytes(image.format())? as u64;
    let buffer = Buffer::new(
        device,
        "readback",
        size,
        vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Readback,
    )?;
    let mut cmd = CommandBuffer::new(device, "readback")?;
    cmd.begin_label("readback");
    cmd.barrier_levels(image, Access::TransferRead, 0, 1);
    cmd.copy_image_to_buffer(image, &buffer);
    cmd.memory_barrier(Access::TransferWrite, Access::HostRead);
    cmd.end_label();
    let done = cmd.submit(&[])?;
    device.wait(done)?;
    Ok(buffer.read()?.to_vec())
}
