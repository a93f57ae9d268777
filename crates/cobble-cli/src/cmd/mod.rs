//! One module per subcommand, each owning its arguments (a `clap::Args`
//! struct) and its `run`; and what several of them share: the scene
//! argument (a file, or a built-in scene by name).
//!
//! Invariant: a subcommand opens the GPU only through `crate::gpu::Gpu`
//! and reports bad input only as `crate::error::InputError` (or a
//! library error of an input kind), never by choosing an exit status.

pub mod bench;
pub mod evaluate;
pub mod info;
pub mod render;
pub mod view;

use anyhow::bail;
use cobble::scene::Scene;

use crate::error::input;

/// The scene file, or the built-in scene `builtin` without one.
fn load_or_builtin(path: Option<&std::path::Path>, builtin: &str) -> anyhow::Result<Scene> {
    Ok(match (path, builtin) {
        (Some(p), _) => cobble::scene::load_scene(p)?,
        (None, "sidewalk") => Scene::sidewalk(),
        (None, "plane") => Scene::plane(),
        (None, other) => bail!(input(format!(
            "--builtin: unknown scene `{other}` (expected sidewalk or plane)"
        ))),
    })
}

/// Prints the scene's load notes on stderr.
fn print_notes(scene: &Scene) {
    for n in &scene.notes {
        eprintln!("note: {n}");
    }
}
