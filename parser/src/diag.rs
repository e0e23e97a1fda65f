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

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// A scene file's text, kept alive by the [`Loc`]s that point into it.
pub struct SourceFile {
    /// The path as given (or the name passed to [`crate::parse_str`]).
    pub path: PathBuf,
    /// Directory that relative file names in this file resolve against.
    pub dir: PathBuf,
    /// The full text.
    pub text: String,
    /// Offsets of line starts, built on first use by [`Loc::line_text`].
    line_starts: OnceLock<Vec<usize>>,
}

impl SourceFile {
    /// Wraps a file's text; `dir` is where its relative file names resolve.
    pub fn new(path: PathBuf, dir: PathBuf, text: String) -> Self {
        SourceFile {
            path,
            dir,
            text,
            line_starts: OnceLock::new(),
        }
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
}

impl Loc {
    /// The directory containing the file, for resolving relative file names.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.file.dir
    }

    /// The text of the source line (without its line ending), or `""`.
    #[must_use]
    pub fn line_text(&self) -> &str {
        if self.line == 0 {
            return "";
        }
        let text = self.file.text.as_str();
        let starts = self.file.line_starts.get_or_init(|| {
            std::iter::once(0)
                .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                .collect()
        });
        let i = self.line as usize - 1;
        let (Some(&start), end) = (starts.get(i), starts.get(i + 1)) else {
            return "";
        };
        let line = &text[start..end.map_or(text.len(), |e| e - 1)];
        line.strip_suffix('\r').unwrap_or(line)
    }

    /// A location for diagnostics that do not come from a file.
    #[must_use]
    pub fn unknown() -> Loc {
        let file = SourceFile::new(PathBuf::from("<unknown>"), PathBuf::new(), String::new());
        Loc {
            file: Arc::new(file),
            line: 0,
            col: 0,
        }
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
            let (text, caret) = source_window(self.loc.line_text(), self.loc.col as usize);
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

/// The part of `line` to show and the indentation of the caret under
/// column `col`. Long lines (inline meshes) are cut around the column.
fn source_window(line: &str, col: usize) -> (String, String) {
    let col = col.max(1);
    let skip = col.saturating_sub(MAX_EXCERPT / 2);
    let mut rest = line.chars().skip(skip);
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
