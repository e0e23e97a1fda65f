//! Fuzzes `parse_str` with a target that ignores every directive but
//! exercises the ParamSet lookups: no input may panic or hang.

#![no_main]

use libfuzzer_sys::fuzz_target;
use pbrt_parser::{parse_str, ActiveTransform, CatWriter, Loc, ParamSet, ParserTarget};

struct Sink(CatWriter);

#[path = "common.rs"]
#[macro_use]
mod common;

impl ParserTarget for Sink {
    pass_to_cat!();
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
