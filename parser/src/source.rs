//! Reading scene text through a bounded window.
//!
//! A scene file is never held in memory whole: the lexer sees a [`Window`] of its text that is
//! refilled as it is consumed, and a diagnostic re-reads just its own source line with
//! [`FileLine`]. Bytes that are not UTF-8 are decoded as `String::from_utf8_lossy` would decode
//! the whole file, so offsets, columns and messages do not depend on where blocks end.

use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

use crate::diag::SourceFile;

/// Default window size: text is read in steps of this many bytes.
pub(crate) const WINDOW: usize = 1 << 20;

/// Longest token (bare word or string) the window grows to hold.
pub(crate) const MAX_TOKEN: usize = 16 << 20;

/// Largest single read from a file.
const BLOCK: usize = 64 << 10;

/// Appends `bytes` to `out`, decoded as `String::from_utf8_lossy` does; calls
/// `replaced(end, len, newline)` after pushing a U+FFFD (ending at `out` length `end`) for `len`
/// bytes, `newline` telling whether a `\n` was pushed since the previous U+FFFD (or the call).
/// Unless `last`, an incomplete sequence at the very end is left undecoded: returns its length.
pub(crate) fn decode_lossy(
    bytes: &[u8],
    last: bool,
    out: &mut String,
    mut replaced: impl FnMut(usize, usize, bool),
) -> usize {
    let mut chunks = bytes.utf8_chunks().peekable();
    while let Some(chunk) = chunks.next() {
        out.push_str(chunk.valid());
        let bad = chunk.invalid();
        if bad.is_empty() {
            continue;
        }
        let incomplete = std::str::from_utf8(bad).is_err_and(|e| e.error_len().is_none());
        if !last && incomplete && chunks.peek().is_none() {
            return bad.len();
        }
        out.push(char::REPLACEMENT_CHARACTER);
        replaced(out.len(), bad.len(), chunk.valid().contains('\n'));
    }
    0
}

/// Where a window's bytes come from.
enum Input {
    /// A file on disk, read in blocks.
    File(File),
    /// The in-memory text of the [`SourceFile`], copied on from this offset.
    Memory(usize),
}

/// The part of a file's (decoded) text that the lexer is working on.
///
/// Offsets are absolute positions in the decoded text of the whole file; the window holds
/// those from `base` to [`Window::end`]. For a file with invalid UTF-8 these differ from byte
/// offsets in the file; [`Window::raw_offset`] converts.
pub(crate) struct Window {
    pub src: Arc<SourceFile>,
    input: Input,
    /// Decoded text from offset `base` on.
    pub text: String,
    pub base: usize,
    /// True once the input is exhausted (the window then ends where the file ends).
    pub eof: bool,
    /// How much to read at a time.
    size: usize,
    /// Read buffer; starts with the bytes of a UTF-8 sequence cut by the previous read.
    block: Vec<u8>,
    carry: usize,
    /// File offset minus decoded offset, at `base`.
    base_shift: isize,
    /// `(offset, shift)`: from decoded `offset` on, file offset minus decoded offset is
    /// `shift`, for the U+FFFD replacements after `base`. Only line starts (offsets just past a
    /// `\n`) are ever converted, so replacements with no `\n` between them share the entry of
    /// the last one: a string of a million invalid bytes needs one entry, not a million.
    shifts: Vec<(usize, isize)>,
    /// True if a `\n` was decoded after the offset of the last entry of `shifts`.
    newline_since_shift: bool,
    /// A read error, reported by the lexer.
    pub error: Option<io::Error>,
}

impl Window {
    /// A window on the file `file`, which `src` describes.
    pub fn file(src: Arc<SourceFile>, file: File, size: usize) -> Self {
        Self::new(src, Input::File(file), size)
    }

    /// A window on the in-memory text of `src`.
    pub fn memory(src: Arc<SourceFile>, size: usize) -> Self {
        Self::new(src, Input::Memory(0), size)
    }

