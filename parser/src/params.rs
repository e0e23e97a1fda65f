//! Parameter lists: `"float radius" [ 1 ]`, `"rgb Kd" [.5 .5 .5]`, ...
//!
//! A [`ParamSet`] owns the parameters of one directive. Lookups match by
//! name *and* type, as pbrt-v3's `ParamSet` does, and mark the parameter
//! used so that [`ParamSet::report_unused`] can warn about the rest.

use std::cell::Cell;
use std::collections::HashSet;
use std::path::PathBuf;

use crate::diag::{Diagnostic, Loc};

/// The declared type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamType {
    Integer,
    Float,
    Bool,
    Point2,
    Vector2,
    Point3,
    Vector3,
    Normal,
    Rgb,
    Xyz,
    Blackbody,
    Spectrum,
    String,
    Texture,
}

impl ParamType {
    /// Decodes a type name as written in a file (`color` is `rgb`, `point`
    /// is `point3`, ...). `None` for an unknown type.
    #[must_use]
    pub fn from_name(s: &str) -> Option<ParamType> {
        Some(match s {
            "integer" => ParamType::Integer,
            "float" => ParamType::Float,
            "bool" => ParamType::Bool,
            "point2" => ParamType::Point2,
            "vector2" => ParamType::Vector2,
            "point" | "point3" => ParamType::Point3,
            "vector" | "vector3" => ParamType::Vector3,
            "normal" | "normal3" => ParamType::Normal,
            "rgb" | "color" => ParamType::Rgb,
            "xyz" => ParamType::Xyz,
            "blackbody" => ParamType::Blackbody,
            "spectrum" => ParamType::Spectrum,
            "string" => ParamType::String,
            "texture" => ParamType::Texture,
            _ => return None,
        })
    }

    /// The normalized pbrt-v3 name, as `--cat` prints it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Integer => "integer",
            ParamType::Float => "float",
            ParamType::Bool => "bool",
            ParamType::Point2 => "point2",
            ParamType::Vector2 => "vector2",
            ParamType::Point3 => "point3",
            ParamType::Vector3 => "vector3",
            ParamType::Normal => "normal",
            ParamType::Rgb => "rgb",
            ParamType::Xyz => "xyz",
            ParamType::Blackbody => "blackbody",
            ParamType::Spectrum => "spectrum",
            ParamType::String => "string",
            ParamType::Texture => "texture",
        }
    }

    /// How many numbers make one value (3 for a point3), 1 for scalars.
    #[must_use]
    pub fn arity(self) -> usize {
        match self {
            ParamType::Point2 | ParamType::Vector2 | ParamType::Blackbody | ParamType::Spectrum => {
                2
            }
            ParamType::Point3
            | ParamType::Vector3
            | ParamType::Normal
            | ParamType::Rgb
            | ParamType::Xyz => 3,
            _ => 1,
        }
    }
}

/// A spectrum read from a file named by a `"spectrum"` parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumFile {
    /// The file name resolved against the scene file's directory.
    pub path: PathBuf,
    /// `(wavelength, value)` pairs; empty if the file could not be read.
    pub samples: Vec<(f32, f32)>,
}

/// The values of one parameter; vector types are flat (`x, y, z, x, ...`).
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Integer(Vec<i32>),
    Float(Vec<f32>),
    Bool(Vec<bool>),
    Point2(Vec<f32>),
    Vector2(Vec<f32>),
    Point3(Vec<f32>),
    Vector3(Vec<f32>),
    Normal(Vec<f32>),
    Rgb(Vec<f32>),
    Xyz(Vec<f32>),
    /// pbrt-v3 blackbody: `temperature scale` pairs.
    Blackbody(Vec<f32>),
    /// Inline `wavelength value` pairs.
    Spectrum(Vec<(f32, f32)>),
    /// Spectra named by file.
    SpectrumFiles(Vec<SpectrumFile>),
    String(Vec<String>),
    Texture(String),
}

impl ParamValue {
    /// The parameter type this value belongs to.
    #[must_use]
    pub fn param_type(&self) -> ParamType {
        match self {
            ParamValue::Integer(_) => ParamType::Integer,
            ParamValue::Float(_) => ParamType::Float,
            ParamValue::Bool(_) => ParamType::Bool,
            ParamValue::Point2(_) => ParamType::Point2,
            ParamValue::Vector2(_) => ParamType::Vector2,
            ParamValue::Point3(_) => ParamType::Point3,
            ParamValue::Vector3(_) => ParamType::Vector3,
            ParamValue::Normal(_) => ParamType::Normal,
            ParamValue::Rgb(_) => ParamType::Rgb,
            ParamValue::Xyz(_) => ParamType::Xyz,
            ParamValue::Blackbody(_) => ParamType::Blackbody,
            ParamValue::Spectrum(_) | ParamValue::SpectrumFiles(_) => ParamType::Spectrum,
            ParamValue::String(_) => ParamType::String,
            ParamValue::Texture(_) => ParamType::Texture,
        }
    }
}

