//! Forward model and sensitivities for every measured point.
//!
//! Linear laws (no gap, no progression): K is factorised once; unit-load solutions for the
//! loaded seats and adjoint solutions K⁻¹ℓ for the reading functionals give every reading and
//! every derivative. Nonlinear laws: each load case is solved by Newton's method on the
//! exact piecewise law (the active set of the gaps settles in a few steps), its tangent is
//! factorised, and adjoints are taken per reading.
//!
//! Derivatives by the adjoint: a reading r = ℓᵀu with R(u, p) = 0 has
//! dr/dp = ∂ℓ/∂p·u − λᵀ·∂R/∂p, K_t·λ = ℓ. Readings are in mm, parameters in the internal
//! coordinates of [`ParamKind`].

use crate::banded::{Banded, Factor};
use crate::dense::lu_solve;
use crate::error::{LoopError, LoopResult};
use crate::measured::Prepared;
use crate::model::{dof_s, dof_w, Geometry, LawState, Reading, StaticModel, OPEN_GAP_TANGENT};
use crate::params::ParamKind;

/// Newton iteration limit per load case.
const MAX_NEWTON: usize = 60;

/// Most gap seats handled by low-rank updates of the linear factorisation.
const MAX_LOW_RANK: usize = 24;

/// Result of one evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Simulated reading of every point (m).
    pub predicted: Vec<f64>,
    /// Jacobian (points × params, row-major), mm per internal unit; empty if not requested.
    pub jacobian: Vec<f64>,
    /// Number of parameters (columns of `jacobian`).
    pub n_params: usize,
    /// Newton iterations over all load cases.
    pub newton_iterations: usize,
    /// Numeric factorisations.
    pub factorizations: usize,
}

/// Evaluates models on one prepared data set; keeps warm starts of the nonlinear states.
#[derive(Debug, Clone)]
pub struct Evaluator<'a> {
    prep: &'a Prepared,
    geom: Geometry,
    warm: Vec<Option<Vec<f64>>>,
}

/// State of one solved load case.
struct CaseState {
    u: Vec<f64>,
    laws: Vec<LawState>,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `prep` with the geometry of `template` (seat layout and rail).
    pub fn new(prep: &'a Prepared, template: &StaticModel) -> Evaluator<'a> {
        Evaluator {
            prep,
            geom: Geometry::new(template),
            warm: vec![None; prep.cases.len()],
        }
    }

    /// The prepared data.
    pub fn prepared(&self) -> &Prepared {
        self.prep
    }

    /// The geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geom
    }

