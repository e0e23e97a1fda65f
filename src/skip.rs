//! Skipping what a scene does not use: [`SceneNeeds`] looks at the scene once, when it is
//! built, and the Whitted integrator leaves out the work the scene cannot see. Each kind of
//! skipping is a switch in [`Skips`] (all on by default; `pbrt-rs --no-skip LIST` and
//! `pbrt-rs bench-switches` turn them off one by one), and every switch leaves the image bit
//! for bit what it is without it:
//!
//! - `surface`: triangle hits skip the `(u, v)` of the hit point, the normal derivatives
//!   `dndu`/`dndv` and the geometric normal that pbrt-v3's `SurfaceInteraction` constructor
//!   computes and the triangle then overrides, when no material reads `(u, v)` or `dndu`/`dndv`
//!   (none of pbrt-rs's materials does: their parameters are constants). `dpdu` is kept: it
//!   orients the BSDF's shading frame.
//! - `specular`: a hit whose BSDF has no specular lobe of a kind does not follow that kind
//!   (pbrt-v3's `SpecularReflect`/`SpecularTransmit` calls), and the 2D sample each of them
//!   draws is consumed without being computed.
//! - `lights`: a light that cannot light the hit point is not sampled and no BSDF is
//!   evaluated for it, again consuming its 2D sample: the BSDF has no non-specular lobe (a
//!   mirror, glass, a black matte), the point is behind a one-sided planar area light, or the
//!   whole light is below the point's tangent plane for a BSDF that only reflects. The
//!   geometric tests keep a margin 100 times the rounding error of the full computation, so
//!   a light is skipped only where the full computation is certain to give zero.
//! - `samples`: sample values that nothing reads are consumed without being computed: the
//!   camera's time (no pbrt-rs shape moves) and lens position (for a pinhole camera), the 2D
//!   sample of a point, spot or distant light, and the one of a specular bounce (a delta lobe
//!   ignores it).
//! - `tables`: the samplers that fill per-pixel tables of samples (stratified, 02sequence,
//!   maxmindist) leave out the dimensions the render never reads: every 1D dimension after
//!   the first (Whitted draws one 1D sample, the camera's time); with `samples` the time and
//!   lens dimensions too, and the 2D dimension of each point, spot or distant light; with
//!   `specular`, when no material is specular, every 2D dimension after the lights'. Their
//!   generator advances exactly as filling them would, jumping over the draws where no
//!   shuffle's draw can be rejected.
//! - `occluders`: shadow rays are traced against [`crate::occluders`]'s BVH, which leaves
//!   out the triangles no shadow ray can cross: those whose plane has the whole scene and
//!   every light on one side.
//!
//! "Consumed" means the sampler's state advances exactly as if the value had been computed
//! ([`crate::samplers::Sampling::skip_2d`]), so every later sample of the pixel is unchanged.

use glam::{Vec3, Vec4};

use crate::camera::Camera;
use crate::lights::{DiffuseAreaLight, Light};
use crate::materials::Material;
use crate::scene::Scene;
use crate::shapes::Shape;

/// Which kinds of skipping are switched on (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Skips {
    pub surface: bool,
    pub specular: bool,
    pub lights: bool,
    pub samples: bool,
    pub tables: bool,
    pub occluders: bool,
}

impl Default for Skips {
    fn default() -> Self {
        Skips::ALL
    }
}

impl Skips {
    /// Every switch on (the default).
    pub const ALL: Skips = Skips {
        surface: true,
        specular: true,
        lights: true,
        samples: true,
        tables: true,
        occluders: true,
    };
    /// Every switch off: pbrt-v3's computation step by step.
    pub const NONE: Skips = Skips {
        surface: false,
        specular: false,
        lights: false,
        samples: false,
        tables: false,
        occluders: false,
    };
    /// The switches' names, as `--no-skip` takes them.
    pub const NAMES: [&'static str; 6] = [
        "surface",
        "specular",
        "lights",
        "samples",
        "tables",
        "occluders",
    ];

    fn flag(&mut self, name: &str) -> Option<&mut bool> {
        match name {
            "surface" => Some(&mut self.surface),
            "specular" => Some(&mut self.specular),
            "lights" => Some(&mut self.lights),
            "samples" => Some(&mut self.samples),
            "tables" => Some(&mut self.tables),
            "occluders" => Some(&mut self.occluders),
            _ => None,
        }
    }

    /// These switches with `name` set to `on`; `None` for an unknown name.
    #[must_use]
    pub fn with(mut self, name: &str, on: bool) -> Option<Skips> {
        *self.flag(name)? = on;
        Some(self)
    }

