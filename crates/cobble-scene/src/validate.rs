//! The rules every scene value obeys, whichever way it came in: a scene
//! file (`load`, `tracks`), an OBJ/MTL material (`obj` through `load`), a
//! glTF file (`gltf`) or code ([`Scene::validate`]). A rule takes a value
//! and gives it back or says what is wrong with it; the caller names the
//! file and the field (a scene key such as `lights[0].intensity`, a glTF
//! JSON path such as `extensions.KHR_lights_punctual.lights[0].intensity`).
//! The policy per field, and why, is in docs/inputs.md ("One rule per
//! field").
//!
//! Two classes of rule. A [`Rule`] refuses a value outside its range. A
//! [`Fit`] (light colour, intensity, range and cone angles, camera field
//! of view, near and far) refuses only a value invalid in itself (not
//! finite, negative, outside the format's own domain) and brings a value
//! the formats allow but cobble cannot use to the nearest one it can,
//! with an [`Adjust`] the loaders turn into a note naming the field, the
//! value given and the value used; [`Scene::validate`] refuses it
//! ([`strict`]), as it changes nothing.
//!
//! Invariants: every range is one of [`crate::limits`]; no loader changes
//! a value that has a rule here other than through a [`Fit`]; NaN fails
//! every rule; a message states the accepted range and the value got, in
//! the same words for every format. A scale factor of 0 is accepted
//! (the object is flat or invisible at that pose): nothing in this crate
//! divides by a scale or inverts a transform.

use std::path::PathBuf;

use glam::Vec3;

use crate::error::SceneError;
use crate::limits::{
    DEPTH_SCALE, FOV_DEG, MAX_COORD, MAX_DEPTH_RATIO, MAX_EXPOSURE, MAX_FAR, MAX_LIGHTS, MAX_LOD,
    MAX_RADIANCE, MAX_SAMPLES, MAX_SIZE, MAX_SPECULAR, MAX_SPOT_DEG, MIN_NEAR, SCALE,
    SHADOW_CASCADES, SHADOW_MAP_SIZE, SHADOW_SOFTENING, SPECULAR_POWER, SPOT_DOMAIN_DEG, TILING,
};
use crate::material::{Compression, HeightConvention, Material, MaterialParams};
use crate::mesh::Mesh;
pub(crate) use crate::mesh::{box_corners, mesh_box, MeshBox};
use crate::scene::{view_fault, Camera, Light, LightKind, Object, Scene, ViewFault, BUILT_IN_CODE};

/// A rule's verdict: the value, or what is wrong with it.
pub(crate) type Rule<T> = Result<T, String>;

/// A value the formats allow that cobble cannot use as it is, and the
/// one it uses instead.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Adjust {
    /// The value given, as written in the messages.
    pub(crate) given: String,
    /// The value used.
    pub(crate) used: String,
    /// cobble's limit the given value is beyond ("at most 1000").
    pub(crate) limit: String,
}

impl Adjust {
    fn new(given: impl std::fmt::Debug, used: impl std::fmt::Debug, limit: String) -> Self {
        Self {
            given: format!("{given:?}"),
            used: format!("{used:?}"),
            limit,
        }
    }

    /// The loaders' note (after the field's name).
    pub(crate) fn note(&self) -> String {
        format!(
            "{} is beyond cobble's limit ({}): {} is used",
            self.given, self.limit, self.used
        )
    }

    /// [`Scene::validate`]'s error: a scene built in code is not adjusted.
    pub(crate) fn refusal(&self) -> String {
        format!(
            "must be {} (cobble's limit), got {}",
            self.limit, self.given
        )
    }
}

/// A fitting rule's verdict: the value to use and, when it is not the
/// value given, what was adjusted; or what is wrong with the value.
pub(crate) type Fit<T> = Result<(T, Option<Adjust>), String>;

/// A [`Fit`] as a [`Rule`]: an adjustment is refused (what
/// [`Scene::validate`] checks).
pub(crate) fn strict<T>(fit: Fit<T>) -> Rule<T> {
    match fit? {
        (v, None) => Ok(v),
        (_, Some(a)) => Err(a.refusal()),
    }
}

/// `v` as it is, or `used` because `v` is beyond `limit`.
fn fit_if<T: std::fmt::Debug + PartialEq + Copy>(
    v: T,
    used: T,
    limit: impl FnOnce() -> String,
) -> Fit<T> {
    if v == used {
        Ok((v, None))
    } else {
        Ok((used, Some(Adjust::new(v, used, limit()))))
    }
}

