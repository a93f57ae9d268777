//! Per-frame options: the method, the global quality preset, output size
//! and AOVs.

use crate::error::{RenderError, Result};

/// The parallax method (one GLSL core; each method is a define).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Normal mapping only: no ray cast, no self-shadows.
    Bump,
    /// Parallax occlusion mapping as in the paper.
    Pom,
    /// Parallax mapping with offset limiting (one height fetch).
    Parallax,
    /// Steep parallax: linear search, the first sample below the surface.
    Steep,
    /// Relief mapping: linear search, then bisection.
    Relief,
    /// A replica of the ATI/DX SDK sample: 8/50 samples by N·V, 7-tap
    /// shadows ignoring L.z, a one-level LOD blend with abrupt shadows.
    PomDxsdk,
    /// Steps budgeted by the ray's texel length at the LOD mip, heights
    /// fetched at the footprint's minor-axis mip, then Illinois secant
    /// refinement. The default: Pareto-best on every hard case
    /// (docs/speed-vs-error.md).
    PomSecant,
}

impl Method {
    pub const ALL: [Method; 7] = [
        Method::Bump,
        Method::Pom,
        Method::Parallax,
        Method::Steep,
        Method::Relief,
        Method::PomDxsdk,
        Method::PomSecant,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Method::Bump => "bump",
            Method::Pom => "pom",
            Method::Parallax => "parallax",
            Method::Steep => "steep",
            Method::Relief => "relief",
            Method::PomDxsdk => "pom-dxsdk",
            Method::PomSecant => "pom-secant",
        }
    }

    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }

    /// The method `RenderOptions::default()` and the CLI use.
    pub fn default_method() -> Method {
        Method::PomSecant
    }

    /// The `METHOD` define of the shader variant.
    pub fn index(self) -> u32 {
        Method::ALL.iter().position(|m| *m == self).unwrap_or(1) as u32
    }

    /// Refinement steps after the linear search (bisections or secants).
    pub fn refine_steps(self) -> u32 {
        match self {
            Method::Relief => 6,
            Method::PomSecant => 4,
            _ => 0,
        }
    }

    /// (n_min, n_max) this method uses for a quality `q` (its largest
    /// sample count) when a sweep overrides the material's range.
    pub fn samples_for(self, q: u32) -> (f32, f32) {
        let q = q.clamp(1, 256) as f32;
        match self {
            // The sample's ratio: 8 of 50.
            Method::PomDxsdk => ((q * 8.0 / 50.0).max(1.0), q),
            Method::PomSecant => (2.0f32.min(q), q),
            _ => ((q / 6.0).max(1.0), q),
        }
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
    /// Overrides every material's sample range with the method's range for
    /// this quality (its largest sample count); `None` keeps the materials'.
    pub samples: Option<u32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 256,
            height: 256,
            method: Method::default_method(),
            quality: Quality::High,
            aov: false,
            debug_view: 0,
            samples: None,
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
        if let Some(q) = self.samples {
            if !(1..=256).contains(&q) {
                return Err(RenderError::Option {
                    field: "samples",
                    message: format!("must be in 1..=256, got {q}"),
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
