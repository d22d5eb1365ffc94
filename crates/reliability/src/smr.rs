//! State mobility reliability (SMR, Eq. 4.6) by Monte Carlo over a speed model (Eq. 4.8),
//! SMR and mean-speed maps (Fig. 4.17), GO/NO-GO maps (Eqs. 4.15-4.16, Fig. 4.18) and the
//! worst-case-slope variant from a height map (Eqs. 5.33-5.36).
//!
//! *Inputs.* A speed model maps the seven Table 4.2 inputs
//! `[slope_deg, k_phi, k_c, n, c, phi_deg, K]` to the maximum attainable speed `V` (m/s): a
//! fitted surrogate ([`GpSpeedModel`]) or the simulator itself ([`SimSpeedModel`]). The
//! random inputs of a cell are independent normals from a statistics table (Table 4.3: one
//! slope ID map, one soil ID map).
//!
//! *Sharing.* SMR depends on a cell only through its slope and soil IDs, so a map is
//! evaluated once per ID combination present and the values are scattered to the cells
//! (exact, not an approximation). With a continuous slope map (e.g. the maximum slope of a
//! height map) every cell is its own combination.
//!
//! *Seeds.* Combination `(slope_id, soil_id)` draws from stream `(slope_id, soil_id)` of the
//! seed's `smr-combo` domain (`ormp_core::streams`), so its samples do not depend on which
//! other IDs the map holds or on the thread count. Per-cell maps use common random numbers:
//! every cell of a soil ID uses the same soil samples (stream `soil_id` of `smr-soil`).
//!
//! *Extrapolation.* A surrogate is trusted only inside its training range; every estimate
//! counts the samples that fall outside it ([`SmrCell::extrapolated`]).

use mobility_sim::Simulator;
use ormp_core::normal::cdf as norm_cdf;
use ormp_core::schema::InputSchema;
use ormp_core::streams::{DomainStreams, Streams, domains};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use surrogate_gp::{Marginal, Surrogate};
use terrain_field::Grid;
use terrain_field::tables::StatsTable;

use crate::error::{ReliabilityError, Result};
use crate::mc::Estimate;
use crate::population::draw_chunk_rng;

/// Names of the speed-model inputs, in order (those of the simulator).
pub const SPEED_INPUTS: [&str; 7] = mobility_sim::inputs::TABLE_4_2_INPUTS;

/// A model of the maximum attainable speed at rows of Table 4.2 inputs.
pub trait SpeedModel: Sync {
    /// Length of an input row (7 for the Table 4.2 inputs).
    fn dim(&self) -> usize;

    /// Means (and, if asked, standard deviations) of `V` at the rows of `x` (row-major).
    /// A deterministic model has standard deviation 0.
    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()>;

    /// How many rows of `x` lie outside the model's validity range (a surrogate's training
    /// range); 0 for a physics model.
    fn outside(&self, x: &[f64]) -> usize {
        let _ = x;
        0
    }
}

/// A speed surrogate file ([`Surrogate`]) as a speed model of raw Table 4.2 inputs: the
/// file's own scales are applied, its offset added, and its inputs checked against the
/// schema by name when it is built.
#[derive(Debug, Clone)]
pub struct GpSpeedModel {
    surrogate: Surrogate,
}

impl GpSpeedModel {
    /// A model of `surrogate`, refused unless its inputs are `schema`'s, in order, and its
    /// target is a speed (unit `m/s`, or no unit recorded).
    pub fn new(surrogate: Surrogate, schema: &InputSchema) -> Result<Self> {
        surrogate.expect_inputs("speed surrogate", &schema.names())?;
        let unit = &surrogate.target().unit;
        if !unit.is_empty() && unit != mobility_sim::inputs::MAX_SPEED_UNIT {
            return Err(ReliabilityError::invalid(
                "surrogate target",
                format!("`{}` in {unit}", surrogate.target().name),
                "a speed model predicts a speed in m/s",
            ));
        }
        Ok(GpSpeedModel { surrogate })
    }

    /// The surrogate.
    pub fn surrogate(&self) -> &Surrogate {
        &self.surrogate
    }
}

