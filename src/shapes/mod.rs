//! Shapes: intersection with pbrt-v3's floating-point error bounds, surface area, and
//! sampling by area and by solid angle as seen from a reference point (for area lights).
//!
//! The scene directives that reach this module:
//!
//! ```text
//! Shape "trianglemesh" "integer indices" [0 1 2] "point P" [0 0 0  1 0 0  1 1 0]
//!                      "normal N" [...] "vector S" [...] "float uv" [...]
//! Shape "plymesh" "string filename" "bunny.ply"
//! Shape "sphere" "float radius" [1] "float zmin" [-0.5] "float zmax" [0.8] "float phimax" [270]
//! Shape "disk" "float height" [0] "float radius" [1] "float innerradius" [0.2]
//! ```
//!
//! Triangles follow pbrt-v3's `shapes/triangle.cpp` (the watertight test of the book's
//! section 3.6.2), spheres `shapes/sphere.cpp` (the quadratic solved with `efloat` interval
//! arithmetic, section 3.9), disks `shapes/disk.cpp`, and the solid-angle conversions the
//! generic `Shape::Sample(ref, u)` / `Shape::Pdf(ref, wi)` of `core/shape.cpp`.
//!
//! Intersection is split in two: [`Shape::intersect_hit`] is the cheap test the BVH runs on
//! every candidate, [`Shape::interaction`] builds the full [`SurfaceInteraction`] once, for the
//! closest hit.

mod disk;
mod efloat;
mod sphere;
mod triangle;

pub(crate) use triangle::{intersect_watertight_with, HitConstants, WatertightRay};
pub use triangle::{TriangleMesh, TriangleSampleFrame};

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry::{face_forward, Bounds3, Ray, Transform};
use crate::interaction::{Interaction, Shading, SurfaceInteraction};

/// One triangle of a mesh; `M` is how the mesh is held (shared, or borrowed by the BVH for
/// the triangles of a mesh it stores whole).
#[derive(Clone, Debug)]
pub struct Triangle<M = Arc<TriangleMesh>> {
    pub mesh: M,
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

/// Every shape pbrt-rs renders.
#[derive(Clone, Debug)]
pub enum Shape {
    Triangle(Triangle),
    Sphere(Arc<Sphere>),
    Disk(Arc<Disk>),
}

/// What a cheap intersection test keeps about a hit, enough to build the full
/// [`SurfaceInteraction`] later for the closest hit only.
/// What sampling a shape reads of it that is the same for every sample (see
/// [`Shape::sample_cache`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeSampleCache {
    /// [`Shape::area`].
    pub area: f32,
    /// A triangle's [`TriangleSampleFrame`]; `None` for other shapes.
    pub triangle: Option<TriangleSampleFrame>,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct Hit {
    pub t: f32,
    /// Shape-specific: barycentrics (b0, b1, b2) for triangles, the object-space hit point for
    /// spheres and disks.
    pub data: Vec3,
    /// Shape-specific extra value (the disk's phi).
    pub extra: f32,
}

impl Shape {
    /// Bounding box in world space.
    #[must_use]
    pub fn world_bound(&self) -> Bounds3 {
        match self {
            Shape::Triangle(t) => t.world_bound(),
            Shape::Sphere(s) => s.world_bound(),
            Shape::Disk(d) => d.world_bound(),
        }
    }

    /// The nearest hit with `t` in `(0, ray.t_max)`, without building the interaction.
    #[inline]
    #[must_use]
    pub fn intersect_hit(&self, ray: &Ray) -> Option<Hit> {
        match self {
            Shape::Triangle(t) => t.intersect_hit(ray),
            Shape::Sphere(s) => s.intersect_hit(ray),
            Shape::Disk(d) => d.intersect_hit(ray),
        }
    }

