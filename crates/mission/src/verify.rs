//! Independent verification of a planned path on samples the planner never saw.
//!
//! - *MMR_v by Monte Carlo* (Eq. 5.10): `samples` fresh map-wide samples (another seed
//!   than the planning samples), in chunks of at most [`CHUNK`] so that memory stays
//!   bounded whatever the count; at every speed point (placed as the planners place them:
//!   `ceil(L / spacing)` per edge, its end included) the grade along the heading from the
//!   sample's heights at `+-slope_step / 2` (downhill read as level) and the sample's soil,
//!   through the speed surrogate. A sample survives while every point so far reaches
//!   `v_e`; the share of survivors after each point is the MMR along the path.
//! - *Physics* on `k` fresh terrains drawn with the grid sampler (another method and seed):
//!   the mean height plus a realization of the table's height field on the height map's
//!   grid, with one fresh soil sample each. The speed simulator itself re-checks every
//!   speed point (MMR_v by the physics, and its agreement with the surrogate point by
//!   point), and the ride simulator drives the path with a cornering speed profile (the
//!   mission's `ride` settings: lateral acceleration within 3 m/s^2 and 12 m/s elsewhere by
//!   default) on the terrain upsampled to [`RIDE_CELL`]: the ride passes when it reaches the
//!   end with `|a| <= a_th` throughout (MMR_a), `|a|` being the mean vertical acceleration
//!   over each `ride.ds` of travel (Eq. 5.28 at the spatial index of the NARX model, which
//!   MC-RRT* steps at the same spacing; the largest raw `|a|` is reported beside it).

use mobility_sim::Vehicle;
use mobility_sim::ride::Path as RidePath;
use mobility_sim::ride::{CorneringLimit, Drive, PurePursuit, RideOptions, cornering_profile};
use narx_ensemble::ride::simulate_series_with;
use ormp_core::streams::{Streams, domains};
use rayon::prelude::*;
use reliability::mc::Estimate;
use reliability::mmr::{MapSamples, MapSamplesOptions};
use reliability::smr::SimSpeedModel;
use reliability::smr::model::SpeedModel;
use serde::{Deserialize, Serialize};
use terrain_field::Grid;
use terrain_field::kernel::Kernel;
use terrain_field::sampler::GridMethod;
use terrain_field::spec::{FieldSpec, GridSpec};
use terrain_field::tables::StatsTable;

use crate::error::{MissionError, Result};
use crate::speed::SpeedSim;

/// Most samples held at once.
pub const CHUNK: usize = 500;

/// Largest cell (m) of the terrain a ride drives on: coarser maps are upsampled by
/// [`upsample_cubic`] first, because bilinear reads of a coarse DEM put a kink in the grade
/// at every cell edge, which at speed is a jolt no real hillside gives.
pub const RIDE_CELL: f64 = 10.0;

/// Catmull-Rom weights of the four samples around a point at fraction `t` in [0, 1).
fn catmull_rom(t: f64) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// `g` on cells `factor` times smaller, by the bicubic Catmull-Rom interpolant of its cell
/// centres (continuous grade; exact for planes and quadratics away from the edge, where
/// the samples are clamped). NODATA is not expected (the mission fills it).
pub fn upsample_cubic(g: &Grid<f64>, factor: usize) -> Result<Grid<f64>> {
    if factor <= 1 {
        return Ok(g.clone());
    }
    let (nc, nr) = (g.ncols(), g.nrows());
    let f = factor as f64;
    let at = |c: i64, r: i64| {
        let c = c.clamp(0, nc as i64 - 1) as usize;
        let r = r.clamp(0, nr as i64 - 1) as usize;
        g.data()[r * nc + c]
    };
    let (mc, mr) = (nc * factor, nr * factor);
    let mut data = vec![0.0; mc * mr];
    for (r2, row) in data.chunks_mut(mc).enumerate() {
        // Fine cell centre in coarse-centre coordinates.
        let y = (r2 as f64 + 0.5) / f - 0.5;
        let (ry, ty) = (y.floor() as i64, y - y.floor());
        let wy = catmull_rom(ty);
        for (c2, v) in row.iter_mut().enumerate() {
            let x = (c2 as f64 + 0.5) / f - 0.5;
            let (cx, tx) = (x.floor() as i64, x - x.floor());
            let wx = catmull_rom(tx);
            let mut sum = 0.0;
            for (j, wyj) in wy.iter().enumerate() {
                let mut line = 0.0;
                for (i, wxi) in wx.iter().enumerate() {
                    line += wxi * at(cx - 1 + i as i64, ry - 1 + j as i64);
                }
                sum += wyj * line;
            }
            *v = sum;
        }
    }
    let mut geo = *g.geo();
    geo.cellsize /= f;
    Ok(Grid::from_vec(mc, mr, geo, data)?)
}

