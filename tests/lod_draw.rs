//! The draw-level LOD (docs/material.md, "Draw-level LOD") on the real
//! driver, validation on: chunks proved beyond the LOD band are drawn with
//! the bump pipeline, and the picture (colour, depth, AOVs) is bit for bit
//! the picture of the per-pixel LOD alone; in the shadow-map pass, chunks
//! proved beyond the band in an orthographic tile cast their flat polygon,
//! and the atlas is bit for bit the atlas of the ray-cast casters.

use crate::common;

use std::path::Path;

use cobble::scene::Scene;
use cobble::vk::transfer::read_image;
use cobble::View;
use cobble::{Frame, Method, PreparedScene, RenderOptions, Renderer};
use glam::Vec3;

fn perf(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("data/perf/{name}.toml"));
    cobble::scene::load::load_scene(&p).unwrap()
}

fn opts(method: Method) -> RenderOptions {
    RenderOptions {
        width: 256,
        height: 256,
        method,
        aov: true,
        read_depth: true,
        ..Default::default()
    }
}

/// Renders `view` with the draw-level LOD off and on; returns both frames
/// and the stats of the frame with it on.
fn off_and_on(
    r: &mut Renderer,
    p: &mut PreparedScene,
    view: &View,
    method: Method,
) -> (Frame, Frame, cobble::FrameStats) {
    let off = r
        .render(
            p,
            view,
            &RenderOptions {
                draw_lod: false,
                ..opts(method)
            },
        )
        .unwrap();
    assert_eq!(p.last_frame_stats().bump_chunks, 0, "the switch is off");
    let on = r.render(p, view, &opts(method)).unwrap();
    (off, on, p.last_frame_stats())
}

/// The switch never changes the picture: the default scene and the three
/// bench planes, with the default method.
#[test]
fn draw_lod_keeps_the_picture() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    for (name, scene) in [
        ("sidewalk", Scene::sidewalk()),
        ("typical", perf("typical")),
        ("grazing", perf("grazing")),
        ("far", perf("far")),
    ] {
        let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
        let (off, on, stats) =
            off_and_on(&mut r, &mut p, &View::of(&scene), Method::default_method());
        common::assert_same_frame(&off, &on, name);
        eprintln!("{name}: {stats:?}");
    }
    common::assert_clean(&d);
}

/// Every method's beyond-band path computes what the bump variant
/// computes: on the far plane (every chunk drawn with bump) the picture is
/// that of the method's own pipeline, bit for bit.
#[test]
fn every_method_matches_bump_beyond_the_band() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = perf("far");
    let mut p = r.prepare(&scene, &opts(Method::Bump)).unwrap();
    let view = View::of(&scene);
    for &method in Method::ALL.iter().filter(|&&m| m != Method::Bump) {
        let (off, on, stats) = off_and_on(&mut r, &mut p, &view, method);
        common::assert_same_frame(&off, &on, method.name());
        assert!(
            stats.bump_chunks > stats.outside_chunks,
            "{}: {stats:?}",
            method.name()
        );
    }
    common::assert_clean(&d);
}

/// A dolly along the far plane's view direction, from inside the band to
/// far beyond it: the picture never changes, and the LOD goes from drawing
/// no visible chunk with bump, through a mix, to bump for most visible
/// chunks (fractions of the chunks not proved outside the view).
#[test]
fn dolly_through_the_band() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = perf("far");
    let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
    let dir = scene.camera.position.normalize();
    let mut fractions = Vec::new();
    for dist in [0.12f32, 0.25, 0.4, 0.6, 0.9, 1.3, 1.6, 2.2, 3.0] {
        let mut view = View::of(&scene);
        view.camera.scene_mut().unwrap().position = dir * dist;
        view.camera.scene_mut().unwrap().target = Vec3::ZERO;
        let (off, on, stats) = off_and_on(&mut r, &mut p, &view, Method::default_method());
        common::assert_same_frame(&off, &on, &format!("distance {dist}"));
        let seen = stats.chunks - stats.outside_chunks;
        fractions.push((stats.bump_chunks - stats.outside_chunks) as f32 / seen as f32);
    }
    eprintln!("bump fractions {fractions:?}");
    assert_eq!(fractions[0], 0.0, "inside the band: {fractions:?}");
    assert!(
        fractions.iter().any(|&f| f > 0.0 && f < 1.0),
        "no mixed frame: {fractions:?}"
    );
    assert!(
        fractions.last().unwrap() >= &0.75,
        "far beyond the band: {fractions:?}"
    );
    common::assert_clean(&d);
}

