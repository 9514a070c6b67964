//! Banded Cholesky solve for the least-squares normal equations (parameters ordered along
//! the track make JᵀJ banded; O(n·bw²) work, deterministic).

use crate::error::{FemError, FemResult};

/// Solves A·x = b for symmetric positive definite banded A given as `a[i][d] = A[i][i + d]`
/// (d = 0..=bw), by banded Cholesky, O(n·bw²). The normal matrix is banded because the
/// parameters are ordered along the track.
pub(crate) fn banded_cholesky_solve(a: &[Vec<f64>], b: &[f64]) -> FemResult<Vec<f64>> {
    let n = b.len();
    let bw = a.first().map_or(0, |r| r.len().saturating_sub(1));
    // l[i][d] = L[i][i − d].
    let mut l = vec![vec![0.0; bw + 1]; n];
    for j in 0..n {
        let k0 = j.saturating_sub(bw);
        let mut s = a[j][0];
        for k in k0..j {
            s -= l[j][j - k] * l[j][j - k];
        }
        if !(s > 0.0 && s.is_finite()) {
            return Err(FemError::LinearAlgebra {
                stage: "least-squares step",
                what: format!("normal matrix not positive definite at parameter {j}"),
            });
        }
        let djj = s.sqrt();
        l[j][0] = djj;
        for i in j + 1..=(j + bw).min(n.saturating_sub(1)) {
            let mut s = a[j][i - j];
            for k in i.saturating_sub(bw)..j {
                s -= l[i][i - k] * l[j][j - k];
            }
            l[i][i - j] = s / djj;
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut s = b[i];
        for k in i.saturating_sub(bw)..i {
            s -= l[i][i - k] * y[k];
        }
        y[i] = s / l[i][0];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..=(i + bw).min(n - 1) {
            s -= l[k][k - i] * x[k];
        }
        x[i] = s / l[i][0];
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Banded Cholesky solves a banded SPD system: residual ‖A·x − b‖ < 1e-12·‖b‖.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn banded_cholesky_solves() {
        let (n, bw) = (40usize, 5usize);
        let mut a = vec![vec![0.0; bw + 1]; n];
        for i in 0..n {
            a[i][0] = 10.0 + (i as f64).sin();
            for d in 1..=bw {
                a[i][d] = if i + d < n {
                    0.5 / d as f64 * ((i * d) as f64).cos()
                } else {
                    0.0
                };
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).cos()).collect();
        let x = banded_cholesky_solve(&a, &b).unwrap();
        let get = |i: usize, j: usize| {
            if i <= j {
                a[i].get(j - i).copied().unwrap_or(0.0)
            } else {
                a[j].get(i - j).copied().unwrap_or(0.0)
            }
        };
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| get(i, j) * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-12, "row {i}");
        }
    }
}
