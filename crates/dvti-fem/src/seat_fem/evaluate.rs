//! Forward model and sensitivities for every reading.
//!
//! Linear laws (no gap, no progression): K is factorised once; unit-load solutions for the
//! load operators and adjoint solutions K⁻¹ℓ for the reading functionals give every reading
//! and every derivative. Nonlinear laws: each load case is solved by Newton's method on the
//! exact piecewise law (the active set of the gaps settles in a few steps), its tangent is
//! factorised, and adjoints are taken per reading.
//!
//! Derivatives by the adjoint: a reading r = ℓᵀu with R(u, p) = K(p)·u − f(p) = 0 has
//! dr/dp = ∂ℓ/∂p·u − λᵀ·∂R/∂p, K_t·λ = ℓ. Readings are differentiated in mm, parameters
//! in the internal coordinates of [`FemParam`].

use super::params::fill_row;
use super::{
    dof_s, FemParam, Geometry, LawState, LoadTerms, Reading, StaticModel, OPEN_GAP_TANGENT,
};
use crate::error::{FemError, FemResult};
use crate::linalg::{Banded, BandedFactor};

/// Newton iteration limit per load case.
pub(super) const MAX_NEWTON: usize = 60;

/// Most gap seats handled by low-rank updates of the linear factorisation.
const MAX_LOW_RANK: usize = 24;

/// One static load case: a wheel load on one seat, with the points read under it.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCase {
    /// Model seat of the load.
    pub load: usize,
    /// Wheel load (N).
    pub force: f64,
    /// Seat number of the load (named in errors).
    pub seat_number: i64,
    /// Indices of the points read under this load.
    pub points: Vec<usize>,
}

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

/// Evaluates models on one set of load cases and readings; keeps warm starts of the
/// nonlinear states.
#[derive(Debug, Clone)]
pub struct Evaluator {
    pub(super) cases: Vec<LoadCase>,
    /// Model seat read by each point.
    pub(super) point_read: Vec<usize>,
    pub(super) geom: Geometry,
    pub(super) warm: Vec<Option<Vec<f64>>>,
}

/// State of one solved load case.
pub(super) struct CaseState {
    /// The dof vector.
    pub u: Vec<f64>,
    /// Every seat's law at the solution.
    pub laws: Vec<LawState>,
    /// Model seat of the load.
    pub load: usize,
    /// Wheel load (N).
    pub force: f64,
}

impl CaseState {
    /// The reading of `reading` in this state, with the station's zero offset (m).
    pub fn read(&self, model: &StaticModel, reading: &Reading) -> f64 {
        let offset = model.offset_of(self.load);
        let v = reading.value(&self.u);
        if offset == 0.0 {
            v
        } else {
            v + offset
        }
    }
}

/// Distinct load operators of the cases: the operator of each, and the column of each case.
pub(super) fn distinct_loads(
    geom: &Geometry,
    model: &StaticModel,
    cases: &[LoadCase],
) -> FemResult<(Vec<LoadTerms>, Vec<usize>)> {
    let mut keys: Vec<(usize, u64)> = Vec::new();
    let mut terms = Vec::new();
    let mut col = Vec::with_capacity(cases.len());
    for case in cases {
        let key = (case.load, model.shift_of(case.load).to_bits());
        match keys.iter().position(|k| *k == key) {
            Some(c) => col.push(c),
            None => {
                col.push(keys.len());
                keys.push(key);
                terms.push(geom.load_terms(model, case.load)?);
            }
        }
    }
    Ok((terms, col))
}

impl Evaluator {
    /// An evaluator of `cases` (each point `i` of a case reads seat `point_read[i]`) with
    /// the geometry of `template` (seat layout and rail).
    pub fn new(cases: Vec<LoadCase>, point_read: Vec<usize>, template: &StaticModel) -> Evaluator {
        Evaluator {
            warm: vec![None; cases.len()],
            cases,
            point_read,
            geom: Geometry::new(template),
        }
    }

    /// The load cases.
    pub fn cases(&self) -> &[LoadCase] {
        &self.cases
    }

