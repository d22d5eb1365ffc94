//! Errors of the reliability layer.

use thiserror::Error;

/// Everything that can go wrong in a reliability analysis.
#[derive(Debug, Error)]
pub enum ReliabilityError {
    /// An option or argument out of its domain.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// The option's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// Two sizes that must agree do not.
    #[error("{what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was being matched.
        what: &'static str,
        /// The size needed.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A model (limit state, simulator, surrogate) returned a value that is not a finite
    /// number; `point` is the input it was evaluated at.
    #[error("{what} returned {value} at x = {point:?} (a limit state must be finite)")]
    NonFinite {
        /// Which model.
        what: String,
        /// The value returned.
        value: f64,
        /// The input.
        point: Vec<f64>,
    },
    /// The model failed to evaluate a point (its own message).
    #[error("model evaluation failed at x = {point:?}: {message}")]
    Model {
        /// The input.
        point: Vec<f64>,
        /// The model's message.
        message: String,
    },
    /// A point of a path that cannot be used (unknown or water ID, missing slope ID).
    #[error("path point {point}: {message}")]
    Path {
        /// Index of the point on the path (from 0).
        point: usize,
        /// What is wrong with it.
        message: String,
    },
    /// From the common base (files, input schemas).
    #[error(transparent)]
    Core(#[from] ormp_core::CoreError),
    /// From the Gaussian-process layer.
    #[error(transparent)]
    Gp(#[from] surrogate_gp::GpError),
    /// From the simulator layer.
    #[error(transparent)]
    Sim(#[from] mobility_sim::SimError),
    /// From the terrain layer.
    #[error(transparent)]
    Field(#[from] terrain_field::FieldError),
}

/// Result with [`ReliabilityError`].
pub type Result<T> = std::result::Result<T, ReliabilityError>;

impl ReliabilityError {
    /// Shorthand for [`ReliabilityError::InvalidParameter`].
    pub fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> Self {
        ReliabilityError::InvalidParameter {
            name,
            value: value.to_string(),
            reason,
        }
    }
}
