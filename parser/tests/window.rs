//! Reading through a bounded window: tiny windows put a window boundary inside every kind
//! of token, comment and escape, and must give the same directives, warnings and errors
//! (with the same source lines) as reading the text whole.

mod common;

use std::path::{Path, PathBuf};

use common::Recorder;
use pbrt_parser::{parse_file, parse_file_with_window, parse_str, parse_str_with_window};

/// Window sizes to try: every small size, so that boundaries fall everywhere.
const WINDOWS: &[usize] = &[1, 2, 3, 4, 5, 6, 7, 8, 11, 16, 64];

/// What parsing produced: the result, the `--cat` text and the warnings, all as text.
type Outcome = (Result<(), String>, String, Vec<String>);

fn outcome(res: Result<(), pbrt_parser::Diagnostic>, r: Recorder) -> Outcome {
    let warnings = r.warnings.iter().map(ToString::to_string).collect();
    (res.map_err(|e| e.to_string()), r.cat.finish(), warnings)
}

fn str_outcome(text: &str, window: Option<usize>) -> Outcome {
    let mut r = Recorder::default();
    let res = match window {
        Some(w) => parse_str_with_window(text, "test.pbrt", w, &mut r),
        None => parse_str(text, "test.pbrt", &mut r),
    };
    outcome(res, r)
}

/// Parses the file at `path`, writing its path as `test.pbrt` in the messages.
fn file_outcome(path: &Path, window: Option<usize>) -> Outcome {
    let mut r = Recorder::default();
    let res = match window {
        Some(w) => parse_file_with_window(path, w, &mut r),
        None => parse_file(path, &mut r),
    };
    let (res, cat, warnings) = outcome(res, r);
    let name = path.display().to_string();
    let fix = |s: String| s.replace(&name, "test.pbrt");
    (
        res.map_err(fix),
        fix(cat),
        warnings.into_iter().map(fix).collect(),
    )
}

/// A fresh directory under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pbrt-window-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `bytes` parsed from a file through every window, and as text through every window, gives
/// what parsing the text (decoded as `from_utf8_lossy`) whole gives.
fn check_same(dir: &Path, bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let want = str_outcome(&text, None);
    let path = dir.join("test.pbrt");
    std::fs::write(&path, bytes).unwrap();
    assert_eq!(file_outcome(&path, None), want, "file, input {text:?}");
    for &w in WINDOWS {
        assert_eq!(
            str_outcome(&text, Some(w)),
            want,
            "text, window {w}, input {text:?}"
        );
        assert_eq!(
            file_outcome(&path, Some(w)),
            want,
            "file, window {w}, input {text:?}"
        );
    }
}

