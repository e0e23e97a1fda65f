//! Tests of pbrt-v3's reflection models: Fresnel terms, BxDF values and sampling (pdf/eval
//! consistency and chi-square goodness of fit, as pbrt-v3's `tests/bsdfs.cpp`), the BSDF frame
//! and lobe selection.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use pbrt_rs::bxdf::{fr_conductor, fr_dielectric, Bsdf, Bxdf, BxdfType, Fresnel, TransportMode};
use pbrt_rs::interaction::SurfaceInteraction;

// ---------------------------------------------------------------------------------------------
// A small deterministic generator (PCG32) so every statistical test has a fixed seed.

struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    fn new(seed: u64) -> Pcg32 {
        let mut r = Pcg32 {
            state: 0,
            inc: (seed << 1) | 1,
        };
        r.next_u32();
        r.state = r.state.wrapping_add(0x853c_49e6_748f_ea9b ^ seed);
        r.next_u32();
        r
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    fn uniform2(&mut self) -> Vec2 {
        Vec2::new(self.uniform(), self.uniform())
    }
}

fn spherical(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

fn approx(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn assert_vec_close(a: Vec3, b: Vec3, tol: f32) {
    assert!(
        (a - b).abs().max_element() <= tol,
        "{a:?} != {b:?} (tol {tol})"
    );
}

// ---------------------------------------------------------------------------------------------
// Fresnel

#[test]
fn fr_dielectric_normal_incidence() {
    for &n in &[1.33f32, 1.5, 2.4] {
        let expected = ((n - 1.0) / (n + 1.0)).powi(2);
        assert!(approx(fr_dielectric(1.0, 1.0, n), expected, 1e-6));
        // Same from the inside
        assert!(approx(fr_dielectric(-1.0, 1.0, n), expected, 1e-6));
    }
    assert!(approx(fr_dielectric(1.0, 1.0, 1.5), 0.04, 1e-6));
}

#[test]
fn fr_dielectric_total_internal_reflection() {
    // Inside glass (cos < 0 means arriving from the eta_t side); critical angle asin(1/1.5)
    let critical = (1.0f32 / 1.5).asin();
    for &theta in &[critical + 0.01, 1.0, 1.4, 1.57] {
        assert_eq!(fr_dielectric(-theta.cos(), 1.0, 1.5), 1.0, "theta {theta}");
        assert_eq!(fr_dielectric(theta.cos(), 1.5, 1.0), 1.0, "theta {theta}");
    }
    // Just below the critical angle: partial
    assert!(fr_dielectric(-(critical - 0.05).cos(), 1.0, 1.5) < 1.0);
}

#[test]
fn fr_dielectric_swap_symmetry_and_range() {
    for i in 0..=100 {
        let c = -1.0 + 2.0 * i as f32 / 100.0;
        let a = fr_dielectric(c, 1.0, 1.7);
        let b = fr_dielectric(-c, 1.7, 1.0);
        assert!(approx(a, b, 1e-6), "{c}: {a} vs {b}");
        assert!((0.0..=1.0).contains(&a));
    }
    // Grazing incidence from outside reflects everything
    assert!(approx(fr_dielectric(1e-6, 1.0, 1.5), 1.0, 1e-3));
    // Monotone in the angle from the outside
    let mut prev = 0.0;
    for i in (1..=100).rev() {
        let f = fr_dielectric(i as f32 / 100.0, 1.0, 1.5);
        assert!(f >= prev - 1e-6);
        prev = f;
    }
}

#[test]
fn fr_conductor_normal_incidence_closed_form() {
    // Gold-ish and aluminium-ish indices per channel
    let eta = Vec3::new(0.2, 0.9, 1.1);
    let k = Vec3::new(3.9, 2.4, 1.8);
    let f = fr_conductor(1.0, Vec3::ONE, eta, k);
    for c in 0..3 {
        let (n, kk) = (eta[c], k[c]);
        let expected = ((n - 1.0).powi(2) + kk * kk) / ((n + 1.0).powi(2) + kk * kk);
        assert!(approx(f[c], expected, 1e-5), "{c}: {} vs {expected}", f[c]);
    }
    // k = 0 reduces to the dielectric at normal incidence
    let d = fr_conductor(1.0, Vec3::ONE, Vec3::splat(1.5), Vec3::ZERO);
    assert_vec_close(d, Vec3::splat(0.04), 1e-6);
    // Grazing incidence reflects everything
    let g = fr_conductor(0.0, Vec3::ONE, eta, k);
    assert_vec_close(g, Vec3::ONE, 1e-5);
    // Fresnel::Conductor uses |cos|
    let fc = Fresnel::Conductor {
        eta_i: Vec3::ONE,
        eta_t: eta,
        k,
    };
    assert_vec_close(fc.evaluate(-1.0), f, 1e-6);
}

#[test]
fn fresnel_noop_is_one_and_dielectric_matches() {
    for &c in &[-1.0f32, -0.3, 0.0, 0.5, 1.0] {
        assert_eq!(Fresnel::NoOp.evaluate(c), Vec3::ONE);
        let d = Fresnel::Dielectric {
            eta_i: 1.0,
            eta_t: 1.5,
        };
        assert_eq!(d.evaluate(c), Vec3::splat(fr_dielectric(c, 1.0, 1.5)));
    }
}

// ---------------------------------------------------------------------------------------------
// Diffuse lobes

fn random_upper_dir(rng: &mut Pcg32) -> Vec3 {
    // Uniform on the upper hemisphere, away from exactly grazing
    let z = 0.02 + 0.98 * rng.uniform();
    let phi = 2.0 * PI * rng.uniform();
    let r = (1.0 - z * z).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

#[test]
fn lambertian_value_is_r_over_pi() {
    let r = Vec3::new(0.2, 0.5, 0.8);
    let b = Bxdf::Lambertian { r };
    let mut rng = Pcg32::new(1);
    for _ in 0..100 {
        let wo = random_upper_dir(&mut rng);
        let wi = random_upper_dir(&mut rng);
        assert_vec_close(b.f(wo, wi), r / PI, 1e-7);
    }
    assert_eq!(b.bxdf_type(), BxdfType::REFLECTION | BxdfType::DIFFUSE);
}

#[test]
fn oren_nayar_sigma_zero_is_lambertian() {
    let r = Vec3::new(0.3, 0.6, 0.9);
    let on = Bxdf::oren_nayar(r, 0.0);
    match on {
        Bxdf::OrenNayar { a, b, .. } => {
            assert_eq!(a, 1.0);
            assert_eq!(b, 0.0);
        }
        _ => panic!("not Oren-Nayar"),
    }
    let lam = Bxdf::Lambertian { r };
    let mut rng = Pcg32::new(2);
    for _ in 0..200 {
        let wo = random_upper_dir(&mut rng);
        let wi = random_upper_dir(&mut rng);
        assert_vec_close(on.f(wo, wi), lam.f(wo, wi), 1e-7);
    }
}

#[test]
fn oren_nayar_a_b_from_sigma() {
    // pbrt-v3: sigma in degrees, A = 1 - s2 / (2 (s2 + 0.33)), B = 0.45 s2 / (s2 + 0.09)
    let Bxdf::OrenNayar { a, b, .. } = Bxdf::oren_nayar(Vec3::ONE, 20.0) else {
        panic!()
    };
    let s = 20.0f32.to_radians();
    let s2 = s * s;
    assert!(approx(a, 1.0 - s2 / (2.0 * (s2 + 0.33)), 1e-6));
    assert!(approx(b, 0.45 * s2 / (s2 + 0.09), 1e-6));
    // Retro-reflection is brighter than forward scattering at grazing angles
    let on = Bxdf::oren_nayar(Vec3::ONE, 30.0);
    let wo = spherical(1.2, 0.0);
    let back = on.f(wo, spherical(1.2, 0.0)).x;
    let forward = on.f(wo, spherical(1.2, PI)).x;
    assert!(back > forward);
}

/// Monte-Carlo directional albedo `E[f cos / pdf]` with `n` samples.
fn albedo(b: &Bxdf, wo: Vec3, n: usize, rng: &mut Pcg32) -> (f64, f64) {
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        if let Some(s) = b.sample_f(wo, rng.uniform2()) {
            let v = (s.f.x * s.wi.z.abs() / s.pdf) as f64;
            sum += v;
            sum2 += v * v;
        }
    }
    let mean = sum / n as f64;
    let var = (sum2 / n as f64 - mean * mean).max(0.0);
    (mean, (var / n as f64).sqrt())
}

/// pbrt-v3's Oren-Nayar is the qualitative model, which is not exactly energy conserving: its
/// directional albedo is below R except at grazing `wo` with small sigma, where it overshoots by
/// up to about 1.4% (sigma 10 degrees, theta 89 degrees; checked by quadrature). The test pins
/// both facts, and that the hemispherical albedo stays below R.
#[test]
fn oren_nayar_energy_albedo_at_most_r() {
    let mut rng = Pcg32::new(3);
    let r = 0.8f64;
    for &sigma in &[5.0f32, 10.0, 30.0, 60.0, 90.0] {
        let b = Bxdf::oren_nayar(Vec3::splat(r as f32), sigma);
        for &theta in &[0.0f32, 0.5, 1.0, 1.3, 1.5] {
            let wo = spherical(theta, 0.3);
            let (mean, err) = albedo(&b, wo, 50_000, &mut rng);
            let bound = if theta <= 1.0 { r } else { 1.02 * r };
            assert!(
                mean <= bound + 3.0 * err,
                "sigma {sigma} theta {theta}: albedo {mean} +- {err} > {bound}"
            );
        }
        // Hemispherical-hemispherical albedo, wo cosine-distributed
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let wo = pbrt_rs::sampling::cosine_sample_hemisphere(rng.uniform2());
            if let Some(s) = b.sample_f(wo, rng.uniform2()) {
                sum += (s.f.x * s.wi.z.abs() / s.pdf) as f64;
            }
        }
        let rho_hh = sum / n as f64;
        assert!(rho_hh <= r, "sigma {sigma}: rho_hh {rho_hh}");
    }
}

#[test]
fn white_furnace_lambertian() {
    let b = Bxdf::Lambertian { r: Vec3::ONE };
    // Deterministic quadrature of f cos over the hemisphere (midpoint rule in theta, phi)
    let wo = spherical(0.7, 1.1);
    let (nt, np) = (400, 200);
    let mut integral = 0.0f64;
    for i in 0..nt {
        let theta = (i as f32 + 0.5) / nt as f32 * (PI / 2.0);
        for j in 0..np {
            let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
            let wi = spherical(theta, phi);
            let d_omega = theta.sin() * (PI / 2.0 / nt as f32) * (2.0 * PI / np as f32);
            integral += (b.f(wo, wi).x * wi.z * d_omega) as f64;
        }
    }
    assert!((integral - 1.0).abs() < 1e-3, "quadrature {integral}");
    // Importance-sampled estimate: f cos / pdf is exactly 1 for a consistent pdf
    let mut rng = Pcg32::new(4);
    let (mean, _) = albedo(&b, wo, 20_000, &mut rng);
    assert!((mean - 1.0).abs() < 1e-4, "estimator {mean}");
}

#[test]
fn pdf_and_eval_are_consistent_with_sampling() {
    let lobes = [
        Bxdf::Lambertian {
            r: Vec3::new(0.4, 0.5, 0.6),
        },
        Bxdf::oren_nayar(Vec3::new(0.7, 0.5, 0.3), 25.0),
        Bxdf::oren_nayar(Vec3::ONE, 90.0),
    ];
    let mut rng = Pcg32::new(5);
    for b in &lobes {
        for _ in 0..2000 {
            let mut wo = random_upper_dir(&mut rng);
            if rng.uniform() < 0.3 {
                wo.z = -wo.z; // from below: sampling stays on wo's side
            }
            let Some(s) = b.sample_f(wo, rng.uniform2()) else {
                continue;
            };
            assert!(s.wi.z * wo.z > 0.0, "sampled into the wrong hemisphere");
            assert!((s.wi.length() - 1.0).abs() < 1e-4);
            assert!(approx(s.pdf, b.pdf(wo, s.wi), 1e-5), "{b:?}");
            assert_vec_close(s.f, b.f(wo, s.wi), 1e-6);
            assert_eq!(s.sampled_type, b.bxdf_type());
        }
        // pdf is zero across the surface
        assert_eq!(b.pdf(Vec3::Z, -Vec3::Z), 0.0);
    }
}

// ---------------------------------------------------------------------------------------------
// Chi-square goodness of fit of sample_f against the pdf, after pbrt-v3's tests/bsdfs.cpp.

fn ln_gamma(x: f64) -> f64 {
    // Lanczos approximation (g = 7, n = 9)
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized lower incomplete gamma function P(a, x).
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let lead = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut ap, mut del) = (a, 1.0 / a);
        let mut sum = del;
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        sum * lead
    } else {
        // Lentz's continued fraction for Q
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        1.0 - lead * h
    }
}

