//! Issue 6, "never crash, never lie, never lose output": the `pbrt-rs` binary on hostile
//! scenes (files under `tests/hostile/`). Errors must print `error: file:line:col: message`
//! and exit 1 without writing an image; warnings must still render and exit 0; nothing may
//! panic or hang; an interrupted render still writes a valid (partial) image.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_pbrt-rs");

fn hostile_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile")
}

/// A fresh output directory for one test.
fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("hostile")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `pbrt-rs` in `tests/hostile/` on `scene` with the output image in `out`, killing it
/// after 30 s (a hang is a failure).
fn run(scene: &str, out: &Path, extra: &[&str]) -> (i32, String) {
    let mut child = Command::new(BIN)
        .current_dir(hostile_dir())
        .args(extra)
        .arg("--nthreads")
        .arg("1")
        .arg("-o")
        .arg(out)
        .arg(scene)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run pbrt-rs");
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("{scene}: pbrt-rs did not finish within 30 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let Output { status, stderr, .. } = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "{scene}: pbrt-rs panicked:\n{stderr}"
    );
    (status.code().unwrap_or(-1), stderr)
}

/// The scene must be refused: exit 1, `error: {loc}: ...{msg}...` on stderr, no image.
fn refused(scene: &str, loc: &str, msg: &str) {
    let dir = out_dir(scene);
    let out = dir.join("out.exr");
    let (code, stderr) = run(scene, &out, &[]);
    assert_eq!(code, 1, "{scene}: exit code\n{stderr}");
    let first = stderr.lines().next().unwrap_or("");
    assert!(
        first.starts_with(&format!("error: {loc}: ")) && first.contains(msg),
        "{scene}: expected \"error: {loc}: ...{msg}...\" first, got:\n{stderr}"
    );
    // The source line and a caret follow the message.
    assert!(
        stderr
            .lines()
            .nth(2)
            .is_some_and(|l| l.trim_end().ends_with('^')),
        "{scene}: no caret line:\n{stderr}"
    );
    assert!(!out.exists(), "{scene}: an image was written");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "{scene}: files left behind"
    );
}

/// The scene renders despite the problem: exit 0, `warning: {loc}: ...{msg}...`, an image.
fn renders_with_warning(scene: &str, loc: &str, msg: &str) -> String {
    let dir = out_dir(scene);
    let out = dir.join("out.exr");
    let (code, stderr) = run(scene, &out, &[]);
    assert_eq!(code, 0, "{scene}: exit code\n{stderr}");
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with(&format!("warning: {loc}: ")) && l.contains(msg)),
        "{scene}: expected \"warning: {loc}: ...{msg}...\", got:\n{stderr}"
    );
    let img = pbrt_rs::imageio::read_image(&out).expect("a valid image");
    assert_eq!((img.width, img.height), (8, 8));
    stderr
}

// Errors

#[test]
fn unbalanced_open_bracket() {
    refused(
        "unbalanced_brackets.pbrt",
        "unbalanced_brackets.pbrt:8:1",
        "expected a parameter value, found \"WorldEnd\"",
    );
}

#[test]
fn unbalanced_close_bracket() {
    refused(
        "unbalanced_close.pbrt",
        "unbalanced_close.pbrt:7:34",
        "expected a directive, found \"]\"",
    );
}

#[test]
fn unterminated_string() {
    refused(
        "unterminated_string.pbrt",
        "unterminated_string.pbrt:9:7",
        "unterminated string",
    );
}

#[test]
fn unknown_directive() {
    refused(
        "unknown_directive.pbrt",
        "unknown_directive.pbrt:7:1",
        "unknown directive \"Frobnicate\"",
    );
}

#[test]
fn missing_include() {
    refused(
        "missing_include.pbrt",
        "missing_include.pbrt:7:9",
        "cannot open included file \"does-not-exist.pbrt\"",
    );
}

#[test]
fn include_cycle() {
    refused(
        "include_cycle.pbrt",
        "include_cycle_b.pbrt:2:9",
        "Include cycle: \"include_cycle_a.pbrt\" is already being read",
    );
}

#[test]
fn missing_ply() {
    refused(
        "missing_ply.pbrt",
        "missing_ply.pbrt:7:1",
        "no-such-mesh.ply: cannot read PLY file",
    );
}

#[test]
fn missing_obj() {
    refused(
        "missing_obj.pbrt",
        "missing_obj.pbrt:7:1",
        "no-such-mesh.obj: cannot read OBJ file",
    );
}

#[test]
fn ply_header_lies_about_counts() {
    // 4 billion vertices claimed, 12 bytes present: refused without allocating.
    refused(
        "lying_ply.pbrt",
        "lying_ply.pbrt:7:1",
        "element \"vertex\" claims 4000000000 instances",
    );
}

#[test]
fn truncated_binary_ply() {
    refused(
        "truncated_ply.pbrt",
        "truncated_ply.pbrt:7:1",
        "unexpected end of file",
    );
}

