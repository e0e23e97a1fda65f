//! Golden-image tests against pbrt-v3's own renders (golden/pbrt-v3, see golden/README.md).
//!
//! Two regimes:
//! - Deterministic scenes (point lights, the reference's own sampler and sample count): nearly
//!   every pixel must equal pbrt-v3's within 1e-3 relative (the references are half floats, whose
//!   rounding is 4.9e-4 relative).
//! - Noisy scenes (area lights): against pbrt-v3's 1024-spp reference, pbrt-rs at the scene's
//!   sample count must have a relMSE no worse than 1.1x pbrt-v3's own at that count, the same
//!   mean brightness within 1%, no 8x8 block biased beyond its noise, and at least 99.5% of
//!   pixels passing a per-pixel z-test (Mitsuba 3 style) at a Sidak-corrected level.
//!
//! On failure the render, the reference, |difference| and a z-score image are written under
//! `target/golden-failures/`.

use std::path::{Path, PathBuf};

use pbrt_rs::api::{self, Options};
use pbrt_rs::imageio::{self, Image};
use pbrt_rs::imgdiff;
use pbrt_rs::integrator::{self, Progress, RenderStats};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

struct Render {
    image: Image,
    variance: Image,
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
    // Per-sample variance: the variance of the pixel mean times its sample count
    let mut variance = setup.film.variance_image();
    let counts = setup.film.sample_count_image();
    for (v, n) in variance.pixels.iter_mut().zip(&counts.pixels) {
        for c in 0..3 {
            v[c] *= n[c];
        }
    }
    Render {
        image: setup.film.image(),
        variance,
        stats,
    }
}

