//! Timings, not tests: `cargo test --profile ci --test bvh_bench -- --ignored --nocapture`.

mod shapes_common;

use std::time::Instant;

use glam::Vec3;
use pbrt_rs::bvh::{Bvh, Primitive, NO_MATERIAL};
use pbrt_rs::geometry::{Ray, Transform};
use pbrt_rs::shapes::TriangleMesh;
use shapes_common::*;

/// A tessellated sphere of about `2 n^2` triangles.
fn sphere_mesh(n: usize) -> TriangleMesh {
    let mut p = Vec::new();
    for i in 0..=n {
        let theta = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..n {
            let phi = 2.0 * std::f32::consts::PI * j as f32 / n as f32;
            p.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ));
        }
    }
    let mut idx = Vec::new();
    for i in 0..n as u32 {
        for j in 0..n as u32 {
            let (a, b) = (i * n as u32 + j, i * n as u32 + (j + 1) % n as u32);
            let (c, d) = (a + n as u32, b + n as u32);
            idx.extend([a, b, d, a, d, c]);
        }
    }
    TriangleMesh::new(&Transform::IDENTITY, false, idx, p, None, None, None)
}

#[test]
#[ignore]
fn bench_bvh() {
    for n in [224usize, 708] {
        let shapes = mesh_shapes(sphere_mesh(n));
        let count = shapes.len();
        let prims: Vec<Primitive> = shapes
            .into_iter()
            .map(|shape| Primitive {
                shape,
                material: NO_MATERIAL,
                area_light: None,
            })
            .collect();
        let start = Instant::now();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let bvh = pool.install(|| Bvh::build(prims, 4));
        let build = start.elapsed();
        let mut rng = Rng::new(1);
        let rays: Vec<Ray> = (0..1_000_000)
            .map(|_| {
                let o = rng.v3(-0.5, 0.5);
                Ray::new(o, rng.v3(-1.0, 1.0))
            })
            .collect();
        let start = Instant::now();
        let mut hits = 0;
        for r in &rays {
            let mut r = *r;
            hits += bvh.intersect(&mut r).is_some() as usize;
        }
        let closest = start.elapsed();
        let start = Instant::now();
        let mut any = 0;
        for r in &rays {
            any += bvh.intersect_p(r) as usize;
        }
        let shadow = start.elapsed();
        println!(
            "{count} triangles: build {:.3}s (1 thread); closest hit {:.2} Mrays/s ({hits} hits); \
             any hit {:.2} Mrays/s ({any})",
            build.as_secs_f64(),
            rays.len() as f64 / closest.as_secs_f64() / 1e6,
            rays.len() as f64 / shadow.as_secs_f64() / 1e6,
        );
    }
}