#[test]
fn trianglemesh_index_out_of_range() {
    refused(
        "index_out_of_range.pbrt",
        "index_out_of_range.pbrt:7:1",
        "out of-bounds vertex index 7",
    );
}

#[test]
fn ply_index_out_of_range() {
    refused(
        "ply_index_out_of_range.pbrt",
        "ply_index_out_of_range.pbrt:7:1",
        "vertex index 9 is out of range",
    );
}

#[test]
fn obj_index_out_of_range() {
    refused(
        "obj_index_out_of_range.pbrt",
        "obj_index_out_of_range.pbrt:7:1",
        "position index 9 is out of range",
    );
}

#[test]
fn negative_resolution() {
    refused(
        "negative_resolution.pbrt",
        "negative_resolution.pbrt:1:1",
        "film resolution -16x8 must be positive",
    );
}

#[test]
fn absurd_resolution_refused_before_allocating() {
    refused(
        "absurd_resolution.pbrt",
        "absurd_resolution.pbrt:1:1",
        "film resolution 2000000000x2000000000 is too large",
    );
}

#[test]
fn zero_filter_width() {
    refused(
        "zero_filter_width.pbrt",
        "zero_filter_width.pbrt:5:1",
        "filter \"xwidth\" must be positive, got 0",
    );
}

#[test]
fn absurd_filter_width() {
    refused(
        "absurd_filter_width.pbrt",
        "absurd_filter_width.pbrt:5:1",
        "is too large (at most 64 pixels)",
    );
}

#[test]
fn nan_where_a_number_is_expected() {
    refused(
        "nan_number.pbrt",
        "nan_number.pbrt:7:32",
        "\"nan\" is not allowed: numbers in a scene must be finite",
    );
}

#[test]
fn inf_where_a_number_is_expected() {
    refused(
        "inf_number.pbrt",
        "inf_number.pbrt:7:11",
        "\"inf\" is not allowed: numbers in a scene must be finite",
    );
}

#[test]
fn number_overflowing_f32() {
    refused(
        "overflow_number.pbrt",
        "overflow_number.pbrt:7:32",
        "number \"1e999\" is out of range for a 32-bit float",
    );
}

#[test]
fn random_binary_bytes() {
    refused(
        "random_bytes.pbrt",
        "random_bytes.pbrt:1:2",
        "this does not look like a pbrt scene file",
    );
    // No control characters (terminal escapes) are echoed back.
    let (_, stderr) = run("random_bytes.pbrt", &out_dir("random2").join("o.exr"), &[]);
    assert!(!stderr
        .chars()
        .any(|c| c.is_control() && c != '\n' && c != '\t'));
}

#[test]
fn unwritable_output_is_refused_before_rendering() {
    // The output name is an existing directory.
    let dir = out_dir("unwritable");
    let target = dir.join("taken.exr");
    std::fs::create_dir(&target).unwrap();
    let start = Instant::now();
    let (code, stderr) = run("long_render.pbrt", &target, &[]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("error: output image") && l.contains("is a directory")),
        "{stderr}"
    );
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "it rendered first"
    );
    assert!(target.is_dir());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "files left behind"
    );
    // A directory that does not exist, and an unknown extension.
    let (code, stderr) = run("ok.pbrt", &dir.join("no/such/dir/x.exr"), &[]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("does not exist"), "{stderr}");
    let (code, stderr) = run("ok.pbrt", &dir.join("x.tiff"), &[]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("can't determine image file type"),
        "{stderr}"
    );
}

