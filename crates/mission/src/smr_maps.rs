//! SMR maps and their nested GO/NO-GO sets as one job: the slope source (ID map, slope map,
//! or the worst-case slope of a height map), the soil-ID map, the statistics table, the SMR
//! options and the reliability targets, checked once ([`SmrMapJob::check`]) and run with any
//! speed model ([`run_smr_maps`]). `ormp smr-map` and `cargo xtask case-study ch4` both call
//! it.
//!
//! *Slope reading.* With a slope-ID map the slope samples are read in the table's slope unit
//! (`terrain_field::tables::SlopeUnit`): degrees, or percent grade turned into degrees
//! sample by sample. Table 4.3 prints degrees, a reading under which no HMMWV climbs its
//! slope IDs 1-5; `StatsTable::with_slope_unit(SlopeUnit::PercentGrade)` gives the
//! percent-grade reading of the Ch. 4 planning cases (`DESIGN.md`, "Known slips").

use reliability::smr::{
    GO, NO_GO, SmrMaps, SmrOptions, SpeedModel, go_no_go, smr_map_by_id, smr_map_with_slope,
    worst_case_smr_map,
};
use serde::Serialize;
use terrain_field::Grid;
use terrain_field::tables::StatsTable;

use crate::error::{MissionError, Result};

/// Where a cell's slope comes from.
#[derive(Debug, Clone)]
pub enum SlopeInput {
    /// A slope-ID map (IDs of the table's slope statistics, Table 4.3, read in the table's
    /// slope unit).
    Ids(Grid<i32>),
    /// A deterministic slope per cell (degrees).
    Degrees(Grid<f64>),
    /// A height map (m): each cell's worst-case slope over all headings (Eqs. 5.33-5.36).
    WorstCaseOfHeight(Grid<f64>),
}

impl SlopeInput {
    fn layout_of(&self) -> (usize, usize, &terrain_field::GeoRef) {
        match self {
            SlopeInput::Ids(g) => (g.ncols(), g.nrows(), g.geo()),
            SlopeInput::Degrees(g) | SlopeInput::WorstCaseOfHeight(g) => {
                (g.ncols(), g.nrows(), g.geo())
            }
        }
    }
}

/// One SMR-map job (unchecked).
#[derive(Debug, Clone)]
pub struct SmrMapJob {
    /// The slope source.
    pub slope: SlopeInput,
    /// Soil IDs, same size and georeference as the slope source.
    pub soil_ids: Grid<i32>,
    /// Slope and soil statistics (Table 4.3-shaped); with [`SlopeInput::Ids`] its slope unit
    /// says how the slope statistics are read (`StatsTable::slope_unit`).
    pub table: StatsTable,
    /// Threshold, samples, seed, mode.
    pub options: SmrOptions,
    /// Reliability targets `R_t` of the GO/NO-GO maps (Eqs. 4.15-4.16), each in `[0, 1]`.
    pub targets: Vec<f64>,
}

/// A checked [`SmrMapJob`]: maps that match, valid options, distinct targets in `[0, 1]`
/// (kept in the caller's order).
#[derive(Debug, Clone)]
pub struct ValidSmrMapJob(SmrMapJob);

impl ValidSmrMapJob {
    /// The job.
    pub fn job(&self) -> &SmrMapJob {
        &self.0
    }
}

