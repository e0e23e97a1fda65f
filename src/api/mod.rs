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

mod materials;
mod render_options;
mod shapes;

use materials::make_material;
pub use materials::spectrum_to_rgb;
use shapes::{transform_mesh, transform_shape, Made};

use std::collections::HashMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;

use glam::{IVec2, Mat4, Vec2, Vec3};
use pbrt_parser::{
    ActiveTransform, Diagnostic, Loc, ParamSet, ParserTarget, Severity, SpectrumValue,
};

use crate::bvh::{MeshPrimitive, Primitive, NO_MATERIAL};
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
    /// A `Sampler` directive, in scene syntax, that replaces the scene's, e.g.
    /// `Sampler "halton" "integer pixelsamples" [1024]` (how the reference manifest's sampler
    /// column says pbrt-v3 rendered a scene); `spp` still applies on top of it.
    pub sampler: Option<String>,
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
    primitives: Geometry,
    lights: Vec<Light>,
    instances: HashMap<String, Geometry>,
    current_instance: Option<(String, Geometry)>,
    world_ended: bool,
    animated_warned: bool,
}

/// The primitives a scene or an object instance collects: shapes one by one, and whole
/// meshes without area lights.
#[derive(Default)]
struct Geometry {
    prims: Vec<Primitive>,
    meshes: Vec<MeshPrimitive>,
}

impl Geometry {
    fn extend(&mut self, other: Geometry) {
        self.prims.extend(other.prims);
        self.meshes.extend(other.meshes);
    }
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
            primitives: Geometry::default(),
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

    /// The `Sampler` directive of [`Options::sampler`], read by a builder of its own; its
    /// diagnostics are reported here (named "sampler override" for their location).
    fn sampler_override(&mut self, text: &str) -> Option<(String, ParamSet, Loc)> {
        const NAME: &str = "sampler override";
        let mut reader = SceneBuilder::new(Options::default());
        let parsed = pbrt_parser::parse_str(text, NAME, &mut reader);
        let mut diagnostics = std::mem::take(&mut reader.diagnostics);
        if let Err(e) = parsed {
            diagnostics.push(e);
        }
        let failed = diagnostics.iter().any(|d| d.severity == Severity::Error);
        for d in diagnostics {
            self.report(d);
        }
        if failed {
            return None;
        }
        if reader.sampler.is_none() {
            self.error(
                &Loc::unknown(),
                format!("{NAME} has no Sampler directive: `{text}`"),
            );
        }
        reader.sampler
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

    fn add_primitives(&mut self, prims: Geometry, lights: Vec<Light>, loc: &Loc) {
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
        let area = self.gs.area_light.clone();
        if let (Made::Mesh(mesh), None) = (&shapes, &area) {
            // No area lights: the mesh's triangles need no primitive each
            let meshes = vec![MeshPrimitive {
                mesh: mesh.clone(),
                material,
            }];
            let geometry = Geometry {
                prims: Vec::new(),
                meshes,
            };
            self.add_primitives(geometry, Vec::new(), loc);
            return;
        }
        let shapes = shapes.into_shapes();
        let mut prims = Vec::with_capacity(shapes.len());
        let mut lights = Vec::new();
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
        let geometry = Geometry {
            prims,
            meshes: Vec::new(),
        };
        self.add_primitives(geometry, lights, loc);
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
            if light.is_dark() {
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
        self.current_instance = Some((name.to_string(), Geometry::default()));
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
        let Some(instance) = self.instances.get(name) else {
            self.error(loc, format!("Unable to find instance named \"{name}\""));
            return;
        };
        // Instances are flattened: their shapes are copied with the instance transform applied.
        let mut copied = HashMap::new();
        let prims = instance
            .prims
            .iter()
            .map(|p| Primitive {
                shape: transform_shape(&p.shape, &t, &mut copied),
                material: p.material,
                area_light: None,
            })
            .collect();
        let meshes = instance
            .meshes
            .iter()
            .map(|m| MeshPrimitive {
                mesh: transform_mesh(&m.mesh, &t, &mut copied),
                material: m.material,
            })
            .collect();
        self.primitives.extend(Geometry { prims, meshes });
    }

    fn warning(&mut self, d: Diagnostic) {
        self.report(d);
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
