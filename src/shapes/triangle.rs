//! Triangle meshes (`Shape "trianglemesh"`, `Shape "plymesh"`), after pbrt-v3's
//! `shapes/triangle.cpp`: vertices live in world space, rays are intersected with the
//! watertight algorithm, and the interaction carries pbrt-v3's shading frame from per-vertex
//! normals and tangents.

use glam::{DVec2, Vec2, Vec3, Vec3A};

use super::{Hit, Triangle};
use crate::geometry::{
    coordinate_system, face_forward, gamma, normalize_lanes, Bounds3, Ray, Transform,
};
use crate::interaction::{Interaction, Shading, SurfaceInteraction};
use crate::sampling::uniform_sample_triangle;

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
    ///
    /// Positions go through `object_to_world` as points, `S` as vectors and `N` as normals
    /// (not renormalized), as in pbrt-v3's `TriangleMesh` constructor.
    #[allow(clippy::too_many_arguments)]
    #[must_use]
    pub fn new(
        object_to_world: &Transform,
        reverse_orientation: bool,
        indices: Vec<u32>,
        mut p: Vec<Vec3>,
        mut n: Option<Vec<Vec3>>,
        mut s: Option<Vec<Vec3>>,
        uv: Option<Vec<Vec2>>,
    ) -> TriangleMesh {
        // Transform mesh vertices (and normals, tangents) to world space
        if !object_to_world.is_identity() {
            for v in &mut p {
                *v = object_to_world.point(*v);
            }
            if let Some(n) = &mut n {
                for v in n {
                    *v = object_to_world.normal(*v);
                }
            }
            if let Some(s) = &mut s {
                for v in s {
                    *v = object_to_world.vector(*v);
                }
            }
        }
        TriangleMesh {
            indices,
            p,
            n,
            s,
            uv,
            reverse_orientation,
            transform_swaps_handedness: object_to_world.swaps_handedness(),
        }
    }

    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Whether the mesh has no per-vertex normals, tangents or uvs: its triangles' shading
    /// reads only their positions.
    #[must_use]
    pub fn is_plain(&self) -> bool {
        self.n.is_none() && self.s.is_none() && self.uv.is_none()
    }

    /// Vertex indices of triangle `i`.
    #[inline(always)]
    pub(crate) fn vertex_indices(&self, i: u32) -> [usize; 3] {
        let k = 3 * i as usize;
        [
            self.indices[k] as usize,
            self.indices[k + 1] as usize,
            self.indices[k + 2] as usize,
        ]
    }

    /// World-space vertices of triangle `i`.
    #[inline(always)]
    pub(crate) fn vertices(&self, i: u32) -> [Vec3; 3] {
        let [a, b, c] = self.vertex_indices(i);
        [self.p[a], self.p[b], self.p[c]]
    }
}

/// The `(u, v)` of the three vertices; pbrt-v3's defaults when the mesh has none.
#[inline(always)]
fn vertex_uvs(mesh: &TriangleMesh, v: [usize; 3]) -> [Vec2; 3] {
    match &mesh.uv {
        Some(uv) => [uv[v[0]], uv[v[1]], uv[v[2]]],
        None => [Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::ONE],
    }
}

/// `dpdu`, `dpdv` from the vertex positions and uvs, with pbrt-v3's fallback to an arbitrary
/// frame around the geometric normal when the uv parameterization is degenerate. `None` when
/// that normal is itself degenerate (a zero-area triangle; the hit is bogus).
#[inline(always)]
fn partial_derivatives(p: [Vec3A; 3], uv: [Vec2; 3]) -> Option<(Vec3A, Vec3A)> {
    // Compute deltas for triangle partial derivatives
    let duv02 = uv[0] - uv[2];
    let duv12 = uv[1] - uv[2];
    let dp02 = p[0] - p[2];
    let dp12 = p[1] - p[2];
    let determinant = duv02.x * duv12.y - duv02.y * duv12.x;
    let degenerate_uv = determinant.abs() < 1e-8;
    if !degenerate_uv {
        let invdet = 1.0 / determinant;
        let dpdu = (duv12.y * dp02 - duv02.y * dp12) * invdet;
        let dpdv = (-duv12.x * dp02 + duv02.x * dp12) * invdet;
        if dpdu.cross(dpdv).length_squared() != 0.0 {
            return Some((dpdu, dpdv));
        }
    }
    // Handle zero determinant for triangle partial derivative matrix
    let ng = (p[2] - p[0]).cross(p[1] - p[0]);
    if ng.length_squared() == 0.0 {
        return None;
    }
    let (dpdu, dpdv) = coordinate_system(normalize_lanes(ng).into());
    Some((dpdu.into(), dpdv.into()))
}

