//! Compiles every shader stage under `glsl/` to SPIR-V with the `shaderc`
//! crate (glslang), once per variant, with warnings as errors, and embeds
//! the result. `#include "x.glsl"` resolves against `glsl/`; every file read
//! gets a `rerun-if-changed`. A shader error is reported as
//! `glsl/file:line: message` and fails the build.
//!
//! Variants: the material fragment shader is compiled per method and per
//! output set (see `material_variants`); everything else once. Each SPIR-V
//! module is reflected for its set-0 bindings, its uniform and
//! push-constant blocks (member offsets) and its specialization constant
//! ids, so the Rust side can be checked against every compiled variant
//! (see `src/interface/mod.rs`).
//!
//! The host↔shader interface (`src/interface/table.rs`) is expanded here
//! into `OUT_DIR`: one GLSL header per pipeline (`interface_<name>.glsl`,
//! which `#include` finds before `glsl/`), the Rust block structs
//! (`interface.rs`) and the Markdown tables of docs/architecture.md
//! (`interface.md`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// Loaded for its link lines only: the static libraries a distribution's
// libshaderc_combined.a needs beside it (crates/cobble-shaderc-link).
use cobble_shaderc_link as _;

/// The interface table (plain data; see its header).
#[allow(dead_code)]
mod table {
    include!("src/interface/table.rs");
}

/// Generators of GLSL, Rust and Markdown from [`table`].
#[path = "src/interface/generate.rs"]
mod generate;

/// (stage file, output name, defines) of one compilation.
type Job = (String, String, Vec<(String, String)>);

