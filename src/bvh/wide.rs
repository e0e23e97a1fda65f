//! The traversal's form of the tree: each node holds the boxes of up to eight children (the
//! nodes three levels below a node of the binary tree the build makes), tested against a ray
//! in SIMD lanes with pbrt-v3's box test, lane by lane the same arithmetic as the scalar test.
//!
//! The children are then visited in exactly the order pbrt-v3's traversal of the binary tree
//! reaches them (near child first by the sign of the ray's direction on each split axis), and
//! a child that waited on the stack is checked again against the then current `t_max`, so the
//! same leaves are visited in the same order as pbrt-v3 visits them. The binary levels in
//! between are not tested: a box contains its children's, and the rounded distances are
//! monotone in the box planes, so a child the ray enters is never inside a box it misses.

use glam::Vec3;

use super::{LeafKind, LinearNode};
use crate::geometry::{gamma, Ray};

/// Children per node.
pub(super) const WIDTH: usize = 8;

/// One value per child slot.
type Lanes = [f32; WIDTH];

/// A child of a [`WideNode`]: an interior node (`n_prims == 0`, `offset` its index in the
/// node array) or a leaf (`offset`, `n_prims` and `kind` as in the binary tree's leaf).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Child {
    pub(super) offset: u32,
    pub(super) n_prims: u8,
    pub(super) kind: LeafKind,
}

/// Up to eight children, in the binary tree's depth-first order. The bits of a slot, high to
/// low, are the branches taken at the three binary levels below the node (0 for the first
/// child); a leaf above the third level takes the lowest slot of its branch.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(super) struct WideNode {
    /// `lo[axis]` and `hi[axis]` hold lane `i` for slot `i`.
    lo: [Lanes; 3],
    hi: [Lanes; 3],
    offset: [u32; WIDTH],
    n_prims: [u8; WIDTH],
    /// For each octant of ray directions (bit `a` of the octant set when the direction is
    /// negative on axis `a`), seven bits: whether such a ray visits the second child of each
    /// binary node between this node and its children first. The binary nodes are numbered
    /// as in a heap: 0 the top one, `2k + 1` and `2k + 2` the children of `k`.
    second_first: u64,
    /// The kind of each slot's leaf ([`LeafKind::Refs`] for interior nodes).
    kind: [LeafKind; WIDTH],
    /// Bit `i` set when slot `i` holds a child.
    used: u8,
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 256);

/// For each 7-bit `second_first` pattern, the slots in visiting order, three bits each.
static VISIT_ORDER: [u32; 128] = {
    let mut table = [0; 128];
    let mut flips = 0;
    while flips < 128 {
        table[flips] = visit_order(flips as u32);
        flips += 1;
    }
    table
};

/// The slots in the order a traversal of three binary levels reaches them, where bit `k` of
/// `flips` says that binary node `k` (heap numbering) is left by its second child first.
const fn visit_order(flips: u32) -> u32 {
    let mut order = 0;
    let mut k = 0;
    while k < WIDTH as u32 {
        let b1 = (k >> 2) ^ (flips & 1);
        let b2 = ((k >> 1) & 1) ^ ((flips >> (1 + b1)) & 1);
        let b3 = (k & 1) ^ ((flips >> (3 + 2 * b1 + b2)) & 1);
        order |= ((b1 << 2) | (b2 << 1) | b3) << (3 * k);
        k += 1;
    }
    order
}

impl WideNode {
    #[inline(always)]
    pub(super) fn child(&self, slot: usize) -> Child {
        Child {
            offset: self.offset[slot],
            n_prims: self.n_prims[slot],
            kind: self.kind[slot],
        }
    }

    /// The slots in the order pbrt-v3's traversal reaches them for a ray in direction octant
    /// `octant`, three bits each, the first lowest.
    #[inline(always)]
    pub(super) fn order(&self, octant: u32) -> u32 {
        VISIT_ORDER[((self.second_first >> (7 * octant)) & 127) as usize]
    }

    /// Bit `i` set when slot `i`'s box is hit with `t` in `[0, t_max)`, and each lane's
    /// entry distance (see [`RayBoxes`]).
    #[inline(always)]
    pub(super) fn hit(&self, r: &RayBoxes, t_max: f32) -> (u32, Lanes) {
        let pick = |axis: usize| {
            if r.neg[axis] {
                (&self.hi[axis], &self.lo[axis])
            } else {
                (&self.lo[axis], &self.hi[axis])
            }
        };
        let (x, y, z) = (pick(0), pick(1), pick(2));
        let (entry, hit) = r.test([x.0, y.0, z.0], [x.1, y.1, z.1], t_max);
        (hit & u32::from(self.used), entry)
    }
}

