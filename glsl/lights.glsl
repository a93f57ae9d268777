// lights.glsl: the frame's lights (the `Lights` block of the generated
// interface), their falloff and cone, the shadow-map lookup and the tone
// map. See docs/lighting.md.

#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL

#include "common.glsl"

// The block `Lights` (instance `lights`, mirrored by `LightUniforms`), its
// `LightData` struct, MAX_LIGHTS, MAX_TILES and the `shadow_atlas`
// binding come from the generated interface header (via common.glsl).

bool light_bit(int mask, int i) {
    return ((mask >> i) & 1) != 0;
}

// Direction toward light `i` from world point `P` (zero when the light sits
// on P) and the radiance arriving there: colour * intensity, times, for
// point and spot lights, the inverse square, a window that takes it
// smoothly to zero at the range, and the cone.
vec3 light_toward(int i, vec3 P, out vec3 radiance) {
    LightData l = lights.light[i];
    radiance = l.radiance.rgb;
    if (!light_bit(POINT_MASK, i) && !light_bit(SPOT_MASK, i)) {
        return l.direction.xyz;
    }
    vec3 to = l.position.xyz - P;
    float d2 = dot(to, to);
    float d = sqrt(d2);
    vec3 Lw = d > 1e-6 ? to / d : vec3(0.0);
    float x = min(d / l.direction.w, 1.0);
    float x2 = x * x;
    float window = (1.0 - x2 * x2) * (1.0 - x2 * x2);
    // 1e-4: a light closer than 1 cm is as bright as at 1 cm (finite).
    float falloff = window / max(d2, 1e-4);
    if (light_bit(SPOT_MASK, i)) {
        float c = clamp((dot(-Lw, l.direction.xyz) - l.cone.x) * l.cone.y, 0.0, 1.0);
        falloff *= c * c * (3.0 - 2.0 * c);
    }
    radiance *= falloff;
    return Lw;
}

// Visibility of light `i` from the shadow map at world point `P` on a
// surface of world normal `n`, with direction `Lw` toward the light: the
// tile (a directional light's cascade by view depth, a spot's only tile),
// the point offset along the normal (scaled by sin of the light's angle to
// it) and toward the light (a constant plus a slope term, tan of that
// angle, clamped), by texel multiples (docs/lighting.md, "Bias"), then a
// PCF kernel of 3 x 3 bilinear comparisons one texel apart (a 4 x 4 texel
// tent). Outside every tile: 1.
float map_visibility(int i, vec3 P, vec3 n, vec3 Lw) {
    LightData l = lights.light[i];
    int tile = int(l.radiance.w);
    int tiles = int(l.cone.z);
    if (tiles > 1) {
        float z = dot(P - lights.camera.xyz, lights.forward.xyz);
        int k = 0;
        for (int c = 0; c < 3; ++c) {
            if (c < tiles - 1 && z > lights.cascade_far[c]) k = c + 1;
        }
        if (z > lights.cascade_far[tiles - 1]) return 1.0;
        tile += k;
    }
    vec4 tx = lights.tile_texel[tile];
    float texel = tx.x;
    if (tx.y > 0.5) {
        texel *= length(l.position.xyz - P);
    }
    float ndl = clamp(dot(n, Lw), 0.0, 1.0);
    float sin_nl = sqrt(max(1.0 - ndl * ndl, 0.0));
    float tan_nl = min(sin_nl / max(ndl, 1e-3), 10.0);
    vec3 Q = P + n * (lights.bias.x * texel * sin_nl)
           + Lw * ((lights.bias.y + lights.bias.w * tan_nl) * texel);
    vec4 c = lights.tile_matrix[tile] * vec4(Q, 1.0);
    if (!(c.w > 1e-6)) return 1.0;
    vec3 s = c.xyz / c.w;
    vec4 r = lights.tile_rect[tile];
    if (any(lessThan(s.xy, r.xy)) || any(greaterThan(s.xy, r.zw)) || s.z >= 1.0) return 1.0;
    float at = lights.forward.w;
    vec2 lo = r.xy + 0.5 * at, hi = r.zw - 0.5 * at;
    float rad = lights.bias.z * at;
    float sum = 0.0;
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            vec2 uv = clamp(s.xy + vec2(x, y) * rad, lo, hi);
            sum += textureLod(shadow_atlas, vec3(uv, max(s.z, 0.0)), 0.0);
        }
    }
    return sum / 9.0;
}

// Exposure and the tone map (docs/lighting.md): identity up to the knee
// k = 0.8, then an exponential shoulder, C1 at the knee, that approaches 1;
// so a scene that stayed below the knee keeps its look and several lights
// roll off instead of clipping. A float target (LINEAR_OUTPUT) keeps the
// exposed linear radiance.
vec3 tone_map(vec3 c) {
    vec3 x = max(c * lights.camera.w, vec3(0.0));
    if (LINEAR_OUTPUT) return x;
    const float k = 0.8;
    vec3 shoulder = k + (1.0 - k) * (1.0 - exp(-(x - k) / (1.0 - k)));
    return mix(x, shoulder, greaterThan(x, vec3(k)));
}

#endif
