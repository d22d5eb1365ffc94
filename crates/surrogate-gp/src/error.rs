//! The error type of `surrogate-gp`: one enum whose variants name the parameter, row, column
//! or matrix size at fault.

/// Result alias used throughout `surrogate-gp`.
pub type Result<T, E = GpError> = std::result::Result<T, E>;

/// Everything that can go wrong in `surrogate-gp`.
#[derive(Debug, thiserror::Error)]
pub enum GpError {
    /// An option outside its valid range (`name = value`, and why).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as written in [`crate::GpParams`] (or the LHS / marginal option).
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Two things that must agree in size do not (e.g. `x.len()` and `n * d`).
    #[error("size mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was being compared.
        what: &'static str,
        /// The size that was required.
        expected: usize,
        /// The size that was given.
        got: usize,
    },
    /// Fewer training points than the model needs (2, or `p + 1` for a trend with `p`
    /// coefficients).
    #[error("{n} training points given, at least {min} needed")]
    TooFewPoints {
        /// Points given.
        n: usize,
        /// Points needed.
        min: usize,
    },
    /// A NaN or infinite value in the inputs (`what = "x"`, row and column) or targets
    /// (`what = "y"`, column 0).
    #[error("non-finite value {value} in {what} at row {row}, column {col}")]
    NonFinite {
        /// `"x"` (inputs) or `"y"` (targets).
        what: &'static str,
        /// 0-based row (training point).
        row: usize,
        /// 0-based column (input dimension; 0 for targets).
        col: usize,
        /// The value found.
        value: f64,
    },
    /// All targets are equal: the process variance (and every length scale) is then
    /// undefined, so no model is built. The caller decides what a constant response means
    /// (e.g. "every sample immobile").
    #[error("all {n} targets equal {value}: a Gaussian process cannot be fitted to a constant")]
    ConstantTarget {
        /// The common target value.
        value: f64,
        /// Number of training points.
        n: usize,
    },
    /// An input column takes a single value, which makes the linear trend's regression
    /// matrix rank deficient (with a constant trend such a column is harmless).
    #[error(
        "input column {col} is constant ({value}); the linear trend needs every column to vary"
    )]
    ConstantInput {
        /// 0-based input column.
        col: usize,
        /// Its single value.
        value: f64,
    },
    /// The correlation matrix stayed non-positive-definite after the largest jitter.
    #[error(
        "correlation matrix of size {n} is not positive definite even with diagonal jitter {jitter:e}"
    )]
    NotPositiveDefinite {
        /// Matrix size.
        n: usize,
        /// The last (largest) absolute jitter tried.
        jitter: f64,
    },
    /// The generalised-least-squares normal matrix `F^T R^-1 F` of the trend (Eq. 5.7) is
    /// singular: the trend's basis functions are linearly dependent on these inputs.
    #[error("trend normal matrix F^T R^-1 F ({p} x {p}) is singular for these inputs")]
    SingularTrend {
        /// Number of trend coefficients.
        p: usize,
    },
    /// A serialised model whose contents are inconsistent (wrong lengths, bad numbers).
    #[error("invalid model: {reason}")]
    InvalidModel {
        /// What is wrong.
        reason: String,
    },
    /// A file, RON or input-schema failure from the common base (file, line and column).
    #[error(transparent)]
    Core(#[from] ormp_core::CoreError),
}

impl GpError {
    /// Shorthand for [`GpError::InvalidParameter`].
    pub(crate) fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> Self {
        GpError::InvalidParameter {
            name,
            value: value.to_string(),
            reason,
        }
    }
}
