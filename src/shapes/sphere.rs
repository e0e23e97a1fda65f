//! Spheres (`Shape "sphere" "float radius" [1] "float zmin" [..] "float zmax" [..]
//! "float phimax" [..]`), after pbrt-v3's `shapes/sphere.cpp`: the ray quadratic is solved in
//! object space with [`EFloat`] error intervals, partial spheres are clipped in z and phi, and
//! area lights sample the cone of directions the sphere subtends.

use std::f32::consts::PI;

use glam::{Vec2, Vec3, Vec3A};

use super::efloat::{quadratic, unordered_roots, Decides, EFloat, Enclosed, Interval};
use super::{area_to_solid_angle, transform_interaction, Hit, Shape, Sphere};
use crate::geometry::{
    coordinate_system, gamma, offset_ray_origin, spherical_direction, Bounds3, Ray, Transform,
    MACHINE_EPSILON,
};
use crate::interaction::{Interaction, SurfaceInteraction};
use crate::sampling::{uniform_cone_pdf, uniform_sample_sphere};

impl Sphere {
    /// pbrt-v3's constructor (zmin/zmax clamped to [-radius, radius], phimax in degrees).
    #[must_use]
    pub fn new(
        object_to_world: &Transform,
        reverse_orientation: bool,
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max_deg: f32,
    ) -> Sphere {
        let (lo, hi) = (z_min.min(z_max), z_min.max(z_max));
        Sphere {
            object_to_world: *object_to_world,
            world_to_object: object_to_world.inverse(),
            reverse_orientation,
            transform_swaps_handedness: object_to_world.swaps_handedness(),
            radius,
            z_min: lo.clamp(-radius, radius),
            z_max: hi.clamp(-radius, radius),
            theta_min: (lo / radius).clamp(-1.0, 1.0).acos(),
            theta_max: (hi / radius).clamp(-1.0, 1.0).acos(),
            phi_max: phi_max_deg.clamp(0.0, 360.0).to_radians(),
        }
    }

    #[must_use]
    pub fn world_bound(&self) -> Bounds3 {
        let r = self.radius;
        self.object_to_world.bounds(&Bounds3::from_points(
            Vec3::new(-r, -r, self.z_min),
            Vec3::new(r, r, self.z_max),
        ))
    }

    #[must_use]
    pub fn area(&self) -> f32 {
        self.phi_max * self.radius * (self.z_max - self.z_min)
    }

    /// The hit point moved back onto the sphere (off the z axis, where phi is undefined).
    #[inline]
    fn refine(&self, ray: &Ray, t: f32) -> Vec3 {
        let mut p = ray.at(t);
        // Refine sphere intersection point
        p *= self.radius / p.length();
        if p.x == 0.0 && p.y == 0.0 {
            p.x = 1e-5 * self.radius;
        }
        p
    }

    /// Whether no hit can be clipped away: the sphere spans its whole z range and all of phi
    /// (`phi_of` never exceeds `2 pi` as an `f32`).
    #[inline]
    fn is_whole(&self) -> bool {
        self.z_min <= -self.radius && self.z_max >= self.radius && self.phi_max >= 2.0 * PI
    }

    #[inline]
    fn clipped(&self, p: Vec3) -> bool {
        (self.z_min > -self.radius && p.z < self.z_min)
            || (self.z_max < self.radius && p.z > self.z_max)
            || phi_of(p) > self.phi_max
    }

    /// The object-space ray and the roots of its quadratic, when the far root might be
    /// positive and the near one below `t_max`.
    #[inline]
    fn roots(&self, r: &Ray) -> Option<(Ray, EFloat, EFloat)> {
        // Transform the ray to object space
        let (ray, o_err, d_err) = self.world_to_object.ray_with_error(r);
        if misses_sphere(ray.o, ray.d, self.radius) {
            return None;
        }
        let (a, b, c) = coefficients::<EFloat>(&ray, o_err, d_err, self.radius);

        // Solve quadratic equation for t values
        let (t0, t1) = quadratic(a, b, c)?;

        // Check quadric shape t0 and t1 for nearest intersection
        if t0.upper_bound() > ray.t_max || t1.lower_bound() <= 0.0 {
            return None;
        }
        Some((ray, t0, t1))
    }