    /// Readings of every point, and the Jacobian for `params` when `jacobian` is set.
    pub fn evaluate(
        &mut self,
        model: &StaticModel,
        params: &[ParamKind],
        jacobian: bool,
    ) -> LoopResult<Evaluation> {
        model.validate()?;
        let n_pts = self.prep.points.len();
        let np = params.len();
        let mut out = Evaluation {
            predicted: vec![0.0; n_pts],
            jacobian: if jacobian {
                vec![0.0; n_pts * np]
            } else {
                Vec::new()
            },
            n_params: np,
            newton_iterations: 0,
            factorizations: 0,
        };
        let klin = self.geom.linear_part(model);
        let n_dofs = model.n_dofs();
        let mut readings: Vec<Option<Reading>> = vec![None; model.n_seats()];
        for p in &self.prep.points {
            if readings[p.read].is_none() {
                readings[p.read] = Some(Reading::new(model, &self.geom, p.read));
            }
        }
        if model.is_linear() {
            let mut k = klin;
            for (i, &b) in model.below_pad.iter().enumerate() {
                k.add(dof_s(i), dof_s(i), b);
            }
            let factor = k.factor("linear model")?;
            out.factorizations += 1;
            // Unit-load solutions of every loaded seat and (for the Jacobian) adjoints of
            // every reading functional, each as one multi-column solve.
            let mut load_col = vec![usize::MAX; model.n_seats()];
            let mut loads = Vec::new();
            for case in &self.prep.cases {
                if load_col[case.load] == usize::MAX {
                    load_col[case.load] = loads.len();
                    loads.push(case.load);
                }
            }
            let unit = columns(&factor, n_dofs, loads.len(), |c, x| {
                x[dof_w(loads[c])] = 1.0;
            });
            let read_seats: Vec<usize> = (0..model.n_seats())
                .filter(|&m| readings[m].is_some())
                .collect();
            let mut read_col = vec![usize::MAX; model.n_seats()];
            for (c, &m) in read_seats.iter().enumerate() {
                read_col[m] = c;
            }
            let adjoint = if jacobian {
                columns(&factor, n_dofs, read_seats.len(), |c, x| {
                    if let Some(r) = &readings[read_seats[c]] {
                        for &(d, v) in &r.terms {
                            x[d] += v;
                        }
                    }
                })
            } else {
                Vec::new()
            };
            for (c, case) in self.prep.cases.iter().enumerate() {
                let u: Vec<f64> = unit[load_col[case.load]]
                    .iter()
                    .map(|x| x * case.force)
                    .collect();
                let laws: Vec<LawState> = (0..model.n_seats())
                    .map(|i| model.law(i, u[dof_s(i)]))
                    .collect();
                let state = CaseState { u, laws };
                for &pi in &case.points {
                    let read = self.prep.points[pi].read;
                    let Some(reading) = readings[read].as_ref() else {
                        continue;
                    };
                    out.predicted[pi] = reading.value(&state.u);
                    if jacobian {
                        let lambda = &adjoint[read_col[read]];
                        let row = &mut out.jacobian[pi * np..(pi + 1) * np];
                        fill_row(model, &self.geom, params, &state, lambda, reading, row);
                    }
                }
                self.warm[c] = None;
            }
        } else if model.progressive == 0.0
            && model.gap.iter().filter(|&&g| g > 0.0).count() <= MAX_LOW_RANK
        {
            self.evaluate_low_rank(model, klin, params, jacobian, &readings, &mut out)?;
        } else {
            for (c, case) in self.prep.cases.iter().enumerate() {
                let (state, factor, iterations, factorizations) =
                    self.solve_case(model, &klin, c)?;
                out.newton_iterations += iterations;
                out.factorizations += factorizations;
                let lambdas = if jacobian {
                    columns(&factor, n_dofs, case.points.len(), |k, x| {
                        let read = self.prep.points[case.points[k]].read;
                        if let Some(r) = &readings[read] {
                            for &(d, v) in &r.terms {
                                x[d] += v;
                            }
                        }
                    })
                } else {
                    Vec::new()
                };
                for (k, &pi) in case.points.iter().enumerate() {
                    let read = self.prep.points[pi].read;
                    let Some(reading) = readings[read].as_ref() else {
                        continue;
                    };
                    out.predicted[pi] = reading.value(&state.u);
                    if jacobian {
                        let row = &mut out.jacobian[pi * np..(pi + 1) * np];
                        fill_row(model, &self.geom, params, &state, &lambdas[k], reading, row);
                    }
                }
                self.warm[c] = Some(state.u);
            }
        }
        if let Some(i) = out.predicted.iter().position(|v| !v.is_finite()) {
            return Err(LoopError::NonFinite(format!(
                "simulated deflection of point {i}"
            )));
        }
        if let Some(i) = out.jacobian.iter().position(|v| !v.is_finite()) {
            return Err(LoopError::NonFinite(format!(
                "sensitivity of point {} to parameter {:?}",
                i / np.max(1),
                params.get(i % np.max(1))
            )));
        }
        Ok(out)
    }

