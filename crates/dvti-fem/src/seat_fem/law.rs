//! Support laws of a seat's below-pad layer: the force the layer carries at a sleeper
//! deflection δ, its tangent and its derivatives with respect to the law's parameters.
//! Every law is nested in the linear spring (at its null parameters it is the spring
//! exactly), so a model without the effect is always a special case of the model with it.

use serde::{Deserialize, Serialize};

/// Value and derivatives of one seat's below-pad force law at sleeper deflection δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawState {
    /// Force (N, compression positive).
    pub force: f64,
    /// Exact tangent dF/dδ (N/m); 0 inside an open gap.
    pub tangent: f64,
    /// dF/dg (N/m).
    pub d_gap: f64,
    /// dF/dβ (N).
    pub d_beta: f64,
}

/// Half-width of the rounding of the gap law's corners (m): 0.01 mm, the Benkelman
/// resolution. A contact never closes perfectly sharply, and the rounded law is
/// continuously differentiable, so Newton's method and a least-squares fit see no kinks.
pub const GAP_ROUNDING: f64 = 1e-5;

/// Tangent floor of an open gap, relative to the seat's stiffness: keeps the sleeper dof of
/// a hanging sleeper regular in Newton's method (the residual uses the exact law).
pub const OPEN_GAP_TANGENT: f64 = 1e-7;

/// A below-pad support law: linear, with a gap (voided / hanging sleeper), progressive
/// (stiffening), or both. One value per seat; the progressive part is common to the model.
pub trait SupportLaw {
    /// Law state at sleeper deflection δ (m) for a seat of linear stiffness `b` (N/m).
    fn state(&self, b: f64, delta: f64) -> LawState;
    /// Whether the law is the linear spring (one factorisation serves every load case).
    fn is_linear(&self) -> bool;
}

/// The gapped progressive law F(δ) = b·(e + β·c²/(2·δref)) with the dead band
/// e = R(δ − g) − R(−δ) and compression beyond the gap c = R(δ − g), R the rounded ramp:
/// e = δ in uplift, 0 inside the gap, δ − g in contact. At g = 0 (R(x) − R(−x) = x) and
/// β = 0 it is the linear spring exactly. Uplift stays linear: the base model's tension
/// stands for the dead-weight preload.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GapProgressive {
    /// Gap under the sleeper (m, ≥ 0).
    pub gap: f64,
    /// Progressive coefficient β (dimensionless).
    pub beta: f64,
    /// Reference deflection δref of the progressive part (m, > 0).
    pub delta_ref: f64,
}

impl SupportLaw for GapProgressive {
    fn state(&self, b: f64, delta: f64) -> LawState {
        below_pad_law(b, self.gap, self.beta, self.delta_ref, delta)
    }

    fn is_linear(&self) -> bool {
        self.gap == 0.0 && self.beta == 0.0
    }
}

/// Smooth ramp max(x, 0) with quadratic rounding over |x| < ε, and its derivative.
fn ramp(x: f64) -> (f64, f64) {
    let e = GAP_ROUNDING;
    if x >= e {
        (x, 1.0)
    } else if x <= -e {
        (0.0, 0.0)
    } else {
        ((x + e) * (x + e) / (4.0 * e), (x + e) / (2.0 * e))
    }
}

/// The law of [`GapProgressive`] as a function: stiffness b, gap, β, δref, deflection δ.
pub fn below_pad_law(b: f64, gap: f64, beta: f64, delta_ref: f64, delta: f64) -> LawState {
    let (c, dc) = ramp(delta - gap);
    let (u, du) = ramp(-delta);
    let e = c - u;
    let de = dc + du;
    LawState {
        force: b * (e + beta * c * c / (2.0 * delta_ref)),
        tangent: b * (de + beta * c * dc / delta_ref),
        d_gap: -b * dc * (1.0 + beta * c / delta_ref),
        d_beta: b * c * c / (2.0 * delta_ref),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law is continuous at 0 and at the gap, linear at g = β = 0, and its derivatives
    /// equal central differences (1e-6 relative).
    #[test]
    fn below_pad_law_continuity_and_derivatives() {
        let (b, g, beta, dref) = (4e7, 3e-4, 0.8, 1e-3);
        let f = |d: f64| below_pad_law(b, g, beta, dref, d).force;
        // Inside the gap (away from the rounded corners) no force; at the corners the
        // rounding leaves at most b·ε/4.
        assert!(f(1e-4).abs() < 1e-9 && f(g).abs() <= 1.01 * b * GAP_ROUNDING / 4.0);
        assert_eq!(below_pad_law(b, 0.0, 0.0, dref, 7e-4).force, b * 7e-4);
        // Nested: g = 0, β = 0 is linear also inside the rounding.
        let lin = below_pad_law(b, 0.0, 0.0, dref, 0.3 * GAP_ROUNDING);
        assert!(
            (lin.force - b * 0.3 * GAP_ROUNDING).abs() < 1e-9 && (lin.tangent - b).abs() < 1e-6
        );
        for d in [-2e-4, -1e-6, 1e-4, g + 1e-6, 6e-4, 1.5e-3] {
            let s = below_pad_law(b, g, beta, dref, d);
            let h = 1e-10;
            let fd = (f(d + h) - f(d - h)) / (2.0 * h);
            assert!((fd - s.tangent).abs() <= 1e-6 * b, "tangent at {d}");
            let dg = (below_pad_law(b, g + h, beta, dref, d).force
                - below_pad_law(b, g - h, beta, dref, d).force)
                / (2.0 * h);
            assert!((dg - s.d_gap).abs() <= 1e-6 * b, "d_gap at {d}");
            let hb = 1e-6;
            let db = (below_pad_law(b, g, beta + hb, dref, d).force
                - below_pad_law(b, g, beta - hb, dref, d).force)
                / (2.0 * hb);
            assert!((db - s.d_beta).abs() <= 1e-6 * s.d_beta.abs().max(1.0));
        }
    }
}
