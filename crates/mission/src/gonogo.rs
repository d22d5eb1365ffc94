//! The SMR and GO/NO-GO maps of a mission over map-wide samples (Eqs. 5.33-5.36): a cell's
//! SMR is the share of the samples whose maximum attainable speed at the cell's centre, on
//! the steepest grade of that sample's heights there, reaches `v_e`; the cell is GO when its
//! SMR reaches `R_v`.
//!
//! The grade is the magnitude of the gradient by central differences over `slope_step`
//! along x and y of each sample's heights. The border ring is NO-GO (a grade needs heights
//! on both sides of a point), and so is every cell without soil (NODATA, water). Rows of
//! cells are read in one batch each ([`MapSamples::load_batch`]) and run in parallel; the
//! maps do not depend on the thread count.

use planners::GoMap;
use rayon::prelude::*;
use reliability::mmr::MapSamples;
use reliability::smr::model::SpeedModel;
use terrain_field::{GeoRef, Grid};

use crate::error::{MissionError, Result};

/// NODATA of the SMR raster (cells without soil or on the border).
pub const SMR_NODATA: f64 = -9999.0;

/// Settings of [`smr_gonogo`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoNoGoOptions {
    /// Cell of the maps (m).
    pub cell: f64,
    /// Base of the central differences (m).
    pub slope_step: f64,
    /// Speed threshold `v_e` (m/s).
    pub threshold: f64,
    /// `R_v`: the SMR a GO cell needs.
    pub target: f64,
}

/// The SMR raster (NODATA where no soil, and on the border) and the GO/NO-GO map.
#[derive(Debug, Clone)]
pub struct SmrGoNoGo {
    /// Share of the samples mobile at each cell.
    pub smr: Grid<f64>,
    /// GO where `smr >= R_v`.
    pub gonogo: GoMap,
}

/// Builds both maps over the soil map's extent (module docs).
pub fn smr_gonogo(ms: &MapSamples, model: &dyn SpeedModel, o: &GoNoGoOptions) -> Result<SmrGoNoGo> {
    if !(o.cell > 0.0 && o.slope_step > 0.0) {
        return Err(MissionError::invalid(
            "gonogo cell / slope step",
            format!("{} / {}", o.cell, o.slope_step),
            "must be positive",
        ));
    }
    let [x0, y0, x1, y1] = ms.soil_ids().extent();
    let (nc, nr) = (
        ((x1 - x0) / o.cell).floor() as usize,
        ((y1 - y0) / o.cell).floor() as usize,
    );
    if nc < 3 || nr < 3 {
        return Err(MissionError::invalid(
            "planner.gonogo_cell",
            o.cell,
            format!(
                "gives a {nc} x {nr} GO/NO-GO map of a {} m x {} m map; take a smaller cell",
                x1 - x0,
                y1 - y0
            ),
        ));
    }
    let rows: Vec<Vec<f64>> = (0..nr)
        .into_par_iter()
        .map(|r| smr_row(ms, model, o, r, [nc, nr]))
        .collect::<Result<_>>()?;
    let geo = GeoRef {
        xll: x0,
        yll: y0,
        cellsize: o.cell,
        nodata: SMR_NODATA,
    };
    SmrGoNoGo::from_smr(Grid::from_vec(nc, nr, geo, rows.concat())?, o.target)
}

