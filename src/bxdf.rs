//! Reflection models: pbrt-v3's BxDFs (Lambertian, Oren-Nayar, specular reflection and
//! transmission), the Fresnel terms (`fr_dielectric`, `fr_conductor`, no-op) and the BSDF that
//! holds them in a shading frame.
//!
//! Materials build these at every hit: `Material "matte" "rgb Kd" [.5 .5 .5]` gives a
//! [`Bxdf::Lambertian`] (or [`Bxdf::OrenNayar`] with `"float sigma" [20]`),
//! `Material "mirror"` a [`Bxdf::SpecularReflection`] with [`Fresnel::NoOp`], and
//! `Material "glass" "float index" [1.5]` a dielectric [`Bxdf::SpecularReflection`] plus a
//! [`Bxdf::SpecularTransmission`].
//!
//! Directions passed to [`Bxdf`] methods are in the local shading frame, where the shading
//! normal is `+z`; [`Bsdf`] converts from and to world space. As in pbrt-v3, `wo` and `wi`
//! both point away from the surface.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3, Vec3A};

use crate::geometry::coordinate_system;
use crate::interaction::SurfaceInteraction;
use crate::rng::below_one;
use crate::sampling::cosine_sample_hemisphere;
use crate::spectrum::{is_black, Spectrum};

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
    /// No bit set.
    pub const NONE: BxdfType = BxdfType(0);

    /// Whether every bit of `other` is set in `self`.
    #[must_use]
    pub fn contains(self, other: BxdfType) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether `self` and `other` share any bit.
    #[must_use]
    pub fn intersects(self, other: BxdfType) -> bool {
        self.0 & other.0 != 0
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

// Local-frame trigonometry, as in pbrt-v3's reflection.h.

#[inline]
fn abs_cos_theta(w: Vec3) -> f32 {
    w.z.abs()
}

#[inline]
fn sin_theta(w: Vec3) -> f32 {
    (1.0 - w.z * w.z).max(0.0).sqrt()
}

#[inline]
fn cos_phi(w: Vec3) -> f32 {
    let s = sin_theta(w);
    if s == 0.0 {
        1.0
    } else {
        (w.x / s).clamp(-1.0, 1.0)
    }
}

#[inline]
fn sin_phi(w: Vec3) -> f32 {
    let s = sin_theta(w);
    if s == 0.0 {
        0.0
    } else {
        (w.y / s).clamp(-1.0, 1.0)
    }
}

#[inline]
fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}

/// Refraction of `wi` through the interface with normal `n` (on `wi`'s side) and relative
/// index `eta = eta_i / eta_t`; `None` on total internal reflection.
#[must_use]
pub fn refract(wi: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    // Compute cos(theta_t) with Snell's law
    let cos_theta_i = n.dot(wi);
    let sin2_theta_i = (1.0 - cos_theta_i * cos_theta_i).max(0.0);
    let sin2_theta_t = eta * eta * sin2_theta_i;
    // Total internal reflection
    if sin2_theta_t >= 1.0 {
        return None;
    }
    let cos_theta_t = (1.0 - sin2_theta_t).sqrt();
    Some(eta * -wi + (eta * cos_theta_i - cos_theta_t) * n)
}

/// Fresnel reflectance of a dielectric interface for unpolarized light.
///
/// `cos_theta_i` is measured on the `eta_i` side; a negative cosine means the light arrives
/// from the `eta_t` side and the indices are swapped. Returns 1 under total internal reflection.
#[must_use]
pub fn fr_dielectric(cos_theta_i: f32, eta_i: f32, eta_t: f32) -> f32 {
    let mut cos_i = cos_theta_i.clamp(-1.0, 1.0);
    let (mut e_i, mut e_t) = (eta_i, eta_t);
    // Swap the indices when leaving the medium
    if cos_i <= 0.0 {
        std::mem::swap(&mut e_i, &mut e_t);
        cos_i = cos_i.abs();
    }
    // Snell's law for the transmitted angle
    let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
    let sin_t = e_i / e_t * sin_i;
    if sin_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t * sin_t).max(0.0).sqrt();
    let r_parl = (e_t * cos_i - e_i * cos_t) / (e_t * cos_i + e_i * cos_t);
    let r_perp = (e_i * cos_i - e_t * cos_t) / (e_i * cos_i + e_t * cos_t);
    (r_parl * r_parl + r_perp * r_perp) / 2.0
}

