#version 460
// library.frag: an engine's own material shader that includes cobble's ray
// cast (glsl/cobble.glsl, docs/shader-library.md) and writes the hit: UV,
// depth and height samples, for the shader-library example to compare with
// cobble's own render. Its bindings and push constants are the engine's.
#extension GL_GOOGLE_include_directive : require

layout(set = 0, binding = 0) uniform sampler2D height_tex;
layout(set = 0, binding = 1) uniform sampler2D maxmip_tex;

// The material's parameters and the camera, as the engine keeps them.
layout(set = 0, binding = 2, std140) uniform Material {
    vec4 params;  // depth_scale, n_min, n_max, lod_threshold
    vec4 more;    // lod_band, shadow_softening, tex_size.xy
    vec4 eye;     // world position of the camera
} material;

#define METHOD METHOD_POM_SECANT
#include "cobble.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec2 v_uv;
layout(location = 2) in vec3 v_normal;
layout(location = 3) in vec4 v_tangent;

layout(location = 0) out vec4 hit;  // uv of the hit, depth, height samples

void main() {
    u.depth_scale = material.params.x;
    u.n_min = material.params.y;
    u.n_max = material.params.z;
    u.lod_threshold = material.params.w;
    u.lod_band = material.more.x;
    u.shadow_softening = material.more.y;
    u.tex_size = material.more.zw;
    vec2 uv0 = v_uv;
    vec2 dx = dFdx(uv0);
    vec2 dy = dFdy(uv0);
    CobbleFrame f = cobble_frame(v_normal, v_tangent);
    vec3 to_eye = material.eye.xyz - v_world;
    vec3 Vw = length(to_eye) > EPS ? normalize(to_eye) : f.N;
    vec3 V = safe_dir(f.to_ts * Vw, 1e-3);
    CobbleCast c = cobble_cast(uv0, V, dx, dy);
    hit = vec4(uv0 + c.off * c.w, c.depth * c.w, c.steps);
}
