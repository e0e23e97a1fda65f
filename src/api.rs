//! Scene construction, as pbrt-v3's `api.cpp`: the [`SceneBuilder`] receives each directive
//! from the parser and keeps the graphics state (current transform, material, area light,
//! reverse orientation, named materials and textures, the attribute stack), turning
//! `Shape` directives into primitives (`pbrtShape`: one area light per shape under an
//! `AreaLightSource`, a `GeometricPrimitive` holding shape, material and area light).
//!
//! ```text
//! AttributeBegin
//!   AreaLightSource "diffuse" "rgb L" [5 5 5]
//!   Shape "trianglemesh" "integer indices" [0 1 2] "point P" [...]
//! AttributeEnd
//! ```

use std::collections::HashMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;

use glam::{IVec2, Mat4, Vec2, Vec3};
use pbrt_parser::{
    ActiveTransform, Diagnostic, Loc, ParamSet, ParserTarget, Severity, SpectrumValue,
};

use crate::bvh::{Bvh, Primitive, NO_MATERIAL};
use crate::camera::{Camera, CameraParams};
use crate::film::{Bounds2i, Film};
use crate::filters::Filter;
use crate::geometry::Transform;
use crate::lights::{DiffuseAreaLight, DistantLight, Light, PointLight, SpotLight};
use crate::materials::Material;
use crate::mesh_io;
use crate::samplers::Sampler;
use crate::scene::{RenderSetup, Scene, WhittedSettings};
use crate::shapes::{Disk, Shape, Sphere, Triangle, TriangleMesh};
use crate::spectrum::{self, Spectrum};

/// Command-line settings that override the scene file.
#[derive(Clone, Debug, Default)]
pub struct Options {
    pub outfile: Option<PathBuf>,
    pub spp: Option<u32>,
    pub seed: u64,
    /// `[x0, x1, y0, y1]` in NDC, as pbrt-v3's `--cropwindow`.
    pub crop_window: Option<[f32; 4]>,
    /// Print diagnostics to stderr as they arrive.
    pub print_diagnostics: bool,
    /// Keep per-pixel sample statistics for a variance image.
    pub variance: bool,
}

/// Largest `samples per pixel * dimensions` of the samplers that precompute each pixel's
/// samples (stratified, 02sequence, maxmindist): about 50 MB per sampler copy.
const MAX_PRECOMPUTED_SAMPLES: i64 = 1 << 22;

/// Deepest specular recursion accepted for `"integer maxdepth"`; the `pbrt-rs` command's
/// render threads have stacks sized for it (the Whitted integrator recurses per bounce).
pub const MAX_DEPTH: i32 = 10_000;

/// Largest index count or vertex count accepted for one mesh.
const MAX_MESH_ELEMENTS: usize = 1 << 31;

/// A material as the graphics state holds it: its type and parameters (shapes may override
/// them) and its index in the scene's material list.
#[derive(Clone, Debug)]
struct MaterialInstance {
    name: String,
    params: Rc<ParamSet>,
    /// Index into `SceneBuilder::materials`, or [`NO_MATERIAL`].
    index: u32,
}

/// Constant values of named textures; `None` for texture classes pbrt-rs does not evaluate
/// (lookups then fall back to the parameter's default).
#[derive(Clone, Debug, Default)]
struct Textures {
    float: HashMap<String, Option<f32>>,
    spectrum: HashMap<String, Option<Spectrum>>,
}

#[derive(Clone, Debug)]
struct GraphicsState {
    material: MaterialInstance,
    named_materials: Arc<HashMap<String, MaterialInstance>>,
    textures: Arc<Textures>,
    area_light: Option<(String, Rc<ParamSet>, Loc)>,
    reverse_orientation: bool,
}

/// What the parser's directives build up; [`SceneBuilder::finish`] turns it into a render.
pub struct SceneBuilder {
    options: Options,
    diagnostics: Vec<Diagnostic>,
    // Transform state
    ctm: [Transform; 2],
    active: [bool; 2],
    named_coordinate_systems: HashMap<String, [Transform; 2]>,
    // Graphics state and its stack
    gs: GraphicsState,
    stack: Vec<(GraphicsState, [Transform; 2], [bool; 2], Loc)>,
    transform_stack: Vec<([Transform; 2], [bool; 2])>,
    // Render options
    camera: Option<(String, ParamSet, Loc, [Transform; 2])>,
    sampler: Option<(String, ParamSet, Loc)>,
    film: Option<(String, ParamSet, Loc)>,
    filter: Option<(String, ParamSet, Loc)>,
    integrator: Option<(String, ParamSet, Loc)>,
    // World contents
    materials: Vec<Material>,
    primitives: Vec<Primitive>,
    lights: Vec<Light>,
    instances: HashMap<String, Vec<Primitive>>,
    current_instance: Option<(String, Vec<Primitive>)>,
    world_ended: bool,
    animated_warned: bool,
}

impl SceneBuilder {
    #[must_use]
    pub fn new(options: Options) -> SceneBuilder {
        let mut materials = Vec::new();
        let default = make_material(
            "matte",
            None,
            &ParamSet::default(),
            &Textures::default(),
            None,
            &mut Vec::new(),
        );
        materials.push(default.expect("matte is always made"));
        let gs = GraphicsState {
            material: MaterialInstance {
                name: "matte".into(),
                params: Rc::new(ParamSet::default()),
                index: 0,
            },
            named_materials: Arc::default(),
            textures: Arc::default(),
            area_light: None,
            reverse_orientation: false,
        };
        SceneBuilder {
            options,
            diagnostics: Vec::new(),
            ctm: [Transform::IDENTITY; 2],
            active: [true; 2],
            named_coordinate_systems: HashMap::new(),
            gs,
            stack: Vec::new(),
            transform_stack: Vec::new(),
            camera: None,
            sampler: None,
            film: None,
            filter: None,
            integrator: None,
            materials,
            primitives: Vec::new(),
            lights: Vec::new(),
            instances: HashMap::new(),
            current_instance: None,
            world_ended: false,
            animated_warned: false,
        }
    }

