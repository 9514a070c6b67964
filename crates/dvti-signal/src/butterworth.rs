//! Butterworth filters of any order as cascaded second-order sections (SOS), designed by the
//! bilinear transform with frequency pre-warping, plus zero-phase `filtfilt`.
//!
//! Design: the analog prototype poles `p_k = exp(iπ(2k+n+1)/(2n))` are mapped to the
//! pre-warped analog corner `Ω = 2·fs·tan(π·f/fs)` (low-pass `s = p·Ω`, high-pass `s = Ω/p`,
//! band-pass `s² − p·B·s + Ω0² = 0` with `B = Ω2 − Ω1`, `Ω0² = Ω1·Ω2`) and then to the z-plane
//! by `z = (2fs + s)/(2fs − s)`. Because of the pre-warping the digital magnitude is exactly
//! `|H(f)|² = 1/(1 + (tan(πf/fs)/tan(πfc/fs))^{2n})` for the low-pass, so the response at the
//! cut-off is −3.01 dB for a single pass (−6.02 dB after `filtfilt`, which squares |H|).

use crate::error::{check_finite, check_len, check_positive, Result, SignalError};
use crate::fft::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

/// Filter band type, with corner frequencies in Hz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum FilterKind {
    /// Low-pass with −3 dB corner `cutoff_hz`.
    LowPass {
        /// Corner frequency (Hz).
        cutoff_hz: f64,
    },
    /// High-pass with −3 dB corner `cutoff_hz`.
    HighPass {
        /// Corner frequency (Hz).
        cutoff_hz: f64,
    },
    /// Band-pass with −3 dB corners `low_hz < high_hz`; the order `n` is that of the low-pass
    /// prototype, so the band-pass has `2n` poles (n sections).
    BandPass {
        /// Lower corner (Hz).
        low_hz: f64,
        /// Upper corner (Hz).
        high_hz: f64,
    },
}

/// Design request for a Butterworth filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ButterworthSpec {
    /// Order of the prototype, 1..=24.
    pub order: usize,
    /// Band type and corners (Hz).
    pub kind: FilterKind,
    /// Sampling rate (Hz).
    pub sample_rate_hz: f64,
}

impl Default for ButterworthSpec {
    /// The EN 14363 wheel-force filter at 1 kHz sampling: 4th-order 20 Hz low-pass.
    fn default() -> Self {
        Self {
            order: 4,
            kind: FilterKind::LowPass { cutoff_hz: 20.0 },
            sample_rate_hz: 1000.0,
        }
    }
}

impl ButterworthSpec {
    /// Checks order and that every corner lies strictly inside (0, fs/2).
    pub fn validate(&self) -> Result<()> {
        if self.order == 0 || self.order > 24 {
            return Err(SignalError::InvalidParameter {
                name: "order",
                value: self.order as f64,
                reason: "Butterworth order must be 1..=24".to_string(),
            });
        }
        check_positive("sample_rate_hz", self.sample_rate_hz)?;
        let nyq = 0.5 * self.sample_rate_hz;
        let check_corner = |name: &'static str, f: f64| -> Result<()> {
            if f.is_finite() && f > 0.0 && f < nyq {
                Ok(())
            } else {
                Err(SignalError::BandNotSupported {
                    what: format!("filter corner `{name}` = {f} Hz"),
                    limit: format!(
                        "sampling at {} Hz supports corners strictly between 0 and {} Hz",
                        self.sample_rate_hz, nyq
                    ),
                })
            }
        };
        match self.kind {
            FilterKind::LowPass { cutoff_hz } | FilterKind::HighPass { cutoff_hz } => {
                check_corner("cutoff_hz", cutoff_hz)
            }
            FilterKind::BandPass { low_hz, high_hz } => {
                check_corner("low_hz", low_hz)?;
                check_corner("high_hz", high_hz)?;
                if low_hz >= high_hz {
                    return Err(SignalError::InvalidParameter {
                        name: "low_hz",
                        value: low_hz,
                        reason: format!("must be below high_hz = {high_hz}"),
                    });
                }
                Ok(())
            }
        }
    }
}

/// One biquad `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Biquad {
    /// Numerator coefficients b0, b1, b2.
    pub b: [f64; 3],
    /// Denominator coefficients a1, a2 (a0 = 1).
    pub a: [f64; 2],
}

