//! Tokenizer for pbrt-v3 scene files.
//!
//! pbrt-v3 has four kinds of token: `[`, `]`, quoted strings (with `\n`,
//! `\t`, `\\`, `\"`... escapes) and bare words, which are directive names
//! or numbers (`1`, `-.5`, `+3`, `1e-3`, `2.E4`). Whitespace and `#`
//! comments separate tokens. The file is read through a bounded
//! [`Window`]; tokens are offset ranges into it, so lexing allocates nothing.

use std::borrow::Cow;
#[cfg(test)]
use std::sync::Arc;

use nom::branch::alt;
use nom::bytes::complete::{take_till, take_till1};
use nom::character::complete::{char, multispace1};
use nom::combinator::recognize;
use nom::multi::many0_count;
use nom::number::complete::recognize_float;
use nom::{IResult, Parser};

use crate::diag::Loc;
#[cfg(test)]
use crate::diag::SourceFile;
#[cfg(test)]
use crate::source::WINDOW;
use crate::source::{Window, MAX_TOKEN};

/// What a token is; its text is `Token::start..Token::end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TokKind {
    LBracket,
    RBracket,
    /// A quoted string; the range excludes the quotes.
    Str {
        escaped: bool,
    },
    Word,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Token {
    pub kind: TokKind,
    /// Offset where the token begins (the opening quote for strings).
    pub at: usize,
    pub start: usize,
    pub end: usize,
}

/// A lexing failure: byte offset and message.
pub(crate) type LexError = (usize, String);

type PResult<'a, T> = IResult<&'a str, T, ()>;

fn comment(i: &str) -> PResult<'_, &str> {
    recognize((char('#'), take_till(|c| c == '\n' || c == '\r'))).parse(i)
}

/// Skips whitespace and comments.
fn trivia(i: &str) -> &str {
    // Fast path for the common case of one space between numbers.
    let b = i.as_bytes();
    let sep = |c: u8| matches!(c, b' ' | b'\n' | b'\t' | b'\r' | b'#');
    match b {
        [c, ..] if !sep(*c) => return i,
        [b' ', c, ..] if !sep(*c) => return &i[1..],
        _ => {}
    }
    let r: PResult<'_, usize> = many0_count(alt((multispace1, comment))).parse(i);
    r.map_or(i, |(rest, _)| rest)
}

/// Exact powers of ten in `f64` (5^22 < 2^53).
const POW10_F64: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path for plain decimals like `-0.0460751` or `12.5e3`.
///
/// When the digits form an integer below 2^53 and the decimal exponent is within +-22, one
/// correctly rounded `f64` multiply or divide of two exact values gives the `f64` nearest the
/// decimal. Rounding that to `f32` is then correct unless the `f64` result sits exactly on a
/// midpoint between two `f32`s (only then can a second rounding differ from rounding the exact
/// value), so that case, and everything else, returns `None` for the general parser.
fn fast_f32(w: &[u8]) -> Option<f32> {
    let (neg, mut i) = match w.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let mut mantissa: u64 = 0;
    let mut exp10: i32 = 0;
    let mut any = false;
    let digit = |mantissa: &mut u64, c: u8| -> Option<()> {
        *mantissa = mantissa.checked_mul(10)?.checked_add(u64::from(c - b'0'))?;
        Some(())
    };
    while let Some(&c) = w.get(i).filter(|c| c.is_ascii_digit()) {
        any = true;
        digit(&mut mantissa, c)?;
        i += 1;
    }
    if w.get(i) == Some(&b'.') {
        i += 1;
        while let Some(&c) = w.get(i).filter(|c| c.is_ascii_digit()) {
            any = true;
            digit(&mut mantissa, c)?;
            exp10 -= 1;
            i += 1;
        }
    }
    if !any {
        return None;
    }
    if matches!(w.get(i), Some(b'e' | b'E')) {
        i += 1;
        let (eneg, start) = match w.get(i) {
            Some(b'-') => (true, i + 1),
            Some(b'+') => (false, i + 1),
            _ => (false, i),
        };
        i = start;
        let mut e: i32 = 0;
        while let Some(&c) = w.get(i).filter(|c| c.is_ascii_digit()) {
            e = e.checked_mul(10)?.checked_add(i32::from(c - b'0'))?;
            i += 1;
        }
        if i == start {
            return None;
        }
        exp10 = exp10.checked_add(if eneg { -e } else { e })?;
    }
    if i != w.len() || mantissa >= 1 << 53 {
        return None;
    }
    let m = mantissa as f64;
    let v = if mantissa == 0 {
        0.0
    } else if (0..=22).contains(&exp10) {
        m * POW10_F64[exp10 as usize]
    } else if (-22..0).contains(&exp10) {
        m / POW10_F64[(-exp10) as usize]
    } else {
        return None;
    };
    // An f64 exactly halfway between two f32s: the low 29 mantissa bits are 1 followed by zeros
    if v.to_bits() & ((1 << 29) - 1) == 1 << 28 {
        return None;
    }
    let v = v as f32;
    if !v.is_finite() {
        return None;
    }
    Some(if neg { -v } else { v })
}

