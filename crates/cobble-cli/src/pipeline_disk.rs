//! The pipeline cache kept on disk between runs of `cobble`: one file per
//! GPU (`pipelines-<vendor>-<device>.bin`) in `COBBLE_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/cobble`, else `~/.cache/cobble` (an empty
//! `COBBLE_CACHE_DIR` turns it off). The file is cobble's envelope
//! (`cobble::wrap_pipeline_cache`: device, driver and shader identity,
//! length, checksum) around the driver's data.
//!
//! Invariants: the cache never decides whether a run succeeds. A missing,
//! stale, truncated or corrupt file, or one that is not a regular file,
//! starts an empty cache (stale and corrupt ones say so on stderr); a
//! write that fails is a note on stderr. Writes go to a temporary file
//! of a name no other process uses, renamed over the old one, so two
//! processes at once each leave a whole file (the last rename wins) and a
//! reader never sees half of one.

use std::path::{Path, PathBuf};

use cobble::vk::Device;

/// Largest file read (a driver's cache of cobble's pipelines is far
/// smaller).
const MAX_BYTES: u64 = 256 << 20;

/// What the run started from.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// No cache directory (turned off, or no home to put it in).
    Off,
    /// No file yet.
    Cold,
    /// A file whose data was not used, and why.
    Stale(String),
    /// A file whose data seeded the cache (its size in bytes).
    Warm(usize),
}

/// The device's pipeline cache and the file it is kept in.
pub struct DiskCache {
    path: Option<PathBuf>,
    start: Start,
    /// The data the run started from (a save writes only what changed).
    loaded: Vec<u8>,
}

/// The cache directory (see the module header).
fn dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    if let Some(d) = std::env::var_os("COBBLE_CACHE_DIR") {
        return (!d.is_empty()).then(|| PathBuf::from(d));
    }
    var("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| var("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .map(|d| d.join("cobble"))
}

/// Reads `path` if it is a regular file of at most [`MAX_BYTES`].
fn read(path: &Path) -> std::io::Result<Option<Vec<u8>>> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
        Ok(m) if !m.is_file() => Err(std::io::Error::other("not a regular file")),
        Ok(m) if m.len() > MAX_BYTES => Err(std::io::Error::other("over 256 MiB")),
        Ok(_) => std::fs::read(path).map(Some),
    }
}

impl DiskCache {
    /// Gives `device` a pipeline cache seeded from its file when that is
    /// valid for it. Never fails: without a usable file (or when Vulkan
    /// refuses a cache) the run goes on without one.
    pub fn open(device: &Device) -> DiskCache {
        let a = device.adapter();
        let path = dir().map(|d| {
            d.join(format!(
                "pipelines-{:04x}-{:04x}.bin",
                a.vendor_id, a.device_id
            ))
        });
        let (start, loaded) = match &path {
            None => (Start::Off, Vec::new()),
            Some(p) => match read(p) {
                Ok(None) => (Start::Cold, Vec::new()),
                Err(e) => (Start::Stale(e.to_string()), Vec::new()),
                Ok(Some(bytes)) => match cobble::unwrap_pipeline_cache(device, &bytes) {
                    Ok(data) => (Start::Warm(data.len()), data.to_vec()),
                    Err(why) => (Start::Stale(why.to_string()), Vec::new()),
                },
            },
        };
        if let (Start::Stale(why), Some(p)) = (&start, &path) {
            eprintln!("pipeline cache {}: {why}; starting empty", p.display());
        }
        let mut cache = DiskCache {
            path,
            start,
            loaded,
        };
        if cache.path.is_some() {
            match device.create_pipeline_cache(&cache.loaded) {
                Ok(true) => {}
                Ok(false) => {
                    if let Start::Warm(_) = cache.start {
                        cache.start = Start::Stale("the driver's header differs".into());
                    }
                    cache.loaded.clear();
                }
                Err(e) => {
                    eprintln!("pipeline cache: {e}; going on without one");
                    cache.path = None;
                    cache.start = Start::Off;
                }
            }
        }
        cache
    }

    /// What the run started from.
    pub fn start(&self) -> &Start {
        &self.start
    }

    /// Writes the device's cache data to the file if it changed since the
    /// run started; a failure is a note on stderr.
    pub fn save(&self, device: &Device) {
        let Some(path) = &self.path else { return };
        let data = match device.pipeline_cache_data() {
            Ok(d) => d,
            Err(e) => {
                eprintln!("pipeline cache: {e}; not saved");
                return;
            }
        };
        if data.is_empty() || data == self.loaded {
            return;
        }
        if let Err(e) = write_atomic(path, &cobble::wrap_pipeline_cache(device, &data)) {
            eprintln!("pipeline cache {}: cannot write ({e})", path.display());
        }
    }
}

/// Writes `bytes` to a temporary file beside `path` that no other process
/// names (pid and time), then renames it over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or_default();
    let tmp = dir.join(format!(
        ".{}.{}-{nanos}.partial",
        path.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

impl std::fmt::Display for Start {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Start::Off => write!(f, "off"),
            Start::Cold => write!(f, "cold (no file)"),
            Start::Stale(why) => write!(f, "cold ({why})"),
            Start::Warm(n) => write!(f, "warm ({n} bytes)"),
        }
    }
}
