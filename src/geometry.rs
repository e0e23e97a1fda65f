//! Rays, bounding boxes, transforms and pbrt-v3's floating-point error bounds.
//!
//! Everything the scene's `Translate`, `Rotate`, `LookAt`, `Transform` ... directives build ends
//! up here as a [`Transform`], a matrix with its inverse, applied the way pbrt-v3 applies it:
//! points carry a conservative absolute error bound (`gamma(3)` per the book, section 3.9) so
//! rays spawned from surfaces can be offset past their own surface.

use glam::{Mat4, Vec3, Vec3A, Vec4};

/// pbrt-v3's machine epsilon for `f32`: half an ulp of 1.
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// pbrt-v3's `ShadowEpsilon`: shadow rays stop this fraction short of their target.
pub const SHADOW_EPSILON: f32 = 0.0001;

/// The `gamma(n)` bound on the relative error of `n` successive floating-point operations.
#[must_use]
#[inline]
pub fn gamma(n: i32) -> f32 {
    let ne = n as f32 * MACHINE_EPSILON;
    ne / (1.0 - ne)
}

/// The next representable `f32` above `v` (infinity and NaN stay as they are).
#[must_use]
#[inline]
pub fn next_float_up(v: f32) -> f32 {
    if v.is_infinite() && v > 0.0 || v.is_nan() {
        return v;
    }
    let v = if v == -0.0 { 0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// [`next_float_up`] of each lane, without branches on x86-64.
#[must_use]
#[inline]
pub fn next_float_up_lanes(v: Vec4) -> Vec4 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_add_epi32, _mm_add_ps, _mm_and_ps, _mm_andnot_ps, _mm_castps_si128,
            _mm_castsi128_ps, _mm_cmpeq_ps, _mm_cmpunord_ps, _mm_or_ps, _mm_or_si128,
            _mm_set1_epi32, _mm_set1_ps, _mm_setzero_ps, _mm_srai_epi32,
        };
        // SAFETY: SSE2 is part of x86-64, so every CPU running this has it.
        unsafe {
            let x = _mm_add_ps(v.into(), _mm_setzero_ps()); // -0 + 0 = +0
            let bits = _mm_castps_si128(x);
            // +1 on the bits of a positive value, -1 on a negative one
            let step = _mm_or_si128(_mm_srai_epi32::<31>(bits), _mm_set1_epi32(1));
            let up = _mm_castsi128_ps(_mm_add_epi32(bits, step));
            let keep = _mm_or_ps(
                _mm_cmpeq_ps(x, _mm_set1_ps(f32::INFINITY)),
                _mm_cmpunord_ps(x, x),
            );
            _mm_or_ps(_mm_and_ps(keep, x), _mm_andnot_ps(keep, up)).into()
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Vec4::from_array(v.to_array().map(next_float_up))
    }
}

/// The next representable `f32` below `v`.
#[must_use]
#[inline]
pub fn next_float_down(v: f32) -> f32 {
    if v.is_infinite() && v < 0.0 || v.is_nan() {
        return v;
    }
    let v = if v == 0.0 { -0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

/// A semi-infinite line `o + t d` for `t` in `[0, t_max)`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Ray {
    pub o: Vec3,
    pub t_max: f32,
    pub d: Vec3,
    pub time: f32,
}

impl Ray {
    #[must_use]
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray {
            o,
            d,
            t_max: f32::INFINITY,
            time: 0.0,
        }
    }

    #[must_use]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// An axis-aligned box. The empty box has `min > max`, so unions with it are no-ops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds3 {
    pub min: Vec3,
    pub max: Vec3,
}

impl Default for Bounds3 {
    fn default() -> Self {
        Bounds3::EMPTY
    }
}

impl Bounds3 {
    pub const EMPTY: Bounds3 = Bounds3 {
        min: Vec3::splat(f32::MAX),
        max: Vec3::splat(f32::MIN),
    };

    #[must_use]
    pub fn from_point(p: Vec3) -> Bounds3 {
        Bounds3 { min: p, max: p }
    }

    #[must_use]
    pub fn from_points(a: Vec3, b: Vec3) -> Bounds3 {
        Bounds3 {
            min: a.min(b),
            max: a.max(b),
        }
    }