/// The inputs of the error and warning snapshot tests (tests/errors.rs) and more.
const SNAPSHOT_INPUTS: &[&str] = &[
    "Shape \"sphere\" \"string name\" \"abc\nWorldEnd\n",
    "WorldBegin\nShape \"sphere\" \"float radius\" [ 1 2\n",
    "Shape \"sphere\" \"float radius\" 1 ]",
    "Shape \"sphere\" \"float radius\" [ [ 1 ] ]",
    "Shape \"sphere\" 1.0",
    "WorldBegin\n\t\"float x\" 1",
    "Shape \"sphere\" \"float radius\" [ 1..0 ]",
    "Translate 1 2 x",
    "Translate 1 2",
    "Shape \"sphere\" \"float radius\"\nWorldEnd",
    "# comment\n  Foo 1 2\n",
    "SurfaceIntegrator \"directlighting\"",
    "Transform 1 2 3",
    "ConcatTransform [ 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 1 ]",
    "ConcatTransform [ 1 2 ]",
    "Film \"image\" \"string filename\" \"a\\qb.png\"",
    "WorldBegin\nShape \"sphere\" \"colour Kd\" [1 2 3] \"float radius\" 2\nWorldEnd\n",
    "Shape \"sphere\"\nWorldBegin\nCamera \"perspective\"\nWorldEnd\n",
    "WorldBegin\nAttributeEnd\nTransformEnd\nAttributeBegin\nWorldEnd\n",
    "WorldBegin\nTransformBegin\n",
    "WorldBegin Shape \"x\" \"bool z\" \"maybe\" \"point3 p\" [1 2 3 4] \"string s\" 1 \"float f\" \"a\"",
    "Shape \"x\" \"float f\" [1 \"a\"]",
    "WorldBegin\nShape \"sphere\" \"float radus\" 1 \"float radius\" 2",
    "Translate 1 nan 0",
    "Shape \"sphere\" \"float radius\" [-1e39]",
    "Shape\u{1b}[2J \"sphere\"",
    "WorldBegin\n\u{fffd}\u{fffd}",
    // Escapes, comments and line endings at every position
    "Film \"image\" \"string filename\" \"a\\\\b\\\"c\\n\\t.png\" # done\r\nWorldBegin\r\nWorldEnd",
    "WorldBegin#a\nShape#b\n\"t\"#c\n\"float f\"#d\n[#e\n1#f\n2]#g\r\n# last",
    "WorldBegin Shape \"t\" \"float f\" [1 -.5 +3 1e-3 2.E4 1. 0.25E+2] \"integer i\" [1 -2 3.7 12345678]",
    "LookAt 0 0 5   0 0 0 # target\n       0 1 0 # up\nWorldBegin\nMediumInterface \"a\"\nMediumInterface \"a\" \"b\" WorldEnd",
    "Film \"image\" \"string s\" \"\\",
    "Film \"image\" \"string s\" \"abc\\",
    "Film \"image\" \"string s\" \"é\\é\"",
    "Film \"image\" \"string s\" \"ab",
    "WorldBegin Shape \"t\" \"float f\" [ 1 2 3",
    "WorldBegin Shape \"t\" \"float f\" [ 1 2 3 # no end",
    "WorldBegin Shape \"t\" \"integer i\" [ 1 2 3x ]",
    "WorldBegin Texture \"t\" \"spectrum\" \"imagemap\" \"string filename\" \"é.png\" \"float s\" [ 1 ]é",
    "Rotate 1 2 3 éé",
    "\t\t\tUnknownDirective",
    "",
    "# only a comment",
    "ActiveTransform StartTime Translate 1 2 3 ActiveTransform Whatever",
];

#[test]
fn snapshot_inputs_through_tiny_windows() {
    let d = temp_dir("snapshots");
    for text in SNAPSHOT_INPUTS {
        check_same(&d, text.as_bytes());
    }
}

#[test]
fn invalid_utf8_through_tiny_windows() {
    let d = temp_dir("utf8");
    let inputs: &[&[u8]] = &[
        b"# \xff\xfe\xe2\x82 comment\nWorldBegin \"\xe2\x82\xac\xff\" Foo\n",
        b"# \xff\xe2\x82\n# \xed\xa0\x80x\n  Shape \"s\" \"float f\" [1 2\xff]\n",
        b"WorldBegin\n  \xf0\x9f\x98\x80\xe2\x82",
        b"Film \"image\" \"string s\" \"a\xe2\x82\" \"float f\" 1 x",
        b"# \xe2\x82\xac\xe2\x82\xac\xff\xff\r\nTranslate 1 \xe2\x82\xac",
        b"WorldBegin\n\xe2",
        // Runs of replacements with and without line starts between them
        b"WorldBegin Shape \"s\" \"string a\" \"\xff\xff\xe2\x82\xff\" \"string b\" \"x\xffy\xff\"\n\xff#\xff\xff\n\t\"float f\" [1 2\xff]",
        b"#\xff\n#\xff\xff\n\n#a\xffb\xffc\r\n  \xff",
        b"# \xff\xff\n\n\n# \xfe\nWorldBegin \"\xff\xff\xff\" Foo",
    ];
    for bytes in inputs {
        check_same(&d, bytes);
    }
}

#[test]
fn random_bytes_through_tiny_windows() {
    let d = temp_dir("random");
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    const PIECES: &[&[u8]] = &[
        b"WorldBegin ",
        b"Shape ",
        b"\"trianglemesh\" ",
        b"\"point3 P\" ",
        b"\"integer i\" ",
        b"[",
        b"]",
        b" ",
        b"\n",
        b"\r\n",
        b"\t",
        b"# c",
        b"1",
        b"-2.5e3 ",
        b"1e40",
        b"\"s\\n\"",
        b"\"a",
        b"\\",
        b"\xff",
        b"\xe2\x82",
        b"\xac",
        b"\xc3\xa9",
        b"Foo",
        b"\"string s\" ",
        b"AttributeBegin ",
        b"AttributeEnd ",
        b"\x1b",
    ];
    for _ in 0..150 {
        let n = (next() % 30) as usize;
        let bytes: Vec<u8> = (0..n)
            .flat_map(|_| {
                PIECES[(next() % PIECES.len() as u64) as usize]
                    .iter()
                    .copied()
            })
            .collect();
        check_same(&d, &bytes);
    }
}

