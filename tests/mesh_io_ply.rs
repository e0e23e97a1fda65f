//! PLY loader tests: small files written here in every format, and hostile inputs that must
//! fail with a clear message (never a panic or a huge allocation).

use std::path::Path;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};
use pbrt_rs::mesh_io::{read_ply, read_ply_bytes, MeshData, MeshError};

#[derive(Clone, Copy)]
enum Endian {
    Little,
    Big,
}

/// A typed value for a binary body.
#[derive(Clone, Copy)]
enum V {
    I8(i8),
    U8(u8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    F32(f32),
    F64(f64),
}

fn binary(header_lines: &[&str], endian: Endian, values: &[V]) -> Vec<u8> {
    let format = match endian {
        Endian::Little => "binary_little_endian",
        Endian::Big => "binary_big_endian",
    };
    let mut bytes = format!(
        "ply\nformat {format} 1.0\n{}\nend_header\n",
        header_lines.join("\n")
    )
    .into_bytes();
    macro_rules! put {
        ($x:expr) => {
            match endian {
                Endian::Little => bytes.extend_from_slice(&$x.to_le_bytes()),
                Endian::Big => bytes.extend_from_slice(&$x.to_be_bytes()),
            }
        };
    }
    for value in values {
        match *value {
            V::I8(x) => put!(x),
            V::U8(x) => put!(x),
            V::I16(x) => put!(x),
            V::U16(x) => put!(x),
            V::I32(x) => put!(x),
            V::U32(x) => put!(x),
            V::F32(x) => put!(x),
            V::F64(x) => put!(x),
        }
    }
    bytes
}

fn ascii(header_lines: &[&str], body: &str) -> Vec<u8> {
    format!(
        "ply\nformat ascii 1.0\n{}\nend_header\n{body}",
        header_lines.join("\n")
    )
    .into_bytes()
}

fn load(bytes: &[u8]) -> MeshData {
    match read_ply_bytes(bytes, Path::new("test.ply")) {
        Ok(mesh) => mesh,
        Err(err) => panic!("expected a mesh, got error: {err}"),
    }
}

/// Loads `bytes`, expecting an error whose message contains every one of `needles`; also
/// checks that it failed quickly.
fn load_err(bytes: &[u8], needles: &[&str]) -> MeshError {
    let start = Instant::now();
    let result = read_ply_bytes(bytes, Path::new("bad.ply"));
    let elapsed = start.elapsed();
    let err = match result {
        Ok(mesh) => panic!(
            "expected an error, got a mesh with {} vertices",
            mesh.positions.len()
        ),
        Err(err) => err,
    };
    let text = err.to_string();
    assert!(text.starts_with("bad.ply: "), "{text}");
    for needle in needles {
        assert!(text.contains(needle), "message {text:?} lacks {needle:?}");
    }
    assert!(elapsed < Duration::from_secs(1), "took {elapsed:?}: {text}");
    err
}

const SQUARE_VERTS: &str = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";

fn square_positions() -> Vec<Vec3> {
    vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ]
}

// ---------------------------------------------------------------------------------------------
// Valid files

#[test]
fn ascii_triangles_and_quad_split_like_pbrt_v3() {
    let bytes = ascii(
        &[
            "comment made by a test",
            "obj_info nothing to see",
            "element vertex 4",
            "property float x",
            "property float y",
            "property float z",
            "element face 2",
            "property list uchar int vertex_indices",
        ],
        &format!("{SQUARE_VERTS}3 0 1 2\n4 0 1 2 3\n"),
    );
    let mesh = load(&bytes);
    assert_eq!(mesh.positions, square_positions());
    // The quad (0 1 2 3) becomes (0 1 2) and (3 0 2).
    assert_eq!(mesh.indices, vec![0, 1, 2, 0, 1, 2, 3, 0, 2]);
    assert_eq!(mesh.triangle_count(), 3);
    assert!(mesh.normals.is_none() && mesh.uvs.is_none());
    assert!(mesh.warnings.is_empty());
}

