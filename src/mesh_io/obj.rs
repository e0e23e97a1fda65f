//! Wavefront OBJ reading for the pbrt-rs extension
//! `Shape "objmesh" "string filename" "teapot.obj"`, through the `tobj` crate.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::{MeshData, MeshError};

/// Reads the OBJ file at `path`, triangulated, with all its models merged into one mesh.
///
/// Materials (`mtllib`, `usemtl`) are ignored: pbrt scenes give materials in the scene file.
/// Normals and texture coordinates are kept only when every model has them; otherwise they are
/// dropped for the whole mesh and a warning says so.
///
/// # Errors
/// A [`MeshError`] naming `path` when the file cannot be read or parsed, or has out-of-range
/// indices or non-finite coordinates.
pub fn read_obj(path: &Path) -> Result<MeshData, MeshError> {
    let bytes = super::read_regular_file(path)
        .map_err(|err| MeshError::new(path, format!("cannot read OBJ file: {err}")))?;
    read_obj_bytes(&bytes, path)
}

/// Parses an OBJ file held in memory; `path_for_messages` only names it in errors.
///
/// # Errors
/// As [`read_obj`].
pub fn read_obj_bytes(bytes: &[u8], path_for_messages: &Path) -> Result<MeshData, MeshError> {
    let error = |message: String| MeshError::new(path_for_messages, message);
    check_face_indices(bytes).map_err(error)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let mut reader = bytes;
    // tobj is third-party code fed hostile input; turn a panic inside it into an error.
    let loaded = std::panic::catch_unwind(move || {
        tobj::load_obj_buf(&mut reader, &options, |_| {
            Ok((Vec::new(), Default::default()))
        })
    })
    .map_err(|_| error("the OBJ parser failed on this file".to_string()))?;
    let (models, _materials) = loaded.map_err(|err| error(format!("invalid OBJ file: {err}")))?;
    merge_models(&models).map_err(error)
}

/// Checks every `f` and `l` index against the `v`, `vt` and `vn` counts, so that tobj (which
/// does unchecked arithmetic on out-of-range relative indices) only sees valid references and
/// errors can name the line. Positive indices may refer to data anywhere in the file, negative
/// (relative) ones only to data before them.
fn check_face_indices(bytes: &[u8]) -> Result<(), String> {
    const KINDS: [&str; 3] = ["v", "vt", "vn"];
    let lines = || {
        bytes
            .split(|&b| b == b'\n')
            .map(|line| std::str::from_utf8(line).ok())
    };
    let mut totals = [0i128; 3];
    for line in lines().flatten() {
        if let Some(k) = line
            .split_whitespace()
            .next()
            .and_then(|w| KINDS.iter().position(|&kind| kind == w))
        {
            totals[k] += 1;
        }
    }
    let mut seen = [0i128; 3];
    for (line_index, line) in lines().enumerate() {
        // tobj itself rejects lines that are not UTF-8.
        let Some(line) = line else { continue };
        let mut words = line.split_whitespace();
        match words.next() {
            Some(word) if KINDS.contains(&word) => {
                if let Some(k) = KINDS.iter().position(|&kind| kind == word) {
                    seen[k] += 1;
                }
            }
            Some("f" | "l") => {
                for word in words {
                    for (k, part) in word.split('/').take(3).enumerate() {
                        let Ok(index) = part.parse::<i128>() else {
                            continue; // empty (`1//3`) or malformed: tobj reports the latter
                        };
                        let valid = match index {
                            0 => false,
                            i if i > 0 => i <= totals[k],
                            i => -i <= seen[k],
                        };
                        if !valid {
                            return Err(format!(
                                "line {}: {} index {index} is out of range ({} \"{}\" lines {})",
                                line_index + 1,
                                ["position", "texture coordinate", "normal"][k],
                                if index < 0 { seen[k] } else { totals[k] },
                                KINDS[k],
                                if index < 0 {
                                    "before it"
                                } else {
                                    "in the file"
                                },
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn merge_models(models: &[tobj::Model]) -> Result<MeshData, String> {
    let mut mesh = MeshData::default();
    let all_have_normals = models.iter().all(|m| !m.mesh.normals.is_empty());
    let all_have_uvs = models.iter().all(|m| !m.mesh.texcoords.is_empty());
    let some_have_normals = models.iter().any(|m| !m.mesh.normals.is_empty());
    let some_have_uvs = models.iter().any(|m| !m.mesh.texcoords.is_empty());
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    for model in models {
        let m = &model.mesh;
        let base = mesh.positions.len();
        let count = m.positions.len() / 3;
        if m.positions.len() % 3 != 0
            || (all_have_normals && m.normals.len() != 3 * count)
            || (all_have_uvs && m.texcoords.len() != 2 * count)
        {
            return Err(format!(
                "model \"{}\": vertex attribute arrays have inconsistent lengths",
                model.name
            ));
        }
        let limit = base + count;
        if u32::try_from(limit).is_err() {
            return Err("more vertices than 32-bit indices can address".to_string());
        }
        for (i, p) in m.positions.chunks_exact(3).enumerate() {
            let position = Vec3::new(p[0], p[1], p[2]);
            if !position.is_finite() {
                return Err(format!(
                    "model \"{}\": vertex {i} has a non-finite position {position}",
                    model.name
                ));
            }
            mesh.positions.push(position);
        }
        if all_have_normals {
            for (i, n) in m.normals.chunks_exact(3).enumerate() {
                let normal = Vec3::new(n[0], n[1], n[2]);
                if !normal.is_finite() {
                    return Err(format!(
                        "model \"{}\": vertex {i} has a non-finite normal {normal}",
                        model.name
                    ));
                }
                normals.push(normal);
            }
        }
        if all_have_uvs {
            for (i, t) in m.texcoords.chunks_exact(2).enumerate() {
                let uv = Vec2::new(t[0], t[1]);
                if !uv.is_finite() {
                    return Err(format!(
                        "model \"{}\": vertex {i} has non-finite texture coordinates {uv}",
                        model.name
                    ));
                }
                uvs.push(uv);
            }
        }
        if m.indices.len() % 3 != 0 {
            return Err(format!(
                "model \"{}\": index count {} is not a multiple of 3",
                model.name,
                m.indices.len()
            ));
        }
        for &index in &m.indices {
            if index as usize >= count {
                return Err(format!(
                    "model \"{}\": vertex index {index} is out of range [0, {count})",
                    model.name
                ));
            }
            // Cannot overflow: base + count fits in u32 (checked above).
            mesh.indices.push(base as u32 + index);
        }
    }
    if all_have_normals && !models.is_empty() {
        mesh.normals = Some(normals);
    } else if some_have_normals {
        mesh.warnings
            .push("some models have no normals; ignoring the normals of all".to_string());
    }
    if all_have_uvs && !models.is_empty() {
        mesh.uvs = Some(uvs);
    } else if some_have_uvs {
        mesh.warnings.push(
            "some models have no texture coordinates; ignoring the texture coordinates of all"
                .to_string(),
        );
    }
    Ok(mesh)
}
