//! Embedded SPIR-V (compiled by `build.rs` from `glsl/`) and the reflected
//! set-0 bindings of each module.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// Decodes embedded SPIR-V bytes into aligned words.
pub fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
