//! Numerical stability under stress (issue 6): the same small scene at scales 1e-4, 1 and 1e4 and
//! translated 1e5 from the origin; grazing light; a mirror floor at maxdepth 50; coincident and
//! nearly coincident surfaces; long thin triangles.
//!
//! Two measures: NaN/Inf samples (`RenderStats::bad_samples` must be 0) and shadow acne: seen
//! from straight above by an orthographic camera with one sample at each pixel center, a lit
//! matte plane must not render darker than its analytic radiance `Kd/pi * I * cos / d^2` by
//! more than 1e-3 relative (pbrt-v3's error-bounded ray offsets make self-shadowing
//! impossible, at any scale).
//!
//! `tests/stress.rs` also compares pbrt-rs with pbrt-v3's `e_stress_*` references; the figures
//! are printed (run with `--nocapture`).

use std::path::{Path, PathBuf};

use pbrt_rs::api::{self, Options};
use pbrt_rs::imageio::{self, Image};
use pbrt_rs::imgdiff;
use pbrt_rs::integrator::{self, Progress, RenderStats};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn render_str(text: &str, name: &str) -> (Image, RenderStats) {
    let options = Options {
        outfile: Some("unused.exr".into()),
        ..Default::default()
    };
    let (mut setup, _) = api::load_scene_str(text, name, options).unwrap_or_else(|d| {
        let msgs: Vec<String> = d.iter().map(ToString::to_string).collect();
        panic!("{name}: {}", msgs.join("\n"))
    });
    let stats = integrator::render(&mut setup, &Progress::default());
    (setup.film.image(), stats)
}

/// Formats numbers so that f32 parsing gives back exactly `v as f32`.
fn f(v: f64) -> String {
    format!("{:e}", v as f32)
}

fn pts(p: &[[f64; 3]]) -> String {
    p.iter()
        .flat_map(|q| q.iter().map(|&v| f(v)))
        .collect::<Vec<_>>()
        .join(" ")
}

// The unit-scale scene: a plane, a sphere, a box and a mirror sphere, two point lights,
// placed at `offset + scale * p`.

fn stress_scene(scale: f64, offset: [f64; 3], res: u32) -> String {
    let t = |p: [f64; 3]| -> [f64; 3] {
        [
            offset[0] + scale * p[0],
            offset[1] + scale * p[1],
            offset[2] + scale * p[2],
        ]
    };
    let eye = t([0.0, 2.0, -6.0]);
    let look = t([0.0, 0.6, 0.0]);
    let plane = [
        [-8.0, 0.0, -8.0],
        [-8.0, 0.0, 8.0],
        [8.0, 0.0, 8.0],
        [8.0, 0.0, -8.0],
    ]
    .map(t);
    let (c, h) = ([1.9, 0.5, 0.6], 0.5);
    let cube: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            let s = |b: usize| if i & b != 0 { h } else { -h };
            t([c[0] + s(1), c[1] + s(2), c[2] + s(4)])
        })
        .collect();
    let i2 = scale * scale;
    format!(
        r#"LookAt {eye} {look} 0 1 0
Camera "perspective" "float fov" [45]
Film "image" "integer xresolution" [{res}] "integer yresolution" [{res}]
Sampler "stratified" "integer xsamples" [1] "integer ysamples" [1] "bool jitter" "false"
PixelFilter "box"
Integrator "whitted" "integer maxdepth" [5]
WorldBegin
LightSource "point" "point from" [{l1}] "rgb I" [{i1} {i1} {i1}]
LightSource "point" "point from" [{l2}] "rgb I" [{i3} {i3} {i3}]
Material "matte" "rgb Kd" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3] "point P" [{plane}]
AttributeBegin
  Material "matte" "rgb Kd" [0.7 0.7 0.7]
  Translate {s1}
  Shape "sphere" "float radius" [{r1}]
AttributeEnd
AttributeBegin
  Material "matte" "rgb Kd" [0.3 0.5 0.8]
  Shape "trianglemesh" "point P" [{cube}]
    "integer indices" [0 1 3 0 3 2 4 6 7 4 7 5 0 4 5 0 5 1 2 3 7 2 7 6 0 2 6 0 6 4 1 5 7 1 7 3]
AttributeEnd
AttributeBegin
  Material "mirror" "rgb Kr" [0.9 0.9 0.9]
  Translate {s2}
  Shape "sphere" "float radius" [{r2}]
