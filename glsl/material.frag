#version 460
// material.frag: the parallax material. One core (pom.glsl) for every
// method; the method and output set are compile-time defines set by
// build.rs from the method table (src/method_table.rs):
//   METHOD      the variant's method, compared only with the table's named
//               defines (METHOD_BUMP, METHOD_POM, METHOD_PARALLAX,
//               METHOD_STEEP, METHOD_RELIEF, METHOD_POM_DXSDK,
//               METHOD_POM_SECANT, METHOD_EXACT, METHOD_EXACT_SOFT)
//   REFINE_MODE the method's refinement of the bracket (see pom.glsl)
//   PIXEL_DEPTH 1 writes the displaced depth (conservative depth_greater)
//   AOV         1 writes the per-pixel AOVs to attachments 1..4
//   SHADOW_CASTER 1: the shadow-map pass (docs/lighting.md): the ray cast
//               from the light's side, only the (displaced) depth written
#extension GL_GOOGLE_include_directive : require

#ifndef METHOD
#error "METHOD is set by build.rs from src/method_table.rs"
#endif
#include "pom.glsl"
#include "cast.glsl"
#include "lights.glsl"

#ifndef SHADOW_CASTER
#define SHADOW_CASTER 0
#endif

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec2 v_uv;
layout(location = 2) in vec3 v_normal;
layout(location = 3) in vec4 v_tangent;
// The drawn object's element of `objects` (material.vert).
layout(location = 4) flat in uint v_object;

// The colour output (not in a caster) and the AOV outputs with their
// packing (`write_aovs`) come from the generated interface header.
#if PIXEL_DEPTH
// Reverse-Z pipelines rewrite this to depth_less (src/pipelines.rs).
layout(depth_greater) out float gl_FragDepth;
#endif

// A map's own mapping of the texture coordinates (a glTF texture's
// KHR_texture_transform relative to the height map's, docs/gltf.md):
// uv' = [a b; c d] uv + o with m = (a, b, c, d); its derivatives by the
// linear part alone. Only with the UV_MAPS constant (a material whose
// maps all read the texture coordinates as they are compiles without
// them); under it, a map without a mapping of its own has the identity.
vec2 map_uv(vec4 m, vec2 o, vec2 uv) {
    return vec2(m.x * uv.x + m.y * uv.y, m.z * uv.x + m.w * uv.y) + o;
}

vec2 map_d(vec4 m, vec2 d) {
    return vec2(m.x * d.x + m.y * d.y, m.z * d.x + m.w * d.y);
}

vec3 decode_normal(vec2 uv, vec2 dx, vec2 dy) {
    vec3 n = (UV_MAPS ? textureGrad(normal_tex, map_uv(u.normal_uv, u.normal_uv_offset.xy, uv),
                                    map_d(u.normal_uv, dx), map_d(u.normal_uv, dy))
                      : textureGrad(normal_tex, uv, dx, dy)).xyz * 2.0 - 1.0;
    // A two-channel (BC5) map: Z from the unit length, toward +Z.
    if (NORMAL_RG) n.z = sqrt(max(1.0 - dot(n.xy, n.xy), 0.0));
    // Internal tangent space: +Y along +v (image down). OpenGL maps store
    // green toward image-up, DirectX maps toward image-down.
    n.y = NORMAL_DX ? n.y : -n.y;
    // A map with its own mapping holds normals in its own texture axes:
    // turned into the height map's (docs/gltf.md).
    if (UV_MAPS) {
        n.xy = n.x * u.normal_frame.xy + n.y * u.normal_frame.zw;
    }
    return safe_dir(n, 1e-3);
}

// The displaced point on the view ray for depth d_eff: tangent-space length
// d*s/V.z in UV units, converted to world with this triangle's world-per-UV
// scale `wpu`. d_eff = 0 gives v_world itself.
// World units per UV unit on this triangle (from the derivatives).
float world_per_uv(vec2 dx, vec2 dy, vec3 dpx, vec3 dpy) {
    float area_w = length(cross(dpx, dpy));
    float area_uv = abs(dx.x * dy.y - dx.y * dy.x);
    return area_uv > 1e-30 ? sqrt(area_w / area_uv) : 0.0;
}

vec3 displaced_point(float d_eff, vec3 V, vec3 Vw, float wpu) {
    if (!(d_eff > 0.0)) return v_world;
    float t = u.depth_scale * d_eff / V.z * wpu;
    return v_world - Vw * t;
}

