//! The traversal's form of the tree: each node holds the boxes of up to four children (the
//! grandchildren of a node of the binary tree the build makes), tested against a ray in SIMD
//! lanes with pbrt-v3's box test, lane by lane the same arithmetic as the scalar test.
//!
//! The children are then visited in exactly the order pbrt-v3's traversal of the binary tree
//! reaches them (near child first by the sign of the ray's direction on each split axis), and
//! a child that waited on the stack is checked again against the then current `t_max`, so the
//! same leaves are visited in the same order as pbrt-v3 visits them. The binary level in
//! between is not tested: its box contains its children's, and the rounded distances are
//! monotone in the box planes, so a child the ray enters is never inside a box it misses.

use glam::{BVec4A, Vec3, Vec4};

use super::LinearNode;
use crate::geometry::{gamma, Ray};

/// A child of a [`WideNode`]: an interior node (`n_prims == 0`, `offset` its index in the
/// node array) or a leaf (`offset` and `n_prims` as in the binary tree's leaf).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Child {
    pub(super) offset: u32,
    pub(super) n_prims: u8,
    pub(super) all_triangles: bool,
}

/// Up to four children, in the binary tree's depth-first order: slots 0 and 1 come from the
/// first child of the binary node, 2 and 3 from its second (a child that is a leaf takes its
/// first slot alone).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(super) struct WideNode {
    /// `lo[axis]` and `hi[axis]` hold lane `i` for slot `i`.
    lo: [Vec4; 3],
    hi: [Vec4; 3],
    pub(super) offset: [u32; 4],
    pub(super) n_prims: [u8; 4],
    pub(super) all_triangles: [bool; 4],
    /// Bit `i` set when slot `i` holds a child.
    used: u8,
    /// The split axes of the binary node and of its first and second child.
    axes: [u8; 3],
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 128);

impl WideNode {
    #[inline(always)]
    pub(super) fn child(&self, slot: usize) -> Child {
        Child {
            offset: self.offset[slot],
            n_prims: self.n_prims[slot],
            all_triangles: self.all_triangles[slot],
        }
    }

    /// The slots in the order pbrt-v3's traversal reaches them for a ray whose direction is
    /// negative on the axes `neg`.
    #[inline(always)]
    pub(super) fn order(&self, neg: [bool; 3]) -> [usize; 4] {
        let [top, first, second] = self.axes.map(|a| neg[usize::from(a)]);
        let (a0, a1) = if first { (1, 0) } else { (0, 1) };
        let (b0, b1) = if second { (3, 2) } else { (2, 3) };
        if top {
            [b0, b1, a0, a1]
        } else {
            [a0, a1, b0, b1]
        }
    }

    /// Bit `i` set when slot `i`'s box is hit with `t` in `[0, t_max)`, and each lane's
    /// entry distance (see [`RayBoxes`]).
    #[inline(always)]
    pub(super) fn hit(&self, r: &RayBoxes, t_max: f32) -> (u32, Vec4) {
        let pick = |axis: usize| {
            if r.neg[axis] {
                (self.hi[axis], self.lo[axis])
            } else {
                (self.lo[axis], self.hi[axis])
            }
        };
        let (x, y, z) = (pick(0), pick(1), pick(2));
        let (entry, hit) = r.test([x.0, y.0, z.0], [x.1, y.1, z.1], t_max);
        (hit.bitmask() & u32::from(self.used), entry)
    }
}

/// Per-axis values of four lanes.
type PerAxis = [Vec4; 3];

/// Per-ray constants of the box test: pbrt-v3's `invDir` and `dirIsNeg`.
pub(super) struct RayBoxes {
    o: [Vec4; 3],
    inv_dir: [Vec4; 3],
    pub(super) neg: [bool; 3],
    /// `inv_dir` as one vector, for the scalar test of the root's box.
    pub(super) inv_dir3: Vec3,
}

impl RayBoxes {
    #[inline(always)]
    pub(super) fn new(ray: &Ray) -> RayBoxes {
        let inv_dir = Vec3::ONE / ray.d;
        let neg = [inv_dir.x < 0.0, inv_dir.y < 0.0, inv_dir.z < 0.0];
        RayBoxes {
            o: [ray.o.x, ray.o.y, ray.o.z].map(Vec4::splat),
            inv_dir: [inv_dir.x, inv_dir.y, inv_dir.z].map(Vec4::splat),
            neg,
            inv_dir3: inv_dir,
        }
    }

    /// pbrt-v3's `Bounds3::IntersectP(ray, invDir, dirIsNeg)` in four lanes, with the far
    /// distances widened by `1 + 2 gamma(3)` so rounding never culls a box the ray touches:
    /// each lane's entry distance, and whether the lane's box is hit before `t_max`. The
    /// selects keep the scalar test's comparisons, NaNs included; a lane that the scalar
    /// test would leave early is only masked.
    #[inline(always)]
    fn test(&self, near: PerAxis, far: PerAxis, t_max: f32) -> (Vec4, BVec4A) {
        let widen = Vec4::splat(1.0 + 2.0 * gamma(3));
        let (o, inv) = (&self.o, &self.inv_dir);
        let mut t0 = (near[0] - o[0]) * inv[0];
        let mut t1 = (far[0] - o[0]) * inv[0];
        let ty0 = (near[1] - o[1]) * inv[1];
        let ty1 = (far[1] - o[1]) * inv[1] * widen;
        t1 *= widen;
        let mut miss = t0.cmpgt(ty1) | ty0.cmpgt(t1);
        t0 = Vec4::select(ty0.cmpgt(t0), ty0, t0);
        t1 = Vec4::select(ty1.cmplt(t1), ty1, t1);
        let tz0 = (near[2] - o[2]) * inv[2];
        let tz1 = (far[2] - o[2]) * inv[2] * widen;
        miss |= t0.cmpgt(tz1) | tz0.cmpgt(t1);
        t0 = Vec4::select(tz0.cmpgt(t0), tz0, t0);
        t1 = Vec4::select(tz1.cmplt(t1), tz1, t1);
        let hit = !miss & t0.cmplt(Vec4::splat(t_max)) & t1.cmpgt(Vec4::ZERO);
        (t0, hit)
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
            all_triangles: node.all_triangles,
        };
    }
    let me = wide.len();
    wide.push(WideNode::default());
    let halves = [i + 1, node.offset as usize];
    let mut slots = [None; 4];
    for (k, &h) in halves.iter().enumerate() {
        let half = &nodes[h];
        if half.n_prims > 0 {
            slots[2 * k] = Some(h);
        } else {
            slots[2 * k] = Some(h + 1);
            slots[2 * k + 1] = Some(half.offset as usize);
        }
    }
    let mut w = WideNode {
        lo: [Vec4::splat(f32::INFINITY); 3],
        hi: [Vec4::splat(f32::NEG_INFINITY); 3],
        axes: [node.axis, nodes[halves[0]].axis, nodes[halves[1]].axis],
        ..WideNode::default()
    };
    for (slot, &s) in slots.iter().enumerate() {
        let Some(s) = s else { continue };
        let c = wide_nodes(nodes, s, wide);
        w.offset[slot] = c.offset;
        w.n_prims[slot] = c.n_prims;
        w.all_triangles[slot] = c.all_triangles;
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
        all_triangles: false,
    }
}

#[cfg(test)]
impl WideNode {
    /// The children in slot order, with their boxes.
    pub(super) fn children(&self) -> Vec<(Child, crate::geometry::Bounds3)> {
        (0..4)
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