/// A number in [lo, hi] (false for NaN).
pub(crate) fn closed(v: f32, [lo, hi]: [f32; 2], unit: &str) -> Rule<f32> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("must be in [{lo}, {hi}]{unit}, got {v:?}"))
    }
}

/// A number in (0, `hi`] (false for NaN).
pub(crate) fn positive(v: f32, hi: f32, unit: &str) -> Rule<f32> {
    if v > 0.0 && v <= hi {
        Ok(v)
    } else {
        Err(format!("must be in (0, {hi}]{unit}, got {v:?}"))
    }
}

/// A vector whose components all lie within ±`max`.
pub(crate) fn within(v: Vec3, max: f32) -> Rule<Vec3> {
    if v.to_array().iter().all(|x| x.abs() <= max) {
        Ok(v)
    } else {
        Err(format!(
            "components must be within ±{max:e}, got {:?}",
            v.to_array()
        ))
    }
}

/// A position, target, `up`, translation or Euler rotation (degrees):
/// within ±[`MAX_COORD`].
pub(crate) fn coord(v: Vec3) -> Rule<Vec3> {
    within(v, MAX_COORD)
}

/// A direction (toward a light, a spot's axis): not (within 1e-6) zero;
/// computed in `f64`, so in-range components cannot overflow.
pub(crate) fn nonzero(v: Vec3) -> Rule<Vec3> {
    if v.is_finite() && v.as_dvec3().length() >= 1e-6 {
        Ok(v)
    } else {
        Err("must not be zero".into())
    }
}

/// Whether one scale factor is allowed: finite with |s| at most
/// `SCALE[1]` (0 included: the object is flat on that axis).
pub(crate) fn scale_ok(s: f64) -> bool {
    s.abs() <= SCALE[1] as f64
}

/// A scale: every factor with |s| at most `SCALE[1]`; 0 is allowed.
pub(crate) fn scale(s: Vec3) -> Rule<Vec3> {
    if s.to_array().iter().all(|&x| scale_ok(x as f64)) {
        Ok(s)
    } else {
        Err(format!(
            "must have |s| at most {:e} per axis, got {:?}",
            SCALE[1],
            s.to_array()
        ))
    }
}

/// The note for a rest scale (a node's, an object's) with a factor below
/// `SCALE[0]` in magnitude: it is used as given, and the object is flat
/// (at 0, invisible) at that pose.
pub(crate) fn scale_note(s: Vec3) -> Option<String> {
    s.to_array().iter().any(|x| x.abs() < SCALE[0]).then(|| {
        format!(
            "{:?} has a factor below {:e}: used as given, the object is flat on that axis \
             (invisible at 0)",
            s.to_array(),
            SCALE[0]
        )
    })
}

/// UV tiling (an object's `uv_max`): in [`TILING`].
pub(crate) fn tiling(t: f32) -> Rule<f32> {
    closed(t, TILING, "")
}

/// A plane's side: in (0, [`MAX_SIZE`]].
pub(crate) fn plane_size(size: f32) -> Rule<f32> {
    if size > 0.0 && size <= MAX_SIZE {
        Ok(size)
    } else {
        Err(format!("must be in (0, {MAX_SIZE:e}], got {size}"))
    }
}

/// A torus's minor radius (the major radius is 1): in (0, 1).
pub(crate) fn minor_radius(minor: f32) -> Rule<f32> {
    if minor > 0.0 && minor < 1.0 {
        Ok(minor)
    } else {
        Err(format!("must be in (0, 1), got {minor}"))
    }
}

/// A light's colour: every component finite and at least 0; components
/// above [`MAX_RADIANCE`] are lowered to it.
pub(crate) fn color(c: Vec3) -> Fit<Vec3> {
    if !c.to_array().iter().all(|x| x.is_finite() && *x >= 0.0) {
        return Err(format!(
            "components must be finite and at least 0, got {:?}",
            c.to_array()
        ));
    }
    let used = c.min(Vec3::splat(MAX_RADIANCE));
    fit_if(c.to_array(), used.to_array(), || {
        format!("components at most {MAX_RADIANCE}")
    })
    .map(|(v, a)| (Vec3::from(v), a))
}