/// Splitting meshes into chunks changes nothing: the default scene and
/// the typical plane prepared with and without chunks render the same
/// picture (the switch off, so both draw the method's pipeline).
#[test]
fn chunked_mesh_renders_as_unchunked() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    for (name, scene) in [
        ("sidewalk", Scene::sidewalk()),
        ("typical", perf("typical")),
    ] {
        let o = RenderOptions {
            draw_lod: false,
            ..opts(Method::default_method())
        };
        let mut chunked = r.prepare(&scene, &o).unwrap();
        let mut whole = r
            .prepare(
                &scene,
                &RenderOptions {
                    chunk_meshes: false,
                    ..o.clone()
                },
            )
            .unwrap();
        assert_eq!(whole.chunk_count(), scene.objects.len(), "{name}");
        assert!(
            chunked.chunk_count() > 4 * scene.objects.len(),
            "{name}: {} chunks",
            chunked.chunk_count()
        );
        let view = View::of(&scene);
        let a = r.render(&mut chunked, &view, &o).unwrap();
        let b = r.render(&mut whole, &view, &o).unwrap();
        common::assert_same_frame(&a, &b, name);
    }
    common::assert_clean(&d);
}

/// The LOD saves work where it should: on the far plane (every pixel beyond
/// the band) nearly every chunk is drawn with bump; on the typical plane
/// (within the band) none is; with the bump method every chunk counts.
#[test]
fn far_scene_selects_bump() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let far = perf("far");
    let mut p = r.prepare(&far, &opts(Method::default_method())).unwrap();
    r.render(&mut p, &View::of(&far), &opts(Method::default_method()))
        .unwrap();
    let s = p.last_frame_stats();
    assert_eq!(s.chunks as usize, p.chunk_count());
    assert!(
        (s.bump_chunks - s.outside_chunks) as f32 >= 0.85 * (s.chunks - s.outside_chunks) as f32,
        "far plane: {s:?}"
    );
    r.render(&mut p, &View::of(&far), &opts(Method::Bump))
        .unwrap();
    let s = p.last_frame_stats();
    assert_eq!(s.bump_chunks, s.chunks, "bump method: {s:?}");

    let typical = perf("typical");
    let mut p = r
        .prepare(&typical, &opts(Method::default_method()))
        .unwrap();
    r.render(&mut p, &View::of(&typical), &opts(Method::default_method()))
        .unwrap();
    let s = p.last_frame_stats();
    assert_eq!(s.bump_chunks, s.outside_chunks, "typical plane: {s:?}");
    assert!(s.outside_chunks < s.chunks, "typical plane: {s:?}");
    common::assert_clean(&d);
}

/// The shadow atlas of `view` with the caster LOD on or off, and the stats.
fn atlas(
    r: &mut Renderer,
    p: &mut PreparedScene,
    view: &View,
    caster_lod: bool,
) -> (Vec<u8>, cobble::FrameStats) {
    p.set_test_switches(cobble::testing::TestSwitches {
        caster_lod,
        ..Default::default()
    });
    r.render(p, view, &opts(Method::default_method())).unwrap();
    (
        read_image(r.device(), p.shadow_atlas()).unwrap(),
        p.last_frame_stats(),
    )
}