    /// For a whole sphere: the object-space ray and the `t` of its hit. The roots are first
    /// found as [`Enclosed`] values, which settle pbrt-v3's tests of the interval ends for
    /// nearly every ray; the rest, rays that graze the sphere or start on it, are solved
    /// again with [`EFloat`] intervals.
    #[inline]
    fn whole_hit(&self, r: &Ray) -> Option<(Ray, f32)> {
        let (ray, o_err, d_err) = self.world_to_object.ray_with_error(r);
        let roots = enclosed_roots(&ray, o_err, d_err, self.radius);
        let t = whole_sphere_t(roots, ray.t_max)
            .unwrap_or_else(|| exact_whole_sphere_t(&ray, o_err, d_err, self.radius))?;
        Some((ray, t))
    }

    /// On a hit, `data` is the refined object-space point.
    pub fn intersect_hit(&self, r: &Ray) -> Option<Hit> {
        if self.is_whole() {
            let (ray, t) = self.whole_hit(r)?;
            return Some(Hit {
                t,
                data: self.refine(&ray, t),
                extra: 0.0,
            });
        }
        let (ray, t0, t1) = self.roots(r)?;
        let mut t_hit = t0;
        if t_hit.lower_bound() <= 0.0 {
            t_hit = t1;
            if t_hit.upper_bound() > ray.t_max {
                return None;
            }
        }
        let mut p = self.refine(&ray, t_hit.v);

        // Test sphere intersection against clipping parameters, then try the far root
        if self.clipped(p) {
            if t_hit == t1 || t1.upper_bound() > ray.t_max {
                return None;
            }
            t_hit = t1;
            p = self.refine(&ray, t_hit.v);
            if self.clipped(p) {
                return None;
            }
        }
        Some(Hit {
            t: t_hit.v,
            data: p,
            extra: 0.0,
        })
    }

    /// Whether [`Sphere::intersect_hit`] finds a hit; a whole sphere's hit point is not
    /// needed for that.
    pub fn intersect_p(&self, r: &Ray) -> bool {
        if self.is_whole() {
            self.whole_hit(r).is_some()
        } else {
            self.intersect_hit(r).is_some()
        }
    }

    pub fn interaction(&self, r: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.interaction_for(r, hit, false)
    }

    /// [`Sphere::interaction`] with `(u, v)`, `dndu` and `dndv` left zero, for a scene whose
    /// materials read none of them.
    pub fn interaction_lean(&self, r: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.interaction_for(r, hit, true)
    }

    #[inline(always)]
    fn interaction_for(&self, r: &Ray, hit: &Hit, lean: bool) -> SurfaceInteraction {
        let p = hit.data;
        let (radius, phi_max) = (self.radius, self.phi_max);
        let dtheta = self.theta_max - self.theta_min;
        let theta = (p.z / radius).clamp(-1.0, 1.0).acos();

        // Compute sphere dpdu and dpdv
        let inv_z_radius = 1.0 / (p.x * p.x + p.y * p.y).sqrt();
        let cos_phi = p.x * inv_z_radius;
        let sin_phi = p.y * inv_z_radius;
        let dpdu = Vec3::new(-phi_max * p.y, phi_max * p.x, 0.0);
        let dpdv = dtheta * Vec3::new(p.z * cos_phi, p.z * sin_phi, -radius * theta.sin());

        let (uv, dndu, dndv) = if lean {
            (Vec2::ZERO, Vec3::ZERO, Vec3::ZERO)
        } else {
            // Find parametric representation of sphere hit
            let u = phi_of(p) / phi_max;
            let v = (theta - self.theta_min) / dtheta;

            // Compute sphere dndu and dndv (Weingarten equations)
            let d2p_duu = -phi_max * phi_max * Vec3::new(p.x, p.y, 0.0);
            let d2p_duv = dtheta * p.z * phi_max * Vec3::new(-sin_phi, cos_phi, 0.0);
            let d2p_dvv = -dtheta * dtheta * p;
            // Coefficients of the fundamental forms
            let e1 = dpdu.dot(dpdu);
            let f1 = dpdu.dot(dpdv);
            let g1 = dpdv.dot(dpdv);
            let n = dpdu.cross(dpdv).normalize();
            let e2 = n.dot(d2p_duu);
            let f2 = n.dot(d2p_duv);
            let g2 = n.dot(d2p_dvv);
            let inv_egf2 = 1.0 / (e1 * g1 - f1 * f1);
            let dndu =
                (f2 * f1 - e2 * g1) * inv_egf2 * dpdu + (e2 * f1 - f2 * e1) * inv_egf2 * dpdv;
            let dndv =
                (g2 * f1 - f2 * g1) * inv_egf2 * dpdu + (f2 * f1 - g2 * e1) * inv_egf2 * dpdv;
            (Vec2::new(u, v), dndu, dndv)
        };

        // Compute error bounds for sphere intersection
        let p_error = gamma(5) * p.abs();

        let si = SurfaceInteraction::new(
            p,
            p_error,
            uv,
            -self.world_to_object.vector(r.d),
            dpdu,
            dpdv,
            dndu,
            dndv,
            r.time,
            self.reverse_orientation ^ self.transform_swaps_handedness,
        );
        transform_interaction(&self.object_to_world, &si, lean)
    }