/// A light's intensity: finite and at least 0; above [`MAX_RADIANCE`] it
/// is lowered to it.
pub(crate) fn intensity(v: f32) -> Fit<f32> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(format!("must be finite and at least 0, got {v:?}"));
    }
    fit_if(v, v.min(MAX_RADIANCE), || format!("at most {MAX_RADIANCE}"))
}

/// A photometric light intensity (lux or candela): finite and at least
/// 0; above [`MAX_PHOTOMETRIC`](crate::limits::MAX_PHOTOMETRIC) it
/// is lowered to it.
pub(crate) fn photometric_intensity(v: f32) -> Fit<f32> {
    use crate::limits::MAX_PHOTOMETRIC;
    if !(v.is_finite() && v >= 0.0) {
        return Err(format!("must be finite and at least 0, got {v:?}"));
    }
    fit_if(v, v.min(MAX_PHOTOMETRIC), || {
        format!("at most {MAX_PHOTOMETRIC:e} (lux or candela)")
    })
}

/// A camera exposure value (EV100) in [`EV100`](crate::limits::EV100).
pub(crate) fn ev100(v: f32) -> Rule<f32> {
    closed(v, crate::limits::EV100, "")
}

/// The ambient level: in [0, [`MAX_RADIANCE`]].
pub(crate) fn radiance(v: f32) -> Rule<f32> {
    closed(v, [0.0, MAX_RADIANCE], "")
}

/// A point or spot light's range: finite and greater than 0; above
/// [`MAX_COORD`] it is lowered to it.
pub(crate) fn light_range(r: f32) -> Fit<f32> {
    if !(r.is_finite() && r > 0.0) {
        return Err(format!("must be finite and greater than 0, got {r:?}"));
    }
    fit_if(r, r.min(MAX_COORD), || format!("at most {MAX_COORD:e}"))
}

/// A spot light's outer half-angle: in (0, [`SPOT_DOMAIN_DEG`]] degrees
/// (the cone of a hemisphere at most); above [`MAX_SPOT_DEG`] it is
/// lowered to it.
pub(crate) fn outer_angle(deg: f32) -> Fit<f32> {
    // 90° within f32 rounding (π/2 radians in f32 is a hair above).
    if !(deg > 0.0 && deg <= SPOT_DOMAIN_DEG * (1.0 + 1e-6)) {
        return Err(format!(
            "must be in (0, {SPOT_DOMAIN_DEG}] degrees, got {deg:?}"
        ));
    }
    fit_if(deg, deg.min(MAX_SPOT_DEG), || {
        format!("at most {MAX_SPOT_DEG} degrees")
    })
}

/// A spot light's inner half-angle: at least 0 and below the outer angle
/// given (`outer`, degrees); when the outer angle was lowered to `used`
/// and `inner` is not below it, `inner` is lowered in proportion
/// (`inner` × `used` / `outer`).
pub(crate) fn inner_angle(inner: f32, outer: f32, used: f32) -> Fit<f32> {
    if !(inner >= 0.0 && inner < outer) {
        return Err(format!(
            "must be at least 0 and less than outer_angle ({outer}) degrees, got {inner:?}"
        ));
    }
    let fitted = if inner < used {
        inner
    } else {
        inner * (used / outer)
    };
    fit_if(inner, fitted, || {
        format!("less than the outer angle used, {used} degrees")
    })
}

/// The number of lights: at most [`MAX_LIGHTS`].
pub(crate) fn light_count(n: usize) -> Rule<usize> {
    if n <= MAX_LIGHTS {
        Ok(n)
    } else {
        Err(format!("at most {MAX_LIGHTS} lights, got {n}"))
    }
}

/// The exposure multiplier: in (0, [`MAX_EXPOSURE`]].
pub(crate) fn exposure(v: f32) -> Rule<f32> {
    positive(v, MAX_EXPOSURE, "")
}

/// A shadow map's texels per side: a power of two in [`SHADOW_MAP_SIZE`].
pub(crate) fn shadow_size(s: i64) -> Rule<u32> {
    let [lo, hi] = SHADOW_MAP_SIZE;
    if (lo as i64..=hi as i64).contains(&s) && (s as u32).is_power_of_two() {
        Ok(s as u32)
    } else {
        Err(format!("must be a power of two from {lo} to {hi}, got {s}"))
    }
}

