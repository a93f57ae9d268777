//! Lighting on the real driver, validation on (docs/lighting.md): several
//! lights add up linearly; point and spot lights fall off where their range
//! and cone say; no light position gives NaN; shadow maps are received at
//! the displaced point (and a test-only switch that reads them at the flat
//! polygon breaks the agreement) and cast with the relief's real profile.

use crate::common;

use cobble::scene::mesh::{Mesh, Shape};
use cobble::scene::{Light, LightKind, Object, Scene};
use cobble::vk::transfer::read_image;
use cobble::{Frame, Method, PreparedScene, RenderOptions, Renderer, View};
use cobble_truth::HeightField;
use glam::{Mat4, Vec3, Vec4};

const SIZE: u32 = 128;

fn sun(dir: Vec3) -> Light {
    Light::directional(dir.normalize(), Vec3::new(1.0, 0.95, 0.85), 1.0)
}

/// The built-in plane without ambient light, lit by `lights`.
fn plane_with(lights: Vec<Light>) -> Scene {
    let mut s = Scene::plane();
    s.ambient = 0.0;
    s.lights = lights;
    s
}

fn hdr(size: u32) -> RenderOptions {
    RenderOptions {
        width: size,
        height: size,
        hdr: true,
        read_depth: true,
        ..Default::default()
    }
}

fn render_with(r: &mut Renderer, scene: &Scene, opts: &RenderOptions) -> (Frame, PreparedScene) {
    let mut p = r.prepare(scene, opts).unwrap();
    let f = r.render(&mut p, &View::of(scene), opts).unwrap();
    (f, p)
}

fn render(r: &mut Renderer, scene: &Scene, opts: &RenderOptions) -> Frame {
    render_with(r, scene, opts).0
}

/// The world point of each pixel from the depth buffer (`None` for the
/// background).
fn world_points(scene: &Scene, f: &Frame) -> Vec<Option<Vec3>> {
    let inv = scene
        .camera
        .view_proj(f.width as f32 / f.height as f32)
        .inverse();
    let depth = f.depth.as_ref().unwrap();
    (0..(f.width * f.height) as usize)
        .map(|k| {
            let z = depth[k];
            if z >= 1.0 {
                return None;
            }
            let (x, y) = ((k as u32 % f.width) as f32, (k as u32 / f.width) as f32);
            let ndc = Vec4::new(
                (x + 0.5) / f.width as f32 * 2.0 - 1.0,
                (y + 0.5) / f.height as f32 * 2.0 - 1.0,
                z,
                1.0,
            );
            let p = inv * ndc;
            Some(p.truncate() / p.w)
        })
        .collect()
}

fn radiance(f: &Frame, k: usize) -> [f32; 3] {
    let h = f.hdr.as_ref().unwrap();
    [h[4 * k], h[4 * k + 1], h[4 * k + 2]]
}

/// Two directional lights (each with its self-shadow rays, and with and
/// without shadow maps) give, in linear HDR, the sum of the two
/// single-light frames: every pixel within 1e-4 + 1e-3 relative per
/// channel (float rounding; with maps the tiles also sit elsewhere in a
/// larger atlas). Measured: mean error 3.6e-8 of the mean radiance.
#[test]
fn two_lights_add_up() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let (a, b) = (
        sun(Vec3::new(-0.6, 0.5, -0.3)),
        sun(Vec3::new(0.5, 0.7, 0.4)),
    );
    for maps in [false, true] {
        let opts = RenderOptions {
            shadow_maps: maps,
            ..hdr(SIZE)
        };
        let fa = render(&mut r, &plane_with(vec![a.clone()]), &opts);
        let fb = render(&mut r, &plane_with(vec![b.clone()]), &opts);
        let fab = render(&mut r, &plane_with(vec![a.clone(), b.clone()]), &opts);
        let depth = fab.depth.as_ref().unwrap();
        let (mut surface, mut outside, mut abs_err, mut total) = (0, 0, 0.0f64, 0.0f64);
        let mut worst = 0.0f32;
        for (k, z) in depth.iter().enumerate() {
            if *z >= 1.0 {
                continue;
            }
            surface += 1;
            let (ra, rb, rab) = (radiance(&fa, k), radiance(&fb, k), radiance(&fab, k));
            let mut bad = false;
            for c in 0..3 {
                let e = (rab[c] - (ra[c] + rb[c])).abs();
                abs_err += e as f64;
                total += rab[c] as f64;
                let rel = e / (1e-4 + 1e-3 * rab[c].abs());
                worst = worst.max(rel);
                bad |= rel > 1.0;
            }
            outside += bad as usize;
        }
        eprintln!(
            "maps {maps}: {outside} of {surface} px outside the tolerance, worst {worst:.2}, \
             mean error / mean radiance {:.2e}",
            abs_err / total
        );
        assert!(surface > 1000, "plane in view: {surface} px");
        assert_eq!(outside, 0, "sum differs: worst error / tolerance {worst}");
        // The pair is brighter than either light alone (both contribute).
        let sum = |f: &Frame| f.hdr.as_ref().unwrap().iter().sum::<f32>();
        assert!(sum(&fab) > sum(&fa) * 1.1 && sum(&fab) > sum(&fb) * 1.1);
    }
    common::assert_clean(&d);
}

