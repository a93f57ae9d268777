#version 450
// The host engine's box: 36 vertices of a unit cube ([-1, 1]^3) made from
// gl_VertexIndex (no vertex buffer), placed by the model matrix.

layout(push_constant) uniform Push {
    mat4 view_proj;
    mat4 model;
} pc;

layout(location = 0) flat out vec3 v_normal;

const vec3 NORMALS[6] = vec3[](
    vec3(1.0, 0.0, 0.0), vec3(-1.0, 0.0, 0.0),
    vec3(0.0, 1.0, 0.0), vec3(0.0, -1.0, 0.0),
    vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, -1.0));

const vec2 CORNERS[6] = vec2[](
    vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
    vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0));

void main() {
    vec3 n = NORMALS[gl_VertexIndex / 6];
    vec2 c = CORNERS[gl_VertexIndex % 6];
    vec3 u = abs(n.y) > 0.5 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 v = cross(n, u);
    vec3 p = n + c.x * u + c.y * v;
    v_normal = normalize(mat3(pc.model) * n);
    gl_Position = pc.view_proj * pc.model * vec4(p, 1.0);
}
