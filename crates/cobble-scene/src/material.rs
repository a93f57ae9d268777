//! Material inputs and parameters, with their units and validation.

use crate::images::{HeightMap, Rgba8Image};

/// How the height texture stores its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeightConvention {
    /// White = top (the reference plane).
    Height,
    /// Black = top (a depth map); flipped in the shader, data untouched.
    Depth,
}

/// Which way the green channel of a normal map points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalConvention {
    /// OpenGL: +Y toward image-up.
    Gl,
    /// DirectX: +Y toward image-down.
    Dx,
}

/// Texture addressing outside [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Addressing {
    Repeat,
    Clamp,
}

/// Every tunable of a parallax material (the artist's).
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialParams {
    /// Depth of d = 1 in UV units of the tangent frame.
    pub depth_scale: f32,
    /// Fewest ray-cast samples (head-on views).
    pub n_min: u32,
    /// Most ray-cast samples (grazing views). At most 256.
    pub n_max: u32,
    /// Mip level (of the height map) where the fade to bump mapping starts.
    pub lod_threshold: f32,
    /// Width of the fade in mip levels; bump mapping beyond it.
    pub lod_band: f32,
    /// Soft self-shadows on/off.
    pub shadows: bool,
    /// Angular radius of the light in radians (penumbra size).
    pub shadow_softening: f32,
    pub height_convention: HeightConvention,
    pub normal_convention: NormalConvention,
    pub addressing: Addressing,
    /// Write the displaced depth (interpenetration).
    pub pixel_depth: bool,
    /// Discard rays whose hit leaves the UV domain [0, tiling]² (silhouettes).
    pub discard_outside: bool,
    pub specular: f32,
    pub specular_power: f32,
}

impl Default for MaterialParams {
    fn default() -> Self {
        MaterialParams {
            depth_scale: 0.05,
            n_min: 8,
            n_max: 48,
            lod_threshold: 3.0,
            lod_band: 1.5,
            shadows: true,
            shadow_softening: 0.08,
            height_convention: HeightConvention::Height,
            normal_convention: NormalConvention::Gl,
            addressing: Addressing::Repeat,
            pixel_depth: true,
            discard_outside: false,
            specular: 0.15,
            specular_power: 32.0,
        }
    }
}

impl MaterialParams {
    /// Checks ranges; the error names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let finite = [
            ("depth_scale", self.depth_scale),
            ("lod_threshold", self.lod_threshold),
            ("lod_band", self.lod_band),
            ("shadow_softening", self.shadow_softening),
            ("specular", self.specular),
            ("specular_power", self.specular_power),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err((name, format!("must be finite, got {v}")));
            }
        }
        if self.depth_scale < 0.0 || self.depth_scale > 1.0 {
            return Err((
                "depth_scale",
                format!("must be in [0, 1] UV units, got {}", self.depth_scale),
            ));
        }
        if self.n_min < 1 {
            return Err(("n_min", "must be at least 1".into()));
        }
        if self.n_max > 256 {
            return Err(("n_max", format!("must be at most 256, got {}", self.n_max)));
        }
        if self.n_min > self.n_max {
            return Err((
                "n_min",
                format!("n_min ({}) > n_max ({})", self.n_min, self.n_max),
            ));
        }
        if self.lod_band < 0.0 {
            return Err(("lod_band", format!("must be >= 0, got {}", self.lod_band)));
        }
        if self.shadow_softening <= 0.0 || self.shadow_softening > 1.0 {
            return Err((
                "shadow_softening",
                format!("must be in (0, 1] radians, got {}", self.shadow_softening),
            ));
        }
        if self.specular < 0.0 || self.specular_power < 1.0 {
            return Err((
                "specular",
                "specular must be >= 0 and specular_power >= 1".into(),
            ));
        }
        Ok(())
    }
}

/// A parallax material: maps plus parameters.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub height: HeightMap,
    /// Tangent-space normal map; derived from height on the GPU when absent.
    pub normal: Option<Rgba8Image>,
    /// Albedo in sRGB.
    pub albedo: Option<Rgba8Image>,
    pub params: MaterialParams,
}

impl Material {
    /// Mip-0 heights in [0, 1] (white = top) as the shader sees them, with
    /// the height convention applied; row-major, row 0 at v = 0.
    pub fn heights(&self) -> Vec<f64> {
        let h = &self.height;
        let depth = self.params.height_convention == HeightConvention::Depth;
        (0..h.height)
            .flat_map(|j| (0..h.width).map(move |i| (i, j)))
            .map(|(i, j)| {
                let v = h.get(i, j) as f64;
                if depth {
                    1.0 - v
                } else {
                    v
                }
            })
            .collect()
    }
}
