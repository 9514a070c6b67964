//! The loop's static track model: the rail (dvti-fem's Euler–Bernoulli elements, one per bay,
//! exact for loads and readings at seats and for the Hermite interpolation in between) on
//! discrete seats. Each seat is a linear pad between the rail and a sleeper dof, and a
//! below-pad spring (everything under the sleeper in series) from the sleeper to the ground,
//! which may carry a gap (voided / hanging sleeper) and a progressive law. Optional shear
//! springs couple neighbouring sleepers through the ballast (Pasternak layer); the rail's
//! bending stiffness carries a factor; the Benkelman reading may subtract the deflection of an
//! instrument reference foot inside the bowl.
//!
//! Dofs seat by seat: w_i = 3i, θ_i = 3i + 1, sleeper s_i = 3i + 2 (half-bandwidth 4).
//! SI units: m, N, N/m; w positive downward.

use crate::banded::Banded;
use crate::error::{check_non_negative, check_positive, param, LoopResult};
use dvti_fem::{BeamElement, BeamTheory, Rail};
use serde::Serialize;

/// Rail deflection dof of seat i.
pub fn dof_w(i: usize) -> usize {
    3 * i
}
/// Rail rotation dof of seat i.
pub fn dof_theta(i: usize) -> usize {
    3 * i + 1
}
/// Sleeper dof of seat i.
pub fn dof_s(i: usize) -> usize {
    3 * i + 2
}

/// The Benkelman instrument's reference foot inside the deflection bowl: a reading at seat m
/// is w(x_m) − weight·w(x_m + direction·distance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Instrument {
    /// Weight of the foot's deflection in the reading (lever ratio × ground/rail deflection
    /// ratio), 0 ≤ weight ≤ 1.
    pub weight: f64,
    /// Distance of the foot from the probe (m), signed: positive = in the direction the
    /// deflection lines run (away from the load), negative = toward the load.
    pub distance: f64,
    /// Direction of the deflection lines along x (+1 toward higher seats, −1 lower).
    pub direction: f64,
}

/// Tangent floor of an open gap, relative to the seat's stiffness: keeps the sleeper dof of
/// a hanging sleeper regular in Newton's method (the residual uses the exact law).
pub const OPEN_GAP_TANGENT: f64 = 1e-7;

/// The static model (plain data; see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticModel {
    /// Rail (E·I from it, times `ei_factor`).
    pub rail: Rail,
    /// Seat positions (m), strictly increasing.
    pub seat_x: Vec<f64>,
    /// Pad stiffness (N/m), the same at every seat (the calibration template's pad).
    pub pad_stiffness: f64,
    /// Below-pad stiffness of every seat (N/m): its initial tangent.
    pub below_pad: Vec<f64>,
    /// Gap under every sleeper (m, ≥ 0): the below-pad spring carries no load while the
    /// sleeper's deflection is between 0 and the gap. 0 = no void.
    pub gap: Vec<f64>,
    /// Progressive coefficient β (dimensionless): the below-pad tangent is
    /// b·(1 + β·δ/δref) for compression δ > 0 (linear in uplift). 0 = linear.
    pub progressive: f64,
    /// Reference deflection δref of the progressive law (m).
    pub delta_ref: f64,
    /// Shear spring between neighbouring sleepers (N/m), 0 = none.
    pub shear: f64,
    /// Factor on the rail's bending stiffness E·I.
    pub ei_factor: f64,
    /// Instrument reference foot (None = an ideal reference outside the bowl).
    pub instrument: Option<Instrument>,
}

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

/// Half-width of the rounding of the gap law's corners (m): 0.01 mm, the
/// Benkelman resolution. A contact never closes perfectly sharply, and the rounded law is
/// continuously differentiable, so Newton's method and the least-squares fit see no kinks.
pub const GAP_ROUNDING: f64 = 1e-5;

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

/// The below-pad law F(δ) = b·(e + β·c²/(2·δref)) with the dead band
/// e = R(δ − g) − R(−δ) and compression beyond the gap c = R(δ − g), R the rounded ramp:
/// e = δ in uplift, 0 inside the gap, δ − g in contact. At g = 0 (R(x) − R(−x) = x) and
/// β = 0 it is the linear spring exactly, so the base model is nested in every static
/// effect. Uplift stays linear: the base model's tension stands for the dead-weight preload.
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

