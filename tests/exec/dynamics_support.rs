//! Shared by the exec_dynamics and exec_study tests: small inline scenarios checked by the
//! resolver (stdlib locomotive, 60E2 on Zw 700 pads and B70 sleepers) and helpers that run
//! them through the exec path.
#![allow(dead_code)]

use dvti::exec::dynamics::SimulationResult;
use dvti::exec::graph::plan_scenario;
use dvti::exec::ExecError;
use dvti::exec::{Done, RunStages, Unit};
use dvti::ir;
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

/// A scenario's graph that has run: every stage's output and the scenario's stages.
pub struct Ran {
    /// The outputs.
    pub done: Done,
    /// The scenario's stages.
    pub stages: RunStages,
    /// The scenario's report sections.
    pub sections: Vec<dvti::report::Section>,
}

/// Plans and runs scenario `name` of `m`.
pub fn run(m: &ir::Module, name: &str) -> Result<Ran, ExecError> {
    let sc = m.scenario(name).expect("scenario");
    let g = plan_scenario(sc);
    let stages = match &g.units[0] {
        Unit::Scenario { stages, .. } => stages.clone(),
        _ => panic!("a scenario's graph has a scenario unit"),
    };
    let done = dvti::exec::run(&g.graph, &g.name)?;
    let view = dvti::report::sections::ScenarioView {
        sc,
        stages: &stages,
        done: &done,
    };
    let sections = dvti::report::sections::scenario(&view)?
        .into_iter()
        .flat_map(|(_, part)| part.sections)
        .collect();
    Ok(Ran {
        done,
        stages,
        sections,
    })
}

/// The simulation result of a run scenario.
pub fn simulation(r: &Ran) -> Arc<SimulationResult> {
    r.done
        .arc(r.stages.simulate.expect("a simulation stage"))
        .expect("a simulation")
}

/// The vehicle modes of a run scenario.
pub fn vehicle_modes(r: &Ran) -> Arc<dvti::exec::dynamics::VehicleModesResult> {
    r.done
        .arc(r.stages.vehicle.expect("a vehicle stage"))
        .expect("vehicle modes")
}

/// The scenario error's diagnostic (panics on success or another error kind).
pub fn diagnostic(r: Result<Ran, ExecError>) -> dvti::diag::Diagnostic {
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
        .graph
        .stages()
        .any(|s| s.tag == tag && s.tag != "closed-form")
}
