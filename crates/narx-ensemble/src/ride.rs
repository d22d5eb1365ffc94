//! NARX series from the ride simulator (Sec. 2.3.1): the vehicle of `mobility-sim` drives a
//! path over a height map, and its record is resampled at a fixed spacing `ds` along the
//! path. Sampling by distance rather than time makes the exogenous input a function of the
//! path alone, `u_k = h(path(k ds))` from the map, so a trained model predicts along any
//! planned path without a simulation (the spatial index `d` of Eqs. 5.11 and 5.22).
//!
//! The output `a_k` is the mean CoM vertical acceleration while the CoM's projection moved
//! over `((k - 1) ds, k ds]` (the first sample: the first record). Averaging the 1 kHz
//! record over the interval is the box filter `Delta v_z / Delta t`; a point sample of a
//! signal with wheel-hop and bump-stop content would alias.

use mobility_sim::ride::{Drive, Path, RideOptions, simulate_ride};
use mobility_sim::{SimError, Vehicle};
use serde::{Deserialize, Serialize};
use terrain_field::Grid;

use crate::error::{NarxError, Result};
use crate::lags::Series;

/// How ride series are made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeriesOptions {
    /// Spacing along the path (m, default 0.5).
    pub ds: f64,
    /// Fixed throttle (default 1.0: Ch. 2's full throttle).
    pub throttle: f64,
    /// Longest simulated time (s, default 120).
    pub t_end: f64,
}

impl Default for SeriesOptions {
    fn default() -> Self {
        SeriesOptions {
            ds: 0.5,
            throttle: 1.0,
            t_end: 120.0,
        }
    }
}

/// What a ride gave besides the series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RideSummary {
    /// Distance covered by the CoM (m).
    pub distance: f64,
    /// Simulated time (s).
    pub time: f64,
    /// Largest `|a|` of the 1 kHz record (m/s^2).
    pub peak_abs_acceleration: f64,
    /// Largest speed (m/s).
    pub max_speed: f64,
    /// Whether the CoM reached the end of the path.
    pub completed: bool,
}

/// Heights under the path at `s = 0, ds, 2 ds, ...` up to `length` (bilinear on the map);
/// an error names the first sample off the map.
pub fn path_heights(terrain: &Grid<f64>, path: &Path, ds: f64, length: f64) -> Result<Vec<f64>> {
    if !(ds > 0.0 && ds.is_finite()) {
        return Err(NarxError::InvalidParam {
            field: "ds".into(),
            message: format!("must be a positive spacing, not {ds}"),
        });
    }
    let n = (length / ds + 1e-9).floor() as usize + 1;
    (0..n)
        .map(|k| {
            let s = (k as f64 * ds).min(path.length());
            let [x, y] = path.point_at(s);
            terrain.sample_bilinear(x, y).ok_or_else(|| {
                NarxError::InvalidInput(format!(
                    "path sample {k} (s = {s:.2} m, x = {x:.2}, y = {y:.2}) is off the map"
                ))
            })
        })
        .collect()
}

/// Drives `path` over `terrain` at a fixed throttle and returns the series (heights from
/// [`path_heights`], interval-mean accelerations) and a summary.
pub fn simulate_series(
    vehicle: &Vehicle,
    terrain: &Grid<f64>,
    path: &Path,
    opts: &SeriesOptions,
) -> Result<(Series, RideSummary)> {
    let mut ro = RideOptions::new(Drive::FixedThrottle(opts.throttle));
    ro.t_end = opts.t_end;
    simulate_series_with(vehicle, terrain, path, opts.ds, ro)
}

/// [`simulate_series`] with any ride options (a speed profile, say), sampled every `ds`.
pub fn simulate_series_with(
    vehicle: &Vehicle,
    terrain: &Grid<f64>,
    path: &Path,
    ds: f64,
    ro: RideOptions,
) -> Result<(Series, RideSummary)> {
    let rec = simulate_ride(vehicle, terrain, path, ro).map_err(sim_error)?;
    let last = rec
        .last()
        .ok_or_else(|| NarxError::Numerical("the ride produced no record".into()))?;
    let distance = last.s.max(0.0);
    // A ride that stopped within one sample of the end has crossed the whole path (the run
    // ends when the CoM reaches the end, up to a time step).
    let covered = if distance >= path.length() - ds {
        path.length()
    } else {
        distance
    };
    let u = path_heights(terrain, path, ds, covered)?;
    let n = u.len();
    let (mut sum, mut count) = (vec![0.0; n], vec![0usize; n]);
    for r in &rec {
        let k = ((r.s.max(0.0) / ds).ceil() as usize).min(n - 1);
        sum[k] += r.vertical_acceleration;
        count[k] += 1;
    }
    let mut a = vec![0.0; n];
    for k in 0..n {
        a[k] = if count[k] > 0 {
            sum[k] / count[k] as f64
        } else if k > 0 {
            a[k - 1]
        } else {
            0.0
        };
    }
    let summary = RideSummary {
        distance,
        time: last.t,
        peak_abs_acceleration: rec
            .iter()
            .map(|r| r.vertical_acceleration.abs())
            .fold(0.0, f64::max),
        max_speed: rec.iter().map(|r| r.speed).fold(0.0, f64::max),
        completed: covered == path.length(),
    };
    Ok((Series { u, a }, summary))
}

fn sim_error(e: SimError) -> NarxError {
    NarxError::InvalidInput(format!("ride simulation: {e}"))
}
