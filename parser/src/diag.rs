//! Source locations and diagnostics.
//!
//! Every directive and parameter carries a [`Loc`]; problems are reported as
//! [`Diagnostic`]s that print rustc-style:
//!
//! ```text
//! error: scene.pbrt:12:1: unknown directive "Foo"
//!    12 | Foo 1 2
//!       | ^
//! ```

use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::source::FileLine;

/// A scene file (or in-memory text) that [`Loc`]s point into.
///
/// A file's text is not kept: [`Loc::line_text`] re-reads the one line it needs. Only text
/// given to [`crate::parse_str`] is kept, since its caller has it in memory anyway.
pub struct SourceFile {
    /// The path as given (or the name passed to [`crate::parse_str`]).
    pub path: PathBuf,
    /// Directory that relative file names in this file resolve against.
    pub dir: PathBuf,
    /// The full text for in-memory sources; `None` for a file on disk.
    text: Option<String>,
}

impl SourceFile {
    /// Wraps in-memory text; `dir` is where its relative file names resolve.
    pub fn new(path: PathBuf, dir: PathBuf, text: String) -> Self {
        SourceFile {
            path,
            dir,
            text: Some(text),
        }
    }

    /// A file on disk at `path`, read when its lines are needed.
    pub fn on_disk(path: PathBuf, dir: PathBuf) -> Self {
        SourceFile {
            path,
            dir,
            text: None,
        }
    }

    /// The text, if it is held in memory (see [`SourceFile::new`]).
    #[must_use]
    pub fn text(&self) -> Option<&str> {
        self.text.as_deref()
    }
}

impl fmt::Debug for SourceFile {
    // The text can be hundreds of megabytes; show only the name.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SourceFile")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// A position in a scene file: 1-based line and column (in characters).
///
/// Line 0 means "no location" (see [`Loc::unknown`]).
#[derive(Clone, Debug)]
pub struct Loc {
    pub file: Arc<SourceFile>,
    pub line: u32,
    pub col: u32,
    /// Byte offset of the start of the line in the file, to re-read it.
    line_start: usize,
}

impl Loc {
    /// Line `line`, column `col` of `file`; the line starts at byte `line_start`.
    pub(crate) fn new(file: Arc<SourceFile>, line: u32, col: u32, line_start: usize) -> Loc {
        Loc {
            file,
            line,
            col,
            line_start,
        }
    }

    /// The directory containing the file, for resolving relative file names.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.file.dir
    }

    /// The text of the source line (without its line ending), or `""`.
    ///
    /// For a file on disk the line is read again from the file; if that fails, or the file
    /// has changed since it was parsed, the result is `""` or whatever is there now.
    #[must_use]
    pub fn line_text(&self) -> Cow<'_, str> {
        match (self.line, self.file.text()) {
            (0, _) => Cow::Borrowed(""),
            (_, Some(text)) => Cow::Borrowed(memory_line(text, self.line_start)),
            (_, None) => Cow::Owned(self.line_chars().collect()),
        }
    }

    /// The characters of [`Loc::line_text`], read from a file only as far as they are used.
    fn line_chars(&self) -> Box<dyn Iterator<Item = char> + '_> {
        match (self.line, self.file.text()) {
            (0, _) => Box::new(std::iter::empty()),
            (_, Some(text)) => Box::new(memory_line(text, self.line_start).chars()),
            (_, None) => Box::new(strip_final_cr(FileLine::open(
                &self.file.path,
                self.line_start,
            ))),
        }
    }

    /// A location for diagnostics that do not come from a file.
    #[must_use]
    pub fn unknown() -> Loc {
        let file = SourceFile::new(PathBuf::from("<unknown>"), PathBuf::new(), String::new());
        Loc::new(Arc::new(file), 0, 0, 0)
    }

    /// True for [`Loc::unknown`].
    #[must_use]
    pub fn is_unknown(&self) -> bool {
        self.line == 0
    }
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_unknown() {
            write!(f, "{}", self.file.path.display())
        } else {
            write!(f, "{}:{}:{}", self.file.path.display(), self.line, self.col)
        }
    }
}

/// How bad a [`Diagnostic`] is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Severity {
    Warning,
    Error,
}

/// A located message, with optional notes (e.g. the include chain).
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub severity: Severity,
    pub loc: Loc,
    pub message: String,
    pub notes: Vec<(Loc, String)>,
}

