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
use crate::error::{DynError, DynResult};
use crate::moving_load::CriticalSpeed;
use crate::track_dyn::{RailState, TrackModel};
use crate::vehicle::{DofKind, Vehicle, VehicleSystem};

mod context;
mod excitation;
mod integrate;
mod record;
mod statics;
mod stepper;
mod types;

use context::RunContext;
use record::Recorder;
use statics::static_equilibrium;
use stepper::VehicleState;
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
    let ctx = RunContext::new(vehicle, rails, params)?;
    let mut states: Vec<Option<RailState>> = Vec::with_capacity(rails.len());
    for (ri, r) in rails.iter().enumerate() {
        states.push(if ctx.rails_used.contains(&ri) {
            Some(RailState::new(r.track.as_ref())?)
        } else {
            None
        });
    }
    let (critical, warnings) = critical_speeds(&ctx);

    // Initial static equilibrium.
    let xs0 = ctx.positions(params.start);
    let r0 = ctx.irregularities(params.start, 0.0);
    let mut stats = CosimStats::default();
    let (q, p) = static_equilibrium(&ctx, &mut states, &xs0, &r0, &mut stats)?;
    let check = contact_check(&ctx, &states, &xs0, &p)?;

    let mut rec = Recorder::new(
        vehicle,
        &vehicle.contacts(),
        &ctx.actives,
        params,
        p.clone(),
    );
    let mut st = VehicleState::at_rest(&ctx.sys, q, p);
    let e0 = params
        .record_energy
        .then(|| mechanical_energy(&ctx, &st, &states));
    rec.record((0.0, params.start), &st, &states, &ctx, e0);

    match params.kind {
        RunKind::QuasiStatic { step } => {
            integrate::quasi_static(&ctx, step, &mut states, &mut st, &mut rec, &mut stats)?
        }
        RunKind::Dynamic => integrate::dynamic(&ctx, &mut states, &mut st, &mut rec, &mut stats)?,
    }
    let sample_rate = match params.kind {
        RunKind::Dynamic => 1.0 / (params.dt * params.record_every as f64),
        RunKind::QuasiStatic { step } => params.speed / (step * params.record_every as f64),
    };
    let t_end = rec.time.last().copied().unwrap_or(0.0);
    let s_end = rec.position.last().copied().unwrap_or(params.start);
    rec.close_losses(t_end, s_end, params.contact_loss_threshold);
    let mut out = rec.finish(
        sample_rate,
        check.frequency,
        check.max_step,
        critical,
        warnings,
    );
    if params.filter_wheel_force {
        filter_wheel_forces(&mut out, sample_rate)?;
    }
    Ok((out, stats))
}

/// The critical speed of each rail's track (None for rigid track), and a warning for every
/// used rail the run reaches it on.
fn critical_speeds(ctx: &RunContext<'_>) -> (Vec<Option<f64>>, Vec<Warning>) {
    let mut warnings = Vec::new();
    let mut critical = Vec::with_capacity(ctx.rails.len());
    for (ri, r) in ctx.rails.iter().enumerate() {
        let cs = match r.track.as_ref() {
            TrackModel::Rigid => None,
            TrackModel::Modal(m) => m.critical_speed,
            TrackModel::Fem(f) => CriticalSpeed::from_assembled(&f.assembled).ok(),
        };
        if let Some(cs) = cs {
            if ctx.rails_used.contains(&ri) && ctx.params.speed >= cs.speed {
                warnings.push(Warning::CriticalSpeed {
                    rail: ri,
                    speed: ctx.params.speed,
                    critical_speed: cs.speed,
                    seat: cs.seat,
                });
            }
        }
        critical.push(cs.map(|c| c.speed));
    }
    (critical, warnings)
}

/// The highest wheel–rail contact frequency at the static state and the largest step that
/// resolves it.
struct ContactCheck {
    frequency: f64,
    max_step: f64,
}

/// Checks that the step resolves the stiffest contact (see the module documentation).
fn contact_check(
    ctx: &RunContext<'_>,
    states: &[Option<RailState>],
    xs0: &[f64],
    p: &[f64],
) -> DynResult<ContactCheck> {
    let params = ctx.params;
    let contacts = ctx.vehicle.contacts();
    let mut f_contact = 0.0f64;
    let mut worst = String::new();
    for (c, a) in ctx.actives.iter().enumerate() {
        let kh = a.hertz.linear_stiffness(p[c]);
        // The wheel's share of its wheelset (the same with mirrored wheels).
        let m_w = a.wheelset_mass / count_wheels_on(ctx.vehicle, &contacts, a) as f64;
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
    Ok(ContactCheck {
        frequency: f_contact,
        max_step,
    })
}

/// The EN 14363 low-pass of every recorded wheel force.
fn filter_wheel_forces(out: &mut CosimOutput, sample_rate: f64) -> DynResult<()> {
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
    Ok(())
}

/// Total mechanical energy of vehicle, contacts and tracks (J); see [`CosimOutput::energy`].
pub(crate) fn mechanical_energy(
    ctx: &RunContext<'_>,
    st: &VehicleState,
    states: &[Option<RailState>],
) -> f64 {
    let (sys, actives) = (&ctx.sys, &ctx.actives);
    let (q, v, d, p) = (&st.q, &st.v, &st.d, &st.p);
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

/// The displacement row of a point of a body (bounce plus dx × pitch).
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
