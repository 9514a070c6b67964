//! Zimmermann's closed form for a single wheel load on a long track: the rail as an infinite
//! Euler–Bernoulli beam on a continuous Winkler foundation of modulus C/a (C: support
//! stiffness per seat, a: seat spacing). THESIS.md Table 1:
//! L = (4EI·a/C)^¼, y0 = Q·a/(2·C·L), S = Q·a/(2L), M0 = Q·L/4.

use crate::error::{positive, FemError, FemResult};
use serde::Serialize;

/// Inputs of Zimmermann's theory (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZimmermannInput {
    /// Rail bending stiffness EI (N·m²).
    pub bending_stiffness: f64,
    /// Seat spacing a (m).
    pub spacing: f64,
    /// Support (system) stiffness per seat C (N/m).
    pub support_stiffness: f64,
    /// Wheel load Q (N).
    pub wheel_load: f64,
}

/// Zimmermann's results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Zimmermann {
    /// The inputs.
    pub input: ZimmermannInput,
    /// Characteristic length L (m).
    pub length: f64,
    /// Maximum rail deflection y0 (m).
    pub max_deflection: f64,
    /// Maximum rail-seat load S (N).
    pub max_seat_load: f64,
    /// Maximum rail bending moment M0 (N·m), under the load.
    pub max_moment: f64,
}

impl ZimmermannInput {
    /// Checks every input is finite and positive.
    pub fn validate(&self) -> FemResult<()> {
        for (name, v) in [
            ("bending_stiffness", self.bending_stiffness),
            ("spacing", self.spacing),
            ("support_stiffness", self.support_stiffness),
            ("wheel_load", self.wheel_load),
        ] {
            if !positive(v) {
                return Err(FemError::Param {
                    name,
                    what: format!("{v} must be finite and > 0"),
                });
            }
        }
        Ok(())
    }
}

/// Evaluates Zimmermann's relations.
pub fn zimmermann(input: ZimmermannInput) -> FemResult<Zimmermann> {
    input.validate()?;
    let ZimmermannInput {
        bending_stiffness: ei,
        spacing: a,
        support_stiffness: c,
        wheel_load: q,
    } = input;
    let length = (4.0 * ei * a / c).powf(0.25);
    Ok(Zimmermann {
        input,
        length,
        max_deflection: q * a / (2.0 * c * length),
        max_seat_load: q * a / (2.0 * length),
        max_moment: q * length / 4.0,
    })
}

impl Zimmermann {
    /// Winkler deflection line w(x) = y0·e^(−|x|/L)·(cos(|x|/L) + sin(|x|/L)) (m).
    pub fn deflection(&self, x: f64) -> f64 {
        let s = x.abs() / self.length;
        self.max_deflection * (-s).exp() * (s.cos() + s.sin())
    }

    /// Winkler moment line M(x) = M0·e^(−|x|/L)·(cos(|x|/L) − sin(|x|/L)) (N·m).
    pub fn moment(&self, x: f64) -> f64 {
        let s = x.abs() / self.length;
        self.max_moment * (-s).exp() * (s.cos() - s.sin())
    }

    /// Ballast surface pressure under the most loaded seat, p = S/area (Pa), for a
    /// sleeper-to-ballast contact `area` per rail (m²).
    pub fn ballast_pressure(&self, area: f64) -> f64 {
        self.max_seat_load / area
    }
}

/// Two springs in series (N/m): 1/(1/k1 + 1/k2).
pub fn series(k1: f64, k2: f64) -> f64 {
    1.0 / (1.0 / k1 + 1.0 / k2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Rail, B70_HALF_AREA};

    fn table1(pad_kn_mm: f64) -> Zimmermann {
        zimmermann(ZimmermannInput {
            bending_stiffness: Rail::r60e2().bending_stiffness(),
            spacing: 0.6,
            support_stiffness: series(pad_kn_mm * 1e6, 125e6),
            wheel_load: 100e3,
        })
        .unwrap()
    }

    /// THESIS.md Table 1, both columns. The table rounds C, y0, p to the printed digits and
    /// truncates S (35.58 → 35.5, 47.96 → 47.9); asserted within one unit of the last digit.
    #[test]
    fn table1_both_columns() {
        // (pad kN/mm, C kN/mm, y0 mm, S kN, p N/mm²)
        for (pad, c, y0, s, p) in [
            (40.0, 30.3, 1.17, 35.5, 0.13),
            (500.0, 100.0, 0.48, 47.9, 0.18),
        ] {
            let z = table1(pad);
            let c_kn_mm = z.input.support_stiffness / 1e6;
            assert!((c_kn_mm - c).abs() <= 0.05, "C {c_kn_mm} vs {c}");
            assert!(
                (z.max_deflection * 1e3 - y0).abs() <= 0.005,
                "y0 {} vs {y0}",
                z.max_deflection * 1e3
            );
            let s_kn = z.max_seat_load / 1e3;
            assert!(
                s_kn - s >= 0.0 && s_kn - s < 0.1,
                "S {s_kn} vs {s} (truncated)"
            );
            let p_n_mm2 = z.ballast_pressure(B70_HALF_AREA) / 1e6;
            assert!((p_n_mm2 - p).abs() <= 0.005, "p {p_n_mm2} vs {p}");
        }
    }

    /// Equilibrium of the Winkler line: ∫ (C/a)·w dx = Q (trapezoid over ±12 L, 0.1 % tol).
    #[test]
    fn winkler_line_carries_the_load() {
        let z = table1(40.0);
        let n = 20_000;
        let (lo, hi) = (-12.0 * z.length, 12.0 * z.length);
        let h = (hi - lo) / n as f64;
        let k = z.input.support_stiffness / z.input.spacing;
        let integral: f64 = (0..=n)
            .map(|i| {
                let wgt = if i == 0 || i == n { 0.5 } else { 1.0 };
                wgt * k * z.deflection(lo + i as f64 * h) * h
            })
            .sum();
        assert!((integral - 100e3).abs() / 100e3 < 1e-3, "{integral}");
        assert!((z.moment(0.0) - z.max_moment).abs() < 1e-9);
    }
}
