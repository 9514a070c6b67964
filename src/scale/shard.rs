//! Shards: a deterministic part of a file's graph (whole runs with the stages they use),
//! computed on its own and written as a shard bundle, and the checks a merge makes of a set
//! of shard bundles before it assembles the full bundle from them.
//!
//! The runs of a file are its scenarios, each run of each study and each loop, in that order;
//! run `k` belongs to shard `k mod N`, so every shard gets runs of every speed and level
//! (neighbouring runs of a study differ in one level, so their costs differ most). A stage
//! shared by runs of several shards is computed by each of them, unless a shared cache
//! already holds it.
//!
//! A shard bundle is a folder with a `.dvti-shard` marker (what was run: the scenario file,
//! the graph's fingerprint, `I/N`) and an `entries/` store. It is built in a hidden sibling
//! folder and renamed into place, so a failed or interrupted shard leaves no bundle.

use crate::diag::Diagnostic;
use crate::exec::{FileGraph, Unit};
use crate::plan::{StageId, Store, StoreError};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};

/// The marker file of a shard bundle.
pub const SHARD_MARKER: &str = ".dvti-shard";
const FORMAT: &str = "dvti-shard 1";

/// Shard `index` of `count` (`index` from 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardId {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl std::fmt::Display for ShardId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Parses `I/N` (0 ≤ I < N).
pub fn parse_shard(text: &str) -> Result<ShardId, String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("`{text}` is not of the form I/N (e.g. 0/4)"))?;
    let index: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("`{i}` in `{text}` is not a shard index (0, 1, …)"))?;
    let count: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{n}` in `{text}` is not a shard count (1, 2, …)"))?;
    if count == 0 {
        return Err(format!("`{text}`: the shard count must be at least 1"));
    }
    if index >= count {
        return Err(format!(
            "`{text}`: shard index {index} is out of range; shards are numbered 0 to {} of {count}",
            count - 1
        ));
    }
    Ok(ShardId { index, count })
}

/// The runs of a file, each with the stages it uses, in run order.
pub fn runs(g: &FileGraph<'_>) -> Vec<Vec<StageId>> {
    let mut v = Vec::new();
    for u in &g.units {
        match u {
            Unit::Scenario { stages, .. } => v.push(stages.ids()),
            Unit::Study { runs, .. } => v.extend(runs.iter().map(|(_, s)| s.ids())),
            Unit::Loop { stage, .. } => v.push(g.graph.closure(&[stage.id()])),
            Unit::Trackside { stage, .. } => v.push(vec![stage.id()]),
        }
    }
    v
}

/// The stages of shard `s`: its runs' stages and everything they depend on, and how many
/// runs it has.
pub fn scope(g: &FileGraph<'_>, s: ShardId) -> (Vec<StageId>, usize) {
    let mine: Vec<Vec<StageId>> = runs(g)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % s.count == s.index)
        .map(|(_, r)| r)
        .collect();
    let roots: Vec<StageId> = mine.iter().flatten().copied().collect();
    (g.graph.closure(&roots), mine.len())
}

/// What a shard bundle's marker records.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Format and version.
    pub format: String,
    /// The scenario file (absolute).
    pub file: PathBuf,
    /// The graph's fingerprint (every stage hash: the file, its imports and data).
    pub graph: String,
    /// The sources' fingerprint (see [`super::sources_key`]).
    pub sources: String,
    /// Which shard.
    pub shard: ShardId,
    /// Runs computed.
    pub runs: usize,
    /// Stages stored.
    pub stages: usize,
}

impl ShardInfo {
    /// The record of shard `shard` of `file`'s graph `g`.
    pub fn new(file: PathBuf, g: &FileGraph<'_>, sources: String, shard: ShardId) -> Self {
        let (stages, runs) = scope(g, shard);
        ShardInfo {
            format: FORMAT.into(),
            file,
            graph: g.graph.fingerprint(),
            sources,
            shard,
            runs,
            stages: stages.len(),
        }
    }
}

/// Why a shard bundle cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// The output path holds something that is not a shard bundle.
    #[error("{0} exists and is not a shard bundle (no `{SHARD_MARKER}` marker); nothing was overwritten")]
    NotAShard(PathBuf),
    /// A store problem.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Reading or writing failed.
    #[error("{0}: {1}")]
    Io(PathBuf, String),
}

/// Refuses an output that is neither free, an empty folder nor a shard bundle (before any
/// work is done).
pub fn check_out(out: &Path) -> Result<(), ShardError> {
    match fs::symlink_metadata(out) {
        Err(_) => Ok(()),
        Ok(m) if m.is_dir() && out.join(SHARD_MARKER).is_file() => Ok(()),
        Ok(m) if m.is_dir() && fs::read_dir(out).is_ok_and(|mut d| d.next().is_none()) => Ok(()),
        Ok(_) => Err(ShardError::NotAShard(out.to_path_buf())),
    }
}

/// A hidden sibling of `out` named with `tag` and this process.
fn sibling(out: &Path, tag: &str) -> PathBuf {
    let name = out
        .file_name()
        .map_or("shard".into(), |n| n.to_string_lossy());
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty());
    let hidden = format!(".{name}.{tag}-{}", std::process::id());
    dir.map_or_else(|| PathBuf::from(&hidden), |d| d.join(&hidden))
}

/// Builds the shard bundle `out`: `fill` writes the entries into the store it is given
/// (in a hidden folder), then the marker is written and the folder renamed into place. On
/// error nothing is left but what was at `out` before.
pub fn write<E>(
    out: &Path,
    info: &ShardInfo,
    fill: impl FnOnce(&Store) -> Result<(), E>,
) -> Result<Result<(), E>, ShardError> {
    check_out(out)?;
    let tmp = sibling(out, "dvti-shard-tmp");
    let io = |p: &Path, e: std::io::Error| ShardError::Io(p.to_path_buf(), e.to_string());
    if tmp.exists() {
        fs::remove_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
    }
    let result = (|| {
        let store = Store::open(&tmp.join("entries"))?;
        if let Err(e) = fill(&store) {
            return Ok(Err(e));
        }
        let json = serde_json::to_vec_pretty(info)
            .map_err(|e| ShardError::Io(tmp.clone(), e.to_string()))?;
        fs::write(tmp.join(SHARD_MARKER), json).map_err(|e| io(&tmp, e))?;
        put_in_place(&tmp, out)?;
        Ok(Ok(()))
    })();
    if tmp.exists() {
        let _ = fs::remove_dir_all(&tmp);
    }
    result
}

/// Renames the finished folder `tmp` to `out` (free, an empty folder, or a shard bundle,
/// which goes to a hidden sibling first and is removed after).
fn put_in_place(tmp: &Path, out: &Path) -> Result<(), ShardError> {
    let io = |p: &Path, e: std::io::Error| ShardError::Io(p.to_path_buf(), e.to_string());
    if out.join(SHARD_MARKER).is_file() {
        let old = sibling(out, "dvti-shard-old");
        fs::rename(out, &old).map_err(|e| io(out, e))?;
        if let Err(e) = fs::rename(tmp, out) {
            let _ = fs::rename(&old, out);
            return Err(io(out, e));
        }
        fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
        return Ok(());
    }
    fs::rename(tmp, out).map_err(|e| io(out, e))
}

/// A shard bundle opened for a merge.
#[derive(Debug)]
pub struct Opened {
    /// Where it is.
    pub path: PathBuf,
    /// Its marker.
    pub info: ShardInfo,
    /// Its entries.
    pub store: Store,
}

/// Opens the shard bundle at `path`.
pub fn open(path: &Path) -> Result<Opened, Box<Diagnostic>> {
    let shown = path.display().to_string();
    let text = fs::read(path.join(SHARD_MARKER)).map_err(|_| {
        Diagnostic::error("not_a_shard", format!("{shown} is not a shard bundle"))
            .with_help(format!(
                "a shard bundle is the folder `dvti run FILE --shard I/N --out DIR` writes (it has a `{SHARD_MARKER}` file)"
            ))
    })?;
    let info: ShardInfo = serde_json::from_slice(&text)
        .ok()
        .filter(|i: &ShardInfo| i.format == FORMAT)
        .ok_or_else(|| {
            Diagnostic::error(
                "not_a_shard",
                format!("{shown}: its `{SHARD_MARKER}` is unreadable or of another version"),
            )
            .with_help("run the shard again with this dvti")
        })?;
    let entries = path.join("entries");
    if !entries.join(crate::plan::MARKER).is_file() {
        return Err(
            Diagnostic::error("not_a_shard", format!("{shown} has no entries store"))
                .with_help("run the shard again")
                .into(),
        );
    }
    let store = Store::open(&entries).map_err(|e| {
        Diagnostic::error("not_a_shard", format!("{shown}: {e}")).with_help(e.help())
    })?;
    Ok(Opened {
        path: path.to_path_buf(),
        info,
        store,
    })
}

/// Checks that `shards` are one complete set: the same file, graph and count, every index
/// once. The diagnostic names the shards that differ, are missing or are given twice.
pub fn check_set(shards: &[Opened]) -> Result<(), Box<Diagnostic>> {
    let Some(first) = shards.first() else {
        return Err(Diagnostic::error("shards_missing", "no shard bundle given")
            .with_help("name every shard bundle: dvti merge OUT SHARD…")
            .into());
    };
    for s in &shards[1..] {
        let differs = if s.info.graph != first.info.graph || s.info.file != first.info.file {
            Some("were made from different scenarios or data (their scenario hashes differ)")
        } else if s.info.shard.count != first.info.shard.count {
            Some("belong to splits into different numbers of shards")
        } else {
            None
        };
        if let Some(why) = differs {
            return Err(Diagnostic::error(
                "shards_mismatch",
                format!(
                    "shards {} ({}, {}) and {} ({}, {}) {why}",
                    first.path.display(),
                    first.info.shard,
                    crate::plan::short(&first.info.graph),
                    s.path.display(),
                    s.info.shard,
                    crate::plan::short(&s.info.graph),
                ),
            )
            .with_help("merge only the shards of one `dvti run --shard I/N` split of one scenario; rerun the stale ones").into());
        }
    }
    let n = first.info.shard.count;
    let mut seen: Vec<Vec<&Path>> = vec![Vec::new(); n];
    for s in shards {
        if let Some(v) = seen.get_mut(s.info.shard.index) {
            v.push(&s.path);
        }
    }
    let twice: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.len() > 1)
        .map(|(i, v)| {
            let paths: Vec<String> = v.iter().map(|p| p.display().to_string()).collect();
            format!("{i}/{n} ({})", paths.join(", "))
        })
        .collect();
    if !twice.is_empty() {
        return Err(Diagnostic::error(
            "shards_duplicated",
            format!("shard {} given more than once", twice.join("; ")),
        )
        .with_help("name each shard bundle once")
        .into());
    }
    let missing: Vec<String> = (0..n)
        .filter(|&i| seen[i].is_empty())
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(Diagnostic::error(
            "shards_missing",
            format!("shard {} missing", missing.join(", ")),
        )
        .with_help("run the missing shards (dvti run FILE --shard I/N) and name their bundles too")
        .into());
    }
    Ok(())
}