#[test]
fn failed_scene_leaves_existing_image_alone() {
    let dir = out_dir("keep");
    let out = dir.join("out.exr");
    std::fs::write(&out, b"previous image").unwrap();
    let (code, _) = run("unknown_directive.pbrt", &out, &[]);
    assert_eq!(code, 1);
    assert_eq!(std::fs::read(&out).unwrap(), b"previous image");
    let (code, _) = run("ok.pbrt", &out, &[]);
    assert_eq!(code, 0);
    assert!(pbrt_rs::imageio::read_image(&out).is_ok());
    // Only the image: the temporary file was renamed, not left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

#[test]
fn absurd_sample_count_refused_before_allocating() {
    // 10^10 precomputed samples per pixel would need 160 GB.
    refused(
        "absurd_sampler.pbrt",
        "absurd_sampler.pbrt:4:1",
        "needs more memory than pbrt-rs allows",
    );
}

// Warnings that still render

#[test]
fn absurd_maxdepth_inside_a_closed_mirror() {
    // Every ray bounces to the limit: without a cap the recursion overflows the stack.
    let dir = out_dir("absurd_maxdepth");
    let out = dir.join("out.exr");
    let (code, stderr) = run("absurd_maxdepth.pbrt", &out, &[]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.starts_with("warning: absurd_maxdepth.pbrt:4:1: \"maxdepth\" 1000000000 is more than pbrt-rs supports; using 10000"),
        "{stderr}"
    );
    assert!(pbrt_rs::imageio::read_image(&out).is_ok());
}

#[test]
fn attribute_begin_never_closed() {
    let stderr = renders_with_warning(
        "unclosed_attribute.pbrt",
        "unclosed_attribute.pbrt:9:1",
        "Missing end to AttributeBegin",
    );
    assert!(stderr.contains("note: AttributeBegin at unclosed_attribute.pbrt:7:1"));
    assert_eq!(stderr.matches("Missing end").count(), 1, "{stderr}");
}

#[test]
fn unsupported_material_and_shape() {
    renders_with_warning(
        "unsupported.pbrt",
        "unsupported.pbrt:7:1",
        "Material \"velvet\" unknown. Using \"matte\".",
    );
    renders_with_warning(
        "unsupported.pbrt",
        "unsupported.pbrt:9:1",
        "shape \"hyperboloid\" is not supported by pbrt-rs",
    );
}

#[test]
fn undefined_named_material() {
    renders_with_warning(
        "undefined_named_material.pbrt",
        "undefined_named_material.pbrt:7:1",
        "named material \"nope\" not defined",
    );
}

#[test]
fn misspelled_parameter() {
    let stderr = renders_with_warning(
        "misspelled_parameter.pbrt",
        "misspelled_parameter.pbrt:7:18",
        "parameter \"Kdd\" not used",
    );
    renders_with_warning(
        "misspelled_parameter.pbrt",
        "misspelled_parameter.pbrt:8:16",
        "parameter \"radus\" not used",
    );
    assert_eq!(stderr.matches("\"Kdd\" not used").count(), 1, "{stderr}");
}

#[test]
fn degenerate_triangles() {
    renders_with_warning(
        "degenerate_triangles.pbrt",
        "degenerate_triangles.pbrt:8:1",
        "2 of 2 triangles are degenerate",
    );
}

#[test]
fn zero_area_area_light() {
    renders_with_warning(
        "zero_area_light.pbrt",
        "zero_area_light.pbrt:9:1",
        "area light shape has zero area",
    );
}

#[test]
fn light_with_zero_power() {
    let stderr = renders_with_warning(
        "zero_power_light.pbrt",
        "zero_power_light.pbrt:7:1",
        "light has zero power",
    );
    // A black distant light is dark too; a bright one is not, although its power, which
    // needs the scene's radius, is not known while the scene is read
    assert!(
        stderr.contains("zero_power_light.pbrt:8:1: light has zero power"),
        "{stderr}"
    );
    assert!(!stderr.contains("zero_power_light.pbrt:9:1"), "{stderr}");
}

// Interrupted and partial renders

#[cfg(unix)]
fn interrupt_after(signal: &str, expected_code: i32, write_partial: bool) {
    let dir = out_dir(&format!("interrupt-{signal}"));
    let out = dir.join("partial.exr");
    let mut child = Command::new(BIN)
        .current_dir(hostile_dir())
        .args(["--nthreads", "1", "--spp", "4096", "-o"])
        .arg(&out)
        .args(if write_partial {
            &["--write-partial-images", "0.2"][..]
        } else {
            &[]
        })
        .arg("long_render.pbrt")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    if write_partial {
        // Progress images are already there, each written whole (temporary file + rename).
        let img = pbrt_rs::imageio::read_image(&out).expect("a partial image during the render");
        assert_eq!((img.width, img.height), (128, 128));
    }
    let status = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("pbrt-rs did not stop within 30 s of SIG{signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(expected_code), "{stderr}");
    assert!(stderr.contains("(partial: render interrupted)"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let img = pbrt_rs::imageio::read_image(&out).expect("a valid partial image");
    assert_eq!((img.width, img.height), (128, 128));
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "temporary files left"
    );
}

#[cfg(unix)]
#[test]
fn sigint_writes_partial_image_and_exits_130() {
    interrupt_after("INT", 130, false);
}

#[cfg(unix)]
#[test]
fn sigterm_with_write_partial_images_exits_143() {
    interrupt_after("TERM", 143, true);
}

#[test]
fn write_partial_images_option() {
    let dir = out_dir("write-partial");
    let out = dir.join("out.exr");
    let (code, stderr) = run("ok.pbrt", &out, &["--write-partial-images", "0.01"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(pbrt_rs::imageio::read_image(&out).is_ok());
    for bad in ["0", "nan", "x"] {
        let (code, stderr) = run("ok.pbrt", &out, &["--write-partial-images", bad]);
        assert_eq!(code, 2, "{bad}: {stderr}");
        assert!(
            stderr.contains("not a positive number of seconds"),
            "{stderr}"
        );
    }
}

#[cfg(unix)]
#[test]
fn mesh_file_that_never_ends() {
    refused(
        "ply_dev_zero.pbrt",
        "ply_dev_zero.pbrt:6:1",
        "/dev/zero: cannot read PLY file: not a regular file",
    );
}