/// Parses a whole word as a finite `f32`; `None` if it is not a number or
/// does not fit (`1e999`). "inf" and "nan" are not numbers in pbrt scenes.
pub(crate) fn parse_f32(w: &str) -> Option<f32> {
    if let Some(v) = fast_f32(w.as_bytes()) {
        return Some(v);
    }
    // Fast path: with only digits, signs, '.' and 'e', std's parser accepts
    // exactly what nom's recognize_float does (no "inf"/"nan").
    let v: Option<f32> = if w
        .bytes()
        .all(|c| matches!(c, b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-'))
    {
        w.parse().ok()
    } else {
        match recognize_float::<&str, ()>(w) {
            Ok(("", _)) => w.parse().ok(),
            _ => None,
        }
    };
    v.filter(|v| v.is_finite())
}

/// `w` cut to 40 characters for a message (garbage can be megabytes long).
pub(crate) fn shorten(w: &str) -> Cow<'_, str> {
    match w.char_indices().nth(40) {
        Some((i, _)) => Cow::Owned(format!("{}...", &w[..i])),
        None => Cow::Borrowed(w),
    }
}

/// Why `w` is not a number, for the error message.
pub(crate) fn number_error(w: &str) -> String {
    let shown = shorten(w);
    let lower = w.trim_start_matches(['+', '-']).to_ascii_lowercase();
    if matches!(lower.as_str(), "inf" | "infinity" | "nan") {
        format!("\"{shown}\" is not allowed: numbers in a scene must be finite")
    } else if matches!(recognize_float::<&str, ()>(w), Ok(("", _))) {
        format!("number \"{shown}\" is out of range for a 32-bit float")
    } else {
        format!("malformed number \"{shown}\"")
    }
}

/// Parses a whole word as an integer. Like pbrt-v3, a non-integral number
/// is truncated toward zero (and, beyond pbrt, saturated to the i32 range).
pub(crate) fn parse_i32(w: &str) -> Option<i32> {
    // Fast path: plain decimal digits with an optional minus sign
    let b = w.as_bytes();
    let digits = b.strip_prefix(b"-").unwrap_or(b);
    if !digits.is_empty() && digits.len() <= 9 && digits.iter().all(u8::is_ascii_digit) {
        let v = digits
            .iter()
            .fold(0i32, |acc, &c| acc * 10 + i32::from(c - b'0'));
        return Some(if digits.len() < b.len() { -v } else { v });
    }
    if let Ok(("", v)) = nom::character::complete::i32::<&str, ()>(w) {
        return Some(v);
    }
    match recognize_float::<&str, ()>(w) {
        Ok(("", _)) => w.parse::<f64>().ok().map(|v| v as i32),
        _ => None,
    }
}

/// Replaces pbrt escapes in a string body the lexer has already checked.
pub(crate) fn unescape(body: &str) -> String {
    let mut out = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        out.push(match chars.next() {
            Some('b') => '\u{8}',
            Some('f') => '\u{c}',
            Some('n') => '\n',
            Some('r') => '\r',
            Some('t') => '\t',
            Some(other) => other,
            None => break,
        });
    }
    out
}