    /// Gaps only (β = 0): the law differs from the linear spring at the gap seats G only, so
    /// with the linear model's factor K₀, its unit-load solutions u₀ and the columns
    /// Z = K₀⁻¹·E_G, a load case reduces to |G| unknowns, the sleeper deflections δ_G:
    /// u = u₀ − Z·φ(δ), φ_j = F_j(δ_j) − b_j·δ_j, solved by Newton on
    /// δ − δ₀ + G·φ(δ) = 0 (G = Z at the gap dofs). Adjoints by the Woodbury identity
    /// K_t⁻¹ = K₀⁻¹ − Z·(D⁻¹ + G)⁻¹·Zᵀ over the seats whose tangent differs (D = t − b).
    fn evaluate_low_rank(
        &mut self,
        model: &StaticModel,
        klin: Banded,
        params: &[ParamKind],
        jacobian: bool,
        readings: &[Option<Reading>],
        out: &mut Evaluation,
    ) -> LoopResult<()> {
        let n = model.n_seats();
        let n_dofs = model.n_dofs();
        let np = params.len();
        let gaps: Vec<usize> = (0..n).filter(|&j| model.gap[j] > 0.0).collect();
        let ng = gaps.len();
        let mut k0 = klin;
        for (i, &b) in model.below_pad.iter().enumerate() {
            k0.add(dof_s(i), dof_s(i), b);
        }
        let factor = k0.factor("linear part of a gap model")?;
        out.factorizations += 1;
        let z = columns(&factor, n_dofs, ng, |c, x| x[dof_s(gaps[c])] = 1.0);
        // g[a][b] = Z_b at the sleeper dof of gap a.
        let g: Vec<Vec<f64>> = gaps
            .iter()
            .map(|&ja| (0..ng).map(|b| z[b][dof_s(ja)]).collect())
            .collect();
        let mut load_col = vec![usize::MAX; n];
        let mut loads = Vec::new();
        for case in &self.prep.cases {
            if load_col[case.load] == usize::MAX {
                load_col[case.load] = loads.len();
                loads.push(case.load);
            }
        }
        let unit = columns(&factor, n_dofs, loads.len(), |c, x| {
            x[dof_w(loads[c])] = 1.0
        });
        let read_seats: Vec<usize> = (0..n).filter(|&m| readings[m].is_some()).collect();
        let mut read_col = vec![usize::MAX; n];
        for (c, &m) in read_seats.iter().enumerate() {
            read_col[m] = c;
        }
        let adjoint = if jacobian {
            columns(&factor, n_dofs, read_seats.len(), |c, x| {
                if let Some(r) = &readings[read_seats[c]] {
                    for &(d, v) in &r.terms {
                        x[d] += v;
                    }
                }
            })
        } else {
            Vec::new()
        };
        // Residual of the reduced system and φ at δ.
        let reduced = |delta: &[f64], delta0: &[f64]| -> (Vec<f64>, Vec<f64>, f64) {
            let phi: Vec<f64> = (0..ng)
                .map(|a| {
                    let j = gaps[a];
                    model.law(j, delta[a]).force - model.below_pad[j] * delta[a]
                })
                .collect();
            let mut norm = 0.0f64;
            let r: Vec<f64> = (0..ng)
                .map(|a| {
                    let v = delta[a] - delta0[a] + (0..ng).map(|b| g[a][b] * phi[b]).sum::<f64>();
                    norm = norm.max(v.abs());
                    v
                })
                .collect();
            (r, phi, norm)
        };
        for (ci, case) in self.prep.cases.iter().enumerate() {
            let u0: Vec<f64> = unit[load_col[case.load]]
                .iter()
                .map(|x| x * case.force)
                .collect();
            let delta0: Vec<f64> = gaps.iter().map(|&j| u0[dof_s(j)]).collect();
            let mut delta: Vec<f64> = match &self.warm[ci] {
                Some(w) if w.len() == n_dofs => gaps.iter().map(|&j| w[dof_s(j)]).collect(),
                _ => delta0.clone(),
            };
            let scale = delta0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let tol = 1e-13 * scale.max(1e-6);
            let (mut r, mut phi, mut norm) = reduced(&delta, &delta0);
            let mut iterations = 0;
            while norm > tol || iterations == 0 {
                if iterations >= MAX_NEWTON {
                    return Err(LoopError::NewtonFailed {
                        seat: case.loaded_seat,
                        force_kn: case.force * 1e-3,
                        iterations,
                        residual: norm,
                    });
                }
                iterations += 1;
                // Jacobian I + G·diag(φ'), φ' = t − b.
                let dphi: Vec<f64> = (0..ng)
                    .map(|a| {
                        let j = gaps[a];
                        model.law(j, delta[a]).tangent - model.below_pad[j]
                    })
                    .collect();
                let mut jm = vec![0.0; ng * ng];
                for a in 0..ng {
                    for b in 0..ng {
                        jm[a * ng + b] = g[a][b] * dphi[b] + if a == b { 1.0 } else { 0.0 };
                    }
                }
                let step = lu_solve(&jm, ng, &r).ok_or(LoopError::NotPositiveDefinite {
                    stage: "reduced gap system",
                    dof: dof_s(gaps[0]),
                })?;
                let mut t = 1.0;
                loop {
                    let trial: Vec<f64> = delta.iter().zip(&step).map(|(d, s)| d - t * s).collect();
                    let (rt, pt, nt) = reduced(&trial, &delta0);
                    if nt < norm || nt <= tol || t < 1e-6 {
                        delta = trial;
                        r = rt;
                        phi = pt;
                        norm = nt;
                        break;
                    }
                    t *= 0.5;
                }
            }
            out.newton_iterations += iterations;
            let mut u = u0;
            for (a, za) in z.iter().enumerate() {
                if phi[a] != 0.0 {
                    for (ui, zi) in u.iter_mut().zip(za) {
                        *ui -= phi[a] * zi;
                    }
                }
            }
            let laws: Vec<LawState> = (0..n).map(|i| model.law(i, u[dof_s(i)])).collect();
            let state = CaseState { u, laws };
            // Seats whose tangent differs from b, with the Woodbury matrix C = D⁻¹ + G.
            let (open, c) = if jacobian {
                let open: Vec<usize> = (0..ng)
                    .filter(|&a| state.laws[gaps[a]].tangent != model.below_pad[gaps[a]])
                    .collect();
                let m = open.len();
                let mut c = vec![0.0; m * m];
                for (p, &a) in open.iter().enumerate() {
                    let j = gaps[a];
                    let t = state.laws[j]
                        .tangent
                        .max(OPEN_GAP_TANGENT * model.below_pad[j]);
                    for (q, &b) in open.iter().enumerate() {
                        c[p * m + q] = g[a][b];
                    }
                    c[p * m + p] += 1.0 / (t - model.below_pad[j]);
                }
                (open, c)
            } else {
                (Vec::new(), Vec::new())
            };
            for &pi in &case.points {
                let read = self.prep.points[pi].read;
                let Some(reading) = readings[read].as_ref() else {
                    continue;
                };
                out.predicted[pi] = reading.value(&state.u);
                if jacobian {
                    let mut lambda = adjoint[read_col[read]].clone();
                    if !open.is_empty() {
                        let rhs: Vec<f64> = open.iter().map(|&a| lambda[dof_s(gaps[a])]).collect();
                        let y = lu_solve(&c, open.len(), &rhs).ok_or(
                            LoopError::NotPositiveDefinite {
                                stage: "gap update (Woodbury)",
                                dof: dof_s(gaps[open[0]]),
                            },
                        )?;
                        for (&a, ya) in open.iter().zip(&y) {
                            for (li, zi) in lambda.iter_mut().zip(&z[a]) {
                                *li -= ya * zi;
                            }
                        }
                    }
                    let row = &mut out.jacobian[pi * np..(pi + 1) * np];
                    fill_row(model, &self.geom, params, &state, &lambda, reading, row);
                }
            }
            self.warm[ci] = Some(state.u);
        }
        Ok(())
    }

