//! What the material stages are fed per object and per pass: the
//! uniform block's matrices ([`MaterialUniforms::mats`]), the pass push
//! constants ([`PassConstants`]) and the vertex layout. The block structs
//! themselves are generated from the interface table (`crate::interface`).

use cobble_scene::Vertex;
use cobble_vk::{vk, VertexAttribute};

pub use crate::interface::{MaterialUniforms, PassConstants};
use glam::{Mat4, Vec3};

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

/// Vertex attributes of [`Vertex`] at binding 0 (cobble's pipelines, and a
/// host drawing the same meshes with its own).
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
