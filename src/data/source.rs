//! Decoded file text with line bookkeeping, shared by every reader.
//!
//! Field tools write files in whatever the machine had: UTF-8 with or without a byte-order mark,
//! Windows-1252 (German umlauts in `Pfeilhöhe`), Excel's "Unicode text" (UTF-16 with a BOM), and
//! `\n`, `\r\n` or lone `\r` line ends. [`SourceText`] decodes all of them into one `str` and
//! keeps the offsets that diagnostics point into, so a span always refers to the decoded text
//! miette shows.

use std::sync::{Arc, OnceLock};

use super::error::{DataError, DataErrorKind};
use crate::diag::text::{Columns, DisplayText, SafeSource};
use crate::input::{InputError, InputKind};

/// The text encoding a file was decoded from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Encoding {
    /// UTF-8 (with or without a byte-order mark).
    Utf8,
    /// UTF-16 little endian, recognised by its byte-order mark.
    Utf16Le,
    /// UTF-16 big endian, recognised by its byte-order mark.
    Utf16Be,
    /// Not valid UTF-8: read as Windows-1252 (a superset of Latin-1 for printable text).
    Windows1252,
}

/// One line of a source file, without its line terminator.
#[derive(Debug, Clone, Copy)]
pub struct Line<'a> {
    /// 1-based line number.
    pub number: usize,
    /// Byte offset of the line's first character in the decoded text.
    pub start: usize,
    /// The line's text (no `\r` or `\n`).
    pub text: &'a str,
}

/// One field of a separated line, trimmed of surrounding blanks.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// The trimmed text (quotes removed for a quoted field; `""` stays doubled inside).
    pub text: &'a str,
    /// Byte offset of the trimmed text in the decoded source.
    pub start: usize,
    /// Byte offset one past the trimmed text.
    pub end: usize,
}

impl Field<'_> {
    /// The byte range of the field, widened to one character when the field is empty so a
    /// label still shows.
    pub fn span(&self) -> (usize, usize) {
        (self.start, (self.end - self.start).max(1))
    }
}

/// A decoded file: its display name, its text and where each line starts.
#[derive(Debug, Clone)]
pub struct SourceText {
    name: String,
    text: Arc<str>,
    encoding: Encoding,
    line_starts: Vec<usize>,
    /// The text escaped for display, made when the first diagnostic quotes the file.
    display: OnceLock<Arc<DisplayText>>,
}

const WINDOWS_1252_HIGH: [char; 32] = [
    '€', '\u{81}', '‚', 'ƒ', '„', '…', '†', '‡', 'ˆ', '‰', 'Š', '‹', 'Œ', '\u{8d}', 'Ž', '\u{8f}',
    '\u{90}', '‘', '’', '“', '”', '•', '–', '—', '˜', '™', 'š', '›', 'œ', '\u{9d}', 'ž', 'Ÿ',
];

fn decode_utf16(bytes: &[u8], little_endian: bool) -> String {
    let units = bytes.chunks(2).map(|pair| {
        let (a, b) = (pair[0], pair.get(1).copied().unwrap_or(0));
        if little_endian {
            u16::from_le_bytes([a, b])
        } else {
            u16::from_be_bytes([a, b])
        }
    });
    char::decode_utf16(units)
        .map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER))
        .collect()
}

fn decode_windows_1252(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|&b| match b {
            0x80..=0x9f => WINDOWS_1252_HIGH[usize::from(b - 0x80)],
            _ => char::from(b),
        })
        .collect()
}

impl SourceText {
    /// Decodes `bytes` read from the file shown as `name` (usually the path as the user gave it).
    pub fn from_bytes(name: impl Into<String>, bytes: &[u8]) -> Self {
        let (text, encoding) = if let Some(rest) = bytes.strip_prefix(&[0xef, 0xbb, 0xbf]) {
            match std::str::from_utf8(rest) {
                Ok(s) => (s.to_owned(), Encoding::Utf8),
                Err(_) => (decode_windows_1252(rest), Encoding::Windows1252),
            }
        } else if let Some(rest) = bytes.strip_prefix(&[0xff, 0xfe]) {
            (decode_utf16(rest, true), Encoding::Utf16Le)
        } else if let Some(rest) = bytes.strip_prefix(&[0xfe, 0xff]) {
            (decode_utf16(rest, false), Encoding::Utf16Be)
        } else {
            match std::str::from_utf8(bytes) {
                Ok(s) => (s.to_owned(), Encoding::Utf8),
                Err(_) => (decode_windows_1252(bytes), Encoding::Windows1252),
            }
        };
        Self::from_string(name, text, encoding)
    }

