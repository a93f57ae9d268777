//! The host↔shader interface: one table ([`table`], `src/interface/table.rs`)
//! from which `build.rs` generates every GLSL declaration (a header per
//! pipeline that the shaders include) and the Rust block structs
//! ([`MaterialUniforms`], [`PassConstants`], [`LightUniforms`], …), and
//! from which this module builds descriptor layouts, specialization data
//! and push-constant ranges.
//!
//! Invariants (checked by the tests below against every compiled module):
//! - every binding a module uses is in its pipeline's table entry, with
//!   the same kind; no GLSL file holds a binding number or a
//!   `constant_id`, and Rust names bindings only through [`binding`];
//! - every uniform and push-constant block of every module has exactly
//!   the members of its Rust struct at the same offsets;
//! - every specialization constant a module declares is in [`table::SPECS`],
//!   and the host gives each a value inside its range ([`spec_data`]);
//! - the limits equal the scene crate's (compile-time assertions), and the
//!   AOV outputs are `cobble_scene::aov::CHANNELS` in order.
//!
//! This is the bottom layer of the crate: it imports no other module of
//! it (docs/architecture.md, "Layers").

use cobble_vk::{vk, Binding, BindingKind};

/// The interface table (plain data, also read by `build.rs`; parts of it
/// only the generators and the tests below read).
#[allow(missing_docs, dead_code)]
pub mod table {
    include!("table.rs");
}

pub use table::{
    binding, spec, AOV_TARGETS, MAX_LIGHTS, MAX_PRESSES, MAX_RIPPLES, MAX_TILES, MAX_WAVES,
    SKIN_GROUP, VERTEX_FLOATS, WORKGROUP_SIZE,
};

mod generated {
    use super::table::*;
    include!(concat!(env!("OUT_DIR"), "/interface.rs"));
}

pub use generated::{
    block_layout, DynamicPush, LightData, LightUniforms, MaterialUniforms, MaxMipPush, NormalsPush,
    PassConstants, SkinPush, Sources,
};

const _: () = assert!(MAX_LIGHTS == cobble_scene::MAX_LIGHTS);
const _: () = assert!(VERTEX_FLOATS * 4 == std::mem::size_of::<cobble_scene::Vertex>());
const _: () = assert!(MAX_WAVES == cobble_scene::dynamic::MAX_WAVES);
const _: () = assert!(MAX_RIPPLES == cobble_scene::dynamic::MAX_RIPPLES);
const _: () = assert!(MAX_PRESSES == cobble_scene::dynamic::MAX_PRESSES);
const _: () = assert!(AOV_TARGETS == cobble_scene::aov::TARGETS);

/// Format of the AOV attachments (colour attachments 1 onwards).
pub const AOV_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The table entry of pipeline `name` (a name not in the table is a bug).
pub fn pipeline(name: &str) -> &'static table::PipelineDef {
    table::PIPELINES
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("pipeline `{name}` is not in src/interface/table.rs"))
}

/// The set-0 descriptor layout of pipeline `name`.
pub fn bindings(name: &str) -> Vec<Binding> {
    pipeline(name)
        .bindings
        .iter()
        .map(|b| Binding {
            binding: b.binding,
            kind: match b.kind {
                table::Kind::Sampled => BindingKind::SampledImage,
                table::Kind::Storage => BindingKind::StorageImage,
                table::Kind::Uniform => BindingKind::UniformBuffer,
                table::Kind::StorageBuffer | table::Kind::OutputBuffer => {
                    BindingKind::StorageBuffer
                }
            },
            stages: vk::ShaderStageFlags::from_raw(b.stages),
        })
        .collect()
}

/// Bytes of pipeline `name`'s push-constant block (0 without one).
pub fn push_bytes(name: &str) -> u32 {
    let p = pipeline(name);
    if p.push.is_empty() {
        return 0;
    }
    block_layout(p.push).map_or(0, |(bytes, _)| bytes as u32)
}

/// Workgroups covering a `width × height` image with the compute stages'
/// square workgroups of [`WORKGROUP_SIZE`].
pub fn workgroups(width: u32, height: u32) -> (u32, u32) {
    let s = WORKGROUP_SIZE as u32;
    (width.div_ceil(s), height.div_ceil(s))
}

