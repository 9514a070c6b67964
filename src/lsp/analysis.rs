//! Diagnostics of one open document: the same resolver, data-file checks and miette
//! diagnostics as `dvti check`, turned into LSP diagnostics (code, message, labelled spans as
//! related information, help appended).

use super::text::{path_uri, LineIndex};
use crate::diag::{Diagnostic, Severity, SourceMap};
use crate::exec::ExecError;
use crate::resolve::check_source;
use crate::syntax::FileId;
use lsp_types::{
    Diagnostic as LspDiagnostic, DiagnosticRelatedInformation, DiagnosticSeverity, Location,
    NumberOrString, Position, Range, Uri,
};
use std::path::Path;

/// The diagnostics of `text`, the document at `path` (imports and data files are read beside
/// it, as `dvti check` reads them).
pub fn diagnostics(uri: &Uri, path: Option<&Path>, text: &str) -> Vec<LspDiagnostic> {
    let name = path.map_or_else(|| uri.as_str().to_string(), |p| p.display().to_string());
    let dir = path.and_then(Path::parent);
    let checked = check_source(&name, text, dir);
    let doc = checked
        .sources
        .files()
        .iter()
        .position(|f| f.name == name)
        .and_then(|i| u32::try_from(i).ok())
        .map(FileId);
    let ix = LineIndex::new(text);
    let mut out: Vec<LspDiagnostic> = checked
        .diagnostics
        .iter()
        .map(|d| convert(d, doc, text, &ix, &checked.sources))
        .collect();
    // The data files, read as `dvti check` reads them, once the file resolves.
    if !checked.has_errors() {
        let inputs = crate::exec::inputs::check_inputs(&checked.modules);
        for e in inputs.errors {
            out.push(exec_error(e, doc, text, &ix, &checked.sources));
        }
        for w in &inputs.warnings {
            out.push(convert(w, doc, text, &ix, &checked.sources));
        }
    }
    out
}

/// One diagnostic: labels in the document give its range and related information; a
/// diagnostic located in another file (an import) is shown at the top of the document with
/// that location.
fn convert(
    d: &Diagnostic,
    doc: Option<FileId>,
    text: &str,
    ix: &LineIndex,
    sources: &SourceMap,
) -> LspDiagnostic {
    let primary = d.labels.first();
    let here = primary.filter(|l| Some(l.span.file) == doc);
    let range = here.map_or(Range::new(Position::new(0, 0), Position::new(0, 0)), |l| {
        ix.range(text, l.span.start, l.span.end)
    });
    let mut message = d.message.clone();
    if let (None, Some(l)) = (here, primary) {
        let (line, _) = sources.line_col(l.span.file, l.span.start);
        let file = sources.get(l.span.file).map_or("?", |f| f.name.as_str());
        message = format!("{file}:{line}: {message}");
    }
    if let Some(h) = &d.help {
        message.push_str("\nhelp: ");
        message.push_str(h);
    }
    let related: Vec<DiagnosticRelatedInformation> = d
        .labels
        .iter()
        .filter_map(|l| related(l.span, &l.message, doc, text, ix, sources))
        .collect();
    // A machine-applicable fix: the help's single suggestion replaces the labelled text
    // (`did you mean `spacing`?` on an unknown name).
    let data = here
        .zip(d.help.as_deref().and_then(suggestion))
        .filter(|(l, s)| text.get(l.span.start..l.span.end).is_some_and(|w| w != *s))
        .map(|(_, s)| serde_json::json!({ "replace_with": s }));
    LspDiagnostic {
        range,
        data,
        severity: Some(match d.severity {
            Severity::Error => DiagnosticSeverity::ERROR,
            Severity::Warning => DiagnosticSeverity::WARNING,
        }),
        code: Some(NumberOrString::String(d.code.clone())),
        source: Some("dvti".into()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..LspDiagnostic::default()
    }
}

/// The name a `did you mean `x`?` help suggests.
pub fn suggestion(help: &str) -> Option<&str> {
    let rest = help.strip_prefix("did you mean `")?;
    let name = rest.strip_suffix("`?")?;
    (!name.is_empty()
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '.'))
    .then_some(name)
}

/// A label as related information: a location in the document or in a file on disk.
fn related(
    span: crate::syntax::Span,
    message: &str,
    doc: Option<FileId>,
    text: &str,
    ix: &LineIndex,
    sources: &SourceMap,
) -> Option<DiagnosticRelatedInformation> {
    let f = sources.get(span.file)?;
    let (uri, range) = if Some(span.file) == doc {
        (None, ix.range(text, span.start, span.end))
    } else {
        let other = LineIndex::new(&f.text);
        let p = f.path.as_ref()?;
        let abs = std::fs::canonicalize(p).ok()?;
        (path_uri(&abs), other.range(&f.text, span.start, span.end))
    };
    let uri = match uri {
        Some(u) => u,
        None => doc_uri(doc, sources)?,
    };
    Some(DiagnosticRelatedInformation {
        location: Location::new(uri, range),
        message: message.to_string(),
    })
}

fn doc_uri(doc: Option<FileId>, sources: &SourceMap) -> Option<Uri> {
    let f = sources.get(doc?)?;
    let p = std::fs::canonicalize(Path::new(&f.name)).ok()?;
    path_uri(&p)
}

/// A data-file problem, shown where the document names the file (else at its top).
fn exec_error(
    e: ExecError,
    doc: Option<FileId>,
    text: &str,
    ix: &LineIndex,
    sources: &SourceMap,
) -> LspDiagnostic {
    match e {
        ExecError::Scenario(d) => convert(&d, doc, text, ix, sources),
        ExecError::Data(d) => {
            let base = Path::new(d.file())
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let at = (!base.is_empty()).then(|| text.find(&base)).flatten();
            let range = at.map_or(Range::default(), |s| ix.range(text, s, s + base.len()));
            LspDiagnostic {
                range,
                severity: Some(DiagnosticSeverity::ERROR),
                code: Some(NumberOrString::String(format!(
                    "dvti::data::{}",
                    d.kind().name()
                ))),
                source: Some("dvti".into()),
                message: d.to_string(),
                ..LspDiagnostic::default()
            }
        }
        ExecError::Io(m) => LspDiagnostic {
            severity: Some(DiagnosticSeverity::ERROR),
            source: Some("dvti".into()),
            message: m,
            ..LspDiagnostic::default()
        },
    }
}