    /// Wraps text that is already decoded.
    pub fn from_str(name: impl Into<String>, text: &str) -> Self {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        Self::from_string(name, text.to_owned(), Encoding::Utf8)
    }

    fn from_string(name: impl Into<String>, text: String, encoding: Encoding) -> Self {
        let bytes = text.as_bytes();
        let mut line_starts = vec![0];
        let mut i = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'\r' if bytes.get(i + 1) == Some(&b'\n') => {
                    i += 2;
                    line_starts.push(i);
                }
                b'\r' | b'\n' => {
                    i += 1;
                    line_starts.push(i);
                }
                _ => i += 1,
            }
        }
        // A final line terminator does not open another line.
        if line_starts.len() > 1 && line_starts.last() == Some(&bytes.len()) {
            line_starts.pop();
        }
        Self {
            name: name.into(),
            text: Arc::from(text),
            encoding,
            line_starts,
            display: OnceLock::new(),
        }
    }

    /// Reads and decodes the file that should be `what` ("a Benkelman CSV") through
    /// [`crate::input::read`]: a missing, non-regular, oversized or binary file becomes a
    /// [`DataError`] naming the path, and no byte of a binary file is quoted.
    pub fn read(path: &std::path::Path, what: &'static str) -> Result<Self, DataError> {
        let name = path.display().to_string();
        let kind = InputKind::data(what);
        match crate::input::read(path, kind) {
            Ok(bytes) => Ok(Self::from_bytes(name, &bytes)),
            Err(e) => Err(input_error(name, &e, kind)),
        }
    }

    /// The file's display name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The decoded text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The shared decoded text (cheap to clone into diagnostics).
    pub fn shared_text(&self) -> Arc<str> {
        Arc::clone(&self.text)
    }

    /// The file as a miette source: escaped for display, columns counted in characters of
    /// the decoded text (as in the `file:line:column` messages).
    pub fn safe_source(&self) -> SafeSource {
        let display = self
            .display
            .get_or_init(|| Arc::new(DisplayText::new(&self.text)));
        SafeSource::new(
            &self.name,
            Arc::clone(&self.text),
            Arc::clone(display),
            Columns::Chars,
        )
    }

    /// The encoding the bytes were decoded from.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// Iterates over the lines, terminators removed.
    pub fn lines(&self) -> impl Iterator<Item = Line<'_>> + '_ {
        let text: &str = &self.text;
        self.line_starts.iter().enumerate().map(move |(i, &start)| {
            let end = self.line_starts.get(i + 1).copied().unwrap_or(text.len());
            let raw = text.get(start..end).unwrap_or("");
            let trimmed = raw.trim_end_matches(['\n', '\r']);
            Line {
                number: i + 1,
                start,
                text: trimmed,
            }
        })
    }

    /// 1-based (line, column) of a byte offset; the column counts characters.
    pub fn location(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let idx = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        };
        let start = self.line_starts.get(idx).copied().unwrap_or(0);
        let column = self
            .text
            .get(start..offset)
            .map(|s| s.chars().count())
            .unwrap_or(0);
        (idx + 1, column + 1)
    }

    /// Byte range (offset, length ≥ 1) of a 1-based line's text, for a label on a whole row.
    pub fn line_span(&self, line: usize) -> (usize, usize) {
        let start = line
            .checked_sub(1)
            .and_then(|i| self.line_starts.get(i))
            .copied()
            .unwrap_or(self.text.len());
        let end = self.line_end(start);
        (start, (end - start).max(1))
    }

    /// Byte offset one past the last character of the line starting at `line_start`.
    pub fn line_end(&self, line_start: usize) -> usize {
        let rest = self.text.get(line_start..).unwrap_or("");
        line_start + rest.find(['\r', '\n']).unwrap_or(rest.len())
    }

    /// Builds an error with a label on `span` (byte offset, length).
    pub fn error(
        &self,
        kind: DataErrorKind,
        span: (usize, usize),
        message: impl Into<String>,
        label: impl Into<String>,
        help: Option<String>,
    ) -> DataError {
        // Clamp so a label one past the end (an empty last field) never leaves the text.
        let offset = span.0.min(self.text.len());
        let mut len = span.1.min(self.text.len() - offset);
        while !self.text.is_char_boundary(offset + len) {
            len += 1;
        }
        let (line, column) = self.location(offset);
        DataError::at(
            self,
            kind,
            (offset, len),
            (line, column),
            message.into(),
            label.into(),
            help,
        )
    }
}

