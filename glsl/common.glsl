// common.glsl: the uniform block and specialization constants shared by
// the material stages. The block is std140 and mirrors `MaterialUniforms`
// in src/gpu.rs field by field (same names); a unit test checks every
// member's offset, reflected from the SPIR-V, against the Rust struct.

#ifndef COMMON_GLSL
#define COMMON_GLSL

layout(set = 0, binding = 0, std140) uniform Uniforms {
    mat4 view_proj;
    mat4 model;
    mat4 normal_matrix;      // inverse-transpose of model (upper 3x3 used)
    vec3 camera_pos;         // world
    float _pad0;
    vec3 light_dir;          // world, toward the light
    float light_intensity;
    vec3 light_color;        // linear rgb
    float ambient;
    float depth_scale;       // depth of d = 1 in UV units
    float n_min;             // fewest ray-cast samples
    float n_max;             // most ray-cast samples
    float lod_threshold;     // mip level where the fade to bump starts
    float lod_band;          // width of the fade in mip levels
    float shadow_softening;  // light's angular radius (radians)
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

#endif
