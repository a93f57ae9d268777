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

/// A fresh, empty directory `name` of the test file `file` under the
/// build's temporary directory.
pub fn fresh_dir(file: &str, name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(file)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