/// Bytes that end a bare word.
fn ends_word(c: u8) -> bool {
    matches!(c, b' ' | b'\n' | b'\t' | b'\r' | b'"' | b'[' | b']' | b'#')
}

/// Whitespace between tokens.
fn is_space(c: u8) -> bool {
    matches!(c, b' ' | b'\n' | b'\t' | b'\r')
}

/// Line and column at one offset of a file, counted forward from an earlier offset.
#[derive(Clone, Copy, Debug)]
struct Cursor {
    /// The (decoded) offset counted up to.
    at: usize,
    line: u32,
    /// Column (in characters) of `at`.
    col: usize,
    /// File offset of the start of `line`.
    line_start: usize,
}

impl Cursor {
    const START: Cursor = Cursor {
        at: 0,
        line: 1,
        col: 1,
        line_start: 0,
    };

    /// Moves forward to offset `to`, a character boundary in the window, counting the lines
    /// and characters on the way (each byte once, so many locations on one long line stay
    /// linear).
    fn advance(&mut self, win: &Window, to: usize) {
        let seg = &win.text[self.at - win.base..to - win.base];
        match seg.rfind('\n') {
            Some(last) => {
                let n = seg.bytes().filter(|&b| b == b'\n').count();
                self.line = self
                    .line
                    .saturating_add(u32::try_from(n).unwrap_or(u32::MAX));
                self.col = seg[last + 1..].chars().count() + 1;
                self.line_start = win.raw_offset(self.at + last + 1);
            }
            None => self.col += seg.chars().count(),
        }
        self.at = to;
    }
}

/// Tokenizes one file, read through a [`Window`], and turns offsets into [`Loc`]s.
///
/// Offsets in [`Token`]s are absolute positions in the file's text. A token's text stays in
/// the window until the next call of [`Lexer::next_token`] or [`Lexer::scan_numbers`].
pub(crate) struct Lexer {
    win: Window,
    pos: usize,
    /// Line and column counted so far, for [`Lexer::loc`].
    counted: Cursor,
    /// Line and column at the start of the window, to count again from.
    at_base: Cursor,
    /// A token given back by [`Lexer::unread`].
    pending: Option<Token>,
}

impl Lexer {
    /// Reads the in-memory text of `src`.
    #[cfg(test)]
    pub fn new(src: Arc<SourceFile>) -> Self {
        Lexer::reading(Window::memory(src, WINDOW))
    }

    /// Reads text through `win`.
    pub fn reading(win: Window) -> Self {
        Lexer {
            win,
            pos: 0,
            counted: Cursor::START,
            at_base: Cursor::START,
            pending: None,
        }
    }

    /// Makes `t` (the last token read) the next token again.
    pub fn unread(&mut self, t: Token) {
        self.pending = Some(t);
    }

    /// Reads more text, dropping the text before `keep`; false at end of input. Lines are
    /// counted up to `keep` first, so that later locations can still be found.
    fn refill(&mut self, keep: usize) -> bool {
        if keep > self.win.base && !self.win.eof {
            if self.counted.at <= keep {
                self.counted.advance(&self.win, keep);
                self.at_base = self.counted;
            } else {
                self.at_base.advance(&self.win, keep);
            }
        }
        self.win.refill(keep)
    }

