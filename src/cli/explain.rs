//! `dvti explain FILE`: print the compiled stage graph of every scenario and study in a file.

use crate::diag::render_terminal;
use crate::plan::{plan_scenario, plan_study};
use crate::resolve::check_files;
use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

/// Runs `dvti explain`: stages, their inputs and content hashes, to stdout.
pub fn run(file: &Path) -> ExitCode {
    let checked = check_files(&[file]);
    let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    if !checked.diagnostics.is_empty() {
        eprint!("{}", render_terminal(&checked.diagnostics, color));
    }
    if checked.has_errors() {
        return ExitCode::FAILURE;
    }
    let Some(module) = checked.modules.first() else {
        return ExitCode::FAILURE;
    };
    if module.scenarios.is_empty() && module.studies.is_empty() {
        eprintln!(
            "dvti explain: {} declares no scenario or study",
            module.file
        );
        return ExitCode::FAILURE;
    }
    for sc in &module.scenarios {
        print!("{}", plan_scenario(sc).explain());
    }
    for st in &module.studies {
        print!("{}", plan_study(st).explain());
    }
    ExitCode::SUCCESS
}