    /// Every warning and error reported so far.
    #[must_use]
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }

    /// Number of errors reported so far (a scene with errors is not rendered).
    #[must_use]
    pub fn error_count(&self) -> usize {
        self.diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .count()
    }

    fn report(&mut self, d: Diagnostic) {
        if self.options.print_diagnostics {
            eprintln!("{d}");
        }
        self.diagnostics.push(d);
    }

    fn warn(&mut self, loc: &Loc, msg: impl Into<String>) {
        self.report(Diagnostic::warning(loc, msg));
    }

    fn error(&mut self, loc: &Loc, msg: impl Into<String>) {
        self.report(Diagnostic::error(loc, msg));
    }

    fn report_unused(&mut self, params: &ParamSet) {
        for d in params.report_unused() {
            self.report(d);
        }
    }

    /// Applies `f` to each active transform (pbrt-v3's `FOR_ACTIVE_TRANSFORMS`).
    fn apply(&mut self, f: impl Fn(&Transform) -> Transform) {
        for i in 0..2 {
            if self.active[i] {
                self.ctm[i] = f(&self.ctm[i]);
            }
        }
    }

    /// Post-multiplies the current transform, refusing matrices that cannot be inverted.
    fn concat(&mut self, t: Option<Transform>, what: &str, loc: &Loc) {
        match t {
            Some(t) if t.m.is_finite() && t.m_inv.is_finite() => self.apply(|c| *c * t),
            _ => self.warn(
                loc,
                format!("{what} gives a singular or non-finite transform; ignoring it"),
            ),
        }
    }

    /// The object-to-world transform for a new shape or light; warns once if animated.
    fn object_to_world(&mut self, loc: &Loc) -> Transform {
        if self.ctm[0] != self.ctm[1] && !self.animated_warned {
            self.animated_warned = true;
            self.warn(
                loc,
                "animated transformations are not supported; using the start transform",
            );
        }
        self.ctm[0]
    }

    /// Finishes the scene: builds the BVH, camera, film and sampler.
    ///
    /// # Errors
    /// A description of what is missing or wrong (the render cannot start).
    pub fn finish(mut self) -> Result<(RenderSetup, Vec<Diagnostic>), Vec<Diagnostic>> {
        let unknown = Loc::unknown();
        if !self.world_ended {
            self.warn(&unknown, "scene has no WorldEnd; rendering what was read");
        }
        if self.error_count() > 0 {
            return Err(self.diagnostics);
        }
        // Filter
        let (fname, fparams, floc) =
            self.filter
                .take()
                .unwrap_or(("box".into(), ParamSet::default(), unknown.clone()));
        let filter = match make_filter(&fname, &fparams) {
            Ok(Some(f)) => f,
            Ok(None) => {
                self.warn(
                    &floc,
                    format!("pixel filter \"{fname}\" unknown; using \"box\""),
                );
                Filter::boxed(Vec2::splat(crate::filters::defaults::BOX_RADIUS))
            }
            Err(msg) => {
                self.error(&floc, msg);
                return Err(self.diagnostics);
            }
        };
        self.report_unused(&fparams);
        // Film
        let (film_name, film_params, film_loc) =
            self.film
                .take()
                .unwrap_or(("image".into(), ParamSet::default(), unknown.clone()));
        if film_name != "image" {
            self.warn(
                &film_loc,
                format!("film \"{film_name}\" unknown; using \"image\""),
            );
        }
        let film = match self.make_film(&film_params, &film_loc, filter) {
            Ok(f) => f,
            Err(msg) => {
                self.error(&film_loc, msg);
                return Err(self.diagnostics);
            }
        };
        self.report_unused(&film_params);
        // Camera
        let (cam_name, cam_params, cam_loc, cam_ctm) = self.camera.take().unwrap_or((
            "perspective".into(),
            ParamSet::default(),
            unknown.clone(),
            [Transform::IDENTITY; 2],
        ));
        let mut diags = Vec::new();
        let cp =
            CameraParams::from_params(&cam_name, &cam_params, &cam_loc, &mut |d| diags.push(d));
        for d in diags {
            self.report(d);
        }
        let cp = match cp {
            Some(cp) => cp,
            None => {
                self.warn(
                    &cam_loc,
                    format!("camera \"{cam_name}\" unknown; using \"perspective\""),
                );
                CameraParams::from_params("perspective", &cam_params, &cam_loc, &mut |_| {})
                    .expect("perspective")
            }
        };
        self.report_unused(&cam_params);
        let res = film.full_resolution();
        let camera = Camera::new(
            &cp,
            cam_ctm[0].inverse(),
            Vec2::new(res.x as f32, res.y as f32),
        );
        // Sampler
        let (sname, sparams, sloc) =
            self.sampler
                .take()
                .unwrap_or(("halton".into(), ParamSet::default(), unknown.clone()));
        let sampler = self.make_sampler(&sname, &sparams, &sloc, film.sample_bounds());
        self.report_unused(&sparams);
        // Integrator
        let (iname, iparams, iloc) =
            self.integrator
                .take()
                .unwrap_or(("path".into(), ParamSet::default(), unknown.clone()));
        if iloc.is_unknown() {
            self.warn(
                &iloc,
                "no Integrator directive; pbrt-v3's default \"path\" is not supported, rendering with \"whitted\"",
            );
        } else if iname != "whitted" {
            self.warn(
                &iloc,
                format!("integrator \"{iname}\" is not supported; rendering with \"whitted\""),
            );
        }
        let whitted = self.make_whitted(&iparams, &iloc, film.sample_bounds());
        self.report_unused(&iparams);
        if self.error_count() > 0 {
            return Err(self.diagnostics);
        }
        let bvh = Bvh::build(std::mem::take(&mut self.primitives), 4);
        let scene = Scene::new(
            bvh,
            std::mem::take(&mut self.lights),
            std::mem::take(&mut self.materials),
        );
        Ok((
            RenderSetup {
                scene,
                camera,
                sampler,
                film,
                whitted,
            },
            self.diagnostics,
        ))
    }

    fn make_film(&mut self, params: &ParamSet, loc: &Loc, filter: Filter) -> Result<Film, String> {
        let mut filename = params.find_one_string("filename", "");
        if let Some(out) = self.options.outfile.clone() {
            if !filename.is_empty() {
                self.warn(loc, format!("output filename \"{}\" from the command line overrides \"{filename}\" from the scene", out.display()));
            }
            filename = out.to_string_lossy().into_owned();
        }
        if filename.is_empty() {
            filename = "pbrt.exr".into();
        }
        let xres = params.find_one_int("xresolution", 1280);
        let yres = params.find_one_int("yresolution", 720);
        let mut crop = [0.0, 1.0, 0.0, 1.0];
        match params.find_floats("cropwindow") {
            Some(cr) if cr.len() == 4 => {
                crop = [
                    cr[0].min(cr[1]),
                    cr[0].max(cr[1]),
                    cr[2].min(cr[3]),
                    cr[2].max(cr[3]),
                ]
                .map(|v| v.clamp(0.0, 1.0));
            }
            Some(cr) => self.error(
                loc,
                format!(
                    "{} values supplied for \"cropwindow\". Expected 4.",
                    cr.len()
                ),
            ),
            None => {
                if let Some(cw) = self.options.crop_window {
                    crop = [
                        cw[0].min(cw[1]),
                        cw[0].max(cw[1]),
                        cw[2].min(cw[3]),
                        cw[2].max(cw[3]),
                    ]
                    .map(|v| v.clamp(0.0, 1.0));
                }
            }
        }
        let scale = params.find_one_float("scale", 1.0);
        let diagonal = params.find_one_float("diagonal", 35.0);
        let max_lum = params.find_one_float("maxsampleluminance", f32::INFINITY);
        let film = Film::new(
            IVec2::new(xres, yres),
            crop,
            filter,
            filename,
            scale,
            max_lum,
        )?;
        Ok(film
            .with_diagonal(diagonal)
            .with_variance(self.options.variance))
    }

    fn make_sampler(
        &mut self,
        name: &str,
        params: &ParamSet,
        loc: &Loc,
        bounds: Bounds2i,
    ) -> Sampler {
        use crate::samplers as d;
        let seed = self.options.seed;
        let spp_override = self.options.spp;
        let spp = |def: u32| -> u32 {
            spp_override
                .unwrap_or_else(|| params.find_one_int("pixelsamples", def as i32).max(1) as u32)
        };
        // Pixel samplers precompute `spp * dimensions` samples for every pixel: refuse counts
        // that cannot be held rather than abort on allocation.
        let int = |n: &str, def: u32| i64::from(params.find_one_int(n, def as i32).max(1));
        let precomputed = match name {
            "stratified" => Some((
                spp_override.map_or_else(
                    || {
                        int("xsamples", d::STRATIFIED_DEFAULT_X_SAMPLES)
                            * int("ysamples", d::STRATIFIED_DEFAULT_Y_SAMPLES)
                    },
                    i64::from,
                ),
                int("dimensions", d::STRATIFIED_DEFAULT_DIMENSIONS),
            )),
            "lowdiscrepancy" | "02sequence" => Some((
                i64::from(spp(d::ZERO_TWO_DEFAULT_PIXEL_SAMPLES)),
                int("dimensions", d::ZERO_TWO_DEFAULT_DIMENSIONS),
            )),
            "maxmindist" => Some((
                i64::from(spp(d::MAX_MIN_DIST_DEFAULT_PIXEL_SAMPLES)),
                int("dimensions", d::MAX_MIN_DIST_DEFAULT_DIMENSIONS),
            )),
            _ => None,
        };
        if let Some((n, dims)) = precomputed {
            // (Rounding up to a power of two at most doubles the count.)
            if n.saturating_mul(dims) > MAX_PRECOMPUTED_SAMPLES {
                self.error(
                    loc,
                    format!(
                        "sampler \"{name}\" with {n} samples per pixel in {dims} dimensions needs more memory than pbrt-rs allows (at most {MAX_PRECOMPUTED_SAMPLES} samples times dimensions); use \"halton\", \"sobol\" or \"random\" for very high sample counts"
                    ),
                );
                return Sampler::random(1, seed);
            }
        }
        let (sampler, warning) = match name {
            "halton" => {
                let center = params
                    .find_one_bool("samplepixelcenter", d::HALTON_DEFAULT_SAMPLE_PIXEL_CENTER);
                Sampler::halton(
                    spp(d::HALTON_DEFAULT_PIXEL_SAMPLES),
                    bounds.min,
                    bounds.max,
                    center,
                    seed,
                )
            }
            "sobol" => Sampler::sobol(
                spp(d::SOBOL_DEFAULT_PIXEL_SAMPLES),
                bounds.min,
                bounds.max,
                seed,
            ),
            "random" => (
                Sampler::random(spp(d::RANDOM_DEFAULT_PIXEL_SAMPLES), seed),
                None,
            ),
            "lowdiscrepancy" | "02sequence" => {
                let dims = params
                    .find_one_int("dimensions", d::ZERO_TWO_DEFAULT_DIMENSIONS as i32)
                    .max(1) as u32;
                Sampler::zero_two(spp(d::ZERO_TWO_DEFAULT_PIXEL_SAMPLES), dims, seed)
            }
            "maxmindist" => {
                let dims = params
                    .find_one_int("dimensions", d::MAX_MIN_DIST_DEFAULT_DIMENSIONS as i32)
                    .max(1) as u32;
                Sampler::max_min_dist(spp(d::MAX_MIN_DIST_DEFAULT_PIXEL_SAMPLES), dims, seed)
            }
            "stratified" => {
                let jitter = params.find_one_bool("jitter", d::STRATIFIED_DEFAULT_JITTER);
                let mut xs = params
                    .find_one_int("xsamples", d::STRATIFIED_DEFAULT_X_SAMPLES as i32)
                    .max(1) as u32;
                let mut ys = params
                    .find_one_int("ysamples", d::STRATIFIED_DEFAULT_Y_SAMPLES as i32)
                    .max(1) as u32;
                let dims = params
                    .find_one_int("dimensions", d::STRATIFIED_DEFAULT_DIMENSIONS as i32)
                    .max(1) as u32;
                let mut warning = None;
                if let Some(n) = spp_override {
                    let side = (n as f32).sqrt().round().max(1.0) as u32;
                    if side * side != n {
                        warning = Some(format!(
                            "--spp {n} is not a square; the stratified sampler takes {side}x{side}"
                        ));
                    }
                    xs = side;
                    ys = side;
                }
                (Sampler::stratified(xs, ys, jitter, dims, seed), warning)
            }
            _ => {
                self.warn(loc, format!("sampler \"{name}\" unknown; using \"halton\""));
                Sampler::halton(
                    spp(d::HALTON_DEFAULT_PIXEL_SAMPLES),
                    bounds.min,
                    bounds.max,
                    false,
                    seed,
                )
            }
        };
        if let Some(w) = warning {
            self.warn(loc, w);
        }
        sampler
    }

    fn make_whitted(
        &mut self,
        params: &ParamSet,
        loc: &Loc,
        sample_bounds: Bounds2i,
    ) -> WhittedSettings {
        let mut max_depth = params.find_one_int("maxdepth", 5);
        if max_depth > MAX_DEPTH {
            self.warn(
                loc,
                format!(
                    "\"maxdepth\" {max_depth} is more than pbrt-rs supports; using {MAX_DEPTH}"
                ),
            );
            max_depth = MAX_DEPTH;
        }
        let mut pixel_bounds = sample_bounds;
        if let Some(pb) = params.find_ints("pixelbounds") {
            if pb.len() == 4 {
                pixel_bounds = pixel_bounds.intersect(&Bounds2i {
                    min: IVec2::new(pb[0], pb[2]),
                    max: IVec2::new(pb[1], pb[3]),
                });
                if pixel_bounds.area() <= 0 {
                    self.error(loc, "Degenerate \"pixelbounds\" specified.");
                }
            } else {
                self.error(
                    loc,
                    format!(
                        "Expected four values for \"pixelbounds\" parameter. Got {}.",
                        pb.len()
                    ),
                );
            }
        }
        WhittedSettings {
            max_depth,
            pixel_bounds,
        }
    }

    /// pbrt-v3 `MakeShapes`: the shapes a `Shape` directive makes, or an error to report.
    fn make_shapes(&mut self, name: &str, params: &ParamSet, loc: &Loc) -> Vec<Shape> {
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
                    return Vec::new();
                }
                vec![Shape::Sphere(Arc::new(Sphere::new(
                    &o2w, reverse, radius, z_min, z_max, phi_max,
                )))]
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
                    return Vec::new();
                }
                vec![Shape::Disk(Arc::new(Disk::new(
                    &o2w, reverse, height, radius, inner, phi_max,
                )))]
            }
            "trianglemesh" => match self.triangle_mesh_from_params(params, loc) {
                Some((indices, p, n, s, uv)) => {
                    self.mesh_shapes(&o2w, reverse, indices, p, n, s, uv, loc)
                }
                None => Vec::new(),
            },
            "plymesh" | "objmesh" => {
                let filename = params.find_one_string("filename", "");
                if filename.is_empty() {
                    self.error(
                        loc,
                        format!("\"string filename\" is required for \"{name}\""),
                    );
                    return Vec::new();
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
                        Vec::new()
                    }
                }
            }
            "cylinder" | "cone" | "paraboloid" | "hyperboloid" | "curve" | "loopsubdiv"
            | "nurbs" | "heightfield" => {
                self.warn(
                    loc,
                    format!("shape \"{name}\" is not supported by pbrt-rs; skipping it"),
                );
                Vec::new()
            }
            _ => {
                self.warn(loc, format!("Shape \"{name}\" unknown."));
                Vec::new()
            }
        }
    }

    #[allow(clippy::type_complexity)]
    fn triangle_mesh_from_params(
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
    fn mesh_shapes(
        &mut self,
        o2w: &Transform,
        reverse: bool,
        indices: Vec<u32>,
        p: Vec<Vec3>,
        n: Option<Vec<Vec3>>,
        s: Option<Vec<Vec3>>,
        uv: Option<Vec<Vec2>>,
        loc: &Loc,
    ) -> Vec<Shape> {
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
        let mesh = Arc::new(TriangleMesh::new(o2w, reverse, indices, p, n, s, uv));
        (0..mesh.triangle_count() as u32)
            .map(|index| {
                Shape::Triangle(Triangle {
                    mesh: mesh.clone(),
                    index,
                })
            })
            .collect()
    }

    /// The material for a shape: the current one, or a copy with the shape's own parameters
    /// taking precedence when the shape carries material parameters (pbrt-v3
    /// `GetMaterialForShape`).
    fn material_for_shape(&mut self, shape_params: &ParamSet) -> u32 {
        let current = self.gs.material.clone();
        if current.index == NO_MATERIAL || !shape_may_override_material(shape_params) {
            return current.index;
        }
        let mut diags = Vec::new();
        let m = make_material(
            &current.name,
            Some(shape_params),
            &current.params,
            &self.gs.textures,
            None,
            &mut diags,
        );
        for d in diags {
            self.report(d);
        }
        match m {
            Some(m) => {
                self.materials.push(m);
                (self.materials.len() - 1) as u32
            }
            None => NO_MATERIAL,
        }
    }

    fn new_material(&mut self, name: &str, params: &ParamSet, loc: &Loc) -> u32 {
        let mut diags = Vec::new();
        let m = make_material(name, None, params, &self.gs.textures, Some(loc), &mut diags);
        for d in diags {
            self.report(d);
        }
        match m {
            Some(m) => {
                self.materials.push(m);
                (self.materials.len() - 1) as u32
            }
            None => NO_MATERIAL,
        }
    }

    fn add_primitives(&mut self, prims: Vec<Primitive>, lights: Vec<Light>, loc: &Loc) {
        if let Some((_, inst)) = &mut self.current_instance {
            inst.extend(prims);
            if !lights.is_empty() {
                self.warn(loc, "Area lights not supported with object instancing");
            }
            return;
        }
        self.primitives.extend(prims);
        self.lights.extend(lights);
    }
}

