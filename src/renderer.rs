//! The frame renderer: uploads a scene once ([`PreparedScene`]), then
//! renders views of it offscreen into an sRGB colour target, a depth
//! buffer and (on request) three RGBA32F AOV targets, timed by GPU
//! timestamps and read back to the host.
//!
//! Frame flow: one command buffer per frame — reset queries, transition
//! targets from `Undefined`, timestamp, dynamic rendering of every object
//! (push descriptors: uniforms, height, normal, albedo), timestamp —
//! submitted on the device timeline; readbacks follow as their own
//! submissions. Pipelines are created on first use per (method, material
//! features, outputs) and cached.

use std::collections::HashMap;

use cobble_scene::{
    Camera, DirLight, HeightConvention, MaterialParams, NormalConvention, Rgba8Image, Scene, Vertex,
};
use cobble_vk::transfer::{read_image, upload_buffer};
use cobble_vk::{
    vk, Access, Binding, BindingKind, Buffer, ColorTarget, CommandBuffer, Descriptor, Device,
    GraphicsDesc, Image, ImageDesc, Memory, Pipeline, TimestampPool,
};
use glam::{Mat4, Vec3};

use crate::error::{RenderError, Result};
use crate::gpu::{MaterialUniforms, VERTEX_ATTRIBUTES, VERTEX_STRIDE};
use crate::options::{Method, RenderOptions};
use crate::shaders;
use crate::texture::{self, MaterialTextures};

/// AOV channel names, in order (see docs/material.md). `object` is the
/// scene object's index + 1 (0 where nothing was drawn); `light.*` is the
/// tangent-space direction toward the light (for the exact shadow).
pub const AOV_CHANNELS: [&str; 15] = [
    "entry.u",
    "entry.v",
    "ppd.u",
    "ppd.v",
    "hit.u",
    "hit.v",
    "hit.depth",
    "visibility",
    "lod",
    "steps",
    "coverage",
    "object",
    "light.x",
    "light.y",
    "light.z",
];

/// RGBA32F targets holding the AOV channels.
const AOV_TARGETS: usize = AOV_CHANNELS.len().div_ceil(4);

/// Colour format of the frame (linear shading, sRGB encoding on store).
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
const AOV_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Background colour (linear).
const SKY: [f32; 4] = [0.36, 0.5, 0.72, 1.0];