    /// All switches except those in the comma-separated `list` (`all` turns every one off).
    ///
    /// # Errors
    /// A message naming an unknown switch.
    pub fn all_except(list: &str) -> Result<Skips, String> {
        let mut s = Skips::ALL;
        for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            if name == "all" {
                s = Skips::NONE;
                continue;
            }
            s = s.with(name, false).ok_or_else(|| {
                format!(
                    "unknown switch \"{name}\" (known: {}, all)",
                    Skips::NAMES.join(", ")
                )
            })?;
        }
        Ok(s)
    }
}

/// What a scene uses, found once when it is built.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneNeeds {
    /// Some material reads the hit's `(u, v)` or the normal derivatives `dndu`/`dndv`
    /// (textures, bump maps). No pbrt-rs material does yet: non-constant textures are
    /// replaced by their default values when the scene is read.
    pub surface_uv: bool,
    /// Some material has a specular lobe (mirror, glass): Whitted recurses.
    pub specular: bool,
    /// Something reads a ray's time (moving shapes or transforms; none in pbrt-rs, which
    /// uses the start transform of animated ones).
    pub camera_time: bool,
    /// The camera has a lens (`"float lensradius"` above 0).
    pub camera_lens: bool,
    /// Meshes with per-vertex `uv`, `N`, `S` (the triangle interaction reads them).
    pub meshes_with_uv: usize,
    pub meshes_with_normals: usize,
    pub meshes_with_tangents: usize,
    /// Per light (same order as the scene's), where it can send light from.
    pub light_reach: Vec<LightReach>,
}

impl SceneNeeds {
    /// Looks at the scene's materials, meshes, lights and camera.
    #[must_use]
    pub fn analyze(scene: &Scene, camera: &Camera) -> SceneNeeds {
        let mut needs = SceneNeeds {
            surface_uv: scene.materials.iter().any(Material::reads_uv),
            specular: scene.materials.iter().any(Material::has_specular),
            camera_time: false,
            camera_lens: camera.lens_radius > 0.0,
            light_reach: scene.lights.iter().map(LightReach::of).collect(),
            ..Default::default()
        };
        let mut seen = std::collections::HashSet::new();
        let one_by_one = scene
            .bvh
            .primitives
            .iter()
            .filter_map(|prim| match &prim.shape {
                Shape::Triangle(t) => Some(&t.mesh),
                _ => None,
            });
        let whole = scene.bvh.meshes.iter().map(|m| &m.mesh);
        for mesh in one_by_one.chain(whole) {
            if seen.insert(std::sync::Arc::as_ptr(mesh)) {
                needs.meshes_with_uv += usize::from(mesh.uv.is_some());
                needs.meshes_with_normals += usize::from(mesh.n.is_some());
                needs.meshes_with_tangents += usize::from(mesh.s.is_some());
            }
        }
        needs
    }
}

/// Where a light's light can come from, for deciding cheaply that it cannot reach a point.
#[derive(Clone, Debug, PartialEq)]
pub enum LightReach {
    /// A point (point and spot lights).
    Point(Vec3),
    /// A direction towards the light (distant lights).
    Direction(Vec3),
    /// An area light: `count` points whose convex hull holds the whole light (a triangle's
    /// vertices or the corners of a bounding box), and for a one-sided triangle the normal of
    /// the side it emits on. The points are kept as lanes (see [`LightReach::area`]).
    Area {
        /// x, y and z of points 0-3 and 4-7, lanes past `count` repeating point 0.
        lanes: [[Vec4; 3]; 2],
        count: u8,
        front: Option<Vec3>,
        /// The largest coordinate magnitude of the points.
        magnitude: f32,
    },
}

/// Relative margin of the geometric tests: 1e-4 of the coordinates' magnitude, 100 times more
/// than the rounding error of the full computation (about `gamma(6)` of the magnitude for a
/// sampled point, a few ulps for the dot products).
const MARGIN: f32 = 1e-4;

impl LightReach {
    /// The reach of an area light within the convex hull of `points` (one to eight), emitting
    /// only on the side `front` points to, if given.
    ///
    /// # Panics
    /// If `points` is empty or holds more than eight.
    #[must_use]
    pub fn area(points: &[Vec3], front: Option<Vec3>) -> LightReach {
        assert!((1..=8).contains(&points.len()), "1 to 8 hull points");
        let point = |i: usize| points.get(i).copied().unwrap_or(points[0]);
        let lanes = [0, 4].map(|first| {
            let axis = |a: usize| Vec4::from_array(std::array::from_fn(|k| point(first + k)[a]));
            [axis(0), axis(1), axis(2)]
        });
        LightReach::Area {
            lanes,
            count: points.len() as u8,
            front,
            magnitude: points
                .iter()
                .fold(0.0f32, |m, v| m.max(v.abs().max_element())),
        }
    }

