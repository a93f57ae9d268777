//! The library an engine embeds stays lean: `cobble`'s normal dependency
//! tree holds none of the command line's or the viewer's crates (clap,
//! indicatif, winit, egui and its integrations), only what rendering
//! needs. Asked of cargo itself, so a new dependency anywhere below
//! `cobble` is caught.

use std::process::Command;

#[test]
fn the_library_pulls_in_no_cli_or_window_crates() {
    let out = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "-p",
            "cobble",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--format",
            "{p}",
            "--offline",
        ])
        .output()
        .expect("run cargo tree");
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let crates: Vec<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(crates.contains(&"ash"), "not a real tree:\n{tree}");
    for banned in [
        "clap",
        "indicatif",
        "winit",
        "egui",
        "egui-winit",
        "egui-ash-renderer",
        "anyhow",
    ] {
        assert!(
            !crates.contains(&banned),
            "`cobble` depends on `{banned}`:\n{tree}"
        );
    }
}
