//! Per-wheel statistics of a (filtered) wheel-force history: min, max, mean, sd, CV and the
//! dissertation's dynamic loading factor DLF = max/static − 1.
//!
//! Percentile option: DLF_p = Q_p/static − 1 with Q_p the p-quantile of the samples (linear
//! interpolation between order statistics, the "type 7" definition), e.g. p = 0.9985 for the
//! one-sided 3σ level of a normal distribution. The maximum is sensitive to a single sample;
//! the percentile is not. `p = 1` gives the plain DLF.

use crate::cosim::{CosimOutput, WheelHistory};
use crate::error::{param, positive, DynError, DynResult};
use serde::Serialize;

/// Parameters of [`wheel_statistics`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PostParams {
    /// Samples before this run coordinate of the vehicle reference are skipped (m), to drop
    /// the start transient. Default: no skip (−∞).
    pub from_position: f64,
    /// Samples after this position are skipped (m). Default +∞.
    pub to_position: f64,
    /// Use the 20 Hz filtered force when present (default true).
    pub use_filtered: bool,
    /// Optional percentile p ∈ (0, 1] for DLF_p.
    pub percentile: Option<f64>,
    /// Static wheel load to divide by (N); `None` = the run's own static load of each wheel.
    /// The dissertation divides by 105 kN.
    pub static_load: Option<f64>,
}

impl Default for PostParams {
    fn default() -> Self {
        PostParams {
            from_position: f64::NEG_INFINITY,
            to_position: f64::INFINITY,
            use_filtered: true,
            percentile: None,
            static_load: None,
        }
    }
}

impl PostParams {
    /// Checks the values.
    pub fn validate(&self) -> DynResult<()> {
        if self.from_position.is_nan()
            || self.to_position.is_nan()
            || self.to_position <= self.from_position
        {
            return Err(param("position window", "needs from < to"));
        }
        if let Some(p) = self.percentile {
            if !(p > 0.0 && p <= 1.0) {
                return Err(param("percentile", format!("{p} must be in (0, 1]")));
            }
        }
        if let Some(s) = self.static_load {
            if !positive(s) {
                return Err(param(
                    "static_load",
                    format!("{s} N must be finite and > 0"),
                ));
            }
        }
        Ok(())
    }
}

/// Statistics of one wheel (forces in N, CV and DLF in %).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelStatistics {
    /// Wheel name.
    pub wheel: String,
    /// Samples used.
    pub count: usize,
    /// Minimum (N).
    pub min: f64,
    /// Maximum (N).
    pub max: f64,
    /// Mean (N).
    pub mean: f64,
    /// Sample standard deviation (N).
    pub sd: f64,
    /// Coefficient of variation 100·sd/mean (%).
    pub cv_percent: f64,
    /// Static load used (N).
    pub static_load: f64,
    /// DLF = 100·(max/static − 1) (%).
    pub dlf_percent: f64,
    /// DLF from the percentile, when requested (%).
    pub dlf_percentile_percent: Option<f64>,
}

/// p-quantile with linear interpolation between order statistics.
pub fn quantile(values: &[f64], p: f64) -> Option<f64> {
    if values.is_empty() || !(0.0..=1.0).contains(&p) || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let h = p * (v.len() - 1) as f64;
    let i = h.floor() as usize;
    let f = h - i as f64;
    Some(if i + 1 < v.len() {
        v[i] * (1.0 - f) + v[i + 1] * f
    } else {
        v[i]
    })
}

/// Statistics of one wheel history over the samples with position in the window.
pub fn wheel_statistics_of(
    w: &WheelHistory,
    position: &[f64],
    params: &PostParams,
) -> DynResult<WheelStatistics> {
    params.validate()?;
    let series = match (&w.filtered, params.use_filtered) {
        (Some(f), true) => f,
        _ => &w.force,
    };
    let x: Vec<f64> = series
        .iter()
        .zip(position)
        .filter(|(_, s)| **s >= params.from_position && **s <= params.to_position)
        .map(|(f, _)| *f)
        .collect();
    let s = dvti_signal::summary(&format!("wheel force '{}'", w.name), &x).map_err(|e| {
        DynError::Input {
            input: format!("wheel force '{}'", w.name),
            what: e.to_string(),
        }
    })?;
    let static_load = params.static_load.unwrap_or(w.static_load);
    if !positive(static_load) {
        return Err(DynError::Input {
            input: format!("wheel '{}'", w.name),
            what: format!("static load {static_load} N must be > 0"),
        });
    }
    let dlf_percentile_percent = params
        .percentile
        .and_then(|p| quantile(&x, p))
        .map(|q| 100.0 * (q / static_load - 1.0));
    Ok(WheelStatistics {
        wheel: w.name.clone(),
        count: s.count,
        min: s.min,
        max: s.max,
        mean: s.mean,
        sd: s.sd,
        cv_percent: s.cv_percent,
        static_load,
        dlf_percent: 100.0 * (s.max / static_load - 1.0),
        dlf_percentile_percent,
    })
}

/// Statistics of every wheel of a run.
pub fn wheel_statistics(out: &CosimOutput, params: &PostParams) -> DynResult<Vec<WheelStatistics>> {
    out.wheels
        .iter()
        .map(|w| wheel_statistics_of(w, &out.position, params))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sine of amplitude A around the static load Q: max = Q + A, DLF = A/Q, sd = A/√2,
    /// CV = 100·A/(√2·Q); the median of a symmetric set is its centre.
    #[test]
    fn sine_statistics() {
        let q = 100e3;
        let a = 10e3;
        let n = 10_000;
        let force: Vec<f64> = (0..n)
            .map(|i| q + a * (2.0 * std::f64::consts::PI * i as f64 / n as f64 * 5.0).sin())
            .collect();
        let w = WheelHistory {
            name: "w".into(),
            rail: 0,
            x_offset: 0.0,
            static_load: q,
            force,
            filtered: None,
        };
        let pos: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let s = wheel_statistics_of(
            &w,
            &pos,
            &PostParams {
                percentile: Some(0.5),
                ..Default::default()
            },
        )
        .unwrap();
        assert!((s.max - (q + a)).abs() < 1.0);
        assert!((s.dlf_percent - 10.0).abs() < 1e-3);
        assert!((s.sd - a / 2f64.sqrt()).abs() < 1e-3 * a);
        assert!((s.cv_percent - 100.0 * a / (2f64.sqrt() * q)).abs() < 1e-2);
        assert!(s.dlf_percentile_percent.unwrap().abs() < 0.05);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 1.0), Some(4.0));
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), Some(2.5));
        assert!(PostParams {
            percentile: Some(1.5),
            ..Default::default()
        }
        .validate()
        .is_err());
    }
}