/// One row of `src/method_table.rs`: (name, define, refinement, writes depth).
type MethodRow = (&'static str, &'static str, &'static str, bool);

/// Expands the method table into [`METHODS`], in its order (the shader's
/// `METHOD` values).
macro_rules! methods {
    ($(($v:ident, $name:literal, $define:literal, $refine:ident, $steps:literal, $samples:ident, $depth:literal, $doc:expr))*) => {
        const METHODS: &[MethodRow] = &[$(($name, $define, stringify!($refine), $depth)),*];
        /// Refinement steps of each method (its `REFINE_STEPS`).
        const METHOD_STEPS: &[u32] = &[$($steps),*];
    };
}

include!("src/method_table.rs");
method_table!(methods);

/// Variants of `material.frag`: every method with and without the depth
/// write (only for methods that write depth) and the AOV outputs. Each
/// variant gets every method's named define (`METHOD_POM = 1`, ...),
/// `METHOD` set to its own, and its refinement as `REFINE_MODE`.
fn material_variants() -> Vec<Job> {
    let mut v = Vec::new();
    for (m, (name, _, refine, writes_depth)) in METHODS.iter().enumerate() {
        for depth in [false, true] {
            if depth && !writes_depth {
                continue;
            }
            for aov in [false, true] {
                let file = format!(
                    "material_{}{}{}",
                    name.replace('-', "_"),
                    if depth { "_depth" } else { "" },
                    if aov { "_aov" } else { "" }
                );
                let defs = variant_defs(m, refine, depth, aov, false);
                v.push(("material.frag".to_string(), file, defs));
            }
        }
    }
    // Shadow-map casters (docs/lighting.md): every depth-writing method
    // with its displaced depth, and one flat caster (bump, no depth write).
    for (m, (name, _, refine, writes_depth)) in METHODS.iter().enumerate() {
        if !writes_depth && m != 0 {
            continue;
        }
        let defs = variant_defs(m, refine, *writes_depth, false, true);
        v.push((
            "material.frag".to_string(),
            format!("material_{}_caster", name.replace('-', "_")),
            defs,
        ));
    }
    v
}

/// The defines of one variant: every method's named define, `METHOD`, its
/// refinement, the depth write, the AOVs and the shadow caster.
fn variant_defs(
    m: usize,
    refine: &str,
    depth: bool,
    aov: bool,
    caster: bool,
) -> Vec<(String, String)> {
    let mut defs: Vec<(String, String)> = METHODS
        .iter()
        .enumerate()
        .map(|(i, row)| (row.1.to_string(), i.to_string()))
        .collect();
    defs.extend(
        [
            ("METHOD", m.to_string()),
            ("REFINE_MODE", format!("REFINE_{}", refine.to_uppercase())),
            ("PIXEL_DEPTH", (depth as u32).to_string()),
            ("AOV", (aov as u32).to_string()),
            ("SHADOW_CASTER", (caster as u32).to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v)),
    );
    defs
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let glsl = root.join("glsl");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=glsl");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/method_table.rs");
    println!("cargo:rerun-if-changed=src/interface/table.rs");
    println!("cargo:rerun-if-changed=src/interface/generate.rs");
    for p in table::PIPELINES {
        let header = out.join(format!("interface_{}.glsl", p.name));
        std::fs::write(header, generate::glsl_header(p)).expect("write interface header");
    }
    std::fs::write(out.join("interface.rs"), generate::rust_structs()).expect("write interface.rs");
    // The ray-cast library's header (glsl/cobble.glsl); the committed copy
    // in glsl/ is checked equal to it by the interface tests.
    let library: Vec<generate::LibraryMethod> = METHODS
        .iter()
        .zip(METHOD_STEPS)
        .enumerate()
        .map(|(i, ((_, define, refine, _), steps))| (*define, i, *refine, *steps))
        .collect();
    std::fs::write(
        out.join("interface_library.glsl"),
        generate::glsl_library_header(&library),
    )
    .expect("write interface_library.glsl");

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut stages: Vec<String> = std::fs::read_dir(&glsl)
        .expect("read glsl/")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vert") || n.ends_with(".frag") || n.ends_with(".comp"))
        .collect();
    stages.sort();

    let mut jobs: Vec<Job> = Vec::new();
    for s in &stages {
        if s == "material.frag" {
            jobs.extend(material_variants());
        } else {
            jobs.push((s.clone(), s.replace('.', "_"), Vec::new()));
        }
    }
    let mut variants = String::from(
        "/// Every material fragment variant.\npub static MATERIAL_VARIANTS: &[Variant] = &[\n",
    );

    let mut modules =
        String::from("/// Every compiled module, reflected.\npub static MODULES: &[Module] = &[\n");
    let mut variant_names: Vec<String> = Vec::new();
    let mut generated =
        String::from("// Generated by build.rs: embedded SPIR-V and reflected set-0 bindings.\n");
    let mut failed = Vec::new();
    for (file, name, defs) in &jobs {
        let path = glsl.join(file);
        println!("cargo:rerun-if-changed={}", path.display());
        let source = std::fs::read_to_string(&path).expect("read shader");
        match compile(&compiler, &glsl, &out, file, &source, defs, true) {
            Ok(words) => {
                let spv = out.join(format!("{name}.spv"));
                let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
                std::fs::write(&spv, bytes).expect("write spv");
                let upper = name.to_uppercase();
                writeln!(
                    generated,
                    "/// SPIR-V of `glsl/{file}` compiled as `{name}`.\n\
                     pub static {upper}: &[u8] = include_bytes!(concat!(env!(\"OUT_DIR\"), \"/{name}.spv\"));"
                )
                .unwrap();
                let (blocks, strides) = reflect_blocks(&words);
                let blocks: Vec<String> = blocks
                    .iter()
                    .map(|(b, offsets)| format!("({b}, &{offsets:?})"))
                    .collect();
                writeln!(
                    modules,
                    "    Module {{ file: {file:?}, name: {name:?}, bindings: {upper}_BINDINGS, blocks: &[{}], strides: &{strides:?}, specs: &{:?} }},",
                    blocks.join(", "),
                    reflect_spec_ids(&words)
                )
                .unwrap();
                if file == "material.frag" {
                    variant_names.push(name.clone());
                    let get = |k: &str| {
                        defs.iter()
                            .find(|(n, _)| n == k)
                            .map(|(_, v)| v.clone())
                            .unwrap_or_default()
                    };
                    writeln!(
                        variants,
                        "    Variant {{ method: {}, pixel_depth: {}, aov: {}, caster: {}, spirv: {upper}, bindings: {upper}_BINDINGS }},",
                        get("METHOD"),
                        get("PIXEL_DEPTH") == "1",
                        get("AOV") == "1",
                        get("SHADOW_CASTER") == "1"
                    )
                    .unwrap();
                }
                let bindings = reflect_bindings(&words);
                let list: Vec<String> = bindings
                    .iter()
                    .map(|(b, k)| format!("({b}, {k})"))
                    .collect();
                writeln!(
                    generated,
                    "/// Set-0 bindings of `{name}`: (binding, kind) with kind 0 sampled, 1 storage image, 2 uniform buffer, 3 storage buffer.\n\
                     pub static {upper}_BINDINGS: &[(u32, u8)] = &[{}];",
                    list.join(", ")
                )
                .unwrap();
            }
            Err(msg) => failed.push(msg),
        }
    }
    if !failed.is_empty() {
        for f in &failed {
            for line in f.lines() {
                println!("cargo:warning={line}");
            }
            eprintln!("{f}");
        }
        std::process::exit(1);
    }
    variants.push_str("];\n");
    modules.push_str("];\n");
    generated.push_str(&variants);
    generated.push_str(&modules);
    std::fs::write(out.join("interface.md"), generate::markdown(&variant_names))
        .expect("write interface.md");
    std::fs::write(out.join("shaders.rs"), generated).expect("write shaders.rs");
    compile_example_shaders(&compiler, &root, &out);
}

