//! Two-node beam element matrices (dofs w₁, θ₁, w₂, θ₂; w positive downward, θ the section
//! rotation, = dw/dx for Euler–Bernoulli). Timoshenko uses interdependent interpolation
//! (Friedman & Kosmatka 1993; Przemieniecki's consistent mass), which reduces exactly to the
//! Hermite element at φ = 0 and does not lock.

use crate::model::{BeamTheory, Rail};

/// Element matrices and shape functions of one rail element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamElement {
    /// Element length (m).
    pub length: f64,
    /// Bending stiffness EI (N·m²).
    pub ei: f64,
    /// Shear parameter φ = 12·EI/(κ·G·A·L²); 0 for Euler–Bernoulli.
    pub phi: f64,
    /// Mass per length ρA (kg/m).
    pub rho_a: f64,
    /// Rotary inertia per length ρI (kg·m); used for Timoshenko only.
    pub rho_i: f64,
}

impl BeamElement {
    /// Element of `length` for `rail` under `theory`.
    pub fn new(rail: &Rail, length: f64, theory: BeamTheory) -> BeamElement {
        let ei = rail.bending_stiffness();
        let (phi, rho_i) = match theory {
            BeamTheory::EulerBernoulli => (0.0, 0.0),
            BeamTheory::Timoshenko => (
                12.0 * ei
                    / (rail.shear_coefficient * rail.shear_modulus * rail.area * length * length),
                rail.mass_per_length * rail.second_moment / rail.area,
            ),
        };
        BeamElement {
            length,
            ei,
            phi,
            rho_a: rail.mass_per_length,
            rho_i,
        }
    }

    /// 4×4 stiffness matrix.
    pub fn stiffness(&self) -> [[f64; 4]; 4] {
        let l = self.length;
        let p = self.phi;
        let f = self.ei / (l * l * l * (1.0 + p));
        let a = 12.0 * f;
        let b = 6.0 * l * f;
        let c = (4.0 + p) * l * l * f;
        let d = (2.0 - p) * l * l * f;
        [[a, b, -a, b], [b, c, -b, d], [-a, -b, a, -b], [b, d, -b, c]]
    }

    /// 4×4 consistent mass matrix (translational + rotary inertia for Timoshenko).
    pub fn mass(&self) -> [[f64; 4]; 4] {
        let l = self.length;
        let p = self.phi;
        let s = self.rho_a * l / ((1.0 + p) * (1.0 + p));
        let m11 = s * (13.0 / 35.0 + 7.0 * p / 10.0 + p * p / 3.0);
        let m12 = s * (11.0 / 210.0 + 11.0 * p / 120.0 + p * p / 24.0) * l;
        let m13 = s * (9.0 / 70.0 + 3.0 * p / 10.0 + p * p / 6.0);
        let m14 = -s * (13.0 / 420.0 + 3.0 * p / 40.0 + p * p / 24.0) * l;
        let m22 = s * (1.0 / 105.0 + p / 60.0 + p * p / 120.0) * l * l;
        let m24 = -s * (1.0 / 140.0 + p / 60.0 + p * p / 120.0) * l * l;
        let mut m = [
            [m11, m12, m13, m14],
            [m12, m22, -m14, m24],
            [m13, -m14, m11, -m12],
            [m14, m24, -m12, m22],
        ];
        if self.rho_i > 0.0 {
            let r = self.rho_i / ((1.0 + p) * (1.0 + p) * l);
            let r11 = r * 6.0 / 5.0;
            let r12 = r * (1.0 / 10.0 - p / 2.0) * l;
            let r22 = r * (2.0 / 15.0 + p / 6.0 + p * p / 3.0) * l * l;
            let r24 = r * (-1.0 / 30.0 - p / 6.0 + p * p / 6.0) * l * l;
            let rot = [
                [r11, r12, -r11, r12],
                [r12, r22, -r12, r24],
                [-r11, -r12, r11, -r12],
                [r12, r24, -r12, r22],
            ];
            for (mi, ri) in m.iter_mut().zip(rot.iter()) {
                for (mij, rij) in mi.iter_mut().zip(ri.iter()) {
                    *mij += rij;
                }
            }
        }
        m
    }

