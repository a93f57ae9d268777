//! The accepted ranges of scene-file values, chosen so that everything the
//! loader accepts renders without overflow, infinities or a silently empty
//! frame in the renderer's `f32` arithmetic. One module applies them,
//! `validate`, for every way a scene comes in (scene file, OBJ/MTL, glTF,
//! [`Scene::validate`](crate::Scene::validate)); the loaders name the
//! field (or file and line) of a value outside them, and either refuse it
//! or, for the light and camera values glTF files also give, use the
//! nearest value inside with a note (docs/inputs.md, "One rule per
//! field").
//!
//! Invariant: every range here is finite and non-empty, and the products
//! the renderer forms from in-range values (positions × scale, UV ×
//! tiling, far / near) stay far inside `f32`.

/// Largest |component| of a position, target, `up`, light direction,
/// translation or rotation (degrees), light position or spot target, of an OBJ vertex position or
/// texture coordinate (after tiling), and of any mesh vertex after its
/// object's transform.
pub const MAX_COORD: f32 = 1e6;

/// Smallest camera `near` distance cobble uses (a smaller positive one
/// is raised to it, with a note).
pub const MIN_NEAR: f32 = 1e-4;
/// Largest camera `far` distance cobble uses (a larger one is lowered to
/// it, with a note); a `near` distance must be below it.
pub const MAX_FAR: f32 = 1e7;
/// Largest `far / near` (depth-buffer precision; a larger far distance is
/// lowered, with a note).
pub const MAX_DEPTH_RATIO: f32 = 1e7;

/// Vertical field of view cobble uses, degrees (inclusive); one in
/// (0°, 180°) outside it is brought to the nearer end, with a note.
pub const FOV_DEG: [f32; 2] = [1.0, 179.0];

/// UV tiling of an object (inclusive).
pub const TILING: [f32; 2] = [1e-3, 1e4];

/// Largest light colour component and light intensity cobble uses
/// (larger ones are lowered to it, with a note), and largest ambient
/// level (all of them at least 0).
pub const MAX_RADIANCE: f32 = 1e3;

/// |scale| per axis: factors above `SCALE[1]` are refused; factors below
/// `SCALE[0]` (0 included) are used as given, with a note (the object is
/// flat on that axis, invisible at 0).
pub const SCALE: [f32; 2] = [1e-6, 1e6];

/// Most lights of a scene (scene file or glTF).
pub const MAX_LIGHTS: usize = 16;

/// Largest spot-light cone half-angle (`outer_angle`) cobble draws,
/// degrees; a larger one up to [`SPOT_DOMAIN_DEG`] is lowered to it.
pub const MAX_SPOT_DEG: f32 = 89.0;

/// Largest spot-light cone half-angle a scene may give, degrees (a
/// hemisphere; glTF's `outerConeAngle` is at most π/2).
pub const SPOT_DOMAIN_DEG: f32 = 90.0;

/// Largest scene `exposure` (it must be greater than 0).
pub const MAX_EXPOSURE: f32 = 64.0;

/// Shadow-map `size` per side (inclusive; a power of two).
pub const SHADOW_MAP_SIZE: [u32; 2] = [256, 8192];

/// Cascades of a directional light's shadow map (inclusive).
pub const SHADOW_CASCADES: [u32; 2] = [2, 4];

/// Largest plane `size` (it must be greater than 0).
pub const MAX_SIZE: f32 = 1e6;

/// Largest glTF or GLB file, and most bytes of all the buffers and images
/// one glTF file refers to together (1 GiB).
pub const MAX_GLTF_BYTES: u64 = 1 << 30;

/// Most vertices of one glTF primitive, and of all the objects one glTF
/// file gives (a mesh instanced by several nodes counts each time).
pub const MAX_VERTICES: usize = 1 << 22;

/// Most triangle indices (three per triangle) likewise; also the most
/// elements any one glTF accessor may have.
pub const MAX_INDICES: usize = 3 << 22;

/// Deepest glTF node hierarchy (nodes from a root to a leaf).
pub const MAX_NODE_DEPTH: usize = 256;

/// A material's `depth_scale`, UV units (inclusive).
pub const DEPTH_SCALE: [f32; 2] = [0.0, 1.0];

/// Largest |`lod_threshold`| and `lod_band`, in mip levels.
pub const MAX_LOD: f32 = 32.0;

/// Largest `specular` factor (it must be at least 0).
pub const MAX_SPECULAR: f32 = 1e3;

/// Largest `specular_power` exponent.
pub const MAX_SPECULAR_POWER: f32 = 1e4;

/// A material's `specular_power` (inclusive).
pub const SPECULAR_POWER: [f32; 2] = [1.0, MAX_SPECULAR_POWER];

/// Largest `shadow_softening`, radians (it must be greater than 0).
pub const SHADOW_SOFTENING: f32 = 1.0;

/// Most ray-cast samples of a material (`n_max`; `n_min` at least 1).
pub const MAX_SAMPLES: u32 = 256;

/// Largest side of an image accepted, in pixels (PNG, JPEG and EXR; also
/// texture containers' mip 0).
pub const IMAGE_MAX_SIDE: u32 = 16384;

/// The EV100 values a scene may give (deep night to beyond sunlit snow).
pub const EV100: [f32; 2] = [-10.0, 24.0];

/// Largest photometric intensity read as given (lux or candela); above it
/// the value is lowered to it with a note.
pub const MAX_PHOTOMETRIC: f32 = 1e9;