    /// Newton's method on one nonlinear load case; returns the state, the tangent factor at
    /// the solution, the iteration count and the factorisations done. The factor of the
    /// last step is reused when the tangent has not changed (a gap law is piecewise linear:
    /// once the active set has settled the tangent is exact).
    fn solve_case(
        &self,
        model: &StaticModel,
        klin: &Banded,
        c: usize,
    ) -> LoopResult<(CaseState, Factor, usize, usize)> {
        let case = &self.prep.cases[c];
        let n = model.n_seats();
        let n_dofs = model.n_dofs();
        let mut f = vec![0.0; n_dofs];
        f[dof_w(case.load)] = case.force;
        let tangents = |u: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let floor = OPEN_GAP_TANGENT * model.below_pad[i];
                    model.law(i, u[dof_s(i)]).tangent.max(floor)
                })
                .collect()
        };
        let factor_of = |t: &[f64]| -> LoopResult<Factor> {
            let mut k = klin.clone();
            for (i, &v) in t.iter().enumerate() {
                k.add(dof_s(i), dof_s(i), v);
            }
            k.factor("nonlinear load case")
        };
        let residual = |u: &[f64]| -> (Vec<f64>, f64) {
            let mut r = klin.mul(u);
            for i in 0..n {
                r[dof_s(i)] += model.law(i, u[dof_s(i)]).force;
            }
            let mut norm = 0.0f64;
            for (ri, fi) in r.iter_mut().zip(&f) {
                *ri -= fi;
                norm = norm.max(ri.abs());
            }
            (r, norm)
        };
        let mut u = match &self.warm[c] {
            Some(w) if w.len() == n_dofs => w.clone(),
            _ => vec![0.0; n_dofs],
        };
        let tol = 1e-12 * case.force.abs().max(1.0);
        let (mut r, mut norm) = residual(&u);
        let mut iterations = 0;
        let mut factorizations = 0;
        let mut last: Option<(Vec<f64>, Factor)> = None;
        // At least one step: a warm start may already be within the tolerance of a slightly
        // changed model, and derivatives by differences need the change resolved.
        while norm > tol || iterations == 0 {
            if iterations >= MAX_NEWTON {
                return Err(LoopError::NewtonFailed {
                    seat: case.loaded_seat,
                    force_kn: case.force * 1e-3,
                    iterations,
                    residual: norm,
                });
            }
            iterations += 1;
            let t = tangents(&u);
            let factor = match last.take() {
                Some((lt, lf)) if lt == t => lf,
                _ => {
                    factorizations += 1;
                    factor_of(&t)?
                }
            };
            let mut du = r.clone();
            factor.solve_in_place(&mut du);
            last = Some((t, factor));
            // Backtracking on the residual norm (kinks of the gap law can overshoot).
            let mut step = 1.0;
            loop {
                let trial: Vec<f64> = u.iter().zip(&du).map(|(a, d)| a - step * d).collect();
                let (rt, nt) = residual(&trial);
                if nt < norm || nt <= tol || step < 1e-6 {
                    u = trial;
                    r = rt;
                    norm = nt;
                    break;
                }
                step *= 0.5;
            }
        }
        let t = tangents(&u);
        let factor = match last {
            Some((lt, lf)) if lt == t => lf,
            _ => {
                factorizations += 1;
                factor_of(&t)?
            }
        };
        let laws = (0..n).map(|i| model.law(i, u[dof_s(i)])).collect();
        Ok((CaseState { u, laws }, factor, iterations, factorizations))
    }
}

