//! The primitives a shadow ray can be blocked by (the `occluders` switch of [`crate::skip`]).
//!
//! A shadow ray runs from a point of the scene towards a light and stops short of it. A
//! planar triangle can only block it if the segment crosses the triangle's plane, which needs
//! the ray's two ends on opposite sides. So a triangle whose plane has the whole scene on one
//! side (every vertex of every shape, or on the plane) and every light on that same side
//! never blocks a shadow ray: the walls, floor and ceiling of a room, a ground plane under a
//! light. [`occluders`] finds such triangles and builds a second BVH of everything else, for
//! shadow rays only; camera and reflection rays still see the whole scene.
//!
//! The sides are decided in `f64` on the `f32` vertices, with a tolerance that counts a
//! point within 1e-7 of its distance to the triangle as on the plane (about one `f32` ulp):
//! walls given in decimal text are planar only up to the rounding of their coordinates. A shadow
//! ray from a point on a culled triangle's plane (a point of that wall) is offset off it
//! towards the light, so that the triangle's test would find `t <= 0` and reject it; one
//! that ends on it stops `SHADOW_EPSILON` short. What is not covered is a point within that
//! tolerance past the plane, where another surface meets the wall: the whole scene's test
//! might find the wall there at a `t` within rounding of 0. The renders of the test scenes
//! are bit for bit the same either way (`tests/skip.rs`).

use std::sync::Arc;

use glam::{DVec3, Vec3};

use crate::bvh::{Bvh, MeshPrimitive, Primitive, NO_MATERIAL};
use crate::geometry::Bounds3;
use crate::shapes::{Shape, TriangleMesh};
use crate::skip::LightReach;

/// Relative tolerance of the side tests: a point whose distance to the plane is below this
/// fraction of its distance to the triangle's first vertex counts as on the plane. `f64`
/// rounds the test about a billion times finer; rounding a coordinate to `f32` moves it by
/// up to 6e-8 of its magnitude. With 1e-6 a pixel of the original Cornell box changes
/// (`tests/skip.rs`).
const ON_PLANE: f64 = 1e-7;

/// At most this many point-against-plane tests (a few million instructions) for the
/// triangles whose plane cuts the scene's bounding box, which are tested against the
/// scene's vertices.
const VERTEX_TEST_BUDGET: usize = 1 << 18;

/// Scenes with more primitives than this get no [`occluders`] BVH. On the 100k-triangle
/// dragon scenes the tests took 60-86M instructions, a fifth of their load, and left out
/// only a few walls: a scene of large meshes is mostly triangles too small to be a wall of
/// the whole scene.
pub const MAX_PRIMITIVES: usize = 1 << 16;

/// Where the lights are, for the side tests.
#[derive(Default)]
struct LightSides {
    /// Points: point and spot light positions, area lights' hull points.
    points: Vec<DVec3>,
    /// Directions towards distant lights.
    directions: Vec<DVec3>,
}

impl LightSides {
    fn of(reach: &[LightReach]) -> LightSides {
        let mut sides = LightSides::default();
        for r in reach {
            match r {
                LightReach::Point(p) => sides.points.push(p.as_dvec3()),
                LightReach::Direction(d) => sides.directions.push(d.as_dvec3()),
                LightReach::Area { .. } => {
                    sides
                        .points
                        .extend(r.hull_points().into_iter().map(|p| p.as_dvec3()));
                }
            }
        }
        sides
    }
}

/// A triangle's plane, with its normal's length kept (unnormalized, so `side` needs no
/// division).
struct Plane {
    origin: DVec3,
    normal: DVec3,
    /// `ON_PLANE` times the normal's length.
    scale: f64,
}

impl Plane {
    fn new([p0, p1, p2]: [Vec3; 3]) -> Option<Plane> {
        let origin = p0.as_dvec3();
        let normal = (p1.as_dvec3() - origin).cross(p2.as_dvec3() - origin);
        let length = normal.length();
        (length > 0.0 && length.is_finite()).then_some(Plane {
            origin,
            normal,
            scale: ON_PLANE * length,
        })
    }

    /// The side of `p`: +1 or -1, or 0 within the tolerance of the plane.
    fn side(&self, p: DVec3) -> i32 {
        let d = p - self.origin;
        let s = self.normal.dot(d);
        if s * s <= self.scale * self.scale * d.length_squared() {
            0
        } else if s > 0.0 {
            1
        } else {
            -1
        }
    }

