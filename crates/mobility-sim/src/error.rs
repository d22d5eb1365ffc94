//! The error type of `mobility-sim`: one enum whose variants carry the file, field, input
//! index or process a user needs to fix the problem.

use std::path::PathBuf;

/// Result alias used throughout `mobility-sim`.
pub type Result<T, E = SimError> = std::result::Result<T, E>;

/// Everything that can go wrong in `mobility-sim`.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A file or RON failure from the common base (file, line, column and, through serde,
    /// the missing or unknown field).
    #[error(transparent)]
    Core(#[from] ormp_core::CoreError),
    /// A field of a vehicle or soil description with a value the model cannot use.
    #[error("{path}: field `{field}` = {value}: {reason}")]
    InvalidField {
        /// The file (or `<memory>`) the description came from.
        path: PathBuf,
        /// Dotted path of the field, e.g. `tyre.radius` or `engine.torque_curve[3]`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What the value must satisfy.
        reason: String,
    },
    /// An input vector of the wrong length.
    #[error("{what}: expected {expected} inputs, got {got}")]
    InputLength {
        /// Which simulator complained.
        what: String,
        /// Required length.
        expected: usize,
        /// Supplied length.
        got: usize,
    },
    /// One entry of an input vector outside the simulator's domain (NaN, negative stiffness, ...).
    #[error("input {index} (`{name}`) = {value}: {reason}")]
    InvalidInput {
        /// Position in the input vector.
        index: usize,
        /// Name of the input (`slope_deg`, `k_phi`, ...).
        name: String,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: String,
    },
    /// A numerical procedure that did not converge or met a non-finite value.
    #[error("numerical failure in {what}: {message}")]
    Numerical {
        /// The procedure (`sinkage solve`, `engine equilibrium`, ...).
        what: String,
        /// Details.
        message: String,
    },
    /// A failure while evaluating one input vector: the vector in full, with the input
    /// names, and the underlying error (a solver failure, a rejected value), so that the row
    /// of a sweep or batch that failed can be rerun as it is.
    #[error("at input [{}]: {source}", named_values(.names, .input))]
    AtInput {
        /// Input names, in order (may be shorter than `input`).
        names: Vec<String>,
        /// The input vector.
        input: Vec<f64>,
        /// What went wrong there.
        #[source]
        source: Box<SimError>,
    },
    /// The external simulator process could not be started.
    #[error("external simulator `{command}` could not be started: {source}")]
    ExternalSpawn {
        /// The command line.
        command: String,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The external simulator exited or closed its output.
    #[error("external simulator `{command}` died ({status}) while request {id} was pending")]
    ExternalDied {
        /// The command line.
        command: String,
        /// Request id that was waiting for its reply.
        id: u64,
        /// Exit status as reported by the OS, or `still running, stdout closed`.
        status: String,
    },
    /// The external simulator did not answer in time.
    #[error("external simulator `{command}` gave no reply to request {id} within {timeout_s} s")]
    ExternalTimeout {
        /// The command line.
        command: String,
        /// Request id that timed out.
        id: u64,
        /// The timeout in seconds.
        timeout_s: f64,
    },
    /// A reply line that is not valid protocol JSON or does not match a request.
    #[error("external simulator `{command}` sent a bad reply {line:?}: {reason}")]
    ExternalProtocol {
        /// The command line.
        command: String,
        /// The offending line (truncated to 200 characters).
        line: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The external simulator reported an error for one request.
    #[error("external simulator `{command}` failed on request {id}: {message}")]
    ExternalReported {
        /// The command line.
        command: String,
        /// The request id.
        id: u64,
        /// The simulator's own message.
        message: String,
    },
    /// A ride-dynamics input (path, option, drive profile) the model cannot use.
    #[error("ride input `{field}` = {value}: {reason}")]
    InvalidRide {
        /// Name of the input, e.g. `path[3].x` or `options.dt`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What the value must satisfy.
        reason: String,
    },
    /// The vehicle (a wheel or the path) left the height field, or met NODATA there.
    #[error("{what} at ({x:.3}, {y:.3}) m, t = {t:.3} s, is outside the height field or on NODATA")]
    OffMap {
        /// What left the map (`wheel 2`, `path point 5`).
        what: String,
        /// World x (m).
        x: f64,
        /// World y (m).
        y: f64,
        /// Simulation time (s); 0 for a check before the run.
        t: f64,
    },
}

impl SimError {
    /// Shorthand for an [`SimError::InvalidField`].
    pub(crate) fn field(
        path: &std::path::Path,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        SimError::InvalidField {
            path: path.to_path_buf(),
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// This error located at input vector `input` (named by `names`): a
    /// [`SimError::AtInput`], unless it already is one.
    pub fn at_input(self, names: &[&str], input: &[f64]) -> Self {
        match self {
            SimError::AtInput { .. } => self,
            other => SimError::AtInput {
                names: names.iter().map(|n| n.to_string()).collect(),
                input: input.to_vec(),
                source: Box::new(other),
            },
        }
    }

    /// The input vector this error names, if it is a [`SimError::AtInput`].
    pub fn input(&self) -> Option<&[f64]> {
        match self {
            SimError::AtInput { input, .. } => Some(input),
            _ => None,
        }
    }

    /// Shorthand for a [`SimError::Numerical`].
    pub(crate) fn numerical(what: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::Numerical {
            what: what.into(),
            message: message.into(),
        }
    }
}

/// `name = value, ...` with each value in full (round-trip) precision.
fn named_values(names: &[String], input: &[f64]) -> String {
    input
        .iter()
        .enumerate()
        .map(|(k, v)| match names.get(k) {
            Some(n) => format!("{n} = {v:?}"),
            None => format!("{v:?}"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}
