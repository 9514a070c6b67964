//! `dvti explain FILE`: print the compiled stage graph of every scenario and study in a file.

use crate::diag::render_terminal;
use crate::diag::text::{escape_line, escape_text};
use crate::plan::{plan_scenario, plan_study};
use crate::resolve::check_files;
use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

/// Runs `dvti explain`: stages, their inputs and content hashes, to stdout (file names the
/// scenario wrote are escaped like every other input text).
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
    if module.scenarios.is_empty() && module.studies.is_empty() && module.loops.is_empty() {
        eprintln!(
            "dvti explain: {} declares no scenario, study or loop",
            escape_line(&module.file)
        );
        return ExitCode::FAILURE;
    }
    let budget = crate::exec::budget::Budget::machine();
    let threads = rayon::current_num_threads();
    let mut estimates = crate::exec::budget::module_estimates(module).into_iter();
    let mut cost = || {
        estimates
            .next()
            .map(|(_, e)| crate::exec::budget::explain(&e, threads, &budget))
            .unwrap_or_default()
    };
    for sc in &module.scenarios {
        print!(
            "{}",
            escape_text(&format!("{}{}", plan_scenario(sc).explain(), cost()))
        );
    }
    for st in &module.studies {
        print!(
            "{}",
            escape_text(&format!("{}{}", plan_study(st).explain(), cost()))
        );
    }
    for l in &module.loops {
        print!("{}", escape_text(&format!("{}{}", explain_loop(l), cost())));
    }
    ExitCode::SUCCESS
}

/// What a loop runs: the measurement, the base model and the candidates.
fn explain_loop(l: &crate::ir::ClosedLoop) -> String {
    use crate::ir::{LoopSubject, StiffnessKind};
    let (measured, model) = match &l.subject {
        LoopSubject::Deflection { track } => {
            let file = match track.stiffness.as_ref().map(|s| &s.kind) {
                Some(StiffnessKind::Benkelman { file, .. }) => file.written.clone(),
                _ => "?".into(),
            };
            (
                format!("Benkelman lines `{file}`"),
                format!(
                    "track `{}` (static FEM, least-squares calibration)",
                    track.name
                ),
            )
        }
        LoopSubject::WheelLoad {
            scenario,
            file,
            wheel,
            ..
        } => (
            format!("wheel-load series `{}`, wheel {wheel}", file.written),
            format!(
                "scenario `{}` (co-simulation; its stages as `dvti explain` shows them)",
                scenario.name
            ),
        ),
    };
    let names: Vec<&str> = l.candidates.iter().map(|e| e.name.as_str()).collect();
    format!(
        "loop {}\n  measured    {measured}\n  base model  {model}\n  candidates  {}\n  margin      held-out MS -{} %, ΔBIC <= {}, {} folds, α = {}\n",
        l.name,
        names.join(", "),
        crate::report::format::trimmed(l.min_cv_reduction * 100.0, 2),
        crate::report::format::trimmed(l.max_delta_bic, 2),
        l.folds,
        crate::report::format::trimmed(l.significance, 3),
    )
}
