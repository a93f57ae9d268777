//! Pipelines (graphics with dynamic rendering, and compute) with their
//! push-descriptor set layout and push-constant range. Shader modules live
//! only for pipeline creation. The layout is built from a binding table the
//! caller states; the root crate checks that table against its shaders.

use std::sync::Arc;

use ash::vk;

use crate::conv::descriptor_type;
use crate::device::{Device, DeviceShared, Garbage};
use crate::error::{CallExt, Result};
pub use crate::types::BindingKind;

/// One binding of set 0.
#[derive(Clone, Copy, Debug)]
pub struct Binding {
    /// Binding number (as in the shader's `binding =`).
    pub binding: u32,
    /// What kind of resource it holds.
    pub kind: BindingKind,
    /// Shader stages that access it.
    pub stages: vk::ShaderStageFlags,
}

/// One vertex attribute at binding 0.
#[derive(Clone, Copy, Debug)]
pub struct VertexAttribute {
    /// Shader input location.
    pub location: u32,
    /// Attribute format, e.g. `R32G32B32_SFLOAT`.
    pub format: vk::Format,
    /// Byte offset of the attribute within one vertex.
    pub offset: u32,
}

/// A graphics pipeline description.
pub struct GraphicsDesc<'a> {
    /// Debug name of the pipeline and its layouts.
    pub name: &'a str,
    /// Vertex shader SPIR-V (entry point `main`).
    pub vertex: &'a [u32],
    /// Fragment shader SPIR-V (entry point `main`).
    pub fragment: &'a [u32],
    /// Specialization constants (id, 32-bit value) for both stages.
    pub specialization: &'a [(u32, u32)],
    /// Bytes between consecutive vertices in the binding-0 vertex buffer (per-vertex rate).
    pub vertex_stride: u32,
    /// Vertex attributes read from binding 0.
    pub attributes: &'a [VertexAttribute],
    /// Formats of the colour attachments, in attachment order.
    pub color_formats: &'a [vk::Format],
    /// Depth attachment format; `Some` enables depth test and write with
    /// `depth_compare`.
    pub depth_format: Option<vk::Format>,
    /// The depth test (`LESS` for standard depth, `GREATER` for
    /// reverse-Z); unused without a depth attachment.
    pub depth_compare: vk::CompareOp,
    /// Cull back faces. Which winding is front is dynamic state (core
    /// Vulkan 1.3): every draw sets it with `CommandBuffer::set_front_face`.
    pub cull_back: bool,
    /// Set-0 bindings (push descriptors).
    pub bindings: &'a [Binding],
    /// Size in bytes of the push-constant range at offset 0, visible to both stages; 0 for none.
    pub push_constant_bytes: u32,
}

/// A compute pipeline description.
pub struct ComputeDesc<'a> {
    /// Debug name of the pipeline and its layouts.
    pub name: &'a str,
    /// Compute shader SPIR-V (entry point `main`).
    pub shader: &'a [u32],
    /// Specialization constants (id, 32-bit value).
    pub specialization: &'a [(u32, u32)],
    /// Set-0 bindings (push descriptors).
    pub bindings: &'a [Binding],
    /// Size in bytes of the push-constant range at offset 0; 0 for none.
    pub push_constant_bytes: u32,
}

/// A pipeline, its layout and its push-descriptor set layout.
pub struct Pipeline {
    shared: Arc<DeviceShared>,
    raw: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    bind_point: vk::PipelineBindPoint,
    push_stages: vk::ShaderStageFlags,
}

struct Layout {
    set: vk::DescriptorSetLayout,
    pipeline: vk::PipelineLayout,
    push_stages: vk::ShaderStageFlags,
}

