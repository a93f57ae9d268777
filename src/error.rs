//! Renderer errors.

/// Errors from preparing or rendering a scene.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Vulkan(#[from] cobble_vk::VkError),
    #[error("material `{material}`: `{field}`: {message}")]
    Material {
        material: String,
        field: &'static str,
        message: String,
    },
    /// A material image the device cannot hold (too large, unsupported).
    /// `field` is the scene field the image comes from (or the material's
    /// slot, `height`, for materials built in code) and `file` the file it
    /// names. The error's text is part of the message (not a `source()`).
    #[error("material `{material}`: `{field}`{}: {error}", file.as_ref().map(|f| format!(" ({f})")).unwrap_or_default())]
    Texture {
        material: String,
        field: String,
        file: Option<String>,
        error: Box<cobble_vk::VkError>,
    },
    #[error("scene: {0}")]
    Scene(String),
    #[error("no pipeline prepared for {0}; call Renderer::prepare_pipelines first")]
    NotPrepared(String),
    #[error("render targets: {0}")]
    Targets(String),
    #[error("render option `{field}`: {message}")]
    Option {
        field: &'static str,
        message: String,
    },
}

pub type Result<T> = std::result::Result<T, RenderError>;
