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

const int MAX_STEPS = 256;
const float EPS = 1e-6;

// Surface depth (1 - height) at uv.
float surface_depth(vec2 uv, vec2 dx, vec2 dy) {
    vec4 s = textureGrad(height_tex, uv, dx, dy);
    float t = PACKED ? s.a : s.r;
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
//   REFINE_EXACT    no linear search: the exact tier's view ray is
//                   `exact_cast` (below), not `ray_cast` below
#define REFINE_CHORD 0
#define REFINE_NONE 1
#define REFINE_BINARY 2
#define REFINE_ILLINOIS 3
#define REFINE_EXACT 4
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
    for (int k = 1; k <= SHADOW_TAPS_MAX_RANGE_MAX; ++k) {
        if (k > taps) break;
        float f = float(k) / float(taps);
        float ray_d = d0 * (1.0 - f);
        float s = surface_depth(uv_hit + travel * f, dx, dy);
        steps += 1.0;
        float above = (ray_d - s) * u.depth_scale;      // UV units, > 0 blocks
        excess = max(excess, above / (f * ray_len));
        // Fully occluded: the visibility is 0 whatever the remaining taps.
        if (excess >= r) break;
    }
    return 1.0 - smoothstep(-r, r, excess);
}

// ---------------------------------------------------------------------------
// The exact tier (METHOD_EXACT, METHOD_EXACT_SOFT): the first hit on the
// bilinear mip-0 field, found by a traversal of the max-height pyramid
// (glsl/maxmip.comp) in lattice space X = u W - 1/2 (texel centres at
// integers; cell (i, j) is the square [i, i+1] x [j, j+1]) and, per leaf
// cell, the exact ray-bilinear-patch solve. See docs/material.md,
// "The exact tier".
#if METHOD == METHOD_EXACT || METHOD == METHOD_EXACT_SOFT
#define EXACT_TIER 1

// Traversal iterations (node visits) one ray may take; reaching it is a
// defined fallback (see exact_cast), counted in `steps`.
const int EXACT_MAX_ITERS = 1024;

// p in [0, size) by the material's addressing per axis (repeat, clamp,
// mirror).
ivec2 address(ivec2 p, ivec2 size) {
    return texel_address(p, size, ADDRESSING);
}

// Height (white = top) of texel p of mip 0 under the material's addressing.
float texel_height(ivec2 p, ivec2 size) {
    vec4 s = texelFetch(height_tex, address(p, size), 0);
    float t = PACKED ? s.a : s.r;
    return HEIGHT_IS_DEPTH ? 1.0 - t : t;
}

// floor(c / 2^l) for negative c too (no reliance on >> sign-extending).
ivec2 floor_shift(ivec2 c, int l) {
    return ivec2(c.x >= 0 ? c.x >> l : ~((~c.x) >> l), c.y >= 0 ? c.y >> l : ~((~c.y) >> l));
}

// The cell the ray at lattice point P enters, moving along D: on a cell
// boundary it is the one ahead (floor for D >= 0, ceil - 1 for D < 0); and
// never behind `cell` (the cell stays monotonic along D, so the traversal
// cannot step back), clamped into the node [lo, lo + span).
ivec2 cell_ahead(vec2 P, vec2 D, ivec2 cell, ivec2 lo, int span) {
    ivec2 c = ivec2(D.x >= 0.0 ? floor(P.x) : ceil(P.x) - 1.0,
                    D.y >= 0.0 ? floor(P.y) : ceil(P.y) - 1.0);
    c = ivec2(D.x >= 0.0 ? max(c.x, cell.x) : min(c.x, cell.x),
              D.y >= 0.0 ? max(c.y, cell.y) : min(c.y, cell.y));
    return clamp(c, lo, lo + span - 1);
}

// The cell just past node [lo, lo + span) where the ray leaves it at P:
// across the x face when `x_first` (it reaches that face first), else the
// y face; the other coordinate is the cell ahead at P.
ivec2 cell_beyond(vec2 P, vec2 D, ivec2 cell, ivec2 lo, int span, bool x_first) {
    ivec2 c = cell_ahead(P, D, cell, lo, span);
    if (x_first) {
        return ivec2(D.x >= 0.0 ? lo.x + span : lo.x - 1, c.y);
    }
    return ivec2(c.x, D.y >= 0.0 ? lo.y + span : lo.y - 1);
}

// Max height over the cells of node `node` at pyramid level `level`.
// Repeat wraps the node index (level sizes divide the map's exactly);
// clamp clamps it to the edge node, which holds the edge texels every
// cell beyond the domain takes its corners from (conservative).
float node_max(ivec2 node, int level) {
    // Level sizes halve exactly (the pyramid stops where they would not).
    // (Derived from level 0: lavapipe's textureSize with a non-constant
    // lod answered level 0's size.)
    ivec2 n = max(textureSize(maxmip_tex, 0) >> level, ivec2(1));
    // A mirrored copy's cells are not the pyramid's nodes (the cell at
    // each seam is new): beyond the domain on a mirrored axis no node is
    // skipped, the cells there are solved from their mirrored texels.
    bvec2 mirrored = bvec2(((ADDRESSING & 3) == 2), (((ADDRESSING >> 2) & 3) == 2));
    bvec2 outside = bvec2(node.x < 0 || node.x >= n.x, node.y < 0 || node.y >= n.y);
    if (any(bvec2(mirrored.x && outside.x, mirrored.y && outside.y))) return 1.0;
    return texelFetch(maxmip_tex, address(node, n), level).r;
}

