//! Basic statistics (min, max, mean, sd, CV, spread), the moving standard deviation (e.g. the
//! sd of track geometry over a sliding 100 m window) and the "statistical frequency
//! distribution" (histogram with declared bins, as a percentage of samples).
//!
//! The standard deviation is the sample sd with divisor `n − 1`, as Excel's `STDEV` and
//! MATLAB's `std` compute it (the dissertation's tools).

use crate::error::{check_finite, check_len, check_positive, Result, SignalError};
use serde::Serialize;

/// Summary statistics of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Number of samples.
    pub count: usize,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (divisor n − 1; 0 for a single sample).
    pub sd: f64,
    /// Coefficient of variation 100·sd/|mean| in %; 0 when every value is 0 (a zero mean with
    /// spread is an error from [`summary`], never an infinite CV).
    pub cv_percent: f64,
    /// Spread max − min (the dissertation's "vertical spread").
    pub spread: f64,
}

/// Summary statistics; the CV is computed only if the mean is non-zero, otherwise it is 0
/// when all values are 0 and an error otherwise.
pub fn summary(what: &str, x: &[f64]) -> Result<Summary> {
    check_finite(what, x)?;
    check_len(what, x, 1)?;
    let n = x.len();
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in x {
        min = min.min(v);
        max = max.max(v);
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let cv_percent = if mean != 0.0 {
        100.0 * sd / mean.abs()
    } else if sd == 0.0 {
        0.0
    } else {
        return Err(SignalError::Degenerate {
            what: what.to_string(),
            detail: "mean is 0 with non-zero spread, so the CV is undefined".to_string(),
        });
    };
    Ok(Summary {
        count: n,
        min,
        max,
        mean,
        sd,
        cv_percent,
        spread: max - min,
    })
}

/// Sample standard deviation (divisor n − 1) of a finite slice with at least two samples.
pub fn sample_sd(what: &str, x: &[f64]) -> Result<f64> {
    check_len(what, x, 2)?;
    summary(what, x).map(|s| s.sd)
}

/// Root mean square of a slice (0 for an empty slice).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    }
}

/// Sample sd over every full window of `window` consecutive samples (divisor `window − 1`).
/// Element `i` covers samples `i..i+window`; the output has `len − window + 1` values.
///
/// Uses running sums of the globally centred data, re-summed exactly at every window start
/// multiple so that rounding cannot accumulate over long records.
pub fn moving_sd(x: &[f64], window: usize) -> Result<Vec<f64>> {
    check_finite("moving sd input", x)?;
    if window < 2 {
        return Err(SignalError::InvalidParameter {
            name: "window",
            value: window as f64,
            reason: "a moving sd needs a window of at least 2 samples".to_string(),
        });
    }
    check_len("moving sd input", x, window)?;
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let c: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let nwin = c.len() - window + 1;
    let w = window as f64;
    let mut out = Vec::with_capacity(nwin);
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..nwin {
        if i % window == 0 {
            s1 = c[i..i + window].iter().sum();
            s2 = c[i..i + window].iter().map(|v| v * v).sum();
        } else {
            let (old, new) = (c[i - 1], c[i + window - 1]);
            s1 += new - old;
            s2 += new * new - old * old;
        }
        let var = ((s2 - s1 * s1 / w) / (w - 1.0)).max(0.0);
        out.push(var.sqrt());
    }
    Ok(out)
}

/// Moving sd of a profile sampled at `step` over windows of `length` (same unit), e.g. the
/// 100 m sd of track geometry. Returns (window-centre positions relative to the first sample,
/// sd values).
pub fn moving_sd_over_length(x: &[f64], step: f64, length: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    check_positive("step", step)?;
    check_positive("length", length)?;
    let window = (length / step).round() as usize + 1;
    let sd = moving_sd(x, window)?;
    let half = (window - 1) as f64 * step / 2.0;
    let centres = (0..sd.len()).map(|i| i as f64 * step + half).collect();
    Ok((centres, sd))
}

/// Histogram with declared bin edges.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    /// Bin edges, strictly increasing (`bins + 1` values). Bin i is `[edges[i], edges[i+1])`,
    /// the last bin also includes its upper edge.
    pub edges: Vec<f64>,
    /// Samples per bin.
    pub counts: Vec<usize>,
    /// Samples per bin as a percentage of all samples (including those outside the edges).
    pub percent: Vec<f64>,
    /// Samples below the first edge.
    pub below: usize,
    /// Samples above the last edge.
    pub above: usize,
    /// Total number of samples.
    pub total: usize,
}

