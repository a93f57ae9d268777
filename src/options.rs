//! Per-frame options: the method (its table is `src/method_table.rs`), the
//! global quality preset, output size, AOVs and depth readback.

use crate::error::{RenderError, Result};

/// How the linear search's bracket is resolved (see `glsl/pom.glsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Refine {
    /// The chord of the two bracketing samples (the paper).
    Chord,
    /// The first sample below the surface.
    None,
    /// Bisections.
    Binary,
    /// The chord, then Illinois secant steps.
    Illinois,
    /// No linear search: the max-pyramid traversal and the exact
    /// ray–bilinear-patch solve.
    Exact,
}

/// How a sample-count sweep maps onto a method's range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleRule {
    /// The method takes no sample count (one fetch or none).
    Fixed,
    /// n by N·V; the sweep's n_min is n_max / 6.
    View,
    /// The DX SDK sample's ratio, 8 of 50.
    Dxsdk,
    /// A budget by the ray's texel length; n_min 2.
    Texels,
}

/// Expands the method table into the `Method` enum and its properties.
macro_rules! methods {
    ($(($variant:ident, $name:literal, $define:literal, $refine:ident, $steps:literal, $samples:ident, $depth:literal, $doc:expr))*) => {
        /// The parallax method (one GLSL core; each method is a define).
        /// Defined in `src/method_table.rs`, the one table `build.rs`
        /// compiles the shader variants from.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Method {
            $(#[doc = $doc] $variant,)*
        }

        impl Method {
            /// Every method, in table order.
            pub const ALL: &'static [Method] = &[$(Method::$variant),*];

            /// The method's name (`--method`, bench files).
            pub fn name(self) -> &'static str {
                match self { $(Method::$variant => $name,)* }
            }

            /// The shader's named define of this method.
            pub fn define(self) -> &'static str {
                match self { $(Method::$variant => $define,)* }
            }

            /// How the linear search's bracket is resolved.
            pub fn refine(self) -> Refine {
                match self { $(Method::$variant => Refine::$refine,)* }
            }

            /// Refinement steps after the linear search (bisections or secants).
            pub fn refine_steps(self) -> u32 {
                match self { $(Method::$variant => $steps,)* }
            }

            /// How a sample-count sweep maps onto the method's range.
            pub fn sample_rule(self) -> SampleRule {
                match self { $(Method::$variant => SampleRule::$samples,)* }
            }

            /// Whether the method can write the displaced depth.
            pub fn writes_depth(self) -> bool {
                match self { $(Method::$variant => $depth,)* }
            }

            /// The table's description of the method (for help listings).
            pub fn summary(self) -> &'static str {
                match self { $(Method::$variant => $doc.trim(),)* }
            }
        }
    };
}

include!("method_table.rs");
method_table!(methods);

impl Method {
    /// The method named `s` (its `--method` name), if any.
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.iter().copied().find(|m| m.name() == s)
    }

    /// Whether the method reads the max-height pyramid (the exact tier's
    /// traversal): a material gets one only once such a method is
    /// prepared (`Recorder::prepare_pipelines`).
    pub fn reads_pyramid(self) -> bool {
        self.refine() == Refine::Exact
    }

    /// The method `RenderOptions::default()` and the CLI use.
    pub fn default_method() -> Method {
        Method::PomSecant
    }

    /// The `METHOD` value of the shader variant (the table row).
    pub fn index(self) -> u32 {
        self as u32
    }

    /// (n_min, n_max) this method uses for a sample count `q` (its largest)
    /// when a sweep overrides the material's range.
    pub fn samples_for(self, q: u32) -> (f32, f32) {
        let q = q.clamp(1, 256) as f32;
        match self.sample_rule() {
            SampleRule::Dxsdk => ((q * 8.0 / 50.0).max(1.0), q),
            SampleRule::Texels => (2.0f32.min(q), q),
            SampleRule::View | SampleRule::Fixed => ((q / 6.0).max(1.0), q),
        }
    }
}

/// Global quality preset: scales every material's sample range and LOD
/// distance for weaker or stronger GPUs (see docs/material.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quality {
    /// Half the samples, the LOD fade one level earlier.
    Low,
    /// Three quarters of the samples, the fade half a level earlier.
    Medium,
    /// The materials' own settings.
    High,
    /// Twice the samples, the fade one level later.
    Ultra,
}

impl Quality {
    /// Every preset, weakest first.
    pub const ALL: [Quality; 4] = [Quality::Low, Quality::Medium, Quality::High, Quality::Ultra];

