//! Closing the loop with measured data (issue 6): candidate model effects (`effect` blocks)
//! and the loops that test them against measurements (`loop` blocks).
//!
//! An effect's settings are dvti-loop's own settings structs ([`dvti_loop::Candidate`]): the
//! IR does not mirror them, it only adds the name and span of the declaration.

use super::FieldSpans;
use super::{DataFile, Scenario, Track};
use crate::syntax::Span;
use serde::Serialize;

/// One candidate effect, as declared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Effect {
    /// Block name (the name in the evidence table).
    pub name: String,
    /// The physics and its settings (SI units).
    pub candidate: dvti_loop::Candidate,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}

/// What a loop compares: the measurement and the base model it is fitted with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum LoopSubject {
    /// Benkelman deflection lines against the track's static FEM model; the track's stiffness
    /// source is the measured file, its calibration settings are the base calibration's.
    Deflection {
        /// The base model.
        track: Box<Track>,
    },
    /// A wheel-load time series against the scenario's co-simulation (Model 2 or 4): the
    /// scenario as declared is the base model (without the candidate effect).
    WheelLoad {
        /// The base model.
        scenario: Box<Scenario>,
        /// The measured series (`wheel_load_series(file, wheel, filtered)`).
        file: DataFile,
        /// The measured wheel (contact name, e.g. `ws1.right`).
        wheel: String,
        /// The series is the 20 Hz filtered load (else the raw contact force).
        filtered: bool,
        /// The `wheel_load_series(…)` call.
        #[serde(skip)]
        span: crate::syntax::Span,
    },
}

/// A `loop` block: measured data, base model, candidate library and the selection margin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosedLoop {
    /// Block name.
    pub name: String,
    /// The measurement and base model.
    pub subject: LoopSubject,
    /// Candidates, in the order written.
    pub candidates: Vec<Effect>,
    /// Measurement resolution (rounding step) of deflection lines, m: noise sd = resolution/√12 (default 0.01 mm,
    /// the Benkelman files' two decimals).
    pub resolution: f64,
    /// Further measurement noise sd, m, added in quadrature (default 0).
    pub extra_noise: f64,
    /// A candidate must lower the held-out mean square by at least this fraction (default 5 %).
    pub min_cv_reduction: f64,
    /// … and change BIC by at most this (default −10: "very strong" evidence).
    pub max_delta_bic: f64,
    /// Folds of the cross-validation over loaded seats (default 5).
    pub folds: usize,
    /// Family-wise significance of the structure tests (default 5 %).
    pub significance: f64,
    /// Round limit of the greedy selection (default 10).
    pub max_rounds: usize,
    /// The declaration.
    #[serde(skip)]
    pub span: Span,
    /// Where each field was written ([`FieldSpans`]; not serialised).
    #[serde(skip)]
    pub field_spans: FieldSpans,
}
