//! Showing input text safely: every character of a file, a string literal or a file name that
//! could act on a terminal or a document instead of being seen is replaced by a visible escape.
//!
//! A data file is whatever the field tool, a colleague or an attacker wrote: an `ESC [ 2 J` in a
//! Benkelman row clears the engineer's screen when a diagnostic quotes the row, an `ESC ] 0 ;`
//! sets the terminal's title, and a right-to-left override (U+202E) makes `1.20` read as
//! `02.1`. So the unsafe characters ([`is_unsafe`]) are shown as
//!
//! - C0 controls and DEL as their Unicode control pictures (`ESC` → `␛`, NUL → `␀`, DEL → `␡`):
//!   one visible character each, so columns counted in characters stay right;
//! - C1 controls, bidirectional overrides and isolates, and the line and paragraph separators
//!   as `\u{…}` (there is no picture for them).
//!
//! Tab and line feed stay (they only move the cursor forward); a lone carriage return becomes a
//! line feed in source snippets (it ends a line there) and `␍` elsewhere.
//!
//! [`DisplayText`] escapes a whole file and maps byte offsets between the file and its
//! escaped form; [`SafeSource`] is the miette source every dvti diagnostic renders from, so
//! labels land on the same characters whatever was escaped before them.

use std::borrow::Cow;
use std::sync::Arc;

use miette::{MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};

/// Most characters of input text a message quotes ([`excerpt`]).
pub const EXCERPT_CHARS: usize = 40;

/// True for a character that must not reach a terminal or a report as it is: C0 controls
/// (tab and line feed included — callers keep them where they are harmless), DEL, C1
/// controls, the bidirectional embeddings, overrides and isolates, and the Unicode line and
/// paragraph separators.
pub fn is_unsafe(c: char) -> bool {
    matches!(
        c,
        '\u{0}'..='\u{1f}'
            | '\u{7f}'..='\u{9f}'
            | '\u{202a}'..='\u{202e}'
            | '\u{2066}'..='\u{2069}'
            | '\u{2028}'
            | '\u{2029}'
    )
}

/// Appends the visible form of an unsafe character.
fn push_escape(out: &mut String, c: char) {
    match c {
        '\u{0}'..='\u{1f}' => out.push(char::from_u32(0x2400 + c as u32).unwrap_or('\u{fffd}')),
        '\u{7f}' => out.push('\u{2421}'),
        _ => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
    }
}

/// Escapes `s` for a message, label or help line: every unsafe character except tab and line
/// feed. Borrows when there is nothing to escape.
pub fn escape_text(s: &str) -> Cow<'_, str> {
    escape_with(s, |c| c != '\n' && c != '\t' && is_unsafe(c))
}

/// Escapes `s` for one line (a file name, a table cell): every unsafe character, tab and line
/// feed included.
pub fn escape_line(s: &str) -> Cow<'_, str> {
    escape_with(s, is_unsafe)
}

fn escape_with(s: &str, unsafe_char: impl Fn(char) -> bool) -> Cow<'_, str> {
    if !s.chars().any(&unsafe_char) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if unsafe_char(c) {
            push_escape(&mut out, c);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A path as one line of output shows it (unsafe characters escaped).
pub fn path_line(p: &std::path::Path) -> String {
    escape_line(&p.display().to_string()).into_owned()
}

/// At most [`EXCERPT_CHARS`] characters of `s`, escaped for one line, with `…` when cut: how a
/// message quotes a field, a token or a header of an input file.
pub fn excerpt(s: &str) -> String {
    let mut chars = s.char_indices();
    match chars.nth(EXCERPT_CHARS) {
        None => escape_line(s).into_owned(),
        Some((cut, _)) => format!("{}…", escape_line(&s[..cut])),
    }
}

/// One character of the original text that the display text writes differently.
#[derive(Debug, Clone, Copy)]
struct Replaced {
    /// Byte offset in the original text.
    from: usize,
    /// Its length there.
    from_len: usize,
    /// Byte offset of its escape in the display text.
    to: usize,
    /// The escape's length.
    to_len: usize,
}

/// A whole file escaped for display (line breaks kept, a lone `\r` shown as a line break),
/// with the byte offsets of every character it replaced.
#[derive(Debug, Clone)]
pub struct DisplayText {
    text: Arc<str>,
    replaced: Vec<Replaced>,
}

impl DisplayText {
    /// Escapes `original`. Line feeds, tabs and `\r\n` stay; a lone `\r` becomes `\n` (it ends
    /// a line in every reader; shown raw it would move the cursor back over the line).
    pub fn new(original: &str) -> DisplayText {
        let unsafe_char = |c: char| c != '\n' && c != '\t' && is_unsafe(c);
        if !original.chars().any(unsafe_char) {
            return DisplayText {
                text: Arc::from(original),
                replaced: Vec::new(),
            };
        }
        let mut text = String::with_capacity(original.len() + 16);
        let mut replaced = Vec::new();
        let mut chars = original.char_indices().peekable();
        while let Some((i, c)) = chars.next() {
            if c == '\r' {
                // Same length either way: no offset moves.
                let crlf = chars.peek().is_some_and(|&(_, n)| n == '\n');
                text.push(if crlf { '\r' } else { '\n' });
            } else if unsafe_char(c) {
                let to = text.len();
                push_escape(&mut text, c);
                replaced.push(Replaced {
                    from: i,
                    from_len: c.len_utf8(),
                    to,
                    to_len: text.len() - to,
                });
            } else {
                text.push(c);
            }
        }
        DisplayText {
            text: Arc::from(text),
            replaced,
        }
    }

    /// The escaped text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The display offset of an original byte offset (inside a replaced character: the end of
    /// its escape).
    pub fn to_display(&self, offset: usize) -> usize {
        let k = self.replaced.partition_point(|r| r.from < offset);
        match k.checked_sub(1).map(|i| self.replaced[i]) {
            None => offset,
            Some(r) if offset < r.from + r.from_len => r.to + r.to_len,
            Some(r) => r.to + r.to_len + (offset - r.from - r.from_len),
        }
    }

    /// The original offset of a display byte offset (inside an escape: the end of the
    /// character it replaced).
    pub fn to_original(&self, offset: usize) -> usize {
        let k = self.replaced.partition_point(|r| r.to < offset);
        match k.checked_sub(1).map(|i| self.replaced[i]) {
            None => offset,
            Some(r) if offset < r.to + r.to_len => r.from + r.from_len,
            Some(r) => r.from + r.from_len + (offset - r.to - r.to_len),
        }
    }
}

/// How the column in a rendered `file:line:column` is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Columns {
    /// Bytes from the line start (miette's own count; `.dvti` diagnostics use it).
    Bytes,
    /// Characters from the line start (the data readers' `file:line:column` messages).
    Chars,
}