AttributeEnd
WorldEnd
"#,
        eye = pts(&[eye]),
        look = pts(&[look]),
        l1 = pts(&[t([7.0, 1.2, -2.0])]),
        l2 = pts(&[t([-1.0, 5.0, -3.0])]),
        i1 = f(60.0 * i2),
        i3 = f(15.0 * i2),
        plane = pts(&plane),
        s1 = pts(&[t([0.0, 1.0, 0.0])]),
        r1 = f(scale),
        s2 = pts(&[t([-1.7, 0.5, -0.6])]),
        r2 = f(0.5 * scale),
        cube = pts(&cube),
    )
}

/// Relative difference statistics of `a` against `b`: (max, pixels beyond 1e-5, beyond 1e-2).
fn rel_diff(a: &Image, b: &Image) -> (f64, usize, usize) {
    let mut max = 0.0f64;
    let (mut n5, mut n2) = (0, 0);
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (x, y) = (f64::from(p[c]), f64::from(q[c]));
            let d = (x - y).abs() / y.abs().max(1e-3);
            max = max.max(d);
            if d > 1e-5 {
                n5 += 1;
            }
            if d > 1e-2 {
                n2 += 1;
            }
        }
    }
    (max, n5, n2)
}

#[test]
fn scale_invariance() {
    let res = 64;
    let (unit, s) = render_str(&stress_scene(1.0, [0.0; 3], res), "unit");
    assert_eq!(s.bad_samples, 0);
    let n = (res * res * 3) as usize;
    for (name, scale, offset, max_edge_frac) in [
        ("tiny 1e-4", 1e-4, [0.0; 3], 0.01),
        ("huge 1e4", 1e4, [0.0; 3], 0.01),
        ("translated 1e5", 1.0, [1e5; 3], 0.10),
    ] {
        let (img, stats) = render_str(&stress_scene(scale, offset, res), name);
        let (max, n5, n2) = rel_diff(&img, &unit);
        println!(
            "{name}: bad samples {}, max rel diff {max:.2e}, {n5}/{n} values beyond 1e-5, {n2} beyond 1e-2",
            stats.bad_samples
        );
        assert_eq!(stats.bad_samples, 0, "{name}: NaN/Inf samples");
        // Geometry rounds differently at each scale, so silhouette pixels may flip; the rest
        // must match.
        assert!(
            (n2 as f64) < max_edge_frac * n as f64,
            "{name}: {n2} of {n} values differ by more than 1e-2"
        );
    }
}

/// An orthographic view from straight above (`+y`) of the square `[-half, half]^2` around
/// `center`, one sample at each pixel center; `world` is the WorldBegin block's contents.
fn top_view(center: [f64; 3], half: f64, res: u32, maxdepth: u32, world: &str) -> String {
    let eye = [center[0], center[1] + 10.0 * half, center[2]];
    format!(
        r#"LookAt {eye} {c} 0 0 1
Camera "orthographic" "float screenwindow" [{mh} {h} {mh} {h}]
Film "image" "integer xresolution" [{res}] "integer yresolution" [{res}]
Sampler "stratified" "integer xsamples" [1] "integer ysamples" [1] "bool jitter" "false"
PixelFilter "box"
Integrator "whitted" "integer maxdepth" [{maxdepth}]
WorldBegin
{world}
WorldEnd
"#,
        eye = pts(&[eye]),
        c = pts(&[center]),
        mh = f(-half),
        h = f(half),
    )
}

/// The world-space point seen at pixel (i, j) of [`top_view`] (the view is symmetric under
/// both flips, so the raster orientation does not matter for symmetric scenes).
fn pixel_point(center: [f64; 3], half: f64, res: u32, i: u32, j: u32) -> (f64, f64) {
    let u = (f64::from(i) + 0.5) / f64::from(res);
    let v = (f64::from(j) + 0.5) / f64::from(res);
    (
        center[0] + half * (2.0 * u - 1.0),
        center[2] + half * (2.0 * v - 1.0),
    )
}

struct Acne {
    acne: usize,
    brighter: usize,
    worst: f64,
    checked: usize,
}

