//! SMR of one location or one ID combination (Eq. 4.8): the Monte Carlo estimator over a
//! speed model, its seeded streams, and the raw samples of a combination.

use ormp_core::normal::cdf as norm_cdf;
use ormp_core::streams::{DomainStreams, Streams, domains};
use serde::{Deserialize, Serialize};
use surrogate_gp::Marginal;
use terrain_field::tables::{SlopeUnit, StatsTable};

use super::marginals::{id_marginals, marginal_mean};
use super::model::SpeedModel;
use super::options::{SmrMode, SmrOptions, ValidSmrOptions};
use crate::error::{ReliabilityError, Result};
use crate::mc::Estimate;
use crate::population::draw_chunk_rng;

/// SMR and speeds of one ID combination or cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmrCell {
    /// `SMR = Pr{V >= e}` (Eq. 4.8).
    pub smr: f64,
    /// Wilson 95 % interval of SMR (exact for [`SmrMode::Mean`]; for
    /// [`SmrMode::Predictive`] the same formula on the rounded count, a guide only).
    pub ci95: (f64, f64),
    /// Speed at the mean inputs (Fig. 4.17a's "mean values of the soil properties").
    pub speed_at_mean: f64,
    /// Sample mean of the speed, `E[V]`.
    pub expected_speed: f64,
    /// Samples outside the speed model's validity range (a surrogate extrapolating there).
    pub extrapolated: usize,
    /// Samples whose side of the threshold the model is unsure of: predictive standard
    /// deviation `s > 0` and `U = |mu - e| / s < 2` (the AK-MCS criterion, Eq. 4.12). Each
    /// may be misclassified, so the model's SMR can differ from the physics' by up to
    /// `uncertain / n` on these samples alone; 0 for a deterministic model.
    pub uncertain: usize,
}

impl SmrCell {
    /// `uncertain / n` for `n` samples: how far the surrogate's own doubt can move SMR.
    pub fn uncertain_fraction(&self, n: usize) -> f64 {
        if n == 0 {
            0.0
        } else {
            self.uncertain as f64 / n as f64
        }
    }

    /// Whether the model's doubt about the samples' sides of the threshold can move SMR by
    /// more than half the width of its Monte Carlo 95 % interval (so that interval
    /// understates the error of a surrogate's SMR).
    pub fn doubt_exceeds_sampling_error(&self, n: usize) -> bool {
        self.uncertain_fraction(n) > 0.5 * (self.ci95.1 - self.ci95.0)
    }
}

/// Draws `n` rows from `marginals` on `rng`, as one chunk sequence.
pub(crate) fn draw_rows(
    marginals: &[Marginal],
    mut rng: rand_chacha::ChaCha8Rng,
    n: usize,
) -> Vec<f64> {
    draw_chunk_rng(marginals, &mut rng, n)
}

/// The streams of the SMR samples of ID combinations.
fn combo_streams(seed: u64) -> DomainStreams {
    Streams::new(seed).domain(domains::SMR_COMBO)
}

/// SMR of one combination from rows already drawn.
pub(crate) fn smr_of_rows<M: SpeedModel + ?Sized>(
    model: &M,
    rows: &[f64],
    mean_row: &[f64],
    opts: &ValidSmrOptions,
) -> Result<SmrCell> {
    let opts = opts.options();
    let n = rows.len() / model.dim();
    let mut mu = vec![0.0; n];
    let mut sd = vec![0.0; n];
    let e = opts.threshold;
    model.predict(rows, &mut mu, Some(&mut sd))?;
    let uncertain = mu
        .iter()
        .zip(&sd)
        .filter(|(m, s)| **s > 0.0 && (**m - e).abs() < 2.0 * **s)
        .count();
    let p = match opts.mode {
        SmrMode::Mean => mu.iter().filter(|v| **v >= e).count() as f64,
        SmrMode::Predictive => mu
            .iter()
            .zip(&sd)
            .map(|(m, s)| {
                if *s > 0.0 {
                    norm_cdf((m - e) / s)
                } else if *m >= e {
                    1.0
                } else {
                    0.0
                }
            })
            .sum::<f64>(),
    };
    let mut at_mean = [0.0];
    model.predict(mean_row, &mut at_mean, None)?;
    let est = Estimate::from_counts((n as f64 - p).round() as u64, n as u64);
    Ok(SmrCell {
        smr: p / n as f64,
        ci95: (1.0 - est.ci95.1, 1.0 - est.ci95.0),
        speed_at_mean: at_mean[0],
        expected_speed: mu.iter().sum::<f64>() / n as f64,
        extrapolated: model.outside(rows),
        uncertain,
    })
}

/// SMR of one location whose inputs are independent with the given marginals (in the
/// model's input order), from `opts.n_mcs` samples drawn on `rng` (e.g. a stream of
/// `ormp_core::streams`).
pub fn smr_point<M: SpeedModel + ?Sized>(
    model: &M,
    marginals: &[Marginal],
    opts: &SmrOptions,
    rng: rand_chacha::ChaCha8Rng,
) -> Result<SmrCell> {
    smr_point_valid(model, marginals, &opts.check()?, rng)
}

