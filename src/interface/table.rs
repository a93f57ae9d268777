// The host↔shader interface, defined once.
//
// This file is `include!`d by `build.rs` (which generates from it the GLSL
// header every shader includes, `interface_<pipeline>.glsl`, the Rust
// block structs and the Markdown tables of docs/architecture.md) and by
// `src/interface/mod.rs` (which builds descriptor layouts, descriptor
// writes, specialization data and push ranges from it). It is plain data
// with no imports, so both can read it.
//
// What lives here and nowhere else:
// - every descriptor binding of every pipeline (set 0: number, kind,
//   stages, GLSL declaration); `glsl/` holds no binding number and Rust
//   code names bindings through the `binding` constants below;
// - every specialization constant (id, type, default, range); `glsl/`
//   holds no `constant_id`;
// - every uniform and push-constant block (members in order with their
//   GLSL types): the GLSL declaration and the `#[repr(C)]` Rust struct
//   are both generated, and every compiled module's blocks are reflected
//   and checked against the Rust structs' offsets (`src/interface/mod.rs`);
// - the shared limits (`MAX_LIGHTS`, tiles, workgroup size, …), as GLSL
//   `#define`s and Rust constants;
// - the AOV outputs of the material stage: which channel is which
//   component of which attachment (checked against `cobble_scene::aov`).
//
// Layout rules: blocks are std140 (uniform) or std430 (push constants);
// every `vec2`/`float` group is ordered so that std140 and `#[repr(C)]`
// agree (explicit padding members where they would not); the reflection
// test fails otherwise.

/// What a descriptor binding holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A combined image sampler (`sampler2D`, `sampler2DShadow`).
    Sampled,
    /// A storage image (`image2D` with a format qualifier).
    Storage,
    /// A uniform buffer holding one [`Block`].
    Uniform,
    /// A read-only storage buffer holding a runtime array (std430) of a
    /// [`Block`]'s struct or of a plain type (`uint`, `float`, `mat4`).
    StorageBuffer,
    /// A write-only storage buffer holding a runtime array (std430) of a
    /// plain type (`float`).
    OutputBuffer,
}

/// Shader stages, as Vulkan's `VkShaderStageFlagBits`.
pub mod stage {
    /// `VK_SHADER_STAGE_VERTEX_BIT`.
    pub const VERTEX: u32 = 0x1;
    /// `VK_SHADER_STAGE_FRAGMENT_BIT`.
    pub const FRAGMENT: u32 = 0x10;
    /// `VK_SHADER_STAGE_COMPUTE_BIT`.
    pub const COMPUTE: u32 = 0x20;
}

/// One member of a block or struct.
#[derive(Clone, Copy, Debug)]
pub struct Member {
    /// GLSL and Rust field name.
    pub name: &'static str,
    /// GLSL type: `float`, `int`, `vec2`, `vec4`, `mat4` or the name of a
    /// [`STRUCTS`] entry.
    pub ty: &'static str,
    /// Array length: empty for none, else a number or a [`LIMITS`] name.
    pub len: &'static str,
    /// What it holds (the Rust field's doc, the GLSL comment).
    pub doc: &'static str,
}

/// A uniform or push-constant block, or a struct used inside one.
#[derive(Clone, Copy, Debug)]
pub struct Block {
    /// GLSL block (or struct) name.
    pub glsl: &'static str,
    /// Rust struct name (generated with exactly these members).
    pub rust: &'static str,
    /// GLSL instance name (`u`, `pc`, …); empty for a struct.
    pub instance: &'static str,
    /// Members in order.
    pub members: &'static [Member],
    /// What the block is.
    pub doc: &'static str,
}

/// One set-0 descriptor binding of a pipeline.
#[derive(Clone, Copy, Debug)]
pub struct BindingDef {
    /// The binding number (one of the [`binding`] constants).
    pub binding: u32,
    /// GLSL identifier (a sampler or image), or the block's GLSL name for
    /// a uniform buffer.
    pub name: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Stages that read it ([`stage`] bits).
    pub stages: u32,
    /// GLSL type (`sampler2D`, `writeonly image2D`, …); for a uniform
    /// buffer the block (`Block::glsl`) it holds.
    pub ty: &'static str,
    /// Storage-image format qualifier (`r32f`, `rgba8`); empty otherwise.
    pub format: &'static str,
    /// What it is.
    pub doc: &'static str,
}

