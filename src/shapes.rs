//! Shapes: `Shape "trianglemesh" ...`, `Shape "plymesh" ...`, `Shape "sphere" "float radius" [1]`,
//! `Shape "disk" ...`: intersection (with pbrt-v3's error bounds), area, and sampling by area
//! and by solid angle as seen from a reference point (for area lights).
//!
//! STUB: the signatures are the contract; bodies are being written.
#![allow(unused_variables, dead_code)]

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry::{Bounds3, Ray, Transform};
use crate::interaction::{Interaction, SurfaceInteraction};

/// A triangle mesh, its vertices transformed to world space at creation as pbrt-v3 does.
#[derive(Debug)]
pub struct TriangleMesh {
    pub indices: Vec<u32>,
    pub p: Vec<Vec3>,
    pub n: Option<Vec<Vec3>>,
    pub s: Option<Vec<Vec3>>,
    pub uv: Option<Vec<Vec2>>,
    pub reverse_orientation: bool,
    pub transform_swaps_handedness: bool,
}

impl TriangleMesh {
    /// Builds a mesh from object-space data; `indices.len()` is a multiple of 3 and every index
    /// is in range (the caller validates), optional arrays have one entry per vertex.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        object_to_world: &Transform,
        reverse_orientation: bool,
        indices: Vec<u32>,
        p: Vec<Vec3>,
        n: Option<Vec<Vec3>>,
        s: Option<Vec<Vec3>>,
        uv: Option<Vec<Vec2>>,
    ) -> TriangleMesh {
        todo!()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

/// One triangle of a mesh.
#[derive(Clone, Debug)]
pub struct Triangle {
    pub mesh: Arc<TriangleMesh>,
    pub index: u32,
}

/// pbrt-v3's `Sphere`: radius, zmin, zmax, phimax, placed by its object-to-world transform.
#[derive(Clone, Debug)]
pub struct Sphere {
    pub object_to_world: Transform,
    pub world_to_object: Transform,
    pub reverse_orientation: bool,
    pub transform_swaps_handedness: bool,
    pub radius: f32,
    pub z_min: f32,
    pub z_max: f32,
    pub theta_min: f32,
    pub theta_max: f32,
    pub phi_max: f32,
}

impl Sphere {
    /// pbrt-v3's constructor (zmin/zmax clamped to [-radius, radius], phimax in degrees).
    pub fn new(
        object_to_world: &Transform,
        reverse_orientation: bool,
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max_deg: f32,
    ) -> Sphere {
        todo!()
    }
}

/// pbrt-v3's `Disk`: height, radius, innerradius, phimax.
#[derive(Clone, Debug)]
pub struct Disk {
    pub object_to_world: Transform,
    pub world_to_object: Transform,
    pub reverse_orientation: bool,
    pub transform_swaps_handedness: bool,
    pub height: f32,
    pub radius: f32,
    pub inner_radius: f32,
    pub phi_max: f32,
}

impl Disk {
    pub fn new(
        object_to_world: &Transform,
        reverse_orientation: bool,
        height: f32,
        radius: f32,
        inner_radius: f32,
        phi_max_deg: f32,
    ) -> Disk {
        todo!()
    }
}

/// Every shape pbrt-rs renders.
#[derive(Clone, Debug)]
pub enum Shape {
    Triangle(Triangle),
    Sphere(Arc<Sphere>),
    Disk(Arc<Disk>),
}

/// What a cheap intersection test keeps about a hit, enough to build the full
/// [`SurfaceInteraction`] later for the closest hit only.
#[derive(Clone, Copy, Debug, Default)]
pub struct Hit {
    pub t: f32,
    /// Shape-specific: barycentrics (b0, b1, b2) for triangles, the object-space hit point for
    /// spheres and disks.
    pub data: Vec3,
    /// Shape-specific extra value (the sphere's phi, ...).
    pub extra: f32,
}

impl Shape {
    pub fn world_bound(&self) -> Bounds3 {
        todo!()
    }

    /// The nearest hit with `t` in `(0, ray.t_max)`, without building the interaction.
    pub fn intersect_hit(&self, ray: &Ray) -> Option<Hit> {
        todo!()
    }

    /// The full interaction for a hit found by [`Shape::intersect_hit`] on the same ray.
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        todo!()
    }

    /// Convenience: nearest hit and its interaction.
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, SurfaceInteraction)> {
        let hit = self.intersect_hit(ray)?;
        Some((hit.t, self.interaction(ray, &hit)))
    }

    /// Whether the ray hits the shape with `t` in `(0, ray.t_max)`.
    pub fn intersect_p(&self, ray: &Ray) -> bool {
        self.intersect_hit(ray).is_some()
    }

    pub fn area(&self) -> f32 {
        todo!()
    }

    /// A point chosen uniformly by area and the area-measure pdf (pbrt-v3 `Sample(u, &pdf)`).
    pub fn sample_area(&self, u: Vec2) -> (Interaction, f32) {
        todo!()
    }

    /// A point on the shape as seen from `reference`, with its pdf with respect to solid angle
    /// at `reference` (pbrt-v3 `Sample(ref, u, &pdf)`); `None` when the pdf would be 0 or
    /// infinite. Spheres use cone sampling when `reference` is outside.
    pub fn sample(&self, reference: &Interaction, u: Vec2) -> Option<(Interaction, f32)> {
        todo!()
    }

    /// Solid-angle pdf of sampling direction `wi` from `reference` (pbrt-v3 `Pdf(ref, wi)`).
    pub fn pdf(&self, reference: &Interaction, wi: Vec3) -> f32 {
        todo!()
    }
}