/// An estimated share with its Wilson 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Share {
    /// The share.
    pub value: f64,
    /// Wilson score 95 % interval.
    pub ci95: (f64, f64),
    /// Samples.
    pub samples: usize,
}

impl Share {
    /// `ok` of `n`.
    pub fn of(ok: usize, n: usize) -> Share {
        let e = Estimate::from_counts((n - ok) as u64, n.max(1) as u64);
        Share {
            value: ok as f64 / n.max(1) as f64,
            ci95: (1.0 - e.ci95.1, 1.0 - e.ci95.0),
            samples: n,
        }
    }
}

/// Speed points of a path: `(point, unit heading, arc length)`.
pub fn speed_points(path: &[[f64; 2]], spacing: f64) -> Vec<([f64; 2], [f64; 2], f64)> {
    let mut pts = Vec::new();
    let mut s0 = 0.0;
    for w in path.windows(2) {
        let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if l <= 0.0 {
            continue;
        }
        let d = [(w[1][0] - w[0][0]) / l, (w[1][1] - w[0][1]) / l];
        let m = (l / spacing).ceil().max(1.0) as usize;
        for j in 1..=m {
            let t = l * j as f64 / m as f64;
            pts.push(([w[0][0] + t * d[0], w[0][1] + t * d[1]], d, s0 + t));
        }
        s0 += l;
    }
    pts
}

/// Rows `[grade, soil...]` of every sample at every speed point, point-major; the samples
/// come from `ms`.
pub fn speed_rows(
    ms: &MapSamples,
    pts: &[([f64; 2], [f64; 2], f64)],
    slope_step: f64,
) -> Result<Vec<f64>> {
    let n = ms.samples();
    let dim = 1 + ms.soil_parameters().len();
    let h = 0.5 * slope_step;
    let mut ids = Vec::with_capacity(pts.len());
    let mut q = Vec::with_capacity(3 * pts.len());
    for &(p, d, _) in pts {
        ids.push(ms.soil_at(p).ok_or_else(|| {
            MissionError::invalid(
                "path",
                format!("({:.1}, {:.1})", p[0], p[1]),
                "a speed point has no soil (off the map, water or NODATA)",
            )
        })?);
        q.extend([
            p,
            [p[0] + h * d[0], p[1] + h * d[1]],
            [p[0] - h * d[0], p[1] - h * d[1]],
        ]);
    }
    let mut t = ms.batch_terms();
    ms.load_batch(&q, &mut t);
    let mut hs = vec![0.0; q.len() * n];
    ms.heights_batch(&t, &mut hs)?;
    let mut rows = vec![0.0; pts.len() * n * dim];
    for j in 0..pts.len() {
        for s in 0..n {
            let g = (hs[(3 * j + 1) * n + s] - hs[(3 * j + 2) * n + s]) / slope_step;
            rows[(j * n + s) * dim] = g.max(0.0).atan().to_degrees();
        }
    }
    let mut distinct = ids.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let mut v = Vec::new();
    for id in distinct {
        let js: Vec<usize> = (0..pts.len()).filter(|&j| ids[j] == id).collect();
        let which: Vec<usize> = js.iter().map(|&j| 3 * j).collect();
        v.resize(which.len() * n, 0.0);
        for k in 0..dim - 1 {
            ms.soil_values_batch(id, k, &t, &which, &mut v)?;
            for (i, &j) in js.iter().enumerate() {
                for s in 0..n {
                    rows[(j * n + s) * dim + 1 + k] = v[i * n + s];
                }
            }
        }
    }
    Ok(rows)
}