/// A pbrt spectrum value, as [`ParamSet::find_one_spectrum`] returns it.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumValue {
    Rgb([f32; 3]),
    Xyz([f32; 3]),
    Blackbody { temperature: f32, scale: f32 },
    Samples(Vec<(f32, f32)>),
}

/// One parameter: name, values, where it was written, whether it was used.
#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub value: ParamValue,
    pub loc: Loc,
    looked_up: Cell<bool>,
}

impl Param {
    /// A parameter not yet looked up.
    pub fn new(name: impl Into<String>, value: ParamValue, loc: Loc) -> Self {
        Param {
            name: name.into(),
            value,
            loc,
            looked_up: Cell::new(false),
        }
    }

    /// Whether a lookup has found this parameter.
    #[must_use]
    pub fn looked_up(&self) -> bool {
        self.looked_up.get()
    }

    /// Marks the parameter used, so it is not reported.
    pub fn mark_used(&self) {
        self.looked_up.set(true);
    }
}

// pbrt-v3 keeps all spectrum kinds in one list; a later parameter of the same
// name and class replaces an earlier one.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Class {
    Spectrum,
    Other(ParamType),
}

fn class(t: ParamType) -> Class {
    match t {
        ParamType::Rgb | ParamType::Xyz | ParamType::Blackbody | ParamType::Spectrum => {
            Class::Spectrum
        }
        other => Class::Other(other),
    }
}

/// The parameters of one directive.
#[derive(Clone, Debug, Default)]
pub struct ParamSet {
    params: Vec<Param>,
}