// Depth of world point P in this pass (the rasterised depth for v_world).
float pass_depth(vec3 P, float d_eff) {
    vec4 clip = pc.view_proj * vec4(P, 1.0);
    float z = clip.w > EPS ? clip.z / clip.w : gl_FragCoord.z;
    // Undisplaced (d_eff = 0): the rasterised depth, as the bump variant's.
    // Never nearer than the polygon (the declared conservative depth: the
    // module's DepthGreater becomes DepthLess for reverse-Z pipelines).
    float farther = REVERSED_DEPTH ? min(z, gl_FragCoord.z) : max(z, gl_FragCoord.z);
    return (d_eff > 0.0 && z == z) ? clamp(farther, 0.0, 1.0) : gl_FragCoord.z;
}

// The method's self-shadow ray toward tangent-space L from the hit, faded
// by w (the LOD weight).
float self_shadow(vec2 uv_hit, float d_hit, vec3 L, float lod, vec2 dx, vec2 dy, vec2 hdx,
                  vec2 hdy, float w, inout float steps) {
#if METHOD == METHOD_POM_DXSDK
    return lod < u.lod_threshold ? dxsdk_shadow(uv_hit, L, dx, dy, steps) : 1.0;
#elif METHOD == METHOD_EXACT
    return mix(1.0, exact_shadow(uv_hit, d_hit, L, steps), w);
#elif METHOD == METHOD_EXACT_SOFT
    // The soft heuristic on mip 0 (zero derivatives) from the exact hit.
    return mix(1.0, soft_shadow(uv_hit, L, 0.0, vec2(0.0), vec2(0.0), steps), w);
#else
    return mix(1.0, soft_shadow(uv_hit, L, lod, hdx, hdy, steps), w);
#endif
}

#if !SHADOW_CASTER
// Everything after the ray cast: every light's shading (with its shadow ray
// and shadow map), colour, depth and AOVs of the hit `off` (UV offset at
// the full effect) with depth `d_hit`, faded by `w`. The bump variant and
// the beyond-band path of every other variant call it with the same
// constant arguments (no offset, no depth, no steps, w = 0: no shadow
// rays), so a parallax pipeline beyond the band computes bit for bit what
// the bump pipeline computes: the draw-level LOD (docs/material.md) relies
// on it.
// `tex` sampled at `uv` (derivatives `dx`, `dy`), through mapping (m, o)
// with UV_MAPS.
vec4 sample_mapped(sampler2D tex, vec4 m, vec2 o, vec2 uv, vec2 dx, vec2 dy) {
    if (UV_MAPS) {
        return textureGrad(tex, map_uv(m, o, uv), map_d(m, dx), map_d(m, dy));
    }
    return textureGrad(tex, uv, dx, dy);
}

