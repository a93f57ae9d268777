//! The camera a frame is seen through: the host's view and projection
//! matrices ([`CameraMatrices`]) or a scene file's camera (which produces
//! them for the frame's aspect), the depth convention of the depth
//! attachment ([`DepthConvention`]), projection builders for every
//! convention ([`projection`]), and what the frame plan derives from them
//! once per frame ([`Eye`]: position, axes, frustum, near and far).
//!
//! Conventions (docs/engine-integration.md, "The host's camera"):
//! - `view` maps world to view space: right-handed, looking down −Z with
//!   +Y up, a rigid transform (rotation and translation: view-space
//!   lengths are world lengths).
//! - `proj` maps view space to Vulkan clip space: x right, **y down**,
//!   depth `z/w` in `[0, 1]`, increasing with distance for
//!   [`DepthConvention::Standard`] and decreasing for
//!   [`DepthConvention::ReverseZ`] (whose far plane may be at infinity).
//!
//! Invariants of an [`Eye`]:
//! - its projection is perspective (clip `w = −a·z_view`, `a > 0`,
//!   centred or off-axis) or orthographic (clip `w` constant and
//!   positive); anything else (a skewed or projective `w`) is refused;
//! - `near > 0` and `far > near` (`far` may be infinite for a reverse-Z
//!   perspective), and the depth runs the way the convention says: a
//!   projection whose depth runs the other way is refused, naming the
//!   convention, rather than drawn with the wrong depth test;
//! - for a scene camera drawn with the standard convention, `view_proj`
//!   is exactly [`cobble_scene::Camera::view_proj`].

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::error::{RenderError, Result};
use crate::gpu::PassConstants;
pub use crate::options::DepthConvention;

/// The host's camera: world to view and view to Vulkan clip space (see
/// the module header for the conventions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMatrices {
    /// World to view space (rigid; looking down −Z, +Y up).
    pub view: Mat4,
    /// View to clip space (y down, depth in `[0, 1]` as the targets'
    /// [`DepthConvention`] says); see [`projection`].
    pub proj: Mat4,
}

/// What a frame is seen through.
#[derive(Clone, Debug, PartialEq)]
pub enum ViewCamera {
    /// A scene's camera (position, target, fov, near, far): its
    /// perspective is made for the frame's viewport aspect in the targets'
    /// depth convention.
    Scene(cobble_scene::Camera),
    /// The host's own matrices, drawn as given.
    Host(CameraMatrices),
}

impl From<cobble_scene::Camera> for ViewCamera {
    fn from(c: cobble_scene::Camera) -> Self {
        ViewCamera::Scene(c)
    }
}

impl From<CameraMatrices> for ViewCamera {
    fn from(m: CameraMatrices) -> Self {
        ViewCamera::Host(m)
    }
}

impl ViewCamera {
    /// The scene camera, if this is one (what a viewer or a test moves).
    pub fn scene_mut(&mut self) -> Option<&mut cobble_scene::Camera> {
        match self {
            ViewCamera::Scene(c) => Some(c),
            ViewCamera::Host(_) => None,
        }
    }

    /// The matrices this camera is drawn with at `aspect` (width / height)
    /// in `depth`'s convention.
    pub fn matrices(&self, aspect: f32, depth: DepthConvention) -> CameraMatrices {
        match self {
            ViewCamera::Host(m) => *m,
            ViewCamera::Scene(c) => scene_matrices(c, aspect, depth),
        }
    }
}

/// A scene camera's view and projection (the projection of
/// [`cobble_scene::Camera::view_proj`] in the standard convention).
fn scene_matrices(c: &cobble_scene::Camera, aspect: f32, depth: DepthConvention) -> CameraMatrices {
    CameraMatrices {
        view: Mat4::look_at_rh(c.position, c.target, c.up),
        proj: projection::perspective(c.fov_y_deg.to_radians(), aspect, c.near, c.far, depth),
    }
}

