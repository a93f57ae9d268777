//! Shadow maps between objects (docs/lighting.md): one depth atlas per
//! prepared scene, tiles assigned to lights at prepare (a directional light
//! gets one tile per cascade, a spot light one), and per frame the tiles'
//! light views: cascades fitted to the camera's view, stable under camera
//! motion, and the spot's perspective.
//!
//! Invariants:
//! - The atlas always exists (1×1 when no light has a map) so every
//!   material pipeline can bind it; its tiles are square, `tile` texels,
//!   in a grid of `cols` columns.
//! - A cascade's extent depends only on the camera's projection and the
//!   split distances (a bounding sphere of its slice of the view frustum),
//!   and its centre is snapped to whole texels in a light basis that
//!   depends only on the light's direction: moving or turning the camera
//!   moves the texel grid by whole texels, so shadow edges do not crawl.
//! - A tile's depth range covers the whole scene's bounds along the light,
//!   so casters outside the view frustum still cast into it.

use cobble_scene::{Light, LightKind, ShadowSettings};
use cobble_vk::{vk, Device, Image, ImageDesc, Sampler};
use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::camera::Eye;

use crate::error::{RenderError, Result};
use crate::lights::{LightLayout, LightUniforms, MAX_TILES};

/// Depth format of the atlas.
pub const ATLAS_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// Blend of logarithmic and uniform split distances (1 = logarithmic).
const SPLIT_LAMBDA: f32 = 0.92;

/// Receiver offsets in tile texels (docs/lighting.md, "Bias"): along the
/// shading normal (scaled by sin of the light's angle to it) and toward
/// the light.
pub const NORMAL_OFFSET_TEXELS: f32 = 1.5;
/// Offset toward the light, in tile texels.
pub const LIGHT_OFFSET_TEXELS: f32 = 1.0;
/// Slope factor of the offset toward the light: times tan of the light's
/// angle to the normal (clamped to 10), in tile texels.
pub const SLOPE_OFFSET_TEXELS: f32 = 1.5;
/// Spacing of the 3 × 3 PCF taps, in atlas texels.
pub const PCF_SPACING_TEXELS: f32 = 1.0;

/// One tile's view for one frame.
#[derive(Clone, Copy, Debug)]
pub struct TileView {
    /// World to clip of the tile's light view (what the caster pass draws with).
    pub view_proj: Mat4,
    /// The caster pass's eye: a direction toward the light (orthographic)
    /// or the light's position.
    pub eye: Vec3,
    /// Whether the view is a perspective one (a spot light).
    pub perspective: bool,
    /// World size of one texel (orthographic), or per unit of distance.
    pub texel: f32,
}

/// The tiles of a prepared scene's shadow-map atlas (CPU only): which
/// light has which tiles, and where each tile is.
#[derive(Clone, Debug)]
pub(crate) struct AtlasLayout {
    /// Texels per side of one tile.
    pub tile: u32,
    /// Tile columns of the atlas.
    pub cols: u32,
    /// Per light: (first tile, tiles) for lights with a map.
    pub assignment: Vec<Option<(u32, u32)>>,
    /// Cascades per directional light.
    pub cascades: u32,
    /// Tiles in use.
    pub tiles: u32,
    /// The atlas's size in texels (1×1 without tiles).
    pub width: u32,
    /// Its height.
    pub height: u32,
}

impl AtlasLayout {
    /// The tiles of `lights` laid out as `layout`, `tile` texels a side.
    pub fn new(
        lights: &[Light],
        layout: &LightLayout,
        settings: &ShadowSettings,
        tile: u32,
    ) -> AtlasLayout {
        let cascades = settings.cascades.clamp(1, 4);
        let mut assignment = Vec::new();
        let mut tiles = 0u32;
        for (i, l) in lights.iter().enumerate() {
            if layout.map_mask & (1 << i) == 0 {
                assignment.push(None);
                continue;
            }
            let n = if l.kind == LightKind::Directional {
                cascades
            } else {
                1
            };
            assignment.push(Some((tiles, n)));
            tiles += n;
        }
        debug_assert!(tiles as usize <= MAX_TILES);
        let cols = (tiles as f32).sqrt().ceil().max(1.0) as u32;
        let rows = tiles.div_ceil(cols).max(1);
        let (width, height) = if tiles == 0 {
            (1, 1)
        } else {
            (cols * tile, rows * tile)
        };
        AtlasLayout {
            tile,
            cols,
            assignment,
            cascades,
            tiles,
            width,
            height,
        }
    }

    /// Pixel rectangle (x, y, size) of tile `t` in the atlas.
    pub fn tile_rect(&self, t: u32) -> (u32, u32, u32) {
        (
            (t % self.cols) * self.tile,
            (t / self.cols) * self.tile,
            self.tile,
        )
    }
}