/// A directional light's shadow cascades: in [`SHADOW_CASCADES`].
pub(crate) fn shadow_cascades(c: i64) -> Rule<u32> {
    let [lo, hi] = SHADOW_CASCADES;
    if (lo as i64..=hi as i64).contains(&c) {
        Ok(c as u32)
    } else {
        Err(format!("must be an integer from {lo} to {hi}, got {c}"))
    }
}

/// The view distance the cascades cover: in (0, [`MAX_COORD`]].
pub(crate) fn shadow_distance(d: f32) -> Rule<f32> {
    positive(d, MAX_COORD, "")
}

/// A camera's vertical field of view: in (0, 180) degrees; outside
/// [`FOV_DEG`] it is brought to the nearer end.
pub(crate) fn fov(deg: f32) -> Fit<f32> {
    if !(deg > 0.0 && deg < 180.0) {
        return Err(format!("must be in (0, 180) degrees, got {deg:?}"));
    }
    let [lo, hi] = FOV_DEG;
    fit_if(deg, deg.clamp(lo, hi), || {
        format!("in [{lo}, {hi}] degrees")
    })
}

/// A camera's near distance: greater than 0 and less than [`MAX_FAR`]
/// (beyond, every position cobble accepts is in front of it); below
/// [`MIN_NEAR`] it is raised to it.
pub(crate) fn near(n: f32) -> Fit<f32> {
    if !(n > 0.0 && n < MAX_FAR) {
        return Err(format!("must be in (0, {MAX_FAR:e}), got {n:?}"));
    }
    fit_if(n, n.max(MIN_NEAR), || format!("at least {MIN_NEAR:e}"))
}

/// A camera's far distance: finite and greater than `near` (as given);
/// it is lowered to at most [`MAX_FAR`] and [`MAX_DEPTH_RATIO`] × `used`
/// (the near distance used), and a far distance not beyond a raised near
/// one is raised in proportion (`far` × `used` / `near`).
pub(crate) fn far(near: f32, used: f32, far: f32) -> Fit<f32> {
    if !(far.is_finite() && far > near) {
        return Err(format!(
            "need near < far, both finite, got near {near} far {far}"
        ));
    }
    let most = MAX_FAR.min(used * MAX_DEPTH_RATIO);
    let fitted = if far > used { far } else { far * (used / near) };
    fit_if(far, fitted.min(most), || {
        if far > most {
            format!("at most {MAX_FAR:e} and {MAX_DEPTH_RATIO:e} × near ({used})")
        } else {
            format!("beyond the near distance used, {used}")
        }
    })
}

/// A view's fault as (`position`, `target` or `up`, message).
pub(crate) fn view(position: Vec3, target: Vec3, up: Vec3) -> Result<(), (&'static str, String)> {
    match view_fault(position, target, up) {
        None => Ok(()),
        Some(ViewFault::TargetAtPosition) => {
            Err(("target", "must differ from camera.position".into()))
        }
        Some(ViewFault::UpZero) => Err(("up", "must not be zero".into())),
        Some(ViewFault::UpParallel) => {
            Err(("up", "must not be parallel to the view direction".into()))
        }
    }
}

/// A material's parameters; the error names the parameter (its key).
pub(crate) fn material_params(p: &MaterialParams) -> Result<(), (&'static str, String)> {
    // (field, value, closed range, unit): finite and within the range;
    // shadow_softening's lower end is open (checked below).
    let ranges = [
        ("depth_scale", p.depth_scale, DEPTH_SCALE, " UV units"),
        (
            "lod_threshold",
            p.lod_threshold,
            [-MAX_LOD, MAX_LOD],
            " mip levels",
        ),
        ("lod_band", p.lod_band, [0.0, MAX_LOD], " mip levels"),
        (
            "shadow_softening",
            p.shadow_softening,
            [0.0, SHADOW_SOFTENING],
            " radians",
        ),
        ("specular", p.specular, [0.0, MAX_SPECULAR], ""),
        ("specular_power", p.specular_power, SPECULAR_POWER, ""),
        ("metallic", p.metallic, [0.0, 1.0], ""),
        ("roughness", p.roughness, [0.0, 1.0], ""),
        ("occlusion_strength", p.occlusion_strength, [0.0, 1.0], ""),
        (
            "alpha_cutoff",
            p.alpha_cutoff.unwrap_or(0.0),
            [0.0, 1.0],
            "",
        ),
    ];
    for (name, v, [lo, hi], unit) in ranges {
        if !v.is_finite() {
            return Err((name, format!("must be finite, got {v}")));
        }
        if !(lo..=hi).contains(&v) {
            return Err((name, format!("must be in [{lo}, {hi}]{unit}, got {v}")));
        }
    }
    if let Some(e) = p
        .emissive
        .iter()
        .find(|e| !(e.is_finite() && (0.0..=MAX_RADIANCE).contains(*e)))
    {
        return Err((
            "emissive",
            format!("each component must be in [0, {MAX_RADIANCE}], got {e}"),
        ));
    }
    if p.shadow_softening <= 0.0 {
        return Err((
            "shadow_softening",
            format!(
                "must be in (0, {SHADOW_SOFTENING}] radians, got {}",
                p.shadow_softening
            ),
        ));
    }
    if p.n_min < 1 {
        return Err(("n_min", "must be at least 1".into()));
    }
    if p.n_max > MAX_SAMPLES {
        return Err((
            "n_max",
            format!("must be at most {MAX_SAMPLES}, got {}", p.n_max),
        ));
    }
    if p.n_min > p.n_max {
        return Err((
            "n_min",
            format!("n_min ({}) > n_max ({})", p.n_min, p.n_max),
        ));
    }
    Ok(())
}