    /// Fast path for the inside of a bracketed numeric list: parses plain numbers separated by
    /// whitespace, without building tokens, into `floats` (or `ints` when given). Returns true
    /// when it consumed the closing `]`; otherwise it stops before the first thing it does not
    /// handle (a comment, a string, a malformed number, end of file), which the general token
    /// loop then reads.
    pub fn scan_numbers(&mut self, floats: &mut Vec<f32>, mut ints: Option<&mut Vec<i32>>) -> bool {
        if self.pending.is_some() {
            return false;
        }
        /// Where the scan of the window stopped.
        enum Stop {
            /// Just past the closing `]`.
            Closed(usize),
            /// Before something else.
            Other(usize),
            /// At the end of the window, at whitespace or at the start of a cut word.
            More(usize),
        }
        loop {
            let text = self.win.text.as_str();
            let bytes = text.as_bytes();
            let mut i = self.pos - self.win.base;
            let stop = loop {
                while i < bytes.len() && is_space(bytes[i]) {
                    i += 1;
                }
                if i >= bytes.len() {
                    break Stop::More(i);
                }
                if bytes[i] == b']' {
                    break Stop::Closed(i + 1);
                }
                let start = i;
                while i < bytes.len() && !ends_word(bytes[i]) {
                    i += 1;
                }
                if i - start > MAX_TOKEN {
                    // Left for the token loop to report
                    break Stop::Other(start);
                }
                if i == bytes.len() && !self.win.eof {
                    // A word cut by the end of the window
                    break Stop::More(start);
                }
                let w = &text[start..i];
                let ok = match ints.as_deref_mut() {
                    Some(v) => parse_i32(w).map(|x| v.push(x)).is_some(),
                    None => parse_f32(w).map(|x| floats.push(x)).is_some(),
                };
                if !ok {
                    break Stop::Other(start);
                }
            };
            match stop {
                Stop::Closed(i) => {
                    self.pos = self.win.base + i;
                    return true;
                }
                Stop::Other(i) => {
                    self.pos = self.win.base + i;
                    return false;
                }
                Stop::More(i) => {
                    self.pos = self.win.base + i;
                    if !self.refill(self.pos) {
                        return false;
                    }
                }
            }
        }
    }

    /// Offset just past the last byte (at end of input).
    pub fn eof_offset(&self) -> usize {
        self.win.end()
    }

    /// A read error, reported at the current position.
    fn read_error(&mut self) -> Option<LexError> {
        let e = self.win.error.take()?;
        let msg = format!("cannot read \"{}\": {e}", self.win.src.path.display());
        Some((self.pos, msg))
    }

    /// The next token, `None` at end of file.
    pub fn next_token(&mut self) -> Result<Option<Token>, LexError> {
        if let Some(t) = self.pending.take() {
            return Ok(Some(t));
        }
        let tok = self.skip_trivia().map(|at| self.token(at)).transpose();
        match self.read_error() {
            Some(e) => Err(e),
            None => tok,
        }
    }

    /// Skips whitespace and comments; the offset of the next token, `None` at end of input.
    fn skip_trivia(&mut self) -> Option<usize> {
        let mut in_comment = false;
        loop {
            let bytes = self.win.text.as_bytes();
            let mut i = self.pos - self.win.base;
            while i < bytes.len() {
                if in_comment {
                    match bytes[i..].iter().position(|&c| c == b'\n' || c == b'\r') {
                        Some(n) => i += n,
                        None => i = bytes.len(),
                    }
                    in_comment = i == bytes.len();
                } else if is_space(bytes[i]) {
                    i += 1;
                } else if bytes[i] == b'#' {
                    in_comment = true;
                    i += 1;
                } else {
                    break;
                }
            }
            self.pos = self.win.base + i;
            if i < bytes.len() {
                return Some(self.pos);
            }
            if !self.refill(self.pos) {
                return None;
            }
        }
    }

    /// The token starting at offset `at`, and moves past it.
    fn token(&mut self, at: usize) -> Result<Token, LexError> {
        let first = self.win.text.as_bytes()[at - self.win.base];
        let tok = match first {
            b'[' | b']' => Token {
                kind: if first == b'[' {
                    TokKind::LBracket
                } else {
                    TokKind::RBracket
                },
                at,
                start: at,
                end: at + 1,
            },
            b'"' => self.string(at)?,
            _ => self.word(at)?,
        };
        self.pos = match tok.kind {
            TokKind::Str { .. } => tok.end + 1,
            _ => tok.end,
        };
        Ok(tok)
    }

