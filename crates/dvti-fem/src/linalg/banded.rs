//! Symmetric positive definite banded matrices of a half-bandwidth fixed at creation,
//! Cholesky factorised in place; O(n·bw²) work.

use crate::error::{FemError, FemResult};

/// A symmetric banded matrix: entry (i, i + d) for d = 0..=bw is stored at `a[i·(bw+1) + d]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Banded {
    n: usize,
    bw: usize,
    a: Vec<f64>,
}

impl Banded {
    /// The n×n zero matrix of half-bandwidth `bw`.
    pub fn zeros(n: usize, bw: usize) -> Banded {
        Banded {
            n,
            bw,
            a: vec![0.0; n * (bw + 1)],
        }
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth.
    pub fn bandwidth(&self) -> usize {
        self.bw
    }

    /// A[i][i + d] (0 outside the band or the matrix).
    pub fn get(&self, i: usize, d: usize) -> f64 {
        if d > self.bw || i + d >= self.n {
            return 0.0;
        }
        self.a[i * (self.bw + 1) + d]
    }

    /// Sets A[i][i + d] (and its mirror); ignored outside the band.
    pub fn set(&mut self, i: usize, d: usize, v: f64) {
        if d <= self.bw && i + d < self.n {
            self.a[i * (self.bw + 1) + d] = v;
        }
    }

    /// Adds `v` to A[i][j] (and A[j][i]). Entries outside the band are a programming error
    /// of the assembly, not user data: checked by a debug assertion, ignored in release.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (lo, hi) = if i <= j { (i, j) } else { (j, i) };
        debug_assert!(hi - lo <= self.bw, "entry ({i}, {j}) outside the band");
        if hi - lo <= self.bw && hi < self.n {
            self.a[lo * (self.bw + 1) + hi - lo] += v;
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
        let (n, w) = (self.n, self.bw + 1);
        let mut y = vec![0.0; n];
        for i in 0..n.min(x.len()) {
            y[i] += self.a[i * w] * x[i];
            for d in 1..w {
                let j = i + d;
                if j < n && j < x.len() {
                    let v = self.a[i * w + d];
                    y[i] += v * x[j];
                    y[j] += v * x[i];
                }
            }
        }
        y
    }

    /// Cholesky factorisation A = L·Lᵀ (consumes the matrix). `stage` names the caller in
    /// the error when A is not positive definite (the error names the failing row).
    pub fn factor(mut self, stage: &'static str) -> FemResult<BandedFactor> {
        let (n, bw, w) = (self.n, self.bw, self.bw + 1);
        // In place: afterwards a[j·w + d] holds L[j + d][j].
        for j in 0..n {
            let mut s = self.a[j * w];
            for k in j.saturating_sub(bw)..j {
                let l = self.a[k * w + j - k];
                s -= l * l;
            }
            if !(s > 0.0 && s.is_finite()) {
                return Err(FemError::NotPositiveDefinite { stage, row: j });
            }
            let d = s.sqrt();
            self.a[j * w] = d;
            for i in j + 1..=(j + bw).min(n.saturating_sub(1)) {
                let mut s = self.a[j * w + i - j];
                for k in i.saturating_sub(bw)..j {
                    s -= self.a[k * w + i - k] * self.a[k * w + j - k];
                }
                self.a[j * w + i - j] = s / d;
            }
        }
        Ok(BandedFactor { n, bw, l: self.a })
    }
}

/// A banded Cholesky factor: `l[j·(bw+1) + d] = L[j + d][j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BandedFactor {
    n: usize,
    bw: usize,
    l: Vec<f64>,
}

impl BandedFactor {
    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Solves A·x = b in place (the first n entries of b).
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let (n, bw, w) = (self.n.min(b.len()), self.bw, self.bw + 1);
        for i in 0..n {
            let mut s = b[i];
            for (k, bk) in b.iter().enumerate().take(i).skip(i.saturating_sub(bw)) {
                s -= self.l[k * w + i - k] * bk;
            }
            b[i] = s / self.l[i * w];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for d in 1..w {
                let k = i + d;
                if k < n {
                    s -= self.l[i * w + d] * b[k];
                }
            }
            b[i] = s / self.l[i * w];
        }
    }

    /// Solves A·X = B for `nrhs` right-hand sides stored interleaved: `x[i·nrhs + r]` is row
    /// i of column r (the inner loops run over the columns and vectorise).
    pub fn solve_multi(&self, x: &mut [f64], nrhs: usize) {
        let (n, bw, w) = (self.n, self.bw, self.bw + 1);
        if nrhs == 0 || x.len() < n * nrhs {
            return;
        }
        let mut acc = vec![0.0; nrhs];
        for i in 0..n {
            acc.copy_from_slice(&x[i * nrhs..(i + 1) * nrhs]);
            for k in i.saturating_sub(bw)..i {
                let l = self.l[k * w + i - k];
                let xk = &x[k * nrhs..(k + 1) * nrhs];
                for (a, v) in acc.iter_mut().zip(xk) {
                    *a -= l * v;
                }
            }
            let d = 1.0 / self.l[i * w];
            for (t, a) in x[i * nrhs..(i + 1) * nrhs].iter_mut().zip(&acc) {
                *t = a * d;
            }
        }
        for i in (0..n).rev() {
            acc.copy_from_slice(&x[i * nrhs..(i + 1) * nrhs]);
            for dd in 1..w {
                let k = i + dd;
                if k < n {
                    let l = self.l[i * w + dd];
                    let xk = &x[k * nrhs..(k + 1) * nrhs];
                    for (a, v) in acc.iter_mut().zip(xk) {
                        *a -= l * v;
                    }
                }
            }
            let d = 1.0 / self.l[i * w];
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

    /// Banded SPD systems of several bandwidths are solved to ‖A·x − b‖∞ < 1e-12, the
    /// interleaved multi-column solve gives the single-column answers, and a non-SPD matrix
    /// is refused with the failing row.
    #[test]
    fn banded_cholesky_solves_and_rejects() {
        let n = 40;
        for bw in [1usize, 4, 5] {
            let mut a = Banded::zeros(n, bw);
            for i in 0..n {
                a.add(i, i, 10.0 + (i as f64).sin());
                for d in 1..=bw {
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
                assert!((ax[i] - b[i]).abs() < 1e-12, "bw {bw} row {i}");
            }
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
        }
        let mut bad = Banded::zeros(3, 4);
        bad.add(0, 0, 1.0);
        bad.add(1, 1, -1.0);
        bad.add(2, 2, 1.0);
        assert_eq!(
            bad.factor("test"),
            Err(FemError::NotPositiveDefinite {
                stage: "test",
                row: 1
            })
        );
    }
}
