//! Reading input files. Only regular files are opened: opening a FIFO for
//! reading blocks until a writer appears, and a device or directory is
//! never an image, scene or AOV file. The check is made on the path's
//! metadata before any open.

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