/// The shadow-map atlas's image of a prepared scene.
pub(crate) struct ShadowAtlas {
    pub image: Image,
    pub sampler: Sampler,
}

impl ShadowAtlas {
    /// The atlas image of `layout`; an input error naming `shadows.size`
    /// when it is larger than the device allows.
    pub fn new(device: &Device, layout: &AtlasLayout) -> Result<ShadowAtlas> {
        let (w, h, tiles, tile) = (layout.width, layout.height, layout.tiles, layout.tile);
        let max = device.adapter().max_image_dimension_2d;
        if w > max || h > max {
            return Err(RenderError::Limit {
                field: "shadows.size".into(),
                message: format!(
                    "{tiles} shadow-map tiles of {tile}² need a {w}×{h} atlas, larger than this \
                     device's {max} (use a smaller size or fewer cascades)"
                ),
            });
        }
        let image = Image::new(
            device,
            &ImageDesc {
                name: "shadow atlas",
                width: w,
                height: h,
                mips: 1,
                format: ATLAS_FORMAT,
                // Transfer source: tests read the atlas back.
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC,
            },
        )?;
        let sampler = Sampler::shadow(device, "shadow atlas")?;
        Ok(ShadowAtlas { image, sampler })
    }
}

/// Bounds of everything that can cast: a world-space box.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Bounds {
    /// The box's eight corners (bit 0: x, bit 1: y, bit 2: z at `max`).
    pub(crate) fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            )
        })
    }
}

/// Most cascades of a directional light.
pub const MAX_CASCADES: usize = 4;

/// Split distances (view depth) of `n` cascades (at most
/// [`MAX_CASCADES`]) over `[near, far]`: the practical scheme, a blend of
/// logarithmic and uniform splits; entries from `n` on are unused (0).
pub fn cascade_splits(near: f32, far: f32, n: u32) -> [f32; MAX_CASCADES] {
    let mut out = [0.0; MAX_CASCADES];
    let n = n.min(MAX_CASCADES as u32);
    for i in 1..=n {
        let f = i as f32 / n as f32;
        let log = near * (far / near).powf(f);
        let uni = near + (far - near) * f;
        out[i as usize - 1] = SPLIT_LAMBDA * log + (1.0 - SPLIT_LAMBDA) * uni;
    }
    out
}

/// Vulkan clip (y down) from a right-handed projection.
fn flip_y(mut proj: Mat4) -> Mat4 {
    proj.y_axis.y = -proj.y_axis.y;
    proj
}

/// An up vector not parallel to `dir`.
fn up_for(dir: Vec3) -> Vec3 {
    if dir.y.abs() < 0.99 {
        Vec3::Y
    } else {
        Vec3::X
    }
}

/// The cascade covering view depths `[z0, z1]` of `eye` for the
/// directional light toward `toward`, `size` texels.
pub(crate) fn cascade_view(
    eye: &Eye,
    z0: f32,
    z1: f32,
    toward: Vec3,
    size: u32,
    scene: &Bounds,
) -> TileView {
    // The slice's bounding sphere, centred on the window's central ray
    // where the rings of a centred frustum's slice are equally far (so it
    // depends only on the projection and the splits), widened to every
    // corner of the slice (an off-axis or orthographic window).
    let [lo, hi] = eye.window;
    let (mid, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let scale = |z: f32| if eye.ortho { 1.0 } else { z };
    let h0 = half.length_squared() * scale(z0) * scale(z0);
    let h1 = half.length_squared() * scale(z1) * scale(z1);
    let zc = ((z0 + z1) * 0.5 + (h1 - h0) / (2.0 * (z1 - z0).max(1e-6))).clamp(z0, z1);
    let mut radius = ((zc - z0) * (zc - z0) + h0)
        .max((z1 - zc) * (z1 - zc) + h1)
        .sqrt();
    let centre = eye.point(zc, mid);
    if mid != Vec2::ZERO {
        for z in [z0, z1] {
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                let corner = eye.point(z, mid + half * Vec2::new(sx, sy));
                radius = radius.max(corner.distance(centre));
            }
        }
    }
    // Rounded up so the extent does not jitter with rounding.
    let radius = (radius * 16.0).ceil() / 16.0;

    // Light basis from the direction only; the centre snapped to texels in it.
    let dir = toward.normalize_or(Vec3::Y);
    let lx = up_for(dir).cross(dir).normalize();
    let ly = dir.cross(lx);
    let texel = 2.0 * radius / size as f32;
    let snap = |v: f32| (v / texel).floor() * texel;
    let cx = snap(centre.dot(lx));
    let cy = snap(centre.dot(ly));
    // Depth along the light over the scene's bounds (and the sphere).
    let (mut dmin, mut dmax) = (centre.dot(dir) - radius, centre.dot(dir) + radius);
    for c in scene.corners() {
        dmin = dmin.min(c.dot(dir));
        dmax = dmax.max(c.dot(dir));
    }
    let pad = 0.01 * (dmax - dmin).max(1.0);
    let eye = lx * cx + ly * cy + dir * (dmax + pad);
    let view = Mat4::look_at_rh(eye, eye - dir, ly);
    let proj = flip_y(Mat4::orthographic_rh(
        -radius,
        radius,
        -radius,
        radius,
        0.0,
        dmax - dmin + 2.0 * pad,
    ));
    TileView {
        view_proj: proj * view,
        eye: dir,
        perspective: false,
        texel,
    }
}

