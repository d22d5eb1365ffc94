//! Errors of the planning layer. Every variant names what was wrong and where.

use thiserror::Error;

/// What can go wrong while building a graph or planning on it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlanError {
    /// A graph or map given to a builder is malformed (the message says how).
    #[error("invalid graph: {0}")]
    InvalidGraph(String),
    /// A start or goal is not usable (off the map, in NO-GO, an unknown node id).
    #[error("{which} {detail}")]
    BadEndpoint {
        /// "start 2", "goal 1", ...
        which: String,
        /// What is wrong with it.
        detail: String,
    },
    /// No path joins a start and a goal.
    #[error("no path from {from} to {to}: {detail}")]
    NoPath {
        /// The start, described.
        from: String,
        /// The goal, described.
        to: String,
        /// Why (e.g. "they lie in different GO regions").
        detail: String,
    },
    /// An option is outside its range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The sparse solve of the Physarum pressures failed.
    #[error("Physarum pressure solve failed at iteration {iteration}: {detail}")]
    Solve {
        /// Iteration at which it failed.
        iteration: usize,
        /// What faer reported.
        detail: String,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, PlanError>;
