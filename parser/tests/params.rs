//! Every parameter type, lookups by name and type, and real-file quirks.

mod common;

use common::{run, shape_params};
use pbrt_parser::{ParamValue, SpectrumValue};

#[test]
fn every_parameter_type() {
    let (ps, w) = shape_params(
        "WorldBegin Shape \"t\" \"integer i\" [1 -2 3.7] \"float f\" -.5 \"point2 uv\" [0 1 2 3] \
         \"vector2 v2\" [1 2] \"point P\" [1 2 3] \"point3 P3\" [4 5 6] \"vector v\" [0 0 1] \
         \"vector3 v3\" [1 0 0] \"normal N\" [0 1 0] \"normal3 N3\" [1 1 1] \"rgb a\" [.1 .2 .3] \
         \"color b\" [1 2 3] \"xyz c\" [4 5 6] \"blackbody d\" [6500 2] \"spectrum e\" [400 1 500 2] \
         \"bool on\" \"true\" \"bool off\" [\"false\"] \"bool bare\" true \"string s\" [\"x\" \"y\"] \
         \"texture Kd\" \"checks\"",
    );
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(ps.find_ints("i"), Some(&[1, -2, 3][..]));
    assert_eq!(ps.find_one_float("f", 0.0), -0.5);
    assert_eq!(ps.find_point2s("uv"), Some(&[0.0, 1.0, 2.0, 3.0][..]));
    assert_eq!(ps.find_one_point2("uv", [9.0; 2]), [0.0, 1.0]);
    assert_eq!(ps.find_vector2s("v2"), Some(&[1.0, 2.0][..]));
    assert_eq!(ps.find_one_point3("P", [0.0; 3]), [1.0, 2.0, 3.0]);
    assert_eq!(ps.find_point3s("P3"), Some(&[4.0, 5.0, 6.0][..]));
    assert_eq!(ps.find_one_vector3("v", [0.0; 3]), [0.0, 0.0, 1.0]);
    assert_eq!(ps.find_vector3s("v3"), Some(&[1.0, 0.0, 0.0][..]));
    assert_eq!(ps.find_one_normal("N", [0.0; 3]), [0.0, 1.0, 0.0]);
    assert_eq!(ps.find_normals("N3"), Some(&[1.0, 1.0, 1.0][..]));
    assert_eq!(
        ps.find_one_spectrum("a"),
        Some(SpectrumValue::Rgb([0.1, 0.2, 0.3]))
    );
    assert_eq!(
        ps.find_one_spectrum("b"),
        Some(SpectrumValue::Rgb([1.0, 2.0, 3.0]))
    );
    assert_eq!(
        ps.find_one_spectrum("c"),
        Some(SpectrumValue::Xyz([4.0, 5.0, 6.0]))
    );
    assert_eq!(
        ps.find_one_spectrum("d"),
        Some(SpectrumValue::Blackbody {
            temperature: 6500.0,
            scale: 2.0
        })
    );
    assert_eq!(
        ps.find_one_spectrum("e"),
        Some(SpectrumValue::Samples(vec![(400.0, 1.0), (500.0, 2.0)]))
    );
    assert!(ps.find_one_bool("on", false));
    assert!(!ps.find_one_bool("off", true));
    assert!(ps.find_one_bool("bare", false));
    assert_eq!(ps.find_strings("s").map(<[String]>::len), Some(2));
    assert_eq!(ps.find_one_string("s", ""), "x");
    assert_eq!(ps.find_texture("Kd").as_deref(), Some("checks"));
    assert!(ps.report_unused().is_empty());
}

#[test]
fn lookups_match_name_and_type() {
    let (ps, _) = shape_params("WorldBegin Shape \"t\" \"float scale\" 2 \"rgb Kd\" [1 1 1]");
    assert_eq!(ps.find_one_spectrum("scale"), None);
    assert_eq!(ps.find_texture("Kd"), None);
    assert_eq!(ps.find_one_int("scale", 7), 7);
    let unused: Vec<String> = ps.report_unused().into_iter().map(|d| d.message).collect();
    assert_eq!(
        unused,
        ["parameter \"scale\" not used", "parameter \"Kd\" not used"]
    );
    assert_eq!(ps.find_one_float("missing", 3.0), 3.0);
    assert_eq!(ps.loc_of("Kd").map(|l| l.col), Some(38));
}

#[test]
fn later_duplicate_wins_and_shadowed_is_not_reported() {
    let (ps, _) = shape_params("WorldBegin Shape \"t\" \"float r\" 1 \"float r\" 2");
    assert_eq!(ps.find_one_float("r", 0.0), 2.0);
    assert!(ps.report_unused().is_empty());
}

