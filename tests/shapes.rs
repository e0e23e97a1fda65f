//! Shape tests after pbrt-v3's `tests/shapes.cpp`: no self-intersection after `spawn_ray`,
//! watertight meshes, degenerate input, pbrt-v3's normal orientation rules, and area /
//! solid-angle sampling checked against the pdfs (chi-square, Sidak-corrected).

mod shapes_common;

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use pbrt_rs::geometry::{coordinate_system, Ray, Transform};
use pbrt_rs::interaction::Interaction;
use pbrt_rs::shapes::{Shape, TriangleMesh};
use shapes_common::*;

/// A random shape at a random scale in [1e-4, 1e4] and translation, with its scale.
fn random_shape(rng: &mut Rng, kind: u32) -> (Shape, f32, Vec3) {
    let s = rng.log_range(1e-4, 1e4);
    let tr = rng.v3(-1.0, 1.0) * s * rng.range(0.0, 10.0);
    match kind {
        0 => {
            let p = [tr + rng.v3(-s, s), tr + rng.v3(-s, s), tr + rng.v3(-s, s)];
            (triangle(&Transform::IDENTITY, false, p), s, tr)
        }
        1 => {
            let t = random_transform(rng, 1.0, tr);
            (sphere(&t, false, s, -s, s, 360.0), s, tr)
        }
        _ => {
            // A partial sphere: its convex-hull argument no longer holds, so only the
            // outgoing-hemisphere rays of the hit point's own tangent plane are tested
            let t = random_transform(rng, 1.0, tr);
            (
                sphere(&t, false, s, rng.range(-s, 0.0), rng.range(0.0, s), 360.0),
                s,
                tr,
            )
        }
    }
}

#[test]
fn reintersection_after_spawn_ray() {
    let rays = spawned_rays_never_rehit(1, 3000);
    assert!(rays > 50_000, "{rays}");
}

/// Issue 6's property at scale: a million rays spawned from random points on random triangles
/// and spheres, at scales 1e-4..1e4, never re-hit the surface they leave.
#[test]
fn a_million_spawned_rays_never_rehit() {
    let rays = spawned_rays_never_rehit(7, 48_000);
    assert!(rays >= 1_000_000, "{rays}");
}

/// Hits random shapes with random rays and spawns 50 rays from each hit to the outer side;
/// returns how many were spawned.
fn spawned_rays_never_rehit(seed: u64, shapes: usize) -> usize {
    let mut rng = Rng::new(seed);
    let mut hits = 0;
    for i in 0..shapes as u32 {
        let kind = i % 2;
        let (shape, s, tr) = random_shape(&mut rng, kind);
        // A ray from a random point around the shape towards a random point near it
        let o = tr + rng.v3(-1.0, 1.0) * s * 4.0;
        let target = tr + rng.v3(-1.0, 1.0) * s;
        let ray = Ray::new(o, target - o);
        let Some((_, si)) = shape.intersect(&ray) else {
            continue;
        };
        hits += 1;
        assert!(si.it.p.is_finite() && si.it.n.is_finite());
        for _ in 0..50 {
            // A random direction on the outer side of the surface
            let w = pbrt_rs::sampling::uniform_sample_sphere(rng.u2());
            let w = pbrt_rs::geometry::face_forward(w, si.it.n);
            let r_out = si.spawn_ray(w);
            assert!(
                !shape.intersect_p(&r_out),
                "re-hit: kind {kind} scale {s} p {} n {} w {w}",
                si.it.p,
                si.it.n
            );
        }
    }
    hits * 50
}

