//! BVH tests: closest hit and any hit agree with a brute-force loop over the primitives
//! (proptest), empty scenes, and degenerate input that must build without blowing up.

mod shapes_common;

use std::sync::Arc;

use glam::Vec3;
use pbrt_rs::bvh::{Bvh, MeshPrimitive, Primitive, NO_MATERIAL};
use pbrt_rs::geometry::{Ray, Transform};
use pbrt_rs::shapes::{Shape, Triangle, TriangleMesh};
use proptest::prelude::{prop_assert, prop_assert_eq, proptest, ProptestConfig};
use shapes_common::*;

fn prims(shapes: Vec<Shape>) -> Vec<Primitive> {
    shapes
        .into_iter()
        .map(|shape| Primitive {
            shape,
            material: NO_MATERIAL,
            area_light: None,
        })
        .collect()
}

/// A soup of random triangles plus a few spheres and disks.
fn soup(seed: u64, n: usize, spread: f32) -> Vec<Shape> {
    let mut rng = Rng::new(seed);
    let mut p = Vec::new();
    for _ in 0..n {
        let c = rng.v3(-spread, spread);
        let s = rng.log_range(0.01, 1.0);
        for _ in 0..3 {
            p.push(c + rng.v3(-s, s));
        }
    }
    let idx = (0..3 * n as u32).collect();
    let mut shapes = mesh_shapes(TriangleMesh::new(
        &Transform::IDENTITY,
        false,
        idx,
        p,
        None,
        None,
        None,
    ));
    for i in 0..n / 16 {
        let t = Transform::translate(rng.v3(-spread, spread));
        let r = rng.range(0.05, 0.5);
        if i % 2 == 0 {
            shapes.push(sphere(&t, false, r, -r, r, 360.0));
        } else {
            shapes.push(disk(&t, false, 0.0, r, 0.0, 360.0));
        }
    }
    shapes
}

fn brute_force(bvh: &Bvh, ray: &Ray) -> Option<(f32, u32)> {
    let mut ray = *ray;
    let mut best = None;
    for (i, p) in bvh.primitives.iter().enumerate() {
        if let Some(h) = p.shape.intersect_hit(&ray) {
            ray.t_max = h.t;
            best = Some((h.t, i as u32));
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn bvh_matches_brute_force(seed in 0u64..1_000_000, n in 1usize..400,
                               max_prims in 1usize..8, spread in 0.1f32..10.0) {
        let bvh = Bvh::build(prims(soup(seed, n, spread)), max_prims);
        prop_assert_eq!(bvh.primitives.len(), n + n / 16);
        let mut rng = Rng::new(seed ^ 0xabcd);
        for k in 0..300 {
            let o = rng.v3(-2.0 * spread, 2.0 * spread);
            let d = if k % 3 == 0 {
                // Axis-aligned directions exercise the infinite inverse-direction path
                let mut d = Vec3::ZERO;
                d[k % 9 / 3] = if rng.f() < 0.5 { -1.0 } else { 1.0 };
                d
            } else {
                rng.v3(-spread, spread) - o
            };
            let mut ray = Ray::new(o, d);
            if k % 5 == 0 {
                ray.t_max = rng.range(0.0, 2.0);
            }
            let expected = brute_force(&bvh, &ray);
            let mut r = ray;
            let got = bvh.intersect(&mut r);
            prop_assert_eq!(bvh.intersect_p(&ray), expected.is_some());
            match (expected, got) {
                (None, None) => prop_assert_eq!(r.t_max, ray.t_max),
                (Some((t, prim)), Some(si)) => {
                    prop_assert_eq!(r.t_max, t);
                    // Exact ties between primitives may resolve either way
                    if si.prim != prim {
                        let other = bvh.primitives[si.prim as usize].shape.intersect_hit(&ray);
                        prop_assert_eq!(other.map(|h| h.t), Some(t));
                    }
                    let hit_shape = &bvh.primitives[si.prim as usize].shape;
                    let (_, direct) = hit_shape.intersect(&ray).unwrap();
                    prop_assert_eq!(direct.it.p, si.it.p);
                }
                (e, g) => prop_assert!(false, "brute force {:?}, bvh {:?}", e, g.map(|s| s.prim)),
            }
        }
    }
}

/// A mesh stored whole (no primitive per triangle) gives the same hits as its triangles one
/// by one, under the ids `build_with_meshes` documents, and its material.
#[test]
fn whole_meshes_match_triangles_one_by_one() {
    for seed in 0..12u64 {
        let n = 50 + 37 * seed as usize;
        let shapes = soup(seed, n, 3.0);
        let Shape::Triangle(first) = &shapes[0] else {
            unreachable!("the soup starts with its triangles")
        };
        let mesh = first.mesh.clone();
        let one_by_one = Bvh::build(prims(shapes.clone()), 4);
        let others: Vec<Primitive> = shapes[n..]
            .iter()
            .map(|shape| Primitive {
                shape: shape.clone(),
                material: 3,
                area_light: None,
            })
            .collect();
        let n_others = others.len() as u32;
        let meshes = vec![MeshPrimitive { mesh, material: 7 }];
        let whole = Bvh::build_with_meshes(others, meshes, 4);
        // Ids in `whole`: the other shapes, then the triangles
        let to_one_by_one = |id: u32| {
            if id < n_others {
                n as u32 + id
            } else {
                id - n_others
            }
        };
        let mut rng = Rng::new(seed);
        for _ in 0..400 {
            let o = rng.v3(-6.0, 6.0);
            let ray = Ray::new(o, rng.v3(-3.0, 3.0) - o);
            let (mut r1, mut r2) = (ray, ray);
            let a = one_by_one.intersect(&mut r1);
            let b = whole.intersect(&mut r2);
            assert_eq!(r1.t_max, r2.t_max);
            assert_eq!(one_by_one.intersect_p(&ray), whole.intersect_p(&ray));
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert_eq!(a.it.p, b.it.p);
                    assert_eq!(a.shading.n, b.shading.n);
                    if to_one_by_one(b.prim) == a.prim {
                        let expected = if b.prim < n_others { 3 } else { 7 };
                        assert_eq!(whole.material(b.prim), expected);
                    }
                }
                (a, b) => panic!(
                    "one by one {:?}, whole {:?}",
                    a.map(|s| s.prim),
                    b.map(|s| s.prim)
                ),
            }
        }
    }
}