fn chi2_cdf(x: f64, dof: usize) -> f64 {
    gamma_p(dof as f64 / 2.0, x / 2.0)
}

/// pbrt-v3's `Chi2Test`: cells with a small expected count are pooled; returns the p-value, or
/// an error when samples land where the pdf is zero.
fn chi2_test(observed: &[f64], expected: &[f64], min_exp_frequency: f64) -> Result<f64, String> {
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].partial_cmp(&expected[b]).unwrap());
    let (mut pooled_obs, mut pooled_exp, mut pooled_cells) = (0.0, 0.0, 0);
    let (mut chsq, mut dof) = (0.0f64, 0usize);
    for &i in &order {
        if expected[i] == 0.0 {
            if observed[i] > (observed.len() as f64) * 1e-5 {
                return Err(format!(
                    "{} samples in a cell with expected frequency 0",
                    observed[i]
                ));
            }
        } else if expected[i] < min_exp_frequency {
            pooled_obs += observed[i];
            pooled_exp += expected[i];
            pooled_cells += 1;
        } else if pooled_exp > 0.0 && pooled_exp < min_exp_frequency {
            // Top up the pool with this cell
            pooled_obs += observed[i];
            pooled_exp += expected[i];
        } else {
            let d = observed[i] - expected[i];
            chsq += d * d / expected[i];
            dof += 1;
        }
    }
    if pooled_cells > 0 || pooled_exp > 0.0 {
        let d = pooled_obs - pooled_exp;
        chsq += d * d / pooled_exp;
        dof += 1;
    }
    dof = dof.saturating_sub(1);
    if dof == 0 {
        return Err("no degrees of freedom".into());
    }
    Ok(1.0 - chi2_cdf(chsq, dof))
}