/// Position of x on the rail: element (bay) index, local coordinate ξ, element length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailPoint {
    /// Bay index e (between seats e and e + 1).
    pub bay: usize,
    /// Local coordinate in [0, 1].
    pub xi: f64,
    /// Bay length (m).
    pub length: f64,
}

impl StaticModel {
    /// A linear model: every seat at `below_pad`, no effect.
    pub fn linear(rail: Rail, seat_x: Vec<f64>, pad_stiffness: f64, below_pad: Vec<f64>) -> Self {
        let n = seat_x.len();
        StaticModel {
            rail,
            seat_x,
            pad_stiffness,
            below_pad,
            gap: vec![0.0; n],
            progressive: 0.0,
            delta_ref: 1e-3,
            shear: 0.0,
            ei_factor: 1.0,
            instrument: None,
        }
    }

    /// Number of seats.
    pub fn n_seats(&self) -> usize {
        self.seat_x.len()
    }

    /// Number of dofs.
    pub fn n_dofs(&self) -> usize {
        3 * self.seat_x.len()
    }

    /// Whether every seat law is linear (no gap, no progression): one factorisation serves
    /// every load case.
    pub fn is_linear(&self) -> bool {
        self.progressive == 0.0 && self.gap.iter().all(|&g| g == 0.0)
    }

    /// Checks sizes and values; errors name the seat.
    pub fn validate(&self) -> LoopResult<()> {
        self.rail
            .validate()
            .map_err(|e| param("rail", e.to_string()))?;
        let n = self.seat_x.len();
        if n < 2 {
            return Err(param("seat_x", format!("needs at least 2 seats, got {n}")));
        }
        if self.below_pad.len() != n || self.gap.len() != n {
            return Err(param(
                "below_pad/gap",
                format!(
                    "{} stiffnesses and {} gaps for {n} seats",
                    self.below_pad.len(),
                    self.gap.len()
                ),
            ));
        }
        for w in self.seat_x.windows(2) {
            if !(w[1] - w[0] > 0.0 && w[0].is_finite() && w[1].is_finite()) {
                return Err(param("seat_x", "positions must be finite and increase"));
            }
        }
        for (i, (&b, &g)) in self.below_pad.iter().zip(&self.gap).enumerate() {
            if !(b.is_finite() && b > 0.0) {
                return Err(param(
                    "below_pad",
                    format!("seat index {i}: {b} N/m must be > 0"),
                ));
            }
            if !(g.is_finite() && g >= 0.0) {
                return Err(param("gap", format!("seat index {i}: {g} m must be >= 0")));
            }
        }
        check_positive("pad_stiffness", self.pad_stiffness)?;
        check_positive("delta_ref", self.delta_ref)?;
        check_positive("ei_factor", self.ei_factor)?;
        check_non_negative("shear", self.shear)?;
        if !self.progressive.is_finite() {
            return Err(param("progressive", "must be finite"));
        }
        if let Some(ins) = &self.instrument {
            if !(ins.weight.is_finite() && ins.distance.is_finite()) || ins.direction.abs() != 1.0 {
                return Err(param("instrument", format!("{ins:?} is invalid")));
            }
        }
        Ok(())
    }

    /// Law state of seat i at sleeper deflection δ.
    pub fn law(&self, i: usize, delta: f64) -> LawState {
        below_pad_law(
            self.below_pad[i],
            self.gap[i],
            self.progressive,
            self.delta_ref,
            delta,
        )
    }

    /// Locates x on the rail (None outside the first and last seat).
    pub fn locate(&self, x: f64) -> Option<RailPoint> {
        let n = self.seat_x.len();
        let (first, last) = (*self.seat_x.first()?, *self.seat_x.last()?);
        if !x.is_finite() || x < first || x > last || n < 2 {
            return None;
        }
        let upper = self.seat_x.partition_point(|&s| s <= x);
        let bay = upper.saturating_sub(1).min(n - 2);
        let length = self.seat_x[bay + 1] - self.seat_x[bay];
        Some(RailPoint {
            bay,
            xi: ((x - self.seat_x[bay]) / length).clamp(0.0, 1.0),
            length,
        })
    }
}