/// [`partial_derivatives`] for pbrt-v3's default uvs `(0,0), (1,0), (1,1)`, with the same
/// arithmetic: the determinant is exactly 1, so `dpdu = (-dp02) - (-dp12)` and
/// `dpdv = (-0 dp02) + (-dp12)` bit for bit.
#[inline(always)]
fn default_uv_partial_derivatives(p: [Vec3A; 3]) -> Option<(Vec3A, Vec3A)> {
    let dp02 = p[0] - p[2];
    let dp12 = p[1] - p[2];
    let dpdu = dp12 - dp02;
    let dpdv = -0.0 * dp02 - dp12;
    if dpdu.cross(dpdv).length_squared() != 0.0 {
        return Some((dpdu, dpdv));
    }
    partial_derivatives(p, [Vec2::ZERO, Vec2::new(1.0, 0.0), Vec2::ONE])
}

impl<M: std::ops::Deref<Target = TriangleMesh>> Triangle<M> {
    #[must_use]
    pub fn world_bound(&self) -> Bounds3 {
        let [p0, p1, p2] = self.mesh.vertices(self.index);
        Bounds3::from_points(p0, p1).union_point(p2)
    }

    #[must_use]
    pub fn area(&self) -> f32 {
        let [p0, p1, p2] = self.mesh.vertices(self.index);
        0.5 * (p1 - p0).cross(p2 - p0).length()
    }

    /// Whether [`Triangle::intersect_hit`] reduces to the watertight test: the checks it adds
    /// for degenerate triangles depend on the triangle only, and pass for this one.
    #[must_use]
    pub fn never_rejects_hits(&self) -> bool {
        let p = self.mesh.vertices(self.index);
        let n = (p[0] - p[2]).cross(p[1] - p[2]);
        let ng = (p[2] - p[0]).cross(p[1] - p[0]);
        n.length_squared() != 0.0 && ng.length_squared() != 0.0
    }