const THETA_RES: usize = 10;
const PHI_RES: usize = 2 * THETA_RES;

fn histogram_bin(w: Vec3) -> usize {
    let theta = w.z.clamp(-1.0, 1.0).acos();
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let ti = ((theta / PI * THETA_RES as f32) as usize).min(THETA_RES - 1);
    let pi_ = ((phi / (2.0 * PI) * PHI_RES as f32) as usize).min(PHI_RES - 1);
    ti * PHI_RES + pi_
}

/// Expected counts: the pdf integrated over each (theta, phi) cell with 2D Simpson's rule.
fn expected_counts(pdf: impl Fn(Vec3) -> f32, sample_count: usize) -> Vec<f64> {
    const SUB: usize = 16; // even number of Simpson intervals per cell side
    let mut out = vec![0.0; THETA_RES * PHI_RES];
    let dt = std::f64::consts::PI / THETA_RES as f64;
    let dp = 2.0 * std::f64::consts::PI / PHI_RES as f64;
    let simpson_w = |k: usize| -> f64 {
        if k == 0 || k == SUB {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        }
    };
    for ti in 0..THETA_RES {
        for pj in 0..PHI_RES {
            let (t0, p0) = (ti as f64 * dt, pj as f64 * dp);
            let (ht, hp) = (dt / SUB as f64, dp / SUB as f64);
            let mut sum = 0.0;
            for a in 0..=SUB {
                let theta = t0 + a as f64 * ht;
                for b in 0..=SUB {
                    let phi = p0 + b as f64 * hp;
                    let w = spherical(theta as f32, phi as f32);
                    sum += simpson_w(a) * simpson_w(b) * pdf(w) as f64 * theta.sin();
                }
            }
            out[ti * PHI_RES + pj] = sum * ht * hp / 9.0 * sample_count as f64;
        }
    }
    out
}

