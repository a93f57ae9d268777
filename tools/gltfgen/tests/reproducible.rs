//! The committed `data/gltf/` files are what the generator writes: a fresh
//! run into a temporary directory gives the same bytes, so they never drift.

use std::path::Path;

#[test]
fn a_fresh_run_matches_the_committed_files() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltfgen");
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_gltfgen"))
        .arg(&out)
        .status()
        .expect("gltfgen runs");
    assert!(status.success());
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/gltf");
    let mut names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 9, "{names:?}");
    for name in names {
        let fresh = std::fs::read(out.join(&name)).unwrap();
        let kept = std::fs::read(committed.join(&name))
            .unwrap_or_else(|e| panic!("data/gltf/{}: {e}", name.to_string_lossy()));
        assert!(
            fresh == kept,
            "data/gltf/{} differs from a fresh run: run `cargo run -p gltfgen` and commit",
            name.to_string_lossy()
        );
    }
}
