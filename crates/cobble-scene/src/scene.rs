//! Scenes: a camera, lights (directional, point, spot) and objects (mesh + material +
//! transform), and the embedded default scene.

use glam::{Mat4, Vec3};

use crate::anim::{CameraPath, Motion, Track};
use crate::images::{HeightMap, Rgba8Image};
use crate::material::{Material, MaterialParams};
use crate::mesh::{Mesh, Shape};

/// A perspective camera. The ranges given are those every loaded scene
/// satisfies and [`Scene::validate`] checks ([`crate::limits`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// |component| at most [`MAX_COORD`](crate::limits::MAX_COORD).
    pub position: Vec3,
    /// |component| at most [`MAX_COORD`](crate::limits::MAX_COORD); not at
    /// `position`.
    pub target: Vec3,
    /// Non-zero, not parallel to the view direction.
    pub up: Vec3,
    /// Vertical field of view in degrees, from 1 to 179.
    pub fov_y_deg: f32,
    /// At least [`MIN_NEAR`](crate::limits::MIN_NEAR).
    pub near: f32,
    /// Greater than `near`, at most [`MAX_FAR`](crate::limits::MAX_FAR)
    /// and [`MAX_DEPTH_RATIO`](crate::limits::MAX_DEPTH_RATIO) × `near`.
    pub far: f32,
}

/// The fraction of the view's half-height (and half-width) a framing
/// camera ([`Camera::framing`]) fills with the box.
const FRAMING_FILL: f64 = 0.9;

impl Camera {
    /// A camera looking at the box `(lo, hi)` from the front (+z) and
    /// above, as close as keeps every corner of the box inside 90% of the
    /// view's height and of a square view's width (wider views show more
    /// around it), and never inside the box's bounding sphere.
    pub(crate) fn framing((lo, hi): (glam::DVec3, glam::DVec3)) -> Camera {
        use glam::DVec3;
        let (lo, hi) = if lo.cmple(hi).all() && lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (DVec3::ZERO, DVec3::ZERO)
        };
        let centre = (lo + hi) / 2.0;
        let radius = ((hi - lo).length() / 2.0).max(1e-3);
        let fov = 45.0f64;
        let slope = (fov.to_radians() / 2.0).tan() * FRAMING_FILL;
        let back = DVec3::new(0.0, 0.5, 1.0).normalize();
        let forward = -back;
        let right = forward.cross(DVec3::Y).normalize();
        let up = right.cross(forward);
        // Corner c at view depth d + z (z along forward from the centre)
        // is inside when |x|, |y| ≤ slope (d + z).
        let mut dist = radius * 1.05;
        for corner in crate::mesh::box_corners(lo, hi) {
            let c = corner - centre;
            let (x, y, z) = (c.dot(right), c.dot(up), c.dot(forward));
            dist = dist.max(x.abs().max(y.abs()) / slope - z);
        }
        let position = centre + back * dist;
        let near = ((dist - radius) * 0.5)
            .max(dist * 1e-3)
            .max(crate::limits::MIN_NEAR as f64);
        let far = ((dist + radius) * 2.0)
            .min(crate::limits::MAX_FAR as f64)
            .min(near * crate::limits::MAX_DEPTH_RATIO as f64);
        Camera {
            position: position.as_vec3(),
            target: centre.as_vec3(),
            up: Vec3::Y,
            fov_y_deg: fov as f32,
            near: near as f32,
            far: far as f32,
        }
    }

    /// World-to-clip for Vulkan (y down in clip space, depth 0..1).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = Mat4::look_at_rh(self.position, self.target, self.up);
        let mut proj =
            Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect, self.near, self.far);
        proj.y_axis.y = -proj.y_axis.y;
        proj * view
    }
}

/// Why a view is undefined: the rule every camera of a scene file (and
/// every camera-path key) satisfies. Computed in `f64`, the view
/// direction and `up` normalised first, so that no squared length can
/// overflow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ViewFault {
    /// The target is (within 1e-6) at the position.
    TargetAtPosition,
    /// `up` is (within 1e-6) zero.
    UpZero,
    /// `up` is parallel to the view direction.
    UpParallel,
}

