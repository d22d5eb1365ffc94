//! The error type of `ormp-core`, which the other crates wrap (`#[from]`): file, line and
//! column for text inputs, name and value for parameters.

use std::path::PathBuf;

/// Result alias used throughout `ormp-core`.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

/// Everything that can go wrong in `ormp-core`.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// An I/O failure while reading or writing `path`.
    #[error("{path}: {source}")]
    Io {
        /// The file being read or written.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A RON file that does not deserialise into the expected type.
    #[error("{path}:{line}:{column}: {message}")]
    Ron {
        /// The file being parsed (`<memory>` for in-memory text).
        path: PathBuf,
        /// 1-based line of the fault.
        line: usize,
        /// 1-based column of the fault.
        column: usize,
        /// The RON parser's message (it names a missing or unknown field).
        message: String,
    },
    /// A CSV table with a bad header, row or cell. `column` is the 1-based column number
    /// (0 when the fault is not in one cell).
    #[error("{path}:{line}{}: {message}", if *column > 0 { format!(":{column}") } else { String::new() })]
    Csv {
        /// The file being read.
        path: PathBuf,
        /// 1-based line of the fault.
        line: u64,
        /// 1-based column of the fault (0: the whole line).
        column: usize,
        /// What is wrong there.
        message: String,
    },
    /// A value could not be serialised.
    #[error("cannot serialise {what}: {message}")]
    Serialize {
        /// What was being written.
        what: String,
        /// The serialiser's message.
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
    /// Work whose memory would exceed the budget ([`crate::budget`]); `bytes` is `None` when
    /// the size does not even fit in 64 bits.
    #[error("{what} would need {} of memory, over the limit of {} (set {} to change it)", crate::budget::human_bytes(*bytes), crate::budget::human_bytes(Some(*limit)), crate::budget::LIMIT_VAR)]
    TooLarge {
        /// What was about to be allocated, with its sizes (e.g. `a 100000 x 100000 grid`).
        what: String,
        /// The estimate.
        bytes: Option<u64>,
        /// The budget.
        limit: u64,
    },
    /// Named inputs that do not match what a model or schema expects.
    #[error("{what}: inputs do not match: expected [{}], got [{}]{}", expected.join(", "), got.join(", "), first_difference(expected, got))]
    InputMismatch {
        /// What was being matched (e.g. the model file).
        what: String,
        /// The names required, in order.
        expected: Vec<String>,
        /// The names given, in order.
        got: Vec<String>,
    },
}

/// "; first difference at position k: `a` vs `b`" for [`CoreError::InputMismatch`].
fn first_difference(expected: &[String], got: &[String]) -> String {
    let n = expected.len().max(got.len());
    for k in 0..n {
        let (a, b) = (expected.get(k), got.get(k));
        if a != b {
            let show = |s: Option<&String>| s.map_or("(none)".to_string(), |s| format!("`{s}`"));
            return format!(
                "; first difference at input {k}: expected {}, got {}",
                show(a),
                show(b)
            );
        }
    }
    String::new()
}

impl CoreError {
    /// Shorthand for [`CoreError::InvalidParameter`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        CoreError::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`CoreError::DimensionMismatch`].
    pub fn dims(what: impl Into<String>, expected: usize, got: usize) -> Self {
        CoreError::DimensionMismatch {
            what: what.into(),
            expected,
            got,
        }
    }
}