/// Solves `count` columns at once; `fill(c, x)` writes column c's right-hand side into the
/// zeroed vector x. Returns the solutions column by column.
fn columns(
    factor: &Factor,
    n_dofs: usize,
    count: usize,
    mut fill: impl FnMut(usize, &mut [f64]),
) -> Vec<Vec<f64>> {
    if count == 0 {
        return Vec::new();
    }
    let mut block = vec![0.0; n_dofs * count];
    let mut col = vec![0.0; n_dofs];
    for c in 0..count {
        col.iter_mut().for_each(|v| *v = 0.0);
        fill(c, &mut col);
        for (i, v) in col.iter().enumerate() {
            block[i * count + c] = *v;
        }
    }
    factor.solve_multi(&mut block, count);
    (0..count)
        .map(|c| (0..n_dofs).map(|i| block[i * count + c]).collect())
        .collect()
}

/// Derivatives of one reading (mm) with respect to every parameter.
fn fill_row(
    model: &StaticModel,
    geom: &Geometry,
    params: &[ParamKind],
    state: &CaseState,
    lambda: &[f64],
    reading: &Reading,
    row: &mut [f64],
) {
    let u = &state.u;
    for (slot, kind) in row.iter_mut().zip(params) {
        *slot = match *kind {
            ParamKind::SeatLnStiffness(j) => -1e3 * lambda[dof_s(j)] * state.laws[j].force,
            ParamKind::BlockLnStiffness { first, last } => {
                -1e3 * (first..=last.min(model.n_seats() - 1))
                    .map(|j| lambda[dof_s(j)] * state.laws[j].force)
                    .sum::<f64>()
            }
            ParamKind::GapMm(j) => -lambda[dof_s(j)] * state.laws[j].d_gap,
            ParamKind::Progressive => {
                -1e3 * state
                    .laws
                    .iter()
                    .enumerate()
                    .map(|(j, l)| lambda[dof_s(j)] * l.d_beta)
                    .sum::<f64>()
            }
            ParamKind::ShearLn => {
                let mut s = 0.0;
                for i in 0..model.n_seats().saturating_sub(1) {
                    let (a, b) = (dof_s(i), dof_s(i + 1));
                    s += (u[a] - u[b]) * (lambda[a] - lambda[b]);
                }
                -1e3 * model.shear * s
            }
            ParamKind::EiLn => {
                let mut s = 0.0;
                for (e, ke) in geom.bay_stiffness.iter().enumerate() {
                    let d = Geometry::bay_dofs(e);
                    for a in 0..4 {
                        let mut kv = 0.0;
                        for b in 0..4 {
                            kv += ke[a][b] * u[d[b]];
                        }
                        s += lambda[d[a]] * kv;
                    }
                }
                -1e3 * model.ei_factor * s
            }
            ParamKind::InstrumentWeight => match &reading.foot {
                Some((p, n, _)) => {
                    let d = Geometry::bay_dofs(p.bay);
                    -1e3 * (0..4).map(|a| n[a] * u[d[a]]).sum::<f64>()
                }
                None => 0.0,
            },
            ParamKind::InstrumentDistance => match (&reading.foot, &model.instrument) {
                (Some((p, _, s)), Some(ins)) => {
                    let d = Geometry::bay_dofs(p.bay);
                    -1e3 * ins.weight * ins.direction * (0..4).map(|a| s[a] * u[d[a]]).sum::<f64>()
                }
                _ => 0.0,
            },
        };
    }
}
