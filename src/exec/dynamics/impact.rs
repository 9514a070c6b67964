//! `ImpactConvergence` stage (`reports = [impact_convergence]`): the raw contact-force peaks
//! of a scenario's wheel flats on a ladder of track models, from the dissertation's modal track
//! (one master per seat) through the sleepers kept as masters and the modes of every FEM dof up
//! to rising frequency limits, to the direct FEM track. It shows how far a raw impact force can
//! be trusted with the scenario's own track model, and where the modal track has converged.
//!
//! Every rung is damped by the declared pad and ballast dampers (exactly in the direct solver,
//! projected on the modes in the modal ones), so the rungs model the same track; a scenario's
//! `modal_damping` does not enter. The step is the scenario's.

use super::frame::FrameOutput;
use super::setup::cosim_setup;
use super::simulate::{check_extent, sim_error};
use super::track::{build, TrackSettings};
use crate::exec::estimate::{self, Env, Estimate};
use crate::exec::geometry::GeometryOutput;
use crate::exec::stiffness::TrackOutput;
use crate::exec::{need, Exec, ExecError, StageCtx};
use crate::ir::{self, TrackCondensation as Tc, TrackDamping, TrackSolver};
use crate::plan::{Handle, Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_dyn::simulate;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

/// Frequency limits (Hz) of the every-dof rungs.
const LIMITS_HZ: [f64; 4] = [500.0, 1000.0, 2000.0, 4000.0];
/// Largest FEM track (dofs) whose every-dof modes are computed: the dense eigenproblem grows
/// with the cube (about 10 s at 3000 dofs on one core).
const MAX_DENSE_DOFS: usize = 3000;
/// Window of an impact around the flat's contact, m of rolling: from 2 cm before to 30 cm
/// after the flat's length (the peak comes within a few cm; the next flat is 2πR away).
const BEFORE: f64 = 0.02;
/// Impacts compared: the first four, as the independent cross-check reports them.
const IMPACTS: usize = 4;
const AFTER: f64 = 0.3;

/// One rung of the ladder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rung {
    /// What the track model is, in words.
    pub label: String,
    /// How it was built.
    pub settings: TrackSettings,
    /// Modes kept (modal rungs).
    pub modes: Option<usize>,
    /// Highest kept frequency, Hz (modal rungs).
    pub top_hz: Option<f64>,
    /// Dropped off-diagonal damping of the projection (modal rungs).
    pub damping_projection_error: Option<f64>,
    /// Raw contact-force peak of each impact, N, in rolling order.
    pub peaks_n: Vec<f64>,
    /// Integration steps in which a wheel had no contact.
    pub steps_without_contact: usize,
}

/// The ladder's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImpactConvergence {
    /// The flat's wheel.
    pub wheel: String,
    /// Rolling distance of each impact from the run's start, m.
    pub impacts_m: Vec<f64>,
    /// Integration step, s.
    pub dt_s: f64,
    /// FEM dofs of the run's track.
    pub dofs: usize,
    /// The rungs, coarsest first; the last is the direct FEM track.
    pub rungs: Vec<Rung>,
}

/// The `ImpactConvergence` stage of a scenario.
pub struct ImpactConvergenceStage {
    /// The scenario.
    pub scenario: Arc<ir::Scenario>,
    /// Its Track stage.
    pub track: Handle<TrackOutput>,
    /// Its frame.
    pub frame: Handle<FrameOutput>,
    /// Its geometry.
    pub geometry: Option<Handle<GeometryOutput>>,
}

impl Stage<Exec> for ImpactConvergenceStage {
    type Output = ImpactConvergence;

    fn tag(&self) -> &'static str {
        "impact-convergence"
    }

    fn label(&self) -> String {
        format!("impact convergence {}", self.scenario.name)
    }

    fn span(&self) -> Span {
        self.scenario.span
    }

    fn inputs(&self) -> Vec<StageId> {
        let mut v = vec![self.track.id(), self.frame.id()];
        v.extend(self.geometry.map(|h| h.id()));
        v
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(self.scenario.as_ref());
    }

    fn run(
        &self,
        inputs: &Outputs<'_>,
        _ctx: &mut StageCtx,
    ) -> Result<ImpactConvergence, ExecError> {
        let sc = self.scenario.as_ref();
        let (t, flat) = subject(sc)?;
        let res = need(inputs, self.track, sc.span)?;
        let f = need(inputs, self.frame, sc.span)?;
        let profile = match self.geometry {
            Some(h) => Some(need(inputs, h, sc.span)?.profile.as_ref()),
            None => None,
        };
        check_extent(sc, f, profile)?;
        let range = f.frame.track_range;
        let mut rungs = Vec::new();
        let mut out = None;
        for (label, settings) in ladder() {
            let built = Arc::new(build(
                t,
                Some(sc),
                res,
                sc.track_position,
                range,
                settings,
                sc.span,
            )?);
            if settings.condensation == Tc::None
                && settings.solver == TrackSolver::Modal
                && built.stats.n_dofs > MAX_DENSE_DOFS
            {
                return Err(too_large(sc, built.stats.n_dofs));
            }
            let setup = cosim_setup(sc, profile, Some(&built), f.frame)?;
            let v = setup.ir_vehicle;
            let (run, stats) = simulate(
                &setup.converted.vehicle,
                &setup.rails,
                &setup.params(setup.dt),
            )
            .map_err(|e| sim_error(sc, v, e))?;
            let (wheel, impacts) = impacts(sc, flat, &setup.converted.vehicle, f.frame.distance)?;
            let w = run
                .wheels
                .iter()
                .find(|w| w.name == flat.wheel)
                .ok_or_else(|| no_wheel(flat))?;
            let peaks_n = impacts
                .iter()
                .map(|&s| {
                    run.position
                        .iter()
                        .zip(&w.force)
                        .filter(|(x, _)| {
                            let d = **x - f.frame.start;
                            d >= s - BEFORE && d <= s + wheel + AFTER
                        })
                        .fold(0.0f64, |m, (_, p)| m.max(*p))
                })
                .collect();
            let modal = settings.solver == TrackSolver::Modal;
            rungs.push(Rung {
                label: label.to_string(),
                settings,
                modes: modal.then_some(built.stats.n_modes),
                top_hz: if modal {
                    built.frequencies_hz.last().copied()
                } else {
                    None
                },
                damping_projection_error: built.damping_projection_error,
                peaks_n,
                steps_without_contact: stats.wheel_steps_without_contact,
            });
            out = Some((impacts, setup.dt, built.stats.n_dofs));
        }
        let (impacts_m, dt_s, dofs) = out.unwrap_or_default();
        Ok(ImpactConvergence {
            wheel: flat.wheel.clone(),
            impacts_m,
            dt_s,
            dofs,
            rungs,
        })
    }

    fn estimate(&self, _env: &Env) -> Estimate {
        // Seven co-simulations of the run, the modal ones cheaper than the direct one.
        let mut e = estimate::simulate(&self.label(), &self.scenario, None);
        e.flops *= 7.0;
        e
    }
}

