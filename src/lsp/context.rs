//! What the cursor is in: the enclosing block or call kind and the word under it, read from
//! the text itself so it works while the file does not parse (half-typed), and hover and
//! completion answered from the one schema (`ir::schema`).

use crate::ir::schema::{self, BlockSpec, FieldSpec, Kind, Need};
use crate::units::{parse_unit, Quantity};
use lsp_types::{CompletionItem, CompletionItemKind, InsertTextFormat};

/// The kind of the innermost block (`scenario`, `ballast`) or call (`psd`) enclosing `offset`:
/// brackets are matched from the start of the text, strings and comments skipped.
pub fn enclosing_kind(text: &str, offset: usize) -> Option<String> {
    let mut stack: Vec<Option<String>> = Vec::new();
    let b = text.as_bytes();
    let end = offset.min(b.len());
    let mut i = 0;
    while i < end {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < end && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < end && b[i] != b'"' && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'{' => stack.push(block_head(text, i)),
            b'(' => stack.push(word_before(text, i)),
            // A list keeps the kind it is written in.
            b'[' => stack.push(stack.last().cloned().flatten()),
            b'}' | b')' | b']' => {
                stack.pop();
            }
            _ => {}
        }
        i += 1;
    }
    stack.into_iter().rev().flatten().next()
}

/// The kind a `{` opens: the first word of its line (`track a extends b {` → `track`), or the
/// field it is the value of (`ballast = {`, rare) .
fn block_head(text: &str, brace: usize) -> Option<String> {
    let line_start = text.get(..brace)?.rfind('\n').map_or(0, |i| i + 1);
    let head = text.get(line_start..brace)?.trim();
    let first = head.split(|c: char| !is_ident(c)).find(|w| !w.is_empty())?;
    Some(first.to_string())
}

