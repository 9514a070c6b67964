//! Post-processing of a run: the wheel-force low-pass (EN 14363: 20 Hz, 4th-order
//! Butterworth, zero phase), decimation to the output sampling, per-wheel statistics, energy
//! spectral density and the statistical frequency distribution.
//!
//! - The filter runs at the full integration rate, before decimation, so decimating the
//!   filtered force by taking every n-th sample aliases nothing.
//! - ESD: `dvti_signal::periodogram`, i.e. |Δt·X_k|² divided by the record duration, in
//!   kN²/Hz, the dissertation's axis unit (its "ESD" is the mean-power density of the
//!   record); mean removed, over the evaluation window. For the figures and data it is
//!   averaged over logarithmic bands ([`BANDS_PER_DECADE`] per decade; below the band width the
//!   raw bins are kept).
//! - Frequency distribution: counts per [`HISTOGRAM_BIN_KN`] bin as % of the window's samples.
//! - DLF = max/mean − 1 (the dissertation's arithmetic, Tables 34/36) or, by the scenario's
//!   `dlf = max_over_static`, max/static − 1 (`dvti_dyn::DlfDefinition`); DLF_p from the
//!   [`PERCENTILE`] quantile over the same base is reported beside it (the percentile option).

use dvti_signal::{design, filtfilt, ButterworthSpec, Detrend, FilterKind, FiltfiltParams};
use serde::{Deserialize, Serialize};

/// Logarithmic bands per decade of the plotted spectra.
pub const BANDS_PER_DECADE: f64 = 40.0;
/// Bin width of the frequency distribution, kN.
pub const HISTOGRAM_BIN_KN: f64 = 2.5;
/// Quantile of the percentile DLF (one-sided 3σ of a normal distribution).
pub const PERCENTILE: f64 = 0.9985;

/// A spectrum on (possibly banded) frequencies.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Frequencies (band centres, geometric), Hz.
    pub frequency_hz: Vec<f64>,
    /// Density, kN²/Hz.
    pub density: Vec<f64>,
    /// Resolution of the unbanded periodogram, Hz.
    pub resolution_hz: f64,
}

impl Spectrum {
    /// (f, density) pairs with f in [lo, hi].
    pub fn points(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        self.frequency_hz
            .iter()
            .copied()
            .zip(self.density.iter().copied())
            .filter(|(f, _)| *f >= lo && *f <= hi)
            .collect()
    }

    /// Frequency of the largest density in [lo, hi], Hz.
    pub fn peak(&self, lo: f64, hi: f64) -> Option<(f64, f64)> {
        self.points(lo, hi)
            .into_iter()
            .fold(None, |best: Option<(f64, f64)>, p| match best {
                Some(b) if b.1 >= p.1 => Some(b),
                _ => Some(p),
            })
    }
}

/// A statistical frequency distribution.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Bin edges, kN.
    pub edges_kn: Vec<f64>,
    /// Share of samples per bin, %.
    pub percent: Vec<f64>,
    /// Samples counted.
    pub samples: usize,
}

/// Zero-phase Butterworth low-pass of every series at `rate` Hz.
pub fn low_pass(
    series: &[&[f64]],
    rate: f64,
    cutoff: f64,
    order: usize,
) -> Result<Vec<Vec<f64>>, String> {
    let sos = design(&ButterworthSpec {
        order,
        kind: FilterKind::LowPass { cutoff_hz: cutoff },
        sample_rate_hz: rate,
    })
    .map_err(|e| e.to_string())?;
    series
        .iter()
        .map(|x| filtfilt(&sos, x, &FiltfiltParams::default()).map_err(|e| e.to_string()))
        .collect()
}

/// Every `n`-th sample, from the first.
pub fn decimate(x: &[f64], n: usize) -> Vec<f64> {
    x.iter().step_by(n.max(1)).copied().collect()
}

/// The samples whose position lies in [from, to].
pub fn window(x: &[f64], position: &[f64], from: f64, to: f64) -> Vec<f64> {
    x.iter()
        .zip(position)
        .filter(|(_, p)| **p >= from && **p <= to)
        .map(|(v, _)| *v)
        .collect()
}