/// Geometry shared by every evaluation of one seat layout: unit-EI element matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Element stiffness of each bay for E·I factor 1.
    pub bay_stiffness: Vec<[[f64; 4]; 4]>,
    /// Bay elements (factor 1) for shape functions.
    pub elements: Vec<BeamElement>,
}

impl Geometry {
    /// Element matrices of `model`'s rail and layout (Euler–Bernoulli, one element per bay).
    pub fn new(model: &StaticModel) -> Geometry {
        let elements: Vec<BeamElement> = model
            .seat_x
            .windows(2)
            .map(|w| BeamElement::new(&model.rail, w[1] - w[0], BeamTheory::EulerBernoulli))
            .collect();
        Geometry {
            bay_stiffness: elements.iter().map(|e| e.stiffness()).collect(),
            elements,
        }
    }

    /// Global dofs of bay e.
    pub fn bay_dofs(e: usize) -> [usize; 4] {
        [dof_w(e), dof_theta(e), dof_w(e + 1), dof_theta(e + 1)]
    }

    /// The linear part of the stiffness: rail, pads, shear springs (no below-pad springs).
    pub fn linear_part(&self, model: &StaticModel) -> Banded {
        let n = model.n_seats();
        let mut k = Banded::zeros(3 * n);
        for (e, ke) in self.bay_stiffness.iter().enumerate() {
            let d = Geometry::bay_dofs(e);
            for a in 0..4 {
                for b in a..4 {
                    let v = model.ei_factor * ke[a][b];
                    if a == b {
                        k.add(d[a], d[a], v);
                    } else {
                        k.add(d[a], d[b], v);
                    }
                }
            }
        }
        for i in 0..n {
            k.spring(dof_w(i), Some(dof_s(i)), model.pad_stiffness);
            if model.shear > 0.0 && i + 1 < n {
                k.spring(dof_s(i), Some(dof_s(i + 1)), model.shear);
            }
        }
        k
    }

    /// Hermite deflection shape at ξ and its x-derivative (1/m).
    pub fn shape_and_slope(&self, p: &RailPoint) -> ([f64; 4], [f64; 4]) {
        let n = self.elements[p.bay].shape(p.xi);
        let (x, l) = (p.xi, p.length);
        let slope = [
            (-6.0 * x + 6.0 * x * x) / l,
            1.0 - 4.0 * x + 3.0 * x * x,
            (6.0 * x - 6.0 * x * x) / l,
            -2.0 * x + 3.0 * x * x,
        ];
        (n, slope)
    }
}

/// The reading functional of a measured seat: reading = Σ coeff·u[dof].
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// (dof, coefficient) terms.
    pub terms: Vec<(usize, f64)>,
    /// The foot's rail point with shape and slope (None: no instrument or foot off the rail).
    pub foot: Option<(RailPoint, [f64; 4], [f64; 4])>,
}

impl Reading {
    /// Reading functional of seat m under `model`'s instrument.
    pub fn new(model: &StaticModel, geom: &Geometry, m: usize) -> Reading {
        let mut terms = vec![(dof_w(m), 1.0)];
        let mut foot = None;
        if let Some(ins) = &model.instrument {
            let x = model.seat_x[m] + ins.direction * ins.distance;
            if let Some(p) = model.locate(x) {
                let (n, s) = geom.shape_and_slope(&p);
                for (d, v) in Geometry::bay_dofs(p.bay).iter().zip(n) {
                    terms.push((*d, -ins.weight * v));
                }
                foot = Some((p, n, s));
            }
        }
        Reading { terms, foot }
    }

    /// Value for the dof vector u.
    pub fn value(&self, u: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|&(d, c)| c * u.get(d).copied().unwrap_or(0.0))
            .sum()
    }

    /// The functional as a dense vector of length n.
    pub fn dense(&self, n: usize) -> Vec<f64> {
        let mut v = vec![0.0; n];
        for &(d, c) in &self.terms {
            if d < n {
                v[d] += c;
            }
        }
        v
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
