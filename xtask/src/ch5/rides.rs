//! The training data of the vertical-acceleration model (Sec. 5.3.2, Fig. 5.10): one
//! realization of the map's terrain, eight paths over it and a full-throttle HMMWV ride
//! along each, sampled every `ds` m along the path ([`narx_ensemble::ride`]).
//!
//! *Terrain.* The mean map `mu(x)` plus one realization of Table 5.1's height uncertainty
//! (sd 0.45 m, squared-exponential correlation 30 m) on the mean map's raster: realization 0
//! of the field-realization domain of the study seed ([`terrain_field::spec::FieldSpec`]).
//!
//! *Paths* ([`training_paths`]). Straight lines and one gently bent line across the map at
//! different offsets and angles, together crossing the smooth terrain, both flanks of the
//! knoll and the rough patch: P1 (y = 25 m) and P2 (x = 175 m) smooth, P3 (y = 100 m) the
//! patch then the knoll's top, P4 (x = 100 m) the knoll then the patch, P5 the knoll's
//! south-east flank, P6 the anti-diagonal down the length of the patch and over the knoll,
//! P7 (y = 150-160 m, bent) a long stretch of the patch; the eighth, P8 from (10, 60) to
//! (190, 140), crosses the patch, the knoll's north side and smooth terrain and is the test
//! path (trained on seven, tested on the eighth, as in the dissertation). Sharp bends are
//! avoided: at full throttle (about 19.5 m/s) a bend of a few tens of degrees rolls the
//! vehicle hard enough to give tens of m/s^2, which a model of the height profile alone
//! (Eq. 5.11) cannot see.
//!
//! *Per-feature statistics.* Every sample is labelled with the feature under it
//! ([`super::map::Region`]) and the rides' accelerations are summarised per feature: rms,
//! largest `|a|` and the share of samples with `|a| > a_th`. They are what the map's design
//! rests on: the rough patch should exceed `a_th` on every crossing, the smooth terrain
//! rarely.

use anyhow::Context as _;
use mobility_sim::Vehicle;
use mobility_sim::ride::Path as RidePath;
use narx_ensemble::ride::{RideSummary, SeriesOptions, simulate_series};
use rayon::prelude::*;
use serde::Serialize;
use terrain_field::Grid;
use terrain_field::spec::FieldSpec;

use super::config::Ch5Config;
use super::map::{Ch5Map, Region};

/// The mean map plus one realization of Table 5.1's height uncertainty (module docs).
pub fn realization(cfg: &Ch5Config, map: &Ch5Map) -> anyhow::Result<Grid<f64>> {
    let h = &map.height_mean;
    let z = uncertainty_spec(map)?
        .sample(1, cfg.seed)
        .context("sampling the height uncertainty")?
        .remove(0);
    let data = h.data().iter().zip(z.data()).map(|(m, d)| m + d).collect();
    Ok(h.with_data(data)?)
}

/// Table 5.1's height uncertainty (zero mean) on the mean height's grid.
pub(crate) fn uncertainty_spec(map: &Ch5Map) -> anyhow::Result<FieldSpec> {
    let h = &map.height_mean;
    let stat = map
        .table()
        .height
        .context("Table 5.1 has no height statistics")?;
    let (lx, ly) = stat.lengths.unwrap_or((30.0, 30.0));
    Ok(mission::verify::height_uncertainty(h, stat.std, (lx, ly)))
}

/// One path of Fig. 5.10.
#[derive(Debug, Clone, Serialize)]
pub struct TrainingPath {
    /// Short name.
    pub name: String,
    /// Vertices (m).
    pub points: Vec<[f64; 2]>,
}

/// The eight paths (module docs), for a 200 m map scaled to `cfg.side_m`; the last is the
/// test path.
pub fn training_paths(cfg: &Ch5Config) -> Vec<TrainingPath> {
    let k = cfg.side_m / 200.0;
    let p = |name: &str, pts: &[[f64; 2]]| TrainingPath {
        name: name.into(),
        points: pts.iter().map(|q| [k * q[0], k * q[1]]).collect(),
    };
    vec![
        p("P1 south", &[[10.0, 25.0], [190.0, 25.0]]),
        p("P2 east", &[[175.0, 10.0], [175.0, 190.0]]),
        p("P3 y = 100", &[[10.0, 100.0], [190.0, 100.0]]),
        p("P4 x = 100", &[[100.0, 10.0], [100.0, 190.0]]),
        p("P5 SE flank", &[[35.0, 10.0], [190.0, 165.0]]),
        p("P6 anti-diagonal", &[[10.0, 190.0], [190.0, 10.0]]),
        p(
            "P7 north, bent",
            &[[10.0, 150.0], [100.0, 160.0], [190.0, 150.0]],
        ),
        p("P8 test", &[[10.0, 60.0], [190.0, 140.0]]),
    ]
}

/// `u_k = h_k - h_{k-1}`, `u_0 = 0`: the exogenous input of the study's NARX models (see
/// [`super::accel`]).
pub fn increments(h: &[f64]) -> Vec<f64> {
    narx_ensemble::Exogenous::Increments.from_heights(h)
}

/// The series a model with an output delay of `d` steps is trained on (see
/// [`super::accel`]): `u` as it is and `a'_k = a_(k-d)`, 0 for `k < d` (at rest before the
/// start); the last `d` accelerations drop out.
pub fn delayed(s: &narx_ensemble::Series, d: usize) -> narx_ensemble::Series {
    let n = s.len();
    let mut a = vec![0.0; d.min(n)];
    a.extend_from_slice(&s.a[..n - d.min(n)]);
    narx_ensemble::Series { u: s.u.clone(), a }
}

