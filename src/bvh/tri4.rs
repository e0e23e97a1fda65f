//! Leaf triangles in groups of four: the watertight test of `shapes::triangle` run on four
//! or, for two consecutive groups, eight triangles in SIMD lanes with the same f32
//! operations per lane, so every lane's answer is bit-for-bit the scalar test's. Lanes are
//! then accepted in order, each against the `t_max` the lanes before it left, exactly as a
//! scalar loop over the leaf would.

use std::ops::{Add, BitAnd, BitOr, Deref, Div, Mul, Not, Sub};

use glam::{BVec4A, Vec3, Vec3A, Vec4};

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

    /// The vertices of `lane`, made in registers: as an array of `Vec3`s they went through
    /// the stack in scalar stores, which the interaction's wide loads of them waited for.
    #[inline(always)]
    pub(super) fn vertices(&self, lane: usize) -> [Vec3A; 3] {
        self.v
            .map(|vertex| Vec3A::new(vertex[0][lane], vertex[1][lane], vertex[2][lane]))
    }
}

/// Up to four triangles of one mesh by their vertex indices, `v[vertex][i]` for primitive
/// `prim[i]`: two fifths of a [`TriGroup`]'s size, for meshes too large to copy. Unused lanes
/// repeat lane 0's indices, so every index is one of the mesh's.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct IndexedGroup {
    v: [[u32; 4]; 3],
    pub(super) prim: [u32; 4],
}

const _: () = assert!(std::mem::size_of::<IndexedGroup>() == 64);

impl IndexedGroup {
    /// The triangles with vertex indices `tris` (one to four), which are primitives `ids`.
    pub(super) fn new(tris: &[[u32; 3]], ids: &[u32]) -> IndexedGroup {
        let mut v = [[tris[0][0]; 4], [tris[0][1]; 4], [tris[0][2]; 4]];
        let mut prim = [ids[0]; 4];
        for (lane, tri) in tris.iter().enumerate() {
            prim[lane] = ids[lane];
            for (j, &i) in tri.iter().enumerate() {
                v[j][lane] = i;
            }
        }
        IndexedGroup { v, prim }
    }

    /// The group's triangles with their vertices fetched from `p`, the mesh's positions.
    #[inline(always)]
    fn gather(&self, p: &[Vec3]) -> TriGroup {
        const _: () = assert!(std::mem::size_of::<Vec3>() == 12);
        // SAFETY: a `Vec3` is three `f32`s without padding (`repr(C)`, size checked above)
        let coords = unsafe { std::slice::from_raw_parts(p.as_ptr().cast::<f32>(), 3 * p.len()) };
        // A vertex and the next one's x in one load (the last vertex has no next one)
        let load = |i: u32| {
            let k = 3 * i as usize;
            coords
                .get(k..k + 4)
                .map_or_else(|| p[i as usize].extend(0.0), Vec4::from_slice)
        };
        let vertex = |j: usize| {
            let [a, b, c, d] = self.v[j].map(load);
            let lanes = glam::Mat4::from_cols(a, b, c, d).transpose();
            [lanes.x_axis, lanes.y_axis, lanes.z_axis]
        };
        TriGroup {
            v: [vertex(0), vertex(1), vertex(2)],
            prim: self.prim,
        }
    }
}

/// Where a leaf's groups are: copied ([`TriGroup`]s, tested in place) or indexed
/// ([`Indexed`], whose vertices are fetched batch by batch).
pub(super) trait LeafGroups {
    type Batch: Deref<Target = [TriGroup]>;
    /// Groups `k..k + taken` (`taken` one or two) ready to test.
    fn batch(&self, k: usize, taken: usize) -> Self::Batch;
}

impl<'a> LeafGroups for &'a [TriGroup] {
    type Batch = &'a [TriGroup];
    #[inline(always)]
    fn batch(&self, k: usize, taken: usize) -> &'a [TriGroup] {
        &self[k..k + taken]
    }
}

/// A leaf's [`IndexedGroup`]s and the positions of the mesh they index.
#[derive(Clone, Copy)]
pub(super) struct Indexed<'a> {
    pub(super) groups: &'a [IndexedGroup],
    pub(super) p: &'a [Vec3],
}

/// One or two [`TriGroup`]s gathered from an [`Indexed`] leaf.
pub(super) struct Gathered {
    groups: [TriGroup; 2],
    len: usize,
}

