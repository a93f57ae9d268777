// SPIR-V reflection for `build.rs` only, through `rspirv` (named opcodes,
// decorations and storage classes; no raw numbers): what each compiled
// module uses of set 0 (bindings and their kinds, uniform and
// push-constant block offsets, storage-buffer element structs and
// strides), its specialization constant ids, and the word patch that
// turns a fragment module's conservative depth `DepthGreater` into
// `DepthLess` for reverse-Z.
//
// Invariant: a module rspirv cannot parse, or one whose reassembly is not
// word for word the module glslang wrote, is a build error (the patch is
// a diff of the two assemblies, so it must touch only the mode operand).

use std::collections::HashMap;

use rspirv::binary::Assemble as _;
use rspirv::dr::{Instruction, Module, Operand};
use rspirv::spirv::{Decoration, ExecutionMode, Op, StorageClass};

pub use super::descriptor::Descriptor;

/// A block's key (binding, or `u32::MAX` for push constants) and its
/// members' offsets in member order.
pub type BlockOffsets = (u32, Vec<u32>);

/// Parses a module glslang wrote. rspirv's loader does not keep the
/// header's generator word; it is put back so that the module reassembles
/// to the same words.
pub fn load(words: &[u32]) -> Result<Module, String> {
    let mut m = rspirv::dr::load_words(words)
        .map_err(|e| format!("rspirv cannot parse the module: {e:?}"))?;
    if let (Some(h), Some(generator)) = (m.header.as_mut(), words.get(2)) {
        h.generator = *generator;
    }
    Ok(m)
}

/// The 32-bit literal of an operand.
fn lit(op: Option<&Operand>) -> Option<u32> {
    match op? {
        Operand::LiteralBit32(v) => Some(*v),
        _ => None,
    }
}

/// The id an operand refers to.
fn id(op: Option<&Operand>) -> Option<u32> {
    match op? {
        Operand::IdRef(v) => Some(*v),
        _ => None,
    }
}

/// Decorations of a module: (target, decoration) → first literal, and
/// (struct, member) → `Offset`.
struct Decorations {
    of: HashMap<(u32, Decoration), u32>,
    offsets: HashMap<(u32, u32), u32>,
}

impl Decorations {
    fn of(m: &Module) -> Self {
        let mut d = Decorations {
            of: HashMap::new(),
            offsets: HashMap::new(),
        };
        for i in &m.annotations {
            match (i.class.opcode, i.operands.as_slice()) {
                (Op::Decorate, [Operand::IdRef(t), Operand::Decoration(k), rest @ ..]) => {
                    if let Some(v) = lit(rest.first()) {
                        d.of.insert((*t, *k), v);
                    }
                }
                (
                    Op::MemberDecorate,
                    [Operand::IdRef(s), Operand::LiteralBit32(member), Operand::Decoration(Decoration::Offset), Operand::LiteralBit32(off)],
                ) => {
                    d.offsets.insert((*s, *member), *off);
                }
                _ => {}
            }
        }
        d
    }

    /// The set-0 binding of a variable, if it has one.
    fn set0_binding(&self, var: u32) -> Option<u32> {
        (self.of.get(&(var, Decoration::DescriptorSet)) == Some(&0))
            .then(|| self.of.get(&(var, Decoration::Binding)).copied())
            .flatten()
    }

    /// Offsets of a struct's members in member order.
    fn members(&self, block: u32) -> Vec<u32> {
        let mut members: Vec<(u32, u32)> = self
            .offsets
            .iter()
            .filter(|((s, _), _)| *s == block)
            .map(|((_, m), off)| (*m, *off))
            .collect();
        members.sort();
        members.into_iter().map(|(_, o)| o).collect()
    }
}

/// Types and module-scope variables of a module.
struct Types<'a> {
    /// Pointer type → pointee.
    pointer: HashMap<u32, u32>,
    /// Type id → its declaring instruction.
    decl: HashMap<u32, &'a Instruction>,
    /// (variable, pointer type, storage class) of every global variable.
    vars: Vec<(u32, u32, StorageClass)>,
}

impl<'a> Types<'a> {
    fn of(m: &'a Module) -> Self {
        let mut t = Types {
            pointer: HashMap::new(),
            decl: HashMap::new(),
            vars: Vec::new(),
        };
        for i in &m.types_global_values {
            let Some(result) = i.result_id else { continue };
            match (i.class.opcode, i.operands.as_slice()) {
                (Op::TypePointer, [Operand::StorageClass(_), Operand::IdRef(to)]) => {
                    t.pointer.insert(result, *to);
                }
                (Op::Variable, [Operand::StorageClass(sc), ..]) => {
                    if let Some(ty) = i.result_type {
                        t.vars.push((result, ty, *sc));
                    }
                }
                _ => {
                    t.decl.insert(result, i);
                }
            }
        }
        t
    }

    fn op(&self, ty: u32) -> Option<Op> {
        self.decl.get(&ty).map(|i| i.class.opcode)
    }

    /// The first operand id of a type (a struct's member 0, an array's
    /// element).
    fn first(&self, ty: u32) -> Option<u32> {
        id(self.decl.get(&ty)?.operands.first())
    }

