//! Closed-form formulas behind the dissertation's analytic tables (pure functions).
//!
//! - [`db1993`]: DB 1993 empirical maximum wheel load, max Q = Q·(1 + t·n·φ) (Table 2), and
//!   the dynamic loading factor it implies (Table 41).
//! - [`limit_curve`]: the proposed limit curve of §6.4,
//!   max Q = Q·(1 + (V² + 128000)/625000) for 60 ≤ V ≤ 300 km/h.
//!
//! Speeds are in km/h because the formulas are written in km/h (the name says so:
//! `speed_kmh`); loads are in N. Zimmermann's beam-on-elastic-foundation relations live in
//! `dvti-fem`, the minimum measurement length and λ = V/f in `dvti-signal`.

pub mod db1993;
pub mod limit_curve;

pub use db1993::{db1993, speed_factor, Db1993, Db1993Result, TrackQuality, TrainType, T_99_7};
pub use limit_curve::{limit_curve, LimitCurveResult, LIMIT_CURVE_MAX_KMH, LIMIT_CURVE_MIN_KMH};

/// Why a formula cannot be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalyticError {
    /// An input is NaN or infinite.
    #[error("{formula}: {name} = {value} is not a finite number")]
    NotFinite {
        /// Which formula.
        formula: &'static str,
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input is outside the formula's domain.
    #[error("{formula}: {name} = {value} {unit} is outside {range}")]
    OutOfRange {
        /// Which formula.
        formula: &'static str,
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its unit.
        unit: &'static str,
        /// The allowed range, in words.
        range: &'static str,
    },
}

fn finite(formula: &'static str, name: &'static str, value: f64) -> Result<f64, AnalyticError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(AnalyticError::NotFinite {
            formula,
            name,
            value,
        })
    }
}
