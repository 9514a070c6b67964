//! Diagnostics: one type for every problem dvti reports about an input.
//!
//! A [`Diagnostic`] has a code (`dvti::unit_mismatch`), a one-line message, labelled spans
//! and an optional help line. Diagnostics are collected in a list, never printed where they
//! arise; [`SourceMap::finish`] attaches the named source text, after which a diagnostic
//! implements [`miette::Diagnostic`] completely. Rendering happens only in the CLI and in
//! tests ([`render_plain`], miette's graphical handler with the no-colour theme).
//!
//! Labels that point into a different file than the primary one are shown as a related
//! diagnostic of their own (miette draws one source per diagnostic).
//!
//! Whatever a diagnostic quotes of its input — the source snippet, the file name, the message,
//! labels and help — is escaped when it is rendered ([`text`]), so no byte of an input file
//! can act on the terminal.

pub mod text;

use crate::syntax::{FileId, Span};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan};
use std::fmt;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use text::{escape_text, Columns, DisplayText, SafeSource};

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// The input cannot be used.
    Error,
    /// The input can be used, but something looks wrong.
    Warning,
}

/// A labelled span.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What to say under it.
    pub message: String,
}

/// One problem found in the input.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Stable code, e.g. `dvti::unknown_name`.
    pub code: String,
    /// One-line summary.
    pub message: String,
    /// The first label is the primary one (its file is the diagnostic's source).
    pub labels: Vec<Label>,
    /// A hint that says how to fix it.
    pub help: Option<String>,
    source: Option<SafeSource>,
    related: Vec<Diagnostic>,
}

impl PartialEq for Diagnostic {
    fn eq(&self, o: &Self) -> bool {
        self.severity == o.severity
            && self.code == o.code
            && self.message == o.message
            && self.help == o.help
            && self.labels.len() == o.labels.len()
            && self
                .labels
                .iter()
                .zip(&o.labels)
                .all(|(a, b)| a.message == b.message && a.span.same_range(&b.span))
    }
}

impl Diagnostic {
    /// A new error with code `dvti::<code>`.
    pub fn error(code: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code: format!("dvti::{code}"),
            message: message.into(),
            labels: Vec::new(),
            help: None,
            source: None,
            related: Vec::new(),
        }
    }

    /// A new warning with code `dvti::<code>`.
    pub fn warning(code: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, message)
        }
    }

    /// Adds a label (the first one added is the primary label).
    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    /// Sets the help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    /// Sets the help line if `help` is `Some`.
    pub fn with_help_opt(mut self, help: Option<String>) -> Diagnostic {
        if help.is_some() {
            self.help = help;
        }
        self
    }

    /// The primary span, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.first().map(|l| l.span)
    }

    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Name of the file the diagnostic is shown in, once sources are attached.
    pub fn source_name(&self) -> Option<&str> {
        self.source.as_ref().map(|s| s.name())
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&escape_text(&self.message))
    }
}

impl std::error::Error for Diagnostic {}

impl miette::Diagnostic for Diagnostic {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(&self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(escape_text(h)) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let source = self.source.as_ref()?;
        let file = self.labels.first()?.span.file;
        let it = self
            .labels
            .iter()
            .enumerate()
            .filter(move |(_, l)| l.span.file == file)
            .map(|(k, l)| {
                let span = source.span(l.span.start, l.span.len());
                let text = if l.message.is_empty() {
                    None
                } else {
                    Some(escape_text(&l.message).into_owned())
                };
                if k == 0 {
                    LabeledSpan::new_primary_with_span(text, span)
                } else {
                    LabeledSpan::new_with_span(text, span)
                }
            });
        Some(Box::new(it))
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            return None;
        }
        Some(Box::new(
            self.related.iter().map(|d| d as &dyn miette::Diagnostic),
        ))
    }
}

impl From<crate::syntax::SyntaxError> for Diagnostic {
    fn from(e: crate::syntax::SyntaxError) -> Diagnostic {
        let mut d = Diagnostic::error("syntax", e.message)
            .with_label(e.span, e.label)
            .with_help_opt(e.help);
        if let Some((s, l)) = e.related {
            d = d.with_label(s, l);
        }
        d
    }
}

/// One loaded file.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The name shown in diagnostics (the path as given, or `stdlib/<name>.dvti`).
    pub name: String,
    /// Where it was read from, if from disk.
    pub path: Option<PathBuf>,
    /// Its text.
    pub text: Arc<str>,
    /// Its text escaped for display, made when a diagnostic first shows it.
    display: OnceLock<Arc<DisplayText>>,
}

impl SourceFile {
    /// The file as a miette source: escaped text, original line and column numbers.
    fn safe_source(&self) -> SafeSource {
        let display = self
            .display
            .get_or_init(|| Arc::new(DisplayText::new(&self.text)));
        SafeSource::new(
            &self.name,
            self.text.clone(),
            Arc::clone(display),
            Columns::Bytes,
        )
    }
}

