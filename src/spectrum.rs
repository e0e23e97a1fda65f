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
        3.240479 * x - 1.537150 * y - 0.498535 * z,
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
