// cobble.glsl: cobble's ray cast for an engine's own shaders
// (docs/shader-library.md). The same code as cobble's material shader
// (pom.glsl, cast.glsl), with the interface generated from the same table
// (interface_library.glsl).
//
// Contract. Before `#include "cobble.glsl"` (include paths: cobble's glsl/):
//   - declare `uniform sampler2D height_tex;` (the height map with its
//     mips, r = height, white = the reference plane; trilinear, addressed
//     per axis as ADDRESSING says) and `uniform sampler2D maxmip_tex;` (the exact
//     methods' max pyramid; any sampler for the others);
//   - optionally define METHOD (METHOD_POM_SECANT by default) and any of the
//     material pipelines' constants (HEIGHT_IS_DEPTH, PACKED, ADDRESSING, ...) to
//     a constant expression.
// Then, per pixel: fill the global `u` (depth_scale, n_min, n_max,
// lod_threshold, lod_band, tex_size, shadow_softening), take the UV
// gradients in uniform control flow, and call
//   CobbleFrame f = cobble_frame(normal, tangent);       // world -> tangent
//   vec3 V = safe_dir(f.to_ts * to_eye, 1e-3);           // toward the eye
//   CobbleCast c = cobble_cast(uv, V, dFdx(uv), dFdy(uv));
// The hit is uv + c.off * c.w at depth c.depth * c.w (c.steps height samples).

#ifndef COBBLE_GLSL
#define COBBLE_GLSL

#define COBBLE_LIBRARY 1
#include "cast.glsl"

#endif