/// Fresnel reflectance of a conductor with complex index `eta + i k`, per channel.
#[must_use]
pub fn fr_conductor(cos_theta_i: f32, eta_i: Spectrum, eta_t: Spectrum, k: Spectrum) -> Spectrum {
    let cos_i = cos_theta_i.clamp(-1.0, 1.0);
    let eta = eta_t / eta_i;
    let eta_k = k / eta_i;
    let cos2 = cos_i * cos_i;
    let sin2 = 1.0 - cos2;
    let eta2 = eta * eta;
    let eta_k2 = eta_k * eta_k;

    let t0 = eta2 - eta_k2 - Vec3::splat(sin2);
    let a2_plus_b2 = sqrt_clamped(t0 * t0 + 4.0 * eta2 * eta_k2);
    let t1 = a2_plus_b2 + Vec3::splat(cos2);
    let a = sqrt_clamped(0.5 * (a2_plus_b2 + t0));
    let t2 = 2.0 * cos_i * a;
    let rs = (t1 - t2) / (t1 + t2);

    let t3 = cos2 * a2_plus_b2 + Vec3::splat(sin2 * sin2);
    let t4 = t2 * sin2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    0.5 * (rp + rs)
}

/// Per-channel square root of `max(v, 0)`.
#[inline]
fn sqrt_clamped(v: Vec3) -> Vec3 {
    let v = v.max(Vec3::ZERO);
    Vec3::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt())
}

/// The Fresnel term of a specular reflection.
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
    /// Reflects everything (`Material "mirror"`).
    NoOp,
}

impl Fresnel {
    /// Fraction of light reflected at an incident angle with cosine `cos_theta_i`.
    #[must_use]
    pub fn evaluate(&self, cos_theta_i: f32) -> Spectrum {
        match *self {
            Fresnel::Dielectric { eta_i, eta_t } => {
                Vec3::splat(fr_dielectric(cos_theta_i, eta_i, eta_t))
            }
            Fresnel::Conductor { eta_i, eta_t, k } => {
                fr_conductor(cos_theta_i.abs(), eta_i, eta_t, k)
            }
            Fresnel::NoOp => Vec3::ONE,
        }
    }
}

