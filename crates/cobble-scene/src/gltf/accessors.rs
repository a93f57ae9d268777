//! Accessors: typed, strided, possibly sparse views of buffer bytes,
//! decoded to `f32` vectors or `u32` indices.
//!
//! Invariants: an accessor's type and component type are checked against
//! what its user accepts, its count against [`MAX_INDICES`] and its byte
//! range against its buffer view and buffer before anything is allocated
//! for it, so no input panics or allocates without bound; the floats
//! returned are finite.

use std::collections::HashMap;

use ::gltf::json;
use json::accessor::{ComponentType, Type};
use json::validation::Checked;

use super::container::Doc;
use crate::error::SceneError;
use crate::limits::MAX_INDICES;

/// The accepted component types of an accessor use.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Components {
    /// FLOAT.
    Float,
    /// FLOAT, or normalized UNSIGNED_BYTE/UNSIGNED_SHORT (texture
    /// coordinates).
    Unsigned,
    /// FLOAT, or normalized BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT
    /// (rotations).
    Signed,
    /// UNSIGNED_BYTE/UNSIGNED_SHORT/UNSIGNED_INT (indices).
    Index,
}

impl Components {
    pub(super) fn accepts(self, ct: ComponentType, normalized: bool) -> bool {
        use ComponentType::*;
        match self {
            Components::Float => ct == F32,
            Components::Unsigned => ct == F32 || (normalized && matches!(ct, U8 | U16)),
            Components::Signed => ct == F32 || (normalized && matches!(ct, I8 | U8 | I16 | U16)),
            Components::Index => matches!(ct, U8 | U16 | U32),
        }
    }

    pub(super) fn describe(self) -> &'static str {
        match self {
            Components::Float => "FLOAT",
            Components::Unsigned => "FLOAT or normalized UNSIGNED_BYTE/UNSIGNED_SHORT",
            Components::Signed => "FLOAT or normalized BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT",
            Components::Index => "UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
        }
    }
}

pub(super) fn component_name(ct: ComponentType) -> &'static str {
    use ComponentType::*;
    match ct {
        I8 => "BYTE",
        U8 => "UNSIGNED_BYTE",
        I16 => "SHORT",
        U16 => "UNSIGNED_SHORT",
        U32 => "UNSIGNED_INT",
        F32 => "FLOAT",
    }
}

pub(super) fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

/// One component's value (normalized integers mapped to [0, 1] or
/// [-1, 1]); `b` holds exactly the component's bytes.
pub(super) fn component(ct: ComponentType, normalized: bool, b: &[u8]) -> f64 {
    use ComponentType::*;
    let v = match (ct, b) {
        (F32, &[a, b, c, d]) => f32::from_le_bytes([a, b, c, d]) as f64,
        (U32, &[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]) as f64,
        (U16, &[a, b]) => u16::from_le_bytes([a, b]) as f64,
        (I16, &[a, b]) => i16::from_le_bytes([a, b]) as f64,
        (U8, &[a]) => a as f64,
        (I8, &[a]) => a as i8 as f64,
        _ => 0.0,
    };
    if !normalized {
        return v;
    }
    match ct {
        U8 => v / 255.0,
        U16 => v / 65535.0,
        I8 => (v / 127.0).max(-1.0),
        I16 => (v / 32767.0).max(-1.0),
        _ => v,
    }
}

