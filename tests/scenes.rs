//! Every scene shipped in scenes/ loads without error and renders without NaN/Inf samples (at
//! 1 spp over a small crop window, to keep the test fast).

use std::path::{Path, PathBuf};

use pbrt_parser::Severity;
use pbrt_rs::api::{self, Options};
use pbrt_rs::integrator::{self, Progress};

fn scene_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            scene_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "pbrt") {
            out.push(path);
        }
    }
}

#[test]
fn every_shipped_scene_renders() {
    let mut scenes = Vec::new();
    scene_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"),
        &mut scenes,
    );
    scenes.sort();
    assert!(scenes.len() >= 50, "found only {} scenes", scenes.len());
    for scene in &scenes {
        let options = Options {
            spp: Some(1),
            crop_window: Some([0.4, 0.6, 0.4, 0.6]),
            outfile: Some("unused.exr".into()),
            ..Default::default()
        };
        let (mut setup, diagnostics) = api::load_scene(scene, options).unwrap_or_else(|d| {
            panic!(
                "{}: {}",
                scene.display(),
                d.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join("\n")
            )
        });
        assert!(
            diagnostics.iter().all(|d| d.severity == Severity::Warning),
            "{}: errors reported",
            scene.display()
        );
        let stats = integrator::render(&mut setup, &Progress::default());
        assert_eq!(stats.bad_samples, 0, "{}: NaN/Inf samples", scene.display());
        assert!(
            stats.camera_rays > 0,
            "{}: nothing rendered",
            scene.display()
        );
    }
}

/// The image is the same whatever the number of threads (tiles are seeded by their index and
/// merged in tile order), even with a wide filter whose tiles overlap.
#[test]
fn image_does_not_depend_on_thread_count() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/synthetic/b_area_soft_4.pbrt");
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let options = Options {
                outfile: Some("unused.exr".into()),
                ..Default::default()
            };
            let (mut setup, _) = api::load_scene(&scene, options).expect("scene loads");
            integrator::render(&mut setup, &Progress::default());
            setup.film.image()
        })
    };
    let one = render(1);
    for threads in [2, 3, 8] {
        let many = render(threads);
        let same = one
            .pixels
            .iter()
            .zip(&many.pixels)
            .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
        assert!(same, "image differs between 1 and {threads} threads");
    }
}
