//! Decides whether the system shaderc that `shaderc-sys` links needs glslang
//! and SPIRV-Tools beside it, and if so links them whole (they are static
//! archives that must resolve symbols of a library the linker sees later).

use std::path::PathBuf;

/// The static libraries Debian's `libshaderc_combined.a` leaves undefined,
/// from the glslang-dev and spirv-tools packages.
const COMPANIONS: &[&str] = &[
    "glslang",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "OGLCompiler",
    "SPIRV",
    "HLSL",
    "glslang-default-resource-limits",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

/// A symbol only glslang itself defines.
const GLSLANG_SYMBOL: &[u8] = b"_ZN7glslang17InitializeProcessEv";

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let Some(dir) = std::env::var_os("SHADERC_LIB_DIR").map(PathBuf::from) else {
        return;
    };
    let combined = dir.join("libshaderc_combined.a");
    println!("cargo:rerun-if-changed={}", combined.display());
    let Ok(bytes) = std::fs::read(&combined) else {
        // shaderc-sys finds nothing there either and builds from source.
        return;
    };
    if defines(&bytes, GLSLANG_SYMBOL) {
        return;
    }
    let missing: Vec<&str> = COMPANIONS
        .iter()
        .copied()
        .filter(|name| !dir.join(format!("lib{name}.a")).is_file())
        .collect();
    if !missing.is_empty() {
        panic!(
            "{} needs glslang and SPIRV-Tools beside it, but {} lacks lib{}.a: install the \
             glslang-dev and spirv-tools packages (tools/setup-debian.sh does), or set \
             SHADERC_LIB_DIR to a directory that does not exist to build shaderc from source",
            combined.display(),
            dir.display(),
            missing.join(".a, lib")
        );
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    for name in COMPANIONS {
        println!("cargo:rustc-link-lib=static:+whole-archive,-bundle={name}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}

/// Whether the archive's symbol index (its first member, `/`) lists `symbol`
/// as defined. An archive without an index is read as defining nothing.
fn defines(archive: &[u8], symbol: &[u8]) -> bool {
    const MAGIC: &[u8] = b"!<arch>\n";
    let Some(rest) = archive.strip_prefix(MAGIC) else {
        return false;
    };
    if rest.len() < 60 || &rest[..2] != b"/ " {
        return false;
    }
    let size: usize = std::str::from_utf8(&rest[48..58])
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(0);
    let index = &rest[60..(60 + size).min(rest.len())];
    index.split(|&b| b == 0).any(|name| name == symbol)
}
