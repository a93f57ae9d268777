// texel.glsl: integer texel addressing, shared by every shader that
// fetches texels itself (texelFetch), per axis: repeat wraps p into
// [0, size) (also for negative p), clamp clamps it to the edge texel,
// mirror repeats every other copy flipped (cobble_scene::Wrap::texel).

#ifndef TEXEL_GLSL
#define TEXEL_GLSL

// One axis: mode 0 clamp, 1 repeat, 2 mirror (every other copy flipped).
int texel_address1(int p, int n, int mode) {
    if (mode == 1) return (p % n + n) % n;
    if (mode == 2) {
        int m = (p % (2 * n) + 2 * n) % (2 * n);
        return m < n ? m : 2 * n - 1 - m;
    }
    return clamp(p, 0, n - 1);
}

// `modes`: u's mode | v's mode << 2 (cobble_scene::Addressing::code).
ivec2 texel_address(ivec2 p, ivec2 size, int modes) {
    return ivec2(texel_address1(p.x, size.x, modes & 3), texel_address1(p.y, size.y, (modes >> 2) & 3));
}

#endif
