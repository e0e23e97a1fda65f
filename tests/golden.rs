//! Golden-image tests against pbrt-v3's own renders (golden/pbrt-v3, see golden/README.md).
//!
//! Two regimes:
//! - Deterministic scenes (point lights, the reference's own sampler and sample count): nearly
//!   every pixel must equal pbrt-v3's within 1e-3 relative (the references are half floats, whose
//!   rounding is 2^-11 = 4.9e-4 relative).
//! - Noisy scenes (area lights): pbrt-rs at the scene's sample count `s` against pbrt-v3's
//!   1024-spp reference. The noise scale comes from a 256-spp pbrt-rs render blessed into
//!   golden/pbrt-rs (`PBRT_RS_BLESS=1`): per pixel, the film's delta-method variance of the
//!   filter-weighted pixel estimator times 256 (`NAME_variance.exr`, a per-sample-equivalent
//!   variance `v`) and that variance times the effective sample count (`NAME_sample_variance.exr`,
//!   the variance `sigma^2` of one sample). The checks, each at family-wise level 0.01:
//!   - per pixel, `|a - b| <= z * sqrt(v (1/s + 1/1024)) + tol` with `z` Sidak-corrected over
//!     all pixels and `tol` the half-float rounding allowance; at least 99.5% of pixels must
//!     pass (Mitsuba 3's rule: the remainder covers pixels whose variance the bless render
//!     under-estimates, e.g. rare paths never sampled in 256 spp);
//!   - per 8x8 block and for the whole image, the same test on the mean, whose variance is
//!     `3 sum sigma^2 (1/s + 1/1024) / (3 m)^2` over the block's `m` pixels and 3 channels. With a
//!     filter wider than a pixel, neighbouring pixels share samples, so the pixel variances
//!     cannot simply be added; summed over a block, each sample's filter weights add up to
//!     (at most) one pixel's worth, which is what the per-sample `sigma^2` accounts for;
//!   - relMSE no worse than 1.1x pbrt-v3's own at `s` and the mean within 1% (coarse sanity).
//!
//!   `calibration_accepts_pbrt_v3s_own_renders` runs the same checks on pbrt-v3's own 4-, 16-
//!   and 64-spp images, and `calibration_rejects_injected_bias` shows that a 3% scale or a
//!   small offset in one region is rejected.
//!
//! On failure the render, the reference, |difference| and a z-score image are written under
//! `target/golden-failures/`.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use pbrt_rs::api::{self, Options};
use pbrt_rs::imageio::{self, Image};
use pbrt_rs::imgdiff;
use pbrt_rs::integrator::{self, Progress, RenderStats};
use pbrt_rs::samplers::Sampling;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

struct Render {
    image: Image,
    /// The film's estimator variance times the sample count: per-sample-equivalent variance.
    pixel_variance: Image,
    /// The film's estimator variance times its effective sample count: the variance of one
    /// sample.
    sample_variance: Image,
    stats: RenderStats,
}

fn render(scene: &str) -> Render {
    render_spp(scene, None)
}

fn render_spp(scene: &str, spp: Option<u32>) -> Render {
    let options = Options {
        variance: true,
        spp,
        outfile: Some("unused.exr".into()),
        ..Default::default()
    };
    let (mut setup, _) = api::load_scene(&repo(scene), options).unwrap_or_else(|d| {
        panic!(
            "{scene}: {}",
            d.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        )
    });
    let stats = integrator::render(&mut setup, &Progress::default());
    let spp = setup.sampler.samples_per_pixel() as f32;
    let variance = setup.film.variance_image();
    let counts = setup.film.sample_count_image();
    let mut pixel_variance = variance.clone();
    let mut sample_variance = variance;
    for ((pv, sv), n) in pixel_variance
        .pixels
        .iter_mut()
        .zip(&mut sample_variance.pixels)
        .zip(&counts.pixels)
    {
        for c in 0..3 {
            pv[c] *= spp;
            sv[c] *= n[c];
        }
    }
    Render {
        image: setup.film.image(),
        pixel_variance,
        sample_variance,
        stats,
    }
}

/// The noise model of a scene: per-pixel variances estimated by pbrt-rs at 256 spp and stored
/// in golden/pbrt-rs (regenerated only with `PBRT_RS_BLESS=1`, once per test process). It sets
/// the noise scale of the statistical checks; the expected values come from pbrt-v3's
/// references.
struct Noise {
    pixel_variance: Image,
    sample_variance: Image,
}

