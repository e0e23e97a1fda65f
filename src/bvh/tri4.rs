//! Leaf triangles four at a time: the watertight test of `shapes::triangle` run on four
//! triangles in SIMD lanes with the same f32 operations per lane, so every lane's answer is
//! bit-for-bit the scalar test's. Lanes are then accepted in order against the shrinking
//! `t_max`, exactly as a scalar loop over the leaf would.

use glam::{BVec4A, Vec3, Vec4};

use crate::geometry::gamma;
use crate::shapes::{intersect_watertight_with, WatertightRay};

/// Up to four triangles' world-space vertices, `v[vertex][axis]` holding lane `i` for
/// primitive `prim[i]`; unused lanes are zero.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub(super) struct TriGroup {
    v: [[Vec4; 3]; 3],
    pub(super) prim: [u32; 4],
}

impl TriGroup {
    /// The triangles `tris` (at most four), which are primitives `ids`.
    pub(super) fn new(tris: &[[Vec3; 3]], ids: &[u32]) -> TriGroup {
        let mut v = [[[0.0f32; 4]; 3]; 3];
        let mut prim = [0; 4];
        for (lane, tri) in tris.iter().enumerate() {
            prim[lane] = ids[lane];
            for (j, p) in tri.iter().enumerate() {
                for axis in 0..3 {
                    v[j][axis][lane] = p[axis];
                }
            }
        }
        TriGroup {
            v: v.map(|vertex| vertex.map(Vec4::from_array)),
            prim,
        }
    }

    /// The vertices of `lane`.
    pub(super) fn vertices(&self, lane: usize) -> [Vec3; 3] {
        self.v
            .map(|vertex| Vec3::new(vertex[0][lane], vertex[1][lane], vertex[2][lane]))
    }

    /// The closest hit among the first `n` lanes before `*t_max`, as (lane, t,
    /// barycentrics); shortens `*t_max` to it.
    #[inline(always)]
    pub(super) fn closest(
        &self,
        n: u32,
        r: &WatertightRay,
        t_max: &mut f32,
    ) -> Option<(usize, f32, Vec3)> {
        let mut best = None;
        let Some(h) = test_lanes(self, r, *t_max, lanes(n)) else {
            for lane in 0..n as usize {
                if let Some((t, b)) = intersect_watertight_with(self.vertices(lane), r, *t_max) {
                    *t_max = t;
                    best = Some((lane, t, b));
                }
            }
            return best;
        };
        let mut mask = h.mask;
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            // The lane passed against the starting t_max; redo that comparison against the
            // current one
            let (det, t_scaled) = (h.det[i], h.t_scaled[i]);
            let t_max_det = *t_max * det;
            if (det < 0.0 && t_scaled < t_max_det) || (det > 0.0 && t_scaled > t_max_det) {
                continue;
            }
            let inv_det = 1.0 / det;
            let t = t_scaled * inv_det;
            *t_max = t;
            let b = Vec3::new(h.e0[i] * inv_det, h.e1[i] * inv_det, h.e2[i] * inv_det);
            best = Some((i, t, b));
        }
        best
    }

    /// Whether any of the first `n` lanes is hit before `t_max`.
    #[inline(always)]
    pub(super) fn any(&self, n: u32, r: &WatertightRay, t_max: f32) -> bool {
        match test_lanes(self, r, t_max, lanes(n)) {
            Some(h) => h.mask != 0,
            None => (0..n as usize)
                .any(|lane| intersect_watertight_with(self.vertices(lane), r, t_max).is_some()),
        }
    }
}

/// What [`test_lanes`] keeps of each lane to finish the test in order.
struct LaneHits {
    /// Bit `i` set when lane `i` passes the test against the starting `t_max`.
    mask: u32,
    e0: Vec4,
    e1: Vec4,
    e2: Vec4,
    det: Vec4,
    t_scaled: Vec4,
}

impl LaneHits {
    /// No lane passes (the other fields are then never read).
    const NONE: LaneHits = LaneHits {
        mask: 0,
        e0: Vec4::ZERO,
        e1: Vec4::ZERO,
        e2: Vec4::ZERO,
        det: Vec4::ZERO,
        t_scaled: Vec4::ZERO,
    };
}

