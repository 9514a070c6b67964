//! `dvti run FILE [--out DIR]` and `dvti loop FILE [--out DIR]`: compile, execute, write
//! the report bundle.

use crate::diag::render_terminal;
use crate::exec::bundle::build;
use crate::exec::ExecError;
use crate::report::write_bundle;
use crate::resolve::check_files;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn color() -> bool {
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
        ExecError::Io(m) => format!("error: {m}\n"),
    }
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

/// Runs `dvti run` or `dvti loop`.
pub fn run(file: &Path, out: Option<&Path>, mode: Mode) -> ExitCode {
    let cmd = match mode {
        Mode::Run => "dvti run",
        Mode::Loop => "dvti loop",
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
            module.file
        );
        return ExitCode::FAILURE;
    }
    if module.scenarios.is_empty() && module.studies.is_empty() && module.loops.is_empty() {
        eprintln!("{cmd}: {} declares no scenario, study or loop", module.file);
        return ExitCode::FAILURE;
    }
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{cmd}: cannot read {}: {e}", file.display());
            return ExitCode::FAILURE;
        }
    };
    let bundle = match build(module, &text) {
        Ok(b) => {
            // The stages' warnings, as `dvti check` prints its own (also in the report).
            let warnings: Vec<_> = b
                .warnings
                .iter()
                .map(|w| checked.sources.finish(w.clone()))
                .collect();
            if !warnings.is_empty() {
                eprint!("{}", render_terminal(&warnings, color));
            }
            b.bundle
        }
        Err(e) => {
            eprint!("{}", render_exec_error(e, &checked.sources, color));
            eprintln!("{cmd}: failed; no bundle was written");
            return ExitCode::FAILURE;
        }
    };
    let out = out.map_or_else(|| default_out(file), Path::to_path_buf);
    match write_bundle(&bundle, &out) {
        Ok(path) => {
            println!("{cmd}: bundle written to {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{cmd}: cannot write the bundle: {e}");
            ExitCode::FAILURE
        }
    }
}