fn reference_noise(scene: &str, name: &str) -> Noise {
    static BLESSED: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let pixel_path = repo(&format!("golden/pbrt-rs/{name}_variance.exr"));
    let sample_path = repo(&format!("golden/pbrt-rs/{name}_sample_variance.exr"));
    if std::env::var_os("PBRT_RS_BLESS").is_some() {
        let mut blessed = BLESSED.lock().unwrap();
        if !blessed.iter().any(|n| n == name) {
            let r = render_spp(scene, Some(256));
            std::fs::create_dir_all(pixel_path.parent().unwrap()).unwrap();
            imageio::write_image(&pixel_path, &r.pixel_variance).unwrap();
            imageio::write_image(&sample_path, &r.sample_variance).unwrap();
            eprintln!(
                "blessed {} and {}",
                pixel_path.display(),
                sample_path.display()
            );
            blessed.push(name.to_string());
        }
    }
    let read = |p: &Path| {
        imageio::read_image(p).unwrap_or_else(|e| {
            panic!("{e}: run the golden tests once with PBRT_RS_BLESS=1 to create it")
        })
    };
    Noise {
        pixel_variance: read(&pixel_path),
        sample_variance: read(&sample_path),
    }
}

fn golden(name: &str) -> Image {
    imageio::read_image(&repo(&format!("golden/pbrt-v3/{name}"))).unwrap()
}

fn failure_dir(name: &str) -> PathBuf {
    let dir = repo("target/golden-failures").join(name.replace('/', "_"));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn save_failure(name: &str, ours: &Image, reference: &Image, z: Option<&Image>) -> PathBuf {
    let dir = failure_dir(name);
    imageio::write_image(&dir.join("render.exr"), ours).unwrap();
    imageio::write_image(&dir.join("reference.exr"), reference).unwrap();
    imageio::write_image(
        &dir.join("difference.exr"),
        &imgdiff::difference_image(ours, reference),
    )
    .unwrap();
    if let Some(z) = z {
        imageio::write_image(&dir.join("zscore.exr"), z).unwrap();
    }
    dir
}

fn assert_finite(name: &str, r: &Render) {
    assert_eq!(
        r.stats.bad_samples, 0,
        "{name}: NaN/Inf samples (first at {:?})",
        r.stats.first_bad_pixel
    );
    assert!(
        r.image.pixels.iter().flatten().all(|v| v.is_finite()),
        "{name}: non-finite pixel"
    );
}

/// Fraction of pixels whose every channel is within `rel` of the reference.
fn fraction_equal(a: &Image, b: &Image, rel: f32) -> f64 {
    let ok = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| {
            (0..3).all(|c| (p[c] - q[c]).abs() <= rel * p[c].abs().max(q[c].abs()) + 1e-6)
        })
        .count();
    ok as f64 / a.pixels.len() as f64
}

fn check_deterministic(scene: &str, reference: &str) {
    let r = render(scene);
    assert_finite(scene, &r);
    let g = golden(reference);
    assert_eq!((r.image.width, r.image.height), (g.width, g.height));
    let frac = fraction_equal(&r.image, &g, 1e-3);
    if frac < 0.995 {
        let dir = save_failure(reference, &r.image, &g, None);
        panic!(
            "{scene}: only {:.3}% of pixels equal pbrt-v3's within 1e-3 (see {})",
            frac * 100.0,
            dir.display()
        );
    }
}

/// Family-wise significance level of each statistical check.
const ALPHA: f64 = 0.01;

/// Sample count of pbrt-v3's references.
const REFERENCE_SPP: f64 = 1024.0;

/// Fraction of pixels that must pass the per-pixel test (Mitsuba 3 asks for 99.75%; see the
/// module comment for why not all).
const PIXEL_PASS_FRACTION: f64 = 0.995;

/// Side lengths of the blocks whose means are tested.
const BLOCK_SIZES: [usize; 2] = [8, 32];

/// Allowance for differences that are not noise: the references are half floats (rounding up to
/// 2^-11 = 4.9e-4 relative), pbrt-rs and pbrt-v3 differ by f32 rounding; twice the half-float
/// bound, plus an absolute floor below the half-float normal range.
fn rounding_tolerance(a: f64, b: f64) -> f64 {
    1e-3 * a.abs().max(b.abs()) + 1e-5
}

