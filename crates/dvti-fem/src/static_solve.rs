//! Static solution K·u = f with a reusable sparse Cholesky factorisation (faer LLᵀ).
//!
//! [`StaticSolver`] factors K once and solves any number of load cases; calibration updates
//! the support spring stiffnesses and refactors numerically on the stored symbolic analysis.

use crate::assemble::{assemble, Assembled};
use crate::error::{FemError, FemResult};
use crate::model::{Mesh, Track};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::{Mat, MatMut, Side};
use serde::Serialize;

/// A vertical point load on the rail.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointLoad {
    /// Position along the rail (m), anywhere between the rail ends.
    pub x: f64,
    /// Force (N), positive downward.
    pub force: f64,
}

/// Counters of a static solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Stats {
    /// Number of dofs.
    pub n_dofs: usize,
    /// Stored non-zeros of K (both triangles).
    pub nnz_k: usize,
    /// Numeric factorisations performed.
    pub factorizations: usize,
    /// Right-hand-side columns solved.
    pub solves: usize,
}

/// Result of one static load case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticSolution {
    /// Rail node positions (m).
    pub node_x: Vec<f64>,
    /// Rail deflection at each node (m, positive downward).
    pub node_deflection: Vec<f64>,
    /// Rail section rotation at each node (rad).
    pub node_rotation: Vec<f64>,
    /// Rail bending moment at each node (N·m, sagging positive), averaged from the element
    /// curvatures on both sides of the node.
    pub node_moment: Vec<f64>,
    /// Seat positions (m).
    pub seat_x: Vec<f64>,
    /// Rail deflection at each seat (m).
    pub seat_deflection: Vec<f64>,
    /// Rail-seat (pad) force at each seat (N, compression positive).
    pub seat_load: Vec<f64>,
    /// Bending moment under each load, from the curvature of the element containing it (N·m).
    pub load_moment: Vec<f64>,
    /// Sum of the applied loads (N).
    pub total_load: f64,
    /// Sum of the ground reactions (N); equals `total_load` at equilibrium.
    pub total_reaction: f64,
    /// The full dof vector (see [`crate::DofMap`]).
    #[serde(skip)]
    pub u: Vec<f64>,
}

/// K factored once; solves many load cases.
#[derive(Debug, Clone)]
pub struct StaticSolver {
    assembled: Assembled,
    symbolic: SymbolicLlt<usize>,
    llt: Llt<usize, f64>,
    /// K values with every support spring removed (beam part only).
    base_values: Vec<f64>,
    /// For each support spring: value positions of (top,top), (bottom,bottom), (top,bottom),
    /// (bottom,top) in K's value array (the last three absent for a spring to ground).
    spring_positions: Vec<[Option<usize>; 4]>,
    /// Index of the first (pad-carrying) spring of each seat.
    seat_pad_spring: Vec<usize>,
    stats: Stats,
}

fn factor_error(e: faer::sparse::linalg::LltError) -> FemError {
    FemError::LinearAlgebra {
        stage: "Cholesky factorisation of K",
        what: format!("{e:?} (K not positive definite: a seat without support or a bad value?)"),
    }
}

/// Position of entry (i, j) in a CSC matrix's value array.
fn value_position(k: &faer::sparse::SparseColMat<usize, f64>, i: usize, j: usize) -> Option<usize> {
    let sym = k.symbolic();
    let start = *sym.col_ptr().get(j)?;
    let rows = sym.row_idx_of_col_raw(j);
    rows.binary_search(&i).ok().map(|p| start + p)
}

impl StaticSolver {
    /// Assembles and factors the track.
    pub fn new(track: &Track, mesh: &Mesh) -> FemResult<StaticSolver> {
        StaticSolver::from_assembled(assemble(track, mesh)?)
    }