/// `packed` is for static materials: not with a dynamic height field.
pub(crate) fn packed_static(packed: bool, dynamic: bool) -> Rule<()> {
    if packed && dynamic {
        return Err(
            "a dynamic height field is written every frame apart from its normals: \
             `packed` is for static materials"
                .into(),
        );
    }
    Ok(())
}

/// `compression = "bc"` is for static materials in the separate layout:
/// a dynamic height is rewritten every frame (in R32F), and the packed
/// layout's one RGBA8 texture has no block-compressed counterpart.
pub(crate) fn compression(p: &MaterialParams, dynamic: bool) -> Rule<()> {
    if p.compression == Compression::None {
        return Ok(());
    }
    if dynamic {
        return Err(
            "a dynamic height field is rewritten every frame: `compression = \"bc\"` is for static materials"
                .into(),
        );
    }
    if p.packed {
        return Err(
            "the packed layout keeps normal and height in one RGBA8 texture: use `compression = \"bc\"` \
             (BC4 height, BC5 normal) or `packed`, not both"
                .into(),
        );
    }
    Ok(())
}

/// `packed` puts the height in the normal map's alpha: a normal map
/// (width, height) must have the height map's size.
pub(crate) fn packed_sizes(
    packed: bool,
    normal: Option<(u32, u32)>,
    height: (u32, u32),
) -> Rule<()> {
    match normal {
        Some(n) if packed && n != height => Err(format!(
            "packing puts the height in the normal map's alpha: the normal map is {}×{}, \
             the height map {}×{}",
            n.0, n.1, height.0, height.1
        )),
        _ => Ok(()),
    }
}

/// A dynamic material's images and convention, as (key, message): no
/// normal map (its normals come from the changing height) and heights
/// stored as height.
pub(crate) fn dynamic_inputs(
    has_normal: bool,
    convention: HeightConvention,
) -> Result<(), (&'static str, String)> {
    if has_normal {
        return Err((
            "normal",
            "a dynamic material derives its normals from its changing height: remove `normal`"
                .into(),
        ));
    }
    if convention == HeightConvention::Depth {
        return Err((
            "height_convention",
            "a dynamic height field is stored as height (white = top): use a height image".into(),
        ));
    }
    Ok(())
}

/// The rules a material's parameters and images obey together: its
/// parameters, `packed` only for a static material whose normal map (if
/// any) has the height map's size, and a dynamic material's inputs. The
/// error names the key.
pub(crate) fn material(m: &Material) -> Result<(), (&'static str, String)> {
    material_params(&m.params)?;
    let p = m.params.packed;
    packed_static(p, m.dynamic.is_some()).map_err(|e| ("packed", e))?;
    compression(&m.params, m.dynamic.is_some()).map_err(|e| ("compression", e))?;
    let normal = m.normal.as_ref().map(|n| (n.width, n.height));
    packed_sizes(p, normal, (m.height.width, m.height.height)).map_err(|e| ("packed", e))?;
    if m.dynamic.is_some() {
        dynamic_inputs(m.normal.is_some(), m.params.height_convention)?;
        let a = m.params.addressing;
        if a != crate::material::Addressing::REPEAT && a != crate::material::Addressing::CLAMP {
            return Err((
                "addressing",
                "a dynamic height field repeats or clamps on both axes: `repeat` or `clamp`".into(),
            ));
        }
    }
    Ok(())
}