    /// pbrt-v3's `Sphere::Sample(u, &pdf)`: uniform over the whole sphere, pdf 1 / area.
    pub fn sample_area(&self, u: Vec2) -> (Interaction, f32) {
        let mut p_obj = self.radius * uniform_sample_sphere(u);
        let mut n = self.object_to_world.normal(p_obj).normalize();
        if self.reverse_orientation {
            n = -n;
        }
        // Reproject p_obj to the sphere surface and compute its error
        p_obj *= self.radius / p_obj.length();
        let p_obj_error = gamma(5) * p_obj.abs();
        let (p, p_error) = self
            .object_to_world
            .point_with_prior_error(p_obj, p_obj_error);
        let it = Interaction {
            p,
            p_error,
            n,
            ..Default::default()
        };
        (it, 1.0 / self.area())
    }

    /// Whether `reference` (offset off its own surface towards the centre) is inside.
    fn reference_inside(&self, reference: &Interaction, p_center: Vec3) -> bool {
        let p_origin = offset_ray_origin(
            reference.p,
            reference.p_error,
            reference.n,
            p_center - reference.p,
        );
        p_origin.distance_squared(p_center) <= self.radius * self.radius
    }

    /// pbrt-v3's `Sphere::Sample(ref, u, &pdf)`: area sampling from inside, otherwise uniform
    /// sampling of the subtended cone; returns the point and its solid-angle pdf (may be 0).
    pub(super) fn sample_from(&self, reference: &Interaction, u: Vec2) -> (Interaction, f32) {
        let p_center = self.object_to_world.point(Vec3::ZERO);

        // Sample uniformly on sphere if the reference point is inside it
        if self.reference_inside(reference, p_center) {
            let (it, pdf) = self.sample_area(u);
            return (it, area_to_solid_angle(reference, &it, pdf));
        }

        // Compute coordinate system for sphere sampling
        let dc = reference.p.distance(p_center);
        let inv_dc = 1.0 / dc;
        let wc = (p_center - reference.p) * inv_dc;
        let (wc_x, wc_y) = coordinate_system(wc);

        // Compute theta and phi values for sample in cone
        let sin_theta_max = self.radius * inv_dc;
        let sin_theta_max2 = sin_theta_max * sin_theta_max;
        let inv_sin_theta_max = 1.0 / sin_theta_max;
        let cos_theta_max = (1.0 - sin_theta_max2).max(0.0).sqrt();
        let mut cos_theta = (cos_theta_max - 1.0) * u.x + 1.0;
        let mut sin_theta2 = 1.0 - cos_theta * cos_theta;
        if sin_theta_max2 < 0.000_685_23 {
            // Taylor expansion for small angles (sin^2 of 1.5 degrees), where the direct
            // formula cancels catastrophically
            sin_theta2 = sin_theta_max2 * u.x;
            cos_theta = (1.0 - sin_theta2).sqrt();
        }

        // Compute angle alpha from center of sphere to sampled point on surface
        let cos_alpha = sin_theta2 * inv_sin_theta_max
            + cos_theta
                * (1.0 - sin_theta2 * inv_sin_theta_max * inv_sin_theta_max)
                    .max(0.0)
                    .sqrt();
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let phi = u.y * 2.0 * PI;

        // Compute surface normal and sampled point on sphere
        let n_world = spherical_direction(sin_alpha, cos_alpha, phi, -wc_x, -wc_y, -wc);
        let p_world = p_center + self.radius * n_world;
        let it = Interaction {
            p: p_world,
            p_error: gamma(5) * p_world.abs(),
            n: if self.reverse_orientation {
                -n_world
            } else {
                n_world
            },
            ..Default::default()
        };
        (it, uniform_cone_pdf(cos_theta_max))
    }

