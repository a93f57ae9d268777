//! Per-frame options: the method, the global quality preset, output size
//! and AOVs.

use crate::error::{RenderError, Result};

/// The parallax method (one GLSL core; each method is a define).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Normal mapping only: no ray cast, no self-shadows.
    Bump,
    /// Parallax occlusion mapping as in the paper (default).
    Pom,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Bump, Method::Pom];

    pub fn name(self) -> &'static str {
        match self {
            Method::Bump => "bump",
            Method::Pom => "pom",
        }
    }

    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// Global quality preset: scales every material's sample range and LOD
/// distance for weaker or stronger GPUs (see docs/material.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quality {
    Low,
    Medium,
    High,
    Ultra,
}

impl Quality {
    pub const ALL: [Quality; 4] = [Quality::Low, Quality::Medium, Quality::High, Quality::Ultra];

    pub fn name(self) -> &'static str {
        match self {
            Quality::Low => "low",
            Quality::Medium => "medium",
            Quality::High => "high",
            Quality::Ultra => "ultra",
        }
    }

    pub fn parse(s: &str) -> Option<Quality> {
        Quality::ALL.into_iter().find(|q| q.name() == s)
    }

    /// (sample-count factor, LOD-threshold offset in mip levels).
    pub fn scaling(self) -> (f32, f32) {
        match self {
            Quality::Low => (0.5, -1.0),
            Quality::Medium => (0.75, -0.5),
            Quality::High => (1.0, 0.0),
            Quality::Ultra => (2.0, 1.0),
        }
    }
}

/// What to render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub method: Method,
    pub quality: Quality,
    /// Also produce the AOVs.
    pub aov: bool,
    /// 0 shaded, 1 LOD weight, 2 steps, 3 hit depth.
    pub debug_view: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 256,
            height: 256,
            method: Method::Pom,
            quality: Quality::High,
            aov: false,
            debug_view: 0,
        }
    }
}

impl RenderOptions {
    /// Largest width or height accepted.
    pub const MAX_SIZE: u32 = 8192;

    pub fn validate(&self) -> Result<()> {
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > Self::MAX_SIZE {
                return Err(RenderError::Option {
                    field,
                    message: format!("must be in 1..={}, got {v}", Self::MAX_SIZE),
                });
            }
        }
        if self.debug_view > 3 {
            return Err(RenderError::Option {
                field: "debug_view",
                message: format!("must be 0..=3, got {}", self.debug_view),
            });
        }
        Ok(())
    }
}
