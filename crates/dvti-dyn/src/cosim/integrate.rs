//! The two ways through a run: a sequence of static equilibria along the track (Model 3) and
//! the Newmark time integration of vehicle and tracks (Models 2 and 4).

use super::context::RunContext;
use super::record::Recorder;
use super::statics::{check_finite_state, static_equilibrium};
use super::stepper::{TrackPrediction, VehicleState, VehicleStepper};
use super::{dot, mechanical_energy, CosimStats};
use crate::error::{DynError, DynResult};
use crate::track_dyn::{Newmark, RailState};

/// Static equilibria every `step` m (rounded to a whole number of positions over the run).
pub(crate) fn quasi_static(
    ctx: &RunContext<'_>,
    step: f64,
    states: &mut [Option<RailState>],
    st: &mut VehicleState,
    rec: &mut Recorder,
    stats: &mut CosimStats,
) -> DynResult<()> {
    let params = ctx.params;
    let n_pos = (params.distance / step).round().max(1.0) as usize;
    for k in 1..=n_pos {
        let s = params.start + params.distance * k as f64 / n_pos as f64;
        let xs = ctx.positions(s);
        let travelled = params.distance * k as f64 / n_pos as f64;
        let r = ctx.irregularities(s, travelled);
        let (q1, p1) = static_equilibrium(ctx, states, &xs, &r, stats)?;
        st.q = q1;
        st.p = p1;
        stats.steps += 1;
        let t = (s - params.start) / params.speed;
        rec.contact_tracking(&st.p, t, s, params.contact_loss_threshold, stats);
        if k % params.record_every == 0 {
            let e = params.record_energy.then(|| {
                // At rest in each equilibrium: the series strokes follow the displacement.
                st.d = ctx
                    .sys
                    .series
                    .iter()
                    .map(|(row, _, _, _)| dot(row, &st.q))
                    .collect();
                mechanical_energy(ctx, st, states)
            });
            rec.record((t, s), st, states, ctx, e);
        }
    }
    Ok(())
}

/// Newmark time integration at the run's speed and step.
pub(crate) fn dynamic(
    ctx: &RunContext<'_>,
    states: &mut [Option<RailState>],
    st: &mut VehicleState,
    rec: &mut Recorder,
    stats: &mut CosimStats,
) -> DynResult<()> {
    let params = ctx.params;
    let nm = Newmark::new(params.dt, params.newmark_beta, params.newmark_gamma);
    for s in states.iter_mut().flatten() {
        s.set_step(nm)?;
    }
    let mut stepper = VehicleStepper::new(&ctx.sys, ctx.vehicle, &ctx.actives, nm)?;
    let n_steps = (params.distance / params.speed / params.dt).ceil() as usize;
    let na = ctx.na();
    let mut track = TrackPrediction {
        w_free: vec![0.0; na],
        g: vec![0.0; na * na],
    };
    let mut work = RailBuffers::default();
    let mut r = vec![0.0; na];
    for k in 1..=n_steps {
        let t = k as f64 * params.dt;
        let s = params.start + params.speed * t;
        predict_tracks(ctx, states, s, &mut track, &mut work)?;
        for (c, rc) in r.iter_mut().enumerate() {
            *rc = ctx.irregularity(c, s, params.speed * t);
        }
        let iters = stepper
            .step(st, &track, &r, params)
            .map_err(|e| at_time(e, t, s))?;
        stats.newton_iterations += iters;
        stats.max_newton_iterations = stats.max_newton_iterations.max(iters);
        check_finite_state(ctx, &st.q, &st.v, &st.p, (t, s))?;
        commit_tracks(ctx, states, &st.p, &mut work)?;
        stats.steps += 1;
        rec.contact_tracking(&st.p, t, s, params.contact_loss_threshold, stats);
        if k % params.record_every == 0 {
            let e = params
                .record_energy
                .then(|| mechanical_energy(ctx, st, states));
            rec.record((t, s), st, states, ctx, e);
        }
    }
    Ok(())
}

/// Per-rail work arrays of the time loop (no allocation per step).
#[derive(Default)]
struct RailBuffers {
    g: Vec<f64>,
    w_free: Vec<f64>,
    xs: Vec<f64>,
    p: Vec<f64>,
}

/// Every track's prediction for the wheels on it, gathered into the run's wheel order.
fn predict_tracks(
    ctx: &RunContext<'_>,
    states: &mut [Option<RailState>],
    s: f64,
    track: &mut TrackPrediction,
    work: &mut RailBuffers,
) -> DynResult<()> {
    let na = ctx.na();
    track.g.iter_mut().for_each(|x| *x = 0.0);
    for (ri, idx) in ctx.by_rail.iter().enumerate() {
        if idx.is_empty() {
            continue;
        }
        work.xs.clear();
        work.xs.extend(idx.iter().map(|&c| ctx.track_x(c, s)));
        let m = idx.len();
        work.g.resize(m * m, 0.0);
        work.w_free.resize(m, 0.0);
        if let Some(rs) = states[ri].as_mut() {
            rs.predict(&work.xs, &mut work.w_free, &mut work.g)?;
        }
        for (a, &ca) in idx.iter().enumerate() {
            track.w_free[ca] = work.w_free[a];
            for (b, &cb) in idx.iter().enumerate() {
                track.g[ca * na + cb] = work.g[a * m + b];
            }
        }
    }
    Ok(())
}

/// Ends the step on every track with the contact forces of its wheels.
fn commit_tracks(
    ctx: &RunContext<'_>,
    states: &mut [Option<RailState>],
    p: &[f64],
    work: &mut RailBuffers,
) -> DynResult<()> {
    for (ri, idx) in ctx.by_rail.iter().enumerate() {
        if let Some(rs) = states[ri].as_mut() {
            work.p.clear();
            work.p.extend(idx.iter().map(|&c| p[c]));
            rs.commit(&work.p)?;
        }
    }
    Ok(())
}

/// A step's non-convergence with the time and position it happened at.
fn at_time(e: DynError, t: f64, s: f64) -> DynError {
    match e {
        DynError::NoConvergence {
            iterations,
            residual,
            ..
        } => DynError::NoConvergence {
            stage: "co-simulation time step",
            time: t,
            position: s,
            iterations,
            residual,
        },
        other => other,
    }
}
