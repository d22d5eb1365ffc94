//! The Ch. 2 data (Sec. 2.3.1): ten height maps, the paths of Eq. 2.36 on each, and a ride
//! at full throttle along every path, resampled by distance into NARX series.

use anyhow::Context as _;
use mobility_sim::Vehicle;
use mobility_sim::ride::Path as RidePath;
use narx_ensemble::Series;
use narx_ensemble::ride::{RideSummary, SeriesOptions, simulate_series};
use rayon::prelude::*;
use serde::Serialize;
use terrain_field::Grid;
use terrain_field::kernel::Kernel;
use terrain_field::sampler::GridMethod;
use terrain_field::spec::{FieldSpec, GridSpec};

use super::Ch2Config;

/// One simulated path.
#[derive(Debug, Clone, Serialize)]
pub struct PathRun {
    /// Map index.
    pub map: usize,
    /// Start and end (m).
    pub from: [f64; 2],
    /// End (m).
    pub to: [f64; 2],
    /// The series.
    #[serde(skip)]
    pub series: Series,
    /// What the ride did.
    pub ride: RideSummary,
}

/// The paths of Eq. 2.36 on one map. Eq. 2.36 gives the start and end ordinates
/// `d2 = -140, 0, 140` at `x = -140` and `x = 140`; the nine start-end pairs are Scenario
/// 2's nine paths, and Scenario 1's five are the three straight ones and the two corner
/// diagonals (our reading of Figs. 2.9-2.10, which are not in the text).
pub fn scenario_paths(cfg: &Ch2Config, nine: bool) -> Vec<([f64; 2], [f64; 2])> {
    let e = cfg.path_half_span;
    let d2 = [-e, 0.0, e];
    let mut out = Vec::new();
    if nine {
        for &a in &d2 {
            for &b in &d2 {
                out.push(([-e, a], [e, b]));
            }
        }
    } else {
        for &a in &d2 {
            out.push(([-e, a], [e, a]));
        }
        out.push(([-e, -e], [e, e]));
        out.push(([-e, e], [e, -e]));
    }
    out
}

/// The map spec (Sec. 2.3.1 with our correlation length, see the module docs of `ch2`).
pub fn map_spec(cfg: &Ch2Config) -> FieldSpec {
    let n = (cfg.map_size / cfg.cellsize).round() as usize;
    FieldSpec {
        grid: GridSpec {
            ncols: n,
            nrows: n,
            cellsize: cfg.cellsize,
            xll: -cfg.map_size / 2.0,
            yll: -cfg.map_size / 2.0,
        },
        mean: 0.0,
        std: cfg.height_sd,
        kernel: Kernel::SquaredExponential {
            lx: cfg.correlation_length,
            ly: cfg.correlation_length,
        },
        method: GridMethod::Auto,
    }
}

/// The maps (seeded one by one, so map `i` is the same whatever `maps` is).
pub fn maps(cfg: &Ch2Config) -> anyhow::Result<Vec<Grid<f64>>> {
    let spec = map_spec(cfg);
    (0..cfg.maps)
        .map(|i| {
            let seed = cfg.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
            Ok(spec
                .sample(1, seed)
                .context("sampling a height map")?
                .remove(0))
        })
        .collect()
}

/// Every path of a scenario on every map, simulated in parallel (each ride is
/// deterministic, so the thread count does not matter).
pub fn simulate(cfg: &Ch2Config, maps: &[Grid<f64>], nine: bool) -> anyhow::Result<Vec<PathRun>> {
    let vehicle = Vehicle::hmmwv()?;
    let jobs: Vec<(usize, [f64; 2], [f64; 2])> = (0..maps.len())
        .flat_map(|m| {
            scenario_paths(cfg, nine)
                .into_iter()
                .map(move |(a, b)| (m, a, b))
        })
        .collect();
    let opts = SeriesOptions {
        ds: cfg.ds,
        throttle: 1.0,
        t_end: 120.0,
    };
    jobs.par_iter()
        .map(|&(m, from, to)| {
            let path = RidePath::new(&[from, to])?;
            let (series, ride) = simulate_series(&vehicle, &maps[m], &path, &opts)
                .with_context(|| format!("ride on map {m} from {from:?} to {to:?}"))?;
            Ok(PathRun {
                map: m,
                from,
                to,
                series,
                ride,
            })
        })
        .collect()
}
