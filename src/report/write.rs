//! Writing a bundle: everything goes into a temporary sibling folder, which is renamed into
//! place only when complete. A failure removes the temporary folder and leaves any existing
//! bundle untouched; an existing bundle is replaced only by a complete new one.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::model::Bundle;
use super::render;
use super::ReportError;

/// Renders the bundle's files one by one, relative to its folder, handing each to `sink` as
/// soon as it is rendered: tables, data, figures (each checked as it comes), `report.md`,
/// `report.html`, `manifest.json`, `timing.json`. A bad figure thus fails part-way through.
pub fn for_each_file(
    bundle: &Bundle,
    mut sink: impl FnMut(&Path, &str) -> Result<(), ReportError>,
) -> Result<(), ReportError> {
    bundle.validate()?;
    for s in &bundle.sections {
        for t in &s.tables {
            let rel = Path::new("tables").join(format!("{}.csv", t.id));
            sink(&rel, &render::table_csv(t)?)?;
        }
    }
    for (name, value) in &bundle.data {
        let rel = Path::new("data").join(format!("{name}.json"));
        sink(&rel, &render::pretty_json(&format!("data {name}"), value)?)?;
    }
    for (name, text) in &bundle.exports {
        super::model::check_id("export", name)?;
        sink(&Path::new("exports").join(name), text)?;
    }
    for s in &bundle.sections {
        for f in &s.figures {
            f.validate_svg()?;
            let mut svg = f.svg_element().trim_end().to_owned();
            svg.push('\n');
            sink(&Path::new("figures").join(format!("{}.svg", f.id)), &svg)?;
        }
    }
    sink(Path::new("report.md"), &render::markdown(bundle))?;
    sink(Path::new("report.html"), &render::html(bundle)?)?;
    sink(
        Path::new("manifest.json"),
        &render::pretty_json("manifest", &bundle.manifest)?,
    )?;
    sink(
        Path::new("timing.json"),
        &render::pretty_json("timing", &bundle.timing)?,
    )
}

/// All of the bundle's files in memory, in writing order (for tests and previews).
pub fn render_files(bundle: &Bundle) -> Result<Vec<(PathBuf, String)>, ReportError> {
    let mut files = Vec::new();
    for_each_file(bundle, |rel, contents| {
        files.push((rel.to_path_buf(), contents.to_owned()));
        Ok(())
    })?;
    Ok(files)
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn io_err<'a>(
    path: &'a Path,
    what: &'static str,
) -> impl FnOnce(std::io::Error) -> ReportError + 'a {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        what,
        source,
    }
}

/// A sibling path `.<name>.<tag>-<pid>-<n>` that does not exist yet.
fn sibling(parent: &Path, name: &str, tag: &str) -> PathBuf {
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let p = parent.join(format!(".{name}.{tag}-{}-{n}", std::process::id()));
        if !p.exists() {
            return p;
        }
    }
}

fn write_file(dir: &Path, rel: &Path, contents: &str) -> Result<(), ReportError> {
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
    f.write_all(contents.as_bytes())
        .map_err(io_err(&path, "write file"))?;
    f.sync_all().map_err(io_err(&path, "sync file"))?;
    Ok(())
}

fn write_into(bundle: &Bundle, dir: &Path) -> Result<(), ReportError> {
    for_each_file(bundle, |rel, contents| write_file(dir, rel, contents))
}

/// True for a folder that may be replaced: empty, or holding a bundle's `manifest.json`.
fn replaceable(out: &Path) -> Result<bool, ReportError> {
    if !out.is_dir() {
        return Ok(false);
    }
    if out.join("manifest.json").is_file() {
        return Ok(true);
    }
    let mut entries = fs::read_dir(out).map_err(io_err(out, "read folder"))?;
    Ok(entries.next().is_none())
}

/// Writes `bundle` to the folder `out` and returns its path. Missing parent folders are
/// created. An existing `out` must be an earlier bundle (or empty); it is replaced only once the
/// new bundle is complete (old → backup, new → `out`, backup deleted). On any error nothing is
/// left behind and an existing bundle is unchanged.
pub fn write_bundle(bundle: &Bundle, out: &Path) -> Result<PathBuf, ReportError> {
    bundle.validate()?;
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty() && *n != "." && *n != "..")
        .ok_or_else(|| ReportError::BadOutput {
            path: out.to_path_buf(),
            reason: "the output folder needs a plain, valid UTF-8 name".into(),
        })?
        .to_owned();
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&parent).map_err(io_err(&parent, "create folder"))?;
    let exists = out.symlink_metadata().is_ok();
    if exists && !replaceable(out)? {
        return Err(ReportError::BadOutput {
            path: out.to_path_buf(),
            reason: "it exists and is not a dvti bundle (no manifest.json); refusing to replace it"
                .into(),
        });
    }

    let tmp = sibling(&parent, &name, "dvti-tmp");
    fs::create_dir(&tmp).map_err(io_err(&tmp, "create temporary folder"))?;
    if let Err(e) = write_into(bundle, &tmp) {
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
    }

    if exists {
        let backup = sibling(&parent, &name, "dvti-old");
        if let Err(e) = fs::rename(out, &backup) {
            let _ = fs::remove_dir_all(&tmp);
            return Err(io_err(out, "move the old bundle aside")(e));
        }
        if let Err(e) = fs::rename(&tmp, out) {
            // Put the old bundle back; the new one is discarded.
            let _ = fs::rename(&backup, out);
            let _ = fs::remove_dir_all(&tmp);
            return Err(io_err(out, "move the new bundle into place")(e));
        }
        // The new bundle is complete and in place; a backup that cannot be deleted is left as
        // a hidden `.<name>.dvti-old-*` folder rather than failing a finished run.
        let _ = fs::remove_dir_all(&backup);
    } else if let Err(e) = fs::rename(&tmp, out) {
        let _ = fs::remove_dir_all(&tmp);
        return Err(io_err(out, "move the new bundle into place")(e));
    }
    Ok(out.to_path_buf())
}
