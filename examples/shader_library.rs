//! cobble's ray cast inside an engine's own material shader
//! (docs/shader-library.md).
//!
//! The engine keeps its pipeline: its own vertex and fragment shaders
//! (`examples/shaders/library.{vert,frag}`), bindings, push constants and
//! material block (which also holds its camera position). Its fragment shader includes `glsl/cobble.glsl` (cobble's
//! `pom.glsl` and `cast.glsl` with the library header generated from the
//! same interface table as cobble's shaders) and writes the hit of
//! `cobble_cast` (UV, depth, height samples) into an RGBA32F target. The
//! example draws the built-in cobblestone plane with it, renders the same
//! view with cobble's own pipeline (the `hit.*` AOVs), and prints how far
//! the two hits are apart.
//!
//! ```sh
//! COBBLE_VALIDATION=1 cargo run --example shader_library -- --out s.png
//! ```
//!
//! `--out` gets the engine's hit depth as a grey image. With
//! `COBBLE_VALIDATION=1` it prints `validation: N errors, M warnings` and
//! exits 1 on any; it exits 1 too when the hits differ beyond the bound
//! [`compare`] states.

use cobble::scene::{Scene, Vertex};
use cobble::vk::transfer::upload_buffer;
use cobble::vk::{
    vk, Access, Binding, BindingKind, Buffer, ColorTarget, CommandBuffer, Descriptor, Device,
    GraphicsDesc, Image, ImageDesc, InstanceDesc, Memory, Pipeline, Sampler, SamplerDesc,
};
use cobble::{Method, RenderOptions, Renderer, View, ViewCamera};

/// Frame size (square).
pub const SIZE: u32 = 256;

static VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/library_vert.spv"));
static FRAG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/library_frag.spv"));

fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Per pixel: the hit UV, depth and height samples (`None`: not drawn).
pub type PixelHits = Vec<Option<[f32; 4]>>;

/// Per pixel: the hit UV, its depth and the height samples of both
/// pipelines (`None` where the plane is not drawn).
pub struct Hits {
    /// The engine's pipeline (cobble's cast in the engine's shader).
    pub engine: PixelHits,
    /// cobble's own pipeline (the AOVs).
    pub cobble: PixelHits,
    /// Height map size in texels.
    pub texels: f32,
}

/// How far the engine's hits are from cobble's: pixels compared, of those
/// bit-identical in UV and depth, and the largest UV distance in texels.
#[derive(Debug)]
pub struct Difference {
    pub compared: usize,
    pub identical: usize,
    pub max_texels: f32,
    pub max_depth: f32,
    /// Pixels drawn by one pipeline only.
    pub coverage: usize,
}

/// Compares the two hit sets.
pub fn compare(h: &Hits) -> Difference {
    let mut d = Difference {
        compared: 0,
        identical: 0,
        max_texels: 0.0,
        max_depth: 0.0,
        coverage: 0,
    };
    for (a, b) in h.engine.iter().zip(&h.cobble) {
        match (a, b) {
            (Some(a), Some(b)) => {
                d.compared += 1;
                let du = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() * h.texels;
                d.max_texels = d.max_texels.max(du);
                d.max_depth = d.max_depth.max((a[2] - b[2]).abs());
                d.identical += usize::from(a[..3] == b[..3]);
            }
            (None, None) => {}
            _ => d.coverage += 1,
        }
    }
    d
}

/// Renders the plane with the engine's pipeline and with cobble's.
pub fn render(device: &Device) -> Result<Hits, String> {
    let scene = Scene::plane();
    let opts = RenderOptions {
        width: SIZE,
        height: SIZE,
        aov: true,
        method: Method::PomSecant,
        shadow_maps: false,
        draw_lod: false,
        ..Default::default()
    };
    let mut renderer = Renderer::new(device.clone()).map_err(|e| e.to_string())?;
    let mut prepared = renderer.prepare(&scene, &opts).map_err(|e| e.to_string())?;
    let view = View::of(&scene);
    let cobble = cobble_hits(&mut renderer, &mut prepared, &view, &opts)?;
    let (engine, texels) = engine_hits(device, &scene, &prepared, &view, &opts)?;
    Ok(Hits {
        engine,
        cobble,
        texels,
    })
}