/// Compares a top view of a lit plane `y = plane_y` (Kd 0.5, point light `light` with
/// intensity `intensity`) with the analytic radiance. Pixels for which `skip(x, z)` holds
/// (truly shadowed or covered) are not checked.
fn check_lit_plane(
    img: &Image,
    center: [f64; 3],
    half: f64,
    plane_y: f64,
    light: [f64; 3],
    intensity: f64,
    skip: &dyn Fn(f64, f64) -> bool,
) -> Acne {
    let res = img.width as u32;
    let mut out = Acne {
        acne: 0,
        brighter: 0,
        worst: 0.0,
        checked: 0,
    };
    // The light position as the renderer sees it (f32).
    let light = light.map(|v| f64::from(v as f32));
    for j in 0..res {
        for i in 0..res {
            let (x, z) = pixel_point(center, half, res, i, j);
            if skip(x, z) {
                continue;
            }
            let d = [light[0] - x, light[1] - plane_y, light[2] - z];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let cos = d[1] / d2.sqrt();
            let expected = 0.5 / std::f64::consts::PI * intensity * cos / d2;
            let got = f64::from(img.pixels[(j * res + i) as usize][1]);
            let rel = (got - expected) / expected;
            out.checked += 1;
            if rel < -1e-3 {
                out.acne += 1;
            } else if rel > 1e-3 {
                out.brighter += 1;
            }
            out.worst = out.worst.max(rel.abs());
        }
    }
    out
}

fn quad(y: f64, center: [f64; 3], half: f64) -> String {
    let (cx, cz) = (center[0], center[2]);
    pts(&[
        [cx - half, y, cz - half],
        [cx - half, y, cz + half],
        [cx + half, y, cz + half],
        [cx + half, y, cz - half],
    ])
}

/// A plane at `center` seen from above, lit by a point light at height `height` above its
/// center; at each scale and translation. A grazing light (low `height`) lights the corners at
/// a few degrees.
fn lit_plane_case(name: &str, scale: f64, offset: [f64; 3], height: f64, extra: &str) -> Acne {
    let res = 64;
    let center = offset;
    let half = 10.0 * scale;
    let light = [center[0], center[1] + height * scale, center[2]];
    let intensity = 100.0 * scale * scale;
    let world = format!(
        "LightSource \"point\" \"point from\" [{l}] \"rgb I\" [{i} {i} {i}]\n\
         Material \"matte\" \"rgb Kd\" [0.5 0.5 0.5]\n\
         Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3] \"point P\" [{q}]\n{extra}",
        l = pts(&[light]),
        i = f(intensity),
        q = quad(center[1], center, 1.5 * half),
    );
    let (img, stats) = render_str(&top_view(center, half, res, 5, &world), name);
    assert_eq!(stats.bad_samples, 0, "{name}: NaN/Inf samples");
    let r = check_lit_plane(
        &img,
        center,
        half,
        f64::from(center[1] as f32),
        light,
        f64::from(intensity as f32),
        &|_, _| false,
    );
    println!(
        "{name}: {} acne pixels, {} brighter, of {}; worst relative error {:.2e}",
        r.acne, r.brighter, r.checked, r.worst
    );
    r
}

#[test]
fn no_shadow_acne_at_any_scale_or_offset() {
    for (name, scale, offset, height) in [
        ("plane 1", 1.0, [0.0; 3], 3.0),
        ("plane 1e-4", 1e-4, [0.0; 3], 3.0),
        ("plane 1e4", 1e4, [0.0; 3], 3.0),
        // Coordinates near 1e5 are spaced 0.008 apart: a plane of scale 100 there.
        ("plane 100 at 1e5", 100.0, [1e5, 1e5, 1e5], 3.0),
        ("grazing 1", 1.0, [0.0; 3], 0.05),
        ("grazing 1e-4", 1e-4, [0.0; 3], 0.05),
        ("grazing 1e4", 1e4, [0.0; 3], 0.05),
    ] {
        let r = lit_plane_case(name, scale, offset, height, "");
        assert_eq!(r.acne, 0, "{name}: shadow acne");
        assert!(r.brighter <= r.checked / 100, "{name}: too bright");
    }
}

