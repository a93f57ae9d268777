//! The `cobble` command: `info`, `render`, `bench` and `evaluate`. It
//! parses arguments, loads scenes through `cobble-scene`, drives `cobble`'s
//! renderer and writes files; it holds no rendering logic.
//!
//! Exit codes: 0 success; 1 validation messages (with `--validation`) or a
//! failure while rendering; 2 usage errors, bad input and a missing Vulkan
//! driver.
//!
//! This file only parses and dispatches: each subcommand lives in `cmd`,
//! every one reaches the GPU through `gpu::Gpu`, and the status of a
//! failure is chosen in `error::exit_status` from the error's kinds.

mod args;
mod cmd;
mod error;
mod frames;
mod gpu;
mod output;
mod pipeline_disk;

use std::process::ExitCode;
use std::sync::Arc;

use clap::{Parser, Subcommand};
use cobble::vk::{InstanceDesc, ValidationLog};

#[derive(Parser)]
#[command(
    name = "cobble",
    version,
    about = "Practical dynamic parallax occlusion mapping on Vulkan"
)]
struct Cli {
    /// Enable the Vulkan validation layer with synchronization validation
    /// (also COBBLE_VALIDATION=1); any message makes the exit status 1.
    #[arg(long, global = true)]
    validation: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List Vulkan devices, their features and memory; with a scene, the
    /// GPU memory of each of its materials.
    Info(cmd::info::Args),
    /// Sweep methods × sample counts × hard cases: GPU time against
    /// error measured by the exact reference.
    Bench(cmd::bench::Args),
    /// Error metrics of an AOV EXR (from `render --aov`) against the exact
    /// reference, for the scene's first object.
    Evaluate(cmd::evaluate::Args),
    /// Open the desktop viewer (docs/viewer.md): orbit/fly camera, light
    /// drag, a parameter panel, animation playback, GPU timings.
    View(cmd::view::Args),
    /// Render a scene offscreen to a PNG.
    Render(cmd::render::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let mut desc = InstanceDesc::from_env();
    desc.validation |= cli.validation;
    let mut log: Option<Arc<ValidationLog>> = None;
    let result = run(&cli, &desc, &mut log);
    let mut code = match &result {
        Ok(()) => 0u8,
        Err(e) => {
            eprintln!("error: {e:#}");
            error::exit_status(e)
        }
    };
    if desc.validation {
        if let Some(log) = log {
            let (errors, warnings) = log.counts();
            if errors + warnings > 0 {
                eprintln!("{}", log.report());
                code = code.max(1);
            }
            eprintln!("validation: {errors} errors, {warnings} warnings");
        }
    }
    ExitCode::from(code)
}

/// Runs the subcommand; the instance's validation log goes to `log`.
fn run(cli: &Cli, desc: &InstanceDesc, log: &mut Option<Arc<ValidationLog>>) -> anyhow::Result<()> {
    match &cli.command {
        Command::Info(args) => cmd::info::run(args, desc, log),
        Command::Bench(args) => cmd::bench::run(args, desc, log),
        Command::Evaluate(args) => cmd::evaluate::run(args),
        Command::View(args) => cmd::view::run(args, desc, log),
        Command::Render(args) => cmd::render::run(args, desc, log),
    }
}