#[test]
fn crlf_header_and_values_split_across_lines() {
    let text = "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty double x\r\n\
                property double y\r\nproperty double z\r\nelement face 1\r\n\
                property list uchar uint vertex_indices\r\nend_header\r\n\
                0 0\r\n0 1 0 0 0\r\n1 0\r\n3 0 1\r\n2";
    let mesh = load(text.as_bytes());
    assert_eq!(mesh.positions.len(), 3);
    assert_eq!(mesh.indices, vec![0, 1, 2]);
}

/// The same mesh with normals, uvs and extra properties of every type, in both endiannesses.
fn every_type_binary(endian: Endian) -> Vec<u8> {
    let header = [
        "comment every scalar type",
        "element vertex 4",
        "property char c8",
        "property float x",
        "property double y",
        "property float32 z",
        "property uchar confidence",
        "property short s16",
        "property ushort u16",
        "property int nx",
        "property uint ny",
        "property int8 nz",
        "property float64 u",
        "property uint8 v",
        "property list ushort int16 vertex_extra",
        "element face 2",
        "property int flags",
        "property list uint uint32 vertex_indices",
        "property list int16 float face_extra",
        "element edge 1",
        "property int vertex1",
        "property uint16 vertex2",
    ];
    let mut values = Vec::new();
    for (i, p) in square_positions().iter().enumerate() {
        let i = i as i32;
        values.extend_from_slice(&[
            V::I8(-1),
            V::F32(p.x),
            V::F64(f64::from(p.y)),
            V::F32(p.z),
            V::U8(200),
            V::I16(-300),
            V::U16(60000),
            V::I32(i),
            V::U32(i as u32 + 10),
            V::I8(-(i as i8)),
            V::F64(0.25 * f64::from(i)),
            V::U8(i as u8 + 100),
            V::U16(2),
            V::I16(7),
            V::I16(8),
        ]);
    }
    // face 0: a triangle; face 1: a quad.
    values.extend_from_slice(&[
        V::I32(5),
        V::U32(3),
        V::U32(0),
        V::U32(1),
        V::U32(2),
        V::I16(0),
    ]);
    values.extend_from_slice(&[V::I32(6), V::U32(4)]);
    values.extend_from_slice(&[V::U32(0), V::U32(1), V::U32(2), V::U32(3)]);
    values.extend_from_slice(&[V::I16(1), V::F32(1.5)]);
    values.extend_from_slice(&[V::I32(0), V::U16(1)]);
    binary(&header, endian, &values)
}

fn check_every_type_mesh(mesh: &MeshData) {
    assert_eq!(mesh.positions, square_positions());
    assert_eq!(mesh.indices, vec![0, 1, 2, 0, 1, 2, 3, 0, 2]);
    let normals = mesh.normals.as_ref().expect("normals");
    assert_eq!(normals[3], Vec3::new(3.0, 13.0, -3.0));
    let uvs = mesh.uvs.as_ref().expect("uvs");
    assert_eq!(uvs[2], Vec2::new(0.5, 102.0));
    assert!(mesh.warnings.is_empty());
}

#[test]
fn binary_little_endian_every_type_and_extra_properties() {
    check_every_type_mesh(&load(&every_type_binary(Endian::Little)));
}

#[test]
fn binary_big_endian_every_type_and_extra_properties() {
    check_every_type_mesh(&load(&every_type_binary(Endian::Big)));
}

#[test]
fn ascii_and_binary_agree() {
    let header = [
        "element vertex 4",
        "property float x",
        "property float y",
        "property float z",
        "property float nx",
        "property float ny",
        "property float nz",
        "element face 2",
        "property list uchar int vertex_indices",
    ];
    let text = ascii(
        &header,
        "0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n3 0 2 3\n",
    );
    let mut values = Vec::new();
    for p in square_positions() {
        values.extend([p.x, p.y, p.z, 0.0, 0.0, 1.0].map(V::F32));
    }
    for tri in [[0, 1, 2], [0, 2, 3]] {
        values.push(V::U8(3));
        values.extend(tri.map(V::I32));
    }
    let a = load(&text);
    for endian in [Endian::Little, Endian::Big] {
        let b = load(&binary(&header, endian, &values));
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.normals, b.normals);
        assert_eq!(a.indices, b.indices);
    }
    assert_eq!(a.normals.unwrap(), vec![Vec3::Z; 4]);
}