/// Projections into Vulkan clip space (y down, depth `[0, 1]`) for either
/// depth convention: what a host that has no projection code of its own
/// (or a test) hands cobble.
pub mod projection {
    use super::DepthConvention;
    use glam::{Mat4, Vec4};

    /// The depth row `(a, b)` (clip `z = a·z_view + b`, clip `w =
    /// −z_view`) of a perspective with planes at distances `near` and
    /// `far` (`f32::INFINITY` allowed).
    fn depth_row(near: f32, far: f32, depth: DepthConvention) -> (f32, f32) {
        match (depth, far.is_finite()) {
            (DepthConvention::Standard, true) => (far / (near - far), near * far / (near - far)),
            (DepthConvention::Standard, false) => (-1.0, -near),
            (DepthConvention::ReverseZ, true) => (near / (far - near), near * far / (far - near)),
            (DepthConvention::ReverseZ, false) => (0.0, near),
        }
    }

    /// A perspective of vertical field of view `fov_y` (radians) and
    /// `aspect` (width / height); `far` may be `f32::INFINITY`. In the
    /// standard convention with a finite far plane this is glam's
    /// `perspective_rh` with y flipped.
    pub fn perspective(
        fov_y: f32,
        aspect: f32,
        near: f32,
        far: f32,
        depth: DepthConvention,
    ) -> Mat4 {
        let mut p = if depth == DepthConvention::Standard && far.is_finite() {
            Mat4::perspective_rh(fov_y, aspect, near, far)
        } else {
            let t = (0.5 * fov_y).tan() * near;
            return off_axis(-t * aspect, t * aspect, -t, t, near, far, depth);
        };
        p.y_axis.y = -p.y_axis.y;
        p
    }

    /// An off-axis perspective whose near-plane window spans
    /// `[left, right] × [bottom, top]` (view units at distance `near`, y
    /// up); `far` may be `f32::INFINITY`. Split screens of one wide
    /// frustum, stereo eyes and portals use these.
    pub fn off_axis(
        left: f32,
        right: f32,
        bottom: f32,
        top: f32,
        near: f32,
        far: f32,
        depth: DepthConvention,
    ) -> Mat4 {
        let (a, b) = depth_row(near, far, depth);
        let (w, h) = (right - left, top - bottom);
        Mat4::from_cols(
            Vec4::new(2.0 * near / w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, -2.0 * near / h, 0.0, 0.0),
            Vec4::new((right + left) / w, -(top + bottom) / h, a, -1.0),
            Vec4::new(0.0, 0.0, b, 0.0),
        )
    }

    /// An orthographic projection of the view-space box `[left, right] ×
    /// [bottom, top]` (y up) between distances `near` and `far` (finite).
    pub fn orthographic(
        left: f32,
        right: f32,
        bottom: f32,
        top: f32,
        near: f32,
        far: f32,
        depth: DepthConvention,
    ) -> Mat4 {
        let (w, h, d) = (right - left, top - bottom, far - near);
        // Standard: z_ndc = (−z − near) / d; reverse: 1 − that.
        let (a, b) = match depth {
            DepthConvention::Standard => (-1.0 / d, -near / d),
            DepthConvention::ReverseZ => (1.0 / d, far / d),
        };
        Mat4::from_cols(
            Vec4::new(2.0 / w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, -2.0 / h, 0.0, 0.0),
            Vec4::new(0.0, 0.0, a, 0.0),
            Vec4::new(-(right + left) / w, (top + bottom) / h, b, 1.0),
        )
    }
}

/// The camera of one frame as the plan uses it (see the module header's
/// invariants).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Eye {
    /// World to clip.
    pub view_proj: Mat4,
    /// World position (for an orthographic camera, the view origin).
    pub position: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Unit right and up (view +X, +Y) in world space.
    pub right: Vec3,
    /// Unit up.
    pub up: Vec3,
    /// Orthographic (parallel rays along `forward`).
    pub ortho: bool,
    /// The frustum's window, y up: perspective, slopes `x/z`, `y/z` at
    /// view depth z; orthographic, view-space extents. `[min, max]`.
    pub window: [Vec2; 2],
    /// Distance of the near plane (> 0).
    pub near: f32,
    /// Distance of the far plane (> near; infinite for an infinite
    /// reverse-Z perspective).
    pub far: f32,
    /// The targets' convention.
    pub depth: DepthConvention,
}