#[test]
fn spawn_ray_to_is_not_blocked_by_its_end_surfaces() {
    let mut rng = Rng::new(2);
    let mut tested = 0;
    for i in 0..2000 {
        let s = rng.log_range(1e-4, 1e4);
        let tr = rng.v3(-1.0, 1.0) * s * rng.range(0.0, 10.0);
        let (a, b) = if i % 2 == 0 {
            // Two triangles facing each other
            let h = s * rng.range(0.01, 2.0);
            let pa = [
                tr + Vec3::new(-s, -s, 0.0),
                tr + Vec3::new(s, -s, 0.0),
                tr + Vec3::new(0.0, s, 0.0),
            ];
            let pb = [
                tr + Vec3::new(-s, -s, h),
                tr + Vec3::new(0.0, s, h),
                tr + Vec3::new(s, -s, h),
            ];
            (
                triangle(&Transform::IDENTITY, false, pa),
                triangle(&Transform::IDENTITY, false, pb),
            )
        } else {
            let d = rng.v3(-1.0, 1.0).normalize() * s * rng.range(2.1, 5.0);
            (
                sphere(&random_transform(&mut rng, 1.0, tr), false, s, -s, s, 360.0),
                sphere(
                    &random_transform(&mut rng, 1.0, tr + d),
                    false,
                    s,
                    -s,
                    s,
                    360.0,
                ),
            )
        };
        let (ia, _) = a.sample_area(rng.u2());
        let Some((ib, _)) = b.sample(&ia, rng.u2()) else {
            continue;
        };
        // Only pairs that see each other across the gap
        if (ib.p - ia.p).dot(ia.n) <= 0.0 || (ia.p - ib.p).dot(ib.n) <= 0.0 {
            continue;
        }
        tested += 1;
        let r = ia.spawn_ray_to(&ib);
        assert!(!a.intersect_p(&r), "blocked by start: scale {s}");
        assert!(!b.intersect_p(&r), "blocked by end: scale {s}");
        let r = ib.spawn_ray_to(&ia);
        assert!(!a.intersect_p(&r) && !b.intersect_p(&r));
    }
    assert!(tested > 500, "{tested}");
}

#[test]
fn closed_mesh_is_watertight_at_edges_and_vertices() {
    let (p, idx) = icosahedron();
    let mut rng = Rng::new(3);
    for scale in [1e-3f32, 1.0, 1e3] {
        let t = Transform::translate(Vec3::new(0.3, -0.2, 0.1) * scale)
            * Transform::scale(Vec3::splat(scale));
        let tris = mesh_shapes(TriangleMesh::new(
            &t,
            false,
            idx.clone(),
            p.clone(),
            None,
            None,
            None,
        ));
        let world_p: Vec<Vec3> = p.iter().map(|&v| t.point(v)).collect();
        // Targets: every vertex, and points along every edge (midpoints and random ones)
        let mut targets = world_p.clone();
        for f in idx.chunks(3) {
            for k in 0..3 {
                let (a, b) = (world_p[f[k] as usize], world_p[f[(k + 1) % 3] as usize]);
                targets.push(0.5 * (a + b));
                for _ in 0..20 {
                    let s = rng.f();
                    targets.push(a * (1.0 - s) + b * s);
                }
            }
        }
        for target in targets {
            for _ in 0..10 {
                let o = t.point(rng.v3(-0.3, 0.3));
                let ray = Ray::new(o, target - o);
                let hit = tris.iter().any(|s| s.intersect_p(&ray));
                assert!(hit, "ray from {o} to {target} escaped (scale {scale})");
            }
        }
    }
}

#[test]
fn degenerate_uvs_give_a_finite_frame() {
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let uvs = [
        vec![Vec2::splat(0.5); 3],
        vec![Vec2::ZERO, Vec2::new(1.0, 1.0), Vec2::new(2.0, 2.0)],
        vec![Vec2::ZERO, Vec2::new(1e-6, 0.0), Vec2::new(0.0, 1e-6)],
    ];
    for uv in uvs {
        for normals in [None, Some(vec![Vec3::Z, Vec3::Z, Vec3::Z])] {
            let tri = triangle_with(&Transform::IDENTITY, false, p, normals, Some(uv.clone()));
            let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
            let (_, si) = tri.intersect(&ray).expect("hit");
            assert!(si.dpdu.is_finite() && si.dpdv.is_finite(), "{si:?}");
            assert!(si.dpdu.cross(si.dpdv).length_squared() > 0.0);
            assert!(si.it.n.is_finite() && si.shading.n.is_finite());
            assert!(si.shading.dpdu.is_finite() && si.shading.dpdv.is_finite());
            assert!((si.it.n - Vec3::Z).length() < 1e-6, "{}", si.it.n);
        }
    }
}

