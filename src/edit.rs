//! Changes to a prepared scene between frames (docs/engine-integration.md,
//! "Changing a prepared scene"): objects added, moved and removed,
//! materials added, the lights replaced. Each pays only for what changed:
//! an added object uploads its mesh unless a prepared object already draws
//! the same one; an added material uploads its own images; new lights
//! make a new shadow atlas only. [`crate::Recorder`]'s methods of the same
//! names call these and then create the pipelines the change needs, for
//! every shading and format set the scene was prepared for, before any
//! frame records it.
//!
//! Invariants:
//! - nothing a frame in flight may read is destroyed by a change: a
//!   replaced atlas is retired ([`crate::prepared::Retired`]) until every
//!   frame slot has been recorded again (slot k's previous frame has then
//!   completed, by the frame-slot rule), and a removed object's mesh stays
//!   (other objects may share it; adding the same mesh again reuses it);
//! - object ids ([`ObjectId`], the `object` AOV value) are never reused:
//!   scene object i is i + 1, added objects count on from the scene's;
//! - a slot's per-frame buffers grow at that slot's next record, when its
//!   previous frame is known to be complete, and never shrink; a frame
//!   allocates only after the scene grew.

use cobble_scene::{Light, Material, Object, Scene};
use cobble_vk::{vk, Buffer, Device, Memory, SubmitIndex};
use glam::Mat4;

use crate::error::{RenderError, Result};
use crate::gpu::MaterialUniforms;
use crate::lights::LightLayout;
use crate::meshes::MeshUpload;
use crate::prepared::{instance_capacity, joint_capacity, prepare_object, PreparedScene, Retired};
use crate::shadows::{AtlasLayout, ShadowAtlas};
use crate::texture::LentImages;

/// An object of a prepared scene: its `object` AOV value. Scene object
/// `i` is `ObjectId::of_scene(i)`; [`crate::Recorder::add_object`] returns
/// the ids of added objects, never reused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(pub u32);

impl ObjectId {
    /// The id of the scene's object `index` (as prepared).
    pub fn of_scene(index: usize) -> ObjectId {
        ObjectId(index as u32 + 1)
    }
}

/// The error of an unknown object id.
fn no_object(id: ObjectId) -> RenderError {
    RenderError::Option {
        field: "object",
        message: format!("no object with id {} in the prepared scene", id.0),
    }
}

impl PreparedScene {
    /// Adds `object` (validated as a scene file's object, its material an
    /// index into the prepared materials), uploading its mesh unless one
    /// already prepared is the same (see [`crate::meshes::MeshCache`]).
    /// Returns its id and the last upload's index (the upload is left in
    /// flight unless the scene was prepared waiting).
    pub(crate) fn insert_object(
        &mut self,
        device: &Device,
        object: &Object,
    ) -> Result<(ObjectId, SubmitIndex)> {
        Scene::validate_object(object, self.layout.materials.len())?;
        let size = self.layout.materials[object.material].tex_size;
        let mut last = device.last_submitted();
        let mut up = MeshUpload {
            device,
            chunk: self.settings.chunk,
            wait: self.settings.wait,
            last: &mut last,
        };
        let id = ObjectId(self.next_id);
        // Not a scene object: `pose` and `set_transform` leave it alone.
        let layout = prepare_object(
            &mut up,
            &mut self.meshes,
            &mut self.mesh_cache,
            &mut self.skinning,
            self.frames.len(),
            (usize::MAX, id.0),
            object,
            size,
        )?;
        self.next_id += 1;
        self.layout.objects.push(layout);
        Ok((id, last))
    }

    /// Removes object `id` from the frames recorded from now on (its mesh
    /// stays prepared); the other objects keep their ids.
    pub fn remove_object(&mut self, id: ObjectId) -> Result<()> {
        let k = self.object_index(id)?;
        self.layout.objects.remove(k);
        Ok(())
    }

    /// Poses skinned object `id` at time `t` (seconds, finite) of its
    /// joints' animation; the next recorded frame draws that pose. An
    /// error for an object without a skin.
    pub fn pose_object(&mut self, id: ObjectId, t: f32) -> Result<()> {
        let k = self.object_index(id)?;
        let fault = |message: String| RenderError::Option {
            field: "time",
            message,
        };
        let Some(skin) = self.layout.objects[k].skin.as_mut() else {
            return Err(fault(format!("object {} has no skin to pose", id.0)));
        };
        if !t.is_finite() {
            return Err(fault(format!("object {}: time {t} is not finite", id.0)));
        }
        skin.time = t;
        Ok(())
    }

