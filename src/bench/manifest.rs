//! `pbrt-rs bench-manifest MANIFEST.tsv`: every row of pbrt-v3's reference manifest rendered
//! again by pbrt-rs, as pbrt-v3 rendered it (the row's sample count, or the `Sampler`
//! directive of its sampler column), timed as whole processes with `--nthreads`, the rows
//! taken round-robin for several rounds and each row's fastest run kept, beside pbrt-v3's
//! times and both renderers' relMSE against the row's reference image.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::imageio::{self, Image};
use crate::imgdiff;

/// The fewest samples per pixel of a reference image (the manifest's are 256 or 1024).
const MIN_REFERENCE_SPP: u32 = 256;

/// One row of a MANIFEST.tsv, its paths resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// pbrt-v3's image: relative to the manifest's directory after its first component.
    pub image: PathBuf,
    /// The scene, relative to the root given.
    pub scene: PathBuf,
    /// The `Sampler` directive pbrt-v3 used instead of the scene's, if any.
    pub sampler: Option<String>,
    /// pbrt-v3's samples per pixel, wall and user time (seconds; user time of both threads)
    /// and camera plus shadow rays.
    pub spp: u32,
    pub wall_s: f64,
    pub user_s: f64,
    pub rays: u64,
}

impl Row {
    /// The image's name without its directory and extension (`a_point_shadow_16`).
    #[must_use]
    pub fn name(&self) -> String {
        stem(&self.image)
    }
}

/// A path's file name without its extension.
#[must_use]
pub fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The scene family of a scene or image name: without its `_<spp>` or `_default` suffix
/// (`a_point_shadow_16` -> `a_point_shadow`).
#[must_use]
pub fn family(name: &str) -> &str {
    match name.rsplit_once('_') {
        Some((base, n))
            if n == "default" || (!n.is_empty() && n.bytes().all(|c| c.is_ascii_digit())) =>
        {
            base
        }
        _ => name,
    }
}

/// Reads a MANIFEST.tsv (`image scene sampler spp wall_s user_s maxrss camera_rays
/// shadow_rays`, `#` comments and the header line skipped), resolving images against the
/// manifest's directory (dropping their first component, `refs/`) and scenes against `root`.
///
/// # Errors
/// A message naming the file and line when the manifest cannot be read or a row is malformed.
pub fn read(manifest: &Path, root: &Path) -> Result<Vec<Row>, String> {
    let text =
        std::fs::read_to_string(manifest).map_err(|e| format!("{}: {e}", manifest.display()))?;
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.is_empty() || line.starts_with('#') || line.starts_with("image\t") {
            continue;
        }
        let bad = |what: &str| format!("{}:{}: {what}", manifest.display(), i + 1);
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() < 9 {
            return Err(bad("expected 9 tab-separated fields"));
        }
        let seconds = |k: usize| {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
        };
        let (Ok(spp), Some(wall_s), Some(user_s)) = (f[3].parse::<u32>(), seconds(4), seconds(5))
        else {
            return Err(bad("spp, wall_s or user_s is not a positive number"));
        };
        if f[2].trim().is_empty() {
            return Err(bad(
                "the sampler column is empty (\"as in scene\" or a Sampler directive)",
            ));
        }
        rows.push(Row {
            image: dir.join(f[0].split_once('/').map_or(f[0], |(_, rest)| rest)),
            scene: root.join(f[1]),
            sampler: (f[2] != "as in scene").then(|| f[2].to_string()),
            spp,
            wall_s,
            user_s,
            rays: f[7].parse::<u64>().unwrap_or(0) + f[8].parse::<u64>().unwrap_or(0),
        });
    }
    Ok(rows)
}

/// The reference image for `row`: the most-sampled image, at `MIN_REFERENCE_SPP` or more,
/// of the row's scene family in `rows`; failing one, of the family named by the name cut at
/// its last `-`, and so on (`a_point_shadow-halton-gaussian_16` -> `a_point_shadow_1024`).
#[must_use]
pub fn reference_for<'a>(row: &Row, rows: &'a [Row]) -> Option<&'a Row> {
    let name = row.name();
    let mut want = family(&name);
    loop {
        let best = rows
            .iter()
            .filter(|r| r.spp >= MIN_REFERENCE_SPP && family(&r.name()) == want)
            .max_by_key(|r| r.spp);
        if best.is_some() {
            return best;
        }
        want = want.rsplit_once('-')?.0;
    }
}

