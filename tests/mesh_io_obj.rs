//! OBJ loader tests (through tobj): merging models, triangulation, attributes, bad files.

use std::path::Path;

use glam::{Vec2, Vec3};
use pbrt_rs::mesh_io::{read_obj, read_obj_bytes, MeshData, MeshError};

fn load(text: &str) -> MeshData {
    read_obj_bytes(text.as_bytes(), Path::new("test.obj")).unwrap_or_else(|err| panic!("{err}"))
}

fn load_err(text: &[u8]) -> MeshError {
    match read_obj_bytes(text, Path::new("bad.obj")) {
        Ok(mesh) => panic!("expected an error, got {} vertices", mesh.positions.len()),
        Err(err) => err,
    }
}

#[test]
fn two_models_are_merged_and_quads_triangulated() {
    let mesh = load(
        "o first\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n\
         o second\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 5 6 7\n",
    );
    assert_eq!(mesh.positions.len(), 7);
    assert_eq!(mesh.triangle_count(), 3);
    assert!(mesh
        .indices
        .iter()
        .all(|&i| (i as usize) < mesh.positions.len()));
    // The second model's triangle refers to its own vertices after the merge.
    let last = &mesh.indices[6..9];
    let zs: Vec<f32> = last.iter().map(|&i| mesh.positions[i as usize].z).collect();
    assert_eq!(zs, vec![1.0, 1.0, 1.0]);
    assert!(mesh.normals.is_none() && mesh.uvs.is_none());
}

#[test]
fn normals_and_uvs_are_kept() {
    let mesh = load(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n\
         f 1/1/1 2/2/1 3/3/1\n",
    );
    assert_eq!(mesh.normals.as_deref(), Some(&[Vec3::Z; 3][..]));
    let uvs = mesh.uvs.unwrap();
    assert_eq!(uvs.len(), 3);
    assert!(uvs.contains(&Vec2::new(0.0, 1.0)));
}

#[test]
fn normals_missing_in_one_model_are_dropped_with_a_warning() {
    let mesh = load(
        "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n\
         o b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 4 5 6\n",
    );
    assert!(mesh.normals.is_none());
    assert_eq!(mesh.warnings.len(), 1, "{:?}", mesh.warnings);
}

#[test]
fn read_obj_from_disk_and_missing_file() {
    let dir = std::env::temp_dir().join(format!("pbrt-rs-mesh-io-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tri.obj");
    std::fs::write(
        &path,
        "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    assert_eq!(read_obj(&path).unwrap().triangle_count(), 1);
    std::fs::remove_dir_all(&dir).ok();

    let err = read_obj(Path::new("/nonexistent/missing.obj")).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("/nonexistent/missing.obj: cannot read OBJ file"),
        "{err}"
    );
}

#[test]
fn bad_obj_files_are_errors() {
    let err = load_err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    assert_eq!(
        err.message,
        "line 4: position index 9 is out of range (3 \"v\" lines in the file)"
    );
    let err = load_err(b"v 0 0 0\nf -2 1 1\nv 1 0 0\n");
    assert!(
        err.message.starts_with("line 2: position index -2"),
        "{err}"
    );
    let err = load_err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    assert!(err.message.starts_with("line 4: position index 0"), "{err}");
    let err = load_err(b"v 0 zero 0\n");
    assert!(err.message.contains("position parse error"), "{err}");
    let err = load_err(b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n");
    assert!(
        err.message.contains("vertex 2 has a non-finite position"),
        "{err}"
    );
    let err = load_err(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 3\n");
    assert!(err.message.starts_with("invalid OBJ file"), "{err}");
}

/// Found by fuzzing: tobj overflowed computing `vt * 2` for a relative texture coordinate
/// index reaching before the first `vt` line.
#[test]
fn fuzz_regression_relative_texcoord_index_before_start() {
    let err = load_err(
        b"v 0 0 0\nv 1 0 0\nv 1 1 0 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\n\
          f 1/-11 1\nvn 0 0 1\nf 1/1 4/ 01\n",
    );
    assert_eq!(
        err.message,
        "line 9: texture coordinate index -11 is out of range (4 \"vt\" lines before it)"
    );
    let err = load_err(b"v 0 0 0\nvn 0 0 1\nf 1//-9223372036854775808 1 1\n");
    assert!(err.message.starts_with("line 3: normal index"), "{err}");
}

#[test]
fn empty_and_binary_garbage_do_not_panic() {
    let mesh = load("");
    assert!(mesh.positions.is_empty() && mesh.indices.is_empty());
    let _ = read_obj_bytes(
        b"\x00\xff\xfe garbage \x80\n f -5 -6 -7\n",
        Path::new("g.obj"),
    );
    let _ = read_obj_bytes(b"f 0 0 0\nf -1 -1 -1\n", Path::new("g.obj"));
}
