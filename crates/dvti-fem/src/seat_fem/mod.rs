//! The static seat model: one FEM for every static question asked of a rail on discrete
//! seats with measured readings. The rail is dvti-fem's Euler–Bernoulli element, one per
//! bay (exact for loads and readings anywhere on the rail: there is no support inside a
//! bay, so the Hermite cubic is the exact deflection there). Each seat is a linear pad
//! between the rail and a sleeper dof and a below-pad layer from the sleeper to the ground.
//!
//! The model is assembled from local contributions (fenris-style: element work is local,
//! the global assembly only scatters):
//! - rail bay elements (factor on E·I),
//! - pads (linear springs rail → sleeper),
//! - a support law per below-pad layer ([`law::SupportLaw`]: linear, with a gap, progressive),
//! - coupling elements between neighbouring sleeper dofs (Pasternak shear springs),
//! - load operators (a wheel load at its seat, or shifted along the rail),
//! - reading operators ([`reading::Reading`]: rail deflection at a seat, optionally minus a
//!   weighted instrument-foot deflection, plus a zero offset of the station).
//!
//! [`Evaluator`] solves the load cases (one factorisation for linear laws, low-rank updates
//! for a few gaps, Newton's method otherwise) and gives adjoint sensitivities of every
//! reading with respect to the model's parameters [`FemParam`].
//!
//! Dofs seat by seat: w_i = 3i, θ_i = 3i + 1, sleeper s_i = 3i + 2 (half-bandwidth 4).
//! SI units: m, N, N/m; w positive downward.

mod evaluate;
pub mod law;
mod low_rank;
mod params;
pub mod reading;

pub use evaluate::{Evaluation, Evaluator, LoadCase};
pub use law::{
    below_pad_law, GapProgressive, LawState, SupportLaw, GAP_ROUNDING, OPEN_GAP_TANGENT,
};
pub use params::FemParam;
pub use reading::{Instrument, Reading};

use crate::element::BeamElement;
use crate::error::{FemError, FemResult};
use crate::linalg::Banded;
use crate::model::{BeamTheory, Rail};
use serde::Serialize;

/// Half-bandwidth of the seat-ordered stiffness (a bay element spans w_i … θ_{i+1}).
pub const BANDWIDTH: usize = 4;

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

fn param(name: &'static str, what: impl Into<String>) -> FemError {
    FemError::Param {
        name,
        what: what.into(),
    }
}

fn is_empty(v: &[f64]) -> bool {
    v.is_empty()
}

