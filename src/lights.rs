//! Lights: `LightSource "point"`, `"spot"`, `"distant"` and `AreaLightSource "diffuse"`, with
//! pbrt-v3's Light interface (`sample_li`, `pdf_li`, `power`, `le`, `sample_le`, `pdf_le`)
//! and the [`VisibilityTester`] that shadow rays go through.
//!
//! ```text
//! LightSource "point" "rgb I" [10 10 10] "point from" [0 4 0]
//! LightSource "spot" "rgb I" [50 50 50] "point from" [0 5 0] "point to" [0 0 0]
//!     "float coneangle" [30] "float conedeltaangle" [5]
//! LightSource "distant" "rgb L" [3 3 3] "point from" [0 0 0] "point to" [0 -1 0]
//! AttributeBegin
//!   AreaLightSource "diffuse" "rgb L" [4 4 4] "bool twosided" "false"
//!   Shape "sphere" "float radius" [0.5]
//! AttributeEnd
//! ```
//!
//! Point and spot lights are delta positions, the distant light a delta direction: their
//! `sample_li` pdf is 1 by convention and `pdf_li` is 0. The diffuse area light samples its
//! [`Shape`] by solid angle.

use std::f32::consts::PI;

use glam::{Mat4, Vec2, Vec3};

use crate::bvh::Bvh;
use crate::geometry::{coordinate_system, Bounds3, Ray, Transform};
use crate::interaction::Interaction;
use crate::rng::below_one;
use crate::sampling::{
    concentric_sample_disk, cosine_hemisphere_pdf, cosine_sample_hemisphere, uniform_cone_pdf,
    uniform_sample_cone, uniform_sample_sphere, uniform_sphere_pdf,
};
use crate::shapes::{Shape, ShapeSampleCache};
use crate::spectrum::{self, Spectrum};

/// pbrt-v3's `LightFlags` bit set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightFlags(pub u8);

impl LightFlags {
    pub const DELTA_POSITION: LightFlags = LightFlags(1);
    pub const DELTA_DIRECTION: LightFlags = LightFlags(2);
    pub const AREA: LightFlags = LightFlags(4);
    pub const INFINITE: LightFlags = LightFlags(8);
}

/// Whether a light with these flags is described by a delta distribution.
pub fn is_delta_light(flags: LightFlags) -> bool {
    flags.0 & (LightFlags::DELTA_POSITION.0 | LightFlags::DELTA_DIRECTION.0) != 0
}

/// The two end points of a shadow ray.
#[derive(Clone, Copy, Debug)]
pub struct VisibilityTester<'a> {
    /// The reference point, borrowed: copying it would reload a point just stored.
    pub p0: &'a Interaction,
    pub p1: Interaction,
}

impl VisibilityTester<'_> {
    /// Whether nothing in `bvh` blocks the segment (`p0.spawn_ray_to(p1)`).
    #[must_use]
    #[inline]
    pub fn unoccluded(&self, bvh: &Bvh) -> bool {
        !bvh.intersect_p(&self.p0.spawn_ray_to(&self.p1))
    }
}

#[derive(Clone, Copy, Debug)]
pub struct LightLiSample<'a> {
    pub li: Spectrum,
    pub wi: Vec3,
    pub pdf: f32,
    pub vis: VisibilityTester<'a>,
}

#[derive(Clone, Copy, Debug)]
pub struct LightLeSample {
    pub le: Spectrum,
    pub ray: Ray,
    pub n_light: Vec3,
    pub pdf_pos: f32,
    pub pdf_dir: f32,
}

#[derive(Clone, Debug)]
pub struct PointLight {
    pub p_light: Vec3,
    pub intensity: Spectrum,
}

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub p_light: Vec3,
    pub light_to_world: Transform,
    pub intensity: Spectrum,
    pub cos_total_width: f32,
    pub cos_falloff_start: f32,
}

#[derive(Clone, Debug)]
pub struct DistantLight {
    pub l: Spectrum,
    /// Direction towards the light, world space, normalized.
    pub w_light: Vec3,
    pub world_center: Vec3,
    pub world_radius: f32,
}

#[derive(Clone, Debug)]
pub struct DiffuseAreaLight {
    pub l_emit: Spectrum,
    pub shape: Shape,
    /// Emits on both sides of the surface (`"bool twosided" "true"`).
    pub two_sided: bool,
    /// What sampling reads of `shape` that is the same for every sample, its area among it.
    pub cache: ShapeSampleCache,
}

#[derive(Clone, Debug)]
pub enum Light {
    Point(PointLight),
    Spot(SpotLight),
    Distant(DistantLight),
    DiffuseArea(DiffuseAreaLight),
}

