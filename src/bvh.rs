//! pbrt-v3's bounding volume hierarchy (`Accelerator "bvh" "integer maxnodeprims" [4]`,
//! `accelerators/bvh.cpp`): a surface-area-heuristic build over 12 buckets, flattened into a
//! depth-first array of 32-byte nodes, and closest-hit / any-hit traversal that visits the
//! near child first.
//!
//! The build is deterministic: large subtrees are built in parallel with rayon, but every
//! split depends only on the input, so the tree is the same whatever the thread count.

mod tri4;

use std::sync::Arc;

use glam::Vec3;

use crate::geometry::{gamma, Bounds3, Ray};
use crate::interaction::SurfaceInteraction;
use crate::shapes::{Hit, Shape, Triangle, TriangleMesh, WatertightRay};
use tri4::TriGroup;

/// No material (pbrt-v3's `""`/`"none"`/`"interface"` material: the surface only bounds media).
pub const NO_MATERIAL: u32 = u32::MAX;

/// A shape with its material and, when it emits, its area light: pbrt-v3's `GeometricPrimitive`.
#[derive(Clone, Debug)]
pub struct Primitive {
    pub shape: Shape,
    /// Index into the scene's materials, or [`NO_MATERIAL`].
    pub material: u32,
    /// Index into the scene's lights of this primitive's area light.
    pub area_light: Option<u32>,
}

/// A whole triangle mesh with one material and no area lights: the primitives of its
/// triangles without a [`Primitive`] each (pbrt-v3 makes a `GeometricPrimitive` per triangle).
#[derive(Clone, Debug)]
pub struct MeshPrimitive {
    pub mesh: Arc<TriangleMesh>,
    /// Index into the scene's materials, or [`NO_MATERIAL`].
    pub material: u32,
}

/// One primitive of a [`Bvh`], found by its id.
enum Prim<'a> {
    One(&'a Primitive),
    MeshTriangle(Triangle<&'a TriangleMesh>),
}

impl Prim<'_> {
    fn world_bound(&self) -> Bounds3 {
        match self {
            Prim::One(p) => p.shape.world_bound(),
            Prim::MeshTriangle(t) => t.world_bound(),
        }
    }

    #[inline(always)]
    fn intersect_hit(&self, ray: &Ray) -> Option<Hit> {
        match self {
            Prim::One(p) => p.shape.intersect_hit(ray),
            Prim::MeshTriangle(t) => t.intersect_hit(ray),
        }
    }

    /// The interaction of a hit; with `lean`, leaving out what no material reads
    /// ([`Shape::interaction_lean`]).
    fn interaction(&self, ray: &Ray, hit: &Hit, lean: bool) -> SurfaceInteraction {
        match (self, lean) {
            (Prim::One(p), false) => p.shape.interaction(ray, hit),
            (Prim::One(p), true) => p.shape.interaction_lean(ray, hit),
            (Prim::MeshTriangle(t), false) => t.interaction(ray, hit),
            (Prim::MeshTriangle(t), true) => t.interaction_lean(ray, hit),
        }
    }

    /// [`Prim::interaction`] for a triangle that went into a group, whose vertices are `p`.
    fn grouped_interaction(
        &self,
        p: [Vec3; 3],
        ray: &Ray,
        h: &Hit,
        lean: bool,
    ) -> SurfaceInteraction {
        match self {
            Prim::One(Primitive {
                shape: Shape::Triangle(t),
                ..
            }) => t.interaction_with_vertices(p, ray, h, lean),
            Prim::MeshTriangle(t) => t.interaction_with_vertices(p, ray, h, lean),
            Prim::One(_) => self.interaction(ray, h, lean),
        }
    }

    /// The vertices of a triangle whose hits [`Triangle::intersect_hit`] never rejects, so
    /// that a group of four tests it exactly.
    fn groupable_vertices(&self) -> Option<[Vec3; 3]> {
        match self {
            Prim::One(Primitive {
                shape: Shape::Triangle(t),
                ..
            }) if t.never_rejects_hits() => Some(t.mesh.vertices(t.index)),
            Prim::MeshTriangle(t) if t.never_rejects_hits() => Some(t.mesh.vertices(t.index)),
            _ => None,
        }
    }
}

/// Where a grouped triangle's vertices are: its group in [`Bvh::groups`] and its lane.
type GroupLane = (usize, usize);

/// pbrt-v3's `LinearBVHNode`: a leaf's first primitive and count, or an interior node's
/// second child (the first follows it directly) and split axis.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct LinearNode {
    min: [f32; 3],
    max: [f32; 3],
    /// First primitive (leaf) or second child (interior).
    offset: u32,
    /// Number of primitives; 0 for interior nodes.
    n_prims: u16,
    axis: u8,
    /// For leaves: whether every primitive is a triangle whose hits are never rejected for
    /// degeneracy, so [`Bvh::groups`] alone answers its intersection tests; `offset` is
    /// then the leaf's first group.
    all_triangles: bool,
}

