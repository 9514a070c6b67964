//! The calibration result shared by both calibrators (serialisable for report bundles and the
//! modal stage).

use super::dissertation::DissertationDetails;
use super::least_squares::LeastSquaresDetails;
use super::{CalibratedLayer, CalibrationSetup};
use crate::error::FemResult;
use crate::model::{SeatSupport, SpringDamper, Track};
use serde::Serialize;

/// Which calibrator produced the result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Method {
    /// The dissertation's §5.2.3 iteration.
    Dissertation,
    /// Levenberg–Marquardt least squares.
    LeastSquares,
}

/// A stiffness bound a fitted seat reached (a likely measurement error).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Bound {
    /// At the lower stiffness bound.
    Lower,
    /// At the upper stiffness bound.
    Upper,
}

/// One calibrated seat of the measured section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibratedSeat {
    /// Seat number (Z number of the data).
    pub seat: i64,
    /// Position along the section (m), first data seat at 0.
    pub x: f64,
    /// Calibrated-layer stiffness (N/m).
    pub layer_stiffness: f64,
    /// Everything below the pad in series (N/m).
    pub below_pad_stiffness: f64,
    /// Whole seat, pad included (N/m).
    pub total_stiffness: f64,
    /// Implied modulus of the calibrated layer, E = k·h/A (Pa) (the ballast modulus).
    pub implied_modulus: f64,
    /// Set when the fit put this seat on a bound.
    pub at_bound: Option<Bound>,
}

/// One measured point against the calibrated model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointResult {
    /// Loaded seat number.
    pub loaded_seat: i64,
    /// Measured seat number.
    pub measured_seat: i64,
    /// Offset (m).
    pub offset: f64,
    /// Wheel load (N).
    pub wheel_load: f64,
    /// Measured deflection (m).
    pub measured: f64,
    /// Simulated deflection (m).
    pub simulated: f64,
    /// Measured − simulated (m), the dissertation's sign.
    pub residual: f64,
}

/// Per-iteration record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Iteration number (0 = initial state).
    pub iteration: usize,
    /// RMS residual over all points (m).
    pub rms: f64,
    /// Largest |residual| (m).
    pub max_abs: f64,
    /// Dissertation: number of simulated line values that changed by more than 0.01 mm
    /// (rounded) since the previous iteration (Table 30). Least squares: 0.
    pub changed: usize,
    /// Least squares: cost ½‖r‖² (+ regularisation) in mm²; dissertation: ½‖r‖² in mm².
    pub cost: f64,
    /// Least squares: damping λ after this iteration; dissertation: 0.
    pub lambda: f64,
}

/// Work counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct CalibrationStats {
    /// Iterations performed (accepted steps for least squares).
    pub iterations: usize,
    /// Rejected trial steps (least squares).
    pub rejected: usize,
    /// Numeric factorisations of K.
    pub factorizations: usize,
    /// Right-hand sides solved.
    pub solves: usize,
    /// Dofs of the FEM model.
    pub n_dofs: usize,
}

/// A calibration: per-seat stiffness, fit quality and history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Calibrator.
    pub method: Method,
    /// Calibrated parameter.
    pub layer: CalibratedLayer,
    /// Pad stiffness used (N/m).
    pub pad_stiffness: f64,
    /// Measured-section seats.
    pub seats: Vec<CalibratedSeat>,
    /// Calibrated-layer stiffness of the boundary seats (left block, right block) (N/m).
    pub boundary_stiffness: (f64, f64),
    /// Number of boundary seats per end.
    pub n_boundary: usize,
    /// Seat spacing of the section (m).
    pub spacing: f64,
    /// Every measured point with its simulated value and residual.
    pub points: Vec<PointResult>,
    /// RMS residual (m).
    pub rms_residual: f64,
    /// Largest |residual| (m).
    pub max_abs_residual: f64,
    /// Iteration history, starting with the initial state.
    pub history: Vec<IterationRecord>,
    /// Whether the stopping criterion was met. If not, this is the best iterate found.
    pub converged: bool,
    /// Why the iteration stopped.
    pub reason: String,
    /// Work counters.
    pub stats: CalibrationStats,
    /// Dissertation-procedure tables (Tables 27–31), when that method ran.
    pub dissertation: Option<DissertationDetails>,
    /// Least-squares details, when that method ran.
    pub least_squares: Option<LeastSquaresDetails>,
}

/// RMS and max |·| of residuals.
pub(crate) fn rms_max(residuals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut s, mut m, mut n) = (0.0, 0.0f64, 0usize);
    for r in residuals {
        s += r * r;
        m = m.max(r.abs());
        n += 1;
    }
    ((s / n.max(1) as f64).sqrt(), m)
}

impl Calibration {
    /// Residual map: for each loaded seat (ascending) the residual (m) at each offset index
    /// 0..=max (None where not measured). Rows are (loaded seat, residuals).
    pub fn residual_map(&self, spacing: f64) -> Vec<(i64, Vec<Option<f64>>)> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Vec::new();
        }
        let max_i = self
            .points
            .iter()
            .map(|p| (p.offset / spacing).round() as usize)
            .max()
            .unwrap_or(0);
        let mut rows: std::collections::BTreeMap<i64, Vec<Option<f64>>> = Default::default();
        for p in &self.points {
            let i = (p.offset / spacing).round() as usize;
            rows.entry(p.loaded_seat)
                .or_insert_with(|| vec![None; max_i + 1])[i] = Some(p.residual);
        }
        rows.into_iter().collect()
    }

    /// The calibrated track for later stages: boundary seats, then the measured section, then
    /// boundary seats, at the section spacing (first measured seat at x = 0), each seat the
    /// setup's template (its masses and dampers kept) with the calibrated layer set. For
    /// [`CalibratedLayer::BelowPad`] the template's layers below the pad are replaced by one
    /// ballast spring of the calibrated stiffness (damping of the template's ballast kept).
    pub fn track(&self, setup: &CalibrationSetup, overhang: f64) -> FemResult<Track> {
        let seat = |k: f64| {
            let mut s: SeatSupport = setup.template;
            s.ballast = SpringDamper {
                stiffness: k,
                damping: setup.template.ballast.damping,
            };
            if self.layer == CalibratedLayer::BelowPad {
                s.under_sleeper_pad = None;
                s.sub_ballast_mat = None;
                s.subgrade = None;
            }
            s
        };
        let core = self.seats.iter().map(|s| seat(s.layer_stiffness)).collect();
        let mut t = Track::with_boundary_seats(
            setup.rail,
            self.spacing,
            core,
            self.n_boundary,
            seat(self.boundary_stiffness.0),
            overhang,
        )?;
        let n = t.supports.len();
        for s in &mut t.supports[n - self.n_boundary..] {
            *s = seat(self.boundary_stiffness.1);
        }
        Ok(t)
    }

    /// Seats flagged at a bound.
    pub fn flagged_seats(&self) -> Vec<i64> {
        self.seats
            .iter()
            .filter(|s| s.at_bound.is_some())
            .map(|s| s.seat)
            .collect()
    }
}
