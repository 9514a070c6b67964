//! What is at an output path, and whether dvti may replace it.
//!
//! dvti replaces a folder only when it can prove the folder is a bundle it wrote and that
//! nobody changed since: the marker file [`MARKER`] with its exact text, a `manifest.json` that
//! parses to dvti's schema, every other file listed in the manifest's `outputs` with the same
//! SHA-256, and nothing else (no extra file, folder or link). An empty folder may be replaced
//! too. Everything else is refused with the list of what was found; there is no option to
//! override this, because there must be no way to delete a file dvti did not write.
//!
//! The same proof guards the clean-up of hidden siblings `.<name>.dvti-tmp-<pid>-<n>` and
//! `.<name>.dvti-old-<pid>-<n>` that an interrupted or killed run left behind.

use std::collections::BTreeSet;
use std::ffi::{OsStr, OsString};
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::manifest::Manifest;
use super::model::Timing;
use super::write::io_err;
use super::ReportError;

/// The marker file, written first into every bundle.
pub const MARKER: &str = ".dvti-bundle";
/// The marker's exact text.
pub const MARKER_TEXT: &str =
    "dvti bundle 1\nThis folder was written by dvti. dvti replaces it only \
while it holds exactly the files manifest.json lists, unchanged.\n";
/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";
/// The timing file's name (not hashed: wall times differ between runs).
pub const TIMING: &str = "timing.json";
/// Tag of a folder being written.
pub const TMP_TAG: &str = "dvti-tmp";
/// Tag of an old bundle moved aside (only where an atomic exchange is not available).
pub const OLD_TAG: &str = "dvti-old";

/// Top-level entries a bundle may have; folders hold regular files only.
const TOP_FILES: [&str; 6] = [
    MARKER,
    MANIFEST,
    TIMING,
    "report.md",
    "report.html",
    super::write::XLSX,
];
const TOP_DIRS: [&str; 4] = ["tables", "data", "exports", "figures"];
/// A manifest larger than this is not one dvti wrote (a real one is kilobytes).
const MAX_MANIFEST_BYTES: u64 = 64 << 20;
/// How many findings a refusal lists.
const MAX_FINDINGS: usize = 8;

/// What is at the output path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Existing {
    /// Nothing.
    Nothing,
    /// An empty folder.
    Empty,
    /// A bundle dvti wrote, unchanged: the files it may remove.
    Bundle(Proof),
}

/// The files of a proven bundle (paths relative to it, `/`-separated).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Proof {
    /// Every file the bundle holds.
    pub files: Vec<String>,
}

/// `.<name>.<tag>-<pid>-<n>`.
pub fn sibling_name(name: &OsStr, tag: &str, pid: u32, n: u64) -> OsString {
    let mut s = OsString::from(".");
    s.push(name);
    s.push(format!(".{tag}-{pid}-{n}"));
    s
}

/// The tag and process id of a sibling name made by [`sibling_name`] for `name`.
fn parse_sibling<'a>(entry: &OsStr, name: &OsStr, tags: [&'a str; 2]) -> Option<(&'a str, u32)> {
    let entry = entry.to_str()?;
    let rest = entry.strip_prefix('.')?.strip_prefix(name.to_str()?)?;
    let rest = rest.strip_prefix('.')?;
    let tag = tags.into_iter().find(|t| rest.starts_with(t))?;
    let (pid, n) = rest[tag.len()..].strip_prefix('-')?.split_once('-')?;
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (all_digits(pid) && all_digits(n)).then(|| pid.parse().ok().map(|p| (tag, p)))?
}

/// A name as it may be shown: control characters escaped.
fn shown(name: &str) -> String {
    crate::diag::text::escape_line(name).into_owned()
}

fn refuse(out: &Path, found: Vec<String>) -> ReportError {
    ReportError::NotABundle {
        path: out.to_path_buf(),
        found,
    }
}

