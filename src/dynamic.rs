//! Dynamic height fields on the GPU (docs/dynamic.md): a material with a
//! `dynamic` table gets a storage-capable height texture that
//! [`crate::Recorder::record`] rewrites every frame, before the scene pass
//! and outside rendering, with no CPU round trip:
//!
//! 1. `glsl/dynamic.comp` writes mip 0 of the height for the frame's time:
//!    the rest field, the waves and ripples evaluated at that time, and the
//!    stamp state, to which the presses due since the last recorded frame
//!    are applied in order first (all presses from 0 after a time earlier
//!    than the last one, or on the first frame: the state is cleared).
//! 2. `glsl/normals.comp` (the pipeline static materials use at prepare)
//!    derives mip 0 of the normal map from it.
//! 3. Linear blits rebuild **every** mip level of both (the height changes
//!    everywhere a wave runs; a partial update is not implemented).
//! 4. `glsl/maxmip.comp` rebuilds the max-height pyramid of the new mip 0
//!    (the exact method's traversal reads it), one dispatch per level,
//!    where the material has one (a method reading it was prepared).
//!
//! Every barrier comes from the access table; the images end in
//! `FragmentSampled`. A static material records nothing per frame, and a
//! dynamic one nothing in a frame whose field equals the one last written
//! (the same time; or no waves, no ripple started yet and no new press —
//! a stamp-only field between presses).
//!
//! Format: the height is `R32_SFLOAT` (exact f32 heights, so the CPU model
//! of `cobble_scene::dynamic` can be compared texel by texel), which
//! lavapipe and desktop drivers support for storage, linear filtering and
//! blits; `prepare` checks those features on the device and refuses the
//! material with an error otherwise. The stamp state is `R32_SFLOAT` too
//! (read and written in place).

use std::sync::Arc;

use cobble_scene::dynamic::DynamicHeight;
use cobble_scene::images::HeightData;
use cobble_scene::{ImageSlot, Material};
use cobble_vk::transfer::upload_level0;
use cobble_vk::{
    vk, Access, Buffer, CommandBuffer, ComputeDesc, Descriptor, Device, Image, ImageDesc,
    ImageView, Memory, Pipeline, SubmitIndex,
};

use crate::error::{RenderError, Result};
use crate::interface::{self, binding, DynamicPush, Sources, MAX_PRESSES, MAX_RIPPLES, MAX_WAVES};
use crate::shaders;
use crate::texture::{self, MaterialTextures};

/// Format of a dynamic height texture and of the stamp state.
pub const HEIGHT_FORMAT: vk::Format = vk::Format::R32_SFLOAT;

/// What [`HEIGHT_FORMAT`] must support on the device.
const NEEDED: vk::FormatFeatureFlags = vk::FormatFeatureFlags::from_raw(
    vk::FormatFeatureFlags::STORAGE_IMAGE.as_raw()
        | vk::FormatFeatureFlags::SAMPLED_IMAGE.as_raw()
        | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR.as_raw()
        | vk::FormatFeatureFlags::BLIT_SRC.as_raw()
        | vk::FormatFeatureFlags::BLIT_DST.as_raw(),
);

/// The compute pipeline of the per-frame update.
pub fn pipeline(device: &Device) -> Result<Pipeline> {
    let words = shaders::words(shaders::DYNAMIC_COMP);
    Ok(Pipeline::compute(
        device,
        &ComputeDesc {
            name: "dynamic height",
            shader: &words,
            specialization: &[],
            bindings: &interface::bindings("dynamic"),
            push_constant_bytes: interface::push_bytes("dynamic"),
        },
    )?)
}

/// The GPU state of one dynamic material.
pub(crate) struct DynamicGpu {
    pub def: DynamicHeight,
    /// The rest field as prepared for static use (mip 0 is read).
    rest: Arc<Image>,
    /// Footprint weights (1×1 without a stamp).
    footprint: Image,
    /// Stamp state, `size²` (1×1 without a stamp).
    pub state: Image,
    /// Waves, ripples and press centres (the `Sources` block).
    sources: Buffer,
    height_level0: ImageView,
    normal_level0: ImageView,
    /// The pipeline rebuilding the max pyramid (`glsl/maxmip.comp`).
    maxmip: Arc<Pipeline>,
    /// Presses applied to `state`; `None` until its first clear.
    applied: Option<usize>,
    /// The time the height was last written for.
    written_at: Option<f32>,
    /// Updates recorded so far (frames whose field was unchanged record
    /// none).
    pub(crate) writes: u64,
}

/// A creation error of one of the material's images.
fn image_error(material: &Material, e: cobble_vk::VkError) -> RenderError {
    let field = material.sources.get(ImageSlot::Height).map_or_else(
        || format!("materials.{}.dynamic", material.name),
        |s| s.field.clone(),
    );
    RenderError::Texture {
        material: material.name.clone(),
        field,
        file: None,
        error: Box::new(e),
    }
}

