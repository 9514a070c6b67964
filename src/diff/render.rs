//! Rendering a [`FileDiff`]: plain text for a terminal, markdown for a pull-request comment.
//!
//! Everything quoted from the files (names, strings, paths) goes through the escaping of
//! `diag::text` (terminal) or `report::escape` (markdown), so no input acts on either.

use super::{Change, DeclChange, FileDiff};
use crate::diag::text::escape_line;
use crate::report::escape::{md_text, MdContext};
use std::fmt::Write;

/// The output format of `dvti diff`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Aligned plain text.
    Text,
    /// GitHub-flavoured markdown (a table per declaration).
    Markdown,
}

/// What "no change in meaning" says, with why when the texts differ.
fn summary_line(d: &FileDiff) -> String {
    let n = d.unchanged;
    let decls = if n == 1 {
        "declaration"
    } else {
        "declarations"
    };
    if !d.text_changed {
        format!("no change: the files are identical ({n} {decls})")
    } else {
        let verb = if n == 1 { "resolves" } else { "resolve" };
        format!(
            "no change in meaning: only formatting or comments differ ({n} {decls} {verb} identically)"
        )
    }
}

fn change_count(d: &FileDiff) -> String {
    let n = d.decls.len();
    format!(
        "{n} declaration{} changed, {} unchanged",
        if n == 1 { "" } else { "s" },
        d.unchanged
    )
}

/// Renders the diff in `format`.
pub fn render(d: &FileDiff, format: Format) -> String {
    match format {
        Format::Text => text(d),
        Format::Markdown => markdown(d),
    }
}

/// Plain text: one block per changed declaration, one line per changed value.
pub fn text(d: &FileDiff) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "dvti diff {} → {}",
        escape_line(&d.before),
        escape_line(&d.after)
    );
    if d.same_meaning() {
        let _ = writeln!(s, "{}", summary_line(d));
        return s;
    }
    let _ = writeln!(s, "{}", change_count(d));
    for x in &d.decls {
        let head = format!("{} {}", x.kind, escape_line(&x.name));
        match &x.change {
            DeclChange::Added => {
                let _ = writeln!(s, "\n+ {head}: added");
            }
            DeclChange::Removed => {
                let _ = writeln!(s, "\n- {head}: removed");
            }
            DeclChange::Renamed { from } => {
                let _ = writeln!(
                    s,
                    "\n= {head}: renamed from `{}`, same resolved content",
                    escape_line(from)
                );
            }
            DeclChange::Changed(changes) => {
                let n = changes.len();
                let _ = writeln!(
                    s,
                    "\n~ {head}: {n} value{} differ{}",
                    if n == 1 { "" } else { "s" },
                    if n == 1 { "s" } else { "" }
                );
                let w = changes.iter().map(|c| c.path.len()).max().unwrap_or(0);
                for c in changes {
                    let _ = writeln!(
                        s,
                        "    {:w$}  {} → {}",
                        escape_line(&c.path),
                        escape_line(&shown(&c.before)),
                        escape_line(&shown(&c.after)),
                    );
                    let _ = writeln!(s, "    {:w$}  ({})", "", escape_line(&origins(c)));
                }
            }
        }
    }
    s
}

fn shown(v: &Option<String>) -> String {
    v.clone().unwrap_or_else(|| "(absent)".into())
}

/// `from sections.dvti:40 → sections.dvti:41`, or one location when both are the same.
fn origins(c: &Change) -> String {
    let a = c.from_before.show();
    let b = c.from_after.show();
    if a == b {
        format!("from {b}")
    } else {
        format!("from {a} → {b}")
    }
}

/// Markdown: a heading per file pair, a table per changed declaration.
pub fn markdown(d: &FileDiff) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "### dvti diff {} → {}\n",
        md_text(&format!("`{}`", d.before), MdContext::Line),
        md_text(&format!("`{}`", d.after), MdContext::Line)
    );
    if d.same_meaning() {
        let _ = writeln!(s, "{}", md_text(&summary_line(d), MdContext::Block));
        return s;
    }
    let _ = writeln!(s, "{}", change_count(d));
    for x in &d.decls {
        let head = md_text(&format!("{} `{}`", x.kind, x.name), MdContext::Line);
        match &x.change {
            DeclChange::Added => {
                let _ = writeln!(s, "\n**{head}**: added");
            }
            DeclChange::Removed => {
                let _ = writeln!(s, "\n**{head}**: removed");
            }
            DeclChange::Renamed { from } => {
                let _ = writeln!(
                    s,
                    "\n**{head}**: renamed from {}, same resolved content",
                    md_text(&format!("`{from}`"), MdContext::Line)
                );
            }
            DeclChange::Changed(changes) => {
                let _ = writeln!(s, "\n**{head}**\n");
                let _ = writeln!(
                    s,
                    "| field | before | after | from (before) | from (after) |"
                );
                let _ = writeln!(s, "|---|---|---|---|---|");
                for c in changes {
                    let cell = |t: &str| md_text(t, MdContext::Cell);
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} |",
                        cell(&format!("`{}`", c.path)),
                        cell(&shown(&c.before)),
                        cell(&shown(&c.after)),
                        cell(&c.from_before.show()),
                        cell(&c.from_after.show()),
                    );
                }
            }
        }
    }
    s
}
