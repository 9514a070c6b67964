//! Track vibration analysis (dissertation §3.3.5, §4.4): integration of acceleration to
//! velocity, normalisation of the response by the impulse-hammer force (transfer function
//! per unit load), and one-third-octave ("Terz") band levels from 8 Hz to 6.3 kHz.
//!
//! Band levels follow IEC 61260 base-10 bands: exact centres `f_m = 1000·10^{x/10}` Hz, edges
//! `f_m·10^{±1/20}`, labelled with the IEC nominal centres. The velocity level reference
//! defaults to 5·10⁻⁸ m/s (DIN 45669/45672, German practice); ISO 1683 uses 10⁻⁹ m/s.

use crate::error::{check_finite, check_len, check_positive, Result, SignalError};
use crate::fft::{irfft_with, rfft_with, Complex64};
use crate::spectral::{detrend, Detrend, Spectrum, WelchParams};
use realfft::RealFftPlanner;
use serde::Serialize;
use std::f64::consts::PI;

/// IEC 61260 nominal one-third-octave centres from 8 Hz to 6.3 kHz.
pub const THIRD_OCTAVE_NOMINAL_HZ: [f64; 30] = [
    8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0,
    250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0, 2500.0, 3150.0,
    4000.0, 5000.0, 6300.0,
];

/// Band index x of 8 Hz relative to 1 kHz (`f_m = 1000·10^{x/10}`).
const FIRST_BAND_INDEX: i32 = -21;

/// How the density inside a band is aggregated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum BandAggregation {
    /// ∫ density df over the band: a PSD becomes the band mean square (e.g. (m/s)²).
    Integrate,
    /// Bandwidth-weighted mean of the density: a squared transfer magnitude |H|² becomes its
    /// band average (energy mean), e.g. for the hammer-normalised mobility.
    Average,
}

/// Settings for one-third-octave band levels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThirdOctaveParams {
    /// Level reference for the aggregated amplitude (√ of the band value): 5e-8 m/s default.
    pub reference: f64,
    /// Aggregation rule inside a band.
    pub aggregation: BandAggregation,
    /// Lowest nominal centre (Hz), one of [`THIRD_OCTAVE_NOMINAL_HZ`].
    pub lowest_nominal_hz: f64,
    /// Highest nominal centre (Hz), one of [`THIRD_OCTAVE_NOMINAL_HZ`].
    pub highest_nominal_hz: f64,
}

impl Default for ThirdOctaveParams {
    /// Velocity PSD → band levels in dB re 5·10⁻⁸ m/s, 8 Hz – 6.3 kHz.
    fn default() -> Self {
        Self {
            reference: 5e-8,
            aggregation: BandAggregation::Integrate,
            lowest_nominal_hz: 8.0,
            highest_nominal_hz: 6300.0,
        }
    }
}

/// One band of a one-third-octave analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandLevel {
    /// IEC nominal centre (Hz).
    pub nominal_hz: f64,
    /// Exact base-10 centre (Hz).
    pub centre_hz: f64,
    /// Lower edge (Hz).
    pub lower_hz: f64,
    /// Upper edge (Hz).
    pub upper_hz: f64,
    /// Aggregated band value (mean square, or mean density for `Average`).
    pub value: f64,
    /// √value: band rms (m/s) or rms transfer magnitude.
    pub rms: f64,
    /// Level 20·log10(rms/reference) in dB (−∞ never appears: a zero band gives −400 dB).
    pub level_db: f64,
}

fn nominal_index(f: f64) -> Option<usize> {
    THIRD_OCTAVE_NOMINAL_HZ
        .iter()
        .position(|n| (n - f).abs() < 1e-9)
}