#[test]
fn uvs_under_each_naming() {
    for (u, v) in [
        ("u", "v"),
        ("s", "t"),
        ("texture_u", "texture_v"),
        ("texture_s", "texture_t"),
    ] {
        let pu = format!("property float {u}");
        let pv = format!("property float {v}");
        let bytes = ascii(
            &[
                "element vertex 3",
                "property float x",
                "property float y",
                "property float z",
                &pu,
                &pv,
                "element face 1",
                "property list uchar int vertex_indices",
            ],
            "0 0 0 0 0\n1 0 0 1 0\n0 1 0 0.5 1\n3 0 1 2\n",
        );
        let mesh = load(&bytes);
        let uvs = mesh.uvs.unwrap_or_else(|| panic!("no uvs for {u} {v}"));
        assert_eq!(uvs[2], Vec2::new(0.5, 1.0), "{u} {v}");
    }
}

#[test]
fn incomplete_uv_or_normal_sets_are_ignored() {
    let bytes = ascii(
        &[
            "element vertex 3",
            "property float x",
            "property float y",
            "property float z",
            "property float u",
            "property float t",
            "property float nx",
            "property float ny",
            "element face 1",
            "property list uchar int vertex_indices",
        ],
        "0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n",
    );
    let mesh = load(&bytes);
    assert!(mesh.uvs.is_none());
    assert!(mesh.normals.is_none());
}

#[test]
fn other_polygon_sizes_are_skipped_with_a_warning() {
    let bytes = ascii(
        &[
            "element vertex 5",
            "property float x",
            "property float y",
            "property float z",
            "element face 4",
            "property list uchar int vertex_indices",
        ],
        "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 2 0\n5 0 1 2 3 4\n3 0 1 2\n2 0 1\n0\n",
    );
    let mesh = load(&bytes);
    assert_eq!(mesh.indices, vec![0, 1, 2]);
    assert_eq!(mesh.warnings.len(), 1);
    assert!(
        mesh.warnings[0].contains("ignored 3 faces"),
        "{:?}",
        mesh.warnings
    );
}

#[test]
fn vertex_index_name_unknown_elements_and_face_before_vertex() {
    let bytes = ascii(
        &[
            "element material 2",
            "property list uchar float diffuse",
            "property uchar id",
            "element face 1",
            "property uchar flags",
            "property list int uchar vertex_index",
            "property int face_indices",
            "element vertex 3",
            "property float x",
            "property float y",
            "property float z",
            "property float intensity",
            "element edge 0",
            "property int vertex1",
        ],
        "3 0.1 0.2 0.3 7\n0 9\n9 3 2 1 0 12\n0 0 0 1\n1 0 0 1\n0 1 0 1\n",
    );
    let mesh = load(&bytes);
    assert_eq!(mesh.indices, vec![2, 1, 0]);
    assert_eq!(mesh.positions[1], Vec3::X);
}

#[test]
fn float_typed_index_lists_are_accepted_when_whole() {
    let bytes = ascii(
        &[
            "element vertex 3",
            "property float x",
            "property float y",
            "property float z",
            "element face 1",
            "property list uchar float vertex_indices",
        ],
        "0 0 0\n1 0 0\n0 1 0\n3 0 1.0 2e0\n",
    );
    assert_eq!(load(&bytes).indices, vec![0, 1, 2]);
    let bytes = ascii(
        &[
            "element vertex 3",
            "property float x",
            "property float y",
            "property float z",
            "element face 1",
            "property list uchar float vertex_indices",
        ],
        "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
    );
    load_err(
        &bytes,
        &[
            "line 13",
            "expected a whole number in a float value, found 1.5",
        ],
    );
}