/// Whether shape parameters might set material parameters (pbrt-v3 checks for textures and
/// spectrum/float values other than the shape's own).
fn shape_may_override_material(params: &ParamSet) -> bool {
    use pbrt_parser::ParamType as T;
    params.iter().any(|p| {
        matches!(
            p.value.param_type(),
            T::Texture | T::Rgb | T::Xyz | T::Blackbody | T::Spectrum
        ) || (p.value.param_type() == T::Float && !SHAPE_FLOAT_PARAMS.contains(&p.name.as_str()))
    })
}

const SHAPE_FLOAT_PARAMS: &[&str] = &[
    "radius",
    "zmin",
    "zmax",
    "phimax",
    "height",
    "innerradius",
    "alpha",
    "shadowalpha",
    "uv",
    "st",
    "edgelength",
];

/// Converts a parsed spectrum to RGB, as pbrt-v3's `RGBSpectrum` would hold it.
#[must_use]
pub fn spectrum_to_rgb(v: &SpectrumValue) -> Spectrum {
    match v {
        SpectrumValue::Rgb(c) => Vec3::from_array(*c),
        SpectrumValue::Xyz(c) => spectrum::xyz_to_rgb(*c),
        SpectrumValue::Blackbody { temperature, scale } => {
            spectrum::blackbody_rgb(*temperature) * *scale
        }
        SpectrumValue::Samples(s) => spectrum::sampled_to_rgb(s),
    }
}

