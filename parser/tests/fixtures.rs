//! Every fixture scene parses without errors or warnings, and `--cat`
//! output is a fixed point: cat(parse(x)) == cat(parse(cat(parse(x)))).

mod common;

use std::path::{Path, PathBuf};

use common::{run, Recorder};
use pbrt_parser::parse_file;

fn pbrt_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            pbrt_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "pbrt") {
            out.push(p);
        }
    }
}

#[test]
fn all_fixtures_parse_and_round_trip() {
    let mut files = Vec::new();
    pbrt_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures"),
        &mut files,
    );
    files.sort();
    assert!(files.len() >= 57, "found only {} fixtures", files.len());
    for f in &files {
        let mut r = Recorder::default();
        if let Err(e) = parse_file(f, &mut r) {
            panic!("{}: {e}", f.display());
        }
        let warnings: Vec<String> = r.warnings.iter().map(ToString::to_string).collect();
        assert!(warnings.is_empty(), "{}: {warnings:#?}", f.display());
        let cat1 = r.cat.finish();
        assert!(
            cat1.contains("WorldBegin") && cat1.contains("WorldEnd"),
            "{}",
            f.display()
        );
        let (res, cat2, w2) = run(&cat1);
        assert_eq!(res, Ok(()), "{}", f.display());
        assert!(w2.is_empty(), "{}: {w2:#?}", f.display());
        assert_eq!(cat1, cat2, "{}: cat is not a fixed point", f.display());
    }
}