macro_rules! find_slice {
    ($(#[$doc:meta])* $fn:ident, $variant:ident, $t:ty) => {
        $(#[$doc])*
        pub fn $fn(&self, name: &str) -> Option<&[$t]> {
            self.find(name, |v| match v {
                ParamValue::$variant(x) => Some(x.as_slice()),
                _ => None,
            })
        }
    };
}

impl ParamSet {
    /// An empty set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a parameter; it shadows an earlier one of the same name and
    /// type class.
    pub fn push(&mut self, p: Param) {
        self.params.push(p);
    }

    /// Number of parameters, shadowed ones included.
    #[must_use]
    pub fn len(&self) -> usize {
        self.params.len()
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// All parameters in file order.
    pub fn iter(&self) -> impl Iterator<Item = &Param> {
        self.params.iter()
    }

    /// The last parameter called `name` for which `pick` returns a value,
    /// marked used.
    fn find<'a, T: ?Sized>(
        &'a self,
        name: &str,
        pick: impl Fn(&'a ParamValue) -> Option<&'a T>,
    ) -> Option<&'a T> {
        self.params.iter().rev().find_map(|p| {
            if p.name != name {
                return None;
            }
            let v = pick(&p.value)?;
            p.mark_used();
            Some(v)
        })
    }

    fn first<const N: usize>(s: Option<&[f32]>, default: [f32; N]) -> [f32; N] {
        s.and_then(|s| s.get(..N))
            .and_then(|s| s.try_into().ok())
            .unwrap_or(default)
    }

    /// The first value of float parameter `name`, or `default`.
    pub fn find_one_float(&self, name: &str, default: f32) -> f32 {
        Self::first(self.find_floats(name), [default])[0]
    }

    /// The first value of integer parameter `name`, or `default`.
    pub fn find_one_int(&self, name: &str, default: i32) -> i32 {
        self.find_ints(name)
            .and_then(|s| s.first().copied())
            .unwrap_or(default)
    }

    /// The first value of bool parameter `name`, or `default`.
    pub fn find_one_bool(&self, name: &str, default: bool) -> bool {
        self.find_bools(name)
            .and_then(|s| s.first().copied())
            .unwrap_or(default)
    }

    /// The first value of string parameter `name`, or `default`.
    pub fn find_one_string(&self, name: &str, default: &str) -> String {
        self.find_strings(name)
            .and_then(|s| s.first())
            .map_or_else(|| default.to_string(), Clone::clone)
    }

    /// The first point of point2 parameter `name`, or `default`.
    pub fn find_one_point2(&self, name: &str, default: [f32; 2]) -> [f32; 2] {
        Self::first(self.find_point2s(name), default)
    }

    /// The first point of point3 parameter `name`, or `default`.
    pub fn find_one_point3(&self, name: &str, default: [f32; 3]) -> [f32; 3] {
        Self::first(self.find_point3s(name), default)
    }

    /// The first vector of vector3 parameter `name`, or `default`.
    pub fn find_one_vector3(&self, name: &str, default: [f32; 3]) -> [f32; 3] {
        Self::first(self.find_vector3s(name), default)
    }

    /// The first normal of normal parameter `name`, or `default`.
    pub fn find_one_normal(&self, name: &str, default: [f32; 3]) -> [f32; 3] {
        Self::first(self.find_normals(name), default)
    }

    /// The first spectrum of an `rgb`/`color`, `xyz`, `blackbody` or
    /// `spectrum` parameter called `name`.
    pub fn find_one_spectrum(&self, name: &str) -> Option<SpectrumValue> {
        let v = self.find(name, |v| match v {
            ParamValue::Rgb(_)
            | ParamValue::Xyz(_)
            | ParamValue::Blackbody(_)
            | ParamValue::Spectrum(_)
            | ParamValue::SpectrumFiles(_) => Some(v),
            _ => None,
        })?;
        let triple = |s: &[f32]| -> Option<[f32; 3]> { s.get(..3)?.try_into().ok() };
        match v {
            ParamValue::Rgb(s) => triple(s).map(SpectrumValue::Rgb),
            ParamValue::Xyz(s) => triple(s).map(SpectrumValue::Xyz),
            ParamValue::Blackbody(s) => match s.as_slice() {
                [temperature, scale, ..] => Some(SpectrumValue::Blackbody {
                    temperature: *temperature,
                    scale: *scale,
                }),
                _ => None,
            },
            ParamValue::Spectrum(s) => Some(SpectrumValue::Samples(s.clone())),
            ParamValue::SpectrumFiles(f) => {
                f.first().map(|f| SpectrumValue::Samples(f.samples.clone()))
            }
            _ => None,
        }
    }

    /// The texture name given by `"texture name" "value"`.
    pub fn find_texture(&self, name: &str) -> Option<String> {
        self.find(name, |v| match v {
            ParamValue::Texture(t) => Some(t.as_str()),
            _ => None,
        })
        .map(str::to_string)
    }

    find_slice!(
        /// All values of float parameter `name`.
        find_floats, Float, f32);
    find_slice!(
        /// All values of integer parameter `name`.
        find_ints, Integer, i32);
    find_slice!(
        /// All values of bool parameter `name`.
        find_bools, Bool, bool);
    find_slice!(
        /// All values of string parameter `name`.
        find_strings, String, String);
    find_slice!(
        /// Point2 parameter `name`, flat `x, y, ...`.
        find_point2s, Point2, f32);
    find_slice!(
        /// Vector2 parameter `name`, flat `x, y, ...`.
        find_vector2s, Vector2, f32);
    find_slice!(
        /// Point3 parameter (`point` or `point3`) `name`, flat.
        find_point3s, Point3, f32);
    find_slice!(
        /// Vector3 parameter (`vector` or `vector3`) `name`, flat.
        find_vector3s, Vector3, f32);
    find_slice!(
        /// Normal parameter (`normal` or `normal3`) `name`, flat.
        find_normals, Normal, f32);

    /// The location of the (last) parameter called `name`, of any type.
    /// Does not mark it used.
    #[must_use]
    pub fn loc_of(&self, name: &str) -> Option<&Loc> {
        self.params
            .iter()
            .rev()
            .find(|p| p.name == name)
            .map(|p| &p.loc)
    }

    /// Warnings `parameter "x" not used` for parameters no lookup found,
    /// once per name, as pbrt-v3's `ReportUnused`. A parameter shadowed by a
    /// later one of the same name and class is not reported.
    #[must_use]
    pub fn report_unused(&self) -> Vec<Diagnostic> {
        let mut live = HashSet::new();
        let mut reported = HashSet::new();
        let mut out = Vec::new();
        for p in self.params.iter().rev() {
            if !live.insert((p.name.as_str(), class(p.value.param_type()))) {
                continue;
            }
            if !p.looked_up() && reported.insert(p.name.as_str()) {
                out.push(Diagnostic::warning(
                    &p.loc,
                    format!("parameter \"{}\" not used", p.name),
                ));
            }
        }
        out.reverse();
        out
    }
}