/// One pipeline's interface.
#[derive(Clone, Copy, Debug)]
pub struct PipelineDef {
    /// Name of the pipeline (and of its header, `interface_<name>.glsl`).
    pub name: &'static str,
    /// The `glsl/` stage files compiled for it.
    pub stages: &'static [&'static str],
    /// Its set-0 bindings.
    pub bindings: &'static [BindingDef],
    /// Its push-constant block (`Block::glsl`), empty for none.
    pub push: &'static str,
    /// Whether it declares the material's specialization constants.
    pub specialized: bool,
}

/// Type of a specialization constant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecType {
    /// `bool` (0 or 1).
    Bool,
    /// `int`.
    Int,
}

/// One specialization constant of the material pipelines.
#[derive(Clone, Copy, Debug)]
pub struct SpecDef {
    /// `constant_id` (one of the [`spec`] constants).
    pub id: u32,
    /// GLSL name.
    pub name: &'static str,
    /// Its type.
    pub ty: SpecType,
    /// Value the SPIR-V carries when not specialised.
    pub default: i32,
    /// Smallest value the host may give.
    pub min: i32,
    /// Largest value the host may give (the shader's loop bound where the
    /// constant counts iterations: `<NAME>_RANGE_MAX`).
    pub max: i32,
    /// What it selects.
    pub doc: &'static str,
}

/// A shared limit: a GLSL `#define` and a Rust constant.
#[derive(Clone, Copy, Debug)]
pub struct Limit {
    /// Name in GLSL and Rust.
    pub name: &'static str,
    /// Its value.
    pub value: usize,
    /// What it bounds.
    pub doc: &'static str,
}

/// One colour output of the material fragment stage.
#[derive(Clone, Copy, Debug)]
pub struct OutputDef {
    /// `layout(location)` and colour attachment index.
    pub location: u32,
    /// GLSL identifier.
    pub name: &'static str,
    /// AOV channels in components x, y, z, w (empty: not an AOV output).
    pub channels: &'static [&'static str],
}

// ---------------------------------------------------------------------------
// Limits.

/// Lights a scene may have (`cobble_scene::MAX_LIGHTS` equals it).
pub const MAX_LIGHTS: usize = 16;
/// Shadow-map tiles of the atlas.
pub const MAX_TILES: usize = 16;
/// Waves of a dynamic height field (`cobble_scene::dynamic::MAX_WAVES`).
pub const MAX_WAVES: usize = 16;
/// Ripples of a dynamic height field (`cobble_scene::dynamic::MAX_RIPPLES`).
pub const MAX_RIPPLES: usize = 16;
/// Presses one frame of a dynamic height field applies
/// (`cobble_scene::dynamic::MAX_PRESSES`).
pub const MAX_PRESSES: usize = 512;
/// Side of a compute workgroup (every compute stage is 2D, this square).
pub const WORKGROUP_SIZE: usize = 8;
/// Vertices one workgroup of `skin.comp` poses (a 1D stage).
pub const SKIN_GROUP: usize = 64;
/// Floats of one vertex (`cobble_scene::Vertex`: position, normal,
/// tangent with its sign, uv).
pub const VERTEX_FLOATS: usize = 12;
/// Colour attachments holding the AOVs (1 onwards).
pub const AOV_TARGETS: usize = 4;

/// Every limit, for the generators.
pub const LIMITS: &[Limit] = &[
    Limit { name: "MAX_LIGHTS", value: MAX_LIGHTS, doc: "lights a scene may have" },
    Limit { name: "MAX_TILES", value: MAX_TILES, doc: "shadow-map tiles of the atlas" },
    Limit { name: "MAX_WAVES", value: MAX_WAVES, doc: "waves of a dynamic height field" },
    Limit { name: "MAX_RIPPLES", value: MAX_RIPPLES, doc: "ripples of a dynamic height field" },
    Limit { name: "MAX_PRESSES", value: MAX_PRESSES, doc: "presses one dynamic update applies" },
    Limit { name: "WORKGROUP_SIZE", value: WORKGROUP_SIZE, doc: "side of a compute workgroup" },
    Limit { name: "SKIN_GROUP", value: SKIN_GROUP, doc: "vertices one workgroup of skin.comp poses" },
    Limit { name: "VERTEX_FLOATS", value: VERTEX_FLOATS, doc: "floats of one vertex: position, normal, tangent (xyz, sign), uv" },
    Limit { name: "AOV_TARGETS", value: AOV_TARGETS, doc: "colour attachments holding the AOVs" },
];

