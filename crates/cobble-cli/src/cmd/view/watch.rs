//! What the viewer reloads from: the scene file and the files beside it
//! and beside every image the scene names (meshes, buffers, images), each
//! with its last modification time, polled (no watcher thread, no
//! platform notification API: a few hundred `stat` calls).
//!
//! Invariants: [`Watch::changed`] is true once per change of the set
//! (a file's time or size, a file added or removed) and never for the
//! first look; at most [`MAX_FILES`] files are watched, the scene file
//! first.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// The most files one scene watches.
pub const MAX_FILES: usize = 2000;

/// A file's modification time and size, `None` where it cannot be read.
type Stamp = Option<(SystemTime, u64)>;

/// The watched files of one scene and what they looked like last.
pub struct Watch {
    dirs: Vec<PathBuf>,
    scene: PathBuf,
    seen: BTreeMap<PathBuf, Stamp>,
}

fn stamp(p: &Path) -> Stamp {
    let m = std::fs::metadata(p).ok()?;
    Some((m.modified().ok()?, m.len()))
}

impl Watch {
    /// Watches `scene` (a file) and the regular files of its directory and
    /// of the directories of `sources` (the files the scene names, as
    /// written: relative ones resolve beside the scene).
    pub fn new(scene: &Path, sources: &[String]) -> Watch {
        let base = scene.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut dirs = vec![base.clone()];
        for s in sources {
            if s.starts_with("builtin:") {
                continue;
            }
            let p = base.join(s);
            if let Some(d) = p.parent() {
                if !dirs.iter().any(|x| x == d) {
                    dirs.push(d.to_path_buf());
                }
            }
        }
        let mut w = Watch {
            dirs,
            scene: scene.to_path_buf(),
            seen: BTreeMap::new(),
        };
        w.seen = w.look();
        w
    }

    /// Watches the file `path` that `scene` was loaded from, with the
    /// directories of the images its materials name.
    pub fn of_scene(path: &Path, scene: &cobble::scene::Scene) -> Watch {
        let sources: Vec<String> = (scene.materials.iter())
            .flat_map(|m| [&m.sources.height, &m.sources.normal, &m.sources.albedo])
            .flatten()
            .map(|s| s.file.clone())
            .collect();
        Watch::new(path, &sources)
    }

    /// The files now, with their stamps.
    fn look(&self) -> BTreeMap<PathBuf, Stamp> {
        let mut out = BTreeMap::new();
        out.insert(self.scene.clone(), stamp(&self.scene));
        for d in &self.dirs {
            let Ok(entries) = std::fs::read_dir(if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            }) else {
                continue;
            };
            for e in entries.flatten() {
                if out.len() >= MAX_FILES {
                    return out;
                }
                let p = e.path();
                if e.file_type().is_ok_and(|t| t.is_file()) {
                    out.insert(p.clone(), stamp(&p));
                }
            }
        }
        out
    }

    /// Whether anything watched changed since the last call (or since
    /// [`Watch::new`]).
    pub fn changed(&mut self) -> bool {
        let now = self.look();
        if now == self.seen {
            return false;
        }
        self.seen = now;
        true
    }

    /// The scene's file.
    pub fn scene(&self) -> &Path {
        &self.scene
    }

    /// Files watched.
    pub fn count(&self) -> usize {
        self.seen.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_beside_the_scene_is_seen_once() {
        let d = std::env::temp_dir().join(format!("cobble-watch-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("maps")).unwrap();
        let scene = d.join("s.toml");
        std::fs::write(&scene, "a").unwrap();
        std::fs::write(d.join("maps/h.png"), "x").unwrap();
        let mut w = Watch::new(&scene, &["maps/h.png".into(), "builtin:cobblestone".into()]);
        assert_eq!(w.count(), 2);
        assert!(!w.changed());
        // A size change is seen even within the clock's resolution.
        std::fs::write(d.join("maps/h.png"), "xy").unwrap();
        assert!(w.changed());
        assert!(!w.changed());
        std::fs::write(d.join("mesh.obj"), "v").unwrap();
        assert!(w.changed());
        std::fs::remove_file(&scene).unwrap();
        assert!(w.changed());
        std::fs::remove_dir_all(&d).ok();
    }
}
