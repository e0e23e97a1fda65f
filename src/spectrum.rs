//! Spectra as pbrt-v3 built with `RGBSpectrum` holds them: three linear RGB values.
//!
//! `"rgb Kd" [0.5 0.5 0.5]`, `"color L" [...]`, `"xyz ..."`, `"blackbody L" [6500 1]` all become a
//! [`Spectrum`] here.

use glam::Vec3;

/// Linear RGB radiance, reflectance or power.
pub type Spectrum = Vec3;

/// pbrt-v3's luminance weights (`RGBSpectrum::y`).
pub const Y_WEIGHT: Vec3 = Vec3::new(0.212671, 0.715160, 0.072169);

/// Luminance of an RGB spectrum.
#[must_use]
#[inline]
pub fn luminance(s: Spectrum) -> f32 {
    Y_WEIGHT.dot(s)
}

/// Whether every channel is zero.
#[must_use]
#[inline]
pub fn is_black(s: Spectrum) -> bool {
    s == Vec3::ZERO
}

/// CIE XYZ to linear sRGB, pbrt-v3's `XYZToRGB`.
#[must_use]
pub fn xyz_to_rgb(xyz: [f32; 3]) -> Spectrum {
    let [x, y, z] = xyz;
    Vec3::new(
        3.240479 * x - 1.53715 * y - 0.498535 * z,
        -0.969256 * x + 1.875991 * y + 0.041556 * z,
        0.055648 * x - 0.204043 * y + 1.057311 * z,
    )
}

/// Linear sRGB to CIE XYZ, pbrt-v3's `RGBToXYZ`.
#[must_use]
pub fn rgb_to_xyz(rgb: Spectrum) -> [f32; 3] {
    [
        0.412453 * rgb.x + 0.357580 * rgb.y + 0.180423 * rgb.z,
        0.212671 * rgb.x + 0.715160 * rgb.y + 0.072169 * rgb.z,
        0.019334 * rgb.x + 0.119193 * rgb.y + 0.950227 * rgb.z,
    ]
}

/// Wavelength range pbrt-v3 integrates spectra over (its CIE tables span 360-830 nm).
const CIE_LAMBDA_MIN: f32 = 360.0;
const CIE_LAMBDA_MAX: f32 = 830.0;
const CIE_SAMPLES: usize = 471;

/// CIE 1931 colour matching functions by the multi-lobe Gaussian fit of Wyman, Sloan and
/// Shirley (JCGT 2013). pbrt-v3 uses the tabulated functions; the fit is within a few percent of
/// them, so sampled and blackbody spectra come out within about 1% of pbrt-v3's RGB.
fn cie_xyz(lambda: f32) -> [f32; 3] {
    fn g(x: f32, mu: f32, s1: f32, s2: f32) -> f32 {
        let t = (x - mu) / if x < mu { s1 } else { s2 };
        (-0.5 * t * t).exp()
    }
    [
        1.056 * g(lambda, 599.8, 37.9, 31.0) + 0.362 * g(lambda, 442.0, 16.0, 26.7)
            - 0.065 * g(lambda, 501.1, 20.4, 26.2),
        0.821 * g(lambda, 568.8, 46.9, 40.5) + 0.286 * g(lambda, 530.9, 16.3, 31.1),
        1.217 * g(lambda, 437.0, 11.8, 36.0) + 0.681 * g(lambda, 459.0, 26.0, 13.8),
    ]
}

/// XYZ of a spectrum given as a function of wavelength, normalized so that a constant 1 has Y = 1
/// (pbrt-v3's `FromSampled` divides by the integral of the Y matching function).
fn integrate_xyz(f: impl Fn(f32) -> f32) -> [f32; 3] {
    let mut xyz = [0.0f64; 3];
    let mut y_integral = 0.0f64;
    for i in 0..CIE_SAMPLES {
        let lambda = CIE_LAMBDA_MIN
            + i as f32 * (CIE_LAMBDA_MAX - CIE_LAMBDA_MIN) / (CIE_SAMPLES - 1) as f32;
        let cie = cie_xyz(lambda);
        let v = f(lambda) as f64;
        for c in 0..3 {
            xyz[c] += v * cie[c] as f64;
        }
        y_integral += cie[1] as f64;
    }
    xyz.map(|v| (v / y_integral) as f32)
}