    /// An area light's hull points (none for other lights).
    #[must_use]
    pub fn hull_points(&self) -> Vec<Vec3> {
        let LightReach::Area { lanes, count, .. } = self else {
            return Vec::new();
        };
        (0..usize::from(*count))
            .map(|i| {
                let [x, y, z] = &lanes[i / 4];
                let k = i % 4;
                Vec3::new(x[k], y[k], z[k])
            })
            .collect()
    }

    pub(crate) fn of(light: &Light) -> LightReach {
        match light {
            Light::Point(l) => LightReach::Point(l.p_light),
            Light::Spot(l) => LightReach::Point(l.p_light),
            Light::Distant(l) => LightReach::Direction(l.w_light),
            Light::DiffuseArea(al) => area_reach(al),
        }
    }

    /// Whether the light surely adds nothing at `p`, where the BSDF only reflects (it has no
    /// non-specular transmission lobe) with geometric normal `ng` (the BSDF's) and outgoing
    /// direction `wo`: the light is entirely on the other side of the tangent plane from
    /// `wo`, or `p` is behind a one-sided light.
    ///
    /// With `reflect_only` false only the one-sided test is made.
    #[must_use]
    #[inline]
    pub fn unreachable(&self, p: Vec3, ng: Vec3, wo: Vec3, reflect_only: bool) -> bool {
        // pbrt-v3's BSDF::f reflects when wi.ng * wo.ng > 0; with wo.ng == 0 it never does.
        let side = wo.dot(ng);
        match self {
            LightReach::Point(q) => {
                reflect_only && {
                    let scale = MARGIN * p.abs().max(q.abs()).max_element();
                    side == 0.0 || below(*q - p, ng, side, scale)
                }
            }
            // The same expression as BSDF::f's, so no margin is needed
            LightReach::Direction(w) => reflect_only && !reflects(w.dot(ng) * side),
            LightReach::Area {
                lanes,
                count,
                front,
                magnitude,
            } => {
                // Each point's test in a lane, with the scalar dot product's operations
                let sets = &lanes[..usize::from(*count > 4) + 1];
                let scale = MARGIN * p.abs().max_element().max(*magnitude);
                let dot = |[x, y, z]: &[Vec4; 3], n: Vec3, sign: f32| {
                    let (dx, dy, dz) = ((*x - p.x) * sign, (*y - p.y) * sign, (*z - p.z) * sign);
                    dx * n.x + dy * n.y + dz * n.z
                };
                // Behind a one-sided light: it emits towards -wi only when n . (p - q) > 0
                if let Some(n) = front {
                    let limit = Vec4::splat(-scale);
                    if sets.iter().all(|set| dot(set, *n, -1.0).cmplt(limit).all()) {
                        return true;
                    }
                }
                // The light entirely below the tangent plane, on the other side from wo
                reflect_only
                    && (side == 0.0
                        || sets.iter().all(|set| {
                            let h = dot(set, ng, 1.0);
                            if side > 0.0 {
                                h.cmplt(Vec4::splat(-scale)).all()
                            } else {
                                h.cmpgt(Vec4::splat(scale)).all()
                            }
                        }))
            }
        }
    }
}

/// BSDF::f's test for reflection from `wi.ng * wo.ng` (false for NaN too).
#[inline]
fn reflects(cos_product: f32) -> bool {
    cos_product > 0.0
}

/// Whether `d` (from the point to the light) is surely on the other side of the tangent plane
/// with normal `ng` from a direction whose dot product with `ng` is `side` (non-zero).
#[inline]
fn below(d: Vec3, ng: Vec3, side: f32, scale: f32) -> bool {
    let h = d.dot(ng);
    if side > 0.0 {
        h < -scale
    } else {
        h > scale
    }
}