    fn new(src: Arc<SourceFile>, input: Input, size: usize) -> Self {
        Window {
            src,
            input,
            text: String::new(),
            base: 0,
            eof: false,
            size: size.max(1),
            block: Vec::new(),
            carry: 0,
            base_shift: 0,
            shifts: Vec::new(),
            newline_since_shift: true,
            error: None,
        }
    }

    /// Offset just past the text in the window.
    pub fn end(&self) -> usize {
        self.base + self.text.len()
    }

    /// The byte offset in the file of decoded offset `off` (which must not be inside a
    /// U+FFFD that replaced invalid bytes).
    pub fn raw_offset(&self, off: usize) -> usize {
        let i = self.shifts.partition_point(|&(at, _)| at <= off);
        let shift = i
            .checked_sub(1)
            .map_or(self.base_shift, |i| self.shifts[i].1);
        off.saturating_add_signed(shift)
    }

    /// Drops the text before offset `keep` (a character boundary in the window) and reads
    /// more: up to the window size, or another window's worth when the window is already
    /// full (a long token). False at end of input.
    pub fn refill(&mut self, keep: usize) -> bool {
        if self.eof {
            return false;
        }
        let mut drop = keep.saturating_sub(self.base).min(self.text.len());
        while !self.text.is_char_boundary(drop) {
            drop -= 1;
        }
        if drop > 0 {
            self.text.drain(..drop);
            self.base += drop;
            let gone = self.shifts.partition_point(|&(at, _)| at <= self.base);
            if gone > 0 {
                self.base_shift = self.shifts[gone - 1].1;
                self.shifts.drain(..gone);
            }
        }
        let want = if self.text.len() < self.size {
            self.size - self.text.len()
        } else {
            self.size
        };
        let before = self.text.len();
        while self.text.len() == before && !self.eof {
            self.read(want);
        }
        self.text.len() > before
    }

    /// Reads and decodes up to `want` more bytes.
    fn read(&mut self, want: usize) {
        match &mut self.input {
            Input::Memory(at) => {
                let all = self.src.text().unwrap_or("");
                let mut end = at.saturating_add(want).min(all.len());
                while !all.is_char_boundary(end) {
                    end += 1;
                }
                self.text.push_str(&all[*at..end]);
                *at = end;
                self.eof = end == all.len();
            }
            Input::File(file) => {
                let c = self.carry;
                self.block.resize(c + want.min(BLOCK), 0);
                let n = match file.read(&mut self.block[c..]) {
                    Ok(n) => n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => return,
                    Err(e) => {
                        self.error = Some(e);
                        0
                    }
                };
                self.eof = n == 0;
                let (base, shifts) = (self.base, &mut self.shifts);
                let mut shift = shifts.last().map_or(self.base_shift, |s| s.1);
                let mut newline = self.newline_since_shift;
                let mut tail = self.text.len();
                let left = decode_lossy(
                    &self.block[..c + n],
                    self.eof,
                    &mut self.text,
                    |end, len, nl| {
                        shift += len as isize - char::REPLACEMENT_CHARACTER.len_utf8() as isize;
                        match shifts.last_mut() {
                            // No line starts between the two: the earlier entry is never used.
                            Some(last) if !(newline || nl) => *last = (base + end, shift),
                            _ => shifts.push((base + end, shift)),
                        }
                        newline = false;
                        tail = end;
                    },
                );
                self.newline_since_shift = newline || self.text[tail..].contains('\n');
                self.block.copy_within(c + n - left..c + n, 0);
                self.carry = left;
            }
        }
    }
}

/// The characters of one line of a file, from byte offset `start` up to the next `\n`,
/// decoded as the lexer decodes the file. The file is read in small blocks as the characters
/// are consumed, so a huge line (an inline mesh) is never held whole. A file that cannot be
/// read (any more) gives no characters.
pub(crate) struct FileLine {
    file: Option<File>,
    /// Decoded characters of the last block and the index of the next one.
    chars: String,
    next: usize,
    /// The start of a UTF-8 sequence cut by the last block.
    carry: Vec<u8>,
    /// True once the end of the line (or file) has been read.
    done: bool,
}