/// The fault of a view from `position` toward `target` with `up`, if any.
pub(crate) fn view_fault(position: Vec3, target: Vec3, up: Vec3) -> Option<ViewFault> {
    let view = target.as_dvec3() - position.as_dvec3();
    if view.length() < 1e-6 {
        return Some(ViewFault::TargetAtPosition);
    }
    let up = up.as_dvec3();
    if up.length() < 1e-6 {
        return Some(ViewFault::UpZero);
    }
    if view.normalize().cross(up.normalize()).length() < 1e-6 {
        return Some(ViewFault::UpParallel);
    }
    None
}

/// The kind of a light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightKind {
    /// Parallel rays from a direction (a sun).
    Directional,
    /// Rays from a position in every direction, fading to zero at `range`.
    Point,
    /// A point light whose rays are limited to a cone.
    Spot,
}

impl LightKind {
    /// The names a scene file's `kind` takes, in the order of the kinds.
    pub const NAMES: [&'static str; 3] = ["directional", "point", "spot"];

    /// The kind named `name` (one of [`LightKind::NAMES`]).
    pub fn from_name(name: &str) -> Option<LightKind> {
        match name {
            "directional" => Some(LightKind::Directional),
            "point" => Some(LightKind::Point),
            "spot" => Some(LightKind::Spot),
            _ => None,
        }
    }

    /// The name of the kind in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            LightKind::Directional => "directional",
            LightKind::Point => "point",
            LightKind::Spot => "spot",
        }
    }
}

/// A light of the scene. The ranges given are those every loaded scene
/// satisfies and [`Scene::validate`] checks ([`crate::limits`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Directional: unit vector from the surface toward the light.
    /// Spot: unit axis the cone points along (from the light into the
    /// scene). Point: `Vec3::NEG_Y` (unused).
    pub direction: Vec3,
    /// Point and spot: world position, |component| at most
    /// [`MAX_COORD`](crate::limits::MAX_COORD) (`Vec3::ZERO` for a
    /// directional light).
    pub position: Vec3,
    /// Point and spot: distance at which the light's contribution reaches
    /// zero, in (0, [`MAX_COORD`](crate::limits::MAX_COORD)];
    /// `f32::INFINITY` for a directional light.
    pub range: f32,
    /// Spot: half-angles of the cone in degrees, 0 <= inner < outer <=
    /// [`MAX_SPOT_DEG`](crate::limits::MAX_SPOT_DEG) (full intensity
    /// inside `inner_deg`, smooth falloff to zero at `outer_deg`); 0, 0
    /// otherwise.
    pub inner_deg: f32,
    pub outer_deg: f32,
    /// Linear RGB, each component from 0 to
    /// [`MAX_RADIANCE`](crate::limits::MAX_RADIANCE).
    pub color: Vec3,
    /// From 0 to [`MAX_RADIANCE`](crate::limits::MAX_RADIANCE).
    pub intensity: f32,
    /// Whether the light casts shadows (self-shadow rays and shadow
    /// maps); default true.
    pub shadows: bool,
    /// Directional only: the direction over time (normalised when
    /// sampled); `direction` is the value without it.
    pub direction_track: Option<Track<Vec3>>,
}

impl Light {
    /// The sun a scene file without lights (a glTF or OBJ file loaded as a
    /// whole scene) is lit by: warm white from the upper left front.
    pub fn default_sun() -> Light {
        Light::directional(
            Vec3::new(-0.5, 0.8, 0.6).normalize(),
            Vec3::new(1.0, 0.95, 0.85),
            1.0,
        )
    }

    /// A directional light toward unit `direction`, casting shadows.
    pub fn directional(direction: Vec3, color: Vec3, intensity: f32) -> Light {
        Light {
            direction,
            ..Light::new(LightKind::Directional, color, intensity)
        }
    }

    /// A point light at `position` reaching `range`, casting shadows.
    pub fn point(position: Vec3, range: f32, color: Vec3, intensity: f32) -> Light {
        Light {
            position,
            range,
            ..Light::new(LightKind::Point, color, intensity)
        }
    }

