//! The material stages' interface: the std140 uniform block, the set-0
//! bindings beside it, and the vertex layout.
//!
//! [`MaterialUniforms`] mirrors the block `Uniforms` of `glsl/common.glsl`
//! field by field, with the same names; a unit test checks every member's
//! offset, reflected from the compiled SPIR-V, against this struct, so the
//! two cannot drift apart.

use cobble_scene::Vertex;
use cobble_vk::{vk, Binding, BindingKind, VertexAttribute};
use glam::{Mat4, Vec3};

/// Uniform block `Uniforms` of `glsl/common.glsl`, std140 (a `vec3`
/// followed by a `float` shares one 16-byte slot).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniforms {
    /// Object to world, column-major.
    pub model: [f32; 16],
    /// Inverse-transpose of `model` (upper 3×3 used).
    pub normal_matrix: [f32; 16],
    /// Ambient level added to the lights' term.
    pub ambient: f32,
    /// Depth of d = 1 in UV units.
    pub depth_scale: f32,
    /// Fewest ray-cast samples.
    pub n_min: f32,
    /// Most ray-cast samples (grazing views).
    pub n_max: f32,
    /// Mip level where the fade to bump mapping starts.
    pub lod_threshold: f32,
    /// Width of the fade in mip levels.
    pub lod_band: f32,
    /// Angular radius of the lights (radians).
    pub shadow_softening: f32,
    /// Padding before the `vec2` members.
    pub _pad0: f32,
    /// Height map size in texels.
    pub tex_size: [f32; 2],
    /// UV domain the ray may not leave when the material discards.
    pub uv_min: [f32; 2],
    /// Upper corner of that UV domain.
    pub uv_max: [f32; 2],
    /// Specular factor (Blinn-Phong).
    pub specular: f32,
    /// Specular exponent.
    pub specular_power: f32,
    /// Sign of the model matrix's determinant (mirroring flips handedness).
    pub det_sign: f32,
    /// Object index + 1 (written to the `object` AOV).
    pub object_id: f32,
}

impl MaterialUniforms {
    /// The matrices of an object: `normal_matrix` is the inverse-transpose
    /// of `model` (identity when `model` is singular), `det_sign` the sign
    /// of its determinant.
    pub fn mats(model: Mat4) -> Self {
        let normal = model.inverse().transpose();
        let normal = if normal.is_finite() {
            normal
        } else {
            Mat4::IDENTITY
        };
        let det = glam::Mat3::from_mat4(model).determinant();
        MaterialUniforms {
            model: model.to_cols_array(),
            normal_matrix: normal.to_cols_array(),
            det_sign: if det < 0.0 { -1.0 } else { 1.0 },
            ..Default::default()
        }
    }
}

/// Push constants `Pass` of `glsl/common.glsl`: what one pass draws from.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PassConstants {
    /// World to clip of the pass (Vulkan clip space: y down, depth 0..1).
    pub view_proj: [f32; 16],
    /// The eye position with w = 1, or for an orthographic view the unit
    /// direction toward it with w = 0.
    pub eye: [f32; 4],
}

impl PassConstants {
    /// A perspective pass seen from `eye`.
    pub fn perspective(view_proj: Mat4, eye: Vec3) -> Self {
        PassConstants {
            view_proj: view_proj.to_cols_array(),
            eye: eye.extend(1.0).to_array(),
        }
    }

    /// An orthographic pass looking along `-toward`.
    pub fn orthographic(view_proj: Mat4, toward: Vec3) -> Self {
        PassConstants {
            view_proj: view_proj.to_cols_array(),
            eye: toward.extend(0.0).to_array(),
        }
    }
}

/// Bytes of [`PassConstants`].
pub const PASS_CONSTANT_BYTES: u32 = std::mem::size_of::<PassConstants>() as u32;

/// (name, byte offset) of every member of [`MaterialUniforms`], in order.
pub const UNIFORM_FIELDS: &[(&str, usize)] = {
    use std::mem::offset_of;
    macro_rules! fields {
        ($($f:ident),*) => { &[$((stringify!($f), offset_of!(MaterialUniforms, $f))),*] };
    }
    fields!(
        model,
        normal_matrix,
        ambient,
        depth_scale,
        n_min,
        n_max,
        lod_threshold,
        lod_band,
        shadow_softening,
        _pad0,
        tex_size,
        uv_min,
        uv_max,
        specular,
        specular_power,
        det_sign,
        object_id
    )
};

/// Set-0 layout of the material pipelines (checked against the shaders):
/// 0 the uniform block (`glsl/common.glsl`), 1 height, 2 normal, 3 albedo,
/// 4 the max-height pyramid (`texelFetch` only; the exact methods), 5 the
/// frame's lights (`glsl/lights.glsl`), 6 the shadow-map atlas (a
/// comparison sampler).
pub const MATERIAL_BINDINGS: [Binding; 7] = [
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
    Binding {
        binding: 4,
        kind: BindingKind::SampledImage,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    Binding {
        binding: 5,
        kind: BindingKind::UniformBuffer,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    Binding {
        binding: 6,
        kind: BindingKind::SampledImage,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
];

/// Vertex attributes of [`Vertex`] at binding 0.
pub const VERTEX_ATTRIBUTES: [VertexAttribute; 4] = [
    VertexAttribute {
        location: 0,
        format: vk::Format::R32G32B32_SFLOAT,
        offset: 0,
    },
    VertexAttribute {
        location: 1,
        format: vk::Format::R32G32B32_SFLOAT,
        offset: 12,
    },
    VertexAttribute {
        location: 2,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset: 24,
    },
    VertexAttribute {
        location: 3,
        format: vk::Format::R32G32_SFLOAT,
        offset: 40,
    },
];

/// Bytes per vertex of the mesh vertex buffers.
pub const VERTEX_STRIDE: u32 = std::mem::size_of::<Vertex>() as u32;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders;

    /// The GLSL block as written has exactly the Rust struct's members,
    /// by name, in order, at the same std140 offsets; and every compiled
    /// module (the vertex stage and every fragment variant) lays the block
    /// out at those offsets.
    #[test]
    fn std140_layout_matches_glsl() {
        let rust: Vec<(&str, u32)> = UNIFORM_FIELDS
            .iter()
            .map(|(n, o)| (*n, *o as u32))
            .collect();
        assert_eq!(
            shaders::UNIFORM_BLOCK,
            rust.as_slice(),
            "glsl/common.glsl vs MaterialUniforms"
        );
        let offsets: Vec<u32> = rust.iter().map(|(_, o)| *o).collect();
        let modules = std::iter::once(shaders::MATERIAL_VERT_UNIFORMS)
            .chain(shaders::MATERIAL_VARIANTS.iter().map(|v| v.uniforms));
        for members in modules {
            let compiled: Vec<u32> = members.iter().map(|(_, o)| *o).collect();
            assert_eq!(
                compiled, offsets,
                "a compiled module lays the block out differently"
            );
        }
        assert_eq!(std::mem::size_of::<MaterialUniforms>(), 200);
        assert_eq!(PASS_CONSTANT_BYTES, 80);
        assert_eq!(VERTEX_STRIDE, 48);
    }
}