    #[must_use]
    pub fn union(&self, o: &Bounds3) -> Bounds3 {
        Bounds3 {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The eight corners, corner `i` taking `max` on the axes of the set bits of `i`
    /// (x: 1, y: 2, z: 4).
    #[must_use]
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    #[must_use]
    pub fn union_point(&self, p: Vec3) -> Bounds3 {
        Bounds3 {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    #[must_use]
    pub fn diagonal(&self) -> Vec3 {
        self.max - self.min
    }

    #[must_use]
    pub fn centroid(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// Surface area; 0 for an empty box.
    #[must_use]
    pub fn surface_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.diagonal();
        2.0 * (d.x * d.y + d.x * d.z + d.y * d.z)
    }

    /// Index of the longest axis (0, 1 or 2).
    #[must_use]
    pub fn maximum_extent(&self) -> usize {
        let d = self.diagonal();
        if d.x > d.y && d.x > d.z {
            0
        } else if d.y > d.z {
            1
        } else {
            2
        }
    }

    /// Centre and radius of a sphere enclosing the box (pbrt-v3 `BoundingSphere`).
    #[must_use]
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let c = self.centroid();
        let r = if self.is_empty() {
            0.0
        } else {
            c.distance(self.max)
        };
        (c, r)
    }

    /// Parametric range `(t0, t1)` where the ray overlaps the box, with pbrt-v3's conservative
    /// `1 + 2 gamma(3)` widening of the far distance.
    #[must_use]
    pub fn intersect_p(&self, ray: &Ray) -> Option<(f32, f32)> {
        let mut t0 = 0.0f32;
        let mut t1 = ray.t_max;
        for i in 0..3 {
            let inv = 1.0 / ray.d[i];
            let mut near = (self.min[i] - ray.o[i]) * inv;
            let mut far = (self.max[i] - ray.o[i]) * inv;
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            far *= 1.0 + 2.0 * gamma(3);
            t0 = if near > t0 { near } else { t0 };
            t1 = if far < t1 { far } else { t1 };
            if t0 > t1 {
                return None;
            }
        }
        Some((t0, t1))
    }
}

/// Builds an orthonormal basis `(v2, v3)` around the unit vector `v1` (pbrt-v3 `CoordinateSystem`).
#[must_use]
pub fn coordinate_system(v1: Vec3) -> (Vec3, Vec3) {
    let v2 = if v1.x.abs() > v1.y.abs() {
        Vec3::new(-v1.z, 0.0, v1.x) / (v1.x * v1.x + v1.z * v1.z).sqrt()
    } else {
        Vec3::new(0.0, v1.z, -v1.y) / (v1.y * v1.y + v1.z * v1.z).sqrt()
    };
    (v2, v1.cross(v2))
}

/// `v` of unit length, computed as [`Vec3::normalize`] computes it (times the reciprocal of
/// the length), so in SIMD lanes it gives the same bits; glam's `Vec3A::normalize` divides
/// by the length instead, which rounds differently.
#[must_use]
#[inline]
pub fn normalize_lanes(v: Vec3A) -> Vec3A {
    v * v.length_recip()
}

/// `n` flipped, if needed, to lie in the hemisphere of `v`.
#[must_use]
#[inline]
pub fn face_forward(n: Vec3, v: Vec3) -> Vec3 {
    if n.dot(v) < 0.0 {
        -n
    } else {
        n
    }
}

/// Spherical direction from angles, in the frame `(x, y, z)`.
#[must_use]
pub fn spherical_direction(
    sin_theta: f32,
    cos_theta: f32,
    phi: f32,
    x: Vec3,
    y: Vec3,
    z: Vec3,
) -> Vec3 {
    sin_theta * phi.cos() * x + sin_theta * phi.sin() * y + cos_theta * z
}

/// Moves `p` off its surface along the normal `n` by the error bound `p_error`, to the side
/// `w` points to, and rounds away from `p` so the new origin is strictly past the surface.
#[must_use]
#[inline(always)]
pub fn offset_ray_origin(p: Vec3, p_error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    // In SIMD lanes, the same operations as component by component: the origin leaves the
    // register as one vector, so the ray's loads of it find it in a single store
    let n = Vec3A::from(n);
    let d = n.abs().dot(p_error.into());
    let mut offset = d * n;
    if Vec3A::from(w).dot(n) < 0.0 {
        offset = -offset;
    }
    let po = Vec3A::from(p) + offset;
    // (next_float_down(v) is -next_float_up(-v))
    let up = Vec3A::from_vec4(next_float_up_lanes(po.extend(0.0)));
    let down = -Vec3A::from_vec4(next_float_up_lanes((-po).extend(0.0)));
    let zero = Vec3A::ZERO;
    let po = Vec3A::select(offset.cmplt(zero), down, po);
    Vec3A::select(offset.cmpgt(zero), up, po).into()
}

/// A 4x4 matrix with its inverse, as pbrt-v3's `Transform`.
///
/// The matrix is stored in glam's column-major [`Mat4`]; `m.col(j)[i]` is pbrt's `m[i][j]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub m_inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl std::ops::Mul for Transform {
    type Output = Transform;
    fn mul(self, o: Transform) -> Transform {
        Transform {
            m: self.m * o.m,
            m_inv: o.m_inv * self.m_inv,
        }
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        m: Mat4::IDENTITY,
        m_inv: Mat4::IDENTITY,
    };

    /// A transform from a matrix; `None` if the matrix is singular or not finite.
    #[must_use]
    pub fn try_from_matrix(m: Mat4) -> Option<Transform> {
        let det = m.determinant();
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let m_inv = m.inverse();
        if !m_inv.is_finite() {
            return None;
        }
        Some(Transform { m, m_inv })
    }

    /// From 16 numbers in pbrt's row-major order (`m[0][0], m[0][1], ...`).
    #[must_use]
    pub fn try_from_rows(r: [f32; 16]) -> Option<Transform> {
        Transform::try_from_matrix(Mat4::from_cols_array(&r).transpose())
    }

    #[must_use]
    pub fn inverse(&self) -> Transform {
        Transform {
            m: self.m_inv,
            m_inv: self.m,
        }
    }

    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }

    #[must_use]
    pub fn translate(d: Vec3) -> Transform {
        Transform {
            m: Mat4::from_translation(d),
            m_inv: Mat4::from_translation(-d),
        }
    }

    /// A scale. A zero factor gives an infinite inverse, as in pbrt-v3; callers that build
    /// user transforms check [`Transform::m_inv`] for finiteness.
    #[must_use]
    pub fn scale(s: Vec3) -> Transform {
        Transform {
            m: Mat4::from_scale(s),
            m_inv: Mat4::from_scale(1.0 / s),
        }
    }

    /// Rotation by `theta_deg` degrees about `axis` (pbrt-v3 `Rotate`: the inverse is the transpose).
    #[must_use]
    pub fn rotate(theta_deg: f32, axis: Vec3) -> Transform {
        let a = axis.normalize();
        let (sin_t, cos_t) = theta_deg.to_radians().sin_cos();
        let rows = [
            a.x * a.x + (1.0 - a.x * a.x) * cos_t,
            a.x * a.y * (1.0 - cos_t) - a.z * sin_t,
            a.x * a.z * (1.0 - cos_t) + a.y * sin_t,
            0.0,
            a.x * a.y * (1.0 - cos_t) + a.z * sin_t,
            a.y * a.y + (1.0 - a.y * a.y) * cos_t,
            a.y * a.z * (1.0 - cos_t) - a.x * sin_t,
            0.0,
            a.x * a.z * (1.0 - cos_t) - a.y * sin_t,
            a.y * a.z * (1.0 - cos_t) + a.x * sin_t,
            a.z * a.z + (1.0 - a.z * a.z) * cos_t,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
        ];
        let m = Mat4::from_cols_array(&rows).transpose();
        Transform {
            m,
            m_inv: m.transpose(),
        }
    }

    /// pbrt-v3's `LookAt`: the world-to-camera transform of a camera at `pos` looking at `look`.
    /// `None` when `up` is parallel to the viewing direction.
    #[must_use]
    pub fn look_at(pos: Vec3, look: Vec3, up: Vec3) -> Option<Transform> {
        let dir = (look - pos).normalize();
        if up.normalize().cross(dir).length() == 0.0 || !dir.is_finite() {
            return None;
        }
        let right = up.normalize().cross(dir).normalize();
        let new_up = dir.cross(right);
        let camera_to_world = Mat4::from_cols(
            right.extend(0.0),
            new_up.extend(0.0),
            dir.extend(0.0),
            pos.extend(1.0),
        );
        let world_to_camera = camera_to_world.inverse();
        Some(Transform {
            m: world_to_camera,
            m_inv: camera_to_world,
        })
    }

    /// pbrt-v3's `Perspective(fov, n, f)`: camera space to the perspective screen space.
    #[must_use]
    pub fn perspective(fov_deg: f32, n: f32, f: f32) -> Transform {
        let persp = Mat4::from_cols(
            Vec4::new(1.0, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0, 0.0, 0.0),
            Vec4::new(0.0, 0.0, f / (f - n), 1.0),
            Vec4::new(0.0, 0.0, -f * n / (f - n), 0.0),
        );
        let inv_tan_ang = 1.0 / (fov_deg.to_radians() / 2.0).tan();
        Transform::scale(Vec3::new(inv_tan_ang, inv_tan_ang, 1.0))
            * Transform {
                m: persp,
                m_inv: persp.inverse(),
            }
    }

    /// pbrt-v3's `Orthographic(zNear, zFar)`.
    #[must_use]
    pub fn orthographic(z_near: f32, z_far: f32) -> Transform {
        Transform::scale(Vec3::new(1.0, 1.0, 1.0 / (z_far - z_near)))
            * Transform::translate(Vec3::new(0.0, 0.0, -z_near))
    }

    /// Whether the transform flips handedness (negative determinant of the upper 3x3).
    #[must_use]
    pub fn swaps_handedness(&self) -> bool {
        glam::Mat3::from_mat4(self.m).determinant() < 0.0
    }

    /// Applies the transform to a point, dividing by the homogeneous weight when it is not 1
    /// (as pbrt-v3 divides points and vectors: by multiplying with the reciprocal).
    #[must_use]
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        let r = self.m * p.extend(1.0);
        if r.w == 1.0 {
            r.truncate()
        } else {
            r.truncate() * r.w.recip()
        }
    }

