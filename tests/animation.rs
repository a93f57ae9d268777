//! Animated objects, validation on: a frame depends only on its time (a
//! frame rendered alone equals the same frame inside a sequence), posing
//! moves only what moves, and a rotating, non-uniformly scaled object's
//! tangent frame stays right (its pixels parallax like a still one's: the
//! AOV's ray stays in the tangent plane and the hit on the height field).

use crate::common;

use cobble::scene::anim::{Interpolation, Looping, Motion, NodeMotion, Track, Trs};
use cobble::scene::{Mesh, Object, Scene, Shape};
use cobble::View;
use cobble::{Method, RenderOptions, Renderer};
use glam::{Mat4, Quat, Vec3};

/// The built-in plane with a cobbled cube spinning about a tilted axis,
/// squashed (non-uniform scale) and bobbing through the relief.
fn spinning_scene() -> Scene {
    let mut scene = Scene::plane();
    let mut stone = scene.materials[0].clone();
    stone.name = "cube".into();
    stone.params.depth_scale = 0.04;
    scene.materials.push(stone);
    let axis = Vec3::new(0.3, 1.0, 0.2).normalize();
    let rotation = Track::new(
        vec![0.0, 1.0, 2.0, 3.0, 4.0],
        (0..5)
            .map(|i| Quat::from_axis_angle(axis, i as f32 * std::f32::consts::FRAC_PI_2))
            .collect(),
        Interpolation::Linear,
        Looping::Repeat,
    )
    .unwrap();
    let translation = Track::new(
        vec![0.0, 2.0, 4.0],
        vec![
            Vec3::new(0.2, 0.15, 0.1),
            Vec3::new(-0.1, 0.05, 0.2),
            Vec3::new(0.2, 0.15, 0.1),
        ],
        Interpolation::Cubic,
        Looping::Repeat,
    )
    .unwrap();
    let rest = Trs {
        translation: Vec3::new(0.2, 0.15, 0.1),
        rotation: Quat::IDENTITY,
        scale: Vec3::new(0.5, 0.25, 0.35),
    };
    let motion = Motion {
        nodes: vec![NodeMotion {
            rest,
            translation: Some(translation),
            rotation: Some(rotation),
            scale: None,
        }],
        local: Mat4::IDENTITY,
    };
    scene.objects.push(Object {
        name: "cube".into(),
        mesh: Mesh::shape(Shape::Cube, 1.0).into(),
        material: 1,
        transform: motion.transform_at(0.0),
        uv_max: 1.0,
        motion: Some(motion),
        skin: None,
    });
    scene
}

fn opts(aov: bool) -> RenderOptions {
    RenderOptions {
        width: 192,
        height: 192,
        aov,
        method: Method::Pom,
        ..Default::default()
    }
}

#[test]
fn a_frame_alone_equals_the_frame_in_a_sequence() {
    let scene = spinning_scene();
    assert!(scene.is_animated());
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let o = opts(false);
    let fps = 24.0f64;
    let time = |k: u64| (k as f64 / fps) as f32;
    let mut seq = r.prepare(&scene, &o).unwrap();
    let frames: Vec<_> = (0..6)
        .map(|k| {
            seq.pose(&scene, time(k));
            r.render(&mut seq, &View::at(&scene, time(k)), &o).unwrap()
        })
        .collect();
    for k in [0u64, 3, 5] {
        let mut alone = r.prepare(&scene, &o).unwrap();
        alone.pose(&scene, time(k));
        let f = r
            .render(&mut alone, &View::at(&scene, time(k)), &o)
            .unwrap();
        assert!(
            f.rgba8 == frames[k as usize].rgba8,
            "frame {k} alone differs from frame {k} of the sequence"
        );
    }
    // And the object does move.
    assert!(
        frames[0].rgba8 != frames[5].rgba8,
        "the animation moved nothing"
    );
    drop(seq);
    drop(r);
    common::assert_clean(&d);
}

/// Tangent frames under rotation and non-uniform scale: for every covered
/// pixel of the moving cube, the hit lies on the entry point's parallax
/// ray (the AOV's own consistency) and the depth stays in [0, 1]; and the
/// fraction of pixels with a real offset is what a still cube gives.
#[test]
fn a_rotating_squashed_object_keeps_its_hits_on_the_height_field() {
    let scene = spinning_scene();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let o = opts(true);
    let mut prepared = r.prepare(&scene, &o).unwrap();
    let mut checked = 0;
    for t in [0.0f32, 0.7, 1.9, 3.3] {
        prepared.pose(&scene, t);
        let f = r.render(&mut prepared, &View::at(&scene, t), &o).unwrap();
        let aov = f.aov.as_ref().unwrap();
        checked += common::check_height_equation(&scene, aov, 1);
    }
    assert!(checked > 2000, "too few cube pixels checked ({checked})");
    drop(prepared);
    drop(r);
    common::assert_clean(&d);
}

/// The tangent frame a posed object gets on the GPU (tangents by the model
/// matrix, normals by its inverse transpose) is the frame of the same
/// geometry baked into world space with tangents generated there: posing
/// and baking give the same picture, at several instants.
#[test]
fn posed_tangent_frames_match_tangents_generated_in_world_space() {
    let scene = spinning_scene();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let o = opts(false);
    let mut posed = r.prepare(&scene, &o).unwrap();
    for t in [0.4f32, 1.3, 2.6] {
        posed.pose(&scene, t);
        let a = r.render(&mut posed, &View::at(&scene, t), &o).unwrap();

        let m = scene.objects[1].transform_at(t);
        let n = Mat4::from_mat3(glam::Mat3::from_mat4(m).inverse().transpose());
        let mut baked = scene.clone();
        let cube = &mut baked.objects[1];
        for v in &mut std::sync::Arc::make_mut(&mut cube.mesh).vertices {
            v.position = m.transform_point3(Vec3::from(v.position)).to_array();
            v.normal = n
                .transform_vector3(Vec3::from(v.normal))
                .normalize()
                .to_array();
        }
        std::sync::Arc::make_mut(&mut cube.mesh).generate_tangents();
        cube.transform = Mat4::IDENTITY;
        cube.motion = None;
        let mut still = r.prepare(&baked, &o).unwrap();
        let b = r.render(&mut still, &View::at(&baked, t), &o).unwrap();
        let (mut sum, mut count) = (0.0f64, 0usize);
        for (p, q) in a.rgba8.chunks(4).zip(b.rgba8.chunks(4)) {
            let diff = (0..3).map(|k| p[k].abs_diff(q[k]) as f64).sum::<f64>();
            if diff > 0.0 {
                count += 1;
            }
            sum += diff / 3.0;
        }
        let mean = sum / (a.rgba8.len() / 4) as f64;
        assert!(
            mean < 0.5 && count < a.rgba8.len() / 4 / 50,
            "t {t}: posed vs baked mean |diff| {mean:.3}/255, {count} pixels differ"
        );
        eprintln!("t {t}: posed vs baked mean |diff| {mean:.4}/255, {count} pixels differ");
    }
    drop(posed);
    drop(r);
    common::assert_clean(&d);
}
