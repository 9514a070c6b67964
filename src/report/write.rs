//! Writing a bundle without ever losing anything.
//!
//! Everything goes into a temporary sibling folder `.<name>.dvti-tmp-<pid>-<n>`, which starts
//! with the bundle marker so that an abandoned one can be recognised later. Only when it is
//! complete and synced does it take the place of `<out>`:
//!
//! - no `<out>` yet: one `renameat2(RENAME_NOREPLACE)`;
//! - `<out>` is an empty folder or a bundle dvti wrote and nobody changed (proved by
//!   [`out_dir::inspect`]): one `renameat2(RENAME_EXCHANGE)`, so there is no moment without a
//!   bundle at `<out>`; the old bundle, now at the temporary name, is checked again and removed
//!   file by file, by the names its manifest lists;
//! - anything else at `<out>` is refused and left untouched.
//!
//! Where the exchange is not available (not Linux or macOS, or a file system without it), the
//! old bundle is first renamed to `.<name>.dvti-old-<pid>-<n>`; if the process dies between
//! the two renames, the next write restores it (see [`out_dir::clean_stale`]).
//!
//! A stop request (the CLI turns SIGINT/SIGTERM/SIGHUP into one) is honoured between files:
//! the temporary folder is removed and the old bundle stays. Once the swap has happened the
//! run completes.

use std::ffi::{OsStr, OsString};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::manifest::{sha256_hex, OutputFile};
use super::model::Bundle;
use super::out_dir::{self, Existing, MANIFEST, MARKER, MARKER_TEXT, TIMING};
use super::render;
use super::swap;
use super::ReportError;

/// Renders the bundle's files one by one, relative to its folder, handing each to `sink` as
/// soon as it is rendered: the marker, tables (CSV, then `tables.xlsx`), data, exports,
/// figures (each checked as it comes), `report.md`, `report.html`, `manifest.json` (listing
/// every file before it) and `timing.json`. A bad figure thus fails part-way through.
pub fn for_each_output(
    bundle: &Bundle,
    mut sink: impl FnMut(&Path, &[u8]) -> Result<(), ReportError>,
) -> Result<(), ReportError> {
    bundle.validate()?;
    let mut outputs = Vec::new();
    let mut emit_bytes = |rel: PathBuf, bytes: &[u8]| -> Result<(), ReportError> {
        outputs.push(OutputFile {
            path: slash_path(&rel),
            sha256: sha256_hex(bytes),
            bytes: bytes.len() as u64,
        });
        sink(&rel, bytes)
    };
    emit_bytes(PathBuf::from(MARKER), MARKER_TEXT.as_bytes())?;
    for s in &bundle.sections {
        for t in &s.tables {
            let rel = Path::new("tables").join(format!("{}.csv", t.id));
            emit_bytes(rel, render::table_csv(t)?.as_bytes())?;
        }
    }
    emit_bytes(PathBuf::from(XLSX), &super::xlsx::workbook(bundle)?)?;
    let mut emit = |rel: PathBuf, text: &str| emit_bytes(rel, text.as_bytes());
    for (name, value) in &bundle.data {
        let rel = Path::new("data").join(format!("{name}.json"));
        emit(rel, &render::pretty_json(&format!("data {name}"), value)?)?;
    }
    for (name, text) in &bundle.exports {
        super::model::check_id("export", name)?;
        emit(Path::new("exports").join(name), text)?;
    }
    for s in &bundle.sections {
        for f in &s.figures {
            f.validate_svg()?;
            let mut svg = f.svg_element().trim_end().to_owned();
            svg.push('\n');
            emit(Path::new("figures").join(format!("{}.svg", f.id)), &svg)?;
        }
    }
    emit(PathBuf::from("report.md"), &render::markdown(bundle))?;
    emit(PathBuf::from("report.html"), &render::html(bundle)?)?;
    let mut manifest = bundle.manifest.clone();
    manifest.outputs = outputs;
    sink(
        Path::new(MANIFEST),
        render::pretty_json("manifest", &manifest)?.as_bytes(),
    )?;
    sink(
        Path::new(TIMING),
        render::pretty_json("timing", &bundle.timing)?.as_bytes(),
    )
}

