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
