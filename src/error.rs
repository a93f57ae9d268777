//! Renderer errors.

/// Errors from preparing or rendering a scene.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A device-layer failure (a Vulkan call, allocation, image limit,
    /// timeout), passed through unchanged.
    #[error(transparent)]
    Vulkan(#[from] cobble_vk::VkError),
    /// A material's parameters fail the same checks as at load time.
    #[error("material `{material}`: `{field}`: {message}")]
    Material {
        /// Name of the material.
        material: String,
        /// The parameter that is out of range.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A material image the device cannot hold (too large, unsupported).
    /// `field` is the scene field the image comes from (or the material's
    /// slot, `height`, for materials built in code) and `file` the file it
    /// names. The error's text is part of the message (not a `source()`).
    #[error("material `{material}`: `{field}`{}: {error}", file.as_ref().map(|f| format!(" ({f})")).unwrap_or_default())]
    Texture {
        /// Name of the material.
        material: String,
        /// Scene field (or slot) the image belongs to.
        field: String,
        /// The file the field names; `None` for images built in code.
        file: Option<String>,
        /// Why the device refused the image.
        error: Box<cobble_vk::VkError>,
    },
    /// A scene setting asks for more than the device allows (a shadow-map
    /// atlas larger than `maxImageDimension2D`); `field` is the scene field
    /// to change.
    #[error("`{field}`: {message}")]
    Limit {
        /// The scene field, e.g. `shadows.size`.
        field: String,
        /// What the device allows and what was asked.
        message: String,
    },
    /// The scene is inconsistent or needs what the device or the shaders
    /// lack (e.g. an object naming a missing material).
    #[error("scene: {0}")]
    Scene(String),
    /// The device lacks what a valid scene needs (e.g. storage, filtering
    /// and blits of the format a dynamic height field uses).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A draw needs a pipeline that was not created beforehand; the text
    /// names the pipeline key.
    #[error("no pipeline prepared for {0}; call Renderer::prepare_pipelines first")]
    NotPrepared(String),
    /// The render targets given are unusable: mismatched sizes, a wrong
    /// AOV count, an undefined attachment to load, a bad frame slot, or AOV
    /// readback that cannot be decoded.
    #[error("render targets: {0}")]
    Targets(String),
    /// The scene fails [`cobble_scene::Scene::validate`] (a scene built in
    /// code with a field out of range, or indices that do not match); the
    /// error names the field.
    #[error(transparent)]
    SceneInput(#[from] cobble_scene::SceneError),
    /// A render option is out of range.
    #[error("render option `{field}`: {message}")]
    Option {
        /// The option's field name in `RenderOptions`.
        field: &'static str,
        /// The allowed range and the value given.
        message: String,
    },
}

impl RenderError {
    /// Whose problem this is: a wrapped device-layer error's own kind; bad
    /// material parameters and render options are the caller's input; a
    /// limit of the device is unsupported; an inconsistent scene (one the
    /// loader would have refused), an unprepared pipeline and unusable
    /// render targets are the calling code's bug.
    pub fn kind(&self) -> cobble_vk::ErrorKind {
        use cobble_vk::ErrorKind;
        match self {
            RenderError::Vulkan(e) => e.kind(),
            RenderError::Texture { error, .. } => error.kind(),
            RenderError::Material { .. } | RenderError::Option { .. } => ErrorKind::Input,
            RenderError::Limit { .. } | RenderError::Unsupported(_) => ErrorKind::Unsupported,
            RenderError::SceneInput(e) => e.kind(),
            RenderError::Scene(_) | RenderError::NotPrepared(_) | RenderError::Targets(_) => {
                ErrorKind::Internal
            }
        }
    }
}

/// Result alias for the renderer.
pub type Result<T> = std::result::Result<T, RenderError>;
