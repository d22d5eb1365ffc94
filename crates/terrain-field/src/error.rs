//! The error type of `terrain-field`: one enum, with variants that carry the file, line,
//! parameter or matrix size a user needs to fix the input.

use std::path::PathBuf;

use ormp_core::CoreError;

/// Result alias used throughout `terrain-field`.
pub type Result<T, E = FieldError> = std::result::Result<T, E>;

/// Everything that can go wrong in `terrain-field`.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    /// An error of the common base: a file or RON failure (file, line and column), a
    /// parameter outside its valid range ([`CoreError::InvalidParameter`]: name, value and
    /// why; built by [`FieldError::invalid`]) or two sizes that must agree and do not
    /// ([`CoreError::DimensionMismatch`]; built by [`FieldError::dims`]).
    #[error(transparent)]
    Core(#[from] CoreError),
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
    /// A binary raster (a GeoTIFF) that cannot be read or written: malformed, of an
    /// unsupported layout, not georeferenced, or whose extension names no known format. Binary
    /// files have no lines, so the message names the tag, cell or value at fault.
    #[error("{path}: {message}")]
    Raster {
        /// The file being read or written (or `<memory>` for in-memory bytes).
        path: PathBuf,
        /// What is wrong, naming the tag, cell or value.
        message: String,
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
    /// A parameter outside its valid range: [`CoreError::InvalidParameter`] naming the
    /// parameter as the user wrote it, the offending value and why it is rejected.
    pub fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        FieldError::Core(CoreError::invalid(name, value, reason))
    }

    /// Two sizes that must agree and do not: [`CoreError::DimensionMismatch`] naming what
    /// was compared, the required size and the given one.
    pub fn dims(what: impl Into<String>, expected: usize, got: usize) -> Self {
        FieldError::Core(CoreError::dims(what, expected, got))
    }
}
