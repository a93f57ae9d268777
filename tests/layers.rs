//! The modules of `cobble` layer one way (docs/architecture.md, "Layers
//! inside the crates"): each module of `src/` may use only modules listed
//! before it in [`ORDER`] (its own layer's earlier ones and every lower
//! layer), so there is no cycle and nothing below the offscreen layer
//! knows it. Code (not comments) inside `src/` names other modules as
//! `crate::module`, never through the root's re-exports.

use std::path::Path;

/// The modules of `src/`, bottom to top, by layer.
const ORDER: &[(&str, &[&str])] = &[
    (
        "interface",
        &[
            "error",
            "shaders",
            "interface",
            "options",
            "gpu",
            "camera",
            "lights",
        ],
    ),
    (
        "GPU passes and resources",
        &[
            "compressed",
            "texture",
            "dynamic",
            "skinning",
            "shadows",
            "chunks",
            "coverage",
            "pipelines",
            "cache",
        ],
    ),
    (
        "frame",
        &["batch", "plan", "meshes", "prepared", "edit", "renderer"],
    ),
    ("offscreen", &["offscreen"]),
];

/// Every module's source files: `src/<m>.rs` or `src/<m>/*.rs`.
fn sources(module: &str) -> Vec<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let file = src.join(format!("{module}.rs"));
    if file.exists() {
        return vec![(
            format!("src/{module}.rs"),
            std::fs::read_to_string(file).unwrap(),
        )];
    }
    let dir = src.join(module);
    let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("src/{module}: {e}"))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .map(|p| {
            (
                format!("src/{module}/{}", p.file_name().unwrap().to_string_lossy()),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// The `crate::X` names used by the code (comments skipped) of `text`,
/// with their line numbers; `use crate::{a, b}` lists count too.
fn crate_refs(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            if let Some(list) = rest.strip_prefix('{') {
                let end = list.find('}').unwrap_or(list.len());
                for item in list[..end].split(',') {
                    let name: String = item
                        .trim()
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    if !name.is_empty() {
                        out.push((n + 1, name));
                    }
                }
                continue;
            }
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            out.push((n + 1, name));
        }
    }
    out
}

#[test]
fn modules_import_only_downward() {
    let order: Vec<&str> = ORDER.iter().flat_map(|(_, m)| m.iter().copied()).collect();
    let lib =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    // Every module the crate declares is placed in a layer.
    for line in lib.lines() {
        let l = line.trim();
        if let Some(m) = l
            .strip_prefix("pub mod ")
            .or_else(|| l.strip_prefix("mod "))
            .and_then(|m| m.strip_suffix(';'))
        {
            assert!(
                order.contains(&m),
                "src/lib.rs: module `{m}` is in no layer of ORDER"
            );
        }
    }
    let mut violations = Vec::new();
    for (rank, module) in order.iter().enumerate() {
        for (file, text) in sources(module) {
            for (line, used) in crate_refs(&text) {
                if used == *module {
                    continue;
                }
                match order.iter().position(|m| *m == used) {
                    Some(r) if r < rank => {}
                    Some(_) => violations.push(format!(
                        "{file}:{line}: `{module}` uses `crate::{used}`, which is not below it"
                    )),
                    None => violations.push(format!(
                        "{file}:{line}: `crate::{used}` is not a module (use the module's path, \
                         not the root's re-export)"
                    )),
                }
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

/// The checker sees the references it must: a `use` list, a path in an
/// expression, and skips comments.
#[test]
fn the_checker_finds_references() {
    let text =
        "use crate::{error::Result, plan};\nlet x = crate::shadows::plan(); // crate::offscreen\n";
    let refs: Vec<String> = crate_refs(text).into_iter().map(|(_, n)| n).collect();
    assert_eq!(refs, ["error", "plan", "shadows"]);
}