    /// A light of `kind` with the values of the fields it does not use
    /// (direction `-y`, position 0, infinite range, no cone), casting
    /// shadows.
    fn new(kind: LightKind, color: Vec3, intensity: f32) -> Light {
        Light {
            kind,
            direction: Vec3::NEG_Y,
            position: Vec3::ZERO,
            range: f32::INFINITY,
            inner_deg: 0.0,
            outer_deg: 0.0,
            color,
            intensity,
            shadows: true,
            direction_track: None,
        }
    }
}

/// Shadow-map settings of a scene (the `[shadows]` table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Texels per side of each shadow map, a power of two in
    /// [`SHADOW_MAP_SIZE`](crate::limits::SHADOW_MAP_SIZE); `None`: the
    /// quality preset picks.
    pub size: Option<u32>,
    /// Cascades of a directional light's shadow map, in
    /// [`SHADOW_CASCADES`](crate::limits::SHADOW_CASCADES); default 3.
    pub cascades: u32,
    /// View distance covered by the cascades (world units), in (0,
    /// [`MAX_COORD`](crate::limits::MAX_COORD)]; `None`: the camera's far
    /// plane.
    pub distance: Option<f32>,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        ShadowSettings {
            size: None,
            cascades: 3,
            distance: None,
        }
    }
}

/// A mesh drawn with a material.
#[derive(Clone, Debug)]
pub struct Object {
    pub name: String,
    /// Shared by the objects that draw the same mesh (a loader builds each
    /// distinct built-in shape, OBJ file or glTF primitive once); change it
    /// with `Arc::make_mut`, which copies a shared one.
    pub mesh: std::sync::Arc<Mesh>,
    /// Index into `Scene::materials`.
    pub material: usize,
    /// Scale, rotation, translation. From a scene file, every vertex it
    /// transforms lies within ±[`MAX_COORD`](crate::limits::MAX_COORD).
    pub transform: Mat4,
    /// UV domain [0, tiling]² (for discarding rays that leave it); tiling
    /// within [`TILING`](crate::limits::TILING).
    pub uv_max: f32,
    /// Keyframed motion; `transform` is the still pose without it (and
    /// the pose at time 0 with it).
    pub motion: Option<Motion>,
    /// The skeleton posing a skinned mesh (its `skin_weights` name the
    /// joints; [`crate::skin`]); then `transform` and `motion` are not
    /// applied: the joints place every vertex in the world.
    pub skin: Option<std::sync::Arc<crate::skin::Skin>>,
}

/// Times at which a moving object's box is sampled for a framing camera.
const FRAMING_SAMPLES: u32 = 64;

/// The world box of `objects` for a framing camera: every vertex at rest
/// (a skinned object: every vertex posed at each sample time) and, for a
/// moving object, its mesh's box (eight corners) at
/// [`FRAMING_SAMPLES`] times evenly over its motion (and at its end), so
/// animated parts stay in view (sampled: motion between samples is not
/// bounded).
pub(crate) fn framing_bounds(objects: &[Object]) -> (glam::DVec3, glam::DVec3) {
    use glam::DVec3;
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    let mut add = |p: DVec3| {
        lo = lo.min(p);
        hi = hi.max(p);
    };
    for o in objects {
        if let (Some(skin), Some(weights)) = (&o.skin, &o.mesh.skin_weights) {
            // Posed on the CPU at each sample time.
            let end = skin.end().max(0.0);
            let mut palette = Vec::new();
            for k in 0..=FRAMING_SAMPLES {
                skin.matrices_at(end * k as f32 / FRAMING_SAMPLES as f32, &mut palette);
                for v in crate::skin::skin_mesh(&o.mesh, weights, &palette).vertices {
                    add(DVec3::from(v.position.map(f64::from)));
                }
            }
            continue;
        }
        let at_rest = o.transform.as_dmat4();
        for v in &o.mesh.vertices {
            add(at_rest.transform_point3(DVec3::from(v.position.map(f64::from))));
        }
        let (Some(m), Some((mlo, mhi))) = (&o.motion, crate::mesh::mesh_box(&o.mesh)) else {
            continue;
        };
        let end = m.end().max(0.0);
        for k in 0..=FRAMING_SAMPLES {
            let t = end * k as f32 / FRAMING_SAMPLES as f32;
            let w = m.transform_at(t).as_dmat4();
            for c in crate::mesh::box_corners(mlo, mhi) {
                add(w.transform_point3(c));
            }
        }
    }
    (lo, hi)
}