/// (1 − (d/R)⁴)²: the window of a light of range R at distance d.
fn window(d: f32, range: f32) -> f32 {
    let x = (d / range).min(1.0);
    (1.0 - x.powi(4)).powi(2)
}

/// A point light of range R against the same light of unbounded range:
/// their ratio is the window (1 − (d/R)⁴)² at every pixel within 0.02,
/// and exactly 0 beyond the range.
#[test]
fn point_light_falls_to_zero_at_its_range() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let pos = Vec3::new(0.3, 0.4, 0.2);
    let range = 1.1;
    let light = |range| Light::point(pos, range, Vec3::ONE, 0.5);
    let opts = hdr(SIZE);
    let near = plane_with(vec![light(range)]);
    let far = plane_with(vec![light(1e5)]);
    let fa = render(&mut r, &near, &opts);
    let fb = render(&mut r, &far, &opts);
    let points = world_points(&near, &fa);
    let (mut inside, mut outside, mut worst) = (0, 0, 0.0f32);
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let dist = p.distance(pos);
        let (a, b) = (radiance(&fa, k), radiance(&fb, k));
        if dist > range * 1.01 {
            outside += 1;
            assert_eq!(
                a, [0.0; 3],
                "pixel {k} at {dist:.3} beyond the range {range}"
            );
        } else if dist < range * 0.98 && b[0] > 1e-5 {
            inside += 1;
            worst = worst.max((a[0] / b[0] - window(dist, range)).abs());
        }
    }
    assert!(
        inside > 500 && outside > 500,
        "{inside} inside, {outside} outside"
    );
    assert!(worst < 0.02, "ratio vs window: worst {worst}");
    common::assert_clean(&d);
}

/// A spot light against a point light at the same place and range: full
/// inside the inner cone, zero outside the outer one, the smoothstep
/// between (within 0.02).
#[test]
fn spot_cone_edges_lie_where_the_angles_say() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let pos = Vec3::new(0.1, 0.9, -0.1);
    let (inner, outer) = (15.0f32, 25.0f32);
    let spot = Light {
        kind: LightKind::Spot,
        direction: Vec3::NEG_Y,
        inner_deg: inner,
        outer_deg: outer,
        ..Light::point(pos, 10.0, Vec3::ONE, 1.0)
    };
    let opts = hdr(SIZE);
    let s = plane_with(vec![spot]);
    let fs = render(&mut r, &s, &opts);
    let fp = render(
        &mut r,
        &plane_with(vec![Light::point(pos, 10.0, Vec3::ONE, 1.0)]),
        &opts,
    );
    let points = world_points(&s, &fs);
    let (ci, co) = (inner.to_radians().cos(), outer.to_radians().cos());
    let (mut full, mut dark, mut edge, mut worst) = (0, 0, 0, 0.0f32);
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let angle = (*p - pos).normalize().dot(Vec3::NEG_Y).acos().to_degrees();
        let (a, b) = (radiance(&fs, k), radiance(&fp, k));
        if angle > outer + 0.5 {
            dark += 1;
            assert_eq!(a, [0.0; 3], "pixel {k} at {angle:.2}° outside the cone");
        } else if b[0] > 1e-5 {
            let t = (((*p - pos).normalize().dot(Vec3::NEG_Y) - co) / (ci - co)).clamp(0.0, 1.0);
            let expect = t * t * (3.0 - 2.0 * t);
            worst = worst.max((a[0] / b[0] - expect).abs());
            if angle < inner - 0.5 {
                full += 1;
            } else {
                edge += 1;
            }
        }
    }
    assert!(
        full > 200 && dark > 200 && edge > 100,
        "{full} full, {edge} edge, {dark} dark"
    );
    assert!(worst < 0.02, "cone vs smoothstep: worst {worst}");
    common::assert_clean(&d);
}

