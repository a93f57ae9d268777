//! The viewer's camera and light controls: an orbit/fly camera and a light
//! direction steered by dragging.
//!
//! Invariants: the camera is stored as an eye position, a yaw/pitch view
//! direction and an orbit distance (target = eye + forward × distance), so
//! switching between orbit and fly never jumps; pitch stays within ±89°
//! (the view never aligns with the up vector), the distance within
//! [`MIN_DISTANCE`, `MAX_DISTANCE`] and every coordinate within the scene
//! limits, so the camera always satisfies `cobble_scene::Camera`'s rules.

use cobble::scene::limits::MAX_COORD;
use cobble::scene::Camera;
use glam::Vec3;

pub const MIN_DISTANCE: f32 = 0.05;
pub const MAX_DISTANCE: f32 = 1000.0;
const MAX_PITCH: f32 = 89.0_f32 * std::f32::consts::PI / 180.0;
/// Radians per pixel of drag.
const DRAG: f32 = 0.005;

/// Orbit around a target, or fly with the keyboard.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Orbit,
    Fly,
}

#[derive(Clone, Debug)]
pub struct CameraControl {
    pub mode: Mode,
    eye: Vec3,
    yaw: f32,
    pitch: f32,
    distance: f32,
    /// The camera the scene (or its path) gives; `reset` returns to it.
    home: Camera,
    /// Set by any user input: the scene's camera path no longer drives it.
    pub user_moved: bool,
}

impl CameraControl {
    pub fn new(camera: &Camera) -> Self {
        let mut c = CameraControl {
            mode: Mode::Orbit,
            eye: camera.position,
            yaw: 0.0,
            pitch: 0.0,
            distance: 1.0,
            home: camera.clone(),
            user_moved: false,
        };
        c.look_at(camera.position, camera.target);
        c
    }

    fn look_at(&mut self, eye: Vec3, target: Vec3) {
        let d = target - eye;
        let len = d.length().max(MIN_DISTANCE);
        let f = d / len;
        self.eye = eye;
        self.distance = len.clamp(MIN_DISTANCE, MAX_DISTANCE);
        self.pitch = f.y.clamp(-1.0, 1.0).asin().clamp(-MAX_PITCH, MAX_PITCH);
        self.yaw = f.x.atan2(-f.z);
    }

    /// Follows the scene's camera (its path) until the user moves.
    pub fn follow(&mut self, camera: &Camera) {
        self.home = camera.clone();
        if !self.user_moved {
            self.look_at(camera.position, camera.target);
        }
    }

    pub fn reset(&mut self) {
        self.user_moved = false;
        let home = self.home.clone();
        self.look_at(home.position, home.target);
    }

    pub fn forward(&self) -> Vec3 {
        Vec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            -self.yaw.cos() * self.pitch.cos(),
        )
    }

    fn right(&self) -> Vec3 {
        Vec3::new(self.yaw.cos(), 0.0, self.yaw.sin())
    }

    fn target(&self) -> Vec3 {
        self.eye + self.forward() * self.distance
    }

    fn clamp_eye(&mut self) {
        let m = MAX_COORD * 0.5;
        self.eye = self.eye.clamp(Vec3::splat(-m), Vec3::splat(m));
    }

    /// A mouse drag of (dx, dy) pixels: orbit turns the eye around the
    /// target, fly turns the view around the eye.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.user_moved = true;
        let target = self.target();
        self.yaw += dx * DRAG;
        self.pitch = (self.pitch - dy * DRAG).clamp(-MAX_PITCH, MAX_PITCH);
        if self.mode == Mode::Orbit {
            self.eye = target - self.forward() * self.distance;
        }
        self.clamp_eye();
    }

    /// Wheel `steps` (positive: closer). Orbit dollies toward the target;
    /// fly changes nothing but the orbit distance used after a switch.
    pub fn zoom(&mut self, steps: f32) {
        self.user_moved = true;
        let target = self.target();
        let steps = steps.clamp(-50.0, 50.0);
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(MIN_DISTANCE, MAX_DISTANCE);
        if self.mode == Mode::Orbit {
            self.eye = target - self.forward() * self.distance;
        }
        self.clamp_eye();
    }

    /// Fly: moves by `local` (x right, y up, z forward) × `speed` × `dt`.
    pub fn fly(&mut self, local: Vec3, speed: f32, dt: f32) {
        if local == Vec3::ZERO {
            return;
        }
        self.user_moved = true;
        let step = (self.right() * local.x + Vec3::Y * local.y + self.forward() * local.z)
            * speed
            * dt.clamp(0.0, 0.25);
        self.eye += step;
        self.clamp_eye();
    }

    pub fn toggle_mode(&mut self) {
        self.mode = match self.mode {
            Mode::Orbit => Mode::Fly,
            Mode::Fly => Mode::Orbit,
        };
    }

    /// The camera to render with (the home camera's lens): the scene's
    /// camera itself, bit for bit, until the user moves.
    pub fn camera(&self) -> Camera {
        if !self.user_moved {
            return self.home.clone();
        }
        Camera {
            position: self.eye,
            target: self.target(),
            up: Vec3::Y,
            ..self.home.clone()
        }
    }

    /// A speed for flying that suits the scene's scale.
    pub fn fly_speed(&self) -> f32 {
        self.distance.clamp(0.5, 50.0)
    }
}