/// The error of a camera the plan cannot draw.
fn refuse(message: String) -> RenderError {
    RenderError::Option {
        field: "view.camera",
        message,
    }
}

impl Eye {
    /// The eye of `camera` drawn at `aspect` into targets of convention
    /// `depth`; [`RenderError::Option`] naming `view.camera` for a view
    /// that is not rigid, a projection that is neither perspective nor
    /// orthographic, or one whose depth runs against `depth`.
    pub fn new(camera: &ViewCamera, aspect: f32, depth: DepthConvention) -> Result<Eye> {
        match camera {
            ViewCamera::Scene(c) => Ok(Eye::of_scene(c, aspect, depth)),
            ViewCamera::Host(m) => Eye::of_matrices(m, depth),
        }
    }

    /// A scene camera's eye: the axes and window as the scene's fov gives
    /// them (no inversion, so they are exact).
    fn of_scene(c: &cobble_scene::Camera, aspect: f32, depth: DepthConvention) -> Eye {
        let view_proj = match depth {
            DepthConvention::Standard => c.view_proj(aspect),
            _ => {
                let m = scene_matrices(c, aspect, depth);
                m.proj * m.view
            }
        };
        let forward = (c.target - c.position).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(c.up).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let t = (c.fov_y_deg.to_radians() * 0.5).tan();
        Eye {
            view_proj,
            position: c.position,
            forward,
            right,
            up,
            ortho: false,
            window: [Vec2::new(-t * aspect, -t), Vec2::new(t * aspect, t)],
            near: c.near,
            far: c.far,
            depth,
        }
    }

