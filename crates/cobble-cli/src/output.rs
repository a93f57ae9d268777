//! Writing outputs, all or nothing: every output path is checked before any
//! work (not a directory, its directory exists and takes a new file), each
//! file is written to a temporary sibling, and [`Staged::commit`] renames
//! them all only when everything succeeded. Dropping a [`Staged`] set that
//! was not committed removes its temporary files, so an error anywhere
//! leaves nothing behind.

use std::path::{Path, PathBuf};

use anyhow::Context;
use cobble::Aov;

/// Checks that `path` ends in `.ext` (case-insensitive).
pub fn check_extension(path: &Path, ext: &str) -> Result<(), String> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => Err(format!("{} must end in .{ext}", path.display())),
    }
}

/// The directory a relative or absolute file path lives in.
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Checks, before any work, that a file can be created at `path` (given as
/// `flag`): it is not a directory, its directory exists, and a file can be
/// created there (tried with a probe that is removed again).
pub fn check_writable(path: &Path, flag: &str) -> Result<(), String> {
    let err = |reason: String| format!("{flag}: {}: {reason}", path.display());
    if path.as_os_str().is_empty() {
        return Err(err("the path is empty".into()));
    }
    if path.is_dir() {
        return Err(err("is a directory".into()));
    }
    let dir = parent_of(path);
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(err(format!("{} is not a directory", dir.display()))),
        Err(e) => return Err(err(format!("directory {}: {e}", dir.display()))),
    }
    let probe = temp_path(path);
    std::fs::File::create(&probe).map_err(|e| err(format!("cannot create a file there: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Checks that `dir` (given as `flag`) is a directory that exists or can be
/// created: the nearest existing ancestor is a directory, and `dir` is not
/// a file.
pub fn check_dir_creatable(dir: &Path, flag: &str) -> Result<(), String> {
    let err = |reason: String| format!("{flag}: {}: {reason}", dir.display());
    let mut p = dir;
    loop {
        match std::fs::metadata(p) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => return Err(err(format!("{} is not a directory", p.display()))),
            Err(_) => match p.parent() {
                Some(up) if !up.as_os_str().is_empty() => p = up,
                _ => return Ok(()),
            },
        }
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(".partial");
    path.with_file_name(name)
}

/// Output files written to temporary siblings, renamed together by
/// [`Staged::commit`]; removed if dropped uncommitted.
#[derive(Default)]
pub struct Staged {
    files: Vec<(PathBuf, PathBuf)>,
}

impl Staged {
    /// Writes one output through `write` (which receives the temporary
    /// path) and stages it for `path`.
    fn stage(
        &mut self,
        path: &Path,
        write: impl FnOnce(&Path) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let tmp = temp_path(path);
        self.files.push((tmp.clone(), path.to_path_buf()));
        write(&tmp).with_context(|| format!("{}: cannot write", path.display()))
    }

    /// Stages sRGB RGBA8 pixels as a PNG at `path`.
    pub fn png(&mut self, path: &Path, w: u32, h: u32, rgba: &[u8]) -> anyhow::Result<()> {
        let img = image::RgbaImage::from_raw(w, h, rgba.to_vec()).context("frame size mismatch")?;
        self.stage(path, |tmp| {
            Ok(img.save_with_format(tmp, image::ImageFormat::Png)?)
        })
    }

    /// Stages the AOVs as a float EXR with one named channel each (the
    /// format is `cobble_scene::aov`'s).
    pub fn aov_exr(&mut self, path: &Path, aov: &Aov) -> anyhow::Result<()> {
        self.stage(path, |tmp| Ok(aov.write_exr(tmp)?))
    }

    /// Stages a text file.
    pub fn text(&mut self, path: &Path, text: &str) -> anyhow::Result<()> {
        self.stage(path, |tmp| Ok(std::fs::write(tmp, text)?))
    }

    /// Renames every staged file into place. A rename that fails keeps
    /// the files renamed before it and removes the rest (renames within a
    /// directory do not fail once the temporary file was written there).
    pub fn commit(mut self) -> anyhow::Result<()> {
        while let Some((tmp, path)) = self.files.first().cloned() {
            // On failure `self` is dropped: the rest are removed.
            std::fs::rename(&tmp, &path)
                .with_context(|| format!("{}: cannot write", path.display()))?;
            self.files.remove(0);
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}
