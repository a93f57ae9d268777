// pom.glsl: the one parallax core every method shares.
//
// Conventions (docs/material.md, "Conventions"): h in [0,1], white = the
// reference plane; depth d = 1 - h. A view ray entering at uv0 with tangent-space direction V
// (toward the eye, V.z > 0) moves p = -depth_scale * V.xy / V.z in UV per
// unit of depth. The hit is the smallest d with d >= 1 - H(uv0 + p d).
//
// Every height fetch uses textureGrad with the derivatives of the
// original UV, taken in uniform control flow before any loop.

#ifndef POM_GLSL
#define POM_GLSL

#include "common.glsl"

layout(set = 0, binding = 1) uniform sampler2D height_tex;

const int MAX_STEPS = 256;
const float EPS = 1e-6;

// Surface depth (1 - height) at uv.
float surface_depth(vec2 uv, vec2 dx, vec2 dy) {
    float t = textureGrad(height_tex, uv, dx, dy).r;
    float h = HEIGHT_IS_DEPTH ? 1.0 - t : t;
    return 1.0 - h;
}

// Mip level of the height map under this pixel's UV footprint, in levels.
float lod_level(vec2 dx, vec2 dy) {
    vec2 tx = dx * u.tex_size;
    vec2 ty = dy * u.tex_size;
    float m = max(dot(tx, tx), dot(ty, ty));
    return 0.5 * log2(max(m, 1e-20));
}

// Weight of the full effect: 1 below the threshold, 0 beyond
// threshold + band, smooth (C1) in between so nothing pops.
float lod_weight(float lod) {
    if (u.lod_band <= 0.0) {
        return lod < u.lod_threshold ? 1.0 : 0.0;
    }
    return 1.0 - smoothstep(u.lod_threshold, u.lod_threshold + u.lod_band, lod);
}

// Tangent-space direction made safe: unit length, z at least `min_z`.
vec3 safe_dir(vec3 v, float min_z) {
    float l = length(v);
    vec3 n = l > EPS ? v / l : vec3(0.0, 0.0, 1.0);
    n.z = max(n.z, min_z);
    return normalize(n);
}

struct RayHit {
    float depth;  // d at the hit
    float steps;  // height samples taken
};

// How the bracket found by the linear search is resolved (per method):
//   REFINE_CHORD    intersection with the chord of the two samples (the paper)
//   REFINE_NONE     the first sample below the surface (steep parallax)
//   REFINE_BINARY   REFINE_STEPS bisections (relief mapping)
//   REFINE_ILLINOIS chord, then REFINE_STEPS Illinois secant steps
#define REFINE_CHORD 0
#define REFINE_NONE 1
#define REFINE_BINARY 2
#define REFINE_ILLINOIS 3
#ifndef REFINE_MODE
#define REFINE_MODE REFINE_CHORD
#endif

// Linear search from d = 0 with `n` uniform steps, then the method's
// refinement of the bracket [d_prev, d_cur].
RayHit ray_cast(vec2 uv0, vec2 p, float n, vec2 dx, vec2 dy) {
    RayHit r;
    float s0 = surface_depth(uv0, dx, dy);
    r.steps = 1.0;
    if (s0 <= 0.0) {
        r.depth = 0.0;
        return r;
    }
    int count = int(clamp(n, 1.0, float(MAX_STEPS)));
    float dz = 1.0 / float(count);
    float d_prev = 0.0;
    float f_prev = -s0;      // f(d) = d - s(d): < 0 above the surface
    float d_cur = 1.0;
    float f_cur = 0.0;
    for (int i = 1; i <= MAX_STEPS; ++i) {
        if (i > count) break;
        float d = float(i) * dz;
        float f = d - surface_depth(uv0 + p * d, dx, dy);
        r.steps += 1.0;
        if (f >= 0.0) {
            d_cur = d;
            f_cur = f;
            break;
        }
        d_prev = d;
        f_prev = f;
    }
    // f(1) >= 0 always (s <= 1), so [d_prev, d_cur] brackets a crossing.
#if REFINE_MODE == REFINE_NONE
    r.depth = d_cur;
#elif REFINE_MODE == REFINE_BINARY
    float a = d_prev, b = d_cur;
    for (int k = 0; k < REFINE_STEPS; ++k) {
        float c = 0.5 * (a + b);
        float fc = c - surface_depth(uv0 + p * c, dx, dy);
        r.steps += 1.0;
        if (fc >= 0.0) b = c; else a = c;
    }
    r.depth = b;
#else
    float denom = f_prev - f_cur;
    float t = abs(denom) > EPS ? clamp(f_prev / denom, 0.0, 1.0) : 1.0;
    float d_hit = mix(d_prev, d_cur, t);
#if REFINE_MODE == REFINE_ILLINOIS
    // Illinois: keep the bracket, halve the stale end's weight.
    float a = d_prev, fa = f_prev, b = d_cur, fb = f_cur;
    int side = 0;
    for (int k = 0; k < REFINE_STEPS; ++k) {
        float dd = fb - fa;
        float c = abs(dd) > EPS ? clamp(a - fa * (b - a) / dd, a, b) : 0.5 * (a + b);
        float fc = c - surface_depth(uv0 + p * c, dx, dy);
        r.steps += 1.0;
        if (fc >= 0.0) {
            b = c; fb = fc;
            if (side == -1) fa *= 0.5;
            side = -1;
        } else {
            a = c; fa = fc;
            if (side == 1) fb *= 0.5;
            side = 1;
        }
    }
    float dd = fb - fa;
    d_hit = abs(dd) > EPS ? clamp(a - fa * (b - a) / dd, a, b) : 0.5 * (a + b);
#endif
    r.depth = d_hit;
#endif
    return r;
}

