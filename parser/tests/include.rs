//! Include/Import: relative paths, missing files, cycles, depth bound.

mod common;

use std::path::PathBuf;

use common::Recorder;
use pbrt_parser::parse_file;

/// A fresh directory under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pbrt-parser-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("sub")).unwrap();
    d
}

fn parse(path: &std::path::Path) -> (Result<(), String>, String) {
    let mut r = Recorder::default();
    let res = parse_file(path, &mut r).map_err(|e| e.to_string());
    (res, r.cat.finish())
}

#[test]
fn include_is_relative_to_the_including_file() {
    let d = temp_dir("rel");
    std::fs::write(
        d.join("main.pbrt"),
        "WorldBegin\nInclude \"sub/a.pbrt\"\nWorldEnd\n",
    )
    .unwrap();
    std::fs::write(d.join("sub/a.pbrt"), "Import \"b.pbrt\"\n").unwrap();
    std::fs::write(
        d.join("sub/b.pbrt"),
        "Shape \"sphere\" \"spectrum s\" \"s.spd\"\n",
    )
    .unwrap();
    std::fs::write(d.join("sub/s.spd"), "# wavelength value\n400 0.5\n500 1\n").unwrap();
    let (res, cat) = parse(&d.join("main.pbrt"));
    assert_eq!(res, Ok(()));
    let spd = d.join("sub/s.spd");
    assert_eq!(
        cat,
        format!(
            "WorldBegin\nShape \"sphere\" \"spectrum s\" [ \"{}\" ]\nWorldEnd\n",
            spd.display()
        )
    );
}

#[test]
fn missing_include_names_file_and_line() {
    let d = temp_dir("missing");
    let main = d.join("main.pbrt");
    std::fs::write(&main, "WorldBegin\n  Include \"nope.pbrt\"\n").unwrap();
    let (res, _) = parse(&main);
    let missing = d.join("nope.pbrt");
    assert_eq!(
        res.unwrap_err(),
        format!(
            "error: {}:2:11: cannot open included file \"{}\": No such file or directory (os error 2)\n 2 |   Include \"nope.pbrt\"\n   |           ^",
            main.display(),
            missing.display()
        )
    );
}

#[test]
fn include_cycle_is_an_error() {
    let d = temp_dir("cycle");
    std::fs::write(d.join("a.pbrt"), "Include \"b.pbrt\"\n").unwrap();
    std::fs::write(d.join("b.pbrt"), "\nInclude \"a.pbrt\"\n").unwrap();
    let (res, _) = parse(&d.join("a.pbrt"));
    let (a, b) = (d.join("a.pbrt"), d.join("b.pbrt"));
    assert_eq!(
        res.unwrap_err(),
        format!(
            "error: {}:2:9: Include cycle: \"{}\" is already being read\n 2 | Include \"a.pbrt\"\n   |         ^\nnote: included from {}:1:9",
            b.display(),
            b.parent().unwrap().join("a.pbrt").display(),
            a.display()
        )
    );
}

#[test]
fn include_depth_is_bounded() {
    // Distinct files, so this is not a cycle: f0 includes f1 includes f2 ...
    let d = temp_dir("deep");
    for i in 0..40 {
        std::fs::write(
            d.join(format!("f{i}.pbrt")),
            format!("Include \"f{}.pbrt\"\n", i + 1),
        )
        .unwrap();
    }
    let (res, _) = parse(&d.join("f0.pbrt"));
    let err = res.unwrap_err();
    assert!(
        err.contains("Include nested more than 32 levels deep"),
        "{err}"
    );
    assert_eq!(err.matches("note: included from").count(), 31);
}

#[test]
fn missing_scene_file() {
    let (res, _) = parse(std::path::Path::new("/nonexistent/scene.pbrt"));
    assert_eq!(
        res.unwrap_err(),
        "error: cannot read scene file \"/nonexistent/scene.pbrt\": No such file or directory (os error 2)"
    );
}

#[test]
fn missing_spectrum_file_warns() {
    let d = temp_dir("spd");
    std::fs::write(
        d.join("m.pbrt"),
        "WorldBegin Material \"matte\" \"spectrum Kd\" \"x.spd\"",
    )
    .unwrap();
    let mut r = Recorder::default();
    parse_file(&d.join("m.pbrt"), &mut r).unwrap();
    assert_eq!(r.warnings.len(), 1);
    assert!(
        r.warnings[0]
            .message
            .starts_with("unable to read spectrum file"),
        "{}",
        r.warnings[0]
    );
}
