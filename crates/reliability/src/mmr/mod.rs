//! Mission mobility reliability (MMR) of a path (dissertation Eqs. 3.8, 3.9, 3.28): the
//! probability that the vehicle is mobile at every point of the path, `V(d) >= e` for all
//! `d` on it, where the terrain parameters at the points are realizations of per-ID random
//! fields (Eqs. 3.10-3.16). A sample fails when any point fails (Eq. 3.9).
//!
//! *Fields.* Each parameter of a statistics table's slope and soil groups is, over the area
//! of each ID, a stationary Gaussian field with that ID's mean, standard deviation and
//! squared-exponential correlation `exp(-(dx/l1)^2 - (dy/l2)^2)` (Eq. 3.7 with the table's
//! lengths, in the table's length unit: map cells for Table 3.1); fields of different IDs
//! and different parameters are independent. A path needs the fields at its points only, so
//! each is sampled exactly there, `Y = mu + sigma L z`, with `L` the Cholesky factor of the
//! correlation matrix of the field's points plus a nugget (the factor of a
//! squared-exponential kernel at points much closer than its length is otherwise not
//! numerically positive definite) and `z` standard normals ([`PathFields`]).
//!
//! *Truncation.* Along a path most points of a smooth field are all but determined by the
//! points before them. The factor is built in path order, and a point whose conditional
//! variance given the earlier points is at most a truncation `tau` (default
//! [`DEFAULT_TRUNCATION`] `= 1e-6` of `sigma^2`) adds no column (no new normal): its value
//! is its conditional mean given the columns so far, which leaves out at most `tau sigma^2`
//! of its variance (a standard deviation of `1e-3 sigma` at the default). This is an
//! incomplete Cholesky factorisation in path order; like the dissertation's KL expansion at
//! 95 % energy it keeps a low-rank part of the covariance, but it keeps at least `1 - tau`
//! of every point's variance and, unlike a KL basis, it does not change when points are
//! appended. `tau = 0` (e.g. [`PathMmr::with_truncation`]) is the full factor with a nugget
//! of `1e-8` (white noise of `1e-4 sigma`); a truncated factor's nugget is `1e-10`, small
//! against `tau`. `tau = 0.05` keeps 95 % of every point's variance.
//!
//! *KL option.* [`PathMmr::with_kl`] (and [`PathFields::with_kl`]) samples each field by the
//! KL expansion of its path points at a retained energy (the dissertation's 95 %, Eqs.
//! 3.13-3.16): row `q` is `sqrt(lambda_j) eta_j(q)` over the retained modes. Its basis is
//! that of all the points, so an extension recomputes the whole path.
//! *Extension.* The factor is built row by row (Cholesky-Banachiewicz), so appending points
//! adds rows and leaves the old ones as they were; the normals of the `q`-th point of a
//! field come from their own stream (domain [`ormp_core::streams::domains::MMR_PATH`], keyed by the field and
//! `q`). A path extended by a segment therefore has, sample by sample, exactly the
//! realizations of the longer path computed afresh, and since each sample keeps its survival
//! (the index of its first failing point), the MMR of the extension costs the segment alone
//! ([`PathMmr::extend`]).
//!
//! ```
//! use reliability::mmr::{Eq342, PathMmr, PathPoint};
//! use terrain_field::tables::builtin::table_3_1;
//!
//! let table = table_3_1();
//! let mut mmr = PathMmr::new(&table, 2.0, 2000, 7)?;
//! let path: Vec<PathPoint> = (0..20)
//!     .map(|k| PathPoint { x: 2.0 * k as f64, y: 0.0, slope_id: Some(3), soil_id: 2 })
//!     .collect();
//! mmr.extend(&Eq342, &path)?;
//! let e = mmr.estimate();
//! assert!(e.mmr <= e.smr_min);
//! # Ok::<(), reliability::ReliabilityError>(())
//! ```

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use terrain_field::tables::StatsTable;

use crate::error::{ReliabilityError, Result};
use crate::mc::Estimate;
use crate::smr::model::SpeedModel;

mod eq342;
mod fields;
pub mod map_samples;
pub mod response;
pub mod silk;
mod table_inputs;
pub use eq342::Eq342;
pub use fields::{DEFAULT_TRUNCATION, FieldInfo, FieldPoint, PathFields, RowScratch, input_names};
pub use map_samples::{BatchTerms, MapSamples, MapSamplesOptions, PointTerms};
pub use response::{PathMmrA, PathResponse};
pub use silk::{KrigingModel, SilkIteration, SilkOptions, SilkResult, silk};
pub use table_inputs::TableInputs;

