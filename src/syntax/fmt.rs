//! The canonical formatter (`dvti fmt`).
//!
//! Canonical form, chosen so that a one-value change is a one-line git diff:
//! - the file header comments (those separated from the first statement by a blank line)
//!   first, then every `use` line, sorted (stdlib paths, then files, each alphabetically) and
//!   with exact duplicates removed, then the other items in source order;
//! - one statement per line, two-space indentation per block level; a multi-line expression
//!   is joined onto one line (its comments move above the statement);
//! - one blank line around every top-level block; elsewhere a blank line is kept where the
//!   source had one or more (never right after `{` or before `}`);
//! - spaces around `=`, binary operators and `..`; after commas; none inside brackets;
//!   a number and its unit separated by one space; numerals and units kept as written;
//! - a trailing comment is separated from its statement by two spaces; `//x` becomes `// x`.
//!
//! Formatting is idempotent: `format(parse(format(parse(x)))) == format(parse(x))`.

use super::ast::*;
use std::fmt::Write as _;

/// Formats a parsed module canonically.
pub fn format_module(m: &Module) -> String {
    let mut out = String::new();
    for c in &m.header {
        if c.blank_before && !out.is_empty() {
            out.push('\n');
        }
        push_comment_line(&mut out, 0, c);
    }
    let mut uses: Vec<&Item> = m
        .items
        .iter()
        .filter(|i| matches!(i.kind, ItemKind::Use(_)))
        .collect();
    uses.sort_by_key(|i| use_key(i));
    let mut deduped: Vec<Item> = Vec::new();
    for u in uses {
        match deduped.last_mut() {
            Some(last) if use_key(last) == use_key(u) => {
                last.trivia.leading.extend(u.trivia.leading.iter().cloned());
                if last.trivia.trailing.is_none() {
                    last.trivia.trailing = u.trivia.trailing.clone();
                }
            }
            _ => deduped.push(u.clone()),
        }
    }
    if !deduped.is_empty() && !out.is_empty() {
        out.push('\n');
    }
    for u in &deduped {
        write_leading(&mut out, 0, &u.trivia, false);
        write_item(&mut out, u);
    }
    let mut prev_block = !deduped.is_empty();
    let mut first = deduped.is_empty();
    for item in m
        .items
        .iter()
        .filter(|i| !matches!(i.kind, ItemKind::Use(_)))
    {
        let is_block = matches!(item.kind, ItemKind::Block(_));
        let blank = !out.is_empty() && (item.trivia.blank_before || is_block || prev_block);
        if first && out.is_empty() {
            write_leading(&mut out, 0, &item.trivia, false);
        } else {
            write_leading(&mut out, 0, &item.trivia, blank);
        }
        write_item(&mut out, item);
        prev_block = is_block;
        first = false;
    }
    for (k, c) in m.end_comments.iter().enumerate() {
        if !out.is_empty() && (c.blank_before || (k == 0 && prev_block)) {
            out.push('\n');
        }
        push_comment_line(&mut out, 0, c);
    }
    out
}

/// Sort key of a `use` item: stdlib paths before files, then by text, then by alias.
fn use_key(i: &Item) -> (u8, String, String) {
    match &i.kind {
        ItemKind::Use(u) => {
            let alias = u.alias.as_ref().map(|a| a.name.clone()).unwrap_or_default();
            match &u.target {
                UseTarget::Path(p) => (0, p.dotted(), alias),
                UseTarget::File(s) => (1, s.value.clone(), alias),
            }
        }
        _ => (2, String::new(), String::new()),
    }
}

fn indent(out: &mut String, level: usize) {
    for _ in 0..level {
        out.push_str("  ");
    }
}

fn comment_text(c: &Comment) -> String {
    let t = c.text.as_str();
    if t.is_empty() || t.starts_with(char::is_whitespace) || !t.starts_with(char::is_alphanumeric) {
        format!("//{t}")
    } else {
        format!("// {t}")
    }
}

fn push_comment_line(out: &mut String, level: usize, c: &Comment) {
    indent(out, level);
    out.push_str(&comment_text(c));
    out.push('\n');
}

/// Writes the blank line (if `blank`) and the leading comments of a statement.
fn write_leading(out: &mut String, level: usize, t: &Trivia, blank: bool) {
    if blank {
        out.push('\n');
    }
    for (k, c) in t.leading.iter().enumerate() {
        if k > 0 && c.blank_before {
            out.push('\n');
        }
        push_comment_line(out, level, c);
    }
}

