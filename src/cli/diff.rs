//! `dvti diff A B`: what a change means (see `crate::diff`).
//!
//! `FILE#NAME` on either side compares one declaration (`model4.dvti#model4_2012
//! model4.dvti#model4_2014`).
//! A side is a `.dvti` file, `REV:FILE` (the file at a git revision, read with `git show`;
//! its imports are read from the working tree, since the revision's own copies are not on
//! disk), or a bundle folder. With `--git`, the seven arguments git passes an external diff
//! driver (`path old-file old-hex old-mode new-file new-hex new-mode`), so
//! `git config diff.dvti.command 'dvti diff --git'` and `*.dvti diff=dvti` in
//! `.gitattributes` make `git diff` show the resolved difference. Exit codes follow
//! `git diff --exit-code`: 0 no difference (or no `--exit-code`), 1 a difference, 2 trouble.

use crate::diag::render_terminal;
use crate::diag::text::escape_line;
use crate::diff::bundle::{self, Tolerance};
use crate::diff::render::{render, Format};
use crate::diff::{diff_checked, FileDiff, Input};
use crate::input::InputKind;
use crate::resolve::{check_files, check_source, Checked};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The options of `dvti diff`.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Markdown instead of plain text.
    pub markdown: bool,
    /// Exit 1 when the meaning differs (bundles: a result beyond the tolerance).
    pub exit_code: bool,
    /// The arguments are git's external-diff arguments.
    pub git: bool,
    /// Tolerances for bundle tables.
    pub tolerance: Tolerance,
    /// Where to write the side-by-side HTML report of two bundles.
    pub html: Option<PathBuf>,
}

/// One side of a file diff: its name, its text, what it resolves to.
struct Side {
    name: String,
    text: String,
    checked: Checked,
    decl: Option<String>,
}

/// Runs `dvti diff`.
pub fn run(args: &[String], opts: &Options) -> ExitCode {
    match run_inner(args, opts) {
        Ok(differs) if differs && opts.exit_code => ExitCode::from(1),
        Ok(_) => ExitCode::SUCCESS,
        Err(msg) => {
            eprint!("{msg}");
            if !msg.ends_with('\n') {
                eprintln!();
            }
            ExitCode::from(2)
        }
    }
}

fn run_inner(args: &[String], opts: &Options) -> Result<bool, String> {
    if opts.git {
        let [path, old, _, _, new, ..] = args else {
            return Err(format!(
                "dvti diff --git: expected git's 7 external-diff arguments, got {}",
                args.len()
            ));
        };
        let before = git_temp_side(path, old, "before")?;
        let after = git_temp_side(path, new, "after")?;
        return print_file_diff(&before, &after, opts);
    }
    let [a, b] = args else {
        return Err(format!(
            "dvti diff: expected two files, `REV:FILE FILE` or two bundles, got {} argument{}",
            args.len(),
            if args.len() == 1 { "" } else { "s" }
        ));
    };
    let (pa, pb) = (Path::new(a), Path::new(b));
    if bundle::is_bundle(pa) || bundle::is_bundle(pb) {
        if !(bundle::is_bundle(pa) && bundle::is_bundle(pb)) {
            return Err("dvti diff: compare a bundle with a bundle, a file with a file".into());
        }
        let d = bundle::diff_bundles(pa, pb, &opts.tolerance)?;
        print!("{}", bundle::render(&d, a, b, opts.markdown));
        if let Some(out) = &opts.html {
            write_new(out, &bundle::html(&d, pa, pb)?)?;
            println!(
                "side-by-side report written to {}",
                escape_line(&out.to_string_lossy())
            );
        }
        return Ok(!d.results_within_tolerance());
    }
    let before = side(a)?;
    let after = side(b)?;
    print_file_diff(&before, &after, opts)
}

/// Prints the diff of two resolved files; true when their meaning differs.
fn print_file_diff(before: &Side, after: &Side, opts: &Options) -> Result<bool, String> {
    let d: FileDiff = diff_checked(input(before), input(after))?;
    let format = if opts.markdown {
        Format::Markdown
    } else {
        Format::Text
    };
    print!("{}", render(&d, format));
    Ok(!d.same_meaning())
}

fn input(s: &Side) -> Input<'_> {
    Input {
        name: &s.name,
        checked: &s.checked,
        text: &s.text,
        decl: s.decl.as_deref(),
    }
}

/// Resolves one side: a file on disk, else `REV:FILE`; either may end in `#NAME` to compare
/// one declaration.
fn side(arg: &str) -> Result<Side, String> {
    let (arg, decl) = match arg.rsplit_once('#') {
        Some((f, n)) if !Path::new(arg).exists() && is_name(n) => (f, Some(n.to_string())),
        _ => (arg, None),
    };
    let mut s = side_file(arg)?;
    s.decl = decl;
    Ok(s)
}

