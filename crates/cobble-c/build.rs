//! Generates the C header of the API (`cobble.h`) from `src/lib.rs` with
//! cbindgen into `OUT_DIR`; `tests/c_example.rs` checks that the
//! committed `include/cobble.h` is the same (`COBBLE_UPDATE_HEADER=1`
//! rewrites it).

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR");
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-changed=src/lib.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml"))
        .unwrap_or_else(|e| panic!("cbindgen.toml: {e}"));
    cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen: {e}"))
        .write_to_file(out.join("cobble.h"));
}