/// Lights exactly at surface points (a point light on the plane, a spot
/// inside the relief, pointing along it) and a light of zero intensity:
/// every output finite, with every method.
#[test]
fn lights_at_surface_points_give_no_nan() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = plane_with(vec![
        Light::point(Vec3::ZERO, 2.0, Vec3::ONE, 1.0),
        Light {
            kind: LightKind::Spot,
            direction: Vec3::X,
            inner_deg: 10.0,
            outer_deg: 40.0,
            ..Light::point(Vec3::new(0.2, -0.02, 0.1), 3.0, Vec3::ONE, 2.0)
        },
        Light::point(Vec3::new(-0.3, 0.0, 0.3), 1.0, Vec3::ONE, 0.0),
        sun(Vec3::Y),
    ]);
    for method in [Method::Bump, Method::Pom, Method::PomSecant, Method::Exact] {
        for hdr_out in [false, true] {
            let opts = RenderOptions {
                method,
                aov: true,
                hdr: hdr_out,
                ..hdr(96)
            };
            let f = render(&mut r, &scene, &opts);
            if let Some(h) = &f.hdr {
                let bad = h.iter().filter(|v| !v.is_finite()).count();
                assert_eq!(bad, 0, "{}: {bad} non-finite HDR values", method.name());
            }
            for (name, plane) in cobble::aov::CHANNELS.iter().zip(&f.aov.unwrap().channels) {
                let bad = plane.iter().filter(|v| !v.is_finite()).count();
                assert_eq!(bad, 0, "{}: {bad} non-finite `{name}`", method.name());
            }
        }
    }
    common::assert_clean(&d);
}

/// A relief floor of side 2 with tiling 1 (world x = 2u − 1, z = 2v − 1,
/// 2 world units per UV unit) under one light toward `toward`.
fn floor(depth_scale: f32, toward: Vec3) -> Scene {
    let mut s = plane_with(vec![sun(toward)]);
    s.materials[0].params.depth_scale = depth_scale;
    s.objects[0].mesh = Mesh::shape(Shape::Plane { size: 2.0 }, 1.0).into();
    s.objects[0].uv_max = 1.0;
    s
}

/// The floor and a box floating above it.
fn floor_and_box(depth_scale: f32, toward: Vec3, box_at: Vec3, half: f32) -> Scene {
    let mut s = floor(depth_scale, toward);
    s.camera.position = Vec3::new(0.0, 2.3, 1.4);
    s.camera.target = Vec3::new(0.05, 0.0, 0.0);
    // Self-shadow rays off: the visibility view is the shadow map's alone.
    s.materials[0].params.shadows = false;
    let mut flat = s.materials[0].clone();
    flat.name = "box".into();
    flat.params.depth_scale = 0.0;
    s.materials.push(flat);
    s.objects.push(Object {
        name: "box".into(),
        mesh: Mesh::shape(Shape::Cube, 1.0).into(),
        material: 1,
        transform: Mat4::from_scale_rotation_translation(
            Vec3::splat(half),
            glam::Quat::IDENTITY,
            box_at,
        ),
        uv_max: 1.0,
        motion: None,
        skin: None,
    });
    s
}

/// Whether the ray from `o` along `dir` meets the box `[c − h, c + h]`.
fn hits_box(o: Vec3, dir: Vec3, c: Vec3, h: f32) -> bool {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for a in 0..3 {
        let (lo, hi) = (c[a] - h - o[a], c[a] + h - o[a]);
        if dir[a].abs() < 1e-9 {
            if lo > 0.0 || hi < 0.0 {
                return false;
            }
            continue;
        }
        let (mut u, mut v) = (lo / dir[a], hi / dir[a]);
        if u > v {
            std::mem::swap(&mut u, &mut v);
        }
        t0 = t0.max(u);
        t1 = t1.min(v);
    }
    t0 <= t1
}

/// Where the CPU model receives a pixel's shadow: at the displaced hit (what
/// cobble does) or at the flat polygon (what it must not do).
#[derive(Clone, Copy, PartialEq)]
enum Receiver {
    Displaced,
    Flat,
}

