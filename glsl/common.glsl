// common.glsl: the uniform block and specialization constants shared by
// the material stages. The block is std140 and mirrors `MaterialUniforms`
// in src/gpu.rs field by field (same names); a unit test checks every
// member's offset, reflected from the SPIR-V, against the Rust struct.
// The per-frame light block (binding 5) is in lights.glsl.

#ifndef COMMON_GLSL
#define COMMON_GLSL

// What one pass draws from: the camera for the colour pass, a light's
// shadow-map view for the caster pass (push constants, per pass).
layout(push_constant) uniform Pass {
    mat4 view_proj;          // world to clip of this pass
    vec4 eye;                // xyz: eye position (w = 1) or, for an
                             // orthographic view, unit direction toward it (w = 0)
} pc;

layout(set = 0, binding = 0, std140) uniform Uniforms {
    mat4 model;
    mat4 normal_matrix;      // inverse-transpose of model (upper 3x3 used)
    float ambient;
    float depth_scale;       // depth of d = 1 in UV units
    float n_min;             // fewest ray-cast samples
    float n_max;             // most ray-cast samples
    float lod_threshold;     // mip level where the fade to bump starts
    float lod_band;          // width of the fade in mip levels
    float shadow_softening;  // light's angular radius (radians)
    float _pad0;
    vec2 tex_size;           // height map size in texels
    vec2 uv_min;             // UV domain (for discard)
    vec2 uv_max;
    float specular;          // specular strength
    float specular_power;
    float det_sign;          // sign of the model matrix's determinant
    float object_id;         // object index + 1 (the `object` AOV)
} u;

// Specialization constants: what a material uses (only what a scene needs
// is compiled in; see docs/material.md). The driver removes the branches of disabled features.
layout(constant_id = 0) const bool SHADOWS = true;
layout(constant_id = 1) const bool HAS_ALBEDO = true;
layout(constant_id = 2) const bool NORMAL_DX = false;
layout(constant_id = 3) const bool HEIGHT_IS_DEPTH = false;
layout(constant_id = 4) const bool DISCARD_OUTSIDE = false;
layout(constant_id = 5) const int REFINE_STEPS = 0;
layout(constant_id = 6) const int SHADOW_TAPS_MAX = 24;
layout(constant_id = 7) const int DEBUG_VIEW = 0; // 0 shaded, 1 lod, 2 steps, 3 depth, 4 visibility
layout(constant_id = 8) const bool WRAP = true;   // addressing: repeat (true) or clamp
// The frame's lights (docs/lighting.md): how many, and per light (bit i)
// its kind, whether it casts self-shadow rays and whether it has a shadow
// map. Directional unless its point or spot bit is set.
layout(constant_id = 9) const int LIGHT_COUNT = 1;
layout(constant_id = 10) const int POINT_MASK = 0;
layout(constant_id = 11) const int SPOT_MASK = 0;
layout(constant_id = 12) const int SHADOW_MASK = 1;
layout(constant_id = 13) const int MAP_MASK = 0;
// The colour target stores linear HDR radiance (a float format): no tone map.
layout(constant_id = 14) const bool LINEAR_OUTPUT = false;
// The packed layout: heights in the alpha of the normal texture (bound at
// both bindings 1 and 2).
layout(constant_id = 16) const bool PACKED = false;

#endif