/// One scattering lobe.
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
    /// Transmission between a medium of index `eta_a` (on the `+z` side) and `eta_b`.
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
    /// Oren-Nayar with `sigma` in degrees (the standard deviation of the facet angle).
    #[must_use]
    pub fn oren_nayar(r: Spectrum, sigma_deg: f32) -> Bxdf {
        let sigma = sigma_deg.to_radians();
        let sigma2 = sigma * sigma;
        let a = 1.0 - sigma2 / (2.0 * (sigma2 + 0.33));
        let b = 0.45 * sigma2 / (sigma2 + 0.09);
        Bxdf::OrenNayar { r, a, b }
    }

    /// The lobe's kind (reflection or transmission, diffuse or specular).
    #[must_use]
    pub fn bxdf_type(&self) -> BxdfType {
        match self {
            Bxdf::Lambertian { .. } | Bxdf::OrenNayar { .. } => {
                BxdfType::REFLECTION | BxdfType::DIFFUSE
            }
            Bxdf::SpecularReflection { .. } => BxdfType::REFLECTION | BxdfType::SPECULAR,
            Bxdf::SpecularTransmission { .. } => BxdfType::TRANSMISSION | BxdfType::SPECULAR,
        }
    }

    /// Value for the local-frame directions (z is the normal); zero for specular lobes,
    /// which are delta distributions reached only through [`Bxdf::sample_f`].
    #[must_use]
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Spectrum {
        match *self {
            Bxdf::Lambertian { r } => r * FRAC_1_PI,
            Bxdf::OrenNayar { r, a, b } => {
                let sin_theta_i = sin_theta(wi);
                let sin_theta_o = sin_theta(wo);
                // Cosine of the azimuth difference, clamped to the forward half
                let max_cos = if sin_theta_i > 1e-4 && sin_theta_o > 1e-4 {
                    let d_cos = cos_phi(wi) * cos_phi(wo) + sin_phi(wi) * sin_phi(wo);
                    d_cos.max(0.0)
                } else {
                    0.0
                };
                // sin(alpha) and tan(beta) from the larger and smaller polar angles
                let (sin_alpha, tan_beta) = if abs_cos_theta(wi) > abs_cos_theta(wo) {
                    (sin_theta_o, sin_theta_i / abs_cos_theta(wi))
                } else {
                    (sin_theta_i, sin_theta_o / abs_cos_theta(wo))
                };
                r * FRAC_1_PI * (a + b * max_cos * sin_alpha * tan_beta)
            }
            Bxdf::SpecularReflection { .. } | Bxdf::SpecularTransmission { .. } => Vec3::ZERO,
        }
    }

    /// Samples an incident direction in the local frame (cosine-weighted for diffuse lobes,
    /// the single delta direction for specular ones). `None` when nothing can be sampled
    /// (zero pdf, total internal reflection, grazing `wo`).
    #[must_use]
    pub fn sample_f(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        let sampled_type = self.bxdf_type();
        match *self {
            Bxdf::Lambertian { .. } | Bxdf::OrenNayar { .. } => {
                // Cosine-sample the hemisphere on wo's side
                let mut wi = cosine_sample_hemisphere(u);
                if wo.z < 0.0 {
                    wi.z = -wi.z;
                }
                let pdf = self.pdf(wo, wi);
                if pdf == 0.0 {
                    return None;
                }
                Some(BsdfSample {
                    wi,
                    f: self.f(wo, wi),
                    pdf,
                    sampled_type,
                })
            }
            Bxdf::SpecularReflection { r, fresnel } => {
                // Perfect mirror direction
                let wi = Vec3::new(-wo.x, -wo.y, wo.z);
                if wi.z == 0.0 {
                    return None;
                }
                Some(BsdfSample {
                    wi,
                    f: fresnel.evaluate(wi.z) * r / abs_cos_theta(wi),
                    pdf: 1.0,
                    sampled_type,
                })
            }
            Bxdf::SpecularTransmission {
                t,
                eta_a,
                eta_b,
                mode,
            } => {
                // Which index is incident and which transmitted
                let entering = wo.z > 0.0;
                let (eta_i, eta_t) = if entering {
                    (eta_a, eta_b)
                } else {
                    (eta_b, eta_a)
                };
                let n = if wo.z < 0.0 { -Vec3::Z } else { Vec3::Z };
                let wi = refract(wo, n, eta_i / eta_t)?;
                if wi.z == 0.0 {
                    return None;
                }
                let mut ft = t * (Vec3::ONE - Vec3::splat(fr_dielectric(wi.z, eta_a, eta_b)));
                // Radiance is compressed into a smaller solid angle on the denser side
                if mode == TransportMode::Radiance {
                    ft *= (eta_i * eta_i) / (eta_t * eta_t);
                }
                Some(BsdfSample {
                    wi,
                    f: ft / abs_cos_theta(wi),
                    pdf: 1.0,
                    sampled_type,
                })
            }
        }
    }

    /// Solid-angle pdf with which [`Bxdf::sample_f`] picks `wi`; zero for specular lobes.
    #[must_use]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bxdf::Lambertian { .. } | Bxdf::OrenNayar { .. } => {
                if same_hemisphere(wo, wi) {
                    abs_cos_theta(wi) * FRAC_1_PI
                } else {
                    0.0
                }
            }
            Bxdf::SpecularReflection { .. } | Bxdf::SpecularTransmission { .. } => 0.0,
        }
    }
}

/// pbrt-v3's `BSDF`: up to [`Bsdf::MAX_BXDFS`] BxDFs in the shading frame of a point.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    /// Relative index of refraction across the boundary (1 for opaque materials).
    pub eta: f32,
    /// Shading normal, the local `+z`.
    pub ns: Vec3A,
    /// Geometric normal, which decides reflection against transmission.
    pub ng: Vec3A,
    /// The shading `dpdu` the tangents are made from.
    dpdu: Vec3,
    /// The shading tangent `ss` (the local `+x`) and bitangent `ts = ns x ss` (`+y`), made
    /// when a lobe that reads directions is added. A BSDF of Lambertian lobes only is
    /// evaluated without them ([`Bsdf::f`]), so it makes them only when sampled or asked.
    /// (In SIMD registers' layout, so that copying them does not split a vector's load.)
    frame: Option<(Vec3A, Vec3A)>,
    bxdfs: [Option<Bxdf>; Bsdf::MAX_BXDFS],
    /// Each lobe's [`Bxdf::bxdf_type`], kept so that choosing lobes by type reads no lobe;
    /// [`Bsdf::NO_LOBE`] where there is none, which no filter contains.
    types: [BxdfType; Bsdf::MAX_BXDFS],
    count: usize,
    /// Whether every lobe is Lambertian, whose value does not depend on the directions.
    lambertian: bool,
}

impl Bsdf {
    pub const MAX_BXDFS: usize = 2;

