//! Nothing to call: this crate exists for its build script, which adds the
//! static libraries that a distribution's `libshaderc_combined.a` needs but
//! does not contain (glslang and SPIRV-Tools, on Debian 12) to the link of
//! whatever depends on it — cobble's own build script, which compiles the
//! GLSL with the `shaderc` crate.
//!
//! Invariant: it adds libraries only when `SHADERC_LIB_DIR` names a
//! directory whose `libshaderc_combined.a` does not define glslang itself;
//! otherwise (a truly combined library, or shaderc built from source) it
//! adds nothing. See `docs/architecture.md`, "Build".