// ---------------------------------------------------------------------------
// Binding numbers (set 0), per pipeline.

/// Binding numbers of every pipeline.
pub mod binding {
    /// The material pipelines (`material.vert`, `material.frag`).
    pub mod material {
        /// Every object's `Uniforms` (one array element per object of the
        /// scene, in the prepared scene's order).
        pub const OBJECTS: u32 = 0;
        /// Height map (or the packed normal+height texture).
        pub const HEIGHT: u32 = 1;
        /// Normal map.
        pub const NORMAL: u32 = 2;
        /// Albedo map.
        pub const ALBEDO: u32 = 3;
        /// Max-height pyramid (the exact tier).
        pub const MAXMIP: u32 = 4;
        /// The frame's lights block `Lights`.
        pub const LIGHTS: u32 = 5;
        /// The shadow-map atlas (comparison sampler).
        pub const SHADOW_ATLAS: u32 = 6;
        /// The object drawn by each instance: `instances[gl_InstanceIndex]`
        /// indexes `OBJECTS`.
        pub const INSTANCES: u32 = 7;
        /// Surface map of the metallic-roughness BRDF (occlusion,
        /// roughness, metalness).
        pub const SURFACE: u32 = 8;
        /// Emission map (sRGB).
        pub const EMISSIVE: u32 = 9;
    }
    /// `normals.comp`: normals derived from height.
    pub mod normals {
        /// Height map read.
        pub const HEIGHT: u32 = 0;
        /// Normal map level 0 written.
        pub const NORMAL_OUT: u32 = 1;
    }
    /// `maxmip.comp`: one level of the max-height pyramid.
    pub mod maxmip {
        /// The height map (level 0) or the level below.
        pub const SOURCE: u32 = 0;
        /// The level written.
        pub const DESTINATION: u32 = 1;
    }
    /// `pack.comp`: the packed normal+height texture.
    pub mod pack {
        /// Height map read.
        pub const HEIGHT: u32 = 0;
        /// Normal map read.
        pub const NORMAL: u32 = 1;
        /// Packed level 0 written.
        pub const PACKED_OUT: u32 = 2;
    }
    /// `dynamic.comp`: one frame of a dynamic height field.
    pub mod skin {
        /// The mesh's vertices at rest.
        pub const SOURCE: u32 = 0;
        /// Joint indices and weights per vertex.
        pub const INFLUENCES: u32 = 1;
        /// The frame's joint matrices.
        pub const JOINTS: u32 = 2;
        /// The posed vertices.
        pub const SKINNED_OUT: u32 = 3;
        /// The mesh's morph targets.
        pub const TARGETS: u32 = 4;
    }
    pub mod dynamic {
        /// The rest height field.
        pub const REST: u32 = 0;
        /// The stamp's footprint weights.
        pub const FOOTPRINT: u32 = 1;
        /// The stamp state (read and written).
        pub const STATE: u32 = 2;
        /// Height level 0 written.
        pub const HEIGHT_OUT: u32 = 3;
        /// Waves, ripples and presses (`Sources`).
        pub const SOURCES: u32 = 4;
    }
}

const VF: u32 = stage::VERTEX | stage::FRAGMENT;
const F: u32 = stage::FRAGMENT;
const C: u32 = stage::COMPUTE;

/// A sampled-image binding.
const fn sampled(binding: u32, name: &'static str, stages: u32, doc: &'static str) -> BindingDef {
    BindingDef { binding, name, kind: Kind::Sampled, stages, ty: "sampler2D", format: "", doc }
}

/// A storage-image binding.
const fn storage(
    binding: u32,
    name: &'static str,
    ty: &'static str,
    format: &'static str,
    doc: &'static str,
) -> BindingDef {
    BindingDef { binding, name, kind: Kind::Storage, stages: C, ty, format, doc }
}

/// A uniform-buffer binding holding `block`.
const fn uniform(binding: u32, block: &'static str, stages: u32, doc: &'static str) -> BindingDef {
    BindingDef { binding, name: block, kind: Kind::Uniform, stages, ty: block, format: "", doc }
}

