//! A prepared scene changed between frames (docs/engine-integration.md,
//! "Changing a prepared scene"), validation and synchronization
//! validation on: 100 frames adding, moving and removing objects, adding a
//! material and replacing the lights. Checked against things the edit
//! code does not compute: the final frame equals a scene prepared from
//! scratch with the same objects and lights, pixel for pixel; the `object`
//! AOV shows an added object where it was put and never after it was
//! removed; and the device allocates only in frames that added something.

use crate::common;

use std::sync::Arc;

use cobble::scene::{Light, Object, Scene};
use cobble::{ObjectId, RenderError, RenderOptions, Renderer, View};
use glam::{Mat4, Quat, Vec3};

const SIZE: u32 = 128;

fn opts() -> RenderOptions {
    RenderOptions {
        width: SIZE,
        height: SIZE,
        aov: true,
        ..Default::default()
    }
}

/// A small copy of the scene's sphere (the same mesh `Arc`, so adding it
/// uploads nothing) at `x`, `z`, drawn with material `material`.
fn ball(scene: &Scene, k: usize, material: usize, x: f32, z: f32) -> Object {
    Object {
        name: format!("ball {k}"),
        mesh: Arc::clone(&scene.objects[1].mesh),
        material,
        transform: place(x, z),
        uv_max: 2.0,
        motion: None,
        skin: None,
    }
}

fn place(x: f32, z: f32) -> Mat4 {
    Mat4::from_scale_rotation_translation(Vec3::splat(0.2), Quat::IDENTITY, Vec3::new(x, 0.2, z))
}

/// Pixels whose `object` AOV is `id`.
fn pixels_of(frame: &cobble::Frame, id: ObjectId) -> usize {
    let aov = frame.aov.as_ref().expect("AOVs were asked for");
    let object = aov.channel("object").expect("object channel");
    object.iter().filter(|&&v| v == id.0 as f32).count()
}

