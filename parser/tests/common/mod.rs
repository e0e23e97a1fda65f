//! Shared helpers: a target that records `--cat` text and warnings.

#![allow(dead_code)]

use pbrt_parser::{parse_str, CatWriter, Diagnostic, Loc, ParamSet, ParserTarget};

/// Prints directives like [`CatWriter`] and keeps the warnings.
#[derive(Default)]
pub struct Recorder {
    pub cat: CatWriter,
    pub warnings: Vec<Diagnostic>,
    /// Parameters of every Shape, in order.
    pub shapes: Vec<ParamSet>,
}

macro_rules! forward {
    ($($f:ident($($a:ident: $t:ty),*);)*) => {
        $(fn $f(&mut self, $($a: $t,)* loc: &Loc) { self.cat.$f($($a,)* loc) })*
    };
}

impl ParserTarget for Recorder {
    forward! {
        identity(); translate(d: [f32; 3]); scale(s: [f32; 3]); rotate(a: f32, axis: [f32; 3]);
        look_at(e: [f32; 3], l: [f32; 3], u: [f32; 3]); concat_transform(m: [f32; 16]);
        transform(m: [f32; 16]); coordinate_system(n: &str); coord_sys_transform(n: &str);
        active_transform(w: pbrt_parser::ActiveTransform); transform_times(s: f32, e: f32);
        reverse_orientation(); camera(n: &str, p: ParamSet); sampler(n: &str, p: ParamSet);
        film(n: &str, p: ParamSet); pixel_filter(n: &str, p: ParamSet); integrator(n: &str, p: ParamSet);
        accelerator(n: &str, p: ParamSet); make_named_medium(n: &str, p: ParamSet);
        medium_interface(i: &str, o: &str); world_begin(); world_end(); attribute_begin();
        attribute_end(); transform_begin(); transform_end();
        material(n: &str, p: ParamSet); make_named_material(n: &str, p: ParamSet);
        named_material(n: &str); texture(n: &str, ty: &str, c: &str, p: ParamSet);
        light_source(n: &str, p: ParamSet); area_light_source(n: &str, p: ParamSet);
        object_begin(n: &str); object_end(); object_instance(n: &str);
    }
    fn shape(&mut self, n: &str, p: ParamSet, loc: &Loc) {
        self.shapes.push(p.clone());
        self.cat.shape(n, p, loc);
    }
    fn warning(&mut self, d: Diagnostic) {
        self.warnings.push(d);
    }
}

/// Parses `text` as "test.pbrt": the result, the cat text, the warnings as strings.
pub fn run(text: &str) -> (Result<(), String>, String, Vec<String>) {
    let mut r = Recorder::default();
    let res = parse_str(text, "test.pbrt", &mut r).map_err(|e| e.to_string());
    let warnings = r.warnings.iter().map(ToString::to_string).collect();
    (res, r.cat.finish(), warnings)
}

/// The error message text for `text`, which must fail.
pub fn error(text: &str) -> String {
    match run(text).0 {
        Err(e) => e,
        Ok(()) => panic!("expected an error for {text:?}"),
    }
}

/// The parameters of the first Shape in `text` (which must parse) and the warnings.
pub fn shape_params(text: &str) -> (ParamSet, Vec<String>) {
    let mut r = Recorder::default();
    if let Err(e) = parse_str(text, "test.pbrt", &mut r) {
        panic!("{e}");
    }
    let warnings = r.warnings.iter().map(ToString::to_string).collect();
    (r.shapes.into_iter().next().expect("a Shape"), warnings)
}