const _: () = assert!(std::mem::size_of::<LinearNode>() == 32);

#[cfg(test)]
thread_local!(static NODE_VISITS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) });

/// Traversal stack depth; the build keeps the tree no deeper than this.
const STACK_SIZE: usize = 64;
/// Past this depth the build stops using the SAH and splits by equal counts, which bounds
/// the tree depth by `SAH_MAX_DEPTH + log2(n)`.
const SAH_MAX_DEPTH: usize = 32;
/// Subtrees with at least this many primitives are built in parallel.
const PARALLEL_THRESHOLD: usize = 64 * 1024;
/// A leaf never holds more than this (the node's count is 16 bits).
const MAX_LEAF_PRIMS: usize = 255;
const N_BUCKETS: usize = 12;
/// Leaves may hold at least this many primitives, whatever `maxnodeprims` says: leaf
/// triangles are tested four at a time.
const MIN_LEAF_LIMIT: usize = 8;
/// SAH cost of a primitive in a leaf relative to a node traversal (pbrt-v3: 1); lower since
/// leaf triangles are tested four at a time.
const LEAF_COST_PER_PRIM: f32 = 0.5;

#[derive(Debug, Default)]
pub struct Bvh {
    /// Primitives with ids `0..primitives.len()`.
    pub primitives: Vec<Primitive>,
    /// Meshes whose triangles are the primitives after those, mesh by mesh.
    pub meshes: Vec<MeshPrimitive>,
    /// The id of each mesh's first triangle.
    mesh_first: Vec<u32>,
    /// The primitive ids of the leaves that are not `all_triangles`, leaf by leaf.
    refs: Vec<u32>,
    nodes: Vec<LinearNode>,
    /// The triangles of the `all_triangles` leaves, four to a group: such leaves are tested
    /// without going through the shapes and their meshes.
    groups: Vec<TriGroup>,
}

/// pbrt-v3's `BVHPrimitiveInfo`, without the centroid (recomputed from the bounds, which
/// gives the same value): 28 bytes per primitive while building.
#[derive(Clone, Copy)]
struct PrimInfo {
    bounds: Bounds3,
    index: u32,
}

impl PrimInfo {
    #[inline(always)]
    fn centroid(&self) -> Vec3 {
        self.bounds.centroid()
    }
}

impl Bvh {
    /// SAH build with at most `max_prims_in_node` primitives per leaf (pbrt-v3 default 4;
    /// clamped to [1, 255]).
    #[must_use]
    pub fn build(primitives: Vec<Primitive>, max_prims_in_node: usize) -> Bvh {
        Bvh::build_with_meshes(primitives, Vec::new(), max_prims_in_node)
    }

    /// [`Bvh::build`] over `primitives` and the triangles of `meshes`; a hit's
    /// `SurfaceInteraction::prim` is the primitive's id: its index in `primitives`, then the
    /// triangles of the meshes in order.
    #[must_use]
    pub fn build_with_meshes(
        primitives: Vec<Primitive>,
        meshes: Vec<MeshPrimitive>,
        max_prims_in_node: usize,
    ) -> Bvh {
        let mut mesh_first = Vec::with_capacity(meshes.len());
        let mut total = primitives.len();
        for m in &meshes {
            mesh_first.push(total as u32);
            total += m.mesh.triangle_count();
        }
        assert!(u32::try_from(total).is_ok(), "more than 2^32 primitives");
        let mut bvh = Bvh {
            primitives,
            meshes,
            mesh_first,
            ..Bvh::default()
        };
        if total == 0 {
            return bvh;
        }
        let max_prims = max_prims_in_node.clamp(MIN_LEAF_LIMIT, MAX_LEAF_PRIMS);
        // Initialize primitive information array for the primitives
        let mut info: Vec<PrimInfo> = (0..total as u32)
            .map(|id| PrimInfo {
                bounds: bvh.prim(id).world_bound(),
                index: id,
            })
            .collect();
        // Build the tree straight into its depth-first array; leaves refer to positions in
        // the reordered `info`
        // A tree over n primitives has at most 2n - 1 nodes. Subtrees built in parallel each
        // get the room their size could need, which leaves gaps that are closed afterwards;
        // the gaps are never written, so their pages never become resident.
        let mut room = SparseNodes::new(2 * info.len() - 1);
        let sparse = room.nodes();
        let count = recursive_build(&mut info, 0, 0, max_prims, sparse, 0);
        let order: Vec<u32> = info.iter().map(|pi| pi.index).collect();
        drop(info);
        let mut nodes = Vec::with_capacity(count);
        close_gaps(sparse, 0, &mut nodes);
        drop(room);
        bvh.fill_leaves(&mut nodes, order);
        bvh.nodes = nodes;
        bvh
    }