/// pbrt-v3's `TextureParams`: material parameters looked up first in the shape's parameters,
/// then the material's, through named textures where a `texture` parameter names one.
struct MaterialParams<'a> {
    geom: Option<&'a ParamSet>,
    mat: &'a ParamSet,
    textures: &'a Textures,
    diags: &'a mut Vec<Diagnostic>,
}

impl MaterialParams<'_> {
    fn texture_name(&self, name: &str) -> Option<(String, Loc)> {
        let find = |ps: &ParamSet| {
            ps.find_texture(name)
                .map(|t| (t, ps.loc_of(name).cloned().unwrap_or_else(Loc::unknown)))
        };
        self.geom.and_then(find).or_else(|| find(self.mat))
    }

    fn spectrum(&mut self, name: &str, default: Spectrum) -> Spectrum {
        if let Some((tex, loc)) = self.texture_name(name) {
            match self.textures.spectrum.get(&tex) {
                Some(Some(v)) => return *v,
                Some(None) => return default,
                None => self.diags.push(Diagnostic::error(
                    &loc,
                    format!(
                        "Couldn't find spectrum texture named \"{tex}\" for parameter \"{name}\""
                    ),
                )),
            }
        }
        let v = self
            .mat
            .find_one_spectrum(name)
            .map_or(default, |s| spectrum_to_rgb(&s));
        self.geom
            .and_then(|g| g.find_one_spectrum(name))
            .map_or(v, |s| spectrum_to_rgb(&s))
    }

    fn float(&mut self, name: &str, default: f32) -> f32 {
        if let Some((tex, loc)) = self.texture_name(name) {
            match self.textures.float.get(&tex) {
                Some(Some(v)) => return *v,
                Some(None) => return default,
                None => self.diags.push(Diagnostic::error(
                    &loc,
                    format!("Couldn't find float texture named \"{tex}\" for parameter \"{name}\""),
                )),
            }
        }
        let v = self.mat.find_one_float(name, default);
        self.geom.map_or(v, |g| g.find_one_float(name, v))
    }
}

