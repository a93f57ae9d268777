//! The one vector type of the scene format: [`Vector<N>`] deserialises
//! from an array of exactly `N` finite numbers (integers or floats) that
//! fit an `f32`, and [`Scale`] from such an array or a single number.
//!
//! Invariants: a `Vector` holds only finite values; an array of the wrong
//! length is refused with `expected N numbers, got M` whatever its
//! elements are, and only the first `N` elements are ever stored, so an
//! array of any length is read in bounded memory. The field name is added
//! by the scene parser, which knows where the value sits.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};

/// Exactly `N` finite numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Vector<const N: usize>(pub [f32; N]);

/// A uniform factor or one per axis (`scale = 2` or `scale = [1, 2, 1]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

/// One array element: a number, or the kind of value it is instead.
enum Element {
    Number(f64),
    Other(&'static str),
}

impl<'de> Deserialize<'de> for Element {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Element;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_i64<E>(self, v: i64) -> Result<Element, E> {
                Ok(Element::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Element, E> {
                Ok(Element::Number(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Element, E> {
                Ok(Element::Number(v))
            }
            fn visit_bool<E>(self, _: bool) -> Result<Element, E> {
                Ok(Element::Other("a boolean"))
            }
            fn visit_str<E>(self, _: &str) -> Result<Element, E> {
                Ok(Element::Other("a string"))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<Element, A::Error> {
                while s.next_element::<IgnoredAny>()?.is_some() {}
                Ok(Element::Other("an array"))
            }
            fn visit_map<A: de::MapAccess<'de>>(self, mut m: A) -> Result<Element, A::Error> {
                while m.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(Element::Other("a table"))
            }
        }
        d.deserialize_any(V)
    }
}

/// Reads a whole array, keeping the first `N` elements, and checks it.
fn read_seq<'de, const N: usize, A: SeqAccess<'de>>(mut s: A) -> Result<[f32; N], A::Error> {
    let mut out = [0.0f32; N];
    let mut count = 0usize;
    let mut first_bad: Option<String> = None;
    while let Some(e) = s.next_element::<Element>()? {
        if count < N && first_bad.is_none() {
            match e {
                Element::Number(v) if !v.is_finite() => {
                    first_bad = Some(format!("element {count} is not finite ({v})"));
                }
                Element::Number(v) if v.abs() > f32::MAX as f64 => {
                    first_bad = Some(format!("element {count} ({v:e}) is too large for f32"));
                }
                Element::Number(v) => out[count] = v as f32,
                Element::Other(kind) => {
                    first_bad = Some(format!("element {count} is {kind}, expected a number"));
                }
            }
        }
        count = count.saturating_add(1);
    }
    if count != N {
        return Err(de::Error::custom(format!(
            "expected {N} numbers, got {count}"
        )));
    }
    match first_bad {
        Some(m) => Err(de::Error::custom(m)),
        None => Ok(out),
    }
}

impl<'de, const N: usize> Deserialize<'de> for Vector<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> Visitor<'de> for V<N> {
            type Value = Vector<N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of {N} numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<Vector<N>, A::Error> {
                read_seq(s).map(Vector)
            }
        }
        d.deserialize_seq(V::<N>)
    }
}

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl V {
            fn number<E: de::Error>(v: f64) -> Result<Scale, E> {
                if v.is_finite() && v.abs() <= f32::MAX as f64 {
                    Ok(Scale::Uniform(v as f32))
                } else {
                    Err(E::custom(format!("must be a finite number, got {v}")))
                }
            }
        }
        impl<'de> Visitor<'de> for V {
            type Value = Scale;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Scale, E> {
                V::number(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Scale, E> {
                V::number(v as f64)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Scale, E> {
                V::number(v)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<Scale, A::Error> {
                read_seq(s).map(Scale::Axes)
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    struct T {
        v: Vector<3>,
    }

    fn parse(s: &str) -> Result<T, String> {
        toml::from_str::<T>(s).map_err(|e| e.message().to_string())
    }

    #[test]
    fn arity_and_element_types_are_exact() {
        assert_eq!(parse("v = [1, 2.5, -3]").unwrap().v.0, [1.0, 2.5, -3.0]);
        for (text, want) in [
            (
                "v = [0.0, 1.0, 1.0, \"junk\", {a = 1}]",
                "expected 3 numbers, got 5",
            ),
            ("v = [0.0, 1.0]", "expected 3 numbers, got 2"),
            ("v = []", "expected 3 numbers, got 0"),
            ("v = [0.0, \"a\", 1.0]", "element 1 is a string"),
            ("v = [0.0, [1.0], 1.0]", "element 1 is an array"),
            ("v = [nan, 1.0, 1.0]", "element 0 is not finite"),
            ("v = [1e39, 1.0, 1.0]", "too large for f32"),
            ("v = 1.0", "expected an array of 3 numbers"),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
