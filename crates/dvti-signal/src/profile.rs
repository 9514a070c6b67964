//! Track irregularity profiles on a fixed step, and the operations a scenario combines them
//! with: sum of sources, section cut-out, cosine ramp-in, scaling to a target sd.

use crate::error::{check_finite, check_positive, Result, SignalError};
use crate::stats::summary;
use serde::Serialize;
use std::f64::consts::PI;

/// A profile sampled at `start_m + i·step_m` (values in m, e.g. vertical irregularity).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Profile {
    /// Position of the first sample (m).
    pub start_m: f64,
    /// Sample spacing (m), > 0.
    pub step_m: f64,
    /// Samples (m).
    pub values: Vec<f64>,
}

impl Profile {
    /// Builds a profile, checking the step and that every value is finite.
    pub fn new(start_m: f64, step_m: f64, values: Vec<f64>) -> Result<Self> {
        check_positive("step_m", step_m)?;
        if !start_m.is_finite() {
            return Err(SignalError::InvalidParameter {
                name: "start_m",
                value: start_m,
                reason: "must be finite".to_string(),
            });
        }
        check_finite("profile", &values)?;
        Ok(Self {
            start_m,
            step_m,
            values,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when the profile holds no samples.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Position of the last sample (m); equals `start_m` for an empty profile.
    pub fn end_m(&self) -> f64 {
        self.start_m + self.step_m * self.values.len().saturating_sub(1) as f64
    }

    /// Positions of all samples (m).
    pub fn positions(&self) -> Vec<f64> {
        (0..self.values.len())
            .map(|i| self.start_m + i as f64 * self.step_m)
            .collect()
    }

    /// Sample sd (divisor n − 1) of the values (m).
    pub fn sd(&self) -> Result<f64> {
        if self.values.len() < 2 {
            return Err(SignalError::TooShort {
                what: "profile".to_string(),
                needed: 2,
                got: self.values.len(),
            });
        }
        summary("profile", &self.values).map(|s| s.sd)
    }
}

/// Linear resampling onto `start_m + i·step_m`, i < `count`; every target position must lie
/// within the profile (no extrapolation). Use it to bring sources onto a common grid before
/// [`sum_profiles`].
pub fn resample_linear(
    profile: &Profile,
    start_m: f64,
    step_m: f64,
    count: usize,
) -> Result<Profile> {
    check_positive("step_m", step_m)?;
    if profile.len() < 2 {
        return Err(SignalError::TooShort {
            what: "profile to resample".to_string(),
            needed: 2,
            got: profile.len(),
        });
    }
    let end = start_m + step_m * count.saturating_sub(1) as f64;
    let tol = 1e-9 * profile.step_m;
    if !start_m.is_finite() || start_m < profile.start_m - tol || end > profile.end_m() + tol {
        return Err(SignalError::Mismatch {
            first: "resample grid".to_string(),
            second: "profile".to_string(),
            detail: format!(
                "grid {start_m} … {end} m is not inside the profile {} … {} m",
                profile.start_m,
                profile.end_m()
            ),
        });
    }
    let last = profile.len() - 1;
    let values = (0..count)
        .map(|i| {
            let u = ((start_m + i as f64 * step_m - profile.start_m) / profile.step_m)
                .clamp(0.0, last as f64);
            let k = (u.floor() as usize).min(last - 1);
            let t = u - k as f64;
            profile.values[k] * (1.0 - t) + profile.values[k + 1] * t
        })
        .collect();
    Profile::new(start_m, step_m, values)
}

/// Relative tolerance for two steps or grid positions to count as equal.
const GRID_TOL: f64 = 1e-9;

/// Sum of sources sampled on the same grid (same step, same start). The result covers the
/// common overlap; a different step or a start off the common grid is an error.
pub fn sum_profiles(parts: &[&Profile]) -> Result<Profile> {
    let Some(first) = parts.first() else {
        return Err(SignalError::InvalidParameter {
            name: "parts",
            value: 0.0,
            reason: "a sum needs at least one profile".to_string(),
        });
    };
    let step = first.step_m;
    let mut start = first.start_m;
    let mut end = first.end_m();
    for (i, p) in parts.iter().enumerate() {
        if (p.step_m - step).abs() > GRID_TOL * step {
            return Err(SignalError::Mismatch {
                first: "profile 0".to_string(),
                second: format!("profile {i}"),
                detail: format!("step {} m vs {} m; resample one of them", step, p.step_m),
            });
        }
        let offset = (p.start_m - first.start_m) / step;
        if (offset - offset.round()).abs() > 1e-6 {
            return Err(SignalError::Mismatch {
                first: "profile 0".to_string(),
                second: format!("profile {i}"),
                detail: format!(
                    "start {} m is not on the grid of profile 0 (start {} m, step {} m)",
                    p.start_m, first.start_m, step
                ),
            });
        }
        start = start.max(p.start_m);
        end = end.min(p.end_m());
    }
    if end < start - GRID_TOL * step {
        return Err(SignalError::Mismatch {
            first: "profile 0".to_string(),
            second: "the other profiles".to_string(),
            detail: "the profiles do not overlap".to_string(),
        });
    }
    let n = ((end - start) / step).round() as usize + 1;
    let mut values = vec![0.0; n];
    for p in parts {
        let off = ((start - p.start_m) / step).round() as usize;
        for (v, s) in values.iter_mut().zip(p.values.iter().skip(off)) {
            *v += s;
        }
    }
    Ok(Profile {
        start_m: start,
        step_m: step,
        values,
    })
}

/// Section cut-out: the samples with `from_m ≤ x ≤ to_m` (inclusive, to grid tolerance).
pub fn cut(profile: &Profile, from_m: f64, to_m: f64) -> Result<Profile> {
    if !(from_m.is_finite() && to_m.is_finite() && to_m > from_m) {
        return Err(SignalError::InvalidParameter {
            name: "to_m",
            value: to_m,
            reason: format!("cut needs from_m < to_m (got {from_m} … {to_m})"),
        });
    }
    let tol = 1e-6 * profile.step_m;
    if from_m < profile.start_m - tol || to_m > profile.end_m() + tol {
        return Err(SignalError::Mismatch {
            first: "cut".to_string(),
            second: "profile".to_string(),
            detail: format!(
                "section {from_m} … {to_m} m lies outside the profile {} … {} m",
                profile.start_m,
                profile.end_m()
            ),
        });
    }
    let i0 = ((from_m - profile.start_m) / profile.step_m - 1e-6)
        .ceil()
        .max(0.0) as usize;
    let i1 = ((to_m - profile.start_m) / profile.step_m + 1e-6).floor() as usize;
    let i1 = i1.min(profile.len().saturating_sub(1));
    let values = profile
        .values
        .get(i0..=i1)
        .map(|s| s.to_vec())
        .unwrap_or_default();
    Ok(Profile {
        start_m: profile.start_m + i0 as f64 * profile.step_m,
        step_m: profile.step_m,
        values,
    })
}

/// Cosine ramp-in over the first `length_m`: multiplies by `½(1 − cos(π·s/length))`, so the
/// vehicle enters on a perfect track and the excitation grows smoothly (no step input).
pub fn ramp_in(profile: &Profile, length_m: f64) -> Result<Profile> {
    check_positive("length_m", length_m)?;
    let mut out = profile.clone();
    for (i, v) in out.values.iter_mut().enumerate() {
        let s = i as f64 * profile.step_m;
        if s < length_m {
            *v *= 0.5 * (1.0 - (PI * s / length_m).cos());
        } else {
            break;
        }
    }
    Ok(out)
}

/// Scales a realisation so that its sample sd over its whole length equals `target_sd_m`
/// (e.g. the SR100-style stand-ins 0.20 / 0.82 / 1.77 mm of Table 37). Returns the scaled
/// profile and the factor applied.
pub fn scale_to_sd(profile: &Profile, target_sd_m: f64) -> Result<(Profile, f64)> {
    check_positive("target_sd_m", target_sd_m)?;
    let sd = profile.sd()?;
    if sd <= 0.0 {
        return Err(SignalError::Degenerate {
            what: "profile".to_string(),
            detail: "sd is 0, so it cannot be scaled to a target sd".to_string(),
        });
    }
    let factor = target_sd_m / sd;
    let mut out = profile.clone();
    out.values.iter_mut().for_each(|v| *v *= factor);
    Ok((out, factor))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(start: f64, n: usize, f: impl Fn(usize) -> f64) -> Profile {
        Profile::new(start, 0.01, (0..n).map(f).collect()).unwrap()
    }

    #[test]
    fn sum_cut_ramp_scale() {
        let a = p(0.0, 1001, |i| i as f64);
        let b = p(2.0, 1001, |_| 1.0);
        let s = sum_profiles(&[&a, &b]).unwrap();
        assert!((s.start_m - 2.0).abs() < 1e-12 && (s.end_m() - 10.0).abs() < 1e-9);
        assert_eq!(s.len(), 801);
        assert_eq!(s.values[0], 201.0);
        let bad = Profile::new(0.005, 0.01, vec![0.0; 10]).unwrap();
        assert!(sum_profiles(&[&a, &bad]).is_err());
        let c = cut(&a, 1.0, 2.0).unwrap();
        assert_eq!(c.len(), 101);
        assert_eq!(c.values[0], 100.0);
        assert!(cut(&a, 5.0, 20.0).is_err());
        let ones = p(0.0, 301, |_| 1.0);
        let r = ramp_in(&ones, 1.0).unwrap();
        assert_eq!(r.values[0], 0.0);
        assert!((r.values[50] - 0.5).abs() < 1e-12);
        assert_eq!(r.values[100], 1.0);
        let (sc, f) = scale_to_sd(&a, 0.82e-3).unwrap();
        assert!((sc.sd().unwrap() - 0.82e-3).abs() < 1e-15);
        assert!(f > 0.0);
        assert!(scale_to_sd(&ones, 1e-3).is_err());
        // Linear resampling reproduces a straight line exactly.
        let r = resample_linear(&a, 0.005, 0.02, 400).unwrap();
        assert!((r.values[10] - (0.005 + 10.0 * 0.02) / 0.01).abs() < 1e-9);
        assert!(resample_linear(&a, 5.0, 0.02, 400).is_err());
    }
}