/// Nugget added to the diagonal of every field's correlation matrix (module docs).
pub const NUGGET: f64 = 1e-8;

/// Samples per parallel tile of a segment's realizations and model calls (small enough for
/// a field's new realizations and one column of normals to stay in cache).
pub(crate) const TILE: usize = 256;

/// Path points per block of a tile: the block's input rows (`BLOCK x TILE x dim` values)
/// stay in cache between their realization and the model call.
pub(crate) const BLOCK: usize = 8;

/// Marker of a sample that has not failed at any point.
const ALIVE: u32 = u32::MAX;

/// One point of a path: coordinates in the statistics table's length unit and its IDs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// First coordinate (`d_1`).
    pub x: f64,
    /// Second coordinate (`d_2`).
    pub y: f64,
    /// Slope ID (required when the table has slope statistics, ignored otherwise).
    pub slope_id: Option<i32>,
    /// Soil ID.
    pub soil_id: i32,
}

/// MMR of the path so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MmrEstimate {
    /// `MMR = Pr{V(d) >= e for every point d}` (Eq. 3.28).
    pub mmr: f64,
    /// The mission failure probability `1 - MMR` (Eq. 3.9), its COV and Wilson interval.
    pub failure: Estimate,
    /// The smallest per-point SMR on the same samples (an upper bound of MMR).
    pub smr_min: f64,
    /// Points on the path.
    pub points: usize,
}

/// The MMR of a path built point by point (module docs).
#[derive(Debug, Clone)]
pub struct PathMmr {
    fields: PathFields,
    threshold: f64,
    first_failure: Vec<u32>,
    passes: Vec<u32>,
}

impl PathMmr {
    /// An empty path on `table`'s fields, failure below speed `threshold` (m/s, the `e` of
    /// Eq. 3.9), `n` samples from `seed`.
    pub fn new(table: &StatsTable, threshold: f64, n: usize, seed: u64) -> Result<Self> {
        Self::with_truncation(table, threshold, n, seed, fields::DEFAULT_TRUNCATION)
    }

    /// [`PathMmr::new`] on KL fields at `energy` ([`PathFields::with_kl`]).
    pub fn with_kl(
        table: &StatsTable,
        threshold: f64,
        n: usize,
        seed: u64,
        energy: f64,
    ) -> Result<Self> {
        Self::on_fields(PathFields::with_kl(table, n, seed, energy)?, threshold)
    }

    /// [`PathMmr::new`] with the fields' factor truncated at `truncation`
    /// ([`PathFields::with_truncation`]).
    pub fn with_truncation(
        table: &StatsTable,
        threshold: f64,
        n: usize,
        seed: u64,
        truncation: f64,
    ) -> Result<Self> {
        Self::on_fields(
            PathFields::with_truncation(table, n, seed, truncation)?,
            threshold,
        )
    }

    /// The MMR on `fields` (a path of no points yet, which `extend` fills).
    pub fn on_fields(fields: PathFields, threshold: f64) -> Result<Self> {
        if !threshold.is_finite() {
            return Err(ReliabilityError::invalid(
                "threshold",
                threshold,
                "must be finite",
            ));
        }
        if !fields.points().is_empty() {
            return Err(ReliabilityError::invalid(
                "fields",
                format!("{} points", fields.points().len()),
                "must hold no points yet (extend adds them and evaluates them)",
            ));
        }
        Ok(PathMmr {
            fields,
            threshold,
            // Allocated by the first `extend`, after the fields have checked the memory
            // budget of all samples (refusing 10^9 samples must not first fill 4 GB).
            first_failure: Vec::new(),
            passes: Vec::new(),
        })
    }

    /// Input row length: the slope parameters, then the soil parameters.
    pub fn dim(&self) -> usize {
        self.fields.dim()
    }

    /// The fields at the path's points (the realizations every estimate is made on).
    pub fn fields(&self) -> &PathFields {
        &self.fields
    }

