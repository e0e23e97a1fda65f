//! Snapshot tests of error and warning messages (exact text).

mod common;

use common::{error, run};

#[test]
fn unterminated_string() {
    assert_eq!(
        error("Shape \"sphere\" \"string name\" \"abc\nWorldEnd\n"),
        "error: test.pbrt:1:30: unterminated string\n 1 | Shape \"sphere\" \"string name\" \"abc\n   |                              ^"
    );
}

#[test]
fn unbalanced_brackets() {
    assert_eq!(
        error("WorldBegin\nShape \"sphere\" \"float radius\" [ 1 2\n"),
        "error: test.pbrt:2:31: unclosed '[': missing ']'\n 2 | Shape \"sphere\" \"float radius\" [ 1 2\n   |                               ^"
    );
    assert_eq!(
        error("Shape \"sphere\" \"float radius\" 1 ]"),
        "error: test.pbrt:1:33: expected a directive, found \"]\"\n 1 | Shape \"sphere\" \"float radius\" 1 ]\n   |                                 ^"
    );
    assert_eq!(
        error("Shape \"sphere\" \"float radius\" [ [ 1 ] ]"),
        "error: test.pbrt:1:33: unexpected '[' inside a parameter list\n 1 | Shape \"sphere\" \"float radius\" [ [ 1 ] ]\n   |                                 ^"
    );
}

#[test]
fn value_where_directive_belongs() {
    assert_eq!(
        error("Shape \"sphere\" 1.0"),
        "error: test.pbrt:1:16: expected a directive, found number \"1.0\"\n 1 | Shape \"sphere\" 1.0\n   |                ^"
    );
    assert_eq!(
        error("WorldBegin\n\t\"float x\" 1"),
        "error: test.pbrt:2:2: expected a directive, found string \"float x\"\n 2 | \t\"float x\" 1\n   | \t^"
    );
}

#[test]
fn malformed_number() {
    assert_eq!(
        error("Shape \"sphere\" \"float radius\" [ 1..0 ]"),
        "error: test.pbrt:1:33: malformed number \"1..0\"\n 1 | Shape \"sphere\" \"float radius\" [ 1..0 ]\n   |                                 ^"
    );
    assert_eq!(
        error("Translate 1 2 x"),
        "error: test.pbrt:1:15: malformed number \"x\"\n 1 | Translate 1 2 x\n   |               ^"
    );
    assert_eq!(
        error("Translate 1 2"),
        "error: test.pbrt:1:14: premature end of file: expected a number for Translate\n 1 | Translate 1 2\n   |              ^"
    );
    assert_eq!(
        error("Shape \"sphere\" \"float radius\"\nWorldEnd"),
        "error: test.pbrt:2:1: expected a parameter value, found \"WorldEnd\" (a missing value before a directive?)\n 2 | WorldEnd\n   | ^"
    );
}

#[test]
fn unknown_directive() {
    assert_eq!(
        error("# comment\n  Foo 1 2\n"),
        "error: test.pbrt:2:3: unknown directive \"Foo\"\n 2 |   Foo 1 2\n   |   ^"
    );
}

#[test]
fn pbrt_v2_directive() {
    assert_eq!(
        error("SurfaceIntegrator \"directlighting\""),
        "error: test.pbrt:1:1: \"SurfaceIntegrator\" is pbrt-v2 syntax, not pbrt-v3 (use \"Integrator\" or \"MakeNamedMedium\")\n 1 | SurfaceIntegrator \"directlighting\"\n   | ^"
    );
}

#[test]
fn transform_needs_brackets_and_16_numbers() {
    assert_eq!(
        error("Transform 1 2 3"),
        "error: test.pbrt:1:11: expected '[' after Transform, found \"1\"\n 1 | Transform 1 2 3\n   |           ^"
    );
    let sixteen = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";
    assert!(error(&format!("ConcatTransform [ {sixteen} 1 ]"))
        .contains("ConcatTransform takes 16 numbers"));
    assert!(error("ConcatTransform [ 1 2 ]")
        .contains("expected a number for ConcatTransform, found \"]\""));
}

#[test]
fn bad_escape() {
    assert_eq!(
        error("Film \"image\" \"string filename\" \"a\\qb.png\""),
        "error: test.pbrt:1:34: unknown escape sequence \"\\q\" in string\n 1 | Film \"image\" \"string filename\" \"a\\qb.png\"\n   |                                  ^"
    );
}

#[test]
fn unknown_param_type_is_a_warning() {
    let (res, cat, w) =
        run("WorldBegin\nShape \"sphere\" \"colour Kd\" [1 2 3] \"float radius\" 2\nWorldEnd\n");
    assert_eq!(res, Ok(()));
    assert_eq!(
        cat,
        "WorldBegin\nShape \"sphere\" \"float radius\" [ 2 ]\nWorldEnd\n"
    );
    assert_eq!(
        w,
        ["warning: test.pbrt:2:16: unknown parameter type \"colour\"; parameter \"Kd\" skipped\n 2 | Shape \"sphere\" \"colour Kd\" [1 2 3] \"float radius\" 2\n   |                ^"]
    );
}