/// The caster pass's draw-level LOD never changes the shadow atlas: the
/// default scene (a sun with three cascades) and the far plane under a
/// low sun, seen from near to far so the cascades' texels grow — with the
/// caster LOD on some (chunk, tile) pairs cast flat and some cast the ray
/// (both occur), and every atlas texel equals the atlas of the ray-cast
/// casters alone, bit for bit.
#[test]
fn caster_lod_keeps_the_shadow_atlas() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let (mut flat, mut total) = (0u32, 0u32);
    let mut mixed_frame = false;
    for (name, scene) in [("sidewalk", Scene::sidewalk()), ("far", perf("far"))] {
        let mut scene = scene;
        for l in scene.lights.iter_mut() {
            l.shadows = true;
        }
        let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
        assert!(p.shadow_tiles().0 > 0, "{name}: no shadow-map tiles");
        for dist in [0.5f32, 1.0, 2.0] {
            let mut view = View::of(&scene);
            let c = view.camera.scene_mut().unwrap();
            c.position = c.target + (c.position - c.target) * dist;
            let (ray, off) = atlas(&mut r, &mut p, &view, false);
            assert_eq!(off.flat_casters, 0, "{name}: the switch is off");
            let (lod, on) = atlas(&mut r, &mut p, &view, true);
            assert_eq!(on.caster_draws, off.caster_draws, "{name}");
            let differing = ray
                .chunks(4)
                .zip(lod.chunks(4))
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(
                differing, 0,
                "{name} at {dist}×: {differing} atlas texels differ with the caster LOD \
                 ({} of {} pairs flat)",
                on.flat_casters, on.caster_draws
            );
            mixed_frame |= on.flat_casters > 0 && on.flat_casters < on.caster_draws;
            flat += on.flat_casters;
            total += on.caster_draws;
        }
    }
    eprintln!("flat casters: {flat} of {total} (chunk, tile) pairs");
    assert!(
        mixed_frame,
        "no frame mixed flat and ray-cast casters ({flat} of {total})"
    );
    common::assert_clean(&d);
}