#[test]
fn zero_area_triangles_are_never_hit() {
    let mut rng = Rng::new(4);
    let tris = [
        [Vec3::ZERO, Vec3::X, 2.0 * Vec3::X],
        [Vec3::ONE, Vec3::ONE, Vec3::ONE],
        [Vec3::ZERO, Vec3::ZERO, Vec3::Y],
        [
            Vec3::ZERO,
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(3.0, 3.0, 3.0),
        ],
    ];
    for p in tris {
        let tri = triangle(&Transform::IDENTITY, false, p);
        for _ in 0..20000 {
            let o = rng.v3(-3.0, 3.0);
            let target = p[0] + (p[2] - p[0]) * rng.f() + (p[1] - p[0]) * rng.f();
            let ray = Ray::new(o, target - o);
            assert!(tri.intersect_hit(&ray).is_none(), "{p:?} {ray:?}");
        }
        let (it, _) = tri.sample_area(rng.u2());
        assert!(it.p.is_finite() && it.n.is_finite() && it.p_error.is_finite());
        assert!(tri
            .sample(&Interaction::at_point(Vec3::splat(5.0), 0.0), rng.u2())
            .is_none());
        assert!(tri.world_bound().min.is_finite());
    }
}

#[test]
fn triangle_normal_orientation_follows_pbrt_v3() {
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
    let mirror = Transform::scale(Vec3::new(-1.0, 1.0, 1.0));
    let mirrored_ray = Ray::new(Vec3::new(-0.2, 0.2, 1.0), -Vec3::Z);
    let n_of = |shape: &Shape, ray: &Ray| shape.intersect(ray).expect("hit").1.it.n;
    let sample_n = |shape: &Shape| shape.sample_area(Vec2::new(0.3, 0.6)).0.n;
    let cases = [
        // (transform, reverse, normals, expected n)
        (Transform::IDENTITY, false, None, Vec3::Z),
        (Transform::IDENTITY, true, None, -Vec3::Z),
        (mirror, false, None, Vec3::Z),
        (mirror, true, None, -Vec3::Z),
        // Per-vertex normals decide, whatever ReverseOrientation says
        (
            Transform::IDENTITY,
            false,
            Some(vec![-Vec3::Z; 3]),
            -Vec3::Z,
        ),
        (Transform::IDENTITY, true, Some(vec![-Vec3::Z; 3]), -Vec3::Z),
        (Transform::IDENTITY, true, Some(vec![Vec3::Z; 3]), Vec3::Z),
    ];
    for (i, (t, rev, normals, expected)) in cases.into_iter().enumerate() {
        let shape = triangle_with(&t, rev, p, normals, None);
        let r = if t == mirror { mirrored_ray } else { ray };
        let n = n_of(&shape, &r);
        assert!((n - expected).length() < 1e-6, "case {i}: {n}");
        // The area-light side of a sample agrees with the intersection
        let sn = sample_n(&shape);
        assert!((sn - expected).length() < 1e-6, "case {i}: sampled {sn}");
        // The shading normal lies on the geometric normal's side
        let si = shape.intersect(&r).unwrap().1;
        assert!(si.shading.n.dot(si.it.n) > 0.0, "case {i}");
    }
}

#[test]
fn quadric_normal_orientation_follows_pbrt_v3() {
    let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
    let n = |s: Shape| s.intersect(&ray).expect("hit").1.it.n;
    let id = Transform::IDENTITY;
    let mirror = Transform::scale(Vec3::new(-1.0, 1.0, 1.0));
    assert!((n(sphere(&id, false, 1.0, -1.0, 1.0, 360.0)) - Vec3::Z).length() < 1e-5);
    assert!((n(sphere(&id, true, 1.0, -1.0, 1.0, 360.0)) + Vec3::Z).length() < 1e-5);
    // pbrt-v3 flips quadric normals in object space for handedness-swapping transforms
    assert!((n(sphere(&mirror, false, 1.0, -1.0, 1.0, 360.0)) + Vec3::Z).length() < 1e-5);
    assert!((n(disk(&id, false, 0.0, 1.0, 0.0, 360.0)) - Vec3::Z).length() < 1e-5);
    assert!((n(disk(&id, true, 0.0, 1.0, 0.0, 360.0)) + Vec3::Z).length() < 1e-5);
    assert!((n(disk(&mirror, false, 0.0, 1.0, 0.0, 360.0)) + Vec3::Z).length() < 1e-5);
}

