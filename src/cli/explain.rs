//! `dvti explain` (being wired up).

use std::process::ExitCode;

/// Runs `dvti explain`.
pub fn run(_file: &std::path::Path) -> ExitCode {
    eprintln!("dvti explain: not wired up yet");
    ExitCode::FAILURE
}
