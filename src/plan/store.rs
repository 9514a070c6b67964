//! A content-addressed store of stage results: one file per stage hash, holding the stage's
//! record and (when its output type can be serialised) its output.
//!
//! The stage cache (`dvti run --cache DIR`) and the entries of a shard bundle are stores.
//! An entry is trusted only after it proves itself: it names the stage hash it was written
//! for (a file copied under another name is foreign) and the sha256 of each of its parts (a
//! truncated or edited file is corrupt); anything else is reported and recomputed, never
//! read. Entries are written to a temporary file in the store and renamed into place, so an
//! interrupted or failed writer leaves no half entry under a stage's name.

use sha2::{Digest, Sha256};
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The first line of every entry file (the format's version is part of it).
const MAGIC: &str = "dvti-stage-entry 1";

/// The name of the file that marks a folder as a store, and its first line.
pub const MARKER: &str = ".dvti-cache";
const MARKER_TEXT: &str = "dvti stage cache 1\n";

/// A stage's stored result: its record, its output (absent when the output type is not
/// stored) and the key of the sources its record's spans point into.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The program (name, version and build) that wrote it: results of another build are
    /// not trusted, as its solvers may differ.
    pub producer: String,
    /// Fingerprint of the source texts (spans in the record are valid only with them).
    pub sources: String,
    /// The serialised record.
    pub ctx: Vec<u8>,
    /// The serialised output.
    pub output: Option<Vec<u8>>,
}

/// What looking a stage up found.
#[derive(Debug)]
pub enum Lookup {
    /// No entry for this hash.
    Missing,
    /// An entry that is not trusted, and why.
    Rejected(String),
    /// A verified entry.
    Found(Entry),
}

/// Why a folder cannot be used as a store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The path exists and is not a folder.
    #[error("{0} is not a folder")]
    NotAFolder(PathBuf),
    /// The folder holds files but no store marker.
    #[error("{0} is not a dvti stage cache: it holds other files and no `{MARKER}` marker")]
    NotAStore(PathBuf),
    /// Reading or writing failed.
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
}

impl StoreError {
    /// A line saying what to do about it.
    pub fn help(&self) -> &'static str {
        match self {
            StoreError::NotAFolder(_) | StoreError::NotAStore(_) => {
                "name a new or empty folder (dvti creates it), or one dvti made a cache of; \
                 nothing in the given path was changed"
            }
            StoreError::Io(..) => "check that the folder is writable and the disk not full",
        }
    }
}

/// A store on disk.
#[derive(Debug, Clone)]
pub struct Store {
    dir: PathBuf,
}

/// The hex sha256 of `bytes`.
fn sha_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl Store {
    /// Opens the store in `dir`, creating it (and its marker) when `dir` does not exist or
    /// is an empty folder. A path that is not a folder, or a folder with other files and no
    /// marker, is refused and left as it is.
    pub fn open(dir: &Path) -> Result<Store, StoreError> {
        let io = |e| StoreError::Io(dir.to_path_buf(), e);
        match fs::symlink_metadata(dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                fs::create_dir_all(dir).map_err(io)?;
            }
            Err(e) => return Err(io(e)),
            Ok(m) if !m.is_dir() => return Err(StoreError::NotAFolder(dir.to_path_buf())),
            Ok(_) => {}
        }
        let marker = dir.join(MARKER);
        match fs::read(&marker) {
            Ok(t) if t == MARKER_TEXT.as_bytes() => {}
            Ok(_) => return Err(StoreError::NotAStore(dir.to_path_buf())),
            Err(_) => {
                let empty = fs::read_dir(dir).map_err(io)?.next().is_none();
                if !empty {
                    return Err(StoreError::NotAStore(dir.to_path_buf()));
                }
                fs::write(&marker, MARKER_TEXT).map_err(io)?;
            }
        }
        Ok(Store {
            dir: dir.to_path_buf(),
        })
    }

    /// The store's folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path_of(&self, hash: &str) -> PathBuf {
        let fan = hash.get(..2).unwrap_or("00");
        self.dir.join(fan).join(hash)
    }

    /// True when an entry file for `hash` exists (not verified).
    pub fn has(&self, hash: &str) -> bool {
        self.path_of(hash).is_file()
    }

    /// Looks up the entry of the stage with hash `hash`, verifying it.
    pub fn get(&self, hash: &str) -> Lookup {
        match fs::read(self.path_of(hash)) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Lookup::Missing,
            Err(e) => Lookup::Rejected(format!("cannot be read: {e}")),
            Ok(bytes) => match parse(&bytes, hash) {
                Ok(e) => Lookup::Found(e),
                Err(why) => Lookup::Rejected(why),
            },
        }
    }

    /// Stores `entry` for the stage with hash `hash`: written to a temporary file in the
    /// store, flushed, then renamed into place.
    pub fn put(&self, hash: &str, entry: &Entry) -> Result<(), StoreError> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let target = self.path_of(hash);
        let io = |e| StoreError::Io(target.clone(), e);
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(io)?;
        }
        let tmp_dir = self.dir.join("tmp");
        fs::create_dir_all(&tmp_dir).map_err(io)?;
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = tmp_dir.join(format!("{hash}.{}.{n}.tmp", std::process::id()));
        let result = (|| {
            let mut f = fs::File::create(&tmp)?;
            f.write_all(&encode(hash, entry))?;
            f.sync_all()?;
            fs::rename(&tmp, &target)
        })();
        if result.is_err() {
            let _ = fs::remove_file(&tmp);
        }
        result.map_err(io)
    }
}

