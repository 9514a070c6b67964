//! The data readers' diagnostic: file, line and column, a labelled span in the decoded file and
//! a help line, rendered by miette like every other dvti diagnostic.

use std::fmt;

use miette::{Diagnostic, LabeledSpan, Severity, SourceCode, SourceSpan};

use super::source::SourceText;
use crate::diag::text::{escape_line, escape_text, SafeSource};

/// What went wrong, for callers and tests that branch on it. The diagnostic code is
/// `dvti::data::<name>` with the variant's snake-case name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum DataErrorKind {
    /// The file could not be read.
    Io,
    /// The path names a folder, a device, a pipe or a socket, not a regular file.
    NotAFile,
    /// The file is larger than a data file may be ([`crate::input::MAX_DATA_BYTES`]).
    TooLarge,
    /// The file holds binary content (an executable, an archive, NUL bytes), not text.
    Binary,
    /// The file holds no data (only comments or blank lines, or nothing at all).
    Empty,
    /// A required column is absent from the header.
    MissingColumn,
    /// The header names a column the format does not have.
    UnexpectedColumn,
    /// The header names a column twice.
    DuplicateColumn,
    /// A row has fewer or more fields than the header.
    FieldCount,
    /// A field that must be a number is not one.
    NotANumber,
    /// A field that must be a whole number is not one.
    NotAnInteger,
    /// A number is outside what the quantity allows (negative offset, non-positive load, …).
    OutOfRange,
    /// The same measurement appears twice.
    DuplicateRow,
    /// A measured seat lies on the other rail than its loaded seat.
    WrongRail,
    /// A value that must increase (time, position, sample number) does not.
    NotIncreasing,
    /// A required structural line is missing (the wagon's `@` line, `header.end`, …).
    MissingLine,
    /// The number of data rows differs from the count the file declares.
    RowCount,
    /// A text value that is not one of the allowed ones (kind `D`/`G`, rail `L`/`R`, …).
    BadValue,
    /// A strain channel has no allocation (or an allocation names a channel twice).
    Unallocated,
    /// A table's rows are not on the step the format requires.
    BadStep,
    /// Every value is readable and plausible, but together they carry nothing the use needs
    /// (deflection lines that are all zero or constant cannot be calibrated).
    Degenerate,
}

impl DataErrorKind {
    /// The snake-case name used in the diagnostic code.
    pub fn name(self) -> &'static str {
        match self {
            Self::Io => "io",
            Self::NotAFile => "not_a_file",
            Self::TooLarge => "too_large",
            Self::Binary => "binary",
            Self::Empty => "empty",
            Self::MissingColumn => "missing_column",
            Self::UnexpectedColumn => "unexpected_column",
            Self::DuplicateColumn => "duplicate_column",
            Self::FieldCount => "field_count",
            Self::NotANumber => "not_a_number",
            Self::NotAnInteger => "not_an_integer",
            Self::OutOfRange => "out_of_range",
            Self::DuplicateRow => "duplicate_row",
            Self::WrongRail => "wrong_rail",
            Self::NotIncreasing => "not_increasing",
            Self::MissingLine => "missing_line",
            Self::RowCount => "row_count",
            Self::BadValue => "bad_value",
            Self::Unallocated => "unallocated",
            Self::BadStep => "bad_step",
            Self::Degenerate => "degenerate",
        }
    }
}

/// A problem in a data file. `Display` is `file:line:column: message`; as a miette diagnostic
/// it carries the decoded file, a label at the exact spot, a help line, and further problems in
/// the same file as related diagnostics.
#[derive(Debug, Clone)]
pub struct DataError(Box<Inner>);

/// The error's fields, boxed so `Result<_, DataError>` stays one pointer wide.
#[derive(Debug, Clone)]
struct Inner {
    kind: DataErrorKind,
    file: String,
    location: Option<(usize, usize)>,
    message: String,
    label: String,
    help: Option<String>,
    /// The decoded file, escaped for display; `span` is in its display offsets.
    source: Option<SafeSource>,
    span: Option<SourceSpan>,
    related: Vec<DataError>,
}

impl DataError {
    /// An error tied to a span of a decoded file.
    pub(crate) fn at(
        src: &SourceText,
        kind: DataErrorKind,
        span: (usize, usize),
        location: (usize, usize),
        message: String,
        label: String,
        help: Option<String>,
    ) -> Self {
        let source = src.safe_source();
        Self(Box::new(Inner {
            kind,
            file: src.name().to_owned(),
            location: Some(location),
            message,
            label,
            help,
            span: Some(source.span(span.0, span.1)),
            source: Some(source),
            related: Vec::new(),
        }))
    }

