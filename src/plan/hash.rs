//! Content hashing of stages.

use serde::Serialize;
use sha2::{Digest, Sha256};

/// Incremental sha256 over a stage's identity: its kind, its key (the values it reads), the
/// files it reads and its inputs' hashes.
pub struct StageHasher(Sha256);

impl StageHasher {
    /// Starts a hash for a stage of kind `tag`.
    pub fn new(tag: &str) -> Self {
        let mut h = Sha256::new();
        h.update(b"dvti-stage\0");
        h.update(tag.as_bytes());
        h.update([0]);
        StageHasher(h)
    }

    /// Adds a serialisable value (resolved IR: spans are not serialised, so moving a
    /// declaration in its file does not change the hash).
    pub fn value<T: Serialize + ?Sized>(&mut self, v: &T) {
        let json = serde_json::to_vec(v).unwrap_or_default();
        self.0.update((json.len() as u64).to_le_bytes());
        self.0.update(&json);
    }

    /// Adds a string (another stage's hash, a file's hash).
    pub fn text(&mut self, s: &str) {
        self.0.update((s.len() as u64).to_le_bytes());
        self.0.update(s.as_bytes());
    }

    /// The hex digest.
    pub fn finish(self) -> String {
        self.0
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }
}

/// A data file as a stage's hash records it: (path as written, sha256 of its bytes), the
/// bytes streamed under the rules every input file is read by. A file that cannot be read is
/// recorded with the reason, so a bad file still plans; the stage that reads it reports the
/// error with its span.
pub fn data_file(f: &crate::ir::DataFile) -> (String, String) {
    let kind = crate::input::InputKind::data("a data file");
    let sha = match crate::input::sha256(&f.path, kind) {
        Ok((hex, _)) => hex,
        Err(e) => format!("unreadable:{}", e.predicate(kind)),
    };
    (f.written.clone(), sha)
}
