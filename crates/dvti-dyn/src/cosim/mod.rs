//! Vehicle–track co-simulation in time (the dissertation's Models 2, 3 and 4): the vehicle
//! runs at constant speed over one track model per rail (rigid, modal or full FEM), with the
//! vertical irregularity of each rail under its wheels, optional per-wheel excitations
//! ([`WheelExcitation`]: defects such as a flat that roll with one wheel, indexed by
//! travelled distance) and nonlinear Hertz contact that may lose contact.
//!
//! **Integrator.** Newmark (average acceleration by default: unconditionally stable, no
//! numerical damping, second order) for the vehicle and the track together; the secondary
//! dampers' internal states by the trapezoidal rule. Each step solves the contact forces at the
//! end of the step implicitly by Newton's method: for the linear vehicle the vehicle and track
//! responses are condensed onto the contacts, leaving an n_wheels × n_wheels Newton problem;
//! with nonlinear damper tables the vehicle dofs join the Newton unknowns.
//!
//! **Step check.** Stiff Hertz contact is resolved only if the step is a fraction of the
//! contact period: f_c = √(k_H·(1/m_w + 1/m_t))/2π with k_H linearised at the static load, m_w
//! the wheelset mass per wheel and m_t the track's apparent mass under the wheel. A step larger
//! than 1/(n·f_c) (n = `steps_per_contact_period`) is an error naming f_c and the largest
//! admissible step, never a blow-up; a Newton failure or a NaN is an error naming the stage,
//! the body or wheel, time and position.

use crate::contact::Hertz;
use crate::error::{param, DynError, DynResult};
use crate::moving_load::CriticalSpeed;
use crate::track_dyn::{Newmark, RailState, TrackModel};
use crate::vehicle::{DofKind, Vehicle, VehicleSystem};

mod excitation;
mod record;
mod statics;
mod stepper;
mod types;

use excitation::{add_excitation, excitations_by_active};
use record::Recorder;
use statics::{build_actives, check_finite_state, static_equilibrium};
use stepper::VehicleStepper;
pub use types::*;

/// A wheel whose force is solved for (its mirrored twins copy it).
pub(crate) struct Active {
    pub(crate) name: String,
    pub(crate) rail: usize,
    pub(crate) x_offset: f64,
    pub(crate) hertz: Hertz,
    /// Displacement row of the wheel itself.
    pub(crate) own_row: Vec<f64>,
    /// Sum of the rows its force acts on (own + mirrored wheels).
    pub(crate) force_row: Vec<f64>,
    /// Indices into `Vehicle::contacts()` of the wheels it stands for (own first).
    pub(crate) members: Vec<usize>,
    pub(crate) wheelset_mass: f64,
}