    /// Sets the model matrix of object `id` (finite, its 3×3 part
    /// invertible); the next recorded frame draws it there.
    pub fn move_object(&mut self, id: ObjectId, transform: Mat4) -> Result<()> {
        let det = glam::Mat3::from_mat4(transform).determinant();
        if !transform.is_finite() || det == 0.0 || !det.is_finite() {
            return Err(RenderError::Option {
                field: "transform",
                message: format!("object {}: not a finite invertible transform", id.0),
            });
        }
        let k = self.object_index(id)?;
        self.layout.objects[k].place(transform);
        Ok(())
    }

    /// The ids of the objects frames draw, in drawing order.
    pub fn object_ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        self.layout.objects.iter().map(|o| ObjectId(o.id as u32))
    }

    /// The index in layout order of object `id`.
    fn object_index(&self, id: ObjectId) -> Result<usize> {
        self.layout
            .objects
            .iter()
            .position(|o| o.id as u32 == id.0)
            .ok_or_else(|| no_object(id))
    }

    /// Adds `material` (validated as a scene file's material), uploading
    /// its images, or sampling the engine's `lent` ones instead; returns
    /// its index (objects added later refer to it) and the last upload's
    /// index.
    pub(crate) fn insert_material(
        &mut self,
        device: &Device,
        normals: &cobble_vk::Pipeline,
        material: &Material,
        lent: Option<&LentImages>,
    ) -> Result<(usize, SubmitIndex)> {
        Scene::validate_material(material)?;
        let mut last = device.last_submitted();
        let mut cache = Default::default();
        let (layout, gpu) = crate::prepared::prepare_material(
            device,
            normals,
            &self.maxmip,
            material,
            lent,
            &mut cache,
            self.settings.wait,
            &mut last,
        )?;
        self.layout.materials.push(layout);
        self.gpu_materials.push(gpu);
        Ok((self.layout.materials.len() - 1, last))
    }

    /// Replaces the scene's lights by `lights` (validated as a scene
    /// file's): a new light layout (count, kinds, shadows) and shadow
    /// atlas; the old atlas is retired. Frames from now on take views whose
    /// lights have this layout.
    pub(crate) fn replace_lights(&mut self, device: &Device, lights: &[Light]) -> Result<()> {
        Scene::validate_lights(lights)?;
        let layout = LightLayout::of(lights, self.settings.shadow_maps)?;
        let settings = &self.layout.shadow_settings;
        let tile = settings.size.unwrap_or(self.settings.shadow_tile);
        let atlas_layout = AtlasLayout::new(lights, &layout, settings, tile);
        let atlas = ShadowAtlas::new(device, &atlas_layout)?;
        let old = std::mem::replace(&mut self.atlas, atlas);
        self.retire(Box::new(old));
        self.layout.light_layout = layout;
        self.layout.atlas = atlas_layout;
        Ok(())
    }

    /// Keeps `what` alive until every slot has been recorded again.
    fn retire(&mut self, what: Box<dyn std::any::Any>) {
        let pending = (1u32 << self.frames.len()) - 1;
        self.retired.push(Retired {
            _keep: what,
            pending,
        });
    }

    /// Before slot `slot` is recorded (its previous frame has completed):
    /// drops what every slot has been recorded since retiring, and grows
    /// the slot's objects and instance buffers to the scene's size.
    pub(crate) fn before_record(&mut self, device: &Device, slot: usize) -> Result<()> {
        let bit = 1u32 << slot;
        for r in &mut self.retired {
            r.pending &= !bit;
        }
        self.retired.retain(|r| r.pending != 0);
        let objects = self.layout.objects.len() * std::mem::size_of::<MaterialUniforms>();
        let instances = instance_capacity(&self.layout.objects, self.layout.atlas.tiles) * 4;
        let joints = joint_capacity(&self.layout.objects) * 64;
        let s = &mut self.frames[slot];
        for (buffer, bytes, what) in [
            (&mut s.objects, objects, "objects"),
            (&mut s.instances, instances, "instances"),
            (&mut s.joints, joints, "joints"),
        ] {
            if (bytes as u64) > buffer.size() {
                // Room for growth, so adding one object at a time does not
                // reallocate every frame.
                let bytes = (bytes as u64).max(2 * buffer.size());
                *buffer = Buffer::new(
                    device,
                    &format!("{what} (frame {slot})"),
                    bytes,
                    vk::BufferUsageFlags::STORAGE_BUFFER,
                    Memory::Upload,
                )?;
            }
        }
        Ok(())
    }
}