    /// The name `--quality` takes.
    pub fn name(self) -> &'static str {
        match self {
            Quality::Low => "low",
            Quality::Medium => "medium",
            Quality::High => "high",
            Quality::Ultra => "ultra",
        }
    }

    /// The preset named `s`, if any.
    pub fn parse(s: &str) -> Option<Quality> {
        Quality::ALL.into_iter().find(|q| q.name() == s)
    }

    /// A one-line description (for help listings).
    pub fn summary(self) -> &'static str {
        match self {
            Quality::Low => "half the samples, LOD fade one level earlier",
            Quality::Medium => "three quarters of the samples, fade half a level earlier",
            Quality::High => "the materials' own settings",
            Quality::Ultra => "twice the samples, fade one level later",
        }
    }

    /// Texels per side of a shadow-map tile when the scene's `[shadows]`
    /// table gives no size (docs/lighting.md).
    pub fn shadow_map_size(self) -> u32 {
        match self {
            Quality::Low => 256,
            Quality::Medium => 384,
            Quality::High => 512,
            Quality::Ultra => 1024,
        }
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

/// The debug views, by the index `debug_view` takes: the shaded picture,
/// the LOD weight (blue bump … red full effect, banded by mip), the ray's
/// steps as a heat map (black 0, blue, green, yellow, red at 64+), the hit
/// depth below the reference plane, and the first light's visibility (its
/// self-shadow ray and shadow map together).
pub const DEBUG_VIEWS: [&str; 5] = ["shaded", "lod", "steps", "depth", "visibility"];

/// How a frame is shaded: the method and the knobs that select pipelines
/// and sample counts, and the draw-level LOD switch (everything of
/// [`RenderOptions`] but the outputs). A per-frame choice: it is passed
/// with every frame, not stored on the prepared scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// The parallax method every material is shaded with.
    pub method: Method,
    /// The global quality preset scaling sample ranges and LOD distances.
    pub quality: Quality,
    /// Overrides every material's sample range (see [`RenderOptions`]).
    pub samples: Option<u32>,
    /// An index into [`DEBUG_VIEWS`] (0 shaded).
    pub debug_view: u32,
    /// The draw-level LOD (docs/material.md, "Draw-level LOD"): chunks
    /// proved beyond the LOD band are drawn with the bump pipeline, which
    /// computes the same picture.
    pub draw_lod: bool,
}

/// Switches that turn a planning optimisation off, each for the test that
/// proves it changes nothing (`tests/lod_draw.rs`); set on a prepared
/// scene with the `testing` feature (`PreparedScene::set_test_switches`),
/// never part of a frame's options. The default is what every frame does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TestSwitches {
    /// The caster pass's draw-level LOD (a chunk proved beyond the band in
    /// an orthographic tile casts its flat polygon); off, every chunk casts
    /// with the method's ray-cast caster. Default on.
    pub caster_lod: bool,
    /// Culling: the colour pass skips chunks proved outside the view, the
    /// caster pass chunks outside a tile; off, everything is drawn.
    /// Default on.
    pub cull: bool,
    /// Coarser mesh levels where their error is under half a pixel (or
    /// tile texel); off, every object draws its full mesh. Default on.
    pub mesh_lod: bool,
    /// With culling, a small chunk (a coarse level) whose box holds a few
    /// pixel centres is tested triangle by triangle against them; off,
    /// only its box is. Default on.
    pub cull_triangles: bool,
}

impl Default for TestSwitches {
    fn default() -> Self {
        TestSwitches {
            caster_lod: true,
            cull: true,
            mesh_lod: true,
            cull_triangles: true,
        }
    }
}

impl Default for Shading {
    fn default() -> Self {
        RenderOptions::default().shading()
    }
}

/// Which way a depth attachment's values run, and so the depth test, the
/// depth clear and the conservative depth of the displaced-depth shaders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DepthConvention {
    /// 0 at the near plane, 1 at the far plane; test `LESS`, cleared to 1.
    #[default]
    Standard,
    /// 1 at the near plane, 0 at the far plane (or at infinity); test
    /// `GREATER`, cleared to 0. What Unreal, Godot 4 and Bevy render.
    ReverseZ,
}

impl DepthConvention {
    /// The value a cleared depth attachment holds (the far plane).
    pub fn clear_depth(self) -> f32 {
        match self {
            DepthConvention::Standard => 1.0,
            DepthConvention::ReverseZ => 0.0,
        }
    }

    /// The depth test of the convention.
    pub fn compare_op(self) -> cobble_vk::vk::CompareOp {
        match self {
            DepthConvention::Standard => cobble_vk::vk::CompareOp::LESS,
            DepthConvention::ReverseZ => cobble_vk::vk::CompareOp::GREATER,
        }
    }

    /// Whether depth decreases with distance.
    pub fn reversed(self) -> bool {
        self == DepthConvention::ReverseZ
    }

