//! Cameras: `Camera "perspective" "float fov" [45]` and `Camera "orthographic"`, pbrt-v3's
//! projective cameras with a thin lens (`lensradius`, `focaldistance`) and a screen window
//! (`screenwindow`, `frameaspectratio`).

use glam::{Vec2, Vec3};
use pbrt_parser::{Diagnostic, Loc, ParamSet};

use crate::geometry::{Ray, Transform};
use crate::samplers::CameraSample;
use crate::sampling::concentric_sample_disk;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    Perspective,
    Orthographic,
}

/// A pbrt-v3 `ProjectiveCamera` (perspective or orthographic).
#[derive(Clone, Debug)]
pub struct Camera {
    pub projection: Projection,
    pub camera_to_world: Transform,
    pub raster_to_camera: Transform,
    pub lens_radius: f32,
    pub focal_distance: f32,
    pub shutter_open: f32,
    pub shutter_close: f32,
    /// `1 / w` when `raster_to_camera` gives every point of the film plane (z = 0) the same
    /// `w`: the division [`Transform::point`] makes for each ray, made once.
    raster_w_recip: Option<f32>,
}

/// The settings a `Camera` directive gives, before the film resolution is known.
#[derive(Clone, Debug)]
pub struct CameraParams {
    pub projection: Projection,
    pub fov: f32,
    pub lens_radius: f32,
    pub focal_distance: f32,
    pub frame_aspect_ratio: Option<f32>,
    pub screen_window: Option<[f32; 4]>,
    pub shutter_open: f32,
    pub shutter_close: f32,
}

impl CameraParams {
    /// Reads the parameters of `Camera "name"`; unknown names are an error the caller reports.
    pub fn from_params(
        name: &str,
        params: &ParamSet,
        loc: &Loc,
        warn: &mut dyn FnMut(Diagnostic),
    ) -> Option<CameraParams> {
        let projection = match name {
            "perspective" => Projection::Perspective,
            "orthographic" => Projection::Orthographic,
            _ => return None,
        };
        let shutter_open = params.find_one_float("shutteropen", 0.0);
        let shutter_close = params.find_one_float("shutterclose", 1.0);
        let (shutter_open, shutter_close) = if shutter_close < shutter_open {
            warn(Diagnostic::warning(
                loc,
                "shutter close time is before shutter open; swapping them",
            ));
            (shutter_close, shutter_open)
        } else {
            (shutter_open, shutter_close)
        };
        let mut screen_window = None;
        if let Some(sw) = params.find_floats("screenwindow") {
            if sw.len() == 4 {
                screen_window = Some([sw[0], sw[1], sw[2], sw[3]]);
            } else {
                warn(Diagnostic::warning(
                    loc,
                    "\"screenwindow\" should have four values",
                ));
            }
        }
        let frame = params.find_one_float("frameaspectratio", -1.0);
        let mut fov = params.find_one_float("fov", 90.0);
        let half_fov = params.find_one_float("halffov", -1.0);
        if half_fov > 0.0 {
            fov = 2.0 * half_fov;
        }
        if projection == Projection::Perspective && !(fov > 0.0 && fov < 180.0) {
            warn(Diagnostic::warning(
                loc,
                format!("fov {fov} is outside (0, 180); using 90"),
            ));
            fov = 90.0;
        }
        Some(CameraParams {
            projection,
            fov,
            lens_radius: params.find_one_float("lensradius", 0.0),
            focal_distance: params.find_one_float("focaldistance", 1e6),
            frame_aspect_ratio: (frame > 0.0).then_some(frame),
            screen_window,
            shutter_open,
            shutter_close,
        })
    }
}

