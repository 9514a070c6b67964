//! The dynamics stages: vehicle modes, modal track and the time simulations (Models 2–4).

use super::runner::StageOutput;
use super::{ExecError, StageCtx};
use crate::plan::Plan;
use crate::report::Section;

/// What a dynamics stage produced.
#[derive(Debug, Default, Clone)]
pub struct DynOutput {
    /// Report sections.
    pub sections: Vec<Section>,
    /// JSON data sets.
    pub data: Vec<(String, serde_json::Value)>,
}

/// Runs one dynamics stage of `plan`.
pub fn run_stage(
    plan: &Plan,
    id: usize,
    _outputs: &[StageOutput],
    _ctx: &mut StageCtx,
) -> Result<DynOutput, ExecError> {
    let s = &plan.stages[id];
    Err(ExecError::at(
        s.span,
        "not_available",
        format!("stage `{}` ({}) is not wired into this build yet", s.label, s.kind.tag()),
        "dynamics stages arrive with the vehicle/track co-simulation; static scenarios run",
    ))
}
