//! The wheels solved for, and the static equilibrium of vehicle and tracks.

use super::context::RunContext;
use super::{dot, Active, CosimParams, CosimStats};
use crate::contact::Hertz;
use crate::error::{param, DynError, DynResult};
use crate::track_dyn::RailState;
use crate::vehicle::{BodyKind, Vehicle, VehicleSystem};
use crate::vehicle_modes::static_wheel_loads_rigid;
use nalgebra::{DMatrix, DVector};

/// The wheels solved for: every contact, or with `mirror_rails` one wheel per wheelset on rail
/// 0 whose force also stands for its mirrored twins.
pub(crate) fn build_actives(
    vehicle: &Vehicle,
    sys: &VehicleSystem,
    params: &CosimParams,
) -> DynResult<Vec<Active>> {
    let contacts = vehicle.contacts();
    let mut actives = Vec::new();
    if params.mirror_rails {
        if vehicle.model_roll {
            return Err(param(
                "mirror_rails",
                "cannot mirror rails when roll is modelled",
            ));
        }
        for (bi, b) in vehicle.bodies.iter().enumerate() {
            if b.kind != BodyKind::Wheelset {
                continue;
            }
            let idx: Vec<usize> = (0..contacts.len())
                .filter(|&i| contacts[i].0 == bi)
                .collect();
            let own: Vec<usize> = idx
                .iter()
                .copied()
                .filter(|&i| contacts[i].1.rail == 0)
                .collect();
            if own.len() != 1 {
                return Err(DynError::Body {
                    body: b.name.clone(),
                    what: format!(
                        "mirror_rails needs exactly one wheel on rail 0 per wheelset, found {}",
                        own.len()
                    ),
                });
            }
            let o = own[0];
            let mut members = vec![o];
            members.extend(idx.iter().copied().filter(|&i| i != o));
            let mut force_row = vec![0.0; sys.n()];
            for &m in &members {
                for (f, r) in force_row.iter_mut().zip(&sys.contact_rows[m]) {
                    *f += r;
                }
            }
            actives.push(Active {
                name: contacts[o].1.name.clone(),
                rail: 0,
                x_offset: b.x,
                hertz: Hertz::new(contacts[o].1.wheel_radius, params.wheel_profile)?,
                own_row: sys.contact_rows[o].clone(),
                force_row,
                members,
                wheelset_mass: b.mass,
            });
        }
    } else {
        for (i, (bi, c)) in contacts.iter().enumerate() {
            let b = &vehicle.bodies[*bi];
            actives.push(Active {
                name: c.name.clone(),
                rail: c.rail,
                x_offset: b.x,
                hertz: Hertz::new(c.wheel_radius, params.wheel_profile)?,
                own_row: sys.contact_rows[i].clone(),
                force_row: sys.contact_rows[i].clone(),
                members: vec![i],
                wheelset_mass: b.mass,
            });
        }
    }
    Ok(actives)
}

/// Static equilibrium of vehicle + tracks at contact positions `xs` (track coordinates) with
/// irregularity `r`; also sets each track to its static state. Newton on (q, P).
pub(crate) fn static_equilibrium(
    ctx: &RunContext<'_>,
    states: &mut [Option<RailState>],
    xs: &[f64],
    r: &[f64],
    stats: &mut CosimStats,
) -> DynResult<(Vec<f64>, Vec<f64>)> {
    let gs = static_compliance(ctx, states, xs)?;
    let Start { mut q, mut p, klin } = initial_guess(ctx, &gs, r)?;
    newton(ctx, &gs, &klin, r, &mut q, &mut p, stats)?;
    for (c, a) in ctx.actives.iter().enumerate() {
        if p[c].is_nan() || p[c] <= 0.0 {
            return Err(DynError::Vehicle(format!(
                "wheel '{}' is off the rail in static equilibrium",
                a.name
            )));
        }
    }
    let at_rest = vec![0.0; ctx.sys.n()];
    check_finite_state(ctx, &q, &at_rest, &p, (0.0, 0.0))?;
    for (ri, idx) in ctx.by_rail.iter().enumerate() {
        if let Some(st) = states[ri].as_mut() {
            let xr: Vec<f64> = idx.iter().map(|&c| xs[c]).collect();
            let pr: Vec<f64> = idx.iter().map(|&c| p[c]).collect();
            st.set_static(&xr, &pr)?;
        }
    }
    Ok((q, p))
}