fn fixture_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            fixture_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "pbrt") {
            out.push(p);
        }
    }
}

#[test]
fn fixtures_through_tiny_windows() {
    let mut files = Vec::new();
    fixture_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures"),
        &mut files,
    );
    assert!(files.len() >= 57);
    for f in &files {
        let want = file_outcome(f, None);
        assert_eq!(want.0, Ok(()), "{}", f.display());
        let text = std::fs::read_to_string(f).unwrap();
        for &w in WINDOWS {
            assert_eq!(
                file_outcome(f, Some(w)),
                want,
                "{}, window {w}",
                f.display()
            );
            assert_eq!(
                str_outcome(&text, Some(w)),
                str_outcome(&text, None),
                "{} as text, window {w}",
                f.display()
            );
        }
    }
}

#[test]
fn numbers_split_across_window_boundaries_parse_exactly() {
    let nums = [
        "0.0460751",
        "-12.5e3",
        "+3",
        "16777217",
        "1e-7",
        "-.5",
        "2.E4",
    ];
    let text = format!(
        "WorldBegin Shape \"t\" \"float f\" [ {} ] \"integer i\" [ 123456789 -42 7 ]",
        nums.join(" ")
    );
    let want: Vec<f32> = nums.iter().map(|s| s.parse().unwrap()).collect();
    for w in 1..=text.len() + 1 {
        let mut r = Recorder::default();
        parse_str_with_window(&text, "t", w, &mut r).unwrap();
        let ps = &r.shapes[0];
        assert_eq!(ps.find_floats("f"), Some(&want[..]), "window {w}");
        assert_eq!(
            ps.find_ints("i"),
            Some(&[123_456_789, -42, 7][..]),
            "window {w}"
        );
    }
}

#[test]
fn included_files_stream_too() {
    let d = temp_dir("include");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(
        d.join("main.pbrt"),
        "WorldBegin # main\nInclude \"sub/a.pbrt\"\nShape \"sphere\" \"float radius\" 2\nWorldEnd\n",
    )
    .unwrap();
    std::fs::write(
        d.join("sub/a.pbrt"),
        "# a\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ] \"integer indices\" [ 0 1 2 ]\n  Import \"b.pbrt\"\n",
    )
    .unwrap();
    std::fs::write(
        d.join("sub/b.pbrt"),
        "\n\n  Shape \"sphere\" \"float radius\" [ 1 x ]\n",
    )
    .unwrap();
    let main = d.join("main.pbrt");
    let want = file_outcome(&main, None);
    let b = d.join("sub/b.pbrt");
    assert_eq!(
        want.0,
        Err(format!(
            "error: {}:3:37: malformed number \"x\"\n 3 |   Shape \"sphere\" \"float radius\" [ 1 x ]\n   |                                     ^\nnote: included from {}:3:10\nnote: included from test.pbrt:2:9",
            b.display(),
            d.join("sub/a.pbrt").display()
        ))
    );
    for &w in WINDOWS {
        assert_eq!(file_outcome(&main, Some(w)), want, "window {w}");
    }
}

/// A big file: `lines` lines of mesh data before `tail`, with invalid UTF-8 in comments so
/// that file offsets and decoded offsets differ.
fn big_file(lines: usize, tail: &str) -> Vec<u8> {
    let mut v = b"WorldBegin # \xff\xe2\x82\nShape \"trianglemesh\" \"point3 P\" [\n".to_vec();
    for i in 0..lines {
        v.extend_from_slice(format!("{i}.25 -{i}.5 1e-3 #").as_bytes());
        v.extend_from_slice(b" \xff\n");
    }
    v.extend_from_slice(b"]\n");
    v.extend_from_slice(tail.as_bytes());
    v
}

