//! Every integration test of `cobble-scene` in one binary (one link, one
//! process whose tests run in parallel). Each module is one file of this
//! directory; its header says what it checks. Run one file's tests with
//! `cargo test -p cobble-scene --test suite <file>::`.

mod animation;
mod dynamic;
mod fuzz;
mod gltf;
mod gltf_errors;
mod layers;
mod lights;
mod load;
#[path = "../../cobble-vk/tests/reader.rs"]
mod reader;
mod reliability;
mod validate;
