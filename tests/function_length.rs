//! No function of the shipped code is over 100 lines (`build.rs`, `src/`,
//! `crates/*/src/`; tests and tools excepted): long functions are split
//! into named steps. Read from the sources, which `cargo fmt` keeps in one
//! shape: a function's body ends at the first later line that is its
//! `fn` line's indentation followed by `}`.

use std::path::{Path, PathBuf};

/// Most lines a function may span, signature to closing brace.
const MAX_LINES: usize = 100;

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Whether `line` starts a function item: optional `pub(…)`, `const`,
/// `async`, `unsafe`, `extern "…"`, then `fn name`.
fn is_fn(line: &str) -> bool {
    let mut rest = line.trim_start();
    for prefix in [
        "pub(crate) ",
        "pub(super) ",
        "pub ",
        "const ",
        "async ",
        "unsafe ",
    ] {
        rest = rest.strip_prefix(prefix).unwrap_or(rest);
    }
    if let Some(r) = rest.strip_prefix("extern \"") {
        rest = r.split_once("\" ").map_or("", |(_, r)| r);
    }
    rest.strip_prefix("fn ")
        .is_some_and(|r| r.starts_with(|c: char| c.is_alphabetic() || c == '_'))
}

/// (first line, length) of every function of `text` over `max` lines.
fn long_functions(text: &str, max: usize) -> Vec<(usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if !is_fn(line) {
            continue;
        }
        let indent = &line[..line.len() - line.trim_start().len()];
        // The signature ends at a line ending in `{` (a body) or `;` (none).
        let Some(open) = (i..lines.len()).find(|&j| {
            let l = lines[j].trim_end();
            l.ends_with('{') || l.ends_with(';') || l.ends_with("{}")
        }) else {
            continue;
        };
        let l = lines[open].trim_end();
        if !l.ends_with('{') {
            continue;
        }
        let close = format!("{indent}}}");
        if let Some(end) = (open + 1..lines.len()).find(|&k| lines[k] == close) {
            if end - i + 1 > max {
                out.push((i + 1, end - i + 1));
            }
        }
    }
    out
}

#[test]
fn no_function_is_over_100_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("build.rs")];
    rust_files(&root.join("src"), &mut files);
    for c in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        rust_files(&c.path().join("src"), &mut files);
    }
    assert!(
        files.len() > 100,
        "not the real tree: {} files",
        files.len()
    );
    let mut long = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (line, n) in long_functions(&text, MAX_LINES) {
            let rel = f.strip_prefix(root).unwrap_or(f).display().to_string();
            long.push(format!("{rel}:{line}: {n} lines"));
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// The reader finds functions of every form and measures them to their
/// own closing brace, not an inner one.
#[test]
fn the_reader_measures_functions() {
    let body = |n: usize, indent: &str| {
        (0..n)
            .map(|k| format!("{indent}    let x{k} = {{ {k} }};\n"))
            .collect::<String>()
    };
    let text = format!(
        "fn short() {{\n{}}}\n\npub(crate) unsafe extern \"C\" fn long(\n    a: u32,\n) -> u32 {{\n    if a {{\n{}    }}\n}}\n\
         impl X {{\n    pub const fn method(&self) {{\n{}    }}\n    fn decl();\n}}\n",
        body(3, ""),
        body(120, "    "),
        body(99, "    ")
    );
    let found = long_functions(&text, 100);
    assert_eq!(found.len(), 2, "{found:?}");
    assert_eq!(
        found[0].1,
        3 + 120 + 3,
        "signature, if, body, closing braces"
    );
    assert_eq!(found[1].1, 101);
    assert!(long_functions(&text, 200).is_empty());
}
