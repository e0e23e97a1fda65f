//! pbrt-rs: renders pbrt-v3 scene files with pbrt-v3's Whitted integrator.
//!
//! Data flows one way: the `pbrt-parser` crate reads the scene text and calls the
//! [`api::SceneBuilder`] for each directive; the builder turns directives into a [`scene::Scene`]
//! (shapes in a BVH, lights, camera, sampler, film); [`integrator`] renders it.

pub mod api;
pub mod bench;
pub mod bvh;
pub mod bxdf;
pub mod camera;
pub mod film;
pub mod filters;
pub mod geometry;
pub mod imageio;
pub mod imgdiff;
pub mod integrator;
pub mod interaction;
pub mod lights;
pub mod lowdiscrepancy;
pub mod materials;
pub mod mesh_io;
pub mod occluders;
pub mod rng;
pub mod samplers;
pub mod sampling;
pub mod scene;
pub mod shapes;
pub mod skip;
pub mod spectrum;