    /// Gives the leaves of `nodes` their primitives, `order` holding their ids leaf by leaf:
    /// leaves made only of triangles that [`Prim::groupable_vertices`] copy those vertices
    /// into [`Bvh::groups`], the others list their ids in [`Bvh::refs`].
    ///
    /// A mesh all of whose triangles went into groups, and which has no per-vertex normals,
    /// tangents or uvs, then gives up its own vertex arrays: hits on it are shaded from the
    /// groups' copy. To keep the peak low, the leaves' vertex indices are first gathered in
    /// chunks, so the meshes' index arrays can go before the groups are made, and each chunk
    /// goes as soon as its groups are.
    fn fill_leaves(&mut self, nodes: &mut [LinearNode], order: Vec<u32>) {
        // 32 MiB: big enough that the system allocator maps each chunk on its own and gives
        // the memory back as soon as it is freed (smaller blocks would stay in its heap)
        const CHUNK: usize = 1 << 21;
        let mut mesh_in_refs = vec![false; self.meshes.len()];
        let (mut chunks, mut refs, mut n_groups) = (Vec::new(), Vec::new(), 0);
        let mut chunk: Vec<[u32; 4]> = Vec::new();
        let mut next = 0;
        for node in nodes.iter_mut().filter(|n| n.n_prims > 0) {
            // Leaves cover `order` in sequence, in the nodes' depth-first order
            debug_assert_eq!(node.offset as usize, next);
            let leaf = &order[next..][..node.n_prims as usize];
            next += leaf.len();
            if leaf
                .iter()
                .all(|&id| self.prim(id).groupable_vertices().is_some())
            {
                node.all_triangles = true;
                n_groups += leaf.len().div_ceil(4);
                for &id in leaf {
                    let [a, b, c] = match self.prim(id) {
                        Prim::MeshTriangle(t) => t.mesh.vertex_indices(t.index).map(|i| i as u32),
                        Prim::One(_) => [0; 3],
                    };
                    if chunk.len() == CHUNK {
                        chunks.push(std::mem::replace(&mut chunk, Vec::with_capacity(CHUNK)));
                    }
                    chunk.push([id, a, b, c]);
                }
            } else {
                node.offset = refs.len() as u32;
                refs.extend_from_slice(leaf);
                for &id in leaf {
                    if let Some(m) = self.mesh_index(id) {
                        mesh_in_refs[m] = true;
                    }
                }
            }
        }
        chunks.push(chunk);
        drop(order);
        self.refs = refs;
        // The meshes whose vertices will live in the groups alone give up their indices now
        let mut shed = vec![false; self.meshes.len()];
        for ((m, shed), in_refs) in self.meshes.iter_mut().zip(&mut shed).zip(mesh_in_refs) {
            let plain = m.mesh.n.is_none() && m.mesh.s.is_none() && m.mesh.uv.is_none();
            if let Some(mesh) = Arc::get_mut(&mut m.mesh).filter(|_| plain && !in_refs) {
                mesh.indices = Vec::new();
                *shed = true;
            }
        }
        let mut entries = chunks.into_iter().flatten();
        let mut groups = Vec::with_capacity(n_groups);
        for node in nodes.iter_mut().filter(|n| n.all_triangles) {
            node.offset = groups.len() as u32;
            let mut left = node.n_prims as usize;
            while left > 0 {
                let lanes = left.min(4);
                left -= lanes;
                let mut tris = [[Vec3::ZERO; 3]; 4];
                let mut ids = [0; 4];
                for (tri, id) in tris.iter_mut().zip(&mut ids).take(lanes) {
                    let [prim, a, b, c] = entries.next().expect("one entry per grouped triangle");
                    *id = prim;
                    *tri = match self.mesh_index(prim) {
                        Some(m) => [a, b, c].map(|i| self.meshes[m].mesh.p[i as usize]),
                        None => self.prim(prim).groupable_vertices().expect("checked above"),
                    };
                }
                groups.push(TriGroup::new(&tris[..lanes], &ids[..lanes]));
            }
        }
        self.groups = groups;
        for (m, _) in self.meshes.iter_mut().zip(shed).filter(|(_, shed)| *shed) {
            if let Some(mesh) = Arc::get_mut(&mut m.mesh) {
                mesh.p = Vec::new();
            }
        }
    }

