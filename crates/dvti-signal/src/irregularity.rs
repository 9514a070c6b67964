//! Synthetic track irregularity from power spectral densities: the ORE B176 / ERRI spectra,
//! a declared stand-in for the DB AKFF spectrum, and synthesis of seeded realisations by a sum
//! of cosines or an inverse FFT with random phases.
//!
//! ERRI (one-sided, Ω in rad/m, S in m²/(rad/m)):
//! `S(Ω) = A·Ωc²/((Ω² + Ωr²)(Ω² + Ωc²))`, Ωc = 0.8246 rad/m, Ωr = 0.0206 rad/m, A (m·rad) =
//! 4.032e-7 / 1.080e-6 (vertical low / high) and 2.119e-7 / 6.125e-7 (lateral low / high).
//! Its band integral has the closed form used by [`SpectralDensity::band_variance`]:
//! `∫S dΩ = A·Ωc²/(Ωc² − Ωr²)·[atan(Ω/Ωr)/Ωr − atan(Ω/Ωc)/Ωc]`.

use crate::error::{check_positive, Result, SignalError};
use crate::fft::{irfft_with, next_fast_len, Complex64};
use crate::profile::Profile;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use realfft::RealFftPlanner;
use serde::Serialize;
use std::f64::consts::PI;

/// A one-sided spatial PSD S(Ω) in m²/(rad/m), Ω in rad/m.
pub trait SpectralDensity {
    /// Density at angular wavenumber `omega` (rad/m).
    fn density(&self, omega: f64) -> f64;

    /// The same spectrum over cyclic wavenumber f (1/m, the dissertation's "distance
    /// frequency" axis of Figures 11–15): `S_f(f) = 2π·S(2πf)` in m²/(1/m).
    fn density_cyclic(&self, f_per_m: f64) -> f64 {
        2.0 * PI * self.density(2.0 * PI * f_per_m)
    }

    /// Variance ∫S dΩ over the band (m²). The default uses composite Simpson on a log grid;
    /// closed forms override it.
    fn band_variance(&self, band: &WavelengthBand) -> f64 {
        let (lo, hi) = band.omega_range();
        let n = 4000usize;
        let (llo, lhi) = (lo.ln(), hi.ln());
        let h = (lhi - llo) / n as f64;
        // ∫S dΩ = ∫S(e^u)·e^u du.
        let g = |u: f64| {
            let w = u.exp();
            self.density(w) * w
        };
        let mut s = g(llo) + g(lhi);
        for i in 1..n {
            s += g(llo + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }
}

/// Irregularity direction of the ERRI constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Direction {
    /// Vertical profile (longitudinal level).
    Vertical,
    /// Lateral alignment.
    Lateral,
}

/// ERRI irregularity level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Level {
    /// "Low irregularity" (good track).
    Low,
    /// "High irregularity" (poor track).
    High,
}

/// The ORE B176 / ERRI spectrum shape with its three constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErriPsd {
    /// Level constant A (m·rad).
    pub a: f64,
    /// Ωc (rad/m).
    pub omega_c: f64,
    /// Ωr (rad/m).
    pub omega_r: f64,
}

impl ErriPsd {
    /// Ωc of ORE B176 (rad/m).
    pub const OMEGA_C: f64 = 0.8246;
    /// Ωr of ORE B176 (rad/m).
    pub const OMEGA_R: f64 = 0.0206;

    /// The ERRI spectrum for a direction and level (constants of ORE B176, see module docs).
    pub fn new(direction: Direction, level: Level) -> Self {
        let a = match (direction, level) {
            (Direction::Vertical, Level::Low) => 4.032e-7,
            (Direction::Vertical, Level::High) => 1.080e-6,
            (Direction::Lateral, Level::Low) => 2.119e-7,
            (Direction::Lateral, Level::High) => 6.125e-7,
        };
        Self {
            a,
            omega_c: Self::OMEGA_C,
            omega_r: Self::OMEGA_R,
        }
    }

