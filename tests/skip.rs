//! The skip switches of `pbrt_rs::skip` change no pixel: scenes from `scenes/` (matte-only,
//! mirror, area lights, meshes with normals and uvs, every sampler) render bit for bit the same
//! with all switches on, each one off, all off and each one alone, with the same ray counts;
//! and the scene analysis finds what each scene uses.

use glam::Vec3;
use pbrt_rs::api::{self, Options};
use pbrt_rs::bench::{same_pixels, switch_configs};
use pbrt_rs::imageio::Image;
use pbrt_rs::integrator::{self, Progress, RenderStats};
use pbrt_rs::scene::RenderSetup;
use pbrt_rs::skip::{LightReach, Skips};

fn repo(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn options(spp: Option<u32>) -> Options {
    Options {
        spp,
        outfile: Some("unused.exr".into()),
        ..Default::default()
    }
}

fn load(scene: &str, spp: Option<u32>) -> RenderSetup {
    load_cropped(scene, spp, None)
}

/// The big scenes render a window of the image (the part with every material and light).
fn load_cropped(scene: &str, spp: Option<u32>, crop_window: Option<[f32; 4]>) -> RenderSetup {
    let options = Options {
        crop_window,
        ..options(spp)
    };
    api::load_scene(&repo(scene), options)
        .unwrap_or_else(|d| panic!("{scene}: {}", d[0]))
        .0
}

fn load_str(text: &str) -> RenderSetup {
    api::load_scene_str(text, "skip.pbrt", options(None))
        .unwrap_or_else(|d| panic!("{}", d[0]))
        .0
}

/// Renders `setup` with all switches on, each one off, all off and (with `alone`) each one on
/// by itself, and checks each image and its ray counts against the all-on render.
fn assert_switches_exact_with(name: &str, mut setup: RenderSetup, alone: bool) {
    let film = setup.film.clone();
    let mut reference: Option<(Image, RenderStats)> = None;
    for (config, skips) in switch_configs(alone) {
        setup.film = film.clone();
        setup.skips = skips;
        let stats = integrator::render(&mut setup, &Progress::default());
        let image = setup.film.image();
        match &reference {
            None => {
                assert_eq!(skips, Skips::ALL);
                reference = Some((image, stats));
            }
            Some((ref_image, ref_stats)) => {
                assert!(
                    same_pixels(ref_image, &image),
                    "{name}: \"{config}\" changes the image"
                );
                assert_eq!(
                    *ref_stats, stats,
                    "{name}: \"{config}\" changes the ray counts"
                );
            }
        }
    }
}

fn assert_switches_exact(name: &str, setup: RenderSetup) {
    assert_switches_exact_with(name, setup, false);
}

#[test]
fn matte_point_light_scenes_are_exact() {
    assert_switches_exact(
        "a_point_shadow",
        load("scenes/synthetic/a_point_shadow_4.pbrt", None),
    );
    // Random sampler: skipped samples must advance its generator
    assert_switches_exact(
        "e_stress_mixed",
        load("scenes/synthetic/e_stress_mixed_1.pbrt", None),
    );
}

#[test]
fn mirror_and_area_light_scenes_are_exact() {
    assert_switches_exact(
        "c_mirror_floor",
        load("scenes/synthetic/c_mirror_floor_4.pbrt", None),
    );
    assert_switches_exact("d_cornell", load("scenes/synthetic/d_cornell_4.pbrt", None));
    assert_switches_exact(
        "dragon-mirror",
        load_cropped(
            "scenes/dragon-mirror.pbrt",
            Some(1),
            Some([0.2, 0.8, 0.3, 0.9]),
        ),
    );
}

#[test]
fn real_scenes_with_normals_uvs_and_sphere_lights_are_exact() {
    // Stratified sampler, meshes with N and uv, a light with vertex normals
    assert_switches_exact(
        "bitterli",
        load_cropped(
            "scenes/real/bitterli-cornell-box.pbrt",
            Some(4),
            Some([0.0, 1.0, 0.0, 0.5]),
        ),
    );
    // A one-sided sphere light
    assert_switches_exact(
        "cpbrt-dragonarealight",
        load("scenes/real/cpbrt-dragonarealight.pbrt", Some(1)),
    );
    // Two point lights and a matte dragon: the stratified sampler fills only the film's table
    assert_switches_exact(
        "cpbrt-dragon",
        load_cropped(
            "scenes/real/cpbrt-dragon.pbrt",
            Some(4),
            Some([0.3, 0.7, 0.3, 0.7]),
        ),
    );
}

/// The original Cornell box's walls are planar only up to the rounding of their coordinates,
/// and its boxes stand on the floor: `occluders` counts points within 1e-7 of a plane as on
/// it, and with 1e-6 a pixel of this crop (at the foot of the tall box) would change.
#[test]
fn occluders_leave_the_cornell_box_walls_out_exactly() {
    assert_switches_exact(
        "rs_pbrt-cornell_box",
        load_cropped(
            "scenes/real/rs_pbrt-cornell_box.pbrt",
            None,
            Some([0.42, 0.5, 0.75, 1.0]),
        ),
    );
}

/// Every light and material kind, a lens, and a mesh with N, S and uv.
fn kitchen_sink(sampler: &str) -> String {
    format!(
        r#"
LookAt 0 2 -6  0 0.5 0  0 1 0
Camera "perspective" "float fov" [40] "float lensradius" [0.05] "float focaldistance" [6]
Film "image" "integer xresolution" [48] "integer yresolution" [32] "string filename" "k.exr"
Sampler "{sampler}" "integer pixelsamples" [4] "integer xsamples" [2] "integer ysamples" [2]
Integrator "whitted" "integer maxdepth" [5]
WorldBegin
LightSource "spot" "rgb I" [30 30 30] "point from" [2 5 -2] "point to" [0 0 0]
    "float coneangle" [25] "float conedeltaangle" [5]
LightSource "distant" "rgb L" [0.5 0.5 0.5] "point from" [1 1 -1] "point to" [0 0 0]
LightSource "point" "rgb I" [5 5 5] "point from" [-2 3 -1]
AttributeBegin
  Translate 0 3 0
  Rotate 90 1 0 0
  AreaLightSource "diffuse" "rgb L" [4 4 4]
  Shape "disk" "float radius" [0.5]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [2 1 1] "bool twosided" "true"
  Shape "trianglemesh" "integer indices" [0 1 2] "point P" [-3 0.5 2  -2 2 2  -3 2 1]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [1 2 1]
  ReverseOrientation
  Shape "trianglemesh" "integer indices" [0 1 2] "point P" [3 0.5 2  3 2 1  2 2 2]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [1 1 3]
  Translate -1.5 2.5 0
  Shape "sphere" "float radius" [0.2]
AttributeEnd
AttributeBegin
  Material "matte" "rgb Kd" [0.6 0.6 0.6] "float sigma" [20]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
      "point P" [-5 0 -5  -5 0 5  5 0 5  5 0 -5]
      "normal N" [0 1 0  0.1 1 0  0 1 0.1  0 1 0]
      "vector S" [1 0 0  1 0 0  1 0 0  1 0 0]
      "float uv" [0 0  0 2  2 2  2 0]
AttributeEnd
AttributeBegin
  Material "glass" "float eta" [1.5]
  Translate 0.8 0.6 0
  Shape "sphere" "float radius" [0.6]
AttributeEnd
AttributeBegin
  Material "mirror"
  Translate -0.8 0.5 0.5
  Shape "sphere" "float radius" [0.5]
AttributeEnd
AttributeBegin
  Material "matte" "rgb Kd" [0.3 0.5 0.8]
  Shape "trianglemesh" "integer indices" [0 1 2 0 2 3]
      "point P" [-5 0 5  -5 4 5  5 4 5  5 0 5]
AttributeEnd
WorldEnd
"#
    )
}

#[test]
fn every_light_material_and_sampler_is_exact() {
    for sampler in [
        "random",
        "stratified",
        "halton",
        "sobol",
        "02sequence",
        "maxmindist",
    ] {
        assert_switches_exact_with(sampler, load_str(&kitchen_sink(sampler)), true);
        // Without the glass and mirror spheres no material is specular
        let matte = kitchen_sink(sampler)
            .replace(r#"Material "glass""#, r#"Material "matte""#)
            .replace(r#"Material "mirror""#, r#"Material "matte""#);
        let setup = load_str(&matte);
        assert!(!setup.needs.specular);
        assert_switches_exact_with(&format!("{sampler}, matte"), setup, true);
    }
}

/// Whitted's bound on the dimensions a camera sample reads holds where they run deepest:
/// seven lights, and glass and mirror spheres that send rays down to the last depth. The
/// Halton sampler makes only the permutations of those dimensions, and would make the rest
/// if a dimension past them were read.
#[test]
fn whitted_reads_no_dimension_past_its_bound() {
    let mut setup = load_str(&kitchen_sink("halton"));
    let dims = integrator::whitted_dimensions(
        setup.whitted.max_depth,
        setup.scene.lights.len(),
        setup.needs.specular,
    );
    assert!(dims > 100 && dims < 1000, "{dims}");
    let stats = integrator::render(&mut setup, &Progress::default());
    assert!(stats.reflection_rays > 0 && stats.transmission_rays > 0);
    assert!(!setup.sampler.read_past_reserve());
}

#[test]
fn analysis_finds_what_a_scene_uses() {
    let k = load_str(&kitchen_sink("halton")).needs;
    assert!(k.specular && k.camera_lens);
    assert!(!k.surface_uv, "no pbrt-rs material reads uv");
    assert_eq!(
        (
            k.meshes_with_uv,
            k.meshes_with_normals,
            k.meshes_with_tangents
        ),
        (1, 1, 1)
    );
    assert_eq!(k.light_reach.len(), 7);
    assert!(matches!(k.light_reach[0], LightReach::Point(_))); // spot
    assert_eq!(
        k.light_reach[1],
        LightReach::Direction(Vec3::new(1.0, 1.0, -1.0).normalize())
    );
    assert_eq!(
        k.light_reach[2],
        LightReach::Point(Vec3::new(-2.0, 3.0, -1.0))
    );
    let area = |r: &LightReach| match r {
        LightReach::Area { count, front, .. } => (*count, *front),
        other => panic!("not an area light: {other:?}"),
    };
    // Disk and sphere: bounding boxes, no one-sided plane; the two-sided triangle: no plane
    assert_eq!(area(&k.light_reach[3]), (8, None));
    assert_eq!(area(&k.light_reach[4]), (3, None));
    assert_eq!(area(&k.light_reach[6]), (8, None));
    // The reversed triangle emits against its vertex order's normal
    let (p0, p1, p2) = (
        Vec3::new(3.0, 0.5, 2.0),
        Vec3::new(3.0, 2.0, 1.0),
        Vec3::new(2.0, 2.0, 2.0),
    );
    let n = (p1 - p0).cross(p2 - p0).normalize();
    assert_eq!(area(&k.light_reach[5]), (3, Some(-n)));

    // A matte-only scene with point lights and a pinhole camera
    let a = load("scenes/synthetic/a_point_shadow_1.pbrt", None).needs;
    assert!(!a.specular && !a.camera_lens && !a.surface_uv);
    assert!(a
        .light_reach
        .iter()
        .all(|r| matches!(r, LightReach::Point(_))));

    // The Cornell box's one-sided ceiling light faces down; the mirror sphere is specular
    let d = load("scenes/synthetic/d_cornell_1.pbrt", None).needs;
    assert!(d.specular);
    for r in &d.light_reach {
        assert_eq!(area(r), (3, Some(Vec3::new(0.0, -1.0, 0.0))));
    }

    // Bitterli's meshes have uv and N (still no material reads uv); its light has vertex
    // normals on the emitting side, so it still gets a one-sided plane
    let b = load("scenes/real/bitterli-cornell-box.pbrt", Some(1)).needs;
    assert!(b.meshes_with_uv > 0 && b.meshes_with_normals > 0 && !b.surface_uv);
    for r in &b.light_reach {
        let (_, front) = area(r);
        assert!(front.is_some_and(|n| n.y < -0.99), "{r:?}");
    }

    // A non-constant texture is replaced by its default, so nothing reads uv
    let t = load_str(
        r#"Film "image" "integer xresolution" [4] "integer yresolution" [4]
WorldBegin
Texture "checks" "spectrum" "checkerboard" "float uscale" [4]
Material "matte" "texture Kd" "checks"
Shape "sphere"
WorldEnd"#,
    )
    .needs;
    assert!(!t.surface_uv);
}
