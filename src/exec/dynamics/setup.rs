//! The set-up of a simulation shared by the `Simulate` stage and the loop's wheel-load
//! model: the scenario's vehicle converted for the solver, its modal (or rigid) track and
//! irregularity under every rail, the run frame, the time step and the base co-simulation
//! parameters (with the declared wheel defects).

use super::frame::{missing_track, missing_vehicle, FrameSpec, RunFrame};
use super::simulate::{step_grid, DEFAULT_DT, QUASI_STATIC_STEP};
use super::track::BuiltTrack;
use super::vehicle::convert;
use crate::exec::ExecError;
use crate::ir;
use dvti_dyn::{
    BodyKind, BodyPoint, CosimParams, Profile, RailInput, RailPointRequest, RunKind, TrackModel,
};
use std::sync::Arc;

/// Interview points for rail deflection: seats at ¼, ½ and ¾ of the region's part inside the
/// evaluation window (or of the window).
fn interview_points(b: &BuiltTrack, f: &RunFrame) -> Vec<f64> {
    let (lo, hi) = (b.region.0.max(f.window.0), b.region.1.min(f.window.1));
    let (lo, hi) = if hi > lo { (lo, hi) } else { f.window };
    let mut out: Vec<f64> = [0.25, 0.5, 0.75]
        .iter()
        .map(|q| {
            let x = lo + q * (hi - lo);
            b.seat_x
                .iter()
                .copied()
                .min_by(|a, c| (a - x).abs().total_cmp(&(c - x).abs()))
                .unwrap_or(x)
        })
        .collect();
    out.dedup_by(|a, b| a.to_bits() == b.to_bits());
    out
}

/// What a simulation of a scenario runs: the converted vehicle, the rails, the run frame and
/// the base co-simulation parameters. Shared by the `Simulate` stage and the loop's
/// wheel-load model (the same scenario without a candidate effect).
pub struct CosimSetup<'a> {
    /// The IR vehicle.
    pub ir_vehicle: &'a ir::Vehicle,
    /// The solver's vehicle and its roles.
    pub converted: super::vehicle::Converted,
    /// The modal track, when flexible.
    pub built: Option<&'a Arc<BuiltTrack>>,
    /// Where the run lies.
    pub frame: RunFrame,
    /// Rails with their track models and irregularities.
    pub rails: Vec<RailInput>,
    /// Model 3.
    pub quasi: bool,
    /// Integration step and decimation to the output rate.
    pub dt: f64,
    /// Decimation from the integration rate to the output rate.
    pub decimation: usize,
    /// The declared step, if any.
    pub declared_dt: Option<f64>,
    /// Parameters at `dt` (use [`CosimSetup::params`] for another step).
    base: CosimParams,
}

impl CosimSetup<'_> {
    /// The co-simulation parameters at step `dt`.
    pub fn params(&self, dt: f64) -> CosimParams {
        CosimParams {
            dt,
            ..self.base.clone()
        }
    }
}

/// Sets up the simulation of `sc` from its stages' outputs: the geometry `profile`, the
/// modal track built for its track position and its run frame.
pub fn cosim_setup<'a>(
    sc: &'a ir::Scenario,
    profile: Option<&dvti_signal::Profile>,
    track: Option<&'a Arc<BuiltTrack>>,
    frame: RunFrame,
) -> Result<CosimSetup<'a>, ExecError> {
    let v = sc
        .vehicle
        .as_ref()
        .ok_or_else(|| missing_vehicle(&FrameSpec::of(sc)))?;
    let c = convert(v)?;
    let built = match sc.model {
        ir::Model::Rigid => None,
        _ => Some(track.ok_or_else(|| missing_track(&FrameSpec::of(sc)))?),
    };
    let model = built.map_or_else(|| Arc::new(TrackModel::Rigid), |b| b.model.clone());
    let irregularity = profile.map(Profile::from_signal);
    let rail = RailInput {
        track: model,
        offset: 0.0,
        irregularity,
    };
    let rails = if c.two_rails {
        vec![rail.clone(), rail]
    } else {
        vec![rail]
    };
    let quasi = sc.model == ir::Model::QuasiStatic;
    let qs_step = sc
        .simulation_frequency
        .map_or(QUASI_STATIC_STEP, |f| frame.speed / f);
    let deflect_at: Vec<RailPointRequest> = built
        .map(|b| {
            interview_points(b, &frame)
                .into_iter()
                .map(|x| RailPointRequest { rail: 0, x })
                .collect()
        })
        .unwrap_or_default();
    let rigid_bodies: Vec<BodyPoint> = c
        .vehicle
        .bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| b.kind == BodyKind::Rigid)
        .map(|(body, _)| BodyPoint { body, dx: 0.0 })
        .collect();
    let excitation = super::defects::wheel_excitations(
        &sc.wheel_defects,
        &c.vehicle,
        c.two_rails,
        frame.distance,
    )?;
    let declared = sc.time_step;
    let (dt, n_dec) = if quasi {
        (qs_step / frame.speed, 1)
    } else {
        step_grid(
            declared.unwrap_or(DEFAULT_DT),
            sc.simulation_frequency,
            declared.is_some(),
        )
    };
    let params_for = |dt: f64| CosimParams {
        speed: frame.speed,
        start: frame.start,
        distance: frame.distance,
        dt,
        wheel_profile: c.profile,
        mirror_rails: c.two_rails,
        filter_wheel_force: false,
        kind: if quasi {
            RunKind::QuasiStatic { step: qs_step }
        } else {
            RunKind::Dynamic
        },
        rail_deflection_at: deflect_at.clone(),
        body_acceleration_at: rigid_bodies.clone(),
        wheel_excitation: excitation.clone(),
        ..CosimParams::default()
    };
    let base = params_for(dt);
    Ok(CosimSetup {
        ir_vehicle: v,
        built,
        frame,
        rails,
        quasi,
        dt,
        decimation: n_dec,
        declared_dt: declared,
        base,
        converted: c,
    })
}
