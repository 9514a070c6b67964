//! What the report of a geometry profile shows, computed by the geometry stage: statistics
//! (sd, vertical spread, length, sd over a moving window) and a Welch PSD over the profile's
//! band compared with the ERRI guideline curves.

use crate::ir::Band;
use dvti_signal::{
    moving_sd_over_length, summary, welch, Detrend, Direction, ErriPsd, Level, Profile,
    SignalError, SpectralDensity, WelchParams, WelchStats, Window,
};
use serde::Serialize;

/// m²/(1/m) → mm²/(1/m).
const MM2: f64 = 1e6;
/// Window of the moving sd, m (the track-quality convention).
pub const MOVING_SD_WINDOW: f64 = 100.0;

/// Statistics and spectrum of a profile; a part that cannot be computed for it (a record
/// shorter than a spectrum needs) keeps the reason, which the report states.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryAnalysis {
    /// Statistics with the sd over a moving window.
    pub statistics: Result<GeometryStatistics, String>,
    /// The Welch PSD over the band.
    pub spectrum: Result<SpectrumSummary, String>,
}

/// The analysis of a profile over `band` against the ERRI curves of `direction`, with a
/// moving sd over `window_m`.
pub fn analyse(
    profile: &Profile,
    band: &Band,
    direction: Direction,
    window_m: f64,
) -> GeometryAnalysis {
    GeometryAnalysis {
        statistics: statistics(profile, window_m).map_err(|e| e.to_string()),
        spectrum: spectrum(profile, band, direction).map_err(|e| e.to_string()),
    }
}

/// Sd over a moving window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MovingSd {
    /// Window length, m.
    pub window_m: f64,
    /// Number of window positions (one per sample).
    pub windows: usize,
    /// Smallest sd, m.
    pub min_m: f64,
    /// Largest sd, m.
    pub max_m: f64,
    /// Mean of the sd over all window positions, m.
    pub mean_m: f64,
    /// Centre of the window with the largest sd, m (profile coordinates).
    pub max_at_m: f64,
}

/// Statistics of a profile (m), as the dissertation's Table 15.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryStatistics {
    /// Samples.
    pub samples: usize,
    /// Step, m.
    pub step_m: f64,
    /// First position, m.
    pub start_m: f64,
    /// Length from first to last sample, m.
    pub length_m: f64,
    /// Mean, m.
    pub mean_m: f64,
    /// Sample sd (divisor n − 1), m.
    pub sd_m: f64,
    /// Smallest value, m.
    pub min_m: f64,
    /// Largest value, m.
    pub max_m: f64,
    /// Vertical spread max − min, m (Table 15's "vertical spread").
    pub spread_m: f64,
    /// Sd over the moving window; `None` when the profile is shorter than the window.
    pub moving_sd: Option<MovingSd>,
}

/// Statistics of a profile with an sd over a moving `window_m`.
pub fn statistics(profile: &Profile, window_m: f64) -> Result<GeometryStatistics, SignalError> {
    let s = summary("geometry profile", &profile.values)?;
    let length_m = profile.end_m() - profile.start_m;
    let moving_sd = if length_m + 1e-9 * profile.step_m >= window_m {
        let (centres, sd) = moving_sd_over_length(&profile.values, profile.step_m, window_m)?;
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (i, v) in sd.iter().enumerate() {
            if *v > best.0 {
                best = (*v, i);
            }
        }
        Some(MovingSd {
            window_m,
            windows: sd.len(),
            min_m: sd.iter().copied().fold(f64::INFINITY, f64::min),
            max_m: best.0,
            mean_m: sd.iter().sum::<f64>() / sd.len() as f64,
            max_at_m: profile.start_m + centres.get(best.1).copied().unwrap_or(0.0),
        })
    } else {
        None
    };
    Ok(GeometryStatistics {
        samples: s.count,
        step_m: profile.step_m,
        start_m: profile.start_m,
        length_m,
        mean_m: s.mean,
        sd_m: s.sd,
        min_m: s.min,
        max_m: s.max,
        spread_m: s.spread,
        moving_sd,
    })
}

