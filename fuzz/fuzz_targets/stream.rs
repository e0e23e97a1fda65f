//! Fuzzes the windowed reader: the bytes after the first are a scene, parsed from a file and
//! as text, through the default window and through a tiny one (size from the first byte).
//! All must give the same directives, warnings and errors.

#![no_main]

use libfuzzer_sys::fuzz_target;
use pbrt_parser::{
    parse_file_with_window, parse_str_with_window, ActiveTransform, CatWriter, Diagnostic, Loc,
    ParamSet, ParserTarget,
};

/// Records the `--cat` text and the warnings.
#[derive(Default)]
struct Record(CatWriter, Vec<String>);

#[path = "common.rs"]
#[macro_use]
mod common;

impl ParserTarget for Record {
    pass_to_cat!();
    fn shape(&mut self, n: &str, p: ParamSet, loc: &Loc) {
        self.0.shape(n, p, loc);
    }
    fn warning(&mut self, d: Diagnostic) {
        self.1.push(d.to_string());
    }
}

type Outcome = (Result<(), String>, String, Vec<String>);

fn run(parse: impl FnOnce(&mut Record) -> Result<(), Diagnostic>, name: &str) -> Outcome {
    let mut r = Record::default();
    let res = parse(&mut r).map_err(|e| e.to_string());
    // The file's path is shown as the text's name.
    let fix = |s: String| s.replace(name, "fuzz.pbrt");
    (
        res.map_err(fix),
        fix(r.0.finish()),
        r.1.into_iter().map(fix).collect(),
    )
}

fuzz_target!(|data: &[u8]| {
    let Some((&w, bytes)) = data.split_first() else {
        return;
    };
    let window = 1 + usize::from(w % 16);
    let text = String::from_utf8_lossy(bytes);
    let big = 1 << 20;
    let from_text = run(
        |r| parse_str_with_window(&text, "fuzz.pbrt", big, r),
        "fuzz.pbrt",
    );
    let tiny_text = run(
        |r| parse_str_with_window(&text, "fuzz.pbrt", window, r),
        "fuzz.pbrt",
    );
    assert_eq!(tiny_text, from_text, "text, window {window}");

    let path = std::env::temp_dir().join(format!("pbrt-fuzz-stream-{}.pbrt", std::process::id()));
    std::fs::write(&path, bytes).expect("write the scene file");
    let name = path.display().to_string();
    let from_file = run(|r| parse_file_with_window(&path, big, r), &name);
    let tiny_file = run(|r| parse_file_with_window(&path, window, r), &name);
    assert_eq!(tiny_file, from_file, "file, window {window}");
    // Included and spectrum files resolve against the file's directory, not the current one.
    let reads_files = ["Include", "Import", "spectrum"]
        .iter()
        .any(|k| text.contains(k));
    if !reads_files {
        assert_eq!(from_file, from_text, "file and text");
    }
});