/// The reader's error for a file that could not be read as `kind`.
pub fn input_error(name: String, e: &InputError, kind: InputKind) -> DataError {
    let kind_of = match e {
        InputError::NotFound | InputError::Io(_) => DataErrorKind::Io,
        InputError::NotRegular(_) => DataErrorKind::NotAFile,
        InputError::TooLarge { .. } => DataErrorKind::TooLarge,
        InputError::Binary(_) => DataErrorKind::Binary,
    };
    let help = match e {
        InputError::NotFound => {
            Some("check the path; relative paths are taken from the scenario file".into())
        }
        _ => e.help(kind),
    };
    let message = match e {
        InputError::NotFound => "cannot read the file: it does not exist".to_owned(),
        InputError::Io(io) => format!("cannot read the file: {io}"),
        _ => format!("the file {}", e.predicate(kind)),
    };
    DataError::without_location(kind_of, name, message, help)
}

/// Splits `line` at `sep`, trimming blanks around each field. A field that starts with `"` runs
/// to its closing quote, so quoted separators stay inside it. Offsets are absolute.
pub fn split_fields<'a>(line: &Line<'a>, sep: char) -> Vec<Field<'a>> {
    let text = line.text;
    let mut fields = Vec::new();
    let mut pos = 0;
    loop {
        let rest = &text[pos..];
        let lead = rest.len() - rest.trim_start_matches([' ', '\t']).len();
        // Tabs are blanks only when they are not the separator.
        let lead = if sep == '\t' {
            rest.len() - rest.trim_start_matches(' ').len()
        } else {
            lead
        };
        let body_start = pos + lead;
        let body = &text[body_start..];
        let (field_text, field_start, next) = if let Some(inner) = body.strip_prefix('"') {
            // Quoted field: find the closing quote that is not doubled.
            let bytes = inner.as_bytes();
            let mut i = 0;
            let mut close = None;
            while i < bytes.len() {
                if bytes[i] == b'"' {
                    if bytes.get(i + 1) == Some(&b'"') {
                        i += 2;
                        continue;
                    }
                    close = Some(i);
                    break;
                }
                i += 1;
            }
            match close {
                Some(c) => {
                    let after = body_start + 1 + c + 1;
                    let tail = &text[after..];
                    let next = tail.find(sep).map(|k| after + k);
                    (&inner[..c], body_start + 1, next)
                }
                None => {
                    // Unclosed quote: keep it as text, the reader will report a bad value.
                    let next = body.find(sep).map(|k| body_start + k);
                    let end = next.unwrap_or(text.len());
                    (text[body_start..end].trim_end(), body_start, next)
                }
            }
        } else {
            let next = body.find(sep).map(|k| body_start + k);
            let end = next.unwrap_or(text.len());
            let raw = &text[body_start..end];
            let trimmed = if sep == '\t' {
                raw.trim_end_matches(' ')
            } else {
                raw.trim_end_matches([' ', '\t'])
            };
            (trimmed, body_start, next)
        };
        fields.push(Field {
            text: field_text,
            start: line.start + field_start,
            end: line.start + field_start + field_text.len(),
        });
        match next {
            Some(n) => pos = n + sep.len_utf8(),
            None => break,
        }
    }
    fields
}

/// True for a line that holds nothing but blanks and separators (Excel writes `;;;;` for an
/// empty spreadsheet row).
pub fn is_blank(text: &str) -> bool {
    text.chars()
        .all(|c| c.is_whitespace() || c == ';' || c == ',')
}

/// True for a `#` comment line (leading blanks allowed).
pub fn is_comment(text: &str) -> bool {
    text.trim_start().starts_with('#')
}