impl Object {
    /// The object's model matrix at time `t` (seconds).
    pub fn transform_at(&self, t: f32) -> Mat4 {
        self.motion
            .as_ref()
            .map_or(self.transform, |m| m.transform_at(t))
    }
}

/// Everything a frame needs.
#[derive(Clone, Debug)]
pub struct Scene {
    pub camera: Camera,
    /// At most [`MAX_LIGHTS`](crate::limits::MAX_LIGHTS).
    pub lights: Vec<Light>,
    /// From 0 to [`MAX_RADIANCE`](crate::limits::MAX_RADIANCE).
    pub ambient: f32,
    /// Exposure multiplier of the lit colour, in (0,
    /// [`MAX_EXPOSURE`](crate::limits::MAX_EXPOSURE)]; default 1.
    pub exposure: f32,
    pub shadows: ShadowSettings,
    pub objects: Vec<Object>,
    pub materials: Vec<Material>,
    /// Non-fatal remarks from loading (e.g. which image channel was used).
    pub notes: Vec<String>,
    /// The camera's motion; `camera` is the still camera without it.
    pub camera_path: Option<CameraPath>,
}

static COBBLE_HEIGHT: &[u8] = include_bytes!("../../../data/textures/cobble_height.png");
static COBBLE_ALBEDO: &[u8] = include_bytes!("../../../data/textures/cobble_albedo.png");

/// The embedded cobblestone material (height 16-bit, albedo; normals are
/// derived from height on the GPU).
pub fn cobblestone_material() -> Material {
    // The embedded files are generated by tools/texgen and checked by the
    // tests, so decoding them cannot fail at run time.
    let (height, _) = HeightMap::decode("data/textures/cobble_height.png".as_ref(), COBBLE_HEIGHT)
        .expect("embedded height map decodes");
    let albedo = Rgba8Image::decode("data/textures/cobble_albedo.png".as_ref(), COBBLE_ALBEDO)
        .expect("embedded albedo decodes");
    Material {
        name: "cobblestone".into(),
        height,
        normal: None,
        albedo: Some(albedo),
        params: MaterialParams::default(),
        dynamic: None,
        surface: None,
        emissive_map: None,
        sources: Default::default(),
        uv_maps: Default::default(),
    }
}

/// The `path` of the errors of [`Scene::validate`]: a scene built in
/// code has no file.
pub const BUILT_IN_CODE: &str = "<scene built in code>";

impl Scene {
    /// The camera at time `t` (seconds). A scene file's camera path is
    /// checked at its keys; where, between them, it would bring the
    /// target onto the position or the view direction onto `up` (an
    /// undefined view), this is the still camera `camera`.
    pub fn camera_at(&self, t: f32) -> Camera {
        let mut c = self.camera.clone();
        if let Some(path) = &self.camera_path {
            if let Some(k) = &path.position {
                c.position = k.sample(t);
            }
            if let Some(k) = &path.target {
                c.target = k.sample(t);
            }
            if view_fault(c.position, c.target, c.up).is_some() {
                return self.camera.clone();
            }
        }
        c
    }

    /// The lights at time `t` (seconds), their directions unit length
    /// and their tracks dropped.
    pub fn lights_at(&self, t: f32) -> Vec<Light> {
        self.lights
            .iter()
            .map(|l| Light {
                direction: l
                    .direction_track
                    .as_ref()
                    .map_or(l.direction, |k| k.sample(t).normalize_or(l.direction)),
                direction_track: None,
                ..l.clone()
            })
            .collect()
    }

