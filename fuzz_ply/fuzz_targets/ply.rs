//! Fuzz target: `read_ply_bytes` must never panic, and what it accepts must satisfy the
//! `MeshData` invariants.
//!
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run --fuzz-dir . ply corpus/ply seeds/ply seeds/ply-min -- -max_total_time=300`
//! from `fuzz_ply/` (`--fuzz-dir .`, or cargo-fuzz picks the parser's `fuzz/`). `seeds/ply` are
//! small hand-made and cut-down real meshes; `seeds/ply-min` the `cargo fuzz cmin` corpus.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pbrt_rs::mesh_io::read_ply_bytes;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_ply_bytes(data, std::path::Path::new("fuzz.ply")) {
        let n = mesh.positions.len();
        assert_eq!(mesh.indices.len() % 3, 0);
        assert!(mesh.indices.iter().all(|&i| (i as usize) < n));
        assert!(mesh.positions.iter().all(|p| p.is_finite()));
        if let Some(normals) = &mesh.normals {
            assert_eq!(normals.len(), n);
        }
        if let Some(uvs) = &mesh.uvs {
            assert_eq!(uvs.len(), n);
        }
    }
});
