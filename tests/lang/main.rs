//! The lang integration tests in one binary (one link instead of one per file).

mod cli;
mod diagnostics;
mod diff;
mod editor;
mod effects;
mod fuzz;
mod lsp;
mod resolve;
mod syntax;
