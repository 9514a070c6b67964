//! Spectra of sampled signals: energy spectral density of a finite record, the periodogram
//! (mean-power density of the record) and Welch's averaged PSD.
//!
//! All densities are one-sided (non-negative frequencies, interior bins doubled). Frequencies
//! are in cycles per unit of the sampling variable: Hz for time signals sampled at `fs` Hz,
//! 1/m for spatial signals sampled at `1/step` samples per metre. [`Spectrum::to_angular`]
//! converts a spatial PSD to the ORE/ERRI convention (Ω in rad/m, density per rad/m).

use crate::error::{check_finite, check_len, check_positive, Result, SignalError};
use crate::fft::{rfft_with, Complex64};
use realfft::RealFftPlanner;
use serde::Serialize;
use std::f64::consts::PI;

/// A one-sided spectral density on a frequency grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies (Hz, 1/m, or rad/m after [`Spectrum::to_angular`]).
    pub frequency: Vec<f64>,
    /// Density per unit of `frequency` (e.g. kN²·s/Hz for an ESD, kN²/Hz for a PSD).
    pub density: Vec<f64>,
    /// Bin width of the grid (same unit as `frequency`).
    pub resolution: f64,
}

impl Spectrum {
    /// ∫ density d(frequency) over `[lo, hi]` by the rectangle rule on the bins whose centre
    /// lies inside the interval (the rule that makes Parseval's identity exact).
    pub fn integrate(&self, lo: f64, hi: f64) -> f64 {
        self.frequency
            .iter()
            .zip(&self.density)
            .filter(|(f, _)| **f >= lo && **f <= hi)
            .map(|(_, d)| d * self.resolution)
            .sum()
    }

    /// Converts a density over cyclic frequency f to one over angular frequency Ω = 2πf:
    /// `S_Ω(Ω) = S_f(f)/(2π)`, so that ∫S_Ω dΩ = ∫S_f df.
    pub fn to_angular(&self) -> Spectrum {
        Spectrum {
            frequency: self.frequency.iter().map(|f| 2.0 * PI * f).collect(),
            density: self.density.iter().map(|d| d / (2.0 * PI)).collect(),
            resolution: 2.0 * PI * self.resolution,
        }
    }
}

/// Trend removed from each record or segment before the transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Detrend {
    /// Transform the data as given.
    None,
    /// Subtract the mean.
    Mean,
    /// Subtract the least-squares straight line.
    Linear,
}

/// Data window applied to each Welch segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Window {
    /// Rectangular (no taper), as in the dissertation's vibration analysis.
    Rectangular,
    /// Periodic Hann window, `w_n = 0.5 − 0.5·cos(2πn/N)`.
    Hann,
}

impl Window {
    /// Window samples for a segment of `n` points.
    pub fn samples(&self, n: usize) -> Vec<f64> {
        match self {
            Window::Rectangular => vec![1.0; n],
            Window::Hann => (0..n)
                .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos())
                .collect(),
        }
    }
}

/// Subtracts the requested trend from `x` in place.
pub fn detrend(x: &mut [f64], kind: Detrend) {
    let n = x.len();
    if n == 0 {
        return;
    }
    match kind {
        Detrend::None => {}
        Detrend::Mean => {
            let m = x.iter().sum::<f64>() / n as f64;
            x.iter_mut().for_each(|v| *v -= m);
        }
        Detrend::Linear => {
            let tm = (n as f64 - 1.0) / 2.0;
            let m = x.iter().sum::<f64>() / n as f64;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (i, v) in x.iter().enumerate() {
                let t = i as f64 - tm;
                sxy += t * (v - m);
                sxx += t * t;
            }
            let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
            for (i, v) in x.iter_mut().enumerate() {
                *v -= m + slope * (i as f64 - tm);
            }
        }
    }
}

/// One-sided scaling of |X_k|²: interior bins doubled, DC and (even-length) Nyquist not.
fn one_sided_factor(k: usize, n: usize) -> f64 {
    if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
        1.0
    } else {
        2.0
    }
}