    /// The clip-space depth of the near and far planes.
    pub(crate) fn near_far_depth(self) -> (f32, f32) {
        match self {
            DepthConvention::Standard => (0.0, 1.0),
            DepthConvention::ReverseZ => (1.0, 0.0),
        }
    }
}

/// Background colour (linear), cleared into colour attachment 0 by
/// `Contents::Clear` and the default of [`RenderOptions::background`].
pub const SKY: [f32; 4] = [0.36, 0.5, 0.72, 1.0];

/// What to render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Target width in pixels, 1..=[`RenderOptions::MAX_SIZE`].
    pub width: u32,
    /// Target height in pixels, 1..=[`RenderOptions::MAX_SIZE`].
    pub height: u32,
    /// The parallax method every parallax material is drawn with.
    pub method: Method,
    /// The global quality preset.
    pub quality: Quality,
    /// Also produce the AOVs.
    pub aov: bool,
    /// Also read the depth buffer back.
    pub read_depth: bool,
    /// An index into [`DEBUG_VIEWS`] (0 shaded).
    pub debug_view: u32,
    /// Overrides every material's sample range with the method's range for
    /// this quality (its largest sample count); `None` keeps the materials'.
    pub samples: Option<u32>,
    /// The draw-level LOD (docs/material.md, "Draw-level LOD"): chunks
    /// proved beyond the LOD band are drawn with the bump pipeline, which
    /// computes the same picture ([`Shading::draw_lod`]). Default on.
    pub draw_lod: bool,
    /// Split large meshes into chunks at prepare (each drawn, and judged by
    /// the draw-level LOD, on its own); read by [`crate::Renderer::prepare`].
    /// Default on.
    pub chunk_meshes: bool,
    /// Render into an RGBA32F colour target holding exposed linear
    /// radiance (no tone map), returned in [`crate::Frame::hdr`]
    /// (docs/lighting.md). Default off: sRGB8 after the tone map.
    pub hdr: bool,
    /// Shadow maps for the lights that cast shadows (docs/lighting.md);
    /// off, lights keep their self-shadow rays only. Read by
    /// [`crate::Renderer::prepare`]. Default on.
    pub shadow_maps: bool,
    /// The background: linear RGBA the colour target is cleared to before
    /// the scene is drawn. Default [`SKY`].
    pub background: [f32; 4],
    /// Which way the offscreen depth buffer runs (the scene camera's
    /// projection follows it): standard or reverse-Z. The picture is the
    /// same either way up to depth precision.
    pub depth_convention: DepthConvention,
    /// Frame slots (per-frame state) the prepared scene gets, 1 to
    /// [`RenderOptions::MAX_FRAME_SLOTS`]; read by
    /// [`crate::Renderer::prepare`] (the offscreen path uses them in turn).
    /// Default [`crate::FRAMES_IN_FLIGHT`].
    pub frame_slots: usize,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 256,
            height: 256,
            method: Method::default_method(),
            quality: Quality::High,
            aov: false,
            read_depth: false,
            debug_view: 0,
            samples: None,
            draw_lod: true,
            chunk_meshes: true,
            hdr: false,
            shadow_maps: true,
            background: SKY,
            depth_convention: DepthConvention::Standard,
            frame_slots: cobble_vk::FRAMES_IN_FLIGHT,
        }
    }
}

impl RenderOptions {
    /// The shading part of the options (what [`crate::Recorder::record`]
    /// needs besides the view and targets).
    pub fn shading(&self) -> Shading {
        Shading {
            method: self.method,
            quality: self.quality,
            samples: self.samples,
            debug_view: self.debug_view,
            draw_lod: self.draw_lod,
        }
    }

    /// Largest width or height accepted.
    pub const MAX_SIZE: u32 = 8192;

    /// Most frame slots a prepared scene may have.
    pub const MAX_FRAME_SLOTS: usize = 4;

    /// Checks a frame-slot count (1 to [`RenderOptions::MAX_FRAME_SLOTS`]).
    pub fn check_frame_slots(slots: usize) -> Result<()> {
        if (1..=Self::MAX_FRAME_SLOTS).contains(&slots) {
            return Ok(());
        }
        Err(RenderError::Option {
            field: "frame_slots",
            message: format!("must be in 1..={}, got {slots}", Self::MAX_FRAME_SLOTS),
        })
    }

    /// Checks sizes, sample counts and the debug view; the error names the
    /// field ([`RenderError::Option`]).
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
        Self::check_frame_slots(self.frame_slots)?;
        if self.debug_view as usize >= DEBUG_VIEWS.len() {
            return Err(RenderError::Option {
                field: "debug_view",
                message: format!(
                    "must be 0..={}, got {}",
                    DEBUG_VIEWS.len() - 1,
                    self.debug_view
                ),
            });
        }
        Ok(())
    }
}
