//! The one error type of the signal crate.
//!
//! Every variant names what went wrong (which parameter, which signal, which channel) so that
//! the interpreter can attach the span of the declaration that caused it.

use thiserror::Error;

/// Errors raised by the signal-processing functions.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as it appears in the Params struct.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Why it is invalid, including the valid range.
        reason: String,
    },
    /// A requested wavelength or frequency band cannot be represented by the sampling.
    #[error("band not supported by the sampling: {what}; {limit}")]
    BandNotSupported {
        /// Which band edge failed (e.g. "shortest wavelength 0.5 m").
        what: String,
        /// The limit the sampling imposes (e.g. "step 0.3 m supports wavelengths ≥ 0.6 m").
        limit: String,
    },
    /// An input signal contains NaN or ±Inf.
    #[error("signal `{what}` contains a non-finite value ({value}) at sample {index}")]
    NonFinite {
        /// Which input signal.
        what: String,
        /// Index of the first non-finite sample.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// An input is too short for the requested operation.
    #[error("signal `{what}` is too short: {got} samples, at least {needed} needed")]
    TooShort {
        /// Which input signal.
        what: String,
        /// Samples required.
        needed: usize,
        /// Samples provided.
        got: usize,
    },
    /// Two inputs that must match in length or sampling do not.
    #[error("mismatch between `{first}` and `{second}`: {detail}")]
    Mismatch {
        /// First input.
        first: String,
        /// Second input.
        second: String,
        /// What differs.
        detail: String,
    },
    /// A result became degenerate (e.g. zero variance where a scale factor is needed).
    #[error("degenerate input `{what}`: {detail}")]
    Degenerate {
        /// Which input or stage.
        what: String,
        /// What is degenerate.
        detail: String,
    },
    /// Strain peak finding could not establish reference axle peaks.
    #[error("strain peak finding failed: {detail}")]
    PeakFinding {
        /// What failed, naming channels where possible.
        detail: String,
    },
}

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, SignalError>;

/// Checks that every sample of `x` is finite; the error names the signal and the sample.
pub fn check_finite(what: &str, x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(SignalError::NonFinite {
            what: what.to_string(),
            index,
            value: x[index],
        }),
    }
}

/// Checks that a scalar parameter is finite and strictly positive.
pub fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SignalError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0".to_string(),
        })
    }
}

/// Checks that `x` holds at least `needed` samples.
pub fn check_len(what: &str, x: &[f64], needed: usize) -> Result<()> {
    if x.len() >= needed {
        Ok(())
    } else {
        Err(SignalError::TooShort {
            what: what.to_string(),
            needed,
            got: x.len(),
        })
    }
}