#[test]
fn read_ply_reads_a_file_from_disk() {
    let dir = std::env::temp_dir().join(format!("pbrt-rs-mesh-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("square.ply");
    let bytes = ascii(
        &[
            "element vertex 4",
            "property float x",
            "property float y",
            "property float z",
            "element face 1",
            "property list uchar int vertex_indices",
        ],
        &format!("{SQUARE_VERTS}4 0 1 2 3\n"),
    );
    std::fs::write(&path, bytes).unwrap();
    let mesh = read_ply(&path).unwrap();
    assert_eq!(mesh.triangle_count(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------------------------
// Hostile files

const XYZ_FACE: [&str; 5] = [
    "property float x",
    "property float y",
    "property float z",
    "element face 1",
    "property list uchar int vertex_indices",
];

fn with_vertex_count(count: &str) -> Vec<String> {
    let mut lines = vec![format!("element vertex {count}")];
    lines.extend(XYZ_FACE.iter().map(|s| s.to_string()));
    lines
}

fn refs(lines: &[String]) -> Vec<&str> {
    lines.iter().map(String::as_str).collect()
}

#[test]
fn missing_file() {
    let err = read_ply(Path::new("/nonexistent/dir/missing.ply")).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("/nonexistent/dir/missing.ply: cannot read PLY file"),
        "{text}"
    );
}

#[test]
fn four_billion_vertices_binary() {
    let lines = with_vertex_count("4294967295");
    let values = [V::F32(0.0); 9];
    let bytes = binary(&refs(&lines), Endian::Little, &values);
    load_err(
        &bytes,
        &[
            "\"vertex\" claims 4294967295 instances",
            "bytes follow the header",
        ],
    );
}

#[test]
fn four_billion_vertices_ascii() {
    let lines = with_vertex_count("4000000000");
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    load_err(&bytes, &["claims 4000000000 instances"]);
}

#[test]
fn more_vertices_than_u32_indices() {
    let lines = with_vertex_count("5000000000");
    load_err(
        &ascii(&refs(&lines), ""),
        &["more than 32-bit indices can address"],
    );
}

#[test]
fn huge_count_of_a_skipped_element() {
    let mut lines = with_vertex_count("3");
    lines.push("element junk 18446744073709551615".to_string());
    lines.push("property double a".to_string());
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n1\n");
    load_err(&bytes, &["\"junk\" claims 18446744073709551615 instances"]);
}

#[test]
fn huge_count_of_an_element_without_properties_is_instant() {
    let mut lines = with_vertex_count("3");
    lines.insert(0, "element nothing 18446744073709551615".to_string());
    let body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let start = Instant::now();
    assert_eq!(load(&ascii(&refs(&lines), body)).indices, vec![0, 1, 2]);
    let values = triangle_values(V::U8(3), [0, 1, 2]);
    assert_eq!(
        load(&binary(&refs(&lines), Endian::Little, &values)).indices,
        vec![0, 1, 2]
    );
    assert!(start.elapsed() < Duration::from_secs(1));
}

#[test]
fn a_header_of_many_elements_is_parsed_in_linear_time() {
    let mut text = String::from("ply\nformat binary_little_endian 1.0\n");
    for i in 0..200_000 {
        text.push_str(&format!("element e{i} 0\n"));
    }
    text.push_str("end_header\n");
    load_err(text.as_bytes(), &["no \"vertex\" and \"face\" elements"]);
}

#[test]
fn element_count_too_large_or_negative() {
    let lines = with_vertex_count("99999999999999999999999");
    load_err(
        &ascii(&refs(&lines), ""),
        &["line 3", "element count is not a whole number"],
    );
    let lines = with_vertex_count("-3");
    load_err(
        &ascii(&refs(&lines), ""),
        &["line 3", "negative element count"],
    );
}

fn triangle_values(face_count: V, indices: [i32; 3]) -> Vec<V> {
    let mut values: Vec<V> = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .map(V::F32)
        .to_vec();
    values.push(face_count);
    values.extend(indices.map(V::I32));
    values
}

#[test]
fn truncated_binary_body() {
    let lines = with_vertex_count("3");
    let full = binary(
        &refs(&lines),
        Endian::Little,
        &triangle_values(V::U8(3), [0, 1, 2]),
    );
    assert_eq!(load(&full).indices, vec![0, 1, 2]);
    // Cut inside the vertex data: caught by the size check before reading.
    let header_len = full.len() - 36 - 13;
    load_err(
        &full[..header_len + 20],
        &["claims 3 instances", "only 20 bytes follow the header"],
    );
    // Cut inside the index list: caught while reading, with the byte offset.
    let cut = full.len() - 2;
    let offset = full.len() - 4;
    load_err(
        &full[..cut],
        &[
            &format!("byte offset {offset}"),
            "unexpected end of file reading an int value",
        ],
    );
}

#[test]
fn truncated_ascii_body() {
    let lines = with_vertex_count("3");
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 1 0\n3 0 1");
    load_err(
        &bytes,
        &["line 13", "unexpected end of file reading an int value"],
    );
}

#[test]
fn index_out_of_range() {
    let lines = with_vertex_count("3");
    let bytes = binary(
        &refs(&lines),
        Endian::Big,
        &triangle_values(V::U8(3), [0, 1, 3]),
    );
    let offset = bytes.len() - 4;
    load_err(
        &bytes,
        &[
            &format!("byte offset {offset}"),
            "face 0: vertex index 3 is out of range [0, 3)",
        ],
    );
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 1 0\n4 0 1 2 70000\n");
    load_err(
        &bytes,
        &[
            "line 13",
            "face 0: vertex index 70000 is out of range [0, 3)",
        ],
    );
}

#[test]
fn negative_index() {
    let lines = with_vertex_count("3");
    let bytes = binary(
        &refs(&lines),
        Endian::Little,
        &triangle_values(V::U8(3), [0, -1, 2]),
    );
    load_err(&bytes, &["vertex index -1 is out of range"]);
}

#[test]
fn negative_list_count() {
    let mut lines = with_vertex_count("3");
    lines[5] = "property list char int vertex_indices".to_string();
    let bytes = binary(
        &refs(&lines),
        Endian::Little,
        &triangle_values(V::I8(-1), [0, 1, 2]),
    );
    load_err(
        &bytes,
        &["face 0: negative list count -1 for property \"vertex_indices\""],
    );
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 1 0\n-2 0 1 2\n");
    load_err(&bytes, &["line 13", "negative list count -2"]);
}

#[test]
fn huge_list_count_in_a_skipped_polygon() {
    let mut lines = with_vertex_count("3");
    lines[5] = "property list uint int vertex_indices".to_string();
    let bytes = binary(
        &refs(&lines),
        Endian::Little,
        &triangle_values(V::U32(u32::MAX), [0, 1, 2]),
    );
    load_err(
        &bytes,
        &["unexpected end of file: 4294967295 int values need 17179869180 bytes"],
    );
}

#[test]
fn non_finite_coordinates_name_the_vertex() {
    let lines = with_vertex_count("3");
    let bytes = ascii(&refs(&lines), "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
    load_err(
        &bytes,
        &["line 11", "vertex 1 has a non-finite position [NaN, 0, 0]"],
    );
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n");
    load_err(&bytes, &["vertex 2 has a non-finite position"]);
    let mut values = triangle_values(V::U8(3), [0, 1, 2]);
    values[5] = V::F32(f32::INFINITY);
    load_err(
        &binary(&refs(&lines), Endian::Big, &values),
        &["vertex 1 has a non-finite position"],
    );
    // A double too large for f32 becomes infinite and is rejected too.
    let mut lines = with_vertex_count("3");
    lines[1] = "property double x".to_string();
    let bytes = ascii(&refs(&lines), "0 0 0\n1e300 0 0\n0 1 0\n3 0 1 2\n");
    load_err(&bytes, &["vertex 1 has a non-finite position [inf, 0, 0]"]);
    // Normals are checked as well.
    let bytes = ascii(
        &[
            "element vertex 3",
            "property float x",
            "property float y",
            "property float z",
            "property float nx",
            "property float ny",
            "property float nz",
            "element face 1",
            "property list uchar int vertex_indices",
        ],
        "0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 nan 1\n3 0 1 2\n",
    );
    load_err(&bytes, &["line 15", "vertex 2 has a non-finite normal"]);
}

#[test]
fn garbage_and_malformed_headers() {
    let cases: &[(&[u8], &str)] = &[
        (b"", "empty file"),
        (b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR", "not a PLY file"),
        (b"ply\nformat ascii 1.0\nelement vertex 3\n", "without an \"end_header\" line"),
        (b"ply\nelement vertex 3\nend_header\n", "line 3: header has no \"format\" line"),
        (b"ply\nformat xml 1.0\nend_header\n", "line 2: unknown format"),
        (b"ply\nformat ascii\nend_header\n", "line 2: expected \"format"),
        (b"ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", "second \"format\""),
        (b"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "line 3: property before any element"),
        (
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quux x\nend_header\n",
            "line 4: unknown property type \"quux\"",
        ),
        (
            b"ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
            "list count type must be an integer type",
        ),
        (
            b"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar vertex_indices\nend_header\n",
            "expected \"property list",
        ),
        (b"ply\nformat ascii 1.0\nbogus line\nend_header\n", "line 3: unknown header keyword"),
        (b"ply\nformat ascii 1.0\n\xff\xfe\nend_header\n", "line 3: header line is not text"),
        (
            b"ply\nformat ascii 1.0\nelement vertex 1\nelement vertex 1\nend_header\n",
            "element declared twice",
        ),
        (b"ply\nformat ascii 1.0\nend_header\n", "no \"vertex\" and \"face\" elements"),
    ];
    for (bytes, needle) in cases {
        load_err(bytes, &[needle]);
    }
}

#[test]
fn structural_problems() {
    // No x property.
    let bytes = ascii(
        &[
            "element vertex 1",
            "property float y",
            "property float z",
            "element face 1",
            "property list uchar int vertex_indices",
        ],
        "0 0\n0\n",
    );
    load_err(&bytes, &["lacks one of the properties x, y, z"]);
    // No vertex_indices.
    let bytes = ascii(
        &[
            "element vertex 1",
            "property float x",
            "property float y",
            "property float z",
            "element face 1",
            "property list uchar int corners",
        ],
        "0 0 0\n0\n",
    );
    load_err(&bytes, &["no \"vertex_indices\" property"]);
    // Scalar vertex_indices and list x.
    let bytes = ascii(
        &[
            "element vertex 1",
            "property float x",
            "property float y",
            "property float z",
            "element face 1",
            "property int vertex_indices",
        ],
        "0 0 0\n0\n",
    );
    load_err(&bytes, &["expected a list"]);
    let bytes = ascii(
        &[
            "element vertex 1",
            "property list uchar float x",
            "property float y",
            "property float z",
            "element face 1",
            "property list uchar int vertex_indices",
        ],
        "0 0 0\n0\n",
    );
    load_err(&bytes, &["vertex property \"x\" is a list"]);
    // Empty mesh, as pbrt-v3 rejects it.
    let lines = with_vertex_count("0");
    load_err(
        &ascii(&refs(&lines), "0\n"),
        &["the mesh is empty (0 vertices, 1 faces)"],
    );
    // Bad numbers in an ASCII body.
    let lines = with_vertex_count("3");
    let bytes = ascii(&refs(&lines), "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
    load_err(
        &bytes,
        &[
            "line 11",
            "expected a number for a float value, found \"zero\"",
        ],
    );
    let bytes = ascii(&refs(&lines), "0 0 0\n1 0 0\n0 1 0\n3.0 0 1 2\n");
    load_err(
        &bytes,
        &[
            "line 13",
            "expected a whole number for a uchar value, found \"3.0\"",
        ],
    );
}

#[test]
fn long_garbage_tokens_are_shortened_in_messages() {
    let lines = with_vertex_count("3");
    let long = "x".repeat(10_000);
    let bytes = ascii(
        &refs(&lines),
        &format!("0 0 0\n{long} 0 0\n0 1 0\n3 0 1 2\n"),
    );
    let err = load_err(&bytes, &["expected a number"]);
    assert!(err.message.len() < 200, "{}", err.message);
}

#[test]
fn checked_in_data_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mesh");
    let ascii = read_ply(&dir.join("square_ascii.ply")).unwrap();
    assert_eq!(ascii.positions, square_positions());
    assert_eq!(ascii.indices, vec![0, 1, 2, 0, 1, 2, 3, 0, 2]);
    assert_eq!(ascii.uvs.as_ref().unwrap()[2], Vec2::ONE);
    for name in ["square_binary_le.ply", "square_binary_be.ply"] {
        let mesh = read_ply(&dir.join(name)).unwrap();
        assert_eq!(mesh.positions, square_positions(), "{name}");
        assert_eq!(mesh.indices, ascii.indices, "{name}");
        assert_eq!(mesh.normals.unwrap(), vec![Vec3::Z; 4], "{name}");
    }
    let obj = pbrt_rs::mesh_io::read_obj(&dir.join("quad.obj")).unwrap();
    assert_eq!(obj.triangle_count(), 2);
}