/// Energy spectral density of a finite record, `E(f_k) = c_k·|Δt·X_k|²` (unit²·s/Hz, e.g.
/// kN²·s/Hz for a wheel force), with `c_k` the one-sided factor. Parseval holds exactly:
/// `Σ x_n²·Δt = Σ_k E(f_k)·Δf` with `Δf = 1/(N·Δt)`.
///
/// The dissertation labels its ESD axis "kN²/Hz"; that is [`periodogram`] (this ESD divided
/// by the record duration). Both are offered so the report can state which it plots.
pub fn energy_spectral_density(x: &[f64], sample_rate: f64, trend: Detrend) -> Result<Spectrum> {
    check_positive("sample_rate", sample_rate)?;
    check_finite("ESD input", x)?;
    check_len("ESD input", x, 2)?;
    let n = x.len();
    let dt = 1.0 / sample_rate;
    let mut data = x.to_vec();
    detrend(&mut data, trend);
    let mut planner = RealFftPlanner::<f64>::new();
    let spec = rfft_with(&mut planner, &data);
    let df = sample_rate / n as f64;
    Ok(Spectrum {
        frequency: (0..spec.len()).map(|k| k as f64 * df).collect(),
        density: spec
            .iter()
            .enumerate()
            .map(|(k, c)| one_sided_factor(k, n) * c.norm_sqr() * dt * dt)
            .collect(),
        resolution: df,
    })
}

/// Periodogram of the whole record: ESD divided by the duration `N·Δt` (unit²/Hz). Its
/// integral is the mean square of the (detrended) record.
pub fn periodogram(x: &[f64], sample_rate: f64, trend: Detrend) -> Result<Spectrum> {
    let mut s = energy_spectral_density(x, sample_rate, trend)?;
    let duration = x.len() as f64 / sample_rate;
    s.density.iter_mut().for_each(|d| *d /= duration);
    Ok(s)
}

/// Welch PSD settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WelchParams {
    /// Samples per segment (≥ 8); sets the resolution `fs/segment_len`.
    pub segment_len: usize,
    /// Overlap between segments as a fraction in [0, 0.95].
    pub overlap: f64,
    /// Window applied to each segment.
    pub window: Window,
    /// Trend removed from each segment.
    pub detrend: Detrend,
}

impl Default for WelchParams {
    /// 1024-point Hann segments, 50 % overlap, mean removed.
    fn default() -> Self {
        Self {
            segment_len: 1024,
            overlap: 0.5,
            window: Window::Hann,
            detrend: Detrend::Mean,
        }
    }
}

impl WelchParams {
    /// Checks segment length and overlap.
    pub fn validate(&self) -> Result<()> {
        if self.segment_len < 8 {
            return Err(SignalError::InvalidParameter {
                name: "segment_len",
                value: self.segment_len as f64,
                reason: "Welch segments need at least 8 samples".to_string(),
            });
        }
        if !(0.0..=0.95).contains(&self.overlap) {
            return Err(SignalError::InvalidParameter {
                name: "overlap",
                value: self.overlap,
                reason: "overlap must lie in [0, 0.95]".to_string(),
            });
        }
        Ok(())
    }
}

/// Statistics of a Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WelchStats {
    /// Segments averaged.
    pub segments: usize,
    /// Hop between segment starts (samples).
    pub hop: usize,
    /// Equivalent noise bandwidth of the window in bins (1 rect, 1.5 Hann).
    pub enbw_bins: f64,
}