    /// pbrt-v3's `Sphere::Pdf(ref, wi)`: the generic pdf from inside, the cone's otherwise.
    pub(super) fn pdf_from(&self, reference: &Interaction, wi: Vec3, shape: &Shape) -> f32 {
        let p_center = self.object_to_world.point(Vec3::ZERO);
        if self.reference_inside(reference, p_center) {
            return shape.pdf_by_intersection(reference, wi);
        }
        // Compute general sphere pdf
        let sin_theta_max2 = self.radius * self.radius / reference.p.distance_squared(p_center);
        let cos_theta_max = (1.0 - sin_theta_max2).max(0.0).sqrt();
        uniform_cone_pdf(cos_theta_max)
    }
}

/// The angle of `p` about the z axis, in `[0, 2 pi]`.
#[inline]
fn phi_of(p: Vec3) -> f32 {
    let phi = p.y.atan2(p.x);
    if phi < 0.0 {
        phi + 2.0 * PI
    } else {
        phi
    }
}

/// The coefficients `(a, b, c)` of the quadratic `a t^2 + b t + c` whose roots are where the
/// ray `o + t d`, its coordinates with errors `o_err` and `d_err`, meets a sphere of
/// `radius`, in pbrt-v3's order of operations.
#[inline(always)]
fn coefficients<T: Interval>(ray: &Ray, o_err: Vec3, d_err: Vec3, radius: f32) -> (T, T, T) {
    let ox = T::new(ray.o.x, o_err.x);
    let oy = T::new(ray.o.y, o_err.y);
    let oz = T::new(ray.o.z, o_err.z);
    let dx = T::new(ray.d.x, d_err.x);
    let dy = T::new(ray.d.y, d_err.y);
    let dz = T::new(ray.d.z, d_err.z);
    let a = dx * dx + dy * dy + dz * dz;
    let b = T::new(2.0, 0.0) * (dx * ox + dy * oy + dz * oz);
    let radius = T::new(radius, 0.0);
    let c = ox * ox + oy * oy + oz * oz - radius * radius;
    (a, b, c)
}

/// The roots `(q / a, c / q)` that [`quadratic`] finds for the sphere, before it orders
/// them, as [`Enclosed`] values; `None` when the discriminant is negative. Each
/// coefficient's radius is folded over its operations: for `a = dx dx + dy dy + dz dz`, the
/// products' corners lie within `sum(2 |d| e_d + e_d^2)` of the exact products, and three
/// operations add `3 x 4.0001 u` of slack at most.
#[inline(always)]
fn enclosed_roots(
    ray: &Ray,
    o_err: Vec3,
    d_err: Vec3,
    radius: f32,
) -> Option<(Enclosed, Enclosed)> {
    let (av, bv, cv) = coefficients::<f32>(ray, Vec3::ZERO, Vec3::ZERO, radius);
    let discrim = f64::from(bv) * f64::from(bv) - 4.0 * f64::from(av) * f64::from(cv);
    if discrim < 0.0 {
        return None;
    }
    let (o, d) = (Vec3A::from(ray.o).abs(), Vec3A::from(ray.d).abs());
    // The coordinates' radii, as `Enclosed::new` gives them
    let input_radius = |v: Vec3A, err: Vec3A| {
        err * (1.0 + Enclosed::SLACK) + (v + err) * Enclosed::SLACK + Vec3A::splat(Enclosed::TINY)
    };
    let (e_o, e_d) = (input_radius(o, o_err.into()), input_radius(d, d_err.into()));
    let a = Enclosed::widened(av, e_d.dot(2.0 * d + e_d), d.dot(d));
    // (twice the sum's radius: the doubling is one more operation)
    let b = Enclosed::widened(bv, 2.0 * (d.dot(e_o) + e_d.dot(o + e_o)), 2.0 * d.dot(o));
    let c = Enclosed::widened(cv, e_o.dot(2.0 * o + e_o), o.dot(o) + radius * radius);

    let root_discrim = discrim.sqrt();
    let float_root_discrim = Enclosed::new(
        root_discrim as f32,
        (f64::from(MACHINE_EPSILON) * root_discrim) as f32,
    );
    let rd = float_root_discrim.v;
    let qv = if bv < 0.0 {
        -0.5 * (bv - rd)
    } else {
        -0.5 * (bv + rd)
    };
    // A sum, then a halving
    let q = Enclosed::widened(
        qv,
        0.5 * (b.radius() + float_root_discrim.radius()),
        0.5 * (bv.abs() + rd.abs()),
    );
    Some((Enclosed::quotient(q, a), Enclosed::quotient(c, q)))
}

