//! The one error type of the solver. Every message names what was wrong and, for blow-ups, the
//! likely cause, so the interpreter can show it to a user unchanged.

use serde::{Deserialize, Serialize};
use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq, Serialize, Deserialize)]
pub enum SolverError {
    /// A parameter out of its valid range: names the key and the offending value.
    #[error("invalid value for `{key}`: {value} ({reason})")]
    InvalidInput {
        key: String,
        value: String,
        reason: String,
    },
    /// A required parameter left out.
    #[error("missing key `{0}`")]
    MissingKey(String),
    /// Two materials meet without an interaction (restitution, friction) defined for the pair.
    #[error("no interaction defined between materials `{a}` and `{b}`: call interaction(...) for this pair (a rig takes `contact` for every pair of its materials)")]
    MissingInteraction { a: String, b: String },
    /// The simulation became unphysical; the message names the likely cause.
    #[error("simulation stopped at step {step} (t = {time:.6e} s): {what}; likely cause: {cause}")]
    BlowUp {
        step: u64,
        time: f64,
        what: String,
        cause: String,
    },
    #[error("{0}")]
    Io(String),
    #[error("GPU backend: {0}")]
    Gpu(String),
}

impl SolverError {
    pub fn invalid(key: &str, value: impl std::fmt::Display, reason: &str) -> Self {
        SolverError::InvalidInput {
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }
}

/// Checks that a parameter is finite and strictly positive.
pub fn positive(key: &str, value: f64) -> Result<f64, SolverError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SolverError::invalid(key, value, "must be a finite number > 0"))
    }
}

/// Checks that a parameter is finite.
pub fn finite(key: &str, value: f64) -> Result<f64, SolverError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SolverError::invalid(key, value, "must be finite"))
    }
}

/// Checks that a parameter is finite and not negative.
pub fn non_negative(key: &str, value: f64) -> Result<f64, SolverError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SolverError::invalid(key, value, "must be a finite number >= 0"))
    }
}

/// Checks that a parameter lies in a closed range.
pub fn in_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<f64, SolverError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(SolverError::invalid(
            key,
            value,
            &format!("must lie in [{lo}, {hi}]"),
        ))
    }
}