/// The per-pixel LOD blend's ends, pixel by pixel from the `lod` AOV (the
/// mip level the shader computed): at and beyond `lod_threshold +
/// lod_band` the method's pixel is bump mapping's bit for bit (colour and
/// hit), below `lod_threshold` it is the full ray cast's (the same scene
/// with the fade moved out of reach gives the same hit and colour), and
/// in between the hit moves from the full cast's toward the entry as the
/// level grows. Views of the far plane from inside the band to beyond it.
#[test]
fn lod_blend_ends_where_the_band_says() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let scene = perf("far");
    let mut no_fade = scene.clone();
    for m in no_fade.materials.iter_mut() {
        m.params.lod_threshold = 30.0;
    }
    let params = &scene.materials[0].params;
    let (t0, t1) = (params.lod_threshold, params.lod_threshold + params.lod_band);
    let method = Method::default_method();
    let o = |method| RenderOptions {
        draw_lod: false,
        ..opts(method)
    };
    let mut p = r.prepare(&scene, &o(method)).unwrap();
    let mut q = r.prepare(&no_fade, &o(method)).unwrap();
    let dir = scene.camera.position.normalize();
    let (mut beyond, mut below, mut between) = (0usize, 0usize, 0usize);
    for dist in [0.03f32, 0.06, 0.25, 0.6, 1.3] {
        let mut view = View::of(&scene);
        view.camera.scene_mut().unwrap().position = dir * dist;
        view.camera.scene_mut().unwrap().target = Vec3::ZERO;
        let full = r.render(&mut p, &view, &o(method)).unwrap();
        let bump = r.render(&mut p, &view, &o(Method::Bump)).unwrap();
        let cast = r.render(&mut q, &view, &o(method)).unwrap();
        let a = full.aov.as_ref().unwrap();
        let ch = |f: &Frame, n: &str| f.aov.as_ref().unwrap().channel(n).unwrap().to_vec();
        let lod = a.channel(cobble::aov::LOD).unwrap();
        let cov = a.channel(cobble::aov::COVERAGE).unwrap();
        let (hu, hv) = (ch(&full, cobble::aov::HIT_U), ch(&full, cobble::aov::HIT_V));
        let (bu, bv) = (ch(&bump, cobble::aov::HIT_U), ch(&bump, cobble::aov::HIT_V));
        let (cu, cv) = (ch(&cast, cobble::aov::HIT_U), ch(&cast, cobble::aov::HIT_V));
        let (eu, ev) = (
            ch(&full, cobble::aov::ENTRY_U),
            ch(&full, cobble::aov::ENTRY_V),
        );
        let mut band: Vec<(f32, f32)> = Vec::new();
        for k in 0..lod.len() {
            if cov[k] < 0.5 || !lod[k].is_finite() {
                continue;
            }
            let l = lod[k];
            if l >= t1 + 1e-4 {
                beyond += 1;
                assert!(
                    full.rgba8[4 * k..4 * k + 4] == bump.rgba8[4 * k..4 * k + 4]
                        && (hu[k], hv[k]) == (bu[k], bv[k]),
                    "distance {dist}: pixel {k} at level {l} (band ends at {t1}) differs from bump"
                );
            } else if l <= t0 - 1e-4 {
                below += 1;
                assert!(
                    full.rgba8[4 * k..4 * k + 4] == cast.rgba8[4 * k..4 * k + 4] && (hu[k], hv[k]) == (cu[k], cv[k]),
                    "distance {dist}: pixel {k} at level {l} (fade starts at {t0}) is not the full ray cast"
                );
            } else if l > t0 + 0.05 && l < t1 - 0.05 {
                // The fraction of the full cast's offset the pixel keeps.
                let full_off = ((cu[k] - eu[k]).powi(2) + (cv[k] - ev[k]).powi(2)).sqrt();
                if full_off > 1e-4 {
                    let off = ((hu[k] - eu[k]).powi(2) + (hv[k] - ev[k]).powi(2)).sqrt();
                    band.push((l, off / full_off));
                    between += 1;
                }
            }
        }
        // In the band the kept fraction falls with the level: split the
        // band in halves, the nearer half keeps more on average.
        let mid = 0.5 * (t0 + t1);
        let mean = |f: &dyn Fn(f32) -> bool| -> (f32, usize) {
            let v: Vec<f32> = band
                .iter()
                .filter(|(l, _)| f(*l))
                .map(|(_, w)| *w)
                .collect();
            (v.iter().sum::<f32>() / v.len().max(1) as f32, v.len())
        };
        let (near, n_near) = mean(&|l| l < mid);
        let (far, n_far) = mean(&|l| l >= mid);
        if n_near > 50 && n_far > 50 {
            assert!(
                near > far && near <= 1.0 + 1e-3,
                "distance {dist}: the blend does not fall across the band ({near} then {far})"
            );
        }
    }
    eprintln!("pixels: {below} below the band, {between} in it, {beyond} beyond");
    assert!(
        below > 1000 && beyond > 1000 && between > 1000,
        "{below} / {between} / {beyond}"
    );
    common::assert_clean(&d);
}

/// `view` of `p` with the default method, culling on or off: the frame,
/// the shadow atlas read back and the frame's stats.
fn render_culled(
    r: &mut Renderer,
    p: &mut PreparedScene,
    view: &View,
    cull: bool,
) -> (Frame, Vec<u8>, cobble::FrameStats) {
    let test = cobble::testing::TestSwitches {
        cull,
        ..Default::default()
    };
    render_switched(r, p, view, test)
}

/// [`render_culled`] with any test switches.
fn render_switched(
    r: &mut Renderer,
    p: &mut PreparedScene,
    view: &View,
    test: cobble::testing::TestSwitches,
) -> (Frame, Vec<u8>, cobble::FrameStats) {
    p.set_test_switches(test);
    let f = r.render(p, view, &opts(Method::default_method())).unwrap();
    let atlas = read_image(r.device(), p.shadow_atlas()).unwrap();
    (f, atlas, p.last_frame_stats())
}