/// cobble's own hits of `view` (its `hit.*` AOVs where it drew a parallax
/// material).
fn cobble_hits(
    renderer: &mut Renderer,
    prepared: &mut cobble::PreparedScene,
    view: &View,
    opts: &RenderOptions,
) -> Result<PixelHits, String> {
    let frame = renderer
        .render(prepared, view, opts)
        .map_err(|e| e.to_string())?;
    let aov = frame.aov.as_ref().ok_or("no AOVs")?;
    let ch = |n: &str| aov.channel(n).ok_or(format!("AOV channel {n}"));
    let (hu, hv, hd, steps, cov) = (
        ch("hit.u")?,
        ch("hit.v")?,
        ch("hit.depth")?,
        ch("steps")?,
        ch("coverage")?,
    );
    Ok((0..(SIZE * SIZE) as usize)
        .map(|k| (cov[k] > 0.5).then(|| [hu[k], hv[k], hd[k], steps[k]]))
        .collect())
}

/// The engine's hits of the same view: the scene's mesh drawn with the
/// engine's pipeline, sampling the prepared material's height map; and
/// the map's width in texels.
fn engine_hits(
    device: &Device,
    scene: &Scene,
    prepared: &cobble::PreparedScene,
    view: &View,
    opts: &RenderOptions,
) -> Result<(PixelHits, f32), String> {
    let e = |e: cobble::vk::VkError| e.to_string();
    // The engine's side: its mesh buffers, the material's textures (the
    // engine samples cobble's prepared height map), its own sampler,
    // material block, pipeline and targets.
    let mesh = &scene.objects[0].mesh;
    let vertices = upload_buffer(
        device,
        "engine plane vertices",
        Vertex::as_bytes(&mesh.vertices),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )
    .map_err(e)?;
    let indices = upload_buffer(
        device,
        "engine plane indices",
        bytemuck::cast_slice(&mesh.indices),
        vk::BufferUsageFlags::INDEX_BUFFER,
    )
    .map_err(e)?;
    let height = prepared.height_image(0).ok_or("no height image")?;
    let maxmip = prepared.maxmip_image(0).unwrap_or(height);
    let sampler = Sampler::new(
        device,
        "engine height sampler",
        &SamplerDesc {
            address: [vk::SamplerAddressMode::REPEAT; 2],
            linear: true,
            magnify_nearest: false,
            mipmaps: true,
            anisotropy: 1.0,
        },
    )
    .map_err(e)?;
    let p = &scene.materials[0].params;
    let (qf, qoff) = opts.quality.scaling();
    let n_min = (p.n_min as f32 * qf).clamp(1.0, 256.0);
    let n_max = (p.n_max as f32 * qf).clamp(n_min, 256.0);
    let tex = [height.width() as f32, height.height() as f32];
    let ViewCamera::Scene(camera) = &view.camera else {
        return Err("the scene's camera".into());
    };
    let eye = camera.position;
    let block: [f32; 12] = [
        p.depth_scale,
        n_min,
        n_max,
        p.lod_threshold + qoff,
        p.lod_band,
        p.shadow_softening,
        tex[0],
        tex[1],
        eye.x,
        eye.y,
        eye.z,
        1.0,
    ];
    let mut material = Buffer::new(
        device,
        "engine material",
        48,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        Memory::Upload,
    )
    .map_err(e)?;
    material
        .write(
            &block
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect::<Vec<u8>>(),
        )
        .map_err(e)?;
    let pipeline = engine_pipeline(device).map_err(e)?;
    let target = |name, format, usage| {
        Image::new(
            device,
            &ImageDesc {
                name,
                width: SIZE,
                height: SIZE,
                mips: 1,
                format,
                usage,
            },
        )
    };
    let color = target(
        "engine hits",
        vk::Format::R32G32B32A32_SFLOAT,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .map_err(e)?;
    let depth = target(
        "engine depth",
        vk::Format::D32_SFLOAT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    )
    .map_err(e)?;
    let readback = Buffer::new(
        device,
        "engine hits readback",
        (SIZE * SIZE * 16) as u64,
        vk::BufferUsageFlags::TRANSFER_DST,
        Memory::Readback,
    )
    .map_err(e)?;

    // The engine's frame: the same camera as cobble's view.
    let mut push = Vec::with_capacity(128);
    for m in [camera.view_proj(1.0), scene.objects[0].transform] {
        push.extend(m.to_cols_array().iter().flat_map(|v| v.to_le_bytes()));
    }
    let mut cmd = CommandBuffer::new(device, "engine frame").map_err(e)?;
    cmd.barrier(&color, Access::ColorAttachment);
    cmd.barrier(&depth, Access::DepthAttachment);
    cmd.begin_rendering(
        &[ColorTarget {
            image: &color,
            clear: Some([0.0; 4]),
        }],
        Some((&depth, Some(1.0))),
    );
    cmd.bind_pipeline(&pipeline);
    cmd.push_descriptors(
        &pipeline,
        &[
            Descriptor::Sampled {
                binding: 0,
                view: height.view(),
                sampler: sampler.raw(),
            },
            Descriptor::Sampled {
                binding: 1,
                view: maxmip.view(),
                sampler: sampler.raw(),
            },
            Descriptor::Uniform {
                binding: 2,
                buffer: &material,
            },
        ],
    );
    cmd.push_constants(&pipeline, &push);
    cmd.set_front_face(false);
    cmd.bind_mesh(&vertices, &indices);
    cmd.draw_indexed(mesh.indices.len() as u32);
    cmd.end_rendering();
    cmd.barrier(&color, Access::TransferRead);
    cmd.copy_image_to_buffer(&color, &readback);
    cmd.memory_barrier(Access::TransferWrite, Access::HostRead);
    let done = cmd.submit(&[]).map_err(e)?;
    device.wait(done).map_err(e)?;
    let bytes = readback.read().map_err(e)?;
    let engine = bytes
        .chunks_exact(16)
        .map(|px| {
            let v: [f32; 4] = std::array::from_fn(|i| {
                f32::from_le_bytes(px[4 * i..4 * i + 4].try_into().unwrap())
            });
            // Steps > 0: the plane was drawn here.
            (v[3] > 0.0).then_some(v)
        })
        .collect();
    Ok((engine, tex[0]))
}

/// The engine's pipeline: its shaders (which include cobble's cast), its
/// bindings (height map, pyramid, material block), its push constants
/// (view-projection and model) and its RGBA32F + D32 targets.
fn engine_pipeline(device: &Device) -> Result<Pipeline, cobble::vk::VkError> {
    let stages = vk::ShaderStageFlags::FRAGMENT;
    let bindings = [
        Binding {
            binding: 0,
            kind: BindingKind::SampledImage,
            stages,
        },
        Binding {
            binding: 1,
            kind: BindingKind::SampledImage,
            stages,
        },
        Binding {
            binding: 2,
            kind: BindingKind::UniformBuffer,
            stages,
        },
    ];
    let (vs, fs) = (words(VERT), words(FRAG));
    Pipeline::graphics(
        device,
        &GraphicsDesc {
            name: "engine material with cobble's cast",
            vertex: &vs,
            fragment: &fs,
            specialization: &[],
            vertex_stride: cobble::VERTEX_STRIDE,
            attributes: &cobble::VERTEX_ATTRIBUTES,
            color_formats: &[vk::Format::R32G32B32A32_SFLOAT],
            depth_format: Some(vk::Format::D32_SFLOAT),
            depth_compare: vk::CompareOp::LESS,
            cull_back: true,
            bindings: &bindings,
            push_constant_bytes: 128,
        },
    )
}

/// The engine's hit depth as grey (white: no hit, the deepest black).
fn depth_image(h: &Hits) -> image::RgbaImage {
    let mut img = image::RgbaImage::new(SIZE, SIZE);
    for (k, p) in img.pixels_mut().enumerate() {
        let g = h.engine[k].map_or(255, |v| (255.0 * (1.0 - v[2])).round() as u8);
        *p = image::Rgba([g, g, g, 255]);
    }
    img
}

#[allow(dead_code)]
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = match args.iter().position(|a| a == "--out") {
        Some(i) if i + 1 < args.len() => args[i + 1].clone(),
        _ => {
            eprintln!("usage: shader_library --out FILE.png");
            std::process::exit(2);
        }
    };
    let validation = std::env::var("COBBLE_VALIDATION")
        .map(|v| !v.is_empty() && v != "0")
        .unwrap_or(false);
    let run = || -> Result<(Device, Difference), String> {
        let device = Device::new(&InstanceDesc {
            validation,
            extensions: Vec::new(),
        })
        .map_err(|e| e.to_string())?;
        let hits = render(&device)?;
        depth_image(&hits)
            .save(&out)
            .map_err(|e| format!("{out}: {e}"))?;
        eprintln!("wrote {out}");
        Ok((device, compare(&hits)))
    };
    match run() {
        Ok((device, d)) => {
            println!(
                "shader library vs cobble's pipeline: {} pixels compared, {} with bit-identical hits, \
                 largest UV difference {:.2e} texels, largest depth difference {:.2e}, \
                 {} pixels drawn by one only",
                d.compared, d.identical, d.max_texels, d.max_depth, d.coverage
            );
            let mut failed =
                d.compared == 0 || d.max_texels > 1e-3 || d.coverage > d.compared / 1000;
            if validation {
                let (e, w) = device.log().counts();
                println!("validation: {e} errors, {w} warnings");
                if e + w > 0 {
                    eprintln!("{}", device.log().report());
                    failed = true;
                }
            }
            if failed {
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("shader_library: {e}");
            std::process::exit(1);
        }
    }
}
