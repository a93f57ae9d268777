//! Unit tests of the frame plan: chunk classes, culling, batches and
//! mesh levels on synthetic layouts, without a device.

use super::*;
use crate::options::Quality;
use cobble_scene::{Camera, Light};

fn shading(method: Method, draw_lod: bool) -> Shading {
    Shading {
        method,
        quality: Quality::High,
        samples: None,
        debug_view: 0,
        draw_lod,
    }
}

/// A plane of `n`×`n` unit chunks at height 0 with 512² texels per
/// unit, seen by `camera`.
fn grid(n: usize, map_lights: bool) -> (SceneLayout, Vec<Light>) {
    let mut chunks = Vec::new();
    for j in 0..n {
        for i in 0..n {
            chunks.push(Chunk {
                first: ((j * n + i) * 6) as u32,
                count: 6,
                min: Vec3::new(i as f32, 0.0, j as f32),
                max: Vec3::new(i as f32 + 1.0, 0.0, j as f32 + 1.0),
                density: 512.0,
            });
        }
    }
    let mut sun = Light::directional(Vec3::new(0.3, 1.0, 0.2), Vec3::ONE, 1.0);
    sun.shadows = true;
    let lights = vec![sun];
    let light_layout = LightLayout::of(&lights, map_lights).unwrap();
    let settings = ShadowSettings::default();
    let atlas = AtlasLayout::new(&lights, &light_layout, &settings, 256);
    let params = MaterialParams::default();
    let scene = SceneLayout {
        objects: vec![ObjectLayout {
            bound: crate::chunks::union(&chunks),
            mesh: 0,
            levels: Vec::new().into(),
            chunks: chunks.into(),
            material: 0,
            transform: Mat4::IDENTITY,
            uv_max: 1.0,
            id: 1.0,
            scene_index: 0,
            skin: None,
            world: (Mat4::NAN, Vec3::ZERO, Vec3::ZERO),
        }],
        materials: vec![MaterialLayout {
            name: "m".into(),
            features: Features::of(&params, false, (false, false), &Default::default()),
            params,
            tex_size: [512.0, 512.0],
            uv_maps: Default::default(),
            label: "draw material m".into(),
        }],
        light_layout,
        atlas,
        shadow_settings: settings,
        test: Default::default(),
    };
    (scene, lights)
}

fn camera(position: Vec3, target: Vec3) -> Camera {
    Camera {
        position,
        target,
        up: Vec3::Y,
        fov_y_deg: 60.0,
        near: 0.05,
        far: 100.0,
    }
}

fn view(camera: Camera, lights: Vec<Light>) -> View {
    View {
        camera: ViewCamera::Scene(camera),
        lights,
        ambient: 0.1,
        exposure: 1.0,
        time: 0.0,
    }
}

fn formats() -> TargetFormats {
    TargetFormats {
        color: cobble_vk::vk::Format::R8G8B8A8_SRGB,
        depth: Some(cobble_vk::vk::Format::D32_SFLOAT),
        aov: false,
        depth_convention: Default::default(),
    }
}

/// A skinned object's posed box (the joints' boxes through their
/// matrices) holds every vertex of its pose baked on the CPU, at every
/// time of the bend of `data/gltf/bar.gltf`, and is not much larger.
#[test]
fn posed_box_holds_the_pose() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/gltf/bar.gltf");
    let scene = cobble_scene::load_scene(&path).unwrap();
    let o = scene.objects.iter().find(|o| o.skin.is_some()).unwrap();
    let (skin, weights) = (
        o.skin.clone().unwrap(),
        o.mesh.skin_weights.clone().unwrap(),
    );
    let (mut layout, _) = grid(1, false);
    let (chunks, _) = crate::chunks::split(&o.mesh, [512.0, 512.0], false);
    let l = &mut layout.objects[0];
    l.chunks = chunks.into();
    l.skin = Some(ObjectSkin {
        boxes: cobble_scene::skin::joint_boxes(&o.mesh, &weights, skin.joints.len()),
        skin: skin.clone(),
        time: 0.0,
        extents: Vec::new().into(),
    });
    let mut plan = FramePlan::default();
    let mut palette = Vec::new();
    for k in 0..=40 {
        let t = k as f32 * 0.1;
        layout.objects[0].skin.as_mut().unwrap().time = t;
        plan_skins(&layout, &mut plan);
        let b = plan.posed[0].unwrap();
        assert_eq!(plan.skins, vec![(0, 0, 3)]);
        assert_eq!(plan.joints.len(), skin.joints.len());
        skin.matrices_at(t, &mut palette);
        let posed = cobble_scene::skin::skin_mesh(&o.mesh, &weights, &palette);
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for v in &posed.vertices {
            let p = Vec3::from(v.position);
            assert!(
                p.cmpge(b.min - 1e-5).all() && p.cmple(b.max + 1e-5).all(),
                "t {t}: {p} outside {:?}..{:?}",
                b.min,
                b.max
            );
            lo = lo.min(p);
            hi = hi.max(p);
        }
        // Conservative, not vacuous: within the bar's width of the pose.
        assert!((b.min - lo).max_element() < 0.5 && (hi - b.max).max_element() < 0.5);
        assert_eq!(b.density, 0.0);
    }
}