    /// Reads more text for the token starting at `at` whose scan reached the end of the
    /// window; false at end of input.
    fn grow(&mut self, at: usize, what: &str) -> Result<bool, LexError> {
        Self::check_length(at, self.win.end(), what)?;
        Ok(self.refill(at))
    }

    /// A token from `at` to `end` longer than [`MAX_TOKEN`] is an error (rather than a
    /// window growing without bound).
    fn check_length(at: usize, end: usize, what: &str) -> Result<(), LexError> {
        if end - at <= MAX_TOKEN {
            return Ok(());
        }
        let msg = format!(
            "{what} longer than {} MiB; this does not look like a pbrt scene file",
            MAX_TOKEN >> 20
        );
        Err((at, msg))
    }

    /// Scans a bare word starting at `at`.
    fn word(&mut self, at: usize) -> Result<Token, LexError> {
        let mut end = at;
        loop {
            let bytes = self.win.text.as_bytes();
            let mut i = end - self.win.base;
            while i < bytes.len() && !ends_word(bytes[i]) {
                i += 1;
            }
            // Refuse binary data rather than echo it as a directive name (or read it up to
            // the token limit).
            if let Some(e) = self.bad_char(end, self.win.base + i) {
                return Err(e);
            }
            end = self.win.base + i;
            if i < bytes.len() || !self.grow(at, "word")? {
                break;
            }
        }
        Self::check_length(at, end, "word")?;
        Ok(Token {
            kind: TokKind::Word,
            at,
            start: at,
            end,
        })
    }

    /// The error for the first control character or invalid UTF-8 in `at..end`, if any.
    fn bad_char(&self, at: usize, end: usize) -> Option<LexError> {
        let w = &self.win.text[at - self.win.base..end - self.win.base];
        let (i, c) = w
            .char_indices()
            .find(|&(_, c)| c.is_control() || c == '\u{FFFD}')?;
        let what = if c == '\u{FFFD}' {
            "invalid UTF-8".to_string()
        } else {
            format!("control character U+{:04X}", c as u32)
        };
        Some((
            at + i,
            format!(
                "{what} outside a string or comment; this does not look like a pbrt scene file"
            ),
        ))
    }

    /// Scans a quoted string whose opening quote is at `at`.
    fn string(&mut self, at: usize) -> Result<Token, LexError> {
        let start = at + 1;
        let mut pos = start;
        let mut escaped = false;
        let unterminated = || (at, "unterminated string".to_string());
        loop {
            let text = self.win.text.as_str();
            let bytes = text.as_bytes();
            let mut i = pos - self.win.base;
            while i < bytes.len() && !matches!(bytes[i], b'"' | b'\\' | b'\n') {
                i += 1;
            }
            pos = self.win.base + i;
            // An escape needs the character after the backslash too.
            let need = if bytes.get(i) == Some(&b'\\') { 2 } else { 1 };
            if i + need > bytes.len() {
                // The string (or a backslash) runs to the end of the file
                if !self.grow(at, "string")? {
                    return Err(unterminated());
                }
                continue;
            }
            match bytes[i] {
                b'"' => {
                    Self::check_length(at, pos, "string")?;
                    return Ok(Token {
                        kind: TokKind::Str { escaped },
                        at,
                        start,
                        end: pos,
                    });
                }
                b'\\' => match text[i + 1..].chars().next() {
                    Some(c @ ('b' | 'f' | 'n' | 'r' | 't' | '\\' | '\'' | '"')) => {
                        escaped = true;
                        pos += 1 + c.len_utf8();
                    }
                    Some(c) if c != '\n' => {
                        return Err((pos, format!("unknown escape sequence \"\\{c}\" in string")))
                    }
                    _ => return Err(unterminated()),
                },
                _ => return Err(unterminated()),
            }
        }
    }

