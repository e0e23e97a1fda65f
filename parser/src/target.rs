//! The [`ParserTarget`] trait: what the parser calls for each directive.
//!
//! The renderer implements it to build a scene; [`crate::cat::CatWriter`]
//! implements it to print the scene back (`pbrt-rs --cat`). Each call gets
//! the directive's [`Loc`]. Directives in the wrong block are reported as
//! warnings and never reach the target.

use crate::diag::{Diagnostic, Loc};
use crate::params::ParamSet;

/// The argument of `ActiveTransform`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActiveTransform {
    All,
    StartTime,
    EndTime,
}

/// Receives the directives of a scene, in file order, Includes expanded.
#[allow(missing_docs)]
pub trait ParserTarget {
    fn identity(&mut self, loc: &Loc);
    fn translate(&mut self, d: [f32; 3], loc: &Loc);
    fn scale(&mut self, s: [f32; 3], loc: &Loc);
    fn rotate(&mut self, angle_deg: f32, axis: [f32; 3], loc: &Loc);
    fn look_at(&mut self, eye: [f32; 3], look: [f32; 3], up: [f32; 3], loc: &Loc);
    /// The 16 numbers in file order.
    fn concat_transform(&mut self, m: [f32; 16], loc: &Loc);
    /// The 16 numbers in file order.
    fn transform(&mut self, m: [f32; 16], loc: &Loc);
    fn coordinate_system(&mut self, name: &str, loc: &Loc);
    fn coord_sys_transform(&mut self, name: &str, loc: &Loc);
    fn active_transform(&mut self, which: ActiveTransform, loc: &Loc);
    fn transform_times(&mut self, start: f32, end: f32, loc: &Loc);
    fn reverse_orientation(&mut self, loc: &Loc);
    fn camera(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn sampler(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn film(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn pixel_filter(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn integrator(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn accelerator(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn make_named_medium(&mut self, name: &str, params: ParamSet, loc: &Loc);
    /// With one name given, `outside` equals `inside` (as in pbrt-v3).
    fn medium_interface(&mut self, inside: &str, outside: &str, loc: &Loc);
    fn world_begin(&mut self, loc: &Loc);
    fn world_end(&mut self, loc: &Loc);
    fn attribute_begin(&mut self, loc: &Loc);
    fn attribute_end(&mut self, loc: &Loc);
    fn transform_begin(&mut self, loc: &Loc);
    fn transform_end(&mut self, loc: &Loc);
    fn shape(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn material(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn make_named_material(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn named_material(&mut self, name: &str, loc: &Loc);
    /// `Texture "name" "ty" "class" params...`; `ty` is `float` or `spectrum`.
    fn texture(&mut self, name: &str, ty: &str, class: &str, params: ParamSet, loc: &Loc);
    fn light_source(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn area_light_source(&mut self, name: &str, params: ParamSet, loc: &Loc);
    fn object_begin(&mut self, name: &str, loc: &Loc);
    fn object_end(&mut self, loc: &Loc);
    fn object_instance(&mut self, name: &str, loc: &Loc);
    /// Called for each warning; the default prints it to stderr.
    fn warning(&mut self, d: Diagnostic) {
        eprintln!("{d}");
    }
}