/// A delayed model's outputs re-aligned to the path points: `out[j] = pred[j + d]`, for the
/// points `j < len - d` that have one.
pub fn aligned(pred: &[f64], d: usize) -> Vec<f64> {
    pred.get(d..).map_or_else(Vec::new, <[f64]>::to_vec)
}

/// One ride.
#[derive(Debug, Clone)]
pub struct Ride {
    /// The path.
    pub path: TrainingPath,
    /// Absolute heights under the path every `ds` (m).
    pub heights: Vec<f64>,
    /// The NARX series: height increments and interval-mean accelerations.
    pub series: narx_ensemble::Series,
    /// The feature under each sample.
    pub regions: Vec<Region>,
    /// What the ride did.
    pub summary: RideSummary,
}

/// Rides every path over `terrain` (in parallel; each ride is deterministic).
pub fn ride_paths(
    cfg: &Ch5Config,
    map: &Ch5Map,
    terrain: &Grid<f64>,
    paths: &[TrainingPath],
) -> anyhow::Result<Vec<Ride>> {
    let vehicle = Vehicle::hmmwv()?;
    let opts = SeriesOptions {
        ds: cfg.ds,
        throttle: cfg.throttle,
        t_end: cfg.ride_t_end,
    };
    paths
        .par_iter()
        .map(|tp| {
            let path = RidePath::new(&tp.points)?;
            let (s, summary) = simulate_series(&vehicle, terrain, &path, &opts)
                .with_context(|| format!("ride along path {}", tp.name))?;
            let regions = (0..s.len())
                .map(|k| map.region(path.point_at(k as f64 * cfg.ds)))
                .collect();
            Ok(Ride {
                path: tp.clone(),
                series: narx_ensemble::Series {
                    u: increments(&s.u),
                    a: s.a.clone(),
                },
                heights: s.u,
                regions,
                summary,
            })
        })
        .collect()
}

/// Accelerations over one feature.
#[derive(Debug, Clone, Serialize)]
pub struct RegionAccel {
    /// The feature.
    pub region: Region,
    /// Samples on it.
    pub samples: usize,
    /// Rms acceleration (m/s^2).
    pub rms: f64,
    /// Largest `|a|` (m/s^2).
    pub max_abs: f64,
    /// Share of samples with `|a| > a_th`.
    pub share_above_a_th: f64,
    /// Rides that cross it.
    pub crossings: usize,
    /// Of those, the rides whose `|a|` exceeds `a_th` on it.
    pub crossings_above_a_th: usize,
}

/// One ride in numbers.
#[derive(Debug, Clone, Serialize)]
pub struct RideStats {
    /// Path name.
    pub path: String,
    /// Path length (m).
    pub length_m: f64,
    /// Samples.
    pub samples: usize,
    /// Whether it reached the end.
    pub completed: bool,
    /// Simulated time (s).
    pub time_s: f64,
    /// Largest speed (m/s).
    pub max_speed: f64,
    /// Largest `|a|` of the 1 kHz record (m/s^2).
    pub peak_raw: f64,
    /// Largest `|a|` of the series per feature crossed.
    pub max_abs_by_region: Vec<(Region, f64)>,
}

/// Per-feature and per-ride statistics of `rides`.
pub fn ride_stats(rides: &[Ride], a_th: f64) -> (Vec<RegionAccel>, Vec<RideStats>) {
    let regions = Region::ALL
        .iter()
        .map(|&r| {
            let (mut n, mut sq, mut mx, mut above, mut cross, mut cross_above) =
                (0, 0.0, 0.0f64, 0, 0, 0);
            for ride in rides {
                let mut on = false;
                let mut over = false;
                for (a, g) in ride.series.a.iter().zip(&ride.regions) {
                    if *g == r {
                        n += 1;
                        sq += a * a;
                        mx = mx.max(a.abs());
                        on = true;
                        if a.abs() > a_th {
                            above += 1;
                            over = true;
                        }
                    }
                }
                cross += usize::from(on);
                cross_above += usize::from(over);
            }
            RegionAccel {
                region: r,
                samples: n,
                rms: (sq / n.max(1) as f64).sqrt(),
                max_abs: mx,
                share_above_a_th: above as f64 / n.max(1) as f64,
                crossings: cross,
                crossings_above_a_th: cross_above,
            }
        })
        .collect();
    let per_ride = rides
        .iter()
        .map(|ride| {
            let len: f64 = ride
                .path
                .points
                .windows(2)
                .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                .sum();
            let by = Region::ALL
                .iter()
                .filter_map(|&r| {
                    let v: Vec<f64> = ride
                        .series
                        .a
                        .iter()
                        .zip(&ride.regions)
                        .filter(|(_, g)| **g == r)
                        .map(|(a, _)| a.abs())
                        .collect();
                    (!v.is_empty()).then(|| (r, v.iter().copied().fold(0.0, f64::max)))
                })
                .collect();
            RideStats {
                path: ride.path.name.clone(),
                length_m: len,
                samples: ride.series.len(),
                completed: ride.summary.completed,
                time_s: ride.summary.time,
                max_speed: ride.summary.max_speed,
                peak_raw: ride.summary.peak_abs_acceleration,
                max_abs_by_region: by,
            }
        })
        .collect();
    (regions, per_ride)
}