/// Creates the dynamic images of `material` (whose static textures are
/// `textures`: its rest height stays the compute pass's input) and makes
/// the material sample the dynamic height and normals. Waits for its one
/// submission only if `wait`, and returns its index.
pub(crate) fn prepare(
    device: &Device,
    material: &Material,
    def: &DynamicHeight,
    textures: &mut MaterialTextures,
    maxmip: Arc<Pipeline>,
    wait: bool,
) -> Result<(DynamicGpu, SubmitIndex)> {
    let features = device.format_features(HEIGHT_FORMAT);
    if !features.contains(NEEDED) {
        return Err(RenderError::Unsupported(format!(
            "material `{}`: the device cannot store, filter and blit {HEIGHT_FORMAT:?} \
             images (features {features:?}), which a dynamic height field needs",
            material.name
        )));
    }
    let name = &material.name;
    let n = def.size;
    let image = |label: &str, w: u32, mips: u32, format, usage| {
        Image::new(
            device,
            &ImageDesc {
                name: &format!("{name} {label}"),
                width: w,
                height: w,
                mips,
                format,
                usage,
            },
        )
        .map_err(|e| image_error(material, e))
    };
    use vk::ImageUsageFlags as U;
    let all = U::STORAGE | U::SAMPLED | U::TRANSFER_SRC | U::TRANSFER_DST;
    let full = ImageDesc::full_mips(n, n);
    let height = image("height (dynamic)", n, full, HEIGHT_FORMAT, all)?;
    let normal = image("normal (dynamic)", n, full, vk::Format::R8G8B8A8_UNORM, all)?;
    let state_side = if def.stamp.is_some() { n } else { 1 };
    let state = image(
        "stamp state",
        state_side,
        1,
        HEIGHT_FORMAT,
        U::STORAGE | U::TRANSFER_SRC | U::TRANSFER_DST,
    )?;
    let (footprint, fdata) = footprint_image(device, material, def)?;
    let sources = sources_buffer(device, name, def)?;

    let mut cmd = CommandBuffer::new(device, &format!("prepare dynamic {name}"))?;
    let staging = upload_level0(&mut cmd, device, &footprint, &fdata)?;
    cmd.barrier(&footprint, Access::ComputeRead);
    let done = cmd.submit(&[])?;
    drop(staging);
    if wait {
        device.wait(done)?;
    }

    let height = Arc::new(height);
    let normal = Arc::new(normal);
    let gpu = DynamicGpu {
        def: def.clone(),
        rest: textures.height.clone(),
        footprint,
        state,
        sources,
        height_level0: height.level_view(0)?,
        normal_level0: normal.level_view(0)?,
        maxmip,
        applied: None,
        written_at: None,
        writes: 0,
    };
    textures.height = height;
    textures.normal = normal;
    textures.maxmip = None;
    Ok((gpu, done))
}

/// The stamp's footprint weights image (1×1 without a stamp), with the
/// bytes to upload into it.
fn footprint_image(
    device: &Device,
    material: &Material,
    def: &DynamicHeight,
) -> Result<(Image, Vec<u8>)> {
    let (fw, fh, fdata, fformat) = match &def.stamp {
        Some(s) => {
            let f = &s.footprint;
            let format = match f.data {
                HeightData::U8(_) => vk::Format::R8_UNORM,
                HeightData::U16(_) => vk::Format::R16_UNORM,
            };
            (f.width, f.height, f.bytes(), format)
        }
        None => (1, 1, vec![0], vk::Format::R8_UNORM),
    };
    let footprint = Image::new(
        device,
        &ImageDesc {
            name: &format!("{} footprint", material.name),
            width: fw,
            height: fh,
            mips: 1,
            format: fformat,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        },
    )
    .map_err(|e| image_error(material, e))?;
    Ok((footprint, fdata))
}

/// The `Sources` block of `def` (waves, ripples, press centres) in a
/// host-written uniform buffer.
fn sources_buffer(device: &Device, name: &str, def: &DynamicHeight) -> Result<Buffer> {
    // Boxed: 9 KiB.
    let mut block: Box<Sources> = Box::default();
    for (k, w) in def.waves.iter().take(MAX_WAVES).enumerate() {
        block.wave_a[k] = [w.direction[0], w.direction[1], w.wavelength, w.amplitude];
        block.wave_b[k] = [w.speed, w.phase, 0.0, 0.0];
    }
    for (k, r) in def.ripples.iter().take(MAX_RIPPLES).enumerate() {
        block.ripple_a[k] = [r.center[0], r.center[1], r.time, r.amplitude];
        block.ripple_b[k] = [r.wavelength, r.speed, r.decay, 0.0];
    }
    if let Some(s) = &def.stamp {
        for (k, c) in s.presses().iter().take(MAX_PRESSES).enumerate() {
            block.press[k] = [c[0], c[1], 0.0, 0.0];
        }
    }
    let bytes: &[u8] = bytemuck::bytes_of(&*block);
    let mut sources = Buffer::new(
        device,
        &format!("{name} dynamic sources"),
        bytes.len() as u64,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        Memory::Upload,
    )?;
    sources.write(bytes)?;
    Ok(sources)
}