/// Runs the vehicle over the rails.
pub fn simulate(
    vehicle: &Vehicle,
    rails: &[RailInput],
    params: &CosimParams,
) -> DynResult<(CosimOutput, CosimStats)> {
    params.validate()?;
    let sys = VehicleSystem::new(vehicle)?;
    let n = sys.n();
    let contacts = vehicle.contacts();
    let actives = build_actives(vehicle, &sys, params)?;
    let na = actives.len();
    let wheel_exc = excitations_by_active(vehicle, &actives, params)?;
    let rails_used: Vec<usize> = {
        let mut r: Vec<usize> = actives.iter().map(|a| a.rail).collect();
        r.sort_unstable();
        r.dedup();
        r
    };
    for &r in &rails_used {
        if r >= rails.len() {
            return Err(DynError::Input {
                input: format!("rail {r}"),
                what: format!(
                    "a wheel runs on rail {r} but only {} rails are given",
                    rails.len()
                ),
            });
        }
    }
    for (ri, r) in rails.iter().enumerate() {
        if !r.offset.is_finite() {
            return Err(DynError::Input {
                input: format!("rail {ri}"),
                what: "offset is not finite".into(),
            });
        }
        if let Some(p) = &r.irregularity {
            p.validate(&format!("irregularity of rail {ri}"))?;
        }
    }
    // Every wheel stays on its track model and its irregularity for the whole run.
    let x_end = params.start + params.distance;
    for a in &actives {
        let rail = &rails[a.rail];
        let (w0, w1) = (params.start + a.x_offset, x_end + a.x_offset);
        if let Some((t0, t1)) = rail.track.rail_range() {
            let (t0, t1) = (t0 + rail.offset, t1 + rail.offset);
            if w0 < t0 || w1 > t1 {
                return Err(DynError::Input {
                    input: format!("track of rail {}", a.rail),
                    what: format!(
                        "wheel '{}' runs from x = {w0:.3} to {w1:.3} m but the {} track covers [{t0:.3}, {t1:.3}] m",
                        a.name,
                        rail.track.kind()
                    ),
                });
            }
        }
        if let Some(p) = &rail.irregularity {
            let (p0, p1) = p.range();
            if w0 < p0 - 1e-9 || w1 > p1 + 1e-9 {
                return Err(DynError::Input {
                    input: format!("irregularity of rail {}", a.rail),
                    what: format!(
                        "wheel '{}' runs from x = {w0:.3} to {w1:.3} m but the profile covers [{p0:.3}, {p1:.3}] m",
                        a.name
                    ),
                });
            }
        }
    }
    for req in &params.rail_deflection_at {
        if req.rail >= rails.len() || (params.mirror_rails && req.rail != 0) {
            return Err(param(
                "rail_deflection_at",
                format!("rail {} is not simulated", req.rail),
            ));
        }
    }
    for bp in &params.body_acceleration_at {
        if bp.body >= vehicle.bodies.len() || !bp.dx.is_finite() {
            return Err(param(
                "body_acceleration_at",
                format!("body index {} invalid", bp.body),
            ));
        }
    }

    let mut states: Vec<Option<RailState>> = Vec::with_capacity(rails.len());
    for (ri, r) in rails.iter().enumerate() {
        states.push(if rails_used.contains(&ri) {
            Some(RailState::new(r.track.as_ref())?)
        } else {
            None
        });
    }
    let by_rail: Vec<Vec<usize>> = (0..rails.len())
        .map(|r| (0..na).filter(|&c| actives[c].rail == r).collect())
        .collect();

    let mut warnings = Vec::new();
    let mut critical = Vec::with_capacity(rails.len());
    for (ri, r) in rails.iter().enumerate() {
        let cs = match r.track.as_ref() {
            TrackModel::Rigid => None,
            TrackModel::Modal(m) => m.critical_speed,
            TrackModel::Fem(f) => CriticalSpeed::from_assembled(&f.assembled).ok(),
        };
        if let Some(cs) = cs {
            if rails_used.contains(&ri) && params.speed >= cs.speed {
                warnings.push(Warning::CriticalSpeed {
                    rail: ri,
                    speed: params.speed,
                    critical_speed: cs.speed,
                    seat: cs.seat,
                });
            }
        }
        critical.push(cs.map(|c| c.speed));
    }

    // Rail irregularity under wheel c with the vehicle reference at run coordinate s, plus
    // the wheel's own excitation after `travelled` m.
    let irr = |c: usize, s: f64, travelled: f64| -> f64 {
        let rail = rails[actives[c].rail]
            .irregularity
            .as_ref()
            .and_then(|p| p.at(s + actives[c].x_offset))
            .unwrap_or(0.0);
        add_excitation(rail, &wheel_exc[c], &params.wheel_excitation, travelled)
    };
    let track_x = |c: usize, s: f64| s + actives[c].x_offset - rails[actives[c].rail].offset;

    // Initial static equilibrium.
    let xs0: Vec<f64> = (0..na).map(|c| track_x(c, params.start)).collect();
    let r0: Vec<f64> = (0..na).map(|c| irr(c, params.start, 0.0)).collect();
    let mut stats = CosimStats::default();
    let (mut q, mut p) = static_equilibrium(
        vehicle,
        &sys,
        &actives,
        &by_rail,
        &mut states,
        &xs0,
        &r0,
        &mut stats,
    )?;
    let static_load: Vec<f64> = p.clone();

    // Contact frequency check (at the static state).
    let mut f_contact = 0.0f64;
    let mut worst = String::new();
    for (c, a) in actives.iter().enumerate() {
        let kh = a.hertz.linear_stiffness(p[c]);
        // The wheel's share of its wheelset (the same with mirrored wheels).
        let m_w = a.wheelset_mass / count_wheels_on(vehicle, &contacts, a) as f64;
        let m_t = states[a.rail]
            .as_ref()
            .map(|s| s.apparent_mass(xs0[c]))
            .unwrap_or(f64::INFINITY);
        let f = (kh * (1.0 / m_w + 1.0 / m_t)).sqrt() / (2.0 * std::f64::consts::PI);
        if f > f_contact {
            f_contact = f;
            worst = a.name.clone();
        }
    }
    let max_step = 1.0 / (params.steps_per_contact_period * f_contact);
    if matches!(params.kind, RunKind::Dynamic) && params.dt > max_step {
        return Err(DynError::StepTooCoarse {
            dt: params.dt,
            contact_frequency: f_contact,
            max_step,
            steps_per_period: params.steps_per_contact_period,
            wheel: worst,
        });
    }

    let mut rec = Recorder::new(vehicle, &contacts, &actives, params, static_load.clone());
    let body_rows: Vec<Vec<f64>> = params
        .body_acceleration_at
        .iter()
        .map(|bp| body_point_row(&sys, bp))
        .collect();
    let mut v = vec![0.0; n];
    let mut acc = vec![0.0; n];
    let d0: Vec<f64> = sys
        .series
        .iter()
        .map(|(row, _, _, _)| dot(row, &q))
        .collect();
    let e0 = params
        .record_energy
        .then(|| mechanical_energy(&sys, &actives, &q, &v, &d0, &p, &states));
    rec.record(0.0, params.start, &p, &states, rails, &acc, &body_rows, e0);

    match params.kind {
        RunKind::QuasiStatic { step } => {
            let n_pos = (params.distance / step).round().max(1.0) as usize;
            for k in 1..=n_pos {
                let s = params.start + params.distance * k as f64 / n_pos as f64;
                let xs: Vec<f64> = (0..na).map(|c| track_x(c, s)).collect();
                let travelled = params.distance * k as f64 / n_pos as f64;
                let r: Vec<f64> = (0..na).map(|c| irr(c, s, travelled)).collect();
                let (q1, p1) = static_equilibrium(
                    vehicle,
                    &sys,
                    &actives,
                    &by_rail,
                    &mut states,
                    &xs,
                    &r,
                    &mut stats,
                )?;
                q = q1;
                p = p1;
                stats.steps += 1;
                let t = (s - params.start) / params.speed;
                rec.contact_tracking(&p, t, s, params.contact_loss_threshold, &mut stats);
                if k % params.record_every == 0 {
                    let e = params.record_energy.then(|| {
                        let d: Vec<f64> = sys
                            .series
                            .iter()
                            .map(|(row, _, _, _)| dot(row, &q))
                            .collect();
                        mechanical_energy(&sys, &actives, &q, &v, &d, &p, &states)
                    });
                    rec.record(t, s, &p, &states, rails, &acc, &body_rows, e);
                }
            }
        }
        RunKind::Dynamic => {
            let nm = Newmark::new(params.dt, params.newmark_beta, params.newmark_gamma);
            for s in states.iter_mut().flatten() {
                s.set_step(nm)?;
            }
            let mut stepper = VehicleStepper::new(&sys, vehicle, &actives, nm)?;
            let n_steps = (params.distance / params.speed / params.dt).ceil() as usize;
            let mut d = vec![0.0; sys.series.len()];
            let mut ddot = vec![0.0; sys.series.len()];
            // Series dampers start at their static stroke (no force): d = a·q.
            for (si, (row, _, _, _)) in sys.series.iter().enumerate() {
                d[si] = dot(row, &q);
            }
            let mut w_free = vec![0.0; na];
            let mut g = vec![0.0; na * na];
            let mut g_rail = Vec::new();
            let mut wf_rail = Vec::new();
            let mut xs_rail: Vec<f64> = Vec::new();
            let mut p_rail: Vec<f64> = Vec::new();
            let mut r = vec![0.0; na];
            for k in 1..=n_steps {
                let t = k as f64 * params.dt;
                let s = params.start + params.speed * t;
                // Track predictions per rail.
                g.iter_mut().for_each(|x| *x = 0.0);
                for (ri, idx) in by_rail.iter().enumerate() {
                    if idx.is_empty() {
                        continue;
                    }
                    xs_rail.clear();
                    xs_rail.extend(idx.iter().map(|&c| track_x(c, s)));
                    let m = idx.len();
                    g_rail.resize(m * m, 0.0);
                    wf_rail.resize(m, 0.0);
                    if let Some(st) = states[ri].as_mut() {
                        st.predict(&xs_rail, &mut wf_rail, &mut g_rail)?;
                    }
                    for (a, &ca) in idx.iter().enumerate() {
                        w_free[ca] = wf_rail[a];
                        for (b, &cb) in idx.iter().enumerate() {
                            g[ca * na + cb] = g_rail[a * m + b];
                        }
                    }
                }
                for (c, rc) in r.iter_mut().enumerate() {
                    *rc = irr(c, s, params.speed * t);
                }
                let iters = stepper
                    .step(
                        &mut q, &mut v, &mut acc, &mut d, &mut ddot, &mut p, &w_free, &g, &r,
                        params,
                    )
                    .map_err(|e| match e {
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
                    })?;
                stats.newton_iterations += iters;
                stats.max_newton_iterations = stats.max_newton_iterations.max(iters);
                check_finite_state(vehicle, &sys, &q, &v, &actives, &p, t, s)?;
                for (ri, idx) in by_rail.iter().enumerate() {
                    if let Some(st) = states[ri].as_mut() {
                        p_rail.clear();
                        p_rail.extend(idx.iter().map(|&c| p[c]));
                        st.commit(&p_rail)?;
                    }
                }
                stats.steps += 1;
                rec.contact_tracking(&p, t, s, params.contact_loss_threshold, &mut stats);
                if k % params.record_every == 0 {
                    let e = params
                        .record_energy
                        .then(|| mechanical_energy(&sys, &actives, &q, &v, &d, &p, &states));
                    rec.record(t, s, &p, &states, rails, &acc, &body_rows, e);
                }
            }
        }
    }
    let sample_rate = match params.kind {
        RunKind::Dynamic => 1.0 / (params.dt * params.record_every as f64),
        RunKind::QuasiStatic { step } => params.speed / (step * params.record_every as f64),
    };
    let t_end = rec.time.last().copied().unwrap_or(0.0);
    let s_end = rec.position.last().copied().unwrap_or(params.start);
    rec.close_losses(t_end, s_end, params.contact_loss_threshold);
    let mut out = rec.finish(sample_rate, f_contact, max_step, critical, warnings);
    if params.filter_wheel_force {
        for w in &mut out.wheels {
            if w.force.len() >= 2 {
                let f = dvti_signal::en14363_wheel_force(&w.force, sample_rate).map_err(|e| {
                    DynError::Input {
                        input: format!("wheel force of '{}'", w.name),
                        what: format!("EN 14363 filter: {e}"),
                    }
                })?;
                w.filtered = Some(f);
            }
        }
    }
    Ok((out, stats))
}

