//! An MMR job (dissertation Eqs. 3.8, 3.28; [`reliability::mmr`]): a path given in map
//! units over slope-ID and soil-ID maps, the IDs' statistics table, a speed model, a
//! threshold, the samples and a seed.
//!
//! The path is used as given, point by point: each point takes the IDs of the cell it lies
//! in, and a point off the maps, on NODATA or on the table's water ID is an error naming its
//! row. Coordinates reach the fields in the table's length unit: map cells
//! (`(x - xll) / cellsize`) for tables written in cells (Table 3.1), map units otherwise.

use reliability::mmr::{PathFields, PathMmr, PathPoint, SilkIteration, SilkOptions, silk};
use reliability::smr::SpeedModel;
use serde::{Deserialize, Serialize};
use terrain_field::Grid;
use terrain_field::tables::{LengthUnit, StatsTable};

use crate::error::{MissionError, Result};

/// What an MMR run reports (the JSON of `ormp mmr`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MmrReport {
    /// `mcs` (Monte Carlo on the model) or `silk` (adaptive Kriging, Eqs. 3.21-3.27).
    pub method: String,
    /// Mission mobility reliability (Eq. 3.28).
    pub mmr: f64,
    /// Mission failure probability `1 - MMR` (Eq. 3.9).
    pub pf: f64,
    /// Coefficient of variation of `pf` (infinite when no sample failed).
    pub cov: f64,
    /// Wilson 95 % interval of `pf`.
    pub ci95: (f64, f64),
    /// Speed-model evaluations (points x samples for Monte Carlo; the training points for
    /// SILK).
    pub calls: u64,
    /// Monte Carlo samples.
    pub samples: u64,
    /// Points on the path.
    pub points: usize,
    /// The smallest per-point SMR on the same samples (Monte Carlo only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smr_min: Option<f64>,
    /// SILK: whether the stopping rule `eps_r^max < 0.05` held within the call budget.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub converged: Option<bool>,
    /// SILK: calls, estimated `pf`, `eps_r^max` and `N_2` at every iteration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub history: Option<Vec<SilkIteration>>,
}

/// The path's points with their IDs (module docs); rows are numbered from 1 as in the
/// path file's data rows.
pub fn path_points(
    xy: &[[f64; 2]],
    slope_ids: Option<&Grid<i32>>,
    soil_ids: &Grid<i32>,
    table: &StatsTable,
) -> Result<Vec<PathPoint>> {
    if let Some(s) = slope_ids
        && !s.same_layout(soil_ids)
    {
        return Err(MissionError::Layout {
            a: "the soil-ID map".into(),
            b: "the slope-ID map".into(),
            detail: format!(
                "{} x {} cells at ({}, {}) size {} against {} x {} at ({}, {}) size {}",
                s.ncols(),
                s.nrows(),
                s.geo().xll,
                s.geo().yll,
                s.cellsize(),
                soil_ids.ncols(),
                soil_ids.nrows(),
                soil_ids.geo().xll,
                soil_ids.geo().yll,
                soil_ids.cellsize()
            ),
        });
    }
    if table.slope.is_some() && slope_ids.is_none() {
        return Err(MissionError::invalid(
            "slope IDs",
            "none",
            format!(
                "{} has slope statistics: a slope-ID map is needed",
                table.table
            ),
        ));
    }
    let geo = soil_ids.geo();
    let nodata = geo.nodata;
    let id_at = |g: &Grid<i32>, c: usize, r: usize| {
        g.get(c, r).copied().filter(|v| f64::from(*v) != nodata)
    };
    let mut out = Vec::with_capacity(xy.len());
    for (k, &[x, y]) in xy.iter().enumerate() {
        let row = k + 1;
        let bad = |why: String| MissionError::PathRow {
            row,
            x,
            y,
            reason: why,
        };
        let (c, r) = soil_ids
            .world_to_cell(x, y)
            .ok_or_else(|| bad("lies off the maps".into()))?;
        let soil_id =
            id_at(soil_ids, c, r).ok_or_else(|| bad("lies on NODATA of the soil-ID map".into()))?;
        let slope_id = match (slope_ids, &table.slope) {
            (Some(s), Some(_)) => Some(
                id_at(s, c, r).ok_or_else(|| bad("lies on NODATA of the slope-ID map".into()))?,
            ),
            _ => None,
        };
        if table
            .water_id
            .is_some_and(|w| w == soil_id || Some(w) == slope_id)
        {
            return Err(bad("lies on water (no statistics)".into()));
        }
        let (px, py) = match table.length_unit {
            LengthUnit::Cells => ((x - geo.xll) / geo.cellsize, (y - geo.yll) / geo.cellsize),
            LengthUnit::Metres => (x, y),
        };
        out.push(PathPoint {
            x: px,
            y: py,
            slope_id,
            soil_id,
        });
    }
    Ok(out)
}