fn make_layout(
    shared: &DeviceShared,
    name: &str,
    bindings: &[Binding],
    push_bytes: u32,
    push_stages: vk::ShaderStageFlags,
) -> Result<Layout> {
    let b: Vec<_> = bindings
        .iter()
        .map(|b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b.binding)
                .descriptor_count(1)
                .stage_flags(b.stages)
                .descriptor_type(descriptor_type(b.kind))
        })
        .collect();
    let info = vk::DescriptorSetLayoutCreateInfo::default()
        .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
        .bindings(&b);
    // SAFETY: valid create info.
    let set = unsafe { shared.raw.create_descriptor_set_layout(&info, None) }
        .call("vkCreateDescriptorSetLayout")?;
    let sets = [set];
    let ranges = [vk::PushConstantRange::default()
        .stage_flags(push_stages)
        .offset(0)
        .size(push_bytes)];
    let mut li = vk::PipelineLayoutCreateInfo::default().set_layouts(&sets);
    if push_bytes > 0 {
        li = li.push_constant_ranges(&ranges);
    }
    // SAFETY: valid create info.
    let pipeline = unsafe { shared.raw.create_pipeline_layout(&li, None) }
        .call("vkCreatePipelineLayout")
        .inspect_err(|_| shared.defer(Garbage::DescriptorSetLayout(set)))?;
    shared.set_name(set, &format!("{name} set layout"));
    shared.set_name(pipeline, &format!("{name} layout"));
    Ok(Layout {
        set,
        pipeline,
        push_stages,
    })
}

struct Module<'a>(&'a DeviceShared, vk::ShaderModule);

impl<'a> Module<'a> {
    fn new(shared: &'a DeviceShared, code: &[u32]) -> Result<Self> {
        let info = vk::ShaderModuleCreateInfo::default().code(code);
        // SAFETY: `code` is SPIR-V produced by build.rs.
        let m =
            unsafe { shared.raw.create_shader_module(&info, None) }.call("vkCreateShaderModule")?;
        Ok(Module(shared, m))
    }
}

impl Drop for Module<'_> {
    fn drop(&mut self) {
        // SAFETY: modules may be destroyed once pipelines are created.
        unsafe { self.0.raw.destroy_shader_module(self.1, None) };
    }
}

fn spec_data(spec: &[(u32, u32)]) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
    let entries = spec
        .iter()
        .enumerate()
        .map(|(i, (id, _))| vk::SpecializationMapEntry {
            constant_id: *id,
            offset: (i * 4) as u32,
            size: 4,
        })
        .collect();
    let data = spec.iter().flat_map(|(_, v)| v.to_ne_bytes()).collect();
    (entries, data)
}

/// The one pipeline of a single-pipeline `vkCreate*Pipelines` call. On
/// failure no pipeline of a one-element batch was created.
/// Filled triangles, back faces culled if `cull_back`.
fn rasterization(cull_back: bool) -> vk::PipelineRasterizationStateCreateInfo<'static> {
    vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(if cull_back {
            vk::CullModeFlags::BACK
        } else {
            vk::CullModeFlags::NONE
        })
        // Dynamic: set per draw with `CommandBuffer::set_front_face`.
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0)
}

fn first_pipeline(
    created: std::result::Result<Vec<vk::Pipeline>, (Vec<vk::Pipeline>, vk::Result)>,
    call: &'static str,
) -> Result<vk::Pipeline> {
    created
        .map_err(|(_, result)| result)
        .call(call)
        .map(|v| v[0])
}

impl Pipeline {
    /// Creates a graphics pipeline for dynamic rendering.
    pub fn graphics(device: &Device, desc: &GraphicsDesc) -> Result<Self> {
        let shared = &device.shared;
        let stages_all = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let layout = make_layout(
            shared,
            desc.name,
            desc.bindings,
            desc.push_constant_bytes,
            stages_all,
        )?;
        let result = Self::create_graphics(shared, desc, layout.pipeline);
        Self::finish(
            device,
            desc.name,
            result,
            layout,
            vk::PipelineBindPoint::GRAPHICS,
        )
    }