/// Every entry under `dir` as (relative `/` path, file type), folders before their contents;
/// stops after `limit` entries (the caller only needs to know there are too many).
fn walk(dir: &Path, limit: usize) -> Result<Vec<(String, fs::FileType)>, ReportError> {
    let mut out = Vec::new();
    let mut stack = vec![(dir.to_path_buf(), String::new())];
    while let Some((path, rel)) = stack.pop() {
        let mut entries: Vec<_> = fs::read_dir(&path)
            .map_err(io_err(&path, "read folder"))?
            .collect::<Result<_, _>>()
            .map_err(io_err(&path, "read folder"))?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let ty = e.file_type().map_err(io_err(&path, "read folder"))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let r = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            if ty.is_dir() {
                stack.push((e.path(), r.clone()));
            }
            out.push((r, ty));
            if out.len() >= limit {
                return Ok(out);
            }
        }
    }
    Ok(out)
}

fn sha256_file(path: &Path) -> std::io::Result<String> {
    let mut f = fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// Reads a small regular file (not following a link); `None` if it is not one.
fn read_small(path: &Path, max: u64) -> Option<Vec<u8>> {
    let meta = path.symlink_metadata().ok()?;
    if !meta.is_file() || meta.len() > max {
        return None;
    }
    let mut bytes = Vec::new();
    fs::File::open(path)
        .ok()?
        .take(max + 1)
        .read_to_end(&mut bytes)
        .ok()?;
    Some(bytes)
}

/// The first few top-level names of a folder, for a refusal that says what is there.
fn top_names(dir: &Path) -> String {
    let Ok(rd) = fs::read_dir(dir) else {
        return String::new();
    };
    let mut names: Vec<String> = rd
        .filter_map(Result::ok)
        .map(|e| {
            let n = shown(&e.file_name().to_string_lossy());
            match e.file_type() {
                Ok(t) if t.is_dir() => format!("{n}/"),
                _ => n,
            }
        })
        .collect();
    names.sort();
    let more = names.len().saturating_sub(MAX_FINDINGS);
    names.truncate(MAX_FINDINGS);
    let mut s = names.join(", ");
    if more > 0 {
        s.push_str(&format!(" and {more} more"));
    }
    s
}

/// What is at `out`: nothing, an empty folder or a proven bundle; anything else is refused
/// ([`ReportError::NotABundle`] with what was found).
pub fn inspect(out: &Path) -> Result<Existing, ReportError> {
    let meta = match out.symlink_metadata() {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Existing::Nothing),
        Err(e) => return Err(io_err(out, "inspect the output")(e)),
        Ok(m) => m,
    };
    if meta.file_type().is_symlink() {
        let f = "it is a symbolic link; dvti does not replace links or what they point to";
        return Err(refuse(out, vec![f.into()]));
    }
    if !meta.is_dir() {
        return Err(refuse(out, vec!["it is a file, not a folder".into()]));
    }
    let mut rd = fs::read_dir(out).map_err(io_err(out, "read folder"))?;
    if rd.next().is_none() {
        return Ok(Existing::Empty);
    }
    if read_small(&out.join(MARKER), 4096).as_deref() != Some(MARKER_TEXT.as_bytes()) {
        let mut found = vec![format!(
            "no `{MARKER}` marker, so dvti did not write it; it holds {}",
            top_names(out)
        )];
        let old_manifest = read_small(&out.join(MANIFEST), MAX_MANIFEST_BYTES)
            .and_then(|b| serde_json::from_slice::<Manifest>(&b).ok());
        if let Some(m) = old_manifest {
            found.push(format!(
                "its `{MANIFEST}` looks like one of dvti {} from before bundles listed their \
                 files, so nothing proves the folder is unchanged",
                shown(&m.dvti_version)
            ));
        }
        return Err(refuse(out, found));
    }
    let manifest = read_small(&out.join(MANIFEST), MAX_MANIFEST_BYTES)
        .ok_or_else(|| format!("no readable `{MANIFEST}`"))
        .and_then(|b| {
            serde_json::from_slice::<Manifest>(&b)
                .map_err(|e| format!("`{MANIFEST}` is not a dvti manifest ({e})"))
        });
    let manifest = manifest.map_err(|f| refuse(out, vec![f]))?;
    let found = compare(out, &manifest)?;
    if !found.is_empty() {
        return Err(refuse(out, found));
    }
    let files = manifest.outputs.iter().map(|o| o.path.clone()).collect();
    Ok(Existing::Bundle(Proof { files }))
}

