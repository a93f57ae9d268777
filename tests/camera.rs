//! An independent check of the rays the AOVs carry (`entry.u`, `entry.v`,
//! `ppd.u`, `ppd.v`), the input of the exact reference: each covered
//! pixel's view ray is recomputed on the CPU in f64 from the camera
//! geometry, the object transform and the mesh (`tests/common/rays.rs`),
//! and the entry UV and parallax offset vector the documented conventions
//! predict (docs/material.md, "Conventions") are compared with what the
//! renderer wrote. The height equation and the exact reference cannot see
//! a wrong ray (they take it from the AOVs); this test can: a parallax
//! offset of the wrong length or sign, a dropped handedness, a shifted
//! entry.
//!
//! Cases: planes, spheres, an OBJ mesh and a UV-mirrored OBJ quad, at
//! oblique views, each with an object under a non-uniform scale and (the
//! built-ins) one under a mirroring transform (negative determinant).
//!
//! Per object it asserts: the GPU's coverage agrees with the CPU rays
//! away from silhouettes; the CPU camera agrees with `Camera::view_proj`;
//! the mesh's `tangent.w` times the determinant's sign agrees with the
//! handedness the geometry gives; and on at least [`MIN_PASS`] of the
//! compared pixels (at least [`MIN_COMPARED`] of those covered) the entry
//! is within [`entry_tol`] texels and ppd within [`PPD_REL`] relative,
//! bounds derived from f32 arithmetic at this size in their comments.
//! Pixels within [`MARGIN`] pixels of a discontinuity of the CPU rays
//! (a silhouette, a UV seam) or at views more grazing than [`MIN_VZ`] are
//! excluded and counted.

use crate::common;
#[path = "common/rays.rs"]
mod rays;

use std::path::Path;

use cobble::scene::mesh::{Mesh, Shape};
use cobble::scene::{Object, Scene};
use cobble::{projection, CameraMatrices, DepthConvention, View, ViewCamera};
use cobble::{Aov, RenderOptions, Renderer};
use glam::{DMat4, DVec2, Mat4, Quat, Vec2, Vec3};
use rays::{Cam, Hit, Tri};

/// Render size: not square, so an aspect error shows.
const W: u32 = 192;
const H: u32 = 144;

/// Pixels whose ray, moved by this many pixels along x or y, hits another
/// object, nothing, or a triangle sharing no vertex with the centre's are
/// at a discontinuity of the rays (a silhouette, an occlusion edge or a
/// UV or tangent seam, where the mesh splits vertices): the rasteriser's
/// f32 edge functions and 8-bit sub-pixel vertex snapping may put such a
/// pixel on the other side, so it is excluded. Along an edge shared by two
/// triangles the attributes are continuous and nothing is excluded.
const MARGIN: f64 = 1.0 / 32.0;

/// Relative bound on |Δppd| / |ppd|. A small turn δ of the frame (or of
/// V) changes `V.xy / V.z` by about δ / V.z relative, at most 10 δ for the
/// views compared (V.z ≥ [`MIN_VZ`]). The shader's frame is the f32
/// interpolation of the normal and tangent at a sample point known to
/// about 2e-4 pixel (see [`entry_tol`]); on the curved meshes the normal
/// turns by at most ~0.02 rad per pixel (64 segments around a sphere of
/// under 60 pixels' radius), so δ ≤ 4e-6 from the position, plus the
/// f32 rounding of the normalisations and of V (a few 1e-7): 10 δ ≤ 5e-5,
/// bounded by 1e-4.
const PPD_REL: f64 = 1e-4;

/// Pixels at a view this grazing (V.z below it) are excluded: the bound
/// above assumes 1/V.z ≤ 10.
const MIN_VZ: f64 = 0.1;

/// The entry bound in texels at a pixel covering `texels_per_px` texels.
/// The GPU evaluates the perspective-correct UV at the pixel centre
/// relative to vertex positions computed in f32: clip coordinates of
/// world points within a few units carry a relative error of a few ulps
/// (≈ 2e-7), i.e. ≈ 2e-5 pixel of a 192-pixel frame after the viewport
/// transform, and the rasteriser's f32 interpolation planes, evaluated up
/// to 192 pixels from their origin, add ≈ 1e-5 pixel: 2e-4 pixel bounds
/// both with a margin of 5, times the texels per pixel. The UV itself
/// (below 4 in these scenes) rounds at 2.4e-7 × 4 UV per operation, 5e-4
/// texel of a 512-texel map; a few roundings through the interpolation
/// and the perspective divide: 1e-3 texel.
fn entry_tol(texels_per_px: f64) -> f64 {
    1e-3 + 2e-4 * texels_per_px
}