#[test]
fn wrong_block_warnings() {
    let (res, cat, w) = run("Shape \"sphere\"\nWorldBegin\nCamera \"perspective\"\nWorldEnd\n");
    assert_eq!(res, Ok(()));
    assert_eq!(cat, "WorldBegin\nWorldEnd\n");
    assert_eq!(
        w,
        [
            "warning: test.pbrt:1:1: Scene description must be inside world block; \"Shape\" not allowed. Ignoring.\n 1 | Shape \"sphere\"\n   | ^",
            "warning: test.pbrt:3:1: Options cannot be set inside world block; \"Camera\" not allowed.  Ignoring.\n 3 | Camera \"perspective\"\n   | ^",
        ]
    );
}

#[test]
fn unmatched_and_unclosed_blocks() {
    let (res, cat, w) = run("WorldBegin\nAttributeEnd\nTransformEnd\nAttributeBegin\nWorldEnd\n");
    assert_eq!(res, Ok(()));
    assert_eq!(cat, "WorldBegin\nAttributeBegin\nWorldEnd\n");
    assert_eq!(
        w,
        [
            "warning: test.pbrt:2:1: Unmatched AttributeEnd encountered. Ignoring it.\n 2 | AttributeEnd\n   | ^",
            "warning: test.pbrt:3:1: Unmatched TransformEnd encountered. Ignoring it.\n 3 | TransformEnd\n   | ^",
            "warning: test.pbrt:5:1: Missing end to AttributeBegin\n 5 | WorldEnd\n   | ^\nnote: AttributeBegin at test.pbrt:4:1",
        ]
    );
    let (_, _, w) = run("WorldBegin\nTransformBegin\n");
    assert_eq!(
        w,
        ["warning: test.pbrt:3:1: Missing end to TransformBegin\n 3 | \n   | ^\nnote: TransformBegin at test.pbrt:2:1"]
    );
}

#[test]
fn param_value_warnings() {
    let (_, w) = common::shape_params(
        "WorldBegin Shape \"x\" \"bool z\" \"maybe\" \"point3 p\" [1 2 3 4] \"string s\" 1 \"float f\" \"a\"",
    );
    let first_lines: Vec<&str> = w.iter().map(|w| w.lines().next().unwrap()).collect();
    assert_eq!(
        first_lines,
        [
            "warning: test.pbrt:1:22: value \"maybe\" unknown for bool parameter \"z\"; using \"false\"",
            "warning: test.pbrt:1:39: parameter \"p\" of type \"point3\" needs a multiple of 3 values; ignoring the last 1",
            "warning: test.pbrt:1:60: expected string values for parameter \"s\" of type \"string\"; ignoring it",
            "warning: test.pbrt:1:73: expected numeric values for parameter \"f\" of type \"float\"; ignoring it",
        ]
    );
    assert!(error("Shape \"x\" \"float f\" [1 \"a\"]").contains("mixed string and numeric values"));
}

#[test]
fn unused_param() {
    let (ps, _) =
        common::shape_params("WorldBegin\nShape \"sphere\" \"float radus\" 1 \"float radius\" 2");
    assert_eq!(ps.find_one_float("radius", 1.0), 2.0);
    let unused: Vec<String> = ps.report_unused().iter().map(ToString::to_string).collect();
    assert_eq!(
        unused,
        ["warning: test.pbrt:2:16: parameter \"radus\" not used\n 2 | Shape \"sphere\" \"float radus\" 1 \"float radius\" 2\n   |                ^"]
    );
}

#[test]
fn unknown_loc_prints_without_source() {
    let d = pbrt_parser::Diagnostic::error(&pbrt_parser::Loc::unknown(), "no scene file given");
    assert_eq!(d.to_string(), "error: no scene file given");
}

#[test]
fn non_finite_numbers() {
    assert_eq!(
        error("Translate 1 nan 0"),
        "error: test.pbrt:1:13: \"nan\" is not allowed: numbers in a scene must be finite\n 1 | Translate 1 nan 0\n   |             ^"
    );
    assert_eq!(
        error("Shape \"sphere\" \"float radius\" [-1e39]"),
        "error: test.pbrt:1:32: number \"-1e39\" is out of range for a 32-bit float\n 1 | Shape \"sphere\" \"float radius\" [-1e39]\n   |                                ^"
    );
}

#[test]
fn binary_bytes_are_refused_and_not_echoed() {
    let e = error("Shape\u{1b}[2J \"sphere\"");
    assert_eq!(
        e,
        "error: test.pbrt:1:6: control character U+001B outside a string or comment; this does not look like a pbrt scene file\n 1 | Shape\u{fffd}[2J \"sphere\"\n   |      ^"
    );
    let e = error("WorldBegin\n\u{fffd}\u{fffd}");
    assert!(e.starts_with("error: test.pbrt:2:1: invalid UTF-8"), "{e}");
}