/// pbrt-v3 `MakeMaterial`: `None` for `""`/`"none"`/`"interface"` (no surface scattering).
///
/// `directive` is the location of the `Material`/`MakeNamedMaterial` directive: warnings about
/// the material itself (unknown type, unused parameters) are reported there. It is `None` when a
/// shape's parameters re-create an already reported material, so they are not reported twice.
fn make_material(
    name: &str,
    geom: Option<&ParamSet>,
    mat: &ParamSet,
    textures: &Textures,
    directive: Option<&Loc>,
    diags: &mut Vec<Diagnostic>,
) -> Option<Material> {
    // Warnings about the material itself, kept only when `directive` is given.
    let mut name_diags = Vec::new();
    let directive_loc = directive.cloned().unwrap_or_else(Loc::unknown);
    let mut mp = MaterialParams {
        geom,
        mat,
        textures,
        diags,
    };
    let material = match name {
        "" | "none" | "interface" => return None,
        "matte" => Material::Matte {
            kd: mp.spectrum("Kd", Vec3::splat(0.5)),
            sigma: mp.float("sigma", 0.0),
        },
        "mirror" => Material::Mirror {
            kr: mp.spectrum("Kr", Vec3::splat(0.9)),
        },
        "glass" => {
            let kr = mp.spectrum("Kr", Vec3::ONE);
            let kt = mp.spectrum("Kt", Vec3::ONE);
            let eta = if mat.find_floats("eta").is_some()
                || geom.is_some_and(|g| g.find_floats("eta").is_some())
            {
                mp.float("eta", 1.5)
            } else {
                mp.float("index", 1.5)
            };
            let urough = mp.float("uroughness", 0.0);
            let vrough = mp.float("vroughness", 0.0);
            if urough != 0.0 || vrough != 0.0 {
                let loc = mat
                    .loc_of("uroughness")
                    .or_else(|| mat.loc_of("vroughness"))
                    .cloned()
                    .unwrap_or_else(Loc::unknown);
                name_diags.push(Diagnostic::warning(
                    &loc,
                    "rough glass is not supported; rendering it as smooth glass",
                ));
            }
            let _ = mp.float("roughness", 0.0);
            let _ = mat.find_one_bool("remaproughness", true);
            Material::Glass { kr, kt, eta }
        }
        "plastic" | "metal" | "uber" | "substrate" | "translucent" | "disney" | "hair"
        | "fourier" | "kdsubsurface" | "subsurface" | "mix" => {
            name_diags.push(Diagnostic::warning(
                &directive_loc,
                format!("material \"{name}\" is not supported by pbrt-rs; using \"matte\" with its \"Kd\""),
            ));
            for p in mat.iter() {
                p.mark_used();
            }
            Material::Matte {
                kd: mp.spectrum("Kd", Vec3::splat(0.5)),
                sigma: 0.0,
            }
        }
        _ => {
            name_diags.push(Diagnostic::warning(
                &directive_loc,
                format!("Material \"{name}\" unknown. Using \"matte\"."),
            ));
            Material::Matte {
                kd: mp.spectrum("Kd", Vec3::splat(0.5)),
                sigma: mp.float("sigma", 0.0),
            }
        }
    };
    let _ = mat.find_texture("bumpmap");
    if directive.is_some() {
        diags.extend(name_diags);
        diags.extend(mat.report_unused());
    }
    Some(material)
}

