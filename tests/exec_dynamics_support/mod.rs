//! Shared by the exec_dynamics and exec_study tests: small inline scenarios checked by the
//! resolver (stdlib locomotive, 60E2 on Zw 700 pads and B70 sleepers) and helpers that run
//! them through the exec path.
#![allow(dead_code)]

use dvti::exec::dynamics::SimulationResult;
use dvti::exec::runner::{run_plan, PlanResult, StageOutput};
use dvti::exec::ExecError;
use dvti::ir;
use dvti::plan::{plan_scenario, StageKind};
use std::sync::Arc;

/// Imports and a uniform ballasted track of `seats` seats plus 5 boundary seats at each end
/// (the template of scenarios/sections.dvti), for the scenarios below.
pub fn header(seats: usize) -> String {
    format!(
        "use stdlib.vehicles.locomotive_bobo
use stdlib.rails.r60e2
use stdlib.pads.zw700
use stdlib.sleepers.b70
use stdlib.spectra.erri_low_vertical

track uniform {{
  rail = r60e2
  spacing = 600 mm
  seats = {seats}
  boundary_seats = 5
  pad = zw700
  sleeper = b70
  ballast {{
    modulus = 50 N/mm^2
    thickness = 300 mm
    area = b70.area
  }}
}}
"
    )
}

/// Checks `text` (panics with the diagnostics if it does not check).
pub fn module(text: &str) -> ir::Module {
    let checked = dvti::resolve::check_source("test.dvti", text, None);
    if checked.has_errors() {
        panic!(
            "scenario does not check:\n{}",
            dvti::diag::render_plain(&checked.diagnostics)
        );
    }
    checked.modules.into_iter().next().expect("one module")
}

/// Plans and runs scenario `name` of `m`.
pub fn run(m: &ir::Module, name: &str) -> Result<PlanResult, ExecError> {
    let sc = m.scenario(name).expect("scenario");
    let plan = plan_scenario(sc);
    run_plan(&plan, &[sc])
}

/// The simulation result of a plan result (its last simulation stage).
pub fn simulation(r: &PlanResult) -> Arc<SimulationResult> {
    r.outputs
        .iter()
        .rev()
        .find_map(|o| match o {
            StageOutput::Dyn(d) => d.simulation.clone(),
            _ => None,
        })
        .expect("a simulation")
}

/// The vehicle modes of a plan result.
pub fn vehicle_modes(r: &PlanResult) -> Arc<dvti::exec::dynamics::VehicleModesResult> {
    r.outputs
        .iter()
        .find_map(|o| match o {
            StageOutput::Dyn(d) => d.vehicle_modes.clone(),
            _ => None,
        })
        .expect("vehicle modes")
}

/// The scenario error's diagnostic (panics on success or another error kind).
pub fn diagnostic(r: Result<PlanResult, ExecError>) -> dvti::diag::Diagnostic {
    match r {
        Err(ExecError::Scenario(d)) => *d,
        Err(other) => panic!("expected a scenario diagnostic, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

/// True when the plan has a stage of this kind tag.
pub fn has_stage(m: &ir::Module, name: &str, tag: &str) -> bool {
    let sc = m.scenario(name).expect("scenario");
    plan_scenario(sc)
        .stages
        .iter()
        .any(|s| s.kind.tag() == tag && !matches!(s.kind, StageKind::ClosedForm(_)))
}
