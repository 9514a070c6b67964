//! The vehicle's Newmark step with the contact Newton iteration.

use super::{dot, Active, CosimParams};
use crate::contact::Hertz;
use crate::error::{DynError, DynResult};
use crate::track_dyn::Newmark;
use crate::vehicle::{table_force, ElementLaw, Vehicle, VehicleSystem};
use nalgebra::{DMatrix, DVector};

/// The vehicle's state during a run: displacements, velocities and accelerations of its dofs,
/// the series dampers' internal strokes and their rates, and the contact forces.
#[derive(Debug, Clone)]
pub(crate) struct VehicleState {
    pub(crate) q: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) a: Vec<f64>,
    /// Internal stroke of each series (damper-with-mounting) element.
    pub(crate) d: Vec<f64>,
    /// Its rate.
    pub(crate) ddot: Vec<f64>,
    /// Contact force of each active wheel.
    pub(crate) p: Vec<f64>,
}

impl VehicleState {
    /// At rest in the static equilibrium `q`, `p`: the series dampers start at their static
    /// stroke (no force), d = a·q.
    pub(crate) fn at_rest(sys: &VehicleSystem, q: Vec<f64>, p: Vec<f64>) -> VehicleState {
        let n = sys.n();
        let d = sys
            .series
            .iter()
            .map(|(row, _, _, _)| dot(row, &q))
            .collect();
        VehicleState {
            v: vec![0.0; n],
            a: vec![0.0; n],
            ddot: vec![0.0; sys.series.len()],
            d,
            q,
            p,
        }
    }
}

/// What the tracks predict for one step: each wheel's rail deflection without its contact
/// force (`w_free`) and the compliance between the wheels (`g`, row-major na × na).
#[derive(Debug, Clone)]
pub(crate) struct TrackPrediction {
    pub(crate) w_free: Vec<f64>,
    pub(crate) g: Vec<f64>,
}

/// The vehicle's Newmark step with the contact Newton iteration.
pub(crate) struct VehicleStepper {
    n: usize,
    na: usize,
    nm: Newmark,
    mass: Vec<f64>,
    damping: Vec<f64>,
    /// κ/(1+κ) etc. per series element: (row, k_m/(1+κ), k_m/c, κ).
    series: Vec<(Vec<f64>, f64, f64, f64)>,
    tables: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
    gravity: Vec<f64>,
    /// J_qq (without tables).
    jqq: DMatrix<f64>,
    /// S = J⁻¹·B (n × na), W = own_rowsᵀ·S (na × na).
    s_mat: DMatrix<f64>,
    w_mat: DMatrix<f64>,
    force_rows: Vec<Vec<f64>>,
    own_rows: Vec<Vec<f64>>,
    hertz: Vec<Hertz>,
    /// J_qq⁻¹ (row-major) for the linear fast path, and work buffers (no allocation per step).
    jinv: Vec<f64>,
    buf: StepBuffers,
}

/// Work arrays of one step.
#[derive(Debug, Clone, Default)]
struct StepBuffers {
    q_hat: Vec<f64>,
    v_tilde: Vec<f64>,
    tmp: Vec<f64>,
    rhs: Vec<f64>,
    q_free: Vec<f64>,
    z_free: Vec<f64>,
    pv: Vec<f64>,
    jac: Vec<f64>,
    res: Vec<f64>,
    wg: Vec<f64>,
}

/// Solves the small dense system a·x = b in place (Gaussian elimination with partial
/// pivoting; `a` row-major n×n, destroyed; `b` becomes x). False if singular.
/// A step whose Newton iteration did not converge (time and position are filled in by the
/// caller, who knows them).
fn not_converged(iterations: usize, residual: f64) -> DynError {
    DynError::NoConvergence {
        stage: "co-simulation time step",
        time: 0.0,
        position: 0.0,
        iterations,
        residual,
    }
}