    /// The primitive with id `id`.
    #[inline]
    fn prim(&self, id: u32) -> Prim<'_> {
        match self.primitives.get(id as usize) {
            Some(p) => Prim::One(p),
            None => {
                let m = self.mesh_of(id);
                Prim::MeshTriangle(Triangle {
                    mesh: &*self.meshes[m].mesh,
                    index: id - self.mesh_first[m],
                })
            }
        }
    }

    /// The material of primitive `id`: an index into the scene's materials, or
    /// [`NO_MATERIAL`].
    #[must_use]
    pub fn material(&self, id: u32) -> u32 {
        match self.primitives.get(id as usize) {
            Some(p) => p.material,
            None => self.meshes[self.mesh_of(id)].material,
        }
    }

    /// The mesh holding triangle `id` (an id past [`Bvh::primitives`]).
    #[inline]
    fn mesh_of(&self, id: u32) -> usize {
        self.mesh_first.partition_point(|&first| first <= id) - 1
    }

    /// The mesh holding primitive `id`, if it is a mesh triangle.
    fn mesh_index(&self, id: u32) -> Option<usize> {
        (id as usize >= self.primitives.len()).then(|| self.mesh_of(id))
    }

    /// The area light of primitive `id`, as an index into the scene's lights.
    #[must_use]
    pub fn area_light(&self, id: u32) -> Option<u32> {
        self.primitives.get(id as usize).and_then(|p| p.area_light)
    }

    /// Bounds of everything in the hierarchy (empty when it has no primitives).
    #[must_use]
    pub fn world_bound(&self) -> Bounds3 {
        self.nodes.first().map_or(Bounds3::EMPTY, |n| Bounds3 {
            min: Vec3::from(n.min),
            max: Vec3::from(n.max),
        })
    }

    /// Closest hit; on a hit `ray.t_max` becomes its distance and `SurfaceInteraction::prim`
    /// is the primitive's id (see [`Bvh::build_with_meshes`]).
    pub fn intersect(&self, ray: &mut Ray) -> Option<SurfaceInteraction> {
        self.intersect_with(ray, false)
    }

    /// [`Bvh::intersect`]; with `lean`, the interaction of a triangle hit leaves out what no
    /// material reads ([`Shape::interaction_lean`]).
    pub fn intersect_with(&self, ray: &mut Ray, lean: bool) -> Option<SurfaceInteraction> {
        let mut best: Option<(u32, Hit, Option<GroupLane>)> = None;
        let tri_ray = WatertightRay::new(ray);
        self.traverse(ray, |first, count, all_triangles, ray| {
            if all_triangles {
                for (k, group) in self.leaf_groups(first, count).iter().enumerate() {
                    let lanes = (count - 4 * k as u32).min(4);
                    if let Some((lane, t, data)) = group.closest(lanes, &tri_ray, &mut ray.t_max) {
                        let hit = Hit {
                            t,
                            data,
                            extra: 0.0,
                        };
                        best = Some((group.prim[lane], hit, Some((first as usize + k, lane))));
                    }
                }
            } else {
                for &id in &self.refs[first as usize..][..count as usize] {
                    if let Some(hit) = self.prim(id).intersect_hit(ray) {
                        ray.t_max = hit.t;
                        best = Some((id, hit, None));
                    }
                }
            }
            false
        });
        let (prim, hit, in_group) = best?;
        let mut si = match in_group {
            // Shaded from the group's copy of the vertices (the mesh may have none left)
            Some((group, lane)) => {
                let p = self.groups[group].vertices(lane);
                self.prim(prim).grouped_interaction(p, ray, &hit, lean)
            }
            None => self.prim(prim).interaction(ray, &hit, lean),
        };
        si.prim = prim;
        Some(si)
    }

    /// Whether anything is hit with `t` in `(0, ray.t_max)`; stops at the first hit.
    #[must_use]
    pub fn intersect_p(&self, ray: &Ray) -> bool {
        let mut ray = *ray;
        let mut any = false;
        let tri_ray = WatertightRay::new(&ray);
        self.traverse(&mut ray, |first, count, all_triangles, ray| {
            any = if all_triangles {
                self.leaf_groups(first, count)
                    .iter()
                    .enumerate()
                    .any(|(k, g)| g.any((count - 4 * k as u32).min(4), &tri_ray, ray.t_max))
            } else {
                self.refs[first as usize..][..count as usize]
                    .iter()
                    .any(|&id| self.prim(id).intersect_hit(ray).is_some())
            };
            any
        });
        any
    }

    /// The groups of an `all_triangles` leaf of `count` triangles starting at group `first`.
    #[inline(always)]
    fn leaf_groups(&self, first: u32, count: u32) -> &[TriGroup] {
        &self.groups[first as usize..][..count.div_ceil(4) as usize]
    }

    /// pbrt-v3's traversal loop: `visit(first, count, all_triangles, ray)` is called for the
    /// primitives `first..first + count` (for `all_triangles` leaves: the `count` triangles
    /// of the groups from `first`) of every leaf the ray's `[0, t_max)` overlaps, near
    /// child first, and must test them in that order; it may shorten `ray.t_max` and returns
    /// `true` to stop.
    #[inline(always)]
    fn traverse(&self, ray: &mut Ray, mut visit: impl FnMut(u32, u32, bool, &mut Ray) -> bool) {
        if self.nodes.is_empty() {
            return;
        }
        let inv_dir = Vec3::ONE / ray.d;
        let dir_is_neg = [inv_dir.x < 0.0, inv_dir.y < 0.0, inv_dir.z < 0.0];
        // Follow ray through BVH nodes to find primitive intersections
        let mut stack = [0u32; STACK_SIZE];
        let mut to_visit = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            #[cfg(test)]
            NODE_VISITS.with(|c| c.set(c.get() + 1));
            if box_hit(node, ray, inv_dir, dir_is_neg) {
                if node.n_prims > 0 {
                    // Intersect ray with primitives in leaf BVH node
                    if visit(node.offset, node.n_prims as u32, node.all_triangles, ray) {
                        return;
                    }
                    if to_visit == 0 {
                        break;
                    }
                    to_visit -= 1;
                    current = stack[to_visit] as usize;
                } else {
                    // Put far BVH node on the stack, advance to near node
                    if dir_is_neg[node.axis as usize] {
                        stack[to_visit] = current as u32 + 1;
                        current = node.offset as usize;
                    } else {
                        stack[to_visit] = node.offset;
                        current += 1;
                    }
                    to_visit += 1;
                }
            } else {
                if to_visit == 0 {
                    break;
                }
                to_visit -= 1;
                current = stack[to_visit] as usize;
            }
        }
    }
}

