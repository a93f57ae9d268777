//! The scene file being read: its path, directory and line spans, the
//! notes of values used other than as written, the built-in meshes made so
//! far, and how field errors, rules and notes are phrased for it.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use crate::error::SceneError;
use crate::locate::Spans;
use crate::mesh::Mesh;
use crate::tracks::FieldError;
use crate::validate;
use crate::vector::Vector;

/// The built-in meshes, by the names a scene's `mesh` takes.
pub(super) struct Ctx<'a> {
    pub(super) path: &'a Path,
    pub(super) dir: PathBuf,
    pub(super) spans: Spans,
    /// The notes of values used other than as written (see
    /// [`Ctx::fit`]), in the order met.
    pub(super) notes: RefCell<Vec<String>>,
    /// Built-in meshes made so far, by shape, parameters, tiling and
    /// `mirror_u`: objects with the same ones share one.
    pub(super) builtins: RefCell<HashMap<BuiltinKey, Arc<Mesh>>>,
}

/// What makes a built-in mesh: its name, the bits of its size (plane) or
/// minor radius (torus), of its tiling, and whether its U is mirrored.
pub(super) type BuiltinKey = (String, u32, u32, bool);

impl Ctx<'_> {
    /// A field error, with the field's line where the text has one.
    pub(super) fn field(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        let field = field.into();
        let message = message.into();
        let message = match self.spans.line_of(&field) {
            Some(line) => format!("line {line}: {message}"),
            None => message,
        };
        SceneError::Field {
            path: self.path.to_path_buf(),
            field,
            message,
        }
    }

    /// A path written in field `field`, resolved against the scene's
    /// directory; an empty one is an error.
    pub(super) fn resolve(&self, field: &str, p: &str) -> Result<PathBuf, SceneError> {
        if p.trim().is_empty() {
            return Err(self.field(field, "the path is empty"));
        }
        let p = Path::new(p);
        Ok(if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir.join(p)
        })
    }

    /// A rule's verdict ([`crate::validate`]) on field `field`.
    pub(super) fn rule<T>(&self, field: &str, verdict: validate::Rule<T>) -> Result<T, SceneError> {
        verdict.map_err(|m| self.field(field, m))
    }

    /// A fitting rule's verdict ([`crate::validate::Fit`]) on field
    /// `field`: the value to use, with a note when it is not the value
    /// written.
    pub(super) fn fit<T>(&self, field: &str, verdict: validate::Fit<T>) -> Result<T, SceneError> {
        let (v, adjust) = verdict.map_err(|m| self.field(field, m))?;
        if let Some(a) = adjust {
            self.note(field, a.note());
        }
        Ok(v)
    }

    /// A note on field `field`.
    pub(super) fn note(&self, field: &str, message: impl std::fmt::Display) {
        self.notes
            .borrow_mut()
            .push(format!("{}: `{field}`: {message}", self.path.display()));
    }

    /// A position, target, `up`, translation or rotation: within
    /// ±[`MAX_COORD`].
    pub(super) fn coord(&self, field: &str, v: Vector<3>) -> Result<Vec3, SceneError> {
        self.rule(field, validate::coord(Vec3::from(v.0)))
    }

    /// The scene error of a track module's `(field, message)`.
    pub(super) fn track(&self, (field, message): FieldError) -> SceneError {
        self.field(field, message)
    }
}

pub(super) fn read(path: &Path) -> Result<Vec<u8>, SceneError> {
    crate::file::read_regular(path).map_err(|error| SceneError::Io {
        path: path.to_path_buf(),
        error,
    })
}
