//! Compiles every shader stage under `glsl/` to SPIR-V with the `shaderc`
//! crate (glslang), once per variant, with warnings as errors, and embeds
//! the result. `#include "x.glsl"` resolves against `glsl/`; every file read
//! gets a `rerun-if-changed`. A shader error is reported as
//! `glsl/file:line: message` and fails the build.
//!
//! Variants: the material fragment shader is compiled per method and per
//! output set (see `material_variants`); everything else once. Before a
//! variant compiles, every identifier its `#if`s read must be defined
//! (`src/interface/directives.rs`: glslang reads an undefined one as 0
//! without a word). Each SPIR-V module is reflected through rspirv
//! (`src/interface/reflect.rs`) for its set-0 bindings, its uniform and
//! push-constant blocks (member offsets) and its specialization constant
//! ids, so the Rust side can be checked against every compiled variant
//! (see `src/interface/mod.rs`); each material variant also gets the word
//! patch that turns its conservative depth around for reverse-Z.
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

/// What a reflected binding holds (shared with `src/shaders.rs`).
#[path = "src/interface/descriptor.rs"]
mod descriptor;

/// SPIR-V reflection through rspirv.
#[path = "src/interface/reflect.rs"]
mod reflect;

/// The check that every identifier an `#if` reads is defined.
#[path = "src/interface/directives.rs"]
mod directives;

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
    for f in [
        "glsl",
        "build.rs",
        "src/method_table.rs",
        "src/interface/table.rs",
        "src/interface/generate.rs",
        "src/interface/reflect.rs",
        "src/interface/descriptor.rs",
        "src/interface/directives.rs",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
    write_interface(&out);
    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut gen = Generated::default();
    let mut failed = Vec::new();
    for (file, name, defs) in jobs(&glsl) {
        let path = glsl.join(&file);
        println!("cargo:rerun-if-changed={}", path.display());
        let source = std::fs::read_to_string(&path).expect("read shader");
        let words = directives::Unit::read(&glsl, &out, &file, &source)
            .and_then(|unit| unit.check(&defs))
            .and_then(|()| compile(&compiler, &glsl, &out, &file, &source, &defs, true))
            .and_then(|words| gen.add(&out, &file, &name, &defs, &words));
        if let Err(msg) = words {
            failed.push(msg);
        }
    }
    if !failed.is_empty() {
        // The same condition fails in every variant that reads it: once.
        let failed: std::collections::BTreeSet<&String> = failed.iter().collect();
        for f in &failed {
            for line in f.lines() {
                println!("cargo:warning={line}");
            }
            eprintln!("{f}");
        }
        std::process::exit(1);
    }
    std::fs::write(
        out.join("interface.md"),
        generate::markdown(&gen.variant_names),
    )
    .expect("write interface.md");
    std::fs::write(out.join("shaders.rs"), gen.finish()).expect("write shaders.rs");
    compile_example_shaders(&compiler, &root, &out);
}

/// Writes the generated interface: a GLSL header per pipeline, the Rust
/// block structs and the ray-cast library's header (glsl/cobble.glsl's;
/// the committed copy in glsl/ is checked equal to it by the interface
/// tests).
fn write_interface(out: &Path) {
    for p in table::PIPELINES {
        let header = out.join(format!("interface_{}.glsl", p.name));
        std::fs::write(header, generate::glsl_header(p)).expect("write interface header");
    }
    std::fs::write(out.join("interface.rs"), generate::rust_structs()).expect("write interface.rs");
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
}

/// Every compilation: each stage under `glsl/` once, `material.frag` once
/// per variant (see [`material_variants`]).
fn jobs(glsl: &Path) -> Vec<Job> {
    let mut stages: Vec<String> = std::fs::read_dir(glsl)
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
    jobs
}

/// The text of `shaders.rs` as modules are compiled: the embedded SPIR-V,
/// every module's reflection and the material variants.
struct Generated {
    code: String,
    modules: String,
    variants: String,
    variant_names: Vec<String>,
}

impl Default for Generated {
    fn default() -> Self {
        Generated {
            code: "// Generated by build.rs: embedded SPIR-V and reflected set-0 bindings.\n".into(),
            modules: "/// Every compiled module, reflected.\npub static MODULES: &[Module] = &[\n".into(),
            variants: "/// Every material fragment variant.\npub static MATERIAL_VARIANTS: &[Variant] = &[\n"
                .into(),
            variant_names: Vec::new(),
        }
    }
}

impl Generated {
    /// Writes `OUT_DIR/<name>.spv` and adds the module compiled from
    /// `file` with `defs`, reflected.
    fn add(
        &mut self,
        out: &Path,
        file: &str,
        name: &str,
        defs: &[(String, String)],
        words: &[u32],
    ) -> Result<(), String> {
        let module = reflect::load(words).map_err(|e| format!("glsl/{file} as {name}: {e}"))?;
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        std::fs::write(out.join(format!("{name}.spv")), bytes).expect("write spv");
        let upper = name.to_uppercase();
        writeln!(
            self.code,
            "/// SPIR-V of `glsl/{file}` compiled as `{name}`.\n\
             pub static {upper}: &[u8] = include_bytes!(concat!(env!(\"OUT_DIR\"), \"/{name}.spv\"));"
        )
        .unwrap();
        let (blocks, strides) = reflect::blocks(&module);
        let blocks: Vec<String> = blocks
            .iter()
            .map(|(b, offsets)| format!("({b}, &{offsets:?})"))
            .collect();
        writeln!(
            self.modules,
            "    Module {{ file: {file:?}, name: {name:?}, spirv: {upper}, bindings: {upper}_BINDINGS, blocks: &[{}], strides: &{strides:?}, specs: &{:?} }},",
            blocks.join(", "),
            reflect::spec_ids(&module)
        )
        .unwrap();
        if file == "material.frag" {
            let patch = reflect::reverse_depth_patch(words, &module)
                .map_err(|e| format!("glsl/{file} as {name}: {e}"))?;
            self.variant(name, defs, &patch);
        }
        let list: Vec<String> = reflect::bindings(&module)
            .iter()
            .map(|(b, k)| format!("({b}, Descriptor::{k:?})"))
            .collect();
        writeln!(
            self.code,
            "/// Set-0 bindings of `{name}`: (binding, what it holds).\n\
             pub static {upper}_BINDINGS: &[(u32, Descriptor)] = &[{}];",
            list.join(", ")
        )
        .unwrap();
        Ok(())
    }

    /// Adds a material variant with its defines and reverse-Z patch.
    fn variant(&mut self, name: &str, defs: &[(String, String)], patch: &[(u32, u32)]) {
        self.variant_names.push(name.to_string());
        let get = |k: &str| {
            defs.iter()
                .find(|(n, _)| n == k)
                .map(|(_, v)| v.clone())
                .unwrap_or_default()
        };
        let upper = name.to_uppercase();
        writeln!(
            self.variants,
            "    Variant {{ method: {}, pixel_depth: {}, aov: {}, caster: {}, spirv: {upper}, bindings: {upper}_BINDINGS, reverse_z: &{patch:?} }},",
            get("METHOD"),
            get("PIXEL_DEPTH") == "1",
            get("AOV") == "1",
            get("SHADOW_CASTER") == "1"
        )
        .unwrap();
    }

    /// The whole of `shaders.rs`.
    fn finish(mut self) -> String {
        self.variants.push_str("];\n");
        self.modules.push_str("];\n");
        self.code.push_str(&self.variants);
        self.code.push_str(&self.modules);
        self.code
    }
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
