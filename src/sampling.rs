//! Sample warping, as pbrt-v3's core/sampling: disks, hemispheres, spheres, cones, triangles.
//!
//! STUB: the signatures are the contract; bodies are being written.
#![allow(unused_variables, dead_code)]

use glam::{Vec2, Vec3};

pub fn concentric_sample_disk(u: Vec2) -> Vec2 {
    todo!()
}
pub fn cosine_sample_hemisphere(u: Vec2) -> Vec3 {
    todo!()
}
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    todo!()
}
pub fn uniform_sample_hemisphere(u: Vec2) -> Vec3 {
    todo!()
}
pub fn uniform_hemisphere_pdf() -> f32 {
    todo!()
}
pub fn uniform_sample_sphere(u: Vec2) -> Vec3 {
    todo!()
}
pub fn uniform_sphere_pdf() -> f32 {
    todo!()
}
pub fn uniform_sample_cone(u: Vec2, cos_theta_max: f32) -> Vec3 {
    todo!()
}
pub fn uniform_cone_pdf(cos_theta_max: f32) -> f32 {
    todo!()
}
/// Barycentrics `(b0, b1)` uniform over a triangle.
pub fn uniform_sample_triangle(u: Vec2) -> Vec2 {
    todo!()
}
pub fn power_heuristic(nf: i32, f_pdf: f32, ng: i32, g_pdf: f32) -> f32 {
    todo!()
}
