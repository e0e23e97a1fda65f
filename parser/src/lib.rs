//! `pbrt-parser` reads the pbrt-v3 scene description language.
//!
//! ```text
//! LookAt 0 0 5  0 0 0  0 1 0
//! Camera "perspective" "float fov" [ 45 ]
//! WorldBegin
//! Shape "sphere" "float radius" [ 1 ]
//! WorldEnd
//! ```
//!
//! [`parse_file`] tokenizes the file with nom, expands `Include`/`Import`
//! (relative to the including file), and calls one [`ParserTarget`] method
//! per directive with its [`Loc`]. Syntax errors are returned as a
//! [`Diagnostic`]; warnings (unknown parameter types, directives in the
//! wrong block, unmatched `AttributeEnd`) go to [`ParserTarget::warning`].
//! [`cat::CatWriter`] prints a parsed scene back in normalized syntax.

pub mod cat;
mod diag;
mod lexer;
mod params;
mod parser;
mod target;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use cat::CatWriter;
pub use diag::{Diagnostic, Loc, Severity, SourceFile};
pub use params::{Param, ParamSet, ParamType, ParamValue, SpectrumFile, SpectrumValue};
pub use target::{ActiveTransform, ParserTarget};

/// Parses the scene file at `path`, calling `target` for each directive.
///
/// # Errors
/// The first syntax error, unknown directive, or unreadable/cyclic
/// `Include`, with its location.
pub fn parse_file(path: &Path, target: &mut dyn ParserTarget) -> Result<(), Diagnostic> {
    let bytes = parser::read_regular_file(path).map_err(|e| {
        Diagnostic::error(
            &Loc::unknown(),
            format!("cannot read scene file \"{}\": {e}", path.display()),
        )
    })?;
    let text = String::from_utf8(bytes)
        .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned());
    let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
    let src = Arc::new(SourceFile::new(path.to_path_buf(), dir, text));
    let canonical = std::fs::canonicalize(path).ok();
    parser::Parser::new(src, canonical, target).run()
}

/// Parses scene text; `name` is used in locations, and `Include`s resolve
/// relative to the current directory.
///
/// # Errors
/// As [`parse_file`].
pub fn parse_str(text: &str, name: &str, target: &mut dyn ParserTarget) -> Result<(), Diagnostic> {
    let src = Arc::new(SourceFile::new(
        PathBuf::from(name),
        PathBuf::new(),
        text.to_string(),
    ));
    parser::Parser::new(src, None, target).run()
}