/// A read-only storage-buffer binding: an array of `element` (a block's
/// GLSL name, or `uint`) named `name`.
const fn buffer(
    binding: u32,
    name: &'static str,
    element: &'static str,
    stages: u32,
    doc: &'static str,
) -> BindingDef {
    BindingDef { binding, name, kind: Kind::StorageBuffer, stages, ty: element, format: "", doc }
}

/// Every pipeline's interface.
const fn output(binding: u32, name: &'static str, element: &'static str, doc: &'static str) -> BindingDef {
    BindingDef { binding, name, kind: Kind::OutputBuffer, stages: C, ty: element, format: "", doc }
}

pub const PIPELINES: &[PipelineDef] = &[
    PipelineDef {
        name: "material",
        stages: &["material.vert", "material.frag"],
        bindings: &[
            buffer(binding::material::OBJECTS, "objects", "Uniforms", VF, "every object's uniforms"),
            sampled(binding::material::HEIGHT, "height_tex", F, "height (packed: normal+height)"),
            sampled(binding::material::NORMAL, "normal_tex", F, "normal map"),
            sampled(binding::material::ALBEDO, "albedo_tex", F, "albedo (sRGB)"),
            sampled(binding::material::MAXMIP, "maxmip_tex", F, "max-height pyramid (texelFetch)"),
            uniform(binding::material::LIGHTS, "Lights", F, "the frame's lights and shadow tiles"),
            BindingDef {
                binding: binding::material::SHADOW_ATLAS,
                name: "shadow_atlas",
                kind: Kind::Sampled,
                stages: F,
                ty: "sampler2DShadow",
                format: "",
                doc: "shadow-map atlas (comparison sampler)",
            },
            buffer(binding::material::INSTANCES, "instances", "uint", stage::VERTEX, "the object of each instance"),
            sampled(binding::material::SURFACE, "surface_tex", F, "surface map: occlusion, roughness, metalness (UNORM)"),
            sampled(binding::material::EMISSIVE, "emissive_tex", F, "emission map (sRGB), times the emissive factor"),
        ],
        push: "Pass",
        specialized: true,
    },
    PipelineDef {
        name: "normals",
        stages: &["normals.comp"],
        bindings: &[
            sampled(binding::normals::HEIGHT, "height_tex", C, "height map"),
            storage(binding::normals::NORMAL_OUT, "normal_out", "writeonly image2D", "rgba8", "normal level 0"),
        ],
        push: "NormalsPush",
        specialized: false,
    },
    PipelineDef {
        name: "maxmip",
        stages: &["maxmip.comp"],
        bindings: &[
            sampled(binding::maxmip::SOURCE, "src_tex", C, "height map or the level below"),
            storage(binding::maxmip::DESTINATION, "dst", "writeonly image2D", "r32f", "the level written"),
        ],
        push: "MaxMipPush",
        specialized: false,
    },
    PipelineDef {
        name: "pack",
        stages: &["pack.comp"],
        bindings: &[
            sampled(binding::pack::HEIGHT, "height_tex", C, "height map"),
            sampled(binding::pack::NORMAL, "normal_tex", C, "normal map"),
            storage(binding::pack::PACKED_OUT, "packed_out", "writeonly image2D", "rgba8", "packed level 0"),
        ],
        push: "",
        specialized: false,
    },
    PipelineDef {
        name: "skin",
        stages: &["skin.comp"],
        bindings: &[
            buffer(binding::skin::SOURCE, "source", "float", C, "the mesh's vertices at rest (VERTEX_FLOATS floats each)"),
            buffer(binding::skin::INFLUENCES, "influences", "float", C, "per vertex: four joint indices, then four weights"),
            buffer(binding::skin::JOINTS, "joints", "mat4", C, "the frame's joint matrices (world at the time × inverse bind)"),
            output(binding::skin::SKINNED_OUT, "skinned", "float", "the posed vertices, world space (VERTEX_FLOATS floats each)"),
            buffer(binding::skin::TARGETS, "targets", "float", C, "per morph target, per vertex: position, normal, tangent displacements (9 floats)"),
        ],
        push: "SkinPush",
        specialized: false,
    },
    PipelineDef {
        name: "dynamic",
        stages: &["dynamic.comp"],
        bindings: &[
            sampled(binding::dynamic::REST, "rest_tex", C, "rest height field"),
            sampled(binding::dynamic::FOOTPRINT, "footprint_tex", C, "stamp footprint weights"),
            storage(binding::dynamic::STATE, "state_img", "image2D", "r32f", "stamp state (read, written)"),
            storage(binding::dynamic::HEIGHT_OUT, "height_out", "writeonly image2D", "r32f", "height level 0"),
            uniform(binding::dynamic::SOURCES, "Sources", C, "waves, ripples and presses"),
        ],
        push: "DynamicPush",
        specialized: false,
    },
];