#[test]
fn partial_sphere_uses_the_second_root() {
    // A hemisphere z <= 0 hit from above: the near root (z = 1) is clipped, the far one is kept
    let s = sphere(&Transform::IDENTITY, false, 1.0, -1.0, 0.0, 360.0);
    let ray = Ray::new(Vec3::new(0.1, 0.1, 5.0), -Vec3::Z);
    let (t, si) = s.intersect(&ray).expect("hit");
    assert!(
        (si.it.p.z + (1.0f32 - 0.02).sqrt()).abs() < 1e-5,
        "{t} {}",
        si.it.p
    );
    // phimax: a quarter sphere is missed in the cut-away region
    let q = sphere(&Transform::IDENTITY, false, 1.0, -1.0, 1.0, 90.0);
    assert!(q.intersect_p(&Ray::new(Vec3::new(0.5, 0.5, 5.0), -Vec3::Z)));
    assert!(!q.intersect_p(&Ray::new(Vec3::new(-0.5, 0.5, 5.0), -Vec3::Z)));
    // Weingarten: on a unit sphere dn/du = dp/du, dn/dv = dp/dv
    let full = sphere(&Transform::IDENTITY, false, 1.0, -1.0, 1.0, 360.0);
    let (_, si) = full
        .intersect(&Ray::new(Vec3::new(0.3, -0.2, 5.0), -Vec3::Z))
        .unwrap();
    assert!((si.dndu - si.dpdu).length() < 1e-4 && (si.dndv - si.dpdv).length() < 1e-4);
    // Disk with a hole
    let d = disk(&Transform::IDENTITY, false, 0.5, 1.0, 0.5, 360.0);
    assert!(!d.intersect_p(&Ray::new(Vec3::new(0.1, 0.1, 5.0), -Vec3::Z)));
    let (t, si) = d
        .intersect(&Ray::new(Vec3::new(0.7, 0.1, 5.0), -Vec3::Z))
        .unwrap();
    assert!((t - 4.5).abs() < 1e-5 && (si.it.p.z - 0.5).abs() < 1e-6);
}

#[test]
fn areas() {
    let id = Transform::IDENTITY;
    let t = triangle(
        &Transform::scale(Vec3::splat(2.0)),
        false,
        [Vec3::ZERO, Vec3::X, Vec3::Y],
    );
    assert!((t.area() - 2.0).abs() < 1e-6);
    assert!((sphere(&id, false, 2.0, -2.0, 2.0, 360.0).area() - 16.0 * PI).abs() < 1e-3);
    assert!((sphere(&id, false, 1.0, 0.0, 1.0, 180.0).area() - PI).abs() < 1e-5);
    assert!((disk(&id, false, 0.0, 2.0, 1.0, 360.0).area() - 3.0 * PI).abs() < 1e-5);
}

/// Shapes and reference points for the sampling tests: (name, shape, reference).
fn sampling_cases() -> Vec<(&'static str, Shape, Interaction)> {
    let t = Transform::translate(Vec3::new(0.3, -0.2, 0.5)) * Transform::rotate(30.0, Vec3::X);
    let surface_ref = |p: Vec3, n: Vec3| Interaction {
        p,
        n,
        p_error: Vec3::splat(1e-6),
        ..Default::default()
    };
    vec![
        (
            "triangle",
            triangle(
                &t,
                false,
                [
                    Vec3::new(-2.0, -1.5, 0.0),
                    Vec3::new(2.5, -1.0, 0.0),
                    Vec3::new(0.0, 2.0, 0.3),
                ],
            ),
            Interaction::at_point(t.point(Vec3::new(0.1, 0.2, 0.6)), 0.0),
        ),
        (
            "sphere outside",
            sphere(&t, false, 1.0, -1.0, 1.0, 360.0),
            Interaction::at_point(t.point(Vec3::new(0.6, 0.8, 1.2)), 0.0),
        ),
        (
            "sphere inside",
            sphere(&t, false, 1.0, -1.0, 1.0, 360.0),
            surface_ref(t.point(Vec3::new(0.2, -0.3, 0.1)), Vec3::Y),
        ),
        (
            "disk",
            disk(&t, true, 0.2, 1.5, 0.0, 360.0),
            Interaction::at_point(t.point(Vec3::new(0.4, -0.1, -0.5)), 0.0),
        ),
    ]
}

#[test]
fn area_samples_lie_on_the_shape() {
    let mut rng = Rng::new(5);
    for (name, shape, _) in sampling_cases() {
        let b = shape.world_bound();
        for _ in 0..2000 {
            let (it, pdf) = shape.sample_area(rng.u2());
            assert!((pdf * shape.area() - 1.0).abs() < 1e-5, "{name}");
            assert!((it.n.length() - 1.0).abs() < 1e-5, "{name}");
            let slack = 1e-4 * (1.0 + b.diagonal().length());
            assert!(
                it.p.cmpge(b.min - slack).all() && it.p.cmple(b.max + slack).all(),
                "{name}"
            );
            // A ray along the normal through the point hits the surface there
            let ray = Ray::new(it.p + it.n * 0.01, -it.n);
            let (t, si) = shape.intersect(&ray).expect(name);
            assert!((t - 0.01).abs() < 1e-4, "{name} {t}");
            assert!(si.it.p.distance(it.p) < 1e-4, "{name}");
        }
    }
}