impl SmrMapJob {
    /// Checks the job (with a slope-ID map, also that the table's slope unit is one SMR
    /// reads).
    pub fn check(self) -> Result<ValidSmrMapJob> {
        self.options.check()?;
        if matches!(self.slope, SlopeInput::Ids(_)) {
            self.table.slope_unit()?;
        }
        if self.targets.is_empty() {
            return Err(MissionError::invalid(
                "targets",
                "[]",
                "give at least one reliability target",
            ));
        }
        for (k, &t) in self.targets.iter().enumerate() {
            if !(0.0..=1.0).contains(&t) {
                return Err(MissionError::invalid("targets", t, "must be in [0, 1]"));
            }
            if self.targets[..k].contains(&t) {
                return Err(MissionError::invalid("targets", t, "appears twice"));
            }
        }
        let (nc, nr, geo) = self.slope.layout_of();
        let s = &self.soil_ids;
        if (nc, nr) != (s.ncols(), s.nrows()) {
            return Err(MissionError::Layout {
                a: "the slope map".into(),
                b: "the soil-ID map".into(),
                detail: format!(
                    "{} x {} cells vs {nc} x {nr} (ncols x nrows)",
                    s.ncols(),
                    s.nrows()
                ),
            });
        }
        if geo != s.geo() {
            let g = s.geo();
            return Err(MissionError::Layout {
                a: "the slope map".into(),
                b: "the soil-ID map".into(),
                detail: format!(
                    "georeference (xll, yll, cellsize, NODATA) ({}, {}, {}, {}) vs ({}, {}, {}, {})",
                    g.xll, g.yll, g.cellsize, g.nodata, geo.xll, geo.yll, geo.cellsize, geo.nodata
                ),
            });
        }
        Ok(ValidSmrMapJob(self))
    }
}

/// One GO/NO-GO map.
#[derive(Debug, Clone, PartialEq)]
pub struct GoNoGoMap {
    /// Its reliability target.
    pub r_t: f64,
    /// [`GO`], [`NO_GO`] or `reliability::smr::NO_DATA` per cell.
    pub grid: Grid<u8>,
    /// Cells that are GO.
    pub go_cells: usize,
    /// Cells that are NO-GO.
    pub no_go_cells: usize,
}

/// Counts of one GO/NO-GO map, for reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GoCounts {
    /// The reliability target.
    pub r_t: f64,
    /// GO cells.
    pub go_cells: usize,
    /// NO-GO cells.
    pub no_go_cells: usize,
}

impl GoNoGoMap {
    /// The counts.
    pub fn counts(&self) -> GoCounts {
        GoCounts {
            r_t: self.r_t,
            go_cells: self.go_cells,
            no_go_cells: self.no_go_cells,
        }
    }
}

/// What an SMR-map job produces.
#[derive(Debug, Clone)]
pub struct SmrMapProduct {
    /// SMR, speed at the mean inputs, expected speed, per-combination results.
    pub maps: SmrMaps,
    /// One GO/NO-GO map per target, in the job's order; nested (checked).
    pub go_maps: Vec<GoNoGoMap>,
}

impl SmrMapProduct {
    /// Cells with an SMR value.
    pub fn data_cells(&self) -> usize {
        let g = &self.maps.smr;
        g.data().iter().filter(|v| !g.is_nodata(**v)).count()
    }

    /// Samples (over all combinations or cells) at which the speed model was outside its
    /// validity range (a surrogate's training range).
    pub fn extrapolated_samples(&self) -> usize {
        self.maps.combos.iter().map(|c| c.3.extrapolated).sum()
    }

    /// Samples (over all combinations) whose side of the threshold the speed model is unsure
    /// of (`reliability::smr::SmrCell::uncertain`).
    pub fn uncertain_samples(&self) -> usize {
        self.maps.combos.iter().map(|c| c.3.uncertain).sum()
    }

    /// Combinations whose SMR the model's own doubt can move by more than the Monte Carlo
    /// error (`SmrCell::doubt_exceeds_sampling_error` with `n_mcs` samples each).
    pub fn doubtful_combos(&self, n_mcs: usize) -> Vec<(i32, i32)> {
        self.maps
            .combos
            .iter()
            .filter(|c| c.3.doubt_exceeds_sampling_error(n_mcs))
            .map(|c| (c.0, c.1))
            .collect()
    }
}