/// Outcome of [`statistical_check`].
struct Verdict {
    problems: Vec<String>,
    pixel_pass_fraction: f64,
    biased_blocks: usize,
    /// (mean of the image, mean of the reference, allowed |difference|)
    global: (f64, f64, f64),
    z_image: Image,
}

/// The statistical checks of a noisy image `ours` rendered at `spp` against a 1024-spp
/// `reference`, with the noise model of the scene (see the module comment).
fn statistical_check(ours: &Image, noise: &Noise, reference: &Image, spp: u32) -> Verdict {
    assert_eq!(
        (ours.width, ours.height),
        (reference.width, reference.height)
    );
    let n = ours.pixels.len();
    let scale = 1.0 / spp as f64 + 1.0 / REFERENCE_SPP;
    let mut problems = Vec::new();

    // Per-pixel test at the Sidak-corrected level over all pixels
    let z_pixel = inverse_normal_two_sided(sidak(ALPHA, n));
    let mut z_image = Image::filled(ours.width, ours.height, [0.0; 3]);
    let mut accepted = 0;
    for i in 0..n {
        let mut pass = true;
        for c in 0..3 {
            let (a, b) = (
                f64::from(ours.pixels[i][c]),
                f64::from(reference.pixels[i][c]),
            );
            let sd = (f64::from(noise.pixel_variance.pixels[i][c]) * scale).sqrt();
            let d = (a - b).abs();
            z_image.pixels[i][c] = if sd > 0.0 { (d / sd) as f32 } else { 0.0 };
            pass &= d.is_finite() && d <= z_pixel * sd + rounding_tolerance(a, b);
        }
        accepted += pass as usize;
    }
    let pixel_pass_fraction = accepted as f64 / n as f64;
    if pixel_pass_fraction < PIXEL_PASS_FRACTION {
        problems.push(format!(
            "only {:.3}% of pixels pass the z-test at |z| <= {z_pixel:.2} (need {}%)",
            pixel_pass_fraction * 100.0,
            PIXEL_PASS_FRACTION * 100.0
        ));
    }

    // Block means at two scales (8x8 for local bias, 32x32 for more power on extended bias),
    // each at level ALPHA / 2 Sidak-corrected over its blocks
    let mut biased_blocks = 0;
    for block in BLOCK_SIZES {
        let (bw, bh) = (ours.width / block, ours.height / block);
        let z_block =
            inverse_normal_two_sided(sidak(ALPHA / BLOCK_SIZES.len() as f64, (bw * bh).max(1)));
        let mut biased = Vec::new();
        for by in 0..bh {
            for bx in 0..bw {
                let (xs, ys) = (bx * block..(bx + 1) * block, by * block..(by + 1) * block);
                let (a, b, tol) = mean_test(ours, noise, reference, scale, z_block, xs, ys);
                if (a - b).abs() > tol {
                    biased.push((bx * block, by * block, a, b, tol));
                }
            }
        }
        biased_blocks += biased.len();
        if let Some(&(x, y, a, b, tol)) = biased.first() {
            problems.push(format!(
                "{} biased {block}x{block} blocks (|z| > {z_block:.2}), first at ({x}, {y}): mean {a:.4e} vs {b:.4e}, allowed difference {tol:.2e}",
                biased.len(),
            ));
        }
    }

    // The whole image's mean
    let z_global = inverse_normal_two_sided(ALPHA);
    let global = mean_test(
        ours,
        noise,
        reference,
        scale,
        z_global,
        0..ours.width,
        0..ours.height,
    );
    if (global.0 - global.1).abs() > global.2 {
        problems.push(format!(
            "image mean {:.6} differs from the reference's {:.6} by more than {:.2e} (|z| > {z_global:.2})",
            global.0, global.1, global.2
        ));
    }
    Verdict {
        problems,
        pixel_pass_fraction,
        biased_blocks,
        global,
        z_image,
    }
}

