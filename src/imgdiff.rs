//! Image comparison metrics for `pbrt-rs imgdiff A B` and the golden-image tests.
//!
//! ```text
//! pbrt-rs imgdiff ours.exr pbrt-v3.exr
//! ```
//!
//! `A` is the image under test and `B` the reference. The relative MSE is pbrt-v4's
//! (`Image::MRSE` in `src/pbrt/util/image.cpp`, printed by `imgtool diff`):
//!
//! ```text
//! relMSE = mean over pixels and channels of (a - b)^2 / (b + 0.01)^2
//! ```
//!
//! with the epsilon `0.01` added to the *reference value* before squaring. As in pbrt-v4, terms
//! that are infinite are skipped but still counted in the mean's denominator; NaN is not
//! skipped, so an image containing NaN yields NaN metrics (a failed comparison, never a silent
//! pass). All sums are in `f64`.

use crate::imageio::Image;

/// The epsilon added to the reference value in the relative MSE denominator (pbrt-v4's).
pub const REL_MSE_EPSILON: f64 = 0.01;

/// Side of the square blocks [`DiffStats::worst_block`] is computed over.
pub const WORST_BLOCK_SIZE: usize = 8;

/// Summary of the difference between an image `a` and a reference `b`.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffStats {
    /// Mean over pixels and channels of `(a - b)^2`.
    pub mse: f64,
    /// Mean over pixels and channels of `(a - b)^2 / (b + 0.01)^2` (pbrt-v4's MRSE).
    pub rel_mse: f64,
    /// Mean over pixels and channels of `|a - b|`.
    pub mae: f64,
    /// Mean of all channel values of `a`.
    pub mean_a: f64,
    /// Mean of all channel values of `b`.
    pub mean_b: f64,
    /// `mean_a / mean_b`; 1 if both are 0, infinite if only `mean_b` is.
    pub mean_ratio: f64,
    /// The 8x8 block whose channel-averaged means differ the most relative to the reference:
    /// `(x, y, |mean_a - mean_b| / (|mean_b| + 0.01))`, with `(x, y)` the block's top-left
    /// pixel. Edge blocks may be smaller than 8x8.
    pub worst_block: (usize, usize, f64),
    /// Largest `|a - b|` over pixels and channels.
    pub max_abs: f64,
}

/// Compares image `a` against the reference `b`; the sizes must match.
pub fn diff(a: &Image, b: &Image) -> Result<DiffStats, String> {
    if a.width != b.width || a.height != b.height {
        return Err(format!(
            "image sizes differ: {}x{} vs {}x{}",
            a.width, a.height, b.width, b.height
        ));
    }
    let n = a.width * a.height;
    if a.pixels.len() != n || b.pixels.len() != n {
        return Err("image pixel count does not match its size".into());
    }
    if n == 0 {
        return Err("images are empty".into());
    }
    let (mut se, mut rse, mut ae, mut sum_a, mut sum_b, mut max_abs) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (va, vb) = (f64::from(pa[c]), f64::from(pb[c]));
            let d = va - vb;
            let sq = d * d;
            if !sq.is_infinite() {
                se += sq;
            }
            let rel = sq / ((vb + REL_MSE_EPSILON) * (vb + REL_MSE_EPSILON));
            if !rel.is_infinite() {
                rse += rel;
            }
            ae += d.abs();
            // NaN-propagating max, so a NaN shows up in max_abs too
            if d.is_nan() || d.abs() > max_abs {
                max_abs = if max_abs.is_nan() { max_abs } else { d.abs() };
            }
            sum_a += va;
            sum_b += vb;
        }
    }
    let count = (3 * n) as f64;
    let (mean_a, mean_b) = (sum_a / count, sum_b / count);
    let mean_ratio = if mean_b == 0.0 {
        if mean_a == 0.0 {
            1.0
        } else {
            f64::INFINITY
        }
    } else {
        mean_a / mean_b
    };

    let blocks_x = a.width.div_ceil(WORST_BLOCK_SIZE);
    let (ma, mb) = (
        block_means(a, WORST_BLOCK_SIZE),
        block_means(b, WORST_BLOCK_SIZE),
    );
    let mut worst_block = (0, 0, 0.0);
    for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
        let rel = (x - y).abs() / (y.abs() + REL_MSE_EPSILON);
        if rel > worst_block.2 || (rel.is_nan() && !worst_block.2.is_nan()) {
            worst_block = (
                (i % blocks_x) * WORST_BLOCK_SIZE,
                (i / blocks_x) * WORST_BLOCK_SIZE,
                rel,
            );
        }
    }

    Ok(DiffStats {
        mse: se / count,
        rel_mse: rse / count,
        mae: ae / count,
        mean_a,
        mean_b,
        mean_ratio,
        worst_block,
        max_abs,
    })
}

