#version 460
// pack.comp: the paper's packed layout (docs/material.md, "Memory"): the
// normal map's RGB and the height map's stored value (its convention
// unchanged) in the alpha of one RGBA8 texture, mip 0; the mips are blitted
// after, which averages the heights as the separate height's mips do.
#extension GL_GOOGLE_include_directive : require
#include "interface_pack.glsl"
#include "texel.glsl"
layout(local_size_x = WORKGROUP_SIZE, local_size_y = WORKGROUP_SIZE) in;


void main() {
    ivec2 size = imageSize(packed_out);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= size.x || p.y >= size.y) return;
    vec3 n = texelFetch(normal_tex, p, 0).rgb;
    float h = texelFetch(height_tex, p, 0).r;
    imageStore(packed_out, p, vec4(n, h));
}
