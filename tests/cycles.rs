//! No crate of the workspace has an import cycle between its modules:
//! for every crate's `src/` (libraries, the CLI's binary), the modules its
//! files name through `crate::…`, and through `super::…` inside a
//! directory module, form a graph without a cycle. The crates with a
//! declared order check more (`tests/layers.rs`, and the layers tests of
//! `cobble-vk` and `cobble-scene`); this covers every crate, those with
//! two or three modules too.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::reader::{code, refs};

/// The modules of the crate whose `src/` is `src`, by path (`cmd/view`,
/// `gltf/nodes`), each with its code (comments, literals and the unit
/// tests from its first `#[cfg(test)]` aside).
fn modules(src: &Path, under: &str, out: &mut BTreeMap<String, String>) {
    for e in std::fs::read_dir(src.join(under))
        .into_iter()
        .flatten()
        .flatten()
    {
        let p = e.path();
        let stem = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let join = |s: &str| {
            if under.is_empty() {
                s.to_string()
            } else {
                format!("{under}/{s}")
            }
        };
        if p.is_dir() {
            modules(src, &join(&stem), out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let name = match stem.as_str() {
                "lib" | "main" if under.is_empty() => continue,
                "mod" => under.to_string(),
                _ => join(&stem),
            };
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            let text = text.split("#[cfg(test)]\n").next().unwrap_or_default();
            out.insert(name, code(text));
        }
    }
}

/// The module a path names: its longest prefix that is a module.
fn module_of(path: &str, modules: &BTreeMap<String, String>) -> Option<String> {
    let parts: Vec<&str> = path.split("::").collect();
    (1..=parts.len())
        .rev()
        .map(|k| parts[..k].join("/"))
        .find(|m| modules.contains_key(m))
}

/// Every path after `prefix` in `code`, whole (`a::b::C`, grouped
/// imports read per member).
fn paths(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, _) in code.match_indices(prefix) {
        let before = code[..i].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[i + prefix.len()..];
        let path: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        let path = path.trim_end_matches(':').to_string();
        if rest[path.len()..].trim_start_matches(':').starts_with('{') {
            // `prefix path::{a, b::C}`: each member under the path.
            for member in refs(
                &format!(
                    "{prefix}{{{}",
                    &rest[path.len()..].trim_start_matches(':')[1..]
                ),
                prefix,
            ) {
                out.push(if path.is_empty() {
                    member
                } else {
                    format!("{path}::{member}")
                });
            }
        } else {
            out.push(path);
        }
    }
    out
}

/// The import graph of one crate's modules.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut mods = BTreeMap::new();
    modules(src, "", &mut mods);
    let mut g = BTreeMap::new();
    for (m, code) in &mods {
        let mut to = BTreeSet::new();
        for p in paths(code, "crate::") {
            to.extend(module_of(&p, &mods));
        }
        if let Some((parent, _)) = m.rsplit_once('/') {
            for p in paths(code, "super::") {
                // An item of the parent module itself, or a sibling.
                to.insert(
                    module_of(&format!("{}::{p}", parent.replace('/', "::")), &mods)
                        .unwrap_or(parent.to_string()),
                );
            }
        }
        to.remove(m);
        g.insert(m.clone(), to);
    }
    g
}

/// A cycle of `g`, if it has one (a path back to its first module).
fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    // 0 unvisited, 1 on the current path, 2 done.
    fn visit(
        v: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        path.push(v.to_string());
        for w in g.get(v).into_iter().flatten() {
            match state.get(w).copied().unwrap_or(0) {
                1 => {
                    let at = path.iter().position(|p| p == w).unwrap_or(0);
                    let mut c = path[at..].to_vec();
                    c.push(w.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(w, g, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in g.keys() {
        if state.get(v).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_crate_has_an_import_cycle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut srcs = vec![root.join("src")];
    for c in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        srcs.push(c.path().join("src"));
    }
    assert!(srcs.len() >= 8, "not the real tree");
    let mut faults = Vec::new();
    let mut edges = 0;
    for src in &srcs {
        let g = graph(src);
        edges += g.values().map(|t| t.len()).sum::<usize>();
        if let Some(c) = cycle(&g) {
            faults.push(format!("{}: {}", src.display(), c.join(" → ")));
        }
    }
    assert!(
        edges > 100,
        "too few imports read ({edges}): the reader is broken"
    );
    assert!(faults.is_empty(), "import cycles:\n{}", faults.join("\n"));
}

/// The checker sees a cycle through `crate::` and one through `super::`,
/// follows grouped imports to the deepest module, and none in a chain.
#[test]
fn the_checker_finds_cycles() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cycles");
    let _ = std::fs::remove_dir_all(&dir);
    let write = |f: &str, t: &str| {
        let p = dir.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, t).unwrap();
    };
    write("src/lib.rs", "mod a; mod b; mod c;");
    write("src/a.rs", "use crate::{b::X, c};");
    write("src/b.rs", "// crate::a\nuse crate::c::Y;");
    write("src/c/mod.rs", "mod d;");
    write("src/c/d.rs", "fn f() { super::super::x(); }");
    let g = graph(&dir.join("src"));
    assert_eq!(g["a"], BTreeSet::from(["b".to_string(), "c".to_string()]));
    assert!(cycle(&g).is_none(), "{g:?}");
    write("src/c/d.rs", "use crate::a::Z;");
    write(
        "src/c/mod.rs",
        "use self::d::W; fn f() { crate::c::d::g() }",
    );
    write("src/b.rs", "use super::c::d;");
    let g = graph(&dir.join("src"));
    let c = cycle(&g).expect("a → c/d → a");
    assert!(
        c.contains(&"a".to_string()) && c.contains(&"c/d".to_string()),
        "{c:?}"
    );
}