impl Biquad {
    /// Complex response at `z = exp(iω)`.
    fn response(&self, omega: f64) -> Complex64 {
        let z1 = Complex64::from_polar(1.0, -omega);
        let z2 = z1 * z1;
        let num = self.b[0] + z1 * self.b[1] + z2 * self.b[2];
        let den = 1.0 + z1 * self.a[0] + z2 * self.a[1];
        num / den
    }

    /// Direct-form-II-transposed state reached after a constant unit input forever.
    fn step_state(&self) -> [f64; 2] {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let gain = (b0 + b1 + b2) / (1.0 + a1 + a2);
        [b1 + b2 - (a1 + a2) * gain, b2 - a2 * gain]
    }
}

/// A designed filter: cascade of second-order sections.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sos {
    /// Sections applied in order.
    pub sections: Vec<Biquad>,
    /// Sampling rate the filter was designed for (Hz).
    pub sample_rate_hz: f64,
    /// The design request.
    pub spec: ButterworthSpec,
}

/// Designs a Butterworth filter as second-order sections.
pub fn design(spec: &ButterworthSpec) -> Result<Sos> {
    spec.validate()?;
    let n = spec.order;
    let fs = spec.sample_rate_hz;
    let warp = |f: f64| 2.0 * fs * (PI * f / fs).tan();
    let proto: Vec<Complex64> = (0..n)
        .map(|k| Complex64::from_polar(1.0, PI * (2 * k + n + 1) as f64 / (2 * n) as f64))
        .collect();
    let bilinear = |s: Complex64| (2.0 * fs + s) / (2.0 * fs - s);
    // Analog poles, zeros (as digital z locations) and the digital reference frequency
    // (rad/sample) at which the gain is normalised to 1.
    let (poles, zero_at_minus_one, zero_at_plus_one, omega_ref) = match spec.kind {
        FilterKind::LowPass { cutoff_hz } => {
            let wc = warp(cutoff_hz);
            (proto.iter().map(|p| p * wc).collect::<Vec<_>>(), n, 0, 0.0)
        }
        FilterKind::HighPass { cutoff_hz } => {
            let wc = warp(cutoff_hz);
            (proto.iter().map(|p| wc / p).collect::<Vec<_>>(), 0, n, PI)
        }
        FilterKind::BandPass { low_hz, high_hz } => {
            let (w1, w2) = (warp(low_hz), warp(high_hz));
            let bw = w2 - w1;
            let w0sq = w1 * w2;
            let mut poles = Vec::with_capacity(2 * n);
            for p in &proto {
                let pb = p * bw;
                let disc = (pb * pb - 4.0 * w0sq).sqrt();
                poles.push((pb + disc) * 0.5);
                poles.push((pb - disc) * 0.5);
            }
            let omega0 = 2.0 * (w0sq.sqrt() / (2.0 * fs)).atan();
            (poles, n, n, omega0)
        }
    };
    let zpoles: Vec<Complex64> = poles.into_iter().map(bilinear).collect();
    let pairs = pair_conjugates(&zpoles);
    // Distribute zeros: each section takes up to two, preferring one of each kind for the
    // band-pass so that every section is itself a band-pass.
    let mut minus_left = zero_at_minus_one;
    let mut plus_left = zero_at_plus_one;
    let mut sections = Vec::with_capacity(pairs.len());
    for pair in pairs {
        let order = pair.len();
        let mut zeros: Vec<f64> = Vec::with_capacity(2);
        while zeros.len() < order {
            if minus_left > 0 && (plus_left == 0 || zeros.iter().all(|z| *z > 0.0)) {
                zeros.push(-1.0);
                minus_left -= 1;
            } else if plus_left > 0 {
                zeros.push(1.0);
                plus_left -= 1;
            } else {
                break;
            }
        }
        let b = poly_from_real_roots(&zeros);
        let a = match pair.as_slice() {
            [p] => [-p.re, 0.0],
            [p, q] => [-(p + q).re, (p * q).re],
            _ => [0.0, 0.0],
        };
        let mut sec = Biquad { b, a };
        let g = sec.response(omega_ref).norm();
        if g > 0.0 && g.is_finite() {
            sec.b.iter_mut().for_each(|c| *c /= g);
        }
        sections.push(sec);
    }
    Ok(Sos {
        sections,
        sample_rate_hz: fs,
        spec: *spec,
    })
}