/// Compared pixels must be at least this fraction of the object's covered
/// pixels (the rest excluded at discontinuities or grazing views)...
const MIN_COMPARED: f64 = 0.95;
/// ...and at least this fraction of the compared pixels within both bounds.
const MIN_PASS: f64 = 0.99;

fn opts() -> RenderOptions {
    RenderOptions {
        width: W,
        height: H,
        aov: true,
        draw_lod: false,
        shadow_maps: false,
        ..Default::default()
    }
}

/// Shadows off on every material, so every covered pixel is a plain ray.
fn without_shadows(mut scene: Scene) -> Scene {
    for m in &mut scene.materials {
        m.params.shadows = false;
        assert!(m.params.depth_scale > 0.0, "material {} is flat", m.name);
    }
    scene
}

fn object(name: &str, mesh: Mesh, transform: Mat4, uv_max: f32) -> Object {
    Object {
        name: name.into(),
        mesh: mesh.into(),
        material: 0,
        transform,
        uv_max,
        motion: None,
        skin: None,
    }
}

fn load(rel: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    cobble::scene::load::load_scene(&p).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Per-object figures of one comparison.
#[derive(Debug, Default)]
struct Figures {
    covered: usize,
    compared: usize,
    excluded_edge: usize,
    excluded_grazing: usize,
    /// Covered by the GPU where the CPU ray hits nothing (or another
    /// object), or the reverse, away from any discontinuity.
    coverage_mismatch: usize,
    entry_fail: usize,
    ppd_fail: usize,
    /// Largest entry error (texels) and its ratio to the bound.
    entry_max: f64,
    entry_ratio: f64,
    /// Largest relative ppd error.
    ppd_max: f64,
    /// Largest distance (pixels) of the CPU hit, projected by the
    /// renderer's `Camera::view_proj`, from the pixel centre.
    proj_max: f64,
    /// Triangles hit whose `tangent.w × det sign` disagrees with the
    /// geometric handedness (counted once per pixel).
    sign_disagree: usize,
    /// Pixels whose geometric handedness is negative (B = −N × T).
    negative_sign: usize,
}

fn shares_vertex(a: &Tri, b: &Tri) -> bool {
    a.object == b.object && a.idx.iter().any(|i| b.idx.contains(i))
}

/// The CPU rays of a frame: through every pixel centre, and moved by
/// [`MARGIN`] along +x, −x, +y, −y.
struct CpuRays {
    cam: Cam,
    tris: Vec<Tri>,
    centre: Vec<Option<Hit>>,
    moved: Vec<Vec<Option<Hit>>>,
}

impl CpuRays {
    fn new(scene: &Scene, cam: Cam) -> CpuRays {
        let tris = rays::world_triangles(scene);
        let centre = rays::cast(&cam, &tris, DVec2::ZERO);
        let moved = [(MARGIN, 0.0), (-MARGIN, 0.0), (0.0, MARGIN), (0.0, -MARGIN)]
            .iter()
            .map(|&(x, y)| rays::cast(&cam, &tris, DVec2::new(x, y)))
            .collect();
        CpuRays {
            cam,
            tris,
            centre,
            moved,
        }
    }

    /// The object the centre ray of pixel `k` hits.
    fn object(&self, k: usize) -> Option<usize> {
        self.centre[k].map(|h| self.tris[h.tri].object)
    }

    /// Away from discontinuities: every moved ray hits a triangle sharing
    /// a vertex with the centre ray's.
    fn stable(&self, k: usize) -> bool {
        self.centre[k].is_some_and(|h| {
            self.moved
                .iter()
                .all(|m| m[k].is_some_and(|o| shares_vertex(&self.tris[h.tri], &self.tris[o.tri])))
        })
    }

    /// No ray of pixel `k` hits anything: inside the background.
    fn empty(&self, k: usize) -> bool {
        self.centre[k].is_none() && self.moved.iter().all(|m| m[k].is_none())
    }

    /// Texels (of a `tex`-sized map) per pixel at a stable pixel `k`, from
    /// the moved rays' UVs.
    fn texels_per_px(&self, k: usize, tex: DVec2) -> f64 {
        let uv = |m: &Vec<Option<Hit>>| {
            let h = m[k].expect("a stable pixel's moved rays hit");
            let t = &self.tris[h.tri];
            t.uv[0] * h.bary[0] + t.uv[1] * h.bary[1] + t.uv[2] * h.bary[2]
        };
        let jx = (uv(&self.moved[0]) - uv(&self.moved[1])) * tex / (2.0 * MARGIN);
        let jy = (uv(&self.moved[2]) - uv(&self.moved[3])) * tex / (2.0 * MARGIN);
        jx.length().max(jy.length())
    }
}

/// The AOV planes compared.
struct Planes<'a> {
    entry: [&'a [f32]; 2],
    ppd: [&'a [f32]; 2],
    coverage: &'a [f32],
    object: &'a [f32],
}

impl<'a> Planes<'a> {
    fn of(aov: &'a Aov) -> Planes<'a> {
        let ch = |n: &str| aov.channel(n).unwrap_or_else(|| panic!("AOV channel {n}"));
        Planes {
            entry: [ch("entry.u"), ch("entry.v")],
            ppd: [ch("ppd.u"), ch("ppd.v")],
            coverage: ch("coverage"),
            object: ch("object"),
        }
    }

    /// The object the GPU shaded with a parallax material at pixel `k`.
    fn object(&self, k: usize) -> Option<usize> {
        (self.coverage[k] == 1.0 && self.object[k] >= 1.0).then(|| self.object[k] as usize - 1)
    }
}

/// Compares the AOVs of one frame with the CPU rays; figures per object.
fn compare(scene: &Scene, aov: &Aov, eye: &Eye) -> Vec<Figures> {
    let cpu = CpuRays::new(scene, eye.cam());
    let planes = Planes::of(aov);
    let mut figs: Vec<Figures> = scene.objects.iter().map(|_| Figures::default()).collect();
    for k in 0..(W * H) as usize {
        let gpu = planes.object(k);
        if let Some(g) = gpu {
            figs[g].covered += 1;
        }
        match (gpu, cpu.object(k)) {
            (None, None) => {}
            (Some(g), Some(c)) if g == c && cpu.stable(k) => {
                measure(scene, &cpu, &planes, k, eye.view_proj, &mut figs[g]);
            }
            (g, c) => {
                let f = &mut figs[g.or(c).unwrap()];
                // Both see the same object at a discontinuity, or they
                // disagree there: excluded. Disagreeing away from any
                // discontinuity (or inside the background): a mismatch.
                let agree = g == c;
                if !agree && (cpu.stable(k) || cpu.empty(k)) {
                    f.coverage_mismatch += 1;
                } else {
                    f.excluded_edge += 1;
                }
            }
        }
    }
    figs
}

/// Compares stable pixel `k` of object `f`: entry and ppd against the
/// CPU ray's, and the CPU camera against the renderer's world-to-clip
/// matrix `view_proj`.
fn measure(
    scene: &Scene,
    cpu: &CpuRays,
    planes: &Planes,
    k: usize,
    view_proj: DMat4,
    f: &mut Figures,
) {
    let hit = cpu.centre[k].expect("a stable pixel has a hit");
    let tri = &cpu.tris[hit.tri];
    let material = &scene.materials[scene.objects[tri.object].material];
    let ds = f64::from(material.params.depth_scale);
    let e = match rays::expected(&cpu.cam, &cpu.tris, &hit, ds) {
        Some(e) if e.vz >= MIN_VZ => e,
        _ => {
            f.excluded_grazing += 1;
            return;
        }
    };
    f.compared += 1;
    if tri.tw.iter().any(|&w| w.signum() != e.sign) {
        f.sign_disagree += 1;
    }
    if e.sign < 0.0 {
        f.negative_sign += 1;
    }
    let centre = DVec2::new((k as u32 % W) as f64 + 0.5, (k as u32 / W) as f64 + 0.5);
    let q = rays::project_clip(view_proj, W, H, e.point);
    f.proj_max = f.proj_max.max((q - centre).length());

    let tex = DVec2::new(material.height.width as f64, material.height.height as f64);
    let at = |p: &[&[f32]; 2]| DVec2::new(f64::from(p[0][k]), f64::from(p[1][k]));
    let (entry, ppd) = (at(&planes.entry), at(&planes.ppd));
    let entry_err = ((entry - e.entry) * tex).length();
    let tol = entry_tol(cpu.texels_per_px(k, tex));
    f.entry_max = f.entry_max.max(entry_err);
    f.entry_ratio = f.entry_ratio.max(entry_err / tol);
    let ppd_err = (ppd - e.ppd).length() / e.ppd.length().max(0.1 * ds);
    f.ppd_max = f.ppd_max.max(ppd_err);
    let (entry_ok, ppd_ok) = (entry_err <= tol, ppd_err <= PPD_REL);
    f.entry_fail += usize::from(!entry_ok);
    f.ppd_fail += usize::from(!ppd_ok);
    if !(entry_ok && ppd_ok) && f.entry_fail + f.ppd_fail <= 3 {
        eprintln!(
            "  pixel {centre}: entry {entry} expected {} ({entry_err:.2e} texel, bound {tol:.2e}); \
             ppd {ppd} expected {} (relative {ppd_err:.2e}); V.z {:.3}",
            e.entry, e.ppd, e.vz
        );
    }
}

/// Renders `scene` with AOVs (validation on, log clean) and checks every
/// object's rays; `negative` lists objects whose frame must be
/// left-handed somewhere (a mirrored transform or mirrored UVs), so the
/// handedness is exercised.
fn check(name: &str, scene: Scene, negative: &[usize]) {
    check_from(name, scene, negative, None)
}

/// How a case is seen: the scene camera, or a host camera at its pose
/// whose window spans the view slopes `lo..hi` (off-axis), given to the
/// renderer as matrices (`cobble::projection::off_axis`, reverse-Z, an
/// infinite far plane).
struct Eye {
    camera: cobble::scene::Camera,
    window: Option<(Vec2, Vec2)>,
    view_proj: DMat4,
}

impl Eye {
    fn new(camera: cobble::scene::Camera, window: Option<(Vec2, Vec2)>) -> Eye {
        let view_proj = match window {
            None => camera.view_proj(W as f32 / H as f32).as_dmat4(),
            Some(w) => {
                let m = Eye::matrices(&camera, w);
                (m.proj * m.view).as_dmat4()
            }
        };
        Eye {
            camera,
            window,
            view_proj,
        }
    }

    fn matrices(c: &cobble::scene::Camera, (lo, hi): (Vec2, Vec2)) -> CameraMatrices {
        let n = c.near;
        CameraMatrices {
            view: Mat4::look_at_rh(c.position, c.target, c.up),
            proj: projection::off_axis(
                lo.x * n,
                hi.x * n,
                lo.y * n,
                hi.y * n,
                n,
                f32::INFINITY,
                DepthConvention::ReverseZ,
            ),
        }
    }

    /// The CPU camera: built from the pose and the window, not from any
    /// matrix.
    fn cam(&self) -> Cam {
        match self.window {
            None => Cam::new(&self.camera, W, H),
            Some((lo, hi)) => Cam::with_window(&self.camera, lo.as_dvec2(), hi.as_dvec2(), W, H),
        }
    }

    /// The view and options the renderer is given.
    fn view(&self, scene: &Scene) -> (View, RenderOptions) {
        let mut view = View::of(scene);
        let mut o = opts();
        if let Some(w) = self.window {
            view.camera = ViewCamera::Host(Eye::matrices(&self.camera, w));
            o.depth_convention = DepthConvention::ReverseZ;
        }
        (view, o)
    }
}

/// [`check`] seen through `window` (see [`Eye`]).
fn check_from(name: &str, scene: Scene, negative: &[usize], window: Option<(Vec2, Vec2)>) {
    let scene = without_shadows(scene);
    let eye = Eye::new(scene.camera.clone(), window);
    let (view, o) = eye.view(&scene);
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&scene, &o).unwrap();
    let frame = r.render(&mut p, &view, &o).unwrap();
    let aov = frame.aov.as_ref().expect("AOVs were asked for");
    let figs = compare(&scene, aov, &eye);
    for (o, f) in figs.iter().enumerate() {
        eprintln!("{name} object {o} ({}): {f:?}", scene.objects[o].name);
    }
    for (o, f) in figs.iter().enumerate() {
        let what = format!("{name}, object {o} ({})", scene.objects[o].name);
        assert!(
            f.covered >= 1000,
            "{what}: only {} covered pixels (the view must show the object)",
            f.covered
        );
        assert!(
            f.coverage_mismatch <= f.covered / 1000,
            "{what}: coverage differs from the CPU rays away from any edge at {} of {} pixels",
            f.coverage_mismatch,
            f.covered
        );
        assert!(
            f.compared as f64 >= MIN_COMPARED * f.covered as f64,
            "{what}: only {} of {} covered pixels compared ({} at discontinuities, {} grazing)",
            f.compared,
            f.covered,
            f.excluded_edge,
            f.excluded_grazing
        );
        assert!(
            f.proj_max < 1e-3,
            "{what}: the CPU camera disagrees with the renderer's view-projection by {:.2e} px",
            f.proj_max
        );
        assert_eq!(
            f.sign_disagree, 0,
            "{what}: tangent.w × det sign disagrees with the geometric handedness (B along ∂P/∂v)"
        );
        let pass = |fails: usize| 1.0 - fails as f64 / f.compared as f64;
        assert!(
            pass(f.ppd_fail) >= MIN_PASS,
            "{what}: ppd differs from −depth_scale·V.xy/V.z of the camera ray by more than {PPD_REL} \
             relative at {} of {} pixels (largest {:.2e})",
            f.ppd_fail,
            f.compared,
            f.ppd_max
        );
        assert!(
            pass(f.entry_fail) >= MIN_PASS,
            "{what}: entry differs from the UV at the camera ray's hit beyond the bound at {} of {} \
             pixels (largest {:.2e} texel, {:.1}× the bound)",
            f.entry_fail,
            f.compared,
            f.entry_max,
            f.entry_ratio
        );
    }
    for &o in negative {
        assert!(
            figs[o].negative_sign > 0,
            "{name}, object {o}: no left-handed frame seen (the case does not exercise handedness)"
        );
    }
    common::assert_clean(&d);
}

/// Two cobbled planes seen 55–65° from their normal: one scaled
/// non-uniformly (1.6, 1, 0.6) and turned, one mirrored (x scale −1, a
/// negative determinant).
#[test]
fn plane_rays_match_the_camera() {
    check("planes", planes(), &[0]);
}

/// The planes through an off-axis reverse-Z host camera with an infinite
/// far plane: its window (view slopes) is shifted right and down of the
/// axis, so a matrix built or read with a centred window, a wrong sign of
/// the shift or the standard depth convention's near plane shows.
#[test]
fn plane_rays_match_an_off_axis_reverse_z_host_camera() {
    let window = (Vec2::new(-0.4, -0.5), Vec2::new(0.62, 0.15));
    check_from("planes, off-axis host camera", planes(), &[0], Some(window));
}

/// Two cobbled planes (see [`plane_rays_match_the_camera`]).
fn planes() -> Scene {
    let mut scene = Scene::plane();
    scene.materials[0].params.depth_scale = 0.05;
    scene.camera.position = Vec3::new(0.3, 1.0, 1.6);
    scene.camera.target = Vec3::new(0.0, 0.0, -0.1);
    let plane = || Mesh::shape(Shape::Plane { size: 1.0 }, 2.0);
    scene.objects = vec![
        object(
            "stretched",
            plane(),
            Mat4::from_scale_rotation_translation(
                Vec3::new(1.6, 1.0, 0.6),
                Quat::from_rotation_y(0.4),
                Vec3::new(-0.7, 0.0, 0.0),
            ),
            2.0,
        ),
        object(
            "mirrored",
            plane(),
            Mat4::from_scale_rotation_translation(
                Vec3::new(-0.9, 1.0, 1.1),
                Quat::from_rotation_y(-0.3),
                Vec3::new(0.8, 0.0, 0.0),
            ),
            2.0,
        ),
    ];
    scene
}

/// Two spheres seen from above the side: one scaled non-uniformly and
/// turned, one mirrored (negative determinant).
#[test]
fn sphere_rays_match_the_camera() {
    let mut scene = Scene::plane();
    scene.materials[0].params.depth_scale = 0.03;
    scene.camera.position = Vec3::new(0.7, 1.2, 2.0);
    scene.camera.target = Vec3::new(0.0, 0.3, 0.0);
    let sphere = || Mesh::shape(Shape::Sphere, 2.0);
    scene.objects = vec![
        object(
            "ellipsoid",
            sphere(),
            Mat4::from_scale_rotation_translation(
                Vec3::new(0.55, 0.4, 0.45),
                Quat::from_rotation_z(0.3) * Quat::from_rotation_y(0.5),
                Vec3::new(-0.5, 0.35, 0.0),
            ),
            2.0,
        ),
        object(
            "mirrored",
            sphere(),
            Mat4::from_scale_rotation_translation(
                Vec3::new(-0.45, 0.45, 0.45),
                Quat::from_rotation_x(0.4),
                Vec3::new(0.55, 0.35, 0.1),
            ),
            2.0,
        ),
    ];
    check("spheres", scene, &[0]);
}

/// The OBJ vase of `data/scenes/obj-mesh.toml` (its floor removed), seen
/// from that scene's camera, under a non-uniform scale.
#[test]
fn obj_mesh_rays_match_the_camera() {
    let mut scene = load("data/scenes/obj-mesh.toml");
    scene.objects.retain(|o| o.name == "vase");
    assert_eq!(scene.objects.len(), 1, "obj-mesh.toml has its vase");
    scene.objects[0].transform =
        Mat4::from_scale(Vec3::new(1.25, 0.9, 1.0)) * scene.objects[0].transform;
    check("obj mesh", scene, &[]);
}

/// The UV-mirrored quad of `data/hardcases/mirrored.toml` (u = |x|: the
/// left half's bitangent sign is negative), under a non-uniform scale.
#[test]
fn mirrored_uv_rays_match_the_camera() {
    let mut scene = load("data/hardcases/mirrored.toml");
    scene.objects[0].transform =
        Mat4::from_scale(Vec3::new(1.0, 1.0, 0.7)) * scene.objects[0].transform;
    check("mirrored UVs", scene, &[0]);
}

/// The default scene drawn offscreen into a reverse-Z depth buffer is the
/// standard picture: the same colours (up to depth-precision ties), and
/// per covered pixel the same view distance, each buffer's value turned
/// back into a distance by its convention's formula (standard `d = f (z −
/// n) / (z (f − n))`, reverse `d = n (f − z) / (z (f − n))`), not by the
/// renderer's matrices. Pixel depth, shadow maps and the LOD all run.
#[test]
fn reverse_z_draws_the_standard_picture() {
    let scene = Scene::sidewalk();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let run = |r: &mut Renderer, depth| {
        let o = RenderOptions {
            width: W,
            height: H,
            read_depth: true,
            depth_convention: depth,
            ..Default::default()
        };
        let mut p = r.prepare(&scene, &o).unwrap();
        r.render(&mut p, &View::of(&scene), &o).unwrap()
    };
    let std = run(&mut r, DepthConvention::Standard);
    let rev = run(&mut r, DepthConvention::ReverseZ);
    let (n, f) = (f64::from(scene.camera.near), f64::from(scene.camera.far));
    let (ds, dr) = (std.depth.unwrap(), rev.depth.unwrap());
    let (mut covered, mut far_off, mut colour_off, mut worst) = (0, 0, 0, 0.0f64);
    for k in 0..(W * H) as usize {
        let (a, b) = (f64::from(ds[k]), f64::from(dr[k]));
        let close = (0..4).all(|c| std.rgba8[4 * k + c].abs_diff(rev.rgba8[4 * k + c]) <= 2);
        colour_off += usize::from(!close);
        if a >= 1.0 || b <= 0.0 {
            far_off += usize::from((a >= 1.0) != (b <= 0.0));
            continue;
        }
        covered += 1;
        let z_std = n * f / (f - a * (f - n));
        let z_rev = n * f / (n + b * (f - n));
        worst = worst.max((z_std - z_rev).abs() / z_std);
    }
    eprintln!(
        "{covered} covered pixels: view distances agree within {worst:.2e} relative; \
         {far_off} background disagreements, {colour_off} colours off by more than 2"
    );
    assert!(
        covered > (W * H) as usize / 2,
        "only {covered} covered pixels"
    );
    assert_eq!(
        far_off, 0,
        "one buffer has background where the other has a surface"
    );
    // A standard buffer's f32 step near the far plane is ~6e-8 of the
    // range: relative distance steps of ~6e-8 · z / n at distance z.
    assert!(
        worst < 2e-3,
        "view distances differ by {worst:.2e} relative"
    );
    assert!(
        colour_off * 1000 <= (W * H) as usize,
        "{colour_off} pixels differ in colour"
    );
    common::assert_clean(&d);
}