    /// The same shape with A chosen so that the band sd equals `target_sd_m`.
    pub fn scaled_to_sd(&self, band: &WavelengthBand, target_sd_m: f64) -> Result<Self> {
        check_positive("target_sd_m", target_sd_m)?;
        band.validate()?;
        let var = self.band_variance(band);
        Ok(Self {
            a: self.a * target_sd_m * target_sd_m / var,
            ..*self
        })
    }

    /// Declared stand-in for the DB AKFF spectrum ("Anforderungskatalog zum Bau der Festen
    /// Fahrbahn", 4th ed.): **no public formula exists**, so this is the ERRI vertical shape
    /// scaled to a target band sd (Table 37 uses 0.91 mm for Y = 6). It is an assumption of the
    /// reproduction, not the AKFF curve.
    pub fn akff_standin(band: &WavelengthBand, target_sd_m: f64) -> Result<Self> {
        Self::new(Direction::Vertical, Level::Low).scaled_to_sd(band, target_sd_m)
    }
}

impl SpectralDensity for ErriPsd {
    fn density(&self, omega: f64) -> f64 {
        let w2 = omega * omega;
        self.a * self.omega_c.powi(2) / ((w2 + self.omega_r.powi(2)) * (w2 + self.omega_c.powi(2)))
    }

    fn band_variance(&self, band: &WavelengthBand) -> f64 {
        let (lo, hi) = band.omega_range();
        let (c, r) = (self.omega_c, self.omega_r);
        let prim = |w: f64| (w / r).atan() / r - (w / c).atan() / c;
        self.a * c * c / (c * c - r * r) * (prim(hi) - prim(lo))
    }
}

/// Wavelength band of a profile (m); default 0.5–50 m (dissertation §4.1.1, Table 37).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WavelengthBand {
    /// Shortest wavelength (m).
    pub shortest_m: f64,
    /// Longest wavelength (m).
    pub longest_m: f64,
}

impl Default for WavelengthBand {
    fn default() -> Self {
        Self {
            shortest_m: 0.5,
            longest_m: 50.0,
        }
    }
}

impl WavelengthBand {
    /// Angular wavenumber range (Ω_min, Ω_max) = (2π/longest, 2π/shortest) in rad/m.
    pub fn omega_range(&self) -> (f64, f64) {
        (2.0 * PI / self.longest_m, 2.0 * PI / self.shortest_m)
    }

    /// Checks 0 < shortest < longest.
    pub fn validate(&self) -> Result<()> {
        check_positive("shortest_m", self.shortest_m)?;
        check_positive("longest_m", self.longest_m)?;
        if self.shortest_m >= self.longest_m {
            return Err(SignalError::InvalidParameter {
                name: "shortest_m",
                value: self.shortest_m,
                reason: format!("must be below longest_m = {} m", self.longest_m),
            });
        }
        Ok(())
    }

    /// Checks that a record of `length_m` sampled at `step_m` can represent the band: the
    /// shortest wavelength needs at least two samples (step ≤ shortest/2, Nyquist) and the
    /// longest must fit in the record (length ≥ longest). The error names the violated limit.
    pub fn check_supported(&self, step_m: f64, length_m: f64) -> Result<()> {
        self.validate()?;
        check_positive("step_m", step_m)?;
        check_positive("length_m", length_m)?;
        if step_m > 0.5 * self.shortest_m * (1.0 + 1e-12) {
            return Err(SignalError::BandNotSupported {
                what: format!("shortest wavelength {} m", self.shortest_m),
                limit: format!(
                    "step {} m supports wavelengths ≥ {} m (Nyquist: 2 samples per wavelength); use step ≤ {} m",
                    step_m,
                    2.0 * step_m,
                    0.5 * self.shortest_m
                ),
            });
        }
        if length_m < self.longest_m * (1.0 - 1e-12) {
            return Err(SignalError::BandNotSupported {
                what: format!("longest wavelength {} m", self.longest_m),
                limit: format!(
                    "a record of {length_m} m holds wavelengths ≤ {length_m} m; use a length ≥ {} m",
                    self.longest_m
                ),
            });
        }
        Ok(())
    }
}