    /// The raw text of a token (a string's body still has its escapes).
    pub fn text(&self, t: &Token) -> &str {
        let base = self.win.base;
        t.start
            .checked_sub(base)
            .zip(t.end.checked_sub(base))
            .and_then(|(s, e)| self.win.text.get(s..e))
            .unwrap_or("")
    }

    /// A string token's value with escapes decoded.
    pub fn string_value(&self, t: &Token) -> Cow<'_, str> {
        let raw = self.text(t);
        match t.kind {
            TokKind::Str { escaped: true } => Cow::Owned(unescape(raw)),
            _ => Cow::Borrowed(raw),
        }
    }

    /// The location of offset `off` in this file.
    ///
    /// The parser asks for locations in order, while their text is in the window; an
    /// earlier offset is counted again from the start of the window, and one before the
    /// window gets the window's first location.
    pub fn loc(&mut self, off: usize) -> Loc {
        // An offset not read yet: read up to it, keeping the window.
        while off > self.win.end() && self.win.refill(self.win.base) {}
        let mut off = off.clamp(self.win.base, self.win.end());
        while !self.win.text.is_char_boundary(off - self.win.base) {
            off -= 1;
        }
        if off < self.counted.at {
            self.counted = self.at_base;
        }
        self.counted.advance(&self.win, off);
        let c = self.counted;
        let col = u32::try_from(c.col).unwrap_or(u32::MAX);
        Loc::new(self.win.src.clone(), c.line, col, c.line_start)
    }
}