/// Runs `tests` chi-square tests of `b.sample_f` for random `wo`, Sidak-corrected to an
/// overall significance of 0.01. Returns the failures.
fn chi2_bxdf(b: &Bxdf, tests: usize, seed: u64) -> Vec<String> {
    let sample_count = 200_000;
    let significance = 0.01f64;
    let alpha = 1.0 - (1.0 - significance).powf(1.0 / tests as f64);
    let mut rng = Pcg32::new(seed);
    let mut failures = Vec::new();
    for t in 0..tests {
        let wo = random_upper_dir(&mut rng);
        let mut observed = vec![0.0f64; THETA_RES * PHI_RES];
        for _ in 0..sample_count {
            if let Some(s) = b.sample_f(wo, rng.uniform2()) {
                // Samples are weighted by one; a zero pdf sample is simply not produced
                observed[histogram_bin(s.wi)] += 1.0;
            }
        }
        let expected = expected_counts(|wi| b.pdf(wo, wi), sample_count);
        match chi2_test(&observed, &expected, 5.0) {
            Ok(p) if p >= alpha => {}
            Ok(p) => failures.push(format!("test {t}: wo {wo:?}: p-value {p} < {alpha}")),
            Err(e) => failures.push(format!("test {t}: {e}")),
        }
    }
    failures
}