    /// The type of an empty slot: bits beyond [`BxdfType::ALL`], in no filter.
    const NO_LOBE: BxdfType = BxdfType(u8::MAX);

    /// An empty BSDF in the shading frame of `si` (`ss = normalize(shading.dpdu)`,
    /// `ts = ns x ss`, see [`Bsdf::frame`]); never NaN even for degenerate frames.
    ///
    /// A zero or non-finite shading normal falls back to the geometric one (and that to `+z`);
    /// a `dpdu` that is zero, non-finite or parallel to the normal is replaced by a tangent from
    /// [`coordinate_system`]; a `dpdu` noticeably off the tangent plane is made orthogonal.
    #[must_use]
    pub fn new(si: &SurfaceInteraction, eta: f32) -> Bsdf {
        // (In SIMD lanes: the same operations lane by lane)
        let ng_raw = Vec3A::from(si.it.n).try_normalize();
        let ns = Vec3A::from(si.shading.n)
            .try_normalize()
            .or(ng_raw)
            .unwrap_or(Vec3A::Z);
        let ng = ng_raw.unwrap_or(ns);
        Bsdf {
            eta,
            ns,
            ng,
            dpdu: si.shading.dpdu,
            frame: None,
            bxdfs: [None; Bsdf::MAX_BXDFS],
            types: [Bsdf::NO_LOBE; Bsdf::MAX_BXDFS],
            count: 0,
            lambertian: true,
        }
    }

    /// Adds a lobe.
    ///
    /// # Panics
    /// When [`Bsdf::MAX_BXDFS`] lobes are already present (a material bug, not user input).
    #[inline(always)]
    pub fn add(&mut self, b: Bxdf) {
        assert!(self.count < Bsdf::MAX_BXDFS, "too many BxDFs in one BSDF");
        self.bxdfs[self.count] = Some(b);
        self.types[self.count] = b.bxdf_type();
        self.count += 1;
        self.lambertian &= matches!(b, Bxdf::Lambertian { .. });
        if !self.lambertian && self.frame.is_none() {
            self.frame = Some(self.make_frame());
        }
    }

    /// The shading tangent `ss` and bitangent `ts` (the local `+x` and `+y`).
    #[must_use]
    #[inline]
    pub fn frame(&self) -> (Vec3, Vec3) {
        let (ss, ts) = self.frame_simd();
        (ss.into(), ts.into())
    }

    #[inline]
    fn frame_simd(&self) -> (Vec3A, Vec3A) {
        match self.frame {
            Some(frame) => frame,
            None => self.make_frame(),
        }
    }

    fn make_frame(&self) -> (Vec3A, Vec3A) {
        shading_tangents(self.ns, self.dpdu.into())
    }