impl VehicleStepper {
    pub(crate) fn new(
        sys: &VehicleSystem,
        vehicle: &Vehicle,
        actives: &[Active],
        nm: Newmark,
    ) -> DynResult<Self> {
        let n = sys.n();
        let na = actives.len();
        let h = nm.h;
        let mut jqq = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                jqq[(i, j)] = sys.stiffness[i * n + j] + nm.a1 * sys.damping[i * n + j];
            }
            jqq[(i, i)] += nm.a0 * sys.mass[i];
        }
        let mut series = Vec::new();
        for (row, km, c, _) in &sys.series {
            let kappa = h * km / (2.0 * c);
            let keff = km / (1.0 + kappa);
            for i in 0..n {
                for j in 0..n {
                    jqq[(i, j)] += keff * row[i] * row[j];
                }
            }
            series.push((row.clone(), keff, km / c, kappa));
        }
        let tables = sys
            .tables
            .iter()
            .filter_map(|(row, ei)| match &vehicle.elements[*ei].law {
                ElementLaw::DamperTable { velocity, force } => {
                    Some((row.clone(), velocity.clone(), force.clone()))
                }
                _ => None,
            })
            .collect();
        let jqq_lu = jqq.clone().lu();
        let mut b = DMatrix::<f64>::zeros(n, na);
        for (c, a) in actives.iter().enumerate() {
            for i in 0..n {
                b[(i, c)] = a.force_row[i];
            }
        }
        let s_mat = jqq_lu.solve(&b).ok_or_else(|| DynError::LinearAlgebra {
            stage: "vehicle step matrix",
            what: "singular effective vehicle matrix".into(),
        })?;
        let mut w_mat = DMatrix::<f64>::zeros(na, na);
        for (c, a) in actives.iter().enumerate() {
            for d in 0..na {
                w_mat[(c, d)] = (0..n).map(|i| a.own_row[i] * s_mat[(i, d)]).sum();
            }
        }
        let inv = jqq_lu
            .solve(&DMatrix::<f64>::identity(n, n))
            .ok_or_else(|| DynError::LinearAlgebra {
                stage: "vehicle step matrix",
                what: "singular effective vehicle matrix".into(),
            })?;
        let jinv = (0..n * n).map(|k| inv[(k / n, k % n)]).collect();
        let buf = StepBuffers {
            q_hat: vec![0.0; n],
            v_tilde: vec![0.0; n],
            tmp: vec![0.0; n],
            rhs: vec![0.0; n],
            q_free: vec![0.0; n],
            z_free: vec![0.0; na],
            pv: vec![0.0; na],
            jac: vec![0.0; na * na],
            res: vec![0.0; na],
            wg: vec![0.0; na * na],
        };
        Ok(VehicleStepper {
            jinv,
            buf,
            n,
            na,
            nm,
            mass: sys.mass.clone(),
            damping: sys.damping.clone(),
            series,
            tables,
            gravity: sys.gravity.clone(),
            jqq,
            s_mat,
            w_mat,
            force_rows: actives.iter().map(|a| a.force_row.clone()).collect(),
            own_rows: actives.iter().map(|a| a.own_row.clone()).collect(),
            hertz: actives.iter().map(|a| a.hertz).collect(),
        })
    }

    /// One step; returns Newton iterations. Updates the whole state.
    pub(crate) fn step(
        &mut self,
        st: &mut VehicleState,
        track: &TrackPrediction,
        r: &[f64],
        params: &CosimParams,
    ) -> DynResult<usize> {
        let mut b = std::mem::take(&mut self.buf);
        self.predict(&mut b, st);
        let solved = if self.tables.is_empty() {
            self.solve_linear(&mut b, st, track, r, params)
        } else {
            self.solve_with_tables(&b, st, track, r, params)
        };
        self.buf = b;
        let iters = solved?;
        self.update_series(st);
        Ok(iters)
    }

    /// Newmark predictors and the right-hand side of the linear part:
    /// J_qq·q₁ + B·P + tables(q₁) = rhs.
    fn predict(&self, b: &mut StepBuffers, st: &VehicleState) {
        let (n, nm) = (self.n, self.nm);
        for i in 0..n {
            let (uh, vt) = nm.predict(st.q[i], st.v[i], st.a[i]);
            b.q_hat[i] = uh;
            b.v_tilde[i] = vt;
            b.tmp[i] = nm.a1 * uh - vt;
        }
        for i in 0..n {
            let mut r = self.gravity[i] + self.mass[i] * nm.a0 * b.q_hat[i];
            let row = &self.damping[i * n..(i + 1) * n];
            for (c, t) in row.iter().zip(&b.tmp) {
                r += c * t;
            }
            b.rhs[i] = r;
        }
        for (si, (row, keff, _, kappa)) in self.series.iter().enumerate() {
            let alpha = (st.d[si] + 0.5 * nm.h * st.ddot[si]) / (1.0 + kappa);
            for i in 0..n {
                b.rhs[i] += row[i] * keff * (1.0 + kappa) * alpha;
            }
        }
    }

    /// The linear vehicle: condensed onto the contacts, Newton on P only:
    /// P − H(δ_free − (W + G)·P) = 0.
    fn solve_linear(
        &self,
        b: &mut StepBuffers,
        st: &mut VehicleState,
        track: &TrackPrediction,
        r: &[f64],
        params: &CosimParams,
    ) -> DynResult<usize> {
        let (n, na, nm) = (self.n, self.na, self.nm);
        let (w_free, g) = (&track.w_free, &track.g);
        for i in 0..n {
            b.q_free[i] = dot(&self.jinv[i * n..(i + 1) * n], &b.rhs);
        }
        for c in 0..na {
            b.z_free[c] = dot(&self.own_rows[c], &b.q_free);
            for e in 0..na {
                b.wg[c * na + e] = self.w_mat[(c, e)] + g[c * na + e];
            }
        }
        b.pv.copy_from_slice(&st.p);
        let mut iters = 0;
        let mut converged = false;
        let mut last = f64::INFINITY;
        for _ in 0..params.max_newton_iterations {
            iters += 1;
            let mut rn = 0.0f64;
            for c in 0..na {
                let wg = &b.wg[c * na..(c + 1) * na];
                let delta = b.z_free[c] - w_free[c] - r[c] - dot(wg, &b.pv);
                let (h, dh) = self.hertz[c].force(delta);
                b.res[c] = h - b.pv[c];
                rn = rn.max(b.res[c].abs());
                for e in 0..na {
                    b.jac[c * na + e] = dh * wg[e] + if c == e { 1.0 } else { 0.0 };
                }
            }
            last = rn;
            if !rn.is_finite() {
                break;
            }
            if rn <= params.newton_tolerance {
                converged = true;
                break;
            }
            if !dvti_fem::linalg::lu_solve_in_place(&mut b.jac, &mut b.res, na) {
                return Err(DynError::LinearAlgebra {
                    stage: "contact Newton",
                    what: "singular contact Jacobian".into(),
                });
            }
            for c in 0..na {
                b.pv[c] += b.res[c];
            }
        }
        if !converged {
            return Err(not_converged(iters, last));
        }
        st.p.copy_from_slice(&b.pv);
        for i in 0..n {
            let mut q1 = b.q_free[i];
            for c in 0..na {
                q1 -= self.s_mat[(i, c)] * b.pv[c];
            }
            let (a1, v1) = nm.correct(q1, b.q_hat[i], b.v_tilde[i]);
            st.q[i] = q1;
            st.v[i] = v1;
            st.a[i] = a1;
        }
        Ok(iters)
    }

    /// Nonlinear damper tables: full Newton on (q₁, P).
    fn solve_with_tables(
        &self,
        b: &StepBuffers,
        st: &mut VehicleState,
        track: &TrackPrediction,
        r: &[f64],
        params: &CosimParams,
    ) -> DynResult<usize> {
        let (n, na, nm) = (self.n, self.na, self.nm);
        let mut x = DVector::<f64>::zeros(n + na);
        for i in 0..n {
            x[i] = b.q_hat[i];
        }
        for c in 0..na {
            x[n + c] = st.p[c];
        }
        let mut iters = 0;
        let mut converged = false;
        let mut last = f64::INFINITY;
        for _ in 0..params.max_newton_iterations {
            iters += 1;
            let (jac, res) = self.tables_system(b, &x, track, r);
            let rn = res.rows(n, na).amax().max(res.rows(0, n).amax() * 1e-3);
            last = rn;
            if rn <= params.newton_tolerance && iters > 1 {
                converged = true;
                break;
            }
            let dx = jac
                .lu()
                .solve(&(-res))
                .ok_or_else(|| DynError::LinearAlgebra {
                    stage: "vehicle Newton",
                    what: "singular Jacobian".into(),
                })?;
            x += dx;
        }
        if !converged {
            return Err(not_converged(iters, last));
        }
        for c in 0..na {
            st.p[c] = x[n + c];
        }
        for i in 0..n {
            let (a1, v1) = nm.correct(x[i], b.q_hat[i], b.v_tilde[i]);
            st.q[i] = x[i];
            st.v[i] = v1;
            st.a[i] = a1;
        }
        Ok(iters)
    }

    /// Jacobian and residual of the (q₁, P) system with damper tables at `x`.
    fn tables_system(
        &self,
        b: &StepBuffers,
        x: &DVector<f64>,
        track: &TrackPrediction,
        r: &[f64],
    ) -> (DMatrix<f64>, DVector<f64>) {
        let (n, na, nm) = (self.n, self.na, self.nm);
        let (w_free, g) = (&track.w_free, &track.g);
        let mut jac = DMatrix::<f64>::zeros(n + na, n + na);
        let mut res = DVector::<f64>::zeros(n + na);
        let qv = x.rows(0, n);
        let jq = &self.jqq * qv;
        for i in 0..n {
            res[i] = jq[i] - b.rhs[i];
            for j in 0..n {
                jac[(i, j)] = self.jqq[(i, j)];
            }
            for c in 0..na {
                res[i] += self.force_rows[c][i] * x[n + c];
                jac[(i, n + c)] = self.force_rows[c][i];
            }
        }
        for (row, vel, force) in &self.tables {
            let q_slice: Vec<f64> = (0..n).map(|i| x[i]).collect();
            let disp = dot(row, &q_slice) - dot(row, &b.q_hat);
            let rate = dot(row, &b.v_tilde) + nm.a1 * disp;
            let (f, slope) = table_force(vel, force, rate);
            for i in 0..n {
                res[i] += row[i] * f;
                for j in 0..n {
                    jac[(i, j)] += slope * nm.a1 * row[i] * row[j];
                }
            }
        }
        for c in 0..na {
            let q_slice: Vec<f64> = (0..n).map(|i| x[i]).collect();
            let mut delta = dot(&self.own_rows[c], &q_slice) - w_free[c] - r[c];
            for e in 0..na {
                delta -= g[c * na + e] * x[n + e];
            }
            let (h, dh) = self.hertz[c].force(delta);
            res[n + c] = x[n + c] - h;
            for j in 0..n {
                jac[(n + c, j)] = -dh * self.own_rows[c][j];
            }
            jac[(n + c, n + c)] = 1.0;
            for e in 0..na {
                jac[(n + c, n + e)] += dh * g[c * na + e];
            }
        }
        (jac, res)
    }

    /// The series dampers' internal strokes at the end of the step (trapezoidal rule).
    fn update_series(&self, st: &mut VehicleState) {
        let nm = self.nm;
        for (si, (row, _, km_over_c, kappa)) in self.series.iter().enumerate() {
            let delta = dot(row, &st.q);
            let d1 = (st.d[si] + 0.5 * nm.h * st.ddot[si]) / (1.0 + kappa)
                + kappa / (1.0 + kappa) * delta;
            st.ddot[si] = km_over_c * (delta - d1);
            st.d[si] = d1;
        }
    }
}