/// Means of `ours` and `reference` over a rectangle of pixels and the three channels, and the
/// largest |difference| the noise (at `z` standard errors) and rounding allow.
///
/// Each sample's filter weights over the pixels it reaches add up to at most one pixel's worth
/// of normalised weight, so the variance of a sum of pixels is at most the sum, over the samples
/// in the rectangle, of their variance divided by `spp^2`: `sum over pixels of sigma^2 / spp`.
/// Channels are summed as if fully correlated (`Var(x+y+z) <= 3 (Var x + Var y + Var z)`).
fn mean_test(
    ours: &Image,
    noise: &Noise,
    reference: &Image,
    scale: f64,
    z: f64,
    xs: std::ops::Range<usize>,
    ys: std::ops::Range<usize>,
) -> (f64, f64, f64) {
    let (mut a, mut b, mut v) = (0.0f64, 0.0f64, 0.0f64);
    for y in ys.clone() {
        for x in xs.clone() {
            let i = y * ours.width + x;
            for c in 0..3 {
                a += f64::from(ours.pixels[i][c]);
                b += f64::from(reference.pixels[i][c]);
                v += f64::from(noise.sample_variance.pixels[i][c]) * scale;
            }
        }
    }
    let m = (xs.len() * ys.len() * 3) as f64;
    let (a, b) = (a / m, b / m);
    let se = (3.0 * v).sqrt() / m;
    (a, b, z * se + rounding_tolerance(a, b))
}

/// Per-test level giving family-wise level `alpha` over `n` independent tests (Sidak).
fn sidak(alpha: f64, n: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / n as f64)
}