/// Coefficients [c0, c1, c2] of ∏(1 − r z⁻¹) for up to two real roots.
fn poly_from_real_roots(roots: &[f64]) -> [f64; 3] {
    match roots {
        [] => [1.0, 0.0, 0.0],
        [r] => [1.0, -r, 0.0],
        [r, s, ..] => [1.0, -(r + s), r * s],
    }
}

/// Groups z-plane poles into conjugate pairs (complex) and pairs of real poles; an odd real
/// pole is left alone as a first-order section. Output order is deterministic.
fn pair_conjugates(poles: &[Complex64]) -> Vec<Vec<Complex64>> {
    let tol = 1e-10;
    let mut upper: Vec<Complex64> = poles.iter().copied().filter(|p| p.im > tol).collect();
    let mut real: Vec<Complex64> = poles
        .iter()
        .copied()
        .filter(|p| p.im.abs() <= tol)
        .map(|p| Complex64::new(p.re, 0.0))
        .collect();
    upper.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    real.sort_by(|x, y| x.re.total_cmp(&y.re));
    let mut out: Vec<Vec<Complex64>> = upper.into_iter().map(|p| vec![p, p.conj()]).collect();
    for chunk in real.chunks(2) {
        out.push(chunk.to_vec());
    }
    out
}

impl Sos {
    /// Complex frequency response at `f_hz`.
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let omega = 2.0 * PI * f_hz / self.sample_rate_hz;
        self.sections
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, s| acc * s.response(omega))
    }

    /// Magnitude response |H(f)| (single pass).
    pub fn magnitude(&self, f_hz: f64) -> f64 {
        self.response(f_hz).norm()
    }

    /// Causal single-pass filtering (direct form II transposed), zero initial state.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut state = vec![[0.0; 2]; self.sections.len()];
        self.run(x, &mut state)
    }

    fn run(&self, x: &[f64], state: &mut [[f64; 2]]) -> Vec<f64> {
        let mut y = x.to_vec();
        for (sec, z) in self.sections.iter().zip(state.iter_mut()) {
            let [b0, b1, b2] = sec.b;
            let [a1, a2] = sec.a;
            for v in y.iter_mut() {
                let input = *v;
                let out = b0 * input + z[0];
                z[0] = b1 * input - a1 * out + z[1];
                z[1] = b2 * input - a2 * out;
                *v = out;
            }
        }
        y
    }

    /// Per-section initial state for a constant input of 1 (scaled by the caller).
    fn steady_state(&self) -> Vec<[f64; 2]> {
        let mut gain_before = 1.0;
        self.sections
            .iter()
            .map(|s| {
                let st = s.step_state();
                let out = [st[0] * gain_before, st[1] * gain_before];
                let [b0, b1, b2] = s.b;
                let [a1, a2] = s.a;
                gain_before *= (b0 + b1 + b2) / (1.0 + a1 + a2);
                out
            })
            .collect()
    }
}

/// Edge padding used by [`filtfilt`]; the default chooses the padding automatically.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FiltfiltParams {
    /// Samples of odd (point-symmetric) extension at each end; `None` chooses
    /// `max(3·(2·sections+1), 3·fs/f_low)` clipped to `len − 1`, i.e. about three periods of
    /// the lowest corner so that start-up transients decay inside the padding.
    pub pad_len: Option<usize>,
}