/// The workbook of every table, `tables.xlsx` ([`super::xlsx`]).
pub const XLSX: &str = "tables.xlsx";

/// [`for_each_output`] for the text files only (every file but `tables.xlsx`), as text.
pub fn for_each_file(
    bundle: &Bundle,
    mut sink: impl FnMut(&Path, &str) -> Result<(), ReportError>,
) -> Result<(), ReportError> {
    for_each_output(bundle, |rel, bytes| {
        if rel == Path::new(XLSX) {
            return Ok(());
        }
        let text = std::str::from_utf8(bytes).map_err(|e| ReportError::Render {
            what: slash_path(rel),
            reason: e.to_string(),
        })?;
        sink(rel, text)
    })
}

/// A relative path with `/` separators, as the manifest lists it.
fn slash_path(rel: &Path) -> String {
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// Every file of the bundle in memory as bytes, `tables.xlsx` included, in writing order.
pub fn render_outputs(bundle: &Bundle) -> Result<Vec<(PathBuf, Vec<u8>)>, ReportError> {
    let mut files = Vec::new();
    for_each_output(bundle, |rel, contents| {
        files.push((rel.to_path_buf(), contents.to_vec()));
        Ok(())
    })?;
    Ok(files)
}

/// The bundle's text files in memory (all but `tables.xlsx`, see [`render_outputs`]), in
/// writing order (for tests and previews).
pub fn render_files(bundle: &Bundle) -> Result<Vec<(PathBuf, String)>, ReportError> {
    let mut files = Vec::new();
    for_each_file(bundle, |rel, contents| {
        files.push((rel.to_path_buf(), contents.to_owned()));
        Ok(())
    })?;
    Ok(files)
}

pub(super) fn io_err<'a>(
    path: &'a Path,
    what: &'static str,
) -> impl FnOnce(std::io::Error) -> ReportError + 'a {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        what,
        source,
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A sibling path `.<name>.<tag>-<pid>-<n>` that does not exist yet.
fn sibling(parent: &Path, name: &OsStr, tag: &str) -> PathBuf {
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let p = parent.join(out_dir::sibling_name(name, tag, std::process::id(), n));
        if p.symlink_metadata().is_err() {
            return p;
        }
    }
}

fn write_file(dir: &Path, rel: &Path, contents: &[u8]) -> Result<(), ReportError> {
    let path = dir.join(rel);
    if let Some(p) = path.parent() {
        fs::create_dir_all(p).map_err(io_err(p, "create folder"))?;
    }
    // `create_new`: two outputs with one name would be a bug, never a silent overwrite.
    let mut f = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)
        .map_err(io_err(&path, "create file"))?;
    f.write_all(contents).map_err(io_err(&path, "write file"))?;
    f.sync_all().map_err(io_err(&path, "sync file"))?;
    Ok(())
}

/// Syncs a folder's entries to disk, so a rename that follows cannot overtake them.
fn sync_dir(dir: &Path) -> Result<(), ReportError> {
    fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io_err(dir, "sync folder"))
}

/// Options of [`write_bundle_with`].
pub struct WriteOptions<'a> {
    /// Polled between files and before the swap: `true` stops the write, removes the temporary
    /// folder and returns [`ReportError::Interrupted`].
    pub stop_requested: &'a dyn Fn() -> bool,
}

impl Default for WriteOptions<'_> {
    fn default() -> Self {
        WriteOptions {
            stop_requested: &|| false,
        }
    }
}

/// What a successful write did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The bundle's folder.
    pub path: PathBuf,
    /// Things the user should know that did not fail the write (a stale folder that could not
    /// be removed, an old bundle restored, …).
    pub notes: Vec<String>,
}

