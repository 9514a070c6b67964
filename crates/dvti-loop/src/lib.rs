//! Closing the loop with measured data: residual (model − measured) of a calibrated
//! base model, tests of whether the residual is structured, candidate model effects with few
//! parameters fitted jointly with the per-seat stiffness, and evidence-based selection
//! (held-out error and an information criterion) of the effects the data justify.
//!
//! Entry points:
//! - [`run_loop`]: Benkelman deflection lines ([`dvti_fem::benkelman::DeflectionData`]) →
//!   [`report::LoopReport`] (errors before/after overall and per seat, evidence table of every
//!   round, chosen effects with 95 % intervals and locations, residual maps, worst seats'
//!   lines). Candidates: [`effects::Candidate::static_library`] (`stdlib/effects.dvti`), one
//!   module per effect, listed in [`effects::registry`].
//! - [`run_dynamic_loop`]: a wheel-load time series against a
//!   [`effects::dynamic::WheelLoadModel`] → [`dynamic_loop::DynamicReport`] (wheel flat
//!   detected at V/(π·D), fitted, sized; a dipped joint / local rail dip fitted when the
//!   model takes a rail irregularity, [`dynamic_dip`]; other dynamic signatures detected);
//!   [`cosim_model::CosimWheelLoad`] puts dvti-dyn's co-simulation behind it.
//! - Building blocks: [`residual`], [`structure`] and [`spectral`] (tests), [`evaluate`]
//!   (the measurement on dvti-fem's static seat model, [`dvti_fem::seat_fem`]: gaps,
//!   progressive law, shear coupling, EI factor, instrument reference, station offsets and
//!   load shifts, with adjoint sensitivities), [`fit`] (bounded Levenberg–Marquardt).
//!
//! No I/O; SI units inside (m, N, N/m, s).

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
#![warn(missing_docs)]

pub mod cosim_model;
pub mod dynamic_dip;
pub mod dynamic_loop;
pub mod effects;
pub mod error;
pub mod evaluate;
pub mod fit;
pub mod measured;
pub mod params;
pub mod report;
pub mod residual;
mod scoring;
pub mod select;
pub mod spectral;
pub mod stats;
pub mod structure;

pub use cosim_model::CosimWheelLoad;
pub use dynamic_loop::{
    run_dynamic_loop, run_dynamic_loop_on, BaseModel, DynamicParams, DynamicReport,
};
pub use effects::Candidate;
pub use error::{LoopError, LoopResult};
pub use measured::NoiseModel;
pub use report::{LoopReport, LoopStats};
pub use select::{run_loop, LoopParams, LoopSetup};
