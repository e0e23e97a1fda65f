//! `pbrt-rs bench SCENE --ref REF.exr`: run time against error. Renders the scene at a series
//! of sample counts, records wall time (parse, build and render, as pbrt-v3's manifest times
//! are), rays per second and relMSE against a reference image, and prints a table; optionally
//! writes CSV and an SVG plot of error against time, with pbrt-v3's points from its manifest.
//!
//! `pbrt-rs bench-switches SCENE...`: what each switch of [`crate::skip`] saves. Renders each
//! scene with every switch on, with each one off in turn, and with all off, best of N runs
//! per thread count, timing the process's user CPU time and wall time, and checks that every
//! image equals the all-on one bit for bit.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::api::{self, Options};
use crate::imageio::{self, Image};
use crate::imgdiff;
use crate::integrator::{self, Progress};
use crate::skip::Skips;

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

/// The best of several renders of one scene with one setting of the skip switches.
#[derive(Clone, Debug, PartialEq)]
pub struct SwitchTiming {
    pub scene: String,
    pub threads: usize,
    /// `all on`, `no NAME`, `all off` or `only NAME`.
    pub config: String,
    pub skips: Skips,
    /// Least user CPU time of the process over the runs (all threads), seconds.
    pub user_s: f64,
    /// Least wall time over the runs, seconds.
    pub wall_s: f64,
    /// Whether every run's image equals the first all-on image bit for bit.
    pub identical: bool,
}

/// The settings [`run_switches`] measures: all on, each switch off, all off, and with `alone`
/// also each switch on by itself.
#[must_use]
pub fn switch_configs(alone: bool) -> Vec<(String, Skips)> {
    let mut out = vec![("all on".to_string(), Skips::ALL)];
    for name in Skips::NAMES {
        out.push((
            format!("no {name}"),
            Skips::ALL.with(name, false).unwrap_or(Skips::ALL),
        ));
    }
    out.push(("all off".to_string(), Skips::NONE));
    if alone {
        for name in Skips::NAMES {
            out.push((
                format!("only {name}"),
                Skips::NONE.with(name, true).unwrap_or(Skips::NONE),
            ));
        }
    }
    out
}

/// User CPU time of the whole process so far (every thread, finished ones too), seconds.
#[cfg(unix)]
#[must_use]
pub fn process_user_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } != 0 {
        return f64::NAN;
    }
    usage.ru_utime.tv_sec as f64 + usage.ru_utime.tv_usec as f64 * 1e-6
}

/// User CPU time is not measured on this platform (NaN).
#[cfg(not(unix))]
#[must_use]
pub fn process_user_seconds() -> f64 {
    f64::NAN
}

/// Whether two images have the same pixels, bit for bit.
#[must_use]
pub fn same_pixels(a: &Image, b: &Image) -> bool {
    a.width == b.width
        && a.height == b.height
        && a.pixels
            .iter()
            .zip(&b.pixels)
            .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits))
}

/// Renders `scene` (loaded once) with each of `configs`, `runs` times per thread count in
/// `threads`, calling `report` after each setting.
///
/// # Errors
/// A message if the scene cannot be loaded or a thread pool started.
pub fn run_switches(
    scene: &Path,
    configs: &[(String, Skips)],
    threads: &[usize],
    runs: usize,
    spp: Option<u32>,
    report: &mut dyn FnMut(&SwitchTiming),
) -> Result<Vec<SwitchTiming>, String> {
    let options = Options {
        spp,
        outfile: Some(PathBuf::from("bench.exr")),
        ..Default::default()
    };
    let (mut setup, _) = api::load_scene(scene, options).map_err(|d| {
        d.iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    })?;
    let fresh_film = setup.film.clone();
    let name = scene.display().to_string();
    let mut reference: Option<Image> = None;
    let mut out = Vec::new();
    for &n in threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .stack_size(integrator::RENDER_STACK_BYTES)
            .build()
            .map_err(|e| format!("cannot start {n} threads: {e}"))?;
        for (config, skips) in configs {
            let mut t = SwitchTiming {
                scene: name.clone(),
                threads: n,
                config: config.clone(),
                skips: *skips,
                user_s: f64::INFINITY,
                wall_s: f64::INFINITY,
                identical: true,
            };
            for _ in 0..runs.max(1) {
                setup.film = fresh_film.clone();
                setup.skips = *skips;
                let (user0, wall0) = (process_user_seconds(), Instant::now());
                pool.install(|| integrator::render(&mut setup, &Progress::default()));
                t.wall_s = t.wall_s.min(wall0.elapsed().as_secs_f64());
                t.user_s = t.user_s.min(process_user_seconds() - user0);
                let image = setup.film.image();
                match &reference {
                    Some(r) => t.identical &= same_pixels(r, &image),
                    None => reference = Some(image),
                }
            }
            report(&t);
            out.push(t);
        }
    }
    Ok(out)
}