/// Zero-phase forward–backward filtering with odd edge extension and steady-state initial
/// conditions (as in Gustafsson's method / SciPy's `sosfiltfilt`). The effective magnitude is
/// |H|², so a Butterworth corner lies at −6.02 dB and the phase is exactly zero.
pub fn filtfilt(sos: &Sos, x: &[f64], params: &FiltfiltParams) -> Result<Vec<f64>> {
    check_finite("filtfilt input", x)?;
    check_len("filtfilt input", x, 2)?;
    let n = x.len();
    let lowest = match sos.spec.kind {
        FilterKind::LowPass { cutoff_hz } | FilterKind::HighPass { cutoff_hz } => cutoff_hz,
        FilterKind::BandPass { low_hz, .. } => low_hz,
    };
    let auto = (3 * (2 * sos.sections.len() + 1)).max((3.0 * sos.sample_rate_hz / lowest) as usize);
    let pad = params.pad_len.unwrap_or(auto).min(n - 1);
    // Odd extension: 2·x0 − x[pad..1], x, 2·x_end − x[n−2..n−1−pad].
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    let zi = sos.steady_state();
    let scaled = |v: f64| -> Vec<[f64; 2]> { zi.iter().map(|s| [s[0] * v, s[1] * v]).collect() };
    let mut st = scaled(ext[0]);
    let mut y = sos.run(&ext, &mut st);
    y.reverse();
    let mut st = scaled(y[0]);
    let mut y = sos.run(&y, &mut st);
    y.reverse();
    Ok(y[pad..pad + n].to_vec())
}

/// EN 14363 vertical wheel-force filter design: 4th-order Butterworth low-pass at 20 Hz.
pub fn en14363_filter(sample_rate_hz: f64) -> Result<Sos> {
    design(&ButterworthSpec {
        order: 4,
        kind: FilterKind::LowPass { cutoff_hz: 20.0 },
        sample_rate_hz,
    })
}