#[test]
fn coincident_and_nearly_coincident_planes() {
    // The camera is 100 units above a plane 30 wide: camera rays resolve t to about 6e-6
    // there, so a plane closer than that below the first one is z-fighting (the camera ray may
    // report the lower plane, which the upper one then truly shadows, as in pbrt-v3). Such
    // gaps are only checked for NaNs; resolvable gaps must show no acne at all.
    for (name, scale, gap, resolvable) in [
        ("coincident", 1.0, 0.0, true),
        ("coincident 1e4", 1e4, 0.0, true),
        ("1e-7 below", 1.0, -1e-7, false),
        ("1e-6 below", 1.0, -1e-6, false),
        ("1e-5 below", 1.0, -1e-5, false),
        ("1e-4 below", 1.0, -1e-4, true),
        ("1e-4 below at 1e-4", 1e-4, -1e-4, true),
        ("1e-4 below at 1e4", 1e4, -1e-4, true),
        ("1e-4 above", 1.0, 1e-4, true),
    ] {
        // A second plane, same material, `gap * scale` below the first (or coincident).
        let half = 15.0 * scale;
        let extra = format!(
            "Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3] \"point P\" [{}]",
            quad(gap * scale, [0.0; 3], half)
        );
        let r = lit_plane_case(name, scale, [0.0; 3], 3.0, &extra);
        // (A plane 1e-4 above is checked against the analytic value at height 0: that is
        // 7e-5 relative off, well within the 1e-3 tolerance.)
        if resolvable {
            assert_eq!(r.acne, 0, "{name}: shadow acne");
        }
    }
}

#[test]
fn long_thin_triangles() {
    // The plane cut into 2000 slivers 30 units long and 0.015 wide, fanned and stripped.
    for scale in [1.0, 1e4] {
        let n = 1000;
        let half = 15.0 * scale;
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for k in 0..=n {
            let x = -half + 2.0 * half * f64::from(k) / f64::from(n);
            p.push([x, 0.0, -half]);
            p.push([x, 0.0, half]);
        }
        for k in 0..n {
            let a = 2 * k;
            idx.extend([a, a + 1, a + 3, a, a + 3, a + 2]);
        }
        let res = 64;
        let light = [0.0, 3.0 * scale, 0.0];
        let intensity = 100.0 * scale * scale;
        let world = format!(
            "LightSource \"point\" \"point from\" [{l}] \"rgb I\" [{i} {i} {i}]\n\
             Material \"matte\" \"rgb Kd\" [0.5 0.5 0.5]\n\
             Shape \"trianglemesh\" \"integer indices\" [{idx}] \"point P\" [{p}]",
            l = pts(&[light]),
            i = f(intensity),
            idx = idx
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(" "),
            p = pts(&p),
        );
        let (img, stats) = render_str(&top_view([0.0; 3], 10.0 * scale, res, 5, &world), "slivers");
        assert_eq!(stats.bad_samples, 0);
        let r = check_lit_plane(
            &img,
            [0.0; 3],
            10.0 * scale,
            0.0,
            light,
            f64::from(intensity as f32),
            &|_, _| false,
        );
        println!(
            "slivers scale {scale}: {} acne, {} brighter, of {}; worst {:.2e}",
            r.acne, r.brighter, r.checked, r.worst
        );
        assert_eq!(r.acne, 0, "slivers: shadow acne");
    }
}

#[test]
fn sphere_shadow_is_where_it_should_be() {
    // A sphere of radius 1 centered 2 above the plane, light 6 above: pixels whose shadow ray
    // truly meets the sphere (with a margin) or that see the sphere are skipped; every other
    // pixel must be fully lit.
    let (r, cy, ly): (f64, f64, f64) = (1.0, 2.0, 6.0);
    let world = "Shape \"sphere\" \"float radius\" [1]";
    let world = format!("AttributeBegin\nTranslate 0 {cy} 0\n{world}\nAttributeEnd");
    let res = 64;
    let half = 10.0;
    let world_all = format!(
        "LightSource \"point\" \"point from\" [0 {ly} 0] \"rgb I\" [100 100 100]\n\
         Material \"matte\" \"rgb Kd\" [0.5 0.5 0.5]\n\
         Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3] \"point P\" [{q}]\n{world}",
        q = quad(0.0, [0.0; 3], 15.0),
    );
    let (img, stats) = render_str(&top_view([0.0; 3], half, res, 5, &world_all), "shadow");
    assert_eq!(stats.bad_samples, 0);
    // Shadow cone: points whose direction to the light passes within r of the center.
    let shadow_radius = r * ly / (ly - cy) / (1.0 - (r / (ly - cy)).powi(2)).sqrt();
    let margin = 2.0 * 2.0 * half / f64::from(res);
    let skip = |x: f64, z: f64| (x * x + z * z).sqrt() < shadow_radius.max(r) + margin;
    let a = check_lit_plane(&img, [0.0; 3], half, 0.0, [0.0, ly, 0.0], 100.0, &skip);
    println!(
        "sphere shadow: {} acne, {} brighter, of {}",
        a.acne, a.brighter, a.checked
    );
    assert_eq!(a.acne, 0);
    // And inside the shadow (well inside the sphere's silhouette the camera sees the sphere).
    let dark = (0..res * res)
        .filter(|&k| {
            let (x, z) = pixel_point([0.0; 3], half, res, k % res, k / res);
            let rr = (x * x + z * z).sqrt();
            rr > r + margin && rr < shadow_radius - margin
        })
        .filter(|&k| img.pixels[k as usize][1] > 0.0)
        .count();
    assert_eq!(dark, 0, "light leaks into the shadow");
}