/// One-third-octave band levels of a one-sided density. Bins are weighted by the overlap of
/// `[f_k − Δf/2, f_k + Δf/2]` with each band, so bands narrower than the resolution (8 Hz is
/// 1.85 Hz wide) are still apportioned consistently. A band beyond the highest frequency of
/// the spectrum is an error naming the limit.
pub fn third_octave_levels(spec: &Spectrum, params: &ThirdOctaveParams) -> Result<Vec<BandLevel>> {
    check_positive("reference", params.reference)?;
    check_finite("third-octave density", &spec.density)?;
    check_len("third-octave density", &spec.density, 2)?;
    let (Some(lo), Some(hi)) = (
        nominal_index(params.lowest_nominal_hz),
        nominal_index(params.highest_nominal_hz),
    ) else {
        return Err(SignalError::InvalidParameter {
            name: "lowest_nominal_hz",
            value: params.lowest_nominal_hz,
            reason: format!(
                "band limits must be IEC nominal centres between 8 and 6300 Hz (got {} – {})",
                params.lowest_nominal_hz, params.highest_nominal_hz
            ),
        });
    };
    if lo > hi {
        return Err(SignalError::InvalidParameter {
            name: "lowest_nominal_hz",
            value: params.lowest_nominal_hz,
            reason: "must not exceed highest_nominal_hz".to_string(),
        });
    }
    let df = spec.resolution;
    let fmax = spec.frequency.last().copied().unwrap_or(0.0) + 0.5 * df;
    let mut out = Vec::with_capacity(hi - lo + 1);
    for (i, nominal) in THIRD_OCTAVE_NOMINAL_HZ
        .iter()
        .enumerate()
        .take(hi + 1)
        .skip(lo)
    {
        let x = FIRST_BAND_INDEX + i as i32;
        let centre = 1000.0 * 10f64.powf(x as f64 / 10.0);
        let (lower, upper) = (centre * 10f64.powf(-0.05), centre * 10f64.powf(0.05));
        if upper > fmax {
            return Err(SignalError::BandNotSupported {
                what: format!(
                    "one-third-octave band {} Hz (upper edge {:.1} Hz)",
                    nominal, upper
                ),
                limit: format!(
                    "the spectrum ends at {fmax:.1} Hz; sample faster or lower highest_nominal_hz"
                ),
            });
        }
        let mut acc = 0.0;
        for (f, d) in spec.frequency.iter().zip(&spec.density) {
            let overlap = ((f + 0.5 * df).min(upper) - (f - 0.5 * df).max(lower)).max(0.0);
            acc += d * overlap;
        }
        let value = match params.aggregation {
            BandAggregation::Integrate => acc,
            BandAggregation::Average => acc / (upper - lower),
        };
        let rms = value.max(0.0).sqrt();
        let level_db = if rms > 0.0 {
            20.0 * (rms / params.reference).log10()
        } else {
            -400.0
        };
        out.push(BandLevel {
            nominal_hz: *nominal,
            centre_hz: centre,
            lower_hz: lower,
            upper_hz: upper,
            value,
            rms,
            level_db,
        });
    }
    Ok(out)
}

/// Cumulative trapezoid integration of `a` sampled at `fs` (v₀ = 0), followed by removal of
/// the chosen trend from the result: `Mean` removes the unknown initial velocity, `Linear`
/// also removes the drift a constant acceleration bias causes.
pub fn integrate_trapezoid(a: &[f64], fs: f64, drift: Detrend) -> Result<Vec<f64>> {
    check_positive("fs", fs)?;
    check_finite("acceleration", a)?;
    check_len("acceleration", a, 2)?;
    let dt = 1.0 / fs;
    let mut v = Vec::with_capacity(a.len());
    let mut acc = 0.0;
    v.push(0.0);
    for w in a.windows(2) {
        acc += 0.5 * (w[0] + w[1]) * dt;
        v.push(acc);
    }
    detrend(&mut v, drift);
    Ok(v)
}

/// Frequency-domain integration `V(f) = A(f)/(i·2πf)` for `f ≥ f_min_hz`, zero below (which
/// removes drift and the mean). The record is treated as periodic: use it on records that
/// start and end at rest, or detrend/taper first.
pub fn integrate_frequency_domain(a: &[f64], fs: f64, f_min_hz: f64) -> Result<Vec<f64>> {
    check_positive("fs", fs)?;
    check_positive("f_min_hz", f_min_hz)?;
    check_finite("acceleration", a)?;
    check_len("acceleration", a, 2)?;
    let n = a.len();
    let mut planner = RealFftPlanner::<f64>::new();
    let mut spec = rfft_with(&mut planner, a);
    for (k, c) in spec.iter_mut().enumerate() {
        let f = k as f64 * fs / n as f64;
        *c = if f >= f_min_hz {
            *c / Complex64::new(0.0, 2.0 * PI * f)
        } else {
            Complex64::new(0.0, 0.0)
        };
    }
    Ok(irfft_with(&mut planner, &spec, n))
}

