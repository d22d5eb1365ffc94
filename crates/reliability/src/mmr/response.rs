//! MMR for a response that depends on the terrain already crossed (dissertation Eqs.
//! 5.28-5.29): the vertical acceleration `a(d)` that Ch. 2's NARX ensembles (DENA, Eqs.
//! 5.21-5.27) predict recursively along a path, with failure when it exceeds a threshold
//! anywhere, `MMR_a = Pr{max_d a(d) <= a_th}`.
//!
//! A [`PathResponse`] is stepped point by point with a state per sample (a NARX model's
//! lagged inputs and outputs), so [`PathMmrA`] keeps every sample's state and first failure
//! and extends a path by a segment at the segment's cost, exactly as [`super::PathMmr`] does
//! for the speed. The realizations are those of [`PathFields`]: the same seed gives the
//! same terrain for `MMR_v` and `MMR_a`.

use rayon::prelude::*;
use terrain_field::tables::StatsTable;

use super::{MmrEstimate, PathFields, PathPoint, TILE};
use crate::error::{ReliabilityError, Result};
use crate::mc::Estimate;

/// Marker of a sample that has not failed.
const ALIVE: u32 = u32::MAX;

/// A response stepped along a path with a state per sample (e.g. a NARX model).
pub trait PathResponse: Sync {
    /// The state carried from one point to the next.
    type State: Clone + Send + Sync;

    /// Inputs per point (the table's parameters, slope group first).
    fn dim(&self) -> usize;

    /// The state before the first point.
    fn start(&self) -> Self::State;

    /// Advances `state` by one point with inputs `x` and returns the response there.
    fn step(&self, state: &mut Self::State, x: &[f64]) -> Result<f64>;
}

/// `MMR_a` of a path built segment by segment (module docs).
#[derive(Debug, Clone)]
pub struct PathMmrA<S> {
    fields: PathFields,
    threshold: f64,
    states: Vec<S>,
    first_failure: Vec<u32>,
    /// Per point, the samples whose response stays at or below the threshold there.
    passes: Vec<u32>,
}

impl<S: Clone + Send + Sync> PathMmrA<S> {
    /// An empty path on `table`'s fields, failure when the response exceeds `threshold`
    /// (Eq. 5.28), `n` samples from `seed`, every sample starting from `start`.
    pub fn new(table: &StatsTable, threshold: f64, n: usize, seed: u64, start: S) -> Result<Self> {
        if !threshold.is_finite() {
            return Err(ReliabilityError::invalid(
                "threshold",
                threshold,
                "must be finite",
            ));
        }
        Ok(PathMmrA {
            fields: PathFields::new(table, n, seed)?,
            threshold,
            states: vec![start; n],
            first_failure: vec![ALIVE; n],
            passes: Vec::new(),
        })
    }

    /// The fields at the path's points.
    pub fn fields(&self) -> &PathFields {
        &self.fields
    }

    /// Appends `segment` and steps every sample's state through it.
    pub fn extend<R: PathResponse<State = S> + ?Sized>(
        &mut self,
        model: &R,
        segment: &[PathPoint],
    ) -> Result<()> {
        if model.dim() != self.fields.dim() {
            return Err(ReliabilityError::DimensionMismatch {
                what: "response model inputs against the table's parameters",
                expected: self.fields.dim(),
                got: model.dim(),
            });
        }
        let start = self.fields.points().len();
        self.fields.push(segment)?;
        let (n, d) = (self.fields.samples(), self.fields.dim());
        let span = (start, start + segment.len());
        let fields = &self.fields;
        let threshold = self.threshold;
        let tiles: Vec<Vec<u32>> = self
            .states
            .par_chunks_mut(TILE)
            .zip(self.first_failure.par_chunks_mut(TILE))
            .enumerate()
            .map(|(t, (states, first))| {
                let (s0, len) = (t * TILE, states.len());
                let rows = fields.tile_rows(span, (s0, len));
                let mut pass = vec![0u32; segment.len()];
                for (k, block) in rows.chunks(len * d).enumerate() {
                    for (s, state) in states.iter_mut().enumerate() {
                        let a = model.step(state, &block[s * d..(s + 1) * d])?;
                        if !a.is_finite() {
                            return Err(ReliabilityError::NonFinite {
                                what: "path response".into(),
                                value: a,
                                point: block[s * d..(s + 1) * d].to_vec(),
                            });
                        }
                        if a <= threshold {
                            pass[k] += 1;
                        } else if first[s] == ALIVE {
                            first[s] = (start + k) as u32;
                        }
                    }
                }
                Ok(pass)
            })
            .collect::<Result<_>>()?;
        let mut passes = vec![0u32; segment.len()];
        for pass in tiles {
            for (a, b) in passes.iter_mut().zip(pass) {
                *a += b;
            }
        }
        self.passes.extend(passes);
        debug_assert_eq!(self.states.len(), n);
        Ok(())
    }

    /// `MMR_a` over the path so far (Eq. 5.29), with the failure estimate and the smallest
    /// per-point reliability.
    pub fn estimate(&self) -> MmrEstimate {
        let n = self.fields.samples();
        let failures = self.first_failure.iter().filter(|f| **f != ALIVE).count() as u64;
        MmrEstimate {
            mmr: (n as u64 - failures) as f64 / n as f64,
            failure: Estimate::from_counts(failures, n as u64),
            smr_min: self
                .passes
                .iter()
                .map(|p| f64::from(*p) / n as f64)
                .fold(1.0, f64::min),
            points: self.fields.points().len(),
        }
    }

    /// Per sample, the first point where the response exceeds the threshold.
    pub fn first_failures(&self) -> impl Iterator<Item = Option<usize>> + '_ {
        self.first_failure
            .iter()
            .map(|f| (*f != ALIVE).then_some(*f as usize))
    }

    /// Every sample's state after the last point.
    pub fn states(&self) -> &[S] {
        &self.states
    }
}