#[test]
fn a_hundred_frames_of_changes_match_a_scene_prepared_from_scratch() {
    let base = Scene::sidewalk();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&base, &opts()).unwrap();
    let mut view = View::of(&base);
    // The scene as it should be at the end (what is prepared from scratch).
    let mut expected = base.clone();
    let mut added: Vec<(ObjectId, Object)> = Vec::new();
    let mut lamp_material = None;
    // A change grows each slot's buffers at that slot's next record: the
    // frames within FRAMES_IN_FLIGHT of a change may allocate, no other.
    let (mut quiet_allocations, mut last_change) = (0, 0u32);
    let extra_lamp = Light::point(
        Vec3::new(-0.4, 0.6, 1.8),
        2.5,
        Vec3::new(0.4, 0.7, 1.0),
        0.8,
    );
    r.render(&mut p, &view, &opts()).unwrap();
    for f in 0..100u32 {
        let before = d.allocations_made();
        let mut changed = false;
        if f % 10 == 0 && f < 60 {
            // A ball toward the camera, on the left or the right.
            let x = if f % 20 == 0 { -0.6 } else { 0.6 } + 0.005 * f as f32;
            let mut o = ball(&base, f as usize, 1, x, 1.6 - 0.01 * f as f32);
            if f == 30 {
                // The one added material: the ball drawn with it.
                let mut m = base.materials[1].clone();
                m.name = "glow".into();
                m.params.emissive = [0.6, 0.2, 0.0];
                let (k, _) = r.add_material(&mut p, &m).unwrap();
                expected.materials.push(m);
                lamp_material = Some(k);
                o.material = k;
            }
            let (id, _) = r.add_object(&mut p, &o).unwrap();
            added.push((id, o));
            changed = true;
        }
        // Every added ball rolls toward -z a little each frame.
        for (id, o) in &mut added {
            let t = o.transform.w_axis;
            o.transform = place(t.x, t.z - 0.004);
            p.move_object(*id, o.transform).unwrap();
        }
        if f == 65 || f == 75 {
            let (id, _) = added.remove(0);
            p.remove_object(id).unwrap();
        }
        if f == 40 {
            let mut lights = base.lights.clone();
            lights.push(extra_lamp.clone());
            r.set_lights(&mut p, &lights).unwrap();
            view.lights = lights;
            changed = true;
        }
        if f == 85 {
            r.set_lights(&mut p, &base.lights).unwrap();
            view.lights = base.lights.clone();
            changed = true;
        }
        if changed {
            last_change = f;
        }
        let frame = r.render(&mut p, &view, &opts()).unwrap();
        if f - last_change >= cobble::FRAMES_IN_FLIGHT as u32 {
            quiet_allocations += d.allocations_made() - before;
        }
        if f == 59 {
            for (id, _) in &added {
                assert!(pixels_of(&frame, *id) > 20, "added object {id:?} not drawn");
            }
        }
        if f == 80 {
            assert!(lamp_material.is_some());
        }
    }
    assert_eq!(
        quiet_allocations, 0,
        "frames after the scene's growth was absorbed allocated {quiet_allocations} times"
    );
    let last = r.render(&mut p, &view, &opts()).unwrap();
    // Removed objects are gone from the frame.
    let remaining: Vec<ObjectId> = p.object_ids().collect();
    assert_eq!(remaining.len(), 2 + added.len());
    for id in [ObjectId(3), ObjectId(4)] {
        assert!(!remaining.contains(&id), "{id:?} still listed");
        assert_eq!(pixels_of(&last, id), 0, "{id:?} still drawn");
    }
    // The same scene, prepared from scratch.
    expected
        .objects
        .extend(added.iter().map(|(_, o)| o.clone()));
    let mut fresh = r.prepare(&expected, &opts()).unwrap();
    let want = r.render(&mut fresh, &View::of(&expected), &opts()).unwrap();
    let differ = (0..(SIZE * SIZE) as usize)
        .filter(|&k| last.rgba8[4 * k..4 * k + 4] != want.rgba8[4 * k..4 * k + 4])
        .count();
    assert_eq!(
        differ, 0,
        "{differ} pixels differ from the scene prepared from scratch"
    );
    assert!(added.iter().all(|(id, _)| pixels_of(&last, *id) > 0));
    drop((p, fresh, r));
    common::assert_clean(&d);
}

/// Changes that cannot be drawn are refused, naming what is wrong, and
/// leave the prepared scene drawable.
#[test]
fn bad_changes_are_refused_by_name() {
    let base = Scene::sidewalk();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&base, &opts()).unwrap();
    let mut o = ball(&base, 0, 7, 0.0, 1.0);
    let e = r.add_object(&mut p, &o).unwrap_err().to_string();
    assert!(e.contains("object.material"), "{e}");
    o.material = 0;
    o.transform = Mat4::from_scale(Vec3::new(f32::NAN, 1.0, 1.0));
    let e = r.add_object(&mut p, &o).unwrap_err().to_string();
    assert!(e.contains("object.transform"), "{e}");
    let e = p.remove_object(ObjectId(99)).unwrap_err();
    assert!(
        matches!(
            e,
            RenderError::Option {
                field: "object",
                ..
            }
        ),
        "{e}"
    );
    let e = p.move_object(ObjectId(1), Mat4::ZERO).unwrap_err();
    assert!(
        matches!(
            e,
            RenderError::Option {
                field: "transform",
                ..
            }
        ),
        "{e}"
    );
    let too_many = vec![base.lights[0].clone(); 17];
    let e = r.set_lights(&mut p, &too_many).unwrap_err().to_string();
    assert!(e.contains("lights"), "{e}");
    let mut m = base.materials[0].clone();
    m.params.depth_scale = -1.0;
    let e = r.add_material(&mut p, &m).unwrap_err().to_string();
    assert!(e.contains("material.depth_scale"), "{e}");
    // A view whose lights do not have the (unchanged) layout is refused.
    let mut view = View::of(&base);
    view.lights.pop();
    assert!(r.render(&mut p, &view, &opts()).is_err());
    r.render(&mut p, &View::of(&base), &opts()).unwrap();
    common::assert_clean(&d);
}

