//! Fuzzes `parse_str` with a target that ignores every directive but
//! exercises the ParamSet lookups: no input may panic or hang.

#![no_main]

use libfuzzer_sys::fuzz_target;
use pbrt_parser::{parse_str, ActiveTransform, CatWriter, Loc, ParamSet, ParserTarget};

struct Sink(CatWriter);

macro_rules! pass {
    ($($f:ident($($a:ident: $t:ty),*);)*) => {
        $(fn $f(&mut self, $($a: $t,)* loc: &Loc) { self.0.$f($($a,)* loc) })*
    };
}

impl ParserTarget for Sink {
    pass! {
        identity(); translate(d: [f32; 3]); scale(s: [f32; 3]); rotate(a: f32, x: [f32; 3]);
        look_at(e: [f32; 3], l: [f32; 3], u: [f32; 3]); concat_transform(m: [f32; 16]);
        transform(m: [f32; 16]); coordinate_system(n: &str); coord_sys_transform(n: &str);
        active_transform(w: ActiveTransform); transform_times(s: f32, e: f32); reverse_orientation();
        camera(n: &str, p: ParamSet); sampler(n: &str, p: ParamSet); film(n: &str, p: ParamSet);
        pixel_filter(n: &str, p: ParamSet); integrator(n: &str, p: ParamSet);
        accelerator(n: &str, p: ParamSet); make_named_medium(n: &str, p: ParamSet);
        medium_interface(i: &str, o: &str); world_begin(); world_end(); attribute_begin();
        attribute_end(); transform_begin(); transform_end(); material(n: &str, p: ParamSet);
        make_named_material(n: &str, p: ParamSet); named_material(n: &str);
        texture(n: &str, t: &str, c: &str, p: ParamSet); light_source(n: &str, p: ParamSet);
        area_light_source(n: &str, p: ParamSet); object_begin(n: &str); object_end();
        object_instance(n: &str);
    }
    fn shape(&mut self, n: &str, p: ParamSet, loc: &Loc) {
        let _ = p.find_one_spectrum("Kd");
        let _ = p.find_one_point3("P", [0.0; 3]);
        let _ = p.find_texture("Kd");
        for d in p.report_unused() {
            let _ = d.to_string();
        }
        self.0.shape(n, p, loc);
    }
    fn warning(&mut self, d: pbrt_parser::Diagnostic) {
        let _ = d.to_string();
    }
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut sink = Sink(CatWriter::new());
    if let Err(e) = parse_str(&text, "fuzz.pbrt", &mut sink) {
        let _ = e.to_string();
    }
    let _ = sink.0.finish();
});