/// pbrt-v3's filter creation: `Ok(None)` for an unknown name, `Err` for unusable widths.
fn make_filter(name: &str, params: &ParamSet) -> Result<Option<Filter>, String> {
    use crate::filters::defaults as d;
    let radius = |def: f32| {
        Vec2::new(
            params.find_one_float("xwidth", def),
            params.find_one_float("ywidth", def),
        )
    };
    let filter = match name {
        "box" => Filter::boxed(radius(d::BOX_RADIUS)),
        "gaussian" => Filter::gaussian(
            radius(d::GAUSSIAN_RADIUS),
            params.find_one_float("alpha", d::GAUSSIAN_ALPHA),
        ),
        "triangle" => Filter::triangle(radius(d::TRIANGLE_RADIUS)),
        "mitchell" => Filter::mitchell(
            radius(d::MITCHELL_RADIUS),
            params.find_one_float("B", d::MITCHELL_B),
            params.find_one_float("C", d::MITCHELL_C),
        ),
        "sinc" => Filter::sinc(
            radius(d::SINC_RADIUS),
            params.find_one_float("tau", d::SINC_TAU),
        ),
        _ => return Ok(None),
    };
    crate::filters::validate_radius(filter.radius())
        .map_err(|e| format!("PixelFilter \"{name}\": {e}"))?;
    Ok(Some(filter))
}

fn to_vec3s(v: &[f32]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

fn to_vec2s(v: &[f32]) -> Vec<Vec2> {
    v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()
}

/// Applies an instance transform to a shape defined inside `ObjectBegin`/`ObjectEnd`.
fn transform_shape(
    shape: &Shape,
    t: &Transform,
    meshes: &mut HashMap<*const TriangleMesh, Arc<TriangleMesh>>,
) -> Shape {
    match shape {
        Shape::Triangle(tri) => {
            let mesh = meshes
                .entry(Arc::as_ptr(&tri.mesh))
                .or_insert_with(|| {
                    let m = &tri.mesh;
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
                        transform_swaps_handedness: m.transform_swaps_handedness
                            ^ t.swaps_handedness(),
                    })
                })
                .clone();
            Shape::Triangle(Triangle {
                mesh,
                index: tri.index,
            })
        }
        Shape::Sphere(s) => {
            let o2w = *t * s.object_to_world;
            let mut n = (**s).clone();
            n.object_to_world = o2w;
            n.world_to_object = o2w.inverse();
            n.transform_swaps_handedness = o2w.swaps_handedness();
            Shape::Sphere(Arc::new(n))
        }
        Shape::Disk(d) => {
            let o2w = *t * d.object_to_world;
            let mut n = (**d).clone();
            n.object_to_world = o2w;
            n.world_to_object = o2w.inverse();
            n.transform_swaps_handedness = o2w.swaps_handedness();
            Shape::Disk(Arc::new(n))
        }
    }
}

fn arr3(v: [f32; 3]) -> Vec3 {
    Vec3::from_array(v)
}

impl ParserTarget for SceneBuilder {
    fn identity(&mut self, _loc: &Loc) {
        self.apply(|_| Transform::IDENTITY);
    }

    fn translate(&mut self, d: [f32; 3], loc: &Loc) {
        self.concat(Some(Transform::translate(arr3(d))), "Translate", loc);
    }

    fn scale(&mut self, s: [f32; 3], loc: &Loc) {
        self.concat(Some(Transform::scale(arr3(s))), "Scale", loc);
    }

    fn rotate(&mut self, angle_deg: f32, axis: [f32; 3], loc: &Loc) {
        let axis = arr3(axis);
        let t = (axis.length_squared() > 0.0).then(|| Transform::rotate(angle_deg, axis));
        self.concat(t, "Rotate", loc);
    }

    fn look_at(&mut self, eye: [f32; 3], look: [f32; 3], up: [f32; 3], loc: &Loc) {
        match Transform::look_at(arr3(eye), arr3(look), arr3(up)) {
            Some(t) => self.apply(|c| *c * t),
            None => self.warn(
                loc,
                "\"up\" vector and viewing direction passed to LookAt are pointing in the same direction; using the identity transformation",
            ),
        }
    }

    fn concat_transform(&mut self, m: [f32; 16], loc: &Loc) {
        // pbrt's 16 numbers are the matrix's columns (it transposes them on reading).
        self.concat(
            Transform::try_from_matrix(Mat4::from_cols_array(&m)),
            "ConcatTransform",
            loc,
        );
    }

    fn transform(&mut self, m: [f32; 16], loc: &Loc) {
        match Transform::try_from_matrix(Mat4::from_cols_array(&m)) {
            Some(t) => self.apply(|_| t),
            None => self.warn(loc, "Transform gives a singular matrix; ignoring it"),
        }
    }

