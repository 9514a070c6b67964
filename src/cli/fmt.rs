//! `dvti fmt [--check] FILE…`: the canonical formatter (see `syntax::fmt`).

use crate::diag::text::path_line;
use crate::diag::{render_terminal, Diagnostic, SourceMap};
use crate::input::InputKind;
use crate::syntax::{fmt::format_module, parse};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What formatting one file found.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Already canonical.
    Unchanged,
    /// Not canonical (with `--check`) or rewritten (without).
    Changed,
}

/// Formats the text of one file: `Ok(canonical text)` or the syntax error as a diagnostic
/// (with its source attached, ready to render).
pub fn format_text(name: &str, text: &str) -> Result<String, Box<Diagnostic>> {
    let mut sources = SourceMap::new();
    let id = sources.add(name, None, text);
    match parse(text, id) {
        Ok(m) => Ok(format_module(&m)),
        Err(e) => Err(Box::new(sources.finish((*e).into()))),
    }
}

fn format_file(path: &Path, check: bool) -> Result<Outcome, String> {
    let bytes = crate::input::read(path, InputKind::SCENARIO)
        .map_err(|e| format!("{} {}", path_line(path), e.predicate(InputKind::SCENARIO)))?;
    let text =
        String::from_utf8(bytes).map_err(|_| format!("{}: not valid UTF-8", path_line(path)))?;
    let name = path.to_string_lossy().replace('\\', "/");
    let formatted = format_text(&name, &text).map_err(|d| {
        let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
        render_terminal(std::slice::from_ref(&*d), color)
    })?;
    if formatted == text {
        return Ok(Outcome::Unchanged);
    }
    if !check {
        replace_file(path, &formatted)
            .map_err(|e| format!("{}: cannot write: {e}", path_line(path)))?;
    }
    Ok(Outcome::Changed)
}

/// Replaces the file's contents through a new sibling file (`create_new`, so nothing that
/// exists is ever overwritten but the file itself) renamed over it, so an interrupted run
/// never leaves half a file. The permissions are kept; a symbolic link is followed, so the
/// link stays a link.
fn replace_file(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let target = std::fs::canonicalize(path)?;
    let perms = std::fs::metadata(&target)?.permissions();
    let dir = target.parent().unwrap_or(Path::new("."));
    let name = target.file_name().unwrap_or_default().to_string_lossy();
    let mut n = 0u32;
    let (tmp, mut f) = loop {
        let tmp = dir.join(format!(".{name}.dvti-fmt-{}-{n}", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 => n += 1,
            Err(e) => return Err(e),
        }
    };
    let done = f
        .write_all(text.as_bytes())
        .and_then(|_| f.sync_all())
        .and_then(|_| std::fs::set_permissions(&tmp, perms))
        .and_then(|_| std::fs::rename(&tmp, &target));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// Runs `dvti fmt`. With `check`, reports files that are not formatted and exits non-zero
/// if there are any; without, rewrites them.
pub fn run(args: &[PathBuf], check: bool) -> ExitCode {
    let mut failed = false;
    let mut changed = 0usize;
    for p in args {
        match format_file(p, check) {
            Ok(Outcome::Unchanged) => {}
            Ok(Outcome::Changed) => {
                changed += 1;
                if check {
                    println!(
                        "{}: not formatted (run `dvti fmt {}`)",
                        path_line(p),
                        path_line(p)
                    );
                    failed = true;
                } else {
                    println!("formatted {}", path_line(p));
                }
            }
            Err(msg) => {
                eprint!("{msg}");
                if !msg.ends_with('\n') {
                    eprintln!();
                }
                failed = true;
            }
        }
    }
    if check && !failed {
        println!(
            "dvti fmt: {} file{} formatted",
            args.len(),
            if args.len() == 1 { "" } else { "s" }
        );
    } else if !check && !failed && changed == 0 {
        println!("dvti fmt: nothing to change");
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
