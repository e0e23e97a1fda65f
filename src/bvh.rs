//! pbrt-v3's bounding volume hierarchy (`Accelerator "bvh" "integer maxnodeprims" [4]`,
//! `accelerators/bvh.cpp`): a surface-area-heuristic build over 12 buckets, flattened into a
//! depth-first array of 32-byte nodes, which is then turned into nodes of up to eight children
//! (`wide`) for closest-hit traversal that visits the leaves pbrt-v3 visits, near child
//! first, in its order, and any-hit traversal that stops at the first hit.
//!
//! The build is deterministic: large subtrees are built in parallel with rayon, but every
//! split depends only on the input, so the tree is the same whatever the thread count.

mod tri4;
mod wide;

use std::mem::MaybeUninit;
use std::sync::Arc;

use glam::{Vec3, Vec3A};

use crate::geometry::{gamma, Bounds3, Ray};
use crate::interaction::SurfaceInteraction;
use crate::shapes::{Hit, HitConstants, Shape, Triangle, TriangleMesh, WatertightRay};
use tri4::{Indexed, IndexedGroup, TriGroup};
use wide::{Child, RayBoxes, WideNode};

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

    /// Whether [`Prim::intersect_hit`] would find a hit.
    #[inline(always)]
    fn intersect_p(&self, ray: &Ray) -> bool {
        match self {
            Prim::One(p) => p.shape.intersect_p(ray),
            Prim::MeshTriangle(t) => t.intersect_hit(ray).is_some(),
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

    /// [`Prim::interaction`] for a triangle that went into a group, whose vertices are `p`,
    /// written into `si`. `constants`, when given, are the triangle's [`HitConstants`] (see
    /// `Triangle::interaction_with_vertices`).
    fn grouped_interaction(
        &self,
        p: [Vec3A; 3],
        ray: &Ray,
        h: &Hit,
        lean: bool,
        constants: Option<&HitConstants>,
        si: &mut SurfaceInteraction,
    ) {
        match self {
            Prim::One(Primitive {
                shape: Shape::Triangle(t),
                ..
            }) => t.interaction_with_vertices(p, ray, h, lean, constants, si),
            Prim::MeshTriangle(t) => {
                t.interaction_with_vertices(p, ray, h, lean, constants, si);
            }
            Prim::One(_) => *si = self.interaction(ray, h, lean),
        }
    }

    /// The [`HitConstants`] of a triangle that went into a group, whose vertices are `p`.
    fn hit_constants(&self, p: [Vec3A; 3]) -> Option<HitConstants> {
        match self {
            Prim::One(Primitive {
                shape: Shape::Triangle(t),
                ..
            }) => Some(t.hit_constants(p)),
            Prim::MeshTriangle(t) => Some(t.hit_constants(p)),
            Prim::One(_) => None,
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

/// What [`Bvh::make_groups`] needs from [`Bvh::classify_leaves`].
#[derive(Default)]
struct PendingGroups {
    /// The kinds and sizes of the leaves that become groups, in order.
    leaves: Vec<(LeafKind, u8)>,
    /// Their triangles' ids in leaf order, each followed, for a mesh without per-vertex data
    /// (which may give up its own), by its three vertex indices. In chunks, each freed as
    /// soon as its groups are made.
    chunks: Vec<Vec<u32>>,
    n_groups: usize,
    n_indexed: usize,
    /// The meshes that give up their positions once the groups are made.
    shed: Vec<bool>,
}

impl PendingGroups {
    /// 32 MiB: big enough that the system allocator maps each chunk on its own and gives the
    /// memory back as soon as it is freed (smaller blocks would stay in its heap).
    const CHUNK: usize = 1 << 23;

    fn push(&mut self, values: &[u32]) {
        let room = |c: &Vec<u32>| c.len() + values.len() <= Self::CHUNK;
        if !self.chunks.last().is_some_and(room) {
            self.chunks.push(Vec::with_capacity(Self::CHUNK));
        }
        self.chunks
            .last_mut()
            .expect("just made")
            .extend_from_slice(values);
    }
}

/// How a leaf's primitives are kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
enum LeafKind {
    /// Their ids, in [`Bvh::refs`], each tested through its shape.
    #[default]
    Refs,
    /// Triangles whose hits [`Triangle::intersect_hit`] never rejects, with their vertices
    /// copied into [`Bvh::groups`].
    Copied,
    /// Such triangles of one large mesh with per-vertex data, by their vertex indices in
    /// [`Bvh::indexed`] (see [`INDEXED_MIN_TRIANGLES`]).
    Indexed,
}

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
    /// For leaves: how the primitives are kept; `offset` is the first of them in
    /// [`Bvh::refs`], [`Bvh::groups`] or [`Bvh::indexed`].
    kind: LeafKind,
}

const _: () = assert!(std::mem::size_of::<LinearNode>() == 32);

#[cfg(test)]
thread_local!(static NODE_VISITS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) });

/// Traversal stack depth; the build keeps the tree no deeper than this.
const STACK_SIZE: usize = 64;
/// Children waiting on the traversal stack at most: a wide node spans three binary levels,
/// and each visit leaves at most all but one of its children waiting.
const PENDING_SIZE: usize = (wide::WIDTH - 1) * STACK_SIZE.div_ceil(3);
/// Past this depth the build stops using the SAH and splits by equal counts, which bounds
/// the tree depth by `SAH_MAX_DEPTH + log2(n)`.
const SAH_MAX_DEPTH: usize = 32;
/// Subtrees with at least this many primitives are built in parallel: small enough that the
/// two threads share the dragon's 100k triangles evenly (loading its scene took 0.057-0.060 s
/// of wall time against 0.064-0.066 with 64k: two paired `perf stat` runs of 15).
const PARALLEL_THRESHOLD: usize = 4 * 1024;
/// A leaf never holds more than this (the node's count is 16 bits).
const MAX_LEAF_PRIMS: usize = 255;
const N_BUCKETS: usize = 12;
/// Leaves may hold at least this many primitives, whatever `maxnodeprims` says: leaf
/// triangles are tested four or eight at a time.
const MIN_LEAF_LIMIT: usize = 8;
/// SAH cost of a primitive in a leaf relative to a node traversal (pbrt-v3: 1); lower since
/// leaf triangles are tested four or eight at a time.
const LEAF_COST_PER_PRIM: f32 = 0.5;
/// Meshes of at least this many triangles with per-vertex normals, tangents or uvs keep
/// their grouped triangles as vertex indices (`LeafKind::Indexed`, 16 bytes a triangle)
/// instead of copies of the vertices (40): such a mesh keeps its own arrays for shading, and
/// with copies besides, its memory would peak above 64 bytes a triangle. Each leaf test then
/// fetches the vertices from the mesh.
pub const INDEXED_MIN_TRIANGLES: usize = 1 << 22;
/// SAH weight, in triangles, of a primitive that is not tested in a group of four: a
/// sphere's or disk's test transforms the ray and solves with error bounds.
const COSTLY_PRIM_WEIGHT: f32 = 8.0;

#[derive(Debug, Default)]
pub struct Bvh {
    /// Primitives with ids `0..primitives.len()`.
    pub primitives: Vec<Primitive>,
    /// Meshes whose triangles are the primitives after those, mesh by mesh.
    pub meshes: Vec<MeshPrimitive>,
    /// The id of each mesh's first triangle.
    mesh_first: Vec<u32>,
    /// The primitive ids of the [`LeafKind::Refs`] leaves, leaf by leaf.
    refs: Vec<u32>,
    /// Bounds of everything, and the root: a leaf, or the first of [`Bvh::nodes`].
    bounds: Bounds3,
    root: Option<Child>,
    /// The interior nodes, up to eight children each, depth-first (see [`wide`]).
    nodes: Vec<WideNode>,
    /// The binary tree the wide one was made from, to check the traversal against.
    #[cfg(test)]
    binary: Vec<LinearNode>,
    /// The triangles of the [`LeafKind::Copied`] leaves, four to a group: such leaves are
    /// tested without going through the shapes and their meshes.
    groups: Vec<TriGroup>,
    /// The triangles of the [`LeafKind::Indexed`] leaves, four to a group.
    indexed: Vec<IndexedGroup>,
    /// For trees of up to [`HIT_CONSTANTS_MAX_GROUPS`] groups, the [`HitConstants`] of each
    /// group's triangles, lane `i` of group `g` at `4 g + i`: a small scene's few triangles
    /// are hit again and again.
    hit_constants: Vec<HitConstants>,
}

/// Trees with more groups than this keep no [`HitConstants`]: 80 bytes a triangle, which
/// would take a large mesh's memory over 64 bytes a triangle.
const HIT_CONSTANTS_MAX_GROUPS: usize = 1 << 14;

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
        Bvh::build_with_layout(primitives, meshes, max_prims_in_node, INDEXED_MIN_TRIANGLES)
    }

    /// [`Bvh::build_with_meshes`], with the leaf triangles of meshes of per-vertex data kept
    /// as vertex indices instead of vertex copies from `indexed_min_triangles` triangles on
    /// (`build_with_meshes` passes [`INDEXED_MIN_TRIANGLES`]); the hits are the same either
    /// way.
    #[must_use]
    pub fn build_with_layout(
        primitives: Vec<Primitive>,
        meshes: Vec<MeshPrimitive>,
        max_prims_in_node: usize,
        indexed_min_triangles: usize,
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
        // Shapes other than groupable triangles cost several triangle tests each
        let costly: Vec<bool> = (0..bvh.primitives.len() as u32)
            .map(|id| bvh.prim(id).groupable_vertices().is_none())
            .collect();
        let build = Build {
            max_prims,
            costly: &costly,
            page: page_size(),
        };
        // Each leaf's ids go into `order` as it is made, and the records of every finished
        // subtree are given back (see `release_pages`), so the records shrink while the
        // tree grows. Zeroed, so its pages become resident only as leaves fill them.
        let mut order = vec![0u32; info.len()];
        let count = build.recursive(&mut info, &mut order, 0, 0, sparse, 0);
        drop(info);
        let mut nodes = Vec::with_capacity(count);
        close_gaps(sparse, 0, &mut nodes);
        drop(room);
        let pending = bvh.classify_leaves(&mut nodes, order, indexed_min_triangles);
        bvh.nodes = Vec::with_capacity(nodes.len() / 7);
        bvh.root = Some(wide::wide_nodes(&nodes, 0, &mut bvh.nodes));
        bvh.bounds = Bounds3 {
            min: Vec3::from(nodes[0].min),
            max: Vec3::from(nodes[0].max),
        };
        // The binary nodes go before the groups are made, which lowers the peak
        #[cfg(test)]
        {
            bvh.binary = nodes;
        }
        #[cfg(not(test))]
        drop(nodes);
        bvh.make_groups(pending);
        bvh
    }

    /// Gives the leaves of `nodes` their primitives, `order` holding their ids leaf by leaf:
    /// leaves made only of triangles that [`Prim::groupable_vertices`] take their first group
    /// in [`Bvh::groups`] or, when they all belong to one mesh of per-vertex data with at
    /// least `indexed_min_triangles` triangles, in [`Bvh::indexed`] (either made later by
    /// [`Bvh::make_groups`]); the others list their ids in [`Bvh::refs`].
    ///
    /// A mesh all of whose triangles go into groups, and which has no per-vertex normals,
    /// tangents or uvs, then gives up its own vertex arrays: hits on it are shaded from the
    /// groups' copy. To keep the peak low, the vertex indices of such meshes' grouped
    /// triangles are gathered with the ids, so the meshes' index arrays can go now, before
    /// the groups are made (other meshes keep theirs, which the groups read).
    fn classify_leaves(
        &mut self,
        nodes: &mut [LinearNode],
        mut order: Vec<u32>,
        indexed_min_triangles: usize,
    ) -> PendingGroups {
        let mut mesh_in_refs = vec![false; self.meshes.len()];
        let indexed_mesh: Vec<bool> = self
            .meshes
            .iter()
            .map(|m| !m.mesh.is_plain() && m.mesh.triangle_count() >= indexed_min_triangles)
            .collect();
        let mut pending = PendingGroups::default();
        let (mut refs, mut next) = (Vec::new(), 0);
        for node in nodes.iter_mut().filter(|n| n.n_prims > 0) {
            // Leaves cover `order` in sequence, in the nodes' depth-first order
            debug_assert_eq!(node.offset as usize, next);
            let leaf = &order[next..][..node.n_prims as usize];
            next += leaf.len();
            if leaf
                .iter()
                .all(|&id| self.prim(id).groupable_vertices().is_some())
            {
                let m = self.mesh_index(leaf[0]);
                let one_mesh = leaf.iter().all(|&id| self.mesh_index(id) == m);
                if one_mesh && m.is_some_and(|m| indexed_mesh[m]) {
                    node.kind = LeafKind::Indexed;
                    node.offset = pending.n_indexed as u32;
                    pending.n_indexed += leaf.len().div_ceil(4);
                    pending.leaves.push((LeafKind::Indexed, node.n_prims as u8));
                    pending.push(leaf);
                    continue;
                }
                node.kind = LeafKind::Copied;
                node.offset = pending.n_groups as u32;
                pending.n_groups += leaf.len().div_ceil(4);
                pending.leaves.push((LeafKind::Copied, node.n_prims as u8));
                for &id in leaf {
                    match self
                        .mesh_index(id)
                        .filter(|&m| self.meshes[m].mesh.is_plain())
                    {
                        Some(m) => {
                            let t = self.meshes[m].mesh.vertex_indices(id - self.mesh_first[m]);
                            let [a, b, c] = t.map(|i| i as u32);
                            pending.push(&[id, a, b, c]);
                        }
                        None => pending.push(&[id]),
                    }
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
        // (Given back first: freed, a block this size may stay in the allocator's heap)
        release_pages(&mut order, page_size());
        drop(order);
        self.refs = refs;
        // The meshes whose vertices will live in the groups alone give up their indices now
        pending.shed = vec![false; self.meshes.len()];
        let meshes = self
            .meshes
            .iter_mut()
            .zip(&mut pending.shed)
            .zip(mesh_in_refs);
        for ((m, shed), in_refs) in meshes {
            let plain = m.mesh.is_plain();
            if let Some(mesh) = Arc::get_mut(&mut m.mesh).filter(|_| plain && !in_refs) {
                mesh.indices = Vec::new();
                *shed = true;
            }
        }
        pending
    }

    /// Makes the groups of the leaves [`Bvh::classify_leaves`] found, then lets the meshes
    /// it chose give up their positions.
    fn make_groups(&mut self, pending: PendingGroups) {
        let mut stream = pending.chunks.into_iter().flatten();
        let mut next = || {
            stream
                .next()
                .expect("classify_leaves wrote every grouped triangle")
        };
        let mut groups = Vec::with_capacity(pending.n_groups);
        let mut indexed = Vec::with_capacity(pending.n_indexed);
        for (kind, count) in pending.leaves {
            let mut left = usize::from(count);
            while left > 0 {
                let lanes = left.min(4);
                left -= lanes;
                if kind == LeafKind::Indexed {
                    let mut tris = [[0; 3]; 4];
                    let mut ids = [0; 4];
                    for (tri, id) in tris.iter_mut().zip(&mut ids).take(lanes) {
                        *id = next();
                        let m = self.mesh_of(*id);
                        let v = self.meshes[m].mesh.vertex_indices(*id - self.mesh_first[m]);
                        *tri = v.map(|i| i as u32);
                    }
                    indexed.push(IndexedGroup::new(&tris[..lanes], &ids[..lanes]));
                    continue;
                }
                let mut tris = [[Vec3::ZERO; 3]; 4];
                let mut ids = [0; 4];
                for (tri, id) in tris.iter_mut().zip(&mut ids).take(lanes) {
                    *id = next();
                    *tri = match self.mesh_index(*id) {
                        Some(m) if self.meshes[m].mesh.is_plain() => {
                            [next(), next(), next()].map(|i| self.meshes[m].mesh.p[i as usize])
                        }
                        _ => self.prim(*id).groupable_vertices().expect("checked above"),
                    };
                }
                groups.push(TriGroup::new(&tris[..lanes], &ids[..lanes]));
            }
        }
        self.groups = groups;
        self.indexed = indexed;
        if self.groups.len() <= HIT_CONSTANTS_MAX_GROUPS {
            let mut constants = vec![HitConstants::default(); 4 * self.groups.len()];
            for (group, c) in self.groups.iter().zip(constants.chunks_exact_mut(4)) {
                // (An unused lane's zero vertices and primitive 0 give constants never read)
                for (lane, c) in c.iter_mut().enumerate() {
                    let prim = self.prim(group.prim[lane]);
                    *c = prim.hit_constants(group.vertices(lane)).unwrap_or_default();
                }
            }
            self.hit_constants = constants;
        }
        for (m, _) in self
            .meshes
            .iter_mut()
            .zip(pending.shed)
            .filter(|(_, shed)| *shed)
        {
            if let Some(mesh) = Arc::get_mut(&mut m.mesh) {
                mesh.p = Vec::new();
            }
        }
    }

    /// The primitive with id `id`.
    #[inline]
    fn prim(&self, id: u32) -> Prim<'_> {
        self.prim_with_material(id).0
    }

    /// Primitive `id` and its material (see [`Bvh::material`]), found together.
    #[inline]
    fn prim_with_material(&self, id: u32) -> (Prim<'_>, u32) {
        match self.primitives.get(id as usize) {
            Some(p) => (Prim::One(p), p.material),
            None => {
                let m = self.mesh_of(id);
                let mesh = &self.meshes[m];
                let triangle = Triangle {
                    mesh: &*mesh.mesh,
                    index: id - self.mesh_first[m],
                };
                (Prim::MeshTriangle(triangle), mesh.material)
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
        if self.root.is_some() {
            self.bounds
        } else {
            Bounds3::EMPTY
        }
    }

    /// Closest hit; on a hit `ray.t_max` becomes its distance, `SurfaceInteraction::prim`
    /// is the primitive's id (see [`Bvh::build_with_meshes`]) and
    /// `SurfaceInteraction::material` its material.
    pub fn intersect(&self, ray: &mut Ray) -> Option<SurfaceInteraction> {
        self.intersect_with(ray, false)
    }

    /// [`Bvh::intersect`]; with `lean`, the interaction of a triangle hit leaves out what no
    /// material reads ([`Shape::interaction_lean`]).
    pub fn intersect_with(&self, ray: &mut Ray, lean: bool) -> Option<SurfaceInteraction> {
        let mut si = SurfaceInteraction::default();
        self.intersect_into(ray, lean, &mut si).then_some(si)
    }

    /// [`Bvh::intersect_with`], the interaction written into `si`: whether anything was hit
    /// (`si` is left alone when not).
    pub fn intersect_into(&self, ray: &mut Ray, lean: bool, si: &mut SurfaceInteraction) -> bool {
        let mut best: Option<(u32, Hit, Option<GroupLane>)> = None;
        // The watertight test's setup is made at the first leaf of triangles, from the ray's
        // origin and direction, which the traversal leaves alone: many rays reach none
        let mut tri_ray_cell = None;
        let group_hit = |t, data| Hit {
            t,
            data,
            extra: 0.0,
        };
        self.traverse::<true>(ray, |first, count, kind, ray| {
            match kind {
                LeafKind::Copied => {
                    let groups = self.leaf_groups(first, count);
                    let tri_ray = tri_ray_cell.get_or_insert_with(|| WatertightRay::new(ray));
                    if let Some((k, lane, t, data)) =
                        tri4::leaf_closest(groups, count, tri_ray, &mut ray.t_max)
                    {
                        let at = Some((first as usize + k, lane));
                        best = Some((groups[k].prim[lane], group_hit(t, data), at));
                    }
                }
                LeafKind::Indexed => {
                    let tri_ray = tri_ray_cell.get_or_insert_with(|| WatertightRay::new(ray));
                    if let Some((prim, t, data)) =
                        self.indexed_closest(first, count, tri_ray, &mut ray.t_max)
                    {
                        // Shaded from the mesh, which keeps its vertices
                        best = Some((prim, group_hit(t, data), None));
                    }
                }
                LeafKind::Refs => {
                    for &id in &self.refs[first as usize..][..count as usize] {
                        if let Some(hit) = self.prim(id).intersect_hit(ray) {
                            ray.t_max = hit.t;
                            best = Some((id, hit, None));
                        }
                    }
                }
            }
            false
        });
        let Some((prim, hit, in_group)) = best else {
            return false;
        };
        let (shape, material) = self.prim_with_material(prim);
        match in_group {
            // Shaded from the group's copy of the vertices (the mesh may have none left)
            Some((group, lane)) => {
                let p = self.groups[group].vertices(lane);
                let constants = self.hit_constants.get(4 * group + lane);
                shape.grouped_interaction(p, ray, &hit, lean, constants, si);
            }
            None => *si = shape.interaction(ray, &hit, lean),
        }
        si.prim = prim;
        si.material = material;
        true
    }

    /// Whether anything is hit with `t` in `(0, ray.t_max)`; stops at the first hit.
    #[must_use]
    pub fn intersect_p(&self, ray: &Ray) -> bool {
        let mut ray = *ray;
        let mut any = false;
        // (Made at the first leaf of triangles, as in `Bvh::intersect_into`)
        let mut tri_ray_cell = None;
        self.traverse::<false>(&mut ray, |first, count, kind, ray| {
            any = match kind {
                LeafKind::Copied => {
                    let tri_ray = tri_ray_cell.get_or_insert_with(|| WatertightRay::new(ray));
                    tri4::leaf_any(self.leaf_groups(first, count), count, tri_ray, ray.t_max)
                }
                LeafKind::Indexed => {
                    let tri_ray = tri_ray_cell.get_or_insert_with(|| WatertightRay::new(ray));
                    self.indexed_any(first, count, tri_ray, ray.t_max)
                }
                LeafKind::Refs => self.refs[first as usize..][..count as usize]
                    .iter()
                    .any(|&id| self.prim(id).intersect_p(ray)),
            };
            any
        });
        any
    }

    /// The groups of a [`LeafKind::Copied`] leaf of `count` triangles from group `first`.
    #[inline(always)]
    fn leaf_groups(&self, first: u32, count: u32) -> &[TriGroup] {
        &self.groups[first as usize..][..count.div_ceil(4) as usize]
    }

    /// The groups of a [`LeafKind::Indexed`] leaf of `count` triangles from group `first`,
    /// with their mesh's positions.
    #[inline(always)]
    fn indexed_leaf(&self, first: u32, count: u32) -> Indexed<'_> {
        let groups = &self.indexed[first as usize..][..count.div_ceil(4) as usize];
        let mesh = &self.meshes[self.mesh_of(groups[0].prim[0])].mesh;
        Indexed { groups, p: &mesh.p }
    }

    /// [`tri4::leaf_closest`] on a [`LeafKind::Indexed`] leaf, as (primitive, t,
    /// barycentrics). Kept out of line, so that the traversals of scenes without such leaves
    /// stay as compact as they were.
    #[inline(never)]
    fn indexed_closest(
        &self,
        first: u32,
        count: u32,
        r: &WatertightRay,
        t_max: &mut f32,
    ) -> Option<(u32, f32, Vec3)> {
        let leaf = self.indexed_leaf(first, count);
        let (k, lane, t, data) = tri4::leaf_closest(leaf, count, r, t_max)?;
        Some((leaf.groups[k].prim[lane], t, data))
    }

    /// [`tri4::leaf_any`] on a [`LeafKind::Indexed`] leaf (out of line, as
    /// [`Bvh::indexed_closest`]).
    #[inline(never)]
    fn indexed_any(&self, first: u32, count: u32, r: &WatertightRay, t_max: f32) -> bool {
        tri4::leaf_any(self.indexed_leaf(first, count), count, r, t_max)
    }

    /// pbrt-v3's traversal loop: `visit(first, count, kind, ray)` is called for the
    /// primitives `first..first + count` (for grouped leaves: the `count` triangles of the
    /// groups from `first`) of every leaf the ray's `[0, t_max)` overlaps, near
    /// child first, and must test them in that order; it may shorten `ray.t_max` and returns
    /// `true` to stop.
    ///
    /// Without `ORDERED` the children of a node are visited in any order: for any-hit
    /// queries, whose answer does not depend on it.
    #[inline(always)]
    fn traverse<const ORDERED: bool>(
        &self,
        ray: &mut Ray,
        mut visit: impl FnMut(u32, u32, LeafKind, &mut Ray) -> bool,
    ) {
        let Some(root) = self.root else {
            return;
        };
        let boxes = RayBoxes::new(ray);
        // An interior root's own box is not tested: its children's boxes lie inside it, and
        // the box test is monotone in the box's planes, so a ray that misses the root box
        // misses them all. A leaf root's box is, as in pbrt-v3: it also turns away rays with
        // NaN directions, which the triangle tests alone would let through.
        if root.n_prims > 0 && !box_hit(&self.bounds, ray, boxes.inv_dir, boxes.neg) {
            return;
        }
        // Follow ray through BVH nodes to find primitive intersections
        // Left uninitialized (clearing it would cost more than a short traversal); only
        // entries below `to_visit`, each written by a push, are read
        let mut stack = [MaybeUninit::<Pending>::uninit(); PENDING_SIZE];
        let mut to_visit = 0usize;
        let mut current = root;
        loop {
            #[cfg(test)]
            NODE_VISITS.with(|c| c.set(c.get() + 1));
            if current.n_prims > 0 {
                // Intersect ray with primitives in leaf BVH node
                let count = u32::from(current.n_prims);
                if visit(current.offset, count, current.kind, ray) {
                    return;
                }
            } else {
                let node = &self.nodes[current.offset as usize];
                let (hits, t_enter) = node.hit(&boxes, ray.t_max);
                if hits != 0 && hits & (hits - 1) == 0 {
                    // One child hit: no order to find, nothing to put on the stack
                    current = node.child(hits.trailing_zeros() as usize);
                    continue;
                }
                if hits != 0 {
                    // Advance to the first child hit in pbrt-v3's order; put the others on
                    // the stack, the next one on top
                    let mut next = [0u8; wide::WIDTH];
                    let mut n = 0;
                    if ORDERED {
                        let order = node.order(boxes.octant);
                        for i in 0..wide::WIDTH {
                            let slot = (order >> (3 * i)) & 7;
                            next[n] = slot as u8;
                            n += (hits >> slot) as usize & 1;
                        }
                    } else {
                        let mut bits = hits;
                        while bits != 0 {
                            next[n] = bits.trailing_zeros() as u8;
                            bits &= bits - 1;
                            n += 1;
                        }
                    }
                    for &slot in next[1..n].iter().rev() {
                        let slot = usize::from(slot);
                        stack[to_visit] = MaybeUninit::new(Pending {
                            child: node.child(slot),
                            t_enter: t_enter[slot],
                        });
                        to_visit += 1;
                    }
                    current = node.child(usize::from(next[0]));
                    continue;
                }
            }
            // Take the next child off the stack that the ray still enters before t_max
            loop {
                if to_visit == 0 {
                    return;
                }
                to_visit -= 1;
                // SAFETY: every entry below the stack top was written by a push
                let pending = unsafe { stack[to_visit].assume_init() };
                if pending.t_enter < ray.t_max {
                    current = pending.child;
                    break;
                }
            }
        }
    }
}

/// A child waiting on the traversal stack, with the distance at which the ray enters it.
#[derive(Clone, Copy, Default)]
struct Pending {
    child: Child,
    t_enter: f32,
}

/// pbrt-v3's `Bounds3::IntersectP(ray, invDir, dirIsNeg)`, with the far distances widened by
/// `1 + 2 gamma(3)` so rounding never culls a box the ray touches. The wide nodes' test is
/// lane-exact to it.
#[inline(always)]
fn box_hit(b: &Bounds3, ray: &Ray, inv_dir: Vec3, neg: [bool; 3]) -> bool {
    let widen = 1.0 + 2.0 * gamma(3);
    let (lo, hi) = (b.min.to_array(), b.max.to_array());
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
        kind: LeafKind::Refs,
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
    // pbrt-v3's `centroidBounds.Offset(c)[dim]`, computed for that axis alone
    let (lo, hi) = (centroid_bounds.min[dim], centroid_bounds.max[dim]);
    let extent = hi - lo;
    let mut offset = c[dim] - lo;
    if extent > 0.0 {
        offset /= extent;
    }
    let b = (N_BUCKETS as f32 * offset) as usize;
    b.min(N_BUCKETS - 1)
}

/// What the build needs besides the primitives.
struct Build<'a> {
    max_prims: usize,
    /// For the primitives (not mesh triangles) by id: whether it is not a triangle tested
    /// four at a time, and so costs [`COSTLY_PRIM_WEIGHT`] triangles in the SAH.
    costly: &'a [bool],
    /// The system's memory page size in bytes (0 where records are not given back).
    page: usize,
}

/// Types of plain numbers, for which all-zero bytes are a valid value.
///
/// # Safety
/// Implementors must be valid with any bytes that are all zero.
unsafe trait Plain: Copy {}
// SAFETY: an integer
unsafe impl Plain for u32 {}
// SAFETY: six `f32`s and a `u32`
unsafe impl Plain for PrimInfo {}

/// Subtrees of at least this many primitives give their records' memory back when done.
const RELEASE_MIN_PRIMS: usize = 4096;

/// The system's memory page size, or 0 where [`release_pages`] keeps the memory.
fn page_size() -> usize {
    #[cfg(unix)]
    {
        // SAFETY: sysconf only reads a system constant
        let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
        usize::try_from(page).unwrap_or(0)
    }
    #[cfg(not(unix))]
    0
}

/// Gives the memory pages lying wholly inside `values` back to the system. Only for values
/// nothing reads again (a finished subtree's records, say): the pages would read as zeros.
fn release_pages<T: Plain>(values: &mut [T], page: usize) {
    if page == 0 {
        return;
    }
    let start = values.as_mut_ptr() as usize;
    let end = start + std::mem::size_of_val(values);
    let (lo, hi) = (start.next_multiple_of(page), end / page * page);
    if hi > lo {
        #[cfg(unix)]
        // SAFETY: [lo, hi) is whole pages inside `values`, borrowed exclusively here. After
        // MADV_DONTNEED the system gives them back and they read as zeros if touched again,
        // which is a valid `T` (`Plain`); the allocation itself stays mapped.
        unsafe {
            libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_DONTNEED);
        }
    }
}

