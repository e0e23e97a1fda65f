//! End-to-end checks of the film, image files and diff metrics together.

use std::path::{Path, PathBuf};

use glam::{IVec2, Vec2, Vec3};
use pbrt_rs::film::{Bounds2i, Film};
use pbrt_rs::filters::Filter;
use pbrt_rs::imageio::{read_image, write_image};
use pbrt_rs::imgdiff::diff;

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Renders a smooth analytic "scene" through 16x16 tiles merged in tile order.
fn render(filter: Filter, crop: [f32; 4]) -> Film {
    let mut film = Film::new(
        IVec2::new(40, 24),
        crop,
        filter,
        "out.exr".into(),
        1.0,
        f32::INFINITY,
    )
    .unwrap();
    let sb = film.sample_bounds();
    let mut ty = sb.min.y;
    while ty < sb.max.y {
        let mut tx = sb.min.x;
        while tx < sb.max.x {
            let tb = Bounds2i::new(
                IVec2::new(tx, ty),
                IVec2::new((tx + 16).min(sb.max.x), (ty + 16).min(sb.max.y)),
            );
            let mut tile = film.tile(tb);
            for y in tb.min.y..tb.max.y {
                for x in tb.min.x..tb.max.x {
                    for s in 0..4 {
                        let p = Vec2::new(
                            x as f32 + 0.25 + 0.5 * (s % 2) as f32,
                            y as f32 + 0.25 + 0.5 * (s / 2) as f32,
                        );
                        let l = Vec3::new(p.x / 40.0, p.y / 24.0, 0.5);
                        tile.add_sample(p, l, 1.0);
                    }
                }
            }
            film.merge_tile(tile);
            tx += 16;
        }
        ty += 16;
    }
    film
}

#[test]
fn film_to_files_and_back() {
    let d = out_dir("film_to_files_and_back");
    let film = render(
        Filter::gaussian(Vec2::splat(2.0), 2.0),
        [0.0, 1.0, 0.0, 1.0],
    );
    let img = film.image();
    assert_eq!((img.width, img.height), (40, 24));
    // A linear ramp is reproduced by any symmetric filter away from the borders.
    let p = img.get(20, 12);
    assert!(
        (p[0] - 20.5 / 40.0).abs() < 1e-3 && (p[1] - 12.5 / 24.0).abs() < 1e-3,
        "{p:?}"
    );
    for ext in ["exr", "pfm"] {
        let path = d.join(format!("a.{ext}"));
        write_image(&path, &img).unwrap();
        let back = read_image(&path).unwrap();
        let s = diff(&back, &img).unwrap();
        assert_eq!((s.mse, s.max_abs), (0.0, 0.0), "{ext}");
    }
    let path = d.join("a.png");
    assert_eq!(write_image(&path, &img).unwrap().clamped_pixels, 0);
    let s = diff(&read_image(&path).unwrap(), &img).unwrap();
    assert!(s.max_abs < 0.01 && s.rel_mse < 1e-3, "{s:?}");
}

#[test]
fn crop_window_matches_full_render() {
    let filter = Filter::mitchell(Vec2::splat(2.0), 1.0 / 3.0, 1.0 / 3.0);
    let full = render(filter.clone(), [0.0, 1.0, 0.0, 1.0]).image();
    let crop = render(filter, [0.25, 0.75, 0.5, 1.0]);
    let b = crop.cropped_pixel_bounds();
    assert_eq!(b, Bounds2i::new(IVec2::new(10, 12), IVec2::new(30, 24)));
    let img = crop.image();
    for y in 0..img.height {
        for x in 0..img.width {
            let want = full.get(x + 10, y + 12);
            let got = img.get(x, y);
            for c in 0..3 {
                assert!(
                    (want[c] - got[c]).abs() < 1e-6,
                    "({x},{y}) {got:?} {want:?}"
                );
            }
        }
    }
}

#[test]
fn pbrt_v3_references_compare_sensibly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/pbrt-v3/synthetic");
    let (a, b) = (
        dir.join("a_point_shadow_16.exr"),
        dir.join("a_point_shadow_1024.exr"),
    );
    let (a, b) = (read_image(&a).unwrap(), read_image(&b).unwrap());
    let s = diff(&a, &b).unwrap();
    eprintln!("16 spp vs 1024 spp: {s:?}");
    assert!(s.mean_b > 0.0);
    assert!((s.mean_ratio - 1.0).abs() < 0.05, "{s:?}");
    assert!(diff(&b, &b).unwrap().mse == 0.0);
}