impl FileLine {
    pub fn open(path: &Path, start: usize) -> Self {
        let file = File::open(path).and_then(|mut f| {
            f.seek(SeekFrom::Start(start as u64))?;
            Ok(f)
        });
        FileLine {
            done: file.is_err(),
            file: file.ok(),
            chars: String::new(),
            next: 0,
            carry: Vec::new(),
        }
    }

    /// Decodes the next block of the line into `chars`.
    fn fill(&mut self) {
        let mut raw = [0u8; 4096];
        let c = self.carry.len();
        raw[..c].copy_from_slice(&self.carry);
        let n = loop {
            let Some(file) = self.file.as_mut() else {
                break 0;
            };
            match file.read(&mut raw[c..]) {
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                r => break r.unwrap_or(0),
            }
        };
        let mut bytes = &raw[..c + n];
        if let Some(i) = bytes[c..].iter().position(|&b| b == b'\n') {
            bytes = &bytes[..c + i];
            self.done = true;
        }
        self.done |= n == 0;
        self.chars.clear();
        self.next = 0;
        let left = decode_lossy(bytes, self.done, &mut self.chars, |_, _, _| {});
        self.carry = bytes[bytes.len() - left..].to_vec();
    }
}

impl Iterator for FileLine {
    type Item = char;

    fn next(&mut self) -> Option<char> {
        loop {
            if let Some(c) = self.chars[self.next..].chars().next() {
                self.next += c.len_utf8();
                return Some(c);
            }
            if self.done {
                return None;
            }
            self.fill();
        }
    }
}

/// Opens `path` for reading, refusing devices and pipes (`/dev/zero` would never end).
pub(crate) fn open_regular_file(path: &Path) -> io::Result<File> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(io::Error::other("not a regular file"));
    }
    File::open(path)
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    #[test]
    fn split_decoding_matches_whole_decoding() {
        let bytes = b"a\xe2\x82\xacb\xff\xe2\x82c\xf0\x9f\x98\x80\xed\xa0\x80d\xe2";
        let whole = String::from_utf8_lossy(bytes);
        for cut in 0..=bytes.len() {
            let mut out = String::new();
            let left = decode_lossy(&bytes[..cut], false, &mut out, |_, _, _| {});
            decode_lossy(&bytes[cut - left..], true, &mut out, |_, _, _| {});
            assert_eq!(out, whole, "cut at {cut}");
        }
    }

    #[test]
    fn invalid_bytes_between_line_starts_share_one_shift() {
        // A string of invalid bytes once took 16 bytes of offset table per byte.
        let mut bytes = b"Shape \"s\" \"string s\" \"".to_vec();
        bytes.extend(std::iter::repeat_n(b'\xff', 100_000));
        bytes.extend_from_slice(b"\"\n\xff\xfex\xff\n#\xe2\x82\n\n ok\n");
        let path = std::env::temp_dir().join(format!("pbrt-shifts-{}.pbrt", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        let src = Arc::new(SourceFile::on_disk(path.clone(), PathBuf::new()));
        let mut win = Window::file(src, File::open(&path).unwrap(), 1 << 20);
        while win.refill(0) {}
        std::fs::remove_file(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert_eq!(win.text, text);
        // One entry per line with replacements: the string, "\xff\xfex\xff" and "#\xe2\x82"
        assert_eq!(win.shifts.len(), 3);
        // Every line start still maps to its byte offset in the file.
        let raw_starts = bytes.iter().enumerate().filter(|&(_, &b)| b == b'\n');
        let starts = text.match_indices('\n');
        for ((raw, _), (at, _)) in raw_starts.zip(starts) {
            assert_eq!(win.raw_offset(at + 1), raw + 1);
        }
    }
}
