//! Skinned objects on the GPU (docs/gltf.md, "Skins"): per skinned object,
//! its rest vertices and joint influences as storage buffers and, per
//! frame slot, the buffer of its posed vertices, which `glsl/skin.comp`
//! writes from the frame's joint matrices before any pass draws it.
//!
//! Invariants:
//! - a skinned object draws the posed buffer of the slot its frame is
//!   recorded in, in world space (its model matrix is the identity); the
//!   index buffer is the rest mesh's (skinning moves vertices, not
//!   triangles);
//! - the dispatch of a slot's frame is ordered after the vertex reads of
//!   whatever the same queue drew before (a barrier from vertex input to
//!   compute write) and before the frame's draws (compute write to vertex
//!   input), so a posed buffer is never written while read.

use cobble_scene::skin::SkinWeights;
use cobble_scene::{Mesh, Vertex};
use cobble_vk::{
    vk, Access, Buffer, CommandBuffer, ComputeDesc, Descriptor, Device, Memory, Pipeline,
};

use crate::error::Result;
use crate::interface::{self, binding, SkinPush, SKIN_GROUP};
use crate::shaders;

/// The skinning compute pipeline (`glsl/skin.comp`).
pub(crate) fn pipeline(device: &Device) -> Result<Pipeline> {
    let words = shaders::words(shaders::SKIN_COMP);
    Ok(Pipeline::compute(
        device,
        &ComputeDesc {
            name: "skinning",
            shader: &words,
            specialization: &[],
            bindings: &interface::bindings("skin"),
            push_constant_bytes: interface::push_bytes("skin"),
        },
    )?)
}

/// The GPU side of one skinned object.
pub(crate) struct SkinGpu {
    /// Per vertex: four joint indices (as floats), then four weights.
    influences: Buffer,
    /// Per frame slot: the posed vertices (vertex input and storage).
    posed: Vec<Buffer>,
    /// The morph targets' displacements (`None`: not morphed).
    targets: Option<Buffer>,
    /// Morph targets.
    target_count: u32,
    /// Vertices of the mesh.
    vertices: u32,
    /// Joints of the object's skin.
    joints: u32,
}

/// Joint indices and weights of every vertex as `skin.comp` reads them.
pub(crate) fn influence_floats(weights: &SkinWeights) -> Vec<f32> {
    weights
        .joints
        .iter()
        .zip(&weights.weights)
        .flat_map(|(j, w)| {
            let mut v = [0.0f32; 8];
            for i in 0..4 {
                v[i] = j[i] as f32;
                v[4 + i] = w[i];
            }
            v
        })
        .collect()
}

/// The morph targets' displacements as `skin.comp` reads them: per
/// target, per vertex of `n`, position, normal and tangent (zeros where a
/// target has none).
pub(crate) fn target_floats(morph: &cobble_scene::skin::Morph, n: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(morph.targets.len() * n * 9);
    for t in &morph.targets {
        for v in 0..n {
            for d in [&t.position, &t.normal, &t.tangent] {
                out.extend_from_slice(&d.get(v).copied().unwrap_or([0.0; 3]));
            }
        }
    }
    out
}

impl SkinGpu {
    /// The skinning of `mesh` (named after object `name`) for a skin of
    /// `joints` joints from its uploaded `influences` ([`influence_floats`])
    /// and morph `targets` ([`target_floats`], with their count; `None`:
    /// not morphed), with `slots` posed buffers created here.
    pub fn new(
        device: &Device,
        name: &str,
        mesh: &Mesh,
        (influences, targets): (Buffer, Option<(Buffer, usize)>),
        (joints, slots): (usize, usize),
    ) -> Result<SkinGpu> {
        let bytes =
            std::mem::size_of_val(mesh.vertices.as_slice()).max(std::mem::size_of::<Vertex>());
        let posed = (0..slots)
            .map(|s| {
                Buffer::new(
                    device,
                    &format!("{name} posed vertices (frame {s})"),
                    bytes as u64,
                    vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER,
                    Memory::Gpu,
                )
            })
            .collect::<cobble_vk::Result<Vec<_>>>()?;
        let (targets, target_count) = match targets {
            Some((b, n)) => (Some(b), n as u32),
            None => (None, 0),
        };
        Ok(SkinGpu {
            influences,
            posed,
            targets,
            target_count,
            vertices: mesh.vertices.len() as u32,
            joints: joints as u32,
        })
    }

    /// The posed vertices of frame slot `slot`.
    pub fn posed(&self, slot: usize) -> &Buffer {
        &self.posed[slot]
    }

    /// Records the posing of slot `slot`'s buffer from `rest` (the mesh's
    /// vertex buffer) and the object's matrices, `joints[base..]`, its
    /// morph weights in `joints[weights..]`. The caller records the
    /// barrier before the draws.
    pub fn record(
        &self,
        cmd: &mut CommandBuffer,
        pipeline: &Pipeline,
        rest: &Buffer,
        joints: &Buffer,
        (slot, base, weights): (usize, u32, u32),
    ) {
        cmd.bind_pipeline(pipeline);
        cmd.push_descriptors(
            pipeline,
            &[
                Descriptor::StorageBuffer {
                    binding: binding::skin::SOURCE,
                    buffer: rest,
                },
                Descriptor::StorageBuffer {
                    binding: binding::skin::INFLUENCES,
                    buffer: &self.influences,
                },
                Descriptor::StorageBuffer {
                    binding: binding::skin::JOINTS,
                    buffer: joints,
                },
                Descriptor::StorageBuffer {
                    binding: binding::skin::SKINNED_OUT,
                    buffer: &self.posed[slot],
                },
                Descriptor::StorageBuffer {
                    binding: binding::skin::TARGETS,
                    // Not read without targets; any buffer binds.
                    buffer: self.targets.as_ref().unwrap_or(&self.influences),
                },
            ],
        );
        let push = SkinPush {
            vertex_count: self.vertices as i32,
            joint_base: base as i32,
            joint_count: self.joints as i32,
            target_count: self.target_count as i32,
            weight_base: weights as i32,
            ..Default::default()
        };
        cmd.push_constants(pipeline, bytemuck::bytes_of(&push));
        cmd.dispatch(self.vertices.div_ceil(SKIN_GROUP as u32), 1, 1);
    }
}

/// The barriers around a frame's skinning dispatches: before, earlier
/// vertex reads of the posed buffers against the writes; after, the
/// writes against the frame's vertex reads.
pub(crate) fn barrier_before(cmd: &mut CommandBuffer) {
    cmd.memory_barrier(Access::VertexInput, Access::ComputeWrite);
}

/// See [`barrier_before`].
pub(crate) fn barrier_after(cmd: &mut CommandBuffer) {
    cmd.memory_barrier(Access::ComputeWrite, Access::VertexInput);
}