impl Diagnostic {
    /// An error at `loc`.
    pub fn error(loc: &Loc, msg: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            loc: loc.clone(),
            message: msg.into(),
            notes: Vec::new(),
        }
    }

    /// A warning at `loc`.
    pub fn warning(loc: &Loc, msg: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(loc, msg)
        }
    }

    /// Adds a note; printed as `note: {msg} {loc}`.
    #[must_use]
    pub fn with_note(mut self, loc: &Loc, msg: impl Into<String>) -> Self {
        self.notes.push((loc.clone(), msg.into()));
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sev = match self.severity {
            Severity::Warning => "warning",
            Severity::Error => "error",
        };
        if self.loc.is_unknown() && self.loc.file.path.as_os_str() == "<unknown>" {
            // Not from any file (defaults, command-line options): no location to show.
            write!(f, "{sev}: {}", printable(&self.message))?;
        } else {
            write!(f, "{sev}: {}: {}", self.loc, printable(&self.message))?;
        }
        if !self.loc.is_unknown() {
            let num = self.loc.line.to_string();
            let pad = " ".repeat(num.len());
            let (text, caret) = source_excerpt(self.loc.line_chars(), self.loc.col as usize);
            write!(f, "\n {num} | {text}\n {pad} | {caret}^")?;
        }
        for (loc, msg) in &self.notes {
            write!(f, "\nnote: {msg} {loc}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostic {}

/// `s` with control characters (other than tab and newline) replaced by
/// U+FFFD, so that a binary file cannot send escape sequences to the
/// terminal. Each character maps to one character, keeping carets aligned.
fn printable(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() && c != '\t' && c != '\n' {
                '\u{FFFD}'
            } else {
                c
            }
        })
        .collect()
}

/// Longest source excerpt shown under a message, in characters.
const MAX_EXCERPT: usize = 100;

/// The line of `text` that starts at byte `start`, without its line ending (`""` if `start`
/// is not a line start in `text`).
fn memory_line(text: &str, start: usize) -> &str {
    let rest = text.get(start..).unwrap_or("");
    let line = rest.split('\n').next().unwrap_or("");
    line.strip_suffix('\r').unwrap_or(line)
}

/// `chars` without a `\r` at the very end (the `\r` of a `\r\n` line ending).
fn strip_final_cr(chars: impl Iterator<Item = char>) -> impl Iterator<Item = char> {
    let mut chars = chars.peekable();
    std::iter::from_fn(move || {
        let c = chars.next()?;
        (c != '\r' || chars.peek().is_some()).then_some(c)
    })
}

/// The part of `line` to show and the indentation of the caret under
/// column `col`. Long lines (inline meshes) are cut around the column.
#[cfg(test)]
fn source_window(line: &str, col: usize) -> (String, String) {
    source_excerpt(line.chars(), col)
}

/// The excerpt and caret of `source_window` for the line whose characters are `line`,
/// consuming no more of them than it shows.
fn source_excerpt(line: impl Iterator<Item = char>, col: usize) -> (String, String) {
    let col = col.max(1);
    let skip = col.saturating_sub(MAX_EXCERPT / 2);
    let mut rest = line.skip(skip);
    let shown: String = printable(&rest.by_ref().take(MAX_EXCERPT).collect::<String>());
    let mut text = if skip > 0 {
        "...".to_string()
    } else {
        String::new()
    };
    // Keep tabs so the caret lines up under the same characters.
    let mut caret = " ".repeat(text.len());
    caret.extend(shown.chars().take((col - 1).saturating_sub(skip)).map(|c| {
        if c == '\t' {
            '\t'
        } else {
            ' '
        }
    }));
    text.push_str(&shown);
    if rest.next().is_some() {
        text.push_str("...");
    }
    (text, caret)
}

#[cfg(test)]
mod tests {
    use super::source_window;

    #[test]
    fn long_lines_are_cut_around_the_column() {
        let line = "x".repeat(1000);
        let (text, caret) = source_window(&line, 500);
        assert_eq!(text.len(), 106);
        assert!(text.starts_with("...") && text.ends_with("..."));
        assert_eq!(caret.len(), 3 + 50 - 1);
        let (text, caret) = source_window("\tab", 2);
        assert_eq!((text.as_str(), caret.as_str()), ("\tab", "\t"));
    }
}
