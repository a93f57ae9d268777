//! The module layers of `cobble-vk` (listed in `src/lib.rs`): every
//! `crate::module` reference in the code of `src/*.rs` (comments aside)
//! names a module of a lower layer, so the modules import one way and
//! form no cycle. A new module must be given a layer here.

use std::collections::BTreeSet;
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

/// The code of `text` without comments (`//` to the end of the line,
/// doc comments included), string literals or character literals.
fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            '"' => {
                let mut escaped = false;
                for c in chars.by_ref() {
                    match c {
                        '\\' if !escaped => escaped = true,
                        '"' if !escaped => break,
                        _ => escaped = false,
                    }
                }
                out.push_str("\"\"");
            }
            // A one-character literal such as '"' (lifetimes pass through).
            '\'' if chars.clone().nth(1) == Some('\'') => {
                chars.nth(1);
                out.push_str("' '");
            }
            c => out.push(c),
        }
    }
    out
}

/// Every path segment that follows `crate::` in `code`, reading grouped
/// imports (`crate::{a::X, b}`) as references to each group member.
fn crate_refs(code: &str) -> Vec<String> {
    let mut refs = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        let after = rest.trim_start();
        if let Some(group) = after.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let path = item.trim().split("::").next().unwrap_or("");
                let name = path.split_whitespace().next().unwrap_or("");
                if !name.is_empty() {
                    refs.push(name.to_string());
                }
            }
        } else {
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            refs.push(name);
        }
    }
    refs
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
        for r in crate_refs(&code(&text)) {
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
    assert_eq!(crate_refs(&code(text)), ["a", "b", "g"]);
}
