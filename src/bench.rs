//! `pbrt-rs bench SCENE --ref REF.exr`: run time against error. Renders the scene at a series
//! of sample counts, records wall time (parse, build and render, as pbrt-v3's manifest times
//! are), rays per second and relMSE against a reference image, and prints a table; optionally
//! writes CSV and an SVG plot of error against time, with pbrt-v3's points from its manifest.
//! With `--equal-time` it also renders, for each of pbrt-v3's points, as many samples as fit
//! in pbrt-v3's wall time, and compares the two errors.
//!
//! `pbrt-rs bench-switches SCENE...`: what each switch of [`crate::skip`] saves. Renders each
//! scene with every switch on, with each one off in turn, and with all off, best of N runs
//! per thread count, timing the process's user CPU time and wall time, and checks that every
//! image equals the all-on one bit for bit.

pub mod manifest;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::prelude::*;

use crate::api::{self, Options};
use crate::imageio::{self, Image};
use crate::imgdiff;
use crate::integrator::{self, Progress};
use crate::samplers::{balanced_grid, Sampling};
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

/// How `bench` renders each point.
#[derive(Clone, Debug, Default)]
pub struct BenchRun {
    /// The samplers' seed (0 reproduces pbrt-v3).
    pub seed: u64,
    /// Renders per point, the fastest kept (at least one).
    pub runs: u32,
    /// A `Sampler` directive replacing the scene's (the render command's `--sampler`).
    pub sampler: Option<String>,
}

/// Renders `scene` at each sample count and measures it against `reference`.
///
/// # Errors
/// A message if the scene cannot be loaded or the reference read.
pub fn run(
    scene: &Path,
    reference: &Image,
    spps: &[u32],
    how: &BenchRun,
) -> Result<Vec<BenchPoint>, String> {
    spps.iter()
        .map(|&spp| render_point(scene, reference, spp, how))
        .collect()
}

/// Renders `scene` with `spp` samples per pixel `how.runs` times (at least once), timing each
/// whole run (loading included) and keeping the fastest, so that a slow spell of a shared
/// machine during one run does not count; the image is the same every time (the render is
/// deterministic), and it is measured against `reference`. The point records the count the
/// sampler took, which may differ from `spp` (the stratified sampler takes a square).
fn render_point(
    scene: &Path,
    reference: &Image,
    spp: u32,
    how: &BenchRun,
) -> Result<BenchPoint, String> {
    let render = || -> Result<(f64, u64, u64, Image, &'static str), String> {
        let start = Instant::now();
        let mut setup = load(scene, bench_options(spp, how))?;
        let taken = setup.sampler.samples_per_pixel();
        let stats = integrator::render(&mut setup, &Progress::default());
        let image = setup.film.image();
        Ok((
            start.elapsed().as_secs_f64(),
            taken,
            stats.total_rays(),
            image,
            setup.sampler.name(),
        ))
    };
    let (mut wall_s, taken, rays, image, sampler) = render()?;
    for _ in 1..how.runs {
        wall_s = wall_s.min(render()?.0);
    }
    let rel_mse = imgdiff::diff(&image, reference)?.rel_mse;
    Ok(BenchPoint {
        who: who(how, sampler),
        spp: u32::try_from(taken).unwrap_or(u32::MAX),
        wall_s,
        rays,
        rel_mse,
    })
}

fn bench_options(spp: u32, how: &BenchRun) -> Options {
    Options {
        spp: Some(spp),
        seed: how.seed,
        outfile: Some(PathBuf::from("bench.exr")),
        sampler: how.sampler.clone(),
        ..Default::default()
    }
}

/// The name of pbrt-rs's points: `pbrt-rs`, or, when `how` replaces the scene's sampler,
/// `pbrt-rs (halton)` after the sampler the render made (an unknown directive falls back to
/// Halton, with a warning, as the render command does).
fn who(how: &BenchRun, sampler: &str) -> String {
    if how.sampler.is_some() {
        format!("pbrt-rs ({sampler})")
    } else {
        "pbrt-rs".into()
    }
}

/// pbrt-rs's wall time against samples per pixel, `fixed_s + per_sample_s * spp`, fitted to
/// measured points by least squares on relative error (so a 1-spp point counts as much as a
/// 64-spp one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeModel {
    pub fixed_s: f64,
    pub per_sample_s: f64,
}

