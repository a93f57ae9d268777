#version 460
// maxmip.comp: one level of the max-height pyramid of a parallax material
// (docs/material.md, "Exact tier"). Level 0 holds, per bilinear cell (i, j)
// of mip 0 — the square between texel centres i..i+1, j..j+1 — the max of
// its four corner heights under the material's addressing (per axis: repeat
// wraps, clamp clamps, mirror flips) and height convention (stored as height, white = top): the
// bilinear surface of a cell never rises above its corners, so the value is
// conservative. Each level above holds the max of its four children.
#extension GL_GOOGLE_include_directive : require
#include "interface_maxmip.glsl"
#include "texel.glsl"
layout(local_size_x = WORKGROUP_SIZE, local_size_y = WORKGROUP_SIZE) in;


float height_at(ivec2 p, ivec2 size) {
    p = texel_address(p, size, pc.wrap);
    float t = texelFetch(src_tex, p, 0)[pc.channel];
    return pc.height_is_depth != 0 ? 1.0 - t : t;
}

void main() {
    ivec2 out_size = imageSize(dst);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= out_size.x || p.y >= out_size.y) return;
    ivec2 size = textureSize(src_tex, 0);
    float m;
    if (pc.from_height != 0) {
        m = max(max(height_at(p, size), height_at(p + ivec2(1, 0), size)),
                max(height_at(p + ivec2(0, 1), size), height_at(p + ivec2(1, 1), size)));
    } else {
        // Level sizes divide exactly (the pyramid stops where they would not).
        ivec2 c = 2 * p;
        m = max(max(texelFetch(src_tex, c, 0).r, texelFetch(src_tex, c + ivec2(1, 0), 0).r),
                max(texelFetch(src_tex, c + ivec2(0, 1), 0).r, texelFetch(src_tex, c + ivec2(1, 1), 0).r));
    }
    imageStore(dst, p, vec4(m));
}
