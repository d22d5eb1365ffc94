//! SMR maps (Fig. 4.17): by slope-ID and soil-ID combination, with a deterministic slope per
//! cell, and the worst-case-slope map of a height field (Eqs. 5.33-5.36).

use ormp_core::streams::{Streams, domains};
use rayon::prelude::*;
use terrain_field::Grid;
use terrain_field::tables::StatsTable;

use super::estimate::{SmrCell, draw_rows, smr_for_ids_valid, smr_of_rows};
use super::marginals::{marginal_mean, soil_marginals};
use super::model::SpeedModel;
use super::options::{SmrOptions, ValidSmrOptions};
use crate::error::{ReliabilityError, Result};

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
    let opts = opts.check()?;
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
        .map(|&(s, g)| smr_for_ids_valid(model, table, s, g, &opts))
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
    smr_map_with_slope_valid(model, slope_deg, soil_ids, table, &opts.check()?)
}

/// [`smr_map_with_slope`] with checked options.
fn smr_map_with_slope_valid<M: SpeedModel + ?Sized>(
    model: &M,
    slope_deg: &Grid<f64>,
    soil_ids: &Grid<i32>,
    table: &StatsTable,
    opts: &ValidSmrOptions,
) -> Result<SmrMaps> {
    let o = opts.options();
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
        let rng = Streams::new(o.seed)
            .domain(domains::SMR_SOIL)
            .stream(id as u32 as u64);
        let rows = draw_rows(&m, rng, o.n_mcs);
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
            let mut x = Vec::with_capacity(o.n_mcs * d);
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
    let opts = opts.check()?;
    let s_max = terrain_field::slope::max_slope(height);
    smr_map_with_slope_valid(model, &s_max, soil_ids, table, &opts)
}