impl TimeModel {
    /// The fit to `points` with positive, finite times; `None` when there are none. With a
    /// single sample count the fixed cost is taken as zero, and it is never negative.
    #[must_use]
    pub fn fit(points: &[BenchPoint]) -> Option<TimeModel> {
        let usable: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.spp > 0 && p.wall_s.is_finite() && p.wall_s > 0.0)
            .map(|p| (f64::from(p.spp), p.wall_s))
            .collect();
        if usable.is_empty() {
            return None;
        }
        let mut sums = [0.0f64; 5]; // w, wx, wy, wxx, wxy
        for &(x, y) in &usable {
            let w = 1.0 / (y * y);
            for (sum, term) in sums.iter_mut().zip([w, w * x, w * y, w * x * x, w * x * y]) {
                *sum += term;
            }
        }
        let [sw, sx, sy, sxx, sxy] = sums;
        let det = sw * sxx - sx * sx;
        let through_zero = TimeModel {
            fixed_s: 0.0,
            per_sample_s: sxy / sxx,
        };
        if det <= 1e-12 * sw * sxx {
            return Some(through_zero);
        }
        let fixed_s = (sxx * sy - sx * sxy) / det;
        let per_sample_s = (sw * sxy - sx * sy) / det;
        if fixed_s < 0.0 || per_sample_s <= 0.0 {
            return Some(through_zero);
        }
        Some(TimeModel {
            fixed_s,
            per_sample_s,
        })
    }

    /// The most samples per pixel whose predicted wall time is at most `wall_s`; at least 1.
    #[must_use]
    pub fn spp_within(&self, wall_s: f64) -> u32 {
        let n = ((wall_s - self.fixed_s) / self.per_sample_s).floor();
        if n.is_nan() || n < 1.0 {
            1
        } else {
            n.min(f64::from(u32::MAX)) as u32
        }
    }
}

/// The sample counts to try for a wanted `spp`, most first: itself, then the largest count
/// below it that the stratified sampler takes exactly ([`balanced_grid`]) and the largest
/// power of two (which the (0,2)-sequence sampler rounds to).
fn spp_candidates(spp: u32) -> Vec<u32> {
    let spp = spp.max(1);
    let grid = (1..=spp)
        .rev()
        .find(|&n| balanced_grid(n).is_some())
        .unwrap_or(1);
    let pow2 = 1u32 << (31 - spp.leading_zeros());
    let mut c = vec![spp, grid, pow2];
    c.sort_unstable_by(|a, b| b.cmp(a));
    c.dedup();
    c
}

/// The sample count to ask for when `want` fit: the first of [`spp_candidates`] that the
/// sampler takes exactly (`taken(n)` is the count it takes when asked for `n`), failing that
/// the first it rounds down, failing that 1.
fn choose_spp(want: u32, mut taken: impl FnMut(u32) -> Result<u64, String>) -> Result<u32, String> {
    let mut below = None;
    for n in spp_candidates(want) {
        let t = taken(n)?;
        if t == u64::from(n) {
            return Ok(n);
        }
        if t <= u64::from(want) && below.is_none() {
            below = Some(n);
        }
    }
    Ok(below.unwrap_or(1))
}

/// pbrt-v3's point and pbrt-rs's render in the same wall time.
#[derive(Clone, Debug, PartialEq)]
pub struct EqualTime {
    pub pbrt_v3: BenchPoint,
    pub pbrt_rs: BenchPoint,
}

/// For each of pbrt-v3's points, renders `scene` with as many samples per pixel as
/// `model` predicts fit in pbrt-v3's wall time (a count the scene's sampler takes exactly if
/// `spp_candidates` has one, else one it rounds down) and measures its error: the
/// equal-time comparison. Each render is timed as the fastest of `how.runs`; one that still takes
/// longer than pbrt-v3 did (the fit is from this machine's times, which move) is made again
/// with fewer samples (`fewer_samples`), up to `MAX_EQUAL_TIME_TRIES` renders in all.
///
/// # Errors
/// A message if the scene cannot be loaded.
pub fn equal_time(
    scene: &Path,
    reference: &Image,
    model: TimeModel,
    pbrt_v3: &[BenchPoint],
    how: &BenchRun,
) -> Result<Vec<EqualTime>, String> {
    let mut out = Vec::new();
    for v3 in pbrt_v3 {
        let mut want = model.spp_within(v3.wall_s);
        let mut tries = 0;
        let point = loop {
            // Each try loads the scene, to ask its sampler
            let spp = choose_spp(want, |n| {
                Ok(load(scene, bench_options(n, how))?
                    .sampler
                    .samples_per_pixel())
            })?;
            let point = render_point(scene, reference, spp, how)?;
            tries += 1;
            match fewer_samples(point.spp, v3.wall_s, point.wall_s) {
                Some(n) if tries < MAX_EQUAL_TIME_TRIES => want = n,
                _ => break point,
            }
        };
        out.push(EqualTime {
            pbrt_v3: v3.clone(),
            pbrt_rs: point,
        });
    }
    Ok(out)
}