/// One row measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    pub row: Row,
    /// The fastest run's wall and user time (user time `NaN` where it is not measured).
    pub wall_s: f64,
    pub user_s: f64,
    /// pbrt-rs's and pbrt-v3's relMSE against the reference; pbrt-v3's is `None` for the
    /// reference itself.
    pub rel_mse: f64,
    pub v3_rel_mse: Option<f64>,
    pub reference: String,
    /// The other build's runs of the row, with [`Settings::against`].
    pub against: Option<Against>,
}

/// A row rendered by the other build given with [`Settings::against`].
#[derive(Clone, Debug, PartialEq)]
pub struct Against {
    /// Its fastest run's wall and user time.
    pub wall_s: f64,
    pub user_s: f64,
    /// Its image is pixel for pixel this build's.
    pub same_image: bool,
}

/// What a run of `pbrt-rs` for a row takes: the row's sampler or sample count.
fn render_args(row: &Row, nthreads: usize, seed: u64, out: &Path) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> = vec![
        "--quiet".into(),
        "--nthreads".into(),
        nthreads.to_string().into(),
        "--seed".into(),
        seed.to_string().into(),
    ];
    match &row.sampler {
        Some(directive) => args.extend(["--sampler".into(), directive.into()]),
        None => args.extend(["--spp".into(), row.spp.to_string().into()]),
    }
    args.extend([row.scene.clone().into_os_string(), "-o".into(), out.into()]);
    args
}

/// How [`run`] renders the rows.
#[derive(Clone, Copy, Debug)]
pub struct Settings<'a> {
    /// The `pbrt-rs` binary.
    pub exe: &'a Path,
    /// Rounds over all rows (at least one); each row's fastest run is kept.
    pub rounds: u32,
    pub nthreads: usize,
    pub seed: u64,
    /// Where the images go.
    pub scratch: &'a Path,
    /// Another `pbrt-rs` binary, run on each row right after this one (right before it in
    /// every other round), so that both builds see the same state of the machine.
    pub against: Option<&'a Path>,
}

/// Renders each of `rows` (references looked up in `all`, the whole manifest) as `settings`
/// say, round-robin, keeping each row's fastest run, and measures the images against their
/// references. `progress` is told of every run.
///
/// # Errors
/// A message if a reference cannot be found or read, or a render fails.
pub fn run(
    rows: &[Row],
    all: &[Row],
    settings: &Settings,
    progress: &mut dyn FnMut(u32, &Row, f64),
) -> Result<Vec<Measured>, String> {
    let read_image = imageio::read_image;
    // Everything a row needs besides its render is checked before the first render, so that
    // a bad row does not end a long run at its end
    let mut references: HashMap<PathBuf, Image> = HashMap::new();
    let mut checked = Vec::new();
    for row in rows {
        let reference = reference_for(row, all)
            .ok_or_else(|| format!("no reference image (256 spp or more) for {}", row.name()))?;
        if !row.scene.is_file() {
            return Err(format!("{}: no such scene file", row.scene.display()));
        }
        if !references.contains_key(&reference.image) {
            let image = read_image(&reference.image)?;
            references.insert(reference.image.clone(), image);
        }
        let v3_rel_mse = if reference.image == row.image {
            None
        } else {
            let image = read_image(&row.image)?;
            Some(imgdiff::diff(&image, &references[&reference.image])?.rel_mse)
        };
        checked.push((reference, v3_rel_mse));
    }
    // Named by build and row, so rows whose images share a name keep apart
    let out_path = |build: &str, i: usize, row: &Row| {
        settings
            .scratch
            .join(format!("{build}-{i}-{}.exr", row.name()))
    };
    let time_run = |exe: &Path, out: &Path, row: &Row| -> Result<(f64, f64), String> {
        let user0 = super::children_user_seconds();
        let start = Instant::now();
        let status = Command::new(exe)
            .args(render_args(row, settings.nthreads, settings.seed, out))
            .status()
            .map_err(|e| format!("{}: {e}", exe.display()))?;
        let wall_s = start.elapsed().as_secs_f64();
        let user_s = super::children_user_seconds() - user0;
        if !status.success() {
            return Err(format!(
                "rendering {} with {} failed ({status})",
                row.scene.display(),
                exe.display()
            ));
        }
        Ok((wall_s, user_s))
    };
    let keep_fastest = |best: &mut (f64, f64), run: (f64, f64)| {
        if run.0 < best.0 {
            *best = run;
        }
    };
    let mut best = vec![(f64::INFINITY, f64::NAN); rows.len()];
    let mut best_other = best.clone();
    let mut run_other = |i: usize, row: &Row| -> Result<(), String> {
        if let Some(other) = settings.against {
            let run = time_run(other, &out_path("other", i, row), row)?;
            keep_fastest(&mut best_other[i], run);
        }
        Ok(())
    };
    for round in 0..settings.rounds.max(1) {
        for (i, row) in rows.iter().enumerate() {
            let other_first = round % 2 == 1;
            if other_first {
                run_other(i, row)?;
            }
            let this = time_run(settings.exe, &out_path("this", i, row), row)?;
            progress(round, row, this.0);
            keep_fastest(&mut best[i], this);
            if !other_first {
                run_other(i, row)?;
            }
        }
    }
    let mut out = Vec::new();
    for (i, ((row, (wall_s, user_s)), (reference, v3_rel_mse))) in
        rows.iter().zip(best).zip(checked).enumerate()
    {
        let image = read_image(&out_path("this", i, row))?;
        let rel_mse = imgdiff::diff(&image, &references[&reference.image])?.rel_mse;
        let against = match settings.against {
            Some(_) => {
                let other = read_image(&out_path("other", i, row))?;
                let (wall_s, user_s) = best_other[i];
                Some(Against {
                    wall_s,
                    user_s,
                    same_image: super::same_pixels(&image, &other),
                })
            }
            None => None,
        };
        out.push(Measured {
            row: row.clone(),
            wall_s,
            user_s,
            rel_mse,
            v3_rel_mse,
            reference: reference.name(),
            against,
        });
    }
    Ok(out)
}

