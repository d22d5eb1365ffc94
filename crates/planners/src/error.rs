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

/// Checks a set of starts and goals: at least one start, one goal per start, and no point
/// for which `problem` names a fault (`"start 2 <fault>"`, counted from 1).
pub(crate) fn check_pairs<T>(
    starts: &[T],
    goals: &[T],
    problem: impl Fn(&T) -> Option<String>,
) -> Result<()> {
    if starts.is_empty() || starts.len() != goals.len() {
        return Err(PlanError::InvalidOption(format!(
            "{} starts and {} goals: give one goal per start (at least one of each)",
            starts.len(),
            goals.len()
        )));
    }
    for (what, set) in [("start", starts), ("goal", goals)] {
        for (i, p) in set.iter().enumerate() {
            if let Some(detail) = problem(p) {
                return Err(PlanError::BadEndpoint {
                    which: format!("{what} {}", i + 1),
                    detail,
                });
            }
        }
    }
    Ok(())
}

/// The fault of a node id on a graph of `n` nodes, if any.
pub(crate) fn node_problem(v: usize, n: usize) -> Option<String> {
    (v >= n).then(|| format!("is node {v}, but the graph has {n} nodes"))
}
