// texel.glsl: integer texel addressing, shared by every shader that
// fetches texels itself (texelFetch): repeat wraps p into [0, size) (also
// for negative p), clamp clamps it to the edge texel.

#ifndef TEXEL_GLSL
#define TEXEL_GLSL

ivec2 texel_address(ivec2 p, ivec2 size, bool wrap) {
    return wrap ? (p % size + size) % size : clamp(p, ivec2(0), size - 1);
}

#endif