/// A [`Scene::validate`] error for `field`.
fn fault(field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Field {
        path: PathBuf::from(BUILT_IN_CODE),
        field: field.into(),
        message: message.into(),
    }
}

/// Every rule over a whole scene (see [`Scene::validate`]).
pub(crate) fn scene(s: &Scene) -> Result<(), SceneError> {
    camera(&s.camera)?;
    lights(&s.lights)?;
    radiance(s.ambient).map_err(|m| fault("ambient", m))?;
    exposure(s.exposure).map_err(|m| fault("exposure", m))?;
    if let Some(size) = s.shadows.size {
        shadow_size(size as i64).map_err(|m| fault("shadows.size", m))?;
    }
    shadow_cascades(s.shadows.cascades as i64).map_err(|m| fault("shadows.cascades", m))?;
    if let Some(d) = s.shadows.distance {
        shadow_distance(d).map_err(|m| fault("shadows.distance", m))?;
    }
    for (k, m) in s.materials.iter().enumerate() {
        material(m).map_err(|(key, msg)| fault(format!("materials[{k}].{key}"), msg))?;
    }
    if s.objects.is_empty() {
        return Err(fault("objects", "a scene needs at least one object"));
    }
    // Each distinct mesh (objects share them by `Arc`) is checked once.
    let mut boxes: std::collections::HashMap<*const Mesh, MeshBox> = Default::default();
    for (i, o) in s.objects.iter().enumerate() {
        let f = |(k, m): (&str, String)| fault(format!("objects[{i}].{k}"), m);
        let ptr = std::sync::Arc::as_ptr(&o.mesh);
        let bbox = match boxes.get(&ptr) {
            Some(b) => *b,
            None => {
                mesh(&o.mesh).map_err(|m| f(("mesh", m)))?;
                let b = mesh_box(&o.mesh);
                boxes.insert(ptr, b);
                b
            }
        };
        object(o, s.materials.len(), bbox).map_err(f)?;
    }
    Ok(())
}

/// The rules of [`scene`] for one object added to a scene of `materials`
/// materials (fields `object.…`).
pub(crate) fn lone_object(o: &Object, materials: usize) -> Result<(), SceneError> {
    let f = |(k, m): (&str, String)| fault(format!("object.{k}"), m);
    mesh(&o.mesh).map_err(|m| f(("mesh", m)))?;
    object(o, materials, mesh_box(&o.mesh)).map_err(f)
}

/// The rules of [`scene`] for one material added to a scene (fields
/// `material.…`).
pub(crate) fn lone_material(m: &Material) -> Result<(), SceneError> {
    material(m).map_err(|(k, msg)| fault(format!("material.{k}"), msg))
}

/// The rules of [`scene`] for a scene's lights replaced (fields
/// `lights[i].…`).
pub(crate) fn lights(lights: &[Light]) -> Result<(), SceneError> {
    light_count(lights.len()).map_err(|m| fault("lights", m))?;
    for (i, l) in lights.iter().enumerate() {
        light(l).map_err(|(k, m)| fault(format!("lights[{i}].{k}"), m))?;
    }
    Ok(())
}

/// Whether `exact` places every vertex of `m` (and of its levels) within
/// ±[`MAX_COORD`]; the first that it does not, (local, placed), if not.
/// The box's eight corners first: each coordinate is affine in the
/// position, so its extremes over the box are at corners, and corners in
/// range put every vertex in range; only otherwise is every vertex
/// checked (the corners are not vertices).
pub(crate) fn placed_in_range(
    exact: glam::DMat4,
    m: &Mesh,
    bbox: MeshBox,
) -> Result<(), ([f32; 3], [f64; 3])> {
    let ok = |p: glam::DVec3| p.is_finite() && p.abs().max_element() <= MAX_COORD as f64;
    if let Some((lo, hi)) = bbox {
        if box_corners(lo, hi)
            .map(|c| exact.transform_point3(c))
            .into_iter()
            .all(ok)
        {
            return Ok(());
        }
    }
    let levels = std::iter::once(m).chain(m.lods.iter().map(|l| &l.mesh));
    for v in levels.flat_map(|l| l.vertices.iter()) {
        let p = exact.transform_point3(glam::DVec3::from(v.position.map(f64::from)));
        if !ok(p) {
            return Err((v.position, p.to_array()));
        }
    }
    Ok(())
}