// The bilinear patch of cell `cell` along the ray P(t) = P0 + D t, from
// t = ta: height a + b s + c s^2 with s = t - ta.
vec3 patch_along(ivec2 cell, ivec2 size, vec2 P0, vec2 D, float ta) {
    float h00 = texel_height(cell, size);
    float h10 = texel_height(cell + ivec2(1, 0), size);
    float h01 = texel_height(cell + ivec2(0, 1), size);
    float h11 = texel_height(cell + ivec2(1, 1), size);
    float bx = h10 - h00, by = h01 - h00, bxy = h00 - h10 - h01 + h11;
    vec2 xa = clamp(P0 + D * ta - vec2(cell), 0.0, 1.0);
    float a = h00 + bx * xa.x + by * xa.y + bxy * xa.x * xa.y;
    float b = bx * D.x + by * D.y + bxy * (xa.x * D.y + xa.y * D.x);
    float c = bxy * D.x * D.y;
    return vec3(a, b, c);
}

// Smallest root in [0, smax] of A s^2 + B s + C with C < 0, solved without
// cancellation (q = -(B + sign(B) sqrt(disc)) / 2; roots q/A and C/q);
// -1 when there is none.
float first_root(float A, float B, float C, float smax) {
    float tol = 1e-6 * (1.0 + smax);
    float lo, hi;
    if (abs(A) <= 1e-30) {
        if (B <= 0.0) return -1.0;
        lo = hi = -C / B;
    } else {
        float disc = B * B - 4.0 * A * C;
        if (disc < 0.0) return -1.0;
        float q = -0.5 * (B + (B >= 0.0 ? sqrt(disc) : -sqrt(disc)));
        float r1 = q / A;
        float r2 = q != 0.0 ? C / q : r1;
        lo = min(r1, r2);
        hi = max(r1, r2);
    }
    if (lo >= -tol && lo <= smax + tol) return clamp(lo, 0.0, smax);
    if (hi >= -tol && hi <= smax + tol) return clamp(hi, 0.0, smax);
    return -1.0;
}

// The level a traversal starts at: the smallest whose nodes span the ray's
// extent `cells` (in cells, the larger axis) — one more than log2 of it —
// so a short ray does not descend from the root first. Any start level is
// correct (the node holding the start cell is visited, exits ascend).
int start_level(float cells, int top) {
    return clamp(int(ceil(log2(max(cells, 1.0)))) + 1, 0, top);
}

// One node of a traversal: the node at `level` holding `cell`, its first
// level-0 cell `lo` and side `span`, its max height `m`, and the ray
// parameters `tex`, `tey` where P0 + D t reaches its far x and y faces.
struct Node {
    ivec2 lo;
    int span;
    float m;
    float tex;
    float tey;
};

Node visit_node(ivec2 cell, int level, vec2 P0, vec2 D) {
    Node n;
    ivec2 node = floor_shift(cell, level);
    n.span = 1 << level;
    n.lo = node * n.span;
    n.m = node_max(node, level);
    vec2 bound = vec2(D.x >= 0.0 ? n.lo.x + n.span : n.lo.x, D.y >= 0.0 ? n.lo.y + n.span : n.lo.y);
    n.tex = D.x != 0.0 ? (bound.x - P0.x) / D.x : 1e30;
    n.tey = D.y != 0.0 ? (bound.y - P0.y) / D.y : 1e30;
    return n;
}

// Leaves node `n` at ray parameter t: the cell just past it, one level up.
void leave_node(Node n, vec2 P0, vec2 D, float t, int top, inout ivec2 cell, inout int level) {
    cell = cell_beyond(P0 + D * t, D, cell, n.lo, n.span, n.tex <= n.tey);
    level = min(level + 1, top);
}

struct ExactHit {
    float depth;  // d at the hit
    float steps;  // traversal iterations (node visits)
};

