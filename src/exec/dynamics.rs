//! The dynamics stages: vehicle modes, modal track and the time simulations (Models 2–4).
//!
//! - [`modes`]: `VehicleModes` stage, the vehicle's rigid-body modes on rigid track and the
//!   Table 33 comparison;
//! - [`track`]: `TrackModes` stage, the Track stage's FEM track embedded in a longer uniform
//!   track covering every run that uses it, condensed once to a modal track (Model 3);
//! - [`simulate`]: `Simulate` stage, the vehicle over rigid (Model 2), quasi-static (Model 3)
//!   or modal flexible track (Model 4), and its post-processing ([`post`]) and report
//!   ([`report`]);
//! - [`vehicle`]: IR vehicle → `dvti_dyn::Vehicle`; [`frame`]: where a run starts, how far
//!   it goes, which part the statistics use and which rail the track must cover.
//!
//! Conventions (dvti-dyn): z positive downward, force positive in compression. The geometry
//! stage's profile is taken as the vertical irregularity positive downward (a dip is
//! positive), the Delta-z convention of the MBS excitation table (FORMATS.md §3). For the
//! stand-in spectra the sign is immaterial.
//!
//! Determinism: faer's global parallelism is set to sequential before any solve, so every
//! stage gives bit-identical results whatever the scheduling; rayon runs whole simulations in
//! parallel instead (the runner).

pub mod defects;
pub mod export;
pub mod frame;
pub mod modes;
pub mod post;
pub mod report;
pub mod setup;
pub mod simulate;
pub mod track;
pub mod vehicle;

use super::runner::StageOutput;
use super::{ExecError, StageCtx};
use crate::ir;
use crate::plan::{Plan, StageId, StageKind};
use crate::report::Section;
use std::sync::Arc;

pub use modes::VehicleModesResult;
pub use simulate::SimulationResult;
pub use track::BuiltTrack;

/// What a dynamics stage produced: its report sections and data, and the typed result the
/// later stages and the study summary read.
#[derive(Debug, Default, Clone)]
pub struct DynOutput {
    /// Report sections.
    pub sections: Vec<Section>,
    /// JSON data sets.
    pub data: Vec<(String, serde_json::Value)>,
    /// A `VehicleModes` stage's modes.
    pub vehicle_modes: Option<Arc<VehicleModesResult>>,
    /// A `TrackModes` stage's modal tracks, one per distinct track position of the runs
    /// that share it (usually one).
    pub tracks: Vec<Arc<BuiltTrack>>,
    /// A `Simulate` stage's post-processed run.
    pub simulation: Option<Arc<SimulationResult>>,
}

/// Runs one dynamics stage of `plan` (`VehicleModes`, `TrackModes` or `Simulate`).
pub fn run_stage(
    plan: &Plan,
    id: usize,
    outputs: &[StageOutput],
    ctx: &mut StageCtx,
) -> Result<DynOutput, ExecError> {
    // Sequential dense kernels: bit-identical results regardless of thread scheduling.
    faer::set_global_parallelism(faer::Par::Seq);
    let s = &plan.stages[id];
    match &s.kind {
        StageKind::VehicleModes(v) => modes::run(plan, v, ctx),
        StageKind::TrackModes { modes, damping } => {
            track::run(plan, id, *modes, *damping, outputs, ctx)
        }
        StageKind::Simulate(sc) => simulate::run(plan, id, sc, outputs, ctx),
        other => Err(ExecError::at(
            s.span,
            "internal",
            format!(
                "stage `{}` ({}) is not a dynamics stage",
                s.label,
                other.tag()
            ),
            "this is a bug in dvti's stage dispatch",
        )),
    }
}

/// The simulation stages that read stage `id` directly (in plan order).
pub(crate) fn consumers(plan: &Plan, id: StageId) -> Vec<(StageId, &ir::Scenario)> {
    plan.stages
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match &s.kind {
            StageKind::Simulate(sc) if s.inputs.contains(&id) => Some((i, sc.as_ref())),
            _ => None,
        })
        .collect()
}

/// The simulation stages whose scenario uses this vehicle (in plan order).
pub(crate) fn vehicle_users<'a>(
    plan: &'a Plan,
    v: &ir::Vehicle,
) -> Vec<(StageId, &'a ir::Scenario)> {
    plan.stages
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match &s.kind {
            StageKind::Simulate(sc) if sc.vehicle.as_ref() == Some(v) => Some((i, sc.as_ref())),
            _ => None,
        })
        .collect()
}

/// The reports the first of `users` asks for (empty: every report).
pub(crate) fn reports_of(users: &[(StageId, &ir::Scenario)]) -> Vec<ir::Report> {
    users
        .first()
        .map(|(_, s)| s.reports.clone())
        .unwrap_or_default()
}

/// True when `reports` asks for `r` (an empty list asks for everything).
pub(crate) fn wants(reports: &[ir::Report], r: ir::Report) -> bool {
    reports.is_empty() || reports.contains(&r)
}

/// The vehicle modes computed for `v` by a `VehicleModes` stage of `plan`, if it ran.
pub(crate) fn modes_for(
    plan: &Plan,
    outputs: &[StageOutput],
    v: &ir::Vehicle,
) -> Option<Arc<VehicleModesResult>> {
    plan.stages
        .iter()
        .enumerate()
        .find_map(|(i, s)| match (&s.kind, outputs.get(i)) {
            (StageKind::VehicleModes(w), Some(StageOutput::Dyn(d))) if w == v => {
                d.vehicle_modes.clone()
            }
            _ => None,
        })
}

/// A name made file-name safe for table and figure ids.
pub(crate) fn file_id(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    match s.chars().next() {
        Some(c) if c.is_ascii_alphanumeric() => s,
        _ => format!("d{s}"),
    }
}