/// Survivors after each speed point, given every row's speed (point-major).
fn survivors(speeds: &[f64], points: usize, n: usize, threshold: f64) -> Vec<usize> {
    let mut alive = vec![true; n];
    let mut out = Vec::with_capacity(points);
    for j in 0..points {
        for (s, a) in alive.iter_mut().enumerate() {
            *a &= speeds[j * n + s] >= threshold;
        }
        out.push(alive.iter().filter(|a| **a).count());
    }
    out
}

/// The maps and settings the verification samples.
pub struct VerifyInputs<'a> {
    /// Statistics table.
    pub table: &'a StatsTable,
    /// Mean height.
    pub height: &'a Grid<f64>,
    /// Soil IDs.
    pub soil_ids: &'a Grid<i32>,
    /// KL settings (its `n` and `seed` are replaced).
    pub kl: MapSamplesOptions,
    /// `v_e`.
    pub speed_threshold: f64,
    /// `a_th`.
    pub accel_threshold: f64,
    /// Speed-point spacing (m).
    pub spacing: f64,
    /// Grade base (m).
    pub slope_step: f64,
    /// How the rides drive.
    pub ride: crate::spec::RideSpec,
}

/// MMR_v of the path by the surrogate on fresh samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MmrCheck {
    /// MMR_v over the whole path.
    pub mmr_v: Share,
    /// `(arc length m, MMR_v so far)` at every speed point.
    pub along: Vec<(f64, f64)>,
    /// The smallest share of samples mobile at any one point (the path's weakest SMR).
    pub min_point_smr: f64,
}

/// Monte Carlo MMR_v (module docs), samples seeded by `seed`, chunk `c` by its stream `c`.
pub fn mmr_check(
    v: &VerifyInputs<'_>,
    model: &dyn SpeedModel,
    path: &[[f64; 2]],
    samples: usize,
    seed: u64,
    mut progress: impl FnMut(usize),
) -> Result<MmrCheck> {
    let pts = speed_points(path, v.spacing);
    let streams = Streams::new(seed).domain(domains::MISSION);
    let mut surv = vec![0usize; pts.len()];
    let mut point_ok = vec![0usize; pts.len()];
    let mut done = 0;
    for c in 0..samples.div_ceil(CHUNK) {
        let n = CHUNK.min(samples - done);
        let opts = MapSamplesOptions {
            n,
            seed: streams.seed_for(c as u64),
            ..v.kl
        };
        let ms = MapSamples::new(v.table, Some(v.height), v.soil_ids, &opts)?;
        let rows = speed_rows(&ms, &pts, v.slope_step)?;
        let mut speeds = vec![0.0; pts.len() * n];
        model.predict(&rows, &mut speeds, None)?;
        for (a, b) in surv
            .iter_mut()
            .zip(survivors(&speeds, pts.len(), n, v.speed_threshold))
        {
            *a += b;
        }
        for (j, ok) in point_ok.iter_mut().enumerate() {
            *ok += speeds[j * n..(j + 1) * n]
                .iter()
                .filter(|&&x| x >= v.speed_threshold)
                .count();
        }
        done += n;
        progress(done);
    }
    let last = surv.last().copied().unwrap_or(samples);
    Ok(MmrCheck {
        mmr_v: Share::of(last, samples),
        along: pts
            .iter()
            .zip(&surv)
            .map(|(p, &k)| (p.2, k as f64 / samples as f64))
            .collect(),
        min_point_smr: point_ok
            .iter()
            .map(|&k| k as f64 / samples as f64)
            .fold(1.0, f64::min),
    })
}

/// The physics re-check (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicsCheck {
    /// Terrains.
    pub terrains: usize,
    /// Terrains mobile at every speed point by the speed simulator.
    pub mmr_v_simulator: Share,
    /// ... and by the surrogate on the same rows.
    pub mmr_v_surrogate: Share,
    /// Share of (point, terrain) pairs where the two agree on mobility.
    pub point_agreement: f64,
    /// Terrains whose ride reaches the end with `|a| <= a_th` (MMR_a).
    pub mmr_a: Share,
    /// Rides that did not reach the end in their time limit.
    pub rides_incomplete: usize,
    /// Median and largest maximum `|a|` over the terrains (m/s^2), `|a|` averaged over each
    /// `ride.ds` of travel (the quantity MMR_a judges).
    pub max_accel: (f64, f64),
    /// Median and largest maximum raw `|a|` of the 200 Hz record over the terrains (m/s^2):
    /// what the averaging leaves out (wheel hop, bump-stop contacts).
    #[serde(default)]
    pub max_raw_accel: (f64, f64),
}

