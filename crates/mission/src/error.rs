//! The error type of `mission`: the lower layers' errors, plus the pipeline's own (maps
//! that do not match, options out of range, files that cannot be written).

use std::path::PathBuf;

/// Result alias used throughout `mission`.
pub type Result<T, E = MissionError> = std::result::Result<T, E>;

/// Everything that can go wrong in `mission`.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// From the common base (files, RON, CSV, input schemas).
    #[error(transparent)]
    Core(#[from] ormp_core::CoreError),
    /// From `terrain-field` (rasters, tables).
    #[error(transparent)]
    Field(#[from] terrain_field::FieldError),
    /// From `surrogate-gp`.
    #[error(transparent)]
    Gp(#[from] surrogate_gp::GpError),
    /// From `mobility-sim`.
    #[error(transparent)]
    Sim(#[from] mobility_sim::SimError),
    /// From `reliability`.
    #[error(transparent)]
    Reliability(#[from] reliability::ReliabilityError),
    /// From `planners`.
    #[error(transparent)]
    Plan(#[from] planners::PlanError),
    /// The external simulator failed (crashed, hung, or replied with garbage).
    #[error("{0}")]
    Simulator(String),
    /// No path joins the start and goal under the mission's constraints.
    #[error("{0}")]
    Unreachable(String),
    /// From `ormp-viz` (figures), naming the figure.
    #[error("cannot draw {path}: {source}")]
    Figure {
        /// The figure file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: ormp_viz::VizError,
    },
    /// Two maps that must share size and georeference do not.
    #[error("{b} does not match {a}: {detail}")]
    Layout {
        /// The reference map.
        a: String,
        /// The map that differs.
        b: String,
        /// How they differ.
        detail: String,
    },
    /// An option outside its valid range.
    #[error("invalid option `{name}` = {value}: {reason}")]
    Invalid {
        /// The option.
        name: String,
        /// Its value.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// A point of a path file that cannot be used (off the maps, NODATA, water).
    #[error("path row {row} at ({x}, {y}) {reason}")]
    PathRow {
        /// Data row of the path file, from 1.
        row: usize,
        /// First coordinate (map units).
        x: f64,
        /// Second coordinate (map units).
        y: f64,
        /// What is wrong.
        reason: String,
    },
    /// A CSV output that cannot be written.
    #[error("cannot write {path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

impl MissionError {
    /// The exit code a front end should end with: 3 for bad input (a file, field or map
    /// that cannot be used), 4 when no path meets the constraints, 5 when the simulator
    /// failed, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            MissionError::Core(_)
            | MissionError::Field(_)
            | MissionError::Layout { .. }
            | MissionError::Invalid { .. }
            | MissionError::PathRow { .. } => 3,
            MissionError::Unreachable(_) => 4,
            MissionError::Sim(_) | MissionError::Simulator(_) => 5,
            _ => 1,
        }
    }

    /// Shorthand for [`MissionError::Invalid`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        MissionError::Invalid {
            name: name.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}