/// pbrt-v3's tests of a whole sphere's unordered `roots` (`None`: no real roots): `Some(t)`
/// of the hit, or `Some(None)` for a miss, as `EFloat` intervals decide them; `None` where
/// `T` cannot tell.
#[inline(always)]
fn whole_sphere_t<T: Decides>(roots: Option<(T, T)>, t_max: f32) -> Option<Option<f32>> {
    let Some((mut t0, mut t1)) = roots else {
        return Some(None);
    };
    if t0.lower_above_lower(t1)? {
        std::mem::swap(&mut t0, &mut t1);
    }
    // Check quadric shape t0 and t1 for nearest intersection
    if t0.upper_above(t_max)? || !t1.lower_above(0.0)? {
        return Some(None);
    }
    if t0.lower_above(0.0)? {
        return Some(Some(t0.central()));
    }
    Some((!t1.upper_above(t_max)?).then(|| t1.central()))
}

/// [`whole_sphere_t`] with `EFloat` intervals, which decide every test; kept out of line, as
/// few rays need it.
#[cold]
#[inline(never)]
fn exact_whole_sphere_t(ray: &Ray, o_err: Vec3, d_err: Vec3, radius: f32) -> Option<f32> {
    let (a, b, c) = coefficients::<EFloat>(ray, o_err, d_err, radius);
    whole_sphere_t(unordered_roots(a, b, c), ray.t_max).flatten()
}

