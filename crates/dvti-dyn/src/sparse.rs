//! Small sparse helpers over faer's CSC matrices: plain column access, sub-matrix extraction,
//! products with dense vectors, sparse Cholesky, and the banded static flexibility of the
//! rail (entries of K⁻¹ between rail dofs closer than a declared distance).

use crate::error::{DynError, DynResult};
use dvti_fem::{Assembled, BeamElement, DofMap};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Llt;

use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

/// A plain CSC copy of a square sparse matrix (full storage).
#[derive(Debug, Clone)]
pub(crate) struct Csc {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub val: Vec<f64>,
}

impl Csc {
    /// Copies a faer matrix; errors on a non-square matrix or a non-finite entry.
    pub fn from_faer(m: &SparseColMat<usize, f64>, what: &str) -> DynResult<Csc> {
        let n = m.ncols();
        if m.nrows() != n {
            return Err(DynError::Track(format!(
                "{what} is {}×{}, not square",
                m.nrows(),
                n
            )));
        }
        let sym = m.symbolic();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut val = Vec::new();
        col_ptr.push(0);
        for j in 0..n {
            let rows = sym.row_idx_of_col_raw(j);
            let vals = m.val_of_col(j);
            for (&i, &v) in rows.iter().zip(vals) {
                if !v.is_finite() {
                    return Err(DynError::NonFinite {
                        stage: "track matrices",
                        what: format!("{what} entry ({i}, {j})"),
                    });
                }
                row_idx.push(i);
                val.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        Ok(Csc {
            n,
            col_ptr,
            row_idx,
            val,
        })
    }

    /// Entries of column j as (row, value).
    #[inline]
    pub fn col(&self, j: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.col_ptr[j]..self.col_ptr[j + 1];
        self.row_idx[r.clone()]
            .iter()
            .copied()
            .zip(self.val[r].iter().copied())
    }

    /// y = A·x (full storage, so no symmetry assumption).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (j, &xj) in x.iter().enumerate().take(self.n) {
            if xj != 0.0 {
                for (i, v) in self.col(j) {
                    y[i] += v * xj;
                }
            }
        }
    }

    /// The sub-matrix A[rows, cols] as a faer matrix; `pos[i]` = position of global row i in
    /// `rows` (usize::MAX when absent).
    pub fn sub_faer(
        &self,
        row_pos: &[usize],
        n_rows: usize,
        cols: &[usize],
    ) -> DynResult<SparseColMat<usize, f64>> {
        let mut t = Vec::new();
        for (cj, &j) in cols.iter().enumerate() {
            for (i, v) in self.col(j) {
                let ri = row_pos[i];
                if ri != usize::MAX {
                    t.push(Triplet::new(ri, cj, v));
                }
            }
        }
        SparseColMat::try_new_from_triplets(n_rows, cols.len(), &t).map_err(|e| {
            DynError::LinearAlgebra {
                stage: "sub-matrix extraction",
                what: format!("{e:?}"),
            }
        })
    }

    /// a·A + b·B + c·C as a faer matrix (same dimension).
    pub fn combine(
        terms: &[(f64, &Csc)],
        stage: &'static str,
    ) -> DynResult<SparseColMat<usize, f64>> {
        let n = terms.first().map(|t| t.1.n).unwrap_or(0);
        let mut t = Vec::new();
        for (s, m) in terms {
            if *s == 0.0 {
                continue;
            }
            for j in 0..m.n {
                for (i, v) in m.col(j) {
                    t.push(Triplet::new(i, j, s * v));
                }
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).map_err(|e| DynError::LinearAlgebra {
            stage,
            what: format!("{e:?}"),
        })
    }
}

/// Sparse Cholesky factor with an error naming the stage.
pub(crate) fn cholesky(
    m: &SparseColMat<usize, f64>,
    stage: &'static str,
) -> DynResult<Llt<usize, f64>> {
    m.sp_cholesky(Side::Lower)
        .map_err(|e| DynError::LinearAlgebra {
            stage,
            what: format!("{e:?} (matrix not positive definite: a seat without support?)"),
        })
}

/// Solves in place for a plain vector.
pub(crate) fn solve_vec(llt: &Llt<usize, f64>, b: &mut [f64]) {
    let mut rhs = Mat::<f64>::from_fn(b.len(), 1, |i, _| b[i]);
    llt.solve_in_place(rhs.as_mut());
    for (i, v) in b.iter_mut().enumerate() {
        *v = rhs[(i, 0)];
    }
}

/// Where a point x lies on the rail: element, the element's 4 dofs and shape values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RailPoint {
    pub element: usize,
    pub nodes: [usize; 2],
    /// Shape function values for [w₁, θ₁, w₂, θ₂].
    pub n: [f64; 4],
}

