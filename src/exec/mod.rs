//! Execution: the concrete stages, which call the solver crates and return typed data, the
//! IR → graph builder ([`graph`]) and the run of a graph ([`runner`]).
//!
//! Solver errors carry no span; the functions here attach the span of the declaration that
//! caused them ([`ExecError::at`]). Data-file problems keep their own file:line:column
//! diagnostics ([`ExecError::Data`]). Every stage reports the inputs it read, the seeds it used
//! and its settings through a [`StageCtx`], which `report` turns into the manifest. Stages
//! produce data only; `report` makes the sections from it.
//!
//! Sub-modules, one per kind of stage:
//! - [`closed_form`]: the closed-form tables (Zimmermann, DB 1993, limit curve, Table 6, 42);
//! - [`stiffness`]: Benkelman data → calibrated FEM track (Model 1);
//! - [`geometry`]: geometry sources → irregularity profiles with their statistics;
//! - [`dynamics`]: vehicle modes, run frames, modal tracks and the time simulations
//!   (Models 2–4);
//! - [`closed_loop`]: `loop` blocks, measured data against the model and candidate effects.
//!
//! [`estimate`] sizes every stage before it runs and [`budget`] refuses a run above the
//! memory budget; [`inputs`] reads every data file for `dvti check`.

pub mod budget;
pub mod closed_form;
pub mod closed_loop;
pub mod dynamics;
pub mod estimate;
pub mod geometry;
pub mod graph;
pub mod inputs;
pub mod progress;
pub mod runner;
pub mod stiffness;
pub mod stored;
pub mod trackside;
pub mod vibration;

mod error;
pub mod fields;
pub use error::ExecError;
pub use graph::{build_graph, FileGraph, RunStages, Unit};
pub use runner::{run, Done};

use crate::diag::Diagnostic;
use crate::plan::{Handle, Outputs, Runtime};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The runtime of dvti's stage graphs: stages write a [`StageCtx`], fail with an
/// [`ExecError`] and are sized by [`estimate::Estimate`]s.
pub struct Exec;

impl Runtime for Exec {
    type Ctx = StageCtx;
    type Error = ExecError;
    type Env = estimate::Env;
    type Estimate = estimate::Estimate;

    fn encode_ctx(ctx: &StageCtx) -> Option<Vec<u8>> {
        stored::encode_ctx(ctx)
    }

    fn decode_ctx(bytes: &[u8]) -> Option<StageCtx> {
        stored::decode_ctx(bytes)
    }

    fn ctx_has_spans(ctx: &StageCtx) -> bool {
        !ctx.warnings.is_empty()
    }
}

/// A stage graph of dvti's stages.
pub type Graph = crate::plan::Graph<Exec>;

/// The output behind `h` among a running stage's inputs (an internal error if it has not
/// run: the graph runs every input first).
pub fn need<'a, T: Send + Sync + 'static>(
    inputs: &Outputs<'a>,
    h: Handle<T>,
    span: crate::syntax::Span,
) -> Result<&'a T, ExecError> {
    inputs.get(h).ok_or_else(|| {
        ExecError::at(
            span,
            "internal",
            format!(
                "stage {} has not run before the stage that reads it",
                h.id()
            ),
            "this is a bug in dvti's stage graph",
        )
    })
}

/// What one stage used, for the manifest, and what it warns about. Collected per stage
/// (stages may run in parallel) and merged in stage order, so neither the manifest nor the
/// warnings depend on scheduling.
///
/// Warnings are the exec-time warning channel: a stage that adjusts a declared value (keeps
/// fewer track modes than asked for, lets seats stop at a calibration bound, …) records a
/// [`Diagnostic::warning`] labelled at the field ([`StageCtx::warn`]). The CLI prints them
/// with the check diagnostics' renderer and the bundle lists them in its "Warnings" section
/// (`report::bundle`).
#[derive(Debug, Clone, Default)]
pub struct StageCtx {
    /// Data files read: (path as written in the scenario, path opened).
    pub inputs: Vec<(String, PathBuf)>,
    /// Seeds used: (name, seed).
    pub seeds: Vec<(String, u64)>,
    /// Solver settings: (name, JSON).
    pub settings: Vec<(String, serde_json::Value)>,
    /// Warnings, in the order the stage raised them.
    pub warnings: Vec<Diagnostic>,
    /// Where the stage shows how far it is (inert unless the runner shows its progress; see
    /// [`progress`]). Never part of the manifest or the bundle.
    pub progress: progress::ProgressHandle,
}

impl StageCtx {
    /// Records a data file read by this stage.
    pub fn input(&mut self, written: &str, path: &Path) {
        self.inputs.push((written.to_string(), path.to_path_buf()));
    }

    /// Records a seed.
    pub fn seed(&mut self, name: impl Into<String>, seed: u64) {
        self.seeds.push((name.into(), seed));
    }

    /// Records a solver's settings (its `Params`, serialised).
    pub fn settings<T: Serialize>(&mut self, name: impl Into<String>, value: &T) {
        let v = serde_json::to_value(value).unwrap_or(serde_json::Value::Null);
        self.settings.push((name.into(), v));
    }

    /// Records a warning: `d` should be a [`Diagnostic::warning`] labelled at the field it is
    /// about (`ir_struct.span_of("field")`), its help line saying what was done instead.
    /// A warning equal to one already recorded (a stage shared by study runs) is kept once.
    pub fn warn(&mut self, d: Diagnostic) {
        if !self.warnings.contains(&d) {
            self.warnings.push(d);
        }
    }

    /// Appends another stage's records.
    pub fn merge(&mut self, other: StageCtx) {
        self.inputs.extend(other.inputs);
        self.seeds.extend(other.seeds);
        self.settings.extend(other.settings);
        for w in other.warnings {
            self.warn(w);
        }
    }
}

/// Fails with a stage error if any value is NaN or infinite (stage boundaries check this).
pub fn check_finite(
    values: &[f64],
    stage: &str,
    what: &str,
    span: crate::syntax::Span,
) -> Result<(), ExecError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(ExecError::at(
            span,
            "non_finite",
            format!("stage `{stage}` produced a non-finite value in {what} (entry {i})"),
            "the solver diverged; check the parameters of this declaration (stiffness, time step)",
        )),
    }
}