    /// Applies the transform to a point and returns a bound on the absolute rounding error,
    /// in SIMD lanes: the products [`Transform::point`] sums are the ones the error bound sums
    /// the magnitudes of, so they are made once; lane by lane the operations are the same.
    #[inline]
    fn point_with_error_lanes(&self, p: Vec3) -> (Vec3A, Vec3A) {
        let m = &self.m;
        let (x, y, z) = (m.x_axis * p.x, m.y_axis * p.y, m.z_axis * p.z);
        let r = x + y + z + m.w_axis;
        let abs_sum = x.abs() + y.abs() + z.abs() + m.w_axis.abs();
        let point = if r.w == 1.0 {
            Vec3A::from_vec4(r)
        } else {
            Vec3A::from_vec4(r) * r.w.recip()
        };
        (point, gamma(3) * Vec3A::from_vec4(abs_sum))
    }

    /// Applies the transform to a point and returns a bound on the absolute rounding error
    /// (pbrt-v3's `Transform::operator()(p, &pError)`).
    #[must_use]
    #[inline]
    pub fn point_with_error(&self, p: Vec3) -> (Vec3, Vec3) {
        let (p, error) = self.point_with_error_lanes(p);
        (p.into(), error.into())
    }

    /// Applies the transform to a point that already carries an error bound `p_error`.
    #[must_use]
    #[inline]
    pub fn point_with_prior_error(&self, p: Vec3, p_error: Vec3) -> (Vec3, Vec3) {
        let m = &self.m;
        let (cx, cy, cz, cw) = (
            m.x_axis.truncate().abs(),
            m.y_axis.truncate().abs(),
            m.z_axis.truncate().abs(),
            m.w_axis.truncate().abs(),
        );
        let prior = cx * p_error.x + cy * p_error.y + cz * p_error.z;
        let own = (m.x_axis.truncate() * p.x).abs()
            + (m.y_axis.truncate() * p.y).abs()
            + (m.z_axis.truncate() * p.z).abs()
            + cw;
        (self.point(p), (gamma(3) + 1.0) * prior + gamma(3) * own)
    }