/// pbrt-v3's `InterpolateSpectrumSamples`: piecewise linear, clamped to the end values.
fn interpolate_samples(samples: &[(f32, f32)], lambda: f32) -> f32 {
    match samples {
        [] => 0.0,
        [(_, v)] => *v,
        _ => {
            let first = samples[0];
            let last = samples[samples.len() - 1];
            if lambda <= first.0 {
                return first.1;
            }
            if lambda >= last.0 {
                return last.1;
            }
            let i = samples
                .partition_point(|s| s.0 <= lambda)
                .saturating_sub(1)
                .min(samples.len() - 2);
            let (l0, v0) = samples[i];
            let (l1, v1) = samples[i + 1];
            let t = if l1 > l0 {
                (lambda - l0) / (l1 - l0)
            } else {
                0.0
            };
            v0 + t * (v1 - v0)
        }
    }
}

/// RGB of a spectrum given as `(wavelength nm, value)` pairs (`"spectrum Kd" [300 .3  400 .6 ...]`).
#[must_use]
pub fn sampled_to_rgb(samples: &[(f32, f32)]) -> Spectrum {
    let mut sorted: Vec<(f32, f32)> = samples
        .iter()
        .copied()
        .filter(|s| s.0.is_finite() && s.1.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    xyz_to_rgb(integrate_xyz(|l| interpolate_samples(&sorted, l)))
}

/// Planck's law: emitted radiance of a blackbody at `lambda_nm` and temperature `t` kelvin.
fn planck(lambda_nm: f32, t: f32) -> f64 {
    const C: f64 = 299_792_458.0;
    const H: f64 = 6.626_069_57e-34;
    const KB: f64 = 1.380_648_8e-23;
    let l = lambda_nm as f64 * 1e-9;
    (2.0 * H * C * C) / (l.powi(5) * (((H * C) / (l * KB * t as f64)).exp() - 1.0))
}

/// RGB of a blackbody at `temperature` kelvin, normalized to 1 at its peak wavelength as
/// pbrt-v3's `BlackbodyNormalized` (`"blackbody L" [6500 1]`). Non-positive temperatures are black.
#[must_use]
pub fn blackbody_rgb(temperature: f32) -> Spectrum {
    if !(temperature > 0.0 && temperature.is_finite()) {
        return Vec3::ZERO;
    }
    let lambda_max = 2.897_772e-3 / temperature * 1e9;
    let max_l = planck(lambda_max, temperature);
    xyz_to_rgb(integrate_xyz(|l| (planck(l, temperature) / max_l) as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_spectrum_is_white() {
        let rgb = sampled_to_rgb(&[(400.0, 1.0), (700.0, 1.0)]);
        assert!((luminance(rgb) - 1.0).abs() < 1e-3, "{rgb}");
        // Equal-energy white is slightly pink in sRGB, but all channels near 1.
        for c in rgb.to_array() {
            assert!((c - 1.0).abs() < 0.25, "{rgb}");
        }
    }

    #[test]
    fn blackbody_colour_temperatures() {
        let warm = blackbody_rgb(2700.0);
        let cool = blackbody_rgb(10000.0);
        assert!(warm.x > warm.z, "{warm}");
        assert!(cool.z > cool.x, "{cool}");
        assert_eq!(blackbody_rgb(-5.0), Vec3::ZERO);
    }

    #[test]
    fn xyz_rgb_round_trip() {
        let rgb = Vec3::new(0.2, 0.5, 0.9);
        let back = xyz_to_rgb(rgb_to_xyz(rgb));
        assert!((back - rgb).length() < 1e-4);
    }
}
