//! Code actions (the machine-applicable fix of a diagnostic), document symbols (the file's
//! top-level declarations) and go to definition (a name declared in the file, in a file it
//! imports with `use "x.dvti" as x`, or in a stdlib module on disk).

use super::context::{declared_name, word_at};
use super::text::{path_uri, uri_path, LineIndex};
use lsp_types::{
    CodeAction, CodeActionKind, CodeActionOrCommand, CodeActionParams, DocumentSymbol, Location,
    Range, SymbolKind, TextEdit, Uri, WorkspaceEdit,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One quick fix per diagnostic that carries a replacement (`data.replace_with`).
// lsp-types keys `WorkspaceEdit::changes` by `Uri`, whose interior cell is a parse cache
// that does not change its hash or equality.
#[allow(clippy::mutable_key_type)]
pub fn code_actions(p: &CodeActionParams) -> Vec<CodeActionOrCommand> {
    p.context
        .diagnostics
        .iter()
        .filter_map(|d| {
            let with = d.data.as_ref()?.get("replace_with")?.as_str()?.to_string();
            let edit = TextEdit::new(d.range, with.clone());
            let mut changes = HashMap::new();
            changes.insert(p.text_document.uri.clone(), vec![edit]);
            Some(CodeActionOrCommand::CodeAction(CodeAction {
                title: format!("Replace with `{with}`"),
                kind: Some(CodeActionKind::QUICKFIX),
                diagnostics: Some(vec![d.clone()]),
                edit: Some(WorkspaceEdit {
                    changes: Some(changes),
                    ..WorkspaceEdit::default()
                }),
                is_preferred: Some(true),
                ..CodeAction::default()
            }))
        })
        .collect()
}

/// Every top-level declaration (`kind name` at the start of a line), with its extent up to
/// the next one.
fn declarations(text: &str) -> Vec<(usize, &str, &str)> {
    let mut out = Vec::new();
    let mut off = 0;
    for line in text.split_inclusive('\n') {
        if let Some((kind, name)) = declared_name(line) {
            let at = off + line.find(name).unwrap_or(0);
            out.push((at, kind, name));
        }
        off += line.len();
    }
    out
}

/// The document's top-level declarations as symbols.
#[allow(deprecated)] // `DocumentSymbol::deprecated` must still be written.
pub fn symbols(text: &str) -> Vec<DocumentSymbol> {
    let ix = LineIndex::new(text);
    let decls = declarations(text);
    decls
        .iter()
        .enumerate()
        .map(|(i, (at, kind, name))| {
            let line_start = text[..*at].rfind('\n').map_or(0, |j| j + 1);
            let end = decls.get(i + 1).map_or(text.len(), |n| {
                text[..n.0].rfind('\n').map_or(n.0, |j| j + 1)
            });
            let range = ix.range(text, line_start, end.max(line_start));
            DocumentSymbol {
                name: (*name).to_string(),
                detail: Some((*kind).to_string()),
                kind: match *kind {
                    "let" => SymbolKind::VARIABLE,
                    "scenario" | "study" | "loop" => SymbolKind::FUNCTION,
                    _ => SymbolKind::STRUCT,
                },
                tags: None,
                deprecated: None,
                range,
                selection_range: ix.range(text, *at, at + name.len()),
                children: None,
            }
        })
        .collect()
}

/// Where the name under `offset` is declared.
pub fn definition(uri: &Uri, text: &str, offset: usize) -> Option<Location> {
    let (_, _, word) = word_at(text, offset)?;
    let parts: Vec<&str> = word.split('.').filter(|p| !p.is_empty()).collect();
    let here = uri_path(uri);
    let dir = here
        .as_deref()
        .and_then(Path::parent)
        .map(Path::to_path_buf);
    match parts.as_slice() {
        [name] => {
            if let Some(l) = declared_in(uri, text, name) {
                return Some(l);
            }
            // A name brought in by `use stdlib.m.name` or `use "f.dvti"` items.
            let m = imported_module(text, name)?;
            locate_in_module(&m, name)
        }
        ["stdlib", m, name] => locate_in_module(&format!("stdlib.{m}"), name),
        [alias, name] => {
            let file = file_alias(text, alias)?;
            let path = dir.unwrap_or_default().join(file);
            locate_in_file(&path, name)
        }
        _ => None,
    }
}

fn declared_in(uri: &Uri, text: &str, name: &str) -> Option<Location> {
    let (at, ..) = declarations(text)
        .into_iter()
        .find(|(_, _, n)| *n == name)?;
    let ix = LineIndex::new(text);
    Some(Location::new(
        uri.clone(),
        ix.range(text, at, at + name.len()),
    ))
}

/// `use stdlib.pads.zw700` → `stdlib.pads` for `zw700`.
fn imported_module(text: &str, name: &str) -> Option<String> {
    text.lines().find_map(|l| {
        let path = l.trim().strip_prefix("use ")?.split("//").next()?.trim();
        let (m, last) = path.rsplit_once('.')?;
        (last == name).then(|| m.to_string())
    })
}

/// `use "sections.dvti" as sections` → `sections.dvti` for `sections`.
fn file_alias<'a>(text: &'a str, alias: &str) -> Option<&'a str> {
    text.lines().find_map(|l| {
        let rest = l.trim().strip_prefix("use \"")?;
        let (file, tail) = rest.split_once('"')?;
        let a = tail.trim().strip_prefix("as ")?.split("//").next()?.trim();
        (a == alias).then_some(file)
    })
}