// ---------------------------------------------------------------------------
// Blocks.

/// A member without an array.
const fn m(name: &'static str, ty: &'static str, doc: &'static str) -> Member {
    Member { name, ty, len: "", doc }
}

/// An array member of `len` elements.
const fn a(name: &'static str, ty: &'static str, len: &'static str, doc: &'static str) -> Member {
    Member { name, ty, len, doc }
}

/// Structs used inside blocks (declared before the blocks).
pub const STRUCTS: &[Block] = &[Block {
    glsl: "LightData",
    rust: "LightData",
    instance: "",
    members: &[
        m("position", "vec4", "xyz: world position (point, spot)."),
        m("direction", "vec4", "xyz: toward the light (directional) or the cone's axis (spot, from the light into the scene); w: range."),
        m("radiance", "vec4", "rgb: colour × intensity (linear); w: the light's first shadow-map tile."),
        m("cone", "vec4", "x: cos(outer), y: 1 / (cos(inner) − cos(outer)), z: tiles."),
    ],
    doc: "One light of the block `Lights`.",
}];

/// Every uniform and push-constant block.
pub const BLOCKS: &[Block] = &[
    Block {
        glsl: "Pass",
        rust: "PassConstants",
        instance: "pc",
        members: &[
            m("view_proj", "mat4", "World to clip of the pass (Vulkan clip space: y down, depth 0..1)."),
            m("eye", "vec4", "The eye position with w = 1, or for an orthographic view the unit direction toward it with w = 0."),
        ],
        doc: "Push constants of the material pipelines: what one pass draws from (the camera for the colour pass, a light's shadow-map view for the caster pass).",
    },
    Block {
        glsl: "Uniforms",
        rust: "MaterialUniforms",
        instance: "u",
        members: &[
            m("model", "mat4", "Object to world, column-major."),
            m("normal_matrix", "mat4", "Inverse-transpose of `model` (upper 3×3 used)."),
            m("ambient", "float", "Ambient level added to the lights' term."),
            m("depth_scale", "float", "Depth of d = 1 in UV units."),
            m("n_min", "float", "Fewest ray-cast samples."),
            m("n_max", "float", "Most ray-cast samples (grazing views)."),
            m("lod_threshold", "float", "Mip level where the fade to bump mapping starts."),
            m("lod_band", "float", "Width of the fade in mip levels."),
            m("shadow_softening", "float", "Angular radius of the lights (radians)."),
            m("alpha_cutoff", "float", "Albedo alpha below which a pixel is discarded (`ALPHA_MASK`)."),
            m("tex_size", "vec2", "Height map size in texels."),
            m("uv_min", "vec2", "UV domain the ray may not leave when the material discards."),
            m("uv_max", "vec2", "Upper corner of that UV domain."),
            m("specular", "float", "Specular factor (Blinn-Phong)."),
            m("specular_power", "float", "Specular exponent."),
            m("det_sign", "float", "Sign of the model matrix's determinant (mirroring flips handedness)."),
            m("object_id", "float", "Object index + 1 (written to the `object` AOV)."),
            m("metallic", "float", "Metalness (the metallic-roughness BRDF)."),
            m("roughness", "float", "Perceptual roughness (the metallic-roughness BRDF; alpha = roughness squared)."),
            m("emissive", "vec4", "rgb: emitted radiance (linear), added before exposure; w: the surface map's occlusion strength."),
            m("albedo_uv", "vec4", "The albedo's own mapping of the texture coordinates, linear part (a, b, c, d): uv' = [a b; c d] uv + offset."),
            m("surface_uv", "vec4", "The surface map's own mapping, linear part."),
            m("emissive_uv", "vec4", "The emission map's own mapping, linear part."),
            m("uv_offsets", "vec4", "xy: the albedo's mapping offset; zw: the surface map's."),
            m("emissive_uv_offset", "vec4", "xy: the emission map's mapping offset (maps with mappings of their own are read through them with `UV_MAPS`)."),
            m("normal_uv", "vec4", "The normal map's own mapping, linear part L."),
            m("normal_uv_offset", "vec4", "xy: the normal map's mapping offset."),
            m("normal_frame", "vec4", "The normal map's texture axes in the height map's tangent frame: xy the unit first column of L⁻¹, zw the unit second (a tangent-space normal (x, y, z) becomes (x·xy + y·zw, z))."),
        ],
        doc: "One object's block of the material pipelines: an element of the `objects` storage buffer (std430), copied into the global `u` by each stage's `main`.",
    },
    Block {
        glsl: "Lights",
        rust: "LightUniforms",
        instance: "lights",
        members: &[
            a("light", "LightData", "MAX_LIGHTS", "The lights, in scene order; the first `LIGHT_COUNT` are used."),
            a("tile_matrix", "mat4", "MAX_TILES", "World to (atlas u, atlas v, depth, w) of each shadow-map tile."),
            a("tile_rect", "vec4", "MAX_TILES", "Atlas UV rectangle of each tile: min.xy, max.xy."),
            a("tile_texel", "vec4", "MAX_TILES", "x: world size of a texel (orthographic) or of a texel per unit of distance (perspective); y: 1 for perspective."),
            m("cascade_far", "vec4", "View depth where each cascade of a directional light ends."),
            m("camera", "vec4", "xyz: camera position; w: exposure."),
            m("forward", "vec4", "xyz: camera forward (unit); w: atlas texel in UV."),
            m("bias", "vec4", "x: normal offset, y: offset toward the light, w: its slope factor (tile texels); z: PCF tap spacing (atlas texels)."),
        ],
        doc: "The frame's lights and shadow-map tiles (std140: every member is 16-byte aligned).",
    },
    Block {
        glsl: "NormalsPush",
        rust: "NormalsPush",
        instance: "pc",
        members: &[
            m("depth_scale", "float", "UV units per unit of depth."),
            m("height_is_depth", "int", "1: the texel stores depth (black = top)."),
            m("wrap", "int", "Addressing per axis: u + 4 v, each 0 clamp, 1 repeat, 2 mirror."),
            m("pad", "int", "Padding to 16 bytes."),
        ],
        doc: "Push constants of `normals.comp`.",
    },
    Block {
        glsl: "MaxMipPush",
        rust: "MaxMipPush",
        instance: "pc",
        members: &[
            m("from_height", "int", "1: level 0 from the height map; 0: reduce the level below."),
            m("height_is_depth", "int", "1: the texel stores depth (black = top)."),
            m("wrap", "int", "Addressing per axis: u + 4 v, each 0 clamp, 1 repeat, 2 mirror."),
            m("channel", "int", "Level 0: the channel holding the height (0 r, 3 a: packed)."),
        ],
        doc: "Push constants of `maxmip.comp`.",
    },
    Block {
        glsl: "SkinPush",
        rust: "SkinPush",
        instance: "pc",
        members: &[
            m("vertex_count", "int", "Vertices posed."),
            m("joint_base", "int", "The object's first matrix in `joints`."),
            m("joint_count", "int", "The skin's joints (an index beyond is not read)."),
            m("target_count", "int", "The mesh's morph targets (0: not morphed)."),
            m("weight_base", "int", "The matrix of `joints` whose 16 floats hold the first 16 morph weights (column-major), the next one the next 16, and so on."),
            m("pad0", "int", "Padding to 16 bytes."),
            m("pad1", "int", "Padding to 16 bytes."),
            m("pad2", "int", "Padding to 16 bytes."),
        ],
        doc: "Push constants of `skin.comp`.",
    },
    Block {
        glsl: "DynamicPush",
        rust: "DynamicPush",
        instance: "pc",
        members: &[
            m("time", "float", "The frame's time (seconds)."),
            m("base", "float", "Rest height without a rest image."),
            m("pressure", "float", "Depth a press moves toward."),
            m("flags", "int", "1: rest image, 2: stamp, 4: rest wraps."),
            m("stamp_size", "vec2", "Footprint size in UV."),
            m("n_waves", "int", "Waves used."),
            m("n_ripples", "int", "Ripples used."),
            m("press_begin", "int", "First press this frame applies."),
            m("press_end", "int", "One past the last press this frame applies."),
        ],
        doc: "Push constants of `dynamic.comp`.",
    },
    Block {
        glsl: "Sources",
        rust: "Sources",
        instance: "src",
        members: &[
            a("wave_a", "vec4", "MAX_WAVES", "Per wave: unit direction.xy, wavelength, amplitude."),
            a("wave_b", "vec4", "MAX_WAVES", "Per wave: speed, phase."),
            a("ripple_a", "vec4", "MAX_RIPPLES", "Per ripple: centre.xy, start time, amplitude."),
            a("ripple_b", "vec4", "MAX_RIPPLES", "Per ripple: wavelength, speed, decay."),
            a("press", "vec4", "MAX_PRESSES", "Per press: centre.xy."),
        ],
        doc: "Waves, ripples and press centres of a dynamic height field (std140).",
    },
];

