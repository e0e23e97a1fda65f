//! Micro-benchmarks of the intersection hot path on the Stanford dragon (100k triangles):
//! PLY load, BVH build, one ray-triangle test, closest-hit and any-hit BVH traversal, and
//! the same traversals of the dragon as one mesh with its leaf triangles copied or indexed.
//!
//! `cargo bench --bench bvh`; rays are fixed (a seeded generator) so runs compare.

use std::path::Path;
use std::sync::Arc;

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec3;
use pbrt_rs::bvh::{Bvh, MeshPrimitive, Primitive, NO_MATERIAL};
use pbrt_rs::geometry::{Ray, Transform};
use pbrt_rs::mesh_io::read_ply;
use pbrt_rs::shapes::{Shape, Triangle, TriangleMesh};

const DRAGON: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/stanford-dragon.ply");
const N_RAYS: usize = 4096;

/// The dragon as a mesh, with its per-vertex normals.
fn dragon_mesh() -> Arc<TriangleMesh> {
    let data = read_ply(Path::new(DRAGON)).expect("dragon PLY");
    Arc::new(TriangleMesh::new(
        &Transform::IDENTITY,
        false,
        data.indices,
        data.positions,
        data.normals,
        None,
        data.uvs,
    ))
}

fn dragon_primitives() -> Vec<Primitive> {
    let mesh = dragon_mesh();
    (0..mesh.triangle_count() as u32)
        .map(|index| Primitive {
            shape: Shape::Triangle(Triangle {
                mesh: mesh.clone(),
                index,
            }),
            material: NO_MATERIAL,
            area_light: None,
        })
        .collect()
}

/// Rays from points around the mesh's bounds towards points inside them (xorshift-seeded).
fn rays(bvh: &Bvh) -> Vec<Ray> {
    let b = bvh.world_bound();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut point = |scale: f32| {
        let c = b.centroid();
        let h = (b.max - b.min) * 0.5 * scale;
        c + h * Vec3::new(2.0 * next() - 1.0, 2.0 * next() - 1.0, 2.0 * next() - 1.0)
    };
    (0..N_RAYS)
        .map(|_| {
            let o = point(2.0);
            let target = point(0.5);
            Ray::new(o, target - o)
        })
        .collect()
}

/// Closest-hit and any-hit traversal benchmarks of `bvh` in group `name`.
fn traversals(c: &mut Criterion, name: &str, bvh: &Bvh, rays: &[Ray]) {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function("closest_hit", |b| {
        b.iter(|| {
            let mut hits = 0;
            for r in rays {
                let mut r = *r;
                hits += bvh.intersect(&mut r).is_some() as u32;
            }
            hits
        })
    });
    g.bench_function("any_hit", |b| {
        b.iter(|| rays.iter().filter(|r| bvh.intersect_p(r)).count())
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    c.bench_function("ply_load_dragon", |b| {
        b.iter(|| read_ply(Path::new(DRAGON)).expect("dragon PLY"))
    });
    let prims = dragon_primitives();
    c.bench_function("bvh_build_dragon", |b| {
        b.iter_batched(
            || prims.clone(),
            |p| Bvh::build(p, 4),
            criterion::BatchSize::LargeInput,
        )
    });
    let bvh = Bvh::build(prims, 4);
    let rays = rays(&bvh);
    traversals(c, "dragon_rays", &bvh, &rays);

    // The leaf layouts of a mesh with per-vertex data: vertex copies, as for meshes under
    // 2^22 triangles, and vertex indices, as for larger ones
    for (name, indexed_min_triangles) in [
        ("dragon_mesh_copied", usize::MAX),
        ("dragon_mesh_indexed", 0),
    ] {
        let meshes = vec![MeshPrimitive {
            mesh: dragon_mesh(),
            material: NO_MATERIAL,
        }];
        let mesh_bvh = Bvh::build_with_layout(Vec::new(), meshes, 4, indexed_min_triangles);
        traversals(c, name, &mesh_bvh, &rays);
    }

    // One ray against one triangle that it hits, through the shape interface
    let tri = &bvh.primitives[0].shape;
    let b0 = tri.world_bound();
    let ray = Ray::new(b0.centroid() + Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
    let probe = (0..bvh.primitives.len())
        .map(|i| &bvh.primitives[i].shape)
        .find(|s| s.intersect_hit(&ray).is_some())
        .unwrap_or(tri);
    c.bench_function("ray_triangle", |b| {
        b.iter(|| black_box(probe).intersect_hit(black_box(&ray)))
    });
}

criterion_group!(dragon, benches);
criterion_main!(dragon);
