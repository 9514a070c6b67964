//! The model's parameters in internal coordinates, chosen so that a fit is well scaled and
//! its bounds are simple boxes: stiffnesses and factors in logarithms, gaps and offsets in
//! mm, the rest as is. Each maps onto one local contribution of [`StaticModel`], and its
//! sensitivity comes from that contribution's local derivative and the adjoint.

use super::evaluate::CaseState;
use super::{dof_s, Geometry, Instrument, Reading, StaticModel};
use serde::Serialize;

/// One parameter of the static seat model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FemParam {
    /// ln of one seat's below-pad stiffness (model seat index).
    SeatLnStiffness(usize),
    /// ln of a common below-pad stiffness of model seats `first..=last` (a boundary block).
    BlockLnStiffness {
        /// First model seat.
        first: usize,
        /// Last model seat (inclusive).
        last: usize,
    },
    /// Gap under the sleeper of a model seat (mm).
    GapMm(usize),
    /// Progressive coefficient β.
    Progressive,
    /// ln of the sleeper shear-coupling stiffness (N/m).
    ShearLn,
    /// ln of the rail bending-stiffness factor.
    EiLn,
    /// Weight of the instrument foot's deflection.
    InstrumentWeight,
    /// Distance of the instrument foot (m, signed, line direction).
    InstrumentDistance,
    /// Zero offset (mm) of the readings of the lines loaded at model seats `first..=last`.
    OffsetMm {
        /// First loaded model seat.
        first: usize,
        /// Last loaded model seat (inclusive).
        last: usize,
    },
    /// Longitudinal shift (m) of the wheel loads on model seats `first..=last`.
    LoadShift {
        /// First loaded model seat.
        first: usize,
        /// Last loaded model seat (inclusive).
        last: usize,
    },
}

fn default_instrument() -> Instrument {
    Instrument {
        weight: 0.0,
        distance: 0.0,
        direction: 1.0,
    }
}

/// Sets `v[first..=last]` to x, sizing an empty vector to n zeros first.
fn set_range(v: &mut Vec<f64>, n: usize, first: usize, last: usize, x: f64) {
    if v.len() != n {
        *v = vec![0.0; n];
    }
    for e in v.iter_mut().take(last.saturating_add(1)).skip(first) {
        *e = x;
    }
}

impl FemParam {
    /// Whether the parameter is part of the per-seat stiffness chain (regularised by
    /// neighbouring differences).
    pub fn is_stiffness(&self) -> bool {
        matches!(
            self,
            FemParam::SeatLnStiffness(_) | FemParam::BlockLnStiffness { .. }
        )
    }

    /// Value in internal coordinates from a model.
    pub fn get(&self, m: &StaticModel) -> f64 {
        match *self {
            FemParam::SeatLnStiffness(j) => m.below_pad.get(j).map_or(f64::NAN, |b| b.ln()),
            FemParam::BlockLnStiffness { first, .. } => {
                m.below_pad.get(first).map_or(f64::NAN, |b| b.ln())
            }
            FemParam::GapMm(j) => m.gap.get(j).map_or(f64::NAN, |g| g * 1e3),
            FemParam::Progressive => m.progressive,
            FemParam::ShearLn => m.shear.ln(),
            FemParam::EiLn => m.ei_factor.ln(),
            FemParam::InstrumentWeight => m.instrument.map_or(0.0, |i| i.weight),
            FemParam::InstrumentDistance => m.instrument.map_or(0.0, |i| i.distance),
            FemParam::OffsetMm { first, .. } => m.offset_of(first) * 1e3,
            FemParam::LoadShift { first, .. } => m.shift_of(first),
        }
    }