/// pbrt-v3's `Bounds3::IntersectP(ray, invDir, dirIsNeg)`, with the far distances widened by
/// `1 + 2 gamma(3)` so rounding never culls a box the ray touches.
#[inline(always)]
fn box_hit(node: &LinearNode, ray: &Ray, inv_dir: Vec3, neg: [bool; 3]) -> bool {
    let widen = 1.0 + 2.0 * gamma(3);
    let (lo, hi) = (&node.min, &node.max);
    let pick = |axis: usize, far: bool| {
        if neg[axis] ^ far {
            hi[axis]
        } else {
            lo[axis]
        }
    };
    let mut t_min = (pick(0, false) - ray.o.x) * inv_dir.x;
    let mut t_max = (pick(0, true) - ray.o.x) * inv_dir.x;
    let ty_min = (pick(1, false) - ray.o.y) * inv_dir.y;
    let ty_max = (pick(1, true) - ray.o.y) * inv_dir.y * widen;
    t_max *= widen;
    if t_min > ty_max || ty_min > t_max {
        return false;
    }
    if ty_min > t_min {
        t_min = ty_min;
    }
    if ty_max < t_max {
        t_max = ty_max;
    }
    let tz_min = (pick(2, false) - ray.o.z) * inv_dir.z;
    let tz_max = (pick(2, true) - ray.o.z) * inv_dir.z * widen;
    if t_min > tz_max || tz_min > t_max {
        return false;
    }
    if tz_min > t_min {
        t_min = tz_min;
    }
    if tz_max < t_max {
        t_max = tz_max;
    }
    t_min < ray.t_max && t_max > 0.0
}

/// Writes a leaf for the `count` primitives starting at `first` as `nodes[0]`; returns 1.
fn write_leaf(nodes: &mut [LinearNode], bounds: Bounds3, first: usize, count: usize) -> usize {
    nodes[0] = LinearNode {
        min: bounds.min.to_array(),
        max: bounds.max.to_array(),
        offset: first as u32,
        n_prims: count as u16,
        axis: 0,
        all_triangles: false,
    };
    1
}

/// Room for `n` all-zero nodes in freshly zeroed memory, so that pages never written are
/// never resident (a `vec![LinearNode::default(); n]` would write them all, and so would a
/// zeroed allocation with the nodes' 32-byte alignment, which the system allocator clears
/// by hand; 16-byte-aligned zeroed memory comes straight from `calloc`).
struct SparseNodes {
    backing: Vec<[u128; 2]>,
    /// Bytes from the start of `backing` to the first 32-byte boundary (0 or 16).
    skip: usize,
    n: usize,
}

impl SparseNodes {
    fn new(n: usize) -> SparseNodes {
        let backing = vec![[0u128; 2]; n + 1];
        let skip = backing.as_ptr().cast::<u8>().align_offset(32);
        assert!(skip < 32, "no 32-byte boundary in the node array");
        SparseNodes { backing, skip, n }
    }