/// Lanes `0..n`.
#[inline(always)]
fn lanes(n: u32) -> BVec4A {
    BVec4A::new(n > 0, n > 1, n > 2, n > 3)
}

/// The watertight test on the `valid` lanes against `t_max`; `None` when a valid lane has an
/// edge function of exactly zero, where the scalar test recomputes in f64 (the caller then
/// runs it lane by lane).
#[inline(always)]
fn test_lanes(g: &TriGroup, r: &WatertightRay, t_max: f32, valid: BVec4A) -> Option<LaneHits> {
    let o = r.o.to_array();
    let (ox, oy, oz) = (
        Vec4::splat(o[r.kx]),
        Vec4::splat(o[r.ky]),
        Vec4::splat(o[r.kz]),
    );
    let (sx, sy, sz) = (Vec4::splat(r.sx), Vec4::splat(r.sy), Vec4::splat(r.sz));
    // Translate vertices based on ray origin, and permute
    let translate = |j: usize| {
        let v = &g.v[j];
        (v[r.kx] - ox, v[r.ky] - oy, v[r.kz] - oz)
    };
    let (mut p0x, mut p0y, mut p0z) = translate(0);
    let (mut p1x, mut p1y, mut p1z) = translate(1);
    let (mut p2x, mut p2y, mut p2z) = translate(2);
    // Apply shear transformation to translated vertex positions
    p0x += sx * p0z;
    p0y += sy * p0z;
    p1x += sx * p1z;
    p1y += sy * p1z;
    p2x += sx * p2z;
    p2y += sy * p2z;
    // Compute edge function coefficients
    let e0 = p1x * p2y - p1y * p2x;
    let e1 = p2x * p0y - p2y * p0x;
    let e2 = p0x * p1y - p0y * p1x;
    let zero = Vec4::ZERO;
    if ((e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)) & valid).any() {
        return None;
    }
    // Perform triangle edge and determinant tests
    let mixed_signs = (e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero))
        & (e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero));
    let det = e0 + e1 + e2;
    if !(valid & !mixed_signs).any() {
        // Every lane's ray passes outside its triangle: the rest could only reject them
        return Some(LaneHits::NONE);
    }
    // Compute scaled hit distance and test against the ray's t range
    p0z *= sz;
    p1z *= sz;
    p2z *= sz;
    let t_scaled = e0 * p0z + e1 * p1z + e2 * p2z;
    let t_max_det = Vec4::splat(t_max) * det;
    let out_neg = det.cmplt(zero) & (t_scaled.cmpge(zero) | t_scaled.cmplt(t_max_det));
    let out_pos = det.cmpgt(zero) & (t_scaled.cmple(zero) | t_scaled.cmpgt(t_max_det));
    let in_range = valid & !(mixed_signs | det.cmpeq(zero) | out_neg | out_pos);
    if !in_range.any() {
        // No lane hits within the ray's range: the error bound could only reject more
        return Some(LaneHits::NONE);
    }
    let inv_det = Vec4::ONE / det;
    let t = t_scaled * inv_det;
    // Ensure that the computed t is conservatively greater than zero
    let max_zt = p0z.abs().max(p1z.abs()).max(p2z.abs());
    let delta_z = Vec4::splat(gamma(3)) * max_zt;
    let max_xt = p0x.abs().max(p1x.abs()).max(p2x.abs());
    let max_yt = p0y.abs().max(p1y.abs()).max(p2y.abs());
    let delta_x = Vec4::splat(gamma(5)) * (max_xt + max_zt);
    let delta_y = Vec4::splat(gamma(5)) * (max_yt + max_zt);
    let delta_e = Vec4::splat(2.0)
        * (Vec4::splat(gamma(2)) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let delta_t = Vec4::splat(3.0)
        * (Vec4::splat(gamma(3)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e)
        * inv_det.abs();
    let reject = mixed_signs | det.cmpeq(zero) | out_neg | out_pos | t.cmple(delta_t);
    Some(LaneHits {
        mask: (valid & !reject).bitmask(),
        e0,
        e1,
        e2,
        det,
        t_scaled,
    })
}
