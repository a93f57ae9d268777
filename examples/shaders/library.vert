#version 460
// library.vert: the shader-library example's own vertex stage (an
// engine's, not cobble's): world position, UV, normal and tangent of a mesh
// under the engine's model and view-projection (push constants).

layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv;

layout(push_constant) uniform Host {
    mat4 view_proj;
    mat4 model;
} host;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec2 v_uv;
layout(location = 2) out vec3 v_normal;
layout(location = 3) out vec4 v_tangent;

void main() {
    vec4 world = host.model * vec4(in_pos, 1.0);
    v_world = world.xyz;
    v_uv = in_uv;
    v_normal = mat3(host.model) * in_normal;
    v_tangent = vec4(mat3(host.model) * in_tangent.xyz, in_tangent.w);
    gl_Position = host.view_proj * world;
}