/// Per-ray constants of the box test: pbrt-v3's `invDir` and `dirIsNeg`.
pub(super) struct RayBoxes {
    o: Vec3,
    pub(super) inv_dir: Vec3,
    pub(super) neg: [bool; 3],
    /// `neg` as bits, axis `a` in bit `a`.
    pub(super) octant: u32,
}

impl RayBoxes {
    #[inline(always)]
    pub(super) fn new(ray: &Ray) -> RayBoxes {
        let inv_dir = Vec3::ONE / ray.d;
        let neg = [inv_dir.x < 0.0, inv_dir.y < 0.0, inv_dir.z < 0.0];
        RayBoxes {
            o: ray.o,
            inv_dir,
            neg,
            octant: u32::from(neg[0]) | u32::from(neg[1]) << 1 | u32::from(neg[2]) << 2,
        }
    }

    /// pbrt-v3's `Bounds3::IntersectP(ray, invDir, dirIsNeg)` in eight lanes, with the far
    /// distances widened by `1 + 2 gamma(3)` so rounding never culls a box the ray touches:
    /// each lane's entry distance, and a bit per lane set when its box is hit before
    /// `t_max`. The selects keep the scalar test's comparisons, NaNs included; a lane that
    /// the scalar test would leave early is only masked.
    #[inline(always)]
    fn test(&self, near: [&Lanes; 3], far: [&Lanes; 3], t_max: f32) -> (Lanes, u32) {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
        return self.test_avx(near, far, t_max);
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
        return self.test_lanes(near, far, t_max);
    }

    /// [`RayBoxes::test`] in AVX registers, the same operations and results: the masks
    /// stay in registers, where the lane-by-lane form builds its bits one at a time.
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    #[inline(always)]
    fn test_avx(&self, near: [&Lanes; 3], far: [&Lanes; 3], t_max: f32) -> (Lanes, u32) {
        use std::arch::x86_64::{
            __m256, _mm256_and_ps, _mm256_andnot_ps, _mm256_cmp_ps, _mm256_loadu_ps, _mm256_max_ps,
            _mm256_min_ps, _mm256_movemask_ps, _mm256_mul_ps, _mm256_or_ps, _mm256_set1_ps,
            _mm256_setzero_ps, _mm256_storeu_ps, _mm256_sub_ps, _CMP_GT_OQ, _CMP_LT_OQ,
        };
        // SAFETY: the build enables AVX (the cfg above), so the CPU running this has it; the
        // loads and the store stay within their arrays
        unsafe {
            // Each load reads the eight floats of a `Lanes`
            let load = |a: &Lanes| -> __m256 { _mm256_loadu_ps(a.as_ptr()) };
            let widen = _mm256_set1_ps(1.0 + 2.0 * gamma(3));
            let o = self.o.to_array().map(|v| _mm256_set1_ps(v));
            let inv = self.inv_dir.to_array().map(|v| _mm256_set1_ps(v));
            let slab =
                |axis: usize, b: &Lanes| _mm256_mul_ps(_mm256_sub_ps(load(b), o[axis]), inv[axis]);
            let gt = |a, b| _mm256_cmp_ps::<_CMP_GT_OQ>(a, b);
            let mut t0 = slab(0, near[0]);
            let mut t1 = slab(0, far[0]);
            let ty0 = slab(1, near[1]);
            let ty1 = _mm256_mul_ps(slab(1, far[1]), widen);
            t1 = _mm256_mul_ps(t1, widen);
            let mut miss = _mm256_or_ps(gt(t0, ty1), gt(ty0, t1));
            // max(a, b) is `a > b ? a : b` and min(a, b) `a < b ? a : b`, NaNs included
            t0 = _mm256_max_ps(ty0, t0);
            t1 = _mm256_min_ps(ty1, t1);
            let tz0 = slab(2, near[2]);
            let tz1 = _mm256_mul_ps(slab(2, far[2]), widen);
            miss = _mm256_or_ps(miss, _mm256_or_ps(gt(t0, tz1), gt(tz0, t1)));
            t0 = _mm256_max_ps(tz0, t0);
            t1 = _mm256_min_ps(tz1, t1);
            let in_range = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_LT_OQ>(t0, _mm256_set1_ps(t_max)),
                gt(t1, _mm256_setzero_ps()),
            );
            let hit = _mm256_andnot_ps(miss, in_range);
            let mut entry = [0.0; WIDTH];
            // Writes the eight floats of `entry`
            _mm256_storeu_ps(entry.as_mut_ptr(), t0);
            (entry, _mm256_movemask_ps(hit) as u32)
        }
    }

    /// [`RayBoxes::test`] lane by lane, for CPUs without AVX.
    #[cfg_attr(
        all(target_arch = "x86_64", target_feature = "avx", not(test)),
        allow(dead_code)
    )]
    #[inline(always)]
    fn test_lanes(&self, near: [&Lanes; 3], far: [&Lanes; 3], t_max: f32) -> (Lanes, u32) {
        let widen = 1.0 + 2.0 * gamma(3);
        let (o, inv) = (self.o, self.inv_dir);
        let mut entry = [0.0; WIDTH];
        let mut hit = [false; WIDTH];
        for i in 0..WIDTH {
            let mut t0 = (near[0][i] - o.x) * inv.x;
            let mut t1 = (far[0][i] - o.x) * inv.x;
            let ty0 = (near[1][i] - o.y) * inv.y;
            let ty1 = (far[1][i] - o.y) * inv.y * widen;
            t1 *= widen;
            let mut miss = (t0 > ty1) | (ty0 > t1);
            t0 = if ty0 > t0 { ty0 } else { t0 };
            t1 = if ty1 < t1 { ty1 } else { t1 };
            let tz0 = (near[2][i] - o.z) * inv.z;
            let tz1 = (far[2][i] - o.z) * inv.z * widen;
            miss |= (t0 > tz1) | (tz0 > t1);
            t0 = if tz0 > t0 { tz0 } else { t0 };
            t1 = if tz1 < t1 { tz1 } else { t1 };
            entry[i] = t0;
            hit[i] = !miss & (t0 < t_max) & (t1 > 0.0);
        }
        let mut bits = 0;
        for (i, &h) in hit.iter().enumerate() {
            bits |= u32::from(h) << i;
        }
        (entry, bits)
    }
}