/// Whether the quadratic of a ray `o + t d` against a sphere of `radius` has a negative
/// discriminant: the central values of [`quadratic`]'s coefficients, with the same `f32`
/// operations (the error intervals never change them) and the same `f64` discriminant, so
/// this decides exactly as `quadratic` does, without the cost of the intervals.
#[inline]
fn misses_sphere(o: Vec3, d: Vec3, radius: f32) -> bool {
    let ray = Ray::new(o, d);
    let (a, b, c) = coefficients::<f32>(&ray, Vec3::ZERO, Vec3::ZERO, radius);
    unordered_roots(a, b, c).is_none()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// World rays at a transformed sphere, in object space with their errors: aimed near
    /// the silhouette, started on the surface (as shadow and reflection rays are), from
    /// inside, and at random; `t_max` infinite, random, or next to a root.
    fn object_rays(seed: u64, n: usize) -> Vec<(Sphere, Ray, Vec3, Vec3)> {
        let mut rng = crate::rng::Rng::with_sequence(seed);
        let mut u = move || rng.uniform_f32() * 2.0 - 1.0;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let radius = 10f32.powf(3.0 * u());
            let to_world = Transform::translate(Vec3::new(u(), u(), u()) * 5.0 * radius)
                * Transform::rotate(180.0 * u(), Vec3::new(u(), u(), u() + 2.0))
                * Transform::scale(Vec3::splat(1.0 + 0.5 * u()));
            let sphere = Sphere::new(&to_world, false, radius, -radius, radius, 360.0);
            let on_surface = |v: Vec3| to_world.point(v.normalize_or_zero() * radius);
            let dir = Vec3::new(u(), u(), u());
            let (o, d) = match k % 4 {
                0 => {
                    let o = to_world.point(Vec3::new(u(), u(), u()) * 6.0 * radius);
                    let target = to_world.point(
                        Vec3::new(u(), u(), u()).normalize_or_zero() * radius * (1.0 + 1e-4 * u()),
                    );
                    (o, target - o)
                }
                1 => (on_surface(Vec3::new(u(), u(), u())), dir),
                2 => (to_world.point(Vec3::new(u(), u(), u()) * 0.5 * radius), dir),
                _ => (to_world.point(Vec3::new(u(), u(), u()) * 6.0 * radius), dir),
            };
            let mut world = Ray::new(o, d);
            world.t_max = match k % 3 {
                0 => f32::INFINITY,
                _ => 12.0 * radius * (u() + 1.0) / d.length().max(1e-6),
            };
            let (mut ray, o_err, d_err) = sphere.world_to_object.ray_with_error(&world);
            if k % 5 == 0 {
                // Next to one of the roots
                let exact = coefficients::<EFloat>(&ray, o_err, d_err, radius);
                if let Some((t0, t1)) = unordered_roots(exact.0, exact.1, exact.2) {
                    let t = if k % 2 == 0 { t0.v } else { t1.v };
                    ray.t_max = t * (1.0 + 1e-6 * u());
                }
            }
            out.push((sphere, ray, o_err, d_err));
        }
        out
    }

    /// The enclosed roots have the intervals' central values, bit for bit, and radii that
    /// take in the intervals.
    #[test]
    fn enclosed_roots_take_in_the_intervals() {
        let mut roots = 0;
        for (sphere, ray, o_err, d_err) in object_rays(21, 200_000) {
            let (a, b, c) = coefficients::<EFloat>(&ray, o_err, d_err, sphere.radius);
            let exact = unordered_roots(a, b, c);
            let enclosed = enclosed_roots(&ray, o_err, d_err, sphere.radius);
            assert_eq!(exact.is_some(), enclosed.is_some(), "{ray:?}");
            let (Some((t0, t1)), Some((e0, e1))) = (exact, enclosed) else {
                continue;
            };
            roots += 1;
            for (t, e) in [(t0, e0), (t1, e1)] {
                assert_eq!(t.v.to_bits(), e.v.to_bits(), "{ray:?}");
                let (lo, hi, v) = (
                    f64::from(t.lower_bound()),
                    f64::from(t.upper_bound()),
                    f64::from(t.v),
                );
                let r = f64::from(e.radius());
                assert!(lo <= v && v <= hi, "{t:?} does not contain its value");
                assert!(
                    lo >= v - r && hi <= v + r,
                    "{t:?} not within {r} of {v}, {ray:?}"
                );
            }
        }
        assert!(roots > 50_000, "{roots} rays with roots");
    }

    /// Where the enclosed roots settle pbrt-v3's tests, they settle them as the intervals
    /// do, and they settle them for nearly every ray that is not right at a root.
    #[test]
    fn enclosed_tests_agree_with_the_intervals() {
        let (mut settled, mut unsettled) = (0, 0);
        for (sphere, ray, o_err, d_err) in object_rays(22, 200_000) {
            let exact = exact_whole_sphere_t(&ray, o_err, d_err, sphere.radius);
            let enclosed = enclosed_roots(&ray, o_err, d_err, sphere.radius);
            match whole_sphere_t(enclosed, ray.t_max) {
                Some(t) => {
                    settled += 1;
                    assert_eq!(t.map(f32::to_bits), exact.map(f32::to_bits), "{ray:?}");
                }
                None => unsettled += 1,
            }
        }
        assert!(
            unsettled * 10 < settled,
            "{settled} settled, {unsettled} not"
        );
    }

    /// The cheap miss test agrees with the interval quadratic on random rays, grazing ones
    /// included.
    #[test]
    fn miss_test_matches_the_quadratic() {
        let mut rng = crate::rng::Rng::with_sequence(3);
        let mut u = || rng.uniform_f32() * 2.0 - 1.0;
        let (mut hits, mut misses) = (0, 0);
        for k in 0..200_000 {
            let radius = 0.01 + 10.0 * (u() + 1.0);
            let o = Vec3::new(u(), u(), u()) * 4.0 * radius;
            // Aim near the silhouette so that many rays graze
            let target = Vec3::new(u(), u(), u()).normalize_or_zero() * radius * (1.0 + 1e-3 * u());
            let d = if k % 2 == 0 {
                target - o
            } else {
                Vec3::new(u(), u(), u())
            };
            let ex = EFloat::exact;
            let (ox, oy, oz) = (ex(o.x), ex(o.y), ex(o.z));
            let (dx, dy, dz) = (ex(d.x), ex(d.y), ex(d.z));
            let a = dx * dx + dy * dy + dz * dz;
            let b = 2.0 * (dx * ox + dy * oy + dz * oz);
            let c = ox * ox + oy * oy + oz * oz - ex(radius) * ex(radius);
            let by_quadratic = quadratic(a, b, c).is_none();
            assert_eq!(
                misses_sphere(o, d, radius),
                by_quadratic,
                "o {o} d {d} r {radius}"
            );
            if by_quadratic {
                misses += 1;
            } else {
                hits += 1;
            }
        }
        assert!(
            hits > 10_000 && misses > 10_000,
            "{hits} hits, {misses} misses"
        );
    }
}