    /// The full interaction for a hit found by [`Shape::intersect_hit`] on the same ray.
    #[must_use]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        match self {
            Shape::Triangle(t) => t.interaction(ray, hit),
            Shape::Sphere(s) => s.interaction(ray, hit),
            Shape::Disk(d) => d.interaction(ray, hit),
        }
    }

    /// [`Shape::interaction`] without the hit's `(u, v)`, `dndu` and `dndv` (left zero) for a
    /// scene whose materials read none of them; everything else is bit-identical. Triangles and
    /// spheres have a lean version (a disk's interaction is cheap).
    #[must_use]
    pub fn interaction_lean(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        match self {
            Shape::Triangle(t) => t.interaction_lean(ray, hit),
            Shape::Sphere(s) => s.interaction_lean(ray, hit),
            Shape::Disk(d) => d.interaction(ray, hit),
        }
    }

    /// Convenience: nearest hit and its interaction.
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, SurfaceInteraction)> {
        let hit = self.intersect_hit(ray)?;
        Some((hit.t, self.interaction(ray, &hit)))
    }

    /// Whether the ray hits the shape with `t` in `(0, ray.t_max)`.
    #[must_use]
    pub fn intersect_p(&self, ray: &Ray) -> bool {
        match self {
            Shape::Sphere(s) => s.intersect_p(ray),
            _ => self.intersect_hit(ray).is_some(),
        }
    }

    /// Surface area in world space (object space for quadrics, as pbrt-v3).
    #[must_use]
    pub fn area(&self) -> f32 {
        match self {
            Shape::Triangle(t) => t.area(),
            Shape::Sphere(s) => s.area(),
            Shape::Disk(d) => d.area(),
        }
    }

    /// A point chosen uniformly by area and the area-measure pdf (pbrt-v3 `Sample(u, &pdf)`).
    #[must_use]
    pub fn sample_area(&self, u: Vec2) -> (Interaction, f32) {
        match self {
            Shape::Triangle(t) => t.sample_area(u),
            Shape::Sphere(s) => s.sample_area(u),
            Shape::Disk(d) => d.sample_area(u),
        }
    }

    /// A point on the shape as seen from `reference`, with its pdf with respect to solid angle
    /// at `reference` (pbrt-v3 `Sample(ref, u, &pdf)`); `None` when the pdf would be 0 or
    /// infinite. Spheres use cone sampling when `reference` is outside.
    #[must_use]
    pub fn sample(&self, reference: &Interaction, u: Vec2) -> Option<(Interaction, f32)> {
        let (it, pdf, _) = self.sample_cached(reference, u, &self.sample_cache())?;
        Some((it, pdf))
    }

    /// What [`Shape::sample`] reads of the shape that is the same for every sample, for a
    /// caller that samples it many times (an area light).
    #[must_use]
    pub fn sample_cache(&self) -> ShapeSampleCache {
        ShapeSampleCache {
            area: self.area(),
            triangle: match self {
                Shape::Triangle(t) => Some(t.sample_frame()),
                _ => None,
            },
        }
    }

    /// [`Shape::sample`] with the shape's [`Shape::sample_cache`], also giving the direction
    /// from `reference` to the point, `(p - reference.p).normalize()` (which the area pdf's
    /// conversion computes anyway).
    #[inline]
    #[must_use]
    pub fn sample_cached(
        &self,
        reference: &Interaction,
        u: Vec2,
        cache: &ShapeSampleCache,
    ) -> Option<(Interaction, f32, Vec3)> {
        let (it, (pdf, wi)) = match self {
            Shape::Sphere(s) => {
                let (it, pdf) = s.sample_from(reference, u);
                let to_it = it.p - reference.p;
                if to_it.length_squared() == 0.0 {
                    return None;
                }
                (it, (pdf, to_it.normalize()))
            }
            Shape::Triangle(t) => {
                // (By reference: a copy of the cached frame would be read back at once)
                let computed;
                let frame = match &cache.triangle {
                    Some(frame) => frame,
                    None => {
                        computed = t.sample_frame();
                        &computed
                    }
                };
                let (it, pdf) = t.sample_area_in(u, cache.area, frame);
                let converted = area_to_solid_angle_toward(reference, &it, pdf);
                (it, converted)
            }
            Shape::Disk(_) => {
                let (it, pdf) = self.sample_area(u);
                let converted = area_to_solid_angle_toward(reference, &it, pdf);
                (it, converted)
            }
        };
        (pdf > 0.0 && pdf.is_finite()).then_some((it, pdf, wi))
    }

    /// Solid-angle pdf of sampling direction `wi` from `reference` (pbrt-v3 `Pdf(ref, wi)`).
    #[must_use]
    pub fn pdf(&self, reference: &Interaction, wi: Vec3) -> f32 {
        match self {
            Shape::Sphere(s) => s.pdf_from(reference, wi, self),
            _ => self.pdf_by_intersection(reference, wi),
        }
    }

    /// pbrt-v3's generic `Shape::Pdf`: trace a ray from `reference` along `wi` against this
    /// shape alone and convert the area density at the hit to solid angle.
    fn pdf_by_intersection(&self, reference: &Interaction, wi: Vec3) -> f32 {
        // Intersect sample ray with area light geometry
        let ray = reference.spawn_ray(wi);
        let Some((_, isect)) = self.intersect(&ray) else {
            return 0.0;
        };
        // Convert light sample weight to solid angle measure
        let pdf =
            reference.p.distance_squared(isect.it.p) / (isect.it.n.dot(-wi).abs() * self.area());
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }
}