/// Rail geometry needed to interpolate: node positions and elements.
#[derive(Debug, Clone)]
pub(crate) struct RailGeometry {
    pub node_x: Vec<f64>,
    pub elements: Vec<BeamElement>,
}

impl RailGeometry {
    pub fn from_assembled(a: &Assembled) -> RailGeometry {
        RailGeometry {
            node_x: a.dofs.node_x.clone(),
            elements: a.elements.clone(),
        }
    }

    /// First and last rail node positions (m).
    pub fn range(&self) -> (f64, f64) {
        (
            self.node_x.first().copied().unwrap_or(0.0),
            self.node_x.last().copied().unwrap_or(0.0),
        )
    }

    /// Locates x on the rail (None outside).
    pub fn locate(&self, x: f64) -> Option<RailPoint> {
        let (first, last) = self.range();
        if !x.is_finite() || x < first || x > last || self.node_x.len() < 2 {
            return None;
        }
        let upper = self.node_x.partition_point(|&n| n <= x);
        let e = upper.saturating_sub(1).min(self.node_x.len() - 2);
        let (x0, x1) = (self.node_x[e], self.node_x[e + 1]);
        let xi = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        let n = self.elements.get(e)?.shape(xi);
        Some(RailPoint {
            element: e,
            nodes: [e, e + 1],
            n,
        })
    }
}

/// Entries of the inverse of a sparse SPD matrix between rail dofs (w and θ of every rail
/// node) whose nodes are at most `band` metres apart. Stored per node i as the 2×2 blocks
/// with nodes lo[i]..=hi[i]. Entries between farther nodes are taken as zero: the static
/// flexibility of a supported rail decays exponentially, so the band (declared) bounds the
/// error.
#[derive(Debug, Clone)]
pub(crate) struct BandedFlex {
    lo: Vec<usize>,
    hi: Vec<usize>,
    offset: Vec<usize>,
    /// For node i, block k (node lo+k): [ww, wθ, θw, θθ] = F[(i,a),(lo+k,b)].
    blocks: Vec<[f64; 4]>,
}