/// The folder's name and its parent (`.` for a bare name); refuses `.`, `..` and `/`, which
/// name a folder by where it is rather than what it is.
fn split_out(out: &Path) -> Result<(OsString, PathBuf), ReportError> {
    let last = out.components().next_back();
    let name = match last {
        Some(std::path::Component::Normal(n)) => n.to_os_string(),
        _ => {
            return Err(ReportError::BadOutput {
                path: out.to_path_buf(),
                reason: "it names a folder by where it is (`.`, `..` or `/`), not a folder for \
                         the bundle"
                    .into(),
            })
        }
    };
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((name, parent))
}

/// Checks, before any work is done, that `out` could receive a bundle: refuses what
/// [`write_bundle`] would refuse, so a long run does not end in a refusal.
pub fn check_output(out: &Path) -> Result<(), ReportError> {
    split_out(out)?;
    out_dir::inspect(out).map(|_| ())
}

/// Writes `bundle` to the folder `out` and returns its path (see the module documentation for
/// what may be replaced and how).
pub fn write_bundle(bundle: &Bundle, out: &Path) -> Result<PathBuf, ReportError> {
    write_bundle_with(bundle, out, &WriteOptions::default()).map(|w| w.path)
}

/// [`write_bundle`] with a stop request and the notes of what else was done.
pub fn write_bundle_with(
    bundle: &Bundle,
    out: &Path,
    opts: &WriteOptions<'_>,
) -> Result<Written, ReportError> {
    bundle.validate()?;
    let (name, parent) = split_out(out)?;
    fs::create_dir_all(&parent).map_err(io_err(&parent, "create folder"))?;
    let mut notes = out_dir::clean_stale(&parent, &name);
    let existing = out_dir::inspect(out)?;

    let tmp = sibling(&parent, &name, out_dir::TMP_TAG);
    fs::create_dir(&tmp).map_err(io_err(&tmp, "create temporary folder"))?;
    let written = write_into(bundle, &tmp, opts);
    if let Err(e) = written {
        // The folder is dvti's own and holds only what this call wrote.
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
    }
    commit(&tmp, out, &parent, &name, existing, &mut notes)?;
    Ok(Written {
        path: out.to_path_buf(),
        notes,
    })
}

fn write_into(bundle: &Bundle, tmp: &Path, opts: &WriteOptions<'_>) -> Result<(), ReportError> {
    let mut dirs = vec![tmp.to_path_buf()];
    for_each_output(bundle, |rel, contents| {
        if (opts.stop_requested)() {
            return Err(ReportError::Interrupted);
        }
        if let Some(d) = rel.parent().filter(|d| !d.as_os_str().is_empty()) {
            let d = tmp.join(d);
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
        write_file(tmp, rel, contents)
    })?;
    for d in &dirs {
        sync_dir(d)?;
    }
    if (opts.stop_requested)() {
        return Err(ReportError::Interrupted);
    }
    Ok(())
}

/// Puts the complete temporary folder in place of `out`.
fn commit(
    tmp: &Path,
    out: &Path,
    parent: &Path,
    name: &OsStr,
    existing: Existing,
    notes: &mut Vec<String>,
) -> Result<(), ReportError> {
    let discard = |e: ReportError| {
        let _ = fs::remove_dir_all(tmp);
        e
    };
    match existing {
        Existing::Nothing => swap::rename_no_replace(tmp, out)
            .map_err(io_err(out, "move the new bundle into place"))
            .map_err(discard)?,
        Existing::Empty | Existing::Bundle(_) => {
            // Inspected again right before the swap: the folder may have changed during the run.
            out_dir::inspect(out).map_err(discard)?;
            let backup = sibling(parent, name, out_dir::OLD_TAG);
            let old_at = swap::replace(tmp, out, &backup)
                .map_err(io_err(out, "move the new bundle into place"))
                .map_err(discard)?;
            notes.extend(out_dir::remove_old(&old_at, out));
        }
    }
    sync_dir(parent)
}
