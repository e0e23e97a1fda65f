//! `Shape` directives: pbrt-v3's `MakeShapes` (sphere, disk, trianglemesh, plymesh, and the
//! `objmesh` extension), area lights for emitting shapes (`MakeAreaLight`), and instance copies.

use super::*;

impl SceneBuilder {
    /// pbrt-v3 `MakeShapes`: the shapes a `Shape` directive makes (none after an error).
    pub(super) fn make_shapes(&mut self, name: &str, params: &ParamSet, loc: &Loc) -> Made {
        let o2w = self.object_to_world(loc);
        let reverse = self.gs.reverse_orientation;
        match name {
            "sphere" => {
                let radius = params.find_one_float("radius", 1.0);
                let z_min = params.find_one_float("zmin", -radius);
                let z_max = params.find_one_float("zmax", radius);
                let phi_max = params.find_one_float("phimax", 360.0);
                if !(radius > 0.0 && radius.is_finite()) {
                    self.warn(
                        loc,
                        format!("sphere radius {radius} is not positive; skipping the shape"),
                    );
                    return Made::Shapes(Vec::new());
                }
                Made::Shapes(vec![Shape::Sphere(Arc::new(Sphere::new(
                    &o2w, reverse, radius, z_min, z_max, phi_max,
                )))])
            }
            "disk" => {
                let height = params.find_one_float("height", 0.0);
                let radius = params.find_one_float("radius", 1.0);
                let inner = params.find_one_float("innerradius", 0.0);
                let phi_max = params.find_one_float("phimax", 360.0);
                if !(radius > 0.0 && radius.is_finite()) {
                    self.warn(
                        loc,
                        format!("disk radius {radius} is not positive; skipping the shape"),
                    );
                    return Made::Shapes(Vec::new());
                }
                Made::Shapes(vec![Shape::Disk(Arc::new(Disk::new(
                    &o2w, reverse, height, radius, inner, phi_max,
                )))])
            }
            "trianglemesh" => match self.triangle_mesh_from_params(params, loc) {
                Some((indices, p, n, s, uv)) => {
                    self.mesh_shapes(&o2w, reverse, indices, p, n, s, uv, loc)
                }
                None => Made::Shapes(Vec::new()),
            },
            "plymesh" | "objmesh" => {
                let filename = params.find_one_string("filename", "");
                if filename.is_empty() {
                    self.error(
                        loc,
                        format!("\"string filename\" is required for \"{name}\""),
                    );
                    return Made::Shapes(Vec::new());
                }
                // Windows-style separators in real scene files
                let path = loc.dir().join(filename.replace('\\', "/"));
                let result = if name == "plymesh" {
                    mesh_io::read_ply(&path)
                } else {
                    mesh_io::read_obj(&path)
                };
                if params.find_texture("displacement").is_some() {
                    self.warn(loc, "plymesh displacement is not supported; ignoring it");
                }
                match result {
                    Ok(mesh) => {
                        for w in &mesh.warnings {
                            self.warn(loc, format!("{}: {w}", path.display()));
                        }
                        self.mesh_shapes(
                            &o2w,
                            reverse,
                            mesh.indices,
                            mesh.positions,
                            mesh.normals,
                            None,
                            mesh.uvs,
                            loc,
                        )
                    }
                    Err(e) => {
                        self.error(loc, e.to_string());
                        Made::Shapes(Vec::new())
                    }
                }
            }
            "cylinder" | "cone" | "paraboloid" | "hyperboloid" | "curve" | "loopsubdiv"
            | "nurbs" | "heightfield" => {
                self.warn(
                    loc,
                    format!("shape \"{name}\" is not supported by pbrt-rs; skipping it"),
                );
                Made::Shapes(Vec::new())
            }
            _ => {
                self.warn(loc, format!("Shape \"{name}\" unknown."));
                Made::Shapes(Vec::new())
            }
        }
    }