    /// Appends `segment` to the path and evaluates `model` at its points for every sample
    /// (the model's input rows: the slope parameters, then the soil parameters).
    pub fn extend<M: SpeedModel + ?Sized>(
        &mut self,
        model: &M,
        segment: &[PathPoint],
    ) -> Result<()> {
        if model.dim() != self.dim() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "speed model inputs against the table's parameters",
                expected: self.dim(),
                got: model.dim(),
            });
        }
        let mut start = self.fields.points().len();
        self.fields.push(segment)?;
        let n = self.fields.samples();
        if self.first_failure.len() != n {
            self.first_failure = vec![ALIVE; n];
        }
        if self.fields.is_kl() {
            // The KL basis changed with the new points: the whole path again.
            start = 0;
            self.first_failure.fill(ALIVE);
            self.passes.clear();
        }
        let span = (start, self.fields.points().len());
        // Tiles of samples in parallel: realizations, the model at every point, and each
        // sample's first failure in the segment.
        let tiles: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(TILE))
            .into_par_iter()
            .map(|t| self.segment_tile(model, span, t))
            .collect::<Result<_>>()?;
        let mut passes = vec![0u32; span.1 - span.0];
        for (t, (pass, first)) in tiles.iter().enumerate() {
            for (a, b) in passes.iter_mut().zip(pass) {
                *a += b;
            }
            for (s, &k) in first.iter().enumerate() {
                let f = &mut self.first_failure[t * TILE + s];
                if *f == ALIVE && k != ALIVE {
                    *f = (start + k as usize) as u32;
                }
            }
        }
        self.passes.extend(passes);
        Ok(())
    }

    /// One tile of samples of the points `k0..k1` (see `extend`): per point the samples
    /// that pass, and per sample of the tile the first failing point counted from `k0`
    /// ([`ALIVE`] if none).
    fn segment_tile<M: SpeedModel + ?Sized>(
        &self,
        model: &M,
        (k0, k1): (usize, usize),
        t: usize,
    ) -> Result<(Vec<u32>, Vec<u32>)> {
        let (n, dim) = (self.fields.samples(), self.dim());
        let s0 = t * TILE;
        let len = TILE.min(n - s0);
        let mut speed = vec![0.0; len];
        let mut pass = vec![0u32; k1 - k0];
        let mut first = vec![ALIVE; len];
        let mut scratch = fields::RowScratch::default();
        for b0 in (k0..k1).step_by(BLOCK) {
            let b1 = (b0 + BLOCK).min(k1);
            self.fields.realize_tile((b0, b1), (s0, len), &mut scratch);
            for k in b0..b1 {
                let cols: Vec<&[f64]> = (0..dim)
                    .map(|c| self.fields.tile_column(&scratch, k, c))
                    .collect();
                model.predict_columns(&cols, &mut speed)?;
                for (s, &v) in speed.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(ReliabilityError::NonFinite {
                            what: "speed model".into(),
                            value: v,
                            point: cols.iter().map(|c| c[s]).collect(),
                        });
                    }
                    if v >= self.threshold {
                        pass[k - k0] += 1;
                    } else if first[s] == ALIVE {
                        first[s] = (k - k0) as u32;
                    }
                }
            }
        }
        Ok((pass, first))
    }

    /// The estimate over the path so far (MMR 1 on an empty path).
    pub fn estimate(&self) -> MmrEstimate {
        let n = self.fields.samples();
        let failures = self.first_failure.iter().filter(|f| **f != ALIVE).count() as u64;
        let failure = Estimate::from_counts(failures, n as u64);
        let smr_min = self
            .passes
            .iter()
            .map(|p| f64::from(*p) / n as f64)
            .fold(1.0, f64::min);
        MmrEstimate {
            mmr: (n as u64 - failures) as f64 / n as f64,
            failure,
            smr_min,
            points: self.fields.points().len(),
        }
    }

    /// Per sample, the index of the first point where it fails (`None`: mobile everywhere).
    pub fn first_failures(&self) -> impl Iterator<Item = Option<usize>> + '_ {
        (0..self.fields.samples()).map(|k| {
            let f = self.first_failure.get(k).copied().unwrap_or(ALIVE);
            (f != ALIVE).then_some(f as usize)
        })
    }

    /// The SMR of each point on the same samples (`Pr{V >= e}` there, Eq. 4.8).
    pub fn point_smr(&self) -> Vec<f64> {
        let n = self.fields.samples() as f64;
        self.passes.iter().map(|p| f64::from(*p) / n).collect()
    }

    /// The path's points.
    pub fn points(&self) -> &[PathPoint] {
        self.fields.points()
    }

    /// Samples per point.
    pub fn samples(&self) -> usize {
        self.fields.samples()
    }
}

#[cfg(test)]
mod tests;