    /// The host's matrices, analysed (see [`Eye::new`]).
    fn of_matrices(m: &CameraMatrices, depth: DepthConvention) -> Result<Eye> {
        if !m.view.is_finite() || !m.proj.is_finite() {
            return Err(refuse("the view and projection must be finite".into()));
        }
        let inv_view = m.view.inverse();
        let (x, y, z) = (
            inv_view.x_axis.truncate(),
            inv_view.y_axis.truncate(),
            inv_view.z_axis.truncate(),
        );
        let rigid = [x.length(), y.length(), z.length()]
            .iter()
            .all(|l| (l - 1.0).abs() < 1e-3)
            && x.dot(y).abs() < 1e-3
            && x.dot(z).abs() < 1e-3
            && y.dot(z).abs() < 1e-3
            && inv_view.row(3).abs_diff_eq(Vec4::W, 1e-6);
        if !rigid {
            return Err(refuse(
                "the view matrix must be a rigid transform (rotation and translation)".into(),
            ));
        }
        let p = &m.proj;
        let row3 = p.row(3);
        let ortho = row3.x == 0.0 && row3.y == 0.0 && row3.z == 0.0 && row3.w > 0.0;
        let persp = row3.x == 0.0 && row3.y == 0.0 && row3.z < 0.0 && row3.w == 0.0;
        if !ortho && !persp {
            return Err(refuse(format!(
                "the projection's w row {row3:?} is neither perspective (0, 0, -a, 0) nor orthographic (0, 0, 0, a)"
            )));
        }
        let inv_proj = p.inverse();
        if !inv_proj.is_finite() {
            return Err(refuse("the projection is singular".into()));
        }
        // Distance along the view axis of the clip-space depth d at the
        // window's centre (infinite where the plane is at infinity).
        let distance = |d: f32| {
            let v = inv_proj * Vec4::new(0.0, 0.0, d, 1.0);
            let v = if v.w.abs() <= 1e-30 * v.z.abs() {
                f32::INFINITY
            } else {
                -v.z / v.w
            };
            if v.is_nan() {
                f32::INFINITY
            } else {
                v
            }
        };
        let (dn, df) = depth.near_far_depth();
        let (near, far) = (distance(dn), distance(df));
        let planes_ok = near > 0.0 && near.is_finite() && far > near;
        if !planes_ok {
            let other = match depth {
                DepthConvention::Standard => "reverse-Z",
                DepthConvention::ReverseZ => "standard",
            };
            return Err(refuse(format!(
                "the projection puts the near plane at {near} and the far plane at {far} under the {depth:?} depth convention \
                 (a {other} projection, or planes behind the camera?)"
            )));
        }
        if ortho && !far.is_finite() {
            return Err(refuse(
                "an orthographic projection needs a finite far plane".into(),
            ));
        }
        let mut window = [Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)];
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            let v = inv_proj * Vec4::new(sx, sy, dn, 1.0);
            let v = v.truncate() / v.w;
            let w = if ortho {
                Vec2::new(v.x, v.y)
            } else {
                Vec2::new(v.x, v.y) / -v.z
            };
            window = [window[0].min(w), window[1].max(w)];
        }
        if !(window[1] - window[0]).cmpgt(Vec2::ZERO).all()
            || !window[0].is_finite()
            || !window[1].is_finite()
        {
            return Err(refuse("the projection's window is empty".into()));
        }
        Ok(Eye {
            view_proj: *p * m.view,
            position: inv_view.w_axis.truncate(),
            forward: -z.normalize(),
            right: x.normalize(),
            up: y.normalize(),
            ortho,
            window,
            near,
            far,
            depth,
        })
    }

    /// The colour pass's push constants.
    pub fn pass_constants(&self) -> PassConstants {
        if self.ortho {
            PassConstants::orthographic(self.view_proj, -self.forward)
        } else {
            PassConstants::perspective(self.view_proj, self.position)
        }
    }

    /// The world point at view depth `z` through window point `w` (a
    /// slope for a perspective, a view-space offset for an orthographic
    /// camera).
    pub fn point(&self, z: f32, w: Vec2) -> Vec3 {
        let s = if self.ortho { w } else { w * z };
        self.position + self.forward * z + self.right * s.x + self.up * s.y
    }

    /// The clip-space plane of the near plane (inside where `dot(plane,
    /// (p, 1)) >= 0` for world points p).
    pub fn near_plane(&self) -> Vec4 {
        let r = |i| self.view_proj.row(i);
        match self.depth {
            DepthConvention::Standard => r(2),
            DepthConvention::ReverseZ => r(3) - r(2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_camera() -> cobble_scene::Camera {
        cobble_scene::Camera {
            position: Vec3::new(1.0, 2.0, 3.0),
            target: Vec3::new(0.0, 0.5, 0.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            near: 0.1,
            far: 40.0,
        }
    }

    fn ndc(m: Mat4, p: Vec3) -> Vec3 {
        let c = m * p.extend(1.0);
        c.truncate() / c.w
    }

    /// The host's matrices of a scene camera give the scene camera's eye:
    /// the same position, axes, window, planes and clip transform.
    #[test]
    fn host_matrices_of_a_scene_camera_give_its_eye() {
        let c = scene_camera();
        for depth in [DepthConvention::Standard, DepthConvention::ReverseZ] {
            let scene = Eye::new(&ViewCamera::Scene(c.clone()), 1.5, depth).unwrap();
            let m = ViewCamera::Scene(c.clone()).matrices(1.5, depth);
            let host = Eye::new(&ViewCamera::Host(m), 1.5, depth).unwrap();
            assert!(scene.position.abs_diff_eq(host.position, 1e-5));
            assert!(scene.forward.abs_diff_eq(host.forward, 1e-5));
            assert!(scene.right.abs_diff_eq(host.right, 1e-5));
            assert!(scene.up.abs_diff_eq(host.up, 1e-5));
            for k in 0..2 {
                assert!(
                    scene.window[k].abs_diff_eq(host.window[k], 1e-5),
                    "{depth:?}"
                );
            }
            assert!((scene.near - host.near).abs() < 1e-5 * c.near);
            assert!(
                (scene.far - host.far).abs() < 1e-3 * c.far,
                "{} {}",
                scene.far,
                host.far
            );
            assert!(scene.view_proj.abs_diff_eq(host.view_proj, 1e-5));
        }
    }

    /// Every builder maps its near plane to the convention's near depth,
    /// its far plane to the far depth (or toward it, at infinity), and
    /// its window's corners to the clip square's corners (y down).
    #[test]
    fn projections_map_their_planes_and_window() {
        use DepthConvention::*;
        let (l, r, b, t, n, f) = (-0.3, 0.5, -0.2, 0.4, 0.25, 30.0);
        for depth in [Standard, ReverseZ] {
            let (dn, df) = depth.near_far_depth();
            let persp = projection::off_axis(l, r, b, t, n, f, depth);
            let s = f / n;
            let cases = [
                (persp, Vec3::new(l, t, -n), Vec3::new(r * s, b * s, -f)),
                (
                    projection::orthographic(l, r, b, t, n, f, depth),
                    Vec3::new(l, t, -n),
                    Vec3::new(r, b, -f),
                ),
            ];
            for (m, near_corner, far_corner) in cases {
                let a = ndc(m, near_corner);
                assert!(
                    a.abs_diff_eq(Vec3::new(-1.0, -1.0, dn), 1e-5),
                    "{depth:?} {a}"
                );
                let z = ndc(m, far_corner);
                assert!(
                    z.abs_diff_eq(Vec3::new(1.0, 1.0, df), 1e-4),
                    "{depth:?} {z}"
                );
            }
            let inf = projection::perspective(1.0, 1.0, n, f32::INFINITY, depth);
            let far = ndc(inf, Vec3::new(0.0, 0.0, -1e6)).z;
            if depth == ReverseZ {
                assert!(far > 0.0 && far < 1e-6, "{far}");
                let e = Eye::new(
                    &ViewCamera::Host(CameraMatrices {
                        view: Mat4::IDENTITY,
                        proj: inf,
                    }),
                    1.0,
                    depth,
                )
                .unwrap();
                assert!(e.far.is_infinite() && (e.near - n).abs() < 1e-6);
            } else {
                assert!((far - 1.0).abs() < 1e-5, "{far}");
            }
        }
    }

    /// A projection of the other convention, a projective w, a scaled
    /// view and an infinite orthographic far plane are refused.
    #[test]
    fn cameras_that_cannot_be_drawn_are_refused() {
        use DepthConvention::*;
        let std = projection::perspective(1.0, 1.0, 0.1, 10.0, Standard);
        let rev = projection::perspective(1.0, 1.0, 0.1, 10.0, ReverseZ);
        let host = |view, proj| ViewCamera::Host(CameraMatrices { view, proj });
        let err = |cam: ViewCamera, depth| Eye::new(&cam, 1.0, depth).unwrap_err().to_string();
        assert!(err(host(Mat4::IDENTITY, std), ReverseZ).contains("view.camera"));
        assert!(err(host(Mat4::IDENTITY, rev), Standard).contains("reverse-Z"));
        let mut skew = std;
        skew.x_axis.w = 0.1;
        assert!(err(host(Mat4::IDENTITY, skew), Standard).contains("neither"));
        assert!(err(host(Mat4::from_scale(Vec3::splat(2.0)), std), Standard).contains("rigid"));
        let mut ortho = projection::orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0, ReverseZ);
        ortho.z_axis.z = 0.0;
        assert!(Eye::new(&host(Mat4::IDENTITY, ortho), 1.0, ReverseZ).is_err());
        assert!(Eye::new(&host(Mat4::IDENTITY, std), 1.0, Standard).is_ok());
        assert!(Eye::new(&host(Mat4::IDENTITY, rev), 1.0, ReverseZ).is_ok());
    }
}
