//! OBJ/MTL meshes through `tobj`. All models of a file merge into one mesh;
//! the first model's MTL material becomes the object's material when the
//! scene names none: `map_Kd` → albedo, `norm` → normal map, `disp` (or
//! `bump`/`map_bump`, with `-bm s` as the depth scale in UV units) →
//! height. OBJ texture coordinates are bottom-up; they are flipped to
//! cobble's top-down `v` at load.

use std::path::Path;

use crate::def::MaterialDef;
use crate::error::SceneError;
use crate::mesh::{Mesh, Vertex};

pub(crate) struct LoadedObj {
    pub mesh: Mesh,
    pub material: Option<(String, MaterialDef)>,
}

/// Splits MTL map options from the file name: returns (file, -bm value).
fn map_spec(s: &str) -> (String, Option<f32>) {
    let words: Vec<&str> = s.split_whitespace().collect();
    let mut bm = None;
    let mut i = 0;
    let mut file = Vec::new();
    while i < words.len() {
        match words[i] {
            "-bm" if i + 1 < words.len() => {
                bm = words[i + 1].parse().ok();
                i += 2;
            }
            "-o" | "-s" | "-t" if i + 3 < words.len() => i += 4,
            w if w.starts_with('-') && i + 1 < words.len() => i += 2,
            w => {
                file.push(w);
                i += 1;
            }
        }
    }
    (file.join(" "), bm)
}

pub(crate) fn load(path: &Path, tiling: f32) -> Result<LoadedObj, SceneError> {
    let err = |m: String| SceneError::Mesh {
        path: path.to_path_buf(),
        message: m,
    };
    // tobj opens the file itself: refuse what is not a regular file first.
    crate::file::check_regular(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, mtl) = tobj::load_obj(path, &opts).map_err(|e| err(format!("OBJ: {e}")))?;
    if models.is_empty() {
        return Err(err("no geometry".into()));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut mesh = Mesh::default();
    for m in &models {
        let g = &m.mesh;
        let n = g.positions.len() / 3;
        if n == 0 {
            continue;
        }
        if g.texcoords.len() / 2 != n {
            return Err(err(format!(
                "object `{}` has no texture coordinates (vt); a parallax material needs a tangent frame",
                m.name
            )));
        }
        if g.positions
            .iter()
            .chain(g.texcoords.iter())
            .chain(g.normals.iter())
            .any(|x| !x.is_finite())
        {
            return Err(err(format!(
                "object `{}` has non-finite coordinates",
                m.name
            )));
        }
        let base = mesh.vertices.len() as u32;
        let has_normals = g.normals.len() / 3 == n;
        for k in 0..n {
            mesh.vertices.push(Vertex {
                position: [
                    g.positions[3 * k],
                    g.positions[3 * k + 1],
                    g.positions[3 * k + 2],
                ],
                normal: if has_normals {
                    [g.normals[3 * k], g.normals[3 * k + 1], g.normals[3 * k + 2]]
                } else {
                    [0.0; 3]
                },
                tangent: [0.0; 4],
                uv: [
                    g.texcoords[2 * k] * tiling,
                    (1.0 - g.texcoords[2 * k + 1]) * tiling,
                ],
            });
        }
        if g.indices.iter().any(|&i| i as usize >= n) {
            return Err(err(format!(
                "object `{}` has an index out of range",
                m.name
            )));
        }
        mesh.indices.extend(g.indices.iter().map(|i| i + base));
        if !has_normals {
            smooth_normals(&mut mesh, base as usize);
        }
    }
    if mesh.indices.is_empty() {
        return Err(err("no triangles".into()));
    }
    for v in &mut mesh.vertices {
        let [x, y, z] = v.normal;
        let l = (x * x + y * y + z * z).sqrt();
        v.normal = if l > 1e-12 {
            [x / l, y / l, z / l]
        } else {
            [0.0, 1.0, 0.0]
        };
    }
    mesh.generate_tangents();

    let material = match (models[0].mesh.material_id, mtl) {
        (Some(id), Ok(mats)) if id < mats.len() => {
            let m = &mats[id];
            // Absolute, so the scene's own directory is not prepended again.
            let abs = |s: &str| {
                let p = dir.join(s);
                std::path::absolute(&p)
                    .unwrap_or(p)
                    .to_string_lossy()
                    .into_owned()
            };
            let mut def = MaterialDef {
                albedo: m.diffuse_texture.as_deref().map(|s| abs(&map_spec(s).0)),
                normal: m.unknown_param.get("norm").map(|s| abs(&map_spec(s).0)),
                ..Default::default()
            };
            let height = m
                .unknown_param
                .get("disp")
                .map(|s| map_spec(s))
                .or_else(|| m.normal_texture.as_deref().map(map_spec));
            if let Some((file, bm)) = height {
                def.height = Some(abs(&file));
                def.depth_scale = bm;
            }
            Some((m.name.clone(), def))
        }
        _ => None,
    };
    Ok(LoadedObj { mesh, material })
}

/// Area-weighted vertex normals for vertices from `first` on.
fn smooth_normals(mesh: &mut Mesh, first: usize) {
    let tris: Vec<[usize; 3]> = mesh
        .indices
        .chunks(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .filter(|t| t[0] >= first)
        .collect();
    for t in tris {
        let p = t.map(|i| mesh.vertices[i].position);
        let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
        let c = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        for i in t {
            let n = &mut mesh.vertices[i].normal;
            n[0] += c[0];
            n[1] += c[1];
            n[2] += c[2];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::map_spec;

    #[test]
    fn map_options_are_split_from_the_file() {
        assert_eq!(
            map_spec("-bm 0.04 stones.png"),
            ("stones.png".into(), Some(0.04))
        );
        assert_eq!(map_spec("albedo.png"), ("albedo.png".into(), None));
        assert_eq!(
            map_spec("-o 1 1 1 -bm 2 a b.png"),
            ("a b.png".into(), Some(2.0))
        );
    }
}