#[test]
fn mirror_floor_maxdepth_50() {
    // A mirror floor under a mirror ceiling: rays bounce up to 50 times.
    let world = "LightSource \"point\" \"point from\" [0 0.5 0] \"rgb I\" [10 10 10]\n\
        Material \"mirror\" \"rgb Kr\" [0.95 0.95 0.95]\n\
        Shape \"trianglemesh\" \"integer indices\" [0 1 2 0 2 3] \"point P\" [-50 0 -50 -50 0 50 50 0 50 50 0 -50]\n\
        Shape \"trianglemesh\" \"integer indices\" [0 2 1 0 3 2] \"point P\" [-50 1 -50 -50 1 50 50 1 50 50 1 -50]\n\
        AttributeBegin\n Material \"matte\" \"rgb Kd\" [0.8 0.3 0.2]\n Translate 0.7 0.3 0.4\n Shape \"sphere\" \"float radius\" [0.2]\nAttributeEnd\n\
        AttributeBegin\n Translate -0.5 0.5 0.3\n Shape \"sphere\" \"float radius\" [0.2]\nAttributeEnd";
    let text = format!(
        "LookAt -3 0.5 -3  0 0.5 0  0 1 0\nCamera \"perspective\" \"float fov\" [60]\n\
         Film \"image\" \"integer xresolution\" [48] \"integer yresolution\" [48]\n\
         Sampler \"stratified\" \"integer xsamples\" [1] \"integer ysamples\" [1]\n\
         Integrator \"whitted\" \"integer maxdepth\" [50]\nWorldBegin\n{world}\nWorldEnd\n"
    );
    let (img, stats) = render_str(&text, "mirrors");
    println!(
        "mirror floor maxdepth 50: {} reflection rays, {} bad samples",
        stats.reflection_rays, stats.bad_samples
    );
    assert_eq!(stats.bad_samples, 0);
    assert!(img
        .pixels
        .iter()
        .flatten()
        .all(|v| v.is_finite() && *v >= 0.0));
    assert!(stats.reflection_rays > 10 * 48 * 48, "rays did not bounce");
}

#[test]
fn compare_with_pbrt_v3_stress_references() {
    // pbrt-v3's renders of scenes/synthetic/e_stress_*; the 1-spp scenes are deterministic
    // (stratified without jitter or the same seeds as pbrt-v3).
    for kind in ["unit", "tiny", "huge", "mixed"] {
        for spp in [1, 4, 16] {
            let name = format!("e_stress_{kind}_{spp}");
            let text =
                std::fs::read_to_string(repo(&format!("scenes/synthetic/{name}.pbrt"))).unwrap();
            let (img, stats) = render_str(&text, &name);
            let reference =
                imageio::read_image(&repo(&format!("golden/pbrt-v3/synthetic/{name}.exr")))
                    .unwrap();
            let nan_ref = reference
                .pixels
                .iter()
                .flatten()
                .filter(|v| !v.is_finite())
                .count();
            let d = imgdiff::diff(&img, &reference).unwrap();
            let (max, _, n2) = rel_diff(&img, &reference);
            println!(
                "{name}: bad samples {} (pbrt-v3 non-finite values {nan_ref}), relMSE {:.3e}, mean ratio {:.5}, max rel {max:.2e}, {n2} values beyond 1e-2",
                stats.bad_samples, d.rel_mse, d.mean_ratio
            );
            assert_eq!(stats.bad_samples, 0, "{name}");
            assert!((d.mean_ratio - 1.0).abs() < 1e-3, "{name}: mean differs");
            assert!(d.rel_mse < 1e-4, "{name}: relMSE {}", d.rel_mse);
        }
    }
}
