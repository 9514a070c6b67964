//! Symmetric positive definite banded matrices of fixed half-bandwidth, Cholesky factorised
//! in place. The loop's track model orders its dofs seat by seat (w, θ, sleeper), which makes
//! the stiffness banded with half-bandwidth 4; O(n·bw²) work, deterministic.

use crate::error::{LoopError, LoopResult};

/// Half-bandwidth of the track model (element w_i … θ_{i+1} spans 4 dofs).
pub const BW: usize = 4;

/// A symmetric banded matrix: `a[i][d] = A[i][i + d]`, d = 0..=BW.
#[derive(Debug, Clone, PartialEq)]
pub struct Banded {
    a: Vec<[f64; BW + 1]>,
}

impl Banded {
    /// The n×n zero matrix.
    pub fn zeros(n: usize) -> Banded {
        Banded {
            a: vec![[0.0; BW + 1]; n],
        }
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.a.len()
    }

    /// Adds `v` to A[i][j] (and A[j][i]); |i − j| must be ≤ BW (checked by debug assert;
    /// out-of-band entries are a programming error of the assembly, not user data).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (lo, hi) = if i <= j { (i, j) } else { (j, i) };
        debug_assert!(hi - lo <= BW, "entry ({i}, {j}) outside the band");
        if hi - lo <= BW && hi < self.a.len() {
            self.a[lo][hi - lo] += v;
        }
    }

    /// Adds a spring of stiffness k between dofs i and j (j = None: to ground).
    pub fn spring(&mut self, i: usize, j: Option<usize>, k: f64) {
        self.add(i, i, k);
        if let Some(j) = j {
            self.add(j, j, k);
            self.add(i, j, -k);
        }
    }

    /// y = A·x.
    pub fn mul(&self, x: &[f64]) -> Vec<f64> {
        let n = self.a.len();
        let mut y = vec![0.0; n];
        for i in 0..n {
            y[i] += self.a[i][0] * x[i];
            for d in 1..=BW {
                let j = i + d;
                if j < n {
                    let v = self.a[i][d];
                    y[i] += v * x[j];
                    y[j] += v * x[i];
                }
            }
        }
        y
    }

    /// Cholesky factorisation A = L·Lᵀ (consumes the matrix). `stage` names the caller in
    /// the error when A is not positive definite.
    pub fn factor(mut self, stage: &'static str) -> LoopResult<Factor> {
        let n = self.a.len();
        // In place: after the loop a[j][d] holds L[j + d][j].
        for j in 0..n {
            let mut s = self.a[j][0];
            for k in j.saturating_sub(BW)..j {
                let l = self.a[k][j - k];
                s -= l * l;
            }
            if !(s > 0.0 && s.is_finite()) {
                return Err(LoopError::NotPositiveDefinite { stage, dof: j });
            }
            let d = s.sqrt();
            self.a[j][0] = d;
            for i in j + 1..=(j + BW).min(n.saturating_sub(1)) {
                let mut s = self.a[j][i - j];
                for k in i.saturating_sub(BW)..j {
                    s -= self.a[k][i - k] * self.a[k][j - k];
                }
                self.a[j][i - j] = s / d;
            }
        }
        Ok(Factor { l: self.a })
    }
}

/// A banded Cholesky factor; `l[j][d] = L[j + d][j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    l: Vec<[f64; BW + 1]>,
}

impl Factor {
    /// Solves A·x = b in place.
    #[allow(clippy::needless_range_loop)] // band index arithmetic
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.l.len().min(b.len());
        // Forward: L·y = b.
        for i in 0..n {
            let mut s = b[i];
            for k in i.saturating_sub(BW)..i {
                s -= self.l[k][i - k] * b[k];
            }
            b[i] = s / self.l[i][0];
        }
        // Backward: Lᵀ·x = y.
        for i in (0..n).rev() {
            let mut s = b[i];
            for d in 1..=BW {
                let k = i + d;
                if k < n {
                    s -= self.l[i][d] * b[k];
                }
            }
            b[i] = s / self.l[i][0];
        }
    }

    /// Solves A·X = B for `nrhs` right-hand sides stored interleaved: `x[i·nrhs + r]` is row
    /// i of column r (the inner loops run over the columns and vectorise).
    pub fn solve_multi(&self, x: &mut [f64], nrhs: usize) {
        let n = self.l.len();
        if nrhs == 0 || x.len() < n * nrhs {
            return;
        }
        let mut acc = vec![0.0; nrhs];
        for i in 0..n {
            acc.copy_from_slice(&x[i * nrhs..(i + 1) * nrhs]);
            for k in i.saturating_sub(BW)..i {
                let l = self.l[k][i - k];
                let xk = &x[k * nrhs..(k + 1) * nrhs];
                for (a, v) in acc.iter_mut().zip(xk) {
                    *a -= l * v;
                }
            }
            let d = 1.0 / self.l[i][0];
            for (t, a) in x[i * nrhs..(i + 1) * nrhs].iter_mut().zip(&acc) {
                *t = a * d;
            }
        }
        for i in (0..n).rev() {
            acc.copy_from_slice(&x[i * nrhs..(i + 1) * nrhs]);
            for dd in 1..=BW {
                let k = i + dd;
                if k < n {
                    let l = self.l[i][dd];
                    let xk = &x[k * nrhs..(k + 1) * nrhs];
                    for (a, v) in acc.iter_mut().zip(xk) {
                        *a -= l * v;
                    }
                }
            }
            let d = 1.0 / self.l[i][0];
            for (t, a) in x[i * nrhs..(i + 1) * nrhs].iter_mut().zip(&acc) {
                *t = a * d;
            }
        }
    }

    /// Solves A·x = b.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x);
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A banded SPD system is solved to ‖A·x − b‖∞ < 1e-12 and a non-SPD one is refused
    /// with the failing dof.
    #[test]
    fn banded_cholesky_solves_and_rejects() {
        let n = 30;
        let mut a = Banded::zeros(n);
        for i in 0..n {
            a.add(i, i, 10.0 + (i as f64).sin());
            for d in 1..=BW {
                if i + d < n {
                    a.add(i, i + d, 0.4 / d as f64 * ((i * d) as f64).cos());
                }
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let f = a.clone().factor("test").unwrap();
        let x = f.solve(&b);
        let ax = a.mul(&x);
        for i in 0..n {
            assert!((ax[i] - b[i]).abs() < 1e-12, "row {i}");
        }
        // Three interleaved right-hand sides give the single-column answers.
        let mut multi = vec![0.0; 3 * n];
        for i in 0..n {
            for r in 0..3 {
                multi[i * 3 + r] = b[i] * (r as f64 + 1.0);
            }
        }
        f.solve_multi(&mut multi, 3);
        for i in 0..n {
            for r in 0..3 {
                assert!((multi[i * 3 + r] - x[i] * (r as f64 + 1.0)).abs() < 1e-12);
            }
        }
        let mut bad = Banded::zeros(3);
        bad.add(0, 0, 1.0);
        bad.add(1, 1, -1.0);
        bad.add(2, 2, 1.0);
        assert_eq!(
            bad.factor("test"),
            Err(LoopError::NotPositiveDefinite {
                stage: "test",
                dof: 1
            })
        );
    }
}
