//! Scenes with closed-form answers, rendered end to end (parser, scene building, camera,
//! sampler, Whitted integrator, lights, materials, film).
//!
//! Each test states the radiance it expects and why. Deterministic scenes (point, spot and
//! distant lights, specular paths, and the sphere-interior area light, whose light sampling has
//! zero variance) are checked per pixel to 1e-3 relative; noisy ones (the disk light) by their
//! mean and a per-pixel z-test with the film's own variance estimate.

use pbrt_rs::api::{self, Options};
use pbrt_rs::imageio::Image;
use pbrt_rs::integrator::{self, Progress};

use std::f64::consts::PI;

/// Renders scene text; returns the image and the film's per-pixel estimator variance.
fn render(text: &str) -> (Image, Image) {
    let options = Options {
        outfile: Some("unused.exr".into()),
        variance: true,
        ..Default::default()
    };
    let (mut setup, _) = api::load_scene_str(text, "analytic.pbrt", options).unwrap_or_else(|d| {
        panic!(
            "{}\n{text}",
            d.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        )
    });
    let stats = integrator::render(&mut setup, &Progress::default());
    assert_eq!(stats.bad_samples, 0, "NaN/Inf samples");
    (setup.film.image(), setup.film.variance_image())
}

/// Asserts every channel of every pixel equals `want` within `rel` relative.
fn assert_all(img: &Image, want: f64, rel: f64, what: &str) {
    for (i, p) in img.pixels.iter().enumerate() {
        for &v in p {
            assert!(
                (f64::from(v) - want).abs() <= rel * want.abs() + 1e-6,
                "{what}: pixel ({}, {}) is {v}, expected {want}",
                i % img.width,
                i / img.width
            );
        }
    }
}

fn mean(img: &Image) -> f64 {
    img.pixels
        .iter()
        .flatten()
        .map(|&v| f64::from(v))
        .sum::<f64>()
        / (img.pixels.len() * 3) as f64
}

/// `Sampler` lines for every sampler pbrt-rs implements, each with about 4 samples per pixel.
const SAMPLERS: [&str; 6] = [
    r#"Sampler "random" "integer pixelsamples" [4]"#,
    r#"Sampler "stratified" "integer xsamples" [2] "integer ysamples" [2]"#,
    r#"Sampler "halton" "integer pixelsamples" [4]"#,
    r#"Sampler "sobol" "integer pixelsamples" [4]"#,
    r#"Sampler "02sequence" "integer pixelsamples" [4]"#,
    r#"Sampler "maxmindist" "integer pixelsamples" [4]"#,
];

/// Camera at the centre of a sphere of radius 2; both camera models (the orthographic screen
/// window [-1, 1]^2 stays inside the sphere).
const CAMERAS: [&str; 2] = [
    r#"Camera "perspective" "float fov" [90]"#,
    r#"Camera "orthographic""#,
];

fn sphere_interior(camera: &str, sampler: &str, world: &str) -> String {
    format!(
        r#"LookAt 0 0 0  0 0 1  0 1 0
{camera}
{sampler}
PixelFilter "box"
Film "image" "integer xresolution" [16] "integer yresolution" [16] "string filename" ["x.exr"]
Integrator "whitted"
WorldBegin
{world}
WorldEnd
"#
    )
}

/// A point light of intensity `I = 4 pi` at the centre of a matte sphere (`Kd = 0.5`, radius
/// 2) seen from inside: `L = Kd / pi * I / r^2 * cos = 0.5 / pi * 4 pi / 4 * 1 = 0.5` at every
/// point, for every sampler and camera.
#[test]
fn point_light_inside_sphere_gives_half_everywhere() {
    let world = r#"LightSource "point" "rgb I" [12.566371 12.566371 12.566371]
ReverseOrientation
Material "matte" "rgb Kd" [0.5 0.5 0.5]
Shape "sphere" "float radius" [2]"#;
    for camera in CAMERAS {
        for sampler in SAMPLERS {
            let (img, _) = render(&sphere_interior(camera, sampler, world));
            assert_all(&img, 0.5, 1e-3, &format!("{camera} / {sampler}"));
        }
    }
}