/// The examples' own shaders (`examples/shaders/*`: the host engine's box,
/// the shader-library example's material), compiled to
/// `OUT_DIR/<stage>_<kind>.spv` for the examples to `include_bytes!`; they
/// are not part of the library.
fn compile_example_shaders(compiler: &shaderc::Compiler, root: &Path, out: &Path) {
    let dir = root.join("examples/shaders");
    println!("cargo:rerun-if-changed={}", dir.display());
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    let mut files: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".vert") || n.ends_with(".frag"))
        .collect();
    files.sort();
    for file in files {
        let path = dir.join(&file);
        println!("cargo:rerun-if-changed={}", path.display());
        let source = std::fs::read_to_string(&path).expect("read example shader");
        // `#include` finds cobble's glsl/ (the shader-library example
        // includes glsl/cobble.glsl) and the generated headers.
        match compile(compiler, &root.join("glsl"), out, &file, &source, &[], true) {
            Ok(words) => {
                let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
                let name = format!("{}.spv", file.replace('.', "_"));
                std::fs::write(out.join(name), bytes).expect("write spv");
            }
            Err(msg) => {
                eprintln!("examples/shaders: {msg}");
                std::process::exit(1);
            }
        }
    }
}

/// Compiles `file` (its text `source`) with `defs`; `#include` finds the
/// generated `interface_*.glsl` headers in `generated`, everything else in
/// `glsl`.
fn compile(
    compiler: &shaderc::Compiler,
    glsl: &Path,
    generated: &Path,
    file: &str,
    source: &str,
    defs: &[(String, String)],
    optimize: bool,
) -> Result<Vec<u32>, String> {
    let kind = match file.rsplit('.').next() {
        Some("vert") => shaderc::ShaderKind::Vertex,
        Some("frag") => shaderc::ShaderKind::Fragment,
        _ => shaderc::ShaderKind::Compute,
    };
    let mut opts = shaderc::CompileOptions::new().map_err(|e| e.to_string())?;
    opts.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    if kind == shaderc::ShaderKind::Compute {
        // SPIR-V 1.5 for compute: glslang 12 (Debian 12's, which the build
        // links where it can) writes the workgroup size as LocalSizeId in
        // SPIR-V 1.6 even when it is a literal, which needs maintenance4 on
        // the device, and a borrowed device may not have it enabled.
        opts.set_target_spirv(shaderc::SpirvVersion::V1_5);
    }
    opts.set_warnings_as_errors();
    opts.set_optimization_level(if optimize {
        shaderc::OptimizationLevel::Performance
    } else {
        shaderc::OptimizationLevel::Zero
    });
    for (k, v) in defs {
        opts.add_macro_definition(k, Some(v));
    }
    let dir = glsl.to_path_buf();
    let gen = generated.to_path_buf();
    opts.set_include_callback(move |requested, _ty, _from, depth| {
        if depth > 16 {
            return Err(format!("include depth over 16 at {requested}"));
        }
        let path = if requested.starts_with("interface_") {
            gen.join(requested)
        } else {
            dir.join(requested)
        };
        println!("cargo:rerun-if-changed={}", path.display());
        let content = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot include glsl/{requested}: {e}"))?;
        Ok(shaderc::ResolvedInclude {
            resolved_name: format!("glsl/{requested}"),
            content,
        })
    });
    let tag = format!("glsl/{file}");
    let variant = if defs.is_empty() {
        String::new()
    } else {
        format!(
            " [{}]",
            defs.iter()
                .filter(|(k, _)| !k.starts_with("METHOD_"))
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        )
    };
    let art = compiler
        .compile_into_spirv(source, kind, &tag, "main", Some(&opts))
        .map_err(|e| match e {
            shaderc::Error::CompilationError(_, text) => format!("{}{variant}", text.trim()),
            other => format!("{tag}{variant}: {other}"),
        })?;
    if art.get_num_warnings() > 0 {
        return Err(format!("{}{variant}", art.get_warning_messages().trim()));
    }
    Ok(art.as_binary().to_vec())
}

