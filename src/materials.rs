//! Materials: `Material "matte" "rgb Kd" [..] "float sigma" [..]`, `Material "mirror" "rgb Kr" [..]`,
//! `Material "glass" "rgb Kr" [..] "rgb Kt" [..] "float eta" [1.5]`, each making a [`Bsdf`] at a hit
//! as pbrt-v3's `ComputeScatteringFunctions` does (with `allowMultipleLobes = false`, as
//! Whitted calls it).
//!
//! Reflectances are clamped to be non-negative and a black reflectance adds no lobe, so a
//! `Material "matte" "rgb Kd" [0 0 0]` gives a BSDF with no components.

use crate::bxdf::{Bsdf, Bxdf, Fresnel, TransportMode};
use crate::interaction::SurfaceInteraction;
use crate::spectrum::{is_black, Spectrum};

/// Every material pbrt-rs renders, with its parameters already evaluated (no textures).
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
    /// Smooth dielectric: `eta` is the index inside, the outside is 1.
    Glass {
        kr: Spectrum,
        kt: Spectrum,
        eta: f32,
    },
}

/// pbrt-v3's `Spectrum::Clamp()`: negative channels become zero.
#[inline]
fn clamp_spectrum(s: Spectrum) -> Spectrum {
    s.max(Spectrum::ZERO)
}

impl Material {
    /// The BSDF at `si`, in `si`'s shading frame.
    #[must_use]
    pub fn compute_bsdf(&self, si: &SurfaceInteraction, mode: TransportMode) -> Bsdf {
        match *self {
            Material::Matte { kd, sigma } => {
                let mut bsdf = Bsdf::new(si, 1.0);
                let r = clamp_spectrum(kd);
                let sigma = sigma.clamp(0.0, 90.0);
                if !is_black(r) {
                    if sigma == 0.0 {
                        bsdf.add(Bxdf::Lambertian { r });
                    } else {
                        bsdf.add(Bxdf::oren_nayar(r, sigma));
                    }
                }
                bsdf
            }
            Material::Mirror { kr } => {
                let mut bsdf = Bsdf::new(si, 1.0);
                let r = clamp_spectrum(kr);
                if !is_black(r) {
                    bsdf.add(Bxdf::SpecularReflection {
                        r,
                        fresnel: Fresnel::NoOp,
                    });
                }
                bsdf
            }
            Material::Glass { kr, kt, eta } => {
                let mut bsdf = Bsdf::new(si, eta);
                let r = clamp_spectrum(kr);
                let t = clamp_spectrum(kt);
                // Separate specular lobes, as with allowMultipleLobes = false
                if !is_black(r) {
                    bsdf.add(Bxdf::SpecularReflection {
                        r,
                        fresnel: Fresnel::Dielectric {
                            eta_i: 1.0,
                            eta_t: eta,
                        },
                    });
                }
                if !is_black(t) {
                    bsdf.add(Bxdf::SpecularTransmission {
                        t,
                        eta_a: 1.0,
                        eta_b: eta,
                        mode,
                    });
                }
                bsdf
            }
        }
    }

    /// Whether the material has any specular lobe (Whitted must recurse).
    #[must_use]
    pub fn has_specular(&self) -> bool {
        match *self {
            Material::Matte { .. } => false,
            Material::Mirror { kr } => !is_black(clamp_spectrum(kr)),
            Material::Glass { kr, kt, .. } => {
                !is_black(clamp_spectrum(kr)) || !is_black(clamp_spectrum(kt))
            }
        }
    }
}
