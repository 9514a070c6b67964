//! `dvti run FILE [--out DIR]` and `dvti loop FILE [--out DIR]`: compile, execute, write
//! the report bundle.

use crate::diag::render_terminal;
use crate::diag::text::{escape_line, escape_text, path_line};
use crate::exec::ExecError;
use crate::input::InputKind;
use crate::report::bundle::build_graph_bundle;
use crate::report::{check_output, write_bundle_with, ReportError, WriteOptions};
use crate::resolve::check_files;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// True when stderr is a terminal that takes colour.
pub fn color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Renders an execution error the way `dvti check` renders diagnostics.
pub fn render_exec_error(e: ExecError, sources: &crate::diag::SourceMap, color: bool) -> String {
    match e {
        ExecError::Scenario(d) => render_terminal(&[sources.finish(*d)], color),
        ExecError::Data(d) => {
            let theme = if color {
                GraphicalTheme::unicode()
            } else {
                GraphicalTheme::unicode_nocolor()
            };
            let mut out = String::new();
            if GraphicalReportHandler::new_themed(theme)
                .with_links(false)
                .render_report(&mut out, d.as_ref())
                .is_err()
            {
                out = d.to_string();
            }
            out
        }
        ExecError::Io(m) => format!("error: {}\n", escape_text(&m)),
    }
}

/// Renders a refusal or failure to write the bundle as a diagnostic (message and help).
pub fn render_report_error(e: &ReportError, color: bool) -> String {
    let code = match e {
        ReportError::NotABundle { .. } | ReportError::BadOutput { .. } => "output_refused",
        ReportError::Interrupted => "interrupted",
        _ => "bundle_write",
    };
    let d = crate::diag::Diagnostic::error(code, e.to_string()).with_help_opt(e.help());
    render_terminal(&[d], color)
}

/// The default bundle folder: `out/<file stem>`.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("bundle");
    Path::new("out").join(stem)
}

/// Which command runs: `dvti run` (everything the file declares) or `dvti loop` (the same
/// bundle, but the file must declare a `loop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// `dvti run`.
    Run,
    /// `dvti loop`.
    Loop,
}

/// The budget of a run: `--max-memory` if given, else the machine's default.
pub fn budget(max_memory: Option<&str>) -> Result<crate::exec::budget::Budget, String> {
    match max_memory {
        Some(t) => crate::exec::budget::Budget::given(t),
        None => Ok(crate::exec::budget::Budget::machine()),
    }
}

/// How a run may scale: a stage cache and a shard of the graph (`dvti run` only).
#[derive(Debug, Default)]
pub struct Scale {
    /// `--cache DIR`.
    pub cache: Option<PathBuf>,
    /// `--shard I/N`.
    pub shard: Option<String>,
}

