//! Where things are in a scene file's text: the field path (as the loader
//! names fields: `camera.position`, `lights[0].color`,
//! `objects[1].overrides.depth_scale`) of every key and value, with its
//! byte span, so that an error can name both the field and its line.
//!
//! Invariants: built only from text the TOML parser accepted (anything
//! else yields an empty index); lookups never fail, they answer `None`.
//! The walk is as deep as the document, which the TOML parser bounds.

use std::ops::Range;

use toml_edit::{ImDocument, Item, Table, Value};

/// A field path, the span of its key (where there is one) and of its value.
type Entry = (String, Option<Range<usize>>, Option<Range<usize>>);

/// Field paths with the spans of their keys and values.
#[derive(Default)]
pub(crate) struct Spans {
    entries: Vec<Entry>,
    /// Byte offset of the start of every line.
    lines: Vec<usize>,
}

impl Spans {
    pub(crate) fn new(text: &str) -> Spans {
        let mut s = Spans {
            entries: Vec::new(),
            lines: std::iter::once(0)
                .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                .collect(),
        };
        if let Ok(doc) = ImDocument::parse(text) {
            s.table("", doc.as_table());
        }
        s
    }

    fn join(prefix: &str, key: &str) -> String {
        if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        }
    }

    fn table(&mut self, prefix: &str, t: &Table) {
        for (k, item) in t.iter() {
            let path = Self::join(prefix, k);
            let key_span = t.key(k).and_then(|k| k.span());
            match item {
                Item::None => {}
                Item::Value(v) => self.value(path, key_span, v),
                Item::Table(sub) => {
                    self.entries.push((path.clone(), key_span, sub.span()));
                    self.table(&path, sub);
                }
                Item::ArrayOfTables(a) => {
                    self.entries.push((path.clone(), key_span, a.span()));
                    for (i, sub) in a.iter().enumerate() {
                        let p = format!("{path}[{i}]");
                        self.entries.push((p.clone(), None, sub.span()));
                        self.table(&p, sub);
                    }
                }
            }
        }
    }

    fn value(&mut self, path: String, key_span: Option<Range<usize>>, v: &Value) {
        self.entries.push((path.clone(), key_span, v.span()));
        match v {
            Value::InlineTable(t) => {
                for (k, v) in t.iter() {
                    let key_span = t.key(k).and_then(|k| k.span());
                    self.value(Self::join(&path, k), key_span, v);
                }
            }
            Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    self.value(format!("{path}[{i}]"), None, v);
                }
            }
            _ => {}
        }
    }

    /// The innermost field whose key or value holds byte `at`.
    pub(crate) fn field_at(&self, at: usize) -> Option<&str> {
        self.entries
            .iter()
            .flat_map(|(p, k, v)| [k, v].into_iter().flatten().map(move |r| (p, r)))
            .filter(|(_, r)| r.start <= at && (at < r.end || r.is_empty() && at == r.start))
            .min_by_key(|(_, r)| r.end - r.start)
            .map(|(p, _)| p.as_str())
    }

    /// The 1-based line where `field` is written, if it is.
    pub(crate) fn line_of(&self, field: &str) -> Option<usize> {
        let (_, k, v) = self.entries.iter().find(|(p, _, _)| p == field)?;
        let at = k.as_ref().or(v.as_ref())?.start;
        Some(self.line_col(at).0)
    }

    /// 1-based (line, column in bytes) of byte `at`.
    pub(crate) fn line_col(&self, at: usize) -> (usize, usize) {
        let line = self.lines.partition_point(|&s| s <= at).max(1);
        (line, at - self.lines[line - 1] + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_found_by_offset_and_name() {
        let text = "[camera]\nposition = [1, 2, 3]\n[[lights]]\ncolor = [1, 1, 1]\n\
                    [[objects]]\nmesh = \"plane\"\n[[objects]]\noverrides = { depth_scale = 2 }\n";
        let s = Spans::new(text);
        let at = |needle: &str| text.find(needle).unwrap();
        assert_eq!(s.field_at(at("[1, 2")), Some("camera.position"));
        assert_eq!(s.field_at(at("2, 3")), Some("camera.position[1]"));
        assert_eq!(s.field_at(at("color")), Some("lights[0].color"));
        assert_eq!(
            s.field_at(at("2 }")),
            Some("objects[1].overrides.depth_scale")
        );
        assert_eq!(s.line_of("objects[0].mesh"), Some(6));
        assert_eq!(s.line_of("objects[1].overrides.depth_scale"), Some(8));
        assert_eq!(s.line_of("camera.fov"), None);
        assert_eq!(s.line_col(at("position")), (2, 1));
    }

    #[test]
    fn light_and_shadow_fields_are_found() {
        let text = "exposure = 2\n[shadows]\ncascades = 4\n[[lights]]\nkind = \"point\"\n\
                    range = 3\n[[lights]]\nkind = \"spot\"\ntarget = [0, 0, 1]\n";
        let s = Spans::new(text);
        let at = |needle: &str| text.find(needle).unwrap();
        assert_eq!(s.field_at(at("2\n")), Some("exposure"));
        assert_eq!(s.field_at(at("4\n")), Some("shadows.cascades"));
        assert_eq!(s.field_at(at("3\n")), Some("lights[0].range"));
        assert_eq!(s.field_at(at("1]")), Some("lights[1].target[2]"));
        assert_eq!(s.line_of("exposure"), Some(1));
        assert_eq!(s.line_of("shadows.cascades"), Some(3));
        assert_eq!(s.line_of("lights"), Some(4));
        assert_eq!(s.line_of("lights[1].kind"), Some(8));
        assert_eq!(s.line_of("lights[1].target"), Some(9));
    }
}
