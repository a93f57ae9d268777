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
    /// A material image the device cannot hold (too large, unsupported);
    /// `field` is the material's field the image comes from. The source's
    /// text is part of the message (not a separate `source()`).
    #[error("material `{material}`: `{field}`: {error}")]
    Texture {
        material: String,
        field: &'static str,
        error: cobble_vk::VkError,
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
