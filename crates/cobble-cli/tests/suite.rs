//! Every integration test of the `cobble` command in one binary (one link,
//! one process whose tests run in parallel; most of them run the built
//! `cobble` binary). Each module is one file of this directory; its header
//! says what it checks; `common` runs the command (with a pipeline cache
//! directory of the tests' own). Run one file's tests with
//! `cargo test -p cobble-cli --test suite <file>::`.

mod common;

mod accuracy;
mod animation;
mod bad_input;
mod cli;
mod fuzz;
mod info_memory;
mod objects;
mod outputs;
mod pipeline_cache;
mod timings;
mod view;
