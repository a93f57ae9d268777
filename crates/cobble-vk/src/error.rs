//! Error type of the device layer. Every Vulkan failure names the call that
//! failed and the `VkResult`; environment problems say what to install.
//!
//! Invariant: every variant has an [`ErrorKind`] ([`VkError::kind`], an
//! exhaustive match), so a new variant must be classified to compile.

use ash::vk;

pub use crate::types::ErrorKind;
use crate::types::PresentMode;

/// Errors from `cobble-vk`.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    /// The Vulkan loader library could not be opened.
    #[error(
        "no Vulkan loader found ({0}); install the loader and a driver, e.g. \
         `apt-get install libvulkan1 mesa-vulkan-drivers`"
    )]
    NoLoader(String),
    /// The loader is present but reports no usable driver.
    #[error(
        "no Vulkan driver found ({0}); install a driver, e.g. \
         `apt-get install mesa-vulkan-drivers` (lavapipe, a CPU driver)"
    )]
    NoDriver(String),
    /// No physical device meets cobble's requirements.
    #[error("no suitable Vulkan device: {0}")]
    NoSuitableDevice(String),
    /// `COBBLE_DEVICE` names no device.
    #[error("COBBLE_DEVICE={0:?} matches no device (devices: {1})")]
    DeviceNotFound(String, String),
    /// A required feature or extension is missing on the chosen device.
    #[error("device `{device}` lacks required {what} `{name}`")]
    MissingFeature {
        /// Name of the device lacking it.
        device: String,
        /// Kind of requirement: "API version", "extension" or "feature".
        what: &'static str,
        /// The missing requirement, e.g. `synchronization2` or `VK_KHR_push_descriptor`.
        name: &'static str,
    },
    /// The validation layer was requested but is not installed.
    #[error(
        "validation requested but VK_LAYER_KHRONOS_validation is not installed; \
         install it with `apt-get install vulkan-validationlayers`"
    )]
    NoValidationLayer,
    /// A Vulkan call failed.
    #[error("{call} failed: {result:?}")]
    Call {
        /// Name of the Vulkan (or loader) function that failed, e.g. `vkCreateImage`.
        call: &'static str,
        /// The `VkResult` it returned.
        result: vk::Result,
    },
    /// Memory allocation failed.
    #[error("allocating `{name}`: {source}")]
    Alloc {
        /// Debug name of the buffer, image or allocator being allocated.
        name: String,
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// An image the device cannot create: its size, level count, format or
    /// memory exceeds what the device supports (`limit` says which).
    #[error("image `{name}` ({width}×{height}, {format:?}) exceeds the device's {limit}")]
    ImageLimit {
        /// Debug name of the image.
        name: String,
        /// Requested width in texels.
        width: u32,
        /// Requested height in texels.
        height: u32,
        /// Requested format.
        format: vk::Format,
        /// The limit exceeded, with its value, e.g. `maxImageDimension2D (16384)`.
        limit: String,
    },
    /// A present mode the surface does not support was asked for.
    #[error("present mode {mode:?} is not supported by the surface (supported: {supported:?})")]
    UnsupportedPresentMode {
        /// The mode asked for.
        mode: PresentMode,
        /// The modes the surface does support, in `PresentMode::ALL` order.
        supported: Vec<PresentMode>,
    },
    /// A caller passed something the layer cannot honour.
    #[error("invalid argument: {0}")]
    Invalid(String),
    /// A wait on the GPU timed out.
    #[error("timed out waiting for the GPU ({0})")]
    Timeout(&'static str),
}

impl VkError {
    /// Whose problem this is. `Invalid` is [`ErrorKind::Internal`]: the
    /// callers of this layer are code, which checks its user's input
    /// before (a scene's images, render options), so an argument this
    /// layer refuses is a broken precondition. `DeviceNotFound` is
    /// [`ErrorKind::Input`]: `COBBLE_DEVICE` is the user's choice.
    pub fn kind(&self) -> ErrorKind {
        match self {
            VkError::NoLoader(_)
            | VkError::NoDriver(_)
            | VkError::NoSuitableDevice(_)
            | VkError::MissingFeature { .. }
            | VkError::NoValidationLayer
            | VkError::ImageLimit { .. }
            | VkError::UnsupportedPresentMode { .. } => ErrorKind::Unsupported,
            VkError::DeviceNotFound(..) => ErrorKind::Input,
            VkError::Call { .. } | VkError::Alloc { .. } | VkError::Timeout(_) => ErrorKind::Device,
            VkError::Invalid(_) => ErrorKind::Internal,
        }
    }
}

/// Result alias for the device layer.
pub type Result<T> = std::result::Result<T, VkError>;

/// Extension used to attach the failing call's name to a `VkResult`.
pub(crate) trait CallExt<T> {
    fn call(self, call: &'static str) -> Result<T>;
}

impl<T> CallExt<T> for std::result::Result<T, vk::Result> {
    fn call(self, call: &'static str) -> Result<T> {
        self.map_err(|result| VkError::Call { call, result })
    }
}
