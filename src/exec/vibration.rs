//! Accelerometer records of a `trackside` block: one-third-octave velocity levels from 8 Hz to
//! 6.3 kHz (or the highest band the sampling holds), as the dissertation evaluates them
//! (§3.3.4, after DIN 45672-2): velocity from the acceleration, FFT bins of the declared width
//! (1.25 Hz) with a rectangular window and 50 % overlap, linear averaging, levels in dB re
//! 5·10⁻⁸ m/s. A hammer test is normalised by the hammer's force first (the dissertation
//! divides the acceleration by the load channel): the band levels are then of the velocity per
//! unit force, in dB re 5·10⁻⁸ m/s per kN.

use crate::data::vibration::read_vibration_record;
use crate::exec::ExecError;
use crate::ir;
use dvti_signal::spectral::{welch, Detrend, WelchParams, Window};
use dvti_signal::vibration::{
    hammer_transfer, integrate_frequency_domain, third_octave_levels, BandAggregation, BandLevel,
    ThirdOctaveParams, THIRD_OCTAVE_NOMINAL_HZ,
};
use serde::Serialize;

/// Velocity level reference, m/s (DIN 45669/45672).
const V_REF: f64 = 5e-8;
/// Below this the frequency-domain integration drops the acceleration: under the 8 Hz band's
/// lower edge (7.1 Hz), above the drift of a piezo accelerometer's output.
const INTEGRATION_FLOOR_HZ: f64 = 5.0;
/// Force bins this far below the strongest one are left out of a hammer transfer (no force,
/// no information).
const FORCE_FLOOR: f64 = 1e-4;

/// The band levels of one accelerometer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelBands {
    /// Channel name.
    pub channel: String,
    /// Bands from 8 Hz up.
    pub bands: Vec<BandLevel>,
}

/// What one vibration record gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VibrationOutput {
    /// The record's path as written.
    pub file: String,
    /// True for a hammer test (levels per unit force).
    pub hammer: bool,
    /// Sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// FFT bin width, Hz.
    pub resolution_hz: f64,
    /// Averaged segments.
    pub segments: usize,
    /// One entry per accelerometer.
    pub channels: Vec<ChannelBands>,
}

/// Reads and analyses one vibration record.
pub fn analyse(r: &ir::VibrationRecordSource) -> Result<VibrationOutput, ExecError> {
    let rec = read_vibration_record(&r.file.path, r.hammer.as_deref())?;
    let fs = rec.sample_rate_hz;
    let segment = (fs / r.resolution).round() as usize;
    let n = rec.acceleration.first().map_or(0, Vec::len);
    if segment < 8 || n < segment {
        return Err(ExecError::at(
            r.span,
            "record_too_short",
            format!(
                "`{}` holds {:.3} s at {fs} Hz; a {} Hz bin needs segments of {:.3} s",
                r.file.written,
                n as f64 / fs,
                r.resolution,
                1.0 / r.resolution
            ),
            "record for longer, or set a coarser `resolution` (the 8 Hz band is 1.85 Hz wide)",
        ));
    }
    let welch_params = WelchParams {
        segment_len: segment,
        overlap: 0.5,
        window: Window::Rectangular,
        detrend: Detrend::Mean,
    };
    let bands = ThirdOctaveParams {
        reference: if rec.hammer_n.is_some() {
            V_REF / 1e3
        } else {
            V_REF
        },
        aggregation: if rec.hammer_n.is_some() {
            BandAggregation::Average
        } else {
            BandAggregation::Integrate
        },
        lowest_nominal_hz: THIRD_OCTAVE_NOMINAL_HZ[0],
        highest_nominal_hz: highest_band(fs, r.resolution).ok_or_else(|| {
            ExecError::at(
                r.span,
                "band_not_supported",
                format!(
                    "`{}` is sampled at {fs} Hz: too slow for the 8 Hz band",
                    r.file.written
                ),
                "sample at 100 Hz or more",
            )
        })?,
    };
    let solver = |e| ExecError::solver(r.span, "vibration record", e);
    let mut channels = Vec::with_capacity(rec.channels.len());
    for (name, a) in rec.channels.iter().zip(&rec.acceleration) {
        let spectrum = match &rec.hammer_n {
            Some(force) => hammer_transfer(a, force, fs, &welch_params, true, FORCE_FLOOR)
                .map_err(solver)?
                .magnitude_squared(),
            None => {
                let v = integrate_frequency_domain(a, fs, INTEGRATION_FLOOR_HZ).map_err(solver)?;
                welch(&v, fs, &welch_params).map_err(solver)?.0
            }
        };
        channels.push(ChannelBands {
            channel: name.clone(),
            bands: third_octave_levels(&spectrum, &bands).map_err(solver)?,
        });
    }
    Ok(VibrationOutput {
        file: r.file.written.clone(),
        hammer: rec.hammer_n.is_some(),
        sample_rate_hz: fs,
        resolution_hz: fs / segment as f64,
        segments: 1 + (n - segment) / (segment / 2).max(1),
        channels,
    })
}

/// The highest nominal band (≤ 6.3 kHz) whose upper edge lies a bin below the Nyquist
/// frequency; `None` when even the 8 Hz band does not fit.
fn highest_band(fs: f64, resolution: f64) -> Option<f64> {
    THIRD_OCTAVE_NOMINAL_HZ
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            let x = *i as f64 - 21.0;
            let upper = 1000.0 * 10f64.powf(x / 10.0) * 10f64.powf(0.05);
            upper <= fs / 2.0 - resolution
        })
        .map(|(_, f)| *f)
        .next_back()
}
