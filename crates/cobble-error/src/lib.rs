//! `cobble-error`: whose problem an error is.
//!
//! Every error type of cobble's libraries (`cobble_vk::VkError`,
//! `cobble_scene::SceneError`, `cobble::RenderError`) has a `kind()`
//! returning this one enum, by an exhaustive match, so a new variant is
//! classified where it is defined. Callers choose their response from the
//! kind (the command line's exit status, an engine's retry or report)
//! instead of matching variants across crates. The crate depends on
//! nothing, so the device layer and the scene loader, which do not depend
//! on each other, share it.

#![warn(missing_docs)]

/// Whose problem an error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// Bad input or parameter from the caller: a file that is missing,
    /// malformed or out of range, an option, a size, an environment
    /// variable naming a device — a value that fails a documented check.
    /// The message names the file and the field; fixing the input fixes it.
    Input,
    /// A valid request that cobble, the device, the driver or the
    /// environment cannot satisfy: a format feature cobble does not read,
    /// no loader, no driver, no suitable device, a missing feature, an
    /// image larger than the device allows, no validation layer, a present
    /// mode the surface lacks. Fixed by other input, hardware or
    /// installation.
    Unsupported,
    /// A Vulkan call failed at run time (device lost, out of memory, a
    /// timeout): the request was valid and supported.
    Device,
    /// A bug: in cobble, or in the calling code's use of an API (a
    /// precondition broken, such as recording into a buffer still in
    /// flight), not in data the caller passed on from its user.
    Internal,
}