/// The wide form of the binary subtree whose root is `nodes[i]`: a leaf as it is, an
/// interior node as a [`WideNode`] appended to `wide` (depth-first, each followed by its
/// children's subtrees in slot order).
pub(super) fn wide_nodes(nodes: &[LinearNode], i: usize, wide: &mut Vec<WideNode>) -> Child {
    let node = &nodes[i];
    if node.n_prims > 0 {
        return Child {
            offset: node.offset,
            n_prims: u8::try_from(node.n_prims).expect("leaves hold at most 255 primitives"),
            kind: node.kind,
        };
    }
    let me = wide.len();
    wide.push(WideNode::default());
    let mut slots = [None; WIDTH];
    let mut axes = [None; 7];
    gather(nodes, i, 0, 0, 0, &mut slots, &mut axes);
    let mut w = WideNode {
        lo: [[f32::INFINITY; WIDTH]; 3],
        hi: [[f32::NEG_INFINITY; WIDTH]; 3],
        ..WideNode::default()
    };
    for octant in 0..8u32 {
        for (k, axis) in axes.iter().enumerate() {
            if let Some(a) = axis {
                let bit = u64::from((octant >> a) & 1);
                w.second_first |= bit << (7 * octant as usize + k);
            }
        }
    }
    for (slot, &s) in slots.iter().enumerate() {
        let Some(s) = s else { continue };
        let c = wide_nodes(nodes, s, wide);
        w.offset[slot] = c.offset;
        w.n_prims[slot] = c.n_prims;
        w.kind[slot] = c.kind;
        w.used |= 1 << slot;
        for axis in 0..3 {
            w.lo[axis][slot] = nodes[s].min[axis];
            w.hi[axis][slot] = nodes[s].max[axis];
        }
    }
    wide[me] = w;
    Child {
        offset: me as u32,
        n_prims: 0,
        kind: LeafKind::Refs,
    }
}