fn locate_in_module(module: &str, name: &str) -> Option<Location> {
    let m = module.strip_prefix("stdlib.")?;
    locate_in_file(&stdlib_dir()?.join(format!("{m}.dvti")), name)
}

/// The stdlib folder on disk: `$DVTI_STDLIB`, else the crate's `stdlib/` (the embedded copy
/// has no file to jump to).
fn stdlib_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os(crate::resolve::STDLIB_ENV) {
        return Some(PathBuf::from(d));
    }
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib");
    d.is_dir().then_some(d)
}

fn locate_in_file(path: &Path, name: &str) -> Option<Location> {
    let bytes = crate::input::read(path, crate::input::InputKind::SCENARIO).ok()?;
    let text = String::from_utf8(bytes).ok()?;
    let uri = path_uri(&std::fs::canonicalize(path).ok()?)?;
    let (at, ..) = declarations(&text)
        .into_iter()
        .find(|(_, _, n)| *n == name)?;
    let ix = LineIndex::new(&text);
    let range: Range = ix.range(&text, at, at + name.len());
    Some(Location::new(uri, range))
}

/// The resolved values of the field under `offset` in its top-level declaration: value in
/// its unit, where it comes from (through `extends` and imports, or the schema default), and
/// the comments written at that place (a stdlib value's `ASSUMPTION` line).
pub fn provenance(uri: &Uri, text: &str, offset: usize) -> Option<String> {
    let (_, _, word) = word_at(text, offset)?;
    let word = word.rsplit('.').next()?;
    let decl = declarations(text)
        .into_iter()
        .rfind(|(at, ..)| *at <= offset)
        .map(|(_, _, n)| n)?;
    let path = uri_path(uri);
    let name = path
        .as_ref()
        .map_or_else(|| uri.as_str().to_string(), |p| p.display().to_string());
    let checked = crate::resolve::check_source(&name, text, path.as_deref().and_then(Path::parent));
    let values: Vec<_> = crate::diff::resolved_values(&checked, decl)
        .into_iter()
        .filter(|r| {
            r.path == word
                || r.path.starts_with(&format!("{word}."))
                || r.path.ends_with(&format!(".{word}"))
        })
        .collect();
    if values.is_empty() {
        return None;
    }
    // Files beside the document are named without its folder.
    let dir = path
        .as_deref()
        .and_then(Path::parent)
        .map(|d| format!("{}/", d.display()));
    let short = |o: String| match &dir {
        Some(d) => o.replace(d.as_str(), ""),
        None => o,
    };
    let mut s = format!("**resolved in `{decl}`**\n");
    for r in values.iter().take(8) {
        s.push_str(&format!(
            "\n- `{}` = {} — from {}",
            r.path,
            r.value,
            short(r.origin.show())
        ));
        if let Some(c) = r.at.and_then(|at| comments_at(&checked.sources, at)) {
            s.push_str(&format!("\n\n  > {}", c.replace('\n', "\n  > ")));
        }
    }
    if values.len() > 8 {
        s.push_str(&format!("\n- … and {} more", values.len() - 8));
    }
    Some(s)
}

/// The comment lines just above the line of `at` and its trailing comment.
fn comments_at(sources: &crate::diag::SourceMap, at: crate::syntax::Span) -> Option<String> {
    let f = sources.get(at.file)?;
    let (line, _) = sources.line_col(at.file, at.start);
    let lines: Vec<&str> = f.text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?;
    let mut out: Vec<String> = Vec::new();
    let mut i = line.checked_sub(1)?;
    while i > 0 {
        let l = lines.get(i - 1)?.trim();
        let Some(c) = l.strip_prefix("//") else { break };
        out.insert(0, c.trim().to_string());
        i -= 1;
    }
    if let Some((_, c)) = here.split_once("//") {
        out.push(c.trim().to_string());
    }
    (!out.is_empty()).then(|| out.join("\n"))
}
