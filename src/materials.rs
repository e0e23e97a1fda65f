//! Materials: `Material "matte" "rgb Kd" [..] "float sigma" [..]`, `Material "mirror" "rgb Kr" [..]`,
//! `Material "glass" "rgb Kr" [..] "rgb Kt" [..] "float eta" [1.5]`, each making a [`Bsdf`] at a hit
//! as pbrt-v3's `ComputeScatteringFunctions` does (with `allowMultipleLobes = false`, as
//! Whitted calls it).
//!
//! STUB: the signatures are the contract; bodies are being written.
#![allow(unused_variables, dead_code)]

use crate::bxdf::{Bsdf, TransportMode};
use crate::interaction::SurfaceInteraction;
use crate::spectrum::Spectrum;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// `sigma` in degrees; 0 is Lambertian.
    Matte {
        kd: Spectrum,
        sigma: f32,
    },
    Mirror {
        kr: Spectrum,
    },
    Glass {
        kr: Spectrum,
        kt: Spectrum,
        eta: f32,
    },
}

impl Material {
    pub fn compute_bsdf(&self, si: &SurfaceInteraction, mode: TransportMode) -> Bsdf {
        todo!()
    }

    /// Whether the material has any specular lobe (Whitted must recurse).
    pub fn has_specular(&self) -> bool {
        todo!()
    }
}
