//! Embedded SPIR-V (compiled by `build.rs` from `glsl/`) and the reflected
//! set-0 bindings of each module.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// One compiled variant of `glsl/material.frag`.
pub struct Variant {
    /// The `METHOD` value: the method's row in the method table
    /// (see [`crate::Method::index`]).
    pub method: u32,
    /// Whether the variant writes the displaced depth (`PIXEL_DEPTH`).
    pub pixel_depth: bool,
    /// Whether the variant writes the AOVs to colour attachments 1..4 (`AOV`).
    pub aov: bool,
    /// Whether the variant is a shadow-map caster (`SHADOW_CASTER`: depth
    /// only, no colour output; docs/lighting.md).
    pub caster: bool,
    /// The SPIR-V module as little-endian bytes (see [`words`]).
    pub spirv: &'static [u8],
    /// Reflected set-0 bindings: (binding, kind) with kind 0 sampled,
    /// 1 storage image, 2 uniform buffer.
    pub bindings: &'static [(u32, u8)],
    /// Reflected members of the uniform block: (name, std140 offset).
    pub uniforms: &'static [(&'static str, u32)],
}

/// Decodes embedded SPIR-V bytes into aligned words.
pub fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