    /// The watertight ray-triangle test; on a hit, `data` holds the barycentrics.
    #[inline(always)]
    pub fn intersect_hit(&self, ray: &Ray) -> Option<Hit> {
        let p = self.mesh.vertices(self.index);
        let (t, b) = intersect_watertight(p, ray)?;
        // Reject hits on triangles whose normal is degenerate: they would give a NaN frame
        let n = (p[0] - p[2]).cross(p[1] - p[2]);
        if n.length_squared() == 0.0 {
            return None;
        }
        let ng = (p[2] - p[0]).cross(p[1] - p[0]);
        if ng.length_squared() == 0.0 {
            let v = self.mesh.vertex_indices(self.index);
            partial_derivatives(p.map(Vec3A::from), vertex_uvs(&self.mesh, v))?;
        }
        Some(Hit {
            t,
            data: b,
            extra: 0.0,
        })
    }

    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.interaction_for(ray, hit, false)
    }

    /// [`Triangle::interaction`] without the hit's `(u, v)`, `dndu` and `dndv` (zero here),
    /// for scenes whose materials read none of them; the rest is bit-identical.
    pub fn interaction_lean(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        self.interaction_for(ray, hit, true)
    }

    #[inline(always)]
    fn interaction_for(&self, ray: &Ray, hit: &Hit, lean: bool) -> SurfaceInteraction {
        let mesh = &*self.mesh;
        let v = mesh.vertex_indices(self.index);
        let p = [mesh.p[v[0]], mesh.p[v[1]], mesh.p[v[2]]].map(Vec3A::from);
        let constants = HitConstants::of(mesh, p, v, lean);
        let mut si = SurfaceInteraction::default();
        interaction_with(mesh, p, v, ray, hit, lean, &constants, &mut si);
        si
    }

    /// [`Triangle::interaction`] (or with `lean`, [`Triangle::interaction_lean`]) given the
    /// triangle's vertices `p`, written into `si`: the mesh's vertex arrays are read only for
    /// its per-vertex normals, tangents and uvs, so a mesh without those may have given them
    /// up.
    ///
    /// `constants`, when given, must be [`Triangle::hit_constants`] of this triangle and its
    /// vertices `p`, and `lean` true: what every hit computes the same is then taken from it.
    #[inline(always)]
    pub(crate) fn interaction_with_vertices(
        &self,
        p: [Vec3A; 3],
        ray: &Ray,
        hit: &Hit,
        lean: bool,
        constants: Option<&HitConstants>,
        si: &mut SurfaceInteraction,
    ) {
        let mesh = &*self.mesh;
        let v = self.shading_indices();
        let constants = match constants {
            Some(c) if lean => *c,
            _ => HitConstants::of(mesh, p, v, lean),
        };
        interaction_with(mesh, p, v, ray, hit, lean, &constants, si);
    }

    /// The vertex indices the interaction reads the mesh's per-vertex data at (none for a
    /// plain mesh, which may have given up its indices).
    fn shading_indices(&self) -> [usize; 3] {
        if self.mesh.is_plain() {
            [0; 3]
        } else {
            self.mesh.vertex_indices(self.index)
        }
    }

    /// What the lean interaction ([`Triangle::interaction_lean`]) of a hit on this triangle,
    /// whose vertices are `p`, computes the same at every hit.
    #[must_use]
    pub(crate) fn hit_constants(&self, p: [Vec3A; 3]) -> HitConstants {
        let mesh = &*self.mesh;
        let v = self.shading_indices();
        HitConstants::of(mesh, p, v, true)
    }

    /// pbrt-v3's `Triangle::Sample(u, &pdf)`.
    pub fn sample_area(&self, u: Vec2) -> (Interaction, f32) {
        self.sample_area_in(u, self.area(), &self.sample_frame())
    }

    /// What [`Triangle::sample_area`] reads of the triangle that is the same for every
    /// sample, for a caller that samples it many times (an area light).
    #[must_use]
    pub fn sample_frame(&self) -> TriangleSampleFrame {
        let p = self.mesh.vertices(self.index);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        TriangleSampleFrame {
            p,
            n,
            front: self.sample_front(n),
        }
    }

    /// The normal every sampled point of the triangle gets, given its geometric normal `n`,
    /// when it is the same all over the triangle: always without vertex normals (`n`, or
    /// `-n` for a reversed orientation), and with them when all three are clearly on one
    /// side of the face.
    ///
    /// With vertex normals a sample's normal is `n` turned to the side of the normals
    /// interpolated at the sample. Each vertex normal `m` here has `n . m` beyond `1e-3`
    /// times the longest one's length, so every `m` is at least that long, and the
    /// interpolated normal's `f32` dot product with `n` keeps the sign of those three: the
    /// barycentrics sum to one and none is below about `-2^-23`, and the rounding of the
    /// interpolation and the product is some `1e-6` of the longest length.
    fn sample_front(&self, n: Vec3) -> Option<Vec3> {
        let mesh = &*self.mesh;
        if n == Vec3::ZERO {
            return None;
        }
        match &mesh.n {
            Some(mn) => {
                let v = mesh.vertex_indices(self.index);
                let ns = [mn[v[0]], mn[v[1]], mn[v[2]]];
                let big = ns.iter().map(|m| m.length()).fold(0.0, f32::max);
                let margin = 1e-3 * big;
                if ns.iter().all(|m| n.dot(*m) > margin) {
                    Some(n)
                } else if ns.iter().all(|m| n.dot(*m) < -margin) {
                    Some(-n)
                } else {
                    None
                }
            }
            None if mesh.reverse_orientation ^ mesh.transform_swaps_handedness => Some(-n),
            None => Some(n),
        }
    }

    /// [`Triangle::sample_area`] for a caller that has `area` and `frame` (which must be
    /// [`Triangle::area`] and [`Triangle::sample_frame`]) at hand.
    pub(crate) fn sample_area_in(
        &self,
        u: Vec2,
        area: f32,
        frame: &TriangleSampleFrame,
    ) -> (Interaction, f32) {
        let mesh = &*self.mesh;
        let [p0, p1, p2] = frame.p;
        let b = uniform_sample_triangle(u);
        let b2 = 1.0 - b.x - b.y;
        let p = b.x * p0 + b.y * p1 + b2 * p2;
        // Compute surface normal for sampled point on triangle
        let n = frame.front.unwrap_or_else(|| {
            let n = frame.n;
            if let Some(mn) = &mesh.n {
                let v = mesh.vertex_indices(self.index);
                let ns = b.x * mn[v[0]] + b.y * mn[v[1]] + b2 * mn[v[2]];
                face_forward(n, ns)
            } else if mesh.reverse_orientation ^ mesh.transform_swaps_handedness {
                -n
            } else {
                n
            }
        });
        // Compute error bounds for sampled point on triangle
        let p_abs_sum = (b.x * p0).abs() + (b.y * p1).abs() + (b2 * p2).abs();
        let it = Interaction {
            p,
            p_error: gamma(6) * p_abs_sum,
            n,
            ..Default::default()
        };
        (it, 1.0 / area)
    }
}

