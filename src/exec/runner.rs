//! Runs a plan: every stage in dependency order, study simulations in parallel.

use super::dynamics::{self, DynOutput};
use super::progress::Progress;
use super::stiffness::{self, StiffnessResult};
use super::{closed_form, geometry, ExecError, Outcome, StageCtx};
use crate::ir;
use crate::plan::{Plan, StageKind};
use crate::report::Section;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a stage leaves for the stages after it.
#[derive(Clone)]
pub enum StageOutput {
    /// Nothing (closed-form tables only produce sections).
    None,
    /// The FEM track with its per-seat stiffness.
    Track(Arc<StiffnessResult>),
    /// An irregularity profile.
    Profile(Arc<dvti_signal::Profile>),
    /// A dynamics result (vehicle modes, track modes or a simulation).
    Dyn(Arc<DynOutput>),
}

/// One stage's result: what later stages use, its sections and data, its records and time.
struct Done {
    output: StageOutput,
    sections: Vec<Section>,
    data: Vec<(String, serde_json::Value)>,
    exports: Vec<(String, String)>,
    ctx: StageCtx,
    wall: Duration,
}

/// The outcome of a plan, plus the raw outputs of its stages (studies summarise them).
pub struct PlanResult {
    /// Sections, data, inputs and timing.
    pub outcome: Outcome,
    /// Text exports (field formats) to write into the bundle.
    pub exports: Vec<(String, String)>,
    /// Output of every stage, by stage id.
    pub outputs: Vec<StageOutput>,
}

/// Which reports a stage's scenario asked for (the first scenario in the plan that uses the
/// stage decides; stages are shared only when their inputs are identical).
fn reports_of(plan: &Plan, scenario: Option<&ir::Scenario>) -> Vec<ir::Report> {
    let _ = plan;
    scenario.map(|s| s.reports.clone()).unwrap_or_default()
}

fn run_stage(
    plan: &Plan,
    id: usize,
    outputs: &[StageOutput],
    scenario: Option<&ir::Scenario>,
) -> Result<Done, ExecError> {
    let stage = &plan.stages[id];
    let t0 = Instant::now();
    let mut ctx = StageCtx::default();
    // Simulations are counted by the sweep's progress (run_plan); every other stage shows its
    // own once it runs for a while.
    let shown = (!matches!(stage.kind, StageKind::Simulate(_)))
        .then(|| Progress::start(format!("stage `{}`", stage.label), 0, ""));
    if let Some(p) = &shown {
        ctx.progress = p.handle();
    }
    let mut sections = Vec::new();
    let mut data = Vec::new();
    let mut exports = Vec::new();
    let output = match &stage.kind {
        StageKind::ClosedForm(a) => {
            sections = closed_form::run(a, &mut ctx)?;
            StageOutput::None
        }
        StageKind::Track(t) => {
            let wheel_load = scenario.and_then(|s| s.wheel_load);
            let reports = reports_of(plan, scenario);
            let mut r = stiffness::run(t, wheel_load, &reports, &mut ctx)?;
            sections = std::mem::take(&mut r.sections);
            data = std::mem::take(&mut r.data);
            StageOutput::Track(Arc::new(r))
        }
        StageKind::Geometry(g) => {
            let (profile, steps) = geometry::evaluate_traced(g, &mut ctx)?;
            let seat = scenario
                .and_then(|s| s.track.as_ref())
                .and_then(|t| match &t.spacing {
                    ir::Spacing::Uniform(a) => Some(*a),
                    ir::Spacing::Bays(_) => None,
                });
            let opts = geometry::ReportOptions {
                band: geometry::band_of(g),
                seat_spacing_m: seat,
                direction: geometry::direction_of(g),
                steps,
                ..geometry::ReportOptions::default()
            };
            let name = scenario.map_or("geometry", |s| s.name.as_str());
            let rep = geometry::report(name, &profile, &opts);
            let wants = scenario.is_none_or(|s| {
                s.reports.is_empty() || s.reports.contains(&ir::Report::GeometryPsd)
            });
            if wants {
                sections = rep.sections;
            }
            if let Ok(v) = serde_json::to_value(&rep.data) {
                let id: String = name
                    .chars()
                    .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                    .collect();
                data.push((format!("geometry_{id}"), v));
            }
            if let Some(e) = rep.excitation {
                exports.push(e);
            }
            StageOutput::Profile(Arc::new(profile))
        }
        StageKind::VehicleModes(_) | StageKind::TrackModes { .. } | StageKind::Simulate(_) => {
            let r = dynamics::run_stage(plan, id, outputs, &mut ctx)?;
            sections = r.sections.clone();
            data = r.data.clone();
            if let (Some(sim), Some(sc)) = (&r.simulation, scenario) {
                if sc.reports.contains(&ir::Report::WheelLoadExport) && !sim.position.is_empty() {
                    exports.push(dynamics::export::wheel_load_csv(&sc.name, sim));
                }
            }
            StageOutput::Dyn(Arc::new(r))
        }
    };
    check_sections(stage.span, &format!("stage `{}`", stage.label), &sections)?;
    drop(shown);
    Ok(Done {
        output,
        sections,
        data,
        exports,
        ctx,
        wall: t0.elapsed(),
    })
}