/// Puts the binary subtree `nodes[n]`, `level` levels below a wide node's binary node, into
/// the wide node's slots from `slot` on: itself if it is a leaf or three levels down, else
/// its children's subtrees, noting its split axis as binary node `k` (heap numbering).
fn gather(
    nodes: &[LinearNode],
    n: usize,
    level: usize,
    slot: usize,
    k: usize,
    slots: &mut [Option<usize>; WIDTH],
    axes: &mut [Option<u8>; 7],
) {
    if level == 3 || nodes[n].n_prims > 0 {
        slots[slot] = Some(n);
        return;
    }
    axes[k] = Some(nodes[n].axis);
    let half = WIDTH >> (level + 1);
    gather(nodes, n + 1, level + 1, slot, 2 * k + 1, slots, axes);
    let second = nodes[n].offset as usize;
    gather(
        nodes,
        second,
        level + 1,
        slot + half,
        2 * k + 2,
        slots,
        axes,
    );
}

#[cfg(test)]
impl WideNode {
    /// The children in slot order, with their boxes.
    pub(super) fn children(&self) -> Vec<(Child, crate::geometry::Bounds3)> {
        (0..WIDTH)
            .filter(|slot| self.used & (1 << slot) != 0)
            .map(|slot| {
                let b = crate::geometry::Bounds3 {
                    min: Vec3::new(self.lo[0][slot], self.lo[1][slot], self.lo[2][slot]),
                    max: Vec3::new(self.hi[0][slot], self.hi[1][slot], self.hi[2][slot]),
                };
                (self.child(slot), b)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The AVX box test, where the build has it, gives the lane-by-lane test's bits and
    /// entry distances, bit for bit: on random boxes, empty and infinite ones, and rays
    /// along the axes starting on box planes, where slabs are NaN.
    #[test]
    fn box_test_forms_agree() {
        let mut rng = Rng::with_sequence(7);
        let mut f = |lo: f32, hi: f32| lo + (hi - lo) * rng.uniform_f32();
        let mut compared = 0;
        for k in 0..4000 {
            let mut lo = [[0.0; WIDTH]; 3];
            let mut hi = [[0.0; WIDTH]; 3];
            for axis in 0..3 {
                for i in 0..WIDTH {
                    let (a, b) = (f(-4.0, 4.0), f(-4.0, 4.0));
                    (lo[axis][i], hi[axis][i]) = match (k + i) % 9 {
                        0 => (f32::INFINITY, f32::NEG_INFINITY),
                        1 => (f32::NEG_INFINITY, f32::INFINITY),
                        2 => (a.round(), a.round()),
                        _ => (a.min(b), a.max(b)),
                    };
                }
            }
            let mut o = Vec3::new(f(-5.0, 5.0), f(-5.0, 5.0), f(-5.0, 5.0));
            let mut d = Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0));
            if k % 3 == 0 {
                // Along an axis, from a point on the planes of whole coordinates
                o = o.round();
                d = Vec3::ZERO;
                d[k % 9 / 3] = if k % 2 == 0 { 1.0 } else { -1.0 };
            }
            let ray = Ray::new(o, d);
            let r = RayBoxes::new(&ray);
            let pick = |axis: usize| {
                if r.neg[axis] {
                    (&hi[axis], &lo[axis])
                } else {
                    (&lo[axis], &hi[axis])
                }
            };
            let (x, y, z) = (pick(0), pick(1), pick(2));
            let t_max = if k % 4 == 0 {
                f32::INFINITY
            } else {
                f(0.0, 8.0)
            };
            let (entry, bits) = r.test([x.0, y.0, z.0], [x.1, y.1, z.1], t_max);
            let (entry_l, bits_l) = r.test_lanes([x.0, y.0, z.0], [x.1, y.1, z.1], t_max);
            assert_eq!(bits, bits_l, "ray {o} {d}");
            assert_eq!(entry.map(f32::to_bits), entry_l.map(f32::to_bits));
            compared += bits.count_ones();
        }
        assert!(compared > 2000, "only {compared} boxes hit");
    }

    /// The visiting order of a node whose binary nodes all split on x: for a ray going
    /// towards +x the slots in order, towards -x reversed.
    #[test]
    fn visit_order_follows_the_near_child() {
        let slots = |order: u32| {
            (0..WIDTH)
                .map(|i| (order >> (3 * i)) & 7)
                .collect::<Vec<_>>()
        };
        assert_eq!(slots(visit_order(0)), [0, 1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(slots(visit_order(127)), [7, 6, 5, 4, 3, 2, 1, 0]);
        // Only the top node flipped: the second half first, each half in order
        assert_eq!(slots(visit_order(1)), [4, 5, 6, 7, 0, 1, 2, 3]);
        // Only the last node of the third level (heap number 6) flipped
        assert_eq!(slots(visit_order(1 << 6)), [0, 1, 2, 3, 4, 5, 7, 6]);
    }
}