#[test]
fn chi2_lambertian_cosine_sampling() {
    let f = chi2_bxdf(&Bxdf::Lambertian { r: Vec3::ONE }, 5, 11);
    assert!(f.is_empty(), "{f:#?}");
}

#[test]
fn chi2_oren_nayar_sampling() {
    let f = chi2_bxdf(&Bxdf::oren_nayar(Vec3::splat(0.5), 20.0), 5, 12);
    assert!(f.is_empty(), "{f:#?}");
}

#[test]
fn chi2_detects_a_wrong_pdf() {
    // The test must be able to fail: a uniform-hemisphere pdf does not describe cosine sampling.
    let b = Bxdf::Lambertian { r: Vec3::ONE };
    let mut rng = Pcg32::new(13);
    let wo = random_upper_dir(&mut rng);
    let n = 200_000;
    let mut observed = vec![0.0f64; THETA_RES * PHI_RES];
    for _ in 0..n {
        if let Some(s) = b.sample_f(wo, rng.uniform2()) {
            observed[histogram_bin(s.wi)] += 1.0;
        }
    }
    let expected = expected_counts(|wi| if wi.z > 0.0 { 1.0 / (2.0 * PI) } else { 0.0 }, n);
    let p = chi2_test(&observed, &expected, 5.0).unwrap();
    assert!(p < 1e-6, "p-value {p}");
}

#[test]
fn chi2_through_bsdf_in_a_tilted_frame() {
    // The same cosine lobe, sampled through a BSDF whose frame is not the world axes: the
    // histogram is taken in the local frame of the BSDF.
    let n = Vec3::new(1.0, 2.0, 0.5).normalize();
    let (s, _) = pbrt_rs::geometry::coordinate_system(n);
    let si = surface(n, s);
    let mut bsdf = Bsdf::new(&si, 1.0);
    bsdf.add(Bxdf::oren_nayar(Vec3::ONE, 40.0));
    let mut rng = Pcg32::new(14);
    let wo_local = random_upper_dir(&mut rng);
    let wo = bsdf.local_to_world(wo_local);
    let count = 200_000;
    let mut observed = vec![0.0f64; THETA_RES * PHI_RES];
    for _ in 0..count {
        if let Some(smp) = bsdf.sample_f(wo, rng.uniform2(), BxdfType::ALL) {
            assert!(approx(smp.pdf, bsdf.pdf(wo, smp.wi, BxdfType::ALL), 1e-4));
            observed[histogram_bin(bsdf.world_to_local(smp.wi))] += 1.0;
        }
    }
    let expected = expected_counts(
        |wi| bsdf.pdf(wo, bsdf.local_to_world(wi), BxdfType::ALL),
        count,
    );
    let p = chi2_test(&observed, &expected, 5.0).unwrap();
    assert!(p >= 0.01, "p-value {p}");
}

