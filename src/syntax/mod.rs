//! Syntax: `grammar/dvti.pest` → pest pairs → [`ast::Module`] with spans, plus the
//! canonical formatter ([`fmt::format_module`]).
//!
//! [`parse`] never panics, whatever bytes it is given (property-tested in
//! `tests/lang_fuzz.rs`); malformed input is a [`SyntaxError`].

pub mod ast;
mod errors;
pub mod fmt;
mod parser;
mod trivia;

pub use ast::{FileId, Span};
pub use parser::{parse, SyntaxError, MAX_NESTING};

/// Parses and formats `text` in one step (the core of `dvti fmt`).
pub fn format_source(text: &str) -> Result<String, Box<SyntaxError>> {
    let m = parse(text, FileId(0))?;
    Ok(fmt::format_module(&m))
}
