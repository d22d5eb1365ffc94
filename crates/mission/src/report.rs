//! Typed, serde-derived reports of the pipeline (what `ormp` prints as JSON and the case
//! studies write to their summaries): every option used, every file written, every count.

use reliability::smr::{SmrCell, SmrOptions};
use serde::Serialize;
use surrogate_gp::{Surrogate, SurrogateInput, Target};

use crate::smr_maps::{GoCounts, SmrMapProduct};
use crate::write::SmrMapFiles;

/// The speed model of an SMR map.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SpeedModelInfo {
    /// A surrogate file.
    Surrogate {
        /// The file.
        file: String,
        /// Its target.
        target: Target,
        /// Its inputs (names, units, scales, training ranges).
        inputs: Vec<SurrogateInput>,
    },
    /// The physics-based simulator.
    Simulator {
        /// Vehicle name.
        vehicle: String,
        /// Solver (`quasi-static`, `time-domain`).
        method: String,
    },
}

impl SpeedModelInfo {
    /// The description of a surrogate read from `file`.
    pub fn surrogate(file: &str, s: &Surrogate) -> Self {
        SpeedModelInfo::Surrogate {
            file: file.to_string(),
            target: s.target().clone(),
            inputs: s.inputs().to_vec(),
        }
    }
}

/// One slope/soil combination of an ID map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComboReport {
    /// Slope ID.
    pub slope_id: i32,
    /// Soil ID.
    pub soil_id: i32,
    /// Cells with it.
    pub cells: usize,
    /// Its SMR estimate.
    #[serde(flatten)]
    pub result: SmrCell,
}

/// The report of an SMR-map run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SmrMapReport {
    /// The speed model.
    pub model: SpeedModelInfo,
    /// The statistics table (its name or file).
    pub table: String,
    /// The slope source (`slope_ids`, `slope` or `height`, and the file).
    pub slope_source: String,
    /// The soil-ID map.
    pub soil_ids: String,
    /// SMR options used.
    pub options: SmrOptions,
    /// Map size.
    pub ncols: usize,
    /// Map size.
    pub nrows: usize,
    /// All cells.
    pub cells: usize,
    /// Cells with data.
    pub data_cells: usize,
    /// Samples at which the speed model left its validity (training) range.
    pub extrapolated_samples: usize,
    /// Combinations with such samples.
    pub extrapolated_combos: Vec<(i32, i32)>,
    /// Samples whose side of the threshold the speed model is unsure of (`U < 2`).
    pub uncertain_samples: usize,
    /// Combinations whose SMR that doubt can move by more than the Monte Carlo error.
    pub doubtful_combos: Vec<(i32, i32)>,
    /// GO/NO-GO counts per target.
    pub go_nogo: Vec<GoCounts>,
    /// Files written.
    pub files: SmrMapFiles,
    /// Per combination (ID maps only).
    pub combos: Vec<ComboReport>,
}

impl SmrMapReport {
    /// The report of `product` written to `files`; the strings describe the inputs.
    pub fn new(
        model: SpeedModelInfo,
        table: String,
        slope_source: String,
        soil_ids: String,
        options: SmrOptions,
        product: &SmrMapProduct,
        files: SmrMapFiles,
    ) -> Self {
        let maps = &product.maps;
        SmrMapReport {
            model,
            table,
            slope_source,
            soil_ids,
            options,
            ncols: maps.smr.ncols(),
            nrows: maps.smr.nrows(),
            cells: maps.smr.len(),
            data_cells: product.data_cells(),
            extrapolated_samples: product.extrapolated_samples(),
            extrapolated_combos: maps
                .combos
                .iter()
                .filter(|c| c.3.extrapolated > 0)
                .map(|c| (c.0, c.1))
                .collect(),
            uncertain_samples: product.uncertain_samples(),
            doubtful_combos: product.doubtful_combos(options.n_mcs),
            go_nogo: product.go_maps.iter().map(|g| g.counts()).collect(),
            files,
            combos: maps
                .combos
                .iter()
                .map(|&(slope_id, soil_id, cells, result)| ComboReport {
                    slope_id,
                    soil_id,
                    cells,
                    result,
                })
                .collect(),
        }
    }
}