    #[must_use]
    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }

    /// Applies the transform to a vector with a bound on the rounding error, in SIMD lanes as
    /// [`Transform::point_with_error_lanes`].
    #[inline]
    fn vector_with_error_lanes(&self, v: Vec3) -> (Vec3A, Vec3A) {
        let m = &self.m;
        let (x, y, z) = (m.x_axis * v.x, m.y_axis * v.y, m.z_axis * v.z);
        let abs_sum = x.abs() + y.abs() + z.abs();
        (
            Vec3A::from_vec4(x + y + z),
            gamma(3) * Vec3A::from_vec4(abs_sum),
        )
    }

    /// Transforms a surface normal (by the inverse transpose); the result is not normalized.
    #[must_use]
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        self.m_inv.transpose().transform_vector3(n)
    }

    /// Transforms a ray as pbrt-v3 does: the origin moves forward along the direction by its
    /// error bound, so the transformed origin is never behind the true one.
    #[must_use]
    pub fn ray(&self, r: &Ray) -> Ray {
        self.ray_parts(r.o, r.d, r.t_max, r.time)
    }

    /// [`Transform::ray`] of the ray with origin `o`, direction `d`, `t_max` and `time`.
    #[must_use]
    #[inline(always)]
    pub fn ray_parts(&self, o: Vec3, d: Vec3, mut t_max: f32, time: f32) -> Ray {
        let (mut o, o_error) = self.point_with_error_lanes(o);
        let d = Vec3A::from(self.vector(d));
        let length_squared = d.length_squared();
        if length_squared > 0.0 {
            let dt = d.abs().dot(o_error) / length_squared;
            o += d * dt;
            t_max -= dt;
        }
        Ray {
            o: o.into(),
            d: d.into(),
            t_max,
            time,
        }
    }

    /// Transforms a ray and returns the error bounds of origin and direction; the origin is
    /// advanced by its error but `t_max` is kept (pbrt-v3's three-argument overload).
    #[must_use]
    pub fn ray_with_error(&self, r: &Ray) -> (Ray, Vec3, Vec3) {
        let (mut o, o_error) = self.point_with_error_lanes(r.o);
        let (d, d_error) = self.vector_with_error_lanes(r.d);
        let length_squared = d.length_squared();
        if length_squared > 0.0 {
            let dt = d.abs().dot(o_error) / length_squared;
            o += d * dt;
        }
        (
            Ray {
                o: o.into(),
                d: d.into(),
                t_max: r.t_max,
                time: r.time,
            },
            o_error.into(),
            d_error.into(),
        )
    }

    /// The bounding box of the transformed corners of `b`.
    #[must_use]
    pub fn bounds(&self, b: &Bounds3) -> Bounds3 {
        b.corners()
            .into_iter()
            .fold(Bounds3::EMPTY, |r, c| r.union_point(self.point(c)))
    }
}