impl Camera {
    /// Builds the camera for a film of `full_resolution` pixels.
    #[must_use]
    pub fn new(params: &CameraParams, camera_to_world: Transform, full_resolution: Vec2) -> Camera {
        let frame = params
            .frame_aspect_ratio
            .unwrap_or(full_resolution.x / full_resolution.y);
        // The screen window spans [-1, 1] along the shorter image axis.
        let [x0, x1, y0, y1] = params.screen_window.unwrap_or(if frame > 1.0 {
            [-frame, frame, -1.0, 1.0]
        } else {
            [-1.0, 1.0, -1.0 / frame, 1.0 / frame]
        });
        let camera_to_screen = match params.projection {
            Projection::Perspective => Transform::perspective(params.fov, 1e-2, 1000.0),
            Projection::Orthographic => Transform::orthographic(0.0, 1.0),
        };
        let screen_to_raster =
            Transform::scale(Vec3::new(full_resolution.x, full_resolution.y, 1.0))
                * Transform::scale(Vec3::new(1.0 / (x1 - x0), 1.0 / (y0 - y1), 1.0))
                * Transform::translate(Vec3::new(-x0, -y1, 0.0));
        let raster_to_screen = screen_to_raster.inverse();
        let raster_to_camera = camera_to_screen.inverse() * raster_to_screen;
        // A film point's w is ((0 x + 0 y) + c 0) + d = d exactly (the zero terms are signed
        // zeros), when the w row has zeros for x and y, a finite c and a nonzero finite d
        let m = &raster_to_camera.m;
        let constant_w = m.x_axis.w == 0.0
            && m.y_axis.w == 0.0
            && m.z_axis.w.is_finite()
            && m.w_axis.w != 0.0
            && m.w_axis.w.is_finite();
        Camera {
            projection: params.projection,
            camera_to_world,
            raster_w_recip: constant_w.then(|| m.w_axis.w.recip()),
            raster_to_camera,
            lens_radius: params.lens_radius,
            focal_distance: params.focal_distance,
            shutter_open: params.shutter_open,
            shutter_close: params.shutter_close,
        }
    }

    /// The world-space ray for a camera sample and its weight (always 1 for these cameras).
    #[must_use]
    pub fn generate_ray(&self, sample: &CameraSample) -> (Ray, f32) {
        let p_camera = self.raster_to_camera_point(sample.p_film);
        let (mut o, mut d) = match self.projection {
            Projection::Perspective => (Vec3::ZERO, p_camera.normalize()),
            Projection::Orthographic => (p_camera, Vec3::Z),
        };
        // Modify the ray for depth of field
        if self.lens_radius > 0.0 {
            let p_lens = self.lens_radius * concentric_sample_disk(sample.p_lens);
            let ft = self.focal_distance / d.z;
            let p_focus = o + d * ft;
            o = match self.projection {
                Projection::Perspective => Vec3::new(p_lens.x, p_lens.y, 0.0),
                Projection::Orthographic => {
                    Vec3::new(p_camera.x + p_lens.x, p_camera.y + p_lens.y, 0.0)
                }
            };
            d = (p_focus - o).normalize();
        }
        let time = self.shutter_open + sample.time * (self.shutter_close - self.shutter_open);
        // The camera-space ray's parts are passed as values: a `Ray` built on the stack and
        // read back by the transform took wider loads than its stores, which wait for them
        let ray = self.camera_to_world.ray_parts(o, d, f32::INFINITY, time);
        (ray, 1.0)
    }

    /// `raster_to_camera.point` of the film point `p` (at z = 0), bit for bit.
    #[inline(always)]
    fn raster_to_camera_point(&self, p: Vec2) -> Vec3 {
        let p = Vec3::new(p.x, p.y, 0.0);
        match self.raster_w_recip {
            Some(inv) => (self.raster_to_camera.m * p.extend(1.0)).truncate() * inv,
            None => self.raster_to_camera.point(p),
        }
    }

