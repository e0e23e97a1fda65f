//! `pbrt-rs imgdiff A B [--diff OUT]`, run as the built binary on images the test writes.

use std::path::PathBuf;
use std::process::Command;

use pbrt_rs::imageio::{self, Image};

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("imgdiff_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The value printed after `label` (the label's words, then the number).
fn field(stdout: &str, label: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no {label:?} line in\n{stdout}"));
    line[label.len()..]
        .trim()
        .parse()
        .unwrap_or_else(|e| panic!("{line:?}: {e}"))
}

#[test]
fn imgdiff_prints_metrics_and_writes_the_difference() {
    // A is 0.5 everywhere; B is 0.4 except one pixel of 0.5: per channel the squared
    // difference is 0.01 in 15 of 16 pixels
    let a = Image::filled(4, 4, [0.5; 3]);
    let mut b = Image::filled(4, 4, [0.4; 3]);
    b.pixels[5] = [0.5; 3];
    let (pa, pb, pd) = (scratch("a.exr"), scratch("b.exr"), scratch("diff.exr"));
    imageio::write_image(&pa, &a).unwrap();
    imageio::write_image(&pb, &b).unwrap();
    let _ = std::fs::remove_file(&pd);

    let out = Command::new(env!("CARGO_BIN_EXE_pbrt-rs"))
        .arg("imgdiff")
        .arg(&pa)
        .arg(&pb)
        .arg("--diff")
        .arg(&pd)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Values were stored as f32: compare with f32-rounded inputs
    let d = f64::from(0.5f32) - f64::from(0.4f32);
    let close = |got: f64, want: f64| (got - want).abs() <= 1e-5 * want.abs() + 1e-12;
    let mse = field(&stdout, "MSE ");
    assert!(close(mse, 15.0 / 16.0 * d * d), "MSE {mse}");
    let rel = field(&stdout, "relMSE");
    let want_rel = 15.0 / 16.0 * d * d / ((f64::from(0.4f32) + 0.01) * (f64::from(0.4f32) + 0.01));
    assert!(close(rel, want_rel), "relMSE {rel} vs {want_rel}");
    let ratio = field(&stdout, "mean ratio");
    assert!(
        close(ratio, 0.5 / (0.4 * 15.0 / 16.0 + 0.5 / 16.0)),
        "mean ratio {ratio}"
    );

    let diff = imageio::read_image(&pd).expect("--diff writes an image");
    assert_eq!((diff.width, diff.height), (4, 4));
    assert_eq!(diff.pixels[5], [0.0; 3]);
    for c in diff.pixels[0] {
        assert!((f64::from(c) - d).abs() < 1e-6, "{c}");
    }
}

#[test]
fn imgdiff_refuses_images_of_different_sizes() {
    let (pa, pb) = (scratch("small.exr"), scratch("large.exr"));
    imageio::write_image(&pa, &Image::filled(2, 2, [1.0; 3])).unwrap();
    imageio::write_image(&pb, &Image::filled(3, 2, [1.0; 3])).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_pbrt-rs"))
        .arg("imgdiff")
        .arg(&pa)
        .arg(&pb)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("sizes differ"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_unreadable_image_is_named_once() {
    let present = scratch("present.exr");
    imageio::write_image(&present, &Image::filled(2, 2, [1.0; 3])).unwrap();
    for missing in ["absent.exr", "absent.png", "absent.pfm", "absent.tiff"] {
        let out = Command::new(env!("CARGO_BIN_EXE_pbrt-rs"))
            .arg("imgdiff")
            .arg(scratch(missing))
            .arg(&present)
            .output()
            .unwrap();
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.starts_with("error: "), "{stderr}");
        assert_eq!(stderr.matches(missing).count(), 1, "{stderr}");
    }
}

/// A reader that closes the pipe early (`pbrt-rs --cat big.pbrt | head`) ends the command
/// without a panic.
#[test]
fn closed_stdout_is_not_a_panic() {
    use std::process::Stdio;
    // Enough text to fill any pipe buffer
    let scene = scratch("long.pbrt");
    std::fs::write(&scene, "Translate 1 2 3\n".repeat(200_000)).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_pbrt-rs"))
        .arg("--cat")
        .arg(&scene)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
}