/// Set-0 layout of the material pipelines (checked against the shaders).
pub const MATERIAL_BINDINGS: [Binding; 4] = [
    Binding {
        binding: 0,
        kind: BindingKind::UniformBuffer,
        stages: vk::ShaderStageFlags::from_raw(
            vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
        ),
    },
    Binding {
        binding: 1,
        kind: BindingKind::SampledImage,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    Binding {
        binding: 2,
        kind: BindingKind::SampledImage,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    Binding {
        binding: 3,
        kind: BindingKind::SampledImage,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
];

/// Per-pixel AOVs, one plane per channel of [`AOV_CHANNELS`].
pub struct Aov {
    pub width: u32,
    pub height: u32,
    pub channels: Vec<Vec<f32>>,
}

impl Aov {
    /// The plane of a named channel.
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        AOV_CHANNELS
            .iter()
            .position(|c| *c == name)
            .map(|i| self.channels[i].as_slice())
    }
}

/// A rendered frame on the host.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// sRGB-encoded RGBA8, row 0 at the top.
    pub rgba8: Vec<u8>,
    /// Depth buffer (0 near .. 1 far).
    pub depth: Vec<f32>,
    pub aov: Option<Aov>,
    /// GPU time of the scene pass in milliseconds.
    pub gpu_ms: f64,
}

struct GpuObject {
    name: String,
    vertices: Buffer,
    indices: Buffer,
    count: u32,
    material: usize,
    transform: Mat4,
    uv_max: f32,
}

struct GpuMaterial {
    name: String,
    textures: MaterialTextures,
    params: MaterialParams,
    has_albedo: bool,
}

/// A scene uploaded to the GPU, renderable from any view.
pub struct PreparedScene {
    objects: Vec<GpuObject>,
    materials: Vec<GpuMaterial>,
    white: Image,
}

impl PreparedScene {
    /// (material name, GPU bytes) for each material.
    pub fn material_memory(&self) -> Vec<(String, u64)> {
        self.materials
            .iter()
            .map(|m| (m.name.clone(), m.textures.bytes()))
            .collect()
    }
}

/// What a frame is seen from and lit by.
#[derive(Clone, Debug)]
pub struct View {
    pub camera: Camera,
    pub light: DirLight,
    pub ambient: f32,
}

impl View {
    /// The scene's camera and its first light (cobble shades one
    /// directional light per frame).
    pub fn of(scene: &Scene) -> View {
        View {
            camera: scene.camera.clone(),
            light: scene.lights.first().cloned().unwrap_or(DirLight {
                direction: Vec3::Y,
                color: Vec3::ONE,
                intensity: 0.0,
            }),
            ambient: scene.ambient,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct PipelineKey {
    method: Method,
    pixel_depth: bool,
    aov: bool,
    shadows: bool,
    albedo: bool,
    normal_dx: bool,
    height_is_depth: bool,
    discard: bool,
    debug_view: u32,
}

/// Renders prepared scenes on one device.
pub struct Renderer {
    device: Device,
    normals: Pipeline,
    pipelines: HashMap<PipelineKey, Pipeline>,
}

impl Renderer {
    pub fn new(device: Device) -> Result<Self> {
        let normals = texture::normals_pipeline(&device)?;
        Ok(Renderer {
            device,
            normals,
            pipelines: HashMap::new(),
        })
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Validates and uploads a scene: meshes, textures, derived normals, mips.
    pub fn prepare(&self, scene: &Scene) -> Result<PreparedScene> {
        let d = &self.device;
        let mut materials = Vec::new();
        for m in &scene.materials {
            m.params
                .validate()
                .map_err(|(field, message)| RenderError::Material {
                    material: m.name.clone(),
                    field,
                    message,
                })?;
            materials.push(GpuMaterial {
                name: m.name.clone(),
                textures: texture::prepare(d, &self.normals, m)?,
                params: m.params.clone(),
                has_albedo: m.albedo.is_some(),
            });
        }
        let mut objects = Vec::new();
        for o in &scene.objects {
            if o.material >= materials.len() {
                return Err(RenderError::Scene(format!(
                    "object `{}` uses material {} of {}",
                    o.name,
                    o.material,
                    materials.len()
                )));
            }
            if o.mesh.indices.is_empty() {
                continue;
            }
            let vertices = upload_buffer(
                d,
                &format!("{} vertices", o.name),
                Vertex::as_bytes(&o.mesh.vertices),
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )?;
            let indices = upload_buffer(
                d,
                &format!("{} indices", o.name),
                bytemuck::cast_slice(&o.mesh.indices),
                vk::BufferUsageFlags::INDEX_BUFFER,
            )?;
            objects.push(GpuObject {
                name: o.name.clone(),
                vertices,
                indices,
                count: o.mesh.indices.len() as u32,
                material: o.material,
                transform: o.transform,
                uv_max: o.uv_max,
            });
        }
        let white = self.white_texture()?;
        Ok(PreparedScene {
            objects,
            materials,
            white,
        })
    }

    /// 1×1 white sRGB texture bound where a material has no albedo.
    fn white_texture(&self) -> Result<Image> {
        let img = Rgba8Image {
            width: 1,
            height: 1,
            data: vec![255; 4],
        };
        let image = Image::new(
            &self.device,
            &ImageDesc {
                name: "white",
                width: 1,
                height: 1,
                mips: 1,
                format: COLOR_FORMAT,
                usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            },
        )?;
        let mut cmd = CommandBuffer::new(&self.device, "white texture")?;
        let staging =
            cobble_vk::transfer::upload_level0(&mut cmd, &self.device, &image, &img.data)?;
        cmd.image_barrier(&image, Access::TransferWrite, Access::FragmentSampled, None);
        let done = cmd.submit(&[])?;
        drop(staging);
        self.device.wait(done)?;
        Ok(image)
    }

    fn pipeline(&mut self, key: PipelineKey) -> Result<&Pipeline> {
        if !self.pipelines.contains_key(&key) {
            let pixel_depth = key.pixel_depth && key.method != Method::Bump;
            let frag = shaders::MATERIAL_VARIANTS
                .iter()
                .find(|v| {
                    v.method == key.method.index()
                        && v.pixel_depth == pixel_depth
                        && v.aov == key.aov
                })
                .map(|v| v.spirv)
                .ok_or_else(|| {
                    RenderError::Scene(format!("no shader variant for {}", key.method.name()))
                })?;
            let vs = shaders::words(shaders::MATERIAL_VERT);
            let fs = shaders::words(frag);
            let spec = [
                (0, key.shadows as u32),
                (1, key.albedo as u32),
                (2, key.normal_dx as u32),
                (3, key.height_is_depth as u32),
                (4, key.discard as u32),
                (5, key.method.refine_steps()),
                (6, 24),
                (7, key.debug_view),
            ];
            let mut formats = vec![COLOR_FORMAT];
            if key.aov {
                formats.extend([AOV_FORMAT; AOV_TARGETS]);
            }
            let name = format!("material {}", key.method.name());
            let p = Pipeline::graphics(
                &self.device,
                &GraphicsDesc {
                    name: &name,
                    vertex: &vs,
                    fragment: &fs,
                    specialization: &spec,
                    vertex_stride: VERTEX_STRIDE,
                    attributes: &VERTEX_ATTRIBUTES,
                    color_formats: &formats,
                    depth_format: Some(DEPTH_FORMAT),
                    cull_back: true,
                    bindings: &MATERIAL_BINDINGS,
                    push_constant_bytes: 0,
                },
            )?;
            self.pipelines.insert(key, p);
        }
        Ok(&self.pipelines[&key])
    }

    /// Renders `scene` from `view` with `opts`.
    pub fn render(
        &mut self,
        scene: &PreparedScene,
        view: &View,
        opts: &RenderOptions,
    ) -> Result<Frame> {
        opts.validate()?;
        let d = self.device.clone();
        let (w, h) = (opts.width, opts.height);
        let target = |name: &str, format, usage| {
            Image::new(
                &d,
                &ImageDesc {
                    name,
                    width: w,
                    height: h,
                    mips: 1,
                    format,
                    usage: usage | vk::ImageUsageFlags::TRANSFER_SRC,
                },
            )
        };
        let color = target(
            "frame colour",
            COLOR_FORMAT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT,
        )?;
        let depth = target(
            "frame depth",
            DEPTH_FORMAT,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        )?;
        let aovs = if opts.aov {
            (0..AOV_TARGETS)
                .map(|i| {
                    target(
                        &format!("aov {i}"),
                        AOV_FORMAT,
                        vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    )
                })
                .collect::<std::result::Result<Vec<_>, _>>()?
        } else {
            Vec::new()
        };
        let timer = TimestampPool::new(&d, "frame timer", 2)?;

        let aspect = w as f32 / h as f32;
        let view_proj = view.camera.view_proj(aspect);
        let (qf, qoff) = opts.quality.scaling();
        let mut uniforms = Vec::new();
        let mut draws = Vec::new();
        for (i, o) in scene.objects.iter().enumerate() {
            let m = &scene.materials[o.material];
            let p = &m.params;
            let mut u = MaterialUniforms::mats(view_proj, o.transform);
            let l = view.light.direction.normalize_or(Vec3::Y);
            u.camera_pos = [
                view.camera.position.x,
                view.camera.position.y,
                view.camera.position.z,
                1.0,
            ];
            u.light_dir = [l.x, l.y, l.z, view.light.intensity];
            let c = view.light.color;
            u.light_color = [c.x, c.y, c.z, view.ambient];
            let (n_min, n_max) = match opts.samples {
                Some(q) => opts.method.samples_for(q),
                None => {
                    let n_min = (p.n_min as f32 * qf).clamp(1.0, 256.0);
                    (n_min, (p.n_max as f32 * qf).clamp(n_min, 256.0))
                }
            };
            u.p0 = [p.depth_scale, n_min, n_max, p.lod_threshold + qoff];
            let ht = &m.textures.height;
            u.p1 = [
                p.lod_band,
                p.shadow_softening,
                ht.width() as f32,
                ht.height() as f32,
            ];
            u.p2 = [0.0, 0.0, o.uv_max, o.uv_max];
            let det = glam::Mat3::from_mat4(o.transform).determinant();
            u.p3 = [
                p.specular,
                p.specular_power,
                if det < 0.0 { -1.0 } else { 1.0 },
                (i + 1) as f32,
            ];
            let mut ub = Buffer::new(
                &d,
                &format!("{} uniforms", o.name),
                std::mem::size_of::<MaterialUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                Memory::Upload,
            )?;
            ub.write(bytemuck::bytes_of(&u))?;
            uniforms.push(ub);
            let key = PipelineKey {
                method: opts.method,
                pixel_depth: p.pixel_depth && opts.method != Method::Bump,
                aov: opts.aov,
                shadows: p.shadows,
                albedo: m.has_albedo,
                normal_dx: p.normal_convention == NormalConvention::Dx,
                height_is_depth: p.height_convention == HeightConvention::Depth,
                discard: p.discard_outside,
                debug_view: opts.debug_view,
            };
            self.pipeline(key)?;
            draws.push((i, key));
        }

        let mut cmd = CommandBuffer::new(&d, "frame")?;
        cmd.begin_label("frame");
        cmd.reset_queries(&timer);
        cmd.image_barrier(&color, Access::Undefined, Access::ColorAttachment, None);
        cmd.image_barrier(&depth, Access::Undefined, Access::DepthAttachment, None);
        for a in &aovs {
            cmd.image_barrier(a, Access::Undefined, Access::ColorAttachment, None);
        }
        cmd.timestamp(&timer, 0);
        let mut targets = vec![ColorTarget {
            image: &color,
            clear: Some(SKY),
        }];
        targets.extend(aovs.iter().map(|a| ColorTarget {
            image: a,
            clear: Some([0.0; 4]),
        }));
        cmd.begin_rendering(&targets, Some((&depth, 1.0)));
        for (i, key) in &draws {
            let o = &scene.objects[*i];
            let m = &scene.materials[o.material];
            let pipe = &self.pipelines[key];
            cmd.begin_label(&format!("draw {}", o.name));
            cmd.bind_pipeline(pipe);
            let t = &m.textures;
            let albedo = t.albedo.as_ref().unwrap_or(&scene.white);
            cmd.push_descriptors(
                pipe,
                &[
                    Descriptor::Uniform {
                        binding: 0,
                        buffer: &uniforms[*i],
                    },
                    Descriptor::Sampled {
                        binding: 1,
                        view: t.height.view(),
                        sampler: t.sampler.raw(),
                    },
                    Descriptor::Sampled {
                        binding: 2,
                        view: t.normal.view(),
                        sampler: t.sampler.raw(),
                    },
                    Descriptor::Sampled {
                        binding: 3,
                        view: albedo.view(),
                        sampler: t.sampler.raw(),
                    },
                ],
            );
            cmd.bind_mesh(&o.vertices, &o.indices);
            cmd.draw_indexed(o.count);
            cmd.end_label();
        }
        cmd.end_rendering();
        cmd.timestamp(&timer, 1);
        cmd.end_label();
        let done = cmd.submit(&[])?;
        d.wait(done)?;
        drop(uniforms);
        let ts = timer.read_ns()?;
        let gpu_ms = (ts[1] - ts[0]) / 1e6;

        let rgba8 = read_image(&d, &color, Access::ColorAttachment)?;
        let depth_bytes = read_image(&d, &depth, Access::DepthAttachment)?;
        let depth_vals = bytemuck::cast_slice::<u8, f32>(&depth_bytes).to_vec();
        let aov = if opts.aov {
            let n = (w * h) as usize;
            let mut channels = vec![vec![0.0f32; n]; AOV_CHANNELS.len()];
            for (k, a) in aovs.iter().enumerate() {
                let bytes = read_image(&d, a, Access::ColorAttachment)?;
                let vals: &[f32] = bytemuck::cast_slice(&bytes);
                for c in 0..4 {
                    let ch = k * 4 + c;
                    if ch < AOV_CHANNELS.len() {
                        for (px, v) in channels[ch].iter_mut().enumerate() {
                            *v = vals[px * 4 + c];
                        }
                    }
                }
            }
            Some(Aov {
                width: w,
                height: h,
                channels,
            })
        } else {
            None
        };
        Ok(Frame {
            width: w,
            height: h,
            rgba8,
            depth: depth_vals,
            aov,
            gpu_ms,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind_code(k: BindingKind) -> u8 {
        match k {
            BindingKind::SampledImage => 0,
            BindingKind::StorageImage => 1,
            BindingKind::UniformBuffer => 2,
        }
    }

    #[test]
    fn material_layout_matches_shaders() {
        let rust: Vec<(u32, u8)> = MATERIAL_BINDINGS
            .iter()
            .map(|b| (b.binding, kind_code(b.kind)))
            .collect();
        assert_eq!(
            shaders::MATERIAL_VARIANTS.len(),
            2 + 4 * (Method::ALL.len() - 1)
        );
        for v in shaders::MATERIAL_VARIANTS {
            let (method, depth, aov) = (v.method, v.pixel_depth, v.aov);
            let mut used: Vec<(u32, u8)> = v.bindings.to_vec();
            used.extend_from_slice(shaders::MATERIAL_VERT_BINDINGS);
            used.sort();
            used.dedup();
            for b in &used {
                assert!(
                    rust.contains(b),
                    "method {method} (depth {depth}, aov {aov}) uses binding {b:?} missing from MATERIAL_BINDINGS"
                );
            }
        }
        let normals: Vec<(u32, u8)> = texture::NORMALS_BINDINGS
            .iter()
            .map(|b| (b.binding, kind_code(b.kind)))
            .collect();
        assert_eq!(normals, shaders::NORMALS_COMP_BINDINGS.to_vec());
    }
}
