//! Wavelength excited by a vehicle frequency and the minimum length of a geometry measurement
//! (dissertation §3.3.1 Table 6, §6.8 Table 42).
//!
//! A vehicle at speed V responds at frequency f to the wavelength `λ = V/f`. A measurement must
//! hold `repeats` such wavelengths (the institute's rule: 8 for the 1 Hz car-body frequency);
//! Table 6 rounds `repeats·λ` down to a multiple of 50 m.

use crate::error::{check_positive, Result};
use serde::Serialize;

/// Settings for [`minimum_measurement_length`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinLengthParams {
    /// Car-body (or other vehicle) frequency f (Hz); default 1 Hz.
    pub frequency_hz: f64,
    /// Wavelengths the record must hold; default 8.
    pub repeats: f64,
    /// Rounding grid (m), rounding down as Table 6 does; default 50 m.
    pub rounding_m: f64,
}

impl Default for MinLengthParams {
    fn default() -> Self {
        Self {
            frequency_hz: 1.0,
            repeats: 8.0,
            rounding_m: 50.0,
        }
    }
}

impl MinLengthParams {
    /// Checks all fields are positive.
    pub fn validate(&self) -> Result<()> {
        check_positive("frequency_hz", self.frequency_hz)?;
        check_positive("repeats", self.repeats)?;
        check_positive("rounding_m", self.rounding_m)
    }
}

/// One row of Table 6.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MinLength {
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// λ = V/f (m).
    pub wavelength_m: f64,
    /// repeats·λ before rounding (m).
    pub exact_length_m: f64,
    /// Rounded-down minimum length (m).
    pub length_m: f64,
}

/// Wavelength λ = V/f (m) excited at frequency `f_hz` by a vehicle at `speed_m_s`.
pub fn excited_wavelength(speed_m_s: f64, f_hz: f64) -> Result<f64> {
    check_positive("speed_m_s", speed_m_s)?;
    check_positive("f_hz", f_hz)?;
    Ok(speed_m_s / f_hz)
}

/// Minimum measurement length for a speed (m/s): Table 6 gives 350 / 550 / 650 m at
/// 160 / 250 / 300 km/h with the defaults.
pub fn minimum_measurement_length(speed_m_s: f64, params: &MinLengthParams) -> Result<MinLength> {
    params.validate()?;
    let wavelength_m = excited_wavelength(speed_m_s, params.frequency_hz)?;
    let exact = params.repeats * wavelength_m;
    // A tiny relative tolerance keeps exact multiples (e.g. 400.0000000001) from dropping a step.
    let length = (exact / params.rounding_m * (1.0 + 1e-12)).floor() * params.rounding_m;
    Ok(MinLength {
        speed_m_s,
        wavelength_m,
        exact_length_m: exact,
        length_m: length,
    })
}

/// km/h → m/s.
pub fn kmh_to_m_s(v_kmh: f64) -> f64 {
    v_kmh / 3.6
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_to(x: f64, decimals: i32) -> f64 {
        let p = 10f64.powi(decimals);
        (x * p).round() / p
    }

    #[test]
    fn reproduces_table_6() {
        // Reference: dissertation Table 6 (λ to 0.1 m, length exact).
        for (v, lambda, len) in [
            (160.0, 44.4, 350.0),
            (250.0, 69.4, 550.0),
            (300.0, 83.3, 650.0),
        ] {
            let r = minimum_measurement_length(kmh_to_m_s(v), &MinLengthParams::default()).unwrap();
            assert_eq!(round_to(r.wavelength_m, 1), lambda, "{v} km/h");
            assert_eq!(r.length_m, len, "{v} km/h");
        }
    }

    #[test]
    fn reproduces_table_42() {
        // Reference: dissertation Table 42 (to 0.01 m). Its 160 km/h, 20 Hz entry "2.20" is
        // the text's rounding of 160/3.6/20 = 2.222 m, so 2.22 is asserted here.
        let speeds = [80.0, 120.0, 160.0, 200.0, 250.0, 300.0, 350.0];
        let f45 = [4.94, 7.41, 9.88, 12.35, 15.43, 18.52, 21.60];
        let f20 = [1.11, 1.67, 2.22, 2.78, 3.47, 4.17, 4.86];
        for (i, v) in speeds.iter().enumerate() {
            let l45 = excited_wavelength(kmh_to_m_s(*v), 4.5).unwrap();
            let l20 = excited_wavelength(kmh_to_m_s(*v), 20.0).unwrap();
            assert_eq!(round_to(l45, 2), f45[i], "{v} km/h at 4.5 Hz");
            assert_eq!(round_to(l20, 2), f20[i], "{v} km/h at 20 Hz");
        }
        assert!(
            (round_to(excited_wavelength(kmh_to_m_s(160.0), 20.0).unwrap(), 1) - 2.2).abs() < 1e-12
        );
        assert!(excited_wavelength(0.0, 1.0).is_err());
    }
}