#[test]
fn numbers_in_all_spellings() {
    let (ps, _) =
        shape_params("WorldBegin Shape \"t\" \"float f\" [1 -.5 +3 1e-3 2.E4 1. 0.25E+2]");
    assert_eq!(
        ps.find_floats("f"),
        Some(&[1.0, -0.5, 3.0, 1e-3, 2e4, 1.0, 25.0][..])
    );
}

#[test]
fn comments_anywhere() {
    let (ps, _) = shape_params("WorldBegin#a\nShape#b\n\"t\"#c\n\"float f\"#d\n[#e\n1#f\n2]#g");
    assert_eq!(ps.find_floats("f"), Some(&[1.0, 2.0][..]));
}

#[test]
fn quirks_from_real_files() {
    let text = r#"Scale -1 1 1 # swap x
LookAt 0 0 5   0 0 0 # target
       0 1 0 # up
Film "image" "string filename" "..\\scenes\\x.png" "integer xresolution" 10
WorldBegin
Material "mirror" "color Kr" [.9 .6 .6] "bool remaproughness" ["false"]
MediumInterface "inside"
WorldEnd
"#;
    let (res, cat, w) = run(text);
    assert_eq!(res, Ok(()));
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(
        cat,
        "Scale -1 1 1\nLookAt 0 0 5 0 0 0 0 1 0\n\
         Film \"image\" \"string filename\" [ \"..\\\\scenes\\\\x.png\" ] \"integer xresolution\" [ 10 ]\n\
         WorldBegin\n\
         Material \"mirror\" \"rgb Kr\" [ 0.9 0.6 0.6 ] \"bool remaproughness\" [ \"false\" ]\n\
         MediumInterface \"inside\" \"inside\"\nWorldEnd\n"
    );
}

#[test]
fn integer_given_a_fraction_truncates_like_pbrt_v3() {
    let (ps, _) = shape_params("WorldBegin Shape \"t\" \"integer n\" [2.9 -2.9]");
    assert_eq!(ps.find_ints("n"), Some(&[2, -2][..]));
}

#[test]
fn big_inline_mesh() {
    let mut text = String::from("WorldBegin Shape \"trianglemesh\" \"point P\" [");
    for i in 0..300_000 {
        text.push_str(&format!("{}.5 ", i % 1000));
    }
    text.push_str("] \"integer indices\" [");
    for i in 0..300_000 {
        text.push_str(&format!("{i} "));
    }
    text.push(']');
    let (ps, _) = shape_params(&text);
    let p = ps.find_point3s("P").unwrap();
    assert_eq!((p.len(), p[999], p[1000]), (300_000, 999.5, 0.5));
    assert_eq!(ps.find_ints("indices").unwrap()[299_999], 299_999);
    let first = ps.iter().next().map(|p| p.value.clone());
    match first {
        Some(ParamValue::Point3(v)) => assert_eq!(v.len(), 300_000),
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_directive_round_trips_through_cat() {
    let text = r#"Identity
Translate 1 2 3
Rotate 90 0 0 1
CoordinateSystem "cam"
CoordSysTransform "cam"
ActiveTransform StartTime
Transform [ 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 ]
ActiveTransform EndTime
ConcatTransform [ 1 0 0 0 0 1 0 0 0 0 1 0 1 2 3 1 ]
ActiveTransform All
TransformTimes 0 1
Camera "perspective" "float fov" [ 45 ]
Sampler "halton" "integer pixelsamples" [ 16 ]
Film "image"
PixelFilter "box"
Integrator "whitted"
Accelerator "bvh"
MakeNamedMedium "fog" "string type" [ "homogeneous" ]
MediumInterface "" "fog"
WorldBegin
AttributeBegin
    ReverseOrientation
    Texture "t" "spectrum" "checkerboard" "rgb tex1" [ 1 0 0 ]
    Material "matte" "texture Kd" [ "t" ]
    MakeNamedMaterial "m" "string type" [ "mirror" ]
    NamedMaterial "m"
    LightSource "point" "blackbody I" [ 6500 1 ]
    AreaLightSource "diffuse" "xyz L" [ 1 1 1 ]
    TransformBegin
        Shape "sphere" "string name" [ "a\"b\\c\n" ]
    TransformEnd
AttributeEnd
ObjectBegin "o"
    Shape "sphere"
ObjectEnd
ObjectInstance "o"
WorldEnd
"#;
    let (res, cat, w) = run(text);
    assert_eq!(res, Ok(()));
    assert!(w.is_empty(), "{w:?}");
    assert_eq!(cat, text);
}