impl PointLight {
    /// A point light at the origin of `light_to_world` (pbrt-v3 applies `Translate(from)` to the
    /// current transform before this).
    #[must_use]
    pub fn new(light_to_world: &Transform, intensity: Spectrum) -> PointLight {
        PointLight {
            p_light: light_to_world.point(Vec3::ZERO),
            intensity,
        }
    }
}

impl SpotLight {
    /// pbrt-v3's `CreateSpotLight` geometry: `light_to_world` is the current transform times
    /// the frame looking from `from` to `to`; angles in degrees.
    ///
    /// Precisely: `light_to_world` is the current transform (CTM) when `LightSource "spot"`
    /// is read; the light's own frame is `light_to_world * Translate(from) * Inverse(dirToZ)`
    /// where `dirToZ` rotates `normalize(to - from)` onto `+z` (rows `du`, `dv`, `dir` of
    /// [`coordinate_system`]). The cone is `cone_angle` wide and starts to fall off at
    /// `cone_angle - cone_delta`. When `from == to` the light points along `+z`.
    #[must_use]
    pub fn new(
        light_to_world: &Transform,
        intensity: Spectrum,
        from: Vec3,
        to: Vec3,
        cone_angle: f32,
        cone_delta: f32,
    ) -> SpotLight {
        let dir = (to - from).try_normalize().unwrap_or(Vec3::Z);
        let (du, dv) = coordinate_system(dir);
        // dirToZ has rows du, dv, dir; it is a rotation, so its inverse is its transpose
        let z_to_dir = Mat4::from_cols(
            du.extend(0.0),
            dv.extend(0.0),
            dir.extend(0.0),
            Vec3::ZERO.extend(1.0),
        );
        let inv_dir_to_z = Transform {
            m: z_to_dir,
            m_inv: z_to_dir.transpose(),
        };
        let l2w = *light_to_world * Transform::translate(from) * inv_dir_to_z;
        SpotLight {
            p_light: l2w.point(Vec3::ZERO),
            light_to_world: l2w,
            intensity,
            cos_total_width: cone_angle.to_radians().cos(),
            cos_falloff_start: (cone_angle - cone_delta).to_radians().cos(),
        }
    }

    /// Fraction of the intensity emitted in world direction `w` (from the light outwards):
    /// 1 inside the falloff cone, 0 outside the total width, and between them pbrt-v3's
    /// `delta^4` ramp with `delta = (cos - cos_total) / (cos_start - cos_total)`.
    #[must_use]
    pub fn falloff(&self, w: Vec3) -> f32 {
        let wl = self
            .light_to_world
            .inverse()
            .vector(w)
            .try_normalize()
            .unwrap_or(Vec3::ZERO);
        let cos_theta = wl.z;
        if cos_theta < self.cos_total_width {
            return 0.0;
        }
        // (pbrt-v3 tests `>`, which divides 0 by 0 on the edge of a cone with no falloff band)
        if cos_theta >= self.cos_falloff_start {
            return 1.0;
        }
        // Compute falloff inside spotlight cone
        let delta =
            (cos_theta - self.cos_total_width) / (self.cos_falloff_start - self.cos_total_width);
        (delta * delta) * (delta * delta)
    }
}

impl DistantLight {
    /// `w` is `from - to` in light space; `light_to_world` orients it. The world bounds come
    /// later, through [`Light::preprocess`]. A zero `w` points the light along `+z`.
    #[must_use]
    pub fn new(light_to_world: &Transform, l: Spectrum, w: Vec3) -> DistantLight {
        DistantLight {
            l,
            w_light: light_to_world.vector(w).try_normalize().unwrap_or(Vec3::Z),
            world_center: Vec3::ZERO,
            world_radius: 0.0,
        }
    }
}

impl DiffuseAreaLight {
    /// An area light emitting `l_emit` from every point of `shape` (on the side its normal
    /// points to, or on both when `two_sided`).
    #[must_use]
    pub fn new(l_emit: Spectrum, shape: Shape, two_sided: bool) -> DiffuseAreaLight {
        DiffuseAreaLight {
            l_emit,
            cache: shape.sample_cache(),
            shape,
            two_sided,
        }
    }

    /// The shape's area.
    #[must_use]
    pub fn area(&self) -> f32 {
        self.cache.area
    }

    /// Emitted radiance leaving point `it` (with its surface normal) in direction `w`.
    #[must_use]
    pub fn l(&self, it: &Interaction, w: Vec3) -> Spectrum {
        if self.two_sided || it.n.dot(w) > 0.0 {
            self.l_emit
        } else {
            Spectrum::ZERO
        }
    }
}

