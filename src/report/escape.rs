//! Escaping report text for markdown and HTML.
//!
//! Titles, paragraphs, captions and cells are plain text with `code` spans between backticks,
//! and they quote what the engineer and the data files wrote: case labels, file names, column
//! headers. None of that may act on the document: a `label = "<script>…"` must show as those
//! characters in `report.md` and `report.html`, a `[link](…)` must not become a link, and a
//! control character must not reach the file (see [`crate::diag::text`]).
//!
//! For markdown, [`md_text`] rebuilds the text from its pieces: each code span is written as a
//! code span (its content is literal in markdown), and every character of the plain text that
//! markdown would read as syntax is backslash-escaped. So the structure of the output is
//! decided here, whatever characters the quoted strings hold.

use crate::diag::text::escape_text;

/// Where markdown text goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MdContext {
    /// A paragraph: line breaks kept.
    Block,
    /// A heading or caption: one line.
    Line,
    /// The text of a link or an image (its alt text): one line, brackets escaped.
    LinkText,
    /// A table cell: one line, `|` escaped even inside code spans (GFM splits cells first).
    Cell,
}

/// Markdown for report text: code spans kept, everything else escaped.
pub fn md_text(s: &str, ctx: MdContext) -> String {
    let s = escape_text(s);
    let s = if ctx != MdContext::Block {
        s.replace(['\n', '\r'], " ")
    } else {
        s.into_owned()
    };
    let mut pieces: Vec<&str> = s.split('`').collect();
    // An unpaired last backtick opens nothing: it is literal text.
    let stray = pieces.len() % 2 == 0;
    let mut out = String::with_capacity(s.len() + 8);
    // Only a paragraph's text begins lines; a heading, caption or cell follows its marker.
    let mut line_start = ctx == MdContext::Block;
    let last = pieces.len() - 1;
    for (i, piece) in pieces.iter_mut().enumerate() {
        if i % 2 == 0 {
            md_plain(&mut out, piece, &mut line_start, ctx);
        } else if stray && i == last {
            out.push_str("\\`");
            md_plain(&mut out, piece, &mut line_start, ctx);
        } else if piece.is_empty() {
            out.push_str("\\`\\`");
            line_start = false;
        } else {
            out.push('`');
            if ctx == MdContext::Cell {
                out.push_str(&piece.replace('|', "\\|"));
            } else {
                out.push_str(piece);
            }
            out.push('`');
            line_start = false;
        }
    }
    out
}

/// Appends plain text with markdown syntax escaped; `line_start` tracks whether the next
/// character begins a line (where `#`, `-`, `+`, `=`, `>`, `|` and `1.` start blocks).
fn md_plain(out: &mut String, s: &str, line_start: &mut bool, ctx: MdContext) {
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if *line_start && !matches!(c, ' ' | '\t' | '\n') {
            *line_start = false;
            if matches!(c, '#' | '-' | '+' | '=' | '>' | '|') {
                out.push('\\');
                out.push(c);
                i += 1;
                continue;
            }
            if c.is_ascii_digit() {
                // `12.` or `12)` at a line start is an ordered list item.
                let digits = chars[i..].iter().take_while(|d| d.is_ascii_digit()).count();
                out.extend(&chars[i..i + digits]);
                i += digits;
                if matches!(chars.get(i), Some('.' | ')')) {
                    out.push('\\');
                }
                continue;
            }
        }
        if c == '\n' {
            *line_start = true;
        } else if inline_syntax(&chars, i, ctx) {
            out.push('\\');
        }
        out.push(c);
        i += 1;
    }
}

/// True when `chars[i]` would be read as inline markdown: a backslash escape, emphasis
/// (`*`, `~`, `_` at a word boundary), raw HTML or an autolink (`<`), an entity (`&lt;`), or
/// the end of a link text (`](`, `][`, `]:`; without it no `[` opens a link). Brackets are
/// always escaped inside a link text, and `|` inside a table cell.
fn inline_syntax(chars: &[char], i: usize, ctx: MdContext) -> bool {
    let next = chars.get(i + 1).copied();
    let word = |c: Option<char>| c.is_some_and(char::is_alphanumeric);
    match chars[i] {
        '\\' | '*' | '~' | '<' => true,
        '&' => next.is_some_and(|n| n.is_ascii_alphanumeric() || n == '#'),
        '_' => !(word(i.checked_sub(1).map(|k| chars[k])) && word(next)),
        '[' => ctx == MdContext::LinkText,
        ']' => ctx == MdContext::LinkText || matches!(next, Some('(' | '[' | ':')),
        '|' => ctx == MdContext::Cell,
        _ => false,
    }
}

/// Escapes text for HTML content and attribute values (control characters made visible).
pub fn html_text(s: &str) -> String {
    let s = escape_text(s);
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn html_links_and_blocks_in_plain_text_are_escaped() {
        assert_eq!(
            md_text(
                "<script>alert(1)</script> & [x](http://e)",
                MdContext::Block
            ),
            "\\<script>alert(1)\\</script> & [x\\](http://e)"
        );
        assert_eq!(
            md_text("&lt; [%] [a]: b", MdContext::Line),
            "\\&lt; [%] [a\\]: b"
        );
        assert_eq!(md_text("a [b] c", MdContext::LinkText), "a \\[b\\] c");
        assert_eq!(
            md_text("c_pad and _x_", MdContext::Block),
            "c_pad and \\_x\\_"
        );
        assert_eq!(
            md_text("# heading\n1. item\n| a | b", MdContext::Block),
            "\\# heading\n1\\. item\n\\| a | b"
        );
    }

    #[test]
    fn code_spans_stay_and_stray_backticks_cannot_open_one() {
        assert_eq!(
            md_text("case `soft <b>` here", MdContext::Block),
            "case `soft <b>` here"
        );
        assert_eq!(md_text("a ` <b>", MdContext::Block), "a \\` \\<b>");
        assert_eq!(md_text("a\n> quote", MdContext::Line), "a > quote");
        assert_eq!(md_text("`a|b` | c", MdContext::Cell), "`a\\|b` \\| c");
        assert_eq!(md_text("-0.004", MdContext::Cell), "-0.004");
        assert_eq!(md_text("x\u{1b}[2J", MdContext::Block), "x␛[2J");
    }

    #[test]
    fn html_gets_entities_and_visible_controls() {
        assert_eq!(
            html_text("<a href='x'>&\u{7}"),
            "&lt;a href=&#39;x&#39;&gt;&amp;␇"
        );
    }
}