    /// The side all the lights are on (0 when all lie on the plane), or `None` when they are
    /// on both.
    fn light_side(&self, lights: &LightSides) -> Option<i32> {
        let mut side = 0;
        let points = lights.points.iter().map(|&p| self.side(p));
        // A parallel direction keeps a ray's distance to the plane. Only an exact zero counts:
        // a ray towards a distant light runs twice the scene's radius, so a slight slope
        // could take it across.
        let directions = lights.directions.iter().map(|&d| {
            let s = self.normal.dot(d);
            if s == 0.0 {
                0
            } else {
                s.signum() as i32
            }
        });
        for s in points.chain(directions) {
            if s != 0 {
                if side != 0 && s != side {
                    return None;
                }
                side = s;
            }
        }
        Some(side)
    }

    /// Whether none of `points` is strictly on the side opposite to `side` (with `side` 0,
    /// whether they all lie on one side or on the plane); `false` when that takes more than
    /// `budget` points, which it counts down.
    fn holds(&self, points: &[DVec3], side: i32, budget: &mut usize) -> bool {
        let mut side = side;
        for &p in points {
            if *budget == 0 {
                return false;
            }
            *budget -= 1;
            let s = self.side(p);
            if s != 0 {
                if side != 0 && s != side {
                    return false;
                }
                side = s;
            }
        }
        true
    }
}

/// The corners of `b`, in `f64`.
fn corners(b: &Bounds3) -> [DVec3; 8] {
    b.corners().map(|c| c.as_dvec3())
}

/// Every point of the scene's shapes lies in the convex hull of these: triangle vertices
/// (all of each mesh's), and the bounding-box corners of other shapes.
fn scene_points(prims: &[Primitive], meshes: &[MeshPrimitive]) -> Vec<DVec3> {
    let mut points = Vec::new();
    for prim in prims {
        match &prim.shape {
            Shape::Triangle(t) => points.extend(t.mesh.vertices(t.index).map(|p| p.as_dvec3())),
            shape => points.extend(corners(&shape.world_bound())),
        }
    }
    for m in meshes {
        points.extend(m.mesh.p.iter().map(|p| p.as_dvec3()));
    }
    points
}

/// Whether no shadow ray towards the lights can be blocked by a triangle with these
/// vertices.
struct Culler<'a> {
    lights: LightSides,
    bound_corners: [DVec3; 8],
    /// The scene's points, gathered when first needed.
    points: Option<Vec<DVec3>>,
    prims: &'a [Primitive],
    meshes: &'a [MeshPrimitive],
    budget: usize,
}

impl Culler<'_> {
    fn culls(&mut self, vertices: [Vec3; 3]) -> bool {
        let Some(plane) = Plane::new(vertices) else {
            // A triangle of collinear vertices has no plane; rounding in the ray's frame can
            // still give it a sliver of area, so it is kept
            return false;
        };
        let Some(side) = plane.light_side(&self.lights) else {
            return false;
        };
        let mut unlimited = usize::MAX;
        if plane.holds(&self.bound_corners, side, &mut unlimited) {
            return true;
        }
        if self.budget == 0 {
            return false;
        }
        let (prims, meshes) = (self.prims, self.meshes);
        let points = self
            .points
            .get_or_insert_with(|| scene_points(prims, meshes));
        plane.holds(points, side, &mut self.budget)
    }
}

/// What [`occluders`] keeps of a scene.
struct Kept {
    /// Shapes other than triangles, all kept.
    shapes: Vec<Primitive>,
    /// The kept triangles' vertices, three by three.
    triangles: Vec<Vec3>,
    /// How many triangles were left out.
    culled: usize,
}

/// Sorts the primitives into those a shadow ray towards the lights of `reach` may hit and the
/// triangles it cannot, with at most `budget` tests against the scene's vertices.
fn keep(
    prims: &[Primitive],
    meshes: &[MeshPrimitive],
    reach: &[LightReach],
    budget: usize,
) -> Kept {
    let shapes = prims.iter().map(|p| p.shape.world_bound());
    let bound = meshes
        .iter()
        .flat_map(|m| &m.mesh.p)
        .fold(shapes.fold(Bounds3::EMPTY, |b, s| b.union(&s)), |b, &p| {
            b.union_point(p)
        });
    let mut culler = Culler {
        lights: LightSides::of(reach),
        bound_corners: corners(&bound),
        points: None,
        prims,
        meshes,
        budget,
    };
    let mut kept = Kept {
        shapes: Vec::new(),
        triangles: Vec::new(),
        culled: 0,
    };
    let mut triangle = |vertices: [Vec3; 3], culler: &mut Culler| {
        if culler.culls(vertices) {
            kept.culled += 1;
        } else {
            kept.triangles.extend(vertices);
        }
    };
    for prim in prims {
        match &prim.shape {
            Shape::Triangle(t) => triangle(t.mesh.vertices(t.index), &mut culler),
            _ => kept.shapes.push(prim.clone()),
        }
    }
    for m in meshes {
        for i in 0..m.mesh.triangle_count() as u32 {
            triangle(m.mesh.vertices(i), &mut culler);
        }
    }
    kept
}