fn area_reach(al: &DiffuseAreaLight) -> LightReach {
    if let Shape::Triangle(t) = &al.shape {
        let front = if al.two_sided {
            None
        } else {
            t.sample_frame().front
        };
        return LightReach::area(&t.mesh.vertices(t.index), front);
    }
    LightReach::area(&al.shape.world_bound().corners(), None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switch_lists_parse() {
        assert_eq!(Skips::all_except("").unwrap(), Skips::ALL);
        assert_eq!(Skips::all_except("all").unwrap(), Skips::NONE);
        let s = Skips::all_except("lights, samples").unwrap();
        assert!(s.surface && s.specular && !s.lights && !s.samples);
        assert!(Skips::all_except("uv").is_err());
        for name in Skips::NAMES {
            assert_eq!(
                Skips::NONE.with(name, true).unwrap().with(name, false),
                Some(Skips::NONE)
            );
        }
    }

    #[test]
    fn reach_tests_are_conservative() {
        // A downward-facing light square above the origin
        let light = [
            Vec3::new(-1.0, 2.0, -1.0),
            Vec3::new(1.0, 2.0, -1.0),
            Vec3::new(0.0, 2.0, 1.0),
        ];
        let down = LightReach::area(&light, Some(-Vec3::Y));
        let up = Vec3::Y;
        // A floor point facing up sees it; one facing down (seen from below) does not
        assert!(!down.unreachable(Vec3::ZERO, up, up, true));
        assert!(down.unreachable(Vec3::ZERO, -up, -up, true));
        // A transmitting BSDF is not culled by its tangent plane
        assert!(!down.unreachable(Vec3::ZERO, -up, -up, false));
        // Above the light: behind its emitting side, whatever the BSDF
        assert!(down.unreachable(Vec3::new(0.0, 3.0, 0.0), up, up, false));
        // In the light's plane (within the margin): not culled
        assert!(!down.unreachable(Vec3::new(5.0, 2.0, 0.0), up, up, false));
        // A wall whose plane cuts the light is not culled
        assert!(!down.unreachable(Vec3::new(0.0, 1.0, 0.0), Vec3::X, Vec3::X, true));
        // Point and directional lights
        let p = LightReach::Point(Vec3::new(0.0, 1.0, 0.0));
        assert!(!p.unreachable(Vec3::ZERO, up, up, true));
        assert!(p.unreachable(Vec3::ZERO, -up, -up, true));
        assert!(p.unreachable(Vec3::ZERO, up, Vec3::X, true)); // wo in the tangent plane
        assert!(!p.unreachable(Vec3::ZERO, -up, -up, false));
        let d = LightReach::Direction(up);
        assert!(!d.unreachable(Vec3::ZERO, up, up, true));
        assert!(d.unreachable(Vec3::ZERO, up, -up, true));
    }

    /// The area test point by point, as it was written before the points went into lanes.
    fn area_reference(
        hull: &[Vec3],
        front: Option<Vec3>,
        p: Vec3,
        ng: Vec3,
        wo: Vec3,
        reflect_only: bool,
    ) -> bool {
        let side = wo.dot(ng);
        let scale = MARGIN
            * hull
                .iter()
                .fold(p.abs(), |m, v| m.max(v.abs()))
                .max_element();
        if let Some(n) = front {
            if hull.iter().all(|&v| n.dot(p - v) < -scale) {
                return true;
            }
        }
        reflect_only && (side == 0.0 || hull.iter().all(|&v| below(v - p, ng, side, scale)))
    }

    /// The lanes decide as the point-by-point test does, for triangles and boxes, one- and
    /// two-sided, with points near the light's plane and normals in every direction.
    #[test]
    fn area_lanes_decide_as_points_do() {
        let mut rng = crate::rng::Rng::new();
        let mut u = || 4.0 * rng.uniform_f32() - 2.0;
        let (mut culled, mut kept) = (0, 0);
        for case in 0..20_000 {
            let count = if case % 3 == 0 { 8 } else { 3 };
            let lift = Vec3::new(u(), u(), u());
            let hull: Vec<Vec3> = (0..count)
                .map(|_| Vec3::new(u(), 0.2 * u(), u()) + lift)
                .collect();
            let plane = (hull[1] - hull[0]).cross(hull[2] - hull[0]).normalize();
            let mut front = (case % 2 == 0).then(|| Vec3::new(u(), u(), u()).normalize());
            // Some points in the light's plane, within rounding of its vertices,
            // and some far out near its plane, where their own size sets the margin
            let p = if case % 5 == 0 {
                hull[0] + 1e-6 * Vec3::new(u(), u(), u())
            } else if case % 5 == 1 {
                front = Some(plane);
                hull[0] + 100.0 * (hull[1] - hull[0]) - 0.005 * plane
            } else {
                Vec3::new(u(), u(), u())
            };
            let ng = Vec3::new(u(), u(), u()).normalize();
            let wo = if case % 7 == 0 {
                ng.cross(Vec3::X)
            } else {
                Vec3::new(u(), u(), u())
            };
            let reach = LightReach::area(&hull, front);
            for reflect_only in [true, false] {
                let got = reach.unreachable(p, ng, wo, reflect_only);
                assert_eq!(
                    got,
                    area_reference(&hull, front, p, ng, wo, reflect_only),
                    "{case}"
                );
                if got {
                    culled += 1
                } else {
                    kept += 1
                }
            }
        }
        assert!(culled > 5000 && kept > 5000, "{culled} {kept}");
    }
}