    /// Whether anything in the scene moves.
    pub fn is_animated(&self) -> bool {
        self.camera_path.is_some()
            || self.lights.iter().any(|l| l.direction_track.is_some())
            || self
                .objects
                .iter()
                .any(|o| o.motion.is_some() || o.skin.as_ref().is_some_and(|s| s.end() > 0.0))
    }

    /// The time of the last key of any track (0 for a still scene): one
    /// pass through the animation.
    pub fn duration(&self) -> f32 {
        let objects = self
            .objects
            .iter()
            .flat_map(|o| {
                [
                    o.motion.as_ref().map(Motion::end),
                    o.skin.as_ref().map(|s| s.end()),
                ]
            })
            .flatten();
        let lights = self
            .lights
            .iter()
            .filter_map(|l| l.direction_track.as_ref().map(Track::end));
        let camera = self.camera_path.as_ref().map(CameraPath::end);
        objects.chain(lights).chain(camera).fold(0.0, f32::max)
    }

    /// The built-in plane: one normal-mapped cobblestone quad seen at 45°.
    pub fn plane() -> Scene {
        Scene {
            camera: Camera {
                position: Vec3::new(0.0, 1.6, 1.6),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_deg: 45.0,
                near: 0.05,
                far: 50.0,
            },
            lights: vec![Light::directional(
                Vec3::new(-0.6, 0.5, -0.3).normalize(),
                Vec3::new(1.0, 0.95, 0.85),
                1.0,
            )],
            ambient: 0.12,
            exposure: 1.0,
            shadows: ShadowSettings::default(),
            objects: vec![Object {
                name: "plane".into(),
                mesh: Mesh::shape(Shape::Plane { size: 2.0 }, 2.0).into(),
                material: 0,
                transform: Mat4::IDENTITY,
                uv_max: 2.0,
                motion: None,
                skin: None,
            }],
            materials: vec![cobblestone_material()],
            notes: Vec::new(),
            camera_path: None,
        }
    }

    /// The default scene: a cobblestone sidewalk running to the horizon
    /// under a low sun (deep relief, long soft shadows, the LOD band in
    /// view), with a cobbled sphere resting on it and a warm lamp beside
    /// it.
    pub fn sidewalk() -> Scene {
        let mut stone = cobblestone_material();
        stone.params.depth_scale = 0.06;
        let mut ball = cobblestone_material();
        ball.name = "sphere".into();
        ball.params.depth_scale = 0.03;
        Scene {
            camera: Camera {
                position: Vec3::new(0.0, 0.9, 3.2),
                target: Vec3::new(0.0, 0.0, -2.0),
                up: Vec3::Y,
                fov_y_deg: 50.0,
                near: 0.05,
                far: 100.0,
            },
            lights: vec![
                Light::directional(
                    Vec3::new(-0.7, 0.35, -0.45).normalize(),
                    Vec3::new(1.0, 0.93, 0.8),
                    1.1,
                ),
                // A warm lamp beside the sphere.
                Light::point(
                    Vec3::new(0.7, 0.5, 1.4),
                    3.0,
                    Vec3::new(1.0, 0.62, 0.32),
                    0.9,
                ),
            ],
            ambient: 0.1,
            exposure: 1.0,
            shadows: ShadowSettings::default(),
            objects: vec![
                Object {
                    name: "sidewalk".into(),
                    mesh: Mesh::shape(Shape::Plane { size: 40.0 }, 20.0).into(),
                    material: 0,
                    transform: Mat4::from_translation(Vec3::new(0.0, 0.0, -16.0)),
                    uv_max: 20.0,
                    motion: None,
                    skin: None,
                },
                Object {
                    name: "sphere".into(),
                    mesh: Mesh::shape(Shape::Sphere, 2.0).into(),
                    material: 1,
                    transform: Mat4::from_scale_rotation_translation(
                        Vec3::splat(0.55),
                        glam::Quat::IDENTITY,
                        Vec3::new(-0.9, 0.42, 0.6),
                    ),
                    uv_max: 2.0,
                    motion: None,
                    skin: None,
                },
            ],
            materials: vec![stone, ball],
            notes: Vec::new(),
            camera_path: None,
        }
    }
}