    fn nodes(&mut self) -> &mut [LinearNode] {
        // SAFETY: `backing` holds 32 (n + 1) bytes, so `skip` (< 32) plus 32 n bytes stay
        // inside it; the pointer is 32-byte aligned as LinearNode requires; all-zero bytes
        // (and anything written through this slice) are valid LinearNodes (floats, integers
        // and bools written as such); the slice borrows `self` mutably, so nothing else
        // reads `backing` meanwhile.
        unsafe {
            let first = self.backing.as_mut_ptr().cast::<u8>().add(self.skip);
            std::slice::from_raw_parts_mut(first.cast::<LinearNode>(), self.n)
        }
    }
}

/// Which of the 12 buckets a centroid falls in along `dim`.
#[inline]
fn bucket_of(centroid_bounds: &Bounds3, c: Vec3, dim: usize) -> usize {
    let b = (N_BUCKETS as f32 * centroid_bounds.offset(c)[dim]) as usize;
    b.min(N_BUCKETS - 1)
}

/// pbrt-v3's `recursiveBuild` and `flattenBVHTree` in one pass over `info` (which starts at
/// position `first` of the whole array): partitions `info` in place and writes the subtree
/// into `nodes` (which starts at position `at` of the whole node array) depth-first, each
/// interior node followed by its first child. Returns the subtree's node count; subtrees
/// built in parallel leave gaps between them (see [`close_gaps`]).
fn recursive_build(
    info: &mut [PrimInfo],
    first: usize,
    depth: usize,
    max_prims: usize,
    nodes: &mut [LinearNode],
    at: usize,
) -> usize {
    let n = info.len();
    // Compute bounds of all primitives in BVH node
    let bounds = info
        .iter()
        .fold(Bounds3::EMPTY, |b, pi| b.union(&pi.bounds));
    if n == 1 {
        return write_leaf(nodes, bounds, first, n);
    }
    // Compute bound of primitive centroids, choose split dimension dim
    let centroid_bounds = info
        .iter()
        .fold(Bounds3::EMPTY, |b, pi| b.union_point(pi.centroid()));
    let dim = centroid_bounds.maximum_extent();
    let extent = centroid_bounds.max[dim] - centroid_bounds.min[dim];
    // (NaN extents count as degenerate too)
    let degenerate = extent.is_nan() || extent <= 0.0;
    if degenerate && n <= MAX_LEAF_PRIMS {
        // All centroids coincide: no split helps
        return write_leaf(nodes, bounds, first, n);
    }
    if depth >= SAH_MAX_DEPTH && n <= max_prims {
        return write_leaf(nodes, bounds, first, n);
    }
    let by_centroid = |a: &PrimInfo, b: &PrimInfo| a.centroid()[dim].total_cmp(&b.centroid()[dim]);

    let mid = if degenerate || depth >= SAH_MAX_DEPTH {
        // Partition primitives into equally-sized subsets
        let mid = n / 2;
        info.select_nth_unstable_by(mid, by_centroid);
        mid
    } else {
        // Partition primitives using approximate SAH: bucket the centroids
        let mut counts = [0usize; N_BUCKETS];
        let mut bucket_bounds = [Bounds3::EMPTY; N_BUCKETS];
        for pi in info.iter() {
            let b = bucket_of(&centroid_bounds, pi.centroid(), dim);
            counts[b] += 1;
            bucket_bounds[b] = bucket_bounds[b].union(&pi.bounds);
        }
        // Compute costs for splitting after each bucket (prefix and suffix sweeps)
        let mut cost = [0.0f32; N_BUCKETS - 1];
        let mut below = (0usize, Bounds3::EMPTY);
        let mut prefix = [(0usize, Bounds3::EMPTY); N_BUCKETS - 1];
        for i in 0..N_BUCKETS - 1 {
            below = (below.0 + counts[i], below.1.union(&bucket_bounds[i]));
            prefix[i] = below;
        }
        let mut above = (0usize, Bounds3::EMPTY);
        let inv_area = 1.0 / bounds.surface_area();
        for i in (0..N_BUCKETS - 1).rev() {
            above = (
                above.0 + counts[i + 1],
                above.1.union(&bucket_bounds[i + 1]),
            );
            let (c0, b0) = prefix[i];
            cost[i] = 1.0
                + (c0 as f32 * b0.surface_area() + above.0 as f32 * above.1.surface_area())
                    * inv_area;
        }
        // Find bucket to split at that minimizes SAH metric
        let mut min_cost = cost[0];
        let mut min_bucket = 0;
        for (i, &c) in cost.iter().enumerate().skip(1) {
            if c < min_cost {
                min_cost = c;
                min_bucket = i;
            }
        }
        // Either create leaf or split primitives at selected SAH bucket
        let leaf_cost = n as f32 * LEAF_COST_PER_PRIM;
        if n > max_prims || min_cost < leaf_cost {
            let mid = partition(info, |pi| {
                bucket_of(&centroid_bounds, pi.centroid(), dim) <= min_bucket
            });
            if mid == 0 || mid == n {
                // Only reachable with non-finite input; fall back to equal counts
                info.select_nth_unstable_by(n / 2, by_centroid);
                n / 2
            } else {
                mid
            }
        } else {
            return write_leaf(nodes, bounds, first, n);
        }
    };

    nodes[0] = LinearNode {
        min: bounds.min.to_array(),
        max: bounds.max.to_array(),
        offset: 0,
        n_prims: 0,
        axis: dim as u8,
        all_triangles: false,
    };
    let (left, right) = info.split_at_mut(mid);
    if n >= PARALLEL_THRESHOLD {
        // The first child's subtree gets all the room it could need, 2 mid - 1 nodes
        let (left_nodes, right_nodes) = nodes[1..].split_at_mut(2 * mid - 1);
        let second = at + 2 * mid;
        let (l, r) = rayon::join(
            || recursive_build(left, first, depth + 1, max_prims, left_nodes, at + 1),
            || {
                recursive_build(
                    right,
                    first + mid,
                    depth + 1,
                    max_prims,
                    right_nodes,
                    second,
                )
            },
        );
        nodes[0].offset = second as u32;
        1 + l + r
    } else {
        let l = recursive_build(left, first, depth + 1, max_prims, &mut nodes[1..], at + 1);
        let second = 1 + l;
        nodes[0].offset = (at + second) as u32;
        let r = recursive_build(
            right,
            first + mid,
            depth + 1,
            max_prims,
            &mut nodes[second..],
            at + second,
        );
        1 + l + r
    }
}