/// The rungs: the modal track with one master per seat, with the sleepers, with every dof up
/// to each limit, then the direct FEM track; all damped by the dampers, modes not counted.
fn ladder() -> Vec<(String, TrackSettings)> {
    let modal = |condensation, up_to_hz| TrackSettings {
        solver: TrackSolver::Modal,
        modes: None,
        up_to_hz,
        condensation,
        damping: TrackDamping::Dampers,
        modal_damping: 0.0,
    };
    let mut v = vec![
        (
            "modal, one master per seat (§5.4)".to_string(),
            modal(Tc::Seats, None),
        ),
        (
            "modal, seats and sleepers".into(),
            modal(Tc::SeatsAndSleepers, None),
        ),
    ];
    for f in LIMITS_HZ {
        v.push((
            format!("modal, every dof, modes ≤ {f} Hz"),
            modal(Tc::None, Some(f)),
        ));
    }
    v.push((
        "direct FEM".into(),
        TrackSettings {
            solver: TrackSolver::Direct,
            ..modal(Tc::None, None)
        },
    ));
    v
}

/// The scenario's track and its first wheel flat, or why there is nothing to converge.
fn subject(sc: &ir::Scenario) -> Result<(&ir::Track, &ir::WheelFlat), ExecError> {
    let need_flex = || {
        ExecError::at(
            sc.span_of("reports"),
            "impact_convergence",
            format!(
                "scenario `{}` asks for `impact_convergence`, which needs a flexible track and \
                 a wheel flat",
                sc.name
            ),
            "write `model = flexible`, a `track` and `wheel_defects = [flat(…)]`",
        )
    };
    if sc.model != ir::Model::Flexible {
        return Err(need_flex());
    }
    match (sc.track.as_ref(), sc.wheel_defects.first()) {
        (Some(t), Some(f)) => Ok((t, f)),
        _ => Err(need_flex()),
    }
}

/// The flat's length and the rolling distances of its impacts within the run.
fn impacts(
    sc: &ir::Scenario,
    flat: &ir::WheelFlat,
    v: &dvti_dyn::Vehicle,
    distance: f64,
) -> Result<(f64, Vec<f64>), ExecError> {
    let contacts = v.contacts();
    let (_, c) = contacts
        .iter()
        .find(|(_, c)| c.name == flat.wheel)
        .ok_or_else(|| no_wheel(flat))?;
    let r = c.wheel_radius;
    let len = (8.0 * r * flat.depth).sqrt();
    let circ = 2.0 * PI * r;
    let n = ((distance - flat.start - len) / circ).floor();
    if n.is_nan() || n < 0.0 {
        return Err(ExecError::at(
            sc.span_of("run_length"),
            "impact_convergence",
            format!(
                "the flat of \"{}\" first meets the rail after {:.2} m, beyond the {distance:.2} m \
                 run",
                flat.wheel, flat.start
            ),
            "a longer `run_length`, or a smaller flat `start`",
        ));
    }
    let count = (n as usize + 1).min(IMPACTS);
    Ok((
        len,
        (0..count).map(|k| flat.start + k as f64 * circ).collect(),
    ))
}

fn no_wheel(flat: &ir::WheelFlat) -> ExecError {
    ExecError::at(
        flat.span,
        "unknown_wheel",
        format!("the vehicle has no wheel \"{}\"", flat.wheel),
        "name one of the vehicle's contacts",
    )
}

fn too_large(sc: &ir::Scenario, dofs: usize) -> ExecError {
    ExecError::at(
        sc.span_of("run_length"),
        "impact_convergence",
        format!(
            "the run's FEM track has {dofs} dofs; the every-dof modal rungs of \
             `impact_convergence` take at most {MAX_DENSE_DOFS} (a dense eigenproblem)"
        ),
        "a shorter `run_length` (the track covers the run and the vehicle)",
    )
}
