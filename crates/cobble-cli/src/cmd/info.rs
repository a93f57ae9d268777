//! `cobble info`: the Vulkan loader and every device with its features,
//! timestamps and heaps; with a scene, each material's GPU memory and its
//! bytes per texel computed from the image formats beside the renderer's
//! figure.
//!
//! Invariant: the device list is printed before a scene is loaded or a
//! device opened, so it is shown even where neither can be.

use std::path::PathBuf;

use anyhow::Context;
use cobble::vk::{Instance, InstanceDesc};
use cobble::RenderOptions;

use crate::gpu::{Gpu, LogSlot};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML) to measure.
    scene: Option<PathBuf>,
}

pub fn run(args: &Args, desc: &InstanceDesc, log: LogSlot) -> anyhow::Result<()> {
    let instance = Gpu::instance(desc, None, log)?;
    list_devices(&instance)?;
    let Some(path) = &args.scene else {
        return Ok(());
    };
    let scene = cobble::scene::load_scene(path)?;
    let mut renderer = Gpu::on(instance, None)?.renderer;
    let prepared = renderer
        .prepare(&scene, &RenderOptions::default())
        .with_context(|| path.display().to_string())?;
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    println!("scene {}", path.display());
    for m in prepared.material_memory() {
        let shared = if m.shared_with.is_empty() {
            String::new()
        } else {
            format!(
                " ({:.2} MiB shared with {})",
                mib(m.shared_bytes),
                m.shared_with.join(", ")
            )
        };
        println!(
            "  material {}: {:.2} MiB GPU memory{shared}",
            m.name,
            mib(m.bytes)
        );
        if let Some(mat) = scene.materials.iter().find(|x| x.name == m.name) {
            print_texel_memory(mat, m.bytes);
        }
    }
    println!(
        "  textures in all: {:.2} MiB (shared images counted once)",
        mib(prepared.texture_bytes())
    );
    Ok(())
}

/// One GPU image of a material, as `cobble::texture` and `cobble::dynamic`
/// create it (formats documented there: height R8 or R16 UNORM from the
/// source, R32F for a dynamic field; normal RGBA8 UNORM, derived at the
/// height map's size when absent; albedo RGBA8 sRGB; all with full mip
/// chains; with `compression = "bc"` height BC4 and normal BC5 with mips
/// to 4×4 (`cobble::scene::bc::bc_levels`); the max pyramid R32F over the
/// levels that halve exactly, made only for the methods that read it).
struct TexelImage {
    label: &'static str,
    format: &'static str,
    bytes: u64,
    /// Mip-0 size.
    size: (u32, u32),
}

/// Bytes of an image of `format` with `mips` levels.
fn bytes(format: cobble::vk::vk::Format, w: u32, h: u32, mips: u32) -> u64 {
    cobble::vk::conv::image_bytes(format, w, h, mips).unwrap_or(0)
}

/// Bytes of an image of `format` with its full mip chain.
fn full(format: cobble::vk::vk::Format, w: u32, h: u32) -> u64 {
    bytes(format, w, h, cobble::vk::ImageDesc::full_mips(w, h))
}

/// The height image of `m` (the dynamic field's R32F, else the map's R8
/// or R16) and its mip-0 size.
fn height_image(m: &cobble::scene::Material) -> (u32, u32, TexelImage) {
    use cobble::scene::images::HeightData;
    use cobble::vk::vk;
    match &m.dynamic {
        Some(d) => (
            d.size,
            d.size,
            TexelImage {
                label: "height",
                format: "R32F",
                bytes: full(vk::Format::R32_SFLOAT, d.size, d.size),
                size: (d.size, d.size),
            },
        ),
        None => {
            let (format, name) = match m.height.data {
                HeightData::U8(_) => (vk::Format::R8_UNORM, "R8"),
                HeightData::U16(_) => (vk::Format::R16_UNORM, "R16"),
            };
            let (w, h) = (m.height.width, m.height.height);
            let bytes = full(format, w, h);
            (
                w,
                h,
                TexelImage {
                    label: "height",
                    format: name,
                    bytes,
                    size: (w, h),
                },
            )
        }
    }
}

/// The colour maps' images of `m` (albedo, the surface map where the BRDF
/// reads it, emission), pushed to `v`.
fn colour_images(m: &cobble::scene::Material, v: &mut Vec<TexelImage>) {
    use cobble::vk::vk;
    // An RGBA8 image with its full chain (`srgb`: the sRGB format).
    let rgba8 = |label, img: &cobble::scene::Rgba8Image, srgb: bool| {
        let (format, name) = if srgb {
            (vk::Format::R8G8B8A8_SRGB, "RGBA8 sRGB")
        } else {
            (vk::Format::R8G8B8A8_UNORM, "RGBA8")
        };
        TexelImage {
            label,
            format: name,
            bytes: full(format, img.width, img.height),
            size: (img.width, img.height),
        }
    };
    if let Some(a) = &m.albedo {
        v.push(rgba8("albedo", a, true));
    } else if let Some(b) = &m.sources.albedo_blocks {
        v.push(TexelImage {
            label: "albedo",
            format: b.format.name(),
            bytes: b.levels.iter().map(|l| l.len() as u64).sum(),
            size: (b.width, b.height),
        });
    }
    if let (Some(sm), cobble_scene::Brdf::MetallicRoughness) = (&m.surface, m.params.brdf) {
        v.push(rgba8("surface", sm, false));
    }
    if let Some(e) = &m.emissive_map {
        v.push(rgba8("emission", e, true));
    }
}