    /// The lobes added so far.
    pub fn bxdfs(&self) -> impl Iterator<Item = &Bxdf> + '_ {
        self.bxdfs[..self.count].iter().flatten()
    }

    /// How many lobes match the filter `flags`.
    #[must_use]
    pub fn num_components(&self, flags: BxdfType) -> usize {
        self.types.iter().filter(|&&t| flags.contains(t)).count()
    }

    /// The lobes matching the filter `flags`, in order, with their types.
    fn matching(&self, flags: BxdfType) -> impl Iterator<Item = (BxdfType, &Bxdf)> + '_ {
        self.types
            .iter()
            .zip(&self.bxdfs)
            .filter_map(move |(&t, b)| {
                if flags.contains(t) {
                    b.as_ref().map(|b| (t, b))
                } else {
                    None
                }
            })
    }

    /// World-space vector in the local shading frame.
    #[must_use]
    #[inline]
    pub fn world_to_local(&self, v: Vec3) -> Vec3 {
        to_local(self.frame_simd(), self.ns, v)
    }

    /// Local-frame vector in world space.
    #[must_use]
    #[inline]
    pub fn local_to_world(&self, v: Vec3) -> Vec3 {
        to_world(self.frame_simd(), self.ns, v)
    }

    /// Sum over the lobes matching `flags` whose kind (reflection or transmission) agrees with
    /// the side of the geometric normal `wi` is on.
    fn f_local(&self, wo: Vec3, wi: Vec3, reflect: bool, flags: BxdfType) -> Spectrum {
        let side = if reflect {
            BxdfType::REFLECTION
        } else {
            BxdfType::TRANSMISSION
        };
        self.matching(flags)
            .filter(|(t, _)| t.intersects(side))
            .map(|(_, b)| b.f(wo, wi))
            .sum()
    }

    /// Whether `wi` is reflection from `wo`: on the same side of the geometric normal.
    #[inline]
    fn reflects(&self, wo_world: Vec3, wi_world: Vec3) -> bool {
        // (In SIMD lanes, against the normal kept as a Vec3A: the same products and sums)
        Vec3A::from(wi_world).dot(self.ng) * Vec3A::from(wo_world).dot(self.ng) > 0.0
    }

    /// pbrt-v3 `BSDF::f`: reflection or transmission lobes chosen by the geometric normal.
    /// Zero when `wo` lies in the shading tangent plane.
    #[must_use]
    pub fn f(&self, wo_world: Vec3, wi_world: Vec3, flags: BxdfType) -> Spectrum {
        let reflect = self.reflects(wo_world, wi_world);
        if self.lambertian {
            // Lambertian lobes read neither direction: only whether wo is in the tangent plane
            // (`world_to_local(wo).z`, the same dot product) matters
            if Vec3A::from(wo_world).dot(self.ns) == 0.0 {
                return Vec3::ZERO;
            }
            return self.f_local(Vec3::ZERO, Vec3::ZERO, reflect, flags);
        }
        let frame = self.frame_simd();
        let wi = to_local(frame, self.ns, wi_world);
        let wo = to_local(frame, self.ns, wo_world);
        if wo.z == 0.0 {
            return Vec3::ZERO;
        }
        self.f_local(wo, wi, reflect, flags)
    }

    /// pbrt-v3 `BSDF::Sample_f`: picks a matching component with `u.x`, remaps it, samples.
    ///
    /// For a non-specular choice the pdf is averaged over all matching components and `f`
    /// summed over all matching lobes on the sampled side, as pbrt-v3 does. `None` when no
    /// component matches, `wo` is grazing, or the chosen lobe gives a zero pdf.
    #[must_use]
    pub fn sample_f(&self, wo_world: Vec3, u: Vec2, flags: BxdfType) -> Option<BsdfSample> {
        // Choose which BxDF to sample
        let matching = self.num_components(flags);
        if matching == 0 {
            return None;
        }
        let comp = ((u.x * matching as f32).floor() as usize).min(matching - 1);
        let (bxdf_type, bxdf) = self.matching(flags).nth(comp)?;

        // Remap the first sample dimension to [0, 1)
        let u_remapped = Vec2::new(below_one(u.x * matching as f32 - comp as f32), u.y);

        // Sample the chosen BxDF
        let frame = self.frame_simd();
        let wo = to_local(frame, self.ns, wo_world);
        if wo.z == 0.0 {
            return None;
        }
        let mut s = bxdf.sample_f(wo, u_remapped)?;
        if s.pdf == 0.0 || s.wi.z == 0.0 {
            return None;
        }
        let wi = s.wi;
        let wi_world = to_world(frame, self.ns, wi);
        let specular = bxdf_type.contains(BxdfType::SPECULAR);

        // Overall pdf over all matching BxDFs
        if !specular && matching > 1 {
            s.pdf += self
                .matching(flags)
                .filter(|(_, b)| !std::ptr::eq(*b, bxdf))
                .map(|(_, b)| b.pdf(wo, wi))
                .sum::<f32>();
        }
        if matching > 1 {
            s.pdf /= matching as f32;
        }

        // BSDF value for the sampled direction
        if !specular && matching > 1 {
            let reflect = self.reflects(wo_world, wi_world);
            s.f = self.f_local(wo, wi, reflect, flags);
        }
        s.wi = wi_world;
        Some(s)
    }

    /// pbrt-v3 `BSDF::Pdf`: the average of the matching components' pdfs.
    #[must_use]
    pub fn pdf(&self, wo_world: Vec3, wi_world: Vec3, flags: BxdfType) -> f32 {
        if self.count == 0 {
            return 0.0;
        }
        let frame = self.frame_simd();
        let wo = to_local(frame, self.ns, wo_world);
        let wi = to_local(frame, self.ns, wi_world);
        if wo.z == 0.0 {
            return 0.0;
        }
        let (sum, n) = self
            .matching(flags)
            .fold((0.0f32, 0usize), |(s, n), (_, b)| {
                (s + b.pdf(wo, wi), n + 1)
            });
        if n > 0 {
            sum / n as f32
        } else {
            0.0
        }
    }

    /// Whether any lobe is specular.
    #[must_use]
    pub fn has_specular(&self) -> bool {
        self.matching(BxdfType::ALL)
            .any(|(t, _)| t.contains(BxdfType::SPECULAR))
    }

    /// Whether the BSDF scatters nothing (no lobe, or only black ones).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.count == 0
            || self.bxdfs().all(|b| match b {
                Bxdf::Lambertian { r } | Bxdf::OrenNayar { r, .. } => is_black(*r),
                Bxdf::SpecularReflection { r, .. } => is_black(*r),
                Bxdf::SpecularTransmission { t, .. } => is_black(*t),
            })
    }
}

