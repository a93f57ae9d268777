#version 460
// dynamic.comp: one frame of a dynamic height field (docs/dynamic.md,
// crates/cobble-scene/src/dynamic.rs is the CPU model it must match).
// Per texel centre uv: the rest height (the material's height image,
// bilinear, or a constant), plus travelling waves and ripples evaluated at
// the frame's time, plus the stamp state, to which this frame's new presses
// [press_begin, press_end) are applied in order first (state kept between
// frames in an R32F storage image). Writes mip 0 of the height texture.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D rest_tex;
layout(set = 0, binding = 1) uniform sampler2D footprint_tex;
layout(set = 0, binding = 2, r32f) uniform image2D state_img;
layout(set = 0, binding = 3, r32f) uniform writeonly image2D height_out;

const int MAX_WAVES = 16;
const int MAX_RIPPLES = 16;
const int MAX_PRESSES = 512;

layout(set = 0, binding = 4, std140) uniform Sources {
    vec4 wave_a[MAX_WAVES];     // unit direction.xy, wavelength, amplitude
    vec4 wave_b[MAX_WAVES];     // speed, phase
    vec4 ripple_a[MAX_RIPPLES]; // centre.xy, start time, amplitude
    vec4 ripple_b[MAX_RIPPLES]; // wavelength, speed, decay
    vec4 press[MAX_PRESSES];    // centre.xy
} src;

layout(push_constant) uniform Push {
    float time;
    float base;       // rest height without a rest image
    float pressure;   // depth a press moves toward
    int flags;        // 1: rest image, 2: stamp, 4: rest wraps
    vec2 stamp_size;  // footprint size in UV
    int n_waves;
    int n_ripples;
    int press_begin;
    int press_end;
} pc;

const float TAU = 6.28318530717958647692;

// Onto the unit torus, [-1/2, 1/2).
vec2 torus(vec2 d) { return d - floor(d + 0.5); }

float fetch(sampler2D t, ivec2 p, ivec2 size, bool wrap) {
    p = wrap ? (p % size + size) % size : clamp(p, ivec2(0), size - 1);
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
