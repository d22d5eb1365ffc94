//! Errors of the NARX crate: every message names the input, field or row at fault.

use thiserror::Error;

/// Everything that can go wrong in `narx-ensemble`.
#[derive(Debug, Error)]
pub enum NarxError {
    /// Malformed data: wrong lengths, too few rows, non-finite values (the message says
    /// which input and where).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// An option out of its range.
    #[error("invalid option `{field}`: {message}")]
    InvalidParam {
        /// The option's name (e.g. `components`, `hidden`).
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A Gaussian-process fit or prediction failed.
    #[error(transparent)]
    Gp(#[from] surrogate_gp::GpError),
    /// A numerical failure (a covariance that is not positive definite, a diverging
    /// training run), with what was being computed.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Reading or writing a model file.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// What failed.
        message: String,
    },
}

/// `Result` with [`NarxError`].
pub type Result<T> = std::result::Result<T, NarxError>;

/// `InvalidParam` for `field`.
pub(crate) fn bad_param(field: &str, message: impl Into<String>) -> NarxError {
    NarxError::InvalidParam {
        field: field.to_string(),
        message: message.into(),
    }
}
