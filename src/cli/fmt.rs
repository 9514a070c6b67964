//! `dvti fmt` (being wired up).

use std::process::ExitCode;

/// Runs `dvti fmt`.
pub fn run(_args: &[std::path::PathBuf], _check: bool) -> ExitCode {
    eprintln!("dvti fmt: not wired up yet");
    ExitCode::FAILURE
}