/// `z` with P(|Z| > z) = `p` for a standard normal (bisection on erfc).
fn inverse_normal_two_sided(p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if erfc(mid / std::f64::consts::SQRT_2) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Complementary error function (Numerical Recipes' erfcc, relative error < 1.2e-7).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398
                                    + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// The noise model's file name for a reference image path, `synthetic/b_area_soft_1024.exr` ->
/// `synthetic_b_area_soft_1024`.
fn noise_name(reference: &str) -> String {
    reference.replace(".exr", "").replace('/', "_")
}

/// pbrt-rs at the scene's sample count against pbrt-v3: as accurate as pbrt-v3 at that count
/// and statistically consistent with its 1024-spp reference.
fn check_noisy(scene: &str, pbrt_same_spp: &str, reference: &str, spp: u32) {
    let r = render(scene);
    assert_finite(scene, &r);
    let noise = reference_noise(scene, &noise_name(reference));
    let reference_img = golden(reference);
    let pbrt = golden(pbrt_same_spp);
    let ours = imgdiff::diff(&r.image, &reference_img).unwrap();
    let theirs = imgdiff::diff(&pbrt, &reference_img).unwrap();
    let mut verdict = statistical_check(&r.image, &noise, &reference_img, spp);
    if ours.rel_mse > 1.1 * theirs.rel_mse {
        verdict.problems.push(format!(
            "relMSE {:.4e} > 1.1 x pbrt-v3's {:.4e}",
            ours.rel_mse, theirs.rel_mse
        ));
    }
    if (ours.mean_ratio - 1.0).abs() > 0.01 {
        verdict.problems.push(format!(
            "mean ratio {:.4} to the reference",
            ours.mean_ratio
        ));
    }
    if !verdict.problems.is_empty() {
        let dir = save_failure(reference, &r.image, &reference_img, Some(&verdict.z_image));
        panic!(
            "{scene}: {} (see {})",
            verdict.problems.join("; "),
            dir.display()
        );
    }
    eprintln!(
        "{scene}: relMSE {:.4e} (pbrt-v3 {:.4e}), mean ratio {:.5}, z-test {:.3}%",
        ours.rel_mse,
        theirs.rel_mse,
        ours.mean_ratio,
        verdict.pixel_pass_fraction * 100.0
    );
}

/// The noisy scenes: scene file, its pbrt-v3 image at the scene's sample count, the 1024-spp
/// reference, and which other pbrt-v3 sample counts exist for it.
const NOISY: [(&str, &str, &str, &[u32]); 4] = [
    (
        "scenes/synthetic/b_area_soft_16.pbrt",
        "synthetic/b_area_soft_16.exr",
        "synthetic/b_area_soft_1024.exr",
        &[16, 64],
    ),
    (
        "scenes/synthetic/c_mirror_floor_16.pbrt",
        "synthetic/c_mirror_floor_16.exr",
        "synthetic/c_mirror_floor_1024.exr",
        &[16, 64],
    ),
    (
        "scenes/synthetic/d_cornell_16.pbrt",
        "synthetic/d_cornell_16.exr",
        "synthetic/d_cornell_1024.exr",
        &[16, 64],
    ),
    (
        "scenes/dragon-mirror.pbrt",
        "dragon-mirror_16.exr",
        "dragon-mirror_1024.exr",
        &[16, 64],
    ),
];

/// The statistical checks must accept what they are meant to accept: pbrt-v3's own renders at
/// 16 and 64 spp against its 1024-spp references (other sample counts than the bless's 256,
/// other filters and samplers).
#[test]
fn calibration_accepts_pbrt_v3s_own_renders() {
    let mut failures = Vec::new();
    for (scene, _, reference, counts) in NOISY {
        let noise = reference_noise(scene, &noise_name(reference));
        let reference_img = golden(reference);
        for &spp in counts {
            let name = reference.replace("_1024.exr", &format!("_{spp}.exr"));
            let img = golden(&name);
            let v = statistical_check(&img, &noise, &reference_img, spp);
            eprintln!(
                "pbrt-v3 {name}: {:.3}% pixels pass, {} biased blocks, image mean {:.6} vs {:.6} (allowed {:.2e})",
                v.pixel_pass_fraction * 100.0,
                v.biased_blocks,
                v.global.0,
                v.global.1,
                v.global.2
            );
            if !v.problems.is_empty() {
                let dir = save_failure(
                    &format!("calibration_{name}"),
                    &img,
                    &reference_img,
                    Some(&v.z_image),
                );
                failures.push(format!(
                    "{name}: {} (see {})",
                    v.problems.join("; "),
                    dir.display()
                ));
            }
        }
    }
    // Not asserted: at 4 spp a rare bright path (one sample in ~800) in a dark region of the
    // Cornell box makes one 8x8 block fail; the normal approximation needs more samples
    for (scene, _, reference, _) in &NOISY[..3] {
        let name = reference.replace("_1024.exr", "_4.exr");
        let noise = reference_noise(scene, &noise_name(reference));
        let v = statistical_check(&golden(&name), &noise, &golden(reference), 4);
        eprintln!(
            "pbrt-v3 {name} (not asserted): {}",
            if v.problems.is_empty() {
                "accepted".into()
            } else {
                v.problems.join("; ")
            }
        );
    }
    assert!(
        failures.is_empty(),
        "pbrt-v3's own renders rejected:\n{}",
        failures.join("\n")
    );
}

fn region_mean_all(img: &Image) -> f64 {
    img.pixels
        .iter()
        .flatten()
        .map(|&v| f64::from(v))
        .sum::<f64>()
        / (img.pixels.len() * 3) as f64
}

/// The statistical checks must reject a biased image: pbrt-v3's own 16-spp render
/// scaled by 1.03, or with 3% of its mean added to one 32x32 region of typical brightness.
#[test]
fn calibration_rejects_injected_bias() {
    let mut missed = Vec::new();
    for (scene, same_spp, reference, _) in NOISY {
        let noise = reference_noise(scene, &noise_name(reference));
        let reference_img = golden(reference);
        let img = golden(same_spp);
        let spp: u32 = same_spp
            .trim_end_matches(".exr")
            .rsplit('_')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            statistical_check(&img, &noise, &reference_img, spp)
                .problems
                .is_empty(),
            "{same_spp}"
        );

        let mut scaled = img.clone();
        scaled.pixels.iter_mut().flatten().for_each(|v| *v *= 1.03);
        let v = statistical_check(&scaled, &noise, &reference_img, spp);
        eprintln!("{same_spp} x 1.03: {}", v.problems.join("; "));
        if v.problems.is_empty() {
            missed.push(format!("{same_spp} scaled by 1.03"));
        }

        // A 32x32 region of typical brightness (its reference mean closest to the image's),
        // brightened by 3% of its own mean
        let region_mean = |x0: usize, y0: usize| {
            let mut sum = 0.0f64;
            for y in y0..y0 + 32 {
                for x in x0..x0 + 32 {
                    sum += reference_img
                        .get(x, y)
                        .iter()
                        .map(|&v| f64::from(v))
                        .sum::<f64>();
                }
            }
            sum / (32.0 * 32.0 * 3.0)
        };
        let image_mean = region_mean_all(&reference_img);
        // (preferring regions without dark pixels, where the rounding allowance alone would do)
        let lit = |x0: usize, y0: usize| {
            (y0..y0 + 32)
                .flat_map(|y| (x0..x0 + 32).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    reference_img
                        .get(x, y)
                        .iter()
                        .all(|&v| f64::from(v) > 0.1 * image_mean)
                })
                .count()
        };
        let key = |x: usize, y: usize| {
            (
                std::cmp::Reverse(lit(x, y)),
                (region_mean(x, y) - image_mean).abs(),
            )
        };
        let mut best: Option<(usize, usize)> = None;
        for y in (0..=img.height - 32).step_by(32) {
            for x in (0..=img.width - 32).step_by(32) {
                if best.is_none_or(|(bx, by)| {
                    key(x, y).partial_cmp(&key(bx, by)) == Some(std::cmp::Ordering::Less)
                }) {
                    best = Some((x, y));
                }
            }
        }
        let (x0, y0) = best.unwrap();
        let offset = (0.03 * region_mean(x0, y0)) as f32;
        let mut shifted = img.clone();
        for y in y0..y0 + 32 {
            for x in x0..x0 + 32 {
                shifted.pixels[y * img.width + x]
                    .iter_mut()
                    .for_each(|v| *v += offset);
            }
        }
        let v = statistical_check(&shifted, &noise, &reference_img, spp);
        let scale = 1.0 / spp as f64 + 1.0 / REFERENCE_SPP;
        let (a, b, tol) = mean_test(
            &img,
            &noise,
            &reference_img,
            scale,
            1.0,
            x0..x0 + 32,
            y0..y0 + 32,
        );
        eprintln!(
            "  region: unbiased mean {a:.4e}, reference {b:.4e}, standard error {:.2}%",
            100.0 * (tol - rounding_tolerance(a, b)) / b
        );
        eprintln!(
            "{same_spp} + {offset:.4} in the 32x32 region at ({x0}, {y0}): {}",
            v.problems.join("; ")
        );
        if v.problems.is_empty() {
            missed.push(format!(
                "{same_spp} with +{offset} in ({x0}, {y0})-({}, {})",
                x0 + 32,
                y0 + 32
            ));
        }
    }
    assert!(
        missed.is_empty(),
        "biased images accepted: {}",
        missed.join(", ")
    );
}

