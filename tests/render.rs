//! Render tests of the built-in scenes on the real driver, validation on.

use crate::common;

use cobble::scene::Scene;
use cobble::View;
use cobble::{Method, Quality, RenderOptions, Renderer};

fn render(scene: &Scene, opts: &RenderOptions) -> (cobble::Frame, cobble::vk::Device) {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut prepared = r.prepare(scene, opts).unwrap();
    let frame = r.render(&mut prepared, &View::of(scene), opts).unwrap();
    (frame, d)
}

/// The textured, normal-mapped plane. Bound: lavapipe is deterministic on
/// one machine (mean FLIP 0); 0.005 allows rounding differences of LLVM's
/// code generation across CPUs, while a change of method (pom to
/// pom-secant) moves the default scene by 0.018 and a shading change more.
#[test]
fn golden_plane() {
    let opts = RenderOptions::default();
    let (f, d) = render(&Scene::plane(), &opts);
    common::assert_clean(&d);
    common::check_golden("plane", f.width, f.height, &f.rgba8, 0.005);
}

/// The default sidewalk, same bound as the plane.
#[test]
fn golden_sidewalk() {
    let opts = RenderOptions::default();
    let (f, d) = render(&Scene::sidewalk(), &opts);
    common::assert_clean(&d);
    common::check_golden("sidewalk", f.width, f.height, &f.rgba8, 0.005);
}

/// Bump mapping and POM differ where the relief occludes: the methods are
/// really different code paths, not one shader with a flag ignored.
#[test]
fn pom_differs_from_bump() {
    let mut opts = RenderOptions::default();
    let (pom, _) = render(&Scene::plane(), &opts);
    opts.method = Method::Bump;
    let (bump, d) = render(&Scene::plane(), &opts);
    common::assert_clean(&d);
    let differing = pom
        .rgba8
        .chunks(4)
        .zip(bump.rgba8.chunks(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count();
    assert!(
        differing > pom.rgba8.len() / 4 / 10,
        "only {differing} pixels differ"
    );
}

/// The quality presets scale the work: `low` takes fewer height samples
/// per pixel than `high`, and `ultra` more (mean of the `steps` AOV over
/// the covered pixels of the default scene).
#[test]
fn quality_presets_scale_the_sample_count() {
    let scene = Scene::sidewalk();
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let mut prepared = r.prepare(&scene, &RenderOptions::default()).unwrap();
    let mut mean_steps = |q: Quality| {
        let opts = RenderOptions {
            quality: q,
            aov: true,
            ..Default::default()
        };
        let f = r.render(&mut prepared, &View::of(&scene), &opts).unwrap();
        let a = f.aov.unwrap();
        let (steps, cov) = (a.channel("steps").unwrap(), a.channel("coverage").unwrap());
        let n = cov.iter().filter(|c| **c == 1.0).count() as f64;
        steps
            .iter()
            .zip(cov)
            .filter(|(_, c)| **c == 1.0)
            .map(|(s, _)| *s as f64)
            .sum::<f64>()
            / n
    };
    let (low, high, ultra) = (
        mean_steps(Quality::Low),
        mean_steps(Quality::High),
        mean_steps(Quality::Ultra),
    );
    eprintln!("steps per pixel: low {low:.1}, high {high:.1}, ultra {ultra:.1}");
    assert!(
        low < high && high < ultra,
        "low {low}, high {high}, ultra {ultra}"
    );
    drop(prepared);
    drop(r);
    common::assert_clean(&d);
}

/// A material image larger than the device holds is refused by the
/// renderer before any image is created (whatever the loader accepted),
/// naming the material, the scene field and file it came from, its size
/// and the device limit; nothing of the scene is left allocated.
#[test]
fn material_images_beyond_device_limits_are_refused() {
    use cobble::scene::{images::HeightData, HeightMap, ImageSource};
    let d = common::device();
    let max = d.adapter().max_image_dimension_2d;
    let mut scene = Scene::plane();
    let m = &mut scene.materials[0];
    m.height = HeightMap {
        width: max + 1,
        height: 1,
        data: HeightData::U8(vec![128; max as usize + 1]),
    };
    m.normal = None;
    m.sources.height = Some(ImageSource {
        field: "materials.m.height".into(),
        file: "wide.png".into(),
    });
    let mut r = Renderer::new(d.clone()).unwrap();
    let err = match r.prepare(&scene, &RenderOptions::default()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("an image of {}×1 was prepared", max + 1),
    };
    for needle in [
        "materials.m.height",
        "wide.png",
        &format!("{}×1", max + 1),
        "maxImageDimension2D",
    ] {
        assert!(err.contains(needle), "missing `{needle}`: {err}");
    }
    drop(r);
    common::assert_clean(&d);
}
