//! The typed intermediate representation: what a `.dvti` file means, in SI units.
//!
//! `resolve` builds it; `plan`/`exec` turn it into solver structs. Every value is SI
//! (m, kg, s, N, Pa, rad; ratios as fractions, so `5 %` is `0.05`). Each declaration keeps the
//! [`Span`] it came from (`span` fields, not serialised) so later stages can point at it, and
//! the spans of its fields (`field_spans`, see [`FieldSpans`]; `span_of("field")` on the
//! struct) so an error one field causes can point at that field.
//! References are resolved by copying: a scenario holds its whole track and vehicle, so each
//! one can be planned without looking anything up.

mod analysis;
mod closed_loop;
mod geometry;
pub mod printed;
mod scenario;
pub mod schema;
mod spans;
mod track;
mod trackside;
mod vehicle;

pub use analysis::*;
pub use closed_loop::*;
pub use geometry::*;
pub use scenario::*;
pub use spans::FieldSpans;
pub use track::*;
pub use trackside::*;
pub use vehicle::*;

use crate::syntax::Span;
use serde::{Serialize, Serializer};
use std::path::PathBuf;

/// Everything declared in one checked file (imports not repeated).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Module {
    /// The file's name as shown in diagnostics. Serialised as the bare file name: the path it
    /// was given by depends on the working directory, and the IR must not.
    #[serde(serialize_with = "file_name_only")]
    pub file: String,
    /// `rail` blocks.
    pub rails: Vec<Rail>,
    /// Top-level `pad` blocks (reusable pad definitions).
    pub pads: Vec<SpringLayer>,
    /// Top-level `sleeper` blocks.
    pub sleepers: Vec<Sleeper>,
    /// `track` blocks.
    pub tracks: Vec<Track>,
    /// `spectrum` blocks.
    pub spectra: Vec<Spectrum>,
    /// `vehicle` blocks.
    pub vehicles: Vec<Vehicle>,
    /// `let` bindings whose value is a geometry source.
    pub geometries: Vec<NamedGeometry>,
    /// `scenario` blocks, in source order.
    pub scenarios: Vec<Scenario>,
    /// `study` blocks.
    pub studies: Vec<Study>,
    /// `effect` blocks (candidate model extensions of the loop).
    pub effects: Vec<Effect>,
    /// `loop` blocks (closing the loop with measured data).
    pub loops: Vec<ClosedLoop>,
    /// `trackside` blocks (strain-gauge arrays under passing trains).
    pub tracksides: Vec<Trackside>,
}

impl Module {
    /// The scenario with this name.
    pub fn scenario(&self, name: &str) -> Option<&Scenario> {
        self.scenarios.iter().find(|s| s.name == name)
    }

    /// The loop with this name.
    pub fn closed_loop(&self, name: &str) -> Option<&ClosedLoop> {
        self.loops.iter().find(|l| l.name == name)
    }

    /// The study with this name.
    pub fn study(&self, name: &str) -> Option<&Study> {
        self.studies.iter().find(|s| s.name == name)
    }
}

/// A data file a declaration refers to. The resolver has checked that it exists.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataFile {
    /// The path exactly as written in the scenario.
    pub written: String,
    /// The path to open: `written` joined to the directory of the file that wrote it
    /// (relative to the working directory when that file was given as a relative path, so
    /// not serialised).
    #[serde(skip)]
    pub path: PathBuf,
    /// The file relative to the directory of the checked (root) file, `/`-separated: what the
    /// IR records, the same from whatever directory dvti is run.
    #[serde(rename = "path")]
    pub from_root: String,
    /// The string literal.
    #[serde(skip)]
    pub span: Span,
}

/// Serialises a file path as its last component (`scenarios/a.dvti` → `a.dvti`).
fn file_name_only<S: Serializer>(file: &str, s: S) -> Result<S::Ok, S::Error> {
    let name = std::path::Path::new(file)
        .file_name()
        .map_or_else(|| file.into(), |n| n.to_string_lossy());
    s.serialize_str(&name)
}