/// A named source for miette that shows the escaped text. Spans given to miette must be
/// mapped with [`SafeSource::span`]; the reported line and column are those of the original.
#[derive(Debug, Clone)]
pub struct SafeSource {
    name: String,
    original: Arc<str>,
    display: Arc<DisplayText>,
    columns: Columns,
}

impl SafeSource {
    /// A source named `name` (escaped here) over `original`, already escaped as `display`.
    pub fn new(
        name: &str,
        original: Arc<str>,
        display: Arc<DisplayText>,
        columns: Columns,
    ) -> SafeSource {
        SafeSource {
            name: escape_line(name).into_owned(),
            original,
            display,
            columns,
        }
    }

    /// The escaped name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The display span of an original span (byte offset, length).
    pub fn span(&self, offset: usize, len: usize) -> SourceSpan {
        let start = self.display.to_display(offset);
        let end = self.display.to_display(offset + len).max(start);
        SourceSpan::new(start.into(), end - start)
    }

    /// Column (0-based) of an original offset, counted as this source counts.
    fn column(&self, offset: usize) -> Option<usize> {
        let offset = offset.min(self.original.len());
        let head = self.original.get(..offset)?;
        let line_start = head.rfind(['\n', '\r']).map_or(0, |i| i + 1);
        let line = &head[line_start..];
        Some(match self.columns {
            Columns::Bytes => line.len(),
            Columns::Chars => line.chars().count(),
        })
    }
}

impl SourceCode for SafeSource {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let inner = self.display.text().as_bytes().read_span(
            span,
            context_lines_before,
            context_lines_after,
        )?;
        // miette asks for the header's `line:column` with no context lines.
        let column = if context_lines_before == 0 {
            self.column(self.display.to_original(span.offset()))
                .unwrap_or(inner.column())
        } else {
            inner.column()
        };
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            *inner.span(),
            inner.line(),
            column,
            inner.line_count(),
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_become_visible_and_safe_text_is_borrowed() {
        assert_eq!(escape_text("a\u{1b}[2Jb\u{7}"), "a␛[2Jb␇");
        assert_eq!(
            escape_text("x\u{9b}y\u{202e}z\u{7f}"),
            "x\\u{9b}y\\u{202e}z␡"
        );
        assert_eq!(escape_text("tab\tline\nok"), "tab\tline\nok");
        assert_eq!(escape_line("tab\tline\n"), "tab␉line␊");
        assert!(matches!(escape_text("plain ö text"), Cow::Borrowed(_)));
    }

    #[test]
    fn excerpts_are_short_and_escaped() {
        assert_eq!(excerpt("short"), "short");
        let long = "a".repeat(50);
        assert_eq!(excerpt(&long), format!("{}…", "a".repeat(40)));
        assert_eq!(excerpt("\u{1b}]0;PWNED\u{7}"), "␛]0;PWNED␇");
    }

    #[test]
    fn offsets_map_both_ways_around_escapes() {
        let original = "a\u{1b}b\u{202e}c\rd\r\ne";
        let d = DisplayText::new(original);
        assert_eq!(d.text(), "a␛b\\u{202e}c\nd\r\ne");
        for (i, c) in original.char_indices() {
            let j = d.to_display(i);
            assert_eq!(d.to_original(j), i, "offset {i}");
            if !is_unsafe(c) {
                assert_eq!(d.text()[j..].chars().next(), Some(c), "offset {i}");
            }
        }
        assert_eq!(d.to_display(original.len()), d.text().len());
    }
}