// The exact first hit of the view ray entering at uv0 with offset p (UV
// per unit depth): the smallest d in [0, 1] with d >= 1 - H(uv0 + p d), H
// the bilinear mip-0 field. A node of max height m can hold a hit only
// where the ray is at least 1 - m deep: if the ray leaves it before that,
// it is skipped (advance to its exit, ascend one level); else the ray
// advances to depth 1 - m and descends. Leaving a node steps the level-0
// cell by an exact integer on the exit axis (the other axis clamped into
// the node), so every exit makes progress. Past EXACT_MAX_ITERS the
// answer is the depth reached (a lower bound: the ray is proved above the
// surface up to it) and `steps` equals the cap.
ExactHit exact_cast(vec2 uv0, vec2 p) {
    ivec2 size = textureSize(height_tex, 0);
    vec2 fs = vec2(size);
    vec2 P0 = uv0 * fs - 0.5;
    vec2 D = p * fs;
    int top = textureQueryLevels(maxmip_tex) - 1;
    ExactHit r;
    r.steps = 0.0;
    r.depth = 0.0;
    float k = max(max(abs(D.x), abs(D.y)), 1.0);   // s scale: sigma = s k
    ivec2 cell = ivec2(floor(P0));
    int level = start_level(k, top);
    float t = 0.0;
    for (int it = 0; it < EXACT_MAX_ITERS; ++it) {
        r.steps += 1.0;
        Node n = visit_node(cell, level, P0, D);
        float t_exit = max(min(n.tex, n.tey), t);
        float t_need = 1.0 - n.m;              // the ray reaches the node's top
        if (t_need <= t_exit + 1e-6 * (1.0 + t_exit)) {
            if (level > 0) {
                // Advance to the node's top (the cell kept if t does not move).
                if (t_need > t) {
                    t = min(t_need, t_exit);
                    cell = cell_ahead(P0 + D * t, D, cell, n.lo, n.span);
                }
                level -= 1;
                continue;
            }
            float t_end = min(t_exit, 1.0);
            vec3 q = patch_along(cell, size, P0, D, t);
            float f0 = q.x + t - 1.0;        // f(t) = t - 1 + H: >= 0 at or below
            if (f0 >= 0.0) {
                r.depth = t;
                return r;
            }
            float sm = (t_end - t) * k;
            float s = first_root(q.z / (k * k), (q.y + 1.0) / k, f0, sm);
            if (s >= 0.0) {
                r.depth = t + s / k;
                return r;
            }
            // A crossing lost to rounding at the segment's end.
            float se = t_end - t;
            if (t_end >= 1.0 || q.x + (q.y + q.z * se) * se + t_end - 1.0 >= 0.0) {
                r.depth = t_end;
                return r;
            }
        }
        if (t_exit >= 1.0) {
            // f(1) >= 0 always (H >= 0): the hit is at most 1.
            r.depth = 1.0;
            return r;
        }
        t = t_exit;
        leave_node(n, P0, D, t, top, cell, level);
    }
    r.depth = t;
    return r;
}

// Exact hard visibility of the light from the surface point at uv_hit and
// depth d0, by the same traversal along the light ray (it rises by L.z:
// depth d0 - tau after tau units of depth, at lattice P + Dl tau with
// Dl = depth_scale L.xy / L.z per unit). The ray is lowest where it enters
// a node, so a node whose max height is below the ray there is skipped;
// a leaf blocks when the patch rises above the ray anywhere on the
// segment (endpoints and the interior extremum of the quadratic). The
// receiver itself is excluded by a tolerance of 2e-5 in height. At the
// iteration cap the light counts as visible (and `steps` holds the cap).
float exact_shadow(vec2 uv_hit, float d0, vec3 L, inout float steps) {
    if (d0 <= 1e-6) return 1.0;
    if (L.z <= 0.0) return 0.0;
    ivec2 size = textureSize(height_tex, 0);
    vec2 fs = vec2(size);
    vec2 P0 = uv_hit * fs - 0.5;
    vec2 D = u.depth_scale * L.xy / max(L.z, 1e-4) * fs;
    int top = textureQueryLevels(maxmip_tex) - 1;
    const float tol = 2e-5;
    ivec2 cell = ivec2(floor(P0));
    int level = start_level(max(abs(D.x), abs(D.y)) * d0, top);
    float t = 0.0;
    for (int it = 0; it < EXACT_MAX_ITERS; ++it) {
        steps += 1.0;
        Node n = visit_node(cell, level, P0, D);
        float t_exit = min(max(min(n.tex, n.tey), t), d0);
        float ray_h = 1.0 - d0 + t;          // the ray's height at the entry
        if (n.m > ray_h + tol) {
            if (level > 0) {
                level -= 1;
                continue;
            }
            // g(s) = H(s) - (1 - d0 + t + s) on s in [0, len].
            vec3 q = patch_along(cell, size, P0, D, t);
            float len = t_exit - t;
            float g0 = q.x - ray_h;
            float g1 = q.x + (q.y + q.z * len) * len - ray_h - len;
            float g = max(g0, g1);
            if (q.z != 0.0) {
                float s = -(q.y - 1.0) / (2.0 * q.z);
                if (s > 0.0 && s < len) g = max(g, q.x + (q.y + q.z * s) * s - ray_h - s);
            }
            // The receiver's own point (g0 = 0 up to rounding) stays below tol.
            if (g > tol) return 0.0;
        }
        if (t_exit >= d0) return 1.0;        // left the relief
        t = t_exit;
        leave_node(n, P0, D, t, top, cell, level);
    }
    return 1.0;
}
#endif

#endif