/// Floor pixels where the rendered map visibility (< 0.5 shadowed)
/// disagrees with the CPU's box shadow received at `receiver` and no CPU
/// shadow boundary lies within `k` pixels; and the floor pixels compared.
fn far_mismatches(
    scene: &Scene,
    f: &Frame,
    (toward, c, h): (Vec3, Vec3, f32),
    receiver: Receiver,
    k: i32,
) -> (usize, usize) {
    let aov = f.aov.as_ref().unwrap();
    let view = cobble_truth::metrics::AovView::new(aov).unwrap();
    let field = HeightField::of_material(&scene.materials[0]);
    let ds = scene.materials[0].params.depth_scale as f64;
    let (w, hgt) = (f.width as i32, f.height as i32);
    let n = (w * hgt) as usize;
    // CPU: the truth's hit on the floor, then the light ray against the box.
    let mut cpu: Vec<Option<bool>> = vec![None; n];
    let vp = scene.camera.view_proj(1.0);
    for (kk, slot) in cpu.iter_mut().enumerate() {
        if !view.selected(kk, 1.0, 100.0) {
            continue;
        }
        let px = view.sample(kk);
        // Sanity of the UV-to-world map: the entry projects to the pixel.
        let entry = Vec3::new(
            px.entry[0] as f32 * 2.0 - 1.0,
            0.0,
            px.entry[1] as f32 * 2.0 - 1.0,
        );
        let c0 = vp * entry.extend(1.0);
        let sx = (c0.x / c0.w + 1.0) * 0.5 * w as f32;
        let sy = (c0.y / c0.w + 1.0) * 0.5 * hgt as f32;
        let (x, y) = ((kk as i32 % w) as f32 + 0.5, (kk as i32 / w) as f32 + 0.5);
        assert!(
            (sx - x).abs() < 1.0 && (sy - y).abs() < 1.0,
            "entry of {kk} projects to {sx},{sy}"
        );
        let Some(t) = field.intersect_checked(px.entry, px.ppd) else {
            continue;
        };
        let hit = [px.entry[0] + px.ppd[0] * t, px.entry[1] + px.ppd[1] * t];
        let p = match receiver {
            Receiver::Displaced => Vec3::new(
                hit[0] as f32 * 2.0 - 1.0,
                -(t * ds * 2.0) as f32,
                hit[1] as f32 * 2.0 - 1.0,
            ),
            Receiver::Flat => entry,
        };
        *slot = Some(hits_box(p, toward.normalize(), c, h));
    }
    let rendered = |kk: usize| radiance(f, kk)[0] < 0.5;
    let boundary = |x: i32, y: i32| {
        let at = |x: i32, y: i32| {
            (x >= 0 && y >= 0 && x < w && y < hgt)
                .then(|| cpu[(y * w + x) as usize])
                .flatten()
        };
        let me = at(x, y);
        [(1, 0), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .any(|(dx, dy)| matches!((me, at(x + dx, y + dy)), (Some(a), Some(b)) if a != b))
    };
    // COBBLE_LIGHTING_DEBUG=PREFIX writes the comparison as PREFIX-SIZE.png.
    if let Ok(path) = std::env::var("COBBLE_LIGHTING_DEBUG") {
        // Red: CPU shadow only; green: rendered shadow only; grey: both.
        let mut img = image::RgbImage::new(w as u32, hgt as u32);
        for (kk, c) in cpu.iter().enumerate() {
            let px = match (c, rendered(kk)) {
                (None, _) => [0, 0, 64],
                (Some(true), true) => [128, 128, 128],
                (Some(false), false) => [255, 255, 255],
                (Some(true), false) => [255, 0, 0],
                (Some(false), true) => [0, 200, 0],
            };
            img.put_pixel(kk as u32 % w as u32, kk as u32 / w as u32, image::Rgb(px));
        }
        img.save(format!("{path}-{}.png", f.width)).ok();
    }
    let (mut far, mut compared) = (0, 0);
    for y in 0..hgt {
        for x in 0..w {
            let kk = (y * w + x) as usize;
            let Some(shadowed) = cpu[kk] else { continue };
            compared += 1;
            if shadowed == rendered(kk) {
                continue;
            }
            let near = (-k..=k).any(|dy| (-k..=k).any(|dx| boundary(x + dx, y + dy)));
            if !near {
                far += 1;
            }
        }
    }
    (far, compared)
}

/// Receiving at the displaced point: a box above a deep relief under a
/// steep light. Where the CPU (hits from `cobble-truth`, light rays against
/// the box) says shadow, the map says shadow, up to 2 pixels from the CPU
/// boundary (at most 2 floor pixels beyond); the CPU model receiving at
/// the flat polygon puts the boundary elsewhere (the same frame disagrees
/// with it ten times as often far from its boundary, so a renderer that
/// looked the map up there would fail). Measured at 256²: 0 of 44,753
/// floor pixels, against 453 for the flat model.
#[test]
fn shadow_is_received_at_the_displaced_point() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let toward = Vec3::new(-0.75, 0.62, 0.1);
    let (c, h) = (Vec3::new(-0.4, 0.4, 0.0), 0.16);
    let scene = floor_and_box(0.16, toward, c, h);
    let opts = RenderOptions {
        method: Method::Exact,
        aov: true,
        debug_view: 4,
        ..hdr(256)
    };
    let f = render(&mut r, &scene, &opts);
    let (far, compared) = far_mismatches(&scene, &f, (toward, c, h), Receiver::Displaced, 2);
    let shadowed = (0..(f.width * f.height) as usize)
        .filter(|&k| radiance(&f, k)[0] < 0.5)
        .count();
    eprintln!("displaced lookup: {far} of {compared} floor pixels disagree > 2 px from the boundary; {shadowed} shadowed");
    assert!(
        compared > 5000 && shadowed > 300,
        "{compared} compared, {shadowed} shadowed"
    );
    // docs/lighting.md quotes this bound.
    assert!(far <= 2, "{far} of {compared} far disagreements");
    // The same frame against a model that receives at the flat polygon:
    // a renderer that looked the map up there would fail the bound above
    // by about as many pixels as this disagrees.
    let (far_flat, _) = far_mismatches(&scene, &f, (toward, c, h), Receiver::Flat, 2);
    eprintln!("against a flat lookup: {far_flat} far disagreements");
    assert!(
        far_flat > 10 * far.max(10),
        "the flat lookup should differ: {far_flat}"
    );
    common::assert_clean(&d);
}

