//! A slope-ID mission (`slope_ids` in place of `height`): the slope of a cell is the random
//! field of its slope ID, as in Chs. 3-4 (Tables 3.1, 4.3), not the grade of a height map.
//!
//! 1. *SMR and GO/NO-GO by ID* (Eq. 4.8, Fig. 4.17; Eqs. 4.15-4.16): one Monte Carlo estimate
//!    per (slope ID, soil ID) pair present, with `monte_carlo.planning` samples of the two
//!    IDs' distributions through the speed surrogate; a cell is GO when its pair's SMR
//!    reaches `R_v`. The maps are on the ID grid itself (`planner.gonogo_cell` must be left
//!    out or equal the cell). Water and NODATA are NO-GO.
//! 2. *The path*: A*, Dijkstra or RRT* on that map ([`crate::route`]); the planners that
//!    read heights along their paths (R-RRT*, MC-RRT*) are refused by
//!    [`crate::spec::MissionSpec::check`].
//! 3. *MMR_v on fresh samples* (Eqs. 3.8, 3.28): the speed points of the path
//!    ([`crate::verify::speed_points`]) take the IDs of their cells, the per-ID fields are
//!    sampled at those points with their correlation lengths ([`reliability::mmr::PathFields`],
//!    Cholesky in path order) on `monte_carlo.verification` samples of another seed, and a
//!    sample survives while every point so far reaches `v_e`.
//!
//! No ride is simulated: a slope-ID map has no heights, so MMR_a is not assessed and the
//! report says so.

use ormp_core::streams::{Streams, domains};
use reliability::mmr::{PathMmr, PathPoint};
use reliability::smr::model::SpeedModel;
use reliability::smr::{SmrMode, SmrOptions, smr_map_by_id};
use terrain_field::Grid;

use crate::error::{MissionError, Result};
use crate::gonogo::{SMR_NODATA, SmrGoNoGo};
use crate::inputs::Inputs;
use crate::mmr::{FieldBasis, path_points};
use crate::spec::Mission;
use crate::verify::{MmrCheck, Share, speed_points};

/// The SMR-by-ID and GO/NO-GO maps (module docs, step 1) on `n` samples from `seed`.
pub fn id_gonogo(
    inputs: &Inputs,
    model: &dyn SpeedModel,
    threshold: f64,
    target: f64,
    (n, seed): (usize, u64),
) -> Result<SmrGoNoGo> {
    let slope = inputs
        .slope_ids
        .as_ref()
        .ok_or_else(|| MissionError::invalid("slope_ids", "missing", "not a slope-ID mission"))?;
    // Impassable cells (water, either map's NODATA) carry the slope map's NODATA in both.
    let nd = slope.geo().nodata as i32;
    let soil_nd = inputs.nodata_id();
    let water = inputs.table.water_id;
    let blocked = |a: i32, b: i32| a == nd || b == soil_nd || Some(a) == water || Some(b) == water;
    let pairs: Vec<(i32, i32)> = slope
        .data()
        .iter()
        .zip(inputs.soil_ids.data())
        .map(|(&a, &b)| if blocked(a, b) { (nd, nd) } else { (a, b) })
        .collect();
    let s = slope.with_data(pairs.iter().map(|p| p.0).collect())?;
    let g = slope.with_data(pairs.iter().map(|p| p.1).collect())?;
    let opts = SmrOptions {
        threshold,
        n_mcs: n,
        seed,
        mode: SmrMode::Mean,
    };
    let maps = smr_map_by_id(model, &s, &g, &inputs.table, &opts)?;
    let grid_nd = maps.smr.geo().nodata;
    let data = maps
        .smr
        .data()
        .iter()
        .map(|&v| if v == grid_nd { SMR_NODATA } else { v })
        .collect();
    let mut geo = *maps.smr.geo();
    geo.nodata = SMR_NODATA;
    let smr = Grid::from_vec(maps.smr.ncols(), maps.smr.nrows(), geo, data)?;
    SmrGoNoGo::from_smr(smr, target)
}

/// The path's speed points as ID points (module docs, step 3), with their arc lengths.
fn id_points(
    inputs: &Inputs,
    path: &[[f64; 2]],
    spacing: f64,
) -> Result<(Vec<PathPoint>, Vec<f64>)> {
    let pts = speed_points(path, spacing);
    let xy: Vec<[f64; 2]> = pts.iter().map(|p| p.0).collect();
    let points = path_points(
        &xy,
        inputs.slope_ids.as_ref(),
        &inputs.soil_ids,
        &inputs.table,
    )?;
    Ok((points, pts.iter().map(|p| p.2).collect()))
}

/// MMR_v of `path` over the ID maps on `samples` fresh samples from `seed` (module docs).
pub fn id_mmr_check(
    inputs: &Inputs,
    model: &dyn SpeedModel,
    path: &[[f64; 2]],
    (threshold, spacing): (f64, f64),
    (samples, seed): (usize, u64),
) -> Result<MmrCheck> {
    let (points, arc) = id_points(inputs, path, spacing)?;
    if points.is_empty() {
        return Err(MissionError::invalid(
            "path",
            "empty",
            "has no speed points",
        ));
    }
    let fields = FieldBasis::default().fields(&inputs.table, samples, seed)?;
    let mut m = PathMmr::on_fields(fields, threshold)?;
    m.extend(model, &points)?;
    let e = m.estimate();
    // Survivors after each point: a sample that first fails at point j is gone from j on.
    let mut gone = vec![0usize; points.len() + 1];
    for f in m.first_failures() {
        gone[f.unwrap_or(points.len())] += 1;
    }
    let mut left = samples;
    let along = arc
        .iter()
        .enumerate()
        .map(|(j, &s)| {
            left -= gone[j];
            (s, left as f64 / samples as f64)
        })
        .collect();
    debug_assert!((e.mmr - left as f64 / samples as f64).abs() < 1e-12);
    Ok(MmrCheck {
        mmr_v: Share::of(left, samples),
        along,
        min_point_smr: e.smr_min,
    })
}

/// The planning and verification seeds of a slope-ID mission (the same streams as a
/// height mission's: 0 planning, 1 verification).
pub fn seeds(m: &Mission) -> (u64, u64) {
    let s = Streams::new(m.spec.seed).domain(domains::MISSION);
    (s.seed_for(0), s.seed_for(1))
}