/// The perspective view of spot light `l`, `size` texels.
pub fn spot_view(l: &Light, size: u32) -> TileView {
    let axis = l.direction.normalize_or(Vec3::NEG_Y);
    // The cone and a texel of margin for the PCF kernel.
    let half = (l.outer_deg.to_radians() + 2.0 / size as f32).min(1.55);
    let near = (l.range * 0.002).max(0.005);
    let view = Mat4::look_at_rh(l.position, l.position + axis, up_for(axis));
    let proj = flip_y(Mat4::perspective_rh(
        2.0 * half,
        1.0,
        near,
        l.range.max(near * 2.0),
    ));
    TileView {
        view_proj: proj * view,
        eye: l.position,
        perspective: true,
        texel: 2.0 * half.tan() / size as f32,
    }
}

/// The tiles' views of one frame and the block's shadow members: fills
/// `block` (tiles, cascades, bias) and each light's tile fields, and
/// appends the views to `views` in tile order.
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan(
    atlas: &AtlasLayout,
    lights: &[Light],
    eye: &Eye,
    settings: &ShadowSettings,
    scene: &Bounds,
    block: &mut LightUniforms,
    views: &mut Vec<TileView>,
) {
    let far = settings.distance.unwrap_or(eye.far).min(eye.far);
    // An infinite far plane: the cascades end where the scene does.
    let far = if far.is_finite() {
        far
    } else {
        scene
            .corners()
            .iter()
            .map(|c| (*c - eye.position).dot(eye.forward))
            .fold(eye.near * 2.0, f32::max)
    };
    let near = eye.near.min(far * 0.5);
    let splits = cascade_splits(near, far, atlas.cascades);
    let splits = &splits[..atlas.cascades as usize];
    for (k, s) in splits.iter().enumerate() {
        block.cascade_far[k] = *s;
    }
    let (aw, ah) = (atlas.width as f32, atlas.height as f32);
    block.forward[3] = 1.0 / aw;
    block.bias = [
        NORMAL_OFFSET_TEXELS,
        LIGHT_OFFSET_TEXELS,
        PCF_SPACING_TEXELS,
        SLOPE_OFFSET_TEXELS,
    ];
    for (i, l) in lights.iter().enumerate() {
        let Some((first, n)) = atlas.assignment.get(i).copied().flatten() else {
            continue;
        };
        block.light[i].radiance[3] = first as f32;
        block.light[i].cone[2] = n as f32;
        for k in 0..n {
            let v = if l.kind == LightKind::Directional {
                let z0 = if k == 0 { near } else { splits[k as usize - 1] };
                cascade_view(eye, z0, splits[k as usize], l.direction, atlas.tile, scene)
            } else {
                spot_view(l, atlas.tile)
            };
            let t = first + k;
            let (x, y, s) = atlas.tile_rect(t);
            // Clip [-1, 1]² to the tile's atlas UV; depth kept.
            let to_uv = Mat4::from_cols(
                Vec4::new(0.5 * s as f32 / aw, 0.0, 0.0, 0.0),
                Vec4::new(0.0, 0.5 * s as f32 / ah, 0.0, 0.0),
                Vec4::new(0.0, 0.0, 1.0, 0.0),
                Vec4::new(
                    (x as f32 + 0.5 * s as f32) / aw,
                    (y as f32 + 0.5 * s as f32) / ah,
                    0.0,
                    1.0,
                ),
            );
            let tu = t as usize;
            block.tile_matrix[tu] = (to_uv * v.view_proj).to_cols_array();
            block.tile_rect[tu] = [
                x as f32 / aw,
                y as f32 / ah,
                (x + s) as f32 / aw,
                (y + s) as f32 / ah,
            ];
            block.tile_texel[tu] = [v.texel, v.perspective as u32 as f32, 0.0, 0.0];
            views.push(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{projection, CameraMatrices, DepthConvention, ViewCamera};
    use cobble_scene::Camera;

    fn eye(cam: &Camera) -> Eye {
        Eye::new(
            &ViewCamera::Scene(cam.clone()),
            1.0,
            DepthConvention::Standard,
        )
        .unwrap()
    }

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(0.0, 1.0, 3.0),
            target: Vec3::new(0.0, 0.0, -2.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            near: 0.05,
            far: 60.0,
        }
    }

    /// Splits grow, end at the far distance, and blend toward logarithmic.
    #[test]
    fn splits_are_increasing_and_end_at_far() {
        let s = cascade_splits(0.05, 60.0, 4);
        assert_eq!(s.len(), 4);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
        assert!((s[3] - 60.0).abs() < 1e-3);
        assert!(s[0] < 60.0 / 4.0, "first split is closer than uniform");
    }

    /// The cascade's sphere holds every corner of its frustum slice, and
    /// translating the camera by a fraction of a texel moves the snapped
    /// projection by a whole number of texels (or not at all).
    #[test]
    fn cascade_covers_its_slice_and_snaps_to_texels() {
        let cam = camera();
        let bounds = Bounds {
            min: Vec3::splat(-20.0),
            max: Vec3::splat(20.0),
        };
        let dir = Vec3::new(-0.7, 0.35, -0.45).normalize();
        let v = cascade_view(&eye(&cam), 0.05, 4.0, dir, 1024, &bounds);
        let fwd = (cam.target - cam.position).normalize();
        let right = fwd.cross(cam.up).normalize();
        let up = right.cross(fwd);
        let t = (25f32).to_radians().tan();
        for z in [0.05f32, 4.0] {
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                let p = cam.position + fwd * z + right * (sx * t * z) + up * (sy * t * z);
                let c = v.view_proj * p.extend(1.0);
                assert!(c.x.abs() <= 1.0 && c.y.abs() <= 1.0, "{p} outside: {c}");
                assert!((0.0..=1.0).contains(&c.z), "{p} depth {c}");
            }
        }
        let origin = v.view_proj * Vec4::new(0.0, 0.0, 0.0, 1.0);
        for k in 1..20 {
            let mut moved = cam.clone();
            let d = Vec3::new(0.0013 * k as f32, 0.0, -0.0007 * k as f32);
            moved.position += d;
            moved.target += d;
            let w = cascade_view(&eye(&moved), 0.05, 4.0, dir, 1024, &bounds);
            let o = w.view_proj * Vec4::new(0.0, 0.0, 0.0, 1.0);
            // NDC spans 2 over 1024 texels.
            let shift = (o.truncate() - origin.truncate()) * 512.0;
            assert!((shift.x - shift.x.round()).abs() < 1e-2, "x shift {shift}");
            assert!((shift.y - shift.y.round()).abs() < 1e-2, "y shift {shift}");
        }
    }

    /// For off-axis and orthographic host cameras in both depth
    /// conventions, every corner of a cascade's slice lies inside its
    /// tile (x, y in the clip square, depth in [0, 1]).
    #[test]
    fn cascades_of_host_cameras_cover_their_slices() {
        let bounds = Bounds {
            min: Vec3::splat(-20.0),
            max: Vec3::splat(20.0),
        };
        let dir = Vec3::new(-0.3, 0.8, 0.2).normalize();
        let view = Mat4::look_at_rh(Vec3::new(1.0, 2.0, 4.0), Vec3::ZERO, Vec3::Y);
        for depth in [DepthConvention::Standard, DepthConvention::ReverseZ] {
            for proj in [
                projection::off_axis(-0.02, 0.07, -0.05, 0.01, 0.05, 30.0, depth),
                projection::orthographic(-3.0, 1.0, -1.0, 2.0, 0.1, 30.0, depth),
            ] {
                let e =
                    Eye::new(&ViewCamera::Host(CameraMatrices { view, proj }), 1.0, depth).unwrap();
                let (z0, z1) = (0.5, 6.0);
                let v = cascade_view(&e, z0, z1, dir, 512, &bounds);
                let inv = (proj * view).inverse();
                let (dn, df) = if depth.reversed() {
                    (1.0, 0.0)
                } else {
                    (0.0, 1.0)
                };
                for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                    // The slice's corners: on the corner rays (or lines) of
                    // the host's frustum, at view depths z0 and z1.
                    let a = inv.project_point3(Vec3::new(sx, sy, dn));
                    let b = inv.project_point3(Vec3::new(sx, sy, df));
                    for z in [z0, z1] {
                        let t = (z - (a - e.position).dot(e.forward)) / (b - a).dot(e.forward);
                        let p = a + (b - a) * t;
                        let c = v.view_proj * p.extend(1.0);
                        assert!(
                            c.x.abs() <= 1.0 && c.y.abs() <= 1.0,
                            "{depth:?} {p} outside: {c}"
                        );
                        assert!((0.0..=1.0).contains(&c.z), "{p} depth {c}");
                    }
                }
            }
        }
    }
}