impl BandedFlex {
    /// Computes the band of A⁻¹ (A = `k`, SPD, the track's K or Newmark effective matrix)
    /// by local solves: for a block of rail nodes, the sub-problem of every dof within
    /// 1.5·band of the block (rail nodes and their seats' sleeper/ballast dofs), clamped
    /// beyond. The clamp perturbs entries within the band by ≈ e^{−2β·band}·(relative), far
    /// below rounding for the automatic band 16/β.
    pub fn new(k: &Csc, dofs: &DofMap, band: f64) -> DynResult<BandedFlex> {
        let nn = dofs.node_x.len();
        let n = dofs.n_dofs;
        if k.n != n {
            return Err(DynError::Track(format!(
                "matrix has {} rows for {} dofs",
                k.n, n
            )));
        }
        // Extra (non-rail) dofs hang at their seat's rail node.
        let mut extra: Vec<Vec<usize>> = vec![Vec::new(); nn];
        for (s, &node) in dofs.seat_node.iter().enumerate() {
            for d in [
                dofs.sleeper.get(s).copied().flatten(),
                dofs.ballast.get(s).copied().flatten(),
            ]
            .into_iter()
            .flatten()
            {
                if let Some(e) = extra.get_mut(node) {
                    e.push(d);
                }
            }
        }
        let mut lo = Vec::with_capacity(nn);
        let mut hi = Vec::with_capacity(nn);
        let mut offset = Vec::with_capacity(nn + 1);
        let mut total = 0;
        for i in 0..nn {
            let x = dofs.node_x[i];
            let l = dofs.node_x.partition_point(|&y| y < x - band).min(i);
            let h = dofs
                .node_x
                .partition_point(|&y| y <= x + band)
                .saturating_sub(1)
                .max(i);
            lo.push(l);
            hi.push(h);
            offset.push(total);
            total += h - l + 1;
        }
        offset.push(total);
        let mut blocks = vec![[0.0; 4]; total];
        const BLOCK: usize = 32;
        let mut pos = vec![usize::MAX; n];
        let mut start = 0;
        while start < nn {
            let end = (start + BLOCK).min(nn);
            let (xa, xb) = (dofs.node_x[start], dofs.node_x[end - 1]);
            let wa = dofs.node_x.partition_point(|&y| y < xa - 1.5 * band);
            let wb = dofs.node_x.partition_point(|&y| y <= xb + 1.5 * band);
            let mut window = Vec::new();
            for node in wa..wb {
                window.push(dofs.node_w[node]);
                window.push(dofs.node_theta[node]);
                window.extend_from_slice(&extra[node]);
            }
            for (i, &d) in window.iter().enumerate() {
                pos[d] = i;
            }
            let sub = k.sub_faer(&pos, window.len(), &window)?;
            let llt = cholesky(&sub, "local factor of the rail flexibility")?;
            let cols = 2 * (end - start);
            let mut rhs = Mat::<f64>::zeros(window.len(), cols);
            for (c, i) in (start..end).enumerate() {
                rhs[(pos[dofs.node_w[i]], 2 * c)] = 1.0;
                rhs[(pos[dofs.node_theta[i]], 2 * c + 1)] = 1.0;
            }
            llt.solve_in_place(rhs.as_mut());
            for (c, i) in (start..end).enumerate() {
                for kk in lo[i]..=hi[i] {
                    let (pw, pt) = (pos[dofs.node_w[kk]], pos[dofs.node_theta[kk]]);
                    let b = if pw == usize::MAX || pt == usize::MAX {
                        [0.0; 4]
                    } else {
                        // Column (i,a) holds A⁻¹[:, (i,a)] = A⁻¹[(i,a), :] by symmetry.
                        [
                            rhs[(pw, 2 * c)],
                            rhs[(pt, 2 * c)],
                            rhs[(pw, 2 * c + 1)],
                            rhs[(pt, 2 * c + 1)],
                        ]
                    };
                    if b.iter().any(|v| !v.is_finite()) {
                        return Err(DynError::NonFinite {
                            stage: "rail flexibility",
                            what: format!("rail node {i}"),
                        });
                    }
                    blocks[offset[i] + kk - lo[i]] = b;
                }
            }
            for &d in &window {
                pos[d] = usize::MAX;
            }
            start = end;
        }
        Ok(BandedFlex {
            lo,
            hi,
            offset,
            blocks,
        })
    }

    /// F[(i,a),(k,b)] with a, b ∈ {0 = w, 1 = θ}; 0 outside the band.
    #[inline]
    fn entry(&self, i: usize, a: usize, k: usize, b: usize) -> f64 {
        if k < self.lo[i] || k > self.hi[i] {
            return 0.0;
        }
        self.blocks[self.offset[i] + k - self.lo[i]][2 * a + b]
    }

    /// Nᵀ(x)·F·N(y) for two located points.
    pub fn between(&self, p: &RailPoint, q: &RailPoint) -> f64 {
        let mut s = 0.0;
        for (ai, &node_a) in p.nodes.iter().enumerate() {
            for (bi, &node_b) in q.nodes.iter().enumerate() {
                for a in 0..2 {
                    let na = p.n[2 * ai + a];
                    if na == 0.0 {
                        continue;
                    }
                    for b in 0..2 {
                        s += na * q.n[2 * bi + b] * self.entry(node_a, a, node_b, b);
                    }
                }
            }
        }
        s
    }
}