// The DirectX SDK / ATI sample's soft shadow, replicated with its flaws
// for the `pom-dxsdk` baseline: 7 taps at fixed fractions of
// L.xy * depth_scale (the ray's rise L.z ignored, so low suns
// under-shadow), weights 1..12 growing toward the receiver, softening
// 0.58, and the sample's final 0.6 v + 0.4 rescale.
float dxsdk_shadow(vec2 uv_hit, vec3 L, vec2 dx, vec2 dy, inout float steps) {
    vec2 ray = L.xy * u.depth_scale;
    float h0 = 1.0 - surface_depth(uv_hit, dx, dy);
    const float f[7] = float[7](0.88, 0.77, 0.66, 0.55, 0.44, 0.33, 0.22);
    const float k[7] = float[7](1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0);
    float m = -1e9;
    for (int i = 0; i < 7; ++i) {
        float h = 1.0 - surface_depth(uv_hit + ray * f[i], dx, dy);
        m = max(m, (h - h0 - f[i]) * k[i] * 0.58);
    }
    steps += 8.0;
    return clamp(1.0 - m, 0.0, 1.0) * 0.6 + 0.4;
}

// Soft visibility of the light from the point at uv_hit on the surface.
// The light ray rises by L.z (not ignored, unlike the ATI sample): it
// leaves the relief after travelling  depth_scale * d / L.z  in tangent
// space. Taps along it measure how far the surface stands above the ray;
// each is divided by its distance from the receiver, which makes the
// kernel's weights grow toward the receiver (the paper's thickness
// heuristic) and turns the excess into an elevation angle. An area light
// of angular radius `shadow_softening` then gives
//   v = 1 - smoothstep(-r, r, max_k excess_k).
// Taps: enough to cover the ray's texel length at this mip, at most
// SHADOW_TAPS_MAX.
float soft_shadow(vec2 uv_hit, vec3 L, float lod, vec2 dx, vec2 dy, inout float steps) {
    float d0 = surface_depth(uv_hit, dx, dy);
    steps += 1.0;
    if (d0 <= 1e-4) return 1.0;
    float lz = max(L.z, 0.005);
    float ray_len = u.depth_scale * d0 / lz;          // tangent-space length to the top
    vec2 travel = L.xy * ray_len;                    // UV travel to the top
    float texels = length(travel * u.tex_size) * exp2(-max(lod, 0.0));
    int taps = int(clamp(ceil(texels), 4.0, float(SHADOW_TAPS_MAX)));
    float r = max(u.shadow_softening, 1e-3);
    float excess = -r;
    for (int k = 1; k <= 64; ++k) {
        if (k > taps) break;
        float f = float(k) / float(taps);
        float ray_d = d0 * (1.0 - f);
        float s = surface_depth(uv_hit + travel * f, dx, dy);
        steps += 1.0;
        float above = (ray_d - s) * u.depth_scale;      // UV units, > 0 blocks
        excess = max(excess, above / (f * ray_len));
    }
    return 1.0 - smoothstep(-r, r, excess);
}

#endif