/// Culling changes no picture: with it off (everything drawn) and on
/// (chunks proved outside the view skipped by the colour pass, chunks
/// whose box lies beyond a tile's side planes skipped by that tile), the
/// frame (colour, depth, AOVs) and the shadow atlas are bit for bit the
/// same, on the default scene and the far plane from near and far, and
/// both passes did skip something.
#[test]
fn culling_keeps_frame_and_atlas() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let (mut culled_chunks, mut culled_casters) = (0u32, 0u32);
    for (name, scene) in [("sidewalk", Scene::sidewalk()), ("far", perf("far"))] {
        let mut scene = scene;
        for l in scene.lights.iter_mut() {
            l.shadows = true;
        }
        let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
        for dist in [0.3f32, 1.0, 2.0] {
            let mut view = View::of(&scene);
            let c = view.camera.scene_mut().unwrap();
            c.position = c.target + (c.position - c.target) * dist;
            let render = |r: &mut Renderer, p: &mut PreparedScene, cull: bool| {
                render_culled(r, p, &view, cull)
            };
            let (all, all_atlas, s_all) = render(&mut r, &mut p, false);
            assert_eq!(s_all.culled_casters, 0, "{name}: culling is off");
            let (culled, culled_atlas, s) = render(&mut r, &mut p, true);
            common::assert_same_frame(&all, &culled, &format!("{name} at {dist}×"));
            assert!(
                all_atlas == culled_atlas,
                "{name} at {dist}×: the shadow atlas differs with culling ({} of {} casters culled)",
                s.culled_casters,
                s.caster_draws
            );
            culled_chunks += s.outside_chunks;
            culled_casters += s.culled_casters;
        }
    }
    eprintln!(
        "culled: {culled_chunks} chunks in colour passes, {culled_casters} (chunk, tile) pairs"
    );
    assert!(
        culled_chunks > 0 && culled_casters > 0,
        "{culled_chunks} / {culled_casters}"
    );
    common::assert_clean(&d);
}

/// Specks smaller than a pixel: a cloud of tiny spheres at scattered
/// sub-pixel positions, lit by the sun and a spot light with shadow
/// maps. Culling skips every box proved to cover no pixel centre (colour
/// pass) or texel centre (tiles, orthographic and perspective), and every
/// coarse level whose few triangles are proved to miss the few centres
/// its box holds; the frame (colour, depth, AOVs) and the atlas are bit
/// for bit those of drawing everything — the rasterizer itself is the
/// check that no skipped speck would have produced a fragment; both
/// passes did skip specks, the triangle test more than the boxes alone,
/// and others were drawn.
#[test]
fn specks_covering_no_pixel_centre_are_skipped() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut scene = Scene::sidewalk();
    let sphere = common::sidewalk_sphere(&scene);
    scene.objects.clear();
    let mut seed = 0x2545_f491_u32;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        seed as f32 / u32::MAX as f32
    };
    for k in 0..600 {
        let mut o = sphere.clone();
        o.name = format!("speck {k}");
        let at = Vec3::new(next() * 4.0 - 2.0, next() * 0.6, next() * -3.0);
        let radius = 0.002 + 0.02 * next() * next();
        o.transform =
            glam::Mat4::from_translation(at) * glam::Mat4::from_scale(Vec3::splat(radius));
        scene.objects.push(o);
    }
    for l in scene.lights.iter_mut() {
        l.shadows = true;
    }
    let mut spot = cobble::scene::Light::point(Vec3::new(0.3, 2.5, -1.0), 6.0, Vec3::ONE, 2.0);
    spot.kind = cobble::scene::LightKind::Spot;
    spot.direction = Vec3::new(0.0, -1.0, -0.2).normalize();
    spot.inner_deg = 30.0;
    spot.outer_deg = 45.0;
    scene.lights.push(spot);
    let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
    let view = View::of(&scene);
    let render =
        |r: &mut Renderer, p: &mut PreparedScene, cull: bool| render_culled(r, p, &view, cull);
    let (all, all_atlas, s_all) = render(&mut r, &mut p, false);
    assert_eq!(
        s_all.empty_chunks + s_all.empty_casters,
        0,
        "culling is off"
    );
    let (culled, culled_atlas, s) = render(&mut r, &mut p, true);
    eprintln!("specks: {s:?}");
    common::assert_same_frame(&all, &culled, "specks");
    let boxes_only = cobble::testing::TestSwitches {
        cull_triangles: false,
        ..Default::default()
    };
    let (boxed, boxed_atlas, s_box) = render_switched(&mut r, &mut p, &view, boxes_only);
    eprintln!("specks, boxes only: {s_box:?}");
    common::assert_same_frame(&all, &boxed, "specks, boxes only");
    assert!(all_atlas == boxed_atlas, "the atlas differs, boxes only");
    assert!(
        s.empty_chunks > s_box.empty_chunks && s.empty_casters > s_box.empty_casters,
        "the triangles prove more specks empty than their boxes: {} > {} chunks, {} > {} casters",
        s.empty_chunks,
        s_box.empty_chunks,
        s.empty_casters,
        s_box.empty_casters
    );
    assert!(
        all_atlas == culled_atlas,
        "the shadow atlas differs with culling ({} of {} casters skipped as covering no texel centre)",
        s.empty_casters,
        s.caster_draws
    );
    assert!(
        s.empty_chunks > 0 && s.empty_chunks < s.chunks,
        "some specks cover no pixel centre, others do: {s:?}"
    );
    assert!(s.empty_casters > 0, "{s:?}");
    let covered = culled.depth.unwrap().iter().filter(|z| **z < 1.0).count();
    assert!(covered > 0, "some specks are drawn");
    common::assert_clean(&d);
}