/// Wavenumbers (1/m) of the rail-seat spacing peaks to mark on a PSD plot: k/spacing for
/// k = 1..=harmonics (0.6 m seats: 1.67 and 3.33 m⁻¹; the dissertation's 0.65 m: 1.5 m⁻¹).
pub fn seat_spacing_marks(spacing_m: f64, harmonics: usize) -> Result<Vec<f64>> {
    check_positive("spacing_m", spacing_m)?;
    Ok((1..=harmonics).map(|k| k as f64 / spacing_m).collect())
}

/// Largest number of samples a synthesis may produce (guards against absurd requests).
pub const MAX_SYNTHESIS_SAMPLES: usize = 1 << 28;

/// How a realisation is synthesised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum SynthesisMethod {
    /// `z(x) = Σ √(2·S(Ω_k)·ΔΩ)·cos(Ω_k·x + φ_k)` with `components` wavenumbers, one per
    /// equal-width sub-band, at a random position inside it (so the sum does not repeat with
    /// period 2π/ΔΩ).
    SumOfCosines {
        /// Number of cosine components (≥ 1).
        components: usize,
    },
    /// The same sum on the FFT grid Ω_k = 2πk/P (P = FFT length × step ≥ record length),
    /// evaluated by one inverse real FFT; end bins weighted by their overlap with the band.
    InverseFft,
}

/// Options of a synthesis with defaults (band 0.5–50 m, inverse FFT).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthesisOptions {
    /// Wavelength band.
    pub band: WavelengthBand,
    /// Method.
    pub method: SynthesisMethod,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        Self {
            band: WavelengthBand::default(),
            method: SynthesisMethod::InverseFft,
        }
    }
}

/// A synthesis request. The seed is a required field (no `Default`), so an unseeded, thus
/// unreproducible, realisation cannot be asked for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthesisRequest {
    /// Record length (m); samples at 0, step, …, ≤ length.
    pub length_m: f64,
    /// Sample step (m).
    pub step_m: f64,
    /// Seed of the ChaCha8 generator that draws the phases.
    pub seed: u64,
    /// Band and method.
    pub options: SynthesisOptions,
}

impl SynthesisRequest {
    /// Request with default options.
    pub fn new(length_m: f64, step_m: f64, seed: u64) -> Self {
        Self {
            length_m,
            step_m,
            seed,
            options: SynthesisOptions::default(),
        }
    }

    /// Checks the band against step and length, and the component count.
    pub fn validate(&self) -> Result<()> {
        self.options
            .band
            .check_supported(self.step_m, self.length_m)?;
        let samples = self.length_m / self.step_m;
        if samples > MAX_SYNTHESIS_SAMPLES as f64 {
            return Err(SignalError::InvalidParameter {
                name: "length_m",
                value: self.length_m,
                reason: format!(
                    "{samples:.3e} samples exceed the limit of {MAX_SYNTHESIS_SAMPLES}; use a longer step or a shorter length"
                ),
            });
        }
        if let SynthesisMethod::SumOfCosines { components } = self.options.method {
            if components == 0 {
                return Err(SignalError::InvalidParameter {
                    name: "components",
                    value: 0.0,
                    reason: "a sum of cosines needs at least one component".to_string(),
                });
            }
        }
        Ok(())
    }
}

/// What a synthesis did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthesisStats {
    /// Cosine components summed.
    pub components: usize,
    /// Wavenumber spacing ΔΩ (rad/m).
    pub delta_omega: f64,
    /// Σ S(Ω_k)·w_k: the variance the realisation has by construction (m²).
    pub discrete_variance: f64,
    /// ∫S dΩ over the band (m²).
    pub band_variance: f64,
    /// Sample sd of the realisation (m).
    pub realised_sd: f64,
}