    /// The geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geom
    }

    /// Readings of every point, and the Jacobian for `params` when `jacobian` is set.
    pub fn evaluate(
        &mut self,
        model: &StaticModel,
        params: &[FemParam],
        jacobian: bool,
    ) -> FemResult<Evaluation> {
        model.validate()?;
        let n_pts = self.point_read.len();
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
        let mut readings: Vec<Option<Reading>> = vec![None; model.n_seats()];
        for &read in &self.point_read {
            if readings[read].is_none() {
                readings[read] = Some(Reading::new(model, &self.geom, read));
            }
        }
        if model.is_linear() {
            self.evaluate_linear(model, klin, params, jacobian, &readings, &mut out)?;
        } else if model.progressive == 0.0
            && model.gap.iter().filter(|&&g| g > 0.0).count() <= MAX_LOW_RANK
        {
            self.evaluate_low_rank(model, klin, params, jacobian, &readings, &mut out)?;
        } else {
            self.evaluate_newton(model, &klin, params, jacobian, &readings, &mut out)?;
        }
        if let Some(i) = out.predicted.iter().position(|v| !v.is_finite()) {
            return Err(FemError::NonFinite(format!(
                "simulated deflection of point {i}"
            )));
        }
        if let Some(i) = out.jacobian.iter().position(|v| !v.is_finite()) {
            return Err(FemError::NonFinite(format!(
                "sensitivity of point {} to parameter {:?}",
                i / np.max(1),
                params.get(i % np.max(1))
            )));
        }
        Ok(out)
    }

    /// Every law linear: one factorisation, unit-load solutions of every load operator and
    /// (for the Jacobian) adjoints of every reading functional, each as one multi-column
    /// solve.
    fn evaluate_linear(
        &mut self,
        model: &StaticModel,
        klin: Banded,
        params: &[FemParam],
        jacobian: bool,
        readings: &[Option<Reading>],
        out: &mut Evaluation,
    ) -> FemResult<()> {
        let n_dofs = model.n_dofs();
        let np = params.len();
        let mut k = klin;
        for (i, &b) in model.below_pad.iter().enumerate() {
            k.add(dof_s(i), dof_s(i), b);
        }
        let factor = k.factor("linear model")?;
        out.factorizations += 1;
        let (loads, load_col) = distinct_loads(&self.geom, model, &self.cases)?;
        let BaseSolves {
            unit,
            read_col,
            adjoint,
        } = base_solves(&factor, n_dofs, &loads, readings, jacobian);
        for (c, case) in self.cases.iter().enumerate() {
            let u: Vec<f64> = unit[load_col[c]].iter().map(|x| x * case.force).collect();
            let laws: Vec<LawState> = (0..model.n_seats())
                .map(|i| model.law(i, u[dof_s(i)]))
                .collect();
            let state = CaseState {
                u,
                laws,
                load: case.load,
                force: case.force,
            };
            for &pi in &case.points {
                let read = self.point_read[pi];
                let Some(reading) = readings[read].as_ref() else {
                    continue;
                };
                out.predicted[pi] = state.read(model, reading);
                if jacobian {
                    let lambda = &adjoint[read_col[read]];
                    let row = &mut out.jacobian[pi * np..(pi + 1) * np];
                    fill_row(model, &self.geom, params, &state, lambda, reading, row);
                }
            }
            self.warm[c] = None;
        }
        Ok(())
    }

    /// General nonlinear laws: Newton's method per load case, adjoints per reading with the
    /// tangent factor at the solution.
    fn evaluate_newton(
        &mut self,
        model: &StaticModel,
        klin: &Banded,
        params: &[FemParam],
        jacobian: bool,
        readings: &[Option<Reading>],
        out: &mut Evaluation,
    ) -> FemResult<()> {
        let n_dofs = model.n_dofs();
        let np = params.len();
        for c in 0..self.cases.len() {
            let (state, factor, iterations, factorizations) = self.solve_case(model, klin, c)?;
            out.newton_iterations += iterations;
            out.factorizations += factorizations;
            let case = &self.cases[c];
            let lambdas = if jacobian {
                columns(&factor, n_dofs, case.points.len(), |k, x| {
                    let read = self.point_read[case.points[k]];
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
                let read = self.point_read[pi];
                let Some(reading) = readings[read].as_ref() else {
                    continue;
                };
                out.predicted[pi] = state.read(model, reading);
                if jacobian {
                    let row = &mut out.jacobian[pi * np..(pi + 1) * np];
                    fill_row(model, &self.geom, params, &state, &lambdas[k], reading, row);
                }
            }
            self.warm[c] = Some(state.u);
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
    ) -> FemResult<(CaseState, BandedFactor, usize, usize)> {
        let case = &self.cases[c];
        let n = model.n_seats();
        let n_dofs = model.n_dofs();
        let mut f = vec![0.0; n_dofs];
        for (d, v) in self.geom.load_terms(model, case.load)? {
            f[d] += v * case.force;
        }
        let tangents = |u: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let floor = OPEN_GAP_TANGENT * model.below_pad[i];
                    model.law(i, u[dof_s(i)]).tangent.max(floor)
                })
                .collect()
        };
        let factor_of = |t: &[f64]| -> FemResult<BandedFactor> {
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
        let mut last: Option<(Vec<f64>, BandedFactor)> = None;
        // At least one step: a warm start may already be within the tolerance of a slightly
        // changed model, and derivatives by differences need the change resolved.
        while norm > tol || iterations == 0 {
            if iterations >= MAX_NEWTON {
                return Err(FemError::NewtonFailed {
                    seat: case.seat_number,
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
        let state = CaseState {
            u,
            laws,
            load: case.load,
            force: case.force,
        };
        Ok((state, factor, iterations, factorizations))
    }
}

/// The solves every evaluation starts from: the response to each distinct unit load and, for
/// a Jacobian, the adjoint of each reading (`read_col[m]` is seat m's adjoint column).
pub(super) struct BaseSolves {
    pub unit: Vec<Vec<f64>>,
    pub read_col: Vec<usize>,
    pub adjoint: Vec<Vec<f64>>,
}

/// [`BaseSolves`] for the load operators `loads` and the readings of each seat.
pub(super) fn base_solves(
    factor: &BandedFactor,
    n_dofs: usize,
    loads: &[LoadTerms],
    readings: &[Option<Reading>],
    jacobian: bool,
) -> BaseSolves {
    let unit = columns(factor, n_dofs, loads.len(), |c, x| {
        for &(d, v) in &loads[c] {
            x[d] += v;
        }
    });
    let read_seats: Vec<usize> = (0..readings.len())
        .filter(|&m| readings[m].is_some())
        .collect();
    let mut read_col = vec![usize::MAX; readings.len()];
    for (c, &m) in read_seats.iter().enumerate() {
        read_col[m] = c;
    }
    let adjoint = if jacobian {
        columns(factor, n_dofs, read_seats.len(), |c, x| {
            if let Some(r) = &readings[read_seats[c]] {
                for &(d, v) in &r.terms {
                    x[d] += v;
                }
            }
        })
    } else {
        Vec::new()
    };
    BaseSolves {
        unit,
        read_col,
        adjoint,
    }
}

/// Solves `count` columns at once; `fill(c, x)` writes column c's right-hand side into the
/// zeroed vector x. Returns the solutions column by column.
pub(super) fn columns(
    factor: &BandedFactor,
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
