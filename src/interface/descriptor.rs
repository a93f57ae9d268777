// What a reflected set-0 binding holds: the one definition that build.rs
// (`src/interface/reflect.rs`, which writes `Descriptor::…` into the
// generated `shaders.rs`) and the crate (`src/shaders.rs`) both include.

/// What a reflected set-0 binding holds.
#[allow(dead_code)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Descriptor {
    /// A combined image sampler.
    Sampled,
    /// A storage image.
    StorageImage,
    /// A uniform buffer.
    UniformBuffer,
    /// A storage buffer.
    StorageBuffer,
}