/// A camera's rules (its fields named `camera.*`).
pub(crate) fn camera(c: &Camera) -> Result<(), SceneError> {
    let f = |k: &str| format!("camera.{k}");
    for (k, v) in [("position", c.position), ("target", c.target), ("up", c.up)] {
        coord(v).map_err(|m| fault(f(k), m))?;
    }
    strict(fov(c.fov_y_deg)).map_err(|m| fault(f("fov_y_deg"), m))?;
    strict(near(c.near)).map_err(|m| fault(f("near"), m))?;
    strict(far(c.near, c.near, c.far)).map_err(|m| fault(f("far"), m))?;
    view(c.position, c.target, c.up).map_err(|(k, m)| fault(f(k), m))
}

/// A light's rules; the error names the [`Light`] field.
fn light(l: &Light) -> Result<(), (&'static str, String)> {
    strict(color(l.color)).map_err(|m| ("color", m))?;
    strict(intensity(l.intensity)).map_err(|m| ("intensity", m))?;
    if l.kind != LightKind::Point {
        nonzero(l.direction)
            .and_then(unit)
            .map_err(|m| ("direction", m))?;
    }
    if l.kind == LightKind::Directional {
        return Ok(());
    }
    coord(l.position).map_err(|m| ("position", m))?;
    strict(light_range(l.range)).map_err(|m| ("range", m))?;
    if l.kind == LightKind::Spot {
        strict(outer_angle(l.outer_deg)).map_err(|m| ("outer_deg", m))?;
        strict(inner_angle(l.inner_deg, l.outer_deg, l.outer_deg)).map_err(|m| ("inner_deg", m))?;
    }
    Ok(())
}

/// A direction of unit length (within 1e-3).
fn unit(v: Vec3) -> Rule<Vec3> {
    let l = v.as_dvec3().length();
    if (l - 1.0).abs() <= 1e-3 {
        Ok(v)
    } else {
        Err(format!("must be a unit vector, got length {l}"))
    }
}

/// An object's rules, given the scene's number of materials; the error
/// names the [`Object`] field.
/// An object's rules (its mesh checked already, `bbox` its [`MeshBox`]).
fn object(o: &Object, materials: usize, bbox: MeshBox) -> Result<(), (&'static str, String)> {
    if o.material >= materials {
        return Err((
            "material",
            format!(
                "material {} does not exist ({materials} materials)",
                o.material
            ),
        ));
    }
    tiling(o.uv_max).map_err(|m| ("uv_max", m))?;
    if let Some(skin) = &o.skin {
        let Some(w) = &o.mesh.skin_weights else {
            return Err(("skin", "the mesh has no joint weights".into()));
        };
        skin.check(&o.mesh, w).map_err(|m| ("skin", m))?;
        for (k, j) in skin.joints.iter().enumerate() {
            if !j.inverse_bind.is_finite() {
                return Err((
                    "skin",
                    format!(
                        "joint {k} (`{}`): its inverse bind matrix is not finite",
                        j.name
                    ),
                ));
            }
        }
    }
    // A zero determinant (a zero scale) is accepted: the object is flat
    // or invisible; nothing here inverts the transform.
    let t = o.transform;
    if !t.is_finite() {
        return Err(("transform", "must be finite".into()));
    }
    placed_in_range(t.as_dmat4(), &o.mesh, bbox).map_err(|(v, p)| {
        (
            "transform",
            format!("places the vertex {v:?} at {p:?}, outside ±{MAX_COORD:e}"),
        )
    })
}

/// A mesh's rules: finite vertices, a non-empty triangle list, indices in
/// range; the same for each of its levels, whose error must be finite and
/// not negative.
fn mesh(m: &Mesh) -> Rule<()> {
    one_mesh(m)?;
    for (k, l) in m.lods.iter().enumerate() {
        one_mesh(&l.mesh).map_err(|e| format!("lods[{k}]: {e}"))?;
        if !(l.error.is_finite() && l.error >= 0.0) {
            return Err(format!(
                "lods[{k}].error {} must be finite and ≥ 0",
                l.error
            ));
        }
        if !l.mesh.lods.is_empty() {
            return Err(format!("lods[{k}] has levels of its own"));
        }
    }
    Ok(())
}