    fn create_graphics(
        shared: &DeviceShared,
        desc: &GraphicsDesc,
        layout: vk::PipelineLayout,
    ) -> Result<vk::Pipeline> {
        let vs = Module::new(shared, desc.vertex)?;
        let fs = Module::new(shared, desc.fragment)?;
        let (entries, data) = spec_data(desc.specialization);
        let spec = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&data);
        let main = c"main";
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs.1)
                .name(main)
                .specialization_info(&spec),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs.1)
                .name(main)
                .specialization_info(&spec),
        ];
        let vb = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: desc.vertex_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attrs: Vec<_> = desc
            .attributes
            .iter()
            .map(|a| vk::VertexInputAttributeDescription {
                location: a.location,
                binding: 0,
                format: a.format,
                offset: a.offset,
            })
            .collect();
        let mut vi = vk::PipelineVertexInputStateCreateInfo::default();
        if !attrs.is_empty() {
            vi = vi
                .vertex_binding_descriptions(&vb)
                .vertex_attribute_descriptions(&attrs);
        }
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let rs = rasterization(desc.cull_back);
        let ms = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let ds = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_format.is_some())
            .depth_write_enable(desc.depth_format.is_some())
            .depth_compare_op(desc.depth_compare);
        let blend: Vec<_> = desc
            .color_formats
            .iter()
            .map(|_| {
                vk::PipelineColorBlendAttachmentState::default()
                    .color_write_mask(vk::ColorComponentFlags::RGBA)
            })
            .collect();
        let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
        let dyn_states = [
            vk::DynamicState::VIEWPORT,
            vk::DynamicState::SCISSOR,
            vk::DynamicState::FRONT_FACE,
        ];
        let dy = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dyn_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vi)
            .input_assembly_state(&ia)
            .viewport_state(&vp)
            .rasterization_state(&rs)
            .multisample_state(&ms)
            .depth_stencil_state(&ds)
            .color_blend_state(&cb)
            .dynamic_state(&dy)
            .layout(layout)
            .push_next(&mut rendering);
        // SAFETY: every pointer in `info` outlives the call; the cache
        // stays alive while the slot is locked.
        let created = shared.with_pipeline_cache(|cache| unsafe {
            shared.raw.create_graphics_pipelines(cache, &[info], None)
        });
        first_pipeline(created, "vkCreateGraphicsPipelines")
    }

    /// Creates a compute pipeline.
    pub fn compute(device: &Device, desc: &ComputeDesc) -> Result<Self> {
        let shared = &device.shared;
        let layout = make_layout(
            shared,
            desc.name,
            desc.bindings,
            desc.push_constant_bytes,
            vk::ShaderStageFlags::COMPUTE,
        )?;
        let result = (|| {
            let cs = Module::new(shared, desc.shader)?;
            let (entries, data) = spec_data(desc.specialization);
            let spec = vk::SpecializationInfo::default()
                .map_entries(&entries)
                .data(&data);
            let stage = vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::COMPUTE)
                .module(cs.1)
                .name(c"main")
                .specialization_info(&spec);
            let info = vk::ComputePipelineCreateInfo::default()
                .stage(stage)
                .layout(layout.pipeline);
            // SAFETY: pointers outlive the call; the cache stays alive
            // while the slot is locked.
            let created = shared.with_pipeline_cache(|cache| unsafe {
                shared.raw.create_compute_pipelines(cache, &[info], None)
            });
            first_pipeline(created, "vkCreateComputePipelines")
        })();
        Self::finish(
            device,
            desc.name,
            result,
            layout,
            vk::PipelineBindPoint::COMPUTE,
        )
    }

    fn finish(
        device: &Device,
        name: &str,
        result: Result<vk::Pipeline>,
        layout: Layout,
        bind_point: vk::PipelineBindPoint,
    ) -> Result<Self> {
        let shared = &device.shared;
        match result {
            Ok(raw) => {
                shared.set_name(raw, name);
                Ok(Pipeline {
                    shared: shared.clone(),
                    raw,
                    layout: layout.pipeline,
                    set_layout: layout.set,
                    bind_point,
                    push_stages: layout.push_stages,
                })
            }
            Err(e) => {
                shared.defer(Garbage::PipelineLayout(layout.pipeline));
                shared.defer(Garbage::DescriptorSetLayout(layout.set));
                Err(e)
            }
        }
    }

    /// The raw pipeline handle.
    pub fn raw(&self) -> vk::Pipeline {
        self.raw
    }
    /// The pipeline layout (push-descriptor set 0 and the push-constant range).
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }
    /// Graphics or compute.
    pub fn bind_point(&self) -> vk::PipelineBindPoint {
        self.bind_point
    }
    /// Stages the push-constant range is visible to (vertex and fragment, or compute).
    pub fn push_stages(&self) -> vk::ShaderStageFlags {
        self.push_stages
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        self.shared.defer(Garbage::Pipeline(self.raw));
        self.shared.defer(Garbage::PipelineLayout(self.layout));
        self.shared
            .defer(Garbage::DescriptorSetLayout(self.set_layout));
    }
}