/// Runs the job with `model`.
pub fn run_smr_maps<M: SpeedModel + ?Sized>(
    model: &M,
    job: &ValidSmrMapJob,
) -> Result<SmrMapProduct> {
    let j = job.job();
    let maps = match &j.slope {
        SlopeInput::Ids(ids) => smr_map_by_id(model, ids, &j.soil_ids, &j.table, &j.options)?,
        SlopeInput::Degrees(s) => smr_map_with_slope(model, s, &j.soil_ids, &j.table, &j.options)?,
        SlopeInput::WorstCaseOfHeight(h) => {
            worst_case_smr_map(model, h, &j.soil_ids, &j.table, &j.options)?
        }
    };
    let mut go_maps = Vec::with_capacity(j.targets.len());
    for &r_t in &j.targets {
        let grid = go_no_go(&maps.smr, r_t)?;
        let count = |v: u8| grid.data().iter().filter(|c| **c == v).count();
        go_maps.push(GoNoGoMap {
            r_t,
            go_cells: count(GO),
            no_go_cells: count(NO_GO),
            grid,
        });
    }
    check_nested(&go_maps)?;
    Ok(SmrMapProduct { maps, go_maps })
}

/// Errors unless the GO sets shrink as `R_t` rises (Eqs. 4.15-4.16 define nested sets; a
/// violation means the maps were not computed from one SMR map).
pub fn check_nested(maps: &[GoNoGoMap]) -> Result<()> {
    let mut order: Vec<&GoNoGoMap> = maps.iter().collect();
    order.sort_by(|a, b| a.r_t.total_cmp(&b.r_t));
    for w in order.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        if let Some(i) = lo
            .grid
            .data()
            .iter()
            .zip(hi.grid.data())
            .position(|(a, b)| *b == GO && *a != GO)
        {
            return Err(MissionError::invalid(
                "go_maps",
                format!("cell {i}"),
                format!(
                    "GO at R_t = {} but not at R_t = {}: GO sets must be nested",
                    hi.r_t, lo.r_t
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::GeoRef;

    fn go(r_t: f64, cells: Vec<u8>) -> GoNoGoMap {
        let grid = Grid::from_vec(cells.len(), 1, GeoRef::with_cellsize(1.0), cells).expect("grid");
        GoNoGoMap {
            r_t,
            go_cells: 0,
            no_go_cells: 0,
            grid,
        }
    }

    #[test]
    fn go_sets_must_shrink_as_the_target_rises() {
        let lo = go(0.8, vec![GO, GO, NO_GO]);
        let hi = go(0.9, vec![GO, NO_GO, NO_GO]);
        assert!(check_nested(&[hi.clone(), lo.clone()]).is_ok());
        let bad = go(0.95, vec![NO_GO, NO_GO, GO]);
        let e = check_nested(&[lo, hi, bad]).expect_err("not nested");
        assert!(
            e.to_string().contains("cell 2") && e.to_string().contains("0.95"),
            "{e}"
        );
    }

    #[test]
    fn jobs_with_mismatched_maps_or_bad_targets_are_refused() {
        let geo = GeoRef::with_cellsize(1.0);
        let ids = |n: usize| Grid::from_vec(n, 1, geo, vec![1; n]).expect("grid");
        let job = |slope: Grid<i32>, targets: Vec<f64>| SmrMapJob {
            slope: SlopeInput::Ids(slope),
            soil_ids: ids(3),
            table: terrain_field::tables::builtin::table_4_3(),
            options: SmrOptions::default(),
            targets,
        };
        assert!(job(ids(3), vec![0.8, 0.9]).check().is_ok());
        let e = job(ids(2), vec![0.8]).check().expect_err("size");
        assert!(e.to_string().contains("3 x 1 cells vs 2 x 1"), "{e}");
        for bad in [vec![], vec![1.5], vec![0.8, 0.8]] {
            assert!(job(ids(3), bad.clone()).check().is_err(), "{bad:?}");
        }
    }
}