#[test]
fn sample_pdf_matches_pdf() {
    let mut rng = Rng::new(6);
    for (name, shape, reference) in sampling_cases() {
        let mut n = 0;
        for _ in 0..5000 {
            let Some((it, pdf)) = shape.sample(&reference, rng.u2()) else {
                continue;
            };
            let wi = (it.p - reference.p).normalize();
            let pdf2 = shape.pdf(&reference, wi);
            // Grazing directions may miss the shape in pdf(); skip those
            if pdf2 == 0.0 {
                continue;
            }
            n += 1;
            assert!(
                (pdf - pdf2).abs() <= 1e-3 * pdf.max(pdf2),
                "{name}: sample pdf {pdf} vs pdf {pdf2}"
            );
        }
        assert!(n > 4900, "{name}: {n}");
    }
}

// ---- chi-square machinery (after pbrt-v3 tests/bsdfs.cpp) ----

/// ln Gamma(x) by Lanczos.
fn ln_gamma(x: f64) -> f64 {
    let c = [
        76.180_091_729_471_46,
        -86.505_320_329_416_77,
        24.014_098_240_830_91,
        -1.231_739_572_450_155,
        0.001_208_650_973_866_179,
        -0.000_005_395_239_384_953,
    ];
    let tmp = x + 5.5 - (x + 0.5) * (x + 5.5).ln();
    let mut ser = 1.000_000_000_190_015;
    for (j, cj) in c.iter().enumerate() {
        ser += cj / (x + 1.0 + j as f64);
    }
    -tmp + (2.506_628_274_631_000_5 * ser / x).ln()
}

/// Regularized upper incomplete gamma Q(a, x).
fn gamma_q(a: f64, x: f64) -> f64 {
    if x < a + 1.0 {
        let (mut sum, mut del, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - ln_gamma(a)).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (-x + a * x.ln() - ln_gamma(a)).exp() * h
    }
}

/// Pearson's test with pooling of bins whose expected count is below 5; the p-value.
fn chi2_p_value(observed: &[f64], expected: &[f64]) -> (f64, usize) {
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_o, mut pooled_e, mut chsq, mut dof) = (0.0, 0.0, 0.0, 0usize);
    for &i in &order {
        if expected[i] < 5.0 {
            pooled_o += observed[i];
            pooled_e += expected[i];
        } else {
            let d = observed[i] - expected[i];
            chsq += d * d / expected[i];
            dof += 1;
        }
    }
    if pooled_e > 0.0 || pooled_o > 0.0 {
        let d = pooled_o - pooled_e;
        chsq += d * d / pooled_e.max(1e-12);
        dof += 1;
    }
    let dof = dof.saturating_sub(1).max(1);
    (gamma_q(dof as f64 / 2.0, chsq / 2.0), dof)
}