impl Deref for Gathered {
    type Target = [TriGroup];
    #[inline(always)]
    fn deref(&self) -> &[TriGroup] {
        &self.groups[..self.len]
    }
}

impl LeafGroups for Indexed<'_> {
    type Batch = Gathered;
    #[inline(always)]
    fn batch(&self, k: usize, taken: usize) -> Gathered {
        let first = self.groups[k].gather(self.p);
        let second = if taken == 2 {
            self.groups[k + 1].gather(self.p)
        } else {
            first
        };
        Gathered {
            groups: [first, second],
            len: taken,
        }
    }
}

/// The closest hit among the `count` triangles of a leaf's `groups` before `*t_max`, as
/// (group, lane, t, barycentrics); shortens `*t_max` to it. The triangles are tested in
/// [`batches`], each against the `t_max` its predecessors left.
#[inline(always)]
pub(super) fn leaf_closest(
    groups: impl LeafGroups,
    count: u32,
    r: &WatertightRay,
    t_max: &mut f32,
) -> Option<(usize, usize, f32, Vec3)> {
    let mut best = None;
    for (k, taken, n) in batches(count) {
        let batch = groups.batch(k, taken);
        let hit = if taken == 2 {
            closest::<Lanes8>(&batch, n, r, t_max)
        } else {
            closest::<Vec4>(&batch, n, r, t_max)
        };
        if let Some((i, t, b)) = hit {
            best = Some((k + i / 4, i % 4, t, b));
        }
    }
    best
}

/// Whether any of the `count` triangles of a leaf's `groups` is hit before `t_max`.
#[inline(always)]
pub(super) fn leaf_any(groups: impl LeafGroups, count: u32, r: &WatertightRay, t_max: f32) -> bool {
    batches(count).any(|(k, taken, n)| {
        let batch = groups.batch(k, taken);
        if taken == 2 {
            any::<Lanes8>(&batch, n, r, t_max)
        } else {
            any::<Vec4>(&batch, n, r, t_max)
        }
    })
}

/// How a leaf of `count` triangles is tested: eight at a time (two groups) while more than
/// four are left, then four; as (first group, groups, triangles) per batch.
#[inline(always)]
fn batches(count: u32) -> impl Iterator<Item = (usize, usize, u32)> {
    let count = count as usize;
    (0..count.div_ceil(8)).map(move |b| {
        let left = count - 8 * b;
        (2 * b, if left > 4 { 2 } else { 1 }, left.min(8) as u32)
    })
}

/// Lane `i` of consecutive `groups`: its vertices.
fn vertices(groups: &[TriGroup], i: usize) -> [Vec3; 3] {
    groups[i / 4].vertices(i % 4).map(Vec3::from)
}