// ---------------------------------------------------------------------------
// Specialization constants of the material pipelines.

/// Specialization constant ids.
pub mod spec {
    /// Soft self-shadows along the light ray.
    pub const SHADOWS: u32 = 0;
    /// The material has an albedo map.
    pub const HAS_ALBEDO: u32 = 1;
    /// DirectX normal map (green down).
    pub const NORMAL_DX: u32 = 2;
    /// The height map stores depth.
    pub const HEIGHT_IS_DEPTH: u32 = 3;
    /// Discard rays leaving the UV domain.
    pub const DISCARD_OUTSIDE: u32 = 4;
    /// Refinement steps of the method.
    pub const REFINE_STEPS: u32 = 5;
    /// Most soft-shadow taps.
    pub const SHADOW_TAPS_MAX: u32 = 6;
    /// The debug view.
    pub const DEBUG_VIEW: u32 = 7;
    /// Repeat addressing.
    pub const ADDRESSING: u32 = 8;
    /// Lights shaded.
    pub const LIGHT_COUNT: u32 = 9;
    /// Point lights (bit i).
    pub const POINT_MASK: u32 = 10;
    /// Spot lights (bit i).
    pub const SPOT_MASK: u32 = 11;
    /// Shadow-casting lights (bit i).
    pub const SHADOW_MASK: u32 = 12;
    /// Lights with a shadow map (bit i).
    pub const MAP_MASK: u32 = 13;
    /// Linear output to a float target (no tone map).
    pub const LINEAR_OUTPUT: u32 = 14;
    /// The packed layout.
    pub const PACKED: u32 = 16;
    /// Reverse-Z depth (the displaced depth is the nearer of the two
    /// toward 0).
    pub const REVERSED_DEPTH: u32 = 17;
    /// The normal map holds X and Y only (BC5); Z is reconstructed.
    pub const NORMAL_RG: u32 = 18;
    /// glTF's metallic-roughness BRDF instead of Lambert + Blinn–Phong.
    pub const METALLIC_ROUGHNESS: u32 = 19;
    /// The material has a surface map (occlusion, roughness, metalness).
    pub const HAS_SURFACE: u32 = 20;
    /// The material has an emission map.
    pub const HAS_EMISSIVE_MAP: u32 = 21;
    /// Alpha testing against `alpha_cutoff`.
    pub const ALPHA_MASK: u32 = 22;
    pub const UV_MAPS: u32 = 23;
}