/// The tracks' static compliance between the wheels (row-major na × na; wheels on different
/// rails do not interact).
fn static_compliance(
    ctx: &RunContext<'_>,
    states: &mut [Option<RailState>],
    xs: &[f64],
) -> DynResult<Vec<f64>> {
    let na = ctx.na();
    let mut gs = vec![0.0; na * na];
    for (ri, idx) in ctx.by_rail.iter().enumerate() {
        if idx.is_empty() {
            continue;
        }
        let m = idx.len();
        let mut g = vec![0.0; m * m];
        let xr: Vec<f64> = idx.iter().map(|&c| xs[c]).collect();
        if let Some(st) = states[ri].as_mut() {
            st.static_compliance(&xr, &mut g)?;
        }
        for (a, &ca) in idx.iter().enumerate() {
            for (b, &cb) in idx.iter().enumerate() {
                gs[ca * na + cb] = g[a * m + b];
            }
        }
    }
    Ok(gs)
}

/// Where Newton's method starts.
struct Start {
    q: Vec<f64>,
    p: Vec<f64>,
    /// The contact stiffnesses linearised at the rigid wheel loads.
    klin: Vec<f64>,
}

/// The starting point of Newton's method: rigid-rail statics with the contact linearised at
/// the rigid wheel loads.
fn initial_guess(ctx: &RunContext<'_>, gs: &[f64], r: &[f64]) -> DynResult<Start> {
    let (vehicle, sys, actives) = (ctx.vehicle, &ctx.sys, &ctx.actives);
    let (n, na) = (sys.n(), ctx.na());
    let loads = static_wheel_loads_rigid(vehicle)?;
    let p: Vec<f64> = actives
        .iter()
        .map(|a| a.members.iter().map(|&m| loads[m]).sum::<f64>() / a.members.len() as f64)
        .collect();
    for (c, a) in actives.iter().enumerate() {
        if p[c] <= 0.0 {
            return Err(DynError::Vehicle(format!(
                "wheel '{}' carries no static load ({:.1} N)",
                a.name, p[c]
            )));
        }
    }
    let klin: Vec<f64> = actives
        .iter()
        .zip(&p)
        .map(|(a, pc)| a.hertz.linear_stiffness(*pc))
        .collect();
    let w0: Vec<f64> = (0..na)
        .map(|c| (0..na).map(|d| gs[c * na + d] * p[d]).sum())
        .collect();
    let mut kmat = DMatrix::<f64>::from_row_slice(n, n, &sys.stiffness);
    let mut rhs = DVector::<f64>::from_column_slice(&sys.gravity);
    for (c, a) in actives.iter().enumerate() {
        let target = w0[c] + r[c] + a.hertz.penetration(p[c]);
        for i in 0..n {
            for j in 0..n {
                kmat[(i, j)] += klin[c] * a.force_row[i] * a.own_row[j];
            }
            rhs[i] += a.force_row[i] * (klin[c] * target - p[c]);
        }
    }
    let q: Vec<f64> = kmat
        .lu()
        .solve(&rhs)
        .ok_or_else(|| DynError::LinearAlgebra {
            stage: "static equilibrium",
            what: "singular suspension stiffness (a body without vertical or pitch support?)"
                .into(),
        })?
        .iter()
        .copied()
        .collect();
    Ok(Start { q, p, klin })
}

