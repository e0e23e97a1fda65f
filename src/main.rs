//! The `pbrt-rs` command: `pbrt-rs [options] scene.pbrt...` renders a pbrt-v3 scene;
//! `pbrt-rs imgdiff A.exr B.exr` compares two images.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Parser;
use pbrt_rs::api::{self, Options};
use pbrt_rs::film::Film;
use pbrt_rs::integrator::{self, Progress, RenderStats};
use pbrt_rs::scene::RenderSetup;
use pbrt_rs::skip::Skips;
use pbrt_rs::{bench, imageio, imgdiff};

/// Renders pbrt-v3 scene files with pbrt-v3's Whitted integrator.
#[derive(Parser, Debug)]
#[command(name = "pbrt-rs", version, about)]
struct Cli {
    /// Scene files, read in order as one scene.
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Number of render threads (default: all cores).
    #[arg(long)]
    nthreads: Option<usize>,
    /// Output image (.exr, .png or .pfm); overrides the Film's "filename".
    #[arg(short = 'o', long = "outfile")]
    outfile: Option<PathBuf>,
    /// Samples per pixel, overriding the Sampler's.
    #[arg(long)]
    spp: Option<u32>,
    /// A Sampler directive replacing the scene's, e.g.
    /// 'Sampler "halton" "integer pixelsamples" [1024]'.
    #[arg(long, value_name = "DIRECTIVE")]
    sampler: Option<String>,
    /// Seed for the samplers' randomization; 0 reproduces pbrt-v3.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// No progress bar, warnings or summary; errors are still printed.
    #[arg(long)]
    quiet: bool,
    /// Render only the part of the image in [x0,x1]x[y0,y1] (NDC, as pbrt-v3).
    #[arg(long, num_args = 4, value_names = ["X0", "X1", "Y0", "Y1"], allow_negative_numbers = true)]
    cropwindow: Option<Vec<f32>>,
    /// Print the parsed scene in normalized pbrt-v3 syntax and exit.
    #[arg(long)]
    cat: bool,
    /// Also write a per-pixel variance estimate of the image (EXR) to this file.
    #[arg(long)]
    variance: Option<PathBuf>,
    /// Write the image rendered so far every SECONDS seconds while rendering (pbrt-v4's option).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    write_partial_images: Option<f64>,
    /// Turn off skipping of unused work (comma-separated: surface, specular, lights,
    /// samples, tables, occluders, or all); the image is the same, only slower. For
    /// benchmarking.
    #[arg(long = "no-skip", value_name = "LIST", hide = true, value_parser = parse_skips)]
    no_skip: Option<Skips>,
    /// Accepted for pbrt-v3 compatibility; has no effect.
    #[arg(long, short = 'v')]
    verbose: bool,
    /// pbrt-v3's quick render (fewer samples); not supported, reported and ignored.
    #[arg(long)]
    quick: bool,
    /// pbrt-v3's conversion of meshes to PLY files; not supported by pbrt-rs.
    #[arg(long)]
    toply: bool,
    /// pbrt-v3's logging options, accepted and ignored.
    #[arg(long, value_name = "DIR")]
    logdir: Option<PathBuf>,
    #[arg(long, hide = true)]
    logtostderr: bool,
    #[arg(long, hide = true, value_name = "N")]
    minloglevel: Option<i32>,
    #[arg(long = "v", hide = true, value_name = "N")]
    log_verbosity: Option<i32>,
}

/// `pbrt-rs imgdiff A B [--diff OUT]`: prints MSE, relMSE, MAE, mean ratio and the worst block.
#[derive(Parser, Debug)]
#[command(name = "pbrt-rs imgdiff")]
struct ImgdiffCli {
    /// The image under test.
    a: PathBuf,
    /// The reference image.
    b: PathBuf,
    /// Write |A - B| to this image.
    #[arg(long)]
    diff: Option<PathBuf>,
}

