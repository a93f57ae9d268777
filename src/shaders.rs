//! Embedded SPIR-V (compiled by `build.rs` from `glsl/`) and what each
//! module was reflected to use: set-0 bindings, block offsets and
//! specialization constants.

// The reflection data (`MODULES`, each module's bindings) is read by the
// interface tests (`src/interface/mod.rs`), the SPIR-V by the pipelines.
#[allow(dead_code)]
mod generated {
    use super::{Descriptor, Module, Variant};
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}
pub use generated::*;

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
    /// Reflected set-0 bindings (the interface tests read them).
    #[allow(dead_code)]
    pub bindings: &'static [(u32, Descriptor)],
    /// (word index, new word) pairs that turn the module's conservative
    /// depth `DepthGreater` into `DepthLess` for reverse-Z (build.rs
    /// finds them with rspirv); empty where the variant writes no depth.
    pub reverse_z: &'static [(u32, u32)],
}

#[path = "interface/descriptor.rs"]
mod descriptor;
pub use descriptor::Descriptor;

/// One compiled SPIR-V module, reflected (checked against the interface
/// table by `crate::interface`'s tests).
#[allow(dead_code)]
pub struct Module {
    /// The `glsl/` stage file.
    pub file: &'static str,
    /// The compiled variant's name.
    pub name: &'static str,
    /// The SPIR-V module as little-endian bytes.
    pub spirv: &'static [u8],
    /// Set-0 bindings: (binding, what it holds).
    pub bindings: &'static [(u32, Descriptor)],
    /// Uniform blocks and storage buffers' element structs (keyed by
    /// binding) and the push-constant block (keyed `u32::MAX`): member
    /// offsets in member order.
    pub blocks: &'static [(u32, &'static [u32])],
    /// (binding, array stride in bytes) of every storage buffer's array.
    pub strides: &'static [(u32, u32)],
    /// Specialization constant ids declared.
    pub specs: &'static [u32],
}

/// Decodes embedded SPIR-V bytes into aligned words.
pub fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