    fn coordinate_system(&mut self, name: &str, _loc: &Loc) {
        self.named_coordinate_systems
            .insert(name.to_string(), self.ctm);
    }

    fn coord_sys_transform(&mut self, name: &str, loc: &Loc) {
        match self.named_coordinate_systems.get(name) {
            Some(t) => self.ctm = *t,
            None => self.warn(
                loc,
                format!("Couldn't find named coordinate system \"{name}\""),
            ),
        }
    }

    fn active_transform(&mut self, which: ActiveTransform, _loc: &Loc) {
        self.active = match which {
            ActiveTransform::All => [true, true],
            ActiveTransform::StartTime => [true, false],
            ActiveTransform::EndTime => [false, true],
        };
    }

    fn transform_times(&mut self, _start: f32, _end: f32, _loc: &Loc) {}

    fn reverse_orientation(&mut self, _loc: &Loc) {
        self.gs.reverse_orientation = !self.gs.reverse_orientation;
    }

    fn camera(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        let world_from_camera = [self.ctm[0].inverse(), self.ctm[1].inverse()];
        self.named_coordinate_systems
            .insert("camera".into(), world_from_camera);
        self.camera = Some((name.to_string(), params, loc.clone(), self.ctm));
    }

    fn sampler(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        self.sampler = Some((name.to_string(), params, loc.clone()));
    }

    fn film(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        self.film = Some((name.to_string(), params, loc.clone()));
    }

    fn pixel_filter(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        self.filter = Some((name.to_string(), params, loc.clone()));
    }

    fn integrator(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        self.integrator = Some((name.to_string(), params, loc.clone()));
    }

    fn accelerator(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        if name != "bvh" {
            self.warn(
                loc,
                format!("accelerator \"{name}\" is not supported; using \"bvh\""),
            );
        }
        let _ = params.find_one_int("maxnodeprims", 4);
        let _ = params.find_one_string("splitmethod", "sah");
        if name == "bvh" {
            self.report_unused(&params);
        }
    }

    fn make_named_medium(&mut self, name: &str, _params: ParamSet, loc: &Loc) {
        self.warn(
            loc,
            format!("participating media are not supported; ignoring medium \"{name}\""),
        );
    }

    fn medium_interface(&mut self, _inside: &str, _outside: &str, _loc: &Loc) {}

    fn world_begin(&mut self, _loc: &Loc) {
        self.ctm = [Transform::IDENTITY; 2];
        self.active = [true, true];
        self.named_coordinate_systems
            .insert("world".into(), self.ctm);
    }

    fn world_end(&mut self, loc: &Loc) {
        // The parser reports AttributeBegins left open (with their location).
        if self.current_instance.is_some() {
            self.warn(loc, "ObjectBegin without a matching ObjectEnd");
            self.current_instance = None;
        }
        self.world_ended = true;
    }

    fn attribute_begin(&mut self, loc: &Loc) {
        self.stack
            .push((self.gs.clone(), self.ctm, self.active, loc.clone()));
    }

    fn attribute_end(&mut self, _loc: &Loc) {
        // The parser reports unmatched AttributeEnds.
        if let Some((gs, ctm, active, _)) = self.stack.pop() {
            self.gs = gs;
            self.ctm = ctm;
            self.active = active;
        }
    }

    fn transform_begin(&mut self, _loc: &Loc) {
        self.transform_stack.push((self.ctm, self.active));
    }

    fn transform_end(&mut self, _loc: &Loc) {
        if let Some((ctm, active)) = self.transform_stack.pop() {
            self.ctm = ctm;
            self.active = active;
        }
    }

    fn shape(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        let shapes = self.make_shapes(name, &params, loc);
        if shapes.is_empty() {
            self.report_unused(&params);
            return;
        }
        let material = self.material_for_shape(&params);
        self.report_unused(&params);
        let mut prims = Vec::with_capacity(shapes.len());
        let mut lights = Vec::new();
        let area = self.gs.area_light.clone();
        for shape in shapes {
            let mut area_light = None;
            if let Some((aname, aparams, aloc)) = &area {
                if let Some(light) =
                    self.make_area_light(aname, aparams, aloc, &shape, lights.is_empty())
                {
                    area_light = Some((self.lights.len() + lights.len()) as u32);
                    lights.push(light);
                }
            }
            prims.push(Primitive {
                shape,
                material,
                area_light,
            });
        }
        self.add_primitives(prims, lights, loc);
    }

    fn material(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        let index = self.new_material(name, &params, loc);
        self.gs.material = MaterialInstance {
            name: name.to_string(),
            params: Rc::new(params),
            index,
        };
    }

    fn make_named_material(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        let ty = params.find_one_string("type", "");
        if ty.is_empty() {
            self.error(
                loc,
                "No parameter string \"type\" found in MakeNamedMaterial",
            );
        }
        let index = self.new_material(&ty, &params, loc);
        if self.gs.named_materials.contains_key(name) {
            self.warn(loc, format!("Named material \"{name}\" redefined."));
        }
        let inst = MaterialInstance {
            name: ty,
            params: Rc::new(params),
            index,
        };
        Arc::make_mut(&mut self.gs.named_materials).insert(name.to_string(), inst);
    }

    fn named_material(&mut self, name: &str, loc: &Loc) {
        match self.gs.named_materials.get(name) {
            Some(m) => self.gs.material = m.clone(),
            None => self.warn(
                loc,
                format!("named material \"{name}\" not defined; keeping the current material"),
            ),
        }
    }

    fn texture(&mut self, name: &str, ty: &str, class: &str, params: ParamSet, loc: &Loc) {
        let supported = class == "constant";
        if !supported {
            self.warn(
                loc,
                format!("texture class \"{class}\" is not supported; parameters using \"{name}\" get their default value"),
            );
            for p in params.iter() {
                p.mark_used();
            }
        }
        let textures = Arc::make_mut(&mut self.gs.textures);
        match ty {
            "float" => {
                let v = supported.then(|| params.find_one_float("value", 1.0));
                if textures.float.insert(name.to_string(), v).is_some() {
                    self.warn(loc, format!("Texture \"{name}\" being redefined"));
                }
            }
            "color" | "spectrum" => {
                let v = supported.then(|| {
                    params
                        .find_one_spectrum("value")
                        .map_or(Vec3::ONE, |s| spectrum_to_rgb(&s))
                });
                if textures.spectrum.insert(name.to_string(), v).is_some() {
                    self.warn(loc, format!("Texture \"{name}\" being redefined"));
                }
            }
            _ => self.error(loc, format!("Texture type \"{ty}\" unknown.")),
        }
        self.report_unused(&params);
    }