/// How the per-ID fields are sampled at the path's points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FieldBasis {
    /// The Cholesky factor in path order, truncated at `truncation` (0: the full factor;
    /// [`reliability::mmr::DEFAULT_TRUNCATION`] by default).
    Cholesky {
        /// Largest conditional variance (of `sigma^2`) of a point that adds no column.
        truncation: f64,
    },
    /// A KL expansion of each field's path points at `energy` (the dissertation's 95 %).
    Kl {
        /// Retained energy fraction in `(0, 1]`.
        energy: f64,
    },
}

impl Default for FieldBasis {
    fn default() -> Self {
        FieldBasis::Cholesky {
            truncation: reliability::mmr::DEFAULT_TRUNCATION,
        }
    }
}

impl FieldBasis {
    /// The fields of `table` with `samples` samples from `seed` on this basis.
    pub fn fields(self, table: &StatsTable, samples: usize, seed: u64) -> Result<PathFields> {
        Ok(match self {
            FieldBasis::Cholesky { truncation } => {
                PathFields::with_truncation(table, samples, seed, truncation)?
            }
            FieldBasis::Kl { energy } => PathFields::with_kl(table, samples, seed, energy)?,
        })
    }
}

fn check_nonempty(points: &[PathPoint]) -> Result<()> {
    if points.is_empty() {
        return Err(MissionError::invalid(
            "path",
            "empty",
            "needs at least one point",
        ));
    }
    Ok(())
}

/// MMR of `points` by Monte Carlo with `samples` samples from `seed` on `basis`.
pub fn run_mmr<M: SpeedModel + ?Sized>(
    model: &M,
    table: &StatsTable,
    points: &[PathPoint],
    threshold: f64,
    (samples, seed): (usize, u64),
    basis: FieldBasis,
) -> Result<MmrReport> {
    check_nonempty(points)?;
    let mut m = PathMmr::on_fields(basis.fields(table, samples, seed)?, threshold)?;
    m.extend(model, points)?;
    let e = m.estimate();
    Ok(MmrReport {
        method: "mcs".into(),
        mmr: e.mmr,
        pf: e.failure.pf,
        cov: e.failure.cov,
        ci95: e.failure.ci95,
        calls: (points.len() * samples) as u64,
        samples: samples as u64,
        points: points.len(),
        smr_min: Some(e.smr_min),
        converged: None,
        history: None,
    })
}

/// MMR of `points` by SILK (Eqs. 3.21-3.27) on `samples` realizations from `seed`, with
/// `model` as the true model it learns.
pub fn run_mmr_silk<M: SpeedModel + ?Sized>(
    model: &M,
    table: &StatsTable,
    points: &[PathPoint],
    threshold: f64,
    (samples, seed): (usize, u64),
    basis: FieldBasis,
    options: &SilkOptions,
) -> Result<MmrReport> {
    check_nonempty(points)?;
    let mut fields = basis.fields(table, samples, seed)?;
    fields.push(points)?;
    let r = silk(&fields, threshold, model, options)?;
    Ok(MmrReport {
        method: "silk".into(),
        mmr: 1.0 - r.failure.pf,
        pf: r.failure.pf,
        cov: r.failure.cov,
        ci95: r.failure.ci95,
        calls: r.calls as u64,
        samples: samples as u64,
        points: points.len(),
        smr_min: None,
        converged: Some(r.converged),
        history: Some(r.history),
    })
}