    /// An error about a whole file (it could not be read, …).
    pub fn without_location(
        kind: DataErrorKind,
        file: impl Into<String>,
        message: impl Into<String>,
        help: Option<String>,
    ) -> Self {
        Self(Box::new(Inner {
            kind,
            file: file.into(),
            location: None,
            message: message.into(),
            label: String::new(),
            help,
            source: None,
            span: None,
            related: Vec::new(),
        }))
    }

    /// What went wrong.
    pub fn kind(&self) -> DataErrorKind {
        self.0.kind
    }

    /// The file's display name.
    pub fn file(&self) -> &str {
        &self.0.file
    }

    /// 1-based line, if the error points into the file.
    pub fn line(&self) -> Option<usize> {
        self.0.location.map(|l| l.0)
    }

    /// 1-based column (characters), if the error points into the file.
    pub fn column(&self) -> Option<usize> {
        self.0.location.map(|l| l.1)
    }

    /// The message without the location prefix.
    pub fn message(&self) -> &str {
        &self.0.message
    }

    /// The help line, if any.
    pub fn help_text(&self) -> Option<&str> {
        self.0.help.as_deref()
    }

    /// Further problems found in the same file (the first one is `self`).
    pub fn others(&self) -> &[DataError] {
        &self.0.related
    }

    /// Every problem in the file, this one first.
    pub fn all(&self) -> impl Iterator<Item = &DataError> {
        std::iter::once(self).chain(self.0.related.iter())
    }
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = escape_line(&self.0.file);
        let message = escape_text(&self.0.message);
        match self.0.location {
            Some((line, column)) => write!(f, "{file}:{line}:{column}: {message}"),
            None => write!(f, "{file}: {message}"),
        }
    }
}

impl std::error::Error for DataError {}

impl Diagnostic for DataError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(format!("dvti::data::{}", self.0.kind.name())))
    }

    fn severity(&self) -> Option<Severity> {
        Some(Severity::Error)
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.0
            .help
            .as_ref()
            .map(|h| Box::new(escape_text(h)) as Box<dyn fmt::Display + 'a>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.0.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let span = self.0.span?;
        let label = (!self.0.label.is_empty()).then(|| escape_text(&self.0.label).into_owned());
        Some(Box::new(std::iter::once(
            LabeledSpan::new_primary_with_span(label, span),
        )))
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn Diagnostic> + 'a>> {
        if self.0.related.is_empty() {
            None
        } else {
            Some(Box::new(
                self.0.related.iter().map(|e| e as &dyn Diagnostic),
            ))
        }
    }
}

/// Most problems a reader reports for one file before it stops listing them.
pub const MAX_REPORTED: usize = 10;

/// Collects a file's problems; the first becomes the primary diagnostic, the rest related.
#[derive(Debug, Default)]
pub(crate) struct Problems {
    errors: Vec<DataError>,
    dropped: usize,
}

impl Problems {
    /// Records one problem (beyond [`MAX_REPORTED`] only counts it).
    pub(crate) fn push(&mut self, e: DataError) {
        if self.errors.len() < MAX_REPORTED {
            self.errors.push(e);
        } else {
            self.dropped += 1;
        }
    }

    /// True once any problem was recorded.
    pub(crate) fn any(&self) -> bool {
        !self.errors.is_empty()
    }

    /// True when no more problems would be listed.
    pub(crate) fn full(&self) -> bool {
        self.errors.len() >= MAX_REPORTED
    }

    /// The collected problems as one error; `fallback` only when none was recorded.
    pub(crate) fn into_error(self, fallback: impl FnOnce() -> DataError) -> DataError {
        match self.finish(()) {
            Err(e) => e,
            Ok(()) => fallback(),
        }
    }

    /// `Ok(value)` when nothing went wrong, else the collected problems as one error.
    pub(crate) fn finish<T>(self, value: T) -> Result<T, DataError> {
        let mut it = self.errors.into_iter();
        match it.next() {
            None => Ok(value),
            Some(mut first) => {
                first.0.related = it.collect();
                if self.dropped > 0 {
                    let note = format!(
                        "{} more problem(s) in this file are not shown",
                        self.dropped
                    );
                    first.0.help = Some(match first.0.help.take() {
                        Some(h) => format!("{h}\n{note}"),
                        None => note,
                    });
                }
                Err(first)
            }
        }
    }
}