    fn light_source(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        let light_to_world = self.object_to_world(loc);
        let spectrum = |n: &str, def: Spectrum| {
            params
                .find_one_spectrum(n)
                .map_or(def, |s| spectrum_to_rgb(&s))
        };
        let scale = spectrum("scale", Vec3::ONE);
        let light = match name {
            "point" => {
                let i = spectrum("I", Vec3::ONE);
                let from = arr3(params.find_one_point3("from", [0.0; 3]));
                Some(Light::Point(PointLight::new(
                    &(Transform::translate(from) * light_to_world),
                    i * scale,
                )))
            }
            "spot" => {
                let i = spectrum("I", Vec3::ONE);
                let cone = params.find_one_float("coneangle", 30.0);
                let delta = params.find_one_float("conedeltaangle", 5.0);
                let from = arr3(params.find_one_point3("from", [0.0; 3]));
                let to = arr3(params.find_one_point3("to", [0.0, 0.0, 1.0]));
                if (to - from).length_squared() == 0.0 {
                    self.warn(
                        loc,
                        "spot light \"from\" and \"to\" are the same point; skipping the light",
                    );
                    None
                } else {
                    Some(Light::Spot(SpotLight::new(
                        &light_to_world,
                        i * scale,
                        from,
                        to,
                        cone,
                        delta,
                    )))
                }
            }
            "distant" => {
                let l = spectrum("L", Vec3::ONE);
                let from = arr3(params.find_one_point3("from", [0.0; 3]));
                let to = arr3(params.find_one_point3("to", [0.0, 0.0, 1.0]));
                if (from - to).length_squared() == 0.0 {
                    self.warn(
                        loc,
                        "distant light \"from\" and \"to\" are the same point; skipping the light",
                    );
                    None
                } else {
                    Some(Light::Distant(DistantLight::new(
                        &light_to_world,
                        l * scale,
                        from - to,
                    )))
                }
            }
            "goniometric" | "projection" | "infinite" | "exinfinite" => {
                self.warn(
                    loc,
                    format!("light \"{name}\" is not supported by pbrt-rs; skipping it"),
                );
                for p in params.iter() {
                    p.mark_used();
                }
                None
            }
            _ => {
                self.error(loc, format!("LightSource: light type \"{name}\" unknown."));
                None
            }
        };
        self.report_unused(&params);
        if let Some(light) = light {
            if spectrum::is_black(light.power()) {
                self.warn(loc, "light has zero power");
            }
            if self.current_instance.is_some() {
                self.warn(
                    loc,
                    "LightSource inside an object definition is added to the world",
                );
            }
            self.lights.push(light);
        }
    }

    fn area_light_source(&mut self, name: &str, params: ParamSet, loc: &Loc) {
        self.gs.area_light = Some((name.to_string(), Rc::new(params), loc.clone()));
    }

    fn object_begin(&mut self, name: &str, loc: &Loc) {
        self.attribute_begin(loc);
        if self.current_instance.is_some() {
            self.error(loc, "ObjectBegin called inside of instance definition");
        }
        self.current_instance = Some((name.to_string(), Vec::new()));
    }

    fn object_end(&mut self, loc: &Loc) {
        match self.current_instance.take() {
            Some((name, prims)) => {
                self.instances.insert(name, prims);
            }
            None => self.error(loc, "ObjectEnd called outside of instance definition"),
        }
        self.attribute_end(loc);
    }

    fn object_instance(&mut self, name: &str, loc: &Loc) {
        if self.current_instance.is_some() {
            self.error(
                loc,
                "ObjectInstance can't be called inside instance definition",
            );
            return;
        }
        let t = self.object_to_world(loc);
        let Some(prims) = self.instances.get(name) else {
            self.error(loc, format!("Unable to find instance named \"{name}\""));
            return;
        };
        // Instances are flattened: their shapes are copied with the instance transform applied.
        let mut meshes = HashMap::new();
        let copies: Vec<Primitive> = prims
            .iter()
            .map(|p| Primitive {
                shape: transform_shape(&p.shape, &t, &mut meshes),
                material: p.material,
                area_light: None,
            })
            .collect();
        self.primitives.extend(copies);
    }

    fn warning(&mut self, d: Diagnostic) {
        self.report(d);
    }
}

impl SceneBuilder {
    /// pbrt-v3 `MakeAreaLight` for one shape; reports unused parameters once per directive.
    fn make_area_light(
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
        if first && light.area == 0.0 {
            self.warn(loc, "area light shape has zero area");
        }
        Some(Light::DiffuseArea(light))
    }
}

/// Parses `path` and builds the render it describes.
///
/// # Errors
/// The diagnostics, including at least one error, when the scene cannot be rendered.
pub fn load_scene(
    path: &std::path::Path,
    options: Options,
) -> Result<(RenderSetup, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut builder = SceneBuilder::new(options);
    if let Err(e) = pbrt_parser::parse_file(path, &mut builder) {
        builder.report(e);
        return Err(builder.diagnostics);
    }
    builder.finish()
}

/// As [`load_scene`], from scene text (for tests).
///
/// # Errors
/// As [`load_scene`].
pub fn load_scene_str(
    text: &str,
    name: &str,
    options: Options,
) -> Result<(RenderSetup, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut builder = SceneBuilder::new(options);
    if let Err(e) = pbrt_parser::parse_str(text, name, &mut builder) {
        builder.report(e);
        return Err(builder.diagnostics);
    }
    builder.finish()
}