impl SpeedModel for GpSpeedModel {
    fn dim(&self) -> usize {
        self.surrogate.dim()
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        match std {
            Some(s) => {
                self.surrogate.predict_into(x, mean, Some(&mut *s))?;
                for v in s.iter_mut() {
                    *v = v.max(0.0).sqrt();
                }
            }
            None => self.surrogate.predict_into(x, mean, None)?,
        }
        Ok(())
    }

    fn outside(&self, x: &[f64]) -> usize {
        self.surrogate.outside_training(x).rows
    }
}

/// The simulator as a speed model (output `output` of every row; standard deviation 0).
pub struct SimSpeedModel<'a, S: Simulator + ?Sized> {
    sim: &'a S,
    output: usize,
}

impl<'a, S: Simulator + ?Sized> SimSpeedModel<'a, S> {
    /// Output `output` of `sim` as the speed.
    pub fn new(sim: &'a S, output: usize) -> Result<Self> {
        if output >= sim.n_outputs() {
            return Err(ReliabilityError::invalid(
                "output",
                output,
                "not a simulator output",
            ));
        }
        Ok(SimSpeedModel { sim, output })
    }
}

impl<S: Simulator + ?Sized> SpeedModel for SimSpeedModel<'_, S> {
    fn dim(&self) -> usize {
        self.sim.n_inputs()
    }

    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        let d = self.dim().max(1);
        let n_out = self.sim.n_outputs().max(1);
        let ys = self.sim.eval_batch(x)?;
        for ((m, y), row) in mean.iter_mut().zip(ys.chunks(n_out)).zip(x.chunks(d)) {
            let v = y.get(self.output).copied().unwrap_or(f64::NAN);
            *m = crate::limit_state::checked("simulator speed", v, row)?;
        }
        if let Some(s) = std {
            s.iter_mut().for_each(|v| *v = 0.0);
        }
        Ok(())
    }
}

/// How a speed sample counts towards SMR.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SmrMode {
    /// The indicator `I(mu >= e)` of the model's mean (Eq. 4.8 with the surrogate in place
    /// of the simulator).
    Mean,
    /// `Pr{V >= e} = Phi((mu - e) / sigma)` under the surrogate's predictive normal (Eq.
    /// 4.11), averaged over the samples: SMR that also carries the surrogate's own
    /// uncertainty (the indicator where `sigma = 0`).
    Predictive,
}

/// Options of the SMR estimators.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmrOptions {
    /// Mobility threshold `e` (m/s): mobile when `V >= e` (Sec. 4.3.2 uses 2 m/s).
    pub threshold: f64,
    /// Monte Carlo samples per ID combination or cell (`N_MCS` of Eq. 4.8; 10^4 in Sec.
    /// 4.3.2).
    pub n_mcs: usize,
    /// Seed (see the module docs).
    pub seed: u64,
    /// Indicator of the mean, or predictive probability.
    pub mode: SmrMode,
}

impl Default for SmrOptions {
    fn default() -> Self {
        SmrOptions {
            threshold: 2.0,
            n_mcs: 10_000,
            seed: 0,
            mode: SmrMode::Mean,
        }
    }
}

impl SmrOptions {
    /// Checks the options (finite threshold, at least one sample).
    pub fn check(&self) -> Result<()> {
        if !self.threshold.is_finite() {
            return Err(ReliabilityError::invalid(
                "threshold",
                self.threshold,
                "must be finite",
            ));
        }
        if self.n_mcs == 0 {
            return Err(ReliabilityError::invalid(
                "n_mcs",
                0,
                "needs at least one sample",
            ));
        }
        Ok(())
    }
}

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
}

/// Draws `n` rows from `marginals` on `rng`, as one chunk sequence.
fn draw_rows(marginals: &[Marginal], mut rng: rand_chacha::ChaCha8Rng, n: usize) -> Vec<f64> {
    draw_chunk_rng(marginals, &mut rng, n)
}

/// The streams of the SMR samples of ID combinations.
fn combo_streams(seed: u64) -> DomainStreams {
    Streams::new(seed).domain(domains::SMR_COMBO)
}

