//! Loads the Stanford meshes from the repository's `scenes/` directory and checks their
//! counts. Each test prints a note and passes when its file is absent, so a checkout without
//! the large meshes still tests cleanly.

use std::path::PathBuf;
use std::time::Instant;

use pbrt_rs::mesh_io::{read_ply, MeshData};

fn scene_mesh(name: &str) -> Option<MeshData> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    if !path.exists() {
        eprintln!("note: {} is absent; skipping", path.display());
        return None;
    }
    let start = Instant::now();
    let mesh = read_ply(&path).unwrap_or_else(|err| panic!("{err}"));
    eprintln!("{name}: loaded in {:?}", start.elapsed());
    Some(mesh)
}

fn check_valid(mesh: &MeshData) {
    assert_eq!(mesh.indices.len() % 3, 0);
    let n = mesh.positions.len() as u32;
    assert!(mesh.indices.iter().all(|&i| i < n));
    assert!(mesh.positions.iter().all(|p| p.is_finite()));
    assert!(mesh.warnings.is_empty(), "{:?}", mesh.warnings);
}

#[test]
fn stanford_dragon_binary_with_normals() {
    let Some(mesh) = scene_mesh("stanford-dragon.ply") else {
        return;
    };
    assert_eq!(mesh.positions.len(), 50_000);
    assert_eq!(mesh.triangle_count(), 100_000);
    assert_eq!(mesh.normals.as_ref().map(Vec::len), Some(50_000));
    assert!(mesh.uvs.is_none());
    check_valid(&mesh);
}

#[test]
fn stanford_bunny_ascii() {
    let Some(mesh) = scene_mesh("stanford-bunny.ply") else {
        return;
    };
    assert_eq!(mesh.positions.len(), 35_947);
    assert_eq!(mesh.triangle_count(), 69_451);
    assert!(mesh.normals.is_none() && mesh.uvs.is_none());
    check_valid(&mesh);
    // First vertex of the file: -0.0378297 0.12794 0.00447467.
    assert_eq!(
        mesh.positions[0],
        glam::Vec3::new(-0.0378297, 0.12794, 0.00447467)
    );
}

#[test]
fn dragon_remeshed_mini() {
    let Some(mesh) = scene_mesh("dragon_remeshed_mini.ply") else {
        return;
    };
    assert_eq!(mesh.positions.len(), 49_994);
    assert_eq!(mesh.triangle_count(), 100_000);
    assert!(mesh.normals.is_none());
    check_valid(&mesh);
}

/// Timing printout, not an assertion: `cargo test --profile ci --test mesh_io_scenes -- --ignored
/// --nocapture`.
#[test]
#[ignore]
fn print_load_timings() {
    for name in [
        "stanford-dragon.ply",
        "stanford-bunny.ply",
        "dragon_remeshed_mini.ply",
    ] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name);
        let Ok(bytes) = std::fs::read(&path) else {
            eprintln!("note: {} is absent; skipping", path.display());
            continue;
        };
        let runs = 20;
        let mut best = f64::INFINITY;
        for _ in 0..runs {
            let start = Instant::now();
            let mesh = pbrt_rs::mesh_io::read_ply_bytes(&bytes, &path).unwrap();
            best = best.min(start.elapsed().as_secs_f64());
            std::hint::black_box(mesh);
        }
        eprintln!(
            "{name}: best of {runs} parses from memory: {:.2} ms",
            best * 1e3
        );
    }
}
