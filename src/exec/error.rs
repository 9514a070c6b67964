//! Errors of the execution stage.

use crate::data::DataError;
use crate::diag::Diagnostic;
use crate::syntax::Span;

/// An execution error: either a problem tied to a scenario declaration, or one in a data file.
#[derive(Debug)]
pub enum ExecError {
    /// A problem with a declaration (solver failure, invalid combination, divergence), with
    /// the span of the declaration that caused it.
    Scenario(Box<Diagnostic>),
    /// A problem in a data file, pointing at file:line:column.
    Data(Box<DataError>),
    /// An I/O problem outside any declaration (hashing an input, writing the bundle).
    Io(String),
}

impl ExecError {
    /// An error labelled at `span` with code `dvti::<code>`, a message and a help line.
    pub fn at(
        span: Span,
        code: &str,
        message: impl Into<String>,
        help: impl Into<String>,
    ) -> ExecError {
        let message = message.into();
        ExecError::Scenario(Box::new(
            Diagnostic::error(code, message.clone())
                .with_label(span, "in this declaration")
                .with_help(help),
        ))
    }

    /// Wraps a solver error (which has no span) at the declaration that caused it.
    pub fn solver(span: Span, stage: &str, err: impl std::fmt::Display) -> ExecError {
        ExecError::at(
            span,
            "solver",
            format!("{stage} failed: {err}"),
            "the solver rejected this declaration's values; the message says which part",
        )
    }

    /// An error caused by one field's value, labelled at that value: `span` is the IR
    /// struct's `span_of("field")` (which falls back to the declaration for a default).
    pub fn field(
        span: Span,
        code: &str,
        message: impl Into<String>,
        help: impl Into<String>,
    ) -> ExecError {
        ExecError::Scenario(Box::new(
            Diagnostic::error(code, message)
                .with_label(span, "this value")
                .with_help(help),
        ))
    }

    /// Wraps a solver error caused by one field's value, labelled at that value (see
    /// [`ExecError::field`]).
    pub fn solver_field(span: Span, stage: &str, err: impl std::fmt::Display) -> ExecError {
        ExecError::field(
            span,
            "solver",
            format!("{stage} failed: {err}"),
            "the solver rejected this value; the message says why",
        )
    }
}

impl From<DataError> for ExecError {
    fn from(e: DataError) -> Self {
        ExecError::Data(Box::new(e))
    }
}

impl std::fmt::Display for ExecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExecError::Scenario(d) => write!(f, "{d}"),
            ExecError::Data(d) => write!(f, "{d}"),
            ExecError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for ExecError {}
