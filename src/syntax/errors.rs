//! Turning pest's parse failures into [`SyntaxError`]s an engineer can act on: friendly
//! names for what was expected, the offending word, and hints for common slips (a missing
//! `=`, an unclosed block, a string that runs off the line).

use super::ast::{FileId, Span};
use super::parser::{Rule, SyntaxError};

/// Friendly names for the grammar rules pest reports as expected.
fn rule_name(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::use_item => "`use`",
        Rule::let_item => "`let`",
        Rule::block => "a block",
        Rule::block_body => "`{`",
        Rule::close_brace => "`}`",
        Rule::extends => "`extends`",
        Rule::assignment => "`key = value`",
        Rule::expr
        | Rule::sum
        | Rule::product
        | Rule::unary
        | Rule::paren
        | Rule::list
        | Rule::call
        | Rule::quantity => "a value",
        Rule::number => "a number",
        Rule::unit => "a unit",
        Rule::string | Rule::string_body => "a string",
        Rule::boolean => "`true` or `false`",
        Rule::path | Rule::ident => "a name",
        Rule::range_op => "`..`",
        Rule::add_op => "`+` or `-`",
        Rule::mul_op => "`*` or `/`",
        Rule::neg => "`-`",
        Rule::named_arg | Rule::arg => "an argument",
        Rule::use_alias | Rule::kw_as => "`as`",
        Rule::kw_step => "`step`",
        Rule::kw_use => "`use`",
        Rule::kw_let => "`let`",
        Rule::kw_extends => "`extends`",
        Rule::EOI => "the end of the file",
        _ => return None,
    })
}

pub(super) fn convert_error(e: &pest::error::Error<Rule>, text: &str, file: FileId) -> SyntaxError {
    use pest::error::{ErrorVariant, InputLocation};
    let mut pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    if let Some(att) = e.parse_attempts() {
        pos = pos.max(att.max_position);
        for t in att.expected_tokens() {
            // `ParsingToken` is not exported; its Display is the literal (ranges show as
            // `a..b`, built-in rules as BUILTIN_RULE, both skipped).
            let token = t.to_string();
            let is_range = token.chars().count() == 4 && token.chars().nth(1) == Some('.');
            if token == "BUILTIN_RULE"
                || is_range
                || matches!(token.as_str(), " " | "\t" | "\r" | "\n" | "\u{feff}" | "//")
            {
                continue;
            }
            let shown = format!("`{token}`");
            if !expected.contains(&shown) {
                expected.push(shown);
            }
        }
    }
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(n) = rule_name(*r) {
                let n = n.to_string();
                if !expected.contains(&n) {
                    expected.push(n);
                }
            }
        }
    }
    if let ErrorVariant::CustomError { message } = &e.variant {
        if message.contains("limit") {
            return SyntaxError {
                span: Span::new(file, pos.min(text.len()), pos.min(text.len())),
                message: "the file is too complex to parse".into(),
                label: "the parser gave up here".into(),
                help: Some(
                    "split long expressions with `let` bindings and deeply nested blocks into \
                     named blocks"
                        .into(),
                ),
                related: None,
            };
        }
    }
    // `_` is one way a name can start; "a name" already says it.
    expected.retain(|x| x != "`_`");
    let pos = floor_char_boundary(text, pos.min(text.len()));
    let found = found_token(text, pos);
    let end = pos + found.len();
    expected.sort_by_key(|s| expected_rank(s));
    let expected_txt = join_or(&expected);
    let found_txt = if found.is_empty() {
        "the end of the file".to_string()
    } else {
        quote_token(found)
    };
    let mut message = if expected_txt.is_empty() {
        format!("unexpected {found_txt}")
    } else {
        format!("expected {expected_txt}, found {found_txt}")
    };
    let mut label = if expected_txt.is_empty() {
        "not understood here".to_string()
    } else {
        format!("expected {expected_txt}")
    };
    let related = None;
    let value_start = found
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || matches!(c, '"' | '[' | '(' | '-'));
    if found.is_empty() && expected.iter().any(|x| x == "`}`") {
        if let Some(at) = unclosed_brace(text) {
            return SyntaxError {
                span: Span::new(file, at, at + 1),
                message: "a block is not closed: the file ends before its `}`".to_string(),
                label: "this block is never closed".to_string(),
                help: Some("add the missing `}`".to_string()),
                related: Some((Span::new(file, pos, pos), "the file ends here".to_string())),
            };
        }
    }
    if expected.iter().any(|x| x == "`=`") && value_start {
        if let Some(key) = previous_word(text, pos) {
            message = format!("expected `=` after `{key}`, found {found_txt}");
            label = "expected `=` before the value".to_string();
        }
    }
    let help = if expected.iter().any(|x| x == "`=`") && value_start {
        Some("a field is written `name = value`, for example `spacing = 600 mm`".to_string())
    } else if found.starts_with('"') {
        Some("strings end on the same line; write `\\\"` for a quote inside a string".into())
    } else if found.chars().next().is_some_and(|c| c.is_ascii_digit())
        && expected.iter().any(|x| x == "a value")
    {
        None
    } else if found.starts_with('.') && !found.starts_with("..") {
        Some("a range is written `a .. b` (two dots)".to_string())
    } else {
        None
    };
    SyntaxError {
        span: Span::new(file, pos, end),
        message,
        label,
        help,
        related,
    }
}

/// Orders the expected items so the message reads naturally (punctuation first).
fn expected_rank(s: &str) -> (u8, String) {
    let class = if s.starts_with('`') && s.len() <= 4 {
        0
    } else if s.starts_with('`') {
        1
    } else {
        2
    };
    (class, s.to_string())
}

fn join_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} or {}", init.join(", "), last),
    }
}

fn floor_char_boundary(text: &str, mut pos: usize) -> usize {
    while pos > 0 && !text.is_char_boundary(pos) {
        pos -= 1;
    }
    pos
}

/// The name just before `pos` (skipping white space), if there is one.
fn previous_word(text: &str, pos: usize) -> Option<&str> {
    let before = text.get(..pos)?.trim_end();
    let start = before
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_alphanumeric() || *c == '_' || *c == '.')
        .last()
        .map(|(i, _)| i)?;
    let w = &before[start..];
    (!w.is_empty()).then_some(w)
}

/// The word or character at `pos`, for "found …".
/// A found token as the message quotes it: escaped, and cut after
/// [`EXCERPT_CHARS`](crate::diag::text::EXCERPT_CHARS) characters (a word can be a whole
/// file long).
fn quote_token(found: &str) -> String {
    let limit = crate::diag::text::EXCERPT_CHARS;
    let head: String = found.chars().take(limit).collect();
    let cut = if found.chars().nth(limit).is_some() {
        "…"
    } else {
        ""
    };
    format!("`{}{cut}`", head.escape_debug())
}

fn found_token(text: &str, pos: usize) -> &str {
    let rest = text.get(pos..).unwrap_or("");
    let mut end = 0;
    for (i, c) in rest.char_indices() {
        let word = c.is_alphanumeric() || c == '_' || c == '.';
        if i == 0 {
            end = c.len_utf8();
            if !word {
                break;
            }
        } else if word {
            end = i + c.len_utf8();
        } else {
            break;
        }
    }
    &rest[..end]
}

/// Byte offset of the last `{` that has no matching `}` (strings and comments skipped).
fn unclosed_brace(text: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut stack = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'{' => stack.push(i),
            b'}' => {
                stack.pop();
            }
            _ => {}
        }
        i += 1;
    }
    stack.pop()
}