    #[allow(clippy::type_complexity)]
    pub(super) fn triangle_mesh_from_params(
        &mut self,
        params: &ParamSet,
        loc: &Loc,
    ) -> Option<(
        Vec<u32>,
        Vec<Vec3>,
        Option<Vec<Vec3>>,
        Option<Vec<Vec3>>,
        Option<Vec<Vec2>>,
    )> {
        let p = match params.find_point3s("P") {
            Some(p) => to_vec3s(p),
            None => {
                self.error(
                    loc,
                    "Vertex positions \"P\" must be provided with triangle mesh.",
                );
                return None;
            }
        };
        let indices: Vec<i32> = match params.find_ints("indices") {
            Some(vi) => {
                let mut vi = vi.to_vec();
                if vi.len() % 3 != 0 {
                    let excess = vi.len() % 3;
                    self.error(loc, format!("Number of vertex indices {} not a multiple of 3. Discarding {excess} excess.", vi.len()));
                    vi.truncate(vi.len() - excess);
                }
                vi
            }
            None if p.len() == 3 => vec![0, 1, 2],
            None => {
                self.error(
                    loc,
                    "Vertex indices \"indices\" must be provided with triangle mesh.",
                );
                return None;
            }
        };
        if p.len() > MAX_MESH_ELEMENTS || indices.len() > MAX_MESH_ELEMENTS {
            self.error(loc, "triangle mesh is too large");
            return None;
        }
        if let Some(&bad) = indices.iter().find(|&&i| i < 0 || i as usize >= p.len()) {
            self.error(loc, format!("trianglemesh has out of-bounds vertex index {bad} ({} \"P\" values were given)", p.len()));
            return None;
        }
        let mut uv = params
            .find_point2s("uv")
            .or_else(|| params.find_point2s("st"))
            .or_else(|| params.find_floats("uv"))
            .or_else(|| params.find_floats("st"))
            .map(to_vec2s);
        if let Some(u) = &uv {
            if u.len() < p.len() {
                self.error(loc, format!("Not enough of \"uv\"s for triangle mesh.  Expected {}, found {}.  Discarding.", p.len(), u.len()));
                uv = None;
            } else if u.len() > p.len() {
                self.warn(loc, format!("More \"uv\"s provided than will be used for triangle mesh.  ({} expected, {} found)", p.len(), u.len()));
            }
        }
        let mut s = params.find_vector3s("S").map(to_vec3s);
        if s.as_ref().is_some_and(|s| s.len() != p.len()) {
            self.error(loc, "Number of \"S\"s for triangle mesh must match \"P\"s");
            s = None;
        }
        let mut n = params.find_normals("N").map(to_vec3s);
        if n.as_ref().is_some_and(|n| n.len() != p.len()) {
            self.error(loc, "Number of \"N\"s for triangle mesh must match \"P\"s");
            n = None;
        }
        if params.find_texture("alpha").is_some() || params.find_one_float("alpha", 1.0) != 1.0 {
            self.warn(loc, "alpha textures are not supported; the mesh is opaque");
        }
        let _ = params.find_ints("faceIndices");
        let indices = indices.into_iter().map(|i| i as u32).collect();
        Some((indices, p, n, s, uv))
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn mesh_shapes(
        &mut self,
        o2w: &Transform,
        reverse: bool,
        indices: Vec<u32>,
        p: Vec<Vec3>,
        n: Option<Vec<Vec3>>,
        s: Option<Vec<Vec3>>,
        uv: Option<Vec<Vec2>>,
        loc: &Loc,
    ) -> Made {
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            self.warn(loc, format!("mesh vertex {i} is not finite"));
        }
        // Zero-area triangles are never hit; say so rather than drop them silently.
        let degenerate = indices
            .chunks_exact(3)
            .filter(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| p[i as usize]);
                let area2 = (b - a).cross(c - a).length_squared();
                !(area2 > 0.0 && area2.is_finite())
            })
            .count();
        if degenerate > 0 {
            self.warn(
                loc,
                format!(
                    "{degenerate} of {} triangles are degenerate (zero area) and will never be hit",
                    indices.len() / 3
                ),
            );
        }
        Made::Mesh(Arc::new(TriangleMesh::new(
            o2w, reverse, indices, p, n, s, uv,
        )))
    }

    /// pbrt-v3 `MakeAreaLight` for one shape; reports unused parameters once per directive.
    pub(super) fn make_area_light(
        &mut self,
        name: &str,
        params: &ParamSet,
        loc: &Loc,
        shape: &Shape,
        first: bool,
    ) -> Option<Light> {
        if name != "diffuse" && name != "area" {
            if first {
                self.warn(loc, format!("Area light \"{name}\" unknown."));
            }
            return None;
        }
        let spectrum = |n: &str| {
            params
                .find_one_spectrum(n)
                .map_or(Vec3::ONE, |s| spectrum_to_rgb(&s))
        };
        let l = spectrum("L") * spectrum("scale");
        let _ = params.find_one_int("samples", params.find_one_int("nsamples", 1));
        let two_sided = params.find_one_bool("twosided", false);
        if first {
            self.report_unused(params);
            if spectrum::is_black(l) {
                self.warn(loc, "area light has zero power");
            }
        }
        let light = DiffuseAreaLight::new(l, shape.clone(), two_sided);
        if first && light.area() == 0.0 {
            self.warn(loc, "area light shape has zero area");
        }
        Some(Light::DiffuseArea(light))
    }
}