/// Row `r`'s SMR values.
fn smr_row(
    ms: &MapSamples,
    model: &dyn SpeedModel,
    o: &GoNoGoOptions,
    r: usize,
    [nc, nr]: [usize; 2],
) -> Result<Vec<f64>> {
    let [x0, y0, ..] = ms.soil_ids().extent();
    let h = 0.5 * o.slope_step;
    let mut out = vec![SMR_NODATA; nc];
    if r == 0 || r + 1 == nr {
        return Ok(out);
    }
    // Interior cells with soil; per cell its centre, then east, west, north, south.
    let mut cells = Vec::new();
    let mut pts = Vec::new();
    for c in 1..nc - 1 {
        let p = [
            x0 + (c as f64 + 0.5) * o.cell,
            y0 + (r as f64 + 0.5) * o.cell,
        ];
        if let Some(id) = ms.soil_at(p) {
            cells.push((c, id));
            pts.extend([
                p,
                [p[0] + h, p[1]],
                [p[0] - h, p[1]],
                [p[0], p[1] + h],
                [p[0], p[1] - h],
            ]);
        }
    }
    if cells.is_empty() {
        return Ok(out);
    }
    let n = ms.samples();
    let mut t = ms.batch_terms();
    ms.load_batch(&pts, &mut t);
    let mut hs = vec![0.0; pts.len() * n];
    ms.heights_batch(&t, &mut hs)?;
    let dim = model.dim();
    let mut rows = vec![0.0; cells.len() * n * dim];
    let at = |j: usize, s: usize| hs[j * n + s];
    for i in 0..cells.len() {
        let b = 5 * i;
        for s in 0..n {
            let gx = (at(b + 1, s) - at(b + 2, s)) / o.slope_step;
            let gy = (at(b + 3, s) - at(b + 4, s)) / o.slope_step;
            rows[(i * n + s) * dim] = gx.hypot(gy).atan().to_degrees();
        }
    }
    let mut ids: Vec<i32> = cells.iter().map(|c| c.1).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut vals = Vec::new();
    for id in ids {
        let is: Vec<usize> = (0..cells.len()).filter(|&i| cells[i].1 == id).collect();
        let which: Vec<usize> = is.iter().map(|&i| 5 * i).collect();
        vals.resize(which.len() * n, 0.0);
        for k in 0..dim - 1 {
            ms.soil_values_batch(id, k, &t, &which, &mut vals)?;
            for (w, &i) in is.iter().enumerate() {
                for s in 0..n {
                    rows[(i * n + s) * dim + 1 + k] = vals[w * n + s];
                }
            }
        }
    }
    let mut mean = vec![0.0; cells.len() * n];
    model.predict(&rows, &mut mean, None)?;
    for (i, &(c, _)) in cells.iter().enumerate() {
        let mobile = mean[i * n..(i + 1) * n]
            .iter()
            .filter(|&&m| m >= o.threshold)
            .count();
        out[c] = mobile as f64 / n as f64;
    }
    Ok(out)
}

impl SmrGoNoGo {
    /// The GO/NO-GO map of an SMR raster at target `R_v` (as [`smr_gonogo`] makes it).
    pub fn from_smr(smr: Grid<f64>, target: f64) -> Result<SmrGoNoGo> {
        let go: Vec<bool> = smr
            .data()
            .iter()
            .map(|&v| v != SMR_NODATA && v >= target)
            .collect();
        let gonogo = GoMap::from_mask(smr.ncols(), smr.nrows(), *smr.geo(), go)?;
        Ok(SmrGoNoGo { smr, gonogo })
    }
}

/// Every cell of the maps with an SMR (soil, off the border ring) as GO: the workspace of
/// MC-RRT*, which checks reliability along its paths without the GO/NO-GO check.
pub fn passable_map(maps: &SmrGoNoGo) -> Result<GoMap> {
    let s = &maps.smr;
    let mask = s.data().iter().map(|&v| v != SMR_NODATA).collect();
    Ok(GoMap::from_mask(s.ncols(), s.nrows(), *s.geo(), mask)?)
}

/// The GO cells connected (8-neighbours) to the cell of `p`; empty when that cell is NO-GO
/// or off the map.
pub fn go_region(map: &GoMap, p: [f64; 2]) -> Vec<bool> {
    let (nc, nr) = (map.ncols(), map.nrows());
    let mut seen = vec![false; nc * nr];
    let Some((c, r)) = map.cell_of(p) else {
        return seen;
    };
    if !map.is_go(c as i64, r as i64) {
        return seen;
    }
    let mut stack = vec![(c, r)];
    seen[r * nc + c] = true;
    while let Some((c, r)) = stack.pop() {
        for dr in -1i64..=1 {
            for dc in -1i64..=1 {
                let (cc, rr) = (c as i64 + dc, r as i64 + dr);
                if map.is_go(cc, rr) && !seen[rr as usize * nc + cc as usize] {
                    seen[rr as usize * nc + cc as usize] = true;
                    stack.push((cc as usize, rr as usize));
                }
            }
        }
    }
    seen
}
