//! Reading operators: what an instrument reads from the dof vector. A Benkelman reading at
//! seat m is the rail deflection there, minus the weighted deflection of the instrument's
//! reference foot when that foot stands inside the deflection bowl; the zero offset of the
//! station is added per load case by the evaluator.

use super::{dof_w, Geometry, RailPoint, StaticModel};
use serde::{Deserialize, Serialize};

/// The Benkelman instrument's reference foot inside the deflection bowl: a reading at seat m
/// is w(x_m) − weight·w(x_m + direction·distance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
