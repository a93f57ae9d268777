// common.glsl: what the material stages share: the generated interface
// (src/interface/table.rs; a unit test reflects every compiled variant's
// blocks, bindings and constants and checks them against the Rust side)
// and texel addressing.

#ifndef COMMON_GLSL
#define COMMON_GLSL

// The push constants `Pass` (what one pass draws from: the camera for the
// colour pass, a light's shadow-map view for the caster pass), the uniform
// block `Uniforms` (instance `u`, mirrored by `MaterialUniforms`), every
// set-0 binding and every specialization constant of the material
// pipelines are declared by the header build.rs generates from
// src/interface/table.rs; nothing here repeats a binding number or an id.
// Included by an engine's own shader (glsl/cobble.glsl: COBBLE_LIBRARY),
// the library's header instead: the block and the constants, no bindings.
#ifdef COBBLE_LIBRARY
#include "interface_library.glsl"
#else
#include "interface_material.glsl"
#endif

// Addressing of texel p of a level of `size` texels: wrapped (repeat) or
// clamped to [0, size). Shared by every shader that fetches texels.
#include "texel.glsl"

#endif
