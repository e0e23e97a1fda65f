//! Lights: `LightSource "point"`, `"spot"`, `"distant"` and `AreaLightSource "diffuse"`, with
//! pbrt-v3's Light interface (`sample_li`, `pdf_li`, `power`, `le`, `sample_le`, `pdf_le`)
//! and the [`VisibilityTester`] that shadow rays go through.
//!
//! STUB: the signatures are the contract; bodies are being written.
#![allow(unused_variables, dead_code)]

use glam::{Vec2, Vec3};

use crate::bvh::Bvh;
use crate::geometry::{Bounds3, Ray, Transform};
use crate::interaction::Interaction;
use crate::shapes::Shape;
use crate::spectrum::Spectrum;

/// pbrt-v3's `LightFlags` bit set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightFlags(pub u8);

impl LightFlags {
    pub const DELTA_POSITION: LightFlags = LightFlags(1);
    pub const DELTA_DIRECTION: LightFlags = LightFlags(2);
    pub const AREA: LightFlags = LightFlags(4);
    pub const INFINITE: LightFlags = LightFlags(8);
}

/// Whether a light with these flags is described by a delta distribution.
pub fn is_delta_light(flags: LightFlags) -> bool {
    flags.0 & (LightFlags::DELTA_POSITION.0 | LightFlags::DELTA_DIRECTION.0) != 0
}

/// The two end points of a shadow ray.
#[derive(Clone, Copy, Debug)]
pub struct VisibilityTester {
    pub p0: Interaction,
    pub p1: Interaction,
}

impl VisibilityTester {
    /// Whether nothing in `bvh` blocks the segment (`p0.spawn_ray_to(p1)`).
    pub fn unoccluded(&self, bvh: &Bvh) -> bool {
        todo!()
    }
}

#[derive(Clone, Copy, Debug)]
pub struct LightLiSample {
    pub li: Spectrum,
    pub wi: Vec3,
    pub pdf: f32,
    pub vis: VisibilityTester,
}

#[derive(Clone, Copy, Debug)]
pub struct LightLeSample {
    pub le: Spectrum,
    pub ray: Ray,
    pub n_light: Vec3,
    pub pdf_pos: f32,
    pub pdf_dir: f32,
}

#[derive(Clone, Debug)]
pub struct PointLight {
    pub p_light: Vec3,
    pub intensity: Spectrum,
}

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub p_light: Vec3,
    pub light_to_world: Transform,
    pub intensity: Spectrum,
    pub cos_total_width: f32,
    pub cos_falloff_start: f32,
}

#[derive(Clone, Debug)]
pub struct DistantLight {
    pub l: Spectrum,
    /// Direction towards the light, world space, normalized.
    pub w_light: Vec3,
    pub world_center: Vec3,
    pub world_radius: f32,
}

#[derive(Clone, Debug)]
pub struct DiffuseAreaLight {
    pub l_emit: Spectrum,
    pub shape: Shape,
    pub two_sided: bool,
    pub area: f32,
}

#[derive(Clone, Debug)]
pub enum Light {
    Point(PointLight),
    Spot(SpotLight),
    Distant(DistantLight),
    DiffuseArea(DiffuseAreaLight),
}

impl PointLight {
    /// A point light at the origin of `light_to_world` (pbrt-v3 applies `Translate(from)` to the
    /// current transform before this).
    pub fn new(light_to_world: &Transform, intensity: Spectrum) -> PointLight {
        todo!()
    }
}

impl SpotLight {
    /// pbrt-v3's `CreateSpotLight` geometry: `light_to_world` is the current transform times
    /// the frame looking from `from` to `to`; angles in degrees.
    pub fn new(
        light_to_world: &Transform,
        intensity: Spectrum,
        from: Vec3,
        to: Vec3,
        cone_angle: f32,
        cone_delta: f32,
    ) -> SpotLight {
        todo!()
    }
}

impl DistantLight {
    /// `w` is `from - to` in light space; `light_to_world` orients it.
    pub fn new(light_to_world: &Transform, l: Spectrum, w: Vec3) -> DistantLight {
        todo!()
    }
}

impl DiffuseAreaLight {
    pub fn new(l_emit: Spectrum, shape: Shape, two_sided: bool) -> DiffuseAreaLight {
        todo!()
    }

    /// Emitted radiance leaving point `it` (with its surface normal) in direction `w`.
    pub fn l(&self, it: &Interaction, w: Vec3) -> Spectrum {
        todo!()
    }
}

impl Light {
    pub fn flags(&self) -> LightFlags {
        todo!()
    }

    pub fn is_delta(&self) -> bool {
        is_delta_light(self.flags())
    }

    /// Called once the scene bounds are known (the distant light needs them).
    pub fn preprocess(&mut self, world_bound: &Bounds3) {
        todo!()
    }

    /// Incident radiance at `reference` from a sampled point of the light.
    pub fn sample_li(&self, reference: &Interaction, u: Vec2) -> Option<LightLiSample> {
        todo!()
    }

    pub fn pdf_li(&self, reference: &Interaction, wi: Vec3) -> f32 {
        todo!()
    }

    pub fn power(&self) -> Spectrum {
        todo!()
    }

    /// Radiance carried by a ray that escapes the scene (infinite lights only; zero here).
    pub fn le(&self, ray: &Ray) -> Spectrum {
        todo!()
    }

    pub fn sample_le(&self, u1: Vec2, u2: Vec2, time: f32) -> Option<LightLeSample> {
        todo!()
    }

    /// `(pdf_pos, pdf_dir)` of emitting `ray` from a point with normal `n_light`.
    pub fn pdf_le(&self, ray: &Ray, n_light: Vec3) -> (f32, f32) {
        todo!()
    }
}