/// The physics re-check of `path` on `k` terrains (module docs), seeded by `seed`.
pub fn physics_check(
    v: &VerifyInputs<'_>,
    surrogate: &dyn SpeedModel,
    sim: &SpeedSim,
    vehicle: &Vehicle,
    path: &[[f64; 2]],
    k: usize,
    seed: u64,
) -> Result<PhysicsCheck> {
    let stat = v
        .table
        .height
        .ok_or_else(|| MissionError::invalid("table", &v.table.table, "no height statistics"))?;
    let (lx, ly) = stat
        .lengths
        .unwrap_or((v.height.cellsize(), v.height.cellsize()));
    let h = v.height;
    let spec = height_uncertainty(h, stat.std, (lx, ly));
    let streams = Streams::new(seed).domain(domains::MISSION);
    let grids: Vec<Grid<f64>> = spec
        .sample(k, streams.seed_for(0))?
        .into_iter()
        .map(|z| {
            let d = h.data().iter().zip(z.data()).map(|(m, e)| m + e).collect();
            h.with_data(d)
        })
        .collect::<std::result::Result<_, _>>()?;
    // Speed: the soils of one fresh map sample per terrain, the grade of the terrain.
    let pts = speed_points(path, v.spacing);
    let opts = MapSamplesOptions {
        n: k,
        seed: streams.seed_for(1),
        ..v.kl
    };
    let soils = MapSamples::new(v.table, Some(v.height), v.soil_ids, &opts)?;
    let mut rows = speed_rows(&soils, &pts, v.slope_step)?;
    let dim = 1 + soils.soil_parameters().len();
    let hs = 0.5 * v.slope_step;
    for (j, &(p, d, _)) in pts.iter().enumerate() {
        for (s, g) in grids.iter().enumerate() {
            let hi = g.sample_bilinear(p[0] + hs * d[0], p[1] + hs * d[1]);
            let lo = g.sample_bilinear(p[0] - hs * d[0], p[1] - hs * d[1]);
            let (Some(hi), Some(lo)) = (hi, lo) else {
                return Err(MissionError::invalid(
                    "path",
                    format!("({:.1}, {:.1})", p[0], p[1]),
                    "a speed point lies too close to the map's edge for a grade",
                ));
            };
            rows[(j * k + s) * dim] = ((hi - lo) / v.slope_step).max(0.0).atan().to_degrees();
        }
    }
    let n = pts.len() * k;
    let (mut v_sim, mut v_gp) = (vec![0.0; n], vec![0.0; n]);
    SimSpeedModel::new(sim.as_dyn(), 0)?.predict(&rows, &mut v_sim, None)?;
    surrogate.predict(&rows, &mut v_gp, None)?;
    let sim_surv = survivors(&v_sim, pts.len(), k, v.speed_threshold);
    let gp_surv = survivors(&v_gp, pts.len(), k, v.speed_threshold);
    let agree = v_sim
        .iter()
        .zip(&v_gp)
        .filter(|(a, b)| (**a >= v.speed_threshold) == (**b >= v.speed_threshold))
        .count();
    // Rides.
    let ride = RidePath::new(path)?;
    let limit = CorneringLimit {
        lateral: v.ride.lateral_accel,
        top: v.ride.top_speed,
        ..CorneringLimit::default()
    };
    let profile = cornering_profile(&ride, &PurePursuit::default(), &limit)?;
    // Three times the time at the top speed (a ride still short of the end by then failed).
    let t_end = 120.0 + 3.0 * ride.length() / v.ride.top_speed;
    let factor = (h.cellsize() / RIDE_CELL).ceil().max(1.0) as usize;
    let rides: Vec<(bool, f64, f64)> = grids
        .par_iter()
        .map(|g| -> Result<(bool, f64, f64)> {
            let g = &upsample_cubic(g, factor)?;
            let mut o = RideOptions::new(Drive::SpeedProfile {
                profile: profile.clone(),
                kp: 4.0,
                ki: 0.4,
            });
            o.t_end = t_end;
            o.record_every = 5;
            let (s, sum) = simulate_series_with(vehicle, g, &ride, v.ride.ds, o)
                .map_err(|e| MissionError::invalid("ride", "-", e.to_string()))?;
            let max_a = s.a.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            Ok((sum.completed, max_a, sum.peak_abs_acceleration))
        })
        .collect::<Result<_>>()?;
    let pass = rides
        .iter()
        .filter(|(done, a, _)| *done && *a <= v.accel_threshold)
        .count();
    let median_max = |k: fn(&(bool, f64, f64)) -> f64| {
        let mut m: Vec<f64> = rides.iter().map(k).collect();
        m.sort_by(f64::total_cmp);
        (
            m.get(m.len() / 2).copied().unwrap_or(f64::NAN),
            m.last().copied().unwrap_or(f64::NAN),
        )
    };
    Ok(PhysicsCheck {
        terrains: k,
        mmr_v_simulator: Share::of(sim_surv.last().copied().unwrap_or(k), k),
        mmr_v_surrogate: Share::of(gp_surv.last().copied().unwrap_or(k), k),
        point_agreement: agree as f64 / n.max(1) as f64,
        mmr_a: Share::of(pass, k),
        rides_incomplete: rides.iter().filter(|r| !r.0).count(),
        max_accel: median_max(|r| r.1),
        max_raw_accel: median_max(|r| r.2),
    })
}