/// Total mechanical energy of vehicle, contacts and tracks (J); see [`CosimOutput::energy`].
fn mechanical_energy(
    sys: &VehicleSystem,
    actives: &[Active],
    q: &[f64],
    v: &[f64],
    d: &[f64],
    p: &[f64],
    states: &[Option<RailState>],
) -> f64 {
    let n = sys.n();
    let mut e = 0.0;
    for i in 0..n {
        e += 0.5 * sys.mass[i] * v[i] * v[i] - sys.gravity[i] * q[i];
        for j in 0..n {
            e += 0.5 * q[i] * sys.stiffness[i * n + j] * q[j];
        }
    }
    for ((row, km, _, _), di) in sys.series.iter().zip(d) {
        let s = dot(row, q) - di;
        e += 0.5 * km * s * s;
    }
    for (a, pc) in actives.iter().zip(p) {
        e += 0.4 * pc * a.hertz.penetration(*pc) * a.members.len() as f64;
    }
    e + states.iter().flatten().map(|s| s.energy()).sum::<f64>()
}

/// Number of wheels of the wheelset of active contact `a` (mirrored ones included).
fn count_wheels_on(
    vehicle: &Vehicle,
    contacts: &[(usize, &crate::vehicle::Contact)],
    a: &Active,
) -> usize {
    let ws = a.members.first().map(|&m| contacts[m].0).unwrap_or(0);
    vehicle
        .bodies
        .get(ws)
        .map(|b| b.contacts.len())
        .unwrap_or(1)
        .max(1)
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn body_point_row(sys: &VehicleSystem, bp: &BodyPoint) -> Vec<f64> {
    let mut r = vec![0.0; sys.n()];
    for (i, d) in sys.dofs.iter().enumerate() {
        if d.body == bp.body {
            match d.kind {
                DofKind::Bounce => r[i] = 1.0,
                DofKind::Pitch => r[i] = bp.dx,
                DofKind::Roll => {}
            }
        }
    }
    r
}
