// common.glsl: the uniform block and bindings shared by the material
// stages. Layout is std140 and mirrors `MaterialUniforms` in src/gpu.rs
// (checked by a unit test on its size and offsets).

#ifndef COMMON_GLSL
#define COMMON_GLSL

layout(set = 0, binding = 0, std140) uniform Uniforms {
    mat4 view_proj;
    mat4 model;
    mat4 normal_matrix;      // inverse-transpose of model (upper 3x3 used)
    vec4 camera_pos;         // xyz world
    vec4 light_dir;          // xyz world, toward the light; w intensity
    vec4 light_color;        // rgb; a ambient
    vec4 p0;                 // depth_scale, n_min, n_max, lod_threshold
    vec4 p1;                 // lod_band, shadow_softening, height map width, height (texels)
    vec4 p2;                 // uv domain min.xy, max.xy (for discard)
    vec4 p3;                 // specular strength, specular power, model det sign, object index + 1
} u;

#define DEPTH_SCALE     u.p0.x
#define N_MIN           u.p0.y
#define N_MAX           u.p0.z
#define LOD_THRESHOLD   u.p0.w
#define LOD_BAND        u.p1.x
#define SHADOW_SOFTENING u.p1.y
#define TEX_SIZE        u.p1.zw

// Specialization constants: what a material uses (DESIGN: model only what
// a scene needs). The driver removes the branches of disabled features.
layout(constant_id = 0) const bool SHADOWS = true;
layout(constant_id = 1) const bool HAS_ALBEDO = true;
layout(constant_id = 2) const bool NORMAL_DX = false;
layout(constant_id = 3) const bool HEIGHT_IS_DEPTH = false;
layout(constant_id = 4) const bool DISCARD_OUTSIDE = false;
layout(constant_id = 5) const int REFINE_STEPS = 0;
layout(constant_id = 6) const int SHADOW_TAPS_MAX = 24;
layout(constant_id = 7) const int DEBUG_VIEW = 0; // 0 shaded, 1 lod, 2 steps, 3 depth

#endif