/// The per-sample variance of a scene's pixels, estimated by pbrt-rs at 256 spp and stored in
/// golden/pbrt-rs (regenerated only with `PBRT_RS_BLESS=1`). It sets the noise scale of the
/// z-test; the expected values come from pbrt-v3's references.
fn reference_variance(scene: &str, name: &str) -> Image {
    let path = repo(&format!("golden/pbrt-rs/{name}_variance.exr"));
    if std::env::var_os("PBRT_RS_BLESS").is_some() {
        let r = render_spp(scene, Some(256));
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        imageio::write_image(&path, &r.variance).unwrap();
        eprintln!("blessed {}", path.display());
    }
    imageio::read_image(&path).unwrap_or_else(|e| {
        panic!("{e}: run the golden tests once with PBRT_RS_BLESS=1 to create it")
    })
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

/// Per-pixel z-scores of `ours` (at `spp` samples) against a 1024-spp reference, given the
/// per-sample variance of each pixel. Pixels whose variance is 0 must match to 1e-3 relative.
fn z_test(ours: &Image, sample_variance: &Image, reference: &Image, spp: u32) -> (f64, Image) {
    let n = ours.pixels.len();
    // Sidak-corrected two-sided level for alpha = 0.01 over all pixels
    let alpha_pixel = 1.0 - (1.0 - 0.01f64).powf(1.0 / n as f64);
    let z_crit = inverse_normal_two_sided(alpha_pixel) as f32;
    let mut z_img = Image::filled(ours.width, ours.height, [0.0; 3]);
    let mut accepted = 0;
    for i in 0..n {
        let mut pass = true;
        for c in 0..3 {
            let (a, b) = (ours.pixels[i][c], reference.pixels[i][c]);
            let var = sample_variance.pixels[i][c] * (1.0 / spp as f32 + 1.0 / 1024.0);
            let z = if var > 0.0 {
                (a - b).abs() / var.sqrt()
            } else {
                0.0
            };
            z_img.pixels[i][c] = z;
            let ok = if var > 0.0 {
                z <= z_crit
            } else {
                (a - b).abs() <= 1e-3 * a.abs().max(b.abs()) + 1e-4
            };
            pass &= ok;
        }
        accepted += pass as usize;
    }
    (accepted as f64 / n as f64, z_img)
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

/// Blocks whose mean differs from the reference by more than the noise allows: the block mean's
/// standard error comes from the per-pixel variance; a small absolute floor covers blocks with
/// no variance.
fn biased_blocks(
    ours: &Image,
    sample_variance: &Image,
    reference: &Image,
    spp: u32,
    block: usize,
) -> Vec<(usize, usize, f64)> {
    let bw = ours.width / block;
    let bh = ours.height / block;
    let n_blocks = (bw * bh).max(1);
    let alpha_block = 1.0 - (1.0 - 0.01f64).powf(1.0 / n_blocks as f64);
    let z_crit = inverse_normal_two_sided(alpha_block);
    let mut out = Vec::new();
    for by in 0..bh {
        for bx in 0..bw {
            let (mut a, mut b, mut v) = (0.0f64, 0.0f64, 0.0f64);
            for y in by * block..(by + 1) * block {
                for x in bx * block..(bx + 1) * block {
                    let i = y * ours.width + x;
                    for c in 0..3 {
                        a += ours.pixels[i][c] as f64;
                        b += reference.pixels[i][c] as f64;
                        v +=
                            sample_variance.pixels[i][c] as f64 * (1.0 / spp as f64 + 1.0 / 1024.0);
                    }
                }
            }
            let m = (block * block * 3) as f64;
            let (a, b) = (a / m, b / m);
            // Standard error of the block mean, as if the pixels were independent
            let se = (v / (m * m) * 3.0).sqrt();
            let tol = z_crit * se + 1e-3 * b.abs() + 1e-5;
            if (a - b).abs() > tol {
                out.push((bx * block, by * block, (a - b) / b.abs().max(1e-6)));
            }
        }
    }
    out
}

/// Accuracy against pbrt-v3 at the same sample count, for a noisy scene.
fn check_noisy(scene: &str, pbrt_same_spp: &str, reference: &str, spp: u32) {
    let r = render(scene);
    let sample_variance =
        reference_variance(scene, &reference.replace(".exr", "").replace('/', "_"));
    assert_finite(scene, &r);
    let reference_img = golden(reference);
    let pbrt = golden(pbrt_same_spp);
    let ours = imgdiff::diff(&r.image, &reference_img).unwrap();
    let theirs = imgdiff::diff(&pbrt, &reference_img).unwrap();
    let mut problems = Vec::new();
    if ours.rel_mse > 1.1 * theirs.rel_mse {
        problems.push(format!(
            "relMSE {:.4e} > 1.1 x pbrt-v3's {:.4e}",
            ours.rel_mse, theirs.rel_mse
        ));
    }
    if (ours.mean_ratio - 1.0).abs() > 0.01 {
        problems.push(format!(
            "mean ratio {:.4} to the reference",
            ours.mean_ratio
        ));
    }
    let (frac, z_img) = z_test(&r.image, &sample_variance, &reference_img, spp);
    if frac < 0.995 {
        problems.push(format!(
            "only {:.3}% of pixels pass the z-test",
            frac * 100.0
        ));
    }
    let blocks = biased_blocks(&r.image, &sample_variance, &reference_img, spp, 8);
    if !blocks.is_empty() {
        problems.push(format!(
            "{} biased 8x8 blocks, first {:?}",
            blocks.len(),
            blocks[0]
        ));
    }
    if !problems.is_empty() {
        let dir = save_failure(reference, &r.image, &reference_img, Some(&z_img));
        panic!("{scene}: {} (see {})", problems.join("; "), dir.display());
    }
    eprintln!(
        "{scene}: relMSE {:.4e} (pbrt-v3 {:.4e}), mean ratio {:.5}, z-test {:.3}%",
        ours.rel_mse,
        theirs.rel_mse,
        ours.mean_ratio,
        frac * 100.0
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
        "scenes/synthetic/d_cornell_4.pbrt",
        "synthetic/d_cornell_4.exr",
        "synthetic/d_cornell_1024.exr",
        4,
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