impl Light {
    #[must_use]
    pub fn flags(&self) -> LightFlags {
        match self {
            Light::Point(_) | Light::Spot(_) => LightFlags::DELTA_POSITION,
            Light::Distant(_) => LightFlags::DELTA_DIRECTION,
            Light::DiffuseArea(_) => LightFlags::AREA,
        }
    }

    #[must_use]
    pub fn is_delta(&self) -> bool {
        is_delta_light(self.flags())
    }

    /// Called once the scene bounds are known (the distant light needs them).
    pub fn preprocess(&mut self, world_bound: &Bounds3) {
        if let Light::Distant(d) = self {
            let (center, radius) = world_bound.bounding_sphere();
            d.world_center = center;
            d.world_radius = radius;
        }
    }

    /// Incident radiance at `reference` from a sampled point of the light.
    ///
    /// `None` when the light cannot reach `reference` by sampling: the reference point sits on
    /// a point or spot light, or the area light's shape gives a zero pdf or the very point
    /// `reference`. A sample may still carry black radiance (outside a spot cone, the back of
    /// a one-sided area light), as in pbrt-v3; callers test `li`.
    #[must_use]
    #[inline]
    pub fn sample_li<'a>(&self, reference: &'a Interaction, u: Vec2) -> Option<LightLiSample<'a>> {
        match self {
            Light::Point(pl) => {
                let d2 = pl.p_light.distance_squared(reference.p);
                if d2 == 0.0 {
                    return None;
                }
                Some(LightLiSample {
                    li: pl.intensity / d2,
                    wi: (pl.p_light - reference.p) * d2.sqrt().recip(),
                    pdf: 1.0,
                    vis: VisibilityTester {
                        p0: reference,
                        p1: Interaction::at_point(pl.p_light, reference.time),
                    },
                })
            }
            Light::Spot(sl) => {
                let d2 = sl.p_light.distance_squared(reference.p);
                if d2 == 0.0 {
                    return None;
                }
                let wi = (sl.p_light - reference.p) * d2.sqrt().recip();
                Some(LightLiSample {
                    li: sl.intensity * sl.falloff(-wi) / d2,
                    wi,
                    pdf: 1.0,
                    vis: VisibilityTester {
                        p0: reference,
                        p1: Interaction::at_point(sl.p_light, reference.time),
                    },
                })
            }
            Light::Distant(dl) => {
                // A point surely outside the scene in the light's direction
                let p_outside = reference.p + dl.w_light * (2.0 * dl.world_radius);
                Some(LightLiSample {
                    li: dl.l,
                    wi: dl.w_light,
                    pdf: 1.0,
                    vis: VisibilityTester {
                        p0: reference,
                        p1: Interaction::at_point(p_outside, reference.time),
                    },
                })
            }
            Light::DiffuseArea(al) => {
                // (A coincident point has no direction; sample_cached returns None for it)
                let (p_shape, pdf, wi) = al.shape.sample_cached(reference, u, &al.cache)?;
                Some(LightLiSample {
                    li: al.l(&p_shape, -wi),
                    wi,
                    pdf,
                    vis: VisibilityTester {
                        p0: reference,
                        p1: p_shape,
                    },
                })
            }
        }
    }

    /// Solid-angle pdf with which [`Light::sample_li`] would pick direction `wi` from
    /// `reference`; 0 for delta lights.
    #[must_use]
    pub fn pdf_li(&self, reference: &Interaction, wi: Vec3) -> f32 {
        match self {
            Light::Point(_) | Light::Spot(_) | Light::Distant(_) => 0.0,
            Light::DiffuseArea(al) => al.shape.pdf(reference, wi),
        }
    }

    /// Whether the light emits nothing. Unlike a test of [`Light::power`], it holds before
    /// [`Light::preprocess`], which a distant light's power waits for.
    #[must_use]
    pub fn is_dark(&self) -> bool {
        match self {
            Light::Distant(dl) => spectrum::is_black(dl.l),
            _ => spectrum::is_black(self.power()),
        }
    }

    /// Total emitted power (the distant light's needs [`Light::preprocess`] first).
    #[must_use]
    pub fn power(&self) -> Spectrum {
        match self {
            Light::Point(pl) => 4.0 * PI * pl.intensity,
            Light::Spot(sl) => {
                // pbrt-v3's approximation: the ramp counted as half the band between the cones
                sl.intensity * 2.0 * PI * (1.0 - 0.5 * (sl.cos_falloff_start + sl.cos_total_width))
            }
            Light::Distant(dl) => dl.l * PI * dl.world_radius * dl.world_radius,
            Light::DiffuseArea(al) => {
                let sides = if al.two_sided { 2.0 } else { 1.0 };
                sides * al.l_emit * al.area() * PI
            }
        }
    }

    /// Radiance carried by a ray that escapes the scene (infinite lights only; zero here).
    #[must_use]
    pub fn le(&self, _ray: &Ray) -> Spectrum {
        Spectrum::ZERO
    }

    /// A ray leaving the light (for light tracing and photon mapping): position from `u1`,
    /// direction from `u2` (`u1` for point and spot lights). `None` when a pdf is zero.
    #[must_use]
    pub fn sample_le(&self, u1: Vec2, u2: Vec2, time: f32) -> Option<LightLeSample> {
        let s = match self {
            Light::Point(pl) => {
                let d = uniform_sample_sphere(u1);
                LightLeSample {
                    le: pl.intensity,
                    ray: ray_from(pl.p_light, d, time),
                    n_light: d,
                    pdf_pos: 1.0,
                    pdf_dir: uniform_sphere_pdf(),
                }
            }
            Light::Spot(sl) => {
                let w = uniform_sample_cone(u1, sl.cos_total_width);
                let d = sl.light_to_world.vector(w);
                LightLeSample {
                    le: sl.intensity * sl.falloff(d),
                    ray: ray_from(sl.p_light, d, time),
                    n_light: d,
                    pdf_pos: 1.0,
                    pdf_dir: uniform_cone_pdf(sl.cos_total_width),
                }
            }
            Light::Distant(dl) => {
                // A point on the disk facing the light, through the world's bounding sphere
                let (v1, v2) = coordinate_system(dl.w_light);
                let cd = concentric_sample_disk(u1);
                let p_disk = dl.world_center + dl.world_radius * (cd.x * v1 + cd.y * v2);
                let r2 = dl.world_radius * dl.world_radius;
                LightLeSample {
                    le: dl.l,
                    ray: ray_from(p_disk + dl.world_radius * dl.w_light, -dl.w_light, time),
                    n_light: -dl.w_light,
                    pdf_pos: 1.0 / (PI * r2),
                    pdf_dir: 1.0,
                }
            }
            Light::DiffuseArea(al) => {
                let (mut p_shape, pdf_pos) = al.shape.sample_area(u1);
                p_shape.time = time;
                let n = p_shape.n;
                // Cosine-weighted direction on the emitting side (either side if two-sided)
                let (w, pdf_dir) = if al.two_sided {
                    let mut u = u2;
                    if u.x < 0.5 {
                        u.x = below_one(u.x * 2.0);
                        let w = cosine_sample_hemisphere(u);
                        (w, 0.5 * cosine_hemisphere_pdf(w.z))
                    } else {
                        u.x = below_one((u.x - 0.5) * 2.0);
                        let mut w = cosine_sample_hemisphere(u);
                        w.z = -w.z;
                        (w, 0.5 * cosine_hemisphere_pdf(w.z.abs()))
                    }
                } else {
                    let w = cosine_sample_hemisphere(u2);
                    (w, cosine_hemisphere_pdf(w.z))
                };
                let (v1, v2) = coordinate_system(n);
                let w = w.x * v1 + w.y * v2 + w.z * n;
                LightLeSample {
                    le: al.l(&p_shape, w),
                    ray: p_shape.spawn_ray(w),
                    n_light: n,
                    pdf_pos,
                    pdf_dir,
                }
            }
        };
        if s.pdf_pos == 0.0 || s.pdf_dir == 0.0 {
            return None;
        }
        Some(s)
    }

    /// `(pdf_pos, pdf_dir)` of emitting `ray` from a point with normal `n_light`.
    #[must_use]
    pub fn pdf_le(&self, ray: &Ray, n_light: Vec3) -> (f32, f32) {
        match self {
            Light::Point(_) => (0.0, uniform_sphere_pdf()),
            Light::Spot(sl) => {
                let cos_theta = sl.light_to_world.inverse().vector(ray.d).z;
                let pdf_dir = if cos_theta >= sl.cos_total_width {
                    uniform_cone_pdf(sl.cos_total_width)
                } else {
                    0.0
                };
                (0.0, pdf_dir)
            }
            Light::Distant(dl) => (1.0 / (PI * dl.world_radius * dl.world_radius), 0.0),
            Light::DiffuseArea(al) => {
                let pdf_pos = if al.area() > 0.0 {
                    1.0 / al.area()
                } else {
                    0.0
                };
                let cos = n_light.dot(ray.d);
                let pdf_dir = if al.two_sided {
                    0.5 * cosine_hemisphere_pdf(cos.abs())
                } else {
                    cosine_hemisphere_pdf(cos.max(0.0))
                };
                (pdf_pos, pdf_dir)
            }
        }
    }
}

/// A ray from `o` along `d`, unbounded.
#[inline]
fn ray_from(o: Vec3, d: Vec3, time: f32) -> Ray {
    Ray {
        o,
        d,
        t_max: f32::INFINITY,
        time,
    }
}
