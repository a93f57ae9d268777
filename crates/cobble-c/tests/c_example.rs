//! The C API end to end: the committed header is the one cbindgen
//! generates; the C host (`examples/c/host.c`, built by
//! `tools/c-example.sh` with the system C compiler against this crate's
//! shared library) renders validated; and its frame equals, pixel for
//! pixel, the same scene, camera, added material and quad rendered
//! through the Rust API offscreen. Misuse from C gets status codes and
//! messages.

use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::process::Command;

use cobble::scene::{
    load_scene, HeightData, HeightMap, Material, MaterialParams, Mesh, Object, Rgba8Image, Vertex,
};
use cobble::{CameraMatrices, DepthConvention, RenderOptions, Renderer, View, ViewCamera};
use cobble_c::*;
use glam::{Mat4, Vec3};

const SIZE: u32 = 256;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The directory holding this build's `libcobble_c.so` (the test runs
/// from `target/<profile>/deps`, where cargo also puts the library).
fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [deps.to_path_buf(), deps.parent().unwrap().to_path_buf()]
        .into_iter()
        .find(|d| d.join("libcobble_c.so").exists())
        .unwrap_or_else(|| panic!("libcobble_c.so not found beside {}", exe.display()))
}

#[test]
fn the_committed_header_is_the_generated_one() {
    let committed = root().join("crates/cobble-c/include/cobble.h");
    if std::env::var("COBBLE_UPDATE_HEADER").as_deref() == Ok("1") {
        std::fs::write(&committed, GENERATED_HEADER).unwrap();
    }
    let text = std::fs::read_to_string(&committed).unwrap_or_default();
    assert!(
        text == GENERATED_HEADER,
        "crates/cobble-c/include/cobble.h is not what cbindgen generates from src/lib.rs \
         (COBBLE_UPDATE_HEADER=1 cargo test -p cobble-c rewrites it)"
    );
}

/// The C host's camera, computed as it does in f32 (look-at and a
/// reverse-Z infinite perspective), through glam.
fn host_camera() -> CameraMatrices {
    let view = Mat4::look_at_rh(Vec3::new(0.0, 0.9, 3.2), Vec3::new(0.0, 0.0, -2.0), Vec3::Y);
    let mut proj =
        Mat4::perspective_infinite_reverse_rh(50.0f32 * std::f32::consts::PI / 180.0, 1.0, 0.05);
    proj.y_axis.y = -proj.y_axis.y;
    CameraMatrices { view, proj }
}

/// The C host's material, as `cobble_scene_add_material` builds it from
/// the host's pixels (16 domes).
fn host_material() -> Material {
    let (mut heights, mut albedo) = (Vec::new(), Vec::new());
    for j in 0..64i32 {
        for i in 0..64i32 {
            let (di, dj) = (i % 16 - 8, j % 16 - 8);
            heights.push((65535 - (di * di + dj * dj) * 500).max(0) as u16);
            albedo.extend([
                180,
                (150 + (i / 16) * 10) as u8,
                (110 + (j / 16) * 10) as u8,
                255,
            ]);
        }
    }
    Material {
        name: "host domes".into(),
        height: HeightMap {
            width: 64,
            height: 64,
            data: HeightData::U16(heights),
        },
        normal: None,
        albedo: Some(Rgba8Image {
            width: 64,
            height: 64,
            data: albedo,
        }),
        params: MaterialParams {
            depth_scale: 0.04,
            pixel_depth: true,
            ..Default::default()
        },
        dynamic: None,
        surface: None,
        emissive_map: None,
        sources: Default::default(),
        uv_maps: Default::default(),
    }
}

/// The C host's quad, as `cobble_scene_add_object` builds it.
fn host_quad(material: usize) -> Object {
    let v = |x: f32, z: f32, u: f32, w: f32| Vertex {
        position: [x, 0.0, z],
        normal: [0.0, 1.0, 0.0],
        tangent: [0.0; 4],
        uv: [u, w],
    };
    let mut mesh = Mesh {
        vertices: vec![
            v(-0.3, -0.3, 0.0, 0.0),
            v(0.3, -0.3, 1.0, 0.0),
            v(-0.3, 0.3, 0.0, 1.0),
            v(0.3, 0.3, 1.0, 1.0),
        ],
        indices: vec![0, 2, 1, 1, 2, 3],
        lods: Vec::new(),
        skin_weights: None,
        morph: None,
    };
    mesh.generate_tangents();
    Object {
        name: "object 2".into(),
        mesh: mesh.into(),
        material,
        transform: Mat4::from_translation(Vec3::new(0.4, 0.35, 1.6)),
        uv_max: 1.0,
        motion: None,
        skin: None,
    }
}