    /// The kind of descriptor a pointee type is.
    fn descriptor(&self, pointee: u32) -> Option<Descriptor> {
        let decl = self.decl.get(&pointee)?;
        match decl.class.opcode {
            Op::TypeSampledImage => Some(Descriptor::Sampled),
            // OpTypeImage's `Sampled` operand: 2 = read/write without a
            // sampler (a storage image).
            Op::TypeImage if lit(decl.operands.get(5)) == Some(2) => Some(Descriptor::StorageImage),
            Op::TypeStruct => Some(Descriptor::UniformBuffer),
            _ => None,
        }
    }
}

/// (binding, kind) of every set-0 resource, sorted.
pub fn bindings(m: &Module) -> Vec<(u32, Descriptor)> {
    let d = Decorations::of(m);
    let t = Types::of(m);
    let mut out: Vec<(u32, Descriptor)> = t
        .vars
        .iter()
        .filter_map(|(var, ty, sc)| {
            let binding = d.set0_binding(*var)?;
            match sc {
                StorageClass::StorageBuffer => Some((binding, Descriptor::StorageBuffer)),
                StorageClass::UniformConstant | StorageClass::Uniform => {
                    Some((binding, t.descriptor(*t.pointer.get(ty)?)?))
                }
                _ => None,
            }
        })
        .collect();
    out.sort();
    out
}

/// Every uniform block of set 0 and the element struct of every set-0
/// storage buffer holding an array of structs (keyed by binding), and the
/// push-constant block (keyed `u32::MAX`), each with its members' offsets
/// in member order, sorted by key; and (binding, array stride) of every
/// set-0 storage buffer's array.
pub fn blocks(m: &Module) -> (Vec<BlockOffsets>, Vec<(u32, u32)>) {
    let d = Decorations::of(m);
    let t = Types::of(m);
    let mut out = Vec::new();
    let mut strides = Vec::new();
    for (var, ty, class) in &t.vars {
        let key = match class {
            StorageClass::PushConstant => u32::MAX,
            StorageClass::Uniform | StorageClass::StorageBuffer => match d.set0_binding(*var) {
                Some(b) => b,
                None => continue,
            },
            _ => continue,
        };
        let Some(block) = t.pointer.get(ty).copied() else {
            continue;
        };
        if *class != StorageClass::StorageBuffer {
            out.push((key, d.members(block)));
            continue;
        }
        // A storage buffer: { element[] }; the element's struct if any.
        let Some(array) = t.first(block) else {
            continue;
        };
        if t.op(array) != Some(Op::TypeRuntimeArray) {
            continue;
        }
        let Some(element) = t.first(array) else {
            continue;
        };
        if let Some(stride) = d.of.get(&(array, Decoration::ArrayStride)) {
            strides.push((key, *stride));
        }
        if t.op(element) == Some(Op::TypeStruct) {
            out.push((key, d.members(element)));
        }
    }
    out.sort();
    strides.sort();
    (out, strides)
}

/// The `SpecId` of every specialization constant, sorted.
pub fn spec_ids(m: &Module) -> Vec<u32> {
    let d = Decorations::of(m);
    let mut ids: Vec<u32> =
        d.of.iter()
            .filter(|((_, k), _)| *k == Decoration::SpecId)
            .map(|(_, v)| *v)
            .collect();
    ids.sort();
    ids.dedup();
    ids
}

/// The (word index, new word) pairs that turn every `OpExecutionMode …
/// DepthGreater` of `words` into `DepthLess` (the displaced depth's
/// promise under reverse-Z); empty when the module declares none.
pub fn reverse_depth_patch(words: &[u32], m: &Module) -> Result<Vec<(u32, u32)>, String> {
    let again = m.assemble();
    if again != words {
        let at = again.iter().zip(words).position(|(a, b)| a != b);
        return Err(format!(
            "rspirv's reassembly of the module differs from glslang's words (lengths {} and {}, first at {at:?}: {:?} vs {:?})",
            again.len(),
            words.len(),
            at.map(|i| &again[i.saturating_sub(2)..(i + 3).min(again.len())]),
            at.map(|i| &words[i.saturating_sub(2)..(i + 3).min(words.len())]),
        ));
    }
    let mut reversed = m.clone();
    for i in &mut reversed.execution_modes {
        for op in &mut i.operands {
            if *op == Operand::ExecutionMode(ExecutionMode::DepthGreater) {
                *op = Operand::ExecutionMode(ExecutionMode::DepthLess);
            }
        }
    }
    let after = reversed.assemble();
    if after.len() != words.len() {
        return Err("the reverse-Z rewrite changed the module's length".into());
    }
    let modes = |m: &Module| -> Vec<ExecutionMode> {
        m.execution_modes
            .iter()
            .flat_map(|i| i.operands.iter())
            .filter_map(|o| match o {
                Operand::ExecutionMode(e) => Some(*e),
                _ => None,
            })
            .collect()
    };
    let check = load(&after)?;
    if modes(&check).contains(&ExecutionMode::DepthGreater) || modes(&check).len() != modes(m).len()
    {
        return Err("the reverse-Z rewrite left DepthGreater or lost a mode".into());
    }
    Ok(words
        .iter()
        .zip(&after)
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .map(|(i, (_, b))| (i as u32, *b))
        .collect())
}