/// A complex transfer function on a frequency grid (serialisable as re/im columns).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransferFunction {
    /// Frequencies (Hz).
    pub frequency: Vec<f64>,
    /// Real parts.
    pub re: Vec<f64>,
    /// Imaginary parts.
    pub im: Vec<f64>,
    /// Coherence γ² between force and response per bin (1 for a single segment).
    pub coherence: Vec<f64>,
    /// Bin width (Hz).
    pub resolution: f64,
}

impl TransferFunction {
    /// |H| per bin.
    pub fn magnitude(&self) -> Vec<f64> {
        self.re
            .iter()
            .zip(&self.im)
            .map(|(r, i)| r.hypot(*i))
            .collect()
    }

    /// |H|² as a [`Spectrum`] so that [`third_octave_levels`] with `Average` can band it.
    pub fn magnitude_squared(&self) -> Spectrum {
        Spectrum {
            frequency: self.frequency.clone(),
            density: self
                .re
                .iter()
                .zip(&self.im)
                .map(|(r, i)| r * r + i * i)
                .collect(),
            resolution: self.resolution,
        }
    }
}

/// Response per unit hammer force by the H1 estimator `H = G_fa/G_ff` averaged over Welch
/// segments (the dissertation: Δf = 1.25 Hz, rectangular window, 50 % overlap), optionally
/// divided by `i·2πf` so that an acceleration response becomes velocity per unit force
/// (mobility, m/(s·N)). Bins where the force auto-spectrum is below `force_floor` times its
/// maximum are set to 0 (no hammer energy there, so no information).
pub fn hammer_transfer(
    response: &[f64],
    force: &[f64],
    fs: f64,
    welch: &WelchParams,
    to_velocity: bool,
    force_floor: f64,
) -> Result<TransferFunction> {
    welch.validate()?;
    check_positive("fs", fs)?;
    check_finite("hammer response", response)?;
    check_finite("hammer force", force)?;
    if response.len() != force.len() {
        return Err(SignalError::Mismatch {
            first: "hammer response".to_string(),
            second: "hammer force".to_string(),
            detail: format!("{} vs {} samples", response.len(), force.len()),
        });
    }
    if !(0.0..1.0).contains(&force_floor) {
        return Err(SignalError::InvalidParameter {
            name: "force_floor",
            value: force_floor,
            reason: "relative floor must lie in [0, 1)".to_string(),
        });
    }
    let m = welch.segment_len;
    check_len("hammer force", force, m)?;
    let hop = ((m as f64 * (1.0 - welch.overlap)).round() as usize).max(1);
    let w = welch.window.samples(m);
    let nb = m / 2 + 1;
    let mut gff = vec![0.0; nb];
    let mut gaa = vec![0.0; nb];
    let mut gfa = vec![Complex64::new(0.0, 0.0); nb];
    let mut planner = RealFftPlanner::<f64>::new();
    let mut start = 0;
    while start + m <= force.len() {
        let mut fseg = force[start..start + m].to_vec();
        let mut aseg = response[start..start + m].to_vec();
        detrend(&mut fseg, welch.detrend);
        detrend(&mut aseg, welch.detrend);
        fseg.iter_mut().zip(&w).for_each(|(v, wi)| *v *= wi);
        aseg.iter_mut().zip(&w).for_each(|(v, wi)| *v *= wi);
        let fs_ = rfft_with(&mut planner, &fseg);
        let as_ = rfft_with(&mut planner, &aseg);
        for k in 0..nb {
            gff[k] += fs_[k].norm_sqr();
            gaa[k] += as_[k].norm_sqr();
            gfa[k] += fs_[k].conj() * as_[k];
        }
        start += hop;
    }
    let gmax = gff.iter().copied().fold(0.0, f64::max);
    if gmax <= 0.0 {
        return Err(SignalError::Degenerate {
            what: "hammer force".to_string(),
            detail: "the force record carries no energy".to_string(),
        });
    }
    let df = fs / m as f64;
    let mut tf = TransferFunction {
        frequency: (0..nb).map(|k| k as f64 * df).collect(),
        re: vec![0.0; nb],
        im: vec![0.0; nb],
        coherence: vec![0.0; nb],
        resolution: df,
    };
    for k in 0..nb {
        if gff[k] <= force_floor * gmax || gff[k] == 0.0 {
            continue;
        }
        let mut h = gfa[k] / gff[k];
        if to_velocity {
            let f = k as f64 * df;
            h = if f > 0.0 {
                h / Complex64::new(0.0, 2.0 * PI * f)
            } else {
                Complex64::new(0.0, 0.0)
            };
        }
        tf.re[k] = h.re;
        tf.im[k] = h.im;
        tf.coherence[k] = if gaa[k] > 0.0 {
            gfa[k].norm_sqr() / (gff[k] * gaa[k])
        } else {
            0.0
        };
    }
    Ok(tf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::{welch, Window};

    #[test]
    fn band_edges_and_white_density() {
        // Flat density P: band mean square = P·(f_u − f_l) = P·f_m·(10^0.05 − 10^−0.05).
        let df = 0.05;
        let n = 150_000;
        let p = 2.0e-12;
        let spec = Spectrum {
            frequency: (0..n).map(|k| k as f64 * df).collect(),
            density: vec![p; n],
            resolution: df,
        };
        let bands = third_octave_levels(&spec, &ThirdOctaveParams::default()).unwrap();
        assert_eq!(bands.len(), 30);
        assert!((bands[0].centre_hz - 7.943_282).abs() < 1e-5);
        assert!((bands[29].centre_hz - 6309.573).abs() < 1e-3);
        let k = 10f64.powf(0.05) - 10f64.powf(-0.05);
        for b in &bands {
            let expect = p * b.centre_hz * k;
            assert!((b.value / expect - 1.0).abs() < 1e-9, "{} Hz", b.nominal_hz);
        }
        // Beyond the spectrum: an error naming the limit.
        let short = Spectrum {
            frequency: spec.frequency[..20_000].to_vec(),
            density: vec![p; 20_000],
            resolution: df,
        };
        let e = third_octave_levels(&short, &ThirdOctaveParams::default()).unwrap_err();
        assert!(e.to_string().contains("spectrum ends at"), "{e}");
    }

    #[test]
    fn sine_velocity_level() {
        // A 1 mm/s-amplitude 100 Hz velocity: rms 0.7071 mm/s in the 100 Hz band, i.e.
        // 20·log10(7.0711e-4/5e-8) = 83.01 dB; tolerance 0.01 dB.
        let fs = 16_000.0;
        let v: Vec<f64> = (0..64_000)
            .map(|i| 1e-3 * (2.0 * PI * 100.0 * i as f64 / fs).sin())
            .collect();
        let p = WelchParams {
            segment_len: 12_800,
            overlap: 0.5,
            window: Window::Rectangular,
            detrend: Detrend::Mean,
        };
        let (s, _) = welch(&v, fs, &p).unwrap();
        assert!((s.resolution - 1.25).abs() < 1e-12);
        let bands = third_octave_levels(&s, &ThirdOctaveParams::default()).unwrap();
        let b100 = bands.iter().find(|b| b.nominal_hz == 100.0).unwrap();
        let expect = 20.0 * (1e-3 / 2f64.sqrt() / 5e-8).log10();
        assert!(
            (b100.level_db - expect).abs() < 0.01,
            "{} vs {expect}",
            b100.level_db
        );
    }

    #[test]
    fn integration_of_acceleration() {
        // a = −A·ω·sin(ωt) ⇒ v = A·cos(ωt) (zero mean, zero LS slope over whole periods).
        let fs = 2000.0;
        let (amp, f) = (2e-3, 10.0);
        let w = 2.0 * PI * f;
        let n = 2000;
        let a: Vec<f64> = (0..n)
            .map(|i| -amp * w * (w * i as f64 / fs).sin())
            .collect();
        let exact: Vec<f64> = (0..n).map(|i| amp * (w * i as f64 / fs).cos()).collect();
        let vf = integrate_frequency_domain(&a, fs, 1.0).unwrap();
        let err_f = vf
            .iter()
            .zip(&exact)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(err_f < 1e-9 * amp, "frequency-domain error {err_f}");
        // Trapezoid with a 0.05 m/s² bias: the linear drift removal takes out the bias ramp
        // and the integration constant; what remains is the trapezoid truncation
        // ≈ A·(ω·dt)²/12 = 8.2e-5·A. Bound 2e-4·A.
        let biased: Vec<f64> = a.iter().map(|x| x + 0.05).collect();
        let vt = integrate_trapezoid(&biased, fs, Detrend::Linear).unwrap();
        // The sampled cosine itself has a small discrete LS slope (Σ i·cos = −N/2), so the
        // reference gets the same detrend.
        let mut reference = exact.clone();
        detrend(&mut reference, Detrend::Linear);
        let err_t = vt
            .iter()
            .zip(&reference)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(err_t < 2e-4 * amp, "trapezoid error {err_t}");
    }

    /// SDOF (m, c, k) driven by a 2 ms Hann-shaped hammer pulse (smooth, so the sampled
    /// response does not alias), integrated with RK4 at 20× the sampling rate; the estimated
    /// mobility must match |iω/(k − mω² + iωc)|.
    #[test]
    fn hammer_mobility_of_sdof() {
        let (m, f0, zeta) = (50.0, 120.0, 0.05);
        let k = m * (2.0 * PI * f0).powi(2);
        let c = 2.0 * zeta * (k * m).sqrt();
        let fs = 8000.0;
        let n = 8000;
        let pulse = 2.0e-3;
        let force_at = |t: f64| {
            if t < pulse {
                2000.0 * (PI * t / pulse).sin().powi(2)
            } else {
                0.0
            }
        };
        let sub = 20;
        let h = 1.0 / (fs * sub as f64);
        let (mut x, mut v) = (0.0f64, 0.0f64);
        let mut acc = Vec::with_capacity(n);
        let mut force = Vec::with_capacity(n);
        for i in 0..n {
            let t0 = i as f64 / fs;
            force.push(force_at(t0));
            acc.push((force_at(t0) - c * v - k * x) / m);
            for j in 0..sub {
                let t = t0 + j as f64 * h;
                let f = |t: f64, x: f64, v: f64| (v, (force_at(t) - c * v - k * x) / m);
                let (k1x, k1v) = f(t, x, v);
                let (k2x, k2v) = f(t + h / 2.0, x + h / 2.0 * k1x, v + h / 2.0 * k1v);
                let (k3x, k3v) = f(t + h / 2.0, x + h / 2.0 * k2x, v + h / 2.0 * k2v);
                let (k4x, k4v) = f(t + h, x + h * k3x, v + h * k3v);
                x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
                v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            }
        }
        let p = WelchParams {
            segment_len: n,
            overlap: 0.0,
            window: Window::Rectangular,
            detrend: Detrend::None,
        };
        let tf = hammer_transfer(&acc, &force, fs, &p, true, 1e-6).unwrap();
        let mag = tf.magnitude();
        for f in [30.0, 80.0, 120.0, 200.0, 400.0] {
            let kbin = (f / tf.resolution).round() as usize;
            let w = 2.0 * PI * tf.frequency[kbin];
            let exact = w / ((k - m * w * w).powi(2) + (w * c).powi(2)).sqrt();
            // Reference: analytic SDOF mobility; 1 %.
            assert!(
                (mag[kbin] / exact - 1.0).abs() < 0.01,
                "{f} Hz: {} vs {exact}",
                mag[kbin]
            );
        }
    }
}