/// An engine's own image with its mips, as an engine makes it: level 0
/// uploaded, the chain blitted down, left `FragmentSampled`.
fn engine_image(
    d: &cobble::vk::Device,
    name: &str,
    (w, h): (u32, u32),
    format: cobble::vk::vk::Format,
    pixels: &[u8],
) -> Arc<cobble::vk::Image> {
    use cobble::vk::{vk, Access, CommandBuffer, Image, ImageDesc};
    let image = Image::new(
        d,
        &ImageDesc {
            name,
            width: w,
            height: h,
            mips: ImageDesc::full_mips(w, h),
            format,
            usage: vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC,
        },
    )
    .unwrap();
    let mut cmd = CommandBuffer::new(d, name).unwrap();
    let staging = cobble::vk::transfer::upload_level0(&mut cmd, d, &image, pixels).unwrap();
    let mips = image.mips();
    cmd.barrier_levels(&image, Access::TransferWrite, 1, mips - 1);
    cmd.barrier_levels(&image, Access::TransferRead, 0, 1);
    for l in 1..mips {
        cmd.blit_down(&image, l);
        cmd.barrier_levels(&image, Access::TransferRead, l, 1);
    }
    cmd.barrier(&image, Access::FragmentSampled);
    let done = cmd.submit(&[]).unwrap();
    d.wait(done).unwrap();
    drop(staging);
    Arc::new(image)
}

/// A material sampling the engine's own height and albedo images (lent,
/// not uploaded; its normals derived from the lent height) draws the
/// picture the same pixels draw uploaded by cobble, pixel for pixel; a
/// lent height of the wrong format is refused by name.
#[test]
fn lent_images_draw_what_their_pixels_draw() {
    use cobble::vk::vk;
    let base = Scene::plane();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut p = r.prepare(&base, &opts()).unwrap();
    let uploaded = r.render(&mut p, &View::of(&base), &opts()).unwrap();
    let m = &base.materials[0];
    let height = engine_image(
        &d,
        "engine height",
        (m.height.width, m.height.height),
        vk::Format::R16_UNORM,
        &m.height.bytes(),
    );
    let a = m.albedo.as_ref().expect("the plane's albedo");
    let albedo = engine_image(
        &d,
        "engine albedo",
        (a.width, a.height),
        vk::Format::R8G8B8A8_SRGB,
        &a.data,
    );
    let images = cobble::LentImages {
        height,
        normal: None,
        albedo: Some(albedo.clone()),
    };
    let (k, _) = r
        .add_lent_material(&mut p, "lent", &m.params, &images)
        .unwrap();
    let mut o = base.objects[0].clone();
    o.material = k;
    r.add_object(&mut p, &o).unwrap();
    p.remove_object(ObjectId::of_scene(0)).unwrap();
    let lent = r.render(&mut p, &View::of(&base), &opts()).unwrap();
    let differ = (0..(SIZE * SIZE) as usize)
        .filter(|&i| uploaded.rgba8[4 * i..4 * i + 4] != lent.rgba8[4 * i..4 * i + 4])
        .count();
    assert_eq!(
        differ, 0,
        "{differ} pixels differ from the uploaded material's"
    );
    let wrong = cobble::LentImages {
        height: albedo,
        normal: None,
        albedo: None,
    };
    let e = r
        .add_lent_material(&mut p, "wrong", &m.params, &wrong)
        .unwrap_err();
    assert!(
        matches!(
            e,
            RenderError::Option {
                field: "height",
                ..
            }
        ),
        "{e}"
    );
    drop((p, r, images));
    common::assert_clean(&d);
}
