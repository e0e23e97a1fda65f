//! `pbrt-rs bench SCENE --ref REF --manifest M --equal-time`, run as the built binary on a
//! small scene with a manifest the test writes.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SCENE: &str = r#"
LookAt 0 3 -5  0 0.5 0  0 1 0
Camera "perspective" "float fov" [40]
Film "image" "integer xresolution" [24] "integer yresolution" [24]
Sampler "stratified" "integer xsamples" [2] "integer ysamples" [2]
WorldBegin
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [8 8 8]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
      "point P" [-1 3 -1  1 3 -1  1 3 1  -1 3 1]
AttributeEnd
Material "matte" "rgb Kd" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
    "point P" [-8 0 -8 -8 0 8 8 0 8 8 0 -8]
Shape "sphere" "float radius" [0.6]
WorldEnd
"#;

fn run(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pbrt-rs"))
        .args(args)
        .output()
        .unwrap()
}

fn render(scene: &Path, spp: &str, out: &Path) {
    let o = run(&[
        "--quiet".as_ref(),
        "--spp".as_ref(),
        spp.as_ref(),
        scene.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A scene `NAME_4.pbrt`, its 64-spp reference, and a manifest with one pbrt-v3 point for it:
/// a stand-in 4-spp image (the manifest's paths drop their first component) with wall time
/// `wall`. Returns the scene, reference and manifest paths.
fn fixture(name: &str, wall: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch();
    let scene = dir.join(format!("{name}_4.pbrt"));
    std::fs::write(&scene, SCENE).unwrap();
    let reference = dir.join(format!("{name}_ref.exr"));
    render(&scene, "64", &reference);
    render(&scene, "4", &dir.join(format!("{name}_4.exr")));
    let manifest = dir.join(format!("{name}_MANIFEST.tsv"));
    std::fs::write(
        &manifest,
        format!(
            "image\tscene\tsampler\tspp\twall_s\tuser_s\tmaxrss_MiB\tcamera_rays\tshadow_rays\n\
             refs/{name}_4.exr\tscenes/{name}_4.pbrt\tas in scene\t4\t{wall}\t0.6\t10\t2304\t2304\n"
        ),
    )
    .unwrap();
    (scene, reference, manifest)
}

/// `pbrt-rs --quiet ARGS SCENE -o OUT`, which must succeed.
fn render_quietly(scene: &Path, args: &[&str], out: &Path) {
    let mut a: Vec<&OsStr> = vec!["--quiet".as_ref()];
    a.extend(args.iter().map(OsStr::new));
    a.extend([scene.as_os_str(), "-o".as_ref(), out.as_os_str()]);
    let o = run(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `pbrt-rs bench SCENE --ref REF --spp 1,4` followed by `more`.
fn bench_1_4(scene: &Path, reference: &Path, more: &[&OsStr]) -> Output {
    let mut args: Vec<&OsStr> = vec![
        "bench".as_ref(),
        scene.as_os_str(),
        "--ref".as_ref(),
        reference.as_os_str(),
        "--spp".as_ref(),
        "1,4".as_ref(),
    ];
    args.extend_from_slice(more);
    run(&args)
}

/// `pbrt-rs bench SCENE --ref REF --spp 1,4 --manifest MANIFEST --equal-time`.
fn bench_equal_time(scene: &Path, reference: &Path, manifest: &Path) -> Output {
    bench_1_4(
        scene,
        reference,
        &[
            "--manifest".as_ref(),
            manifest.as_os_str(),
            "--equal-time".as_ref(),
        ],
    )
}

#[test]
fn equal_time_renders_more_samples_in_pbrt_v3s_time() {
    // 0.3 s is far above what pbrt-rs needs for 4 samples of 24x24 pixels
    let (scene, reference, manifest) = fixture("soft", "0.3");
    let o = bench_equal_time(&scene, &reference, &manifest);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: Vec<Vec<f64>> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("equal time"))
        .skip(2)
        .map(|l| l.split_whitespace().map(|f| f.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1, "{stdout}");
    let [v3_spp, _, v3_err, rs_spp, _, rs_err, ratio] = rows[0][..] else {
        panic!("{stdout}")
    };
    assert_eq!(v3_spp, 4.0);
    // The stratified sampler's count is an exact near-square grid.
    assert!(
        rs_spp > 4.0 && pbrt_rs::samplers::balanced_grid(rs_spp as u32).is_some(),
        "{stdout}"
    );
    assert!(rs_err < v3_err, "{stdout}");
    // (The ratio is printed to three decimals.)
    assert!(
        (ratio - rs_err / v3_err).abs() <= 5e-4 + 1e-3 * ratio,
        "{stdout}"
    );
}

/// `pbrt-rs bench SCENE --ref SCENE ARGS` fails before anything is read as an image, with
/// `expect` in its message.
fn bench_refuses(name: &str, args: &[&str], expect: &str) {
    let scene = scratch().join(format!("{name}.pbrt"));
    std::fs::write(&scene, SCENE).unwrap();
    let mut a: Vec<&std::ffi::OsStr> = vec![
        "bench".as_ref(),
        scene.as_os_str(),
        "--ref".as_ref(),
        scene.as_os_str(),
    ];
    a.extend(args.iter().map(OsStr::new));
    let o = run(&a);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains(expect), "{stderr}");
}

#[test]
fn equal_time_needs_a_manifest() {
    bench_refuses(
        "needs_manifest",
        &["--equal-time"],
        "--equal-time needs --manifest",
    );
}

#[test]
fn equal_time_refuses_a_manifest_without_usable_points() {
    // An infinite wall time is no budget to fill (it would ask for 2^32 samples)
    let (scene, reference, manifest) = fixture("nopoints", "inf");
    let o = bench_equal_time(&scene, &reference, &manifest);
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("nopoints_MANIFEST.tsv:2: spp, wall_s or user_s is not a positive number"),
        "{stderr}"
    );
}

/// The `pbrt-rs` rows of `bench`'s first table: (spp, relMSE) each.
fn curve(stdout: &str) -> Vec<(String, String)> {
    stdout
        .lines()
        .take_while(|l| !l.is_empty())
        .filter(|l| l.starts_with("pbrt-rs"))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f[1].to_string(), f[4].to_string())
        })
        .collect()
}

