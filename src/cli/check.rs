//! `dvti check FILE…`: parse, resolve and type-check; print every diagnostic.

use crate::diag::render_terminal;
use crate::diag::text::escape_line;
use crate::exec::inputs::check_inputs;
use crate::resolve::check_files;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Runs `dvti check`: diagnostics go to stderr, a one-line summary per file to stdout.
/// Exits non-zero if there is any error.
pub fn run(args: &[PathBuf], max_memory: Option<&str>) -> ExitCode {
    let budget = match super::run::budget(max_memory) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("dvti check: --max-memory: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut checked = check_files(args);
    let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    // The data files, read as `dvti run` reads them (same readers, same diagnostics).
    let inputs = check_inputs(&checked.modules);
    let n_input_errors = inputs.errors.len();
    // What a run would refuse for its size, `check` refuses too.
    if !checked.has_errors() && n_input_errors == 0 {
        let threads = rayon::current_num_threads();
        let over: Vec<_> = checked
            .modules
            .iter()
            .flat_map(|m| crate::exec::budget::check(m, &budget, threads))
            .map(|d| checked.sources.finish(d))
            .collect();
        checked.diagnostics.extend(over);
    }
    if !checked.diagnostics.is_empty() {
        eprint!("{}", render_terminal(&checked.diagnostics, color));
    }
    for e in inputs.errors {
        eprint!("{}", super::render_exec_error(e, &checked.sources, color));
    }
    let input_warnings: Vec<_> = inputs
        .warnings
        .into_iter()
        .map(|w| checked.sources.finish(w))
        .collect();
    if !input_warnings.is_empty() {
        eprint!("{}", render_terminal(&input_warnings, color));
    }
    for m in &checked.modules {
        let mut parts = Vec::new();
        let mut count = |n: usize, one: &str, many: &str| {
            if n > 0 {
                parts.push(format!("{n} {}", if n == 1 { one } else { many }));
            }
        };
        count(m.scenarios.len(), "scenario", "scenarios");
        count(m.studies.len(), "study", "studies");
        count(m.loops.len(), "loop", "loops");
        count(m.effects.len(), "effect", "effects");
        count(m.tracks.len(), "track", "tracks");
        count(m.vehicles.len(), "vehicle", "vehicles");
        count(m.rails.len(), "rail", "rails");
        count(m.spectra.len(), "spectrum", "spectra");
        count(m.pads.len(), "pad", "pads");
        count(m.sleepers.len(), "sleeper", "sleepers");
        count(m.geometries.len(), "geometry", "geometries");
        let runs: usize = m.studies.iter().map(|s| s.runs.len()).sum();
        if runs > 0 {
            parts.push(format!("{runs} study runs"));
        }
        let what = if parts.is_empty() {
            "nothing declared".to_string()
        } else {
            parts.join(", ")
        };
        println!("{}: {what}", escape_line(&m.file));
    }
    let resolve_errors = checked.diagnostics.iter().filter(|d| d.is_error()).count();
    let warnings = checked.diagnostics.len() - resolve_errors + input_warnings.len();
    let errors = resolve_errors + n_input_errors;
    if errors > 0 {
        eprintln!(
            "dvti check: {errors} error{}, {warnings} warning{}",
            if errors == 1 { "" } else { "s" },
            if warnings == 1 { "" } else { "s" }
        );
        ExitCode::FAILURE
    } else {
        println!(
            "dvti check: {} file{} ok{}",
            args.len(),
            if args.len() == 1 { "" } else { "s" },
            if warnings > 0 {
                format!(
                    ", {warnings} warning{}",
                    if warnings == 1 { "" } else { "s" }
                )
            } else {
                String::new()
            }
        );
        ExitCode::SUCCESS
    }
}
