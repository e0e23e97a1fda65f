//! pbrt-v3's bounding volume hierarchy (`Accelerator "bvh"`): SAH build, flattened into a
//! depth-first array for traversal; closest-hit and any-hit queries.
//!
//! STUB: the signatures are the contract; bodies are being written.
#![allow(unused_variables, dead_code)]

use crate::geometry::{Bounds3, Ray};
use crate::interaction::SurfaceInteraction;
use crate::shapes::Shape;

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

#[derive(Debug, Default)]
pub struct Bvh {
    pub primitives: Vec<Primitive>,
}

impl Bvh {
    /// SAH build with at most `max_prims_in_node` primitives per leaf (pbrt-v3 default 4).
    pub fn build(primitives: Vec<Primitive>, max_prims_in_node: usize) -> Bvh {
        todo!()
    }

    pub fn world_bound(&self) -> Bounds3 {
        todo!()
    }

    /// Closest hit; on a hit `ray.t_max` becomes its distance and `SurfaceInteraction::prim`
    /// indexes [`Bvh::primitives`].
    pub fn intersect(&self, ray: &mut Ray) -> Option<SurfaceInteraction> {
        todo!()
    }

    /// Whether anything is hit with `t` in `(0, ray.t_max)`; stops at the first hit.
    pub fn intersect_p(&self, ray: &Ray) -> bool {
        todo!()
    }
}