/// The identifier just before byte `at` (a call's name before its `(`).
fn word_before(text: &str, at: usize) -> Option<String> {
    let before = text.get(..at)?.trim_end();
    let start = before
        .char_indices()
        .rev()
        .take_while(|(_, c)| is_ident(*c))
        .last()
        .map(|(i, _)| i)?;
    Some(before.get(start..)?.to_string())
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The word under `offset` (identifier characters and `.`, for `stdlib.pads.zw700`) and its
/// byte range.
pub fn word_at(text: &str, offset: usize) -> Option<(usize, usize, &str)> {
    let offset = offset.min(text.len());
    let is_word = |c: char| is_ident(c) || c == '.';
    let start = text
        .get(..offset)?
        .char_indices()
        .rev()
        .take_while(|(_, c)| is_word(*c))
        .last()
        .map_or(offset, |(i, _)| i);
    let end = offset
        + text
            .get(offset..)?
            .char_indices()
            .find(|(_, c)| !is_word(*c))
            .map_or(text.len() - offset, |(i, _)| i);
    (start < end).then(|| (start, end, &text[start..end]))
}

/// Markdown describing a field: its doc, what it holds (dimension and unit), range, default.
pub fn field_markdown(block: &BlockSpec, f: &FieldSpec) -> String {
    let mut s = format!("**{}** (`{}`): {}\n\n", f.name, block.kinds[0], f.doc);
    match f.kind {
        Kind::Quantity { dim, .. } => {
            s.push_str(&format!("- a quantity: {}\n", dim.describe()));
            if dim != crate::units::Dim::NONE || f.range.is_some() {
                s.push_str(&format!("- must {}", f.plausible().describe()));
                let why = f.plausible().why;
                if !why.is_empty() {
                    s.push_str(&format!(" ({why})"));
                }
                s.push('\n');
            }
        }
        Kind::Count { min } => s.push_str(&format!("- a whole number ≥ {min}\n")),
        Kind::Symbol(names) => s.push_str(&format!("- one of `{}`\n", names.join("`, `"))),
        Kind::Text => s.push_str("- a string\n"),
        Kind::Block(k) => s.push_str(&format!("- a `{k}` block or the name of one\n")),
        Kind::Other(what) => s.push_str(&format!("- {what}\n")),
    }
    if f.list {
        s.push_str("- a list\n");
    }
    match f.need {
        Need::Required => s.push_str("- required\n"),
        Need::Optional { absent } => s.push_str(&format!("- optional (left out: {absent})\n")),
        Need::Default { shown, .. } => s.push_str(&format!("- default `{shown}`\n")),
    }
    if !f.example.is_empty() {
        s.push_str(&format!("- e.g. `{} = {}`\n", f.name, f.example));
    }
    s
}

/// Hover text for the word at `offset`: a field of the enclosing block, a block kind, or a
/// quantity (its SI value).
pub fn hover(text: &str, offset: usize) -> Option<String> {
    if let Some(q) = quantity_at(text, offset) {
        return Some(q);
    }
    let (_, _, word) = word_at(text, offset)?;
    let word = word.rsplit('.').next().unwrap_or(word);
    if let Some(kind) = enclosing_kind(text, offset) {
        if let Some(b) = schema::of(&kind) {
            if let Some(f) = b.field(word) {
                return Some(field_markdown(b, f));
            }
        }
    }
    let b = schema::of(word)?;
    let fields: Vec<_> = b.names().collect();
    Some(format!(
        "**{word}**: {}\n\nfields: `{}`",
        b.doc,
        fields.join("`, `")
    ))
}

/// `160 km/h` under the cursor → its SI value.
fn quantity_at(text: &str, offset: usize) -> Option<String> {
    let ls = text
        .get(..offset.min(text.len()))?
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let le = text.get(ls..)?.find('\n').map_or(text.len(), |i| ls + i);
    let line = text.get(ls..le)?;
    let code = line.split("//").next().unwrap_or(line);
    let col = offset - ls;
    // Each `number unit` on the line, by the tokens a quantity is written as.
    let toks: Vec<(usize, &str)> = code
        .split([' ', ',', '(', ')', '[', ']'])
        .scan(0usize, |pos, t| {
            let start = *pos;
            *pos += t.len() + 1;
            Some((start, t))
        })
        .filter(|(_, t)| !t.is_empty())
        .collect();
    for w in toks.windows(2) {
        let ((s0, num), (s1, unit)) = (w[0], w[1]);
        let Ok(x) = num.parse::<f64>() else { continue };
        if col < s0 || col > s1 + unit.len() {
            continue;
        }
        let Ok((per, dim)) = parse_unit(unit) else {
            continue;
        };
        let q = Quantity::new(x * per, dim);
        return Some(format!(
            "`{num} {unit}` = {} ({})",
            q.display_si(),
            dim.describe()
        ));
    }
    None
}

/// Completion items at `offset`: stdlib modules and items after `use stdlib.`, else the
/// fields of the enclosing block with a `name = ` snippet, else the block kinds.
pub fn completion(text: &str, offset: usize) -> Vec<CompletionItem> {
    let line_start = text
        .get(..offset.min(text.len()))
        .and_then(|t| t.rfind('\n'))
        .map_or(0, |i| i + 1);
    let before = text.get(line_start..offset).unwrap_or("").trim_start();
    if let Some(rest) = before.strip_prefix("use stdlib.") {
        return stdlib_items(rest);
    }
    if let Some(items) = value_items(text, offset, before) {
        return items;
    }
    match enclosing_kind(text, offset).and_then(|k| schema::of(&k)) {
        Some(b) => b
            .fields
            .iter()
            .map(|f| CompletionItem {
                label: f.name.to_string(),
                kind: Some(CompletionItemKind::FIELD),
                detail: Some(f.doc.to_string()),
                insert_text: Some(format!("{} = ${{1:{}}}", f.name, snippet_escape(f.example))),
                insert_text_format: Some(InsertTextFormat::SNIPPET),
                ..CompletionItem::default()
            })
            .collect(),
        None => crate::resolve::top_kinds()
            .iter()
            .map(|k| CompletionItem {
                label: (*k).to_string(),
                kind: Some(CompletionItemKind::KEYWORD),
                detail: schema::of(k).map(|b| b.doc.to_string()),
                insert_text: Some(format!("{k} ${{1:name}} {{\n  $0\n}}")),
                insert_text_format: Some(InsertTextFormat::SNIPPET),
                ..CompletionItem::default()
            })
            .collect(),
    }
}

/// After `field = ` (or inside its list): the names a symbol field takes; after
/// `field = 12 `: the units of the field's dimension (its example's unit first).
fn value_items(text: &str, offset: usize, before: &str) -> Option<Vec<CompletionItem>> {
    let (field, value) = before.rsplit_once('=')?;
    let field = field.trim().rsplit(|c: char| !is_ident(c)).next()?;
    let b = schema::of(&enclosing_kind(text, offset)?)?;
    let f = b.field(field)?;
    let item = |label: String, kind: CompletionItemKind, detail: &str| CompletionItem {
        label,
        kind: Some(kind),
        detail: Some(detail.to_string()),
        ..CompletionItem::default()
    };
    match f.kind {
        Kind::Symbol(names) => Some(
            names
                .iter()
                .map(|n| item((*n).to_string(), CompletionItemKind::ENUM_MEMBER, f.doc))
                .collect(),
        ),
        Kind::Quantity { dim, .. } => {
            let last = value.trim_end().rsplit([' ', '[', ',', '(']).next()?;
            last.parse::<f64>().ok()?;
            if !value.ends_with(' ') {
                return None;
            }
            let mut units: Vec<String> = Vec::new();
            let (shown, _) = crate::diff::leaf::display_unit(f);
            if !shown.is_empty() {
                units.push(shown);
            }
            let si = dim.si_unit();
            let si = [si.as_str()];
            for u in crate::units::unit_symbols().into_iter().chain(si) {
                if parse_unit(u).is_ok_and(|(_, d)| d == dim) && !units.iter().any(|x| x == u) {
                    units.push(u.to_string());
                }
            }
            Some(
                units
                    .into_iter()
                    .map(|u| item(u, CompletionItemKind::UNIT, &dim.describe()))
                    .collect(),
            )
        }
        _ => None,
    }
}

fn snippet_escape(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('$', "\\$")
        .replace('}', "\\}")
}

/// After `use stdlib.`: the modules; after `use stdlib.pads.`: the module's declarations.
fn stdlib_items(rest: &str) -> Vec<CompletionItem> {
    let lib = crate::resolve::embedded_stdlib();
    match rest.split_once('.') {
        None => lib
            .iter()
            .map(|(m, _)| CompletionItem {
                label: (*m).to_string(),
                kind: Some(CompletionItemKind::MODULE),
                ..CompletionItem::default()
            })
            .collect(),
        Some((m, _)) => {
            let Some((_, src)) = lib.iter().find(|(n, _)| *n == m) else {
                return Vec::new();
            };
            src.lines()
                .filter_map(declared_name)
                .map(|(kind, name)| CompletionItem {
                    label: name.to_string(),
                    kind: Some(CompletionItemKind::VALUE),
                    detail: Some(kind.to_string()),
                    ..CompletionItem::default()
                })
                .collect()
        }
    }
}

/// `pad zw700 {` → (`pad`, `zw700`); `let x = …` → (`let`, `x`), for top-level lines.
pub fn declared_name(line: &str) -> Option<(&str, &str)> {
    if line.starts_with(char::is_whitespace) {
        return None;
    }
    let mut w = line.split_whitespace();
    let kind = w.next()?;
    let name = w.next()?.trim_end_matches('{');
    let top = kind == "let" || crate::resolve::top_kinds().contains(&kind);
    (top && !name.is_empty() && name.chars().all(is_ident)).then_some((kind, name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_enclosing_kind_is_read_through_comments_strings_and_calls() {
        let t = "track t {\n  // a { in a comment\n  ballast {\n    modulus = 1\n  }\n  stiffness = benkelman(\"a(.csv\", wheel_load = 1 kN)\n}\n";
        let at = |s: &str| t.find(s).unwrap();
        assert_eq!(enclosing_kind(t, at("modulus")).as_deref(), Some("ballast"));
        assert_eq!(
            enclosing_kind(t, at("wheel_load")).as_deref(),
            Some("benkelman")
        );
        assert_eq!(enclosing_kind(t, at("stiffness")).as_deref(), Some("track"));
        assert_eq!(enclosing_kind(t, t.len()), None);
        assert_eq!(word_at(t, at("odulus")).map(|w| w.2), Some("modulus"));
        let h = hover(t, at("wheel_load = 1 kN") + 15).unwrap();
        assert!(h.contains("1000 N"), "{h}");
        let labels = |t: &str| -> Vec<String> {
            completion(t, t.len())
                .into_iter()
                .map(|i| i.label)
                .collect()
        };
        let s = "scenario s {\n  speed = 160 ";
        assert_eq!(labels(s), ["km/h", "m/s"]);
        let s = "scenario s {\n  reports = [esd, ";
        assert!(labels(s).contains(&"wheel_load_statistics".to_string()));
        let s = "scenario s {\n  track_solver = ";
        assert_eq!(labels(s), ["modal", "direct"]);
    }
}