/// Every file loaded during one check, indexed by [`FileId`].
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl SourceMap {
    /// An empty map.
    pub fn new() -> SourceMap {
        SourceMap::default()
    }

    /// Adds a file and returns its id. A lone `\r` (an old Mac line end) is stored as `\n`,
    /// as the parser reads it: the same length, so every span stays valid, and line numbers
    /// count it.
    pub fn add(&mut self, name: impl Into<String>, path: Option<PathBuf>, text: &str) -> FileId {
        self.files.push(SourceFile {
            name: name.into(),
            path,
            text: Arc::from(crate::syntax::normalize_line_ends(text).as_ref()),
            display: OnceLock::new(),
        });
        FileId(u32::try_from(self.files.len() - 1).unwrap_or(u32::MAX))
    }

    /// The file with this id.
    pub fn get(&self, id: FileId) -> Option<&SourceFile> {
        self.files.get(id.0 as usize)
    }

    /// All files in load order.
    pub fn files(&self) -> &[SourceFile] {
        &self.files
    }

    /// The text a span covers (empty if the span is out of range).
    pub fn snippet(&self, span: Span) -> &str {
        self.get(span.file)
            .and_then(|f| f.text.get(span.start..span.end))
            .unwrap_or("")
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, file: FileId, offset: usize) -> (usize, usize) {
        let Some(f) = self.get(file) else {
            return (0, 0);
        };
        let before = f.text.get(..offset.min(f.text.len())).unwrap_or("");
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }

    /// Attaches source text to each diagnostic so it can be rendered; labels in other files
    /// than the primary one become related diagnostics.
    pub fn finish(&self, mut d: Diagnostic) -> Diagnostic {
        let Some(primary) = d.labels.first().map(|l| l.span.file) else {
            return d;
        };
        if let Some(f) = self.get(primary) {
            d.source = Some(f.safe_source());
        }
        let mut others: Vec<Label> = Vec::new();
        d.labels.retain(|l| {
            if l.span.file == primary {
                true
            } else {
                others.push(l.clone());
                false
            }
        });
        for l in others {
            let mut r = Diagnostic {
                severity: d.severity,
                code: d.code.clone(),
                message: format!("see also {}", self.get(l.span.file).map_or("", |f| &f.name)),
                labels: vec![l],
                help: None,
                source: None,
                related: Vec::new(),
            };
            r = self.finish(r);
            d.related.push(r);
        }
        d
    }
}

/// Renders diagnostics as plain text (no colours, unicode box drawing), as the tests
/// snapshot them. Lines are not wrapped.
pub fn render_plain(diags: &[Diagnostic]) -> String {
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .with_links(false);
    let mut out = String::new();
    for d in diags {
        if handler.render_report(&mut out, d).is_err() {
            out.push_str(&d.message);
        }
        out.push('\n');
    }
    out
}

/// Renders diagnostics for a terminal (colours if `color`).
pub fn render_terminal(diags: &[Diagnostic], color: bool) -> String {
    let theme = if color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme).with_links(false);
    let mut out = String::new();
    for d in diags {
        if handler.render_report(&mut out, d).is_err() {
            out.push_str(&d.message);
        }
        out.push('\n');
    }
    out
}

/// The closest candidate to `name` ("did you mean …?"), if one is close enough: a
/// case-insensitive match, a Jaro–Winkler similarity of at least 0.8, or an edit distance
/// (with transpositions) of at most one per four characters.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let limit = (name.chars().count() / 4).max(1);
    let mut best: Option<((usize, i64), &str)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let dist = if c.eq_ignore_ascii_case(name) {
            0
        } else {
            strsim::osa_distance(name, c)
        };
        let jw = strsim::jaro_winkler(name, c);
        if dist > limit && jw < 0.8 {
            continue;
        }
        // Rank by edit distance, then by similarity (as an integer to keep the order total).
        let key = (dist, -((jw * 1e6) as i64));
        if best.is_none_or(|(b, bc)| key < b || (key == b && c < bc)) {
            best = Some((key, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_catch_typos_and_transpositions() {
        let names = ["psd", "wagon", "scale_sd", "stiffness", "spacing", "r60e2"];
        assert_eq!(did_you_mean("pds", names).as_deref(), Some("psd"));
        assert_eq!(
            did_you_mean("stifness", names).as_deref(),
            Some("stiffness")
        );
        assert_eq!(did_you_mean("Spacing", names).as_deref(), Some("spacing"));
        assert_eq!(did_you_mean("r60e3", names).as_deref(), Some("r60e2"));
        assert_eq!(did_you_mean("ballast", names), None);
    }

    #[test]
    fn labels_in_other_files_become_related_diagnostics() {
        let mut map = SourceMap::new();
        let a = map.add("a.dvti", None, "let x = 1\n");
        let b = map.add("b.dvti", None, "let x = 2\n");
        let d = Diagnostic::error("duplicate", "`x` twice")
            .with_label(Span::new(a, 4, 5), "here")
            .with_label(Span::new(b, 4, 5), "and here");
        let d = map.finish(d);
        assert_eq!(d.labels.len(), 1);
        assert_eq!(d.source_name(), Some("a.dvti"));
        let out = render_plain(&[d]);
        assert!(out.contains("a.dvti:1:5"), "{out}");
        assert!(out.contains("b.dvti:1:5"), "{out}");
        assert_eq!(map.line_col(b, 4), (1, 5));
    }
}
