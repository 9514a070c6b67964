//! Syntax: `grammar/dvti.pest` → pest pairs → [`ast::Module`] with spans, plus the
//! canonical formatter ([`fmt::format_module`]).
//!
//! [`parse`] never panics, whatever bytes it is given (property-tested in
//! `tests/lang/fuzz.rs`); malformed input is a [`SyntaxError`].

pub mod ast;
pub mod erase;
mod errors;
pub mod fmt;
mod parser;
mod trivia;

use std::borrow::Cow;

pub use ast::{FileId, Span};
pub use erase::EraseSpans;
pub use parser::{parse, SyntaxError, MAX_NESTING};

/// Parses and formats `text` in one step (the core of `dvti fmt`).
pub fn format_source(text: &str) -> Result<String, Box<SyntaxError>> {
    let m = parse(text, FileId(0))?;
    Ok(fmt::format_module(&m))
}

/// `text` with every lone `\r` (the line end of old Mac editors) replaced by `\n`; `\r\n` and
/// `\n` stay. The replacement has the same length, so offsets into `text` stay valid; the
/// parser, the comment finder and the line counting of diagnostics then see the same lines.
pub fn normalize_line_ends(text: &str) -> Cow<'_, str> {
    let bytes = text.as_bytes();
    let lone = |i: usize| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n');
    if !(0..bytes.len()).any(lone) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\r' && chars.peek() != Some(&'\n') {
            out.push('\n');
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}
