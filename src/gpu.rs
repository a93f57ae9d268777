//! The std140 uniform block of the material stages (mirrors
//! `glsl/common.glsl`) and the vertex layout.

use cobble_scene::Vertex;
use cobble_vk::{vk, VertexAttribute};
use glam::{Mat4, Vec4};

/// Uniform block `Uniforms` of `glsl/common.glsl`, std140.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniforms {
    pub view_proj: [f32; 16],
    pub model: [f32; 16],
    pub normal_matrix: [f32; 16],
    pub camera_pos: [f32; 4],
    pub light_dir: [f32; 4],
    pub light_color: [f32; 4],
    pub p0: [f32; 4],
    pub p1: [f32; 4],
    pub p2: [f32; 4],
    pub p3: [f32; 4],
}

impl MaterialUniforms {
    pub fn mats(view_proj: Mat4, model: Mat4) -> Self {
        let normal = model.inverse().transpose();
        let normal = if normal.is_finite() {
            normal
        } else {
            Mat4::IDENTITY
        };
        MaterialUniforms {
            view_proj: view_proj.to_cols_array(),
            model: model.to_cols_array(),
            normal_matrix: normal.to_cols_array(),
            ..Default::default()
        }
    }
}

pub fn v4(v: Vec4) -> [f32; 4] {
    v.to_array()
}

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

pub const VERTEX_STRIDE: u32 = std::mem::size_of::<Vertex>() as u32;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn std140_layout_matches_glsl() {
        // common.glsl: 3 mat4 (192 bytes) then 7 vec4.
        assert_eq!(std::mem::size_of::<MaterialUniforms>(), 192 + 7 * 16);
        assert_eq!(std::mem::offset_of!(MaterialUniforms, camera_pos), 192);
        assert_eq!(std::mem::offset_of!(MaterialUniforms, p3), 192 + 6 * 16);
        assert_eq!(VERTEX_STRIDE, 48);
    }
}
