//! Shared by the command's tests: how they run `cobble`.

use std::path::PathBuf;
use std::process::Command;

/// The pipeline cache directory every test run of `cobble` uses (under
/// the build's temporary directory: a test never touches the user's
/// cache).
pub fn cache_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pipeline-cache")
}

/// `cobble` as built for these tests, its pipeline cache in
/// [`cache_dir`].
pub fn cobble() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cobble"));
    c.env("COBBLE_CACHE_DIR", cache_dir());
    c
}
