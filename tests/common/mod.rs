//! Shared helpers of the root crate's render tests: a validated device,
//! a clean-log assertion and strict goldens compared with FLIP.

#![allow(dead_code)]

use std::path::PathBuf;

use cobble::vk::{Device, InstanceDesc};

/// A device with validation (and synchronization validation) on. Without
/// a driver this panics with the install hint: tests never pass silently.
pub fn device() -> Device {
    Device::new(&InstanceDesc {
        validation: true,
        extensions: Vec::new(),
    })
    .unwrap_or_else(|e| panic!("cannot create a validated Vulkan device: {e}"))
}

pub fn assert_clean(d: &Device) {
    let (e, w) = d.log().counts();
    assert_eq!((e, w), (0, 0), "validation messages:\n{}", d.log().report());
}

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("goldens");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Compares an sRGB RGBA8 frame with `tests/goldens/<name>.png` by mean
/// FLIP. A missing golden fails unless `COBBLE_UPDATE_GOLDENS=1` (which
/// writes it). On failure writes `<name>-actual.png` and `<name>-diff.png`
/// under the target directory.
pub fn check_golden(name: &str, w: u32, h: u32, rgba: &[u8], max_mean_flip: f32) {
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/goldens")
        .join(format!("{name}.png"));
    let actual = image::RgbaImage::from_raw(w, h, rgba.to_vec()).expect("frame size");
    let update = std::env::var("COBBLE_UPDATE_GOLDENS")
        .map(|v| v == "1")
        .unwrap_or(false);
    if update {
        actual.save(&golden).expect("write golden");
        eprintln!("updated golden {}", golden.display());
        return;
    }
    let act_path = out_dir().join(format!("{name}-actual.png"));
    let Ok(reference) = image::open(&golden) else {
        actual.save(&act_path).unwrap();
        panic!(
            "golden {} is missing (actual written to {}); run with COBBLE_UPDATE_GOLDENS=1 to create it",
            golden.display(),
            act_path.display()
        );
    };
    let reference = reference.to_rgb8();
    assert_eq!(
        (reference.width(), reference.height()),
        (w, h),
        "golden size differs"
    );
    let test_rgb = image::DynamicImage::ImageRgba8(actual.clone()).to_rgb8();
    let ref_img = nv_flip::FlipImageRgb8::with_data(w, h, reference.as_raw());
    let test_img = nv_flip::FlipImageRgb8::with_data(w, h, test_rgb.as_raw());
    let err = nv_flip::flip(ref_img, test_img, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&err).mean();
    eprintln!("{name}: mean FLIP {mean:.5} (bound {max_mean_flip})");
    if mean > max_mean_flip {
        actual.save(&act_path).unwrap();
        let diff = err.apply_color_lut(&nv_flip::magma_lut());
        let diff_path = out_dir().join(format!("{name}-diff.png"));
        image::RgbImage::from_raw(w, h, diff.to_vec())
            .unwrap()
            .save(&diff_path)
            .unwrap();
        panic!(
            "{name}: mean FLIP {mean:.4} > {max_mean_flip} (actual {}, diff {})",
            act_path.display(),
            diff_path.display()
        );
    }
}

/// Covered pixels of object 1 below the LOD threshold as metric samples.
pub fn pixel_samples(aov: &cobble::Aov, lod_max: f32) -> Vec<cobble_truth::metrics::PixelSample> {
    cobble_truth::metrics::samples(aov, 1.0, lod_max)
}