/// The closest hit among the first `n` lanes of `groups` (one group for `Vec4`, two for
/// [`Lanes8`]) before `*t_max`, as (lane, t, barycentrics); shortens `*t_max` to it.
#[inline(always)]
fn closest<W: Lanes>(
    groups: &[TriGroup],
    n: u32,
    r: &WatertightRay,
    t_max: &mut f32,
) -> Option<(usize, f32, Vec3)> {
    let mut best = None;
    let Some(h) = test_lanes::<W>(groups, r, *t_max, W::first(n)) else {
        for lane in 0..n as usize {
            if let Some((t, b)) = intersect_watertight_with(vertices(groups, lane), r, *t_max) {
                *t_max = t;
                best = Some((lane, t, b));
            }
        }
        return best;
    };
    // Lanes that missed the starting t_max miss any smaller one too, so only those that
    // passed it are taken in order, each compared with the current t_max, until an
    // accepted t rounds above the starting t_max (or is NaN); from there every later
    // candidate is compared
    let start = *t_max;
    let mut mask = h.hits;
    while mask != 0 {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let (det, t_scaled) = (h.det.lane(i), h.t_scaled.lane(i));
        let t_max_det = *t_max * det;
        if (det < 0.0 && t_scaled < t_max_det) || (det > 0.0 && t_scaled > t_max_det) {
            continue;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        *t_max = t;
        if t > start || t.is_nan() {
            mask = h.candidates & !((2 << i) - 1);
        }
        let b = Vec3::new(
            h.e0.lane(i) * inv_det,
            h.e1.lane(i) * inv_det,
            h.e2.lane(i) * inv_det,
        );
        best = Some((i, t, b));
    }
    best
}

/// Whether any of the first `n` lanes of `groups` is hit before `t_max`.
#[inline(always)]
fn any<W: Lanes>(groups: &[TriGroup], n: u32, r: &WatertightRay, t_max: f32) -> bool {
    match test_lanes::<W>(groups, r, t_max, W::first(n)) {
        Some(h) => h.hits != 0,
        None => (0..n as usize)
            .any(|lane| intersect_watertight_with(vertices(groups, lane), r, t_max).is_some()),
    }
}

/// What [`test_lanes`] keeps of each lane to finish the test in order.
struct LaneHits<W> {
    /// Bit `i` set when lane `i` passes every part of the test but the comparison with
    /// `t_max`, which [`closest`] makes against the current `t_max`: accepting a hit can
    /// raise it, as `t` may round to an ulp above the `t_max` it passed, and a lane that
    /// missed the starting `t_max` may then pass.
    candidates: u32,
    /// Bit `i` set when lane `i` passes the whole test against the starting `t_max`.
    hits: u32,
    e0: W,
    e1: W,
    e2: W,
    det: W,
    t_scaled: W,
}

impl<W: Lanes> LaneHits<W> {
    /// No lane passes (the other fields are then never read).
    fn none() -> LaneHits<W> {
        let zero = W::splat(0.0);
        LaneHits {
            candidates: 0,
            hits: 0,
            e0: zero,
            e1: zero,
            e2: zero,
            det: zero,
            t_scaled: zero,
        }
    }
}

/// The watertight test on the `valid` lanes of `groups` against `t_max`; `None` when a valid
/// lane has an edge function of exactly zero, where the scalar test recomputes in f64 (the
/// caller then runs it lane by lane).
#[inline(always)]
fn test_lanes<W: Lanes>(
    groups: &[TriGroup],
    r: &WatertightRay,
    t_max: f32,
    valid: W::Mask,
) -> Option<LaneHits<W>> {
    let o = r.o.to_array();
    let (ox, oy, oz) = (W::splat(o[r.kx]), W::splat(o[r.ky]), W::splat(o[r.kz]));
    let (sx, sy, sz) = (W::splat(r.sx), W::splat(r.sy), W::splat(r.sz));
    // Translate vertices based on ray origin, and permute
    let translate = |j: usize| {
        (
            W::load(groups, j, r.kx) - ox,
            W::load(groups, j, r.ky) - oy,
            W::load(groups, j, r.kz) - oz,
        )
    };
    let (mut p0x, mut p0y, mut p0z) = translate(0);
    let (mut p1x, mut p1y, mut p1z) = translate(1);
    let (mut p2x, mut p2y, mut p2z) = translate(2);
    // Apply shear transformation to translated vertex positions
    p0x = p0x + sx * p0z;
    p0y = p0y + sy * p0z;
    p1x = p1x + sx * p1z;
    p1y = p1y + sy * p1z;
    p2x = p2x + sx * p2z;
    p2y = p2y + sy * p2z;
    // Compute edge function coefficients
    let e0 = p1x * p2y - p1y * p2x;
    let e1 = p2x * p0y - p2y * p0x;
    let e2 = p0x * p1y - p0y * p1x;
    let zero = W::splat(0.0);
    if W::any((e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)) & valid) {
        return None;
    }
    // Perform triangle edge and determinant tests
    let mixed_signs = (e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero))
        & (e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero));
    let det = e0 + e1 + e2;
    if !W::any(valid & !mixed_signs) {
        // Every lane's ray passes outside its triangle: the rest could only reject them
        return Some(LaneHits::none());
    }
    // Compute scaled hit distance and test against the ray's t range
    p0z = p0z * sz;
    p1z = p1z * sz;
    p2z = p2z * sz;
    let t_scaled = e0 * p0z + e1 * p1z + e2 * p2z;
    let t_max_det = W::splat(t_max) * det;
    let wrong_side =
        (det.cmplt(zero) & t_scaled.cmpge(zero)) | (det.cmpgt(zero) & t_scaled.cmple(zero));
    let beyond = (det.cmplt(zero) & t_scaled.cmplt(t_max_det))
        | (det.cmpgt(zero) & t_scaled.cmpgt(t_max_det));
    let in_front = valid & !(mixed_signs | det.cmpeq(zero) | wrong_side);
    if !W::any(in_front & !beyond) {
        // No lane hits within the ray's range: the error bound could only reject more, and
        // with nothing accepted t_max stays, so no lane can pass later either
        return Some(LaneHits::none());
    }
    let inv_det = W::splat(1.0) / det;
    let t = t_scaled * inv_det;
    // Ensure that the computed t is conservatively greater than zero
    let max_zt = p0z.abs().max(p1z.abs()).max(p2z.abs());
    let delta_z = W::splat(gamma(3)) * max_zt;
    let max_xt = p0x.abs().max(p1x.abs()).max(p2x.abs());
    let max_yt = p0y.abs().max(p1y.abs()).max(p2y.abs());
    let delta_x = W::splat(gamma(5)) * (max_xt + max_zt);
    let delta_y = W::splat(gamma(5)) * (max_yt + max_zt);
    let delta_e = W::splat(2.0)
        * (W::splat(gamma(2)) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let delta_t = W::splat(3.0)
        * (W::splat(gamma(3)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e)
        * inv_det.abs();
    let candidates = in_front & !t.cmple(delta_t);
    Some(LaneHits {
        candidates: W::bitmask(candidates),
        hits: W::bitmask(candidates & !beyond),
        e0,
        e1,
        e2,
        det,
        t_scaled,
    })
}

/// The lane operations [`test_lanes`] runs: IEEE f32 arithmetic lane by lane, `max` as SSE's
/// (`a > b ? a : b`, so the second operand when either is NaN), and ordered comparisons.
///
/// The scalar test's `f32::max` returns the other operand when one is NaN, yet the answers
/// agree: a NaN among the values a max reads (vertex coordinates or edge functions) makes
/// `det` or `t_scaled`, so `t`, NaN, and `t <= delta_t` is false whatever `delta_t` is.
trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    fn splat(v: f32) -> Self;
    /// The `axis` coordinates of vertex `j` of the triangles of `groups`, four per group.
    fn load(groups: &[TriGroup], j: usize, axis: usize) -> Self;
    fn lane(self, i: usize) -> f32;
    fn abs(self) -> Self;
    fn max(self, other: Self) -> Self;
    fn cmpeq(self, other: Self) -> Self::Mask;
    fn cmplt(self, other: Self) -> Self::Mask;
    fn cmple(self, other: Self) -> Self::Mask;
    fn cmpgt(self, other: Self) -> Self::Mask;
    fn cmpge(self, other: Self) -> Self::Mask;
    /// Lanes `0..n`.
    fn first(n: u32) -> Self::Mask;
    fn any(mask: Self::Mask) -> bool;
    /// Bit `i` set for lane `i` in `mask`.
    fn bitmask(mask: Self::Mask) -> u32;
}