#[test]
fn more_runs_keep_the_same_images() {
    // Only the time is the fastest of the runs; the render is deterministic, so the sample
    // counts and errors are those of a single run.
    let (scene, reference, _) = fixture("runs", "0.3");
    let bench = |runs: &str| {
        let o = bench_1_4(&scene, &reference, &["--runs".as_ref(), runs.as_ref()]);
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        curve(&stdout)
    };
    let once = bench("1");
    assert_eq!(once.len(), 2, "{once:?}");
    assert_eq!(bench("3"), once);
}

#[test]
fn runs_must_be_at_least_one() {
    bench_refuses("zero_runs", &["--runs", "0"], "--runs");
}

/// A manifest of three rows of one scene: 4 spp as in the scene, the 256-spp reference, and a
/// row pbrt-v3 rendered with another sampler (`fam-halton_8`, its reference found by cutting
/// its name at the last `-`). The "pbrt-v3" images are pbrt-rs's own renders of each row. In
/// a directory `name` of its own, as tests run at the same time.
fn manifest_fixture(name: &str) -> (PathBuf, PathBuf) {
    let root = scratch().join(name);
    std::fs::create_dir_all(root.join("scenes")).unwrap();
    std::fs::create_dir_all(root.join("refs")).unwrap();
    let scene = root.join("scenes/fam_4.pbrt");
    std::fs::write(&scene, SCENE).unwrap();
    let halton = "Sampler \"halton\" \"integer pixelsamples\" [8]";
    for (name, args) in [
        ("fam_4", vec!["--spp", "4"]),
        ("fam_256", vec!["--spp", "256"]),
        ("fam-halton_8", vec!["--sampler", halton]),
    ] {
        render_quietly(&scene, &args, &root.join(format!("refs/{name}.exr")));
    }
    let manifest = root.join("refs/MANIFEST.tsv");
    let row = |name: &str, sampler: &str, spp: u32| {
        format!("refs/{name}.exr\tscenes/fam_4.pbrt\t{sampler}\t{spp}\t1.5\t3.0\t10\t0\t0\n")
    };
    std::fs::write(
        &manifest,
        format!(
            "# test\nimage\tscene\tsampler\tspp\twall_s\tuser_s\tmaxrss_MiB\tcamera_rays\tshadow_rays\n{}{}{}",
            row("fam_4", "as in scene", 4),
            row("fam_256", "as in scene", 256),
            row("fam-halton_8", halton, 8),
        ),
    )
    .unwrap();
    (root, manifest)
}

