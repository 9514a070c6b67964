//! Gap seats by low-rank updates of the linear factorisation (see [`Evaluator`]).

use super::evaluate::{
    base_solves, columns, distinct_loads, BaseSolves, CaseState, Evaluation, Evaluator, MAX_NEWTON,
};
use super::params::fill_row;
use super::{dof_s, FemParam, LawState, Reading, StaticModel, OPEN_GAP_TANGENT};
use crate::error::{FemError, FemResult};
use crate::linalg::{lu_solve, Banded};

impl Evaluator {
    /// Gaps only (β = 0): the law differs from the linear spring at the gap seats G only, so
    /// with the linear model's factor K₀, its unit-load solutions u₀ and the columns
    /// Z = K₀⁻¹·E_G, a load case reduces to |G| unknowns, the sleeper deflections δ_G:
    /// u = u₀ − Z·φ(δ), φ_j = F_j(δ_j) − b_j·δ_j, solved by Newton on
    /// δ − δ₀ + G·φ(δ) = 0 (G = Z at the gap dofs). Adjoints by the Woodbury identity
    /// K_t⁻¹ = K₀⁻¹ − Z·(D⁻¹ + G)⁻¹·Zᵀ over the seats whose tangent differs (D = t − b).
    pub(super) fn evaluate_low_rank(
        &mut self,
        model: &StaticModel,
        klin: Banded,
        params: &[FemParam],
        jacobian: bool,
        readings: &[Option<Reading>],
        out: &mut Evaluation,
    ) -> FemResult<()> {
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
        let (loads, load_col) = distinct_loads(&self.geom, model, &self.cases)?;
        let BaseSolves {
            unit,
            read_col,
            adjoint,
        } = base_solves(&factor, n_dofs, &loads, readings, jacobian);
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
        for (ci, case) in self.cases.iter().enumerate() {
            let u0: Vec<f64> = unit[load_col[ci]].iter().map(|x| x * case.force).collect();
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
                    return Err(FemError::NewtonFailed {
                        seat: case.seat_number,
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
                let step = lu_solve(&jm, ng, &r).ok_or(FemError::NotPositiveDefinite {
                    stage: "reduced gap system",
                    row: dof_s(gaps[0]),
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
            let state = CaseState {
                u,
                laws,
                load: case.load,
                force: case.force,
            };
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
                let read = self.point_read[pi];
                let Some(reading) = readings[read].as_ref() else {
                    continue;
                };
                out.predicted[pi] = state.read(model, reading);
                if jacobian {
                    let mut lambda = adjoint[read_col[read]].clone();
                    if !open.is_empty() {
                        let rhs: Vec<f64> = open.iter().map(|&a| lambda[dof_s(gaps[a])]).collect();
                        let y = lu_solve(&c, open.len(), &rhs).ok_or(
                            FemError::NotPositiveDefinite {
                                stage: "gap update (Woodbury)",
                                row: dof_s(gaps[open[0]]),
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
}