/// The same sphere as a one-sided diffuse area light (`L = 0.5`, emitting inwards) with
/// `Kd = 0.5`: Whitted sees the emission plus one bounce of direct light from the sphere
/// itself, `0.5 + Kd * L = 0.75` (the interior of a sphere sees radiance `L` in every
/// direction, so the irradiance is `pi L`). Seen from inside, pbrt samples the sphere by area;
/// for two points on a sphere `cos_i = cos_l = d / 2R`, so each light sample's estimate
/// `Kd/pi * L * cos_i * cos_l * 4 pi R^2 / d^2` is exactly `Kd * L`: every sample gives 0.75.
#[test]
fn emitting_sphere_interior_gives_three_quarters() {
    let world = r#"AttributeBegin
AreaLightSource "diffuse" "rgb L" [0.5 0.5 0.5]
ReverseOrientation
Material "matte" "rgb Kd" [0.5 0.5 0.5]
Shape "sphere" "float radius" [2]
AttributeEnd"#;
    for camera in CAMERAS {
        for sampler in SAMPLERS {
            let what = format!("{camera} / {sampler}");
            let (img, var) = render(&sphere_interior(camera, sampler, world));
            let m = mean(&img);
            assert!((m - 0.75).abs() < 0.0075, "{what}: mean {m}, expected 0.75");
            // Per pixel: within 5 standard errors of the film's variance estimate, and to
            // rounding since the estimator has no variance
            for (p, v) in img.pixels.iter().zip(&var.pixels) {
                for c in 0..3 {
                    let tol = 5.0 * f64::from(v[c]).sqrt() + 1e-3 * 0.75;
                    assert!(
                        (f64::from(p[c]) - 0.75).abs() <= tol,
                        "{what}: pixel {p:?}, variance {v:?}"
                    );
                }
            }
        }
    }
}

/// An orthographic camera looking straight down, a matte plane (`Kd`) at `z = 0` and a light
/// above it; a small screen window so that every pixel sees the plane within 0.02 of the
/// origin.
fn plane_under(light: &str, kd: f64, screen: f64, res: u32, sampler: &str) -> String {
    format!(
        r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "orthographic" "float screenwindow" [-{screen} {screen} -{screen} {screen}]
{sampler}
PixelFilter "box"
Film "image" "integer xresolution" [{res}] "integer yresolution" [{res}] "string filename" ["x.exr"]
Integrator "whitted"
WorldBegin
{light}
Material "matte" "rgb Kd" [{kd} {kd} {kd}]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
    "point P" [-100 -100 0  100 -100 0  100 100 0  -100 100 0]
WorldEnd
"#
    )
}