/// Refuses the report of a stage (`what`, e.g. "stage `fem-track t`", declared at `span`)
/// when a table holds NaN or infinity: such a value is a failure of the stage, never a
/// result (the bundle writer checks again, [`crate::report::Table::validate`]).
pub fn check_sections(
    span: crate::syntax::Span,
    what: &str,
    sections: &[Section],
) -> Result<(), ExecError> {
    for t in sections.iter().flat_map(|s| &s.tables) {
        if let Err(e) = t.check_finite() {
            return Err(ExecError::at(
                span,
                "non_finite",
                format!("{what} produced a non-finite result: {e}"),
                "the inputs of this declaration drive the solver outside what it can represent; \
                 check its values and data",
            ));
        }
    }
    Ok(())
}

/// The scenario each stage belongs to (the first that uses it), for its report options.
fn owners<'a>(plan: &Plan, scenarios: &[&'a ir::Scenario]) -> Vec<Option<&'a ir::Scenario>> {
    let mut owner = vec![None; plan.stages.len()];
    for (i, s) in plan.stages.iter().enumerate() {
        if let StageKind::Simulate(sc) = &s.kind {
            let found = scenarios.iter().find(|c| c.name == sc.name).copied();
            owner[i] = found;
            for &j in &s.inputs {
                if owner[j].is_none() {
                    owner[j] = found;
                }
                for &k in &plan.stages[j].inputs {
                    if owner[k].is_none() {
                        owner[k] = found;
                    }
                }
            }
        }
    }
    // Stages without a simulation (Model 1, closed forms) belong to the only scenario.
    if scenarios.len() == 1 {
        for o in owner.iter_mut().filter(|o| o.is_none()) {
            *o = Some(scenarios[0]);
        }
    }
    owner
}

/// Runs every stage of `plan`. Stages other than simulations run in order; simulations
/// (which only depend on earlier stages) run in parallel, and everything is collected in
/// stage order so the outcome does not depend on scheduling.
pub fn run_plan(plan: &Plan, scenarios: &[&ir::Scenario]) -> Result<PlanResult, ExecError> {
    let owner = owners(plan, scenarios);
    let n = plan.stages.len();
    let mut done: Vec<Option<Done>> = (0..n).map(|_| None).collect();
    let mut outputs = vec![StageOutput::None; n];
    let is_sim = |i: usize| matches!(plan.stages[i].kind, StageKind::Simulate(_));
    for i in (0..n).filter(|&i| !is_sim(i)) {
        let d = run_stage(plan, i, &outputs, owner[i])?;
        outputs[i] = d.output.clone();
        done[i] = Some(d);
    }
    let sims: Vec<usize> = (0..n).filter(|&i| is_sim(i)).collect();
    let sweep = (!sims.is_empty()).then(|| {
        Progress::start(
            format!("simulating `{}`", plan.name),
            sims.len() as u64,
            "runs",
        )
    });
    let counter = sweep.as_ref().map(Progress::handle).unwrap_or_default();
    let results: Vec<Result<Done, ExecError>> = sims
        .par_iter()
        .map(|&i| {
            let r = run_stage(plan, i, &outputs, owner[i]);
            counter.inc(1);
            r
        })
        .collect();
    drop(sweep);
    for (i, r) in sims.into_iter().zip(results) {
        let d = r?;
        outputs[i] = d.output.clone();
        done[i] = Some(d);
    }
    let mut outcome = Outcome::default();
    let mut exports = Vec::new();
    for (i, d) in done.into_iter().enumerate() {
        let Some(d) = d else { continue };
        outcome.sections.extend(d.sections);
        outcome.data.extend(d.data);
        exports.extend(d.exports);
        outcome.ctx.merge(d.ctx);
        outcome.timing.push((plan.stages[i].label.clone(), d.wall));
    }
    Ok(PlanResult {
        outcome,
        exports,
        outputs,
    })
}
