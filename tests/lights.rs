//! Tests of pbrt-v3's lights: point, spot, distant and diffuse area, through the [`Light`]
//! interface. Area-light and visibility tests use the real shapes and BVH.

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use pbrt_rs::geometry::{Bounds3, Ray, Transform};
use pbrt_rs::interaction::Interaction;
use pbrt_rs::lights::{
    is_delta_light, DiffuseAreaLight, DistantLight, Light, LightFlags, PointLight, SpotLight,
};
use pbrt_rs::shapes::{Shape, Sphere};

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn assert_vec_close(a: Vec3, b: Vec3, tol: f32) {
    assert!(
        (a - b).abs().max_element() <= tol * (1.0 + a.abs().max_element()),
        "{a:?} != {b:?}"
    );
}

fn at(p: Vec3) -> Interaction {
    Interaction::at_point(p, 0.25)
}

/// A grid of samples in [0, 1)^2.
fn grid(n: usize) -> impl Iterator<Item = Vec2> {
    (0..n * n).map(move |i| {
        Vec2::new(
            ((i % n) as f32 + 0.5) / n as f32,
            ((i / n) as f32 + 0.5) / n as f32,
        )
    })
}

#[test]
fn light_flags() {
    assert!(is_delta_light(LightFlags::DELTA_POSITION));
    assert!(is_delta_light(LightFlags::DELTA_DIRECTION));
    assert!(!is_delta_light(LightFlags::AREA));
    assert!(!is_delta_light(LightFlags::INFINITE));
}