/// Statistical frequency distribution: counts per declared bin as a percentage of samples.
pub fn histogram(x: &[f64], edges: &[f64]) -> Result<Histogram> {
    check_finite("histogram input", x)?;
    check_finite("histogram edges", edges)?;
    if edges.len() < 2 {
        return Err(SignalError::InvalidParameter {
            name: "edges",
            value: edges.len() as f64,
            reason: "a histogram needs at least two edges".to_string(),
        });
    }
    if let Some(i) = edges.windows(2).position(|w| w[1] <= w[0]) {
        return Err(SignalError::InvalidParameter {
            name: "edges",
            value: edges[i + 1],
            reason: format!("edges must increase strictly (edge {} ≤ edge {})", i + 1, i),
        });
    }
    let nb = edges.len() - 1;
    let mut counts = vec![0usize; nb];
    let (mut below, mut above) = (0, 0);
    let last = edges[nb];
    for &v in x {
        if v < edges[0] {
            below += 1;
        } else if v > last {
            above += 1;
        } else {
            // First edge greater than v, minus one; v == last goes into the final bin.
            let idx = edges
                .partition_point(|e| *e <= v)
                .saturating_sub(1)
                .min(nb - 1);
            counts[idx] += 1;
        }
    }
    let total = x.len();
    let percent = counts
        .iter()
        .map(|c| {
            if total > 0 {
                100.0 * *c as f64 / total as f64
            } else {
                0.0
            }
        })
        .collect();
    Ok(Histogram {
        edges: edges.to_vec(),
        counts,
        percent,
        below,
        above,
        total,
    })
}

/// `bins + 1` equally spaced edges from `lo` to `hi`.
pub fn uniform_edges(lo: f64, hi: f64, bins: usize) -> Result<Vec<f64>> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || bins == 0 {
        return Err(SignalError::InvalidParameter {
            name: "bins",
            value: bins as f64,
            reason: format!("need lo < hi (got {lo}, {hi}) and at least one bin"),
        });
    }
    let w = (hi - lo) / bins as f64;
    Ok((0..=bins)
        .map(|i| if i == bins { hi } else { lo + w * i as f64 })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_known_sample() {
        // Reference by hand: mean 4, sample variance 32/7 for [2,4,4,4,5,5,7,9].
        let s = summary("x", &[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!(s.count, 8);
        assert_eq!((s.min, s.max, s.spread), (2.0, 9.0, 7.0));
        assert!((s.mean - 5.0).abs() < 1e-15);
        assert!((s.sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-14);
        assert!((s.cv_percent - 100.0 * (32.0f64 / 7.0).sqrt() / 5.0).abs() < 1e-12);
        assert!(summary("e", &[]).is_err());
        assert!(summary("z", &[-1.0, 1.0]).is_err());
    }

    #[test]
    fn moving_sd_matches_direct_computation() {
        let x: Vec<f64> = (0..5000)
            .map(|i| 1e3 + (i as f64 * 0.37).sin() + 0.001 * i as f64)
            .collect();
        let w = 101;
        let m = moving_sd(&x, w).unwrap();
        assert_eq!(m.len(), x.len() - w + 1);
        for i in [0usize, 1, 77, 2500, m.len() - 1] {
            let direct = sample_sd("w", &x[i..i + w]).unwrap();
            // Reference: two-pass sd of the same window, 1e-9 relative.
            assert!(
                (m[i] - direct).abs() < 1e-9 * direct,
                "i={i}: {} vs {direct}",
                m[i]
            );
        }
        let (c, s) = moving_sd_over_length(&x, 0.01, 1.0).unwrap();
        assert_eq!(s.len(), x.len() - 100);
        assert!((c[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn histogram_percentages() {
        let x = [0.0, 0.5, 1.0, 1.5, 2.0, 2.0, -1.0, 3.5];
        let h = histogram(&x, &[0.0, 1.0, 2.0]).unwrap();
        assert_eq!(h.counts, vec![2, 4]);
        assert_eq!((h.below, h.above, h.total), (1, 1, 8));
        assert_eq!(h.percent, vec![25.0, 50.0]);
        assert!(histogram(&x, &[1.0, 1.0]).is_err());
        let e = uniform_edges(80.0, 130.0, 5).unwrap();
        assert_eq!(e, vec![80.0, 90.0, 100.0, 110.0, 120.0, 130.0]);
    }
}
