//! Time stepping of one rail's track under moving contact forces, behind one interface used
//! by the co-simulation: rigid rail (Model 2), modal track (Models 3/4) and the full FEM track
//! integrated directly without condensation.
//!
//! All three use the Newmark scheme of the co-simulation (average acceleration by default).
//! Within a step the contact forces P at the end of the step are unknown; each model returns
//! the "free" rail deflection at the contacts (P = 0) and the step compliance G (m/N) so that
//! w = w_free + G·P, which the contact Newton iteration uses; `commit` then advances the
//! state with the converged P. The track's own weight is not applied: deflections are
//! measured from the track's self-weight equilibrium.

use crate::error::{non_negative, param, positive, DynError, DynResult};
use crate::modal_track::ModalTrack;
use crate::moving_load::CriticalSpeed;
use crate::sparse::{cholesky, BandedFlex, Csc, RailGeometry, RailPoint};
use dvti_fem::Assembled;
use faer::sparse::linalg::solvers::Llt;
use serde::Serialize;

/// Newmark constants for one step size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Newmark {
    pub h: f64,
    pub beta: f64,
    pub gamma: f64,
    /// 1/(β·h²)
    pub a0: f64,
    /// γ/(β·h)
    pub a1: f64,
}

impl Newmark {
    pub fn new(h: f64, beta: f64, gamma: f64) -> Newmark {
        Newmark {
            h,
            beta,
            gamma,
            a0: 1.0 / (beta * h * h),
            a1: gamma / (beta * h),
        }
    }

    /// Predictors û = u + h·v + h²(½ − β)·a and ṽ = v + h(1 − γ)·a.
    #[inline]
    pub fn predict(&self, u: f64, v: f64, a: f64) -> (f64, f64) {
        (
            u + self.h * v + self.h * self.h * (0.5 - self.beta) * a,
            v + self.h * (1.0 - self.gamma) * a,
        )
    }

    /// Acceleration and velocity at the end of the step from u₁ and the predictors.
    #[inline]
    pub fn correct(&self, u1: f64, u_hat: f64, v_tilde: f64) -> (f64, f64) {
        let a1 = self.a0 * (u1 - u_hat);
        (a1, v_tilde + self.gamma * self.h * a1)
    }
}

/// Damping of the full FEM track integrated directly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum FemDamping {
    /// The layer dampers of the assembly (C of `dvti-fem`).
    Layers,
    /// Rayleigh damping α·M + β·K (α in 1/s, β in s); identical to the modal track with
    /// [`crate::ModalTrackParams::rayleigh`] set to the same pair.
    Rayleigh(f64, f64),
    /// None.
    None,
}

/// Parameters of the full-FEM track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FemTrackParams {
    /// Damping model. Default: the layer dampers.
    pub damping: FemDamping,
    /// Distance (m) up to which rail compliances are stored; `None` = automatic (see
    /// [`crate::ModalTrackParams::flexibility_band`]).
    pub flexibility_band: Option<f64>,
}

impl Default for FemTrackParams {
    fn default() -> Self {
        FemTrackParams {
            damping: FemDamping::Layers,
            flexibility_band: None,
        }
    }
}

impl FemTrackParams {
    /// Checks the values.
    pub fn validate(&self) -> DynResult<()> {
        if let Some(b) = self.flexibility_band {
            if !positive(b) {
                return Err(param(
                    "flexibility_band",
                    format!("{b} m must be finite and > 0"),
                ));
            }
        }
        if let FemDamping::Rayleigh(a, b) = self.damping {
            if !(non_negative(a) && non_negative(b)) {
                return Err(param(
                    "rayleigh",
                    format!("({a}, {b}) must be finite and >= 0"),
                ));
            }
        }
        Ok(())
    }
}

/// The full FEM track of one rail, integrated without condensation.
#[derive(Debug, Clone)]
pub struct FemTrack {
    /// The assembly (K, M, C, dof map).
    pub assembled: Assembled,
    /// Parameters.
    pub params: FemTrackParams,
    /// Flexibility band in use (m).
    pub band: f64,
}

impl FemTrack {
    /// Wraps an assembly after checking the parameters.
    pub fn new(assembled: Assembled, params: FemTrackParams) -> DynResult<FemTrack> {
        params.validate()?;
        let band = params.flexibility_band.unwrap_or_else(|| {
            crate::modal_track::auto_band(CriticalSpeed::from_assembled(&assembled).ok().as_ref())
        });
        Ok(FemTrack {
            assembled,
            params,
            band,
        })
    }
}

/// The track model of one rail.
// A handful of long-lived values: boxing the large variants buys nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum TrackModel {
    /// Rigid rail: no deflection (Model 2).
    Rigid,
    /// Modal track (Models 3 and 4).
    Modal(ModalTrack),
    /// Full FEM track, direct integration.
    Fem(FemTrack),
}

impl TrackModel {
    /// Rail extent in track coordinates (None for a rigid rail: unbounded).
    pub fn rail_range(&self) -> Option<(f64, f64)> {
        match self {
            TrackModel::Rigid => None,
            TrackModel::Modal(m) => Some(m.rail_range()),
            TrackModel::Fem(f) => {
                let x = &f.assembled.dofs.node_x;
                Some((x.first().copied()?, x.last().copied()?))
            }
        }
    }

    /// Short name for outputs.
    pub fn kind(&self) -> &'static str {
        match self {
            TrackModel::Rigid => "rigid",
            TrackModel::Modal(_) => "modal",
            TrackModel::Fem(_) => "fem",
        }
    }
}

/// Time-stepping state of one rail.
#[allow(clippy::large_enum_variant)]
pub(crate) enum RailState<'a> {
    Rigid,
    Modal(ModalState<'a>),
    Fem(Box<FemState<'a>>),
}

pub(crate) struct ModalState<'a> {
    track: &'a ModalTrack,
    zeta: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// Per-mode step compliance g_j and free response (set in predict).
    g: Vec<f64>,
    b: Vec<f64>,
    /// g_j·b_j; g_j − 1/ω_j² (the step compliance with the static part moved to the
    /// residual); modal damping 2ζω; φ_c ∘ g per contact (work).
    gb: Vec<f64>,
    g_res: Vec<f64>,
    c: Vec<f64>,
    u: Vec<Vec<f64>>,
    u_hat: Vec<f64>,
    v_tilde: Vec<f64>,
    nm: Option<Newmark>,
    /// Contacts of the current step: location, mode values, x.
    points: Vec<(RailPoint, f64)>,
    phi: Vec<Vec<f64>>,
    /// Last committed forces (for the residual part of output deflections).
    p_last: Vec<f64>,
}

pub(crate) struct FemState<'a> {
    track: &'a FemTrack,
    rail: RailGeometry,
    k: Csc,
    m: Csc,
    c: Option<Csc>,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    u_free: Vec<f64>,
    u_hat: Vec<f64>,
    v_tilde: Vec<f64>,
    eff: Option<(Llt<usize, f64>, BandedFlex)>,
    stat: Option<(Llt<usize, f64>, BandedFlex)>,
    nm: Option<Newmark>,
    points: Vec<(RailPoint, f64)>,
    work: Vec<f64>,
}

fn outside(x: f64, kind: &str, range: (f64, f64)) -> DynError {
    DynError::Track(format!(
        "a wheel at track x = {x:.3} m is outside the {kind} track [{:.3}, {:.3}] m",
        range.0, range.1
    ))
}

mod fem;
mod modal;
mod rail_state;
#[cfg(test)]
mod tests;

use fem::{add_point_forces, locate_all, point_value};
