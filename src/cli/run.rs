//! `dvti run FILE [--out DIR]`: compile, execute, write the report bundle.

use crate::diag::render_terminal;
use crate::exec::bundle::build_bundle;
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

/// Runs `dvti run`.
pub fn run(file: &Path, out: Option<&Path>) -> ExitCode {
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
    if module.scenarios.is_empty() && module.studies.is_empty() {
        eprintln!("dvti run: {} declares no scenario or study", module.file);
        return ExitCode::FAILURE;
    }
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("dvti run: cannot read {}: {e}", file.display());
            return ExitCode::FAILURE;
        }
    };
    let bundle = match build_bundle(module, &text) {
        Ok(b) => b,
        Err(e) => {
            eprint!("{}", render_exec_error(e, &checked.sources, color));
            eprintln!("dvti run: failed; no bundle was written");
            return ExitCode::FAILURE;
        }
    };
    let out = out.map_or_else(|| default_out(file), Path::to_path_buf);
    match write_bundle(&bundle, &out) {
        Ok(path) => {
            println!("dvti run: bundle written to {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("dvti run: cannot write the bundle: {e}");
            ExitCode::FAILURE
        }
    }
}
