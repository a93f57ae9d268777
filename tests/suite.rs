//! Every integration test of `cobble` in one binary: one link of the
//! renderer and its dependencies instead of one per file, and one process in
//! which the tests of all files run in parallel. Each module is one file of
//! this directory (its header says what it checks); `common` holds the
//! shared helpers. Run one file's tests with
//! `cargo test --test suite <file>::`.

mod common;

mod alpha;
mod animation;
mod camera;
mod compressed;
mod cycles;
mod dynamic;
mod edit;
mod engine;
mod exact;
mod filter;
mod frames;
mod function_length;
mod layers;
mod lean;
mod library;
mod lighting;
mod lod_draw;
mod material;
mod packed;
mod pipeline_cache;
#[path = "../crates/cobble-vk/tests/reader.rs"]
mod reader;
mod render;
mod shading;
mod skinning;
mod skip_bound;
mod texfiles;
mod zoo;