/// A Markdown table of what each switch saves: per scene and thread count, the all-on and
/// all-off user times, then for each switch the user time it saves (its `no NAME` time minus
/// the all-on time) in seconds and as a share of the `no NAME` time; `*` marks an image that
/// differs from the all-on one.
#[must_use]
pub fn switch_table(timings: &[SwitchTiming]) -> String {
    let mut s = String::from("| scene | threads | all off user s | all on user s | all saves |");
    for name in Skips::NAMES {
        let _ = write!(s, " {name} saves |");
    }
    s.push_str("\n| --- | --- | --- | --- | --- |");
    s.push_str(&" --- |".repeat(Skips::NAMES.len()));
    s.push('\n');
    let mut keys: Vec<(&str, usize)> = Vec::new();
    for t in timings {
        if !keys.contains(&(t.scene.as_str(), t.threads)) {
            keys.push((t.scene.as_str(), t.threads));
        }
    }
    for (scene, threads) in keys {
        let find = |config: &str| {
            timings
                .iter()
                .find(|t| t.scene == scene && t.threads == threads && t.config == config)
        };
        let Some(on) = find("all on") else { continue };
        let saved = |t: Option<&SwitchTiming>| match t {
            Some(t) => format!(
                "{:.3} s ({:.1}%){}",
                t.user_s - on.user_s,
                100.0 * (t.user_s - on.user_s) / t.user_s,
                if t.identical { "" } else { " *" }
            ),
            None => "-".into(),
        };
        let off = find("all off");
        let _ = write!(
            s,
            "| {} | {threads} | {} | {:.3} | {} |",
            base_name(scene),
            off.map_or("-".into(), |t| format!("{:.3}", t.user_s)),
            on.user_s,
            saved(off)
        );
        for name in Skips::NAMES {
            let _ = write!(s, " {} |", saved(find(&format!("no {name}"))));
        }
        s.push('\n');
    }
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
    fn switch_table_has_a_row_per_scene_and_thread_count() {
        let configs = switch_configs(false);
        assert_eq!(configs.len(), Skips::NAMES.len() + 2);
        assert_eq!(configs[0].1, Skips::ALL);
        assert_eq!(configs.last().unwrap().1, Skips::NONE);
        let timings: Vec<SwitchTiming> = [1, 2]
            .iter()
            .flat_map(|&threads| {
                configs.iter().map(move |(config, skips)| SwitchTiming {
                    scene: "scenes/x.pbrt".into(),
                    threads,
                    config: config.clone(),
                    skips: *skips,
                    user_s: if *skips == Skips::ALL { 1.0 } else { 2.0 },
                    wall_s: 1.0,
                    identical: true,
                })
            })
            .collect();
        let table = switch_table(&timings);
        assert_eq!(table.lines().count(), 4, "{table}");
        assert!(
            table.contains("| x | 2 | 2.000 | 1.000 | 1.000 s (50.0%) |"),
            "{table}"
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