/// A random triangle soup as a mesh (no other shapes), optionally with uvs, reverse
/// orientation and one zero-area triangle.
fn soup_mesh(seed: u64, n: usize, uv: bool, reverse: bool, degenerate: bool) -> TriangleMesh {
    let mut rng = Rng::new(seed);
    let mut p = Vec::new();
    for _ in 0..n {
        let c = rng.v3(-3.0, 3.0);
        let s = rng.log_range(0.01, 1.0);
        for _ in 0..3 {
            p.push(c + rng.v3(-s, s));
        }
    }
    if degenerate {
        p[1] = p[0];
    }
    let uv = uv.then(|| {
        (0..p.len())
            .map(|_| glam::Vec2::new(rng.f(), rng.f()))
            .collect()
    });
    let idx = (0..3 * n as u32).collect();
    TriangleMesh::new(&Transform::IDENTITY, reverse, idx, p, None, None, uv)
}

/// A whole mesh without per-vertex data that the BVH alone holds gives up its vertex arrays
/// (the BVH's copy serves its hits), and every hit's interaction is still exactly that of
/// the triangle's own; a mesh with uvs, a shared mesh and a mesh with a triangle the groups
/// cannot hold keep theirs.
#[test]
fn meshes_held_only_by_the_bvh_give_up_their_vertices() {
    let cases = [
        // (uv, reverse, degenerate, shared, expect shed)
        (false, false, false, false, true),
        (false, true, false, false, true),
        (true, false, false, false, false),
        (false, false, false, true, false),
        (false, false, true, false, false),
    ];
    for (seed, &(uv, reverse, degenerate, shared, shed)) in cases.iter().enumerate() {
        let n = 300;
        let reference = Arc::new(soup_mesh(seed as u64, n, uv, reverse, degenerate));
        let mesh = Arc::new(soup_mesh(seed as u64, n, uv, reverse, degenerate));
        let keep = shared.then(|| mesh.clone());
        let meshes = vec![MeshPrimitive { mesh, material: 2 }];
        let bvh = Bvh::build_with_meshes(Vec::new(), meshes, 4);
        drop(keep);
        let left = &bvh.meshes[0].mesh;
        assert_eq!(left.p.is_empty(), shed, "case {seed}");
        assert_eq!(left.indices.is_empty(), shed, "case {seed}");
        let mut rng = Rng::new(seed as u64 + 100);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = rng.v3(-6.0, 6.0);
            let ray = Ray::new(o, rng.v3(-3.0, 3.0) - o);
            let mut r = ray;
            let Some(si) = bvh.intersect(&mut r) else {
                continue;
            };
            hits += 1;
            let t = Triangle {
                mesh: reference.clone(),
                index: si.prim,
            };
            let hit = t
                .intersect_hit(&ray)
                .expect("the triangle hit is a hit of its own");
            assert_eq!(hit.t, r.t_max);
            let mut expected = t.interaction(&ray, &hit);
            expected.prim = si.prim;
            // The hit carries the mesh's material
            expected.material = 2;
            assert_eq!(si, expected, "case {seed}");
            assert_eq!(bvh.material(si.prim), 2);
        }
        assert!(hits > 200, "case {seed}: only {hits} hits");
    }
}