/// A light direction as azimuth and elevation, steered by dragging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightControl {
    pub azimuth: f32,
    pub elevation: f32,
}

impl LightControl {
    pub fn from_direction(d: Vec3) -> Self {
        let d = d.normalize_or(Vec3::Y);
        LightControl {
            azimuth: d.z.atan2(d.x),
            elevation: d.y.clamp(-1.0, 1.0).asin(),
        }
    }

    /// Unit vector toward the light.
    pub fn direction(&self) -> Vec3 {
        Vec3::new(
            self.elevation.cos() * self.azimuth.cos(),
            self.elevation.sin(),
            self.elevation.cos() * self.azimuth.sin(),
        )
    }

    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.azimuth += dx * DRAG;
        self.elevation = (self.elevation - dy * DRAG).clamp(-MAX_PITCH, MAX_PITCH);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        cobble::scene::Scene::plane().camera
    }

    #[test]
    fn round_trips_the_scene_camera() {
        let c = CameraControl::new(&cam()).camera();
        assert!((c.position - cam().position).length() < 1e-5);
        assert!((c.target - cam().target).length() < 1e-5);
    }

    #[test]
    fn orbit_keeps_the_target_and_distance() {
        let mut c = CameraControl::new(&cam());
        let before = c.camera();
        c.drag(200.0, -50.0);
        let after = c.camera();
        assert!((after.target - before.target).length() < 1e-4);
        let d0 = (before.position - before.target).length();
        let d1 = (after.position - after.target).length();
        assert!((d0 - d1).abs() < 1e-4);
        assert!((after.position - before.position).length() > 0.1);
        c.reset();
        assert!((c.camera().position - cam().position).length() < 1e-5);
    }

    #[test]
    fn pitch_never_reaches_the_pole() {
        let mut c = CameraControl::new(&cam());
        c.drag(0.0, -1e6);
        let f = c.forward();
        assert!(f.y.abs() < 0.9999, "{f}");
        let cam = c.camera();
        assert!(
            (cam.target - cam.position)
                .normalize()
                .cross(Vec3::Y)
                .length()
                > 1e-3
        );
    }

    #[test]
    fn fly_moves_forward_and_zoom_is_bounded() {
        let mut c = CameraControl::new(&cam());
        c.toggle_mode();
        let f = c.forward();
        let p0 = c.camera().position;
        c.fly(Vec3::Z, 1.0, 0.1);
        assert!((c.camera().position - (p0 + f * 0.1)).length() < 1e-5);
        c.toggle_mode();
        c.zoom(1e9);
        let d = c.camera();
        assert!((d.target - d.position).length() >= MIN_DISTANCE * 0.99);
        assert!(d.position.is_finite() && d.target.is_finite());
    }

    #[test]
    fn light_round_trips_and_drags() {
        let d = Vec3::new(-0.6, 0.5, -0.3).normalize();
        let mut l = LightControl::from_direction(d);
        assert!((l.direction() - d).length() < 1e-5);
        l.drag(100.0, 0.0);
        assert!((l.direction().length() - 1.0).abs() < 1e-5);
        assert!((l.direction() - d).length() > 0.1);
    }
}