impl Lanes for Vec4 {
    type Mask = BVec4A;
    #[inline(always)]
    fn splat(v: f32) -> Vec4 {
        Vec4::splat(v)
    }
    #[inline(always)]
    fn load(groups: &[TriGroup], j: usize, axis: usize) -> Vec4 {
        groups[0].v[j][axis]
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f32 {
        self[i]
    }
    #[inline(always)]
    fn abs(self) -> Vec4 {
        Vec4::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Vec4) -> Vec4 {
        Vec4::max(self, other)
    }
    #[inline(always)]
    fn cmpeq(self, other: Vec4) -> BVec4A {
        Vec4::cmpeq(self, other)
    }
    #[inline(always)]
    fn cmplt(self, other: Vec4) -> BVec4A {
        Vec4::cmplt(self, other)
    }
    #[inline(always)]
    fn cmple(self, other: Vec4) -> BVec4A {
        Vec4::cmple(self, other)
    }
    #[inline(always)]
    fn cmpgt(self, other: Vec4) -> BVec4A {
        Vec4::cmpgt(self, other)
    }
    #[inline(always)]
    fn cmpge(self, other: Vec4) -> BVec4A {
        Vec4::cmpge(self, other)
    }
    #[inline(always)]
    fn first(n: u32) -> BVec4A {
        BVec4A::new(n > 0, n > 1, n > 2, n > 3)
    }
    #[inline(always)]
    fn any(mask: BVec4A) -> bool {
        mask.any()
    }
    #[inline(always)]
    fn bitmask(mask: BVec4A) -> u32 {
        mask.bitmask()
    }
}

/// Eight lanes: AVX registers where the build has AVX, else two four-lane halves.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
type Lanes8 = avx::Avx8;
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
type Lanes8 = Halves;

/// Eight lanes as two four-lane halves, for CPUs without AVX.
#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "avx", not(test)),
    allow(dead_code)
)]
#[derive(Clone, Copy, Debug)]
struct Halves([Vec4; 2]);

