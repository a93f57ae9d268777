//! Cameras: the first perspective camera at its node's world pose at
//! t = 0, and, for a file without one, a camera framing the objects.
//!
//! Invariants: a camera returned satisfies the camera rules of
//! [`crate::validate`], the same as a scene file's camera: `yfov` (in
//! degrees), `znear`, `zfar` and a position and view target within
//! ±[`MAX_COORD`](crate::limits::MAX_COORD). A value invalid in itself
//! (`yfov` not in (0°, 180°), `znear` not greater than 0, `zfar` not
//! beyond `znear`) or a position outside ±`MAX_COORD` is an error naming
//! its JSON path (`cameras[0].perspective.yfov`) or the node that places
//! the camera; a value only beyond cobble's limits (`znear` below 1e-4,
//! `zfar` beyond 1e7 or 1e7 × `znear`, `yfov` outside [1°, 179°]) is
//! brought to them with a note, as in a scene file. An infinite `zfar` is
//! replaced (a note), and a
//! camera whose node gives no usable orientation is ignored (a note).

use glam::{Mat4, Vec3};

use super::container::Doc;
use super::lights::id;
use crate::error::SceneError;
use crate::limits::{MAX_DEPTH_RATIO, MAX_FAR};
use crate::scene::Camera;
use crate::validate;

impl Doc<'_> {
    /// Camera `c` on node `item` with world matrix `world`, when it is a
    /// perspective camera (others are noted).
    pub(super) fn camera(
        &mut self,
        item: &str,
        c: usize,
        world: Mat4,
        animated: bool,
    ) -> Result<Option<Camera>, SceneError> {
        let citem = format!("cameras[{c}]");
        let Some(cam) = self.root.cameras.get(c) else {
            return Err(self.err(
                format!("{item}.camera"),
                format!("camera {c} does not exist"),
            ));
        };
        let Some(p) = cam.perspective.clone() else {
            self.note(&citem, "orthographic camera ignored");
            return Ok(None);
        };
        let position = world.w_axis.truncate();
        let forward = (-world.z_axis.truncate()).normalize_or_zero();
        let up = world.y_axis.truncate().normalize_or_zero();
        if forward == Vec3::ZERO || up == Vec3::ZERO || forward.cross(up).length() < 1e-3 {
            self.note(
                &citem,
                format!("ignored: its node {item} gives no usable orientation"),
            );
            return Ok(None);
        }
        let target = position + forward;
        for (what, v) in [("position", position), ("view target", target)] {
            validate::coord(v)
                .map_err(|m| self.err(item, format!("the {what} of {citem}: {m}")))?;
        }
        if animated {
            self.note(&citem, "its node's animation is not applied to the camera");
        }
        let pitem = format!("{citem}.perspective");
        let yfov = p.yfov;
        let radians = move |m: String| format!("{m} ({yfov} radians in the file)");
        let fov = self.fit(
            &format!("{pitem}.yfov"),
            validate::fov(yfov.to_degrees()),
            radians,
        )?;
        let near = self.fit(&format!("{pitem}.znear"), validate::near(p.znear), id)?;
        let far = match p.zfar {
            Some(far) => self.fit(
                &format!("{pitem}.zfar"),
                validate::far(p.znear, near, far),
                id,
            )?,
            None => {
                let far = (near * 1e4).min(MAX_FAR).min(near * MAX_DEPTH_RATIO);
                self.note(&citem, format!("infinite zfar: {far} is used"));
                far
            }
        };
        Ok(Some(Camera {
            position,
            target,
            up,
            fov_y_deg: fov,
            near,
            far,
        }))
    }
}