/// Near chunks keep the method, far ones are proved beyond the band
/// (bump), chunks behind the camera cover no pixel; the counts add up
/// and switching the draw-level LOD off (or drawing bump) keeps them.
#[test]
fn chunks_are_classified_by_distance() {
    let (scene, lights) = grid(64, false);
    let camera = camera(Vec3::new(32.0, 1.0, 2.0), Vec3::new(32.0, 0.0, 40.0));
    let v = view(camera, lights);
    let mut plan = FramePlan::default();
    plan_frame(
        &scene,
        &v,
        &shading(Method::PomSecant, true),
        formats(),
        (256, 256),
        &mut plan,
    )
    .unwrap();
    let s = plan.stats;
    assert_eq!(s.chunks, 64 * 64);
    assert_eq!(plan.chunk_bump.len(), 64 * 64);
    assert!(s.bump_chunks > 0 && s.bump_chunks < s.chunks, "{s:?}");
    assert!(
        s.outside_chunks > 0 && s.outside_chunks <= s.bump_chunks,
        "{s:?}"
    );
    assert_eq!(
        plan.chunk_bump.iter().filter(|b| **b).count() as u32,
        s.bump_chunks
    );
    // The chunk under the camera is near: the method.
    let near = 6 * 64 + 32;
    assert!(!plan.chunk_bump[near]);
    // Off: nothing is proved, every chunk keeps the method.
    plan_frame(
        &scene,
        &v,
        &shading(Method::PomSecant, false),
        formats(),
        (256, 256),
        &mut plan,
    )
    .unwrap();
    assert_eq!(plan.stats.bump_chunks, 0);
    assert_eq!(plan.stats.outside_chunks, 0);
    // Bump: every chunk counts as bump.
    plan_frame(
        &scene,
        &v,
        &shading(Method::Bump, true),
        formats(),
        (256, 256),
        &mut plan,
    )
    .unwrap();
    assert_eq!(plan.stats.bump_chunks, 64 * 64);
    assert_eq!(plan.pipelines[0][Pipe::Color as usize].method, Method::Bump);
    assert!(!plan.objects[0].mirrored);
}

/// The object's uniforms carry its transform, material and the
/// quality's offset; a mirroring transform is flagged.
#[test]
fn uniforms_follow_the_object() {
    let (mut scene, lights) = grid(1, false);
    scene.objects[0].place(Mat4::from_scale(Vec3::new(-2.0, 1.0, 1.0)));
    let v = view(
        camera(Vec3::new(0.5, 2.0, -2.0), Vec3::new(0.5, 0.0, 0.5)),
        lights,
    );
    let mut plan = FramePlan::default();
    let sh = shading(Method::Pom, true);
    plan_frame(&scene, &v, &sh, formats(), (128, 64), &mut plan).unwrap();
    assert!(plan.objects[0].mirrored);
    let u = &plan.uniforms[0];
    assert_eq!(u.det_sign, -1.0);
    assert_eq!(u.tex_size, [512.0, 512.0]);
    let (_, qoff) = sh.quality.scaling();
    assert_eq!(
        u.lod_threshold,
        scene.materials[0].params.lod_threshold + qoff
    );
    let ViewCamera::Scene(c) = &v.camera else {
        unreachable!()
    };
    assert_eq!(plan.view_proj, c.view_proj(2.0));
    assert_eq!(plan.lights.camera[3], v.exposure);
    assert!(plan.tiles.is_empty() && plan.caster_flat.is_empty());
}

/// With a mapped directional light every cascade gets a tile and a
/// caster class per chunk; planning again reuses the vectors (no
/// growth of their capacity).
#[test]
fn tiles_and_casters_are_planned_in_place() {
    let (scene, lights) = grid(16, true);
    let camera = camera(Vec3::new(8.0, 3.0, -4.0), Vec3::new(8.0, 0.0, 8.0));
    let v = view(camera, lights);
    let mut plan = FramePlan::default();
    let sh = shading(Method::PomSecant, true);
    plan_frame(&scene, &v, &sh, formats(), (256, 256), &mut plan).unwrap();
    let tiles = scene.atlas.tiles as usize;
    assert!(tiles > 0);
    assert_eq!(plan.tiles.len(), tiles);
    assert_eq!(plan.caster_flat.len(), tiles * 256);
    let caps = (
        plan.tiles.capacity(),
        plan.chunk_bump.capacity(),
        plan.caster_flat.capacity(),
    );
    plan_frame(&scene, &v, &sh, formats(), (256, 256), &mut plan).unwrap();
    let again = (
        plan.tiles.capacity(),
        plan.chunk_bump.capacity(),
        plan.caster_flat.capacity(),
    );
    assert_eq!(caps, again);
}