/// Welch PSD: averages `c_k·|X_w,k|²/(fs·Σw²)` over overlapping windowed segments (density
/// scaling, one-sided, unit²/Hz). A white noise of variance σ² gives the level `2σ²/fs`; a sine
/// of amplitude A integrates to A²/2 over its peak.
pub fn welch(x: &[f64], sample_rate: f64, params: &WelchParams) -> Result<(Spectrum, WelchStats)> {
    params.validate()?;
    check_positive("sample_rate", sample_rate)?;
    check_finite("Welch input", x)?;
    let m = params.segment_len;
    check_len("Welch input", x, m)?;
    let hop = ((m as f64 * (1.0 - params.overlap)).round() as usize).max(1);
    let w = params.window.samples(m);
    let wss: f64 = w.iter().map(|v| v * v).sum();
    let ws: f64 = w.iter().sum();
    let nbins = m / 2 + 1;
    let mut acc = vec![0.0; nbins];
    let mut planner = RealFftPlanner::<f64>::new();
    let mut segments = 0usize;
    let mut seg = vec![0.0; m];
    let mut start = 0usize;
    while start + m <= x.len() {
        seg.copy_from_slice(&x[start..start + m]);
        detrend(&mut seg, params.detrend);
        seg.iter_mut().zip(&w).for_each(|(v, wi)| *v *= wi);
        let spec: Vec<Complex64> = rfft_with(&mut planner, &seg);
        for (a, c) in acc.iter_mut().zip(&spec) {
            *a += c.norm_sqr();
        }
        segments += 1;
        start += hop;
    }
    let scale = 1.0 / (sample_rate * wss * segments as f64);
    let df = sample_rate / m as f64;
    let spectrum = Spectrum {
        frequency: (0..nbins).map(|k| k as f64 * df).collect(),
        density: acc
            .iter()
            .enumerate()
            .map(|(k, a)| a * scale * one_sided_factor(k, m))
            .collect(),
        resolution: df,
    };
    let stats = WelchStats {
        segments,
        hop,
        enbw_bins: m as f64 * wss / (ws * ws),
    };
    Ok((spectrum, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn parseval_holds_for_esd() {
        let fs = 500.0;
        for n in [1000usize, 1001] {
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    let t = i as f64 / fs;
                    105.0 + 7.0 * (2.0 * PI * 4.5 * t).sin() + 2.0 * (2.0 * PI * 20.0 * t).cos()
                })
                .collect();
            let e = energy_spectral_density(&x, fs, Detrend::None).unwrap();
            let time_energy: f64 = x.iter().map(|v| v * v / fs).sum();
            let freq_energy = e.integrate(0.0, fs);
            // Reference: Parseval's identity, exact up to rounding (1e-12 relative).
            assert!(
                (time_energy - freq_energy).abs() < 1e-12 * time_energy,
                "n={n}"
            );
            // Periodogram integrates to the mean square.
            let p = periodogram(&x, fs, Detrend::None).unwrap();
            let ms = time_energy * fs / n as f64;
            assert!((p.integrate(0.0, fs) - ms).abs() < 1e-12 * ms);
        }
    }

    #[test]
    fn welch_white_noise_level_and_sine_power() {
        let fs = 1000.0;
        let sigma = 0.3;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // Uniform noise on [−a, a] has variance a²/3.
        let a = sigma * 3f64.sqrt();
        let x: Vec<f64> = (0..400_000)
            .map(|_| a * (2.0 * rng.random::<f64>() - 1.0))
            .collect();
        let (s, st) = welch(&x, fs, &WelchParams::default()).unwrap();
        let level = 2.0 * sigma * sigma / fs;
        let inner: Vec<f64> = s.density[5..s.density.len() - 5].to_vec();
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        // Reference: one-sided white level 2σ²/fs; mean over 500 bins within 1 %.
        assert!(
            (mean / level - 1.0).abs() < 0.01,
            "mean level ratio {}",
            mean / level
        );
        assert_eq!(st.segments, (400_000 - 1024) / 512 + 1);
        assert!((st.enbw_bins - 1.5).abs() < 1e-12);

        // Sine of amplitude 2 at 125 Hz (on a bin) plus noise: power over ±3 bins = A²/2 + noise.
        let amp = 2.0;
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v + amp * (2.0 * PI * 125.0 * i as f64 / fs).sin())
            .collect();
        for window in [Window::Hann, Window::Rectangular] {
            let p = WelchParams {
                window,
                ..Default::default()
            };
            let (s, _) = welch(&y, fs, &p).unwrap();
            let power = s.integrate(125.0 - 3.0 * s.resolution, 125.0 + 3.0 * s.resolution);
            let noise = 7.0 * s.resolution * level;
            assert!(
                ((power - noise) / (amp * amp / 2.0) - 1.0).abs() < 0.01,
                "{window:?}: sine power {power}"
            );
        }
    }

    #[test]
    fn angular_conversion_preserves_integral() {
        let x: Vec<f64> = (0..512).map(|i| ((i * 37) % 17) as f64).collect();
        let s = periodogram(&x, 100.0, Detrend::Mean).unwrap();
        let a = s.to_angular();
        let i1 = s.integrate(0.0, 1e9);
        let i2 = a.integrate(0.0, 1e9);
        assert!((i1 - i2).abs() < 1e-12 * i1);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let x = vec![0.0; 100];
        assert!(welch(
            &x,
            10.0,
            &WelchParams {
                segment_len: 200,
                ..Default::default()
            }
        )
        .is_err());
        assert!(welch(
            &x,
            10.0,
            &WelchParams {
                overlap: 1.0,
                segment_len: 16,
                ..Default::default()
            }
        )
        .is_err());
        assert!(energy_spectral_density(&[1.0, f64::INFINITY], 1.0, Detrend::None).is_err());
    }
}