pub(super) fn to_vec3s(v: &[f32]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

pub(super) fn to_vec2s(v: &[f32]) -> Vec<Vec2> {
    v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()
}

/// What a `Shape` directive makes: shapes, or a whole triangle mesh (one shape per triangle).
pub(super) enum Made {
    Shapes(Vec<Shape>),
    Mesh(Arc<TriangleMesh>),
}

impl Made {
    pub(super) fn is_empty(&self) -> bool {
        match self {
            Made::Shapes(shapes) => shapes.is_empty(),
            Made::Mesh(mesh) => mesh.triangle_count() == 0,
        }
    }

    /// One shape per triangle for a mesh.
    pub(super) fn into_shapes(self) -> Vec<Shape> {
        match self {
            Made::Shapes(shapes) => shapes,
            Made::Mesh(mesh) => (0..mesh.triangle_count() as u32)
                .map(|index| {
                    Shape::Triangle(Triangle {
                        mesh: mesh.clone(),
                        index,
                    })
                })
                .collect(),
        }
    }
}

/// Applies an instance transform to a mesh defined inside `ObjectBegin`/`ObjectEnd`, once
/// per mesh (`meshes` holds the copies made so far).
pub(super) fn transform_mesh(
    mesh: &Arc<TriangleMesh>,
    t: &Transform,
    meshes: &mut HashMap<*const TriangleMesh, Arc<TriangleMesh>>,
) -> Arc<TriangleMesh> {
    meshes
        .entry(Arc::as_ptr(mesh))
        .or_insert_with(|| {
            let m = &**mesh;
            Arc::new(TriangleMesh {
                indices: m.indices.clone(),
                p: m.p.iter().map(|&p| t.point(p)).collect(),
                n: m.n
                    .as_ref()
                    .map(|n| n.iter().map(|&n| t.normal(n)).collect()),
                s: m.s
                    .as_ref()
                    .map(|s| s.iter().map(|&s| t.vector(s)).collect()),
                uv: m.uv.clone(),
                reverse_orientation: m.reverse_orientation,
                transform_swaps_handedness: m.transform_swaps_handedness ^ t.swaps_handedness(),
            })
        })
        .clone()
}

/// Applies an instance transform to a shape defined inside `ObjectBegin`/`ObjectEnd`.
pub(super) fn transform_shape(
    shape: &Shape,
    t: &Transform,
    meshes: &mut HashMap<*const TriangleMesh, Arc<TriangleMesh>>,
) -> Shape {
    match shape {
        Shape::Triangle(tri) => Shape::Triangle(Triangle {
            mesh: transform_mesh(&tri.mesh, t, meshes),
            index: tri.index,
        }),
        Shape::Sphere(s) => {
            let o2w = *t * s.object_to_world;
            let mut n = (**s).clone();
            n.object_to_world = o2w;
            n.world_to_object = o2w.inverse();
            // pbrt-v3 flips the normal only for the definition-time transform; the instance
            // transform then carries it like any normal, so the flag is kept.
            Shape::Sphere(Arc::new(n))
        }
        Shape::Disk(d) => {
            let o2w = *t * d.object_to_world;
            let mut n = (**d).clone();
            n.object_to_world = o2w;
            n.world_to_object = o2w.inverse();
            // pbrt-v3 flips the normal only for the definition-time transform; the instance
            // transform then carries it like any normal, so the flag is kept.
            Shape::Disk(Arc::new(n))
        }
    }
}
