#version 460
// normals.comp: tangent-space normal map from the height map, with the
// material's depth scale, written in the OpenGL convention (green toward
// image-up) so it decodes like an artist's GL map. Central differences of
// mip 0 with the material's addressing per axis (repeat, clamp, mirror).
#extension GL_GOOGLE_include_directive : require
#include "interface_normals.glsl"
#include "texel.glsl"
layout(local_size_x = WORKGROUP_SIZE, local_size_y = WORKGROUP_SIZE) in;


float h_at(ivec2 p, ivec2 size) {
    p = texel_address(p, size, pc.wrap);
    float t = texelFetch(height_tex, p, 0).r;
    return pc.height_is_depth != 0 ? 1.0 - t : t;
}

void main() {
    ivec2 size = textureSize(height_tex, 0);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= size.x || p.y >= size.y) return;
    // Surface z = depth_scale * h (UV units); derivatives per UV unit.
    float dhdu = 0.5 * (h_at(p + ivec2(1, 0), size) - h_at(p - ivec2(1, 0), size)) * float(size.x);
    float dhdv = 0.5 * (h_at(p + ivec2(0, 1), size) - h_at(p - ivec2(0, 1), size)) * float(size.y);
    vec3 n = normalize(vec3(-pc.depth_scale * dhdu, -pc.depth_scale * dhdv, 1.0));
    n.y = -n.y; // internal +v is image-down; GL green is image-up
    imageStore(normal_out, p, vec4(n * 0.5 + 0.5, 1.0));
}
