//! Fit parameters of the loop's model and how each one maps into [`StaticModel`]. Internal
//! coordinates are chosen so that the problem is well scaled and bounds are simple boxes:
//! stiffnesses and factors in logarithms, gaps in mm, the rest as is.

use crate::model::{Instrument, StaticModel};
use serde::Serialize;

/// One fitted quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ParamKind {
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
}

impl ParamKind {
    /// Whether the parameter is part of the per-seat stiffness chain (regularised).
    pub fn is_stiffness(&self) -> bool {
        matches!(
            self,
            ParamKind::SeatLnStiffness(_) | ParamKind::BlockLnStiffness { .. }
        )
    }

    /// Value in internal coordinates from a model.
    pub fn get(&self, m: &StaticModel) -> f64 {
        match *self {
            ParamKind::SeatLnStiffness(j) => m.below_pad.get(j).map_or(f64::NAN, |b| b.ln()),
            ParamKind::BlockLnStiffness { first, .. } => {
                m.below_pad.get(first).map_or(f64::NAN, |b| b.ln())
            }
            ParamKind::GapMm(j) => m.gap.get(j).map_or(f64::NAN, |g| g * 1e3),
            ParamKind::Progressive => m.progressive,
            ParamKind::ShearLn => m.shear.ln(),
            ParamKind::EiLn => m.ei_factor.ln(),
            ParamKind::InstrumentWeight => m.instrument.map_or(0.0, |i| i.weight),
            ParamKind::InstrumentDistance => m.instrument.map_or(0.0, |i| i.distance),
        }
    }

    /// Writes an internal-coordinate value into a model.
    pub fn set(&self, m: &mut StaticModel, v: f64) {
        match *self {
            ParamKind::SeatLnStiffness(j) => {
                if let Some(b) = m.below_pad.get_mut(j) {
                    *b = v.exp();
                }
            }
            ParamKind::BlockLnStiffness { first, last } => {
                let n = m.below_pad.len();
                for b in &mut m.below_pad[first.min(n)..=last.min(n.saturating_sub(1))] {
                    *b = v.exp();
                }
            }
            ParamKind::GapMm(j) => {
                if let Some(g) = m.gap.get_mut(j) {
                    *g = (v * 1e-3).max(0.0);
                }
            }
            ParamKind::Progressive => m.progressive = v,
            ParamKind::ShearLn => m.shear = v.exp(),
            ParamKind::EiLn => m.ei_factor = v.exp(),
            ParamKind::InstrumentWeight => {
                m.instrument.get_or_insert(default_instrument()).weight = v;
            }
            ParamKind::InstrumentDistance => {
                m.instrument.get_or_insert(default_instrument()).distance = v;
            }
        }
    }
}

fn default_instrument() -> Instrument {
    Instrument {
        weight: 0.0,
        distance: 0.0,
        direction: 1.0,
    }
}

/// A parameter with its box bounds (internal coordinates).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParamSpec {
    /// What it is.
    pub kind: ParamKind,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}
