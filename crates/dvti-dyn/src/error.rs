//! Errors of the dynamics crate. Every variant names what went wrong and where (which body,
//! which element, which wheel, which stage), without source spans: the root crate attaches
//! the declaration's span.

use thiserror::Error;

/// Everything that can go wrong in model validation, modal analysis and time integration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DynError {
    /// A body (car body, bogie, wheelset) is invalid.
    #[error("body '{body}': {what}")]
    Body {
        /// Name of the body.
        body: String,
        /// What is wrong with it.
        what: String,
    },
    /// A suspension element is invalid.
    #[error("suspension element '{element}': {what}")]
    Element {
        /// Name of the element.
        element: String,
        /// What is wrong with it.
        what: String,
    },
    /// The vehicle as a whole is invalid (no bodies, no wheelsets, disconnected bodies...).
    #[error("vehicle: {0}")]
    Vehicle(String),
    /// A parameter struct holds an invalid value.
    #[error("parameter {name}: {what}")]
    Param {
        /// Parameter name.
        name: &'static str,
        /// What is wrong with it.
        what: String,
    },
    /// The track model or its matrices are invalid.
    #[error("track: {0}")]
    Track(String),
    /// An input signal (irregularity profile, ...) is invalid.
    #[error("input '{input}': {what}")]
    Input {
        /// Which input.
        input: String,
        /// What is wrong with it.
        what: String,
    },
    /// The time step is too coarse for the stiff wheel–rail contact.
    #[error(
        "time step {dt:.3e} s is too coarse: the wheel–rail contact frequency is {contact_frequency:.1} Hz \
         (wheel '{wheel}'); the largest admissible step is {max_step:.3e} s ({steps_per_period} steps per contact period)"
    )]
    StepTooCoarse {
        /// The requested step (s).
        dt: f64,
        /// The highest wheel–rail contact frequency (Hz).
        contact_frequency: f64,
        /// The largest admissible step (s).
        max_step: f64,
        /// Steps per contact period the check requires.
        steps_per_period: f64,
        /// Wheel with the highest contact frequency.
        wheel: String,
    },
    /// The Newton iteration of a time step did not converge.
    #[error("stage {stage}: Newton iteration did not converge at t = {time:.6} s (x = {position:.3} m) after {iterations} iterations (residual {residual:.3e}); reduce the time step")]
    NoConvergence {
        /// Which stage.
        stage: &'static str,
        /// Simulation time (s).
        time: f64,
        /// Vehicle position (m).
        position: f64,
        /// Iterations spent.
        iterations: usize,
        /// Final residual norm.
        residual: f64,
    },
    /// A NaN or infinity appeared.
    #[error("non-finite value in stage {stage}, {what}")]
    NonFinite {
        /// Which stage (static equilibrium, time integration, modal analysis, ...).
        stage: &'static str,
        /// Which body, wheel or quantity, and when.
        what: String,
    },
    /// A linear-algebra backend call failed.
    #[error("linear algebra in {stage}: {what}")]
    LinearAlgebra {
        /// Which stage.
        stage: &'static str,
        /// Detail from the backend.
        what: String,
    },
    /// An error of the FEM crate.
    #[error(transparent)]
    Fem(#[from] dvti_fem::FemError),
}

/// Result alias of this crate.
pub type DynResult<T> = Result<T, DynError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(value: f64) -> bool {
    value.is_finite() && value > 0.0
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(value: f64) -> bool {
    value.is_finite() && value >= 0.0
}

/// A parameter error.
pub(crate) fn param(name: &'static str, what: impl Into<String>) -> DynError {
    DynError::Param {
        name,
        what: what.into(),
    }
}
