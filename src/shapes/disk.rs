//! Disks (`Shape "disk" "float height" [0] "float radius" [1] "float innerradius" [0]
//! "float phimax" [360]`), after pbrt-v3's `shapes/disk.cpp`.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::{transform_interaction, Disk, Hit};
use crate::geometry::{Bounds3, Ray, Transform};
use crate::interaction::{Interaction, SurfaceInteraction};
use crate::sampling::concentric_sample_disk;

impl Disk {
    /// pbrt-v3's constructor (phimax in degrees, clamped to [0, 360]).
    #[must_use]
    pub fn new(
        object_to_world: &Transform,
        reverse_orientation: bool,
        height: f32,
        radius: f32,
        inner_radius: f32,
        phi_max_deg: f32,
    ) -> Disk {
        Disk {
            object_to_world: *object_to_world,
            world_to_object: object_to_world.inverse(),
            reverse_orientation,
            transform_swaps_handedness: object_to_world.swaps_handedness(),
            height,
            radius,
            inner_radius,
            phi_max: phi_max_deg.clamp(0.0, 360.0).to_radians(),
        }
    }

    #[must_use]
    pub fn world_bound(&self) -> Bounds3 {
        let r = self.radius;
        self.object_to_world.bounds(&Bounds3::from_points(
            Vec3::new(-r, -r, self.height),
            Vec3::new(r, r, self.height),
        ))
    }

    #[must_use]
    pub fn area(&self) -> f32 {
        self.phi_max * 0.5 * (self.radius * self.radius - self.inner_radius * self.inner_radius)
    }

    /// On a hit, `data` is the object-space point (z refined to the height), `extra` its phi.
    pub fn intersect_hit(&self, r: &Ray) -> Option<Hit> {
        // Transform the ray to object space
        let (ray, _, _) = self.world_to_object.ray_with_error(r);

        // Reject disk intersections for rays parallel to the disk's plane
        if ray.d.z == 0.0 {
            return None;
        }
        let t = (self.height - ray.o.z) / ray.d.z;
        if t <= 0.0 || t >= ray.t_max {
            return None;
        }

        // See if hit point is inside disk radii and phimax
        let mut p = ray.at(t);
        let dist2 = p.x * p.x + p.y * p.y;
        if dist2 > self.radius * self.radius || dist2 < self.inner_radius * self.inner_radius {
            return None;
        }
        let mut phi = p.y.atan2(p.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        if phi > self.phi_max {
            return None;
        }
        // Refine disk intersection point
        p.z = self.height;
        Some(Hit {
            t,
            data: p,
            extra: phi,
        })
    }

    pub fn interaction(&self, r: &Ray, hit: &Hit) -> SurfaceInteraction {
        let p = hit.data;
        let phi = hit.extra;
        // Find parametric representation of disk hit
        let u = phi / self.phi_max;
        let r_hit = (p.x * p.x + p.y * p.y).sqrt();
        let v = 1.0 - (r_hit - self.inner_radius) / (self.radius - self.inner_radius);
        let dpdu = Vec3::new(-self.phi_max * p.y, self.phi_max * p.x, 0.0);
        let mut dpdv = Vec3::new(p.x, p.y, 0.0) * (self.inner_radius - self.radius) * r_hit.recip();
        if !dpdv.is_finite() || dpdv.cross(dpdu).length_squared() == 0.0 {
            // At the centre the parameterization is singular; any radial direction will do
            dpdv = Vec3::new(self.inner_radius - self.radius, 0.0, 0.0);
        }
        let dpdu = if dpdu.cross(dpdv).length_squared() == 0.0 {
            Vec3::new(0.0, self.phi_max.max(f32::MIN_POSITIVE) * self.radius, 0.0)
        } else {
            dpdu
        };
        let si = SurfaceInteraction::new(
            p,
            Vec3::ZERO,
            Vec2::new(u, v),
            -self.world_to_object.vector(r.d),
            dpdu,
            dpdv,
            Vec3::ZERO,
            Vec3::ZERO,
            r.time,
            self.reverse_orientation ^ self.transform_swaps_handedness,
        );
        transform_interaction(&self.object_to_world, &si, false)
    }

    /// pbrt-v3's `Disk::Sample(u, &pdf)`: a concentric-mapped point on the full disk of
    /// `radius` (pbrt-v3 ignores innerradius and phimax here), pdf 1 / area.
    pub fn sample_area(&self, u: Vec2) -> (Interaction, f32) {
        let pd = concentric_sample_disk(u);
        let p_obj = Vec3::new(pd.x * self.radius, pd.y * self.radius, self.height);
        let mut n = self.object_to_world.normal(Vec3::Z).normalize();
        if self.reverse_orientation {
            n = -n;
        }
        let (p, p_error) = self
            .object_to_world
            .point_with_prior_error(p_obj, Vec3::ZERO);
        let it = Interaction {
            p,
            p_error,
            n,
            ..Default::default()
        };
        (it, 1.0 / self.area())
    }
}
