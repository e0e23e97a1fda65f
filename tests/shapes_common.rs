//! Helpers shared by the shape and BVH tests (included with `mod`, not a test target itself).
#![allow(dead_code)]

use std::sync::Arc;

use glam::{Vec2, Vec3};
use pbrt_rs::geometry::Transform;
use pbrt_rs::shapes::{Disk, Shape, Sphere, Triangle, TriangleMesh};

/// PCG32, so the tests do not depend on the renderer's own RNG.
pub struct Rng(u64, u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut r = Rng(0, (seed << 1) | 1);
        r.next_u32();
        r.0 = r.0.wrapping_add(0x853c_49e6_748f_ea9b ^ seed);
        r.next_u32();
        r
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.1);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    pub fn u2(&mut self) -> Vec2 {
        Vec2::new(self.f(), self.f())
    }
    pub fn v3(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    /// Log-uniform in [lo, hi].
    pub fn log_range(&mut self, lo: f32, hi: f32) -> f32 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.f()).exp()
    }
}

/// A single-triangle mesh shape.
pub fn triangle(t: &Transform, reverse: bool, p: [Vec3; 3]) -> Shape {
    triangle_with(t, reverse, p, None, None)
}

pub fn triangle_with(
    t: &Transform,
    reverse: bool,
    p: [Vec3; 3],
    n: Option<Vec<Vec3>>,
    uv: Option<Vec<Vec2>>,
) -> Shape {
    let mesh = TriangleMesh::new(t, reverse, vec![0, 1, 2], p.to_vec(), n, None, uv);
    Shape::Triangle(Triangle {
        mesh: Arc::new(mesh),
        index: 0,
    })
}

/// All triangles of a mesh.
pub fn mesh_shapes(mesh: TriangleMesh) -> Vec<Shape> {
    let mesh = Arc::new(mesh);
    (0..mesh.triangle_count() as u32)
        .map(|index| {
            Shape::Triangle(Triangle {
                mesh: mesh.clone(),
                index,
            })
        })
        .collect()
}

pub fn sphere(t: &Transform, reverse: bool, r: f32, zmin: f32, zmax: f32, phimax: f32) -> Shape {
    Shape::Sphere(Arc::new(Sphere::new(t, reverse, r, zmin, zmax, phimax)))
}

pub fn disk(t: &Transform, reverse: bool, h: f32, r: f32, ri: f32, phimax: f32) -> Shape {
    Shape::Disk(Arc::new(Disk::new(t, reverse, h, r, ri, phimax)))
}

/// An icosahedron of circumradius 1 around the origin, outward-wound.
pub fn icosahedron() -> (Vec<Vec3>, Vec<u32>) {
    let g = (1.0 + 5.0f32.sqrt()) / 2.0;
    let mut p = vec![
        Vec3::new(-1.0, g, 0.0),
        Vec3::new(1.0, g, 0.0),
        Vec3::new(-1.0, -g, 0.0),
        Vec3::new(1.0, -g, 0.0),
        Vec3::new(0.0, -1.0, g),
        Vec3::new(0.0, 1.0, g),
        Vec3::new(0.0, -1.0, -g),
        Vec3::new(0.0, 1.0, -g),
        Vec3::new(g, 0.0, -1.0),
        Vec3::new(g, 0.0, 1.0),
        Vec3::new(-g, 0.0, -1.0),
        Vec3::new(-g, 0.0, 1.0),
    ];
    for v in &mut p {
        *v = v.normalize();
    }
    let idx = vec![
        0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7,
        1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9,
        8, 1,
    ];
    (p, idx)
}

/// A random rigid motion with uniform scale `s` and translation `tr`.
pub fn random_transform(rng: &mut Rng, s: f32, tr: Vec3) -> Transform {
    let axis = (rng.v3(-1.0, 1.0) + Vec3::splat(1e-3)).normalize();
    Transform::translate(tr)
        * Transform::rotate(rng.range(0.0, 360.0), axis)
        * Transform::scale(Vec3::splat(s))
}