void finish(vec2 uv0, vec2 dx, vec2 dy, vec2 hdx, vec2 hdy, vec2 off, float d_hit, float w,
            float steps, float lod, vec2 ppd, vec3 V, vec3 Vw, mat3 to_ts, vec3 dpx, vec3 dpy) {
    // Through the band the offset (and so the depth) fades to bump mapping.
    float d_eff = d_hit * w;
    vec2 uv = uv0 + off * w;

    if (DISCARD_OUTSIDE && (any(lessThan(uv, u.uv_min)) || any(greaterThan(uv, u.uv_max)))) {
        discard;
    }

    float wpu = world_per_uv(dx, dy, dpx, dpy);
    vec3 P = displaced_point(d_eff, V, Vw, wpu);
    vec3 n = decode_normal(uv, dx, dy);
    vec4 albedo4 = HAS_ALBEDO ? sample_mapped(albedo_tex, u.albedo_uv, u.uv_offsets.xy, uv, dx, dy)
                              : vec4(0.7, 0.7, 0.7, 1.0);
    if (ALPHA_MASK && albedo4.a < u.alpha_cutoff) {
        discard;
    }
    vec3 albedo = albedo4.rgb;
    // glTF's metallic-roughness BRDF (docs/lighting.md, "Shading models"):
    // F0 from the base colour by metalness, alpha = roughness squared; the
    // surface map scales roughness and metalness and occludes the ambient.
    float metallic = u.metallic;
    float roughness = u.roughness;
    float occlusion = 1.0;
    if (METALLIC_ROUGHNESS && HAS_SURFACE) {
        vec3 s = sample_mapped(surface_tex, u.surface_uv, u.uv_offsets.zw, uv, dx, dy).rgb;
        occlusion = mix(1.0, s.r, u.emissive.w);
        roughness *= s.g;
        metallic *= s.b;
    }
    vec3 diffuse = vec3(u.ambient * occlusion);
    vec3 specular = vec3(0.0);
    vec3 f0 = mix(vec3(0.04), albedo, metallic);
    float a2 = max(roughness * roughness * roughness * roughness, 1e-6);
    float vis0 = 1.0;          // light 0's self-shadow (the visibility AOV)
    float map0 = 1.0;          // light 0's combined visibility (the debug view)
    vec3 L0 = vec3(0.0, 0.0, 1.0);
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec3 radiance;
        vec3 Lw = light_toward(i, P, radiance);
        if (Lw == vec3(0.0)) Lw = transpose(to_ts)[2];
        vec3 Lraw = to_ts * Lw;
        vec3 L = safe_dir(Lraw, -1.0);
        // Fade light that reaches below the geometric horizon instead of
        // cutting it (bump normals can face a light the polygon does not).
        float horizon = clamp(Lraw.z * 8.0 + 0.5, 0.0, 1.0);
        float ndl = max(dot(n, L), 0.0) * horizon;
        vec3 H = safe_dir(L + V, -1.0);
        float spec = u.specular * pow(max(dot(n, H), 0.0), max(u.specular_power, 1.0)) * horizon * step(0.0, ndl);
        vec3 diff_w = vec3(ndl);
        vec3 spec_w = vec3(spec);
        if (METALLIC_ROUGHNESS) {
            // π (f_diffuse + f_specular) n·L: the π keeps a rough
            // dielectric as bright as the Lambert term of the other model.
            float nl = max(dot(n, L), 0.0);
            float nv = max(dot(n, V), 1e-4);
            float nh = max(dot(n, H), 0.0);
            float vh = max(dot(V, H), 0.0);
            vec3 F = f0 + (1.0 - f0) * pow(1.0 - vh, 5.0);
            float dd = nh * nh * (a2 - 1.0) + 1.0;
            float D = a2 / (3.14159265 * dd * dd);
            float vis = 0.5 / max(nl * sqrt(nv * nv * (1.0 - a2) + a2) + nv * sqrt(nl * nl * (1.0 - a2) + a2), 1e-6);
            diff_w = (1.0 - F) * ((1.0 - metallic) * ndl);
            spec_w = F * (3.14159265 * D * vis * ndl);
            spec = max(spec_w.r, max(spec_w.g, spec_w.b));
        }
        // Skipped where the light brings nothing: out of range, outside the
        // cone, behind the polygon, or (except for the visibility AOV and
        // view) where neither its diffuse nor its specular term is lit.
        bool lit = any(greaterThan(radiance, vec3(0.0)));
        bool shows = ndl > 0.0 || spec > 0.0 || AOV == 1 || DEBUG_VIEW == 4;
        float vis = 1.0;
        if (SHADOWS && light_bit(SHADOW_MASK, i) && w > 0.0 && L.z > 0.0 && lit && shows) {
            vis = self_shadow(uv0 + off, d_hit, L, lod, dx, dy, hdx, hdy, w, steps);
        }
        float map = 1.0;
        // (The visibility view reads it where the light is behind the relief
        // normal too, so it shows the map's shadow everywhere.)
        if (light_bit(MAP_MASK, i) && lit && (ndl > 0.0 || spec > 0.0 || DEBUG_VIEW == 4)) {
            // The light ray from the hit splits in two: inside the relief
            // layer (up to where it rises above the reference plane) it is
            // the self-shadow ray's; beyond, the map's. So the map is read
            // where the ray leaves the relief: each occluder is counted by
            // one of them, never both (docs/lighting.md).
            vec3 R = P;
            if (d_eff > 0.0) {
                float rise = u.depth_scale * d_eff / max(L.z, 0.1);
                R += Lw * (rise * wpu);
            }
            // Biased along the polygon's normal: the reference plane, the
            // relief's top, is the surface around the point read.
            map = map_visibility(i, R, transpose(to_ts)[2], Lw);
        }
        float v = vis * map;
        diffuse += radiance * (diff_w * v);
        specular += radiance * (spec_w * v);
        if (i == 0) {
            vis0 = vis;
            map0 = v;
            L0 = L;
        }
    }
    vec3 emitted = u.emissive.rgb;
    if (HAS_EMISSIVE_MAP) {
        emitted *= sample_mapped(emissive_tex, u.emissive_uv, u.emissive_uv_offset.xy, uv, dx, dy).rgb;
    }
    vec3 color = tone_map(albedo * diffuse + specular + emitted);

    if (DEBUG_VIEW == 1) {
        color = mix(vec3(0.1, 0.2, 1.0), vec3(1.0, 0.3, 0.1), w) * (0.5 + 0.5 * fract(lod));
    } else if (DEBUG_VIEW == 2) {
        // Heat map: black (0 steps), blue, green, yellow, red (64 or more).
        float s = clamp(steps / 64.0, 0.0, 1.0);
        color = clamp(vec3(s * 4.0 - 2.0, 2.0 - abs(s * 4.0 - 2.0), 1.5 - s * 4.0), 0.0, 1.0)
              * min(steps, 1.0);
    } else if (DEBUG_VIEW == 3) {
        color = vec3(d_eff);
    } else if (DEBUG_VIEW == 4) {
        color = vec3(map0);
    }
    out_color = vec4(max(color, vec3(0.0)), 1.0);