    /// Writes an internal-coordinate value into a model.
    pub fn set(&self, m: &mut StaticModel, v: f64) {
        let n = m.n_seats();
        match *self {
            FemParam::SeatLnStiffness(j) => {
                if let Some(b) = m.below_pad.get_mut(j) {
                    *b = v.exp();
                }
            }
            FemParam::BlockLnStiffness { first, last } => {
                let n = m.below_pad.len();
                for b in &mut m.below_pad[first.min(n)..=last.min(n.saturating_sub(1))] {
                    *b = v.exp();
                }
            }
            FemParam::GapMm(j) => {
                if let Some(g) = m.gap.get_mut(j) {
                    *g = (v * 1e-3).max(0.0);
                }
            }
            FemParam::Progressive => m.progressive = v,
            FemParam::ShearLn => m.shear = v.exp(),
            FemParam::EiLn => m.ei_factor = v.exp(),
            FemParam::InstrumentWeight => {
                m.instrument.get_or_insert(default_instrument()).weight = v;
            }
            FemParam::InstrumentDistance => {
                m.instrument.get_or_insert(default_instrument()).distance = v;
            }
            FemParam::OffsetMm { first, last } => {
                set_range(&mut m.reading_offset, n, first, last, v * 1e-3)
            }
            FemParam::LoadShift { first, last } => set_range(&mut m.load_shift, n, first, last, v),
        }
    }
}

/// Derivatives of one reading (mm) with respect to every parameter: the local derivative
/// of the contribution the parameter belongs to, contracted with the adjoint λ.
pub(super) fn fill_row(
    model: &StaticModel,
    geom: &Geometry,
    params: &[FemParam],
    state: &CaseState,
    lambda: &[f64],
    reading: &Reading,
    row: &mut [f64],
) {
    let u = &state.u;
    for (slot, kind) in row.iter_mut().zip(params) {
        *slot = match *kind {
            FemParam::SeatLnStiffness(j) => -1e3 * lambda[dof_s(j)] * state.laws[j].force,
            FemParam::BlockLnStiffness { first, last } => {
                -1e3 * (first..=last.min(model.n_seats() - 1))
                    .map(|j| lambda[dof_s(j)] * state.laws[j].force)
                    .sum::<f64>()
            }
            FemParam::GapMm(j) => -lambda[dof_s(j)] * state.laws[j].d_gap,
            FemParam::Progressive => {
                -1e3 * state
                    .laws
                    .iter()
                    .enumerate()
                    .map(|(j, l)| lambda[dof_s(j)] * l.d_beta)
                    .sum::<f64>()
            }
            FemParam::ShearLn => {
                let mut s = 0.0;
                for i in 0..model.n_seats().saturating_sub(1) {
                    let (a, b) = (dof_s(i), dof_s(i + 1));
                    s += (u[a] - u[b]) * (lambda[a] - lambda[b]);
                }
                -1e3 * model.shear * s
            }
            FemParam::EiLn => {
                let mut s = 0.0;
                for (e, ke) in geom.bay_stiffness.iter().enumerate() {
                    let d = Geometry::bay_dofs(e);
                    for a in 0..4 {
                        let mut kv = 0.0;
                        for b in 0..4 {
                            kv += ke[a][b] * u[d[b]];
                        }
                        s += lambda[d[a]] * kv;
                    }
                }
                -1e3 * model.ei_factor * s
            }
            FemParam::InstrumentWeight => match &reading.foot {
                Some((p, n, _)) => {
                    let d = Geometry::bay_dofs(p.bay);
                    -1e3 * (0..4).map(|a| n[a] * u[d[a]]).sum::<f64>()
                }
                None => 0.0,
            },
            FemParam::InstrumentDistance => match (&reading.foot, &model.instrument) {
                (Some((p, _, s)), Some(ins)) => {
                    let d = Geometry::bay_dofs(p.bay);
                    -1e3 * ins.weight * ins.direction * (0..4).map(|a| s[a] * u[d[a]]).sum::<f64>()
                }
                _ => 0.0,
            },
            FemParam::OffsetMm { first, last } => {
                if (first..=last).contains(&state.load) {
                    1.0
                } else {
                    0.0
                }
            }
            FemParam::LoadShift { first, last } => {
                if (first..=last).contains(&state.load) {
                    // R = K·u − F·N(x + s): dr/ds = λᵀ·F·dN/dx.
                    1e3 * state.force
                        * geom
                            .load_slope_terms(model, state.load)
                            .iter()
                            .map(|&(d, v)| lambda[d] * v)
                            .sum::<f64>()
                } else {
                    0.0
                }
            }
        };
    }
}