/// A point light of intensity `I` at height `h` over a matte plane: at the foot of the
/// perpendicular `L = Kd / pi * I / h^2`. (Across a 0.02-wide window the value changes by
/// `1.5 r^2 / h^2 < 1e-4`.)
#[test]
fn point_light_over_plane() {
    let (kd, i, h) = (0.6, 3.0, 2.0);
    let scene = plane_under(
        &format!(r#"LightSource "point" "rgb I" [{i} {i} {i}] "point from" [0 0 {h}]"#),
        kd,
        0.01,
        5,
        r#"Sampler "halton" "integer pixelsamples" [4]"#,
    );
    let (img, _) = render(&scene);
    assert_all(&img, kd / PI * i / (h * h), 1e-3, "point light");
}

/// Spot light at height `h` pointing down with a 30-degree cone and 5-degree falloff: inside
/// the inner cone (`r < h tan 25`) it is a point light of intensity `I`,
/// `L = Kd / pi * I * cos / d^2 = Kd / pi * I * h / (h^2 + r^2)^1.5`; outside the cone
/// (`r > h tan 30`) the plane is black.
#[test]
fn spot_light_inside_and_outside_its_cone() {
    let (kd, i, h) = (0.5, 4.0, 2.0);
    let (res, screen) = (64usize, 2.0);
    let scene = plane_under(
        &format!(
            r#"LightSource "spot" "rgb I" [{i} {i} {i}] "point from" [0 0 {h}] "point to" [0 0 0]
    "float coneangle" [30] "float conedeltaangle" [5]"#
        ),
        kd,
        screen,
        res as u32,
        r#"Sampler "stratified" "integer xsamples" [4] "integer ysamples" [4]"#,
    );
    let (img, _) = render(&scene);
    let (inner, outer) = (h * 25f64.to_radians().tan(), h * 30f64.to_radians().tan());
    let pixel = 2.0 * screen / res as f64;
    let (mut inside, mut outside) = (0, 0);
    for y in 0..res {
        for x in 0..res {
            // Pixel centre on the plane (image rows go down, y up)
            let px = -screen + (x as f64 + 0.5) * pixel;
            let py = screen - (y as f64 + 0.5) * pixel;
            let r = (px * px + py * py).sqrt();
            let v = f64::from(img.get(x, y)[1]);
            if r + pixel < inner {
                // The pixel average differs from the centre value by the curvature over a
                // pixel and the stratified jitter, well under 0.5%
                let want = kd / PI * i * h / (h * h + r * r).powf(1.5);
                assert!(
                    (v - want).abs() <= 5e-3 * want,
                    "({x}, {y}) r {r:.3}: {v} vs {want}"
                );
                inside += 1;
            } else if r - pixel > outer {
                assert_eq!(v, 0.0, "({x}, {y}) r {r:.3} outside the cone");
                outside += 1;
            }
        }
    }
    assert!(inside > 500 && outside > 1000, "{inside} {outside}");
}

/// A distant light of radiance `L` arriving at 45 degrees: `L_out = Kd / pi * L * cos 45`
/// everywhere on the plane.
#[test]
fn distant_light_on_plane() {
    let (kd, l) = (0.8, 2.0);
    let scene = plane_under(
        &format!(
            r#"LightSource "distant" "rgb L" [{l} {l} {l}] "point from" [1 0 1] "point to" [0 0 0]"#
        ),
        kd,
        1.0,
        8,
        r#"Sampler "random" "integer pixelsamples" [1]"#,
    );
    let (img, _) = render(&scene);
    assert_all(
        &img,
        kd / PI * l * std::f64::consts::FRAC_1_SQRT_2,
        1e-3,
        "distant light",
    );
}

/// A downward-facing disk light of radius `r` and radiance `L` at height `h` above a matte
/// plane: on the axis the irradiance is `E = pi L r^2 / (h^2 + r^2)`, so
/// `L_out = Kd * L * r^2 / (h^2 + r^2)`. The camera sits between the disk and the plane and
/// sees only the plane's points within 0.01 of the axis (where `E` changes by < 1e-5).
#[test]
fn disk_light_above_a_point() {
    let (kd, l, r, h) = (0.5, 3.0, 1.0, 2.0);
    let scene = format!(
        r#"LookAt 0 0 1  0 0 0  0 1 0
Camera "orthographic" "float screenwindow" [-0.01 0.01 -0.01 0.01]
Sampler "random" "integer pixelsamples" [256]
PixelFilter "box"
Film "image" "integer xresolution" [6] "integer yresolution" [6] "string filename" ["x.exr"]
Integrator "whitted"
WorldBegin
AttributeBegin
AreaLightSource "diffuse" "rgb L" [{l} {l} {l}]
Translate 0 0 {h}
ReverseOrientation
Shape "disk" "float radius" [{r}]
AttributeEnd
Material "matte" "rgb Kd" [{kd} {kd} {kd}]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
    "point P" [-100 -100 0  100 -100 0  100 100 0  -100 100 0]
WorldEnd
"#
    );
    let want = kd * l * r * r / (h * h + r * r);
    let (img, var) = render(&scene);
    let m = mean(&img);
    assert!((m - want).abs() < 0.01 * want, "mean {m}, expected {want}");
    // Sidak-corrected two-sided level 0.01 over 36 pixels x 3 channels: |z| < 3.6
    for (p, v) in img.pixels.iter().zip(&var.pixels) {
        for c in 0..3 {
            let sd = f64::from(v[c]).sqrt();
            assert!(
                sd > 0.0 && (f64::from(p[c]) - want).abs() <= 3.6 * sd,
                "pixel {p:?} variance {v:?}, expected {want}"
            );
        }
    }
}

/// A camera looking through a mirror at a uniform emitter: a mirror of reflectance `Kr` in
/// front of the camera, an emitting disk of radiance `L` behind it. Every pixel sees `Kr * L`.
#[test]
fn mirror_facing_an_emitter() {
    let (kr, l) = (0.7, 2.0);
    let scene = format!(
        r#"LookAt 0 0 0  0 0 1  0 1 0
Camera "perspective" "float fov" [40]
Sampler "halton" "integer pixelsamples" [4]
Film "image" "integer xresolution" [16] "integer yresolution" [16] "string filename" ["x.exr"]
Integrator "whitted"
WorldBegin
AttributeBegin
Material "mirror" "rgb Kr" [{kr} {kr} {kr}]
Translate 0 0 2
Shape "disk" "float radius" [100]
AttributeEnd
AttributeBegin
AreaLightSource "diffuse" "rgb L" [{l} {l} {l}] "bool twosided" "true"
Translate 0 0 -1
Shape "disk" "float radius" [100]
AttributeEnd
WorldEnd
"#
    );
    let (img, _) = render(&scene);
    assert_all(&img, kr * l, 1e-3, "mirror");
}

/// A glass slab (index 1.5, two parallel disks, both normals outwards) between an
/// orthographic camera and an emitter of radiance `L`, at normal incidence. Each interface
/// reflects `R = ((1.5 - 1) / (1.5 + 1))^2 = 0.04` and transmits `T = 0.96`; the `1/eta^2`
/// radiance scaling on entering cancels the `eta^2` on leaving. With `maxdepth` 5 the paths
/// that reach the emitter are "through" (`T^2`) and "through after one internal round trip"
/// (`T^2 R^2`; the ray at depth 4 is the last traced), so `L_out = L * T^2 * (1 + R^2)`.
/// The light reflected towards the camera side finds nothing.
#[test]
fn glass_slab_at_normal_incidence() {
    let l = 1.0;
    let scene = format!(
        r#"LookAt 0 0 5  0 0 0  0 1 0
Camera "orthographic" "float screenwindow" [-0.5 0.5 -0.5 0.5]
Sampler "halton" "integer pixelsamples" [1]
Film "image" "integer xresolution" [8] "integer yresolution" [8] "string filename" ["x.exr"]
Integrator "whitted" "integer maxdepth" [5]
WorldBegin
AttributeBegin
Material "glass" "float index" [1.5]
AttributeBegin
Translate 0 0 0.1
Shape "disk" "float radius" [10]
AttributeEnd
AttributeBegin
Translate 0 0 -0.1
ReverseOrientation
Shape "disk" "float radius" [10]
AttributeEnd
AttributeEnd
AttributeBegin
AreaLightSource "diffuse" "rgb L" [{l} {l} {l}]
Translate 0 0 -1
Shape "disk" "float radius" [10]
AttributeEnd
WorldEnd
"#
    );
    let (r, t) = (0.04, 0.96);
    let (img, _) = render(&scene);
    assert_all(&img, l * t * t * (1.0 + r * r), 1e-3, "glass slab");
}

/// Geometry written through `ObjectBegin` / `ObjectInstance` (with a per-instance transform)
/// renders the same image as the same geometry written directly.
#[test]
fn object_instances_equal_direct_geometry() {
    let scene = |world: &str| {
        format!(
            r#"LookAt 0 -6 3  0 0 0.5  0 0 1
Camera "perspective" "float fov" [40]
Sampler "halton" "integer pixelsamples" [4]
Film "image" "integer xresolution" [48] "integer yresolution" [32] "string filename" ["x.exr"]
Integrator "whitted"
WorldBegin
LightSource "point" "rgb I" [20 20 20] "point from" [2 -2 5]
Material "matte" "rgb Kd" [0.5 0.5 0.5]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
    "point P" [-10 -10 0  10 -10 0  10 10 0  -10 10 0]
{world}
WorldEnd
"#
        )
    };
    let thing = r#"Material "matte" "rgb Kd" [0.2 0.6 0.3]
Translate 0 0 0.5
Shape "sphere" "float radius" [0.5]
Translate 0.8 0 0
Shape "sphere" "float radius" [0.25]"#;
    let direct = scene(&format!(
        "AttributeBegin\nTranslate -1 0 0\n{thing}\nAttributeEnd\nAttributeBegin\nTranslate 1.2 0.5 0\n{thing}\nAttributeEnd"
    ));
    let instanced = scene(&format!(
        "ObjectBegin \"thing\"\n{thing}\nObjectEnd\nAttributeBegin\nTranslate -1 0 0\nObjectInstance \"thing\"\nAttributeEnd\nAttributeBegin\nTranslate 1.2 0.5 0\nObjectInstance \"thing\"\nAttributeEnd"
    ));
    let (a, _) = render(&direct);
    let (b, _) = render(&instanced);
    assert!(mean(&a) > 0.01, "the scene should not be black");
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            assert!(
                (p[c] - q[c]).abs() <= 1e-4 * p[c].abs().max(1.0),
                "{p:?} vs {q:?}"
            );
        }
    }
}