impl Build<'_> {
    /// Whether a primitive is not a triangle tested in a group of four.
    fn is_costly(&self, pi: &PrimInfo) -> bool {
        self.costly.get(pi.index as usize) == Some(&true)
    }

    /// The SAH weight of a primitive, in triangle tests.
    fn weight(&self, pi: &PrimInfo) -> f32 {
        if self.is_costly(pi) {
            COSTLY_PRIM_WEIGHT
        } else {
            1.0
        }
    }

    /// Whether `info` holds both costly primitives and others.
    fn mixes_kinds(&self, info: &[PrimInfo]) -> bool {
        let costly = info.iter().filter(|pi| self.is_costly(pi)).count();
        costly > 0 && costly < info.len()
    }

    /// pbrt-v3's `recursiveBuild` and `flattenBVHTree` in one pass over `info` (which starts at
    /// position `first` of the whole array): partitions `info` in place and writes the subtree
    /// into `nodes` (which starts at position `at` of the whole node array) depth-first, each
    /// interior node followed by its first child. Returns the subtree's node count; subtrees
    /// built in parallel leave gaps between them (see [`close_gaps`]).
    ///
    /// The SAH counts each primitive by its [`Build::weight`], and a leaf never holds both
    /// costly primitives and triangles: those would then be tested one by one instead of in
    /// groups ([`LeafKind::Refs`]), so such a leaf is split by kind. The order of tests within
    /// a leaf changes only which of two hits at exactly the same distance is taken.
    fn recursive(
        &self,
        info: &mut [PrimInfo],
        order: &mut [u32],
        first: usize,
        depth: usize,
        nodes: &mut [LinearNode],
        at: usize,
    ) -> usize {
        let max_prims = self.max_prims;
        let n = info.len();
        let mut leaf = |info: &[PrimInfo], bounds| {
            for (id, pi) in order.iter_mut().zip(info) {
                *id = pi.index;
            }
            write_leaf(nodes, bounds, first, n)
        };
        // Compute bounds of all primitives in BVH node
        let bounds = info
            .iter()
            .fold(Bounds3::EMPTY, |b, pi| b.union(&pi.bounds));
        if n == 1 {
            return leaf(info, bounds);
        }
        // Compute bound of primitive centroids, choose split dimension dim
        let centroid_bounds = info
            .iter()
            .fold(Bounds3::EMPTY, |b, pi| b.union_point(pi.centroid()));
        let dim = centroid_bounds.maximum_extent();
        let extent = centroid_bounds.max[dim] - centroid_bounds.min[dim];
        // (NaN extents count as degenerate too)
        let degenerate = extent.is_nan() || extent <= 0.0;
        let by_centroid =
            |a: &PrimInfo, b: &PrimInfo| a.centroid()[dim].total_cmp(&b.centroid()[dim]);

        // Where to split, or `None` for a leaf
        let split = if degenerate && n <= MAX_LEAF_PRIMS {
            // All centroids coincide: no split helps
            None
        } else if depth >= SAH_MAX_DEPTH && n <= max_prims {
            None
        } else if degenerate || depth >= SAH_MAX_DEPTH {
            // Partition primitives into equally-sized subsets
            let mid = n / 2;
            info.select_nth_unstable_by(mid, by_centroid);
            Some(mid)
        } else {
            // Partition primitives using approximate SAH: bucket the centroids
            let mut counts = [0.0f32; N_BUCKETS];
            let mut bucket_bounds = [Bounds3::EMPTY; N_BUCKETS];
            let mut total_weight = 0.0;
            for pi in info.iter() {
                let b = bucket_of(&centroid_bounds, pi.centroid(), dim);
                let w = self.weight(pi);
                counts[b] += w;
                total_weight += w;
                bucket_bounds[b] = bucket_bounds[b].union(&pi.bounds);
            }
            // Compute costs for splitting after each bucket (prefix and suffix sweeps)
            let mut cost = [0.0f32; N_BUCKETS - 1];
            let mut below = (0.0f32, Bounds3::EMPTY);
            let mut prefix = [(0.0f32, Bounds3::EMPTY); N_BUCKETS - 1];
            for i in 0..N_BUCKETS - 1 {
                below = (below.0 + counts[i], below.1.union(&bucket_bounds[i]));
                prefix[i] = below;
            }
            let mut above = (0.0f32, Bounds3::EMPTY);
            let inv_area = 1.0 / bounds.surface_area();
            for i in (0..N_BUCKETS - 1).rev() {
                above = (
                    above.0 + counts[i + 1],
                    above.1.union(&bucket_bounds[i + 1]),
                );
                let (c0, b0) = prefix[i];
                cost[i] =
                    1.0 + (c0 * b0.surface_area() + above.0 * above.1.surface_area()) * inv_area;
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
            let leaf_cost = total_weight * LEAF_COST_PER_PRIM;
            if n > max_prims || min_cost < leaf_cost {
                let mid = partition(info, |pi| {
                    bucket_of(&centroid_bounds, pi.centroid(), dim) <= min_bucket
                });
                if mid == 0 || mid == n {
                    // Only reachable with non-finite input; fall back to equal counts
                    info.select_nth_unstable_by(n / 2, by_centroid);
                    Some(n / 2)
                } else {
                    Some(mid)
                }
            } else {
                None
            }
        };
        let mid = match split {
            Some(mid) => mid,
            // A leaf of both kinds would test its triangles one by one
            // (`LeafKind::Refs`): the two kinds get a leaf each
            None if self.mixes_kinds(info) => partition(info, |pi| !self.is_costly(pi)),
            None => return leaf(info, bounds),
        };

        nodes[0] = LinearNode {
            min: bounds.min.to_array(),
            max: bounds.max.to_array(),
            offset: 0,
            n_prims: 0,
            axis: dim as u8,
            kind: LeafKind::Refs,
        };
        let (left, right) = info.split_at_mut(mid);
        let (left_order, right_order) = order.split_at_mut(mid);
        let count = if n >= PARALLEL_THRESHOLD {
            // The first child's subtree gets all the room it could need, 2 mid - 1 nodes
            let (left_nodes, right_nodes) = nodes[1..].split_at_mut(2 * mid - 1);
            let second = at + 2 * mid;
            let (l, r) = rayon::join(
                || self.recursive(left, left_order, first, depth + 1, left_nodes, at + 1),
                || {
                    let (o, d) = (right_order, depth + 1);
                    self.recursive(right, o, first + mid, d, right_nodes, second)
                },
            );
            nodes[0].offset = second as u32;
            1 + l + r
        } else {
            let l = self.recursive(left, left_order, first, depth + 1, &mut nodes[1..], at + 1);
            let second = 1 + l;
            nodes[0].offset = (at + second) as u32;
            let (o, d) = (right_order, depth + 1);
            let r = self.recursive(right, o, first + mid, d, &mut nodes[second..], at + second);
            1 + l + r
        };
        // The subtree's leaves hold its ids now: its records are dead
        if n >= RELEASE_MIN_PRIMS {
            release_pages(info, self.page);
        }
        count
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

    /// A BVH over the triangles `idx` of the vertices `p`, a primitive each.
    fn triangles_bvh(p: Vec<Vec3>, idx: Vec<u32>) -> Bvh {
        use crate::shapes::{Triangle, TriangleMesh};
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
        Bvh::build(prims, 4)
    }

    /// (max depth, leaves, max leaf size) of the tree, depth counted in wide nodes.
    pub(super) fn stats(bvh: &Bvh) -> (usize, usize, usize) {
        fn walk(bvh: &Bvh, c: Child, depth: usize, acc: &mut (usize, usize, usize)) {
            acc.0 = acc.0.max(depth);
            if c.n_prims > 0 {
                acc.1 += 1;
                acc.2 = acc.2.max(usize::from(c.n_prims));
            } else {
                for (child, _) in bvh.nodes[c.offset as usize].children() {
                    walk(bvh, child, depth + 1, acc);
                }
            }
        }
        let mut acc = (0, 0, 0);
        if let Some(root) = bvh.root {
            walk(bvh, root, 0, &mut acc);
        }
        acc
    }

    /// Enough triangles for the parallel build, whose sparse node array must close up into
    /// one tree that reaches every node and every primitive exactly once.
    #[test]
    fn parallel_build_leaves_no_gaps() {
        let n = 400;
        let mut p = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let c = Vec3::new(i as f32, j as f32, ((i * 7 + j * 3) % 5) as f32 * 0.1);
                p.extend([c, c + Vec3::X * 0.9, c + Vec3::Y * 0.9]);
            }
        }
        let idx: Vec<u32> = (0..p.len() as u32).collect();
        let count = idx.len() / 3;
        assert!(count >= 2 * PARALLEL_THRESHOLD);
        let bvh = triangles_bvh(p, idx);
        // Walk the tree: every node once, leaves covering the triangle groups in order and
        // the primitives 0..count once each, each primitive inside its leaf's box, each
        // child's box inside its node's
        let mut seen = vec![false; bvh.nodes.len()];
        let mut prim_seen = vec![false; count];
        let mut next_group = 0;
        let mut stack = vec![(bvh.root.expect("a root"), bvh.world_bound())];
        while let Some((c, bounds)) = stack.pop() {
            if c.n_prims > 0 {
                assert_eq!(c.kind, LeafKind::Copied);
                assert_eq!(c.offset as usize, next_group);
                next_group += usize::from(c.n_prims).div_ceil(4);
                let ids = bvh
                    .leaf_groups(c.offset, u32::from(c.n_prims))
                    .iter()
                    .flat_map(|g| g.prim)
                    .take(usize::from(c.n_prims));
                for id in ids {
                    assert!(!std::mem::replace(&mut prim_seen[id as usize], true));
                    let b = bvh.prim(id).world_bound();
                    assert_eq!(bounds.union(&b), bounds);
                }
            } else {
                let i = c.offset as usize;
                assert!(
                    !std::mem::replace(&mut seen[i], true),
                    "node {i} reached twice"
                );
                let children = bvh.nodes[i].children();
                assert!(children.len() >= 2);
                for (child, b) in children.into_iter().rev() {
                    assert_eq!(bounds.union(&b), bounds);
                    stack.push((child, b));
                }
            }
        }
        assert!(prim_seen.iter().all(|&s| s), "primitives in no leaf");
        assert_eq!(next_group, bvh.groups.len());
        assert!(seen.iter().all(|&s| s), "unreachable nodes");
    }

    /// pbrt-v3's traversal of the binary tree, node by node, calling `visit` like
    /// [`Bvh::traverse`].
    fn binary_traverse(bvh: &Bvh, ray: &mut Ray, mut visit: impl FnMut(u32, u32, &mut Ray)) {
        let nodes = &bvh.binary;
        if nodes.is_empty() {
            return;
        }
        let inv_dir = Vec3::ONE / ray.d;
        let neg = [inv_dir.x < 0.0, inv_dir.y < 0.0, inv_dir.z < 0.0];
        let (mut stack, mut current) = (Vec::new(), 0usize);
        loop {
            let node = &nodes[current];
            let b = Bounds3 {
                min: Vec3::from(node.min),
                max: Vec3::from(node.max),
            };
            if box_hit(&b, ray, inv_dir, neg) {
                if node.n_prims > 0 {
                    visit(node.offset, u32::from(node.n_prims), ray);
                } else if neg[node.axis as usize] {
                    stack.push(current + 1);
                    current = node.offset as usize;
                    continue;
                } else {
                    stack.push(node.offset as usize);
                    current += 1;
                    continue;
                }
            }
            match stack.pop() {
                Some(next) => current = next,
                None => return,
            }
        }
    }

    /// The wide traversal visits exactly the leaves pbrt-v3's binary traversal visits, in
    /// the same order, while closest hits shorten the ray; rays include axis-aligned ones
    /// (infinite inverse directions) and ones starting on box planes.
    #[test]
    fn wide_traversal_visits_the_leaves_pbrt_v3_visits() {
        let mut rng = crate::rng::Rng::with_sequence(7);
        let mut f = |lo: f32, hi: f32| lo + (hi - lo) * rng.uniform_f32();
        let mut p = Vec::new();
        for i in 0..3000 {
            let c = Vec3::new(f(-4.0, 4.0), f(-4.0, 4.0), f(-4.0, 4.0)).round();
            if i % 10 == 0 {
                // Box planes on integer coordinates, where rounded ray origins lie
                p.extend([c, c + Vec3::X, c + Vec3::Y]);
                continue;
            }
            let s = f(0.05, 0.6);
            for _ in 0..3 {
                p.push(c + Vec3::new(f(-s, s), f(-s, s), f(-s, s)));
            }
        }
        let idx = (0..p.len() as u32).collect();
        let bvh = triangles_bvh(p, idx);
        let mut compared = 0;
        for k in 0..3000 {
            let o = Vec3::new(f(-6.0, 6.0), f(-6.0, 6.0), f(-6.0, 6.0));
            let o = if k % 4 == 0 { o.round() } else { o };
            let d = if k % 3 == 0 {
                let mut d = Vec3::ZERO;
                d[k % 9 / 3] = if k % 2 == 0 { 1.0 } else { -1.0 };
                d
            } else {
                Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0))
            };
            let ray = Ray::new(o, d);
            // Shorten t_max at each leaf as a closest-hit search would
            let shorten = |first: u32, count: u32, r: &mut Ray, seen: &mut Vec<(u32, u32)>| {
                seen.push((first, count));
                for g in bvh.leaf_groups(first, count) {
                    for lane in 0..4 {
                        let t = WatertightRay::new(r);
                        if let Some((t, _)) = crate::shapes::intersect_watertight_with(
                            g.vertices(lane).map(Vec3::from),
                            &t,
                            r.t_max,
                        ) {
                            r.t_max = t;
                        }
                    }
                }
            };
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let (mut ra, mut rb) = (ray, ray);
            binary_traverse(&bvh, &mut ra, |f, c, r| shorten(f, c, r, &mut a));
            bvh.traverse::<true>(&mut rb, |f, c, _, r| {
                shorten(f, c, r, &mut b);
                false
            });
            assert_eq!(a, b, "ray {k}");
            assert_eq!(ra.t_max, rb.t_max);
            compared += a.len();
        }
        assert!(compared > 3000, "only {compared} leaf visits");
    }

    #[test]
    fn tree_shape_on_a_grid_of_triangles() {
        let n = 200;
        let mut p = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let c = Vec3::new(i as f32, j as f32, 0.0);
                p.extend([c, c + Vec3::X * 0.9, c + Vec3::Y * 0.9]);
            }
        }
        let idx = (0..p.len() as u32).collect();
        let bvh = triangles_bvh(p, idx);
        let (depth, leaves, max_leaf) = stats(&bvh);
        eprintln!(
            "depth {depth} leaves {leaves} max leaf {max_leaf} wide nodes {} groups {}",
            bvh.nodes.len(),
            bvh.groups.len()
        );
        assert!(depth <= STACK_SIZE && max_leaf <= MIN_LEAF_LIMIT);
        assert!(leaves >= (n * n) / MIN_LEAF_LIMIT);
        // Count node visits for a ray straight down
        let mut visits = 0;
        let mut ray = Ray::new(Vec3::new(50.2, 70.2, 1.0), -Vec3::Z);
        bvh.traverse::<true>(&mut ray, |_, count, _, _| {
            visits += count;
            false
        });
        eprintln!("prims tested {visits}");
        assert!(visits <= 16);
    }

    /// A small sphere on a floor of two triangles: three primitives, which the SAH would
    /// keep in one leaf if the sphere cost no more than a triangle. Weighted, it gets a leaf
    /// of its own, so rays that hit the floor far from it never test it.
    /// A whole sphere of `radius` around `center`, without material.
    fn sphere_primitive(center: Vec3, radius: f32) -> Primitive {
        let at = crate::geometry::Transform::translate(center);
        let sphere = crate::shapes::Sphere::new(&at, false, radius, -radius, radius, 360.0);
        Primitive {
            shape: Shape::Sphere(Arc::new(sphere)),
            material: super::NO_MATERIAL,
            area_light: None,
        }
    }

    #[test]
    fn a_sphere_is_kept_out_of_the_leaves_of_triangles() {
        let floor = vec![
            Vec3::new(-5.0, 0.0, -5.0),
            Vec3::new(-5.0, 0.0, 5.0),
            Vec3::new(5.0, 0.0, 5.0),
            Vec3::new(5.0, 0.0, -5.0),
        ];
        let triangles = triangles_bvh(floor, vec![0, 1, 2, 0, 2, 3]);
        let mut prims = triangles.primitives;
        prims.push(sphere_primitive(Vec3::new(-1.0, 0.5, 0.0), 0.5));
        let bvh = Bvh::build(prims, 4);
        let mut sphere_tests = 0;
        for k in 0..10 {
            let target = Vec3::new(2.0 + 0.2 * k as f32, 0.0, 4.0 - 0.7 * k as f32);
            let o = Vec3::new(3.0, 4.0, 0.0);
            let mut ray = Ray::new(o, target - o);
            bvh.traverse::<true>(&mut ray, |first, count, kind, _| {
                if kind == LeafKind::Refs {
                    let refs = &bvh.refs[first as usize..][..count as usize];
                    sphere_tests += refs.iter().filter(|&&id| id == 2).count();
                }
                false
            });
        }
        assert_eq!(sphere_tests, 0);
    }

    #[test]
    fn leaves_do_not_mix_grouped_triangles_with_other_shapes() {
        // A small quad light above a sphere (as in c_mirror_floor): few enough that the SAH
        // would make one leaf of all three, testing the quad's triangles one by one
        let quad = vec![
            Vec3::new(-1.0, 3.2, -1.3),
            Vec3::new(1.0, 3.2, -1.3),
            Vec3::new(1.0, 3.2, 0.7),
            Vec3::new(-1.0, 3.2, 0.7),
        ];
        let mut prims = triangles_bvh(quad, vec![0, 1, 2, 0, 2, 3]).primitives;
        prims.push(sphere_primitive(Vec3::new(0.0, 1.0, 0.0), 1.0));
        let bvh = Bvh::build(prims, 4);
        let leaves: Vec<_> = bvh.binary.iter().filter(|n| n.n_prims > 0).collect();
        let copied = leaves.iter().filter(|n| n.kind == LeafKind::Copied).count();
        assert_eq!(copied, 1, "the quad's two triangles in one grouped leaf");
        for leaf in leaves.iter().filter(|n| n.kind == LeafKind::Refs) {
            let refs = &bvh.refs[leaf.offset as usize..][..leaf.n_prims as usize];
            assert_eq!(refs, [2], "a leaf tested one by one holds the sphere alone");
        }
        // The closest hit is still the nearest of all three
        let mut hits = [0; 3];
        for k in 0..400 {
            let (x, z) = ((k % 20) as f32 * 0.13 - 1.3, (k / 20) as f32 * 0.11 - 1.5);
            let mut ray = Ray::new(Vec3::new(x, -2.0, z), Vec3::new(0.05, 1.0, 0.03));
            let nearest = (0..3)
                .filter_map(|id| Some((bvh.prim(id).intersect_hit(&ray)?.t, id)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let hit = bvh.intersect(&mut ray);
            assert_eq!(hit.map(|h| (ray.t_max, h.prim)), nearest, "ray {k}");
            if let Some((_, id)) = nearest {
                hits[id as usize] += 1;
            }
        }
        assert!(hits.iter().all(|&n| n > 0), "every primitive hit: {hits:?}");
    }

    #[test]
    fn sphere_mesh_visits() {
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
        let bvh = triangles_bvh(p, idx);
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
            bvh.traverse::<true>(&mut ray, |first, count, _, r| {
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

    /// A bumpy grid of `n x n` cells as a mesh with per-vertex normals (and uvs with `uv`).
    fn grid_mesh(n: u32, uv: bool) -> TriangleMesh {
        let mut rng = crate::rng::Rng::new();
        let (mut p, mut normals, mut uvs, mut idx) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for j in 0..=n {
            for i in 0..=n {
                let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
                p.push(Vec3::new(x, 0.05 * rng.uniform_f32(), z));
                normals.push(Vec3::new(
                    rng.uniform_f32() - 0.5,
                    1.0,
                    rng.uniform_f32() - 0.5,
                ));
                uvs.push(glam::Vec2::new(x, z));
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                idx.extend([a, a + 1, a + n + 2, a, a + n + 2, a + n + 1]);
            }
        }
        let uv = uv.then_some(uvs);
        let t = crate::geometry::Transform::IDENTITY;
        TriangleMesh::new(&t, false, idx, p, Some(normals), None, uv)
    }

    /// Leaves kept as vertex indices give every ray the same closest hit, with the same
    /// interaction bit for bit, and the same any-hit answer as leaves of copied vertices;
    /// leaves that mix meshes, or hold other shapes, stay as they were.
    #[test]
    fn indexed_leaves_answer_as_copied_ones() {
        use crate::shapes::{Sphere, Triangle};
        for (max_prims, uv) in [(4, false), (8, true), (20, false)] {
            let meshes = || {
                vec![
                    MeshPrimitive {
                        mesh: Arc::new(grid_mesh(24, uv)),
                        material: 1,
                    },
                    MeshPrimitive {
                        mesh: Arc::new(grid_mesh(3, !uv)),
                        material: 2,
                    },
                ]
            };
            // A loose triangle of the first mesh and a sphere beside the meshes
            let loose = Triangle {
                mesh: meshes()[0].mesh.clone(),
                index: 17,
            };
            let t = crate::geometry::Transform::translate(Vec3::new(0.5, 0.1, 0.5));
            let ball = Arc::new(Sphere::new(&t, false, 0.05, -0.05, 0.05, 360.0));
            let prims = || {
                vec![
                    Primitive {
                        shape: Shape::Triangle(loose.clone()),
                        material: 3,
                        area_light: None,
                    },
                    Primitive {
                        shape: Shape::Sphere(ball.clone()),
                        material: 4,
                        area_light: None,
                    },
                ]
            };
            let copied = Bvh::build_with_layout(prims(), meshes(), max_prims, usize::MAX);
            let indexed = Bvh::build_with_layout(prims(), meshes(), max_prims, 1000);
            assert!(copied.indexed.is_empty());
            assert_eq!(copied.hit_constants.len(), 4 * copied.groups.len());
            // The large mesh's leaves are indexed; the small one, under 1000 triangles, is
            // copied, as are leaves shared by both meshes or with the loose triangle
            assert!(indexed.indexed.len() > 200, "{}", indexed.indexed.len());
            assert!(!indexed.groups.is_empty());
            assert!(indexed.groups.len() < copied.groups.len());
            let mut rng = crate::rng::Rng::new();
            let mut u = || rng.uniform_f32();
            let (mut hits, mut indexed_hits, mut materials_hit) = (0, 0, 0u32);
            for k in 0..4000 {
                let o = Vec3::new(1.4 * u() - 0.2, 0.3 + u(), 1.4 * u() - 0.2);
                let target = Vec3::new(u(), 0.05 * u(), u());
                let mut ray = Ray::new(o, target - o);
                if k % 3 == 0 {
                    // Straight down onto a grid line: edges shared by two triangles, where
                    // edge functions of exactly zero send the lanes to the f64 test
                    let line = |v: f32| (v * 24.0).round() / 24.0;
                    let (x, z) = (u(), u());
                    let o = if k % 2 == 0 {
                        Vec3::new(line(x), 1.0, z)
                    } else {
                        Vec3::new(line(x), 1.0, line(z))
                    };
                    ray = Ray::new(o, -Vec3::Y);
                }
                if k % 4 == 0 {
                    ray.t_max = 2.0 * u();
                }
                let (mut r1, mut r2) = (ray, ray);
                let a = copied.intersect(&mut r1);
                let b = indexed.intersect(&mut r2);
                assert_eq!(r1.t_max.to_bits(), r2.t_max.to_bits());
                assert_eq!(a, b);
                // Lean: the copied groups' interactions come from their hit constants, the
                // indexed ones' are computed at the hit
                let (mut r1, mut r2) = (ray, ray);
                assert_eq!(
                    copied.intersect_with(&mut r1, true),
                    indexed.intersect_with(&mut r2, true)
                );
                assert_eq!(copied.intersect_p(&ray), indexed.intersect_p(&ray));
                if let Some(si) = b {
                    hits += 1;
                    let first = indexed.mesh_first[0];
                    indexed_hits += usize::from((first..first + 1152).contains(&si.prim));
                    assert_eq!(copied.material(si.prim), indexed.material(si.prim));
                    // The hit carries its primitive's material
                    assert_eq!(si.material, indexed.material(si.prim));
                    materials_hit |= 1 << si.material;
                }
            }
            assert!(
                indexed_hits > 1000,
                "{hits} hits, {indexed_hits} on the large mesh"
            );
            // (The loose triangle, material 3, is a copy of the first mesh's triangle 17,
            // which is reached first and keeps the hits)
            assert_eq!(
                materials_hit, 0b10110,
                "the meshes' and the sphere's materials hit"
            );
        }
    }

    /// Giving the records of finished subtrees back changes nothing: the tree and the leaf
    /// order are those of a build that keeps them (so no released record is read again).
    #[test]
    fn released_records_are_never_read_again() {
        let mut rng = crate::rng::Rng::new();
        let records: Vec<PrimInfo> = (0..150_000u32)
            .map(|index| {
                let c = 100.0 * Vec3::new(rng.uniform_f32(), rng.uniform_f32(), rng.uniform_f32());
                let b = Bounds3 {
                    min: c,
                    max: c + Vec3::splat(rng.uniform_f32()),
                };
                PrimInfo { bounds: b, index }
            })
            .collect();
        assert!(page_size() > 0 || !cfg!(unix));
        let built = |page: usize| {
            let mut info = records.clone();
            let mut order = vec![0u32; info.len()];
            let mut room = SparseNodes::new(2 * info.len() - 1);
            let sparse = room.nodes();
            let build = Build {
                max_prims: 8,
                costly: &[],
                page,
            };
            let count = build.recursive(&mut info, &mut order, 0, 0, sparse, 0);
            let mut nodes = Vec::with_capacity(count);
            close_gaps(sparse, 0, &mut nodes);
            let nodes: Vec<_> = nodes
                .iter()
                .map(|n| (n.min, n.max, n.offset, n.n_prims, n.axis))
                .collect();
            (nodes, order)
        };
        let kept = built(0);
        assert!(kept.0.len() > 20_000);
        assert_eq!(built(page_size()), kept);
    }
}