/// Coarser mesh levels (docs/material.md, "Mesh levels") move the
/// picture only as much as their bound says, checked against the full
/// meshes' own picture: two rows of spheres and tori from near to far
/// (the default scene's sphere keeps its mesh, the far ones take coarser
/// levels, in the colour pass and in the shadow tiles), with the switch
/// off and on. A pixel whose object changes lies within one pixel of a
/// silhouette of the full picture (the levels move silhouettes by at most
/// half a pixel); away from silhouettes the colour stays within one 8-bit
/// step at the 99th percentile and a quarter of a step on average
/// (measured: 1 and 0.045; what remains is the interpolated normal of a
/// coarser triangle).
#[test]
fn mesh_levels_move_silhouettes_under_a_pixel() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut scene = Scene::sidewalk();
    let sphere = common::sidewalk_sphere(&scene);
    let torus = cobble::scene::Mesh::shape(cobble::scene::Shape::Torus { minor: 0.35 }, 2.0);
    for k in 0..16 {
        let mut o = sphere.clone();
        o.name = format!("far {k}");
        if k % 2 == 1 {
            o.mesh = torus.clone().into();
        }
        let z = -1.0 - 1.6f32.powi(k / 2 + 1);
        let x = if k % 2 == 0 { -0.6 } else { 0.6 } * (1.0 - z * 0.1);
        o.transform = glam::Mat4::from_translation(Vec3::new(x, 0.35, z))
            * glam::Mat4::from_scale(Vec3::splat(0.3));
        scene.objects.push(o);
    }
    let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
    let view = View::of(&scene);
    let render = |r: &mut Renderer, p: &mut PreparedScene, mesh_lod: bool| {
        p.set_test_switches(cobble::testing::TestSwitches {
            mesh_lod,
            ..Default::default()
        });
        let f = r.render(p, &view, &opts(Method::default_method())).unwrap();
        (f, p.last_frame_stats())
    };
    let (full, s_full) = render(&mut r, &mut p, false);
    assert_eq!(
        s_full.coarse_objects + s_full.coarse_casters,
        0,
        "the switch is off"
    );
    let (coarse, s) = render(&mut r, &mut p, true);
    let n = scene.objects.len() as u32;
    assert!(
        s.coarse_objects >= 8 && s.coarse_objects < n,
        "{} of {n} objects coarse",
        s.coarse_objects
    );
    assert!(s.coarse_casters > 0, "{s:?}");
    let (w, h) = (256usize, 256usize);
    let id = |f: &Frame| f.aov.as_ref().unwrap().channel("object").unwrap().to_vec();
    let (a, b) = (id(&full), id(&coarse));
    let near_edge = |x: usize, y: usize| {
        let c = a[y * w + x];
        (y.saturating_sub(1)..(y + 2).min(h))
            .any(|yy| (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| a[yy * w + xx] != c))
    };
    let (mut moved, mut stray) = (0, 0);
    let mut diffs = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let k = y * w + x;
            if a[k] != b[k] {
                moved += 1;
                stray += !near_edge(x, y) as u32;
            } else if !near_edge(x, y) && a[k] > 1.0 {
                let dmax = full.rgba8[k * 4..k * 4 + 3]
                    .iter()
                    .zip(&coarse.rgba8[k * 4..k * 4 + 3])
                    .map(|(p, q)| (*p as i32 - *q as i32).abs())
                    .max()
                    .unwrap();
                diffs.push(dmax);
            }
        }
    }
    diffs.sort();
    let p99 = diffs[diffs.len() * 99 / 100];
    let mean = diffs.iter().sum::<i32>() as f64 / diffs.len() as f64;
    eprintln!(
        "mesh levels: {} objects coarse, {} casters; {moved} pixels changed object ({stray} away from a silhouette); \
         interior colour of {} pixels: mean {mean:.3}, p99 {p99}, max {} (8-bit)",
        s.coarse_objects,
        s.coarse_casters,
        diffs.len(),
        diffs.last().unwrap()
    );
    assert_eq!(stray, 0, "pixels changed object away from every silhouette");
    assert!(moved > 0, "the levels changed nothing: are they drawn?");
    assert!(
        p99 <= 1 && mean <= 0.25,
        "interior colour: p99 {p99}, mean {mean}"
    );
    common::assert_clean(&d);
}