/// `v` in the local frame of tangents `(ss, ts)` and normal `ns`.
#[inline]
fn to_local((ss, ts): (Vec3A, Vec3A), ns: Vec3A, v: Vec3) -> Vec3 {
    let v = Vec3A::from(v);
    Vec3::new(v.dot(ss), v.dot(ts), v.dot(ns))
}

/// The local-frame `v` in world space, for tangents `(ss, ts)` and normal `ns`.
#[inline]
fn to_world((ss, ts): (Vec3A, Vec3A), ns: Vec3A, v: Vec3) -> Vec3 {
    (ss * v.x + ts * v.y + ns * v.z).into()
}

/// The tangent frame `(ss, ts)` around the unit normal `ns` from the shading `dpdu`.
///
/// pbrt-v3 uses `normalize(dpdu)` directly; that is kept whenever `dpdu` already lies in the
/// tangent plane (all of pbrt's shapes make it so), so frames match pbrt-v3 bit for bit there.
fn shading_tangents(ns: Vec3A, dpdu: Vec3A) -> (Vec3A, Vec3A) {
    if let Some(s) = dpdu.try_normalize() {
        let d = s.dot(ns);
        if d.abs() < 1e-4 {
            return (s, ns.cross(s));
        }
        // Off the tangent plane: remove the normal component (Gram-Schmidt)
        if let Some(s) = (s - d * ns).try_normalize() {
            if (1.0 - d * d) > 1e-6 {
                return (s, ns.cross(s));
            }
        }
    }
    let (s, t) = coordinate_system(ns.into());
    (s.into(), t.into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interaction::SurfaceInteraction;

    /// A Lambertian BSDF's `f` equals the general evaluation through the local frame, bit
    /// for bit, in every direction: reflection, transmission and grazing `wo` included.
    #[test]
    fn lambertian_f_skips_only_the_frame() {
        let mut rng = crate::rng::Rng::new();
        let mut u = || 2.0 * rng.uniform_f32() - 1.0;
        let mut grazing = 0;
        for case in 0..20_000 {
            let mut si = SurfaceInteraction::default();
            si.it.n = Vec3::new(u(), u(), u()).normalize();
            si.shading.n = (si.it.n + 0.3 * Vec3::new(u(), u(), u())).normalize();
            si.shading.dpdu = Vec3::new(u(), u(), u());
            let mut bsdf = Bsdf::new(&si, 1.0);
            bsdf.add(Bxdf::Lambertian {
                r: Vec3::new(0.2, 0.5, 0.9),
            });
            if case % 3 == 0 {
                bsdf.add(Bxdf::Lambertian {
                    r: Vec3::new(0.1, 0.0, 0.3),
                });
            }
            assert!(bsdf.lambertian);
            let mut wo = Vec3::new(u(), u(), u()).normalize();
            if case % 10 == 0 {
                // In the shading tangent plane
                wo = bsdf.frame().0;
            }
            let wi = Vec3::new(u(), u(), u()).normalize();
            let (wo_local, wi_local) = (bsdf.world_to_local(wo), bsdf.world_to_local(wi));
            grazing += usize::from(wo_local.z == 0.0);
            for flags in [BxdfType::ALL, BxdfType::REFLECTION | BxdfType::DIFFUSE] {
                let general = if wo_local.z == 0.0 {
                    Vec3::ZERO
                } else {
                    let ng = Vec3::from(bsdf.ng);
                    let reflect = wi.dot(ng) * wo.dot(ng) > 0.0;
                    bsdf.f_local(wo_local, wi_local, reflect, flags)
                };
                let f = bsdf.f(wo, wi, flags);
                assert_eq!(
                    f.to_array().map(f32::to_bits),
                    general.to_array().map(f32::to_bits)
                );
            }
        }
        assert!(grazing > 0);
        // Any other lobe takes the general evaluation
        let mut b = Bsdf::new(&SurfaceInteraction::default(), 1.0);
        b.add(Bxdf::oren_nayar(Vec3::ONE, 20.0));
        assert!(!b.lambertian);
    }
}