/// A triangle's vertices and its geometric normal `normalize((p1 - p0) x (p2 - p0))` (zero
/// for a degenerate triangle): pbrt-v3 recomputes the normal for each sample of the
/// triangle, and it is the same every time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleSampleFrame {
    p: [Vec3; 3],
    n: Vec3,
    /// The normal of every sample, when it does not depend on where the sample lies.
    pub front: Option<Vec3>,
}

/// The per-ray part of the watertight test: the permutation that makes the ray direction's
/// largest component `z`, and the shear that aligns the direction with `+z`. Computing it
/// once per ray instead of once per triangle changes no arithmetic.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WatertightRay {
    pub(crate) o: Vec3,
    pub(crate) kx: usize,
    pub(crate) ky: usize,
    pub(crate) kz: usize,
    pub(crate) sx: f32,
    pub(crate) sy: f32,
    pub(crate) sz: f32,
}

impl WatertightRay {
    #[inline(always)]
    pub(crate) fn new(ray: &Ray) -> WatertightRay {
        // Permute components of triangle vertices and ray direction
        let ad = ray.d.abs();
        let kz = if ad.x > ad.y {
            if ad.x > ad.z {
                0
            } else {
                2
            }
        } else if ad.y > ad.z {
            1
        } else {
            2
        };
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kx == 2 { 0 } else { kx + 1 };
        let d = ray.d.to_array();
        let (dx, dy, dz) = (d[kx], d[ky], d[kz]);
        WatertightRay {
            o: ray.o,
            kx,
            ky,
            kz,
            sx: -dx / dz,
            sy: -dy / dz,
            sz: 1.0 / dz,
        }
    }

    /// `v - o`, permuted.
    #[inline(always)]
    fn translate_permute(&self, v: Vec3) -> Vec3 {
        let a = (v - self.o).to_array();
        Vec3::new(a[self.kx], a[self.ky], a[self.kz])
    }
}

/// The watertight ray-triangle test (pbrt-v3 `Triangle::Intersect`, the book's section
/// 3.6.2): `t` and the barycentrics `(b0, b1, b2)` of the hit.
#[inline(always)]
pub(crate) fn intersect_watertight(p: [Vec3; 3], ray: &Ray) -> Option<(f32, Vec3)> {
    intersect_watertight_with(p, &WatertightRay::new(ray), ray.t_max)
}

