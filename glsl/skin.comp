#version 460
// skin.comp: morphing then linear blend skinning of one object's vertices
// for the frame (docs/gltf.md, "Skins", "Morph targets"), the GPU side of
// `cobble_scene::skin::pose`. First the morph targets' displacements,
// times the frame's weights, are added to position, normal and tangent;
// then each vertex's blended matrix is the
// weighted sum of its joints' matrices; the position goes through it, the
// normal through the cofactor of its 3×3 part (the inverse transpose up
// to a positive factor), the tangent through the part itself, both
// normalised, and the tangent's sign flips where the part mirrors. The
// result is in world space: the object draws it with an identity model.
#extension GL_GOOGLE_include_directive : require
#include "interface_skin.glsl"
layout(local_size_x = SKIN_GROUP) in;

vec3 unit(vec3 x) {
    float l = length(x);
    return l > 0.0 ? x / l : x;
}

void main() {
    int v = int(gl_GlobalInvocationID.x);
    if (v >= pc.vertex_count) return;
    int b = v * VERTEX_FLOATS;
    vec3 p = vec3(source[b], source[b + 1], source[b + 2]);
    vec3 n = vec3(source[b + 3], source[b + 4], source[b + 5]);
    vec4 t = vec4(source[b + 6], source[b + 7], source[b + 8], source[b + 9]);
    for (int k = 0; k < pc.target_count; k++) {
        float w = joints[pc.weight_base + k / 16][(k % 16) / 4][k % 4];
        if (w != 0.0) {
            int o = (k * pc.vertex_count + v) * 9;
            p += w * vec3(targets[o], targets[o + 1], targets[o + 2]);
            n += w * vec3(targets[o + 3], targets[o + 4], targets[o + 5]);
            t.xyz += w * vec3(targets[o + 6], targets[o + 7], targets[o + 8]);
        }
    }
    int k = v * 8;
    mat4 m = mat4(0.0);
    for (int i = 0; i < 4; i++) {
        float w = influences[k + 4 + i];
        int j = int(influences[k + i]);
        if (w > 0.0 && j < pc.joint_count) {
            m += joints[pc.joint_base + j] * w;
        }
    }
    mat3 m3 = mat3(m);
    mat3 cofactor = mat3(cross(m3[1], m3[2]), cross(m3[2], m3[0]), cross(m3[0], m3[1]));
    float s = determinant(m3) < 0.0 ? -1.0 : 1.0;
    vec3 P = (m * vec4(p, 1.0)).xyz;
    vec3 N = unit(cofactor * n * s);
    vec3 T = unit(m3 * t.xyz);
    skinned[b] = P.x;
    skinned[b + 1] = P.y;
    skinned[b + 2] = P.z;
    skinned[b + 3] = N.x;
    skinned[b + 4] = N.y;
    skinned[b + 5] = N.z;
    skinned[b + 6] = T.x;
    skinned[b + 7] = T.y;
    skinned[b + 8] = T.z;
    skinned[b + 9] = t.w * s;
    skinned[b + 10] = source[b + 10];
    skinned[b + 11] = source[b + 11];
}
