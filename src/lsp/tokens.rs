//! Semantic tokens: comments, strings, numbers, units, keywords and field names, read by a
//! small lexer over the text (it works on a file that does not parse).

use super::text::LineIndex;
use lsp_types::{SemanticToken, SemanticTokenType, SemanticTokensLegend};

/// The token types, in legend order.
pub const TYPES: [SemanticTokenType; 6] = [
    SemanticTokenType::COMMENT,
    SemanticTokenType::STRING,
    SemanticTokenType::NUMBER,
    SemanticTokenType::KEYWORD,
    SemanticTokenType::PROPERTY,
    SemanticTokenType::TYPE,
];

/// The legend the server announces.
pub fn legend() -> SemanticTokensLegend {
    SemanticTokensLegend {
        token_types: TYPES.to_vec(),
        token_modifiers: Vec::new(),
    }
}

const KEYWORDS: [&str; 5] = ["use", "let", "extends", "as", "stdlib"];

/// (start, end, type index) of every token, in order.
fn lex(text: &str) -> Vec<(usize, usize, u32)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut after_number = false;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            let e = text[i..].find('\n').map_or(text.len(), |n| i + n);
            out.push((i, e, 0));
            i = e;
        } else if c == b'"' {
            let e = text[i + 1..]
                .find(['"', '\n'])
                .map_or(text.len(), |n| i + 1 + n + 1)
                .min(text.len());
            out.push((i, e, 1));
            i = e;
        } else if c.is_ascii_digit() {
            let e = i + text[i..]
                .find(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '.' || ch == '_'))
                .unwrap_or(text.len() - i);
            out.push((i, e, 2));
            i = e;
            after_number = true;
            continue;
        } else if c.is_ascii_alphabetic() || c == b'_' || c >= 0x80 {
            let e = i + text[i..]
                .find(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
                .unwrap_or(text.len() - i);
            let word = &text[i..e];
            let rest = text[e..].trim_start_matches([' ', '\t']);
            let line_start = text[..i].rfind('\n').map_or(0, |n| n + 1);
            let first = text[line_start..i].trim().is_empty();
            let kind = if after_number && !word.is_empty() {
                Some(5)
            } else if KEYWORDS.contains(&word) {
                Some(3)
            } else if rest.starts_with('=') && !rest.starts_with("==") {
                // A field, even one named like a block kind (`rail = r60e2`).
                Some(4)
            } else if first && crate::resolve::top_kinds().contains(&word) {
                Some(3)
            } else {
                None
            };
            if let Some(k) = kind {
                out.push((i, e, k));
            }
            i = e.max(i + 1);
            while !text.is_char_boundary(i) {
                i += 1;
            }
            // A compound unit goes on: `km/h`, `kN*s/m`.
            if kind == Some(5) {
                continue;
            }
        } else {
            i += 1;
            while i < b.len() && !text.is_char_boundary(i) {
                i += 1;
            }
        }
        if !matches!(c, b' ' | b'\t' | b'/' | b'*' | b'^') {
            after_number = false;
        }
    }
    out
}

/// The tokens of `text`, delta-encoded as LSP wants them.
pub fn tokens(text: &str) -> Vec<SemanticToken> {
    let ix = LineIndex::new(text);
    let mut out = Vec::new();
    let (mut line, mut col) = (0u32, 0u32);
    for (s, e, t) in lex(text) {
        let a = ix.position(text, s);
        let z = ix.position(text, e);
        if z.line != a.line || z.character <= a.character {
            continue;
        }
        let delta_start = if a.line == line {
            a.character - col
        } else {
            a.character
        };
        out.push(SemanticToken {
            delta_line: a.line - line,
            delta_start,
            length: z.character - a.character,
            token_type: t,
            token_modifiers_bitset: 0,
        });
        line = a.line;
        col = a.character;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_field_with_a_quantity_and_a_comment() {
        let t = "scenario s {\n  speed = 160 km/h  // x\n}\n";
        let kinds: Vec<_> = lex(t).into_iter().map(|(s, e, k)| (&t[s..e], k)).collect();
        assert_eq!(
            kinds,
            [
                ("scenario", 3),
                ("speed", 4),
                ("160", 2),
                ("km", 5),
                ("h", 5),
                ("// x", 0)
            ]
        );
        assert_eq!(tokens(t).len(), 6);
    }
}