/// Renders [`equal_time`] makes for one of pbrt-v3's points at most.
const MAX_EQUAL_TIME_TRIES: u32 = 4;

/// When a render of `spp` samples took `took_s`, over the budget `budget_s` the fit predicted
/// it would meet, the count to try instead: `spp` scaled down by the overrun, and at least one
/// fewer. `None` when the render kept to the budget or had one sample.
fn fewer_samples(spp: u32, budget_s: f64, took_s: f64) -> Option<u32> {
    if took_s <= budget_s || spp <= 1 {
        return None;
    }
    let scaled = (f64::from(spp) * budget_s / took_s).floor();
    Some((scaled.max(1.0) as u32).min(spp - 1))
}

/// A plain-text table of equal-time comparisons: each renderer's samples, wall time and
/// relMSE, and pbrt-rs's relMSE over pbrt-v3's.
#[must_use]
pub fn equal_time_table(rows: &[EqualTime]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:>7} {:>9} {:>12} {:>7} {:>9} {:>12} {:>11}",
        "v3 spp", "v3 wall", "v3 relMSE", "rs spp", "rs wall", "rs relMSE", "error ratio"
    );
    for r in rows {
        let (a, b) = (&r.pbrt_v3, &r.pbrt_rs);
        let _ = writeln!(
            s,
            "{:>7} {:>9.3} {:>12.4e} {:>7} {:>9.3} {:>12.4e} {:>11.3}",
            a.spp,
            a.wall_s,
            a.rel_mse,
            b.spp,
            b.wall_s,
            b.rel_mse,
            b.rel_mse / a.rel_mse
        );
    }
    s
}

/// Loads `scene` for a benchmark; its errors become one message, without the first one's
/// `error: ` (the bench commands print their messages after one).
fn load(scene: &Path, options: Options) -> Result<crate::scene::RenderSetup, String> {
    api::load_scene(scene, options)
        .map(|(setup, _)| setup)
        .map_err(|d| {
            let text = d
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n");
            match text.strip_prefix("error: ") {
                Some(rest) => rest.to_string(),
                None => text,
            }
        })
}

/// The scene's name without a trailing `_<spp>` (`a_point_shadow_16` -> `a_point_shadow`).
fn base_name(path: &str) -> String {
    manifest::family(&manifest::stem(Path::new(path))).to_string()
}

