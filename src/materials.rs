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
    ///
    /// Always inlined: returned from a call, the BSDF is copied out of the callee's frame,
    /// and the copy's wide loads of it, just stored in pieces, wait for the stores. (Left to
    /// itself, the profile-guided build inlines it or not depending on the profile; the
    /// builds that did not took 2-4% longer on c_mirror_floor.)
    #[must_use]
    #[inline(always)]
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

    /// Whether the BSDF depends on the hit's `(u, v)` or on `dndu`/`dndv` (textures, bump
    /// maps). None does: every parameter is a constant.
    #[must_use]
    pub fn reads_uv(&self) -> bool {
        match *self {
            Material::Matte { .. } | Material::Mirror { .. } | Material::Glass { .. } => false,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bxdf::{Bxdf, BxdfType};
    use glam::{Vec2, Vec3};

    fn hit() -> SurfaceInteraction {
        SurfaceInteraction::new(
            Vec3::ZERO,
            Vec3::ZERO,
            Vec2::ZERO,
            Vec3::Z,
            Vec3::X,
            Vec3::Y,
            Vec3::ZERO,
            Vec3::ZERO,
            0.0,
            false,
        )
    }

    #[test]
    fn matte_with_black_kd_has_no_components() {
        let m = Material::Matte {
            kd: Vec3::ZERO,
            sigma: 0.0,
        };
        let bsdf = m.compute_bsdf(&hit(), TransportMode::Radiance);
        assert_eq!(bsdf.num_components(BxdfType::ALL), 0);
        assert!(!m.has_specular());
        // Negative reflectance clamps to black too
        let neg = Material::Matte {
            kd: Vec3::splat(-1.0),
            sigma: 10.0,
        };
        assert_eq!(
            neg.compute_bsdf(&hit(), TransportMode::Radiance)
                .num_components(BxdfType::ALL),
            0
        );
    }

    #[test]
    fn matte_lambertian_or_oren_nayar_by_sigma() {
        let kd = Vec3::new(0.5, -0.2, 0.25);
        let lam = Material::Matte { kd, sigma: 0.0 }.compute_bsdf(&hit(), TransportMode::Radiance);
        let lobes: Vec<_> = lam.bxdfs().copied().collect();
        assert_eq!(
            lobes,
            vec![Bxdf::Lambertian {
                r: Vec3::new(0.5, 0.0, 0.25)
            }]
        );
        let on = Material::Matte { kd, sigma: 120.0 }.compute_bsdf(&hit(), TransportMode::Radiance);
        let lobes: Vec<_> = on.bxdfs().copied().collect();
        // sigma clamps to 90 degrees
        assert_eq!(
            lobes,
            vec![Bxdf::oren_nayar(Vec3::new(0.5, 0.0, 0.25), 90.0)]
        );
        assert_eq!(on.eta, 1.0);
    }

    #[test]
    fn mirror_is_specular_reflection_without_fresnel() {
        let m = Material::Mirror {
            kr: Vec3::splat(0.9),
        };
        assert!(m.has_specular());
        let bsdf = m.compute_bsdf(&hit(), TransportMode::Radiance);
        assert_eq!(
            bsdf.bxdfs().copied().collect::<Vec<_>>(),
            vec![Bxdf::SpecularReflection {
                r: Vec3::splat(0.9),
                fresnel: Fresnel::NoOp
            }]
        );
        let black = Material::Mirror { kr: Vec3::ZERO };
        assert!(!black.has_specular());
        assert_eq!(
            black
                .compute_bsdf(&hit(), TransportMode::Radiance)
                .num_components(BxdfType::ALL),
            0
        );
    }

    #[test]
    fn glass_has_both_lobes() {
        let m = Material::Glass {
            kr: Vec3::ONE,
            kt: Vec3::ONE,
            eta: 1.5,
        };
        assert!(m.has_specular());
        let bsdf = m.compute_bsdf(&hit(), TransportMode::Importance);
        assert_eq!(bsdf.eta, 1.5);
        assert_eq!(
            bsdf.bxdfs().copied().collect::<Vec<_>>(),
            vec![
                Bxdf::SpecularReflection {
                    r: Vec3::ONE,
                    fresnel: Fresnel::Dielectric {
                        eta_i: 1.0,
                        eta_t: 1.5
                    }
                },
                Bxdf::SpecularTransmission {
                    t: Vec3::ONE,
                    eta_a: 1.0,
                    eta_b: 1.5,
                    mode: TransportMode::Importance
                }
            ]
        );
        assert_eq!(
            bsdf.num_components(BxdfType::REFLECTION | BxdfType::SPECULAR),
            1
        );
        assert_eq!(
            bsdf.num_components(BxdfType::TRANSMISSION | BxdfType::SPECULAR),
            1
        );
        // Each lobe only when its colour is non-black
        let only_t = Material::Glass {
            kr: Vec3::ZERO,
            kt: Vec3::ONE,
            eta: 1.5,
        }
        .compute_bsdf(&hit(), TransportMode::Radiance);
        assert_eq!(only_t.num_components(BxdfType::ALL), 1);
        assert_eq!(
            only_t.num_components(BxdfType::TRANSMISSION | BxdfType::SPECULAR),
            1
        );
        let none = Material::Glass {
            kr: Vec3::ZERO,
            kt: Vec3::ZERO,
            eta: 1.5,
        };
        assert!(!none.has_specular());
        assert_eq!(
            none.compute_bsdf(&hit(), TransportMode::Radiance)
                .num_components(BxdfType::ALL),
            0
        );
    }
}
