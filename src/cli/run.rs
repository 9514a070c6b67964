//! `dvti run` (being wired up).

use std::process::ExitCode;

/// Runs `dvti run`.
pub fn run(_file: &std::path::Path, _out: Option<&std::path::Path>) -> ExitCode {
    eprintln!("dvti run: not wired up yet");
    ExitCode::FAILURE
}