/// The median of `values` (which it sorts), `None` if there are none.
fn median(values: &mut [f64]) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some(0.5 * (values[n / 2 - 1] + values[n / 2])),
    }
}

/// The measured rows as a markdown table, with the median wall ratio and the rows at or
/// below 0.5x over the rows where pbrt-v3 took at least `min_wall_s`. Rows measured against
/// another build also show its times, this build's wall time over its, and whether the
/// images are the same, and the summary gives the other build's median too.
#[must_use]
pub fn table(measured: &[Measured], min_wall_s: f64) -> String {
    use std::fmt::Write as _;
    let against = measured.iter().any(|m| m.against.is_some());
    let mut s = String::from(
        "| image | spp | pbrt-rs wall / user s | pbrt-v3 wall / user s | wall ratio | user ratio | pbrt-rs relMSE | pbrt-v3 relMSE | reference |",
    );
    if against {
        s.push_str(" other build wall / user s | wall over other's | same image |");
    }
    s.push_str("\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    if against {
        s.push_str(" --- | --- | --- |");
    }
    s.push('\n');
    for m in measured {
        let r = &m.row;
        let v3 = m
            .v3_rel_mse
            .map_or_else(|| "(the reference)".to_string(), |e| format!("{e:.4e}"));
        let _ = write!(
            s,
            "| {} | {} | {:.2} / {:.2} | {} / {} | {:.2} | {:.2} | {:.4e} | {v3} | {} |",
            r.name(),
            r.spp,
            m.wall_s,
            m.user_s,
            r.wall_s,
            r.user_s,
            m.wall_s / r.wall_s,
            m.user_s / r.user_s,
            m.rel_mse,
            m.reference,
        );
        if let Some(a) = &m.against {
            let same = if a.same_image { "yes" } else { "no" };
            let _ = write!(
                s,
                " {:.2} / {:.2} | {:.3} | {same} |",
                a.wall_s,
                a.user_s,
                m.wall_s / a.wall_s
            );
        }
        s.push('\n');
    }
    let timed: Vec<&Measured> = measured
        .iter()
        .filter(|m| m.row.wall_s >= min_wall_s)
        .collect();
    let mut ratios: Vec<f64> = timed.iter().map(|m| m.wall_s / m.row.wall_s).collect();
    if let Some(median) = median(&mut ratios) {
        let n = ratios.len();
        let at_half = ratios.iter().filter(|&&r| r <= 0.5).count();
        let _ = writeln!(
            s,
            "\n{n} rows where pbrt-v3 took at least {min_wall_s} s: median wall ratio {median:.3}, {at_half} at or below 0.5"
        );
    }
    let mut other_ratios: Vec<f64> = timed
        .iter()
        .filter_map(|m| Some(m.against.as_ref()?.wall_s / m.row.wall_s))
        .collect();
    if let Some(median) = median(&mut other_ratios) {
        let at_half = other_ratios.iter().filter(|&&r| r <= 0.5).count();
        let _ = writeln!(
            s,
            "the other build on those rows: median wall ratio {median:.3}, {at_half} at or below 0.5"
        );
    }
    let mut over_other: Vec<f64> = measured
        .iter()
        .filter_map(|m| Some(m.wall_s / m.against.as_ref()?.wall_s))
        .collect();
    if let Some(median) = median(&mut over_other) {
        let differ = measured
            .iter()
            .filter(|m| m.against.as_ref().is_some_and(|a| !a.same_image))
            .count();
        let _ = writeln!(
            s,
            "this build's wall time over the other's, all {} rows: median {median:.3}; {differ} images differ",
            over_other.len()
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(image: &str, spp: u32) -> Row {
        Row {
            image: PathBuf::from(image),
            scene: PathBuf::new(),
            sampler: None,
            spp,
            wall_s: 1.0,
            user_s: 2.0,
            rays: 0,
        }
    }

    #[test]
    fn the_manifest_is_read_with_its_paths_resolved() {
        let dir =
            std::env::temp_dir().join(format!("pbrt-rs-manifest-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("MANIFEST.tsv");
        let header = "# comment\nimage\tscene\tsampler\tspp\twall_s\tuser_s\tmaxrss_MiB\tcamera_rays\tshadow_rays\n";
        let halton = "Sampler \"halton\" \"integer pixelsamples\" [1024]";
        std::fs::write(
            &path,
            format!(
                "{header}refs/s/a_4.exr\tscenes/s/a_4.pbrt\tas in scene\t4\t0.5\t0.9\t10\t100\t20\n\
                 refs/r/b_1024.exr\tscenes/r/b.pbrt\t{halton}\t1024\t9\t17\t10\t1\t2\n"
            ),
        )
        .unwrap();
        let rows = read(&path, Path::new("/root")).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].image, dir.join("s/a_4.exr"));
        assert_eq!(rows[0].scene, Path::new("/root/scenes/s/a_4.pbrt"));
        assert_eq!(rows[0].sampler, None);
        assert_eq!(
            (rows[0].spp, rows[0].wall_s, rows[0].user_s, rows[0].rays),
            (4, 0.5, 0.9, 120)
        );
        assert_eq!(rows[1].sampler.as_deref(), Some(halton));
        // Malformed rows are errors naming the line
        for (bad, what) in [
            ("refs/a.exr\tscenes/a.pbrt\tas in scene\t4\n", "expected 9"),
            (
                "refs/a.exr\tscenes/a.pbrt\tas in scene\tfour\t1\t1\t1\t1\t1\n",
                "not a positive number",
            ),
            (
                "refs/a.exr\tscenes/a.pbrt\tas in scene\t4\t0\t1\t1\t1\t1\n",
                "not a positive number",
            ),
            (
                "refs/a.exr\tscenes/a.pbrt\t\t4\t1\t1\t1\t1\t1\n",
                "sampler column is empty",
            ),
        ] {
            std::fs::write(&path, format!("{header}{bad}")).unwrap();
            let e = read(&path, Path::new(".")).unwrap_err();
            assert!(e.contains("MANIFEST.tsv:3:") && e.contains(what), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn family_drops_the_sample_count() {
        assert_eq!(family("a_point_shadow_16"), "a_point_shadow");
        assert_eq!(
            family("bitterli-cornell-box_default"),
            "bitterli-cornell-box"
        );
        assert_eq!(family("dragon-mirror"), "dragon-mirror");
        assert_eq!(family("x_"), "x_");
    }

    #[test]
    fn references_are_the_most_sampled_image_of_the_family() {
        let rows = [
            row("s/a_point_shadow_1.exr", 1),
            row("s/a_point_shadow_1024.exr", 1024),
            row("s/a_point_shadow-halton-gaussian_16.exr", 16),
            row("s/cpbrt-dragon_default.exr", 16),
            row("s/cpbrt-dragon_256.exr", 256),
            row("s/lonely_4.exr", 4),
            row("s/lonely_64.exr", 64),
        ];
        let name = |r: Option<&Row>| r.map(Row::name);
        // (A sampler variant, row 2, has no reference of its own: its base scene's)
        let expected = [
            (0, "a_point_shadow_1024"),
            (1, "a_point_shadow_1024"),
            (2, "a_point_shadow_1024"),
            (3, "cpbrt-dragon_256"),
        ];
        for (i, reference) in expected {
            assert_eq!(
                name(reference_for(&rows[i], &rows)),
                Some(reference.into()),
                "row {i}"
            );
        }
        // 64 samples are not a reference
        assert_eq!(reference_for(&rows[5], &rows), None);
    }

    #[test]
    fn a_row_renders_with_its_sampler_or_its_count() {
        let mut r = row("s/x_16.exr", 16);
        r.scene = PathBuf::from("scenes/x.pbrt");
        let args = |r: &Row| -> Vec<String> {
            render_args(r, 2, 0, Path::new("o.exr"))
                .iter()
                .map(|a| a.to_string_lossy().into_owned())
                .collect()
        };
        let plain = args(&r);
        assert!(plain.windows(2).any(|w| w == ["--spp", "16"]), "{plain:?}");
        r.sampler = Some("Sampler \"halton\" \"integer pixelsamples\" [16]".into());
        let halton = args(&r);
        assert!(
            halton
                .windows(2)
                .any(|w| w[0] == "--sampler" && w[1].starts_with("Sampler \"halton\"")),
            "{halton:?}"
        );
        assert!(!halton.iter().any(|a| a == "--spp"), "{halton:?}");
        assert_eq!(
            &halton[halton.len() - 3..],
            ["scenes/x.pbrt", "-o", "o.exr"]
        );
    }

    /// A 4-spp row that pbrt-v3 rendered in `v3_wall` seconds and pbrt-rs in `wall`.
    fn measured(image: &str, v3_wall: f64, wall: f64, against: Option<Against>) -> Measured {
        Measured {
            row: Row {
                wall_s: v3_wall,
                ..row(image, 4)
            },
            wall_s: wall,
            user_s: wall * 2.0,
            rel_mse: 1e-3,
            v3_rel_mse: Some(2e-3),
            reference: "r_1024".into(),
            against,
        }
    }

    #[test]
    fn the_table_has_a_row_each_and_the_median_over_the_long_rows() {
        let m = |image: &str, v3_wall: f64, wall: f64| measured(image, v3_wall, wall, None);
        let t = table(
            &[
                m("s/a_4.exr", 1.0, 0.4),
                m("s/b_4.exr", 1.0, 0.6),
                m("s/c_4.exr", 0.1, 0.09),
            ],
            0.2,
        );
        assert_eq!(
            t.lines()
                .filter(|l| l.starts_with("| ")
                    && !l.starts_with("| image")
                    && !l.starts_with("| ---"))
                .count(),
            3,
            "{t}"
        );
        assert!(t.contains("2 rows where pbrt-v3 took at least 0.2 s: median wall ratio 0.500, 1 at or below 0.5"), "{t}");
        assert!(!t.contains("other"), "{t}");
    }

    #[test]
    fn against_another_build_the_table_shows_both_and_their_ratio() {
        let m = |image: &str, v3_wall: f64, wall: f64, other: f64, same_image| {
            let against = Against {
                wall_s: other,
                user_s: other * 2.0,
                same_image,
            };
            measured(image, v3_wall, wall, Some(against))
        };
        let t = table(
            &[
                m("s/a_4.exr", 1.0, 0.4, 0.5, true),
                m("s/b_4.exr", 1.0, 0.6, 0.6, true),
                m("s/c_4.exr", 0.1, 0.09, 0.1, false),
            ],
            0.2,
        );
        assert!(t.contains("| a_4 | 4 | 0.40 / 0.80 | 1 / 2 | 0.40 | 0.40 | 1.0000e-3 | 2.0000e-3 | r_1024 | 0.50 / 1.00 | 0.800 | yes |"), "{t}");
        assert!(t.contains("| c_4 |") && t.contains("| 0.900 | no |"), "{t}");
        assert!(t.contains("2 rows where pbrt-v3 took at least 0.2 s: median wall ratio 0.500, 1 at or below 0.5"), "{t}");
        assert!(
            t.contains("the other build on those rows: median wall ratio 0.550, 1 at or below 0.5"),
            "{t}"
        );
        assert!(t.contains("this build's wall time over the other's, all 3 rows: median 0.900; 1 images differ"), "{t}");
    }
}
