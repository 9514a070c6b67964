//! The dissertation's proposed limit curve (§6.4), fitted above every simulated dynamic
//! loading factor for straight track with AKFF-quality geometry (Figure 50):
//!
//! max Q = Q·(1 + (V² + 128000)/625000), V in km/h, valid for 60 ≤ V ≤ 300 km/h.
//!
//! At 300 km/h it gives 1 + 218000/625000 = 1.3488 ≈ 1.35, the dissertation's conclusion.
//! Outside its range the curve was not derived, so a speed there is an error.

use serde::Serialize;

use super::{finite, AnalyticError};

/// Lowest speed of the curve's validity, km/h.
pub const LIMIT_CURVE_MIN_KMH: f64 = 60.0;
/// Highest speed of the curve's validity, km/h.
pub const LIMIT_CURVE_MAX_KMH: f64 = 300.0;

const FORMULA: &str = "§6.4 limit curve";

/// The limit curve at one speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LimitCurveResult {
    /// Dynamic loading factor as an increment, (V² + 128000)/625000.
    pub dlf: f64,
    /// Whole dynamic factor, max Q / Q.
    pub dynamic_factor: f64,
    /// max Q, N.
    pub max_wheel_load_n: f64,
}

/// Evaluates the curve for a static wheel load (N, > 0) and a speed (km/h, 60–300).
pub fn limit_curve(
    static_wheel_load_n: f64,
    speed_kmh: f64,
) -> Result<LimitCurveResult, AnalyticError> {
    let q = finite(FORMULA, "static wheel load", static_wheel_load_n)?;
    let v = finite(FORMULA, "speed", speed_kmh)?;
    if q <= 0.0 {
        return Err(AnalyticError::OutOfRange {
            formula: FORMULA,
            name: "static wheel load",
            value: q,
            unit: "N",
            range: "values > 0",
        });
    }
    if !(LIMIT_CURVE_MIN_KMH..=LIMIT_CURVE_MAX_KMH).contains(&v) {
        return Err(AnalyticError::OutOfRange {
            formula: FORMULA,
            name: "speed",
            value: v,
            unit: "km/h",
            range: "60 ≤ V ≤ 300 km/h, where the curve was derived",
        });
    }
    let dlf = (v * v + 128_000.0) / 625_000.0;
    Ok(LimitCurveResult {
        dlf,
        dynamic_factor: 1.0 + dlf,
        max_wheel_load_n: q * (1.0 + dlf),
    })
}