fn end_line(out: &mut String, trailing: &Option<Comment>) {
    if let Some(c) = trailing {
        out.push_str("  ");
        out.push_str(&comment_text(c));
    }
    out.push('\n');
}

fn write_item(out: &mut String, item: &Item) {
    match &item.kind {
        ItemKind::Use(u) => {
            out.push_str("use ");
            match &u.target {
                UseTarget::Path(p) => out.push_str(&p.dotted()),
                UseTarget::File(s) => out.push_str(&quote(&s.value)),
            }
            if let Some(a) = &u.alias {
                out.push_str(" as ");
                out.push_str(&a.name);
            }
            end_line(out, &item.trivia.trailing);
        }
        ItemKind::Let(l) => {
            let _ = write!(out, "let {} = {}", l.name.name, expr(&l.value));
            end_line(out, &item.trivia.trailing);
        }
        ItemKind::Block(b) => write_block(out, 0, b, &item.trivia.trailing),
    }
}

fn write_block(out: &mut String, level: usize, b: &Block, trailing: &Option<Comment>) {
    indent(out, level);
    out.push_str(&b.kind.name);
    if let Some(n) = &b.name {
        out.push(' ');
        out.push_str(&n.name);
    }
    if let Some(e) = &b.extends {
        out.push_str(" extends ");
        out.push_str(&e.dotted());
    }
    if b.entries.is_empty() && b.end_comments.is_empty() && b.header_comment.is_none() {
        out.push_str(" {}");
        end_line(out, trailing);
        return;
    }
    out.push_str(" {");
    end_line(out, &b.header_comment);
    for (k, e) in b.entries.iter().enumerate() {
        write_leading(out, level + 1, &e.trivia, k > 0 && e.trivia.blank_before);
        match &e.kind {
            EntryKind::Assign { path, value } => {
                indent(out, level + 1);
                let _ = write!(out, "{} = {}", path.dotted(), expr(value));
                end_line(out, &e.trivia.trailing);
            }
            EntryKind::Block(inner) => write_block(out, level + 1, inner, &e.trivia.trailing),
        }
    }
    for (k, c) in b.end_comments.iter().enumerate() {
        if c.blank_before && (k > 0 || !b.entries.is_empty()) {
            out.push('\n');
        }
        push_comment_line(out, level + 1, c);
    }
    indent(out, level);
    out.push('}');
    end_line(out, trailing);
}

/// A string literal with the escapes the grammar knows.
pub fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\t' => q.push_str("\\t"),
            '\r' => {}
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// Formats one expression canonically (on one line).
pub fn expr(e: &Expr) -> String {
    let mut s = String::new();
    write_expr(&mut s, e);
    s
}

fn write_expr(s: &mut String, e: &Expr) {
    match &e.kind {
        ExprKind::Number { text, unit, .. } => {
            s.push_str(text);
            if let Some(u) = unit {
                s.push(' ');
                s.push_str(&u.text);
            }
        }
        ExprKind::Str(v) => s.push_str(&quote(v)),
        ExprKind::Bool(b) => s.push_str(if *b { "true" } else { "false" }),
        ExprKind::Path(p) => s.push_str(&p.dotted()),
        ExprKind::List(items) => {
            s.push('[');
            for (k, i) in items.iter().enumerate() {
                if k > 0 {
                    s.push_str(", ");
                }
                write_expr(s, i);
            }
            s.push(']');
        }
        ExprKind::Range { start, end, step } => {
            write_expr(s, start);
            s.push_str(" .. ");
            write_expr(s, end);
            if let Some(st) = step {
                s.push_str(" step ");
                write_expr(s, st);
            }
        }
        ExprKind::Call { func, args } => {
            s.push_str(&func.name);
            s.push('(');
            for (k, a) in args.iter().enumerate() {
                if k > 0 {
                    s.push_str(", ");
                }
                if let Some(n) = &a.name {
                    s.push_str(&n.name);
                    s.push_str(" = ");
                }
                write_expr(s, &a.value);
            }
            s.push(')');
        }
        ExprKind::Neg(inner) => {
            s.push('-');
            write_expr(s, inner);
        }
        ExprKind::Chain { first, rest } => {
            write_expr(s, first);
            for (op, rhs) in rest {
                s.push(' ');
                s.push_str(op.symbol());
                s.push(' ');
                write_expr(s, rhs);
            }
        }
        ExprKind::Paren(inner) => {
            s.push('(');
            write_expr(s, inner);
            s.push(')');
        }
    }
}
