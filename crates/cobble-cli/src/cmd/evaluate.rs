//! `cobble evaluate`: the error metrics of an AOV EXR (from `render
//! --aov`) against the exact reference (`cobble-truth`), for the scene's
//! first object.
//!
//! Invariant: an AOV file that cannot have been rendered from the scene
//! (foreign object ids, no pixel of the first object, entry UVs outside
//! its mesh) is refused as input before any metric is computed, and so is
//! one whose rays are all unusable (no metric would mean anything); when
//! some pixels are skipped, the first line of the report says how many.

use std::path::PathBuf;

use cobble::scene::Scene;

use crate::error::input;

#[derive(clap::Args)]
pub struct Args {
    /// The scene the AOVs were rendered from.
    scene: PathBuf,
    /// The AOV EXR.
    #[arg(long)]
    aov: PathBuf,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let scene = cobble::scene::load_scene(&args.scene)?;
    let aov_path = &args.aov;
    let aov = cobble::Aov::read_exr(aov_path).map_err(|e| input(e.to_string()))?;
    let material = &scene.materials[scene.objects[0].material];
    let px = cobble_truth::metrics::samples(&aov, 1.0, material.params.lod_threshold);
    check_aov_matches(&scene, &aov, &px)
        .map_err(|m| input(format!("{}: {m}", aov_path.display())))?;
    let field = cobble_truth::HeightField::of_material(material);
    let r = cobble_truth::metrics::evaluate(&field, material.params.depth_scale as f64, &px);
    let total = r.pixels + r.skipped;
    if r.pixels == 0 {
        return Err(input(format!(
            "{}: none of the {total} pixel(s) of the first object can be evaluated \
             (every ray is non-finite or one the exact walk cannot bound): no metric to report",
            aov_path.display()
        )));
    }
    if r.skipped > 0 {
        println!(
            "skipped {} of {total} pixel(s) ({:.2}%): non-finite rays, or rays the exact walk cannot bound",
            r.skipped,
            100.0 * r.skipped as f64 / total as f64
        );
    }
    println!("pixels {}", r.pixels);
    for (name, s) in [
        ("texel", r.texel),
        ("depth", r.depth),
        ("visibility", r.visibility),
    ] {
        println!(
            "{name:<10} p50 {:.4} p95 {:.4} p99 {:.4} max {:.4} mean {:.4}",
            s.p50, s.p95, s.p99, s.max, s.mean
        );
    }
    println!("wrong layer {:.4}", r.wrong_layer);
    Ok(())
}

/// Whether an AOV file can have been rendered from `scene`: every object id
/// it holds is one of the scene's, its first object covers pixels, and
/// their (finite) entry UVs lie in the range of that object's mesh UVs.
fn check_aov_matches(
    scene: &Scene,
    aov: &cobble::Aov,
    first: &[cobble_truth::metrics::PixelSample],
) -> Result<(), String> {
    let ids = aov.channel(cobble::aov::OBJECT).unwrap_or(&[]);
    let objects = scene.objects.len();
    if let Some(bad) = ids
        .iter()
        .find(|&&id| !(id >= 0.0 && id <= objects as f32 && id.fract() == 0.0))
    {
        return Err(format!(
            "holds object id {bad}, but the scene has {objects} object(s): rendered from another scene?"
        ));
    }
    if first.is_empty() {
        return Err("no pixel shows the scene's first object below its LOD threshold: rendered from another scene or view?".into());
    }
    // Entry UVs interpolate the mesh's vertex UVs: they lie in their box.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &scene.objects[0].mesh.vertices {
        for k in 0..2 {
            lo[k] = lo[k].min(v.uv[k] as f64);
            hi[k] = hi[k].max(v.uv[k] as f64);
        }
    }
    let slack = 1e-3 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    let outside = first
        .iter()
        // Non-finite rays are the exact walk's to skip and count.
        .filter(|p| p.entry.iter().all(|t| t.is_finite()))
        .filter(|p| (0..2).any(|k| !(p.entry[k] >= lo[k] - slack && p.entry[k] <= hi[k] + slack)))
        .count();
    if outside > 0 {
        return Err(format!(
            "{outside} pixel(s) of the first object enter outside its mesh's UV range: rendered from another scene?"
        ));
    }
    Ok(())
}
