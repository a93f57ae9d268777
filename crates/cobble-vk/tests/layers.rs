//! The module layers of `cobble-vk` (listed in `src/lib.rs`): every
//! `crate::module` reference in the code of `src/*.rs` (comments aside)
//! names a module of a lower layer, so the modules import one way and
//! form no cycle. A new module must be given a layer here.

use std::collections::BTreeSet;

use crate::reader::{code, refs};
use std::path::Path;

/// Bottom first. A module may refer to modules of lower layers only, not
/// to its own layer's others nor to higher ones.
const LAYERS: &[&[&str]] = &[
    &["types"],
    &["access"],
    &["error"],
    &["conv"],
    &["validation"],
    &["instance"],
    &["surface"],
    &["device"],
    &["resource", "sync", "pipeline", "query", "cache"],
    &["command"],
    &["transfer"],
    &["swapchain"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn modules(src: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(src)
        .expect("src")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).expect("read"))
        })
        .filter(|(name, _)| name != "lib")
        .collect();
    v.sort();
    v
}

#[test]
fn modules_import_only_lower_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut problems = Vec::new();
    let found: BTreeSet<String> = modules(&src).into_iter().map(|(n, _)| n).collect();
    for (name, text) in modules(&src) {
        let Some(own) = layer_of(&name) else {
            problems.push(format!("src/{name}.rs is in no layer of tests/layers.rs"));
            continue;
        };
        for r in refs(&code(&text), "crate::") {
            match layer_of(&r) {
                Some(l) if l < own => {}
                Some(_) => problems.push(format!(
                    "src/{name}.rs (layer {own}) refers to crate::{r} (layer {}), not below it",
                    layer_of(&r).unwrap_or(0)
                )),
                // The root's re-exports would hide which module is meant.
                None => problems.push(format!(
                    "src/{name}.rs refers to crate::{r}: name the defining module"
                )),
            }
        }
    }
    for layer in LAYERS {
        for m in *layer {
            if !found.contains(*m) {
                problems.push(format!("layer module `{m}` has no src/{m}.rs"));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_reader_sees_through_comments_strings_and_groups() {
    let text = "use crate::{a::X, b as c};\n// crate::c\nlet s = \"crate::d\";\n/// [`crate::e`]\nlet q = '\"';\nfn f() { crate::g::h() }";
    assert_eq!(refs(&code(text), "crate::"), ["a", "b", "g"]);
}
