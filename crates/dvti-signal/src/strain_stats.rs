//! Statistics of axle-peak stresses across runs, per channel and per location (the
//! dissertation's CV-by-location figures 17–20 and Table 22).

use crate::error::{Result, SignalError};
use crate::stats::summary;
use crate::strain::StrainAnalysis;
use serde::Serialize;

/// Mean, sd and CV of the peak stresses at one channel or location.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakSummary {
    /// Channel name or location label.
    pub key: String,
    /// Position (m) (mean of the pooled channels' positions for a location).
    pub position_m: f64,
    /// Number of peaks pooled.
    pub count: usize,
    /// Mean peak stress (Pa).
    pub mean_pa: f64,
    /// Sample sd of the peak stresses (Pa); 0 for a single peak.
    pub sd_pa: f64,
    /// Coefficient of variation (%).
    pub cv_percent: f64,
    /// Largest peak stress (Pa).
    pub max_pa: f64,
}

/// Which axles to pool (e.g. the locomotive's first four): `None` pools all.
fn wanted(axles: Option<&[usize]>, j: usize) -> bool {
    axles.is_none_or(|a| a.contains(&j))
}

fn summarise(key: String, position_m: f64, values: &[f64]) -> Result<Option<PeakSummary>> {
    if values.is_empty() {
        return Ok(None);
    }
    let s = summary(&key, values)?;
    Ok(Some(PeakSummary {
        key,
        position_m,
        count: s.count,
        mean_pa: s.mean,
        sd_pa: s.sd,
        cv_percent: s.cv_percent,
        max_pa: s.max,
    }))
}

/// Pools the selected axles' peak stresses of every run per channel name (in the order the
/// names first appear). Channels without any peak are left out.
pub fn channel_statistics(
    runs: &[StrainAnalysis],
    axles: Option<&[usize]>,
) -> Result<Vec<PeakSummary>> {
    if runs.is_empty() {
        return Err(SignalError::InvalidParameter {
            name: "runs",
            value: 0.0,
            reason: "statistics need at least one analysed run".to_string(),
        });
    }
    let mut keys: Vec<(String, f64)> = Vec::new();
    for r in runs {
        for c in &r.channels {
            if !keys.iter().any(|(k, _)| *k == c.name) {
                keys.push((c.name.clone(), c.position_m));
            }
        }
    }
    let mut out = Vec::new();
    for (key, pos) in keys {
        let values: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.channels.iter().filter(|c| c.name == key))
            .flat_map(|c| {
                c.peaks
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| wanted(axles, *j))
                    .filter_map(|(_, p)| p.map(|p| p.stress_pa))
            })
            .collect();
        if let Some(s) = summarise(key, pos, &values)? {
            out.push(s);
        }
    }
    Ok(out)
}

/// As [`channel_statistics`], pooling all channels that share a location label.
pub fn location_statistics(
    runs: &[StrainAnalysis],
    axles: Option<&[usize]>,
) -> Result<Vec<PeakSummary>> {
    if runs.is_empty() {
        return Err(SignalError::InvalidParameter {
            name: "runs",
            value: 0.0,
            reason: "statistics need at least one analysed run".to_string(),
        });
    }
    let mut keys: Vec<String> = Vec::new();
    for r in runs {
        for c in &r.channels {
            if !keys.contains(&c.location) {
                keys.push(c.location.clone());
            }
        }
    }
    let mut out = Vec::new();
    for key in keys {
        let chans: Vec<_> = runs
            .iter()
            .flat_map(|r| r.channels.iter().filter(|c| c.location == key))
            .collect();
        let pos = chans.iter().map(|c| c.position_m).sum::<f64>() / chans.len().max(1) as f64;
        let values: Vec<f64> = chans
            .iter()
            .flat_map(|c| {
                c.peaks
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| wanted(axles, *j))
                    .filter_map(|(_, p)| p.map(|p| p.stress_pa))
            })
            .collect();
        if let Some(s) = summarise(key, pos, &values)? {
            out.push(s);
        }
    }
    Ok(out)
}