// ---------------------------------------------------------------------------------------------
// Specular lobes and the BSDF

fn surface(n: Vec3, dpdu: Vec3) -> SurfaceInteraction {
    let mut si = SurfaceInteraction::default();
    si.it.n = n;
    si.shading.n = n;
    si.dpdu = dpdu;
    si.shading.dpdu = dpdu;
    si
}

fn glass_lobes(eta: f32, mode: TransportMode) -> (Bxdf, Bxdf) {
    (
        Bxdf::SpecularReflection {
            r: Vec3::ONE,
            fresnel: Fresnel::Dielectric {
                eta_i: 1.0,
                eta_t: eta,
            },
        },
        Bxdf::SpecularTransmission {
            t: Vec3::ONE,
            eta_a: 1.0,
            eta_b: eta,
            mode,
        },
    )
}

#[test]
fn specular_reflection_obeys_mirror_law() {
    let b = Bxdf::SpecularReflection {
        r: Vec3::splat(0.8),
        fresnel: Fresnel::NoOp,
    };
    let mut rng = Pcg32::new(20);
    for _ in 0..100 {
        let wo = random_upper_dir(&mut rng);
        let s = b.sample_f(wo, rng.uniform2()).unwrap();
        assert_vec_close(s.wi, Vec3::new(-wo.x, -wo.y, wo.z), 0.0);
        assert_eq!(s.pdf, 1.0);
        // f cos = R F
        assert_vec_close(s.f * s.wi.z.abs(), Vec3::splat(0.8), 1e-6);
        assert_eq!(b.f(wo, s.wi), Vec3::ZERO);
        assert_eq!(b.pdf(wo, s.wi), 0.0);
    }
    // In world space through a tilted BSDF: wi = reflect(wo, n)
    let n = Vec3::new(0.3, -0.4, 0.8).normalize();
    let (t, _) = pbrt_rs::geometry::coordinate_system(n);
    let mut bsdf = Bsdf::new(&surface(n, t * 3.0), 1.0);
    bsdf.add(b);
    let wo = Vec3::new(0.1, 0.2, 0.9).normalize();
    let s = bsdf
        .sample_f(wo, Vec2::new(0.3, 0.7), BxdfType::ALL)
        .unwrap();
    assert_vec_close(s.wi, -wo + 2.0 * wo.dot(n) * n, 1e-5);
    assert_eq!(s.sampled_type, BxdfType::REFLECTION | BxdfType::SPECULAR);
}

#[test]
fn specular_transmission_obeys_snell() {
    let eta = 1.5f32;
    let (_, bt) = glass_lobes(eta, TransportMode::Radiance);
    let mut rng = Pcg32::new(21);
    for _ in 0..200 {
        let mut wo = random_upper_dir(&mut rng);
        let outside = rng.uniform() < 0.5;
        if !outside {
            wo.z = -wo.z;
        }
        let (eta_i, eta_t) = if outside { (1.0, eta) } else { (eta, 1.0) };
        let sin_o = (1.0 - wo.z * wo.z).max(0.0).sqrt();
        match bt.sample_f(wo, rng.uniform2()) {
            Some(s) => {
                let sin_i = (1.0 - s.wi.z * s.wi.z).max(0.0).sqrt();
                assert!(approx(eta_i * sin_o, eta_t * sin_i, 1e-4), "Snell");
                assert!(s.wi.z * wo.z < 0.0, "transmitted to the other side");
                assert!((s.wi.length() - 1.0).abs() < 1e-4);
                // Coplanar, opposite azimuth
                let h = Vec2::new(wo.x, wo.y).normalize();
                let hi = Vec2::new(s.wi.x, s.wi.y).normalize();
                assert!(h.dot(hi) < -0.999);
                assert_eq!(s.pdf, 1.0);
            }
            None => {
                // Only inside, beyond the critical angle
                assert!(!outside && eta_i / eta_t * sin_o >= 1.0 - 1e-5);
            }
        }
    }
}