#[test]
fn empty_bvh() {
    let bvh = Bvh::build(Vec::new(), 4);
    let mut ray = Ray::new(Vec3::ZERO, Vec3::X);
    assert!(bvh.intersect(&mut ray).is_none());
    assert!(!bvh.intersect_p(&ray));
    assert!(bvh.world_bound().is_empty());
}

#[test]
fn single_primitive_and_bounds() {
    let s = sphere(
        &Transform::translate(Vec3::X * 3.0),
        false,
        1.0,
        -1.0,
        1.0,
        360.0,
    );
    let bvh = Bvh::build(prims(vec![s]), 4);
    let b = bvh.world_bound();
    assert!((b.min - Vec3::new(2.0, -1.0, -1.0)).length() < 1e-5);
    let mut ray = Ray::new(Vec3::ZERO, Vec3::X);
    let si = bvh.intersect(&mut ray).expect("hit");
    assert_eq!(si.prim, 0);
    assert!((ray.t_max - 2.0).abs() < 1e-5);
}

#[test]
fn rays_with_nan_directions_hit_nothing() {
    // A root that is a leaf (two triangles, tested four at a time) and one that is not
    for n in [2, 400] {
        let shapes = soup(7, n, 1.0);
        let triangles = shapes
            .into_iter()
            .filter(|s| matches!(s, Shape::Triangle(_)))
            .collect();
        let bvh = Bvh::build(prims(triangles), 4);
        for d in [
            Vec3::new(f32::NAN, 0.0, 1.0),
            Vec3::new(0.0, f32::NAN, 0.0),
            Vec3::splat(f32::NAN),
        ] {
            let mut ray = Ray::new(Vec3::new(0.1, 0.2, -5.0), d);
            assert!(bvh.intersect(&mut ray).is_none(), "{n} triangles, {d}");
            assert!(!bvh.intersect_p(&ray), "{n} triangles, {d}");
        }
    }
}

#[test]
fn degenerate_input_builds() {
    // Many coincident triangles (all centroids equal), zero-area ones, and a long line of
    // exponentially spaced triangles (a worst case for SAH depth)
    let mut p = Vec::new();
    for _ in 0..100_000 {
        p.extend([Vec3::ZERO, Vec3::X, Vec3::Y]);
    }
    for i in 0..10_000 {
        let c = Vec3::splat(i as f32 * 0.01);
        p.extend([c, c, c + Vec3::X]);
    }
    for i in 0..120 {
        let c = Vec3::X * 1.3f32.powi(i);
        let w = 1e-2 * c.x;
        p.extend([c, c + Vec3::Y * w, c + Vec3::Z * w]);
    }
    let idx = (0..p.len() as u32).collect();
    let mesh = Arc::new(TriangleMesh::new(
        &Transform::IDENTITY,
        false,
        idx,
        p,
        None,
        None,
        None,
    ));
    let shapes: Vec<Shape> = (0..mesh.triangle_count() as u32)
        .map(|index| {
            Shape::Triangle(Triangle {
                mesh: mesh.clone(),
                index,
            })
        })
        .collect();
    let n = shapes.len();
    let bvh = Bvh::build(prims(shapes), 4);
    assert_eq!(bvh.primitives.len(), n);
    let mut ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
    let si = bvh.intersect(&mut ray).expect("hit");
    assert!((ray.t_max - 1.0).abs() < 1e-6 && si.it.n.is_finite());
    let c = 1.3f32.powi(100);
    let far = Ray::new(Vec3::new(1.1 * c, 2e-3 * c, 2e-3 * c), -Vec3::X);
    let brute = bvh
        .primitives
        .iter()
        .filter(|p| p.shape.intersect_p(&far))
        .count();
    assert!(brute > 0, "brute force misses too");
    assert!(bvh.intersect_p(&far));
}

#[test]
fn build_is_deterministic() {
    let shapes = soup(7, 100_000, 50.0);
    let a = Bvh::build(prims(shapes.clone()), 4);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| Bvh::build(prims(shapes), 4));
    let key = |bvh: &Bvh| -> Vec<[f32; 3]> {
        bvh.primitives
            .iter()
            .map(|p| p.shape.world_bound().min.to_array())
            .collect()
    };
    assert_eq!(key(&a), key(&b));
}
