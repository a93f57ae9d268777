// cast.glsl: the method's ray cast as one function, the part of the
// material shader that engines keeping their own material shaders include
// (glsl/cobble.glsl, docs/shader-library.md): the tangent frame of a
// pixel, then the LOD, the LOD weight, the parallax offset vector, the
// sample count and the search with the method's refinement (pom.glsl).
// material.frag calls exactly these.

#ifndef CAST_GLSL
#define CAST_GLSL

#include "pom.glsl"

// A pixel's orthonormal frame: the unit normal and world -> tangent space.
struct CobbleFrame {
    vec3 N;
    mat3 to_ts;
};

// Per-pixel orthonormal frame (Gram-Schmidt) from the interpolated normal
// and tangent (w: the bitangent's sign), robust to degenerate input.
CobbleFrame cobble_frame(vec3 normal, vec4 tangent) {
    vec3 N = normal;
    N = length(N) > EPS ? normalize(N) : vec3(0.0, 0.0, 1.0);
    vec3 T = tangent.xyz - N * dot(N, tangent.xyz);
    if (length(T) < EPS) {
        T = abs(N.x) < 0.9 ? cross(N, vec3(1, 0, 0)) : cross(N, vec3(0, 1, 0));
    }
    T = normalize(T);
    float sgn = tangent.w < 0.0 ? -1.0 : 1.0;
    vec3 B = sgn * cross(N, T);
    CobbleFrame f;
    f.N = N;
    f.to_ts = transpose(mat3(T, B, N));
    return f;
}

// What the cast found.
struct CobbleCast {
    float lod;    // the mip level of the footprint (lod_level)
    float w;      // LOD weight: 1 full parallax .. 0 bump (lod_weight)
    vec2 ppd;     // parallax offset vector per unit of depth
    vec2 hdx;     // the UV gradients the heights were fetched with
    vec2 hdy;
    float depth;  // depth d at the hit (0 where w == 0)
    vec2 off;     // UV offset of the hit at the full effect: hit = uv0 + off * w
    float steps;  // height samples taken
};

// The method's cast of the view ray entering at uv0 with tangent-space
// direction V (unit, toward the eye, V.z > 0) and the UV gradients dx, dy
// of the pixel (taken in uniform control flow). Reads the material block
// `u` and height_tex (maxmip_tex for the exact tier).
CobbleCast cobble_cast(vec2 uv0, vec3 V, vec2 dx, vec2 dy) {
    float lod = lod_level(dx, dy);
#if METHOD == METHOD_BUMP
    float w = 0.0;
#elif METHOD == METHOD_POM_DXSDK
    // The sample's LOD: a one-level blend just below the threshold, and
    // shadows that stop abruptly at it.
    float w = 1.0 - clamp(lod - (u.lod_threshold - 1.0), 0.0, 1.0);
#else
    float w = lod_weight(lod);
#endif
    vec2 ppd = -u.depth_scale * V.xy / V.z;

#if METHOD == METHOD_POM_SECANT
    // Heights for the intersection come from the mip of the footprint's
    // minor axis: at grazing views the isotropic level (the major axis)
    // blurs the profile the ray is intersected with; the minor axis keeps
    // it close to mip 0 at the cost of some aliasing along the major axis,
    // which the exact reference shows is the smaller error.
    float lx = dot(dx, dx), ly = dot(dy, dy);
    float k = sqrt(min(lx, ly) / max(max(lx, ly), 1e-30));
    vec2 hdx = dx * k, hdy = dy * k;
#else
    vec2 hdx = dx, hdy = dy;
#endif
    float d_hit = 0.0;
    vec2 off = vec2(0.0);   // UV offset of the hit at the full effect
    float steps = 0.0;
    if (w > 0.0) {
#if METHOD == METHOD_PARALLAX
        // Offset limiting: one fetch, offset by the height along V.xy
        // without the 1/V.z (the hit is not on the view ray).
        d_hit = surface_depth(uv0, dx, dy);
        off = -u.depth_scale * V.xy * d_hit;
        steps = 1.0;
#elif defined(EXACT_TIER)
        // The exact tier: max-pyramid traversal and exact patch solve on
        // the mip-0 field, whatever the LOD below the band's end.
        ExactHit hit = exact_cast(uv0, ppd);
        d_hit = hit.depth;
        off = ppd * d_hit;
        steps = hit.steps;
#else
#if METHOD == METHOD_POM_SECANT
        // Budget: one sample per texel the ray crosses at the LOD mip.
        float texels = length(ppd * u.tex_size) * exp2(-max(lod, 0.0));
        float n = clamp(ceil(texels), u.n_min, u.n_max);
#else
        // The paper's sample count, n = mix(n_max, n_min, N.V).
        float n = mix(u.n_max, u.n_min, clamp(V.z, 0.0, 1.0));
#endif
#if METHOD != METHOD_POM_DXSDK
        // Fewer samples toward the end of the LOD band.
        n = mix(u.n_min, n, w);
#endif
        RayHit hit = ray_cast(uv0, ppd, n, hdx, hdy);
        d_hit = hit.depth;
        off = ppd * d_hit;
        steps = hit.steps;
#endif
    }
    CobbleCast c;
    c.lod = lod;
    c.w = w;
    c.ppd = ppd;
    c.hdx = hdx;
    c.hdy = hdy;
    c.depth = d_hit;
    c.off = off;
    c.steps = steps;
    return c;
}

#endif
