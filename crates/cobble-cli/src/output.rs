//! Writing outputs: PNG and named-channel EXR. Files are written to a
//! temporary sibling and renamed, so a failure never leaves a corrupted
//! output file.

use std::path::Path;

use anyhow::Context;
use cobble::Aov;

/// Checks that `path` ends in `.ext` (case-insensitive).
pub fn check_extension(path: &Path, ext: &str) -> Result<(), String> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => Err(format!("{} must end in .{ext}", path.display())),
    }
}

fn temp_path(path: &Path) -> std::path::PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}

fn commit(tmp: &Path, path: &Path) -> anyhow::Result<()> {
    std::fs::rename(tmp, path).with_context(|| format!("{}: cannot write", path.display()))
}

/// Writes sRGB RGBA8 pixels as a PNG.
pub fn write_png(path: &Path, w: u32, h: u32, rgba: &[u8]) -> anyhow::Result<()> {
    let tmp = temp_path(path);
    let img = image::RgbaImage::from_raw(w, h, rgba.to_vec()).context("frame size mismatch")?;
    let r = img
        .save_with_format(&tmp, image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot write", path.display()));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
        return r;
    }
    commit(&tmp, path)
}

/// Writes the AOVs as a float EXR with one named channel each (the
/// format is `cobble_scene::aov`'s).
pub fn write_aov_exr(path: &Path, aov: &Aov) -> anyhow::Result<()> {
    let tmp = temp_path(path);
    let r = aov
        .write_exr(&tmp)
        .with_context(|| format!("{}: cannot write", path.display()));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
        return r;
    }
    commit(&tmp, path)
}