/// True for a declaration name (letters, digits, `_`).
fn is_name(n: &str) -> bool {
    !n.is_empty() && n.chars().all(|c| c.is_alphanumeric() || c == '_')
}

fn side_file(arg: &str) -> Result<Side, String> {
    let p = Path::new(arg);
    if p.exists() {
        let text = read_scenario(p)?;
        let checked = check_files(&[p]);
        return finish_side(arg.to_string(), text, checked);
    }
    let Some((rev, file)) = arg.split_once(':') else {
        return Err(format!("dvti diff: {}: no such file", escape_line(arg)));
    };
    let text = git_show(rev, Path::new(file))?;
    let dir = Path::new(file).parent().map(Path::to_path_buf);
    let checked = check_source(file, &text, dir.as_deref());
    finish_side(arg.to_string(), text, checked)
}

/// One side of git's external-diff call: the temporary file git wrote, resolved as if it
/// were at `path` (so its imports are found beside it); `/dev/null` is an empty file.
fn git_temp_side(path: &str, file: &str, which: &str) -> Result<Side, String> {
    let text = if file == "/dev/null" {
        String::new()
    } else {
        read_scenario(Path::new(file))?
    };
    let dir = Path::new(path).parent().map(Path::to_path_buf);
    let checked = check_source(path, &text, dir.as_deref());
    finish_side(format!("{path} ({which})"), text, checked)
}

fn read_scenario(p: &Path) -> Result<String, String> {
    let bytes = crate::input::read(p, InputKind::SCENARIO).map_err(|e| {
        format!(
            "dvti diff: {} {}",
            escape_line(&p.to_string_lossy()),
            e.predicate(InputKind::SCENARIO)
        )
    })?;
    String::from_utf8(bytes).map_err(|_| {
        format!(
            "dvti diff: {}: not valid UTF-8",
            escape_line(&p.to_string_lossy())
        )
    })
}

/// A side that does not resolve cannot be compared: its diagnostics are the message.
fn finish_side(name: String, text: String, checked: Checked) -> Result<Side, String> {
    if checked.has_errors() {
        let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
        return Err(format!(
            "{}dvti diff: {} does not resolve; fix it first (`dvti check`)",
            render_terminal(&checked.diagnostics, color),
            escape_line(&name)
        ));
    }
    Ok(Side {
        name,
        text,
        checked,
        decl: None,
    })
}

/// The text of `file` at revision `rev` (`git show REV:./FILE`, run in the file's folder so
/// the path is taken relative to it as the user wrote it).
fn git_show(rev: &str, file: &Path) -> Result<String, String> {
    let dir = file
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = file.file_name().unwrap_or_default().to_string_lossy();
    let out = std::process::Command::new("git")
        .arg("-C")
        .arg(dir)
        .arg("show")
        .arg(format!("{rev}:./{name}"))
        .output()
        .map_err(|e| format!("dvti diff: cannot run git: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "dvti diff: git show {}:{} failed: {}",
            escape_line(rev),
            escape_line(&file.to_string_lossy()),
            escape_line(String::from_utf8_lossy(&out.stderr).trim())
        ));
    }
    String::from_utf8(out.stdout)
        .map_err(|_| "dvti diff: the file at that revision is not UTF-8".into())
}

/// Writes a new file; an existing one is never replaced.
fn write_new(path: &Path, text: &str) -> Result<(), String> {
    use std::io::Write;
    let shown = escape_line(&path.to_string_lossy()).into_owned();
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => {
                format!("dvti diff: {shown} exists; choose another --html path")
            }
            _ => format!("dvti diff: cannot create {shown}: {e}"),
        })?;
    let done = f.write_all(text.as_bytes()).and_then(|_| f.sync_all());
    if let Err(e) = done {
        let _ = std::fs::remove_file(path);
        return Err(format!("dvti diff: cannot write {shown}: {e}"));
    }
    Ok(())
}

/// Parses `--tol KEY=VALUE` (a column name or unit and its absolute tolerance).
pub fn parse_tol(s: &str) -> Result<(String, f64), String> {
    let (k, v) = s
        .rsplit_once('=')
        .ok_or_else(|| format!("`{s}`: expected COLUMN_OR_UNIT=TOLERANCE, e.g. DLF=0.5"))?;
    let x: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{v}` is not a number"))?;
    if !(x.is_finite() && x >= 0.0) {
        return Err(format!("`{v}`: a tolerance is a finite number ≥ 0"));
    }
    Ok((k.trim().to_string(), x))
}
