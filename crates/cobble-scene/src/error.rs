//! Scene errors: each names the file and the field or line at fault, and
//! has a kind ([`ErrorKind`]) saying whose the fault is.
//!
//! Invariant: every message is complete in its `Display`, and no variant
//! returns a `source()`: the text of a wrapped error (an OS error, or the
//! error of a file a scene field refers to) is printed exactly once, by
//! `{}` and by chain-walking formats such as anyhow's `{:#}` alike.

use std::path::PathBuf;

/// Errors from loading or validating scene data.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read (missing, not a regular file, no access).
    #[error("{path}: cannot read: {error}")]
    Io {
        path: PathBuf,
        /// The OS error; printed in the message, not returned as a source.
        error: std::io::Error,
    },
    /// A scene file that is not valid TOML or not UTF-8 text; `message`
    /// says where (line and column).
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    /// A scene field with a wrong type or value. `message` starts with the
    /// field's line where the scene text has it.
    #[error("{path}: `{field}`: {message}")]
    Field {
        path: PathBuf,
        field: String,
        message: String,
    },
    /// An image file that does not decode or is unusable.
    #[error("{path}: image: {message}")]
    Image { path: PathBuf, message: String },
    /// A mesh file whose content is unusable (no UVs, no triangles, ...).
    #[error("{path}: mesh: {message}")]
    Mesh { path: PathBuf, message: String },
    /// An error at a line of a text file other than the scene (OBJ, MTL).
    #[error("{path}:{line}: {message}")]
    Syntax {
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        message: String,
    },
    /// A glTF file (or a buffer or image it refers to) that is malformed
    /// or unusable. `item` is the JSON path of the object at fault
    /// (`meshes[0].primitives[1].indices`) or the part of the file
    /// (`JSON`, `GLB header`).
    #[error("{path}: {item}: {message}")]
    Gltf {
        /// The glTF or GLB file.
        path: PathBuf,
        item: String,
        message: String,
    },
    /// Valid input that cobble does not support (a glTF feature it does
    /// not read: a required extension, a URI scheme, a mesh without
    /// texture coordinates). `item` as for [`SceneError::Gltf`].
    #[error("{path}: {item}: {message}")]
    Unsupported {
        path: PathBuf,
        item: String,
        message: String,
    },
    /// The file a scene field refers to (an image, mesh or material
    /// library) failed with `error`, which names that file.
    #[error("{path}: `{field}`: {error}")]
    Referenced {
        /// The scene file.
        path: PathBuf,
        field: String,
        error: Box<SceneError>,
    },
}

/// Whose problem a [`SceneError`] is (shared by every cobble library).
pub use cobble_error::ErrorKind;

impl SceneError {
    /// The kind of this error. A referenced file's error is of the kind
    /// of that file's error.
    pub fn kind(&self) -> ErrorKind {
        // Exhaustive, without a catch-all: a new variant must be given a
        // kind here.
        match self {
            SceneError::Io { .. }
            | SceneError::Parse { .. }
            | SceneError::Field { .. }
            | SceneError::Image { .. }
            | SceneError::Mesh { .. }
            | SceneError::Syntax { .. }
            | SceneError::Gltf { .. } => ErrorKind::Input,
            SceneError::Unsupported { .. } => ErrorKind::Unsupported,
            SceneError::Referenced { error, .. } => error.kind(),
        }
    }

    /// The error of the file a scene field refers to, with its context:
    /// the scene file `scene` and the `field` that names the file.
    pub(crate) fn referenced(self, scene: &std::path::Path, field: impl Into<String>) -> Self {
        SceneError::Referenced {
            path: scene.to_path_buf(),
            field: field.into(),
            error: Box::new(self),
        }
    }
}
