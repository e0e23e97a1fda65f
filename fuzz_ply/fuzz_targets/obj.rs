//! Fuzz target: `read_obj_bytes` (tobj underneath) must never panic.
//!
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run obj -- -max_total_time=120` from `fuzz_ply/`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pbrt_rs::mesh_io::read_obj_bytes;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_obj_bytes(data, std::path::Path::new("fuzz.obj")) {
        let n = mesh.positions.len();
        assert_eq!(mesh.indices.len() % 3, 0);
        assert!(mesh.indices.iter().all(|&i| (i as usize) < n));
    }
});
