//! A CPU model of cobble's shading, in f64, written from the documented
//! model (docs/lighting.md, "Lights", "Per pixel", "Exposure and tone map";
//! docs/material.md, "Conventions", step 4 "Shading"), for the flat
//! built-in plane (`Shape::Plane`, identity transform, normal +Y).
//!
//! Per covered pixel it takes the AOVs `entry.u/v` (where the view ray
//! enters the mesh) and `hit.u/v`, `hit.depth` (the method's hit; the ray
//! cast itself is not what this models), and derives the rest from the
//! mesh and the camera as a CPU would:
//!
//! - the plane's UV map: `P(u, v) = ((u/tiling − ½)·size, 0, (v/tiling − ½)·size)`,
//!   so the tangent frame (`T = ∂P/∂u`, `B = ∂P/∂v`, `N`) is `(+X, +Z, +Y)`
//!   and one UV unit is `size/tiling` world units;
//! - the displaced hit (the world point on the view ray at the hit depth):
//!   `P(hit) − N · depth_scale · d · size/tiling` (the relief extends
//!   downward, `depth_scale` in UV units);
//! - `V` toward the camera from `P(entry)` (the same ray, so the same
//!   direction as from the displaced hit).
//!
//! The AOV's `light.x/y/z` (tangent-space direction toward the first
//! light) is not used for shading; the tests compare it with the model's
//! to check this derivation.
//!
//! Textures are sampled bilinearly at mip 0 with repeat addressing (the
//! tests keep the level of detail below 0, checked with the `lod` AOV),
//! albedo texels decoded sRGB → linear before filtering (the Vulkan rule
//! for an sRGB format).
//!
//! Two details the documents leave open are taken from
//! `glsl/material.frag`: the horizon fade ("light below the geometric
//! horizon fades out over a few degrees") is `clamp(8 L.z + ½, 0, 1)`, and
//! the Blinn–Phong lobe is not gated by `n·L` (the shader's
//! `step(0.0, ndl)` is 1 for every `ndl = max(…, 0)`), so a light behind
//! the bump normal but above the polygon can still add specular. In the
//! scenes of `tests/shading.rs` gating it or not gives identical figures.

#![allow(dead_code)]

use cobble::scene::{Brdf, Light, LightKind, Rgba8Image, Scene};
use glam::DVec3;

/// The tone map's knee (docs/lighting.md): identity below it.
pub const KNEE: f64 = 0.8;