    /// Deflection shape functions at local coordinate ξ ∈ [0, 1]: w(ξ) = N·[w₁ θ₁ w₂ θ₂].
    /// Also the consistent nodal load vector of a unit point load at ξ.
    pub fn shape(&self, xi: f64) -> [f64; 4] {
        let l = self.length;
        let p = self.phi;
        let g = 1.0 / (1.0 + p);
        let (x2, x3) = (xi * xi, xi * xi * xi);
        [
            g * (1.0 - 3.0 * x2 + 2.0 * x3 + p * (1.0 - xi)),
            g * l * (xi - 2.0 * x2 + x3 + 0.5 * p * (xi - x2)),
            g * (3.0 * x2 - 2.0 * x3 + p * xi),
            g * l * (-x2 + x3 + 0.5 * p * (x2 - xi)),
        ]
    }

    /// Bending-curvature operator at ξ: κ(ξ) = B·[w₁ θ₁ w₂ θ₂] (1/m). The bending moment is
    /// M = −EI·κ, positive when sagging (w positive downward).
    pub fn curvature(&self, xi: f64) -> [f64; 4] {
        let l = self.length;
        let p = self.phi;
        let g = 1.0 / (1.0 + p);
        let a = 6.0 * (2.0 * xi - 1.0) * g / (l * l);
        [
            a,
            (6.0 * xi - (4.0 + p)) * g / l,
            -a,
            (6.0 * xi - (2.0 - p)) * g / l,
        ]
    }

    /// Bending moment (N·m, sagging positive) at ξ for element dofs `u`.
    pub fn moment(&self, xi: f64, u: &[f64; 4]) -> f64 {
        let b = self.curvature(xi);
        -self.ei * (b[0] * u[0] + b[1] * u[1] + b[2] * u[2] + b[3] * u[3])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cantilever (node 1 clamped) with tip load P: EB tip deflection P·L³/(3EI); the
    /// Timoshenko element adds the shear term P·L/(κGA) exactly (one element suffices).
    #[test]
    fn cantilever_tip_deflection_single_element() {
        let rail = Rail::r60e2();
        let l = 0.6;
        let p = 1.0e4;
        for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let e = BeamElement::new(&rail, l, theory);
            let k = e.stiffness();
            // Reduced 2x2 system on (w2, θ2).
            let (a, b, c) = (k[2][2], k[2][3], k[3][3]);
            let det = a * c - b * b;
            let w2 = c * p / det;
            let mut exact = p * l * l * l / (3.0 * rail.bending_stiffness());
            if theory == BeamTheory::Timoshenko {
                exact += p * l / (rail.shear_coefficient * rail.shear_modulus * rail.area);
            }
            assert!(
                (w2 - exact).abs() / exact < 1e-12,
                "{theory:?}: {w2} vs {exact}"
            );
        }
    }

    /// Shape functions sum to 1 (rigid translation) and the consistent mass sums to ρA·L.
    #[test]
    fn partition_of_unity_and_total_mass() {
        let rail = Rail::r60e2();
        for theory in [BeamTheory::EulerBernoulli, BeamTheory::Timoshenko] {
            let e = BeamElement::new(&rail, 0.15, theory);
            for xi in [0.0, 0.3, 0.5, 0.9, 1.0] {
                let n = e.shape(xi);
                assert!((n[0] + n[2] - 1.0).abs() < 1e-14);
            }
            let m = e.mass();
            // Translational mass: u = (1, 0, 1, 0) gives uᵀMu = ρA·L.
            let total = m[0][0] + m[0][2] + m[2][0] + m[2][2];
            assert!((total - rail.mass_per_length * 0.15).abs() < 1e-12);
        }
    }
}