/// `pbrt-rs bench-manifest MANIFEST --root ROOT` followed by `more`.
fn bench_manifest(root: &Path, manifest: &Path, more: &[&OsStr]) -> Output {
    let mut args: Vec<&OsStr> = vec![
        "bench-manifest".as_ref(),
        manifest.as_os_str(),
        "--root".as_ref(),
        root.as_os_str(),
    ];
    args.extend(more);
    run(&args)
}

/// The cells of the table rows of the fixture's family.
fn family_rows(stdout: &str) -> Vec<Vec<&str>> {
    stdout
        .lines()
        .filter(|l| l.starts_with("| fam"))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect()
}

#[test]
fn bench_manifest_renders_each_row_as_pbrt_v3_did() {
    let (root, manifest) = manifest_fixture("manifest");
    let o = bench_manifest(&root, &manifest, &["--rounds".as_ref(), "2".as_ref()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // image, spp, times, ratios, pbrt-rs relMSE, pbrt-v3 relMSE, reference
    let rows = family_rows(&stdout);
    assert_eq!(rows.len(), 3, "{stdout}");
    for r in &rows {
        assert_eq!(r[8], "fam_256", "{stdout}");
        if r[0] == "fam_256" {
            assert_eq!(r[7], "(the reference)", "{stdout}");
            assert_eq!(r[6].parse::<f64>().unwrap(), 0.0, "{stdout}");
        } else {
            // The same render as the stand-in pbrt-v3 image, which was made the same way
            // (for the Halton row with --sampler, which renders what the directive in the
            // scene would: a_sampler_override_renders_as_the_directive_in_the_scene_would)
            assert_eq!(r[6], r[7], "{stdout}");
            assert!(r[6].parse::<f64>().unwrap() > 0.0, "{stdout}");
        }
    }
    assert!(
        stdout.contains("3 rows where pbrt-v3 took at least 0.2 s"),
        "{stdout}"
    );
}

/// With `--against`, every row is rendered by both builds (here the same binary twice): the
/// table shows the other build's times, the ratio and that the images are the same, and the
/// summary gives both builds' medians.
#[test]
fn bench_manifest_against_another_build_runs_both() {
    let (root, manifest) = manifest_fixture("manifest-against");
    let this = Path::new(env!("CARGO_BIN_EXE_pbrt-rs"));
    let o = bench_manifest(
        &root,
        &manifest,
        &[
            "--only".as_ref(),
            "fam_4".as_ref(),
            "--only".as_ref(),
            "halton".as_ref(),
            "--against".as_ref(),
            this.as_os_str(),
        ],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = family_rows(&stdout);
    assert_eq!(rows.len(), 2, "{stdout}");
    for r in &rows {
        assert_eq!(r.len(), 12, "{stdout}");
        assert_eq!(r[11], "yes", "{stdout}");
        let ratio: f64 = r[10].parse().unwrap();
        assert!(ratio > 0.0 && ratio.is_finite(), "{stdout}");
    }
    assert!(
        stdout.contains("the other build on those rows: median wall ratio"),
        "{stdout}"
    );
    assert!(
        stdout.contains("this build's wall time over the other's, all 2 rows: median")
            && stdout.contains("; 0 images differ"),
        "{stdout}"
    );

    // A binary that is not there is an error naming it, before any table
    let missing = root.join("no-such-pbrt-rs");
    let o = bench_manifest(
        &root,
        &manifest,
        &[
            "--only".as_ref(),
            "fam_4".as_ref(),
            "--against".as_ref(),
            missing.as_os_str(),
        ],
    );
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("no-such-pbrt-rs"), "{stderr}");
    assert!(!String::from_utf8_lossy(&o.stdout).contains("| fam"));
}

#[test]
fn a_sampler_override_must_be_a_sampler_directive() {
    let dir = scratch();
    let scene = dir.join("override.pbrt");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.join("override.exr");
    let _ = std::fs::remove_file(&out);
    for (text, expect) in [
        (
            "Film \"image\"",
            "sampler override has no Sampler directive",
        ),
        (
            "Sampler \"halton\" \"integer pixelsamples\" [4",
            "sampler override:1:",
        ),
    ] {
        let o = run(&[
            "--sampler".as_ref(),
            text.as_ref(),
            scene.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        assert!(!o.status.success(), "{text}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains(expect), "{text}: {stderr}");
    }
    assert!(!out.exists());
}

/// Writes [`SCENE`] to `path` with its `Sampler` line replaced by `directive`.
fn write_with_sampler(path: &Path, directive: &str) {
    let own = "Sampler \"stratified\" \"integer xsamples\" [2] \"integer ysamples\" [2]";
    assert!(SCENE.contains(own));
    std::fs::write(path, SCENE.replace(own, directive)).unwrap();
}

#[test]
fn a_sampler_override_renders_as_the_directive_in_the_scene_would() {
    // The same pixels as the scene with that Sampler line written in, others than the
    // scene's own sampler at the same count, and --spp still on top
    let dir = scratch().join("override_pixels");
    std::fs::create_dir_all(&dir).unwrap();
    let halton = "Sampler \"halton\" \"integer pixelsamples\" [8]";
    let scene = dir.join("stratified.pbrt");
    std::fs::write(&scene, SCENE).unwrap();
    let written = dir.join("halton.pbrt");
    write_with_sampler(&written, halton);
    let image = |name: &str, args: &[&str], scene: &Path| {
        let out = dir.join(format!("{name}.exr"));
        render_quietly(scene, args, &out);
        pbrt_rs::imageio::read_image(&out).unwrap().pixels
    };
    let overridden = image("overridden", &["--sampler", halton], &scene);
    assert_eq!(overridden, image("written", &[], &written));
    assert_ne!(overridden, image("stratified", &["--spp", "8"], &scene));
    assert_eq!(
        image(
            "overridden_spp",
            &["--sampler", halton, "--spp", "4"],
            &scene
        ),
        image("written_spp", &["--spp", "4"], &written)
    );
}

#[test]
fn a_sampler_directive_replaces_the_scenes_for_every_point() {
    // bench --sampler on the stratified scene measures what bench measures on the same scene
    // written with the Halton sampler, point for point, and names its rows after the sampler.
    let (scene, reference, _) = fixture("other_sampler", "0.3");
    let halton = "Sampler \"halton\" \"integer pixelsamples\" [1]";
    let written = scratch().join("other_sampler_halton.pbrt");
    write_with_sampler(&written, halton);
    let bench = |scene: &Path, more: &[&OsStr]| {
        let o = bench_1_4(scene, &reference, more);
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        stdout
    };
    let replaced = bench(&scene, &["--sampler".as_ref(), halton.as_ref()]);
    let rows: Vec<&str> = replaced
        .lines()
        .filter(|l| l.starts_with("pbrt-rs"))
        .collect();
    assert_eq!(rows.len(), 2, "{replaced}");
    assert!(
        rows.iter().all(|l| l.starts_with("pbrt-rs (halton) ")),
        "{replaced}"
    );
    let errors = |stdout: &str| -> Vec<String> {
        stdout
            .lines()
            .filter(|l| l.starts_with("pbrt-rs"))
            .map(|l| l.split_whitespace().rev().take(1).collect())
            .collect()
    };
    assert_eq!(errors(&replaced), errors(&bench(&written, &[])));
    assert_ne!(errors(&replaced), errors(&bench(&scene, &[])));
}

#[test]
fn files_that_cannot_be_read_are_reported_once() {
    let (_, reference, _) = fixture("unreadable", "0.3");
    let missing = scratch().join("no_such_scene.pbrt");
    let missing_image = scratch().join("no_such_image.exr");
    let bench = |scene: &Path, reference: &Path| {
        let o = bench_1_4(scene, reference, &[]);
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // Once "error:", and the file's name once
    let stderr = bench(&missing, &reference);
    assert!(
        stderr.starts_with("error: cannot read scene file"),
        "{stderr}"
    );
    assert_eq!(stderr.matches("error:").count(), 1, "{stderr}");
    assert_eq!(stderr.matches("no_such_scene.pbrt").count(), 1, "{stderr}");
    let stderr = bench(&missing, &missing_image);
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert_eq!(stderr.matches("no_such_image.exr").count(), 1, "{stderr}");
}
