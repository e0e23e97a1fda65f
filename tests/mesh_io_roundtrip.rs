//! Property test: random meshes written as ASCII, little- and big-endian PLY with random index
//! types load back to the same positions and the triangles pbrt-v3 would make.

use std::path::Path;

use glam::Vec3;
use pbrt_rs::mesh_io::read_ply_bytes;
use proptest::prelude::*;

/// (PLY type name, byte size) of index list items.
const INDEX_TYPES: [(&str, usize); 4] = [("int", 4), ("uint", 4), ("ushort", 2), ("int32", 4)];

fn write_ply(
    format: u8,
    positions: &[Vec3],
    faces: &[Vec<u16>],
    (index_type, index_size): (&str, usize),
) -> Vec<u8> {
    let name = ["ascii", "binary_little_endian", "binary_big_endian"][format as usize];
    let mut out = format!(
        "ply\nformat {name} 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar flags\nelement face {}\n\
         property list uchar {index_type} vertex_indices\nend_header\n",
        positions.len(),
        faces.len()
    )
    .into_bytes();
    let big = format == 2;
    let put_u = |out: &mut Vec<u8>, v: u32, size: usize| {
        let bytes = if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        if size == 2 {
            let b = if big { &bytes[2..] } else { &bytes[..2] };
            out.extend_from_slice(b);
        } else {
            out.extend_from_slice(&bytes);
        }
    };
    for p in positions {
        if format == 0 {
            // `{:?}` prints f32 exactly (shortest round-trip form).
            out.extend(format!("{:?} {:?} {:?} 1\n", p.x, p.y, p.z).bytes());
        } else {
            for c in p.to_array() {
                put_u(&mut out, c.to_bits(), 4);
            }
            out.push(1);
        }
    }
    for face in faces {
        if format == 0 {
            let items: Vec<String> = face.iter().map(u16::to_string).collect();
            out.extend(format!("{} {}\n", face.len(), items.join(" ")).bytes());
        } else {
            out.push(face.len() as u8);
            for &i in face {
                put_u(&mut out, u32::from(i), index_size);
            }
        }
    }
    out
}

fn mesh_strategy() -> impl Strategy<Value = (Vec<Vec3>, Vec<Vec<u16>>)> {
    prop::collection::vec(prop::array::uniform3(-1.0e6f32..1.0e6), 1..40).prop_flat_map(
        |positions| {
            let n = positions.len() as u16;
            let face = prop::collection::vec(0..n, 0..7);
            (
                Just(positions.into_iter().map(Vec3::from_array).collect()),
                prop::collection::vec(face, 1..30),
            )
        },
    )
}

proptest! {
    #[test]
    fn written_meshes_read_back(
        (positions, faces) in mesh_strategy(),
        format in 0u8..3,
        index_type in 0usize..4,
    ) {
        let bytes = write_ply(format, &positions, &faces, INDEX_TYPES[index_type]);
        let mesh = read_ply_bytes(&bytes, Path::new("roundtrip.ply"))
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&mesh.positions, &positions);
        let mut expected = Vec::new();
        let mut skipped = 0;
        for f in &faces {
            let f: Vec<u32> = f.iter().map(|&i| u32::from(i)).collect();
            match f.len() {
                3 => expected.extend_from_slice(&f),
                4 => expected.extend_from_slice(&[f[0], f[1], f[2], f[3], f[0], f[2]]),
                _ => skipped += 1,
            }
        }
        prop_assert_eq!(&mesh.indices, &expected);
        prop_assert_eq!(mesh.warnings.len(), usize::from(skipped > 0));
    }

    #[test]
    fn arbitrary_bytes_after_a_valid_header_never_panic(
        body in prop::collection::vec(any::<u8>(), 0..200),
        format in 0u8..3,
    ) {
        let mut bytes = write_ply(format, &[Vec3::ZERO; 3], &[vec![0, 1, 2]], ("int", 4));
        let header_end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        bytes.truncate(header_end);
        bytes.extend_from_slice(&body);
        let _ = read_ply_bytes(&bytes, Path::new("noise.ply"));
    }
}