/// A camera turned away from a grid of 1000 spheres draws nothing in the
/// colour pass (every object's box is proved outside the view, so no
/// chunk of any is drawn), and turned back draws them all in a few
/// instanced draws.
#[test]
fn objects_outside_the_view_cost_no_draw() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut scene = Scene::sidewalk();
    let sphere = common::sidewalk_sphere(&scene);
    scene.objects.clear();
    for k in 0..1000 {
        let mut o = sphere.clone();
        o.name = format!("sphere {k}");
        let (x, z) = ((k % 32) as f32 * 2.0 - 32.0, (k / 32) as f32 * -2.0 - 4.0);
        o.transform = glam::Mat4::from_translation(Vec3::new(x, 0.1, z))
            * glam::Mat4::from_scale(Vec3::splat(0.1));
        scene.objects.push(o);
    }
    let mut p = r.prepare(&scene, &opts(Method::default_method())).unwrap();
    let mut view = View::of(&scene);
    r.render(&mut p, &view, &opts(Method::default_method()))
        .unwrap();
    let toward = p.last_frame_stats();
    assert!(toward.draws > 0 && toward.draws <= 8, "{toward:?}");
    view.camera.scene_mut().unwrap().target = view.camera.scene_mut().unwrap().position
        + (view.camera.scene_mut().unwrap().position - view.camera.scene_mut().unwrap().target);
    let f = r
        .render(&mut p, &view, &opts(Method::default_method()))
        .unwrap();
    let away = p.last_frame_stats();
    assert_eq!(away.draws, 0, "{away:?}");
    assert_eq!(away.outside_chunks, away.chunks, "{away:?}");
    let covered = f.depth.unwrap().iter().filter(|z| **z < 1.0).count();
    assert_eq!(covered, 0);
    common::assert_clean(&d);
}