/// The images of `m` and the height map's mip-0 texel count. Computed
/// here from the loaded material and those formats, since the prepared
/// scene exposes only each material's byte total
/// (`PreparedScene::material_memory`), not its images.
fn texel_images(m: &cobble::scene::Material) -> (u64, Vec<TexelImage>) {
    use cobble::vk::vk;
    let (w, h, height) = height_image(m);
    let (nw, nh) = match (&m.normal, &m.dynamic) {
        (Some(n), None) => (n.width, n.height),
        _ => (w, h),
    };
    let bc_chain = |format, w, h| bytes(format, w, h, cobble::scene::bc::bc_levels(w, h));
    let mut v = if m.params.compression == cobble::scene::Compression::Bc {
        // Block-compressed, mips to 4×4 (docs/material.md, "Memory").
        vec![
            TexelImage {
                label: "height",
                format: "BC4",
                bytes: bc_chain(vk::Format::BC4_UNORM_BLOCK, w, h),
                size: (w, h),
            },
            TexelImage {
                label: "normal",
                format: "BC5",
                bytes: bc_chain(vk::Format::BC5_UNORM_BLOCK, nw, nh),
                size: (nw, nh),
            },
        ]
    } else if m.params.packed {
        // One RGBA8 texture holds both (docs/material.md, "Memory").
        vec![
            TexelImage {
                label: "height",
                format: "packed with the normal in RGBA8",
                bytes: full(vk::Format::R8G8B8A8_UNORM, w, h),
                size: (w, h),
            },
            TexelImage {
                label: "normal",
                format: "in the packed texture",
                bytes: 0,
                size: (w, h),
            },
        ]
    } else {
        vec![
            height,
            TexelImage {
                label: "normal",
                format: "RGBA8",
                bytes: full(vk::Format::R8G8B8A8_UNORM, nw, nh),
                size: (nw, nh),
            },
        ]
    };
    colour_images(m, &mut v);
    // The pyramid exists only once a method that reads it is prepared;
    // `run` prepares with the default method.
    if RenderOptions::default().method.reads_pyramid() {
        v.push(TexelImage {
            label: "max pyramid",
            format: "R32F",
            bytes: bytes(cobble::MAXMIP_FORMAT, w, h, cobble::maxmip_levels(w, h)),
            size: (w, h),
        });
    }
    (w as u64 * h as u64, v)
}

/// Bytes per texel of the height map (mip 0), with mips: height + normal
/// (what every parallax fetch reads), albedo and the max pyramid apart,
/// and the total; `renderer_bytes` is the renderer's figure for the
/// material, printed beside ours where they differ.
fn print_texel_memory(m: &cobble::scene::Material, renderer_bytes: u64) {
    let (texels, images) = texel_images(m);
    let per = |b: u64| b as f64 / texels.max(1) as f64;
    let find = |l: &str| images.iter().find(|i| i.label == l);
    let size = images.first().map(|i| i.size).unwrap_or_default();
    // An image of another size than the height map says so after its figure.
    let part = |i: &TexelImage| {
        let t = format!("{} {} {:.2}", i.label, i.format, per(i.bytes));
        if i.size != size {
            format!("{t} B/texel ({}×{})", i.size.0, i.size.1)
        } else {
            format!("{t} B/texel")
        }
    };
    let (Some(height), Some(normal)) = (find("height"), find("normal")) else {
        return;
    };
    let mut line = format!(
        "    bytes per texel of the {}×{} ({}-texel) height map, with mips: {} + {} = {:.2} B/texel (height + normal)",
        size.0,
        size.1,
        texels,
        part(height),
        part(normal),
        per(height.bytes + normal.bytes)
    );
    for l in ["albedo", "max pyramid"] {
        if let Some(i) = find(l) {
            line.push_str(&format!("; {}", part(i)));
        }
    }
    if find("max pyramid").is_none() {
        line.push_str("; no max pyramid (made once exact or exact-soft is prepared)");
    }
    let total: u64 = images.iter().map(|i| i.bytes).sum();
    line.push_str(&format!("; total {:.2} B/texel", per(total)));
    if total != renderer_bytes {
        line.push_str(&format!(
            " ({} B computed from the formats, the renderer reports {} B)",
            total, renderer_bytes
        ));
    }
    println!("{line}");
}

fn list_devices(instance: &Instance) -> anyhow::Result<()> {
    println!("Vulkan loader {}", instance.loader_version());
    for a in instance.adapters()? {
        println!(
            "device {}: {} ({:?}), Vulkan {}, driver {} ({:#x})",
            a.index,
            a.name,
            a.device_type,
            a.api_string(),
            a.driver_name,
            a.driver_version
        );
        for (name, ok) in &a.features {
            println!("  {:<24} {}", name, if *ok { "present" } else { "ABSENT" });
        }
        println!(
            "  timestamp period        {} ns{}",
            a.timestamp_period_ns,
            if a.timestamps_on_graphics {
                ""
            } else {
                " (no timestamps on graphics)"
            }
        );
        for (i, (size, local)) in a.heaps.iter().enumerate() {
            println!(
                "  heap {i}: {:.1} MiB{}",
                *size as f64 / (1024.0 * 1024.0),
                if *local { " device-local" } else { "" }
            );
        }
        println!(
            "  suitable for cobble     {}",
            if a.suitable() { "yes" } else { "no" }
        );
    }
    Ok(())
}