/// `pbrt-rs bench SCENE --ref REF.exr`: renders at several sample counts and prints time
/// against error, with pbrt-v3's points from its manifest.
#[derive(Parser, Debug)]
#[command(name = "pbrt-rs bench")]
struct BenchCli {
    scene: PathBuf,
    /// High-sample reference image.
    #[arg(long = "ref")]
    reference: PathBuf,
    /// Sample counts to render, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64")]
    spp: Vec<u32>,
    /// pbrt-v3's MANIFEST.tsv, for its points on the same scene.
    #[arg(long)]
    manifest: Option<PathBuf>,
    /// Also render, for each of pbrt-v3's points, as many samples as fit in its wall time
    /// (from a fit of this run's times) and compare the errors. Needs --manifest.
    #[arg(long)]
    equal_time: bool,
    /// Render each point this many times and keep the fastest (the image is the same), so a
    /// slow spell of the machine during one run does not count.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    runs: u32,
    #[arg(long)]
    csv: Option<PathBuf>,
    #[arg(long)]
    svg: Option<PathBuf>,
    #[arg(long)]
    nthreads: Option<usize>,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A `Sampler` directive replacing the scene's, as the render command's --sampler (its
    /// sample count is replaced by each point's): to compare another sampler's error at equal
    /// time.
    #[arg(long, value_name = "DIRECTIVE")]
    sampler: Option<String>,
}

/// `pbrt-rs bench-switches SCENE...`: what each skip switch saves (user CPU time, best of
/// `--runs`), and whether every image stays bit-identical.
#[derive(Parser, Debug)]
#[command(name = "pbrt-rs bench-switches")]
struct BenchSwitchesCli {
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Thread counts to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Renders per setting; the least time counts.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Samples per pixel, overriding the scenes'.
    #[arg(long)]
    spp: Option<u32>,
    /// Also measure each switch on by itself (against all off).
    #[arg(long)]
    alone: bool,
}

/// `pbrt-rs bench-manifest MANIFEST.tsv`: every row of pbrt-v3's reference manifest rendered
/// again as pbrt-v3 rendered it, round-robin, beside pbrt-v3's times and errors.
#[derive(Parser, Debug)]
#[command(name = "pbrt-rs bench-manifest")]
struct BenchManifestCli {
    manifest: PathBuf,
    /// The directory the manifest's scene paths start from.
    #[arg(long, default_value = ".")]
    root: PathBuf,
    /// Rounds over the rows; each row's fastest run counts.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    rounds: u32,
    #[arg(long, default_value_t = 2)]
    nthreads: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Only the rows whose image name contains one of these (repeatable).
    #[arg(long)]
    only: Vec<String>,
    /// Only the rows of at most this many samples per pixel.
    #[arg(long)]
    max_spp: Option<u32>,
    /// The summary's median leaves out rows where pbrt-v3 took less than this (seconds).
    #[arg(long, default_value_t = 0.2)]
    min_wall: f64,
    /// Another pbrt-rs binary to run on every row beside this one, alternating which goes
    /// first, so that a change is measured against the build before it on the same state of
    /// the machine.
    #[arg(long, value_name = "PBRT_RS")]
    against: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("imgdiff") => return imgdiff_main(ImgdiffCli::parse_from(args.iter().skip(1))),
        Some("bench") => return bench_main(BenchCli::parse_from(args.iter().skip(1))),
        Some("bench-switches") => {
            return bench_switches_main(BenchSwitchesCli::parse_from(args.iter().skip(1)))
        }
        Some("bench-manifest") => {
            return bench_manifest_main(BenchManifestCli::parse_from(args.iter().skip(1)))
        }
        _ => {}
    }
    let cli = Cli::parse();
    if cli.toply {
        eprintln!("error: --toply (pbrt-v3's mesh conversion) is not supported by pbrt-rs");
        return ExitCode::FAILURE;
    }
    if cli.quick && !cli.quiet {
        eprintln!("warning: --quick is not supported by pbrt-rs; rendering at full quality");
    }
    if cli.cat {
        return cat_main(&cli.scenes);
    }
    render_main(cli)
}

fn cat_main(scenes: &[PathBuf]) -> ExitCode {
    let mut writer = pbrt_parser::CatWriter::new();
    for s in scenes {
        if let Err(e) = pbrt_parser::parse_file(s, &mut writer) {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    }
    write_stdout(&writer.finish())
}

/// Writes `text` to standard output; a closed pipe (`pbrt-rs --cat scene | head`) or any
/// other write error ends the command with a failure status instead of a panic.
fn write_stdout(text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: cannot write to standard output: {e}");
            ExitCode::FAILURE
        }
    }
}