/// Runs `dvti run` or `dvti loop`.
pub fn run(
    file: &Path,
    out: Option<&Path>,
    max_memory: Option<&str>,
    mode: Mode,
    scale: &Scale,
) -> ExitCode {
    let cmd = match mode {
        Mode::Run => "dvti run",
        Mode::Loop => "dvti loop",
    };
    let interrupts = super::signals::Interrupts::install();
    let budget = match budget(max_memory) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{cmd}: --max-memory: {e}");
            return ExitCode::FAILURE;
        }
    };
    let checked = check_files(&[file]);
    let color = color();
    if !checked.diagnostics.is_empty() {
        eprint!("{}", render_terminal(&checked.diagnostics, color));
    }
    if checked.has_errors() {
        return ExitCode::FAILURE;
    }
    let Some(module) = checked.modules.first() else {
        return ExitCode::FAILURE;
    };
    if mode == Mode::Loop && module.loops.is_empty() {
        eprintln!(
            "{cmd}: {} declares no `loop` block (write `loop name {{ model = …, candidates = effects }}`)",
            escape_line(&module.file)
        );
        return ExitCode::FAILURE;
    }
    if module.scenarios.is_empty()
        && module.studies.is_empty()
        && module.loops.is_empty()
        && module.tracksides.is_empty()
    {
        eprintln!(
            "{cmd}: {} declares no scenario, study, loop or trackside array",
            escape_line(&module.file)
        );
        return ExitCode::FAILURE;
    }
    let text = match crate::input::read(file, InputKind::SCENARIO).map(String::from_utf8) {
        Ok(Ok(t)) => t,
        Ok(Err(_)) => {
            eprintln!("{cmd}: {} is not valid UTF-8", path_line(file));
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!(
                "{cmd}: {} {}",
                path_line(file),
                e.predicate(InputKind::SCENARIO)
            );
            return ExitCode::FAILURE;
        }
    };
    let threads = rayon::current_num_threads();
    let graph = crate::exec::build_graph(module);
    let over = crate::exec::budget::check_graph(&graph, &budget, threads);
    if !over.is_empty() {
        let over: Vec<_> = over
            .into_iter()
            .map(|d| checked.sources.finish(d))
            .collect();
        eprint!("{}", render_terminal(&over, color));
        eprintln!("{cmd}: nothing was run");
        return ExitCode::FAILURE;
    }
    let opened = match super::scale::open_scale(scale, color) {
        Ok(o) => o,
        Err(code) => return code,
    };
    if let Some(shard) = opened.shard {
        let job = super::scale::ShardJob {
            file,
            sources: &checked.sources,
            graph: &graph,
            shard,
            cache: opened.cache.as_ref(),
            out,
        };
        return super::scale::run_shard(&job, color);
    }
    let out = out.map_or_else(|| default_out(file), Path::to_path_buf);
    // Refuse an output that cannot be replaced before the work, not after it.
    if let Err(e) = check_output(&out) {
        eprint!("{}", render_report_error(&e, color));
        eprintln!("{cmd}: nothing was run");
        return ExitCode::FAILURE;
    }
    let key = crate::scale::sources_key(&checked.sources);
    let built = match &opened.cache {
        None => build_graph_bundle(module, &text, &graph),
        Some(c) => crate::scale::build_bundle(module, &text, &graph, &key, Some(c), &[]).map(
            |(b, done)| {
                super::scale::report_reuse(cmd, &graph, &done);
                b
            },
        ),
    };
    let mut bundle = match built {
        Ok(b) => {
            print_warnings(&b.warnings, &checked.sources, color);
            b.bundle
        }
        Err(e) => {
            eprint!("{}", render_exec_error(e, &checked.sources, color));
            eprintln!("{cmd}: failed; no bundle was written");
            return ExitCode::FAILURE;
        }
    };
    bundle.timing.estimated_peak_bytes =
        Some(crate::exec::budget::graph_peak(&graph, threads) as u64);
    bundle.timing.measured_peak_bytes = crate::exec::budget::measured_peak();
    interrupts.defer();
    let stop = || interrupts.requested().is_some();
    let opts = WriteOptions {
        stop_requested: &stop,
    };
    match write_bundle_with(&bundle, &out, &opts) {
        Ok(w) => {
            for n in &w.notes {
                eprintln!("{cmd}: note: {}", escape_line(n));
            }
            println!("{cmd}: bundle written to {}", path_line(&w.path));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprint!("{}", render_report_error(&e, color));
            match (&e, interrupts.requested()) {
                (ReportError::Interrupted, Some(sig)) => {
                    eprintln!("{cmd}: stopped by signal {sig}");
                    ExitCode::from(u8::try_from(128 + sig).unwrap_or(1))
                }
                _ => {
                    eprintln!("{cmd}: cannot write the bundle");
                    ExitCode::FAILURE
                }
            }
        }
    }
}

/// Prints the stages' warnings as `dvti check` prints its own (they are also in the report).
pub(super) fn print_warnings(
    warnings: &[crate::diag::Diagnostic],
    sources: &crate::diag::SourceMap,
    color: bool,
) {
    let finished: Vec<_> = warnings.iter().map(|w| sources.finish(w.clone())).collect();
    if !finished.is_empty() {
        eprint!("{}", render_terminal(&finished, color));
    }
}
