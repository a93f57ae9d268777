//! Render tests of the built-in scenes on the real driver, validation on.

mod common;

use cobble::renderer::View;
use cobble::scene::Scene;
use cobble::{Method, RenderOptions, Renderer};

fn render(scene: &Scene, opts: &RenderOptions) -> (cobble::Frame, cobble::vk::Device) {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let prepared = r.prepare(scene).unwrap();
    let frame = r.render(&prepared, &View::of(scene), opts).unwrap();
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
