//! The command's own input errors and the one place the exit status of a
//! failed run is chosen.
//!
//! Invariant: the status comes from the [`ErrorKind`]s of the error's
//! chain, through the libraries' exhaustive `kind()` matches, so every
//! error a library adds is classified where it is defined: 2 when any
//! cause is bad input or an unsupported request, else 1.

use cobble::vk::VkError;
use cobble::{ErrorKind, RenderError};

/// Bad input to the command itself (an argument, a path, a flag
/// combination): [`ErrorKind::Input`].
#[derive(Debug)]
pub struct InputError(String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// An [`InputError`] saying `msg`.
pub fn input(msg: impl Into<String>) -> anyhow::Error {
    InputError(msg.into()).into()
}

/// The kind of one error of a chain, for the types that have one.
fn kind_of(e: &(dyn std::error::Error + 'static)) -> Option<ErrorKind> {
    if e.is::<InputError>() {
        Some(ErrorKind::Input)
    } else if let Some(e) = e.downcast_ref::<RenderError>() {
        Some(e.kind())
    } else if let Some(e) = e.downcast_ref::<VkError>() {
        Some(e.kind())
    } else {
        e.downcast_ref::<cobble::scene::SceneError>()
            .map(|e| e.kind())
    }
}

/// The exit status of an error of `kind`.
fn status_of(kind: ErrorKind) -> u8 {
    match kind {
        ErrorKind::Input | ErrorKind::Unsupported => 2,
        ErrorKind::Device | ErrorKind::Internal => 1,
    }
}

/// The exit status of a run that failed with `e`: the highest status of
/// the kinds in its chain, 1 when none has a kind (I/O, encoding).
pub fn exit_status(e: &anyhow::Error) -> u8 {
    e.chain()
        .filter_map(kind_of)
        .map(status_of)
        .max()
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn the_chain_decides() {
        assert_eq!(exit_status(&input("bad")), 2);
        assert_eq!(exit_status(&anyhow::anyhow!("io")), 1);
        let wrapped = Err::<(), _>(VkError::NoValidationLayer)
            .context("opening")
            .unwrap_err();
        assert_eq!(exit_status(&wrapped), 2);
        let timeout: anyhow::Error = RenderError::Vulkan(VkError::Timeout("wait")).into();
        assert_eq!(exit_status(&timeout), 1);
        let option: anyhow::Error = RenderError::Option {
            field: "width",
            message: "too big".into(),
        }
        .into();
        assert_eq!(exit_status(&option), 2);
    }
}