/// Casting with the displaced depth: under a low light, the atlas holds
/// the relief as the light sees it. For every texel of the first cascade
/// on the floor, the depth equals the light ray's exact first hit on the
/// height field (`cobble-truth`) within 10⁻⁵ world units (p99; the
/// f32 depth of a 0.4-unit-deep tile resolves ~10⁻⁷), where the flat polygon
/// would be tens of millimetres off.
#[test]
fn shadow_map_holds_the_relief_profile() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let toward = Vec3::new(-0.85, 0.5, 0.15).normalize();
    let scene = floor(0.08, toward);
    let opts = RenderOptions {
        method: Method::Exact,
        ..hdr(96)
    };
    let (_, p) = render_with(&mut r, &scene, &opts);
    let atlas = read_image(&d, p.shadow_atlas()).unwrap();
    let atlas: Vec<f32> = bytemuck::pod_collect_to_vec(&atlas);
    let aw = p.shadow_atlas().width() as usize;
    let tile = p.shadow_tile_views()[0];
    let inv = tile.view_proj.inverse();
    // Depth is linear in an orthographic view: world distance per unit.
    let zrow = Vec3::new(
        tile.view_proj.x_axis.z,
        tile.view_proj.y_axis.z,
        tile.view_proj.z_axis.z,
    );
    let per_unit = 1.0 / zrow.length();
    let field = HeightField::of_material(&scene.materials[0]);
    let ds = 0.08f64;
    let (x0, y0, s) = tile.rect;
    let (mut errs, mut flat) = (Vec::new(), Vec::new());
    for ty in (0..s).step_by(3) {
        for tx in (0..s).step_by(3) {
            let z = atlas[(y0 + ty) as usize * aw + (x0 + tx) as usize];
            if z >= 1.0 {
                continue;
            }
            let ndc = |zz: f32| {
                let q = inv
                    * Vec4::new(
                        (tx as f32 + 0.5) / s as f32 * 2.0 - 1.0,
                        (ty as f32 + 0.5) / s as f32 * 2.0 - 1.0,
                        zz,
                        1.0,
                    );
                q.truncate() / q.w
            };
            let (a, b) = (ndc(0.0), ndc(1.0));
            // Where the texel's ray meets the polygon (y = 0).
            let e = a + (b - a) * (a.y / (a.y - b.y));
            if e.x.abs() > 0.98 || e.z.abs() > 0.98 {
                continue;
            }
            let uv = [(e.x as f64 + 1.0) / 2.0, (e.z as f64 + 1.0) / 2.0];
            let ly = toward.y as f64;
            let ppd = [-(toward.x as f64) * ds / ly, -(toward.z as f64) * ds / ly];
            let Some(t) = field.intersect_checked(uv, ppd) else {
                continue;
            };
            let hit = e - toward * (t * ds * 2.0 / ly) as f32;
            let zc = tile.view_proj * hit.extend(1.0);
            let ze = tile.view_proj * e.extend(1.0);
            errs.push(((z - zc.z) * per_unit).abs());
            flat.push(((ze.z - zc.z) * per_unit).abs());
        }
    }
    assert!(errs.len() > 2000, "{} texels compared", errs.len());
    errs.sort_by(f32::total_cmp);
    let p99 = errs[errs.len() * 99 / 100];
    let flat_mean = flat.iter().sum::<f32>() / flat.len() as f32;
    eprintln!(
        "{} texels: p99 {p99:.5}, max {:.5}; flat polygon mean {flat_mean:.5}",
        errs.len(),
        errs[errs.len() - 1]
    );
    // docs/lighting.md quotes this bound.
    assert!(p99 <= 1e-5, "casting depth p99 {p99}");
    assert!(
        flat_mean > 0.02,
        "the flat polygon would be {flat_mean} off"
    );
    common::assert_clean(&d);
}

