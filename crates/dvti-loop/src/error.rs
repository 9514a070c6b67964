//! Errors of the loop crate. Each variant names what went wrong and where (which seat, which
//! load case, which candidate, which stage), without source spans.

use dvti_fem::FemError;
use thiserror::Error;

/// Everything that can go wrong in the loop.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LoopError {
    /// A parameter of a setup, candidate or test is invalid.
    #[error("parameter {name}: {what}")]
    Param {
        /// Parameter name.
        name: &'static str,
        /// What is wrong with it.
        what: String,
    },
    /// The measured data cannot be used (too few points, inconsistent, ...).
    #[error("data: {0}")]
    Data(String),
    /// The FEM crate reported an error (base calibration, model validation).
    #[error("FEM ({stage}): {source}")]
    Fem {
        /// Which stage called the FEM crate.
        stage: &'static str,
        /// The FEM error.
        source: FemError,
    },
    /// The banded stiffness matrix is not positive definite.
    #[error("static solve ({stage}): stiffness matrix not positive definite at dof {dof}")]
    NotPositiveDefinite {
        /// Which stage factorised it.
        stage: &'static str,
        /// First failing dof.
        dof: usize,
    },
    /// The nonlinear static solution of one load case did not converge.
    #[error(
        "static solve: load case at seat {seat} ({force_kn:.1} kN) did not converge after \
         {iterations} Newton iterations (residual {residual:.2e} N)"
    )]
    NewtonFailed {
        /// Seat number (Z number) of the load.
        seat: i64,
        /// Wheel load (kN).
        force_kn: f64,
        /// Iterations done.
        iterations: usize,
        /// Final residual norm (N).
        residual: f64,
    },
    /// A NaN or infinity appeared.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// A time series is unusable (too short, wrong rate, ...).
    #[error("time series {name}: {what}")]
    Series {
        /// Which series.
        name: String,
        /// What is wrong with it.
        what: String,
    },
    /// A wheel-load model (dynamic candidates) failed.
    #[error("wheel-load model: {0}")]
    WheelLoadModel(String),
    /// The dynamics crate (co-simulation, vehicle modes) reported an error.
    #[error("dynamics ({stage}): {source}")]
    Dynamics {
        /// Which stage called the dynamics crate.
        stage: &'static str,
        /// The dynamics error.
        source: dvti_dyn::DynError,
    },
}

/// Result alias of this crate.
pub type LoopResult<T> = Result<T, LoopError>;

/// Shorthand for a parameter error.
pub(crate) fn param(name: &'static str, what: impl Into<String>) -> LoopError {
    LoopError::Param {
        name,
        what: what.into(),
    }
}

/// Checks a finite value > 0.
pub(crate) fn check_positive(name: &'static str, v: f64) -> LoopResult<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(param(name, format!("{v} must be finite and > 0")))
    }
}

/// Checks a finite value ≥ 0.
pub(crate) fn check_non_negative(name: &'static str, v: f64) -> LoopResult<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(param(name, format!("{v} must be finite and >= 0")))
    }
}
