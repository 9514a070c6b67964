//! Hertzian wheel–rail normal contact (THESIS.md "Hertz wheel-rail contact"):
//! P = (δ/G)^{3/2} for a penetration δ > 0, P = 0 otherwise (the wheel lifts off), with the
//! contact constant G = 3.86·R^{−0.115}·10⁻⁸ m/N^{2/3} for a worn profile (R the wheel radius
//! in m). The linearised stiffness at a preload P₀ is k_H = dP/dδ = 3·P₀^{1/3}/(2G).
//!
//! THESIS.md quotes k_H ≈ 1.4 GN/m. With the worn-profile constant, R = 0.575 m and the
//! locomotive's ≈ 103 kN the formula gives ≈ 1.7 GN/m; 1.4 GN/m is what Zhai's constant for a
//! new conical tread, G = 4.57·R^{−0.149}·10⁻⁸, gives. Both are offered; the worn profile is
//! the default because THESIS.md names it.

use crate::error::{positive, DynError, DynResult};
use serde::{Deserialize, Serialize};

/// Which empirical Hertz constant to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum WheelProfile {
    /// Worn profile: G = 3.86·R^{−0.115}·10⁻⁸ m/N^{2/3} (THESIS.md).
    #[default]
    Worn,
    /// New conical tread (Zhai): G = 4.57·R^{−0.149}·10⁻⁸ m/N^{2/3}.
    Conical,
}

/// The Hertz law of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hertz {
    /// Contact constant G (m/N^{2/3}).
    pub g: f64,
}

impl Hertz {
    /// The constant for a wheel of rolling radius `radius` (m).
    pub fn new(radius: f64, profile: WheelProfile) -> DynResult<Hertz> {
        if !positive(radius) {
            return Err(DynError::Param {
                name: "wheel radius",
                what: format!("{radius} m must be finite and > 0"),
            });
        }
        let g = match profile {
            WheelProfile::Worn => 3.86e-8 * radius.powf(-0.115),
            WheelProfile::Conical => 4.57e-8 * radius.powf(-0.149),
        };
        Ok(Hertz { g })
    }

    /// Contact force (N) and its derivative dP/dδ (N/m) at penetration δ (m).
    #[inline]
    pub fn force(&self, delta: f64) -> (f64, f64) {
        if delta <= 0.0 {
            return (0.0, 0.0);
        }
        let r = delta / self.g;
        let s = r.sqrt();
        (r * s, 1.5 * s / self.g)
    }

    /// Penetration (m) that carries the force `p` (N, ≥ 0).
    pub fn penetration(&self, p: f64) -> f64 {
        if p <= 0.0 {
            0.0
        } else {
            self.g * p.powf(2.0 / 3.0)
        }
    }

    /// Linearised stiffness k_H = 3·P₀^{1/3}/(2G) (N/m) at preload `p0` (N).
    pub fn linear_stiffness(&self, p0: f64) -> f64 {
        1.5 * p0.max(0.0).cbrt() / self.g
    }

    /// Potential energy stored at penetration δ (J): ∫P dδ = (2/5)·P·δ.
    pub fn energy(&self, delta: f64) -> f64 {
        let (p, _) = self.force(delta);
        0.4 * p * delta.max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// G for R = 0.575 m (1.15 m wheel): 3.86e-8·0.575^−0.115 = 4.1140e-8; P = (δ/G)^1.5
    /// inverts the penetration; k_H at 102.5 kN ≈ 1.71 GN/m; the conical constant gives
    /// ≈ 1.41 GN/m, the THESIS.md "≈ 1.4 GN/m".
    #[test]
    fn hertz_constants_and_linear_stiffness() {
        let h = Hertz::new(0.575, WheelProfile::Worn).unwrap();
        let expect_g = 3.86e-8 * (0.575f64).ln().mul_add(-0.115, 0.0).exp();
        assert!((h.g - expect_g).abs() < 1e-20);
        assert!((h.g - 4.1140e-8).abs() < 0.0005e-8, "G = {}", h.g);
        let p0 = 102.5e3;
        let d = h.penetration(p0);
        assert!((h.force(d).0 - p0).abs() < 1e-6 * p0);
        let k = h.linear_stiffness(p0);
        assert!((k - 1.707e9).abs() < 0.005e9, "k_H = {k}");
        // Derivative by central difference agrees with the analytic one to 1e-6.
        let e = 1e-9;
        let fd = (h.force(d + e).0 - h.force(d - e).0) / (2.0 * e);
        assert!((fd - h.force(d).1).abs() < 1e-6 * fd);
        assert!((h.force(d).1 - k).abs() < 1e-9 * k);
        let c = Hertz::new(0.575, WheelProfile::Conical).unwrap();
        let kc = c.linear_stiffness(p0);
        assert!((kc - 1.41e9).abs() < 0.02e9, "conical k_H = {kc}");
    }

    /// Loss of contact: no force, no stiffness, no energy for δ ≤ 0; energy = ∫P dδ.
    #[test]
    fn no_tension_and_energy() {
        let h = Hertz::new(0.46, WheelProfile::Worn).unwrap();
        assert_eq!(h.force(-1e-4), (0.0, 0.0));
        assert_eq!(h.force(0.0), (0.0, 0.0));
        assert_eq!(h.energy(-1.0), 0.0);
        let d = 8e-5;
        let n = 20000;
        let integral: f64 = (0..n)
            .map(|i| h.force((i as f64 + 0.5) * d / n as f64).0 * d / n as f64)
            .sum();
        assert!((integral - h.energy(d)).abs() < 1e-6 * integral);
        assert!(Hertz::new(0.0, WheelProfile::Worn).is_err());
        assert!(Hertz::new(f64::NAN, WheelProfile::Worn).is_err());
    }
}