/// The bytes of an entry file.
fn encode(hash: &str, e: &Entry) -> Vec<u8> {
    let out = e
        .output
        .as_ref()
        .map(|o| serde_json::json!([o.len(), sha_hex(o)]));
    let header = serde_json::json!({
        "stage": hash,
        "producer": e.producer,
        "sources": e.sources,
        "ctx": [e.ctx.len(), sha_hex(&e.ctx)],
        "output": out,
    });
    let mut bytes = format!("{MAGIC}\n{header}\n").into_bytes();
    bytes.extend_from_slice(&e.ctx);
    if let Some(o) = &e.output {
        bytes.extend_from_slice(o);
    }
    bytes
}

/// (length, sha256) of one part, as the header records it.
fn part(v: &serde_json::Value) -> Option<(usize, String)> {
    let len = usize::try_from(v.get(0)?.as_u64()?).ok()?;
    Some((len, v.get(1)?.as_str()?.to_string()))
}

/// Splits `len` bytes off `rest` and checks their sha256.
fn take<'a>(rest: &mut &'a [u8], len: usize, sha: &str, what: &str) -> Result<&'a [u8], String> {
    if rest.len() < len {
        return Err(format!("its {what} is truncated"));
    }
    let (head, tail) = rest.split_at(len);
    if sha_hex(head) != sha {
        return Err(format!("its {what} does not match its recorded sha256"));
    }
    *rest = tail;
    Ok(head)
}

/// Parses and verifies an entry file read for stage `hash`.
fn parse(bytes: &[u8], hash: &str) -> Result<Entry, String> {
    let mut lines = bytes.splitn(3, |&b| b == b'\n');
    if lines.next() != Some(MAGIC.as_bytes()) {
        return Err("it is not a dvti stage entry (or of another version)".into());
    }
    let header: serde_json::Value = lines
        .next()
        .and_then(|h| serde_json::from_slice(h).ok())
        .ok_or("its header is unreadable")?;
    let mut rest = lines.next().unwrap_or(&[]);
    if header.get("stage").and_then(|s| s.as_str()) != Some(hash) {
        return Err("it was written for another stage (a foreign entry)".into());
    }
    let producer = header
        .get("producer")
        .and_then(|s| s.as_str())
        .ok_or("its header names no producer")?
        .to_string();
    let sources = header
        .get("sources")
        .and_then(|s| s.as_str())
        .ok_or("its header has no sources key")?
        .to_string();
    let (clen, csha) = header
        .get("ctx")
        .and_then(part)
        .ok_or("its header has no record")?;
    let ctx = take(&mut rest, clen, &csha, "record")?.to_vec();
    let output = match header.get("output") {
        Some(v) if !v.is_null() => {
            let (olen, osha) = part(v).ok_or("its header's output is unreadable")?;
            Some(take(&mut rest, olen, &osha, "output")?.to_vec())
        }
        _ => None,
    };
    if !rest.is_empty() {
        return Err("it has bytes after its recorded parts".into());
    }
    Ok(Entry {
        producer,
        sources,
        ctx,
        output,
    })
}
