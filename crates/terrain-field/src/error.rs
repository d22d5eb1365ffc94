//! The error type of `terrain-field`: one enum, with variants that carry the file, line,
//! parameter or matrix size a user needs to fix the input.

use std::path::PathBuf;

/// Result alias used throughout `terrain-field`.
pub type Result<T, E = FieldError> = std::result::Result<T, E>;

/// Everything that can go wrong in `terrain-field`.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    /// A file or RON failure from the common base (file, line and column).
    #[error(transparent)]
    Core(#[from] ormp_core::CoreError),
    /// A syntax or content error in a text file, at a 1-based line.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file being parsed (or `<memory>` for in-memory text).
        path: PathBuf,
        /// 1-based line number of the fault.
        line: usize,
        /// What is wrong there.
        message: String,
    },
    /// A parameter outside its valid range (`name = value`, and why).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as the user wrote it.
        name: String,
        /// The offending value, formatted.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// Two things that must agree in size do not.
    #[error("size mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was being compared.
        what: String,
        /// The size that was required.
        expected: usize,
        /// The size that was given.
        got: usize,
    },
    /// A covariance matrix that stays non-positive-definite after jitter escalation.
    #[error(
        "covariance matrix of size {size} is not positive definite even with jitter {jitter:e} \
         added to its diagonal (are two observation points duplicated?)"
    )]
    NotPositiveDefinite {
        /// The matrix dimension.
        size: usize,
        /// The largest jitter tried.
        jitter: f64,
    },
    /// A numerical routine (eigen solver, FFT embedding) that failed.
    #[error("numerical failure in {what}: {message}")]
    Numerical {
        /// The routine that failed.
        what: String,
        /// What happened.
        message: String,
    },
}

impl FieldError {
    /// Shorthand for [`FieldError::InvalidParameter`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        FieldError::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}
