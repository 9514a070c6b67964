//! `dvti explain FILE`: print the stage graph of a file (every stage with its kind, hash,
//! inputs and files), then each scenario, study and loop with the stages it uses and their
//! memory and work estimates against the budget.

use crate::diag::render_terminal;
use crate::diag::text::{escape_line, escape_text};
use crate::resolve::check_files;
use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

/// Runs `dvti explain`: stages, their inputs and content hashes, to stdout (file names the
/// scenario wrote are escaped like every other input text).
pub fn run(file: &Path, cache: Option<&Path>) -> ExitCode {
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
    if module.scenarios.is_empty()
        && module.studies.is_empty()
        && module.loops.is_empty()
        && module.tracksides.is_empty()
    {
        eprintln!(
            "dvti explain: {} declares no scenario, study, loop or trackside array",
            escape_line(&module.file)
        );
        return ExitCode::FAILURE;
    }
    let budget = crate::exec::budget::Budget::machine();
    let threads = rayon::current_num_threads();
    let g = crate::exec::build_graph(module);
    let estimates = crate::exec::budget::graph_estimates(&g);
    let mut out = g.graph.explain(&g.name);
    for (u, (_, est)) in g.units.iter().zip(&estimates) {
        out.push_str(&unit(&g, u));
        out.push_str(&crate::exec::budget::explain(est, threads, &budget));
    }
    if let Some(dir) = cache {
        // Only an existing cache is read: explaining never creates one.
        if !dir.join(crate::plan::MARKER).is_file() {
            eprintln!(
                "dvti explain: --cache {} is not a dvti stage cache",
                crate::diag::text::path_line(dir)
            );
            return ExitCode::FAILURE;
        }
        match crate::plan::Store::open(dir) {
            Ok(store) => {
                let key = crate::scale::sources_key(&checked.sources);
                out.push_str(&crate::scale::explain_cache(&g, &key, &store));
            }
            Err(e) => {
                eprintln!("dvti explain: --cache: {}", escape_line(&e.to_string()));
                return ExitCode::FAILURE;
            }
        }
    }
    print!("{}", escape_text(&out));
    ExitCode::SUCCESS
}

/// A unit's line: its kind, name and the stages it uses (a study also its runs' simulations,
/// a loop what it measures and tries).
fn unit(g: &crate::exec::FileGraph<'_>, u: &crate::exec::Unit<'_>) -> String {
    use crate::exec::Unit;
    let ids: Vec<String> = g.ids(u).iter().map(|i| format!("[{i}]")).collect();
    match u {
        Unit::Scenario { scenario, .. } => {
            format!("scenario {} uses {}\n", scenario.name, ids.join(" "))
        }
        Unit::Study { study, runs } => {
            let mut s = format!(
                "study {} ({} runs) uses {}\n  runs:\n",
                study.name,
                runs.len(),
                ids.join(" ")
            );
            for (run, stages) in runs {
                if let Some(h) = stages.simulate {
                    s.push_str(&format!("    DVTI_{} → [{}]\n", run.code, h.id()));
                }
            }
            s
        }
        Unit::Loop { l, .. } => format!("{}  uses {}\n", explain_loop(l), ids.join(" ")),
        Unit::Trackside { t, .. } => format!(
            "trackside {} ({} record(s)) uses {}\n",
            t.name,
            t.records.len(),
            ids.join(" ")
        ),
    }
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
                "scenario `{}` (co-simulation on its geometry, frame and modal track)",
                scenario.name
            ),
        ),
    };
    let names: Vec<&str> = l.candidates.iter().map(|e| e.name.as_str()).collect();
    format!(
        "loop {}\n  measured    {measured}\n  base model  {model}\n  candidates  {}\n  margin      held-out MS -{} %, ΔBIC <= {}, {} folds, α = {}\n",
        l.name,
        names.join(", "),
        crate::format::trimmed(l.min_cv_reduction * 100.0, 2),
        crate::format::trimmed(l.max_delta_bic, 2),
        l.folds,
        crate::format::trimmed(l.significance, 3),
    )
}