/// A glass sphere instanced under a mirroring transform keeps its outward normals, as in
/// pbrt-v3, where only the definition-time transform flips a quadric's normal and the instance
/// transform carries it like any normal: the render equals the unmirrored sphere's (a sphere
/// centred on the mirror plane is its own mirror image), while a sphere defined directly under
/// the mirror has inward normals and refracts differently.
#[test]
fn mirrored_instance_keeps_quadric_orientation() {
    let scene = |world: &str| {
        format!(
            r#"LookAt 0 -6 1  0 0 1  0 0 1
Camera "perspective" "float fov" [30]
Sampler "halton" "integer pixelsamples" [1]
Film "image" "integer xresolution" [48] "integer yresolution" [48] "string filename" ["x.exr"]
Integrator "whitted" "integer maxdepth" [6]
WorldBegin
LightSource "point" "rgb I" [30 30 30] "point from" [1 -3 5]
Material "matte" "rgb Kd" [0.6 0.6 0.6]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
    "point P" [-10 10 -1  10 10 -1  10 10 10  -10 10 10]
Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
    "point P" [-10 -10 0  10 -10 0  10 10 0  -10 10 0]
{world}
WorldEnd
"#
        )
    };
    let glass = r#"Material "glass" "float eta" [1.5]
Translate 0 0 1
Shape "sphere" "float radius" [0.8]"#;
    let plain = scene(&format!("AttributeBegin\n{glass}\nAttributeEnd"));
    let instanced = scene(&format!(
        "ObjectBegin \"ball\"\n{glass}\nObjectEnd\nAttributeBegin\nScale -1 1 1\nObjectInstance \"ball\"\nAttributeEnd"
    ));
    let direct_mirrored = scene(&format!(
        "AttributeBegin\nScale -1 1 1\n{glass}\nAttributeEnd"
    ));
    let (a, _) = render(&plain);
    let (b, _) = render(&instanced);
    let (c, _) = render(&direct_mirrored);
    let max_diff = |x: &Image, y: &Image| {
        x.pixels
            .iter()
            .zip(&y.pixels)
            .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
            .fold(0.0f32, f32::max)
    };
    assert!(mean(&a) > 0.01, "the scene should not be black");
    assert!(
        max_diff(&a, &b) <= 1e-3,
        "mirrored instance differs: {}",
        max_diff(&a, &b)
    );
    assert!(
        max_diff(&a, &c) > 1e-2,
        "inward normals should change the glass"
    );
}