/// Every way the folder differs from what its manifest lists (empty: it is the bundle).
fn compare(out: &Path, manifest: &Manifest) -> Result<Vec<String>, ReportError> {
    let listed: BTreeSet<&str> = manifest.outputs.iter().map(|o| o.path.as_str()).collect();
    let dirs: BTreeSet<String> = listed
        .iter()
        .filter_map(|p| p.rsplit_once('/').map(|(d, _)| d.to_owned()))
        .collect();
    let mut found = Vec::new();
    let limit = listed.len() + MAX_FINDINGS + 3;
    let entries = walk(out, limit)?;
    if entries.len() >= limit {
        found.push("more files than its manifest lists".into());
    }
    for (rel, ty) in &entries {
        let ok = if ty.is_dir() {
            dirs.contains(rel)
        } else if ty.is_file() {
            listed.contains(rel.as_str()) || rel == MANIFEST || rel == TIMING
        } else {
            false
        };
        if !ok {
            let what = if ty.is_symlink() {
                "is a symbolic link"
            } else if ty.is_dir() {
                "is a folder the manifest does not list"
            } else {
                "is not listed in the manifest"
            };
            let slash = if ty.is_dir() { "/" } else { "" };
            found.push(format!("`{}{slash}` {what}", shown(rel)));
        }
    }
    for o in &manifest.outputs {
        let path = out.join(&o.path);
        match sha256_file(&path) {
            Ok(sha) if sha == o.sha256 => {}
            Ok(_) => found.push(format!(
                "`{}` was changed after dvti wrote it",
                shown(&o.path)
            )),
            // A listed file the user deleted loses nothing when the bundle is replaced.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => found.push(format!("`{}` cannot be read ({e})", shown(&o.path))),
        }
    }
    if let Some(b) = read_small(&out.join(TIMING), MAX_MANIFEST_BYTES) {
        if serde_json::from_slice::<Timing>(&b).is_err() {
            found.push(format!("`{TIMING}` is not dvti's timing record"));
        }
    }
    found.truncate(MAX_FINDINGS);
    Ok(found)
}

/// Removes a proven bundle by the names it lists, the marker last, so that an interruption
/// leaves a folder that is still recognisably dvti's. A file that is not dvti's is never
/// touched: a folder that is not empty afterwards stays, and the note says so.
pub fn remove_bundle(dir: &Path, proof: &Proof) -> Vec<String> {
    let mut notes = Vec::new();
    let mut try_remove = |p: &Path, r: std::io::Result<()>| match r {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => notes.push(format!("could not remove `{}`: {e}", p.display())),
    };
    for f in proof.files.iter().filter(|f| *f != MARKER) {
        let p = dir.join(f);
        try_remove(&p, fs::remove_file(&p));
    }
    for f in [MANIFEST, TIMING] {
        let p = dir.join(f);
        try_remove(&p, fs::remove_file(&p));
    }
    let mut sub: Vec<&str> = proof
        .files
        .iter()
        .filter_map(|p| p.rsplit_once('/').map(|(d, _)| d))
        .collect();
    sub.sort_unstable_by_key(|d| std::cmp::Reverse(d.len()));
    sub.dedup();
    for d in sub {
        let p = dir.join(d);
        try_remove(&p, fs::remove_dir(&p));
    }
    let m = dir.join(MARKER);
    try_remove(&m, fs::remove_file(&m));
    try_remove(dir, fs::remove_dir(dir));
    notes
}

/// True when the folder holds nothing but a bundle's layout (marker, known top-level files,
/// the four folders with regular files only), with the marker, or is empty: what a write in
/// progress or a removal in progress leaves.
fn is_partial_bundle(dir: &Path) -> bool {
    let Ok(entries) = walk(dir, 1_000_000) else {
        return false;
    };
    if entries.is_empty() {
        return true;
    }
    let marker = entries.iter().any(|(r, t)| r == MARKER && t.is_file());
    marker
        && entries.iter().all(|(rel, ty)| match rel.split_once('/') {
            None if ty.is_file() => TOP_FILES.contains(&rel.as_str()),
            None => ty.is_dir() && TOP_DIRS.contains(&rel.as_str()),
            Some((d, f)) => ty.is_file() && TOP_DIRS.contains(&d) && !f.contains('/'),
        })
}