    /// [`Camera::generate_ray`]'s rays for `N` camera samples (their weights are all 1).
    /// A perspective camera without a lens makes them in SIMD lanes, each lane the scalar
    /// code's `f32` operations in its order, so the rays are the same bit for bit.
    #[must_use]
    pub fn generate_rays<const N: usize>(&self, samples: &[CameraSample; N]) -> [Ray; N] {
        if self.projection != Projection::Perspective || self.lens_radius > 0.0 {
            return samples.map(|s| self.generate_ray(&s).0);
        }
        // Raster to camera space: the matrix times (x, y, 0, 1), summed as glam sums it
        let m = &self.raster_to_camera.m;
        let (px, py) = (samples.map(|s| s.p_film.x), samples.map(|s| s.p_film.y));
        let mut c = [[0.0f32; N]; 4];
        for (i, c) in c.iter_mut().enumerate() {
            for k in 0..N {
                c[k] = m.x_axis[i] * px[k]
                    + m.y_axis[i] * py[k]
                    + m.z_axis[i] * 0.0
                    + m.w_axis[i] * 1.0;
            }
        }
        let [mut x, mut y, mut z, w] = c;
        for k in 0..N {
            // (Times 1 where w is 1: the same bits as leaving them)
            let inv = match self.raster_w_recip {
                Some(inv) => inv,
                None if w[k] != 1.0 => 1.0 / w[k],
                None => continue,
            };
            (x[k], y[k], z[k]) = (x[k] * inv, y[k] * inv, z[k] * inv);
        }
        // The direction, normalized as `Vec3::normalize` does (times the reciprocal length)
        for k in 0..N {
            let inv = 1.0 / (x[k] * x[k] + y[k] * y[k] + z[k] * z[k]).sqrt();
            (x[k], y[k], z[k]) = (x[k] * inv, y[k] * inv, z[k] * inv);
        }
        // Camera to world (`Transform::ray`): every ray starts at the camera's origin, whose
        // world position and error bound are the same for all
        let (o, o_error) = self.camera_to_world.point_with_error(Vec3::ZERO);
        let m = &self.camera_to_world.m;
        let mut d = [[0.0f32; N]; 3];
        for (i, d) in d.iter_mut().enumerate() {
            for k in 0..N {
                d[k] = m.x_axis[i] * x[k] + m.y_axis[i] * y[k] + m.z_axis[i] * z[k];
            }
        }
        let [dx, dy, dz] = d;
        // The origin moves forward along the direction by its error bound
        let (mut ox, mut oy, mut oz) = ([o.x; N], [o.y; N], [o.z; N]);
        let mut t_max = [f32::INFINITY; N];
        for k in 0..N {
            let length_squared = dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k];
            if length_squared > 0.0 {
                let dt =
                    (dx[k].abs() * o_error.x + dy[k].abs() * o_error.y + dz[k].abs() * o_error.z)
                        / length_squared;
                (ox[k], oy[k], oz[k]) =
                    (ox[k] + dx[k] * dt, oy[k] + dy[k] * dt, oz[k] + dz[k] * dt);
                t_max[k] -= dt;
            }
        }
        let time_span = self.shutter_close - self.shutter_open;
        std::array::from_fn(|k| Ray {
            o: Vec3::new(ox[k], oy[k], oz[k]),
            d: Vec3::new(dx[k], dy[k], dz[k]),
            t_max: t_max[k],
            time: self.shutter_open + samples[k].time * time_span,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(projection: Projection, fov: f32) -> CameraParams {
        CameraParams {
            projection,
            fov,
            lens_radius: 0.0,
            focal_distance: 1e6,
            frame_aspect_ratio: None,
            screen_window: None,
            shutter_open: 0.0,
            shutter_close: 1.0,
        }
    }

    fn sample(x: f32, y: f32) -> CameraSample {
        CameraSample {
            p_film: Vec2::new(x, y),
            p_lens: Vec2::splat(0.5),
            time: 0.0,
        }
    }

    #[test]
    fn perspective_center_and_fov_on_shorter_side() {
        // 200x100 image, fov 90 applies to the vertical (shorter) side.
        let cam = Camera::new(
            &params(Projection::Perspective, 90.0),
            Transform::IDENTITY,
            Vec2::new(200.0, 100.0),
        );
        let (r, w) = cam.generate_ray(&sample(100.0, 50.0));
        assert_eq!(w, 1.0);
        assert!((r.d - Vec3::Z).length() < 1e-5);
        // Top edge centre: 45 degrees up (raster y grows downwards).
        let (r, _) = cam.generate_ray(&sample(100.0, 0.0));
        assert!((r.d.y - r.d.z).abs() < 1e-4 && r.d.y > 0.0, "{}", r.d);
        // Right edge: tan = 2 (aspect 2).
        let (r, _) = cam.generate_ray(&sample(200.0, 50.0));
        assert!((r.d.x / r.d.z - 2.0).abs() < 1e-3, "{}", r.d);
    }

    /// The rays made in lanes are the scalar rays bit for bit, for cameras placed, turned and
    /// scaled in the world, with a shutter interval and a screen window; cameras the lanes do
    /// not handle (orthographic, thin lens) go through the scalar code.
    #[test]
    fn rays_made_together_are_the_rays_made_one_by_one() {
        let mut rng = crate::rng::Rng::new();
        let placements = [
            Transform::IDENTITY,
            Transform::look_at(Vec3::new(0.3, 1.0, -3.6), Vec3::new(0.0, 1.0, 0.0), Vec3::Y)
                .unwrap(),
            Transform::translate(Vec3::new(1e3, -2e4, 7.5))
                * Transform::rotate(33.0, Vec3::new(1.0, 2.0, 3.0))
                * Transform::scale(Vec3::new(1.0, 1.0, -1.0)),
        ];
        let mut cameras = 0;
        for projection in [Projection::Perspective, Projection::Orthographic] {
            for lens_radius in [0.0, 0.1] {
                for (i, placement) in placements.iter().enumerate() {
                    let mut p = params(projection, 19.5 + 20.0 * i as f32);
                    p.lens_radius = lens_radius;
                    p.focal_distance = 4.0;
                    p.shutter_open = 0.25;
                    p.shutter_close = 0.75;
                    if i == 2 {
                        p.screen_window = Some([-0.5, 1.5, -1.0, 0.25]);
                    }
                    let cam = Camera::new(&p, *placement, Vec2::new(640.0, 480.0));
                    for _ in 0..64 {
                        let samples: [CameraSample; 8] = std::array::from_fn(|_| CameraSample {
                            p_film: Vec2::new(640.0 * rng.uniform_f32(), 480.0 * rng.uniform_f32()),
                            p_lens: Vec2::new(rng.uniform_f32(), rng.uniform_f32()),
                            time: rng.uniform_f32(),
                        });
                        let together = cam.generate_rays(&samples);
                        for (s, r) in samples.iter().zip(together) {
                            let one = cam.generate_ray(s).0;
                            let bits = |r: Ray| {
                                [r.o.to_array(), r.d.to_array(), [r.t_max, r.time, 0.0]]
                                    .map(|v| v.map(f32::to_bits))
                            };
                            assert_eq!(bits(r), bits(one), "{projection:?} {lens_radius} {i}");
                        }
                    }
                    cameras += 1;
                }
            }
        }
        assert_eq!(cameras, 12);
    }

    /// The film points' camera-space positions with `w` divided out once are
    /// `Transform::point`'s, for perspective cameras of several fields of view and screen
    /// windows (which all have a constant `w`) and orthographic ones.
    #[test]
    fn film_points_with_constant_w_are_transform_points() {
        let mut rng = crate::rng::Rng::new();
        let mut constant = 0;
        for projection in [Projection::Perspective, Projection::Orthographic] {
            for (i, fov) in [1.0f32, 19.5, 45.0, 90.0, 170.0].into_iter().enumerate() {
                let mut p = params(projection, fov);
                if i % 2 == 1 {
                    p.screen_window = Some([-0.5, 1.5, -1.0, 0.25]);
                }
                let cam = Camera::new(&p, Transform::IDENTITY, Vec2::new(640.0, 480.0));
                constant += usize::from(cam.raster_w_recip.is_some());
                for _ in 0..256 {
                    let film = Vec2::new(
                        2000.0 * rng.uniform_f32() - 700.0,
                        480.0 * rng.uniform_f32(),
                    );
                    let expected = cam.raster_to_camera.point(film.extend(0.0));
                    assert_eq!(
                        cam.raster_to_camera_point(film)
                            .to_array()
                            .map(f32::to_bits),
                        expected.to_array().map(f32::to_bits),
                        "{projection:?} fov {fov} at {film}"
                    );
                }
            }
        }
        assert_eq!(constant, 10);
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let cam = Camera::new(
            &params(Projection::Orthographic, 90.0),
            Transform::IDENTITY,
            Vec2::new(100.0, 100.0),
        );
        let (a, _) = cam.generate_ray(&sample(0.0, 0.0));
        let (b, _) = cam.generate_ray(&sample(100.0, 100.0));
        assert_eq!(a.d, Vec3::Z);
        assert_eq!(b.d, Vec3::Z);
        assert!((a.o - Vec3::new(-1.0, 1.0, 0.0)).length() < 1e-5, "{}", a.o);
        assert!((b.o - Vec3::new(1.0, -1.0, 0.0)).length() < 1e-5, "{}", b.o);
    }
}
