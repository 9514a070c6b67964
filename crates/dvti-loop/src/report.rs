//! Serialisable results of the loop (the root crate renders them into the report bundle):
//! errors before/after overall and per seat, the evidence table of every round, the chosen
//! effects with parameters, intervals and locations, residual maps and the worst seats'
//! deflection lines before and after.

use crate::fit::FitOutcome;
use crate::measured::Prepared;
use crate::residual::{Line, ResidualMap, SeatError};
use crate::structure::StructureReport;
use dvti_fem::seat_fem::StaticModel;
use serde::Serialize;

/// z of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// One fitted effect parameter in engineering units with a Jacobian-based 95 % interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamEstimate {
    /// Parameter name.
    pub name: String,
    /// Unit of value and interval.
    pub unit: String,
    /// Estimate.
    pub value: f64,
    /// Lower end of the 95 % interval (clipped to the bound).
    pub lower: f64,
    /// Upper end of the 95 % interval (clipped to the bound).
    pub upper: f64,
    /// Whether the estimate sits on a bound (interval then one-sided / undefined).
    pub at_bound: bool,
    /// Seat number the parameter belongs to (gaps).
    pub seat: Option<i64>,
}

/// Status of a candidate in one round.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum RowStatus {
    /// Fitted and cross-validated.
    Fitted,
    /// The data cannot identify it (reason in the note).
    NotIdentifiable,
    /// Not applicable to this kind of data.
    NotApplicable,
    /// Already part of the model.
    AlreadyInModel,
    /// No starting point (e.g. no seat where a gap lowers the cost).
    NoStart,
    /// The fit did not converge (best iterate shown).
    NotConverged,
    /// The model could not be evaluated (error in the note).
    Failed,
}

/// One row of the evidence table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvidenceRow {
    /// Candidate name.
    pub candidate: String,
    /// Status.
    pub status: RowStatus,
    /// Start used / reason.
    pub note: String,
    /// RMS of the fit on all points (m).
    pub rms: Option<f64>,
    /// Held-out RMS (m).
    pub cv_rms: Option<f64>,
    /// Relative reduction of the held-out mean square against the current model.
    pub cv_reduction: Option<f64>,
    /// BIC of the candidate minus BIC of the current model.
    pub delta_bic: Option<f64>,
    /// AIC difference.
    pub delta_aic: Option<f64>,
    /// Effective parameter count (plus one per located seat).
    pub effective_params: Option<f64>,
    /// Effect parameters.
    pub parameters: Vec<ParamEstimate>,
    /// Seats the effect is located at.
    pub locations: Vec<i64>,
    /// Whether it beats the margin.
    pub meets_margin: bool,
    /// A sentence with the decision for this row.
    pub verdict: String,
}

/// One round of the greedy selection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Round {
    /// Round number (1-based).
    pub round: usize,
    /// Structure tests on the current model's residual.
    pub structure: StructureReport,
    /// RMS of the current model (m).
    pub model_rms: f64,
    /// Held-out RMS of the current model (m), when candidates were scored.
    pub model_cv_rms: Option<f64>,
    /// Every candidate.
    pub rows: Vec<EvidenceRow>,
    /// The candidate added in this round.
    pub accepted: Option<String>,
    /// Why the round ended as it did.
    pub decision: String,
}

/// An effect the loop added.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChosenEffect {
    /// Candidate name.
    pub candidate: String,
    /// Round it was added in.
    pub round: usize,
    /// Parameters at the final model (refitted jointly with everything added later).
    pub parameters: Vec<ParamEstimate>,
    /// Seats (voids).
    pub locations: Vec<i64>,
    /// Held-out mean-square reduction when it was added.
    pub cv_reduction: f64,
    /// ΔBIC when it was added.
    pub delta_bic: f64,
    /// RMS of the lines of its seats with the base model (m; located effects only).
    pub rms_before_at_locations: Option<f64>,
    /// RMS of the lines of its seats with the final model (m; located effects only).
    pub rms_after_at_locations: Option<f64>,
}

/// RMS and max error overall and per seat.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorSummary {
    /// RMS (m).
    pub rms: f64,
    /// Max |residual| (m).
    pub max_abs: f64,
    /// Per loaded seat.
    pub per_seat: Vec<SeatError>,
}

/// A seat's deflection lines before and after.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstSeat {
    /// Seat number.
    pub seat: i64,
    /// RMS of its lines before (m).
    pub rms_before: f64,
    /// RMS after (m).
    pub rms_after: f64,
    /// Lines with the base model.
    pub before: Vec<Line>,
    /// Lines with the final model.
    pub after: Vec<Line>,
}