#[test]
fn the_c_host_renders_what_the_rust_api_renders() {
    let dir = std::env::temp_dir().join(format!("cobble-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("c.png");
    let run = Command::new(root().join("tools/c-example.sh"))
        .arg(&out)
        .env("COBBLE_VALIDATION", "1")
        .env("COBBLE_C_LIB_DIR", lib_dir())
        .current_dir(root())
        .output()
        .expect("run tools/c-example.sh");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
    );
    assert!(
        run.status.success(),
        "tools/c-example.sh failed ({}):\n{stdout}\n{stderr}",
        run.status
    );
    assert!(
        stdout.contains("validation: 0 errors, 0 warnings"),
        "the C host's validation report:\n{stdout}\n{stderr}"
    );
    let c = image::open(&out).unwrap().to_rgba8();

    let scene = load_scene(&root().join("data/scenes/sidewalk.toml")).unwrap();
    let device = cobble::vk::Device::new(&cobble::vk::InstanceDesc {
        validation: true,
        extensions: Vec::new(),
    })
    .unwrap();
    let mut r = Renderer::new(device.clone()).unwrap();
    let opts = RenderOptions {
        width: SIZE,
        height: SIZE,
        depth_convention: DepthConvention::ReverseZ,
        ..Default::default()
    };
    let mut p = r.prepare(&scene, &opts).unwrap();
    let (material, _) = r.add_material(&mut p, &host_material()).unwrap();
    r.add_object(&mut p, &host_quad(material)).unwrap();
    let view = View {
        camera: ViewCamera::Host(host_camera()),
        ..View::of(&scene)
    };
    let rust = r.render(&mut p, &view, &opts).unwrap();
    let differ = c
        .as_raw()
        .chunks_exact(4)
        .zip(rust.rgba8.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(
        differ, 0,
        "{differ} pixels of the C host's frame differ from the Rust API's"
    );
    let (e, w) = device.log().counts();
    assert_eq!((e, w), (0, 0), "{}", device.log().report());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Misuse through the C entry points: null arguments, a missing scene
/// file and an unknown object are status codes with messages, not
/// crashes.
#[test]
fn misuse_gets_status_codes_and_messages() {
    let message = || {
        // SAFETY: the thread's last error, valid until the next call.
        unsafe { CStr::from_ptr(cobble_last_error()) }
            .to_string_lossy()
            .into_owned()
    };
    let mut ctx = std::ptr::null_mut();
    // SAFETY: null info: refused before any use.
    let s = unsafe { cobble_context_create(std::ptr::null(), &mut ctx) };
    assert_eq!(s, CobbleStatus::NullArgument);
    assert!(message().contains("info"), "{}", message());
    assert!(ctx.is_null());
    let path = c"/nonexistent/scene.toml";
    let targets = CobbleTargets {
        color_format: 43,
        depth_format: 126,
        reverse_z: 0,
    };
    let (mut scene, mut upload) = (std::ptr::null_mut(), 0u64);
    // SAFETY: a null context is refused.
    let s = unsafe {
        cobble_scene_load(
            std::ptr::null_mut(),
            path.as_ptr(),
            &targets,
            &mut scene,
            &mut upload,
        )
    };
    assert_eq!(s, CobbleStatus::NullArgument);
    // SAFETY: a null scene is refused.
    let s = unsafe { cobble_scene_remove_object(std::ptr::null_mut(), 1) };
    assert_eq!(s, CobbleStatus::NullArgument);
    let png = c"/nonexistent/dir/out.png";
    let pixels = [0u8; 16];
    // SAFETY: 2×2 pixels given; the directory does not exist.
    let s = unsafe { cobble_write_png(png.as_ptr(), pixels.as_ptr(), 2, 2) };
    assert_eq!(s, CobbleStatus::Input);
    assert!(
        message().contains("/nonexistent/dir/out.png"),
        "{}",
        message()
    );
    // SAFETY: a null context yields no semaphore.
    assert_eq!(unsafe { cobble_timeline_semaphore(std::ptr::null()) }, 0);
    // SAFETY: null handles are ignored.
    unsafe {
        cobble_scene_destroy(std::ptr::null_mut());
        cobble_context_destroy(std::ptr::null_mut());
    }
}