/// The default scene's shadow maps: three cascades of 512², their pass
/// timed on its own; off, none are drawn and the picture changes where the
/// sphere's shadow was.
#[test]
fn shadow_pass_is_timed_and_can_be_turned_off() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = Scene::sidewalk();
    let opts = RenderOptions {
        width: 96,
        height: 96,
        ..Default::default()
    };
    let (on, p) = render_with(&mut r, &scene, &opts);
    assert_eq!(p.shadow_tiles(), (3, 512));
    if d.adapter().timestamps_on_graphics {
        assert!(on.shadow_ms > 0.0, "shadow pass {} ms", on.shadow_ms);
    }
    let off_opts = RenderOptions {
        shadow_maps: false,
        ..opts
    };
    let (off, q) = render_with(&mut r, &scene, &off_opts);
    assert_eq!(q.shadow_tiles().0, 0);
    assert_eq!(off.shadow_ms, 0.0);
    let darker = on
        .rgba8
        .chunks_exact(4)
        .zip(off.rgba8.chunks_exact(4))
        .filter(|(a, b)| (a[0] as i32) + 8 < b[0] as i32)
        .count();
    assert!(darker > 100, "the sphere's shadow darkens {darker} pixels");
    common::assert_clean(&d);
}

/// A frame whose lights are not the kinds the scene was prepared with is
/// refused (never drawn with the wrong pipelines); more than 16 lights are
/// refused at prepare.
#[test]
fn light_layout_is_checked() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = plane_with(vec![sun(Vec3::Y)]);
    let opts = hdr(32);
    let mut p = r.prepare(&scene, &opts).unwrap();
    let mut view = View::of(&scene);
    view.lights.push(Light::point(Vec3::Y, 1.0, Vec3::ONE, 1.0));
    let err = r.render(&mut p, &view, &opts).err().expect("refused");
    assert!(err.to_string().contains("lights"), "{err}");
    let many = plane_with((0..17).map(|_| sun(Vec3::Y)).collect());
    let err = r.prepare(&many, &opts).err().expect("refused");
    assert!(err.to_string().contains("16"), "{err}");
    common::assert_clean(&d);
}