/// [`smr_point`] with checked options.
fn smr_point_valid<M: SpeedModel + ?Sized>(
    model: &M,
    marginals: &[Marginal],
    opts: &ValidSmrOptions,
    rng: rand_chacha::ChaCha8Rng,
) -> Result<SmrCell> {
    let (rows, mean_row) = draw_inputs(model, marginals, SlopeUnit::Degrees, opts, rng)?;
    smr_of_rows(model, &rows, &mean_row, opts)
}

/// The `n_mcs` input rows drawn from `marginals` on `rng` and the row of their means, with
/// the slope (column 0) read in `slope`: each sample, and the mean, turned into degrees
/// ([`SlopeUnit::to_degrees`]; a normal in percent grade is not a normal in degrees).
fn draw_inputs<M: SpeedModel + ?Sized>(
    model: &M,
    marginals: &[Marginal],
    slope: SlopeUnit,
    opts: &ValidSmrOptions,
    rng: rand_chacha::ChaCha8Rng,
) -> Result<(Vec<f64>, Vec<f64>)> {
    crate::population::check_marginals(marginals)?;
    if marginals.len() != model.dim() {
        return Err(ReliabilityError::DimensionMismatch {
            what: "marginals vs speed-model inputs",
            expected: model.dim(),
            got: marginals.len(),
        });
    }
    let n_mcs = opts.options().n_mcs;
    check_sample_budget(n_mcs, model.dim())?;
    let mut rows = draw_rows(marginals, rng, n_mcs);
    let mut mean_row: Vec<f64> = marginals.iter().map(marginal_mean).collect();
    slope_to_degrees(&mut rows, &mut mean_row, slope);
    Ok((rows, mean_row))
}

/// Column 0 of `rows` (row length `mean_row.len()`) and `mean_row[0]` from `slope` into
/// degrees.
fn slope_to_degrees(rows: &mut [f64], mean_row: &mut [f64], slope: SlopeUnit) {
    if slope == SlopeUnit::Degrees || mean_row.is_empty() {
        return;
    }
    for r in rows.chunks_exact_mut(mean_row.len()) {
        r[0] = slope.to_degrees(r[0]);
    }
    mean_row[0] = slope.to_degrees(mean_row[0]);
}

/// How `table`'s slope column is read: its [`StatsTable::slope_unit`], an error for a unit
/// that is neither degrees nor percent grade.
fn table_slope_unit(table: &StatsTable) -> Result<SlopeUnit> {
    Ok(table.slope_unit()?.unwrap_or(SlopeUnit::Degrees))
}

/// Whether `n_mcs` samples of `dim` inputs fit the memory budget: rows, means, sds and the
/// model's scratch, on each of the threads that may run combinations at once (checked by
/// every SMR estimate; front ends call it before they create output directories).
pub fn check_sample_budget(n_mcs: usize, dim: usize) -> Result<()> {
    ormp_core::budget::check(
        format!("{n_mcs} Monte Carlo samples of {dim} inputs"),
        ormp_core::budget::bytes_for::<f64>(&[n_mcs, dim + 4, rayon::current_num_threads()]),
    )?;
    Ok(())
}

/// SMR of one ID combination (stream of the module docs). The slope samples are read in
/// the table's slope unit ([`StatsTable::slope_unit`]: degrees, or percent grade turned
/// into degrees sample by sample).
pub fn smr_for_ids<M: SpeedModel + ?Sized>(
    model: &M,
    table: &StatsTable,
    slope_id: i32,
    soil_id: i32,
    opts: &SmrOptions,
) -> Result<SmrCell> {
    smr_for_ids_valid(model, table, slope_id, soil_id, &opts.check()?)
}

/// [`smr_for_ids`] with checked options (what the map builders call per combination).
pub(crate) fn smr_for_ids_valid<M: SpeedModel + ?Sized>(
    model: &M,
    table: &StatsTable,
    slope_id: i32,
    soil_id: i32,
    opts: &ValidSmrOptions,
) -> Result<SmrCell> {
    let m = id_marginals(table, slope_id, soil_id)?;
    let unit = table_slope_unit(table)?;
    let rng = combo_streams(opts.options().seed).stream2(slope_id, soil_id);
    let (rows, mean_row) = draw_inputs(model, &m, unit, opts, rng)?;
    smr_of_rows(model, &rows, &mean_row, opts)
}

/// The raw input rows (`opts.n_mcs x 7`, model input order, slope in degrees) that
/// [`smr_for_ids`] draws for one ID combination: the SMR samples of Eq. 4.8, e.g. to use as
/// an AK-MCS population that refines a surrogate exactly where a map's SMR is decided.
pub fn combo_samples(
    table: &StatsTable,
    slope_id: i32,
    soil_id: i32,
    opts: &SmrOptions,
) -> Result<Vec<f64>> {
    let opts = opts.check()?;
    let o = opts.options();
    let m = id_marginals(table, slope_id, soil_id)?;
    let mut rows = draw_rows(
        &m,
        combo_streams(o.seed).stream2(slope_id, soil_id),
        o.n_mcs,
    );
    let mut mean_row: Vec<f64> = m.iter().map(marginal_mean).collect();
    slope_to_degrees(&mut rows, &mut mean_row, table_slope_unit(table)?);
    Ok(rows)
}