/// [`intersect_watertight`] with the per-ray setup done beforehand, for hits before `t_max`.
#[inline(always)]
pub(crate) fn intersect_watertight_with(
    p: [Vec3; 3],
    ray: &WatertightRay,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    // Translate vertices based on ray origin, and permute
    let mut p0t = ray.translate_permute(p[0]);
    let mut p1t = ray.translate_permute(p[1]);
    let mut p2t = ray.translate_permute(p[2]);

    // Apply shear transformation to translated vertex positions
    let (sx, sy, sz) = (ray.sx, ray.sy, ray.sz);
    p0t.x += sx * p0t.z;
    p0t.y += sy * p0t.z;
    p1t.x += sx * p1t.z;
    p1t.y += sy * p1t.z;
    p2t.x += sx * p2t.z;
    p2t.y += sy * p2t.z;

    // Compute edge function coefficients e0, e1, e2
    let mut e0 = p1t.x * p2t.y - p1t.y * p2t.x;
    let mut e1 = p2t.x * p0t.y - p2t.y * p0t.x;
    let mut e2 = p0t.x * p1t.y - p0t.y * p1t.x;

    // Fall back to double precision test at triangle edges
    if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
        let (q0, q1, q2) = (
            DVec2::new(p0t.x as f64, p0t.y as f64),
            DVec2::new(p1t.x as f64, p1t.y as f64),
            DVec2::new(p2t.x as f64, p2t.y as f64),
        );
        e0 = (q1.x * q2.y - q1.y * q2.x) as f32;
        e1 = (q2.x * q0.y - q2.y * q0.x) as f32;
        e2 = (q0.x * q1.y - q0.y * q1.x) as f32;
    }

    // Perform triangle edge and determinant tests
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return None;
    }

    // Compute scaled hit distance to triangle and test against ray t range
    p0t.z *= sz;
    p1t.z *= sz;
    p2t.z *= sz;
    let t_scaled = e0 * p0t.z + e1 * p1t.z + e2 * p2t.z;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return None;
    }

    // Compute barycentric coordinates and t value for triangle intersection
    let inv_det = 1.0 / det;
    let b0 = e0 * inv_det;
    let b1 = e1 * inv_det;
    let b2 = e2 * inv_det;
    let t = t_scaled * inv_det;

    // Ensure that computed triangle t is conservatively greater than zero:
    // delta_z, then delta_x and delta_y, delta_e and finally delta_t
    let max_zt = p0t.z.abs().max(p1t.z.abs()).max(p2t.z.abs());
    let delta_z = gamma(3) * max_zt;
    let max_xt = p0t.x.abs().max(p1t.x.abs()).max(p2t.x.abs());
    let max_yt = p0t.y.abs().max(p1t.y.abs()).max(p2t.y.abs());
    let delta_x = gamma(5) * (max_xt + max_zt);
    let delta_y = gamma(5) * (max_yt + max_zt);
    let delta_e = 2.0 * (gamma(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let delta_t =
        3.0 * (gamma(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
    if t <= delta_t {
        return None;
    }
    Some((t, Vec3::new(b0, b1, b2)))
}

/// The parts of a triangle's interaction that depend on the triangle only: its partial
/// derivatives, its normalized normal and normalized `dpdu`. Computed once for a triangle hit
/// many times ([`Triangle::hit_constants`]), they give the same interaction bit for bit.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct HitConstants {
    dpdu: Vec3A,
    dpdv: Vec3A,
    /// `normalize((p0 - p2) x (p1 - p2))`, when that cross product is not zero.
    n: Option<Vec3A>,
    /// `normalize(dpdu)`, the shading tangent before it is made orthogonal to the normal.
    ss: Vec3A,
}

impl HitConstants {
    #[inline(always)]
    fn of(mesh: &TriangleMesh, p: [Vec3A; 3], v: [usize; 3], lean: bool) -> HitConstants {
        // Compute triangle partial derivatives
        let (dpdu, dpdv) = if lean && mesh.uv.is_none() {
            default_uv_partial_derivatives(p)
        } else {
            partial_derivatives(p, vertex_uvs(mesh, v))
        }
        .unwrap_or((Vec3A::X, Vec3A::Y));
        // The triangle's own normal, which overrides the constructor's dpdu x dpdv
        let nn = (p[0] - p[2]).cross(p[1] - p[2]);
        HitConstants {
            dpdu,
            dpdv,
            n: (nn.length_squared() > 0.0).then(|| normalize_lanes(nn)),
            ss: normalize_lanes(dpdu),
        }
    }
}

/// The interaction at a hit of the triangle with vertices `p`, which are those of vertex
/// indices `v` of `mesh` (read only for the mesh's per-vertex normals, tangents and uvs),
/// written into `si`: the caller's, so that the interaction is not built on the stack and
/// copied, in wide loads that wait for its narrow stores. The vector arithmetic runs in SIMD
/// lanes ([`Vec3A`]): lane by lane the same `f32` operations, so the same bits. `constants`
/// are the triangle's (`HitConstants::of`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn interaction_with(
    mesh: &TriangleMesh,
    p: [Vec3A; 3],
    v: [usize; 3],
    ray: &Ray,
    hit: &Hit,
    lean: bool,
    constants: &HitConstants,
    si: &mut SurfaceInteraction,
) {
    let [b0, b1, b2] = hit.data.to_array();
    let (dpdu, dpdv) = (constants.dpdu, constants.dpdv);

    // Compute error bounds for triangle intersection
    let p_abs_sum = (b0 * p[0]).abs() + (b1 * p[1]).abs() + (b2 * p[2]).abs();
    let p_error = gamma(7) * p_abs_sum;

    // Interpolate hit point
    let p_hit = b0 * p[0] + b1 * p[1] + b2 * p[2];

    *si = if let (true, Some(n)) = (lean, constants.n) {
        let n = n.into();
        let (dpdu, dpdv) = (dpdu.into(), dpdv.into());
        SurfaceInteraction {
            it: Interaction {
                p: p_hit.into(),
                p_error: p_error.into(),
                n,
                wo: (-Vec3A::from(ray.d)).normalize_or_zero().into(),
                time: ray.time,
            },
            uv: Vec2::ZERO,
            dpdu,
            dpdv,
            dndu: Vec3::ZERO,
            dndv: Vec3::ZERO,
            shading: Shading {
                n,
                dpdu,
                dpdv,
                dndu: Vec3::ZERO,
                dndv: Vec3::ZERO,
            },
            prim: 0,
            material: 0,
        }
    } else {
        // Interpolate (u,v) parametric coordinates and fill in the interaction
        let uv = vertex_uvs(mesh, v);
        let uv_hit = b0 * uv[0] + b1 * uv[1] + b2 * uv[2];
        let mut si = SurfaceInteraction::new(
            p_hit.into(),
            p_error.into(),
            uv_hit,
            -ray.d,
            dpdu.into(),
            dpdv.into(),
            Vec3::ZERO,
            Vec3::ZERO,
            ray.time,
            false,
        );
        // Override surface normal for the triangle
        let n = constants.n.map_or(si.it.n, Vec3::from);
        si.it.n = n;
        si.shading.n = n;
        si
    };
    let n = Vec3A::from(si.it.n);
    let vertex = |a: &[Vec3], i: usize| Vec3A::from(a[v[i]]);

    if mesh.n.is_some() || mesh.s.is_some() {
        // Initialize triangle shading geometry: shading normal ns
        let ns = match &mesh.n {
            Some(mn) => {
                let ns = b0 * vertex(mn, 0) + b1 * vertex(mn, 1) + b2 * vertex(mn, 2);
                if ns.length_squared() > 0.0 {
                    normalize_lanes(ns)
                } else {
                    n
                }
            }
            None => n,
        };
        // Shading tangent ss (`si.dpdu` is `dpdu`)
        let mut ss = match &mesh.s {
            Some(ms) => {
                let ss = b0 * vertex(ms, 0) + b1 * vertex(ms, 1) + b2 * vertex(ms, 2);
                if ss.length_squared() > 0.0 {
                    normalize_lanes(ss)
                } else {
                    constants.ss
                }
            }
            None => constants.ss,
        };
        // Shading bitangent ts, and ss adjusted to be orthogonal to it
        let mut ts = ss.cross(ns);
        if ts.length_squared() > 0.0 {
            ts = normalize_lanes(ts);
            ss = ts.cross(ns);
        } else {
            let (s, t) = coordinate_system(ns.into());
            (ss, ts) = (s.into(), t.into());
        }
        // dndu and dndv from the vertex normals
        let (dndu, dndv) = match &mesh.n {
            Some(mn) if !lean => {
                let uv = vertex_uvs(mesh, v);
                let duv02 = uv[0] - uv[2];
                let duv12 = uv[1] - uv[2];
                let dn1 = vertex(mn, 0) - vertex(mn, 2);
                let dn2 = vertex(mn, 1) - vertex(mn, 2);
                let determinant = duv02.x * duv12.y - duv02.y * duv12.x;
                if determinant.abs() < 1e-8 {
                    (Vec3A::ZERO, Vec3A::ZERO)
                } else {
                    let inv_det = 1.0 / determinant;
                    (
                        (duv12.y * dn1 - duv02.y * dn2) * inv_det,
                        (-duv12.x * dn1 + duv02.x * dn2) * inv_det,
                    )
                }
            }
            _ => (Vec3A::ZERO, Vec3A::ZERO),
        };
        si.set_shading_geometry(ss.into(), ts.into(), dndu.into(), dndv.into(), true);
    }

    // Ensure correct orientation of the geometric normal
    if mesh.n.is_some() {
        si.it.n = face_forward(si.it.n, si.shading.n);
    } else if mesh.reverse_orientation ^ mesh.transform_swaps_handedness {
        si.it.n = -si.it.n;
        si.shading.n = -si.shading.n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Transform;
    use crate::rng::Rng;
    use std::sync::Arc;

    /// A sample's normal taken from the frame's `front` is bit for bit the one interpolated
    /// at the sample, for triangles whose vertex normals lie clearly on one side, near the
    /// margin, on both sides, far apart in length, or are absent (either orientation).
    #[test]
    fn a_fixed_sample_normal_is_the_interpolated_one() {
        let mut rng = Rng::new();
        let mut u = || 2.0 * rng.uniform_f32() - 1.0;
        let (mut fixed, mut varying) = (0, 0);
        for case in 0..3000 {
            let p: Vec<Vec3> = (0..3).map(|_| Vec3::new(u(), u(), u()) * 10.0).collect();
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            let normals = match case % 5 {
                // No vertex normals
                0 => None,
                // Around the face normal or its opposite, of lengths up to 300 apart
                1 | 2 => {
                    let sign = if case % 2 == 0 { 1.0 } else { -1.0 };
                    let lens = [1.0, 0.3 + u().abs(), 10f32.powf(2.5 * u())];
                    Some(
                        lens.iter()
                            .map(|&l| (sign * face + 0.9 * Vec3::new(u(), u(), u())) * l)
                            .collect(),
                    )
                }
                // Almost in the face's plane: near the margin on either side, or within
                // rounding of the plane, all on the same side
                3 => {
                    let t = face.any_orthonormal_vector();
                    let tilt = if case % 2 == 0 {
                        1e-3 * (1.0 + 0.2 * u())
                    } else {
                        1e-7 * (1.0 + 0.9 * u())
                    };
                    Some(
                        (0..3)
                            .map(|_| {
                                (t + 0.5 * u() * face.cross(t)) * (1.0 + 0.1 * u()) + face * tilt
                            })
                            .collect(),
                    )
                }
                // Anything, mixed sides included
                _ => Some((0..3).map(|_| Vec3::new(u(), u(), u())).collect()),
            };
            let mesh = Arc::new(TriangleMesh::new(
                &Transform::IDENTITY,
                case % 7 == 0,
                vec![0, 1, 2],
                p,
                normals,
                None,
                None,
            ));
            let t = Triangle { mesh, index: 0 };
            let frame = t.sample_frame();
            let Some(front) = frame.front else {
                varying += 1;
                continue;
            };
            fixed += 1;
            let free = TriangleSampleFrame {
                front: None,
                ..frame
            };
            for _ in 0..200 {
                let s = Vec2::new(u().abs().min(ONE_MINUS), u().abs().min(ONE_MINUS));
                let (a, _) = t.sample_area_in(s, t.area(), &frame);
                let (b, _) = t.sample_area_in(s, t.area(), &free);
                assert_eq!(
                    a.n.to_array().map(f32::to_bits),
                    b.n.to_array().map(f32::to_bits)
                );
                assert_eq!(a.n, front);
            }
        }
        assert!(
            fixed > 1500 && varying > 300,
            "{fixed} fixed, {varying} varying"
        );
    }

    const ONE_MINUS: f32 = crate::rng::ONE_MINUS_EPSILON;

    /// A lean interaction made from a triangle's [`HitConstants`] is bit for bit the one made
    /// without them, for meshes with and without uvs, normals and tangents, degenerate
    /// triangles and uv parameterizations included; a full (not lean) interaction ignores
    /// them.
    #[test]
    fn hit_constants_give_the_same_interaction() {
        let mut rng = Rng::new();
        let mut u = || 2.0 * rng.uniform_f32() - 1.0;
        for case in 0..4000 {
            let mut p: Vec<Vec3> = (0..3).map(|_| Vec3::new(u(), u(), u()) * 5.0).collect();
            if case % 50 == 0 {
                // Collinear vertices: no normal of its own
                p[2] = p[0] + 2.0 * (p[1] - p[0]);
            }
            let vectors = |u: &mut dyn FnMut() -> f32| -> Vec<Vec3> {
                (0..3).map(|_| Vec3::new(u(), u(), u())).collect()
            };
            let n = (case % 2 == 0).then(|| vectors(&mut u));
            let tangents = (case % 3 == 0).then(|| vectors(&mut u));
            let uv = match case % 5 {
                0 => None,
                // All the same: a degenerate parameterization
                1 => Some(vec![Vec2::splat(0.5); 3]),
                _ => Some((0..3).map(|_| Vec2::new(u(), u())).collect()),
            };
            let mesh = Arc::new(TriangleMesh::new(
                &Transform::IDENTITY,
                case % 7 == 0,
                vec![0, 1, 2],
                p.clone(),
                n,
                tangents,
                uv,
            ));
            let t = Triangle { mesh, index: 0 };
            let vertices = [p[0], p[1], p[2]].map(Vec3A::from);
            let constants = t.hit_constants(vertices);
            let b0 = u().abs();
            let b1 = (1.0 - b0) * u().abs();
            let hit = Hit {
                t: 1.5,
                data: Vec3::new(b0, b1, 1.0 - b0 - b1),
                extra: 0.0,
            };
            let ray = Ray::new(
                Vec3::new(u(), u(), 9.0),
                Vec3::new(0.1 * u(), 0.1 * u(), -1.0),
            );
            for lean in [true, false] {
                let (mut with, mut without) = Default::default();
                t.interaction_with_vertices(
                    vertices,
                    &ray,
                    &hit,
                    lean,
                    Some(&constants),
                    &mut with,
                );
                t.interaction_with_vertices(vertices, &ray, &hit, lean, None, &mut without);
                assert_eq!(format!("{with:?}"), format!("{without:?}"), "case {case}");
                if lean {
                    assert_eq!(
                        format!("{with:?}"),
                        format!("{:?}", t.interaction_lean(&ray, &hit))
                    );
                }
            }
        }
    }
}