fn imgdiff_main(cli: ImgdiffCli) -> ExitCode {
    let (a, b) = match (imageio::read_image(&cli.a), imageio::read_image(&cli.b)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let stats = match imgdiff::diff(&a, &b) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (bx, by, rel) = stats.worst_block;
    let report = format!(
        "MSE        {:.6e}\nrelMSE     {:.6e}\nMAE        {:.6e}\nmean A     {:.6}\n\
         mean B     {:.6}\nmean ratio {:.6}\nmax |A-B|  {:.6e}\n\
         worst 8x8 block at pixel ({bx}, {by}): relative difference of means {rel:.4}\n",
        stats.mse,
        stats.rel_mse,
        stats.mae,
        stats.mean_a,
        stats.mean_b,
        stats.mean_ratio,
        stats.max_abs,
    );
    if write_stdout(&report) != ExitCode::SUCCESS {
        return ExitCode::FAILURE;
    }
    if let Some(out) = cli.diff {
        if let Err(e) = imageio::write_image(&out, &imgdiff::difference_image(&a, &b)) {
            eprintln!("error: {}: {e}", out.display());
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

fn bench_main(cli: BenchCli) -> ExitCode {
    if let Some(n) = cli.nthreads {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global();
    }
    let result = (|| -> Result<(), String> {
        if cli.equal_time && cli.manifest.is_none() {
            return Err("--equal-time needs --manifest, for pbrt-v3's times".into());
        }
        let reference = imageio::read_image(&cli.reference)?;
        let how = bench::BenchRun {
            seed: cli.seed,
            runs: cli.runs,
            sampler: cli.sampler.clone(),
        };
        let mut points = bench::run(&cli.scene, &reference, &cli.spp, &how)?;
        let model = bench::TimeModel::fit(&points);
        let mut equal = Vec::new();
        if let Some(m) = &cli.manifest {
            let theirs = bench::pbrt_v3_points(m, &cli.scene, &reference)?;
            if cli.equal_time {
                let model = model.ok_or("--equal-time needs at least one timed --spp")?;
                if theirs.is_empty() {
                    return Err(format!(
                        "--equal-time: {} has no pbrt-v3 point for {} (with a readable image and a positive wall time)",
                        m.display(),
                        cli.scene.display()
                    ));
                }
                equal = bench::equal_time(&cli.scene, &reference, model, &theirs, &how)?;
                points.extend(equal.iter().map(|e| e.pbrt_rs.clone()));
            }
            points.extend(theirs);
        }
        points.sort_by(|a, b| a.who.cmp(&b.who).then(a.spp.cmp(&b.spp)));
        let mut text = bench::table(&points);
        if !equal.is_empty() {
            text.push_str("\nequal time (pbrt-rs given pbrt-v3's wall time):\n");
            text.push_str(&bench::equal_time_table(&equal));
        }
        if write_stdout(&text) != ExitCode::SUCCESS {
            return Err("cannot write the table to standard output".into());
        }
        let write = |p: &Path, text: String| {
            std::fs::write(p, text).map_err(|e| format!("{}: {e}", p.display()))
        };
        if let Some(p) = &cli.csv {
            write(p, bench::csv(&points))?;
        }
        if let Some(p) = &cli.svg {
            write(p, bench::svg(&points, &cli.scene.display().to_string()))?;
        }
        Ok(())
    })();
    exit_status(result)
}

/// A bench command's outcome as the process's exit status, its error printed.
fn exit_status(result: Result<(), String>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A directory of temporary files, removed with what is in it when dropped (on an early
/// return or a panic too).
struct ScratchDir(PathBuf);

impl ScratchDir {
    fn new(path: PathBuf) -> Result<ScratchDir, String> {
        std::fs::create_dir_all(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(ScratchDir(path))
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bench_manifest_main(cli: BenchManifestCli) -> ExitCode {
    use bench::manifest;
    let result = (|| -> Result<(), String> {
        let all = manifest::read(&cli.manifest, &cli.root)?;
        let rows: Vec<manifest::Row> = all
            .iter()
            .filter(|r| cli.only.is_empty() || cli.only.iter().any(|o| r.name().contains(o)))
            .filter(|r| cli.max_spp.is_none_or(|m| r.spp <= m))
            .cloned()
            .collect();
        if rows.is_empty() {
            return Err(format!("{}: no rows selected", cli.manifest.display()));
        }
        let exe =
            std::env::current_exe().map_err(|e| format!("cannot find pbrt-rs itself: {e}"))?;
        let scratch = ScratchDir::new(
            std::env::temp_dir().join(format!("pbrt-rs-bench-manifest-{}", std::process::id())),
        )?;
        let settings = manifest::Settings {
            exe: &exe,
            rounds: cli.rounds,
            nthreads: cli.nthreads.max(1),
            seed: cli.seed,
            scratch: &scratch.0,
            against: cli.against.as_deref(),
        };
        let measured = manifest::run(&rows, &all, &settings, &mut |round, row, wall_s| {
            eprintln!("round {} {} {wall_s:.3} s", round + 1, row.name());
        })?;
        // write_stdout reports its own failure
        if write_stdout(&manifest::table(&measured, cli.min_wall)) != ExitCode::SUCCESS {
            return Err("the table was not written".into());
        }
        Ok(())
    })();
    exit_status(result)
}

fn bench_switches_main(cli: BenchSwitchesCli) -> ExitCode {
    let configs = bench::switch_configs(cli.alone);
    let mut all = Vec::new();
    for scene in &cli.scenes {
        let mut report = |t: &bench::SwitchTiming| {
            eprintln!(
                "{} {}T {:<14} user {:7.3} s  wall {:7.3} s  {}",
                t.scene,
                t.threads,
                t.config,
                t.user_s,
                t.wall_s,
                if t.identical {
                    "identical"
                } else {
                    "IMAGE DIFFERS"
                }
            );
        };
        match bench::run_switches(
            scene,
            &configs,
            &cli.threads,
            cli.runs,
            cli.spp,
            &mut report,
        ) {
            Ok(t) => all.extend(t),
            Err(e) => {
                eprintln!("error: {}: {e}", scene.display());
                return ExitCode::FAILURE;
            }
        }
    }
    print!("{}", bench::switch_table(&all));
    if all.iter().any(|t| !t.identical) {
        eprintln!("error: some setting changed the image");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

fn render_main(cli: Cli) -> ExitCode {
    let start = Instant::now();
    // The Whitted integrator recurses once per specular bounce: give render threads stacks
    // deep enough for `api::MAX_DEPTH` bounces (only the pages used are committed).
    let n = cli.nthreads.unwrap_or(0);
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .stack_size(RENDER_STACK_BYTES)
        .build_global()
    {
        eprintln!("error: cannot start {n} threads: {e}");
        return ExitCode::FAILURE;
    }
    let options = Options {
        outfile: cli.outfile.clone(),
        spp: cli.spp,
        seed: cli.seed,
        crop_window: cli.cropwindow.as_ref().map(|c| [c[0], c[1], c[2], c[3]]),
        print_diagnostics: !cli.quiet,
        variance: cli.variance.is_some(),
        sampler: cli.sampler.clone(),
    };
    let mut builder = api::SceneBuilder::new(options.clone());
    for scene in &cli.scenes {
        if let Err(e) = pbrt_parser::parse_file(scene, &mut builder) {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    }
    let parse_time = start.elapsed();
    let errors = builder.error_count();
    let (mut setup, diagnostics) = match builder.finish() {
        Ok(r) => r,
        Err(diags) => {
            // Errors were printed as they arrived unless --quiet hid them.
            if cli.quiet {
                for d in diags
                    .iter()
                    .filter(|d| d.severity == pbrt_parser::Severity::Error)
                {
                    eprintln!("{d}");
                }
            }
            let n = diags
                .iter()
                .filter(|d| d.severity == pbrt_parser::Severity::Error)
                .count()
                .max(errors);
            eprintln!("error: the scene has {n} error(s); nothing rendered");
            return ExitCode::FAILURE;
        }
    };
    let _ = diagnostics;
    if let Some(skips) = cli.no_skip {
        setup.skips = skips;
    }
    let build_time = start.elapsed() - parse_time;
    let out_path = PathBuf::from(setup.film.filename());
    if let Err(e) = imageio::check_writable(&out_path) {
        eprintln!("error: output image {e}; nothing rendered");
        return ExitCode::FAILURE;
    }
    if let Some(v) = &cli.variance {
        if let Err(e) = imageio::check_writable(v) {
            eprintln!("error: variance image {e}; nothing rendered");
            return ExitCode::FAILURE;
        }
    }

    let progress = Arc::new(Progress::default());
    // From here on SIGINT/SIGTERM stop the render and the partial image is written.
    let interrupt = Arc::new(AtomicI32::new(0));
    if let Err(e) = install_interrupt_handler(progress.clone(), interrupt.clone(), cli.quiet) {
        eprintln!("warning: cannot catch SIGINT/SIGTERM ({e}); an interrupted render is lost");
    }
    let show_progress = !cli.quiet && std::io::stderr().is_terminal();
    let reporter = show_progress.then(|| spawn_progress_bar(progress.clone()));
    let render_start = Instant::now();
    let render = |setup: &mut RenderSetup| match cli.write_partial_images {
        Some(secs) => {
            let variance = cli.variance.clone();
            let mut write = move |film: &Film| {
                // Failures here are not fatal: the final write reports them.
                let _ = film.write_image();
                if let Some(v) = &variance {
                    let _ = imageio::write_image(v, &film.variance_image());
                }
            };
            integrator::render_with_partial(
                setup,
                &progress,
                Duration::from_secs_f64(secs),
                &mut write,
            )
        }
        None => integrator::render(setup, &progress),
    };
    // Rendering runs on a thread with the same deep stack as the pool's (rayon may run tiles
    // on the calling thread).
    let stats = std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("render".into())
            .stack_size(RENDER_STACK_BYTES)
            .spawn_scoped(scope, || render(&mut setup))
            .map(|h| h.join())
    });
    let stats = match stats {
        Ok(Ok(stats)) => stats,
        Ok(Err(_)) => {
            eprintln!("error: the render failed (internal error; please report it)");
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("error: cannot start the render thread: {e}");
            return ExitCode::FAILURE;
        }
    };
    let render_time = render_start.elapsed();
    progress.tiles_total.store(0, Ordering::Relaxed);
    if let Some(h) = reporter {
        let _ = h.join();
    }

    let (written, summary) = match setup.film.write_image() {
        Ok(s) => (out_path.clone(), s),
        Err(e) => {
            // Never lose a finished render: try a rescue file before giving up.
            eprintln!("error: cannot write {}: {e}", out_path.display());
            let rescue = rescue_path(&out_path);
            let image = setup.film.image();
            match imageio::write_image(&rescue, &image) {
                Ok(_) => eprintln!("note: the image was saved as {}", rescue.display()),
                Err(e2) => eprintln!("error: cannot save it as {} either: {e2}", rescue.display()),
            }
            return ExitCode::FAILURE;
        }
    };
    if let Some(v) = &cli.variance {
        if let Err(e) = imageio::write_image(v, &setup.film.variance_image()) {
            eprintln!("error: cannot write {}: {e}", v.display());
            return ExitCode::FAILURE;
        }
    }
    let signal = interrupt.load(Ordering::SeqCst);
    if !cli.quiet {
        print_summary(
            &written,
            parse_time,
            build_time,
            render_time,
            &stats,
            summary.clamped_pixels,
        );
    } else if stats.partial {
        eprintln!("wrote {} (partial: render interrupted)", written.display());
    }
    if stats.partial {
        // 128 + signal number, the shell's convention (130 for SIGINT, 143 for SIGTERM).
        let code = if signal > 0 { 128 + signal } else { 1 };
        return ExitCode::from(code.clamp(1, 255) as u8);
    }
    ExitCode::SUCCESS
}

/// Stack size of render threads: room for `api::MAX_DEPTH` recursive bounces.
const RENDER_STACK_BYTES: usize = integrator::RENDER_STACK_BYTES;

/// Parses `--no-skip`: the switches left on.
fn parse_skips(s: &str) -> Result<Skips, String> {
    Skips::all_except(s)
}

/// Parses `--write-partial-images`: a positive, finite number of seconds.
fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1e9 => Ok(v),
        _ => Err(format!("\"{s}\" is not a positive number of seconds")),
    }
}

/// Where a finished image goes when its own path cannot be written: the system's temporary
/// directory, with the process id so that concurrent renders do not collide.
fn rescue_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "pbrt".into(), |s| s.to_string_lossy().into_owned());
    let ext = out
        .extension()
        .map_or_else(|| "exr".into(), |s| s.to_string_lossy().into_owned());
    std::env::temp_dir().join(format!("{stem}-rescued-{}.{ext}", std::process::id()))
}

/// On the first SIGINT or SIGTERM, asks the render to stop (finished tiles are kept and the
/// image is written as partial) and records the signal in `interrupt`; a second one exits at
/// once, as users expect from a second Ctrl-C.
fn install_interrupt_handler(
    progress: Arc<Progress>,
    interrupt: Arc<AtomicI32>,
    quiet: bool,
) -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::spawn(move || {
        for sig in signals.forever() {
            if interrupt.swap(sig, Ordering::SeqCst) != 0 {
                eprintln!("\nerror: interrupted again; exiting without writing the image");
                std::process::exit(128 + sig);
            }
            progress.cancel.store(true, Ordering::SeqCst);
            if !quiet {
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                eprintln!(
                    "\n{name}: stopping; the tiles rendered so far will be written (interrupt again to quit at once)"
                );
            }
        }
    });
    Ok(())
}

fn spawn_progress_bar(progress: Arc<Progress>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let start = Instant::now();
        loop {
            std::thread::sleep(Duration::from_millis(200));
            let total = progress.tiles_total.load(Ordering::Relaxed);
            let done = progress.tiles_done.load(Ordering::Relaxed);
            if total == 0 || done >= total {
                eprint!("\r{:70}\r", "");
                return;
            }
            let frac = done as f64 / total as f64;
            let elapsed = start.elapsed().as_secs_f64();
            let eta = if frac > 0.0 {
                elapsed / frac - elapsed
            } else {
                f64::NAN
            };
            let width = 40;
            let filled = (frac * width as f64) as usize;
            eprint!(
                "\rRendering [{}{}] {:5.1}%  {:.1}s elapsed, ETA {:.1}s ",
                "=".repeat(filled),
                " ".repeat(width - filled),
                frac * 100.0,
                elapsed,
                eta
            );
        }
    })
}

fn print_summary(
    out: &Path,
    parse: Duration,
    build: Duration,
    render: Duration,
    stats: &RenderStats,
    clamped: usize,
) {
    let secs = render.as_secs_f64().max(1e-9);
    eprintln!(
        "wrote {}{}",
        out.display(),
        if stats.partial {
            " (partial: render interrupted)"
        } else {
            ""
        }
    );
    eprintln!(
        "time: parse {:.3}s, scene build {:.3}s, render {:.3}s",
        parse.as_secs_f64(),
        build.as_secs_f64(),
        render.as_secs_f64()
    );
    eprintln!(
        "rays: {} camera, {} shadow, {} reflection, {} transmission; {:.2} Mrays/s",
        stats.camera_rays,
        stats.shadow_rays,
        stats.reflection_rays,
        stats.transmission_rays,
        stats.total_rays() as f64 / secs / 1e6
    );
    if let Some(kb) = peak_rss_kib() {
        eprintln!("peak memory: {:.1} MiB", kb as f64 / 1024.0);
    }
    if stats.bad_samples > 0 {
        let p = stats.first_bad_pixel.unwrap_or_default();
        eprintln!(
            "warning: {} NaN/Inf/negative radiance samples replaced by black (first at pixel ({}, {}))",
            stats.bad_samples, p.x, p.y
        );
    }
    if clamped > 0 {
        eprintln!(
            "note: {clamped} pixels had values outside [0, 1] and were clamped in the 8-bit output"
        );
    }
}

/// Peak resident set size from /proc (Linux), in KiB.
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