/// A boolean specialization constant.
const fn flag(id: u32, name: &'static str, default: bool, doc: &'static str) -> SpecDef {
    SpecDef { id, name, ty: SpecType::Bool, default: default as i32, min: 0, max: 1, doc }
}

/// An integer specialization constant in `min..=max`.
const fn int(id: u32, name: &'static str, default: i32, min: i32, max: i32, doc: &'static str) -> SpecDef {
    SpecDef { id, name, ty: SpecType::Int, default, min, max, doc }
}

/// Light masks hold one bit per light.
const MASK_MAX: i32 = (1 << MAX_LIGHTS) - 1;

/// Every specialization constant of the material pipelines.
pub const SPECS: &[SpecDef] = &[
    flag(spec::SHADOWS, "SHADOWS", true, "soft self-shadows along the light ray"),
    flag(spec::HAS_ALBEDO, "HAS_ALBEDO", true, "the material has an albedo map (else white)"),
    flag(spec::NORMAL_DX, "NORMAL_DX", false, "the normal map is DirectX-style (green down)"),
    flag(spec::HEIGHT_IS_DEPTH, "HEIGHT_IS_DEPTH", false, "the height map stores depth (white = deepest)"),
    flag(spec::DISCARD_OUTSIDE, "DISCARD_OUTSIDE", false, "discard rays whose hit leaves the UV domain"),
    int(spec::REFINE_STEPS, "REFINE_STEPS", 0, 0, 16, "refinement steps of the method (method table)"),
    int(spec::SHADOW_TAPS_MAX, "SHADOW_TAPS_MAX", 24, 4, 64, "most soft-shadow taps (the loop bound is the range's max)"),
    int(spec::DEBUG_VIEW, "DEBUG_VIEW", 0, 0, 4, "0 shaded, 1 lod, 2 steps, 3 depth, 4 visibility"),
    int(spec::ADDRESSING, "ADDRESSING", 5, 0, 10, "addressing per axis: u + 4 v, each 0 clamp, 1 repeat, 2 mirror"),
    int(spec::LIGHT_COUNT, "LIGHT_COUNT", 1, 0, MAX_LIGHTS as i32, "lights shaded"),
    int(spec::POINT_MASK, "POINT_MASK", 0, 0, MASK_MAX, "bit i: light i is a point light"),
    int(spec::SPOT_MASK, "SPOT_MASK", 0, 0, MASK_MAX, "bit i: light i is a spot light"),
    int(spec::SHADOW_MASK, "SHADOW_MASK", 1, 0, MASK_MAX, "bit i: light i casts shadows"),
    int(spec::MAP_MASK, "MAP_MASK", 0, 0, MASK_MAX, "bit i: light i has a shadow map"),
    flag(spec::LINEAR_OUTPUT, "LINEAR_OUTPUT", false, "the colour target stores linear HDR radiance (no tone map)"),
    flag(spec::PACKED, "PACKED", false, "the packed layout: heights in the normal texture's alpha"),
    flag(spec::REVERSED_DEPTH, "REVERSED_DEPTH", false, "reverse-Z targets: depth decreases with distance (GREATER test)"),
    flag(spec::NORMAL_RG, "NORMAL_RG", false, "the normal map holds X and Y (BC5): Z = sqrt(1 - X² - Y²)"),
    flag(spec::METALLIC_ROUGHNESS, "METALLIC_ROUGHNESS", false, "glTF's metallic-roughness BRDF (GGX, Smith, Schlick) instead of Lambert + Blinn-Phong"),
    flag(spec::HAS_SURFACE, "HAS_SURFACE", false, "the material has a surface map: occlusion (R), roughness (G), metalness (B)"),
    flag(spec::HAS_EMISSIVE_MAP, "HAS_EMISSIVE_MAP", false, "the material has an emission map (sRGB) multiplying its emissive factor"),
    flag(spec::ALPHA_MASK, "ALPHA_MASK", false, "discard pixels whose albedo alpha is below alpha_cutoff (glTF MASK)"),
    flag(spec::UV_MAPS, "UV_MAPS", false, "some map has its own mapping of the texture coordinates (the object block's albedo_uv … normal_frame)"),
];

// ---------------------------------------------------------------------------
// Outputs of the material fragment stage.

/// Colour outputs of `material.frag`: the shaded colour, then the AOV
/// attachments (the order of `cobble_scene::aov::CHANNELS`; an empty
/// channel name is an unused component, written 0).
pub const OUTPUTS: &[OutputDef] = &[
    OutputDef { location: 0, name: "out_color", channels: &[] },
    OutputDef { location: 1, name: "out_aov0", channels: &["entry.u", "entry.v", "ppd.u", "ppd.v"] },
    OutputDef { location: 2, name: "out_aov1", channels: &["hit.u", "hit.v", "hit.depth", "visibility"] },
    OutputDef { location: 3, name: "out_aov2", channels: &["lod", "steps", "coverage", "object"] },
    OutputDef { location: 4, name: "out_aov3", channels: &["light.x", "light.y", "light.z", ""] },
];
