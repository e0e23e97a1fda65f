//! `pbrt-rs bench SCENE --ref REF.exr`: run time against error. Renders the scene at a series
//! of sample counts, records wall time (parse, build and render, as pbrt-v3's manifest times
//! are), rays per second and relMSE against a reference image, and prints a table; optionally
//! writes CSV and an SVG plot of error against time, with pbrt-v3's points from its manifest.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::api::{self, Options};
use crate::imageio::{self, Image};
use crate::imgdiff;
use crate::integrator::{self, Progress};

/// One measured point of a convergence curve.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchPoint {
    pub who: String,
    pub spp: u32,
    pub wall_s: f64,
    pub rays: u64,
    pub rel_mse: f64,
}

/// Renders `scene` at each sample count and measures it against `reference`.
///
/// # Errors
/// A message if the scene cannot be loaded or the reference read.
pub fn run(
    scene: &Path,
    reference: &Image,
    spps: &[u32],
    seed: u64,
) -> Result<Vec<BenchPoint>, String> {
    let mut out = Vec::new();
    for &spp in spps {
        let start = Instant::now();
        let options = Options {
            spp: Some(spp),
            seed,
            outfile: Some(PathBuf::from("bench.exr")),
            ..Default::default()
        };
        let (mut setup, _) = api::load_scene(scene, options).map_err(|d| {
            d.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        })?;
        let stats = integrator::render(&mut setup, &Progress::default());
        let image = setup.film.image();
        let wall_s = start.elapsed().as_secs_f64();
        let rel_mse = imgdiff::diff(&image, reference)?.rel_mse;
        out.push(BenchPoint {
            who: "pbrt-rs".into(),
            spp,
            wall_s,
            rays: stats.total_rays(),
            rel_mse,
        });
    }
    Ok(out)
}

/// The scene's name without a trailing `_<spp>` (`a_point_shadow_16` -> `a_point_shadow`).
fn base_name(path: &str) -> String {
    let stem = Path::new(path)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match stem.rsplit_once('_') {
        Some((base, n)) if n.chars().all(|c| c.is_ascii_digit()) => base.to_string(),
        _ => stem,
    }
}

/// pbrt-v3's points for `scene` from a MANIFEST.tsv (image paths relative to the manifest's
/// directory after their first component, as in golden/pbrt-v3): wall time and relMSE of its
/// image against `reference`.
///
/// # Errors
/// A message if the manifest cannot be read.
pub fn pbrt_v3_points(
    manifest: &Path,
    scene: &Path,
    reference: &Image,
) -> Result<Vec<BenchPoint>, String> {
    let text =
        std::fs::read_to_string(manifest).map_err(|e| format!("{}: {e}", manifest.display()))?;
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let want = base_name(&scene.to_string_lossy());
    let mut out = Vec::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("image\t"))
    {
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() < 9 || base_name(f[1]) != want {
            continue;
        }
        let image_path = dir.join(f[0].split_once('/').map_or(f[0], |(_, rest)| rest));
        let Ok(image) = imageio::read_image(&image_path) else {
            continue;
        };
        let (Ok(spp), Ok(wall_s)) = (f[3].parse::<u32>(), f[4].parse::<f64>()) else {
            continue;
        };
        let rays = f[7].parse::<u64>().unwrap_or(0) + f[8].parse::<u64>().unwrap_or(0);
        let Ok(d) = imgdiff::diff(&image, reference) else {
            continue;
        };
        if d.rel_mse == 0.0 {
            continue; // the reference itself
        }
        out.push(BenchPoint {
            who: "pbrt-v3".into(),
            spp,
            wall_s,
            rays,
            rel_mse: d.rel_mse,
        });
    }
    out.sort_by_key(|p| p.spp);
    Ok(out)
}

/// A plain-text table of the points.
#[must_use]
pub fn table(points: &[BenchPoint]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<8} {:>6} {:>10} {:>10} {:>12}",
        "who", "spp", "wall s", "Mrays/s", "relMSE"
    );
    for p in points {
        let mrays = p.rays as f64 / p.wall_s.max(1e-9) / 1e6;
        let _ = writeln!(
            s,
            "{:<8} {:>6} {:>10.3} {:>10.2} {:>12.4e}",
            p.who, p.spp, p.wall_s, mrays, p.rel_mse
        );
    }
    s
}