/// [`mesh`]'s rules for one level.
fn one_mesh(m: &Mesh) -> Rule<()> {
    let n = m.vertices.len();
    if let Some(k) = m.vertices.iter().position(|v| {
        let all = v
            .position
            .iter()
            .chain(&v.normal)
            .chain(&v.tangent)
            .chain(&v.uv);
        !all.into_iter().all(|x| x.is_finite())
    }) {
        return Err(format!("vertex {k} is not finite"));
    }
    if m.indices.is_empty() || !m.indices.len().is_multiple_of(3) {
        return Err(format!(
            "{} indices: a triangle list needs a non-zero multiple of 3",
            m.indices.len()
        ));
    }
    if let Some((k, &x)) = m.indices.iter().enumerate().find(|(_, &x)| x as usize >= n) {
        return Err(format!(
            "index {x} (element {k}) out of range for {n} vertices"
        ));
    }
    Ok(())
}

impl Scene {
    /// Checks the scene against the rules a loaded scene satisfies (the
    /// same rules, [`crate::limits`], as the scene-file and glTF loaders
    /// apply), for a scene built or changed in code: the camera (position,
    /// target and `up` within ±`MAX_COORD`, a defined view, field of view,
    /// near, far and their ratio); at most `MAX_LIGHTS` lights, each with
    /// its colour, intensity, unit direction (directional, spot), position
    /// and range (point, spot) and cone angles (spot) in range; ambient,
    /// exposure and shadow settings; every material's parameters (and
    /// `packed` and `dynamic` with its images); at least one object, each
    /// with a material index in range, a mesh of finite vertices and
    /// in-range triangle indices, `uv_max` within `TILING`, and a finite
    /// transform placing every vertex within ±`MAX_COORD` (a singular one,
    /// from a zero scale, is accepted: the object is flat or invisible).
    /// Keyframe tracks are not checked here: [`Track`]'s constructors
    /// check their keys.
    ///
    /// A value the loaders would bring to cobble's limits with a note (an
    /// intensity above 1000, a spot cone above 89°, a near plane below
    /// 1e-4, ...) is an error here: a scene built in code is used as it
    /// is, so it must already be within them.
    ///
    /// The first fault is a [`SceneError::Field`] whose `path` is
    /// [`BUILT_IN_CODE`] and whose `field` names the `Scene` field at
    /// fault by its Rust path: `objects[2].transform`,
    /// `lights[0].intensity`, `materials[1].depth_scale`,
    /// `camera.fov_y_deg`. Every scene [`load_scene`](crate::load_scene)
    /// returns passes.
    pub fn validate(&self) -> Result<(), SceneError> {
        scene(self)
    }

    /// The rules of [`Scene::validate`] for one object added to a prepared
    /// scene of `materials` materials; the field is `object.…`.
    pub fn validate_object(o: &Object, materials: usize) -> Result<(), SceneError> {
        lone_object(o, materials)
    }

    /// The rules of [`Scene::validate`] for one material added to a
    /// prepared scene; the field is `material.…`.
    pub fn validate_material(m: &Material) -> Result<(), SceneError> {
        lone_material(m)
    }

    /// The rules of [`Scene::validate`] for a prepared scene's lights
    /// replaced; the field is `lights[i].…`.
    pub fn validate_lights(lights: &[Light]) -> Result<(), SceneError> {
        self::lights(lights)
    }
}

impl Camera {
    /// [`Camera::framing`] of `bounds` where that camera obeys the rules
    /// of every scene's camera; otherwise why not (a box so large that
    /// the camera framing it would stand beyond ±1e6, for one), naming
    /// the box.
    pub(crate) fn framing_checked(bounds: (glam::DVec3, glam::DVec3)) -> Result<Camera, String> {
        let c = Camera::framing(bounds);
        match camera(&c) {
            Ok(()) => Ok(c),
            Err(crate::SceneError::Field { field, message, .. }) => Err(format!(
                "the camera framing the objects' box {:?} .. {:?} would break `{field}`: {message}",
                bounds.0.as_vec3().to_array(),
                bounds.1.as_vec3().to_array()
            )),
            Err(e) => Err(e.to_string()),
        }
    }
}

impl MaterialParams {
    /// Checks ranges ([`crate::limits`]: the same rules for every scene
    /// format and for [`Scene::validate`](crate::Scene::validate)); the
    /// error names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        material_params(self)
    }
}