/// Specialization data `(id, value)` for the material pipelines from
/// `values`; every id must be in [`table::SPECS`] and every value inside
/// its range (a violation is a bug of the caller, reported as the
/// message of the `Err`).
pub fn spec_data(values: &[(u32, u32)]) -> Result<Vec<(u32, u32)>, String> {
    values
        .iter()
        .map(|&(id, value)| {
            let def = table::SPECS
                .iter()
                .find(|s| s.id == id)
                .ok_or_else(|| format!("specialization constant {id} is not in the table"))?;
            let v = value as i64;
            if v < def.min as i64 || v > def.max as i64 {
                return Err(format!(
                    "{} = {value} is outside {}..={}",
                    def.name, def.min, def.max
                ));
            }
            Ok((id, value))
        })
        .collect()
}

/// The AOV channels in the order the shader writes them (each output's
/// components, unused ones skipped).
#[cfg(test)]
pub fn aov_channels() -> Vec<&'static str> {
    table::OUTPUTS
        .iter()
        .flat_map(|o| o.channels.iter().copied())
        .filter(|c| !c.is_empty())
        .collect()
}

/// The Markdown tables generated from the interface (bindings, constants,
/// limits, variants), as docs/architecture.md quotes them.
#[cfg(test)]
pub const MARKDOWN: &str = include_str!(concat!(env!("OUT_DIR"), "/interface.md"));

