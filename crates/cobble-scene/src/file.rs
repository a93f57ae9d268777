//! Reading input files. Only regular files are opened: opening a FIFO for
//! reading blocks until a writer appears, and a device or directory is
//! never an image, scene or AOV file. The check is made on the path's
//! metadata before any open. Files whose size has a limit (glTF files,
//! their buffers and images) are refused by their metadata before they are
//! read, and never read past the limit.

use std::io;
use std::path::Path;

/// Ok when `path` names a regular file (symbolic links followed); an
/// `InvalidInput` error for anything else. Opens nothing.
pub(crate) fn check_regular(path: &Path) -> io::Result<()> {
    if std::fs::metadata(path)?.is_file() {
        Ok(())
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file",
        ))
    }
}

/// The bytes of the regular file at `path`, checked before it is opened.
pub(crate) fn read_regular(path: &Path) -> io::Result<Vec<u8>> {
    check_regular(path)?;
    std::fs::read(path)
}

/// The bytes of the regular file at `path` when it holds at most `max`
/// bytes: the size is checked on its metadata before it is opened, and the
/// read stops after `max + 1` bytes (a file growing meanwhile).
pub(crate) fn read_regular_max(path: &Path, max: u64) -> io::Result<Vec<u8>> {
    use std::io::Read;
    check_regular(path)?;
    let too_big = |len: u64| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{len} bytes, more than the {max} accepted"),
        )
    };
    let len = std::fs::metadata(path)?.len();
    if len > max {
        return Err(too_big(len));
    }
    let mut out = Vec::with_capacity(len as usize);
    std::fs::File::open(path)?
        .take(max.saturating_add(1))
        .read_to_end(&mut out)?;
    if out.len() as u64 > max {
        return Err(too_big(out.len() as u64));
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use std::path::{Path, PathBuf};

    /// A fresh directory for one test, under the system's temporary one.
    pub(crate) fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cobble-scene-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// Makes a FIFO at `path` (replacing what is there) and returns it.
    pub(crate) fn make_fifo(path: &Path) -> PathBuf {
        let _ = std::fs::remove_file(path);
        let made = std::process::Command::new("mkfifo")
            .arg(path)
            .status()
            .expect("mkfifo runs");
        assert!(made.success(), "mkfifo failed");
        path.to_path_buf()
    }

    /// A FIFO or a directory where a file is expected is an error naming the
    /// path, at once: nothing is opened that is not a regular file.
    #[test]
    fn non_regular_files_are_refused_without_blocking() {
        let dir = temp_dir("scene");
        let fifo = make_fifo(&dir.join("height.png"));
        let obj_fifo = make_fifo(&dir.join("mesh.obj"));
        let scene = |mesh: &str, height: &str| {
            format!(
                "[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n\
                 [materials.m]\nheight = \"{height}\"\n\
                 [[objects]]\nmesh = \"{mesh}\"\nmaterial = \"m\"\n"
            )
        };
        let start = std::time::Instant::now();
        for (text, culprit) in [
            (scene("plane", "height.png"), fifo.clone()),
            (scene("plane", "."), dir.clone()),
            (scene("mesh.obj", "builtin:cobblestone"), obj_fifo.clone()),
        ] {
            let Err(err) = crate::parse_scene(&dir.join("s.toml"), &text) else {
                panic!("{} accepted", culprit.display());
            };
            let err = err.to_string();
            let name = culprit.display().to_string();
            assert!(err.contains(name.trim_end_matches('/')), "{err}");
            assert!(err.contains("not a regular file"), "{err}");
        }
        let Err(err) = crate::load_scene(&fifo) else {
            panic!("a FIFO scene accepted");
        };
        assert!(err.to_string().contains("not a regular file"), "{err}");
        assert!(start.elapsed() < std::time::Duration::from_secs(1));
    }
}