/// The static seat model (plain data; see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticModel {
    /// Rail (E·I from it, times `ei_factor`).
    pub rail: Rail,
    /// Seat positions (m), strictly increasing.
    pub seat_x: Vec<f64>,
    /// Pad stiffness (N/m), the same at every seat.
    pub pad_stiffness: f64,
    /// Below-pad stiffness of every seat (N/m): its initial tangent.
    pub below_pad: Vec<f64>,
    /// Gap under every sleeper (m, ≥ 0): the below-pad layer carries no load while the
    /// sleeper's deflection is between 0 and the gap. 0 = no void.
    pub gap: Vec<f64>,
    /// Progressive coefficient β of every below-pad law (dimensionless); 0 = linear.
    pub progressive: f64,
    /// Reference deflection δref of the progressive law (m).
    pub delta_ref: f64,
    /// Shear coupling spring between neighbouring sleepers (N/m), 0 = none.
    pub shear: f64,
    /// Factor on the rail's bending stiffness E·I.
    pub ei_factor: f64,
    /// Instrument reference foot (None = an ideal reference outside the bowl).
    pub instrument: Option<Instrument>,
    /// Zero offset (m) of the readings of the lines loaded at each seat (empty = none).
    #[serde(skip_serializing_if = "is_empty", default)]
    pub reading_offset: Vec<f64>,
    /// Longitudinal shift (m) of the wheel load of the lines loaded at each seat, signed
    /// along x (empty = every load exactly over its seat).
    #[serde(skip_serializing_if = "is_empty", default)]
    pub load_shift: Vec<f64>,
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
            reading_offset: Vec::new(),
            load_shift: Vec::new(),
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

    /// The support law of seat i's below-pad layer.
    pub fn support_law(&self, i: usize) -> GapProgressive {
        GapProgressive {
            gap: self.gap.get(i).copied().unwrap_or(0.0),
            beta: self.progressive,
            delta_ref: self.delta_ref,
        }
    }

    /// Whether every seat law is linear: one factorisation serves every load case.
    pub fn is_linear(&self) -> bool {
        (0..self.n_seats()).all(|i| self.support_law(i).is_linear())
    }

    /// Law state of seat i at sleeper deflection δ.
    pub fn law(&self, i: usize, delta: f64) -> LawState {
        self.support_law(i).state(self.below_pad[i], delta)
    }

    /// Zero offset of the readings of lines loaded at seat i (m).
    pub fn offset_of(&self, load: usize) -> f64 {
        self.reading_offset.get(load).copied().unwrap_or(0.0)
    }

    /// Shift of the wheel load of lines loaded at seat i (m).
    pub fn shift_of(&self, load: usize) -> f64 {
        self.load_shift.get(load).copied().unwrap_or(0.0)
    }

    /// Checks sizes and values; errors name the seat.
    pub fn validate(&self) -> FemResult<()> {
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
        for (name, v) in [
            ("pad_stiffness", self.pad_stiffness),
            ("delta_ref", self.delta_ref),
            ("ei_factor", self.ei_factor),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(param(name, format!("{v} must be finite and > 0")));
            }
        }
        if !(self.shear.is_finite() && self.shear >= 0.0) {
            return Err(param(
                "shear",
                format!("{} must be finite and >= 0", self.shear),
            ));
        }
        if !self.progressive.is_finite() {
            return Err(param("progressive", "must be finite"));
        }
        if let Some(ins) = &self.instrument {
            if !(ins.weight.is_finite() && ins.distance.is_finite()) || ins.direction.abs() != 1.0 {
                return Err(param("instrument", format!("{ins:?} is invalid")));
            }
        }
        for (name, v) in [
            ("reading_offset", &self.reading_offset),
            ("load_shift", &self.load_shift),
        ] {
            if !(v.is_empty() || v.len() == n) || v.iter().any(|x| !x.is_finite()) {
                return Err(param(
                    name,
                    format!("{} finite values expected (or none), got {}", n, v.len()),
                ));
            }
        }
        Ok(())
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

/// Element matrices shared by every evaluation of one seat layout (E·I factor 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Element stiffness of each bay for E·I factor 1.
    pub bay_stiffness: Vec<[[f64; 4]; 4]>,
    /// Bay elements (factor 1) for shape functions.
    pub elements: Vec<BeamElement>,
}

/// Load operator of one load case: the consistent nodal load of a unit wheel load.
pub(crate) type LoadTerms = Vec<(usize, f64)>;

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

    /// The linear part of the stiffness: rail elements, pads and coupling elements (no
    /// below-pad layers; those are added by the support laws).
    pub fn linear_part(&self, model: &StaticModel) -> Banded {
        let n = model.n_seats();
        let mut k = Banded::zeros(3 * n, BANDWIDTH);
        for (e, ke) in self.bay_stiffness.iter().enumerate() {
            let d = Geometry::bay_dofs(e);
            for a in 0..4 {
                for b in a..4 {
                    k.add(d[a], d[b], model.ei_factor * ke[a][b]);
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

    /// Load operator of a unit wheel load on seat `load` (shifted by the model's load shift):
    /// the rail deflection dof of the seat, or the bay's consistent nodal loads.
    pub(crate) fn load_terms(&self, model: &StaticModel, load: usize) -> FemResult<LoadTerms> {
        let shift = model.shift_of(load);
        if shift == 0.0 {
            return Ok(vec![(dof_w(load), 1.0)]);
        }
        let x = model.seat_x[load] + shift;
        let p = model.locate(x).ok_or_else(|| {
            param(
                "load_shift",
                format!("the load of seat index {load} shifted by {shift} m is off the rail"),
            )
        })?;
        let (n, _) = self.shape_and_slope(&p);
        Ok(Geometry::bay_dofs(p.bay).into_iter().zip(n).collect())
    }

    /// d(load operator)/dx of a unit wheel load on seat `load` at its shifted position.
    pub(crate) fn load_slope_terms(&self, model: &StaticModel, load: usize) -> LoadTerms {
        let x = model.seat_x[load] + model.shift_of(load);
        match model.locate(x) {
            Some(p) => {
                let (_, s) = self.shape_and_slope(&p);
                Geometry::bay_dofs(p.bay).into_iter().zip(s).collect()
            }
            None => Vec::new(),
        }
    }
}