/// The generic conversion of an area-measure pdf at `it` into solid angle at `reference`;
/// 0 for a coincident point and for an infinite result (pbrt-v3 `Shape::Sample(ref, u)`).
fn area_to_solid_angle(reference: &Interaction, it: &Interaction, pdf_area: f32) -> f32 {
    area_to_solid_angle_toward(reference, it, pdf_area).0
}

/// [`area_to_solid_angle`] with the normalized direction from `reference` to `it` (zero for
/// a coincident point).
fn area_to_solid_angle_toward(
    reference: &Interaction,
    it: &Interaction,
    pdf_area: f32,
) -> (f32, Vec3) {
    let wi = it.p - reference.p;
    if wi.length_squared() == 0.0 {
        return (0.0, Vec3::ZERO);
    }
    let wi = wi.normalize();
    let pdf = pdf_area * reference.p.distance_squared(it.p) / it.n.dot(-wi).abs();
    if pdf.is_infinite() {
        (0.0, wi)
    } else {
        (pdf, wi)
    }
}

/// pbrt-v3's `Transform::operator()(SurfaceInteraction)`: carries an object-space
/// interaction to world space, with the point's error bound, normals by the inverse
/// transpose, and the shading normal flipped to the geometric normal's side. With `lean`
/// the normals' derivatives are zero and stay so, untransformed.
#[inline(always)]
fn transform_interaction(t: &Transform, si: &SurfaceInteraction, lean: bool) -> SurfaceInteraction {
    let (p, p_error) = t.point_with_prior_error(si.it.p, si.it.p_error);
    let n = t.normal(si.it.n).normalize();
    let shading_n = face_forward(t.normal(si.shading.n).normalize(), n);
    let normal_derivative = |dn: Vec3| if lean { dn } else { t.normal(dn) };
    SurfaceInteraction {
        it: Interaction {
            p,
            p_error,
            n,
            wo: t.vector(si.it.wo).normalize_or_zero(),
            time: si.it.time,
        },
        uv: si.uv,
        dpdu: t.vector(si.dpdu),
        dpdv: t.vector(si.dpdv),
        dndu: normal_derivative(si.dndu),
        dndv: normal_derivative(si.dndv),
        shading: Shading {
            n: shading_n,
            dpdu: t.vector(si.shading.dpdu),
            dpdv: t.vector(si.shading.dpdv),
            dndu: normal_derivative(si.shading.dndu),
            dndv: normal_derivative(si.shading.dndv),
        },
        prim: si.prim,
        material: si.material,
    }
}