/// Floats at the edges of `next_float_up`'s cases: zeros of both signs, ones, the smallest
/// subnormals, the largest finite values and the infinities.
#[cfg(test)]
pub(crate) const FLOAT_EDGES: [f32; 10] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    f32::from_bits(1),
    -f32::from_bits(1),
    f32::MAX,
    -f32::MAX,
    f32::INFINITY,
    f32::NEG_INFINITY,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_float_steps_one_ulp() {
        let edges = FLOAT_EDGES;
        for (i, &x) in edges.iter().enumerate() {
            let y = edges[(i + 3) % edges.len()];
            let lanes = next_float_up_lanes(Vec4::new(x, y, -x, 1e-30));
            let scalar = [x, y, -x, 1e-30].map(next_float_up);
            assert_eq!(lanes.to_array().map(f32::to_bits), scalar.map(f32::to_bits));
        }
        assert!(next_float_up(1.0) > 1.0);
        assert_eq!(next_float_up(1.0).to_bits(), 1.0f32.to_bits() + 1);
        assert!(next_float_down(1.0) < 1.0);
        assert!(next_float_up(0.0) > 0.0);
        assert!(next_float_down(0.0) < 0.0);
        assert!(next_float_up(-1.0) > -1.0);
        assert_eq!(next_float_up(f32::INFINITY), f32::INFINITY);
    }

    /// pbrt-v3's `OffsetRayOrigin`, component by component as the book writes it.
    fn offset_ray_origin_reference(p: Vec3, p_error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
        let d = n.abs().dot(p_error);
        let mut offset = d * n;
        if w.dot(n) < 0.0 {
            offset = -offset;
        }
        let mut po = p + offset;
        for i in 0..3 {
            if offset[i] > 0.0 {
                po[i] = next_float_up(po[i]);
            } else if offset[i] < 0.0 {
                po[i] = next_float_down(po[i]);
            }
        }
        po
    }

    /// The SIMD `offset_ray_origin` gives the book's origin bit for bit: over random points,
    /// errors, normals and directions, with zero and signed-zero normal components, zero
    /// errors, points on the axes and at the float edges.
    #[test]
    fn offset_ray_origin_is_the_books_bit_for_bit() {
        let mut rng = crate::rng::Rng::with_sequence(7);
        let mut u = |scale: f32| (rng.uniform_f32() - 0.5) * scale;
        let mut checked = 0;
        for case in 0..20000 {
            let mut p = Vec3::new(u(20.0), u(20.0), u(20.0));
            let mut p_error = Vec3::new(u(1e-4).abs(), u(1e-4).abs(), u(1e-4).abs());
            let mut n = Vec3::new(u(2.0), u(2.0), u(2.0));
            let w = Vec3::new(u(2.0), u(2.0), u(2.0));
            let edge = |i: usize| FLOAT_EDGES[i % FLOAT_EDGES.len()];
            match case % 5 {
                1 => n[case % 3] = if case % 2 == 0 { 0.0 } else { -0.0 },
                2 => p_error = Vec3::ZERO,
                3 => p[case % 3] = edge(case / 5),
                4 => {
                    p = Vec3::new(edge(case / 5), edge(case / 7), edge(case / 11));
                    p_error = p_error.max(Vec3::splat(1e-30));
                    n = Vec3::new(edge(case / 13), 0.5, -0.25);
                }
                _ => {}
            }
            let simd = offset_ray_origin(p, p_error, n, w);
            let book = offset_ray_origin_reference(p, p_error, n, w);
            if book.is_nan() {
                assert!(
                    simd.is_nan(),
                    "{p} {p_error} {n} {w}: {simd} against {book}"
                );
                continue;
            }
            assert_eq!(
                simd.to_array().map(f32::to_bits),
                book.to_array().map(f32::to_bits),
                "{p} {p_error} {n} {w}: {simd} against {book}"
            );
            checked += 1;
        }
        assert!(checked > 15000, "{checked}");
    }

    #[test]
    fn transform_times_inverse_is_identity() {
        let t = Transform::translate(Vec3::new(1.0, 2.0, 3.0))
            * Transform::rotate(30.0, Vec3::new(1.0, 1.0, 0.0))
            * Transform::scale(Vec3::new(2.0, 0.5, 3.0));
        let p = Vec3::new(0.3, -4.0, 2.0);
        let q = t.inverse().point(t.point(p));
        assert!((p - q).length() < 1e-5, "{p} {q}");
    }

    #[test]
    fn look_at_matches_pbrt_v3() {
        // pbrt-v3: LookAt 0 0 -5  0 0 0  0 1 0 is a translation by +5 in z.
        let t = Transform::look_at(Vec3::new(0.0, 0.0, -5.0), Vec3::ZERO, Vec3::Y).unwrap();
        assert_eq!(t.point(Vec3::ZERO), Vec3::new(0.0, 0.0, 5.0));
        // Looking down +x from the origin maps world +x to camera +z and world +z to camera -x
        // (pbrt is left-handed: right = up x dir).
        let t = Transform::look_at(Vec3::ZERO, Vec3::X, Vec3::Y).unwrap();
        assert!((t.vector(Vec3::X) - Vec3::Z).length() < 1e-6);
        assert!((t.vector(Vec3::Z) - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-6);
        assert!(Transform::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y).is_none());
    }

    #[test]
    fn perspective_matches_pbrt_v3() {
        // fov 90: points on the 45 degree line map to x = 1; z maps near -> 0, far -> 1.
        let t = Transform::perspective(90.0, 0.01, 1000.0);
        let p = t.point(Vec3::new(2.0, 0.0, 2.0));
        assert!((p.x - 1.0).abs() < 1e-5);
        assert!(t.point(Vec3::new(0.0, 0.0, 0.01)).z.abs() < 1e-5);
        assert!((t.point(Vec3::new(0.0, 0.0, 1000.0)).z - 1.0).abs() < 1e-5);
    }

    #[test]
    fn point_error_bounds_contain_exact_result() {
        let t = Transform::rotate(37.0, Vec3::new(0.2, 1.0, 0.3))
            * Transform::translate(Vec3::splat(1e4));
        let p = Vec3::new(0.123, 4.56, -7.89);
        let (q, err) = t.point_with_error_lanes(p);
        let m = t.m.as_dmat4();
        let exact = m.transform_point3(p.as_dvec3());
        for i in 0..3 {
            assert!((q[i] as f64 - exact[i]).abs() <= err[i] as f64);
        }
    }

    #[test]
    fn swaps_handedness() {
        assert!(Transform::scale(Vec3::new(-1.0, 1.0, 1.0)).swaps_handedness());
        assert!(!Transform::rotate(90.0, Vec3::Y).swaps_handedness());
    }

    #[test]
    fn bounds_ray_overlap() {
        let b = Bounds3::from_points(Vec3::splat(-1.0), Vec3::splat(1.0));
        let r = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        let (t0, t1) = b.intersect_p(&r).unwrap();
        assert!((t0 - 4.0).abs() < 1e-6 && (t1 - 6.0).abs() < 1e-3);
        let miss = Ray::new(Vec3::new(3.0, 0.0, -5.0), Vec3::Z);
        assert!(b.intersect_p(&miss).is_none());
    }
}