#[test]
fn glass_at_normal_incidence_reflects_fr_and_transmits_the_rest() {
    let eta = 1.5f32;
    let fr = ((eta - 1.0) / (eta + 1.0)).powi(2);
    let wo = Vec3::Z;
    for mode in [TransportMode::Radiance, TransportMode::Importance] {
        let (br, bt) = glass_lobes(eta, mode);
        let r = br.sample_f(wo, Vec2::ZERO).unwrap();
        assert_vec_close(r.f * r.wi.z.abs(), Vec3::splat(fr), 1e-6);
        let t = bt.sample_f(wo, Vec2::ZERO).unwrap();
        assert_vec_close(t.wi, -Vec3::Z, 1e-6);
        let expected = match mode {
            TransportMode::Radiance => (1.0 - fr) / (eta * eta),
            TransportMode::Importance => 1.0 - fr,
        };
        assert_vec_close(t.f * t.wi.z.abs(), Vec3::splat(expected), 1e-6);
        // Leaving the glass the radiance is scaled up again
        let t_out = bt.sample_f(-Vec3::Z, Vec2::ZERO).unwrap();
        let expected_out = match mode {
            TransportMode::Radiance => (1.0 - fr) * eta * eta,
            TransportMode::Importance => 1.0 - fr,
        };
        assert_vec_close(t_out.f * t_out.wi.z.abs(), Vec3::splat(expected_out), 1e-5);
    }
}

#[test]
fn bsdf_flags_select_lobes() {
    let (br, bt) = glass_lobes(1.5, TransportMode::Radiance);
    let mut bsdf = Bsdf::new(&surface(Vec3::Z, Vec3::X), 1.5);
    bsdf.add(br);
    bsdf.add(bt);
    assert_eq!(bsdf.num_components(BxdfType::ALL), 2);
    assert_eq!(
        bsdf.num_components(BxdfType::REFLECTION | BxdfType::SPECULAR),
        1
    );
    assert_eq!(bsdf.num_components(BxdfType::SPECULAR), 0);
    let wo = Vec3::new(0.3, 0.0, 1.0).normalize();
    for i in 0..100 {
        let u = Vec2::new(i as f32 / 100.0, 0.5);
        let s = bsdf
            .sample_f(wo, u, BxdfType::REFLECTION | BxdfType::SPECULAR)
            .unwrap();
        assert_eq!(s.sampled_type, BxdfType::REFLECTION | BxdfType::SPECULAR);
        assert!(s.wi.z > 0.0);
        assert_eq!(s.pdf, 1.0);
        let t = bsdf
            .sample_f(wo, u, BxdfType::TRANSMISSION | BxdfType::SPECULAR)
            .unwrap();
        assert_eq!(t.sampled_type, BxdfType::TRANSMISSION | BxdfType::SPECULAR);
        assert!(t.wi.z < 0.0);
        // With both allowed, u.x chooses the lobe and the pdf is halved
        let a = bsdf.sample_f(wo, u, BxdfType::ALL).unwrap();
        let expected = if u.x < 0.5 {
            BxdfType::REFLECTION | BxdfType::SPECULAR
        } else {
            BxdfType::TRANSMISSION | BxdfType::SPECULAR
        };
        assert_eq!(a.sampled_type, expected);
        assert_eq!(a.pdf, 0.5);
    }
    assert!(bsdf
        .sample_f(wo, Vec2::splat(0.5), BxdfType::DIFFUSE)
        .is_none());
    assert!(bsdf.has_specular());
}

#[test]
fn bsdf_f_uses_the_geometric_normal_for_reflection() {
    let mut bsdf = Bsdf::new(&surface(Vec3::Z, Vec3::X), 1.0);
    bsdf.add(Bxdf::Lambertian { r: Vec3::ONE });
    let wo = Vec3::new(0.0, 0.6, 0.8);
    assert_vec_close(
        bsdf.f(wo, Vec3::new(0.6, 0.0, 0.8), BxdfType::ALL),
        Vec3::splat(1.0 / PI),
        1e-7,
    );
    // wi below the geometric surface: a reflection-only BSDF gives nothing
    assert_eq!(
        bsdf.f(wo, Vec3::new(0.6, 0.0, -0.8), BxdfType::ALL),
        Vec3::ZERO
    );
    // Filtered out
    assert_eq!(
        bsdf.f(
            wo,
            Vec3::new(0.6, 0.0, 0.8),
            BxdfType::SPECULAR | BxdfType::REFLECTION
        ),
        Vec3::ZERO
    );
    // Grazing wo
    assert_eq!(bsdf.f(Vec3::X, Vec3::Z, BxdfType::ALL), Vec3::ZERO);
    assert!(bsdf
        .sample_f(Vec3::X, Vec2::splat(0.3), BxdfType::ALL)
        .is_none());
    assert_eq!(bsdf.pdf(Vec3::X, Vec3::Z, BxdfType::ALL), 0.0);
}

