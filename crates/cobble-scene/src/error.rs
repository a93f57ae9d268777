//! Scene errors: each names the file and the field or line at fault.

use std::path::PathBuf;

/// Errors from loading or validating scene data.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{field}`: {message}")]
    Field {
        path: PathBuf,
        field: String,
        message: String,
    },
    #[error("{path}: image: {message}")]
    Image { path: PathBuf, message: String },
    #[error("{path}: mesh: {message}")]
    Mesh { path: PathBuf, message: String },
}
