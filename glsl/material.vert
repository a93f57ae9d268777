#version 460
// material.vert: world position, UV and the per-vertex tangent frame
// (MikkTSpace, bitangent sign in tangent.w) of the object the instance
// draws (`instances[gl_InstanceIndex]` indexes `objects`). The fragment stage rebuilds
// an orthonormal frame per pixel and forms V and L in tangent space there.
#include "common.glsl"

layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec2 v_uv;
layout(location = 2) out vec3 v_normal;
layout(location = 3) out vec4 v_tangent;
// The drawn object's element of `objects`, for the fragment stage.
layout(location = 4) flat out uint v_object;

void main() {
    // Each instance draws one object (src/plan.rs lists them per draw).
    v_object = instances[gl_InstanceIndex];
    u = objects[v_object];
    vec4 world = u.model * vec4(in_pos, 1.0);
    v_world = world.xyz;
    v_uv = in_uv;
    v_normal = mat3(u.normal_matrix) * in_normal;
    // Tangents transform with the model matrix; a mirroring transform
    // (negative determinant) flips handedness, folded into the sign.
    v_tangent = vec4(mat3(u.model) * in_tangent.xyz, in_tangent.w * u.det_sign);
    gl_Position = pc.view_proj * world;
}