#[must_use]
pub fn csv(points: &[BenchPoint]) -> String {
    let mut s = String::from("who,spp,wall_s,rays,rel_mse\n");
    for p in points {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            p.who, p.spp, p.wall_s, p.rays, p.rel_mse
        );
    }
    s
}

/// An SVG plot of relMSE against wall time, both on log scales, one polyline per renderer.
#[must_use]
pub fn svg(points: &[BenchPoint], title: &str) -> String {
    let (w, h, m) = (640.0, 420.0, 60.0);
    let usable: Vec<&BenchPoint> = points
        .iter()
        .filter(|p| p.wall_s > 0.0 && p.rel_mse > 0.0)
        .collect();
    let lx = |v: f64| v.log10();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &usable {
        x0 = x0.min(lx(p.wall_s));
        x1 = x1.max(lx(p.wall_s));
        y0 = y0.min(lx(p.rel_mse));
        y1 = y1.max(lx(p.rel_mse));
    }
    if usable.is_empty() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |v: f64| m + (lx(v) - x0) / (x1 - x0) * (w - 2.0 * m);
    let py = |v: f64| h - m - (lx(v) - y0) / (y1 - y0) * (h - 2.0 * m);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="20" text-anchor="middle">{}</text>"#,
        w / 2.0,
        xml_escape(title)
    );
    let _ = writeln!(
        s,
        r#"<rect x="{m}" y="{m}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        w - 2.0 * m,
        h - 2.0 * m
    );
    for e in x0 as i32..=x1 as i32 {
        let x = m + (e as f64 - x0) / (x1 - x0) * (w - 2.0 * m);
        let _ = writeln!(
            s,
            r#"<text x="{x}" y="{}" text-anchor="middle">1e{e} s</text>"#,
            h - m + 18.0
        );
    }
    for e in y0 as i32..=y1 as i32 {
        let y = h - m - (e as f64 - y0) / (y1 - y0) * (h - 2.0 * m);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{y}" text-anchor="end">1e{e}</text>"#,
            m - 6.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">wall time (log)</text>"#,
        w / 2.0,
        h - 15.0
    );
    let _ = writeln!(
        s,
        r#"<text x="15" y="{}" transform="rotate(-90 15 {})" text-anchor="middle">relMSE (log)</text>"#,
        h / 2.0,
        h / 2.0
    );
    for (k, (who, colour)) in [("pbrt-rs", "#c0392b"), ("pbrt-v3", "#2471a3")]
        .iter()
        .enumerate()
    {
        let pts: Vec<String> = usable
            .iter()
            .filter(|p| p.who == *who)
            .map(|p| format!("{:.1},{:.1}", px(p.wall_s), py(p.rel_mse)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
            pts.join(" ")
        );
        for p in usable.iter().filter(|p| p.who == *who) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{colour}"/>"#,
                px(p.wall_s),
                py(p.rel_mse)
            );
        }
        let ly = m + 16.0 + 16.0 * k as f64;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{ly}" fill="{colour}">{who}</text>"#,
            w - m - 70.0
        );
    }
    s.push_str("</svg>\n");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_name_drops_sample_count() {
        assert_eq!(
            base_name("scenes/synthetic/a_point_shadow_16.pbrt"),
            "a_point_shadow"
        );
        assert_eq!(base_name("scenes/dragon-mirror.pbrt"), "dragon-mirror");
        assert_eq!(
            base_name("scenes/real/rs_pbrt-cornell_box.pbrt"),
            "rs_pbrt-cornell_box"
        );
    }

    #[test]
    fn outputs_list_every_point() {
        let pts = vec![
            BenchPoint {
                who: "pbrt-rs".into(),
                spp: 4,
                wall_s: 0.5,
                rays: 1000,
                rel_mse: 0.1,
            },
            BenchPoint {
                who: "pbrt-v3".into(),
                spp: 4,
                wall_s: 1.0,
                rays: 1000,
                rel_mse: 0.1,
            },
        ];
        assert_eq!(table(&pts).lines().count(), 3);
        assert_eq!(csv(&pts).lines().count(), 3);
        let svg = svg(&pts, "t");
        assert_eq!(svg.matches("<circle").count(), 2);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    }
}