/// The instructions of a SPIR-V module after its 5-word header: (opcode,
/// the instruction's words including the first).
fn instructions(words: &[u32]) -> impl Iterator<Item = (u32, &[u32])> {
    let mut i = 5;
    std::iter::from_fn(move || {
        let first = *words.get(i)?;
        let len = (first >> 16) as usize;
        if len == 0 {
            return None;
        }
        let w = &words[i..(i + len).min(words.len())];
        i += len;
        Some((first & 0xffff, w))
    })
}

/// Minimal SPIR-V reflection: (binding, kind) of every set-0 resource.
fn reflect_bindings(words: &[u32]) -> Vec<(u32, u8)> {
    use std::collections::HashMap;
    let mut binding: HashMap<u32, u32> = HashMap::new();
    let mut set: HashMap<u32, u32> = HashMap::new();
    let mut pointer: HashMap<u32, u32> = HashMap::new(); // ptr type -> pointee
    let mut kind: HashMap<u32, u8> = HashMap::new(); // type id -> kind
    let mut vars: Vec<(u32, u32, u32)> = Vec::new(); // (id, ptr type, storage class)
    for (op, w) in instructions(words) {
        match op {
            71 if w.len() >= 4 && w[2] == 33 => {
                binding.insert(w[1], w[3]);
            }
            71 if w.len() >= 4 && w[2] == 34 => {
                set.insert(w[1], w[3]);
            }
            27 => {
                kind.insert(w[1], 0);
            }
            25 if w.len() >= 8 && w[7] == 2 => {
                kind.insert(w[1], 1);
            }
            30 => {
                kind.insert(w[1], 2);
            }
            32 if w.len() >= 4 => {
                pointer.insert(w[1], w[3]);
            }
            59 if w.len() >= 4 => vars.push((w[2], w[1], w[3])),
            _ => {}
        }
    }
    let mut out: Vec<(u32, u8)> = vars
        .iter()
        .filter(|(id, _, sc)| {
            matches!(sc, 0 | 2 | 12) && set.get(id) == Some(&0) && binding.contains_key(id)
        })
        .filter_map(|(id, ty, sc)| {
            if *sc == 12 {
                // StorageBuffer storage class: a storage buffer.
                return Some((binding[id], 3));
            }
            let pointee = pointer.get(ty)?;
            Some((binding[id], *kind.get(pointee)?))
        })
        .collect();
    out.sort();
    out
}

