//! Points where light meets a surface or a light: pbrt-v3's `Interaction` and
//! `SurfaceInteraction`, and the rays spawned from them (`spawn_ray`, `spawn_ray_to`), offset
//! by the point's error bound so they never re-hit the surface they leave.

use glam::{Vec2, Vec3};

use crate::geometry::{offset_ray_origin, Ray, SHADOW_EPSILON};

/// A point with its error bound and, on a surface, its geometric normal (zero otherwise).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Interaction {
    pub p: Vec3,
    pub p_error: Vec3,
    /// Geometric normal; zero for points not on a surface (a point light's position).
    pub n: Vec3,
    /// Outgoing direction (normalized), zero when not known.
    pub wo: Vec3,
    pub time: f32,
}

impl Interaction {
    /// A point in space with no surface and no error (a point light).
    #[must_use]
    pub fn at_point(p: Vec3, time: f32) -> Interaction {
        Interaction {
            p,
            time,
            ..Default::default()
        }
    }

    /// A ray leaving this point in direction `d`.
    #[must_use]
    #[inline]
    pub fn spawn_ray(&self, d: Vec3) -> Ray {
        let o = offset_ray_origin(self.p, self.p_error, self.n, d);
        Ray {
            o,
            d,
            t_max: f32::INFINITY,
            time: self.time,
        }
    }

    /// A ray from this point to the point `p2`, ending just short of it (`t` in `[0, 1)`).
    #[must_use]
    #[inline]
    pub fn spawn_ray_to_point(&self, p2: Vec3) -> Ray {
        let o = offset_ray_origin(self.p, self.p_error, self.n, p2 - self.p);
        let d = p2 - o;
        Ray {
            o,
            d,
            t_max: 1.0 - SHADOW_EPSILON,
            time: self.time,
        }
    }

    /// A ray from this point to another interaction, both ends offset off their surfaces.
    #[must_use]
    #[inline]
    pub fn spawn_ray_to(&self, it: &Interaction) -> Ray {
        let origin = offset_ray_origin(self.p, self.p_error, self.n, it.p - self.p);
        let target = offset_ray_origin(it.p, it.p_error, it.n, origin - it.p);
        let d = target - origin;
        Ray {
            o: origin,
            d,
            t_max: 1.0 - SHADOW_EPSILON,
            time: self.time,
        }
    }
}

/// The shading frame of a surface point, which may differ from the geometric one when a mesh
/// has per-vertex normals.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Shading {
    pub n: Vec3,
    pub dpdu: Vec3,
    pub dpdv: Vec3,
    pub dndu: Vec3,
    pub dndv: Vec3,
}

/// A ray-surface intersection, as pbrt-v3's `SurfaceInteraction`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceInteraction {
    pub it: Interaction,
    pub uv: Vec2,
    pub dpdu: Vec3,
    pub dpdv: Vec3,
    pub dndu: Vec3,
    pub dndv: Vec3,
    pub shading: Shading,
    /// Index of the primitive hit, set by the BVH.
    pub prim: u32,
    /// The material of the primitive hit (an index into the scene's materials, or
    /// `bvh::NO_MATERIAL`), set by the BVH with `prim`.
    pub material: u32,
}

impl SurfaceInteraction {
    /// pbrt-v3's constructor: the geometric normal is `normalize(dpdu x dpdv)`, flipped when
    /// `flip` (the shape's `reverseOrientation ^ transformSwapsHandedness`); the shading frame
    /// starts equal to the geometric one.
    #[allow(clippy::too_many_arguments)]
    #[must_use]
    pub fn new(
        p: Vec3,
        p_error: Vec3,
        uv: Vec2,
        wo: Vec3,
        dpdu: Vec3,
        dpdv: Vec3,
        dndu: Vec3,
        dndv: Vec3,
        time: f32,
        flip: bool,
    ) -> SurfaceInteraction {
        let mut n = dpdu.cross(dpdv).normalize();
        if flip {
            n = -n;
        }
        SurfaceInteraction {
            it: Interaction {
                p,
                p_error,
                n,
                wo: wo.normalize_or_zero(),
                time,
            },
            uv,
            dpdu,
            dpdv,
            dndu,
            dndv,
            shading: Shading {
                n,
                dpdu,
                dpdv,
                dndu,
                dndv,
            },
            prim: 0,
            material: 0,
        }
    }

    /// pbrt-v3's `SetShadingGeometry`: installs a shading frame; when
    /// `orientation_is_authoritative` the geometric normal is flipped to the shading normal's
    /// side, otherwise the shading normal to the geometric one's.
    pub fn set_shading_geometry(
        &mut self,
        dpdus: Vec3,
        dpdvs: Vec3,
        dndus: Vec3,
        dndvs: Vec3,
        orientation_is_authoritative: bool,
    ) {
        // (In SIMD lanes: the same operations lane by lane)
        let mut sn =
            crate::geometry::normalize_lanes(glam::Vec3A::from(dpdus).cross(dpdvs.into())).into();
        if orientation_is_authoritative {
            self.it.n = crate::geometry::face_forward(self.it.n, sn);
        } else {
            sn = crate::geometry::face_forward(sn, self.it.n);
        }
        self.shading = Shading {
            n: sn,
            dpdu: dpdus,
            dpdv: dpdvs,
            dndu: dndus,
            dndv: dndvs,
        };
    }

    #[must_use]
    pub fn p(&self) -> Vec3 {
        self.it.p
    }

    #[must_use]
    pub fn n(&self) -> Vec3 {
        self.it.n
    }

    #[must_use]
    #[inline]
    pub fn spawn_ray(&self, d: Vec3) -> Ray {
        self.it.spawn_ray(d)
    }
}