impl Doc<'_> {
    /// Where accessor `index` (used as `user`) keeps its elements: after
    /// checking its type, component type, count and byte range.
    pub(super) fn plan(
        &self,
        user: &str,
        index: usize,
        ty: Type,
        accept: Components,
    ) -> Result<Plan<'_>, SceneError> {
        let aitem = format!("accessors[{index}]");
        let Some(a) = self.root.accessors.get(index) else {
            return Err(self.err(
                user,
                format!(
                    "accessor {index} does not exist ({} accessors)",
                    self.root.accessors.len()
                ),
            ));
        };
        let at = format!("{user} ({aitem})");
        let ct = match a.component_type {
            Checked::Valid(json::accessor::GenericComponentType(ct)) => ct,
            Checked::Invalid => return Err(self.err(aitem, "unknown componentType")),
        };
        let Checked::Valid(aty) = a.type_ else {
            return Err(self.err(aitem, "unknown type"));
        };
        if aty != ty {
            return Err(self.err(
                at,
                format!("needs {} elements, got {}", type_name(ty), type_name(aty)),
            ));
        }
        self.components(&at, accept, ct, a.normalized)?;
        let count = a.count.0;
        if count > MAX_INDICES as u64 {
            return Err(self.err(
                aitem,
                format!("count {count} is more than the {MAX_INDICES} accepted"),
            ));
        }
        let count = count as usize;
        let size = ct.size();
        let ncomp = ty.multiplicity();
        let elem = size * ncomp;
        let data = match a.buffer_view {
            None => None,
            Some(v) => {
                let (bytes, stride) = self.view(&aitem, v.value(), Some(elem))?;
                let offset = a.byte_offset.map_or(0, |o| o.0);
                let stride = stride.unwrap_or(elem);
                let need = if count == 0 {
                    Some(0)
                } else {
                    (stride as u64)
                        .checked_mul(count as u64 - 1)
                        .and_then(|x| x.checked_add(elem as u64))
                        .and_then(|x| x.checked_add(offset))
                };
                let fits = need.is_some_and(|n| n <= bytes.len() as u64);
                if !fits {
                    return Err(self.err(
                        aitem,
                        format!(
                            "byteOffset {offset} and {count} elements of {elem} bytes every \
                             {stride} bytes run past the end of bufferViews[{}] ({} bytes)",
                            v.value(),
                            bytes.len()
                        ),
                    ));
                }
                bytes.get(offset as usize..).map(|b| (b, stride))
            }
        };
        let sparse = match &a.sparse {
            Some(s) => self.sparse(&aitem, s, count, elem)?,
            None => Vec::new(),
        };
        Ok(Plan {
            data,
            count,
            ncomp,
            size,
            ct,
            normalized: a.normalized,
            sparse,
        })
    }

    /// Ok when `accept` takes components of type `ct` (`normalized`
    /// or not), else an error for `at`.
    fn components(
        &self,
        at: &str,
        accept: Components,
        ct: ComponentType,
        normalized: bool,
    ) -> Result<(), SceneError> {
        if accept.accepts(ct, normalized) {
            return Ok(());
        }
        Err(self.err(
            at,
            format!(
                "needs {} components, got {}{}",
                accept.describe(),
                if normalized { "normalized " } else { "" },
                component_name(ct)
            ),
        ))
    }

    /// The sparse replacements of an accessor (`aitem`) of `count`
    /// elements of `elem` bytes: (element, its bytes), checked against
    /// the accessor and the buffer views that hold them.
    fn sparse(
        &self,
        aitem: &str,
        s: &json::accessor::sparse::Sparse,
        count: usize,
        elem: usize,
    ) -> Result<Vec<(usize, &[u8])>, SceneError> {
        let mut sparse = Vec::new();
        let item = format!("{aitem}.sparse");
        let n = s.count.0;
        if n > count as u64 {
            return Err(self.err(
                item,
                format!("count {n} is more than the accessor's {count} elements"),
            ));
        }
        let n = n as usize;
        let ict = match s.indices.component_type {
            Checked::Valid(json::accessor::IndexComponentType(ct)) => ct,
            Checked::Invalid => {
                return Err(self.err(format!("{item}.indices"), "unknown componentType"))
            }
        };
        self.components(&format!("{item}.indices"), Components::Index, ict, false)?;
        let ibytes = self.range(
            &format!("{item}.indices"),
            s.indices.buffer_view.value(),
            s.indices.byte_offset.0,
            n * ict.size(),
        )?;
        let vbytes = self.range(
            &format!("{item}.values"),
            s.values.buffer_view.value(),
            s.values.byte_offset.0,
            n * elem,
        )?;
        for k in 0..n {
            let i = component(
                ict,
                false,
                ibytes
                    .get(k * ict.size()..(k + 1) * ict.size())
                    .unwrap_or(&[]),
            ) as usize;
            if i >= count {
                return Err(self.err(
                    format!("{item}.indices"),
                    format!("index {i} out of range for {count} elements"),
                ));
            }
            let v = vbytes.get(k * elem..(k + 1) * elem).unwrap_or(&[]);
            sparse.push((i, v));
        }
        Ok(sparse)
    }

    /// The bytes of buffer view `v` and its stride, checked against its
    /// buffer (and the stride against `elem`, the element size).
    pub(super) fn view(
        &self,
        user: &str,
        v: usize,
        elem: Option<usize>,
    ) -> Result<(&[u8], Option<usize>), SceneError> {
        let vitem = format!("bufferViews[{v}]");
        let Some(view) = self.root.buffer_views.get(v) else {
            return Err(self.err(user, format!("buffer view {v} does not exist")));
        };
        let b = view.buffer.value();
        let Some(buffer) = self.buffers.get(b) else {
            return Err(self.err(vitem, format!("buffer {b} does not exist")));
        };
        let offset = view.byte_offset.map_or(0, |o| o.0);
        let len = view.byte_length.0;
        let bytes = offset
            .checked_add(len)
            .filter(|&end| end <= buffer.len() as u64)
            .and_then(|end| buffer.get(offset as usize..end as usize));
        let Some(bytes) = bytes else {
            return Err(self.err(
                vitem,
                format!(
                    "byteOffset {offset} + byteLength {len} runs past the end of buffers[{b}] \
                     ({} bytes)",
                    buffer.len()
                ),
            ));
        };
        let stride = view.byte_stride.map(|s| s.0);
        if let (Some(s), Some(e)) = (stride, elem) {
            if s < e {
                return Err(self.err(
                    format!("{vitem}.byteStride"),
                    format!("{s} is less than the {e}-byte elements of {user}"),
                ));
            }
        }
        Ok((bytes, stride))
    }

    /// `len` tightly packed bytes at `offset` in buffer view `v`.
    pub(super) fn range(
        &self,
        item: &str,
        v: usize,
        offset: u64,
        len: usize,
    ) -> Result<&[u8], SceneError> {
        let (bytes, _) = self.view(item, v, None)?;
        offset
            .checked_add(len as u64)
            .filter(|&end| end <= bytes.len() as u64)
            .and_then(|end| bytes.get(offset as usize..end as usize))
            .ok_or_else(|| {
                self.err(
                    item,
                    format!(
                        "byteOffset {offset} and {len} bytes run past the end of \
                         bufferViews[{v}] ({} bytes)",
                        bytes.len()
                    ),
                )
            })
    }

    /// Accessor `index`'s components as f32, element after element.
    pub(super) fn floats(
        &self,
        user: &str,
        index: usize,
        ty: Type,
        accept: Components,
    ) -> Result<Vec<f32>, SceneError> {
        let p = self.plan(user, index, ty, accept)?;
        let mut out = Vec::with_capacity(p.count * p.ncomp);
        p.each(|v| out.push(v as f32));
        if let Some(k) = out.iter().position(|x| !x.is_finite()) {
            return Err(self.err(
                format!("{user} (accessors[{index}])"),
                format!("element {} is not finite", k / p.ncomp),
            ));
        }
        Ok(out)
    }

    /// Accessor `index`'s elements as `N`-vectors.
    pub(super) fn vectors<const N: usize>(
        &self,
        user: &str,
        index: usize,
        accept: Components,
    ) -> Result<Vec<[f32; N]>, SceneError> {
        let ty = match N {
            1 => Type::Scalar,
            2 => Type::Vec2,
            3 => Type::Vec3,
            _ => Type::Vec4,
        };
        let f = self.floats(user, index, ty, accept)?;
        Ok(f.chunks_exact(N)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect())
    }

    pub(super) fn indices(&self, user: &str, index: usize) -> Result<Vec<u32>, SceneError> {
        let p = self.plan(user, index, Type::Scalar, Components::Index)?;
        let mut out = Vec::with_capacity(p.count);
        p.each(|v| out.push(v as u32));
        Ok(out)
    }
}

/// Where an accessor's elements are: the bytes from its first element
/// with the stride (None: all zeros), then sparse replacements.
pub(super) struct Plan<'b> {
    data: Option<(&'b [u8], usize)>,
    count: usize,
    ncomp: usize,
    size: usize,
    ct: ComponentType,
    normalized: bool,
    sparse: Vec<(usize, &'b [u8])>,
}

impl Plan<'_> {
    /// Calls `f` with every component, element after element. The byte
    /// ranges were checked by [`Doc::plan`]; a component it could not
    /// find would read as 0.
    pub(super) fn each(&self, mut f: impl FnMut(f64)) {
        let elem = self.size * self.ncomp;
        let replaced: HashMap<usize, &[u8]> = self.sparse.iter().copied().collect();
        for i in 0..self.count {
            let bytes: Option<&[u8]> = match replaced.get(&i) {
                Some(v) => Some(v),
                None => self
                    .data
                    .and_then(|(d, stride)| d.get(i * stride..i * stride + elem)),
            };
            for c in 0..self.ncomp {
                let v = bytes
                    .and_then(|b| b.get(c * self.size..(c + 1) * self.size))
                    .map_or(0.0, |b| component(self.ct, self.normalized, b));
                f(v);
            }
        }
    }
}