/// Per-pixel `|a - b|` over the overlapping area (the smaller width and height).
#[must_use]
pub fn difference_image(a: &Image, b: &Image) -> Image {
    let (w, h) = (a.width.min(b.width), a.height.min(b.height));
    let mut pixels = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let (pa, pb) = (a.pixels[y * a.width + x], b.pixels[y * b.width + x]);
            pixels.push(std::array::from_fn(|c| (pa[c] - pb[c]).abs()));
        }
    }
    Image {
        width: w,
        height: h,
        pixels,
    }
}

/// Means of the channel average `(r + g + b) / 3` over `block x block` tiles, row-major,
/// `ceil(width / block) * ceil(height / block)` values; edge tiles average only the pixels they
/// have. Empty for `block == 0`.
#[must_use]
pub fn block_means(img: &Image, block: usize) -> Vec<f64> {
    if block == 0 || img.pixels.len() != img.width * img.height {
        return Vec::new();
    }
    let (bx, by) = (img.width.div_ceil(block), img.height.div_ceil(block));
    let mut sums = vec![0.0f64; bx * by];
    let mut counts = vec![0usize; bx * by];
    for y in 0..img.height {
        for x in 0..img.width {
            let p = img.pixels[y * img.width + x];
            let i = (y / block) * bx + x / block;
            sums[i] += (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0;
            counts[i] += 1;
        }
    }
    sums.iter()
        .zip(&counts)
        .map(|(s, &c)| s / c as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize) -> Image {
        let mut img = Image::filled(w, h, [0.0; 3]);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = [i as f32 * 0.01, 0.5, 1.0 - i as f32 * 0.001];
        }
        img
    }

    #[test]
    fn identical_images() {
        let a = ramp(10, 9);
        let s = diff(&a, &a).unwrap();
        assert_eq!((s.mse, s.rel_mse, s.mae, s.max_abs), (0.0, 0.0, 0.0, 0.0));
        assert_eq!(s.mean_ratio, 1.0);
        assert_eq!(s.worst_block.2, 0.0);
        assert!(difference_image(&a, &a)
            .pixels
            .iter()
            .all(|p| *p == [0.0; 3]));
    }

    #[test]
    fn scaled_image() {
        let b = Image::filled(16, 16, [0.5, 1.0, 2.0]);
        let mut a = b.clone();
        for p in &mut a.pixels {
            *p = p.map(|v| v * 1.1);
        }
        let s = diff(&a, &b).unwrap();
        assert!((s.mean_ratio - 1.1).abs() < 1e-6);
        let mse: f64 = [0.05f64, 0.1, 0.2].iter().map(|d| d * d).sum::<f64>() / 3.0;
        assert!((s.mse - mse).abs() < 1e-8);
        let rel: f64 = [0.5f64, 1.0, 2.0]
            .iter()
            .map(|v| (0.1 * v).powi(2) / (v + 0.01).powi(2))
            .sum::<f64>()
            / 3.0;
        assert!((s.rel_mse - rel).abs() < 1e-8, "{} vs {rel}", s.rel_mse);
        assert!((s.max_abs - 0.2).abs() < 1e-6);
        assert!((s.mae - 0.35 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn worst_block_is_located() {
        let b = Image::filled(20, 12, [1.0; 3]);
        let mut a = b.clone();
        a.pixels[9 * 20 + 17] = [5.0; 3];
        let s = diff(&a, &b).unwrap();
        assert_eq!((s.worst_block.0, s.worst_block.1), (16, 8));
        // Edge block is 4x4: mean 1 + 4/16.
        assert!((s.worst_block.2 - 0.25 / 1.01).abs() < 1e-9);
        let m = block_means(&a, 8);
        assert_eq!(m.len(), 3 * 2);
        assert!((m[5] - 1.25).abs() < 1e-12);
        assert!(block_means(&a, 0).is_empty());
    }

    #[test]
    fn size_mismatch_and_nan() {
        assert!(diff(&ramp(3, 3), &ramp(3, 4)).is_err());
        let mut a = ramp(3, 3);
        a.pixels[4][1] = f32::NAN;
        let s = diff(&a, &ramp(3, 3)).unwrap();
        assert!(s.mse.is_nan() && s.rel_mse.is_nan() && s.max_abs.is_nan());
        let mut inf = ramp(3, 3);
        inf.pixels[0][0] = f32::INFINITY;
        let s = diff(&inf, &ramp(3, 3)).unwrap();
        assert!(s.mse.is_finite() && s.rel_mse.is_finite());
    }
}
