//! The ray cast as a GLSL library (docs/shader-library.md): an engine's
//! own material shader that includes `glsl/cobble.glsl`
//! (`examples/shaders/library.frag`, in the engine's own pipeline of
//! `examples/shader_library.rs`) finds the same hits as cobble's own
//! pipeline for the same view: every pixel both draw, bit for bit, with
//! validation on; and the committed library header is the generated one.

use crate::common;

#[path = "../examples/shader_library.rs"]
#[allow(dead_code)]
mod example;

#[test]
fn an_engine_shader_including_cobble_glsl_casts_what_cobble_casts() {
    let d = common::device();
    let hits = example::render(&d).unwrap();
    let diff = example::compare(&hits);
    eprintln!("{diff:?}");
    assert!(
        diff.compared > (example::SIZE * example::SIZE / 2) as usize,
        "only {} pixels drawn by both",
        diff.compared
    );
    assert_eq!(diff.coverage, 0, "pixels drawn by one pipeline only");
    assert_eq!(
        diff.identical, diff.compared,
        "hits differ (largest {:.2e} texels, depth {:.2e})",
        diff.max_texels, diff.max_depth
    );
    common::assert_clean(&d);
}

#[test]
fn the_committed_library_header_is_the_generated_one() {
    let committed = include_str!("../glsl/interface_library.glsl");
    let generated = cobble::testing::LIBRARY_HEADER;
    assert!(
        committed == generated,
        "glsl/interface_library.glsl is not what build.rs generates from src/interface/table.rs \
         (copy it from the build's OUT_DIR/interface_library.glsl)"
    );
}