/// Periodogram (kN²/Hz) of a force record in N, mean removed.
pub fn esd(force_n: &[f64], rate: f64) -> Result<dvti_signal::Spectrum, String> {
    let kn: Vec<f64> = force_n.iter().map(|f| f / 1e3).collect();
    dvti_signal::periodogram(&kn, rate, Detrend::Mean).map_err(|e| e.to_string())
}

/// Averages a spectrum over logarithmic bands from `lo` to `hi` Hz (empty bands skipped).
pub fn banded(s: &dvti_signal::Spectrum, lo: f64, hi: f64) -> Spectrum {
    let mut out = Spectrum {
        resolution_hz: s.resolution,
        ..Spectrum::default()
    };
    if !(lo > 0.0 && hi > lo) {
        return out;
    }
    let ratio = 10f64.powf(1.0 / BANDS_PER_DECADE);
    let mut edge = lo;
    let mut k = 0;
    let n = s.frequency.len();
    while k < n && s.frequency[k] < lo {
        k += 1;
    }
    while edge < hi && k < n {
        let top = (edge * ratio).min(hi);
        let (mut sum, mut count) = (0.0, 0usize);
        let mut fsum = 0.0;
        while k < n && s.frequency[k] < top {
            sum += s.density[k];
            fsum += s.frequency[k];
            count += 1;
            k += 1;
        }
        if count > 0 {
            // Bands narrower than a bin keep the bin's own frequency.
            let centre = if count == 1 {
                fsum
            } else {
                (edge * top).sqrt()
            };
            out.frequency_hz.push(centre);
            out.density.push(sum / count as f64);
        }
        edge = top;
    }
    out
}

/// Histogram of a force record (N) in [`HISTOGRAM_BIN_KN`] bins covering it.
pub fn distribution(force_n: &[f64]) -> Result<Distribution, String> {
    let kn: Vec<f64> = force_n.iter().map(|f| f / 1e3).collect();
    let (lo, hi) = kn
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return Err("no samples".into());
    }
    let w = HISTOGRAM_BIN_KN;
    let first = (lo / w).floor() * w;
    let mut bins = ((hi - first) / w).floor() as usize + 1;
    if bins > 10_000 {
        bins = 10_000;
    }
    let edges: Vec<f64> = (0..=bins).map(|i| first + w * i as f64).collect();
    let h = dvti_signal::histogram(&kn, &edges).map_err(|e| e.to_string())?;
    Ok(Distribution {
        edges_kn: h.edges,
        percent: h.percent,
        samples: h.total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 5 Hz sine of amplitude 2 kN: its periodogram integrates to the mean square (2 kN²)
    /// and peaks at 5 Hz; the banded spectrum keeps the peak's band.
    #[test]
    fn periodogram_of_a_sine() {
        let fs = 200.0;
        let x: Vec<f64> = (0..4000)
            .map(|i| 100e3 + 2e3 * (2.0 * std::f64::consts::PI * 5.0 * i as f64 / fs).sin())
            .collect();
        let s = esd(&x, fs).unwrap();
        let total = s.integrate(0.0, fs / 2.0);
        assert!((total - 2.0).abs() < 1e-9, "{total}");
        let b = banded(&s, 0.1, 100.0);
        let (f, _) = b.peak(1.0, 50.0).unwrap();
        assert!((f / 5.0 - 1.0).abs() < 0.03, "{f}");
    }

    /// Every sample lands in a bin; the shares add up to 100 %.
    #[test]
    fn distribution_covers_every_sample() {
        let x: Vec<f64> = (0..1000).map(|i| 95e3 + 10.0 * i as f64).collect();
        let d = distribution(&x).unwrap();
        let sum: f64 = d.percent.iter().sum();
        assert!((sum - 100.0).abs() < 1e-9);
        assert_eq!(d.edges_kn.first(), Some(&95.0));
        assert!(*d.edges_kn.last().unwrap() >= 104.99);
    }
}
