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
mod source;
mod target;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use cat::CatWriter;
pub use diag::{Diagnostic, Loc, Severity, SourceFile};
pub use params::{Param, ParamSet, ParamType, ParamValue, SpectrumFile, SpectrumValue};
pub use target::{ActiveTransform, ParserTarget};

use lexer::Lexer;
use source::Window;

/// Parses the scene file at `path`, calling `target` for each directive.
///
/// The file (and each included file) is read through a window of about a megabyte, so its
/// text is never held whole; a diagnostic re-reads the line it shows.
///
/// # Errors
/// The first syntax error, unknown directive, or unreadable/cyclic
/// `Include`, with its location.
pub fn parse_file(path: &Path, target: &mut dyn ParserTarget) -> Result<(), Diagnostic> {
    parse_file_with_window(path, source::WINDOW, target)
}

/// Parses scene text; `name` is used in locations, and `Include`s resolve
/// relative to the current directory.
///
/// # Errors
/// As [`parse_file`].
pub fn parse_str(text: &str, name: &str, target: &mut dyn ParserTarget) -> Result<(), Diagnostic> {
    parse_str_with_window(text, name, source::WINDOW, target)
}

/// [`parse_file`] reading `window` bytes at a time (tests use tiny windows to put a window
/// boundary inside every kind of token).
///
/// # Errors
/// As [`parse_file`].
#[doc(hidden)]
pub fn parse_file_with_window(
    path: &Path,
    window: usize,
    target: &mut dyn ParserTarget,
) -> Result<(), Diagnostic> {
    let file = source::open_regular_file(path).map_err(|e| {
        Diagnostic::error(
            &Loc::unknown(),
            format!("cannot read scene file \"{}\": {e}", path.display()),
        )
    })?;
    let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
    let src = Arc::new(SourceFile::on_disk(path.to_path_buf(), dir));
    let canonical = std::fs::canonicalize(path).ok();
    let lx = Lexer::reading(Window::file(src, file, window));
    parser::Parser::new(lx, canonical, window, target).run()
}

/// [`parse_str`] reading `window` bytes at a time, as [`parse_file_with_window`].
///
/// # Errors
/// As [`parse_file`].
#[doc(hidden)]
pub fn parse_str_with_window(
    text: &str,
    name: &str,
    window: usize,
    target: &mut dyn ParserTarget,
) -> Result<(), Diagnostic> {
    let src = Arc::new(SourceFile::new(
        PathBuf::from(name),
        PathBuf::new(),
        text.to_string(),
    ));
    let lx = Lexer::reading(Window::memory(src, window));
    parser::Parser::new(lx, None, window, target).run()
}