/// Reads the numbers of a spectrum file (`wavelength value` pairs, `#`
/// comments allowed). `None` if something in it is not a number.
pub(crate) fn parse_number_file(text: &str) -> Option<Vec<f32>> {
    let mut out = Vec::new();
    let mut rest = trivia(text);
    while !rest.is_empty() {
        let (r, w) = take_till1::<_, _, ()>(|c: char| c.is_whitespace() || c == '#' || c == ',')
            .parse(rest)
            .ok()?;
        out.push(parse_f32(w)?);
        rest = trivia(r.trim_start_matches(','));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_float_path_is_correctly_rounded() {
        // Every accepted input must equal std's correctly rounded parse.
        let cases = [
            "0",
            "-0",
            "1",
            "-.5",
            "+3",
            "1e-3",
            "2.E4",
            "0.0460751",
            "-1.4",
            "12345678",
            "16777215",
            "0.725000",
            "1e10",
            "1e-10",
            "16777217",
            "16777219",
            "1.00000005960464477539",
            "33554435",
            "3.4028e3",
            "9.999999",
            "0.1",
            "0.3",
            "123.456e-7",
            "7e+2",
        ];
        for c in cases {
            let want: f32 = c.parse().unwrap();
            if let Some(got) = fast_f32(c.as_bytes()) {
                assert_eq!(got.to_bits(), want.to_bits(), "{c}");
            }
            assert_eq!(parse_f32(c).map(f32::to_bits), Some(want.to_bits()), "{c}");
        }
        // Pseudo-random decimals with up to 17 digits and exponents around the fast range
        let mut x: u64 = 0x9e3779b97f4a7c15;
        for _ in 0..300_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m = x % 100_000_000_000_000_000;
            let digits = 1 + (x >> 60) as u32 % 17;
            let m = m % 10u64.pow(digits);
            let e = ((x >> 40) % 61) as i32 - 30;
            let s = format!("{m}e{e}");
            let want: f32 = s.parse().unwrap();
            if let Some(got) = fast_f32(s.as_bytes()) {
                assert_eq!(got.to_bits(), want.to_bits(), "{s}");
            }
        }
        for bad in ["", "-", ".", "e5", "1e", "1.2.3", "1e+", "inf", "nan", "1x"] {
            assert_eq!(fast_f32(bad.as_bytes()), None, "{bad}");
        }
    }
    use std::path::PathBuf;

    fn lex(s: &str) -> Result<Vec<(TokKind, String)>, LexError> {
        let src = Arc::new(SourceFile::new(
            PathBuf::from("t"),
            PathBuf::new(),
            s.into(),
        ));
        let mut lx = Lexer::new(src);
        let mut out = Vec::new();
        while let Some(t) = lx.next_token()? {
            out.push((t.kind, lx.string_value(&t).into_owned()));
        }
        Ok(out)
    }

    #[test]
    fn tokens_and_comments() {
        let toks = lex("Shape \"sphere\"# c\n[1 -.5]#x\r\n\"a\\\"b\\n\"").unwrap();
        let kinds: Vec<_> = toks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(kinds, ["Shape", "sphere", "[", "1", "-.5", "]", "a\"b\n"]);
        assert_eq!(toks[1].0, TokKind::Str { escaped: false });
        assert_eq!(toks[6].0, TokKind::Str { escaped: true });
    }

    #[test]
    fn escapes() {
        let toks = lex(r#""\b\f\n\r\t\\\'\"" "..\\scenes\\x.png""#).unwrap();
        assert_eq!(toks[0].1, "\u{8}\u{c}\n\r\t\\'\"");
        assert_eq!(toks[1].1, "..\\scenes\\x.png");
    }

    #[test]
    fn string_errors() {
        assert_eq!(lex("\"abc").unwrap_err(), (0, "unterminated string".into()));
        assert_eq!(
            lex(" \"ab\nc\"").unwrap_err(),
            (1, "unterminated string".into())
        );
        assert_eq!(lex("\"a\\").unwrap_err().1, "unterminated string");
        assert_eq!(
            lex("\"a\\qb\"").unwrap_err(),
            (2, "unknown escape sequence \"\\q\" in string".into())
        );
    }

    #[test]
    fn numbers() {
        for (s, v) in [
            ("1", 1.0),
            ("-.5", -0.5),
            ("+3", 3.0),
            ("1e-3", 1e-3),
            ("2.E4", 2e4),
        ] {
            assert_eq!(parse_f32(s), Some(v), "{s}");
        }
        for s in [
            "1..0", "abc", "1e", "", "nan", "inf", "1,", "--1", "0x10", "1e999", "-1e39", "NaN",
            "infinity",
        ] {
            assert_eq!(parse_f32(s), None, "{s}");
        }
        assert!(number_error("1e999").contains("out of range for a 32-bit float"));
        assert!(number_error("-inf").contains("must be finite"));
        assert!(number_error("1x").starts_with("malformed number"));
        assert!(number_error(&"9".repeat(1000)).len() < 100);
        assert_eq!(parse_i32("42"), Some(42));
        assert_eq!(parse_i32("-7"), Some(-7));
        assert_eq!(parse_i32("2.9"), Some(2));
        assert_eq!(parse_i32("-2.9"), Some(-2));
        assert_eq!(parse_i32("1e3"), Some(1000));
        assert_eq!(parse_i32("1e30"), Some(i32::MAX));
        assert_eq!(parse_i32("x"), None);
    }

    #[test]
    fn locations() {
        let src = Arc::new(SourceFile::new(
            PathBuf::from("t"),
            PathBuf::new(),
            "ab\n\tcé d\n".into(),
        ));
        let mut lx = Lexer::new(src);
        let l = lx.loc(8);
        assert_eq!((l.line, l.col, &*l.line_text()), (2, 5, "\tcé d"));
        let l = lx.loc(1);
        assert_eq!((l.line, l.col), (1, 2));
    }

    #[test]
    fn number_file() {
        assert_eq!(
            parse_number_file("# c\n400 1\n500, 2 # x\n"),
            Some(vec![400.0, 1.0, 500.0, 2.0])
        );
        assert_eq!(parse_number_file("400 x"), None);
    }
}
