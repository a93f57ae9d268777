// A check of the preprocessor conditions of a shader, for `build.rs` only:
// every identifier an `#if` or `#elif` reads must be defined somewhere in
// the translation unit (a `#define` in the file or a file it includes, a
// define of the compiled variant, or one of glslang's own), and so must
// every identifier those macros expand to. An undefined identifier in
// `#if` silently reads as 0 and glslang does not warn, so a misspelt or
// missing mode name would quietly pick another branch.
//
// The check is conservative in one direction only: a macro counts as
// defined when any `#define` of it exists, whichever branch holds it.
// Operands of `defined` are exempt (that is what `defined` is for), and so
// are `#ifdef`/`#ifndef`.

use std::collections::HashMap;
use std::path::Path;

/// Where a condition was read: (file as `glsl/…`, line number, the
/// directive and its condition).
type Site = (String, usize, &'static str, String);

/// One translation unit's macros and conditions.
#[derive(Default)]
pub struct Unit {
    /// Macro name → every body it is defined with.
    defines: HashMap<String, Vec<String>>,
    /// Every `#if` / `#elif`, where it stands.
    conditions: Vec<Site>,
}

/// The identifiers of a preprocessor expression, in order.
fn identifiers(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push(&text[start..i]);
        } else if c.is_ascii_digit() {
            // A number with its suffix (`0x1F`, `1u`) is not an identifier.
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out
}

/// The identifiers of a condition that must be defined: all but the
/// operands of `defined`, and those names wherever they stand in the
/// same condition (`defined(AOV) && AOV` reads `AOV` only when it is
/// defined).
fn read_names(condition: &str) -> Vec<&str> {
    let ids = identifiers(condition);
    let guarded: Vec<&str> = ids
        .windows(2)
        .filter(|w| w[0] == "defined")
        .map(|w| w[1])
        .collect();
    ids.into_iter()
        .filter(|id| *id != "defined" && !guarded.contains(id))
        .collect()
}

/// Names glslang defines itself.
fn builtin(name: &str) -> bool {
    name.starts_with("GL_") || name.starts_with("__") || name == "VULKAN"
}

/// The text of a line without its `//` comment.
fn code(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}

impl Unit {
    /// Reads `file` (its text `source`) and every file it includes:
    /// `interface_*` from `generated`, the rest from `glsl`.
    pub fn read(glsl: &Path, generated: &Path, file: &str, source: &str) -> Result<Unit, String> {
        let mut unit = Unit::default();
        let mut seen = Vec::new();
        unit.add(glsl, generated, file, source, &mut seen)?;
        Ok(unit)
    }

    fn add(
        &mut self,
        glsl: &Path,
        generated: &Path,
        file: &str,
        source: &str,
        seen: &mut Vec<String>,
    ) -> Result<(), String> {
        if seen.iter().any(|s| s == file) {
            return Ok(());
        }
        seen.push(file.to_string());
        for (n, line) in source.lines().enumerate() {
            let t = code(line).trim_start();
            let Some(d) = t.strip_prefix('#') else {
                continue;
            };
            let d = d.trim_start();
            let (word, rest) = d.split_at(
                d.find(|c: char| !c.is_ascii_alphabetic())
                    .unwrap_or(d.len()),
            );
            match word {
                "define" => {
                    let rest = rest.trim_start();
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    let body = rest[name.len()..].to_string();
                    self.defines.entry(name).or_default().push(body);
                }
                "if" | "elif" => self.conditions.push((
                    format!("glsl/{file}"),
                    n + 1,
                    if word == "if" { "#if" } else { "#elif" },
                    rest.trim().to_string(),
                )),
                "include" => {
                    let name = rest
                        .trim()
                        .trim_matches(|c| c == '"' || c == '<' || c == '>');
                    let dir = if name.starts_with("interface_") {
                        generated
                    } else {
                        glsl
                    };
                    let text = std::fs::read_to_string(dir.join(name)).map_err(|e| {
                        format!("glsl/{file}:{}: cannot include {name}: {e}", n + 1)
                    })?;
                    self.add(glsl, generated, name, &text, seen)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Every condition's identifiers, and what the macros among them
    /// expand to, are defined (by the unit or by `defs`, the variant's
    /// own defines); otherwise an error per undefined name, with the
    /// condition that reads it and the chain of macros that lead there.
    pub fn check(&self, defs: &[(String, String)]) -> Result<(), String> {
        let mut bodies = self.defines.clone();
        for (k, v) in defs {
            bodies.entry(k.clone()).or_default().push(v.clone());
        }
        let mut errors = Vec::new();
        for (file, line, directive, cond) in &self.conditions {
            for name in read_names(cond) {
                let mut chain = vec![name.to_string()];
                if let Err(missing) = expand(&bodies, &mut chain) {
                    errors.push(format!(
                        "{file}:{line}: `{directive} {cond}` reads `{missing}`, which is defined nowhere \
                         (via {}); an undefined identifier reads as 0",
                        chain.join(" → ")
                    ));
                }
            }
        }
        errors.sort();
        errors.dedup();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors.join("\n"))
        }
    }
}

/// Follows the macro at the end of `chain` through every body it may
/// have; `Err(name)` for the first name reached that is not defined.
/// `chain` holds the path to it on error.
fn expand(bodies: &HashMap<String, Vec<String>>, chain: &mut Vec<String>) -> Result<(), String> {
    let name = chain.last().cloned().unwrap_or_default();
    if builtin(&name) {
        return Ok(());
    }
    let Some(list) = bodies.get(&name) else {
        return Err(name);
    };
    for body in list {
        // A function-like macro's parameters are its own; skip them.
        let (params, text) = match body.strip_prefix('(') {
            Some(rest) => {
                let end = rest.find(')').unwrap_or(rest.len());
                (
                    identifiers(&rest[..end]),
                    &rest[(end + 1).min(rest.len())..],
                )
            }
            None => (Vec::new(), body.as_str()),
        };
        for id in read_names(code(text)) {
            if params.contains(&id) || chain.iter().any(|c| c == id) {
                continue;
            }
            chain.push(id.to_string());
            expand(bodies, chain)?;
            chain.pop();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit from one source text (no includes).
    fn unit(source: &str) -> Unit {
        Unit::read(
            Path::new("/nonexistent"),
            Path::new("/nonexistent"),
            "t.glsl",
            source,
        )
        .expect("read")
    }

    /// A mode compared with a name nobody defines fails, naming the line,
    /// the name and the macro chain; defining it (in the file or as a
    /// variant define) passes.
    #[test]
    fn an_undefined_name_behind_a_macro_fails() {
        let src = "#define MODE_A 0\n#ifndef MODE\n#define MODE MODE_A\n#endif\n#if MODE == MODE_A\n#endif\n";
        assert!(unit(src).check(&[]).is_ok());
        let defs = [("MODE".to_string(), "MODE_B".to_string())];
        let e = unit(src).check(&defs).unwrap_err();
        assert!(
            e.contains("glsl/t.glsl:5:") && e.contains("`MODE_B`"),
            "{e}"
        );
        assert!(e.contains("MODE → MODE_B"), "{e}");
        let fixed = format!("#define MODE_B 1\n{src}");
        assert!(unit(&fixed).check(&defs).is_ok());
        let e = unit("#if FEATURE\n#elif OTHER > 1\n#endif\n")
            .check(&[])
            .unwrap_err();
        assert!(
            e.contains(":1: `#if FEATURE`") && e.contains(":2: `#elif OTHER > 1`"),
            "{e}"
        );
    }

    /// `defined(X)`, `#ifdef`, numbers with suffixes, glslang's own names,
    /// comments and a function-like macro's parameters are not reads of
    /// undefined names.
    #[test]
    fn guarded_and_builtin_names_pass() {
        let src = "#ifdef NOPE\n#endif\n#if defined(AOV) && AOV\n#endif\n\
                   #if defined X || 0x1Fu > 2 // UNDEFINED in a comment\n#endif\n\
                   #if __VERSION__ >= 450 && GL_core_profile && VULKAN\n#endif\n\
                   #define PICK(a, b) (a)\n#if PICK(1, 2)\n#endif\n";
        assert!(unit(src).check(&[]).is_ok(), "{:?}", unit(src).check(&[]));
    }
}