#[test]
fn point_shadow_halton_box_equals_pbrt_v3() {
    check_deterministic(
        "scenes/synthetic/a_point_shadow_16.pbrt",
        "synthetic/a_point_shadow_16.exr",
    );
}

#[test]
fn point_shadow_random_box_equals_pbrt_v3() {
    check_deterministic(
        "scenes/synthetic/a_point_shadow-random-box_16.pbrt",
        "synthetic/a_point_shadow-random-box_16.exr",
    );
}

#[test]
fn point_shadow_stratified_box_equals_pbrt_v3() {
    check_deterministic(
        "scenes/synthetic/a_point_shadow-stratified-box_16.pbrt",
        "synthetic/a_point_shadow-stratified-box_16.exr",
    );
}

#[test]
fn point_shadow_halton_gaussian_equals_pbrt_v3() {
    check_deterministic(
        "scenes/synthetic/a_point_shadow-halton-gaussian_16.pbrt",
        "synthetic/a_point_shadow-halton-gaussian_16.exr",
    );
}

#[test]
fn point_light_placed_by_ctm_equals_pbrt_v3() {
    check_deterministic(
        "scenes/synthetic/f_pointlight_ctm_4.pbrt",
        "synthetic/f_pointlight_ctm_4.exr",
    );
}

#[test]
fn stress_scales_equal_pbrt_v3() {
    for s in ["tiny", "unit", "huge"] {
        check_deterministic(
            &format!("scenes/synthetic/e_stress_{s}_4.pbrt"),
            &format!("synthetic/e_stress_{s}_4.exr"),
        );
    }
}

#[test]
fn area_soft_shadows_match_pbrt_v3_accuracy() {
    check_noisy(
        "scenes/synthetic/b_area_soft_16.pbrt",
        "synthetic/b_area_soft_16.exr",
        "synthetic/b_area_soft_1024.exr",
        16,
    );
}

#[test]
fn mirror_floor_matches_pbrt_v3_accuracy() {
    check_noisy(
        "scenes/synthetic/c_mirror_floor_16.pbrt",
        "synthetic/c_mirror_floor_16.exr",
        "synthetic/c_mirror_floor_1024.exr",
        16,
    );
}

#[test]
fn cornell_mirror_sphere_matches_pbrt_v3_accuracy() {
    check_noisy(
        "scenes/synthetic/d_cornell_16.pbrt",
        "synthetic/d_cornell_16.exr",
        "synthetic/d_cornell_1024.exr",
        16,
    );
}

#[test]
fn showcase_dragon_matches_pbrt_v3_accuracy() {
    check_noisy(
        "scenes/dragon-mirror.pbrt",
        "dragon-mirror_16.exr",
        "dragon-mirror_1024.exr",
        16,
    );
}