/// Synthesises a seeded realisation of `psd` starting at x = 0.
pub fn synthesize(
    psd: &dyn SpectralDensity,
    request: &SynthesisRequest,
) -> Result<(Profile, SynthesisStats)> {
    request.validate()?;
    let step = request.step_m;
    let n = (request.length_m / step + 1e-9).floor() as usize + 1;
    let band = request.options.band;
    let (lo, hi) = band.omega_range();
    let mut rng = ChaCha8Rng::seed_from_u64(request.seed);
    let (values, components, delta, discrete) = match request.options.method {
        SynthesisMethod::InverseFft => {
            let nfft = next_fast_len(n);
            let period = nfft as f64 * step;
            let dw = 2.0 * PI / period;
            let mut spec = vec![Complex64::new(0.0, 0.0); nfft / 2 + 1];
            let (mut count, mut var) = (0usize, 0.0);
            for (k, c) in spec.iter_mut().enumerate().skip(1) {
                let w = k as f64 * dw;
                // Overlap of the bin [w − dw/2, w + dw/2] with the band.
                let width = ((w + 0.5 * dw).min(hi) - (w - 0.5 * dw).max(lo)).max(0.0);
                // Draw a phase for every bin so the stream does not depend on the band.
                let phase = 2.0 * PI * rng.random::<f64>();
                if width <= 0.0 || (nfft.is_multiple_of(2) && k == nfft / 2) {
                    continue;
                }
                let s = psd.density(w);
                let amp = (2.0 * s * width).sqrt();
                *c = Complex64::from_polar(0.5 * nfft as f64 * amp, phase);
                count += 1;
                var += s * width;
            }
            let mut planner = RealFftPlanner::<f64>::new();
            let mut z = irfft_with(&mut planner, &spec, nfft);
            z.truncate(n);
            (z, count, dw, var)
        }
        SynthesisMethod::SumOfCosines { components } => {
            let dw = (hi - lo) / components as f64;
            let mut comps = Vec::with_capacity(components);
            let mut var = 0.0;
            for k in 0..components {
                let w = lo + (k as f64 + rng.random::<f64>()) * dw;
                let phase = 2.0 * PI * rng.random::<f64>();
                let s = psd.density(w);
                var += s * dw;
                comps.push((w, (2.0 * s * dw).sqrt(), phase));
            }
            (sum_of_cosines(&comps, n, step), components, dw, var)
        }
    };
    let profile = Profile::new(0.0, step, values)?;
    let realised_sd = profile.sd()?;
    Ok((
        profile,
        SynthesisStats {
            components,
            delta_omega: delta,
            discrete_variance: discrete,
            band_variance: psd.band_variance(&band),
            realised_sd,
        },
    ))
}

