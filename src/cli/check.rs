//! `dvti check` (being wired up).

use std::process::ExitCode;

/// Runs `dvti check`.
pub fn run(_args: &[std::path::PathBuf]) -> ExitCode {
    eprintln!("dvti check: not wired up yet");
    ExitCode::FAILURE
}