#[test]
fn point_light_inverse_square() {
    let i = Vec3::new(10.0, 20.0, 30.0);
    let light = Light::Point(PointLight::new(
        &Transform::translate(Vec3::new(1.0, 2.0, 3.0)),
        i,
    ));
    let Light::Point(pl) = &light else { panic!() };
    assert_eq!(pl.p_light, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(light.flags(), LightFlags::DELTA_POSITION);
    assert!(light.is_delta());

    let reference = at(Vec3::new(1.0, 2.0, -1.0)); // distance 4
    let s = light.sample_li(&reference, Vec2::new(0.3, 0.9)).unwrap();
    assert_vec_close(s.li, i / 16.0, 1e-6);
    assert_vec_close(s.wi, Vec3::Z, 1e-6);
    assert_eq!(s.pdf, 1.0);
    assert!(std::ptr::eq(s.vis.p0, &reference));
    assert_eq!(s.vis.p1.p, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(s.vis.p1.n, Vec3::ZERO);
    assert_eq!(s.vis.p1.time, reference.time);
    assert_eq!(light.pdf_li(&reference, s.wi), 0.0);
    assert_vec_close(light.power(), 4.0 * PI * i, 1e-6);
    assert_eq!(light.le(&Ray::new(Vec3::ZERO, Vec3::Z)), Vec3::ZERO);
    // A reference point exactly on the light has no defined direction
    assert!(light.sample_li(&at(pl.p_light), Vec2::ZERO).is_none());
}

#[test]
fn point_light_sample_le() {
    let light = Light::Point(PointLight::new(
        &Transform::translate(Vec3::new(0.0, 1.0, 0.0)),
        Vec3::ONE,
    ));
    for u in grid(8) {
        let s = light.sample_le(u, Vec2::splat(0.5), 0.5).unwrap();
        assert_eq!(s.ray.o, Vec3::new(0.0, 1.0, 0.0));
        assert!((s.ray.d.length() - 1.0).abs() < 1e-5);
        assert_eq!(s.n_light, s.ray.d);
        assert_eq!(s.pdf_pos, 1.0);
        assert!(close(s.pdf_dir, 1.0 / (4.0 * PI), 1e-6));
        assert_eq!(s.le, Vec3::ONE);
        assert_eq!(s.ray.time, 0.5);
        let (pos, dir) = light.pdf_le(&s.ray, s.n_light);
        assert_eq!(pos, 0.0);
        assert!(close(dir, s.pdf_dir, 1e-6));
    }
}

fn spot() -> Light {
    // LightSource "spot" "point from" [0 5 0] "point to" [0 0 0] coneangle 30 conedelta 5
    Light::Spot(SpotLight::new(
        &Transform::IDENTITY,
        Vec3::splat(50.0),
        Vec3::new(0.0, 5.0, 0.0),
        Vec3::ZERO,
        30.0,
        5.0,
    ))
}

#[test]
fn spot_light_cone() {
    let light = spot();
    let Light::Spot(sl) = &light else { panic!() };
    assert_vec_close(sl.p_light, Vec3::new(0.0, 5.0, 0.0), 1e-6);
    assert!(close(sl.cos_total_width, 30f32.to_radians().cos(), 1e-6));
    assert!(close(sl.cos_falloff_start, 25f32.to_radians().cos(), 1e-6));
    assert_eq!(light.flags(), LightFlags::DELTA_POSITION);

    // Straight below: full intensity over distance squared
    let below = at(Vec3::ZERO);
    let s = light.sample_li(&below, Vec2::ZERO).unwrap();
    assert_vec_close(s.li, Vec3::splat(50.0 / 25.0), 1e-5);
    assert_vec_close(s.wi, Vec3::Y, 1e-6);
    assert_eq!(s.pdf, 1.0);
    // Inside the inner cone (20 degrees off axis): still full intensity
    let p = Vec3::new(5.0 * 20f32.to_radians().tan(), 0.0, 0.0);
    let inside = at(p);
    let s = light.sample_li(&inside, Vec2::ZERO).unwrap();
    assert_vec_close(
        s.li,
        Vec3::splat(50.0 / (p - sl.p_light).length_squared()),
        1e-5,
    );
    // Outside the cone (35 degrees) and behind the light: nothing
    let p = Vec3::new(0.0, 0.0, 5.0 * 35f32.to_radians().tan());
    assert_eq!(light.sample_li(&at(p), Vec2::ZERO).unwrap().li, Vec3::ZERO);
    assert_eq!(
        light
            .sample_li(&at(Vec3::new(0.0, 10.0, 0.0)), Vec2::ZERO)
            .unwrap()
            .li,
        Vec3::ZERO
    );
}

#[test]
fn spot_light_falloff_is_monotone_delta4() {
    let Light::Spot(sl) = spot() else { panic!() };
    let mut prev = f32::INFINITY;
    for i in 0..=400 {
        let angle = (i as f32 / 400.0 * 40.0).to_radians();
        let w = Vec3::new(angle.sin(), -angle.cos(), 0.0); // from the light, off the -y axis
        let f = sl.falloff(w);
        assert!((0.0..=1.0).contains(&f));
        assert!(f <= prev + 1e-6, "falloff increases at {angle}");
        prev = f;
        let deg = angle.to_degrees();
        if deg < 24.9 {
            assert_eq!(f, 1.0, "{deg}");
        }
        if deg > 30.1 {
            assert_eq!(f, 0.0, "{deg}");
        }
    }
    // Between the cones: pbrt-v3's delta^4 in cos(theta)
    let angle = 27.5f32.to_radians();
    let t = (angle.cos() - sl.cos_total_width) / (sl.cos_falloff_start - sl.cos_total_width);
    let f = sl.falloff(Vec3::new(angle.sin(), -angle.cos(), 0.0));
    assert!(close(f, t * t * t * t, 1e-4), "{f}");
    assert!(f > 0.0 && f < 1.0);
}

#[test]
fn spot_light_follows_the_current_transform() {
    // CTM moves everything by +10 in x; the light still points from `from` to `to`
    let light = Light::Spot(SpotLight::new(
        &Transform::translate(Vec3::new(10.0, 0.0, 0.0)),
        Vec3::ONE,
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(2.0, 1.0, 1.0),
        10.0,
        2.0,
    ));
    let Light::Spot(sl) = &light else { panic!() };
    assert_vec_close(sl.p_light, Vec3::new(11.0, 1.0, 1.0), 1e-6);
    assert_eq!(sl.falloff(Vec3::X), 1.0);
    assert_eq!(sl.falloff(Vec3::Y), 0.0);
    assert_vec_close(sl.light_to_world.vector(Vec3::Z), Vec3::X, 1e-6);
    let reference = at(Vec3::new(15.0, 1.0, 1.0));
    let s = light.sample_li(&reference, Vec2::ZERO).unwrap();
    assert_vec_close(s.li, Vec3::splat(1.0 / 16.0), 1e-5);
}

#[test]
fn spot_light_power_and_sample_le() {
    let light = spot();
    let Light::Spot(sl) = &light else { panic!() };
    let expected = 50.0 * 2.0 * PI * (1.0 - 0.5 * (sl.cos_falloff_start + sl.cos_total_width));
    assert_vec_close(light.power(), Vec3::splat(expected), 1e-5);
    // pbrt-v3's power formula counts the falloff band as half lit; the true integral of
    // I * falloff lies between the inner cone's and the outer cone's power
    let n = 20_000;
    let mut integral = 0.0f64;
    for k in 0..n {
        let cos = -1.0 + 2.0 * (k as f64 + 0.5) / n as f64;
        let sin = (1.0 - cos * cos).sqrt();
        let w = Vec3::new(sin as f32, -(cos as f32), 0.0);
        integral += sl.falloff(w) as f64 * 2.0 * std::f64::consts::PI * (2.0 / n as f64);
    }
    let inner = 50.0 * 2.0 * PI * (1.0 - sl.cos_falloff_start);
    let outer = 50.0 * 2.0 * PI * (1.0 - sl.cos_total_width);
    let exact = 50.0 * integral as f32;
    assert!(
        inner <= exact && exact <= outer && inner <= expected && expected <= outer,
        "{integral}"
    );
    for u in grid(8) {
        let s = light.sample_le(u, Vec2::ZERO, 0.0).unwrap();
        assert_vec_close(s.ray.o, sl.p_light, 1e-6);
        // Within the cone around -y
        let cos = s.ray.d.normalize().dot(-Vec3::Y);
        assert!(cos >= sl.cos_total_width - 1e-5);
        assert_eq!(s.pdf_pos, 1.0);
        assert!(close(
            s.pdf_dir,
            1.0 / (2.0 * PI * (1.0 - sl.cos_total_width)),
            1e-5
        ));
        let (pos, dir) = light.pdf_le(&s.ray, s.n_light);
        assert_eq!(pos, 0.0);
        assert!(close(dir, s.pdf_dir, 1e-5));
    }
    // Outside the cone the direction pdf is zero
    let (_, dir) = light.pdf_le(&Ray::new(sl.p_light, Vec3::Y), Vec3::Y);
    assert_eq!(dir, 0.0);
}

#[test]
fn distant_light_direction_and_power() {
    // LightSource "distant" "point from" [0 0 0] "point to" [0 -1 0]: light arrives from +y
    let mut light = Light::Distant(DistantLight::new(
        &Transform::IDENTITY,
        Vec3::splat(3.0),
        Vec3::new(0.0, 0.0, 0.0) - Vec3::new(0.0, -1.0, 0.0),
    ));
    assert_eq!(light.flags(), LightFlags::DELTA_DIRECTION);
    assert!(light.is_delta());
    let bounds = Bounds3::from_points(Vec3::splat(-1.0), Vec3::splat(1.0));
    light.preprocess(&bounds);
    let Light::Distant(dl) = &light else { panic!() };
    assert_vec_close(dl.w_light, Vec3::Y, 1e-6);
    assert_vec_close(dl.world_center, Vec3::ZERO, 1e-6);
    assert!(close(dl.world_radius, 3f32.sqrt(), 1e-6));
    assert_vec_close(light.power(), Vec3::splat(3.0 * PI * 3.0), 1e-5);

    let reference = at(Vec3::new(0.5, -0.5, 0.2));
    let s = light.sample_li(&reference, Vec2::ZERO).unwrap();
    assert_eq!(s.wi, Vec3::Y);
    assert_eq!(s.li, Vec3::splat(3.0));
    assert_eq!(s.pdf, 1.0);
    assert_vec_close(s.vis.p1.p, reference.p + Vec3::Y * 2.0 * 3f32.sqrt(), 1e-6);
    // The shadow-ray end is outside the world's bounding sphere
    assert!(s.vis.p1.p.length() > dl.world_radius);
    assert_eq!(light.pdf_li(&reference, s.wi), 0.0);

    // Rotated by the CTM
    let rotated = DistantLight::new(
        &Transform::rotate(90.0, Vec3::Z),
        Vec3::ONE,
        Vec3::new(2.0, 0.0, 0.0),
    );
    assert_vec_close(rotated.w_light, Vec3::Y, 1e-6);
}

#[test]
fn distant_light_sample_le() {
    let mut light = Light::Distant(DistantLight::new(
        &Transform::IDENTITY,
        Vec3::ONE,
        Vec3::new(1.0, 1.0, 0.0),
    ));
    light.preprocess(&Bounds3::from_points(Vec3::ZERO, Vec3::splat(2.0)));
    let Light::Distant(dl) = &light else { panic!() };
    let (c, r) = (dl.world_center, dl.world_radius);
    for u in grid(8) {
        let s = light.sample_le(u, Vec2::ZERO, 0.0).unwrap();
        assert_vec_close(s.ray.d, -dl.w_light, 1e-6);
        // The origin lies on the disk of radius r, distance r from the centre towards the light
        let off = s.ray.o - c;
        assert!(close(off.dot(dl.w_light), r, 1e-4));
        assert!((off - off.dot(dl.w_light) * dl.w_light).length() <= r * (1.0 + 1e-4));
        assert!(close(s.pdf_pos, 1.0 / (PI * r * r), 1e-5));
        assert_eq!(s.pdf_dir, 1.0);
        let (pos, dir) = light.pdf_le(&s.ray, s.n_light);
        assert!(close(pos, s.pdf_pos, 1e-6));
        assert_eq!(dir, 0.0);
    }
}

fn unit_sphere_shape() -> Shape {
    // Built field by field so no shape method runs (shapes are implemented elsewhere)
    Shape::Sphere(Arc::new(Sphere {
        object_to_world: Transform::IDENTITY,
        world_to_object: Transform::IDENTITY,
        reverse_orientation: false,
        transform_swaps_handedness: false,
        radius: 1.0,
        z_min: -1.0,
        z_max: 1.0,
        theta_min: PI,
        theta_max: 0.0,
        phi_max: 2.0 * PI,
    }))
}

fn area_light(two_sided: bool) -> Light {
    let light = DiffuseAreaLight::new(Vec3::new(1.0, 2.0, 3.0), unit_sphere_shape(), two_sided);
    assert!((light.area() - 4.0 * PI).abs() < 1e-5, "{}", light.area());
    Light::DiffuseArea(light)
}

#[test]
fn diffuse_area_light_emission_and_power() {
    for two_sided in [false, true] {
        let light = area_light(two_sided);
        assert_eq!(light.flags(), LightFlags::AREA);
        assert!(!light.is_delta());
        let Light::DiffuseArea(al) = &light else {
            panic!()
        };
        let mut it = Interaction::at_point(Vec3::Z, 0.0);
        it.n = Vec3::Z;
        assert_eq!(al.l(&it, Vec3::new(0.0, 0.6, 0.8)), al.l_emit);
        let back = al.l(&it, Vec3::new(0.0, 0.6, -0.8));
        if two_sided {
            assert_eq!(back, al.l_emit);
        } else {
            assert_eq!(back, Vec3::ZERO);
            // Exactly tangent directions do not see a one-sided emitter
            assert_eq!(al.l(&it, Vec3::X), Vec3::ZERO);
        }
        let sides = if two_sided { 2.0 } else { 1.0 };
        assert_vec_close(light.power(), sides * al.l_emit * 4.0 * PI * PI, 1e-6);
        assert_eq!(light.le(&Ray::new(Vec3::ZERO, Vec3::Z)), Vec3::ZERO);
        // pdf_le's position and direction parts without touching the shape
        let ray = Ray::new(Vec3::Z, Vec3::new(0.0, 0.6, 0.8));
        let (pos, dir) = light.pdf_le(&ray, Vec3::Z);
        assert!(close(pos, 1.0 / (4.0 * PI), 1e-6));
        let expected_dir = if two_sided { 0.5 * 0.8 / PI } else { 0.8 / PI };
        assert!(close(dir, expected_dir, 1e-6));
        let (_, dir_back) = light.pdf_le(&Ray::new(Vec3::Z, -ray.d), Vec3::Z);
        assert_eq!(dir_back > 0.0, two_sided);
    }
}

#[test]
fn diffuse_area_light_sample_li_and_pdf_li_agree() {
    let shape = Shape::Sphere(Arc::new(Sphere::new(
        &Transform::translate(Vec3::new(0.0, 0.0, 5.0)),
        false,
        1.0,
        -1.0,
        1.0,
        360.0,
    )));
    let light = Light::DiffuseArea(DiffuseAreaLight::new(Vec3::ONE, shape, false));
    let Light::DiffuseArea(al) = &light else {
        panic!()
    };
    assert!(close(al.area(), 4.0 * PI, 1e-4));
    let reference = at(Vec3::ZERO);
    let cos_max = (1.0f32 - 1.0 / 25.0).sqrt();
    for u in grid(8) {
        let s = light.sample_li(&reference, u).expect("visible sphere");
        assert!(s.pdf > 0.0);
        assert!(s.wi.z >= cos_max - 1e-4, "inside the subtended cone");
        assert_eq!(
            s.li,
            Vec3::ONE,
            "the outside of the sphere faces the reference"
        );
        assert!(close(light.pdf_li(&reference, s.wi), s.pdf, 1e-3));
        assert!(close(
            (s.vis.p1.p - Vec3::new(0.0, 0.0, 5.0)).length(),
            1.0,
            1e-4
        ));
    }
    // From outside, pbrt-v3's Sphere::Pdf is the cone pdf whatever the direction (even one that
    // misses the sphere)
    let cone_pdf = 1.0 / (2.0 * PI * (1.0 - cos_max));
    assert!(close(light.pdf_li(&reference, Vec3::X), cone_pdf, 1e-3));
    // Sample_Le: points on the sphere, directions on the emitting side
    for u in grid(4) {
        let s = light.sample_le(u, Vec2::new(0.3, 0.6), 0.0).unwrap();
        assert!(s.ray.d.dot(s.n_light) > 0.0);
        assert!(close(s.pdf_pos, 1.0 / (4.0 * PI), 1e-3));
        let (pos, dir) = light.pdf_le(&s.ray, s.n_light);
        assert!(close(pos, s.pdf_pos, 1e-3));
        assert!(close(dir, s.pdf_dir, 1e-3));
    }
}

#[test]
fn visibility_tester_sees_blockers() {
    use pbrt_rs::bvh::{Bvh, Primitive, NO_MATERIAL};
    use pbrt_rs::lights::VisibilityTester;
    let blocker = Shape::Sphere(Arc::new(Sphere::new(
        &Transform::translate(Vec3::new(0.0, 0.0, 2.0)),
        false,
        0.5,
        -0.5,
        0.5,
        360.0,
    )));
    let bvh = Bvh::build(
        vec![Primitive {
            shape: blocker,
            material: NO_MATERIAL,
            area_light: None,
        }],
        4,
    );
    let blocked = VisibilityTester {
        p0: &at(Vec3::ZERO),
        p1: at(Vec3::new(0.0, 0.0, 4.0)),
    };
    assert!(!blocked.unoccluded(&bvh));
    let clear = VisibilityTester {
        p0: &at(Vec3::ZERO),
        p1: at(Vec3::new(0.0, 4.0, 0.0)),
    };
    assert!(clear.unoccluded(&bvh));
    // The segment stops short of the blocker
    let short = VisibilityTester {
        p0: &at(Vec3::ZERO),
        p1: at(Vec3::new(0.0, 0.0, 1.0)),
    };
    assert!(short.unoccluded(&bvh));
}
