//! The module layers of `cobble-scene` (docs/architecture.md, "Layers
//! inside the crates"): every `crate::module` reference in the code of
//! `src/` (comments and literals aside), and every `super::module` one in
//! `src/gltf/` and `src/load/`, names a module listed before the referring
//! one, so the
//! modules import one way and form no cycle. A new module must be placed
//! in [`ORDER`].

use std::path::Path;

use crate::reader::{code, refs};

/// Bottom first, by layer: a module may refer only to modules listed
/// before it. An importer's parts are `gltf/<part>` and `load/<part>`;
/// `gltf` (`src/gltf/mod.rs`) and `load` (`src/load.rs`) are their fronts.
const ORDER: &[(&str, &[&str])] = &[
    (
        "foundations",
        &[
            "limits", "error", "file", "locate", "vector", "def", "bc", "anim",
        ],
    ),
    ("codecs", &["texfile", "images", "aov", "dynamic"]),
    (
        "model",
        &[
            "mesh",
            "skin",
            "material",
            "scene",
            "validate",
            "photometric",
            "tracks",
        ],
    ),
    (
        "importers",
        &[
            "obj",
            "gltf/container",
            "gltf/accessors",
            "gltf/uvmap",
            "gltf/materials",
            "gltf/meshes",
            "gltf/animation",
            "gltf/nodes",
            "gltf/lights",
            "gltf/cameras",
            "gltf",
            "load/ctx",
            "load/material",
            "load/objects",
            "load",
        ],
    ),
];

/// Every source file of `src/` but `lib.rs`: (module, its text), with
/// `gltf/mod.rs` as `gltf` and `gltf/x.rs` (or `load/x.rs`) as `gltf/x`.
fn modules(src: &Path) -> Vec<(String, String)> {
    let mut v = Vec::new();
    for dir in ["", "gltf", "load"] {
        for e in std::fs::read_dir(src.join(dir)).expect("src").flatten() {
            let p = e.path();
            if p.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            let name = match (dir, stem.as_str()) {
                ("", "lib") => continue,
                ("", _) => stem,
                (_, "mod") => dir.to_string(),
                (_, _) => format!("{dir}/{stem}"),
            };
            v.push((name, std::fs::read_to_string(&p).expect("read")));
        }
    }
    v.sort();
    v
}

/// The modules `text` (of module `module`) refers to: `crate::x`, and in a
/// part `p/y`, `super::x` as `p/x` (or `p` itself when `x` is an item of
/// the front, which is no layer below); the module's unit
/// tests (from its first `#[cfg(test)]`, at the end by convention) aside.
fn used_by(module: &str, text: &str) -> Vec<String> {
    let text = text.split("#[cfg(test)]\n").next().unwrap_or(text);
    let code = code(text);
    let mut used = refs(&code, "crate::");
    if module.starts_with("gltf/") {
        used.extend(
            refs(&code, "super::")
                .into_iter()
                .map(|m| format!("gltf/{m}")),
        );
    }
    // `crate::gltf::x` names the importer's front (its re-exports).
    used.retain(|m| m != module);
    used
}

/// What `src/lib.rs` re-exports at the root: (name, the module it comes
/// from), so `crate::Scene` counts as a use of `scene`.
fn reexports(lib: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for item in code(lib).split(';') {
        let Some(path) = item.trim().strip_prefix("pub use ") else {
            continue;
        };
        let path = path.trim_start_matches("self::");
        let module = path.split("::").next().unwrap_or("").trim().to_string();
        let names = match path.split_once('{') {
            Some((_, group)) => group.trim_end_matches('}').to_string(),
            None => path.rsplit("::").next().unwrap_or("").to_string(),
        };
        for n in names.split(',') {
            let n = n.split(" as ").last().unwrap_or("").trim();
            if !n.is_empty() {
                out.push((n.to_string(), module.clone()));
            }
        }
    }
    out
}

#[test]
fn modules_import_only_earlier_ones() {
    let order: Vec<&str> = ORDER.iter().flat_map(|(_, m)| m.iter().copied()).collect();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = modules(&src);
    let roots = reexports(&std::fs::read_to_string(src.join("lib.rs")).expect("lib.rs"));
    assert!(
        roots.iter().any(|(n, m)| n == "Scene" && m == "scene"),
        "{roots:?}"
    );
    let mut faults = Vec::new();
    for (module, _) in &files {
        if !order.contains(&module.as_str()) {
            faults.push(format!("src/{module}: in no layer of ORDER"));
        }
    }
    for (rank, module) in order.iter().enumerate() {
        let Some((_, text)) = files.iter().find(|(m, _)| m == module) else {
            faults.push(format!("{module}: listed in ORDER but has no file"));
            continue;
        };
        for used in used_by(module, text) {
            // A root re-export (`crate::Scene`) is a use of its module.
            let target = match roots.iter().find(|(n, _)| *n == used) {
                Some((_, m)) => m.clone(),
                None => used.clone(),
            };
            match order.iter().position(|m| *m == target) {
                Some(r) if r < rank || target == *module => {}
                Some(_) => faults.push(format!("`{module}` uses `{used}`, which is not before it")),
                None => faults.push(format!("`{module}` uses `crate::{used}`: no module")),
            }
        }
    }
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

/// The reader follows `super::` inside the glTF importer, grouped imports,
/// and skips comments, literals and unit tests.
#[test]
fn the_reader_follows_super_inside_gltf() {
    let text = "use super::{container::Doc, accessors};\nuse crate::mesh::Mesh;\n\
                // crate::load\nlet s = \"super::nodes\";\n#[cfg(test)]\nmod tests { use crate::load; }\n";
    let mut used = used_by("gltf/meshes", text);
    used.sort();
    assert_eq!(used, ["gltf/accessors", "gltf/container", "mesh"]);
    assert_eq!(
        used_by("scene", "fn f() { crate::validate::scene(); }"),
        ["validate"]
    );
}