#if PIXEL_DEPTH
    gl_FragDepth = pass_depth(P, d_eff);
#endif
#if AOV
    float aov[AOV_CHANNELS];
    aov[AOV_ENTRY_U] = uv0.x;
    aov[AOV_ENTRY_V] = uv0.y;
    aov[AOV_PPD_U] = ppd.x;
    aov[AOV_PPD_V] = ppd.y;
    aov[AOV_HIT_U] = uv.x;
    aov[AOV_HIT_V] = uv.y;
    aov[AOV_HIT_DEPTH] = d_eff;
    aov[AOV_VISIBILITY] = vis0;
    aov[AOV_LOD] = lod;
    aov[AOV_STEPS] = steps;
    // Coverage: a parallax material (depth_scale > 0) was shaded here.
    aov[AOV_COVERAGE] = u.depth_scale > 0.0 ? 1.0 : 0.0;
    aov[AOV_OBJECT] = u.object_id;
    aov[AOV_LIGHT_X] = L0.x;
    aov[AOV_LIGHT_Y] = L0.y;
    aov[AOV_LIGHT_Z] = L0.z;
    write_aovs(aov);
#endif
}
#endif

void main() {
    u = objects[v_object];
    // Derivatives first, in uniform control flow.
    vec2 uv0 = v_uv;
    vec2 dx = dFdx(uv0);
    vec2 dy = dFdy(uv0);
    vec3 dpx = dFdx(v_world);
    vec3 dpy = dFdy(v_world);

    // Per-pixel orthonormal frame (cast.glsl).
    CobbleFrame frame = cobble_frame(v_normal, v_tangent);
    vec3 N = frame.N;
    mat3 to_ts = frame.to_ts;

    // Toward the eye of this pass: the camera, or the light of a shadow map
    // (a direction for an orthographic one).
    vec3 to_eye = pc.eye.w > 0.5 ? pc.eye.xyz - v_world : pc.eye.xyz;
    vec3 Vw = length(to_eye) > EPS ? normalize(to_eye) : N;
    vec3 V = safe_dir(to_ts * Vw, 1e-3);

    // The method's cast (cast.glsl): LOD, sample count, search and
    // refinement.
    CobbleCast ray = cobble_cast(uv0, V, dx, dy);
    float lod = ray.lod;
    float w = ray.w;
    vec2 ppd = ray.ppd;
    vec2 hdx = ray.hdx, hdy = ray.hdy;
    float d_hit = ray.depth;
    vec2 off = ray.off;
    float steps = ray.steps;
#if SHADOW_CASTER
    // The shadow map holds the relief as the light sees it: the displaced
    // point of the ray cast from the light's side.
    float d_eff = d_hit * w;
    vec2 uv = uv0 + off * w;
    if (DISCARD_OUTSIDE && (any(lessThan(uv, u.uv_min)) || any(greaterThan(uv, u.uv_max)))) {
        discard;
    }
    // A fragment of non-finite attributes casts nothing (this also keeps
    // every input of the interface in use for the flat caster).
    if (any(isnan(v_world)) || any(isnan(v_normal)) || any(isnan(v_tangent))) {
        discard;
    }
#if PIXEL_DEPTH
    gl_FragDepth = pass_depth(displaced_point(d_eff, V, Vw, world_per_uv(dx, dy, dpx, dpy)), d_eff);
#endif
#else
    if (w > 0.0) {
        finish(uv0, dx, dy, hdx, hdy, off, d_hit, w, steps, lod, ppd, V, Vw, to_ts, dpx, dpy);
    } else {
        // Beyond the band: exactly the bump variant's call.
        finish(uv0, dx, dy, hdx, hdy, vec2(0.0), 0.0, 0.0, 0.0, lod, ppd, V, Vw, to_ts, dpx, dpy);
    }
#endif
}