impl DynamicGpu {
    /// Whether the analytic part is the same at `a` and `b`: no waves,
    /// and no ripple started by either time (a started ripple changes
    /// every frame). The stamps are compared by their press count.
    fn unchanged_between(&self, a: f32, b: f32) -> bool {
        let d = &self.def;
        a == b || (d.waves.is_empty() && d.ripples.iter().all(|r| a < r.time && b < r.time))
    }

    /// Records the update of the field to time `t` (module doc): the
    /// height's mip 0, the normals from it, both mip chains and the max
    /// pyramid, leaving every image in `FragmentSampled`.
    pub(crate) fn record(
        &mut self,
        cmd: &mut CommandBuffer,
        pipelines: (&Pipeline, &Pipeline),
        textures: &MaterialTextures,
        params: &cobble_scene::MaterialParams,
        t: f32,
    ) {
        let (update, normals) = pipelines;
        let (height, normal) = (&textures.height, &textures.normal);
        let target = self.def.presses_at(t);
        if let Some(last) = self.written_at {
            if self.applied == Some(target) && self.unchanged_between(last, t) {
                // The field is the one already written: nothing to do.
                return;
            }
        }
        self.written_at = Some(t);
        self.writes += 1;
        let begin = match self.applied {
            Some(a) if a <= target => a,
            _ => {
                // First frame, or a time before the last one: from 0.
                cmd.barrier(&self.state, Access::TransferWrite);
                cmd.clear_color(&self.state, [0.0; 4]);
                0
            }
        };
        self.applied = Some(target);
        cmd.begin_label("dynamic height");
        cmd.barrier(&self.state, Access::ComputeReadWrite);
        cmd.barrier(&self.rest, Access::ComputeRead);
        cmd.barrier_levels(height, Access::ComputeWrite, 0, 1);
        cmd.bind_pipeline(update);
        cmd.push_descriptors(
            update,
            &[
                Descriptor::Sampled {
                    binding: binding::dynamic::REST,
                    view: self.rest.view(),
                    sampler: textures.sampler.raw(),
                },
                Descriptor::Sampled {
                    binding: binding::dynamic::FOOTPRINT,
                    view: self.footprint.view(),
                    sampler: textures.sampler.raw(),
                },
                Descriptor::Storage {
                    binding: binding::dynamic::STATE,
                    view: self.state.view(),
                },
                Descriptor::Storage {
                    binding: binding::dynamic::HEIGHT_OUT,
                    view: self.height_level0.raw(),
                },
                Descriptor::Uniform {
                    binding: binding::dynamic::SOURCES,
                    buffer: &self.sources,
                },
            ],
        );
        let d = &self.def;
        let stamp = d.stamp.as_ref();
        let flags = d.rest.is_some() as i32 | (stamp.is_some() as i32) << 1 | (d.wrap as i32) << 2;
        let push = DynamicPush {
            time: t,
            base: d.base,
            pressure: stamp.map_or(0.0, |s| s.pressure),
            flags,
            stamp_size: stamp.map_or([1.0; 2], |s| s.size),
            n_waves: d.waves.len() as i32,
            n_ripples: d.ripples.len() as i32,
            press_begin: begin as i32,
            press_end: target as i32,
        };
        cmd.push_constants(update, bytemuck::bytes_of(&push));
        let (gx, gy) = interface::workgroups(height.width(), height.height());
        cmd.dispatch(gx, gy, 1);
        cmd.end_label();
        // The rest may be shared with a static material: back to the state
        // static materials leave their images in.
        cmd.barrier(&self.rest, Access::FragmentSampled);
        texture::record_normals(
            cmd,
            normals,
            height,
            &textures.sampler,
            normal,
            &self.normal_level0,
            params,
        );
        cmd.begin_label("dynamic mips");
        texture::build_mips(cmd, height, Access::FragmentSampled);
        texture::build_mips(cmd, normal, Access::FragmentSampled);
        cmd.end_label();
        if let Some(pyramid) = &textures.maxmip {
            pyramid.record(cmd, &self.maxmip, height, &textures.sampler, params);
            cmd.barrier(height, Access::FragmentSampled);
        }
    }

    /// The material was given a max pyramid (unwritten): the next update
    /// writes the field (and so the pyramid) whatever the time.
    pub(crate) fn pyramid_added(&mut self) {
        self.written_at = None;
    }
}