#[test]
fn bsdf_with_two_diffuse_lobes_averages_pdf_and_sums_f() {
    let mut bsdf = Bsdf::new(&surface(Vec3::Z, Vec3::X), 1.0);
    let a = Bxdf::Lambertian {
        r: Vec3::splat(0.3),
    };
    let b = Bxdf::oren_nayar(Vec3::splat(0.5), 30.0);
    bsdf.add(a);
    bsdf.add(b);
    let mut rng = Pcg32::new(30);
    for _ in 0..500 {
        let wo = random_upper_dir(&mut rng);
        let s = bsdf.sample_f(wo, rng.uniform2(), BxdfType::ALL).unwrap();
        assert!(approx(s.pdf, bsdf.pdf(wo, s.wi, BxdfType::ALL), 1e-5));
        assert!(approx(
            s.pdf,
            0.5 * (a.pdf(wo, s.wi) + b.pdf(wo, s.wi)),
            1e-5
        ));
        assert_vec_close(s.f, bsdf.f(wo, s.wi, BxdfType::ALL), 1e-6);
        assert_vec_close(s.f, a.f(wo, s.wi) + b.f(wo, s.wi), 1e-6);
    }
}

#[test]
fn bsdf_frame_is_never_nan() {
    let n = Vec3::new(0.0, 0.6, 0.8);
    let cases = [
        (n, Vec3::ZERO),                    // unset dpdu
        (n, n * 2.0),                       // parallel to the normal
        (n, -n),                            // anti-parallel
        (n, n + Vec3::new(1e-9, 0.0, 0.0)), // nearly parallel
        (n, Vec3::splat(f32::NAN)),         // garbage
        (n, Vec3::new(1.0, 0.3, 0.0)),      // not in the tangent plane
        (Vec3::Z, Vec3::X),                 // the ordinary case
    ];
    for (n, dpdu) in cases {
        let si = surface(n, dpdu);
        let bsdf = Bsdf::new(&si, 1.0);
        let (ss, ts) = bsdf.frame();
        for v in [ss, ts, bsdf.ns.into()] {
            assert!(v.is_finite(), "{n:?} {dpdu:?}: {bsdf:?}");
            assert!((v.length() - 1.0).abs() < 1e-4, "{n:?} {dpdu:?}: {bsdf:?}");
        }
        assert!(ss.dot(bsdf.ns.into()).abs() < 1e-4);
        assert!(ts.dot(bsdf.ns.into()).abs() < 1e-4);
        assert!(ss.dot(ts).abs() < 1e-4);
        // Round trip
        let w = Vec3::new(0.2, -0.5, 0.7);
        assert_vec_close(bsdf.local_to_world(bsdf.world_to_local(w)), w, 1e-5);
    }
    // pbrt-v3's frame is kept when dpdu is already tangent
    let bsdf = Bsdf::new(&surface(Vec3::Z, Vec3::new(0.0, 2.0, 0.0)), 1.0);
    assert_eq!(bsdf.frame(), (Vec3::Y, Vec3::Z.cross(Vec3::Y)));
    // A zero shading normal (degenerate dpdu x dpdv) falls back to the geometric one
    let mut si = surface(Vec3::Z, Vec3::X);
    si.shading.n = Vec3::splat(f32::NAN);
    let bsdf = Bsdf::new(&si, 1.0);
    assert_eq!(Vec3::from(bsdf.ns), Vec3::Z);
    let mut si = surface(Vec3::ZERO, Vec3::ZERO);
    si.shading.n = Vec3::ZERO;
    let bsdf = Bsdf::new(&si, 1.0);
    assert!(bsdf.ns.is_finite() && bsdf.frame().0.is_finite() && bsdf.frame().1.is_finite());
}