/// sRGB-encoded 8-bit value → linear.
pub fn srgb_to_linear(b: u8) -> f64 {
    let c = b as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear → sRGB-encoded value in [0, 1].
pub fn linear_to_srgb(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The tone map of one exposed channel: identity up to the knee, then the
/// exponential shoulder `k + (1 − k)(1 − exp(−(x − k)/(1 − k)))`.
pub fn tone_map(x: f64) -> f64 {
    if x <= KNEE {
        x
    } else {
        KNEE + (1.0 - KNEE) * (1.0 - (-(x - KNEE) / (1.0 - KNEE)).exp())
    }
}

/// Bilinear sample at mip 0, repeat addressing, of channel values `f(i, j)`
/// of a `w × h` texture (texel centres at half-integers of `u·w`, `v·h`).
pub fn bilinear(w: u32, h: u32, u: f64, v: f64, f: impl Fn(u32, u32) -> DVec3) -> DVec3 {
    let x = u * w as f64 - 0.5;
    let y = v * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let wrap = |i: f64, n: u32| (i.rem_euclid(n as f64)) as u32;
    let (i0, i1) = (wrap(x0, w), wrap(x0 + 1.0, w));
    let (j0, j1) = (wrap(y0, h), wrap(y0 + 1.0, h));
    let top = f(i0, j0) * (1.0 - fx) + f(i1, j0) * fx;
    let bottom = f(i0, j1) * (1.0 - fx) + f(i1, j1) * fx;
    top * (1.0 - fy) + bottom * fy
}

fn texel(img: &Rgba8Image, i: u32, j: u32) -> [u8; 4] {
    let k = 4 * (j * img.width + i) as usize;
    [
        img.data[k],
        img.data[k + 1],
        img.data[k + 2],
        img.data[k + 3],
    ]
}

/// The linear albedo at `uv` (sRGB texels decoded, then filtered).
pub fn albedo(img: &Rgba8Image, u: f64, v: f64) -> DVec3 {
    bilinear(img.width, img.height, u, v, |i, j| {
        let t = texel(img, i, j);
        DVec3::new(
            srgb_to_linear(t[0]),
            srgb_to_linear(t[1]),
            srgb_to_linear(t[2]),
        )
    })
}

/// The tangent-space normal at `uv` in the internal frame (+Y along +v,
/// image-down): the filtered map scaled to [−1, 1]; an OpenGL map's green
/// points image-up, so it is negated; a DirectX map's already points down.
pub fn normal(img: &Rgba8Image, u: f64, v: f64, directx: bool) -> DVec3 {
    let m = bilinear(img.width, img.height, u, v, |i, j| {
        let t = texel(img, i, j);
        DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) / 255.0
    }) * 2.0
        - DVec3::ONE;
    let n = DVec3::new(m.x, if directx { m.y } else { -m.y }, m.z);
    n.normalize()
}

/// One light at a world point: the unit direction toward it and the
/// radiance arriving (docs/lighting.md, "Units").
pub fn light_at(l: &Light, p: DVec3) -> (DVec3, DVec3) {
    let c = l.color.as_dvec3() * l.intensity as f64;
    match l.kind {
        LightKind::Directional => (l.direction.as_dvec3().normalize(), c),
        LightKind::Point | LightKind::Spot => {
            let to = l.position.as_dvec3() - p;
            let d = to.length();
            let dir = to / d;
            let range = l.range as f64;
            let x = (d / range).min(1.0);
            let window = (1.0 - x.powi(4)).powi(2);
            let mut falloff = window / (d * d).max(1e-4);
            if l.kind == LightKind::Spot {
                let cos = (-dir).dot(l.direction.as_dvec3().normalize());
                let (co, ci) = (
                    (l.outer_deg as f64).to_radians().cos(),
                    (l.inner_deg as f64).to_radians().cos(),
                );
                falloff *= smoothstep(co, ci, cos);
            }
            (dir, c * falloff)
        }
    }
}

pub fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The flat plane a scene's object 0 is: its side and UV tiling.
#[derive(Clone, Copy, Debug)]
pub struct Plane {
    pub size: f64,
    pub tiling: f64,
}

impl Plane {
    /// The world point of UV `(u, v)` on the mesh (the reference plane).
    pub fn point(&self, u: f64, v: f64) -> DVec3 {
        DVec3::new(
            (u / self.tiling - 0.5) * self.size,
            0.0,
            (v / self.tiling - 0.5) * self.size,
        )
    }

    /// World units per UV unit.
    pub fn world_per_uv(&self) -> f64 {
        self.size / self.tiling
    }

    /// World → tangent space (T = +X along u, B = +Z along v, N = +Y).
    pub fn to_tangent(self, w: DVec3) -> DVec3 {
        DVec3::new(w.x, w.z, w.y)
    }
}

/// Relative error of a filtered sRGB albedo: lavapipe decodes sRGB texels
/// with an approximation of the curve (a constant albedo of 128 reads
/// 0.34 % above the exact 0.21586 in `tests/shading.rs`'s HDR frames).
pub const ALBEDO_REL: f64 = 6e-3;
/// Absolute error of a filtered normal component: lavapipe filters UNORM8
/// texels in 8-bit fixed point, so the filtered value can be off by about
/// one 8-bit step (2/255 = 0.0078 in [−1, 1]); with a constant albedo and
/// no specular, `n·L` of the HDR frame differed from the model's by at
/// most 8.3·10⁻³ (p99 4.8·10⁻³). The bound is a little above that step.
pub const NORMAL_ABS: f64 = 1e-2;

/// Absolute error of a filtered surface-map component (as `NORMAL_ABS`
/// for the normal map: UNORM8 filtered in 8-bit fixed point, about one
/// step), as a fraction of the factor it scales.
pub const SURFACE_ABS: f64 = 1.5 / 255.0;

/// What the model predicts for one pixel.
#[derive(Clone, Copy, Debug)]
pub struct Shaded {
    /// Exposed linear radiance (what an HDR target receives).
    pub hdr: DVec3,
    /// How far `hdr` may be off for the driver's texture precision:
    /// `ALBEDO_REL` of the albedo-weighted diffuse term, plus a normal off
    /// by `NORMAL_ABS` carried through the diffuse and specular terms
    /// (first order: `δ(n·L) ≤ δn`, `δ((n·H)^s) ≤ s (n·H)^(s−1) δn`).
    pub hdr_tol: DVec3,
    /// The 8-bit sRGB-encoded, tone-mapped colour.
    pub rgb8: [u8; 3],
    /// Tangent-space unit direction toward the first light.
    pub l0: DVec3,
}

/// The AOV values the model reads for one pixel.
#[derive(Clone, Copy, Debug)]
pub struct PixelInput {
    pub entry: (f64, f64),
    pub hit: (f64, f64),
    pub depth: f64,
}

/// glTF 2.0's metallic-roughness BRDF (the specification's appendix B) for
/// base colour `base`: π (f_diffuse + f_specular) n·L as (the weight of
/// the base colour in the diffuse term, the specular term), with the
/// horizon fade on n·L. The π keeps a rough dielectric as bright as the
/// Lambert term of cobble's other model (docs/lighting.md).
pub fn metallic_roughness(
    p: &cobble::scene::MaterialParams,
    base: DVec3,
    n: DVec3,
    l: DVec3,
    v: DVec3,
    horizon: f64,
) -> (DVec3, DVec3) {
    let (metal, rough) = (p.metallic as f64, p.roughness as f64);
    let a2 = rough.powi(4).max(1e-6);
    let h = (l + v).normalize();
    let nl = n.dot(l).max(0.0);
    let nv = n.dot(v).max(1e-4);
    let nh = n.dot(h).max(0.0);
    let vh = v.dot(h).max(0.0);
    let f0 = DVec3::splat(0.04) * (1.0 - metal) + base * metal;
    let f = f0 + (DVec3::ONE - f0) * (1.0 - vh).powi(5);
    let dd = nh * nh * (a2 - 1.0) + 1.0;
    let d = a2 / (std::f64::consts::PI * dd * dd);
    let vis = 0.5
        / (nl * (nv * nv * (1.0 - a2) + a2).sqrt() + nv * (nl * nl * (1.0 - a2) + a2).sqrt())
            .max(1e-6);
    let ndl = nl * horizon;
    (
        (DVec3::ONE - f) * ((1.0 - metal) * ndl),
        f * (std::f64::consts::PI * d * vis * ndl),
    )
}

/// Shades one pixel of object 0 (a [`Plane`]) of `scene` by the documented
/// model, with every visibility 1 (no shadows).
pub fn shade(scene: &Scene, plane: Plane, px: PixelInput) -> Shaded {
    let m = &scene.materials[scene.objects[0].material];
    // A colour map with its own mapping reads `[a b; c d] uv + (e, f)`.
    let at = |map: Option<cobble::scene::UvAffine>| {
        let (u, v) = px.hit;
        map.map_or((u, v), |[a, b, c, d, e, f]| {
            let [a, b, c, d, e, f] = [a, b, c, d, e, f].map(f64::from);
            (a * u + b * v + e, c * u + d * v + f)
        })
    };
    // The surface map (metallic-roughness only) scales roughness and
    // metalness and occludes the ambient term, filtered as UNORM.
    let mut own = m.params.clone();
    let mut occlusion = 1.0;
    if let (Brdf::MetallicRoughness, Some(s)) = (own.brdf, &m.surface) {
        let (su, sv) = at(m.uv_maps.surface);
        let t = bilinear(s.width, s.height, su, sv, |i, j| {
            let t = texel(s, i, j);
            DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) / 255.0
        });
        occlusion = 1.0 + (t.x - 1.0) * own.occlusion_strength as f64;
        own.roughness = (own.roughness as f64 * t.y) as f32;
        own.metallic = (own.metallic as f64 * t.z) as f32;
    }
    let params = &own;
    let (nu, nv) = at(m.uv_maps.normal);
    let mut n = normal(
        m.normal.as_ref().expect("the model needs a normal map"),
        nu,
        nv,
        params.normal_convention == cobble::scene::NormalConvention::Dx,
    );
    // A normal map with its own mapping L holds normals in its texture
    // axes, the columns of L⁻¹ in the height map's frame (unit).
    if let Some([a, b, c, d, _, _]) = m.uv_maps.normal {
        let [a, b, c, d] = [a, b, c, d].map(f64::from);
        let det = a * d - b * c;
        let t = glam::DVec2::new(d / det, -c / det).normalize();
        let s = glam::DVec2::new(-b / det, a / det).normalize();
        let xy = t * n.x + s * n.y;
        n = DVec3::new(xy.x, xy.y, n.z).normalize();
    }
    let (au, av) = at(m.uv_maps.albedo);
    let a = albedo(
        m.albedo.as_ref().expect("the model needs an albedo map"),
        au,
        av,
    );
    let surface = plane.point(px.entry.0, px.entry.1);
    let p = plane.point(px.hit.0, px.hit.1)
        - DVec3::Y * (params.depth_scale as f64 * px.depth * plane.world_per_uv());
    let eye = scene.camera.position.as_dvec3();
    let v = plane.to_tangent((eye - surface).normalize());
    let v = DVec3::new(v.x, v.y, v.z.max(1e-3)).normalize();
    let mut diffuse = DVec3::splat(scene.ambient as f64 * occlusion);
    let mut specular = DVec3::ZERO;
    let mut l0 = DVec3::Z;
    let mut sensitivity = DVec3::ZERO;
    let mut surface_tol = DVec3::ZERO;
    for (i, light) in scene.lights.iter().enumerate() {
        let (lw, radiance) = light_at(light, p);
        let l = plane.to_tangent(lw);
        if i == 0 {
            l0 = l;
        }
        // Light below the geometric horizon fades out over a few degrees
        // (docs/material.md, step 4): clamp(8 L.z + ½, 0, 1).
        let horizon = (l.z * 8.0 + 0.5).clamp(0.0, 1.0);
        let ndl = n.dot(l).max(0.0) * horizon;
        let h = (l + v).normalize();
        if params.brdf == Brdf::MetallicRoughness {
            let (d, s) = metallic_roughness(params, a, n, l, v, horizon);
            diffuse += radiance * d;
            specular += radiance * s;
            // First order in the normal, by central differences of the
            // terms along n·L and n·H.
            let e = 1e-4;
            let bent =
                |t: DVec3| metallic_roughness(params, a, (n + t * e).normalize(), l, v, horizon);
            let mut grad = DVec3::ZERO;
            for t in [l - n * n.dot(l), h - n * n.dot(h)] {
                let t = t.normalize_or_zero();
                let ((d1, s1), (d0, s0)) = (bent(t), bent(-t));
                grad += ((a * (d1 - d0)).abs() + (s1 - s0).abs()) / (2.0 * e);
            }
            sensitivity += radiance * grad;
            // The surface map filtered in 8-bit fixed point: roughness and
            // metalness up to about one step off (SURFACE_ABS of each
            // factor), carried through both terms.
            if m.surface.is_some() {
                let mut worst = DVec3::ZERO;
                for (dr, dm) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                    let mut q = params.clone();
                    q.roughness =
                        (q.roughness as f64 + dr * SURFACE_ABS * m.params.roughness as f64) as f32;
                    q.metallic =
                        (q.metallic as f64 + dm * SURFACE_ABS * m.params.metallic as f64) as f32;
                    let (d1, s1) = metallic_roughness(&q, a, n, l, v, horizon);
                    worst = worst.max((a * (d1 - d) + (s1 - s)).abs());
                }
                surface_tol += radiance * worst;
            }
            continue;
        }
        let spec =
            params.specular as f64 * n.dot(h).max(0.0).powf(params.specular_power as f64) * horizon;
        diffuse += radiance * ndl;
        specular += radiance * spec;
        let s = params.specular_power as f64;
        let dspec = params.specular as f64 * s * n.dot(h).max(0.0).powf(s - 1.0) * horizon;
        sensitivity += radiance * (a * horizon + DVec3::splat(dspec));
    }
    // Emitted radiance adds before exposure (docs/material.md), times the
    // emission map (sRGB, filtered in linear) where there is one.
    let mut emissive = DVec3::from(params.emissive.map(f64::from));
    if let Some(e) = &m.emissive_map {
        let (eu, ev) = at(m.uv_maps.emissive);
        emissive *= albedo(e, eu, ev);
    }
    let exposed = ((a * diffuse + specular + emissive) * scene.exposure as f64).max(DVec3::ZERO);
    let hdr_tol =
        (a * diffuse * ALBEDO_REL + emissive * ALBEDO_REL + sensitivity * NORMAL_ABS + surface_tol)
            * scene.exposure as f64
            + DVec3::splat(1e-5);
    let enc = |x: f64| (linear_to_srgb(tone_map(x)) * 255.0).round() as u8;
    Shaded {
        hdr: exposed,
        hdr_tol,
        rgb8: [enc(exposed.x), enc(exposed.y), enc(exposed.z)],
        l0,
    }
}