/// Newton's method on (q, P) with the exact Hertz law (its tangent replaced by the
/// linearised one where the wheel has lifted, so the Jacobian stays regular).
fn newton(
    ctx: &RunContext<'_>,
    gs: &[f64],
    klin: &[f64],
    r: &[f64],
    q: &mut [f64],
    p: &mut [f64],
    stats: &mut CosimStats,
) -> DynResult<()> {
    let (sys, actives) = (&ctx.sys, &ctx.actives);
    let (n, na) = (sys.n(), ctx.na());
    let scale = p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for it in 0..100 {
        stats.static_iterations += 1;
        let mut res = DVector::<f64>::zeros(n + na);
        let mut jac = DMatrix::<f64>::zeros(n + na, n + na);
        for i in 0..n {
            let mut s = -sys.gravity[i];
            for j in 0..n {
                s += sys.stiffness[i * n + j] * q[j];
                jac[(i, j)] = sys.stiffness[i * n + j];
            }
            for (c, a) in actives.iter().enumerate() {
                s += a.force_row[i] * p[c];
                jac[(i, n + c)] = a.force_row[i];
            }
            res[i] = s;
        }
        for (c, a) in actives.iter().enumerate() {
            let w: f64 = (0..na).map(|d| gs[c * na + d] * p[d]).sum();
            let delta = dot(&a.own_row, q) - w - r[c];
            let (h, mut dh) = a.hertz.force(delta);
            if dh == 0.0 {
                dh = klin[c];
            }
            res[n + c] = p[c] - h;
            for j in 0..n {
                jac[(n + c, j)] = -dh * a.own_row[j];
            }
            for d in 0..na {
                let identity = if c == d { 1.0 } else { 0.0 };
                jac[(n + c, n + d)] = identity + dh * gs[c * na + d];
            }
        }
        let norm = res.iter().skip(n).fold(0.0f64, |m, v| m.max(v.abs()));
        let fnorm = res.iter().take(n).fold(0.0f64, |m, v| m.max(v.abs()));
        if norm < 1e-9 * scale && fnorm < 1e-9 * scale && it > 0 {
            return Ok(());
        }
        let step = jac
            .lu()
            .solve(&(-res))
            .ok_or_else(|| DynError::LinearAlgebra {
                stage: "static equilibrium",
                what: "singular Jacobian".into(),
            })?;
        for i in 0..n {
            q[i] += step[i];
        }
        for c in 0..na {
            p[c] = (p[c] + step[n + c]).max(0.0);
        }
    }
    Err(DynError::NoConvergence {
        stage: "static equilibrium",
        time: 0.0,
        position: 0.0,
        iterations: 100,
        residual: f64::NAN,
    })
}

/// Fails on a non-finite displacement, velocity or contact force, naming the body or wheel
/// and where (`at` = time s, position m).
pub(crate) fn check_finite_state(
    ctx: &RunContext<'_>,
    q: &[f64],
    v: &[f64],
    p: &[f64],
    at: (f64, f64),
) -> DynResult<()> {
    let (vehicle, sys, actives) = (ctx.vehicle, &ctx.sys, &ctx.actives);
    let (t, s) = at;
    for (i, d) in sys.dofs.iter().enumerate() {
        if !q[i].is_finite() || !v[i].is_finite() {
            return Err(DynError::NonFinite {
                stage: "vehicle time integration",
                what: format!(
                    "body '{}' {} at t = {t:.6} s, x = {s:.3} m",
                    vehicle.bodies[d.body].name,
                    d.kind.word()
                ),
            });
        }
    }
    for (c, a) in actives.iter().enumerate() {
        if !p[c].is_finite() {
            return Err(DynError::NonFinite {
                stage: "wheel–rail contact",
                what: format!("wheel '{}' force at t = {t:.6} s, x = {s:.3} m", a.name),
            });
        }
    }
    Ok(())
}