/// The BVH of the primitives that can block a shadow ray towards one of the lights whose
/// reach is `reach`. `None` when it would leave nothing out or when the scene has more than
/// [`MAX_PRIMITIVES`] primitives. The triangles it keeps are copied into one mesh of
/// positions only; other shapes are kept as they are.
#[must_use]
pub fn occluders(
    prims: &[Primitive],
    meshes: &[MeshPrimitive],
    reach: &[LightReach],
) -> Option<Bvh> {
    let total = prims.len()
        + meshes
            .iter()
            .map(|m| m.mesh.triangle_count())
            .sum::<usize>();
    if reach.is_empty() || total > MAX_PRIMITIVES {
        return None;
    }
    let kept = keep(prims, meshes, reach, VERTEX_TEST_BUDGET);
    if kept.culled == 0 {
        return None;
    }
    let soup = TriangleMesh {
        indices: (0..kept.triangles.len() as u32).collect(),
        p: kept.triangles,
        n: None,
        s: None,
        uv: None,
        reverse_orientation: false,
        transform_swaps_handedness: false,
    };
    let mesh = MeshPrimitive {
        mesh: Arc::new(soup),
        material: NO_MATERIAL,
    };
    Some(Bvh::build_with_meshes(kept.shapes, vec![mesh], 4))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use crate::interaction::Interaction;
    use crate::rng::Rng;
    use crate::shapes::Triangle;
    use glam::Vec2;

    fn mesh(triangles: &[[Vec3; 3]]) -> Arc<TriangleMesh> {
        Arc::new(TriangleMesh {
            indices: (0..3 * triangles.len() as u32).collect(),
            p: triangles.iter().flatten().copied().collect(),
            n: None,
            s: None,
            uv: None,
            reverse_orientation: false,
            transform_swaps_handedness: false,
        })
    }

    /// Each triangle as a primitive of its own.
    fn prims(triangles: &[[Vec3; 3]]) -> Vec<Primitive> {
        let mesh = mesh(triangles);
        (0..triangles.len() as u32)
            .map(|index| Primitive {
                shape: Shape::Triangle(Triangle {
                    mesh: Arc::clone(&mesh),
                    index,
                }),
                material: 0,
                area_light: None,
            })
            .collect()
    }

    /// The twelve triangles of the walls of the room `[-1, 1]^3`, the six walls in the order
    /// -x, +x, -y, +y, -z, +z.
    fn room() -> Vec<[Vec3; 3]> {
        let mut walls = Vec::new();
        for axis in 0..3 {
            for side in [-1.0f32, 1.0] {
                let corner = |a: f32, b: f32| {
                    let mut p = [0.0; 3];
                    p[axis] = side;
                    p[(axis + 1) % 3] = a;
                    p[(axis + 2) % 3] = b;
                    Vec3::from_array(p)
                };
                let [c0, c1, c2, c3] =
                    [(-1., -1.), (1., -1.), (1., 1.), (-1., 1.)].map(|(a, b)| corner(a, b));
                walls.push([c0, c1, c2]);
                walls.push([c0, c2, c3]);
            }
        }
        walls
    }

    fn random_point(rng: &mut Rng, extent: f32) -> Vec3 {
        Vec3::new(rng.uniform_f32(), rng.uniform_f32(), rng.uniform_f32()) * (2.0 * extent)
            - Vec3::splat(extent)
    }

    /// The kept triangles of a scene of `inside` as primitives and `walls` as one mesh,
    /// in that order.
    fn kept(walls: &[[Vec3; 3]], inside: &[[Vec3; 3]], reach: &[LightReach]) -> Vec<[Vec3; 3]> {
        kept_within(walls, inside, reach, VERTEX_TEST_BUDGET)
    }

    fn kept_within(
        walls: &[[Vec3; 3]],
        inside: &[[Vec3; 3]],
        reach: &[LightReach],
        budget: usize,
    ) -> Vec<[Vec3; 3]> {
        let meshes = [MeshPrimitive {
            mesh: mesh(walls),
            material: 0,
        }];
        let k = keep(&prims(inside), &meshes, reach, budget);
        assert_eq!(k.culled + k.triangles.len() / 3, walls.len() + inside.len());
        k.triangles.chunks(3).map(|t| [t[0], t[1], t[2]]).collect()
    }

    const BLOCK: [[Vec3; 3]; 2] = [
        [
            Vec3::new(-0.3, -1.0, 0.0),
            Vec3::new(0.3, -1.0, 0.0),
            Vec3::new(0.0, 0.2, 0.1),
        ],
        [
            Vec3::new(-0.3, -1.0, 0.2),
            Vec3::new(0.0, 0.2, 0.1),
            Vec3::new(0.3, -1.0, 0.2),
        ],
    ];

    #[test]
    fn a_room_around_its_lights_is_left_out_and_what_stands_in_it_is_kept() {
        let walls = room();
        let ceiling_light = LightReach::area(
            &[
                Vec3::new(-0.2, 0.99, -0.2),
                Vec3::new(0.2, 0.99, -0.2),
                Vec3::new(0.0, 0.99, 0.2),
            ],
            Some(Vec3::NEG_Y),
        );
        for reach in [
            vec![LightReach::Point(Vec3::new(0.2, 0.5, -0.3))],
            vec![ceiling_light],
            // A light on a wall is on its plane
            vec![LightReach::Point(Vec3::new(1.0, 0.5, 0.5))],
        ] {
            assert_eq!(kept(&walls, &BLOCK, &reach), BLOCK.to_vec());
        }
    }

    #[test]
    fn a_wall_with_a_light_behind_it_is_kept() {
        let walls = room();
        // Beyond the +x wall, and beyond the -y one
        let outside = [Vec3::new(1.5, 0.0, 0.0), Vec3::new(0.0, -3.0, 0.5)];
        for (light, wall) in outside.into_iter().zip([1, 2]) {
            let kept = kept(&walls, &BLOCK, &[LightReach::Point(light)]);
            let expected = [BLOCK[0], BLOCK[1], walls[2 * wall], walls[2 * wall + 1]];
            assert_eq!(kept, expected.to_vec(), "light at {light}");
        }
        // A triangle light reaching through the -z wall
        let through = LightReach::area(
            &[
                Vec3::new(0.0, 0.0, 0.5),
                Vec3::new(0.2, 0.0, -1.5),
                Vec3::new(0.0, 0.2, 0.0),
            ],
            None,
        );
        let kept = kept(&walls, &[], &[through]);
        assert_eq!(kept, walls[8..10].to_vec());
    }

    #[test]
    fn distant_lights_keep_what_faces_away_from_them() {
        let floor = [[
            Vec3::new(-4.0, 0.0, -4.0),
            Vec3::new(4.0, 0.0, -4.0),
            Vec3::new(0.0, 0.0, 4.0),
        ]];
        let roof = [[
            Vec3::new(-1.0, 2.0, -1.0),
            Vec3::new(1.0, 2.0, -1.0),
            Vec3::new(0.0, 2.5, 1.0),
        ]];
        let from = |d: Vec3| [LightReach::Direction(d.normalize())];
        // From above the roof shades the floor; from below the floor shades the roof
        assert_eq!(kept(&floor, &roof, &from(Vec3::new(0.1, 1.0, 0.0))), roof);
        assert_eq!(kept(&floor, &roof, &from(Vec3::new(0.1, -1.0, 0.0))), floor);
        // Parallel to both planes: rays keep their distance to them
        assert!(kept(&floor, &roof, &from(Vec3::X)).is_empty());
        // Two lights, one on each side of the roof's plane
        let both = [
            from(Vec3::Y)[0].clone(),
            LightReach::Point(Vec3::new(0.0, 1.0, 0.0)),
        ];
        assert_eq!(kept(&floor, &roof, &both), roof);
    }

    #[test]
    fn a_wall_cutting_the_bounding_box_is_tested_against_every_vertex() {
        // A slanted wall at the box's edge: the box's corners are on both sides of it, the
        // scene's vertices (and the light) on one
        let slanted = [[
            Vec3::new(-1.0, -1.0, -1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(1.0, 1.0, 0.0),
        ]];
        let inside = [[
            Vec3::new(-0.5, 0.0, 0.5),
            Vec3::new(0.5, 0.0, 0.9),
            Vec3::new(0.0, 0.6, 0.8),
        ]];
        let light = [LightReach::Point(Vec3::new(0.0, 0.5, 0.5))];
        assert!(kept(&slanted, &inside, &light).is_empty());
        // Without the vertex test, only the box's corners decide, and they cull neither
        assert_eq!(
            kept_within(&slanted, &inside, &light, 0),
            [inside, slanted].concat()
        );
        // A vertex beyond the wall keeps it (and the triangle with it), but not the first
        // triangle, whose plane still has everything on one side
        let beyond = [
            inside[0],
            [inside[0][0], inside[0][1], Vec3::new(0.0, 1.0, -0.9)],
        ];
        assert_eq!(kept(&slanted, &beyond, &light), [beyond[1], slanted[0]]);
    }

    /// The point a ray from `o` in direction `d` hits in `bvh` and its interaction.
    fn hit(bvh: &Bvh, o: Vec3, d: Vec3) -> Option<Interaction> {
        let mut ray = Ray::new(o, d);
        bvh.intersect(&mut ray).map(|si| si.it)
    }

    /// Shadow rays from points the scene's own rays hit to points on its lights find the same
    /// occlusion in the whole scene and in its occluders: a room with slanted triangles in
    /// it, lights inside, on a wall, behind a wall and far away.
    #[test]
    fn shadow_rays_are_blocked_as_in_the_whole_scene() {
        let mut rng = Rng::with_sequence(11);
        let light_tri = [
            Vec3::new(-0.3, 0.98, -0.2),
            Vec3::new(0.3, 0.98, -0.2),
            Vec3::new(0.0, 0.98, 0.3),
        ];
        let light_mesh = mesh(&[light_tri]);
        let light_shape = Shape::Triangle(Triangle {
            mesh: light_mesh,
            index: 0,
        });
        let points = [
            Vec3::new(0.3, 0.4, -0.5),
            Vec3::new(-1.0, 0.2, 0.1),
            Vec3::new(2.5, 0.3, 0.2),
            Vec3::new(0.0, -0.5, 7.0),
        ];
        let direction = Vec3::new(0.2, 1.0, -0.4).normalize();
        let mut reach: Vec<LightReach> = points.iter().map(|&p| LightReach::Point(p)).collect();
        reach.push(LightReach::Direction(direction));
        reach.push(LightReach::area(&light_tri, None));
        let (mut blocked, mut open, mut checked_scenes) = (0, 0, 0);
        for scene in 0..6 {
            let inside: Vec<[Vec3; 3]> = (0..4 + scene)
                .map(|_| std::array::from_fn(|_| random_point(&mut rng, 0.9)))
                .collect();
            let mut all = prims(&inside);
            all.push(Primitive {
                shape: light_shape.clone(),
                material: 0,
                area_light: None,
            });
            let meshes = vec![MeshPrimitive {
                mesh: mesh(&room()),
                material: 0,
            }];
            // Each light alone, and all together
            let sets: Vec<Vec<LightReach>> = reach
                .iter()
                .map(|r| vec![r.clone()])
                .chain([reach.clone()])
                .collect();
            let whole = Bvh::build_with_meshes(all.clone(), meshes.clone(), 4);
            for set in &sets {
                let Some(occ) = occluders(&all, &meshes, set) else {
                    continue;
                };
                checked_scenes += 1;
                for _ in 0..3000 {
                    let o = random_point(&mut rng, 0.95);
                    let d = random_point(&mut rng, 1.0);
                    let Some(from) = hit(&whole, o, d) else {
                        continue;
                    };
                    let u = Vec2::new(rng.uniform_f32(), rng.uniform_f32());
                    let k = rng.uniform_u32_below(set.len() as u32) as usize;
                    let to = match &set[k] {
                        LightReach::Point(p) => Interaction::at_point(*p, 0.0),
                        LightReach::Direction(w) => {
                            Interaction::at_point(from.p + *w * 2.0 * 8.0, 0.0)
                        }
                        LightReach::Area { .. } => light_shape.sample_area(u).0,
                    };
                    let ray = from.spawn_ray_to(&to);
                    let expected = whole.intersect_p(&ray);
                    assert_eq!(occ.intersect_p(&ray), expected, "{ray:?}");
                    if expected {
                        blocked += 1;
                    } else {
                        open += 1;
                    }
                }
            }
        }
        assert!(
            checked_scenes >= 30,
            "{checked_scenes} scenes had occluders"
        );
        assert!(
            blocked > 10_000 && open > 10_000,
            "{blocked} blocked, {open} open"
        );
    }
}
