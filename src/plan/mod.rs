//! Planning: a checked scenario or study → a graph of solver stages with content hashes.
//!
//! A stage's hash covers its kind, its resolved IR inputs (SI values, serialised), the bytes
//! of every data file it reads and the hashes of the stages it depends on. Two stages with the
//! same hash compute the same thing, so a study shares them between runs (one calibration per
//! stiffness level, one realisation per geometry level), and `dvti explain` shows exactly what
//! a change to the scenario invalidates.

mod build;
mod hash;

pub use build::{plan_scenario, plan_study};

use crate::ir;
use crate::syntax::Span;
use std::fmt::Write as _;

/// Index of a stage in [`Plan::stages`].
pub type StageId = usize;

/// What a stage does. Each variant holds the resolved IR it needs, so a stage can run on its
/// own.
// A plan holds tens to hundreds of stages, so the size of the largest variant does not matter;
// boxing every payload would only add indirection to the code that matches on them.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum StageKind {
    /// A closed-form table (Zimmermann, DB 1993, limit curve, Table 6, Table 42).
    ClosedForm(ir::Analysis),
    /// The FEM track of a section: read its stiffness source, calibrate if declared (Model 1).
    Track(ir::Track),
    /// A geometry source evaluated into an irregularity profile.
    Geometry(ir::Geometry),
    /// Rigid-body modes of a vehicle on rigid track (Table 33).
    VehicleModes(ir::Vehicle),
    /// Vertical modes of the (calibrated) track condensed to one master per seat (Model 3).
    TrackModes {
        /// Number of modes kept.
        modes: usize,
        /// Modal damping ratio.
        damping: f64,
    },
    /// A time simulation of the vehicle over the track (Models 2–4) and its post-processing.
    Simulate(Box<ir::Scenario>),
}

impl StageKind {
    /// Short kind name, used in `explain` and in timing records.
    pub fn tag(&self) -> &'static str {
        match self {
            StageKind::ClosedForm(_) => "closed-form",
            StageKind::Track(_) => "fem-track",
            StageKind::Geometry(_) => "geometry",
            StageKind::VehicleModes(_) => "vehicle-modes",
            StageKind::TrackModes { .. } => "track-modes",
            StageKind::Simulate(_) => "simulate",
        }
    }
}

/// One stage of a plan.
#[derive(Debug, Clone)]
pub struct Stage {
    /// Human-readable label, e.g. `fem-track section4_inside`.
    pub label: String,
    /// What it does.
    pub kind: StageKind,
    /// Stages whose outputs it consumes (all earlier in the list).
    pub inputs: Vec<StageId>,
    /// Data files it reads: (path as written, sha256 of the bytes).
    pub files: Vec<(String, String)>,
    /// Content hash (hex sha256) of kind, IR inputs, file bytes and input hashes.
    pub hash: String,
    /// The declaration the stage comes from (solver errors are reported here).
    pub span: Span,
}

/// A stage graph in dependency order (every stage's inputs come before it).
#[derive(Debug, Clone, Default)]
pub struct Plan {
    /// Name of the scenario or study.
    pub name: String,
    /// Stages, topologically ordered, without duplicates (by hash).
    pub stages: Vec<Stage>,
    /// For a study: (run code, stage id of its simulation), in declaration order.
    pub runs: Vec<(String, StageId)>,
}

impl Plan {
    /// Appends a stage, or returns the existing one with the same hash (shared work).
    pub fn push(&mut self, stage: Stage) -> StageId {
        if let Some(i) = self.stages.iter().position(|s| s.hash == stage.hash) {
            return i;
        }
        self.stages.push(stage);
        self.stages.len() - 1
    }

    /// The text `dvti explain` prints: one line per stage with its hash prefix, then its
    /// inputs and files.
    pub fn explain(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "plan {} ({} stages)", self.name, self.stages.len());
        for (i, s) in self.stages.iter().enumerate() {
            let _ = writeln!(
                out,
                "  [{i}] {:<14} {}  {}",
                s.kind.tag(),
                &s.hash[..12],
                s.label
            );
            if !s.inputs.is_empty() {
                let ins: Vec<String> = s.inputs.iter().map(|j| format!("[{j}]")).collect();
                let _ = writeln!(out, "        needs {}", ins.join(" "));
            }
            for (path, sha) in &s.files {
                let _ = writeln!(out, "        reads {path} (sha256 {})", &sha[..12]);
            }
        }
        if !self.runs.is_empty() {
            let _ = writeln!(out, "  runs:");
            for (code, id) in &self.runs {
                let _ = writeln!(out, "    DVTI_{code} → [{id}]");
            }
        }
        out
    }
}
