//! Content hashing of stages.

use serde::Serialize;
use sha2::{Digest, Sha256};

/// Incremental sha256 over a stage's identity.
pub(crate) struct StageHasher(Sha256);

impl StageHasher {
    /// Starts a hash for a stage of kind `tag`.
    pub(crate) fn new(tag: &str) -> Self {
        let mut h = Sha256::new();
        h.update(b"dvti-stage\0");
        h.update(tag.as_bytes());
        h.update([0]);
        StageHasher(h)
    }

    /// Adds a serialisable value (the resolved IR: spans are not serialised, so moving a
    /// declaration in its file does not change the hash).
    pub(crate) fn value<T: Serialize>(&mut self, v: &T) {
        let json = serde_json::to_vec(v).unwrap_or_default();
        self.0.update((json.len() as u64).to_le_bytes());
        self.0.update(&json);
    }

    /// Adds a string (another stage's hash, a file's hash).
    pub(crate) fn text(&mut self, s: &str) {
        self.0.update((s.len() as u64).to_le_bytes());
        self.0.update(s.as_bytes());
    }

    /// The hex digest.
    pub(crate) fn finish(self) -> String {
        self.0
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }
}
