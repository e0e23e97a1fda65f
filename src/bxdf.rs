//! Reflection models: pbrt-v3's BxDFs (Lambertian, Oren-Nayar, specular reflection and
//! transmission), the Fresnel terms (`fr_dielectric`, `fr_conductor`, no-op) and the BSDF that
//! holds them in a shading frame.
//!
//! STUB: the signatures are the contract; bodies are being written.
#![allow(unused_variables, dead_code)]

use glam::{Vec2, Vec3};

use crate::interaction::SurfaceInteraction;
use crate::spectrum::Spectrum;

/// pbrt-v3's `BxDFType` bit set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BxdfType(pub u8);

impl BxdfType {
    pub const REFLECTION: BxdfType = BxdfType(1);
    pub const TRANSMISSION: BxdfType = BxdfType(2);
    pub const DIFFUSE: BxdfType = BxdfType(4);
    pub const GLOSSY: BxdfType = BxdfType(8);
    pub const SPECULAR: BxdfType = BxdfType(16);
    pub const ALL: BxdfType = BxdfType(31);

    /// Whether every bit of `other` is set in `self`.
    pub fn contains(self, other: BxdfType) -> bool {
        self.0 & other.0 == other.0
    }
}

impl std::ops::BitOr for BxdfType {
    type Output = BxdfType;
    fn bitor(self, o: BxdfType) -> BxdfType {
        BxdfType(self.0 | o.0)
    }
}

/// Whether radiance (camera paths) or importance (light paths) is being transported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

/// Fresnel reflectance of a dielectric interface for unpolarized light.
pub fn fr_dielectric(cos_theta_i: f32, eta_i: f32, eta_t: f32) -> f32 {
    todo!()
}

/// Fresnel reflectance of a conductor with complex index `eta + i k`, per channel.
pub fn fr_conductor(cos_theta_i: f32, eta_i: Spectrum, eta_t: Spectrum, k: Spectrum) -> Spectrum {
    todo!()
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fresnel {
    Dielectric {
        eta_i: f32,
        eta_t: f32,
    },
    Conductor {
        eta_i: Spectrum,
        eta_t: Spectrum,
        k: Spectrum,
    },
    NoOp,
}

impl Fresnel {
    pub fn evaluate(&self, cos_theta_i: f32) -> Spectrum {
        todo!()
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bxdf {
    Lambertian {
        r: Spectrum,
    },
    /// `a` and `b` precomputed from sigma as pbrt-v3 does.
    OrenNayar {
        r: Spectrum,
        a: f32,
        b: f32,
    },
    SpecularReflection {
        r: Spectrum,
        fresnel: Fresnel,
    },
    SpecularTransmission {
        t: Spectrum,
        eta_a: f32,
        eta_b: f32,
        mode: TransportMode,
    },
}

/// A sampled direction from [`Bxdf::sample_f`] or [`Bsdf::sample_f`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub f: Spectrum,
    pub pdf: f32,
    pub sampled_type: BxdfType,
}

impl Bxdf {
    /// Oren-Nayar with `sigma` in degrees.
    pub fn oren_nayar(r: Spectrum, sigma_deg: f32) -> Bxdf {
        todo!()
    }

    pub fn bxdf_type(&self) -> BxdfType {
        todo!()
    }

    /// Value for the local-frame directions (z is the normal).
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Spectrum {
        todo!()
    }

    /// Samples an incident direction in the local frame (cosine-weighted for diffuse lobes).
    pub fn sample_f(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        todo!()
    }

    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        todo!()
    }
}

/// pbrt-v3's `BSDF`: up to [`Bsdf::MAX_BXDFS`] BxDFs in the shading frame of a point.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    pub eta: f32,
    pub ns: Vec3,
    pub ng: Vec3,
    pub ss: Vec3,
    pub ts: Vec3,
    bxdfs: [Option<Bxdf>; Bsdf::MAX_BXDFS],
    count: usize,
}

impl Bsdf {
    pub const MAX_BXDFS: usize = 2;

    /// An empty BSDF in the shading frame of `si` (`ss = normalize(shading.dpdu)`,
    /// `ts = ns x ss`); never NaN even for degenerate frames.
    pub fn new(si: &SurfaceInteraction, eta: f32) -> Bsdf {
        todo!()
    }

    pub fn add(&mut self, b: Bxdf) {
        todo!()
    }

    pub fn num_components(&self, flags: BxdfType) -> usize {
        todo!()
    }

    pub fn world_to_local(&self, v: Vec3) -> Vec3 {
        todo!()
    }

    pub fn local_to_world(&self, v: Vec3) -> Vec3 {
        todo!()
    }

    /// pbrt-v3 `BSDF::f`: reflection or transmission lobes chosen by the geometric normal.
    pub fn f(&self, wo_world: Vec3, wi_world: Vec3, flags: BxdfType) -> Spectrum {
        todo!()
    }

    /// pbrt-v3 `BSDF::Sample_f`: picks a matching component with `u.x`, remaps it, samples.
    pub fn sample_f(&self, wo_world: Vec3, u: Vec2, flags: BxdfType) -> Option<BsdfSample> {
        todo!()
    }

    pub fn pdf(&self, wo_world: Vec3, wi_world: Vec3, flags: BxdfType) -> f32 {
        todo!()
    }
}
