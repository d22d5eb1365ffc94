//! The seeded synthetic maps of Chs. 3-5 (Figs. 3.10, 4.14, 5.8), standing in for the
//! dissertation's maps, which are not published as data. They are built from the generic
//! blocks of [`terrain_field::synth`]: slope IDs by quantising one smooth field
//! ([`quantise`]), soil IDs by the argmax of one independent smooth field per soil
//! ([`argmax_classes`]). Every generator takes a seed and is deterministic. The Ch. 4 maps
//! are laid out as a planning problem ([`ch4`]).

pub mod ch4;

pub use ch4::{CH4_CASE, CH4_LAYOUT, Ch4Case, Ch4Layout, Ch4Maps, Rect, ch4_maps};

use ormp_core::streams::{Streams, domains};
use serde::{Deserialize, Serialize};
use terrain_field::kl::scale;
use terrain_field::synth::{argmax_classes, quantise, smooth_field, smooth_sampler};
use terrain_field::{FieldError, GeoRef, Grid, Result};

/// `n` independent smooth fields (streams `stream0..stream0 + n` of the synth-maps domain of
/// `seed`) classed by argmax.
pub(crate) fn soil_classes(
    ncols: usize,
    nrows: usize,
    cellsize: f64,
    length: f64,
    n: usize,
    seed: u64,
    stream0: u64,
) -> Result<Vec<i32>> {
    let sampler = smooth_sampler(ncols, nrows, cellsize, length)?;
    let streams = Streams::new(seed).domain(domains::SYNTH_MAPS);
    let fields: Vec<Vec<f64>> = (0..n as u64)
        .map(|k| sampler.sample(&mut streams.stream(stream0 + k)))
        .collect();
    argmax_classes(&fields, 1)
}

/// The Ch. 3 map (Fig. 3.10): 1046 x 707 cells with slope IDs and soil IDs 1-9 and water
/// (ID 0 on both maps).
#[derive(Debug, Clone, PartialEq)]
pub struct Ch3Maps {
    /// Slope IDs (0 = water).
    pub slope_ids: Grid<i32>,
    /// Soil IDs (0 = water).
    pub soil_ids: Grid<i32>,
}

/// Settings of the Ch. 3 map generator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ch3MapConfig {
    /// Cells along `d_1` (1046 in the dissertation).
    pub ncols: usize,
    /// Cells along `d_2` (707 in the dissertation).
    pub nrows: usize,
    /// Share of the map under water (0 to 1).
    pub water_fraction: f64,
    /// Correlation length (cells) of the field that places the water.
    pub water_length: f64,
    /// Correlation length (cells) of the fields quantised into slope and soil IDs.
    pub region_length: f64,
}

impl Ch3MapConfig {
    /// The dissertation's map size with the region scales chosen to look like Fig. 3.10.
    pub const DISSERTATION: Ch3MapConfig = Ch3MapConfig {
        ncols: 1046,
        nrows: 707,
        water_fraction: 0.08,
        water_length: 120.0,
        region_length: 60.0,
    };
}

/// Generates the Ch. 3 slope and soil ID maps (cell size 1: Table 3.1's lengths are in cells).
pub fn ch3_maps(cfg: &Ch3MapConfig, seed: u64) -> Result<Ch3Maps> {
    if !(0.0..1.0).contains(&cfg.water_fraction) {
        return Err(FieldError::invalid(
            "water_fraction",
            cfg.water_fraction,
            "must be in [0, 1)",
        ));
    }
    let (nc, nr) = (cfg.ncols, cfg.nrows);
    let water = smooth_field(nc, nr, 1.0, cfg.water_length, seed, 0)?;
    let mut sorted = water.clone();
    sorted.sort_by(f64::total_cmp);
    let level = sorted[((cfg.water_fraction * sorted.len() as f64) as usize).min(sorted.len() - 1)];
    let is_water: Vec<bool> = water
        .iter()
        .map(|&w| cfg.water_fraction > 0.0 && w < level)
        .collect();
    let slope = quantise(
        &smooth_field(nc, nr, 1.0, cfg.region_length, seed, 1)?,
        9,
        1,
    )?;
    let soil = soil_classes(nc, nr, 1.0, cfg.region_length, 9, seed, 2)?;
    let mask = |ids: Vec<i32>| {
        ids.into_iter()
            .zip(&is_water)
            .map(|(id, &w)| if w { 0 } else { id })
            .collect()
    };
    let geo = GeoRef::with_cellsize(1.0);
    Ok(Ch3Maps {
        slope_ids: Grid::from_vec(nc, nr, geo, mask(slope))?,
        soil_ids: Grid::from_vec(nc, nr, geo, mask(soil))?,
    })
}

