//! The stages of a sample, each timed alone on the shipped Cornell box
//! (`scenes/real/bitterli-cornell-box.pbrt`: 36 triangles, the stratified sampler, 16 spp):
//! the sampler's per-pixel tables and camera samples, the camera rays, and the camera rays'
//! closest and any hits.
//!
//! `cargo bench --bench stages`. A stage's time here, with its code hot in the caches and the
//! branch predictor, is a floor for its share of a render, where the stages take turns.

use std::path::Path;

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use glam::IVec2;
use pbrt_rs::api::{load_scene, Options};
use pbrt_rs::geometry::Ray;
use pbrt_rs::samplers::{CameraSample, Sampler, Sampling};
use pbrt_rs::scene::RenderSetup;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenes/real/bitterli-cornell-box.pbrt"
);
/// Pixels per iteration: a strip across the middle of the image.
const PIXELS: i32 = 256;

/// The strip's pixels, left to right along row 240, from x = 192.
fn strip() -> impl Iterator<Item = IVec2> {
    (192..192 + PIXELS).map(|x| IVec2::new(x, 240))
}

/// Every camera sample of the strip's pixels, as the render loop takes them (the camera's
/// time and lens left out, as the scene does not use them).
fn camera_samples(sampler: &mut Sampler, out: &mut Vec<CameraSample>) {
    out.clear();
    for pixel in strip() {
        sampler.start_pixel(pixel);
        loop {
            out.push(sampler.get_camera_sample_for(pixel, false, false));
            if !sampler.start_next_sample() {
                break;
            }
        }
    }
}

fn benches(c: &mut Criterion) {
    let (setup, _): (RenderSetup, _) =
        load_scene(Path::new(SCENE), Options::default()).expect("the shipped scene loads");
    let mut sampler = setup.sampler.clone_seeded(0);
    let mut samples = Vec::new();
    camera_samples(&mut sampler, &mut samples);
    let rays: Vec<Ray> = samples
        .iter()
        .map(|s| setup.camera.generate_ray(s).0)
        .collect();
    let scene = &setup.scene;

    let mut g = c.benchmark_group("cornell_sample_stages");
    g.throughput(Throughput::Elements(samples.len() as u64));
    g.bench_function("sampler_pixel_tables_and_camera_samples", |b| {
        let mut out = Vec::with_capacity(samples.len());
        b.iter(|| {
            camera_samples(&mut sampler, &mut out);
            out.len()
        })
    });
    g.bench_function("camera_rays", |b| {
        b.iter(|| {
            for s in &samples {
                black_box(setup.camera.generate_ray(s));
            }
        })
    });
    g.bench_function("closest_hit_with_interaction", |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| scene.intersect_with(&mut Ray::clone(r), true).is_some())
                .count()
        })
    });
    g.bench_function("any_hit", |b| {
        b.iter(|| rays.iter().filter(|r| scene.intersect_p(r)).count())
    });
    g.finish();
}

criterion_group!(stages, benches);
criterion_main!(stages);