/// [`Halves`]' mask.
#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "avx", not(test)),
    allow(dead_code)
)]
#[derive(Clone, Copy, Debug)]
struct HalvesMask([BVec4A; 2]);

#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "avx", not(test)),
    allow(dead_code)
)]
impl Halves {
    #[inline(always)]
    fn zip(self, other: Halves, f: impl Fn(Vec4, Vec4) -> Vec4) -> Halves {
        Halves([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }
    #[inline(always)]
    fn compare(self, other: Halves, f: impl Fn(Vec4, Vec4) -> BVec4A) -> HalvesMask {
        HalvesMask([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
    }
}

macro_rules! halves_ops {
    ($($t:ident $trait:ident $f:ident;)*) => {$(
        impl $trait for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, other: $t) -> $t {
                $t([self.0[0].$f(other.0[0]), self.0[1].$f(other.0[1])])
            }
        }
    )*};
}
halves_ops! {
    Halves Add add;
    Halves Sub sub;
    Halves Mul mul;
    Halves Div div;
    HalvesMask BitAnd bitand;
    HalvesMask BitOr bitor;
}

impl Not for HalvesMask {
    type Output = HalvesMask;
    #[inline(always)]
    fn not(self) -> HalvesMask {
        HalvesMask([!self.0[0], !self.0[1]])
    }
}

impl Lanes for Halves {
    type Mask = HalvesMask;
    #[inline(always)]
    fn splat(v: f32) -> Halves {
        Halves([Vec4::splat(v); 2])
    }
    #[inline(always)]
    fn load(groups: &[TriGroup], j: usize, axis: usize) -> Halves {
        Halves([groups[0].v[j][axis], groups[1].v[j][axis]])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f32 {
        self.0[i / 4][i % 4]
    }
    #[inline(always)]
    fn abs(self) -> Halves {
        Halves(self.0.map(Vec4::abs))
    }
    #[inline(always)]
    fn max(self, other: Halves) -> Halves {
        self.zip(other, Vec4::max)
    }
    #[inline(always)]
    fn cmpeq(self, other: Halves) -> HalvesMask {
        self.compare(other, Vec4::cmpeq)
    }
    #[inline(always)]
    fn cmplt(self, other: Halves) -> HalvesMask {
        self.compare(other, Vec4::cmplt)
    }
    #[inline(always)]
    fn cmple(self, other: Halves) -> HalvesMask {
        self.compare(other, Vec4::cmple)
    }
    #[inline(always)]
    fn cmpgt(self, other: Halves) -> HalvesMask {
        self.compare(other, Vec4::cmpgt)
    }
    #[inline(always)]
    fn cmpge(self, other: Halves) -> HalvesMask {
        self.compare(other, Vec4::cmpge)
    }
    #[inline(always)]
    fn first(n: u32) -> HalvesMask {
        HalvesMask([Vec4::first(n), Vec4::first(n.saturating_sub(4))])
    }
    #[inline(always)]
    fn any(mask: HalvesMask) -> bool {
        (mask.0[0] | mask.0[1]).any()
    }
    #[inline(always)]
    fn bitmask(mask: HalvesMask) -> u32 {
        mask.0[0].bitmask() | (mask.0[1].bitmask() << 4)
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod avx {
    //! Eight lanes in AVX registers, with the operations the SSE forms of [`Vec4`] use.
    //!
    //! SAFETY (every `unsafe` block here): the build enables AVX (the module's cfg), so the
    //! CPU running this has it.

    use std::arch::x86_64::{
        __m256, _mm256_add_ps, _mm256_and_ps, _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_div_ps,
        _mm256_max_ps, _mm256_movemask_ps, _mm256_mul_ps, _mm256_or_ps, _mm256_set1_epi32,
        _mm256_set1_ps, _mm256_set_m128, _mm256_setr_ps, _mm256_sub_ps, _mm256_xor_ps, _CMP_EQ_OQ,
        _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ,
    };
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

    use super::{Lanes, TriGroup};

    #[derive(Clone, Copy, Debug)]
    pub(super) struct Avx8(__m256);

    /// An [`Avx8`] comparison: all bits set in a lane that holds.
    #[derive(Clone, Copy, Debug)]
    pub(super) struct Avx8Mask(__m256);

    macro_rules! avx_ops {
        ($($t:ident $trait:ident $f:ident $intrinsic:ident;)*) => {$(
            impl $trait for $t {
                type Output = $t;
                #[inline(always)]
                fn $f(self, other: $t) -> $t {
                    $t(unsafe { $intrinsic(self.0, other.0) })
                }
            }
        )*};
    }
    avx_ops! {
        Avx8 Add add _mm256_add_ps;
        Avx8 Sub sub _mm256_sub_ps;
        Avx8 Mul mul _mm256_mul_ps;
        Avx8 Div div _mm256_div_ps;
        Avx8Mask BitAnd bitand _mm256_and_ps;
        Avx8Mask BitOr bitor _mm256_or_ps;
    }

    /// All bits of every lane set.
    #[inline(always)]
    fn ones() -> __m256 {
        unsafe { _mm256_castsi256_ps(_mm256_set1_epi32(-1)) }
    }

    impl Not for Avx8Mask {
        type Output = Avx8Mask;
        #[inline(always)]
        fn not(self) -> Avx8Mask {
            Avx8Mask(unsafe { _mm256_xor_ps(self.0, ones()) })
        }
    }

    impl Avx8 {
        #[inline(always)]
        fn compare<const OP: i32>(self, other: Avx8) -> Avx8Mask {
            Avx8Mask(unsafe { _mm256_cmp_ps::<OP>(self.0, other.0) })
        }
    }

    impl Lanes for Avx8 {
        type Mask = Avx8Mask;
        #[inline(always)]
        fn splat(v: f32) -> Avx8 {
            Avx8(unsafe { _mm256_set1_ps(v) })
        }
        #[inline(always)]
        fn load(groups: &[TriGroup], j: usize, axis: usize) -> Avx8 {
            let half = |g: &TriGroup| g.v[j][axis].into();
            Avx8(unsafe { _mm256_set_m128(half(&groups[1]), half(&groups[0])) })
        }
        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            // SAFETY: an `__m256` is eight `f32`s
            let lanes = unsafe { std::mem::transmute::<__m256, [f32; 8]>(self.0) };
            lanes[i]
        }
        #[inline(always)]
        fn abs(self) -> Avx8 {
            // Clears the sign bits, as glam's SSE `abs` does
            Avx8(unsafe { _mm256_and_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX))) })
        }
        #[inline(always)]
        fn max(self, other: Avx8) -> Avx8 {
            Avx8(unsafe { _mm256_max_ps(self.0, other.0) })
        }
        #[inline(always)]
        fn cmpeq(self, other: Avx8) -> Avx8Mask {
            self.compare::<_CMP_EQ_OQ>(other)
        }
        #[inline(always)]
        fn cmplt(self, other: Avx8) -> Avx8Mask {
            self.compare::<_CMP_LT_OQ>(other)
        }
        #[inline(always)]
        fn cmple(self, other: Avx8) -> Avx8Mask {
            self.compare::<_CMP_LE_OQ>(other)
        }
        #[inline(always)]
        fn cmpgt(self, other: Avx8) -> Avx8Mask {
            self.compare::<_CMP_GT_OQ>(other)
        }
        #[inline(always)]
        fn cmpge(self, other: Avx8) -> Avx8Mask {
            self.compare::<_CMP_GE_OQ>(other)
        }
        #[inline(always)]
        fn first(n: u32) -> Avx8Mask {
            let lanes = unsafe { _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0) };
            Avx8(lanes).compare::<_CMP_LT_OQ>(Avx8::splat(n.min(8) as f32))
        }
        #[inline(always)]
        fn any(mask: Avx8Mask) -> bool {
            Avx8::bitmask(mask) != 0
        }
        #[inline(always)]
        fn bitmask(mask: Avx8Mask) -> u32 {
            unsafe { _mm256_movemask_ps(mask.0) as u32 }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::rng::Rng;

    type Found = Option<(usize, u32, [u32; 3])>;

    /// A value's bits, every NaN as one (their sign and payload carry no meaning).
    fn exact(v: f32) -> u32 {
        if v.is_nan() {
            f32::NAN.to_bits()
        } else {
            v.to_bits()
        }
    }

    /// `(lane, t, barycentrics)` as bits, to compare results exactly.
    fn bits(hit: Option<(usize, f32, Vec3)>) -> Found {
        hit.map(|(i, t, b)| (i, exact(t), b.to_array().map(exact)))
    }

    /// The scalar test over the first `n` triangles in order, shortening `t_max`.
    fn scalar(
        tris: &[[Vec3; 3]],
        n: usize,
        r: &WatertightRay,
        t_max: f32,
    ) -> Option<(usize, f32, Vec3)> {
        let mut t_max = t_max;
        let mut best = None;
        for (i, &p) in tris[..n].iter().enumerate() {
            if let Some((t, b)) = intersect_watertight_with(p, r, t_max) {
                t_max = t;
                best = Some((i, t, b));
            }
        }
        best
    }

    fn groups_of(tris: &[[Vec3; 3]]) -> Vec<TriGroup> {
        tris.chunks(4)
            .enumerate()
            .map(|(g, c)| TriGroup::new(c, &[0, 1, 2, 3].map(|i| 4 * g as u32 + i)))
            .collect()
    }

    /// Every way of testing the first `n` (at most 8) and the first `count` triangles gives
    /// the scalar answer; returns it for the first `n`.
    fn check(
        tris: &[[Vec3; 3]; 16],
        n: usize,
        count: usize,
        r: &WatertightRay,
        t_max: f32,
    ) -> Found {
        let groups = groups_of(tris);
        let want = scalar(tris, n, r, t_max);
        let m = n as u32;
        let (mut t8, mut t_halves) = (t_max, t_max);
        assert_eq!(
            bits(closest::<Lanes8>(&groups[..2], m, r, &mut t8)),
            bits(want)
        );
        assert_eq!(
            bits(closest::<Halves>(&groups[..2], m, r, &mut t_halves)),
            bits(want)
        );
        assert_eq!(exact(t8), exact(t_halves));
        assert_eq!(any::<Lanes8>(&groups[..2], m, r, t_max), want.is_some());
        assert_eq!(any::<Halves>(&groups[..2], m, r, t_max), want.is_some());
        if n <= 4 {
            let mut t4 = t_max;
            assert_eq!(
                bits(closest::<Vec4>(&groups[..1], m, r, &mut t4)),
                bits(want)
            );
            assert_eq!(any::<Vec4>(&groups[..1], m, r, t_max), want.is_some());
        }
        // Whole leaves: batches of eight, then four
        let leaf = scalar(tris, count, r, t_max).map(|(i, t, b)| (i / 4, i % 4, t, b));
        let as_bits = |h: Option<(usize, usize, f32, Vec3)>| {
            h.map(|(g, i, t, b)| (g, i, exact(t), b.to_array().map(exact)))
        };
        let used = &groups[..count.div_ceil(4)];
        let mut t = t_max;
        assert_eq!(
            as_bits(leaf_closest(used, count as u32, r, &mut t)),
            as_bits(leaf)
        );
        assert_eq!(leaf_any(used, count as u32, r, t_max), leaf.is_some());
        bits(want)
    }

    /// Every lane width gives the scalar watertight test's closest hit and any-hit answer,
    /// bit for bit: eight lanes in AVX (where the build has it) and in halves, four lanes,
    /// and whole leaves of up to 16 triangles. Among the triangles: vertices and rays on a
    /// grid of whole coordinates (edges hit exactly, where the scalar test recomputes in
    /// f64), degenerate ones, near copies a few ulps apart (equal and almost equal t), rays
    /// starting on a triangle, `t_max` at a hit's own `t`, and infinite and NaN coordinates.
    #[test]
    fn lane_widths_agree_with_the_scalar_test() {
        let mut rng = Rng::with_sequence(11);
        let mut f = |lo: f32, hi: f32| lo + (hi - lo) * rng.uniform_f32();
        let (mut hits, mut fallbacks, mut at_bound) = (0, 0, 0);
        for _ in 0..8000 {
            let mut tris = [[Vec3::ZERO; 3]; 16];
            let whole = f(0.0, 1.0) < 0.3;
            for (i, tri) in tris.iter_mut().enumerate() {
                for p in tri.iter_mut() {
                    *p = Vec3::new(f(-2.0, 2.0), f(-2.0, 2.0), f(-2.0, 2.0));
                    if whole && i % 2 == 0 {
                        *p = p.round();
                    }
                }
                if f(0.0, 1.0) < 0.1 {
                    tri[2] = tri[0].lerp(tri[1], 0.5);
                }
            }
            // Near copies of triangle 0, their vertices rotated and nudged by a few ulps
            for i in 1..16 {
                if f(0.0, 1.0) < 0.25 {
                    let rot = (f(0.0, 3.0) as usize).min(2);
                    tris[i] = [0, 1, 2].map(|j| {
                        let v = tris[0][(j + rot) % 3];
                        let ulps = (f(-4.0, 4.0) as i32) as u32;
                        Vec3::new(v.x, v.y, f32::from_bits(v.z.to_bits().wrapping_add(ulps)))
                    });
                }
            }
            if f(0.0, 1.0) < 0.02 {
                let bad =
                    [f32::INFINITY, f32::NEG_INFINITY, f32::NAN][(f(0.0, 3.0) as usize).min(2)];
                tris[(f(0.0, 16.0) as usize).min(15)][0].y = bad;
            }
            let aim = tris[(f(0.0, 16.0) as usize).min(15)];
            let mut o = Vec3::new(f(-3.0, 3.0), f(-3.0, 3.0), f(-3.0, 3.0));
            // Towards a point near one of the triangles
            let mut d = (aim[0] + aim[1] + aim[2]) / 3.0 - o
                + Vec3::new(f(-0.3, 0.3), f(-0.3, 0.3), f(-0.3, 0.3));
            let kind = f(0.0, 1.0);
            if kind < 0.3 {
                o = o.round();
                d = Vec3::ZERO;
                d[(f(0.0, 3.0) as usize).min(2)] = if f(0.0, 1.0) < 0.5 { 1.0 } else { -1.0 };
            } else if kind < 0.45 {
                // From a point on the triangle, where only the bound on t's error rejects
                let (u, v) = (f(0.0, 0.5), f(0.0, 0.5));
                o = aim[0] + u * (aim[1] - aim[0]) + v * (aim[2] - aim[0]);
            }
            let r = WatertightRay::new(&Ray::new(o, d));
            let mut t_max = if f(0.0, 1.0) < 0.3 {
                f32::INFINITY
            } else {
                f(0.0, 6.0)
            };
            let n = (f(1.0, 9.0) as usize).clamp(1, 8);
            let count = (f(1.0, 17.0) as usize).clamp(1, 16);
            if f(0.0, 1.0) < 0.3 {
                // t_max at the t of the first hit, as after that triangle's test
                if let Some((_, t, _)) = scalar(&tris, 16, &r, t_max) {
                    t_max = t;
                    at_bound += 1;
                }
            }
            if test_lanes::<Lanes8>(&groups_of(&tris)[..2], &r, t_max, Lanes8::first(8)).is_none() {
                fallbacks += 1;
            }
            hits += usize::from(check(&tris, n, count, &r, t_max).is_some());
        }
        assert!(hits > 1500, "only {hits} hits");
        assert!(fallbacks > 200, "only {fallbacks} edge fallbacks");
        assert!(at_bound > 500, "only {at_bound} rays with t_max at a hit");
    }

    /// A hit's `t` can round to an ulp above the `t_max` it passed, and the scalar test then
    /// takes a later triangle against that larger `t_max`. Eight lanes must too, though the
    /// later triangle misses the starting `t_max` (the case is from a review of the batches).
    #[test]
    fn a_hit_that_raises_t_max_lets_a_later_lane_pass() {
        let v = |b: [u32; 3]| Vec3::from_array(b.map(f32::from_bits));
        let a = [
            v([0x3f9e_b363, 0x3e3c_669a, 0x40b7_8949]),
            v([0xbeaf_e265, 0x3e82_22ba, 0x40b7_894e]),
            v([0xbe41_8e44, 0xbeab_d267, 0x40b7_894b]),
        ];
        let c = [
            v([0x3f21_b3b7, 0x3ef3_3825, 0x40b7_894d]),
            v([0xbe49_33e0, 0x3fbc_af73, 0x40b7_8949]),
            v([0xbf56_88c3, 0xbf55_b7e2, 0x40b7_894f]),
        ];
        let far = [Vec3::new(10.0, 10.0, 10.0); 3];
        let mut tris = [far; 16];
        tris[0] = a;
        tris[4] = c;
        let r = WatertightRay::new(&Ray::new(Vec3::ZERO, Vec3::Z));
        let t_max = f32::from_bits(0x40b7_894c);
        let (t_a, _) = intersect_watertight_with(a, &r, t_max).expect("a is hit");
        assert!(t_a > t_max);
        assert!(intersect_watertight_with(c, &r, t_max).is_none());
        assert!(intersect_watertight_with(c, &r, t_a).is_some());
        assert_eq!(check(&tris, 8, 8, &r, t_max).map(|h| h.0), Some(4));
    }
}