/// True unless the process is known to be gone (an unknown answer keeps its folders).
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Some(p) = i32::try_from(pid)
            .ok()
            .and_then(rustix::process::Pid::from_raw)
        else {
            return false;
        };
        !matches!(
            rustix::process::test_kill_process(p),
            Err(rustix::io::Errno::SRCH)
        )
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Cleans up after runs into `<parent>/<name>` that died: their temporary folders are removed
/// and an old bundle that was moved aside but never replaced is put back (or removed when a
/// newer bundle is in place). Only folders of processes that no longer exist are touched, and
/// only when they hold nothing but dvti's files. Returns notes of what it did or left.
pub fn clean_stale(parent: &Path, name: &OsStr) -> Vec<String> {
    let mut notes = Vec::new();
    let Ok(rd) = fs::read_dir(parent) else {
        return notes;
    };
    let mut stale: Vec<(PathBuf, &str)> = rd
        .filter_map(Result::ok)
        .filter_map(|e| {
            let (tag, pid) = parse_sibling(&e.file_name(), name, [TMP_TAG, OLD_TAG])?;
            let is_dir = e.file_type().map(|t| t.is_dir()).unwrap_or(false);
            (is_dir && pid != std::process::id() && !process_alive(pid)).then(|| (e.path(), tag))
        })
        .collect();
    stale.sort();
    let out = parent.join(name);
    for (dir, tag) in stale {
        let shown_dir = shown(&dir.display().to_string());
        if tag == OLD_TAG && out.symlink_metadata().is_err() {
            if let Ok(Existing::Bundle(_)) = inspect(&dir) {
                match fs::rename(&dir, &out) {
                    Ok(()) => notes.push(format!(
                        "restored the previous bundle from `{shown_dir}`, which an interrupted run had moved aside"
                    )),
                    Err(e) => notes.push(format!("could not restore `{shown_dir}`: {e}")),
                }
                continue;
            }
        }
        match inspect(&dir) {
            Ok(Existing::Bundle(proof)) => notes.extend(remove_bundle(&dir, &proof)),
            _ if is_partial_bundle(&dir) => {
                // Every entry is one a bundle writer makes, under dvti's own marker.
                if let Err(e) = fs::remove_dir_all(&dir) {
                    notes.push(format!("could not remove `{shown_dir}`: {e}"));
                }
            }
            _ => notes.push(format!(
                "left `{shown_dir}` in place: it is named like a folder of an interrupted dvti run but holds files dvti did not write"
            )),
        }
    }
    notes
}

/// Removes the previous bundle after the swap (now at `old_at`). If it changed after it was
/// inspected, it is kept under its hidden name and a note says where.
pub fn remove_old(old_at: &Path, out: &Path) -> Vec<String> {
    match inspect(old_at) {
        Ok(Existing::Bundle(proof)) => remove_bundle(old_at, &proof),
        Ok(Existing::Empty) => match fs::remove_dir(old_at) {
            Ok(()) => Vec::new(),
            Err(e) => vec![format!("could not remove `{}`: {e}", old_at.display())],
        },
        Ok(Existing::Nothing) => Vec::new(),
        Err(_) => vec![format!(
            "the previous folder at `{}` changed while the new bundle was written; it was kept as `{}`",
            out.display(),
            old_at.display()
        )],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sibling_names_round_trip() {
        let n = sibling_name(OsStr::new("run"), TMP_TAG, 42, 7);
        assert_eq!(n, OsString::from(".run.dvti-tmp-42-7"));
        let tags = [TMP_TAG, OLD_TAG];
        assert_eq!(
            parse_sibling(&n, OsStr::new("run"), tags),
            Some((TMP_TAG, 42))
        );
        assert_eq!(parse_sibling(&n, OsStr::new("ru"), tags), None);
        let other = OsString::from(".run.dvti-tmp-42-x");
        assert_eq!(parse_sibling(&other, OsStr::new("run"), tags), None);
        let old = sibling_name(OsStr::new("a.b"), OLD_TAG, 1, 0);
        assert_eq!(
            parse_sibling(&old, OsStr::new("a.b"), tags),
            Some((OLD_TAG, 1))
        );
    }

    #[test]
    fn this_process_is_alive() {
        assert!(process_alive(std::process::id()));
    }
}
