//! Errors of the FEM crate. Every variant names what went wrong and where (which seat, which
//! data point, which stage), without source spans: the root crate maps indices to file:line.

use thiserror::Error;

/// Everything that can go wrong in model validation, assembly, solving and calibration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FemError {
    /// A rail property is not a finite positive number.
    #[error("rail: {field} = {value} is invalid ({reason})")]
    Rail {
        /// Field name of [`crate::Rail`].
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A seat (0-based index into `Track::seat_x` / `Track::supports`) is invalid.
    #[error("seat {seat}: {what}")]
    Seat {
        /// 0-based seat index in the track.
        seat: usize,
        /// What is wrong with it.
        what: String,
    },
    /// The track as a whole is invalid (lengths, seat count, overhang).
    #[error("track: {0}")]
    Track(String),
    /// The mesh parameters are invalid.
    #[error("mesh: {0}")]
    Mesh(String),
    /// A point load is invalid or lies outside the rail.
    #[error("load {index}: {what}")]
    Load {
        /// 0-based index into the load list.
        index: usize,
        /// What is wrong with it.
        what: String,
    },
    /// A solver or calibration parameter is invalid.
    #[error("parameter {name}: {what}")]
    Param {
        /// Parameter name.
        name: &'static str,
        /// What is wrong with it.
        what: String,
    },
    /// A measured data point is invalid (index into the point list, 0-based).
    #[error("data point {index}: {what}")]
    Data {
        /// 0-based index into the deflection point list.
        index: usize,
        /// What is wrong with it.
        what: String,
    },
    /// The data set as a whole cannot be used (empty, does not fit the section, ...).
    #[error("data set: {0}")]
    DataSet(String),
    /// A sparse matrix could not be built or factorised.
    #[error("linear algebra in {stage}: {what}")]
    LinearAlgebra {
        /// Which stage (assembly, factorisation, ...).
        stage: &'static str,
        /// Detail from the backend.
        what: String,
    },
    /// A banded or dense matrix that must be positive definite (or regular) is not.
    #[error("static solve ({stage}): stiffness matrix not positive definite at dof {row}")]
    NotPositiveDefinite {
        /// Which stage factorised it.
        stage: &'static str,
        /// First failing row (dof).
        row: usize,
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
    /// A NaN or infinity appeared in a result.
    #[error("non-finite value in {0}")]
    NonFinite(String),
}

/// Result alias of this crate.
pub type FemResult<T> = Result<T, FemError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(value: f64) -> bool {
    value.is_finite() && value > 0.0
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(value: f64) -> bool {
    value.is_finite() && value >= 0.0
}