    /// Factors an already assembled track.
    pub fn from_assembled(assembled: Assembled) -> FemResult<StaticSolver> {
        let k = &assembled.k;
        let symbolic = SymbolicLlt::try_new(k.symbolic(), Side::Lower).map_err(|e| {
            FemError::LinearAlgebra {
                stage: "symbolic Cholesky of K",
                what: format!("{e:?}"),
            }
        })?;
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), k.as_ref(), Side::Lower)
            .map_err(factor_error)?;
        let mut spring_positions = Vec::with_capacity(assembled.springs.len());
        let mut base_values = k.val().to_vec();
        for s in &assembled.springs {
            let t = s.top;
            let p = match s.bottom {
                None => [value_position(k, t, t), None, None, None],
                Some(b) => [
                    value_position(k, t, t),
                    value_position(k, b, b),
                    value_position(k, t, b),
                    value_position(k, b, t),
                ],
            };
            let signs = [1.0, 1.0, -1.0, -1.0];
            for (pos, sign) in p.iter().zip(signs) {
                if let Some(pos) = pos {
                    base_values[*pos] -= sign * s.stiffness;
                }
            }
            spring_positions.push(p);
        }
        let mut seat_pad_spring = vec![usize::MAX; assembled.dofs.seat_node.len()];
        for (i, s) in assembled.springs.iter().enumerate().rev() {
            seat_pad_spring[s.seat] = i;
        }
        let stats = Stats {
            n_dofs: assembled.dofs.n_dofs,
            nnz_k: k.compute_nnz(),
            factorizations: 1,
            solves: 0,
        };
        Ok(StaticSolver {
            assembled,
            symbolic,
            llt,
            base_values,
            spring_positions,
            seat_pad_spring,
            stats,
        })
    }

    /// The assembled model (K, M, C, dof map, springs).
    pub fn assembled(&self) -> &Assembled {
        &self.assembled
    }

    /// Counters accumulated so far (factorisations and solves of this solver).
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Replaces the stiffness of every support spring (`stiffness[i]` for
    /// `assembled().springs[i]`, N/m) and refactors numerically (symbolic analysis reused).
    pub fn set_spring_stiffness(&mut self, stiffness: &[f64]) -> FemResult<()> {
        let springs = &mut self.assembled.springs;
        if stiffness.len() != springs.len() {
            return Err(FemError::Param {
                name: "spring stiffness",
                what: format!("{} values for {} springs", stiffness.len(), springs.len()),
            });
        }
        let mut values = self.base_values.clone();
        for ((s, &k), pos) in springs
            .iter_mut()
            .zip(stiffness)
            .zip(&self.spring_positions)
        {
            if !(k.is_finite() && k > 0.0) {
                return Err(FemError::Seat {
                    seat: s.seat,
                    what: format!("support spring stiffness {k} N/m must be finite and > 0"),
                });
            }
            s.stiffness = k;
            for (p, sign) in pos.iter().zip([1.0, 1.0, -1.0, -1.0]) {
                if let Some(p) = p {
                    values[*p] += sign * k;
                }
            }
        }
        self.assembled.k.val_mut().copy_from_slice(&values);
        self.llt = Llt::try_new_with_symbolic(
            self.symbolic.clone(),
            self.assembled.k.as_ref(),
            Side::Lower,
        )
        .map_err(factor_error)?;
        self.stats.factorizations += 1;
        Ok(())
    }

    /// Consistent nodal load vector of `loads` (validated: finite, on the rail).
    pub fn load_vector(&self, loads: &[PointLoad]) -> FemResult<Vec<f64>> {
        let mut f = vec![0.0; self.assembled.dofs.n_dofs];
        self.add_loads(loads, &mut f)?;
        Ok(f)
    }

    fn add_loads(&self, loads: &[PointLoad], f: &mut [f64]) -> FemResult<()> {
        let dofs = &self.assembled.dofs;
        for (index, l) in loads.iter().enumerate() {
            if !l.force.is_finite() {
                return Err(FemError::Load {
                    index,
                    what: format!("force {} N is not finite", l.force),
                });
            }
            let (e, xi) = dofs.locate(l.x).ok_or_else(|| FemError::Load {
                index,
                what: format!(
                    "x = {} m is outside the rail [{}, {}] m",
                    l.x,
                    dofs.node_x.first().copied().unwrap_or(f64::NAN),
                    dofs.node_x.last().copied().unwrap_or(f64::NAN)
                ),
            })?;
            let n = self.assembled.elements[e].shape(xi);
            for (d, ni) in dofs.element_dofs(e).iter().zip(n) {
                f[*d] += ni * l.force;
            }
        }
        Ok(())
    }

    /// Solves K·X = B in place for every column of `rhs` (n_dofs rows).
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) -> FemResult<()> {
        if rhs.nrows() != self.assembled.dofs.n_dofs {
            return Err(FemError::Param {
                name: "rhs",
                what: format!(
                    "{} rows for {} dofs",
                    rhs.nrows(),
                    self.assembled.dofs.n_dofs
                ),
            });
        }
        self.llt.solve_in_place(rhs);
        Ok(())
    }

    /// Solves K·X = B and counts the columns.
    pub fn solve_columns(&mut self, mut rhs: Mat<f64>) -> FemResult<Mat<f64>> {
        self.solve_in_place(rhs.as_mut())?;
        self.stats.solves += rhs.ncols();
        Ok(rhs)
    }

    /// Solves one load case made of several point loads and post-processes it.
    pub fn solve(&mut self, loads: &[PointLoad]) -> FemResult<StaticSolution> {
        let f = self.load_vector(loads)?;
        let mut rhs = Mat::<f64>::zeros(f.len(), 1);
        for (i, v) in f.iter().enumerate() {
            rhs[(i, 0)] = *v;
        }
        let x = self.solve_columns(rhs)?;
        let u: Vec<f64> = (0..x.nrows()).map(|i| x[(i, 0)]).collect();
        self.postprocess(loads, u)
    }

    /// Deflection of the rail at x (m) interpolated with the element shape functions.
    pub fn deflection_at(&self, u: &[f64], x: f64) -> Option<f64> {
        let dofs = &self.assembled.dofs;
        let (e, xi) = dofs.locate(x)?;
        let n = self.assembled.elements[e].shape(xi);
        let d = dofs.element_dofs(e);
        Some(
            (0..4)
                .map(|a| n[a] * u.get(d[a]).copied().unwrap_or(f64::NAN))
                .sum(),
        )
    }

    /// Bending moment at x (N·m), from the curvature of the element containing x.
    pub fn moment_at(&self, u: &[f64], x: f64) -> Option<f64> {
        let dofs = &self.assembled.dofs;
        let (e, xi) = dofs.locate(x)?;
        let d = dofs.element_dofs(e);
        let ue = [u.get(d[0])?, u.get(d[1])?, u.get(d[2])?, u.get(d[3])?].map(|v| *v);
        Some(self.assembled.elements[e].moment(xi, &ue))
    }

    /// Deflections, moments, seat loads and reactions from the dof vector `u`.
    pub fn postprocess(&self, loads: &[PointLoad], u: Vec<f64>) -> FemResult<StaticSolution> {
        let a = &self.assembled;
        let dofs = &a.dofs;
        if u.len() != dofs.n_dofs {
            return Err(FemError::Param {
                name: "u",
                what: format!("{} values for {} dofs", u.len(), dofs.n_dofs),
            });
        }
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(FemError::NonFinite(format!("static displacement dof {i}")));
        }
        let n_nodes = dofs.node_x.len();
        let mut moment_sum = vec![0.0; n_nodes];
        let mut moment_count = vec![0usize; n_nodes];
        for (e, el) in a.elements.iter().enumerate() {
            let d = dofs.element_dofs(e);
            let ue = [u[d[0]], u[d[1]], u[d[2]], u[d[3]]];
            moment_sum[e] += el.moment(0.0, &ue);
            moment_sum[e + 1] += el.moment(1.0, &ue);
            moment_count[e] += 1;
            moment_count[e + 1] += 1;
        }
        let node_moment = moment_sum
            .iter()
            .zip(&moment_count)
            .map(|(m, &c)| m / c.max(1) as f64)
            .collect();
        let force_of = |i: usize| {
            let s = &a.springs[i];
            s.stiffness * (u[s.top] - s.bottom.map_or(0.0, |b| u[b]))
        };
        let seat_load = self.seat_pad_spring.iter().map(|&i| force_of(i)).collect();
        let total_reaction = (0..a.springs.len())
            .filter(|&i| a.springs[i].bottom.is_none())
            .map(force_of)
            .sum();
        let load_moment = loads
            .iter()
            .map(|l| self.moment_at(&u, l.x).unwrap_or(f64::NAN))
            .collect();
        Ok(StaticSolution {
            node_x: dofs.node_x.clone(),
            node_deflection: dofs.node_w.iter().map(|&d| u[d]).collect(),
            node_rotation: dofs.node_theta.iter().map(|&d| u[d]).collect(),
            node_moment,
            seat_x: dofs.seat_node.iter().map(|&n| dofs.node_x[n]).collect(),
            seat_deflection: dofs.seat_node.iter().map(|&n| u[dofs.node_w[n]]).collect(),
            seat_load,
            load_moment,
            total_load: loads.iter().map(|l| l.force).sum(),
            total_reaction,
            u,
        })
    }
}

/// Assembles, factors and solves one load case (several point loads at once).
pub fn solve_static(
    track: &Track,
    mesh: &Mesh,
    loads: &[PointLoad],
) -> FemResult<(StaticSolution, Stats)> {
    let mut solver = StaticSolver::new(track, mesh)?;
    let sol = solver.solve(loads)?;
    Ok((sol, solver.stats()))
}
