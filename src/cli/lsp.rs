//! `dvti lsp`: the language server (see `crate::lsp`) on stdin/stdout.

use std::process::ExitCode;

/// Runs the server until the client shuts it down; a protocol failure is printed to stderr
/// (the client's log).
pub fn run() -> ExitCode {
    match crate::lsp::run_stdio() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