/// Applies the EN 14363 20 Hz, 4th-order Butterworth low-pass to a wheel-force history with
/// zero phase (`filtfilt`), so force peaks keep their position along the track. Zero-phase
/// application squares the magnitude: −6.02 dB at 20 Hz, −160 dB/decade above it. Use
/// [`en14363_filter`] and [`Sos::filter`] for the causal single pass (−3 dB at 20 Hz).
pub fn en14363_wheel_force(force: &[f64], sample_rate_hz: f64) -> Result<Vec<f64>> {
    let sos = en14363_filter(sample_rate_hz)?;
    filtfilt(&sos, force, &FiltfiltParams::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db(x: f64) -> f64 {
        20.0 * x.log10()
    }

    /// Exact digital Butterworth low-pass magnitude after pre-warped bilinear design.
    fn lp_reference(f: f64, fc: f64, fs: f64, n: usize) -> f64 {
        let r = (PI * f / fs).tan() / (PI * fc / fs).tan();
        (1.0 / (1.0 + r.powi(2 * n as i32))).sqrt()
    }

    #[test]
    fn lowpass_matches_closed_form_and_cutoff_is_minus_3db() {
        let fs = 1000.0;
        for n in 1..=8 {
            let sos = design(&ButterworthSpec {
                order: n,
                kind: FilterKind::LowPass { cutoff_hz: 20.0 },
                sample_rate_hz: fs,
            })
            .unwrap();
            // Reference: −10·log10(2) = −3.0103 dB at the corner, tolerance 1e-9 dB.
            assert!(
                (db(sos.magnitude(20.0)) + 3.010_299_956_6).abs() < 1e-9,
                "n={n}"
            );
            assert!((sos.magnitude(0.0) - 1.0).abs() < 1e-12, "DC gain n={n}");
            for f in [1.0, 5.0, 19.0, 40.0, 100.0, 300.0, 499.0] {
                let r = lp_reference(f, 20.0, fs, n);
                let m = sos.magnitude(f);
                assert!(
                    (m - r).abs() <= 1e-9 * r.max(1e-30) + 1e-15,
                    "n={n} f={f}: {m} vs {r}"
                );
            }
        }
    }

    #[test]
    fn rolloff_is_20n_db_per_decade() {
        // Between 100·fc and 1000·fc (fc = 2 Hz) the attenuation grows by 20·n dB. Reference:
        // the analog Butterworth asymptote (deviation < 5e-4 dB for n ≥ 1 that far out); the
        // bilinear warping at fs = 100 kHz adds 20·n·log10(tan(0.02π)/(10·tan(0.002π))) =
        // 0.0114·n dB, so the tolerance is 0.015·n dB.
        let fs = 100_000.0;
        for n in 1..=6 {
            let sos = design(&ButterworthSpec {
                order: n,
                kind: FilterKind::LowPass { cutoff_hz: 2.0 },
                sample_rate_hz: fs,
            })
            .unwrap();
            let slope = db(sos.magnitude(2000.0)) - db(sos.magnitude(200.0));
            assert!(
                (slope + 20.0 * n as f64).abs() < 0.015 * n as f64,
                "n={n}: slope {slope} dB/dec"
            );
        }
    }

    #[test]
    fn highpass_and_bandpass_corners() {
        let fs = 2000.0;
        let hp = design(&ButterworthSpec {
            order: 3,
            kind: FilterKind::HighPass { cutoff_hz: 50.0 },
            sample_rate_hz: fs,
        })
        .unwrap();
        assert!((db(hp.magnitude(50.0)) + 3.0103).abs() < 1e-3);
        assert!((hp.magnitude(999.999) - 1.0).abs() < 1e-6);
        assert!(hp.magnitude(0.0) < 1e-12);
        // Roll-off below the corner: 20·3 dB per decade between 0.5 and 5 Hz.
        let slope = db(hp.magnitude(5.0)) - db(hp.magnitude(0.5));
        assert!((slope - 60.0).abs() < 0.1, "hp slope {slope}");

        for n in [1, 2, 4, 5] {
            let bp = design(&ButterworthSpec {
                order: n,
                kind: FilterKind::BandPass {
                    low_hz: 10.0,
                    high_hz: 100.0,
                },
                sample_rate_hz: fs,
            })
            .unwrap();
            assert_eq!(bp.sections.len(), n);
            assert!(
                (db(bp.magnitude(10.0)) + 3.0103).abs() < 1e-6,
                "bp n={n} low"
            );
            assert!(
                (db(bp.magnitude(100.0)) + 3.0103).abs() < 1e-6,
                "bp n={n} high"
            );
            let centre = 2.0
                * (fs / PI)
                * ((PI * 10.0 / fs).tan() * (PI * 100.0 / fs).tan())
                    .sqrt()
                    .atan()
                / 2.0;
            assert!((bp.magnitude(centre) - 1.0).abs() < 1e-9, "bp n={n} centre");
            assert!(bp.magnitude(0.0) < 1e-12 && bp.magnitude(1000.0) < 1e-12);
        }
    }

    #[test]
    fn filtfilt_zero_phase_and_minus_6db() {
        let fs = 1000.0;
        let sos = en14363_filter(fs).unwrap();
        let n = 8000;
        // In-band sine at 3 Hz: output must not lag. Compare with the input in the middle
        // (edges excluded): residual below 0.2 % of the amplitude (|H(3 Hz)|² = 1 − 2e-7).
        let x: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * 3.0 * i as f64 / fs).sin())
            .collect();
        let y = filtfilt(&sos, &x, &FiltfiltParams::default()).unwrap();
        let max_dev = (1000..7000)
            .map(|i| (y[i] - x[i]).abs())
            .fold(0.0, f64::max);
        assert!(max_dev < 2e-3, "phase/lag residual {max_dev}");
        // At the 20 Hz corner the zero-phase amplitude is |H|² = 0.5 (−6.02 dB), in phase.
        let x: Vec<f64> = (0..n)
            .map(|i| (2.0 * PI * 20.0 * i as f64 / fs).sin())
            .collect();
        let y = filtfilt(&sos, &x, &FiltfiltParams::default()).unwrap();
        let max_dev = (1000..7000)
            .map(|i| (y[i] - 0.5 * x[i]).abs())
            .fold(0.0, f64::max);
        assert!(max_dev < 2e-3, "corner residual {max_dev}");
        // DC gain 1 including the edges (steady-state initial conditions).
        let c = vec![105.0e3; 500];
        let y = en14363_wheel_force(&c, fs).unwrap();
        assert!(y.iter().all(|v| (v - 105.0e3).abs() < 1e-6));
    }

    #[test]
    fn invalid_corner_is_an_error_naming_the_limit() {
        let err = design(&ButterworthSpec {
            order: 4,
            kind: FilterKind::LowPass { cutoff_hz: 600.0 },
            sample_rate_hz: 1000.0,
        })
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("500 Hz"), "{msg}");
        assert!(design(&ButterworthSpec {
            order: 0,
            ..Default::default()
        })
        .is_err());
        assert!(filtfilt(
            &en14363_filter(1000.0).unwrap(),
            &[1.0, f64::NAN],
            &Default::default()
        )
        .is_err());
    }
}