/// The selection margin the report states.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// Required relative reduction of the held-out mean square.
    pub min_cv_reduction: f64,
    /// Required ΔBIC (≤).
    pub max_delta_bic: f64,
    /// Folds of the cross-validation.
    pub folds: usize,
    /// How the folds are made.
    pub cv_scheme: String,
    /// How the information criteria count parameters.
    pub parameter_count: String,
    /// Family-wise significance of the structure tests.
    pub significance: f64,
}

/// The base calibration (dvti-fem least squares) and its refit on the loop's model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaseCalibration {
    /// RMS of dvti-fem's least-squares calibration (m).
    pub fem_rms: f64,
    /// Max |residual| of it (m).
    pub fem_max_abs: f64,
    /// Whether it converged, and why it stopped.
    pub fem_converged: bool,
    /// Stop reason.
    pub fem_reason: String,
    /// RMS of the base model refitted by the loop (m).
    pub loop_rms: f64,
    /// Effective parameter count of the base fit.
    pub effective_params: f64,
    /// Whether the loop's base fit converged.
    pub loop_converged: bool,
}

/// Below-pad stiffness of one seat before and after.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeatStiffness {
    /// Seat number.
    pub seat: i64,
    /// Base model (N/m).
    pub before: f64,
    /// Final model (N/m).
    pub after: f64,
}

/// Everything the loop found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopReport {
    /// Measured points.
    pub n_points: usize,
    /// Measured-section seats.
    pub n_seats: usize,
    /// Wheel loads (N).
    pub load_levels: Vec<f64>,
    /// Noise sd used (m).
    pub noise_sd: f64,
    /// Base calibration.
    pub base: BaseCalibration,
    /// The stated margin.
    pub margin: Margin,
    /// Every round with its evidence table.
    pub rounds: Vec<Round>,
    /// Effects added, in order.
    pub chosen: Vec<ChosenEffect>,
    /// Errors of the base model.
    pub before: ErrorSummary,
    /// Errors of the final model.
    pub after: ErrorSummary,
    /// RMS before / RMS after.
    pub reduction_factor: f64,
    /// Residual map of the base model.
    pub map_before: ResidualMap,
    /// Residual map of the final model.
    pub map_after: ResidualMap,
    /// Worst seats of the base model (and located seats), lines before and after.
    pub worst_seats: Vec<WorstSeat>,
    /// Structure tests on the final residual.
    pub final_structure: StructureReport,
    /// Per-seat stiffness before and after.
    pub stiffness: Vec<SeatStiffness>,
    /// Why the loop stopped.
    pub stopped: String,
    /// The final model.
    pub final_model: StaticModel,
}

/// Work counters of a loop run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LoopStats {
    /// Rounds.
    pub rounds: usize,
    /// Full-data fits.
    pub fits: usize,
    /// Cross-validation fits.
    pub cv_fits: usize,
    /// Accepted LM steps over all fits.
    pub lm_iterations: usize,
    /// Rejected LM steps.
    pub lm_rejected: usize,
    /// Numeric factorisations.
    pub factorizations: usize,
    /// Newton iterations of nonlinear load cases.
    pub newton_iterations: usize,
}

impl LoopStats {
    /// Adds one fit's counters.
    pub fn add(&mut self, f: &FitOutcome, cv: bool) {
        if cv {
            self.cv_fits += 1;
        } else {
            self.fits += 1;
        }
        self.lm_iterations += f.iterations;
        self.lm_rejected += f.rejected;
        self.factorizations += f.factorizations;
        self.newton_iterations += f.newton_iterations;
    }
}

/// Effect parameters of a fit in engineering units (stiffness chain left out).
pub fn effect_parameters(fit: &FitOutcome, prep: &Prepared) -> Vec<ParamEstimate> {
    let mut out = Vec::new();
    for (q, spec) in fit.specs.iter().enumerate() {
        let (v, se, at) = (fit.values[q], fit.std_errors[q], fit.at_bound[q]);
        let half = if se.is_finite() { Z95 * se } else { f64::NAN };
        let (lo, hi) = if half.is_finite() {
            ((v - half).max(spec.lower), (v + half).min(spec.upper))
        } else {
            (v, v)
        };
        if spec.kind.is_stiffness() {
            continue;
        }
        let f = |x: f64| spec.display.show(x);
        out.push(ParamEstimate {
            name: spec.name.into(),
            unit: spec.unit.into(),
            value: f(v),
            lower: f(lo),
            upper: f(hi),
            at_bound: at,
            seat: spec.seat.and_then(|j| prep.seat_number(j)),
        });
    }
    out
}