/// Appends the subtree whose root is `sparse[root]` to `nodes` depth-first with no gaps,
/// fixing the second-child offsets.
fn close_gaps(sparse: &[LinearNode], root: usize, nodes: &mut Vec<LinearNode>) {
    let node = sparse[root];
    let me = nodes.len();
    nodes.push(node);
    if node.n_prims == 0 {
        close_gaps(sparse, root + 1, nodes);
        nodes[me].offset = nodes.len() as u32;
        close_gaps(sparse, node.offset as usize, nodes);
    }
}

/// In-place partition (like `std::partition`): elements satisfying `pred` first; returns their
/// count.
fn partition(info: &mut [PrimInfo], pred: impl Fn(&PrimInfo) -> bool) -> usize {
    let mut first = 0;
    for i in 0..info.len() {
        if pred(&info[i]) {
            info.swap(first, i);
            first += 1;
        }
    }
    first
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (max depth, leaves, max leaf size) of the flattened tree.
    pub(super) fn stats(bvh: &Bvh) -> (usize, usize, usize) {
        fn walk(nodes: &[LinearNode], i: usize, depth: usize, acc: &mut (usize, usize, usize)) {
            let n = &nodes[i];
            acc.0 = acc.0.max(depth);
            if n.n_prims > 0 {
                acc.1 += 1;
                acc.2 = acc.2.max(n.n_prims as usize);
            } else {
                walk(nodes, i + 1, depth + 1, acc);
                walk(nodes, n.offset as usize, depth + 1, acc);
            }
        }
        let mut acc = (0, 0, 0);
        if !bvh.nodes.is_empty() {
            walk(&bvh.nodes, 0, 0, &mut acc);
        }
        acc
    }

    /// Enough triangles for the parallel build, whose sparse node array must close up into
    /// one tree that reaches every node and every primitive exactly once.
    #[test]
    fn parallel_build_leaves_no_gaps() {
        use crate::shapes::{Triangle, TriangleMesh};
        use std::sync::Arc;
        let n = 400;
        let mut p = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let c = Vec3::new(i as f32, j as f32, ((i * 7 + j * 3) % 5) as f32 * 0.1);
                p.extend([c, c + Vec3::X * 0.9, c + Vec3::Y * 0.9]);
            }
        }
        let idx = (0..p.len() as u32).collect();
        let mesh = Arc::new(TriangleMesh::new(
            &crate::geometry::Transform::IDENTITY,
            false,
            idx,
            p,
            None,
            None,
            None,
        ));
        let count = mesh.triangle_count();
        assert!(count >= 2 * PARALLEL_THRESHOLD);
        let prims = (0..count as u32)
            .map(|index| Primitive {
                shape: Shape::Triangle(Triangle {
                    mesh: mesh.clone(),
                    index,
                }),
                material: super::NO_MATERIAL,
                area_light: None,
            })
            .collect();
        let bvh = Bvh::build(prims, 4);
        // Walk the tree: every node once, leaves covering the triangle groups in order and
        // the primitives 0..count once each, each primitive inside its leaf's box
        let mut seen = vec![false; bvh.nodes.len()];
        let mut prim_seen = vec![false; count];
        let mut next_group = 0;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let again = std::mem::replace(&mut seen[i], true);
            assert!(!again, "node {i} reached twice");
            let node = &bvh.nodes[i];
            if node.n_prims > 0 {
                assert!(node.all_triangles);
                assert_eq!(node.offset as usize, next_group);
                next_group += (node.n_prims as usize).div_ceil(4);
                let leaf = Bounds3 {
                    min: Vec3::from(node.min),
                    max: Vec3::from(node.max),
                };
                let ids = bvh
                    .leaf_groups(node.offset, node.n_prims as u32)
                    .iter()
                    .flat_map(|g| g.prim)
                    .take(node.n_prims as usize);
                for id in ids {
                    assert!(!std::mem::replace(&mut prim_seen[id as usize], true));
                    let b = bvh.prim(id).world_bound();
                    assert_eq!(leaf.union(&b), leaf);
                }
            } else {
                assert!(node.offset as usize > i + 1);
                stack.push(node.offset as usize);
                stack.push(i + 1);
            }
        }
        assert!(prim_seen.iter().all(|&s| s), "primitives in no leaf");
        assert_eq!(next_group, bvh.groups.len());
        assert!(seen.iter().all(|&s| s), "unreachable nodes");
    }

    #[test]
    fn tree_shape_on_a_grid_of_triangles() {
        use crate::shapes::{Triangle, TriangleMesh};
        use std::sync::Arc;
        let n = 200;
        let mut p = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let c = Vec3::new(i as f32, j as f32, 0.0);
                p.extend([c, c + Vec3::X * 0.9, c + Vec3::Y * 0.9]);
            }
        }
        let idx = (0..p.len() as u32).collect();
        let mesh = Arc::new(TriangleMesh::new(
            &crate::geometry::Transform::IDENTITY,
            false,
            idx,
            p,
            None,
            None,
            None,
        ));
        let prims = (0..mesh.triangle_count() as u32)
            .map(|index| Primitive {
                shape: Shape::Triangle(Triangle {
                    mesh: mesh.clone(),
                    index,
                }),
                material: super::NO_MATERIAL,
                area_light: None,
            })
            .collect();
        let bvh = Bvh::build(prims, 4);
        let (depth, leaves, max_leaf) = stats(&bvh);
        eprintln!(
            "depth {depth} leaves {leaves} max leaf {max_leaf} nodes {} groups {}",
            bvh.nodes.len(),
            bvh.groups.len()
        );
        assert!(depth <= STACK_SIZE && max_leaf <= MIN_LEAF_LIMIT);
        assert!(leaves >= (n * n) / MIN_LEAF_LIMIT);
        // Count node visits for a ray straight down
        let mut visits = 0;
        let mut ray = Ray::new(Vec3::new(50.2, 70.2, 1.0), -Vec3::Z);
        bvh.traverse(&mut ray, |_, count, _, _| {
            visits += count;
            false
        });
        eprintln!("prims tested {visits}");
        assert!(visits <= 16);
    }

    #[test]
    fn sphere_mesh_visits() {
        use crate::shapes::{Triangle, TriangleMesh};
        use std::sync::Arc;
        let n = 224u32;
        let mut p = Vec::new();
        for i in 0..=n {
            let theta = std::f32::consts::PI * i as f32 / n as f32;
            for j in 0..n {
                let phi = 2.0 * std::f32::consts::PI * j as f32 / n as f32;
                p.push(Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ));
            }
        }
        let mut idx = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (i * n + j, i * n + (j + 1) % n);
                idx.extend([a, b, b + n, a, b + n, a + n]);
            }
        }
        let mesh = Arc::new(TriangleMesh::new(
            &crate::geometry::Transform::IDENTITY,
            false,
            idx,
            p,
            None,
            None,
            None,
        ));
        let prims = (0..mesh.triangle_count() as u32)
            .map(|index| Primitive {
                shape: Shape::Triangle(Triangle {
                    mesh: mesh.clone(),
                    index,
                }),
                material: super::NO_MATERIAL,
                area_light: None,
            })
            .collect();
        let bvh = Bvh::build(prims, 4);
        eprintln!("stats {:?}", stats(&bvh));
        let mut total = 0;
        for k in 0..100 {
            let d = Vec3::new(
                (k as f32 * 0.37).sin(),
                (k as f32 * 0.71).cos(),
                (k as f32 * 0.13).sin() - 0.3,
            );
            let mut ray = Ray::new(Vec3::new(0.1, -0.2, 0.05), d);
            let mut visits = 0;
            bvh.traverse(&mut ray, |first, count, _, r| {
                for i in first..first + count {
                    visits += 1;
                    if let Some(h) = bvh.primitives[i as usize].shape.intersect_hit(r) {
                        r.t_max = h.t;
                    }
                }
                false
            });
            total += visits;
        }
        eprintln!(
            "avg prims tested {} nodes {}",
            total as f32 / 100.0,
            NODE_VISITS.with(|c| c.get()) as f32 / 100.0
        );
    }
}