/// Bins sampled directions from `reference` by (cos theta, phi) in a frame around the
/// direction to the shape's centre, integrates `pdf` over each bin (zero where the direction
/// misses the shape) and returns (p-value, integral of the pdf over all directions).
fn chi2_sampling(shape: &Shape, reference: &Interaction, seed: u64) -> (f64, f64) {
    const Z_RES: usize = 20;
    const PHI_RES: usize = 40;
    const SUB: usize = 6;
    const N: usize = 200_000;
    let wz = (shape.world_bound().centroid() - reference.p).normalize();
    let (wx, wy) = coordinate_system(wz);
    let bin_of = |w: Vec3| {
        let z = w.dot(wz).clamp(-1.0, 1.0);
        let mut phi = w.dot(wy).atan2(w.dot(wx));
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let zi = (((z + 1.0) * 0.5 * Z_RES as f32) as usize).min(Z_RES - 1);
        let pi = ((phi / (2.0 * PI) * PHI_RES as f32) as usize).min(PHI_RES - 1);
        zi * PHI_RES + pi
    };
    let mut rng = Rng::new(seed);
    let mut observed = vec![0.0f64; Z_RES * PHI_RES];
    for _ in 0..N {
        if let Some((it, _)) = shape.sample(reference, rng.u2()) {
            observed[bin_of((it.p - reference.p).normalize())] += 1.0;
        }
    }
    // Integrate the pdf over each bin by the midpoint rule in (cos theta, phi), refined
    // where the shape's silhouette crosses the bin or the pdf varies strongly
    let bin_integral = |zb: usize, pb: usize, sub: usize| {
        let dz = 2.0 / (Z_RES * sub) as f64;
        let dphi = 2.0 * std::f64::consts::PI / (PHI_RES * sub) as f64;
        let (mut sum, mut covered, mut lo, mut hi) = (0.0f64, 0usize, f64::MAX, 0.0f64);
        for zi in zb * sub..(zb + 1) * sub {
            let z = -1.0 + (zi as f64 + 0.5) * dz;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for pi in pb * sub..(pb + 1) * sub {
                let phi = (pi as f64 + 0.5) * dphi;
                let w = (wx * (r * phi.cos()) as f32 + wy * (r * phi.sin()) as f32 + wz * z as f32)
                    .normalize();
                if !shape.intersect_p(&reference.spawn_ray(w)) {
                    continue;
                }
                let pdf = shape.pdf(reference, w) as f64;
                covered += 1;
                lo = lo.min(pdf);
                hi = hi.max(pdf);
                sum += pdf * dz * dphi;
            }
        }
        let refine = (covered > 0 && covered < sub * sub) || hi > 1.5 * lo;
        (sum, refine, covered > 0)
    };
    let coarse: Vec<(f64, bool, bool)> = (0..Z_RES * PHI_RES)
        .map(|i| bin_integral(i / PHI_RES, i % PHI_RES, SUB))
        .collect();
    let mut expected = vec![0.0f64; Z_RES * PHI_RES];
    for zb in 0..Z_RES {
        for pb in 0..PHI_RES {
            let (mut v, mut refine, _) = coarse[zb * PHI_RES + pb];
            // Slivers of the silhouette can hide from the coarse grid next to covered bins
            for (dzb, dpb) in [
                (-1i64, -1i64),
                (-1, 0),
                (-1, 1),
                (0, -1),
                (0, 1),
                (1, -1),
                (1, 0),
                (1, 1),
            ] {
                let z = zb as i64 + dzb;
                if (0..Z_RES as i64).contains(&z) {
                    let p = (pb as i64 + dpb).rem_euclid(PHI_RES as i64);
                    refine |= coarse[z as usize * PHI_RES + p as usize].2;
                }
            }
            if refine {
                v = bin_integral(zb, pb, 8 * SUB).0;
            }
            expected[zb * PHI_RES + pb] = v;
        }
    }
    let integral: f64 = expected.iter().sum();
    for e in &mut expected {
        *e *= N as f64;
    }
    let (p, _) = chi2_p_value(&observed, &expected);
    if std::env::var("CHI2_DEBUG").is_ok() {
        let mut worst: Vec<(f64, usize)> = (0..observed.len())
            .map(|i| {
                (
                    (observed[i] - expected[i]).powi(2) / expected[i].max(1e-9),
                    i,
                )
            })
            .collect();
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(c, i) in worst.iter().take(8) {
            eprintln!(
                "bin z{} phi{}: obs {} exp {:.1} chi {c:.1}",
                i / PHI_RES,
                i % PHI_RES,
                observed[i],
                expected[i]
            );
        }
    }
    (p, integral)
}

#[test]
fn solid_angle_sampling_chi2() {
    let cases = sampling_cases();
    // Sidak correction for the number of tests run together
    let alpha = 0.01f64;
    let threshold = 1.0 - (1.0 - alpha).powf(1.0 / cases.len() as f64);
    for (i, (name, shape, reference)) in cases.iter().enumerate() {
        let (p, integral) = chi2_sampling(shape, reference, 100 + i as u64);
        assert!(
            (integral - 1.0).abs() < 1e-2,
            "{name}: pdf integrates to {integral}"
        );
        assert!(
            p > threshold,
            "{name}: chi-square p-value {p} < {threshold}"
        );
    }
}

#[test]
fn chi2_machinery_rejects_a_wrong_distribution() {
    // Q(dof/2, chi2/2) sanity: mean of chi2 with k dof is k
    assert!((gamma_q(5.0, 5.0) - 0.4405).abs() < 1e-3);
    let expected = vec![1000.0; 10];
    let mut observed = expected.clone();
    observed[0] = 1200.0;
    observed[1] = 800.0;
    assert!(chi2_p_value(&observed, &expected).0 < 1e-6);
    assert!(chi2_p_value(&expected, &expected).0 > 0.99);
}
