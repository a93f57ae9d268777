//! The distinct meshes of a prepared scene on the GPU: one pair of vertex
//! and index buffers per distinct mesh (found by `Arc` or by content and
//! height map size), its chunks and coarser levels, shared by every object
//! that draws it, and the upload that puts a mesh there.
//!
//! Invariant: `MeshCache`'s entry `k` is `meshes[entries[k].mesh]` of the
//! prepared scene, and a mesh is uploaded once whatever the number of
//! objects drawing it (at prepare and when objects are added).

use std::sync::Arc;

use cobble_scene::Vertex;
use cobble_vk::transfer::upload_buffer_async;
use cobble_vk::{vk, Buffer, Device, SubmitIndex};
use glam::Vec3;

use crate::chunks::{Chunk, MeshLevel};
use crate::error::Result;

/// The vertex and index buffers of one distinct mesh (or of one skinned
/// object).
pub(crate) struct GpuMesh {
    pub vertices: Buffer,
    /// Indices reordered so each chunk is a contiguous range.
    pub indices: Buffer,
    /// A skinned object's influences and posed vertices (drawn instead of
    /// `vertices`, which holds the rest pose).
    pub skin: Option<crate::skinning::SkinGpu>,
}

impl GpuMesh {
    /// The vertices a frame recorded in `slot` draws.
    pub fn drawn(&self, slot: usize) -> &Buffer {
        self.skin.as_ref().map_or(&self.vertices, |s| s.posed(slot))
    }
}

/// One distinct mesh uploaded: its source (kept to recognise the same
/// mesh when an object is added later), the height map size its chunks
/// were measured with, its index among the distinct meshes, its chunks
/// and levels.
struct MeshEntry {
    source: Arc<cobble_scene::Mesh>,
    size: [f32; 2],
    mesh: usize,
    chunks: Arc<[Chunk]>,
    levels: Arc<[MeshLevel]>,
}

/// The distinct meshes of a prepared scene, found by `Arc` (the loaders
/// share equal meshes) or by content (vertex for vertex, index for index)
/// and height map size, so objects drawing the same mesh share one pair
/// of buffers and one chunk list — at prepare and when objects are added.
#[derive(Default)]
pub(crate) struct MeshCache {
    entries: Vec<MeshEntry>,
    by_pointer: std::collections::HashMap<(*const cobble_scene::Mesh, [u32; 2]), usize>,
    by_hash: std::collections::HashMap<u64, Vec<usize>>,
}

/// A distinct mesh as an object draws it: its index among the distinct
/// meshes, its chunks and its coarser levels.
pub(crate) type MeshRef = (usize, Arc<[Chunk]>, Arc<[MeshLevel]>);

/// Where a mesh's upload goes and how.
pub(crate) struct MeshUpload<'a> {
    pub device: &'a Device,
    /// Split large meshes into chunks.
    pub chunk: bool,
    /// Wait for each upload.
    pub wait: bool,
    /// Raised to the last submission.
    pub last: &'a mut SubmitIndex,
}