/// SMR of one combination from rows already drawn.
fn smr_of_rows<M: SpeedModel + ?Sized>(
    model: &M,
    rows: &[f64],
    mean_row: &[f64],
    opts: &SmrOptions,
) -> Result<SmrCell> {
    let n = rows.len() / model.dim();
    let mut mu = vec![0.0; n];
    let mut sd = vec![0.0; n];
    let e = opts.threshold;
    let p = match opts.mode {
        SmrMode::Mean => {
            model.predict(rows, &mut mu, None)?;
            mu.iter().filter(|v| **v >= e).count() as f64
        }
        SmrMode::Predictive => {
            model.predict(rows, &mut mu, Some(&mut sd))?;
            mu.iter()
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
                .sum::<f64>()
        }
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
    opts.check()?;
    crate::population::check_marginals(marginals)?;
    if marginals.len() != model.dim() {
        return Err(ReliabilityError::DimensionMismatch {
            what: "marginals vs speed-model inputs",
            expected: model.dim(),
            got: marginals.len(),
        });
    }
    let rows = draw_rows(marginals, rng, opts.n_mcs);
    let mean_row: Vec<f64> = marginals.iter().map(marginal_mean).collect();
    smr_of_rows(model, &rows, &mean_row, opts)
}

fn marginal_mean(m: &Marginal) -> f64 {
    match *m {
        Marginal::Normal { mean, .. } => mean,
        Marginal::Uniform { lower, upper } => 0.5 * (lower + upper),
        Marginal::LogUniform { lower, upper } => (upper - lower) / (upper / lower).ln(),
    }
}

/// The seven input marginals of a cell with slope ID `slope_id` and soil ID `soil_id` in a
/// Table 4.3-shaped statistics table (normals; model input order). Error naming the ID or
/// parameter that is missing.
pub fn id_marginals(table: &StatsTable, slope_id: i32, soil_id: i32) -> Result<Vec<Marginal>> {
    let slope = table.slope.as_ref().ok_or(ReliabilityError::invalid(
        "table",
        &table.table,
        "has no slope statistics (use a continuous slope map instead)",
    ))?;
    let s = slope
        .stat(slope_id, "slope")
        .ok_or(ReliabilityError::InvalidParameter {
            name: "slope_id",
            value: slope_id.to_string(),
            reason: "not in the table's slope IDs",
        })?;
    let mut m = vec![Marginal::Normal {
        mean: s.mean,
        std: s.std,
    }];
    m.extend(soil_marginals(table, soil_id)?);
    Ok(m)
}

/// The six soil marginals `[k_phi, k_c, n, c, phi, K]` of soil ID `soil_id`.
pub fn soil_marginals(table: &StatsTable, soil_id: i32) -> Result<Vec<Marginal>> {
    if table.soil.id(soil_id).is_none() {
        return Err(ReliabilityError::InvalidParameter {
            name: "soil_id",
            value: soil_id.to_string(),
            reason: "not in the table's soil IDs",
        });
    }
    SPEED_INPUTS[1..]
        .iter()
        .map(|name| {
            let st = table
                .soil
                .stat(soil_id, name)
                .ok_or(ReliabilityError::InvalidParameter {
                    name: "soil parameter",
                    value: (*name).to_string(),
                    reason: "missing from the table's soil statistics",
                })?;
            let m = normal_or_fixed(st.mean, st.std);
            m.check()?;
            Ok(m)
        })
        .collect()
}

/// A normal marginal; a zero standard deviation (a known value) becomes a vanishingly
/// narrow normal so that the marginal stays valid.
fn normal_or_fixed(mean: f64, std: f64) -> Marginal {
    let std = if std == 0.0 {
        mean.abs().max(1.0) * 1e-300
    } else {
        std
    };
    Marginal::Normal { mean, std }
}

/// SMR of one ID combination (stream of the module docs).
pub fn smr_for_ids<M: SpeedModel + ?Sized>(
    model: &M,
    table: &StatsTable,
    slope_id: i32,
    soil_id: i32,
    opts: &SmrOptions,
) -> Result<SmrCell> {
    let m = id_marginals(table, slope_id, soil_id)?;
    smr_point(
        model,
        &m,
        opts,
        combo_streams(opts.seed).stream2(slope_id, soil_id),
    )
}

/// The raw input rows (`opts.n_mcs x 7`, model input order) that [`smr_for_ids`] draws
/// for one ID combination: the SMR samples of Eq. 4.8, e.g. to use as an AK-MCS population
/// that refines a surrogate exactly where a map's SMR is decided.
pub fn combo_samples(
    table: &StatsTable,
    slope_id: i32,
    soil_id: i32,
    opts: &SmrOptions,
) -> Result<Vec<f64>> {
    opts.check()?;
    let m = id_marginals(table, slope_id, soil_id)?;
    Ok(draw_rows(
        &m,
        combo_streams(opts.seed).stream2(slope_id, soil_id),
        opts.n_mcs,
    ))
}

/// Maps of one SMR analysis; NODATA (the grids' `nodata`) where a cell has none.
#[derive(Debug, Clone, PartialEq)]
pub struct SmrMaps {
    /// SMR per cell (Fig. 4.17b).
    pub smr: Grid<f64>,
    /// Speed at the mean inputs (Fig. 4.17a).
    pub speed_at_mean: Grid<f64>,
    /// Expected speed `E[V]`.
    pub expected_speed: Grid<f64>,
    /// Per ID combination (slope ID, soil ID, number of cells, result), sorted by IDs;
    /// empty for per-cell maps.
    pub combos: Vec<(i32, i32, usize, SmrCell)>,
}

/// SMR maps of a slope-ID map and a soil-ID map with a Table 4.3-shaped table, one Monte
/// Carlo estimate per ID combination present. Cells whose slope or soil ID equals the
/// grid's NODATA value get NODATA; any other ID missing from the table is an error.
pub fn smr_map_by_id<M: SpeedModel + ?Sized>(
    model: &M,
    slope_ids: &Grid<i32>,
    soil_ids: &Grid<i32>,
    table: &StatsTable,
    opts: &SmrOptions,
) -> Result<SmrMaps> {
    opts.check()?;
    if !slope_ids.same_layout(soil_ids) {
        return Err(ReliabilityError::invalid(
            "soil_ids",
            format!("{} x {}", soil_ids.ncols(), soil_ids.nrows()),
            "must have the slope-ID map's size and georeference",
        ));
    }
    let nodata = slope_ids.geo().nodata;
    let is_nd = |v: i32| v as f64 == nodata;
    let mut keys: Vec<(i32, i32)> = slope_ids
        .data()
        .iter()
        .zip(soil_ids.data())
        .filter(|(a, b)| !is_nd(**a) && !is_nd(**b))
        .map(|(a, b)| (*a, *b))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    let cells: Vec<Result<SmrCell>> = keys
        .par_iter()
        .map(|&(s, g)| smr_for_ids(model, table, s, g, opts))
        .collect();
    let mut combos = Vec::with_capacity(keys.len());
    for (&(s, g), c) in keys.iter().zip(cells) {
        combos.push((s, g, 0usize, c?));
    }
    let mut smr = vec![nodata; slope_ids.len()];
    let mut v_mean = vec![nodata; slope_ids.len()];
    let mut v_exp = vec![nodata; slope_ids.len()];
    for (i, (a, b)) in slope_ids.data().iter().zip(soil_ids.data()).enumerate() {
        if is_nd(*a) || is_nd(*b) {
            continue;
        }
        // keys are sorted and contain (a, b).
        if let Ok(k) = keys.binary_search(&(*a, *b)) {
            let c = &mut combos[k];
            c.2 += 1;
            smr[i] = c.3.smr;
            v_mean[i] = c.3.speed_at_mean;
            v_exp[i] = c.3.expected_speed;
        }
    }
    Ok(SmrMaps {
        smr: slope_ids.with_data(smr)?,
        speed_at_mean: slope_ids.with_data(v_mean)?,
        expected_speed: slope_ids.with_data(v_exp)?,
        combos,
    })
}

/// SMR maps with a deterministic slope per cell (`slope_deg`, e.g. the maximum slope of a
/// height map) and random soil by soil ID: `n_mcs` soil samples per soil ID shared by all
/// its cells (common random numbers), the model evaluated per cell. NODATA where either
/// map has none.
pub fn smr_map_with_slope<M: SpeedModel + ?Sized>(
    model: &M,
    slope_deg: &Grid<f64>,
    soil_ids: &Grid<i32>,
    table: &StatsTable,
    opts: &SmrOptions,
) -> Result<SmrMaps> {
    opts.check()?;
    if !slope_deg.same_layout(soil_ids) {
        return Err(ReliabilityError::invalid(
            "soil_ids",
            format!("{} x {}", soil_ids.ncols(), soil_ids.nrows()),
            "must have the slope map's size and georeference",
        ));
    }
    let nodata = slope_deg.geo().nodata;
    let mut soil_list: Vec<i32> = soil_ids
        .data()
        .iter()
        .copied()
        .filter(|v| *v as f64 != nodata)
        .collect();
    soil_list.sort_unstable();
    soil_list.dedup();
    let mut samples = Vec::with_capacity(soil_list.len());
    for &id in &soil_list {
        let m = soil_marginals(table, id)?;
        let rng = Streams::new(opts.seed)
            .domain(domains::SMR_SOIL)
            .stream(id as u32 as u64);
        let rows = draw_rows(&m, rng, opts.n_mcs);
        let mean_row: Vec<f64> = m.iter().map(marginal_mean).collect();
        samples.push((rows, mean_row));
    }
    let d = model.dim();
    let cells: Vec<Result<Option<SmrCell>>> = (0..slope_deg.len())
        .into_par_iter()
        .map(|i| {
            let s = slope_deg.data()[i];
            let id = soil_ids.data()[i];
            if slope_deg.is_nodata(s) || id as f64 == nodata || !s.is_finite() {
                return Ok(None);
            }
            let k = soil_list.binary_search(&id).map_err(|_| {
                ReliabilityError::invalid("soil_id", id, "not in the map's soil list")
            })?;
            let (rows, mean_row) = &samples[k];
            let mut x = Vec::with_capacity(opts.n_mcs * d);
            for r in rows.chunks(d - 1) {
                x.push(s);
                x.extend_from_slice(r);
            }
            let mut xm = vec![s];
            xm.extend_from_slice(mean_row);
            smr_of_rows(model, &x, &xm, opts).map(Some)
        })
        .collect();
    let mut smr = vec![nodata; slope_deg.len()];
    let mut v_mean = vec![nodata; slope_deg.len()];
    let mut v_exp = vec![nodata; slope_deg.len()];
    for (i, c) in cells.into_iter().enumerate() {
        if let Some(c) = c? {
            smr[i] = c.smr;
            v_mean[i] = c.speed_at_mean;
            v_exp[i] = c.expected_speed;
        }
    }
    Ok(SmrMaps {
        smr: slope_deg.with_data(smr)?,
        speed_at_mean: slope_deg.with_data(v_mean)?,
        expected_speed: slope_deg.with_data(v_exp)?,
        combos: Vec::new(),
    })
}

/// The worst-case-slope SMR map of Sec. 5.2.4.2: the slope of every cell is its maximum
/// slope over all headings, `s_max` of Eq. 5.33, computed from the height map; then
/// [`smr_map_with_slope`] (Eq. 5.36 with `Omega` one cell).
pub fn worst_case_smr_map<M: SpeedModel + ?Sized>(
    model: &M,
    height: &Grid<f64>,
    soil_ids: &Grid<i32>,
    table: &StatsTable,
    opts: &SmrOptions,
) -> Result<SmrMaps> {
    let s_max = terrain_field::slope::max_slope(height);
    smr_map_with_slope(model, &s_max, soil_ids, table, opts)
}

/// Cell values of a GO/NO-GO map.
pub const GO: u8 = 1;
/// See [`GO`].
pub const NO_GO: u8 = 0;
/// A cell without data in a GO/NO-GO map.
pub const NO_DATA: u8 = 255;

/// The GO/NO-GO map at reliability target `r_t` (Eqs. 4.15-4.16, 5.34-5.35): [`GO`] where
/// `SMR >= r_t`, [`NO_GO`] where below, [`NO_DATA`] where the SMR map has none.
pub fn go_no_go(smr: &Grid<f64>, r_t: f64) -> Result<Grid<u8>> {
    if !(0.0..=1.0).contains(&r_t) {
        return Err(ReliabilityError::invalid("r_t", r_t, "must be in [0, 1]"));
    }
    Ok(smr.map(|&v| {
        if smr.is_nodata(v) || v.is_nan() {
            NO_DATA
        } else if v >= r_t {
            GO
        } else {
            NO_GO
        }
    }))
}
