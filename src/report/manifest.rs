//! Provenance of a bundle: what produced it, from which inputs, with which settings.
//!
//! Nothing here depends on the clock, the machine or the order of a hash map, so two runs of the
//! same inputs give the same `manifest.json` byte for byte. Wall times go to `timing.json`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut out = String::with_capacity(64);
    for b in digest.iter() {
        out.push_str(&format!("{b:02x}"));
    }
    out
}

/// The scenario a bundle was produced from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScenarioRecord {
    /// Scenario name.
    pub name: String,
    /// The canonical (formatted, resolved) scenario text.
    pub canonical_text: String,
    /// SHA-256 of `canonical_text` (UTF-8).
    pub sha256: String,
}

/// One input data file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The path as the scenario names it.
    pub path: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
    /// Size in bytes.
    pub bytes: u64,
}

/// One file of the bundle itself, as written: the list is how dvti later proves that a folder
/// is a bundle it wrote and that nobody changed (see `report::out_dir`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputFile {
    /// Path inside the bundle, `/`-separated.
    pub path: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
    /// Size in bytes.
    pub bytes: u64,
}

/// `manifest.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// dvti's version (`CARGO_PKG_VERSION`).
    pub dvti_version: String,
    /// Git commit dvti was built from, `-dirty` when its sources had uncommitted changes, or
    /// `unknown` (see [`BUILD_COMMIT`]).
    pub git_commit: String,
    /// The scenario.
    pub scenario: ScenarioRecord,
    /// Input data files, sorted by path.
    pub inputs: Vec<InputFile>,
    /// Named RNG seeds.
    pub seeds: BTreeMap<String, u64>,
    /// Solver settings by stage or name (any JSON; keys are sorted on writing).
    pub solver_settings: BTreeMap<String, serde_json::Value>,
    /// Every file of the bundle in writing order, except `manifest.json` and `timing.json`.
    /// Filled in when the bundle is rendered.
    #[serde(default)]
    pub outputs: Vec<OutputFile>,
}

impl Manifest {
    /// A manifest for a scenario: hashes the canonical text, records the version and the git
    /// commit dvti was built from.
    pub fn new(scenario_name: impl Into<String>, canonical_text: impl Into<String>) -> Self {
        let canonical_text = canonical_text.into();
        Self {
            dvti_version: env!("CARGO_PKG_VERSION").to_owned(),
            git_commit: BUILD_COMMIT.to_owned(),
            scenario: ScenarioRecord {
                name: scenario_name.into(),
                sha256: sha256_hex(canonical_text.as_bytes()),
                canonical_text,
            },
            ..Self::default()
        }
    }

    /// Records an input file's hash from its bytes (kept sorted by path; the same path twice
    /// replaces the entry).
    pub fn add_input(&mut self, path: impl Into<String>, bytes: &[u8]) {
        self.record_input(path.into(), sha256_hex(bytes), bytes.len() as u64);
    }

    /// Hashes a file (streamed, under the data-file rules of [`crate::input`]) and records it
    /// under `display_path`.
    pub fn add_input_file(&mut self, display_path: &str, path: &Path) -> std::io::Result<()> {
        let kind = crate::input::InputKind::data("an input file");
        let (sha256, bytes) = crate::input::sha256(path, kind)
            .map_err(|e| std::io::Error::other(e.predicate(kind)))?;
        self.record_input(display_path.to_string(), sha256, bytes);
        Ok(())
    }

    fn record_input(&mut self, path: String, sha256: String, bytes: u64) {
        self.inputs.retain(|i| i.path != path);
        self.inputs.push(InputFile {
            sha256,
            bytes,
            path,
        });
        self.inputs.sort_by(|a, b| a.path.cmp(&b.path));
    }

    /// Records a named seed.
    pub fn add_seed(&mut self, name: impl Into<String>, seed: u64) {
        self.seeds.insert(name.into(), seed);
    }

    /// Records a stage's solver settings (e.g. its `Params` serialised).
    pub fn add_settings(&mut self, stage: impl Into<String>, settings: serde_json::Value) {
        self.solver_settings.insert(stage.into(), settings);
    }
}

/// The commit dvti was built from, recorded by `build.rs` when the binary is built (a run
/// never asks git: it would take the checkout's index lock, and an installed binary would
/// report whatever tree sits at its build path). `<hash>-dirty` when the sources had
/// uncommitted changes, `unknown` when built outside a git checkout or without git.
pub const BUILD_COMMIT: &str = env!("DVTI_GIT_COMMIT");