#[test]
fn diagnostic_far_into_a_big_file_shows_its_line() {
    let d = temp_dir("big");
    let path = d.join("big.pbrt");
    // About 5 MB: several default windows
    let lines = 200_000;
    std::fs::write(
        &path,
        big_file(
            lines,
            "  \"float radius\" 1\n\t Shape \"x\" \"float f\" [ 1 2..5 ]\n",
        ),
    )
    .unwrap();
    let (res, _, _) = file_outcome(&path, None);
    let line = lines + 5;
    assert_eq!(
        res,
        Err(format!(
            "error: test.pbrt:{line}:27: malformed number \"2..5\"\n {line} | \t Shape \"x\" \"float f\" [ 1 2..5 ]\n {} | \t{}^",
            " ".repeat(line.to_string().len()),
            " ".repeat(25)
        ))
    );
    // The same through small windows, and the same as the whole text
    let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
    assert_eq!(str_outcome(&text, None).0, res);
    assert_eq!(file_outcome(&path, Some(4096)).0, res);
    assert_eq!(file_outcome(&path, Some(7)).0, res);
}

#[test]
fn unclosed_list_at_end_of_a_big_file_points_at_its_bracket() {
    let d = temp_dir("unclosed");
    let path = d.join("big.pbrt");
    let mut bytes = big_file(100_000, "\"float radius\" 1");
    // Cut off the closing bracket and what follows: a truncated file
    let cut = bytes.iter().rposition(|&b| b == b']').unwrap();
    bytes.truncate(cut);
    std::fs::write(&path, &bytes).unwrap();
    for w in [None, Some(7)] {
        let (res, _, _) = file_outcome(&path, w);
        assert_eq!(
            res,
            Err("error: test.pbrt:2:33: unclosed '[': missing ']'\n 2 | Shape \"trianglemesh\" \"point3 P\" [\n   |                                 ^".to_string())
        );
    }
}

#[test]
fn long_line_excerpt_is_read_around_the_column() {
    let d = temp_dir("longline");
    let path = d.join("long.pbrt");
    let mut text = String::from("WorldBegin Shape \"t\" \"float f\" [");
    for i in 0..300_000 {
        text.push_str(&format!(" {i}"));
    }
    text.push_str(" oops ]\n");
    std::fs::write(&path, &text).unwrap();
    let want = str_outcome(&text, None).0;
    assert!(want
        .as_ref()
        .unwrap_err()
        .contains("malformed number \"oops\""));
    assert_eq!(file_outcome(&path, None).0, want);
    assert_eq!(file_outcome(&path, Some(1000)).0, want);
}

#[test]
fn line_of_a_changed_or_deleted_file() {
    let d = temp_dir("changed");
    let path = d.join("c.pbrt");
    std::fs::write(&path, "WorldBegin\n\nFoo\n").unwrap();
    let mut r = Recorder::default();
    let e = parse_file(&path, &mut r).unwrap_err();
    let shown = format!(
        "error: {}:3:1: unknown directive \"Foo\"\n 3 | Foo\n   | ^",
        path.display()
    );
    assert_eq!(e.to_string(), shown);
    assert_eq!(e.loc.line_text(), "Foo");
    // Whatever is there now is shown; nothing panics
    std::fs::write(&path, b"WorldBegin\n\n\xff\xc3\xa9\r\n").unwrap();
    assert_eq!(e.loc.line_text(), "\u{fffd}é");
    std::fs::write(&path, "W").unwrap();
    assert_eq!(e.loc.line_text(), "");
    std::fs::remove_file(&path).unwrap();
    assert_eq!(e.loc.line_text(), "");
    assert_eq!(
        e.to_string(),
        format!(
            "error: {}:3:1: unknown directive \"Foo\"\n 3 | \n   | ^",
            path.display()
        )
    );
}

#[test]
fn over_long_tokens_are_located_errors() {
    let limit = 16 << 20;
    let word = format!("WorldBegin\n  {}", "a".repeat(limit + 10));
    let (res, _, _) = str_outcome(&word, None);
    let e = res.unwrap_err();
    assert!(
        e.starts_with("error: test.pbrt:2:3: word longer than 16 MiB; this does not look like a pbrt scene file\n 2 |   aaaa"),
        "{}",
        &e[..200]
    );
    let string = format!("WorldBegin Shape \"{}", "b".repeat(limit + 10));
    let e = str_outcome(&string, None).0.unwrap_err();
    assert!(
        e.starts_with("error: test.pbrt:1:18: string longer than 16 MiB"),
        "{}",
        &e[..200]
    );
    // A huge comment is not a token.
    let comment = format!("WorldBegin #{}\nWorldEnd", "c".repeat(limit + 10));
    assert_eq!(
        str_outcome(&comment, None),
        (Ok(()), "WorldBegin\nWorldEnd\n".into(), vec![])
    );
}