/// Evaluates Σ a·cos(w·x + φ) on x = i·step by complex rotation, re-anchored exactly every
/// 512 samples so rounding cannot drift.
fn sum_of_cosines(comps: &[(f64, f64, f64)], n: usize, step: f64) -> Vec<f64> {
    const BLOCK: usize = 512;
    let mut out = vec![0.0; n];
    for &(w, a, phase) in comps {
        let rot = Complex64::from_polar(1.0, w * step);
        for (b, chunk) in out.chunks_mut(BLOCK).enumerate() {
            let x0 = (b * BLOCK) as f64 * step;
            let mut z = Complex64::from_polar(a, w * x0 + phase);
            for v in chunk.iter_mut() {
                *v += z.re;
                z *= rot;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_variance_matches_quadrature() {
        let band = WavelengthBand::default();
        for (d, l) in [
            (Direction::Vertical, Level::Low),
            (Direction::Vertical, Level::High),
            (Direction::Lateral, Level::Low),
            (Direction::Lateral, Level::High),
        ] {
            let psd = ErriPsd::new(d, l);
            struct Numeric(ErriPsd);
            impl SpectralDensity for Numeric {
                fn density(&self, w: f64) -> f64 {
                    self.0.density(w)
                }
            }
            let exact = psd.band_variance(&band);
            let quad = Numeric(psd).band_variance(&band);
            // Reference: Simpson with 4000 log-spaced panels, 1e-9 relative.
            assert!((exact / quad - 1.0).abs() < 1e-9, "{d:?} {l:?}");
        }
        let low = ErriPsd::new(Direction::Vertical, Level::Low);
        assert!((low.density_cyclic(0.1) - 2.0 * PI * low.density(0.2 * PI)).abs() < 1e-20);
        let marks = seat_spacing_marks(0.6, 2).unwrap();
        assert!((marks[0] - 1.0 / 0.6).abs() < 1e-12 && (marks[1] - 2.0 / 0.6).abs() < 1e-12);
        // ERRI vertical low over 0.5–50 m: sd = 1.577 mm (closed form, computed by hand).
        let sd = ErriPsd::new(Direction::Vertical, Level::Low)
            .band_variance(&band)
            .sqrt();
        assert!((sd - 1.577e-3).abs() < 0.001e-3, "sd {sd}");
    }

    #[test]
    fn akff_standin_has_target_sd() {
        let band = WavelengthBand::default();
        let akff = ErriPsd::akff_standin(&band, 0.91e-3).unwrap();
        assert!((akff.band_variance(&band).sqrt() - 0.91e-3).abs() < 1e-15);
        assert_eq!(akff.omega_c, ErriPsd::OMEGA_C);
    }

    #[test]
    fn unsupported_band_names_the_limit() {
        let psd = ErriPsd::new(Direction::Vertical, Level::Low);
        let e = synthesize(&psd, &SynthesisRequest::new(500.0, 0.3, 1)).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("shortest wavelength 0.5 m") && msg.contains("step ≤ 0.25 m"),
            "{msg}"
        );
        let e = synthesize(&psd, &SynthesisRequest::new(40.0, 0.01, 1)).unwrap_err();
        assert!(e.to_string().contains("length ≥ 50 m"), "{e}");
    }

    #[test]
    fn determinism_and_seed_dependence() {
        let psd = ErriPsd::new(Direction::Vertical, Level::High);
        for method in [
            SynthesisMethod::InverseFft,
            SynthesisMethod::SumOfCosines { components: 300 },
        ] {
            let mut req = SynthesisRequest::new(600.0, 0.05, 42);
            req.options.method = method;
            let (a, _) = synthesize(&psd, &req).unwrap();
            let (b, _) = synthesize(&psd, &req).unwrap();
            assert_eq!(a, b, "same seed must give bit-identical output");
            req.seed = 43;
            let (c, _) = synthesize(&psd, &req).unwrap();
            assert_ne!(a.values, c.values);
            assert_eq!(a.len(), 12001);
        }
    }

    #[test]
    fn sum_of_cosines_variance_by_construction() {
        // Σ a_k²/2 = Σ S ΔΩ; over a long record the cosines are nearly orthogonal, so the
        // realised variance matches within 5 % (random positions inside sub-bands).
        let psd = ErriPsd::new(Direction::Lateral, Level::Low);
        let mut req = SynthesisRequest::new(5000.0, 0.1, 9);
        req.options.method = SynthesisMethod::SumOfCosines { components: 2000 };
        let (_, st) = synthesize(&psd, &req).unwrap();
        assert!((st.discrete_variance / st.band_variance - 1.0).abs() < 0.02);
        assert!(
            (st.realised_sd.powi(2) / st.discrete_variance - 1.0).abs() < 0.05,
            "{st:?}"
        );
    }
}
