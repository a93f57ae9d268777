#version 460
// dynamic.comp: one frame of a dynamic height field (docs/dynamic.md,
// crates/cobble-scene/src/dynamic.rs is the CPU model it must match).
// Per texel centre uv: the rest height (the material's height image,
// bilinear, or a constant), plus travelling waves and ripples evaluated at
// the frame's time, plus the stamp state, to which this frame's new presses
// [press_begin, press_end) are applied in order first (state kept between
// frames in an R32F storage image). Writes mip 0 of the height texture.
#extension GL_GOOGLE_include_directive : require
#include "interface_dynamic.glsl"
#include "texel.glsl"
layout(local_size_x = WORKGROUP_SIZE, local_size_y = WORKGROUP_SIZE) in;


const float TAU = 6.28318530717958647692;

// Onto the unit torus, [-1/2, 1/2).
vec2 torus(vec2 d) { return d - floor(d + 0.5); }

float fetch(sampler2D t, ivec2 p, ivec2 size, bool wrap) {
    p = texel_address(p, size, wrap ? 5 : 0);
    return texelFetch(t, p, 0).r;
}

// Bilinear between texel centres, in f32 (as the CPU model computes it).
float bilinear(sampler2D t, vec2 uv, bool wrap) {
    ivec2 size = textureSize(t, 0);
    vec2 x = uv * vec2(size) - 0.5;
    vec2 i = floor(x);
    vec2 f = x - i;
    ivec2 p = ivec2(i);
    float h00 = fetch(t, p, size, wrap);
    float h10 = fetch(t, p + ivec2(1, 0), size, wrap);
    float h01 = fetch(t, p + ivec2(0, 1), size, wrap);
    float h11 = fetch(t, p + ivec2(1, 1), size, wrap);
    float top = h00 + (h10 - h00) * f.x;
    float bot = h01 + (h11 - h01) * f.x;
    return top + (bot - top) * f.y;
}

void main() {
    ivec2 size = imageSize(height_out);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= size.x || p.y >= size.y) return;
    vec2 uv = (vec2(p) + 0.5) / vec2(size);
    float t = pc.time;

    float h = (pc.flags & 1) != 0 ? bilinear(rest_tex, uv, (pc.flags & 4) != 0) : pc.base;
    for (int k = 0; k < pc.n_waves; ++k) {
        vec4 a = src.wave_a[k];
        vec4 b = src.wave_b[k];
        float along = a.x * uv.x + a.y * uv.y;
        h += a.w * sin(TAU * (along - b.x * t) / a.z + b.y);
    }
    for (int k = 0; k < pc.n_ripples; ++k) {
        vec4 a = src.ripple_a[k];
        vec4 b = src.ripple_b[k];
        float tau = t - a.z;
        if (tau < 0.0) continue;
        vec2 d = torus(uv - a.xy);
        float r = sqrt(d.x * d.x + d.y * d.y);
        float front = b.y * tau;
        if (r > front) continue;
        h += a.w * exp(-b.z * tau) / (1.0 + r / b.x) * sin(TAU * (r - front) / b.x);
    }
    if ((pc.flags & 2) != 0) {
        float s = imageLoad(state_img, p).r;
        for (int k = pc.press_begin; k < pc.press_end; ++k) {
            vec2 l = torus(uv - src.press[k].xy) / pc.stamp_size + 0.5;
            float w = 0.0;
            if (l.x >= 0.0 && l.x <= 1.0 && l.y >= 0.0 && l.y <= 1.0) {
                w = bilinear(footprint_tex, l, false);
            }
            s += (-pc.pressure - s) * w;
        }
        if (pc.press_end > pc.press_begin) imageStore(state_img, p, vec4(s));
        h += s;
    }
    imageStore(height_out, p, vec4(clamp(h, 0.0, 1.0)));
}