/// The build's check of `#if` conditions (used by `build.rs`; compiled
/// here for its tests).
#[cfg(test)]
mod directives;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders;

    fn kind_code(k: table::Kind) -> shaders::Descriptor {
        use shaders::Descriptor;
        match k {
            table::Kind::Sampled => Descriptor::Sampled,
            table::Kind::Storage => Descriptor::StorageImage,
            table::Kind::Uniform => Descriptor::UniformBuffer,
            // Reflection sees a storage buffer either way.
            table::Kind::StorageBuffer | table::Kind::OutputBuffer => Descriptor::StorageBuffer,
        }
    }

    /// The table entry of the pipeline compiling `file`.
    fn pipeline_of(file: &str) -> &'static table::PipelineDef {
        table::PIPELINES
            .iter()
            .find(|p| p.stages.contains(&file))
            .unwrap_or_else(|| panic!("glsl/{file} belongs to no pipeline of the table"))
    }

    /// Every module uses only its pipeline's bindings, each with the
    /// table's kind; every module of a pipeline together uses all of them
    /// (no stale table entry).
    #[test]
    fn bindings_match_every_module() {
        for p in table::PIPELINES {
            let mut used: Vec<(u32, shaders::Descriptor)> = Vec::new();
            for m in shaders::MODULES
                .iter()
                .filter(|m| pipeline_of(m.file).name == p.name)
            {
                for b in m.bindings {
                    let def = p
                        .bindings
                        .iter()
                        .find(|d| d.binding == b.0)
                        .unwrap_or_else(|| {
                            panic!("{} uses binding {} missing from the table", m.name, b.0)
                        });
                    assert_eq!(kind_code(def.kind), b.1, "{}: binding {} kind", m.name, b.0);
                    used.push(*b);
                }
            }
            for d in p.bindings {
                assert!(
                    used.iter().any(|(b, _)| *b == d.binding),
                    "pipeline {}: binding {} (`{}`) is used by no module",
                    p.name,
                    d.binding,
                    d.name
                );
            }
        }
    }

    /// Every uniform and push-constant block of every compiled module has
    /// its Rust struct's members at the same offsets.
    #[test]
    fn blocks_match_rust_structs() {
        let mut checked = 0;
        for m in shaders::MODULES {
            let p = pipeline_of(m.file);
            for (key, offsets) in m.blocks {
                let glsl = if *key == u32::MAX {
                    p.push
                } else {
                    p.bindings
                        .iter()
                        .find(|b| {
                            b.binding == *key
                                && matches!(
                                    b.kind,
                                    table::Kind::Uniform | table::Kind::StorageBuffer
                                )
                        })
                        .map(|b| b.ty)
                        .unwrap_or_else(|| {
                            panic!("{}: block at binding {key} not in the table", m.name)
                        })
                };
                let (_, members) = block_layout(glsl).expect("generated struct");
                let rust: Vec<u32> = members.iter().map(|(_, o)| *o as u32).collect();
                assert_eq!(
                    &rust, offsets,
                    "{}: block `{glsl}` vs its Rust struct",
                    m.name
                );
                checked += 1;
            }
        }
        // Every block of the table appears in some module.
        for b in table::BLOCKS {
            assert!(
                shaders::MODULES.iter().any(|m| {
                    let p = pipeline_of(m.file);
                    m.blocks.iter().any(|(key, _)| {
                        (*key == u32::MAX && p.push == b.glsl)
                            || p.bindings
                                .iter()
                                .any(|d| d.binding == *key && d.ty == b.glsl)
                    })
                }),
                "block `{}` is in no compiled module",
                b.glsl
            );
        }
        // Every storage buffer's array stride is its Rust element's size.
        let mut strides = 0;
        for m in shaders::MODULES {
            let p = pipeline_of(m.file);
            for (key, stride) in m.strides {
                let def = p
                    .bindings
                    .iter()
                    .find(|b| {
                        b.binding == *key
                            && matches!(
                                b.kind,
                                table::Kind::StorageBuffer | table::Kind::OutputBuffer
                            )
                    })
                    .unwrap_or_else(|| {
                        panic!("{}: buffer at binding {key} not in the table", m.name)
                    });
                let bytes = match def.ty {
                    "uint" | "float" => 4,
                    "mat4" => 64,
                    glsl => block_layout(glsl).expect("generated struct").0,
                };
                assert_eq!(
                    *stride as usize, bytes,
                    "{}: `{}` array stride",
                    m.name, def.name
                );
                strides += 1;
            }
        }
        assert!(strides > shaders::MATERIAL_VARIANTS.len());
        assert!(checked > shaders::MATERIAL_VARIANTS.len());
        assert_eq!(std::mem::size_of::<MaterialUniforms>(), 352);
        assert_eq!(std::mem::size_of::<PassConstants>(), 80);
    }

    /// Specialization constants: every id a module declares is in the
    /// table, only material modules declare any, and every table entry is
    /// declared by some material variant.
    #[test]
    fn spec_constants_match_every_module() {
        for m in shaders::MODULES {
            let p = pipeline_of(m.file);
            for id in m.specs {
                assert!(p.specialized, "{} declares constant {id}", m.name);
                assert!(
                    table::SPECS.iter().any(|s| s.id == *id),
                    "{} declares constant {id} missing from the table",
                    m.name
                );
            }
        }
        for s in table::SPECS {
            assert!(
                shaders::MODULES.iter().any(|m| m.specs.contains(&s.id)),
                "constant {} ({}) is declared by no module",
                s.id,
                s.name
            );
            assert!(
                s.min <= s.default && s.default <= s.max,
                "{} default",
                s.name
            );
        }
        assert!(spec_data(&[(spec::SHADOW_TAPS_MAX, 65)]).is_err());
        assert!(spec_data(&[(99, 0)]).is_err());
        assert_eq!(
            spec_data(&[(spec::ADDRESSING, 6)]),
            Ok(vec![(spec::ADDRESSING, 6)])
        );
        assert!(spec_data(&[(spec::ADDRESSING, 11)]).is_err());
    }

    /// The AOV outputs are the scene crate's channels, in its order.
    #[test]
    fn aov_outputs_are_the_scene_contract() {
        assert_eq!(aov_channels(), cobble_scene::aov::CHANNELS.to_vec());
        let aov_outputs = table::OUTPUTS
            .iter()
            .filter(|o| !o.channels.is_empty())
            .count();
        assert_eq!(aov_outputs, AOV_TARGETS);
    }

    /// docs/architecture.md quotes the generated tables verbatim (between
    /// the `interface tables` markers).
    #[test]
    fn architecture_doc_quotes_the_table() {
        let doc = include_str!("../../docs/architecture.md");
        let begin = "<!-- interface tables: generated from src/interface/table.rs -->\n";
        let end = "<!-- end of interface tables -->";
        let start = doc.find(begin).expect("docs/architecture.md: begin marker") + begin.len();
        let stop = doc[start..]
            .find(end)
            .expect("docs/architecture.md: end marker")
            + start;
        assert_eq!(
            &doc[start..stop],
            MARKDOWN,
            "docs/architecture.md's interface tables differ from the table; replace them \
             with the text above (OUT_DIR/interface.md)"
        );
    }
}
