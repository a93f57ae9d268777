//! The colour maps' magnification (`magnify`, glTF's `magFilter`): a 4 × 4
//! checker albedo magnified over the whole plane takes exactly its two
//! texel colours with `nearest` (flat, unlit variation removed: no relief,
//! no specular), and many blends of them with `linear`; the height keeps
//! its bilinear sampler either way.

use crate::common;

use std::collections::HashSet;

use cobble::scene::images::Rgba8Image;
use cobble::scene::{Filter, Scene};
use cobble::{Method, RenderOptions, Renderer, View};

/// Distinct colours of the plane's pixels (object AOV 1) rendered with
/// `magnify`.
fn plane_colours(r: &mut Renderer, magnify: Filter) -> usize {
    let mut scene = Scene::plane();
    let m = &mut scene.materials[0];
    m.params.depth_scale = 0.0;
    m.params.specular = 0.0;
    m.params.magnify = magnify;
    let data = (0..16)
        .flat_map(|i| {
            if (i % 4 + i / 4) % 2 == 0 {
                [40, 40, 40, 255]
            } else {
                [220, 200, 180, 255]
            }
        })
        .collect();
    m.albedo = Some(Rgba8Image {
        width: 4,
        height: 4,
        data,
    });
    let opts = RenderOptions {
        width: 160,
        height: 120,
        method: Method::Bump,
        aov: true,
        ..Default::default()
    };
    let mut p = r.prepare(&scene, &opts).unwrap();
    let f = r.render(&mut p, &View::of(&scene), &opts).unwrap();
    let object = f
        .aov
        .as_ref()
        .unwrap()
        .channel(cobble::aov::OBJECT)
        .unwrap()
        .to_vec();
    let mut colours = HashSet::new();
    for (px, o) in f.rgba8.chunks_exact(4).zip(&object) {
        if *o == 1.0 {
            colours.insert([px[0], px[1], px[2]]);
        }
    }
    colours.len()
}

#[test]
fn nearest_magnification_keeps_the_texels() {
    let d = common::device();
    let mut r = Renderer::new(d.clone()).unwrap();
    let nearest = plane_colours(&mut r, Filter::Nearest);
    let linear = plane_colours(&mut r, Filter::Linear);
    eprintln!("distinct plane colours: nearest {nearest}, linear {linear}");
    assert_eq!(
        nearest, 2,
        "nearest magnification shows the two texels only"
    );
    assert!(linear > 20, "linear magnification blends them: {linear}");
    drop(r);
    common::assert_clean(&d);
}