/// Shadow-map tiles that make an atlas larger than the device's
/// `maxImageDimension2D` are refused with an error naming `shadows.size`:
/// four mapped suns × 4 cascades of the largest valid tile (8192²) make a
/// 4 × 4 grid 32768 texels wide, beyond lavapipe's 16384 (a device that
/// holds it must prepare the scene instead).
#[test]
fn oversized_atlas_names_the_field() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let max = d.adapter().max_image_dimension_2d;
    let dirs = [
        Vec3::Y,
        Vec3::new(0.3, 1.0, 0.2),
        Vec3::new(-0.3, 1.0, 0.2),
        Vec3::new(0.0, 1.0, -0.4),
    ];
    let mut scene = plane_with(dirs.iter().map(|d| sun(*d)).collect());
    scene.shadows.cascades = 4;
    scene.shadows.size = Some(8192);
    let result = r.prepare(&scene, &hdr(32));
    if 4 * 8192 > max {
        let err = result.err().expect("refused");
        assert!(
            matches!(&err, cobble::RenderError::Limit { field, .. } if field == "shadows.size"),
            "{err}"
        );
    } else {
        assert!(result.is_ok(), "the device holds a {0}×{0} atlas", 4 * 8192);
    }
    common::assert_clean(&d);
}

/// Casting with the displaced depth, seen on a receiver: a flat sphere
/// half-sunk into a deep relief floor under a low light (8.7° elevation),
/// viewed from the light's side. On the sphere's lit face below the
/// relief's crests (the polygon), the map says shadow where the light ray
/// from the point hits the height field (`cobble-truth`, its exact walk)
/// and light where it leaves through a valley: at least 95% of the pixels
/// whose answer is robust (the same at ±0.03 depth) agree — measured 436
/// of 439, 28 of them shadowed. A flat-plane caster would shadow all of
/// them; the truth lights at least a fifth and shadows at least ten.
#[test]
fn relief_casts_its_profile_onto_a_sunk_sphere() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let toward = Vec3::new(-0.98, 0.15, 0.05).normalize();
    let ds = 0.1f32;
    let mut scene = floor(ds, toward);
    scene.camera.position = Vec3::new(-1.6, 0.45, 0.35);
    scene.camera.target = Vec3::new(0.15, -0.05, 0.0);
    let (c, radius) = (Vec3::new(0.2, 0.05, 0.0), 0.3);
    let mut flat = scene.materials[0].clone();
    flat.name = "sphere".into();
    flat.params.depth_scale = 0.0;
    flat.params.shadows = false;
    scene.materials.push(flat);
    scene.objects.push(Object {
        name: "sphere".into(),
        mesh: Mesh::shape(Shape::Sphere, 1.0).into(),
        material: 1,
        transform: Mat4::from_scale_rotation_translation(
            Vec3::splat(radius),
            glam::Quat::IDENTITY,
            c,
        ),
        uv_max: 1.0,
        motion: None,
        skin: None,
    });
    let opts = RenderOptions {
        aov: true,
        debug_view: 4,
        ..hdr(256)
    };
    let f = render(&mut r, &scene, &opts);
    let field = HeightField::of_material(&scene.materials[0]);
    let object = f.aov.as_ref().unwrap().channel("object").unwrap().to_vec();
    let points = world_points(&scene, &f);
    let l = [toward.x as f64, toward.z as f64, toward.y as f64];
    let (mut robust, mut agree, mut truth_lit) = (0, 0, 0);
    for (k, p) in points.iter().enumerate() {
        let Some(p) = p else { continue };
        let n = (*p - c).normalize();
        if object[k] != 2.0 || p.y > -0.005 || n.dot(toward) < 0.2 {
            continue;
        }
        let uv = [(p.x as f64 + 1.0) / 2.0, (p.z as f64 + 1.0) / 2.0];
        let depth = -p.y as f64 / (ds as f64 * 2.0);
        let vis = |dd: f64| field.visible_checked(uv, (depth + dd).clamp(0.0, 1.0), l, ds as f64);
        let (a, lo, hi) = (vis(0.0), vis(-0.03), vis(0.03));
        if a.is_none() || a != lo || a != hi {
            continue;
        }
        let lit = a.unwrap();
        robust += 1;
        truth_lit += lit as usize;
        agree += (lit == (radiance(&f, k)[0] >= 0.5)) as usize;
    }
    eprintln!("{robust} robust sphere pixels below the crests: {agree} agree, {truth_lit} lit by the truth");
    assert!(robust > 200, "{robust} pixels");
    assert!(agree * 100 >= robust * 95, "{agree} of {robust} agree");
    assert!(
        truth_lit * 5 >= robust,
        "the truth lights {truth_lit} of {robust}"
    );
    assert!(
        robust - truth_lit >= 10,
        "the truth shadows {} of {robust}",
        robust - truth_lit
    );
    common::assert_clean(&d);
}