/// The Ch. 5 map (Fig. 5.8): a 200 m x 200 m height field and a map of five soils.
#[derive(Debug, Clone, PartialEq)]
pub struct Ch5Maps {
    /// Height (m): Table 5.1's mean 1.3 m, std 0.45 m, correlation length 30 m.
    pub height: Grid<f64>,
    /// Soil IDs 1-5.
    pub soil_ids: Grid<i32>,
}

/// Generates the Ch. 5 maps on `side_m / cellsize` cells a side (200 m with 1 m cells by
/// default), height statistics from Table 5.1.
pub fn ch5_maps(side_m: f64, cellsize: f64, seed: u64) -> Result<Ch5Maps> {
    if !(side_m > 0.0 && cellsize > 0.0 && side_m >= cellsize) {
        return Err(FieldError::invalid(
            "side_m / cellsize",
            format!("{side_m} / {cellsize}"),
            "need side >= cell > 0",
        ));
    }
    let n = (side_m / cellsize).round() as usize;
    let geo = GeoRef::with_cellsize(cellsize);
    let t = terrain_field::tables::builtin::table_5_1();
    let h = t
        .height
        .ok_or_else(|| FieldError::invalid("Table 5.1 height", "None", "missing"))?;
    let length = h.lengths.map_or(30.0, |l| l.0);
    let mut height = smooth_field(n, n, cellsize, length, seed, 0)?;
    scale(&mut height, h.mean, h.std);
    let soil = soil_classes(n, n, cellsize, 40.0, t.soil.ids.len(), seed, 1)?;
    Ok(Ch5Maps {
        height: Grid::from_vec(n, n, geo, height)?,
        soil_ids: Grid::from_vec(n, n, geo, soil)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ch5_height_has_table_5_1_statistics() {
        let m = ch5_maps(200.0, 2.0, 9).expect("maps");
        assert_eq!(m.height.ncols(), 100);
        let d = m.height.data();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        // One map has only ~ (200/30)^2 ~ 45 independent patches: loose single-map bounds.
        assert!((mean - 1.3).abs() < 0.45, "mean {mean}");
        let ids: std::collections::BTreeSet<i32> = m.soil_ids.data().iter().copied().collect();
        assert_eq!(ids.into_iter().collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);
    }

    #[test]
    fn ch3_water_is_shared_by_both_maps() {
        let cfg = Ch3MapConfig {
            ncols: 200,
            nrows: 150,
            water_fraction: 0.1,
            water_length: 30.0,
            region_length: 15.0,
        };
        let m = ch3_maps(&cfg, 2).expect("maps");
        let water: Vec<bool> = m.slope_ids.data().iter().map(|&v| v == 0).collect();
        let soil_water: Vec<bool> = m.soil_ids.data().iter().map(|&v| v == 0).collect();
        assert_eq!(water, soil_water);
        let share = water.iter().filter(|&&w| w).count() as f64 / water.len() as f64;
        assert!((share - 0.1).abs() < 0.001, "water share {share}");
        let ids: std::collections::BTreeSet<i32> = m.slope_ids.data().iter().copied().collect();
        assert_eq!(ids.len(), 10);
    }
}