/// The height map's uncertainty as a zero-mean field on its grid: sd `std`, squared-exponential
/// correlation with lengths `(lx, ly)` (Eq. 3.3's shape). The verification's terrains, the
/// acceleration model's training rides and the Ch. 5 study all sample it.
pub fn height_uncertainty(h: &Grid<f64>, std: f64, (lx, ly): (f64, f64)) -> FieldSpec {
    FieldSpec {
        grid: GridSpec {
            ncols: h.ncols(),
            nrows: h.nrows(),
            cellsize: h.cellsize(),
            xll: h.geo().xll,
            yll: h.geo().yll,
        },
        mean: 0.0,
        std,
        kernel: Kernel::SquaredExponential { lx, ly },
        method: GridMethod::Auto,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_field::GeoRef;

    fn grid(f: impl Fn(f64, f64) -> f64) -> Grid<f64> {
        let geo = GeoRef {
            xll: 100.0,
            yll: -50.0,
            cellsize: 30.0,
            nodata: -9999.0,
        };
        Grid::from_fn(9, 7, geo, |c, r| {
            f(
                100.0 + (c as f64 + 0.5) * 30.0,
                -50.0 + (r as f64 + 0.5) * 30.0,
            )
        })
        .expect("grid")
    }

    #[test]
    fn cubic_upsampling_interpolates_and_reproduces_quadratics_inside() {
        let q = |x: f64, y: f64| 3.0 + 0.02 * x - 0.05 * y + 1e-4 * x * x - 2e-4 * x * y;
        let g = grid(q);
        let u = upsample_cubic(&g, 3).expect("upsample");
        assert_eq!((u.ncols(), u.nrows()), (27, 21));
        assert!((u.cellsize() - 10.0).abs() < 1e-12);
        let mut worst: f64 = 0.0;
        for (c, r, v) in u.iter_cells() {
            // Away from the clamped edge (two coarse cells), the interpolant is exact.
            if (6..21).contains(&c) && (6..15).contains(&r) {
                let (x, y) = (
                    100.0 + (c as f64 + 0.5) * 10.0,
                    -50.0 + (r as f64 + 0.5) * 10.0,
                );
                worst = worst.max((v - q(x, y)).abs());
            }
        }
        assert!(worst < 1e-9, "quadratic off by {worst}");
        // Fine cells centred on coarse centres hold the coarse values everywhere.
        for (c, r, v) in g.iter_cells() {
            let w = u.get(3 * c + 1, 3 * r + 1).expect("cell");
            assert!((w - v).abs() < 1e-9);
        }
    }
}
