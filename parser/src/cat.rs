//! `--cat`: a [`ParserTarget`] that prints the scene back as normalized
//! pbrt-v3 text, Includes expanded, one directive per line:
//!
//! ```text
//! Shape "sphere" "float radius" [ 1 ]
//! ```
//!
//! Type names are normalized (`color` → `rgb`, `point` → `point3`) and
//! floats are printed so they read back to the same `f32`.

use std::fmt::Write;

use crate::diag::Loc;
use crate::params::{ParamSet, ParamValue};
use crate::target::{ActiveTransform, ParserTarget};

/// Collects the normalized scene text; see the module docs.
/// The deepest nesting `--cat` shows by indentation.
const MAX_INDENT: usize = 16;

#[derive(Default)]
pub struct CatWriter {
    out: String,
    indent: usize,
}

/// A quoted string with pbrt escapes.
fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\r' => q.push_str("\\r"),
            '\t' => q.push_str("\\t"),
            '\u{8}' => q.push_str("\\b"),
            '\u{c}' => q.push_str("\\f"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

fn join<T: std::fmt::Display>(v: impl IntoIterator<Item = T>) -> String {
    let mut s = String::new();
    for x in v {
        // Display for f32 prints the shortest text that reads back exactly.
        let _ = write!(s, "{x} ");
    }
    s
}

impl CatWriter {
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The text written so far.
    #[must_use]
    pub fn finish(self) -> String {
        self.out
    }

    fn line(&mut self, s: &str) {
        // Indentation is capped so that deeply nested blocks cannot make the output grow
        // with the square of the depth.
        for _ in 0..self.indent.min(MAX_INDENT) {
            self.out.push_str("    ");
        }
        self.out.push_str(s);
        self.out.push('\n');
    }

    fn with_params(&mut self, head: String, ps: &ParamSet) {
        let mut s = head;
        for p in ps.iter() {
            let values = match &p.value {
                ParamValue::Integer(v) => join(v),
                ParamValue::Float(v)
                | ParamValue::Point2(v)
                | ParamValue::Vector2(v)
                | ParamValue::Point3(v)
                | ParamValue::Vector3(v)
                | ParamValue::Normal(v)
                | ParamValue::Rgb(v)
                | ParamValue::Xyz(v)
                | ParamValue::Blackbody(v) => join(v),
                ParamValue::Spectrum(v) => join(v.iter().flat_map(|&(l, x)| [l, x])),
                ParamValue::SpectrumFiles(f) => {
                    join(f.iter().map(|f| quote(&f.path.to_string_lossy())))
                }
                ParamValue::Bool(v) => join(v.iter().map(|b| quote(&b.to_string()))),
                ParamValue::String(v) => join(v.iter().map(|s| quote(s))),
                ParamValue::Texture(t) => quote(t) + " ",
            };
            let decl = quote(&format!("{} {}", p.value.param_type().name(), p.name));
            let _ = write!(s, " {decl} [ {values}]");
        }
        self.line(&s);
    }

    fn named(&mut self, directive: &str, name: &str, ps: ParamSet) {
        self.with_params(format!("{directive} {}", quote(name)), &ps);
    }
}

impl ParserTarget for CatWriter {
    fn identity(&mut self, _: &Loc) {
        self.line("Identity");
    }
    fn translate(&mut self, d: [f32; 3], _: &Loc) {
        self.line(&format!("Translate {}", join(d).trim_end()));
    }
    fn scale(&mut self, s: [f32; 3], _: &Loc) {
        self.line(&format!("Scale {}", join(s).trim_end()));
    }
    fn rotate(&mut self, angle_deg: f32, axis: [f32; 3], _: &Loc) {
        self.line(&format!("Rotate {angle_deg} {}", join(axis).trim_end()));
    }
    fn look_at(&mut self, eye: [f32; 3], look: [f32; 3], up: [f32; 3], _: &Loc) {
        let v = join(eye.into_iter().chain(look).chain(up));
        self.line(&format!("LookAt {}", v.trim_end()));
    }
    fn concat_transform(&mut self, m: [f32; 16], _: &Loc) {
        self.line(&format!("ConcatTransform [ {}]", join(m)));
    }
    fn transform(&mut self, m: [f32; 16], _: &Loc) {
        self.line(&format!("Transform [ {}]", join(m)));
    }
    fn coordinate_system(&mut self, name: &str, _: &Loc) {
        self.line(&format!("CoordinateSystem {}", quote(name)));
    }
    fn coord_sys_transform(&mut self, name: &str, _: &Loc) {
        self.line(&format!("CoordSysTransform {}", quote(name)));
    }
    fn active_transform(&mut self, which: ActiveTransform, _: &Loc) {
        let w = match which {
            ActiveTransform::All => "All",
            ActiveTransform::StartTime => "StartTime",
            ActiveTransform::EndTime => "EndTime",
        };
        self.line(&format!("ActiveTransform {w}"));
    }
    fn transform_times(&mut self, start: f32, end: f32, _: &Loc) {
        self.line(&format!("TransformTimes {start} {end}"));
    }
    fn reverse_orientation(&mut self, _: &Loc) {
        self.line("ReverseOrientation");
    }
    fn camera(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Camera", name, params);
    }
    fn sampler(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Sampler", name, params);
    }
    fn film(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Film", name, params);
    }
    fn pixel_filter(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("PixelFilter", name, params);
    }
    fn integrator(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Integrator", name, params);
    }
    fn accelerator(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Accelerator", name, params);
    }
    fn make_named_medium(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("MakeNamedMedium", name, params);
    }
    fn medium_interface(&mut self, inside: &str, outside: &str, _: &Loc) {
        self.line(&format!(
            "MediumInterface {} {}",
            quote(inside),
            quote(outside)
        ));
    }
    fn world_begin(&mut self, _: &Loc) {
        self.line("WorldBegin");
    }
    fn world_end(&mut self, _: &Loc) {
        self.indent = 0;
        self.line("WorldEnd");
    }
    fn attribute_begin(&mut self, _: &Loc) {
        self.line("AttributeBegin");
        self.indent += 1;
    }
    fn attribute_end(&mut self, _: &Loc) {
        self.indent = self.indent.saturating_sub(1);
        self.line("AttributeEnd");
    }
    fn transform_begin(&mut self, _: &Loc) {
        self.line("TransformBegin");
        self.indent += 1;
    }
    fn transform_end(&mut self, _: &Loc) {
        self.indent = self.indent.saturating_sub(1);
        self.line("TransformEnd");
    }
    fn shape(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Shape", name, params);
    }
    fn material(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("Material", name, params);
    }
    fn make_named_material(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("MakeNamedMaterial", name, params);
    }
    fn named_material(&mut self, name: &str, _: &Loc) {
        self.line(&format!("NamedMaterial {}", quote(name)));
    }
    fn texture(&mut self, name: &str, ty: &str, class: &str, params: ParamSet, _: &Loc) {
        let head = format!("Texture {} {} {}", quote(name), quote(ty), quote(class));
        self.with_params(head, &params);
    }
    fn light_source(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("LightSource", name, params);
    }
    fn area_light_source(&mut self, name: &str, params: ParamSet, _: &Loc) {
        self.named("AreaLightSource", name, params);
    }
    fn object_begin(&mut self, name: &str, _: &Loc) {
        self.line(&format!("ObjectBegin {}", quote(name)));
        self.indent += 1;
    }
    fn object_end(&mut self, _: &Loc) {
        self.indent = self.indent.saturating_sub(1);
        self.line("ObjectEnd");
    }
    fn object_instance(&mut self, name: &str, _: &Loc) {
        self.line(&format!("ObjectInstance {}", quote(name)));
    }
}