/// pbrt-v3's points for `scene` from a MANIFEST.tsv (image paths relative to the manifest's
/// directory after their first component, as in golden/pbrt-v3): wall time and relMSE of its
/// image against `reference`.
///
/// # Errors
/// A message if the manifest cannot be read or has a malformed row.
pub fn pbrt_v3_points(
    manifest: &Path,
    scene: &Path,
    reference: &Image,
) -> Result<Vec<BenchPoint>, String> {
    let want = base_name(&scene.to_string_lossy());
    let mut out = Vec::new();
    for row in manifest::read(manifest, Path::new(""))? {
        if base_name(&row.scene.to_string_lossy()) != want {
            continue;
        }
        let Ok(image) = imageio::read_image(&row.image) else {
            continue;
        };
        let Ok(d) = imgdiff::diff(&image, reference) else {
            continue;
        };
        if d.rel_mse == 0.0 {
            continue; // the reference itself
        }
        out.push(BenchPoint {
            who: "pbrt-v3".into(),
            spp: row.spp,
            wall_s: row.wall_s,
            rays: row.rays,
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
    let w = points.iter().map(|p| p.who.len()).max().unwrap_or(0).max(8);
    let _ = writeln!(
        s,
        "{:<w$} {:>6} {:>10} {:>10} {:>12}",
        "who", "spp", "wall s", "Mrays/s", "relMSE"
    );
    for p in points {
        let mrays = p.rays as f64 / p.wall_s.max(1e-9) / 1e6;
        let _ = writeln!(
            s,
            "{:<w$} {:>6} {:>10.3} {:>10.2} {:>12.4e}",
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

/// Series colours by renderer; others take the fallbacks in turn.
const SERIES_COLOURS: [(&str, RGBColor); 2] = [
    ("pbrt-rs", RGBColor(0xc0, 0x39, 0x2b)),
    ("pbrt-v3", RGBColor(0x24, 0x71, 0xa3)),
];
const FALLBACK_COLOURS: [RGBColor; 3] = [
    RGBColor(0x1e, 0x84, 0x49),
    RGBColor(0x88, 0x4e, 0xa0),
    RGBColor(0xd6, 0x89, 0x10),
];

/// An SVG plot (made with plotters) of relMSE against wall time, both on log scales, one
/// line with points per renderer and a legend. Points whose time or relMSE is not positive
/// and finite cannot go on a log scale and are left out; with none left the axes alone are
/// drawn.
#[must_use]
pub fn svg(points: &[BenchPoint], title: &str) -> String {
    let usable: Vec<&BenchPoint> = points
        .iter()
        .filter(|p| p.wall_s.is_finite() && p.wall_s > 0.0)
        .filter(|p| p.rel_mse.is_finite() && p.rel_mse > 0.0)
        .collect();
    // Renderers in order of first appearance.
    let mut series: Vec<&str> = Vec::new();
    for p in &usable {
        if !series.contains(&p.who.as_str()) {
            series.push(&p.who);
        }
    }
    let mut s = String::new();
    // Drawing into a String cannot fail short of a plotters bug; the plot is only a
    // by-product of the run, so whatever was drawn is returned rather than panicking.
    let _ = draw_svg(&mut s, &usable, &series, title);
    s
}

fn draw_svg(
    out: &mut String,
    points: &[&BenchPoint],
    series: &[&str],
    title: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::with_string(out, (640, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let xr = log_range(points.iter().map(|p| p.wall_s));
    let yr = log_range(points.iter().map(|p| p.rel_mse));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.log_scale(), yr.log_scale())?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("relMSE")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&|v| short_number(*v))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .light_line_style(RGBColor(0xee, 0xee, 0xee))
        .draw()?;
    let mut fallback = FALLBACK_COLOURS.iter().cycle();
    for who in series {
        let colour = SERIES_COLOURS
            .iter()
            .find(|(w, _)| w == who)
            .map(|(_, c)| *c)
            .unwrap_or_else(|| *fallback.next().unwrap_or(&BLACK));
        let mut pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.who == *who)
            .map(|p| (p.wall_s, p.rel_mse))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
            .label(*who)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new([(0, 0), (20, 0)], colour.stroke_width(2))
                    + Circle::new((10, 0), 3, colour.filled())
            });
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
    }
    if !series.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// A range around `values` for a log axis: whole decades from below the least to above the
/// greatest (so one point, or equal ones, still make an axis), and 1..10 with no values.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0) {
        return 1.0..10.0;
    }
    // A little room so that no point sits on the frame.
    let lo = (lo / 1.1).log10().floor();
    let hi = (hi * 1.1).log10().ceil().max(lo + 1.0);
    10f64.powf(lo)..10f64.powf(hi)
}

/// A tick label for seconds: plain decimals from 0.01 to 10^4, exponent form outside.
fn short_number(v: f64) -> String {
    if (0.01..1e4).contains(&v.abs()) {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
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
#[must_use]
pub fn process_user_seconds() -> f64 {
    user_seconds(Who::Process)
}

/// User CPU time of the process's finished and waited-for children, seconds.
#[must_use]
pub fn children_user_seconds() -> f64 {
    user_seconds(Who::Children)
}

enum Who {
    Process,
    Children,
}

#[cfg(unix)]
fn user_seconds(who: Who) -> f64 {
    let who = match who {
        Who::Process => libc::RUSAGE_SELF,
        Who::Children => libc::RUSAGE_CHILDREN,
    };
    // SAFETY: getrusage only writes the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(who, &mut usage) } != 0 {
        return f64::NAN;
    }
    usage.ru_utime.tv_sec as f64 + usage.ru_utime.tv_usec as f64 * 1e-6
}

/// User CPU time is not measured on this platform (NaN).
#[cfg(not(unix))]
fn user_seconds(_who: Who) -> f64 {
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
    let mut setup = load(scene, options)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_model_fits_fixed_and_per_sample_costs() {
        let pts: Vec<BenchPoint> = [1, 4, 16, 64]
            .iter()
            .map(|&n| point("pbrt-rs", n, 0.08 + 0.015 * f64::from(n), 0.1))
            .collect();
        let m = TimeModel::fit(&pts).unwrap();
        assert!((m.fixed_s - 0.08).abs() < 1e-9, "{m:?}");
        assert!((m.per_sample_s - 0.015).abs() < 1e-12, "{m:?}");
        // 0.08 + 0.015 * 61 = 0.995 fits in a second; 62 samples would not.
        assert_eq!(m.spp_within(1.0), 61);
        assert_eq!(m.spp_within(0.01), 1);
        // One sample count: the cost is taken as proportional.
        let one = TimeModel::fit(&pts[2..3]).unwrap();
        assert_eq!(one.fixed_s, 0.0);
        assert!((one.spp_within(0.32 * 2.0) as i64 - 32).abs() <= 1);
        assert_eq!(TimeModel::fit(&[]), None);
        // A fit that would give a negative fixed cost goes through zero instead.
        let neg = [
            point("pbrt-rs", 1, 0.01, 0.1),
            point("pbrt-rs", 2, 0.05, 0.1),
        ];
        assert_eq!(TimeModel::fit(&neg).unwrap().fixed_s, 0.0);
    }

    #[test]
    fn an_overrun_asks_for_fewer_samples() {
        // Within the budget, or down to one sample: nothing to retry.
        assert_eq!(fewer_samples(20, 1.0, 0.99), None);
        assert_eq!(fewer_samples(20, 1.0, 1.0), None);
        assert_eq!(fewer_samples(1, 1.0, 5.0), None);
        // 10% over: the count scaled by the overrun, 20 / 1.1 -> 18.
        assert_eq!(fewer_samples(20, 1.0, 1.1), Some(18));
        // A tiny overrun still takes one sample off.
        assert_eq!(fewer_samples(20, 1.0, 1.0001), Some(19));
        // A huge one stops at one sample.
        assert_eq!(fewer_samples(20, 0.001, 1.0), Some(1));
    }

    #[test]
    fn spp_candidates_step_down_to_a_grid_and_a_power_of_two() {
        assert_eq!(spp_candidates(61), vec![61, 60, 32]);
        assert_eq!(spp_candidates(19), vec![19, 18, 16]);
        assert_eq!(spp_candidates(16), vec![16]);
        assert_eq!(spp_candidates(1), vec![1]);
        assert_eq!(spp_candidates(0), vec![1]);
        assert_eq!(spp_candidates(41), vec![41, 40, 32]);
    }

    #[test]
    fn chosen_spp_is_taken_exactly_when_a_candidate_allows() {
        // The stratified sampler: exact for near-square grids, else the nearest square
        let stratified = |n: u32| {
            Ok(balanced_grid(n).map_or_else(
                || {
                    let k = f64::from(n).sqrt().round() as u64;
                    k * k
                },
                |(x, y)| u64::from(x) * u64::from(y),
            ))
        };
        // 51 would be taken as 49; 50 is 10 x 5
        assert_eq!(choose_spp(51, stratified), Ok(50));
        assert_eq!(choose_spp(16, stratified), Ok(16));
        // The (0,2)-sequence sampler rounds up to a power of two
        let pow2 = |n: u32| Ok(u64::from(n.next_power_of_two()));
        assert_eq!(choose_spp(40, pow2), Ok(32));
        // A sampler that always takes more: one sample
        assert_eq!(choose_spp(10, |n| Ok(u64::from(n) + 100)), Ok(1));
        // One that rounds down but never exactly: the first candidate
        assert_eq!(choose_spp(10, |n| Ok(u64::from(n) - 1)), Ok(10));
        assert!(choose_spp(10, |_| Err("no".into())).is_err());
    }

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
    }

    #[test]
    fn points_are_named_after_a_replacing_sampler_and_stay_in_columns() {
        let named = |directive: Option<&str>, made: &str| {
            let how = BenchRun {
                sampler: directive.map(Into::into),
                ..Default::default()
            };
            who(&how, made)
        };
        assert_eq!(named(None, "stratified"), "pbrt-rs");
        assert_eq!(
            named(
                Some("Sampler \"sobol\" \"integer pixelsamples\" [4]"),
                "sobol"
            ),
            "pbrt-rs (sobol)"
        );
        assert_eq!(
            named(Some("Sampler \"bogus\""), "halton"),
            "pbrt-rs (halton)"
        );
        let pts = [
            point(
                &named(Some("Sampler \"02sequence\""), "02sequence"),
                16,
                0.25,
                1e-3,
            ),
            point("pbrt-v3", 16, 0.5, 2e-3),
        ];
        // Every column is padded to a fixed width, the first to the longest name
        let text = table(&pts);
        let widths: Vec<usize> = text.lines().map(str::len).collect();
        assert!(widths.iter().all(|&w| w == widths[0]), "{text}");
        assert!(text
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("pbrt-rs (02sequence) "));
    }

    fn point(who: &str, spp: u32, wall_s: f64, rel_mse: f64) -> BenchPoint {
        BenchPoint {
            who: who.into(),
            spp,
            wall_s,
            rays: 1000,
            rel_mse,
        }
    }

    fn is_svg(s: &str) -> bool {
        s.starts_with("<svg") && s.trim_end().ends_with("</svg>")
    }

    #[test]
    fn svg_has_a_line_and_points_per_series() {
        let pts = vec![
            point("pbrt-rs", 1, 0.05, 0.3),
            point("pbrt-rs", 4, 0.2, 0.08),
            point("pbrt-rs", 16, 0.8, 0.02),
            point("pbrt-v3", 1, 0.1, 0.3),
            point("pbrt-v3", 4, 0.4, 0.08),
            point("pbrt-rs", 64, 0.0, 0.01),      // no time: left out
            point("pbrt-v3", 16, 1.6, -1.0),      // no error: left out
            point("pbrt-v3", 64, f64::NAN, 0.01), // left out
        ];
        let svg = svg(&pts, "a <scene> & more");
        assert!(is_svg(&svg), "{svg}");
        // The title, escaped, and the axis names.
        assert!(svg.contains("a &lt;scene&gt; &amp; more"), "{svg}");
        assert!(svg.contains("wall time (s)") && svg.contains("relMSE"));
        // Each series: one polyline through its points and one in its legend entry, both in
        // its colour; a circle per usable point plus one per legend entry.
        for (colour, n) in [("#C0392B", 3), ("#2471A3", 2)] {
            let lines: Vec<&str> = svg
                .split("<polyline")
                .skip(1)
                .filter(|l| l[..l.find("/>").unwrap()].contains(colour))
                .collect();
            assert_eq!(lines.len(), 2, "{colour}: {svg}");
            let circles = svg
                .split("<circle")
                .skip(1)
                .filter(|c| c[..c.find("/>").unwrap()].contains(colour))
                .count();
            assert_eq!(circles, n + 1, "{colour}");
        }
        assert!(svg.contains(">\npbrt-rs\n</text>") && svg.contains(">\npbrt-v3\n</text>"));
    }

    #[test]
    fn svg_survives_empty_and_single_inputs() {
        let empty = svg(&[], "nothing");
        assert!(is_svg(&empty) && empty.contains("nothing"));
        assert!(!empty.contains("<circle"));
        let one = svg(&[point("pbrt-rs", 4, 0.5, 0.1)], "one");
        assert!(is_svg(&one));
        assert_eq!(one.matches("<circle").count(), 2); // the point and its legend entry
        let bad = svg(&[point("pbrt-rs", 4, -1.0, 0.0)], "bad");
        assert!(is_svg(&bad) && !bad.contains("<circle"));
        let same = svg(
            &[point("pbrt-rs", 4, 0.5, 0.1), point("pbrt-rs", 8, 0.5, 0.1)],
            "same",
        );
        assert!(is_svg(&same));
    }

    #[test]
    fn log_range_pads_and_widens() {
        assert_eq!(log_range(std::iter::empty()), 1.0..10.0);
        let r = log_range([2.0].into_iter());
        assert_eq!((r.start, r.end), (1.0, 10.0));
        let r = log_range([0.03, 0.04].into_iter());
        assert!((r.start - 0.01).abs() < 1e-12 && (r.end - 0.1).abs() < 1e-12);
        let r = log_range([0.01, 95.0].into_iter());
        assert!((r.start - 0.001).abs() < 1e-12 && (r.end - 1000.0).abs() < 1e-9);
    }
}
