//! Per-wheel statistics of a (filtered) wheel-force history: min, max, mean, sd, CV and the
//! dissertation's dynamic loading factor.
//!
//! DLF = max/base − 1 with the base of [`DlfDefinition`]: by default the mean of the record,
//! which is what the dissertation's printed numbers are (Table 34: 121.4/103.8 kN → 17.0 %,
//! 122.5/104.0 kN → 17.8 %; dividing by the 105 kN its caption states would give 15.6 and
//! 16.7 %). The other definition divides by a static wheel load; a stated load above the one
//! the vehicle's masses give makes an unexcited run's DLF negative, which is why it is an
//! option and not the default.
//!
//! Percentile option: DLF_p = Q_p/base − 1 with Q_p the p-quantile of the samples (linear
//! interpolation between order statistics, the "type 7" definition), e.g. p = 0.9985 for the
//! one-sided 3σ level of a normal distribution. The maximum is sensitive to a single sample;
//! the percentile is not. `p = 1` gives the plain DLF.

use crate::cosim::{CosimOutput, WheelHistory};
use crate::error::{param, positive, DynError, DynResult};
use serde::{Deserialize, Serialize};

/// What the maximum of the DLF is divided by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DlfDefinition {
    /// DLF = max/mean − 1, the mean of the evaluated record: the dissertation's arithmetic
    /// (Tables 34 and 36). Never negative.
    #[default]
    MaxOverMean,
    /// DLF = max/static − 1 with [`PostParams::static_load`], else the wheel's own static
    /// load: the definition the dissertation's text states but its tables do not use.
    MaxOverStatic,
}

impl DlfDefinition {
    /// The formula as a report prints it.
    pub fn formula(self) -> &'static str {
        match self {
            DlfDefinition::MaxOverMean => "max/mean − 1",
            DlfDefinition::MaxOverStatic => "max/static − 1",
        }
    }

    /// The base of a record with this mean and static load (N).
    pub fn base(self, mean: f64, static_load: f64) -> f64 {
        match self {
            DlfDefinition::MaxOverMean => mean,
            DlfDefinition::MaxOverStatic => static_load,
        }
    }
}

/// 100·(value/base − 1), %: the DLF of a maximum (or quantile) over its base.
pub fn dlf_percent(value: f64, base: f64) -> f64 {
    100.0 * (value / base - 1.0)
}

/// Parameters of [`wheel_statistics`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// What the DLF divides by (default: the mean, as the dissertation's tables).
    pub dlf: DlfDefinition,
    /// Static wheel load of [`DlfDefinition::MaxOverStatic`] (N); `None` = the run's own
    /// static load of each wheel.
    pub static_load: Option<f64>,
}

impl Default for PostParams {
    fn default() -> Self {
        PostParams {
            from_position: f64::NEG_INFINITY,
            to_position: f64::INFINITY,
            use_filtered: true,
            percentile: None,
            dlf: DlfDefinition::default(),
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// The wheel's own static load (N): the static equilibrium the run starts from.
    pub static_load: f64,
    /// The definition of the DLF.
    pub dlf: DlfDefinition,
    /// What the DLF divides by (N): the mean, or the declared static load (else the wheel's
    /// own).
    pub dlf_base: f64,
    /// DLF = 100·(max/base − 1) (%).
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
    let base = params
        .dlf
        .base(s.mean, params.static_load.unwrap_or(w.static_load));
    if !positive(base) {
        return Err(DynError::Input {
            input: format!("wheel '{}'", w.name),
            what: format!(
                "the DLF's base ({}) is {base} N; it must be > 0",
                params.dlf.formula()
            ),
        });
    }
    let dlf_percentile_percent = params
        .percentile
        .and_then(|p| quantile(&x, p))
        .map(|q| dlf_percent(q, base));
    Ok(WheelStatistics {
        wheel: w.name.clone(),
        count: s.count,
        min: s.min,
        max: s.max,
        mean: s.mean,
        sd: s.sd,
        cv_percent: s.cv_percent,
        static_load: w.static_load,
        dlf: params.dlf,
        dlf_base: base,
        dlf_percent: dlf_percent(s.max, base),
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

    /// Five periods of a sine of amplitude `a` around `mean` over 10 000 samples, one per
    /// metre, on a wheel whose own static load is `static_load`.
    fn sine_history(mean: f64, a: f64, static_load: f64) -> (WheelHistory, Vec<f64>) {
        let n = 10_000;
        let force: Vec<f64> = (0..n)
            .map(|i| mean + a * (2.0 * std::f64::consts::PI * i as f64 / n as f64 * 5.0).sin())
            .collect();
        let w = WheelHistory {
            name: "w".into(),
            rail: 0,
            x_offset: 0.0,
            static_load,
            force,
            filtered: None,
        };
        (w, (0..n).map(|i| i as f64).collect())
    }

    /// A sine of amplitude A around the static load Q: max = Q + A, DLF = A/Q, sd = A/√2,
    /// CV = 100·A/(√2·Q); the median of a symmetric set is its centre.
    #[test]
    fn sine_statistics() {
        let q = 100e3;
        let a = 10e3;
        let (w, pos) = sine_history(q, a, q);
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

    /// The same record under both definitions: a sine of amplitude A around a mean M = 100 kN
    /// on a wheel whose own static load is 98 kN. max/mean − 1 = A/M whatever is declared;
    /// max/static − 1 divides by the declared 105 kN, else by the wheel's 98 kN; a percentile
    /// follows its definition's base.
    #[test]
    fn both_dlf_definitions() {
        let (mean, a, own) = (100e3, 10e3, 98e3);
        let (w, pos) = sine_history(mean, a, own);
        let stats = |dlf, static_load| {
            wheel_statistics_of(
                &w,
                &pos,
                &PostParams {
                    percentile: Some(0.5),
                    dlf,
                    static_load,
                    ..Default::default()
                },
            )
            .unwrap()
        };
        let by_mean = stats(DlfDefinition::MaxOverMean, Some(105e3));
        assert_eq!(by_mean.dlf_base, by_mean.mean);
        assert!((by_mean.dlf_percent - 10.0).abs() < 1e-3);
        assert!(by_mean.dlf_percentile_percent.unwrap().abs() < 0.05);
        assert_eq!(by_mean.static_load, own);
        let declared = stats(DlfDefinition::MaxOverStatic, Some(105e3));
        assert_eq!(declared.dlf_base, 105e3);
        assert!((declared.dlf_percent - 100.0 * (110.0 / 105.0 - 1.0)).abs() < 1e-3);
        assert!(
            (declared.dlf_percentile_percent.unwrap() - 100.0 * (100.0 / 105.0 - 1.0)).abs() < 0.05
        );
        let own_load = stats(DlfDefinition::MaxOverStatic, None);
        assert_eq!(own_load.dlf_base, own);
        assert!((own_load.dlf_percent - 100.0 * (110.0 / 98.0 - 1.0)).abs() < 1e-3);
        // The definition moves only the DLF.
        for s in [&declared, &own_load] {
            assert_eq!(
                (s.min, s.max, s.mean, s.sd),
                (by_mean.min, by_mean.max, by_mean.mean, by_mean.sd)
            );
        }
        assert_eq!(DlfDefinition::default(), DlfDefinition::MaxOverMean);
        assert_eq!(format!("{:.1}", dlf_percent(121.4, 103.8)), "17.0");
    }
}