/// A block's key (binding, or `u32::MAX` for push constants) and its
/// members' offsets in member order.
type BlockOffsets = (u32, Vec<u32>);

/// Minimal SPIR-V reflection: every uniform block of set 0 and the
/// element struct of every set-0 storage buffer holding an array of
/// structs (keyed by binding), and the push-constant block (keyed
/// `u32::MAX`), each with its members' offsets in member order, sorted by
/// key; and (binding, array stride) of every set-0 storage buffer's array.
fn reflect_blocks(words: &[u32]) -> (Vec<BlockOffsets>, Vec<(u32, u32)>) {
    use std::collections::HashMap;
    let mut offsets: HashMap<(u32, u32), u32> = HashMap::new();
    let mut deco: HashMap<(u32, u32), u32> = HashMap::new(); // (id, decoration) -> value
    let mut pointer: HashMap<u32, u32> = HashMap::new();
    let mut first_member: HashMap<u32, u32> = HashMap::new(); // struct -> member 0 type
    let mut runtime_array: HashMap<u32, u32> = HashMap::new(); // array -> element type
    let mut vars: Vec<(u32, u32, u32)> = Vec::new(); // (id, ptr type, storage class)
    for (op, w) in instructions(words) {
        match op {
            71 if w.len() >= 4 => {
                deco.insert((w[1], w[2]), w[3]);
            }
            72 if w.len() >= 5 && w[3] == 35 => {
                offsets.insert((w[1], w[2]), w[4]);
            }
            32 if w.len() >= 4 => {
                pointer.insert(w[1], w[3]);
            }
            30 if w.len() >= 3 => {
                first_member.insert(w[1], w[2]);
            }
            29 if w.len() >= 3 => {
                runtime_array.insert(w[1], w[2]);
            }
            59 if w.len() >= 4 && matches!(w[3], 2 | 9 | 12) => vars.push((w[2], w[1], w[3])),
            _ => {}
        }
    }
    let members_of = |block: u32| -> Vec<u32> {
        let mut members: Vec<(u32, u32)> = offsets
            .iter()
            .filter(|((s, _), _)| *s == block)
            .map(|((_, m), off)| (*m, *off))
            .collect();
        members.sort();
        members.into_iter().map(|(_, o)| o).collect()
    };
    let mut out = Vec::new();
    let mut strides = Vec::new();
    for (id, ty, class) in &vars {
        let key = if *class == 9 {
            u32::MAX
        } else if deco.get(&(*id, 34)) == Some(&0) {
            match deco.get(&(*id, 33)) {
                Some(b) => *b,
                None => continue,
            }
        } else {
            continue;
        };
        let Some(block) = pointer.get(ty).copied() else {
            continue;
        };
        if *class != 12 {
            out.push((key, members_of(block)));
            continue;
        }
        // A storage buffer: { element[] }; the element's struct if any.
        let Some(array) = first_member.get(&block).copied() else {
            continue;
        };
        let Some(element) = runtime_array.get(&array).copied() else {
            continue;
        };
        if let Some(stride) = deco.get(&(array, 6)) {
            strides.push((key, *stride));
        }
        if first_member.contains_key(&element) {
            out.push((key, members_of(element)));
        }
    }
    out.sort();
    strides.sort();
    (out, strides)
}

/// Minimal SPIR-V reflection: the `SpecId` of every specialization
/// constant the module declares, sorted.
fn reflect_spec_ids(words: &[u32]) -> Vec<u32> {
    let mut ids: Vec<u32> = instructions(words)
        .filter(|(op, w)| *op == 71 && w.len() >= 4 && w[2] == 1)
        .map(|(_, w)| w[3])
        .collect();
    ids.sort();
    ids.dedup();
    ids
}