impl MeshUpload<'_> {
    /// Uploads one buffer named after object `name`.
    pub(crate) fn buffer(
        &mut self,
        name: &str,
        what: &str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Buffer> {
        let (buffer, done) =
            upload_buffer_async(self.device, &format!("{name} {what}"), bytes, usage)?;
        if self.wait {
            self.device.wait(done)?;
        }
        *self.last = (*self.last).max(done);
        Ok(buffer)
    }

    /// Uploads a vertex buffer (with `extra` usage besides vertex input)
    /// and an index buffer.
    pub(crate) fn mesh(
        &mut self,
        name: &str,
        vertices: &[Vertex],
        indices: &[u32],
        extra: vk::BufferUsageFlags,
    ) -> Result<(Buffer, Buffer)> {
        let v = self.buffer(
            name,
            "vertices",
            Vertex::as_bytes(vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER | extra,
        )?;
        let i = self.buffer(
            name,
            "indices",
            bytemuck::cast_slice(indices),
            vk::BufferUsageFlags::INDEX_BUFFER,
        )?;
        Ok((v, i))
    }
}

impl MeshCache {
    /// The GPU mesh of `mesh` (named after object `name`) for a height map
    /// of `size` texels: a known one, or one uploaded into `meshes` now.
    pub(crate) fn get(
        &mut self,
        up: &mut MeshUpload,
        meshes: &mut Vec<GpuMesh>,
        name: &str,
        mesh: &Arc<cobble_scene::Mesh>,
        size: [f32; 2],
    ) -> Result<MeshRef> {
        let found = |e: &MeshEntry| (e.mesh, e.chunks.clone(), e.levels.clone());
        let by_pointer = (Arc::as_ptr(mesh), size.map(f32::to_bits));
        if let Some(&k) = self.by_pointer.get(&by_pointer) {
            return Ok(found(&self.entries[k]));
        }
        let hash = mesh_hash(mesh);
        let same = self.by_hash.get(&hash).and_then(|list| {
            list.iter().copied().find(|&k| {
                let e = &self.entries[k];
                e.size == size
                    && e.source.indices == mesh.indices
                    && Vertex::as_bytes(&e.source.vertices) == Vertex::as_bytes(&mesh.vertices)
            })
        });
        if let Some(k) = same {
            self.by_pointer.insert(by_pointer, k);
            return Ok(found(&self.entries[k]));
        }
        let (chunks, levels, all_vertices, all_indices) = mesh_buffers(mesh, size, up.chunk);
        let (vertices, indices) = up.mesh(
            name,
            &all_vertices,
            &all_indices,
            vk::BufferUsageFlags::empty(),
        )?;
        meshes.push(GpuMesh {
            vertices,
            indices,
            skin: None,
        });
        let k = self.entries.len();
        self.entries.push(MeshEntry {
            source: mesh.clone(),
            size,
            mesh: meshes.len() - 1,
            chunks: chunks.into(),
            levels: levels.into(),
        });
        self.by_pointer.insert(by_pointer, k);
        self.by_hash.entry(hash).or_default().push(k);
        Ok(found(&self.entries[k]))
    }
}

/// The content hash of a mesh (vertices and indices).
fn mesh_hash(mesh: &cobble_scene::Mesh) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    Vertex::as_bytes(&mesh.vertices).hash(&mut h);
    mesh.indices.hash(&mut h);
    h.finish()
}

/// What one distinct mesh uploads: the full mesh's chunks (split with
/// `split` for a height map of `tex` texels), its coarser levels (one
/// chunk each) and the vertices and indices of all of them, one after the
/// other (each level's indices pointing at its own vertices).
fn mesh_buffers(
    mesh: &cobble_scene::Mesh,
    tex: [f32; 2],
    split: bool,
) -> (Vec<Chunk>, Vec<MeshLevel>, Vec<Vertex>, Vec<u32>) {
    let (chunks, mut indices) = crate::chunks::split(mesh, tex, split);
    let mut vertices = mesh.vertices.clone();
    let mut levels = Vec::new();
    for lod in &mesh.lods {
        let (mut one, reordered) = crate::chunks::split(&lod.mesh, tex, false);
        let Some(mut chunk) = one.pop() else {
            continue;
        };
        let base = vertices.len() as u32;
        chunk.first = indices.len() as u32;
        indices.extend(reordered.iter().map(|i| i + base));
        vertices.extend_from_slice(&lod.mesh.vertices);
        levels.push(MeshLevel {
            chunk,
            error: lod.error,
            triangles: Arc::new(crate::chunks::SmallMesh::of(
                &lod.mesh
                    .vertices
                    .iter()
                    .map(|v| Vec3::from(v.position))
                    .collect::<Vec<_>>(),
                &reordered,
            )),
        });
    }
    (chunks, levels, vertices, indices)
}
