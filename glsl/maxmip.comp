#version 460
// maxmip.comp: one level of the max-height pyramid of a parallax material
// (docs/material.md, "Exact tier"). Level 0 holds, per bilinear cell (i, j)
// of mip 0 — the square between texel centres i..i+1, j..j+1 — the max of
// its four corner heights under the material's addressing (repeat wraps,
// clamp clamps) and height convention (stored as height, white = top): the
// bilinear surface of a cell never rises above its corners, so the value is
// conservative. Each level above holds the max of its four children.
layout(local_size_x = 8, local_size_y = 8) in;

// Level 0: the height map (mip 0 read). Above: the level below (a view of
// that one level).
layout(set = 0, binding = 0) uniform sampler2D src_tex;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D dst;

layout(push_constant) uniform Push {
    int from_height;     // 1: level 0 from the height map; 0: reduce the level below
    int height_is_depth; // 1: texel stores depth (black = top)
    int wrap;            // 1: repeat, 0: clamp
    int channel;         // level 0: the channel holding the height (0 r, 3 a: packed)
} pc;

float height_at(ivec2 p, ivec2 size) {
    p = pc.wrap != 0 ? (p % size + size) % size : clamp(p, ivec2(0), size - 1);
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