/// The Welch PSD of a profile over its band, and how it compares with the ERRI curves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumSummary {
    /// Welch settings.
    pub welch: WelchParams,
    /// Welch statistics (segments averaged).
    pub stats: WelchStats,
    /// Segment length, m.
    pub segment_m: f64,
    /// Wavenumber resolution, 1/m.
    pub resolution_per_m: f64,
    /// √(∫ PSD df) over all wavenumbers, m. By Parseval this is the Hann-weighted sd of the
    /// segments, so it checks the estimate against the profile's sd. (Over the band alone it
    /// would miss the Hann leakage across the lower band edge, where the ERRI shape holds a
    /// third of the variance between 33 and 50 m.)
    pub sd_from_psd_m: f64,
    /// Mean over the band's bins of estimate / ERRI low (1 = on the low curve).
    pub ratio_to_erri_low: f64,
    /// Mean over the band's bins of estimate / ERRI high.
    pub ratio_to_erri_high: f64,
    /// Bin wavenumbers inside the band, 1/m.
    pub wavenumber_per_m: Vec<f64>,
    /// Estimate at those bins, mm²/(1/m).
    pub density_mm2_m: Vec<f64>,
}

/// Welch settings for a profile: Hann segments of the first power of two covering twice the
/// longest wavelength (so the band's lower edge is resolved), halved until at least five
/// segments fit at 50 % overlap; the mean is removed per segment (the profiles are
/// band-limited, so there is no trend to remove, and a linear detrend would take out part of
/// the longest waves).
fn welch_params(n: usize, step: f64, band: &Band) -> WelchParams {
    let want = (2.0 * band.max_wavelength / step).ceil().clamp(8.0, 1e9) as usize;
    let mut seg = want.next_power_of_two();
    while seg > 8 && n < 3 * seg {
        seg /= 2;
    }
    WelchParams {
        segment_len: seg,
        overlap: 0.5,
        window: Window::Hann,
        detrend: Detrend::Mean,
    }
}

/// ERRI density over cyclic wavenumber, mm²/(1/m).
pub fn erri_mm2(direction: Direction, level: Level, f: f64) -> f64 {
    ErriPsd::new(direction, level).density_cyclic(f) * MM2
}

/// Welch PSD of the profile over its band.
pub fn spectrum(
    profile: &Profile,
    band: &Band,
    direction: Direction,
) -> Result<SpectrumSummary, SignalError> {
    let params = welch_params(profile.len(), profile.step_m, band);
    let (s, stats) = welch(&profile.values, 1.0 / profile.step_m, &params)?;
    let (lo, hi) = (1.0 / band.max_wavelength, 1.0 / band.min_wavelength);
    let (mut f, mut d) = (Vec::new(), Vec::new());
    let (mut r_low, mut r_high, mut count) = (0.0, 0.0, 0usize);
    for (fk, dk) in s.frequency.iter().zip(&s.density) {
        if *fk >= lo && *fk <= hi {
            f.push(*fk);
            d.push(dk * MM2);
            // Mean of the ratio, not of its logarithm: each bin's estimate is unbiased, its
            // logarithm is not (χ² with few degrees of freedom).
            r_low += dk * MM2 / erri_mm2(direction, Level::Low, *fk);
            r_high += dk * MM2 / erri_mm2(direction, Level::High, *fk);
            count += 1;
        }
    }
    let mean = |x: f64| if count > 0 { x / count as f64 } else { 0.0 };
    Ok(SpectrumSummary {
        welch: params,
        stats,
        segment_m: params.segment_len as f64 * profile.step_m,
        resolution_per_m: s.resolution,
        sd_from_psd_m: s.integrate(0.0, f64::INFINITY).sqrt(),
        ratio_to_erri_low: mean(r_low),
        ratio_to_erri_high: mean(r_high),
        wavenumber_per_m: f,
        density_mm2_m: d,
    })
}
