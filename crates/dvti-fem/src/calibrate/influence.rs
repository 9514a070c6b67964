//! Seat influence coefficients G[m, j] = rail deflection at seat m per unit load at seat j
//! (m/N), for |m − j| ≤ half-width, from the factorised K.
//!
//! Probing: the deflection of a rail on elastic seats decays like e^(−x/L), L = (4EI·a/C)^¼.
//! Unit loads at seats P apart share one right-hand side; reading within the half-width of
//! one load, the others contribute less than e^(−DECAY) ≈ 4e-18 of it, i.e. below double
//! rounding. So P solves give the whole band however long the track, and the cost per
//! calibration iteration grows linearly with the number of seats. For tracks shorter than P
//! every seat gets its own column (exact).

use crate::error::{FemError, FemResult};
use crate::static_solve::StaticSolver;
use faer::Mat;

/// Decay exponent separating two probes: e^(−40) ≈ 4e-18.
const DECAY: f64 = 40.0;

/// Probe columns solved together (see [`seat_influence`]).
const BLOCK: usize = 8;

/// Banded seat influence matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct SeatInfluence {
    n: usize,
    half_width: usize,
    /// Row j holds G[j − hw ..= j + hw, j].
    g: Vec<f64>,
    /// Right-hand sides solved to build it.
    pub solves: usize,
}

impl SeatInfluence {
    /// Number of seats.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-width of the stored band.
    pub fn half_width(&self) -> usize {
        self.half_width
    }

    /// G[m, j] (m/N); 0 outside the band or the track.
    pub fn get(&self, m: usize, j: usize) -> f64 {
        if m >= self.n || j >= self.n || m.abs_diff(j) > self.half_width {
            return 0.0;
        }
        self.g[j * (2 * self.half_width + 1) + (m + self.half_width - j)]
    }
}

/// Computes the influence band of half-width `half_width` seats. `min_seat_stiffness` is the
/// softest whole-seat stiffness (N/m); with the largest spacing it bounds the decay length.
pub fn seat_influence(
    solver: &mut StaticSolver,
    half_width: usize,
    min_seat_stiffness: f64,
) -> FemResult<SeatInfluence> {
    let a = solver.assembled();
    let seat_w: Vec<usize> = a
        .dofs
        .seat_node
        .iter()
        .map(|&nd| a.dofs.node_w[nd])
        .collect();
    let n = seat_w.len();
    let seat_x: Vec<f64> = a
        .dofs
        .seat_node
        .iter()
        .map(|&nd| a.dofs.node_x[nd])
        .collect();
    let (mut a_min, mut a_max) = (f64::INFINITY, 0.0f64);
    for w in seat_x.windows(2) {
        a_min = a_min.min(w[1] - w[0]);
        a_max = a_max.max(w[1] - w[0]);
    }
    let ei = a.elements.first().map_or(0.0, |e| e.ei);
    if !(min_seat_stiffness.is_finite() && min_seat_stiffness > 0.0) || n < 2 {
        return Err(FemError::Param {
            name: "min_seat_stiffness",
            what: format!("{min_seat_stiffness} N/m must be finite and > 0"),
        });
    }
    let decay_length = (4.0 * ei * a_max / min_seat_stiffness).powf(0.25);
    let decay_seats = (DECAY * decay_length / a_min).ceil() as usize;
    let stride = (half_width + decay_seats).min(n).max(1);
    let width = 2 * half_width + 1;
    let mut g = vec![0.0; n * width];
    // Probes are solved BLOCK at a time in one reused buffer: all `stride` of them at once
    // would be a dense dofs × stride matrix per call (2 GB for a 1e5-seat track), whose
    // page faults and clearing cost more than the solves.
    let n_dofs = a.dofs.n_dofs;
    let mut block = Mat::<f64>::zeros(n_dofs, BLOCK.min(stride));
    let mut c0 = 0;
    while c0 < stride {
        let cols = BLOCK.min(stride - c0);
        if block.ncols() == cols {
            block.fill(0.0);
        } else {
            block = Mat::<f64>::zeros(n_dofs, cols);
        }
        for c in 0..cols {
            for j in (c0 + c..n).step_by(stride) {
                block[(seat_w[j], c)] = 1.0;
            }
        }
        let x = solver.solve_columns(block)?;
        for c in 0..cols {
            for j in (c0 + c..n).step_by(stride) {
                let lo = j.saturating_sub(half_width);
                let hi = (j + half_width).min(n - 1);
                for m in lo..=hi {
                    let v = x[(seat_w[m], c)];
                    if !v.is_finite() {
                        return Err(FemError::NonFinite(format!(
                            "influence of seat {j} at seat {m}"
                        )));
                    }
                    g[j * width + (m + half_width - j)] = v;
                }
            }
        }
        block = x;
        c0 += cols;
    }
    Ok(SeatInfluence {
        n,
        half_width,
        g,
        solves: stride,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Mesh, Rail, SeatSupport, Track};
    use crate::static_solve::PointLoad;

    /// Probed influence equals direct single-load solves (1e-12 relative to G[j, j]) on a
    /// track long enough for probing (600 seats, stride < n), with varying stiffness.
    #[test]
    fn probing_matches_direct_solves() {
        let n = 600;
        let mut t = Track::uniform(
            Rail::r60e2(),
            SeatSupport::two_springs(500e6, 40e6),
            0.6,
            n,
            0.0,
        )
        .unwrap();
        for (i, s) in t.supports.iter_mut().enumerate() {
            s.ballast.stiffness *= 1.0 + 0.5 * ((i as f64) * 0.37).sin();
        }
        let mut solver = StaticSolver::new(&t, &Mesh::default()).unwrap();
        let kmin = t
            .supports
            .iter()
            .map(|s| s.total_stiffness())
            .fold(f64::INFINITY, f64::min);
        let g = seat_influence(&mut solver, 10, kmin).unwrap();
        assert!(g.solves < n, "probing must use fewer solves than seats");
        for j in [0usize, 1, 77, 300, 598, 599] {
            let sol = solver
                .solve(&[PointLoad {
                    x: t.seat_x[j],
                    force: 1.0,
                }])
                .unwrap();
            let scale = sol.seat_deflection[j];
            for m in j.saturating_sub(10)..=(j + 10).min(n - 1) {
                assert!(
                    (g.get(m, j) - sol.seat_deflection[m]).abs() < 1e-12 * scale,
                    "G[{m},{j}]"
                );
            }
        }
    }
}
