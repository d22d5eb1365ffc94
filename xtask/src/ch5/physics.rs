//! The planned paths re-checked with `mobility-sim`'s physics instead of the surrogates
//! (Sec. 5.3: "the optimal path found is validated using PyChrono simulation"): on `k`
//! terrains drawn afresh with the grid sampler of `terrain_field` (another method and seed
//! than the planners' KL samples), the HMMWV rides each path at full throttle and its
//! maximum `|a|` is compared with `a_th`, beside DENA's prediction on the same terrain; and
//! at every speed point the quasi-static maximum attainable speed on the terrain's grade and
//! the soil of a fresh Monte Carlo sample is compared with `v_e`, beside the speed GP's.
//!
//! Full throttle is how the models' training rides were driven, but through a planned
//! polyline's corners it turns at up to 19 m/s on the pursuit's tightest arc, with lateral
//! accelerations of several g whose roll moments lift wheels: the vertical accelerations
//! that follow are the corners', not the terrain's. Each terrain is therefore ridden a
//! second time as a driver would, with the target speed of
//! [`mobility_sim::ride::cornering_profile`] (lateral acceleration within 3 m/s^2, the top
//! speed elsewhere), and both rides are reported.
//!
//! A terrain *passes* for a failure mode when no point fails. The table gives, per path,
//! how many terrains pass by the physics and by the surrogate, and on how many the two
//! agree.

use anyhow::Context as _;
use mobility_sim::Vehicle;
use mobility_sim::ride::Path as RidePath;
use mobility_sim::ride::{CorneringLimit, Drive, PurePursuit, RideOptions, cornering_profile};
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use narx_ensemble::ride::{SeriesOptions, path_heights, simulate_series, simulate_series_with};
use rayon::prelude::*;
use reliability::smr::model::SpeedModel;
use serde::Serialize;
use terrain_field::Grid;

use super::Ch5Data;
use super::config::Ch5Config;
use super::rides::{aligned, increments};

/// One path's physics re-check.
#[derive(Debug, Clone, Serialize)]
pub struct PhysicsRow {
    /// Planner.
    pub planner: String,
    /// Terrains.
    pub terrains: usize,
    /// Terrains whose ride stays within `a_th`: by the simulator, by DENA, both agreeing.
    pub accel_pass: (usize, usize, usize),
    /// Median over terrains of the simulator's and DENA's maximum `|a|` (m/s^2).
    pub median_max_a: (f64, f64),
    /// Terrains whose ride with the cornering speed profile stays within `a_th`: by the
    /// simulator, and agreeing with DENA.
    pub cornering_pass: (usize, usize),
    /// Median over terrains of that ride's maximum `|a|` (m/s^2) and time (s).
    pub cornering_median: (f64, f64),
    /// Terrains mobile at every speed point: by the simulator, by the GP, both agreeing.
    pub speed_pass: (usize, usize, usize),
    /// Speed points checked per terrain, and the share of (point, terrain) pairs where the
    /// simulator and the GP agree on mobility.
    pub speed_points: usize,
    /// Pointwise agreement of the speed verdicts.
    pub speed_point_agreement: f64,
}

/// Fresh terrains: the mean height plus `k` realizations of Table 5.1's height uncertainty.
fn terrains(data: &Ch5Data, k: usize, seed: u64) -> anyhow::Result<Vec<Grid<f64>>> {
    let h = &data.map.height_mean;
    super::rides::uncertainty_spec(&data.map)?
        .sample(k, seed)
        .context("sampling fresh terrains")?
        .into_iter()
        .map(|z| {
            let d = h.data().iter().zip(z.data()).map(|(m, e)| m + e).collect();
            Ok(h.with_data(d)?)
        })
        .collect()
}

/// Speed points of a path as the planners place them: `ceil(L / spacing)` per edge, the
/// end included, with the edge's heading.
pub(crate) fn speed_points(path: &[[f64; 2]], spacing: f64) -> Vec<([f64; 2], [f64; 2])> {
    let mut pts = Vec::new();
    for w in path.windows(2) {
        let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if l <= 0.0 {
            continue;
        }
        let d = [(w[1][0] - w[0][0]) / l, (w[1][1] - w[0][1]) / l];
        let m = (l / spacing).ceil().max(1.0) as usize;
        for j in 1..=m {
            let t = l * j as f64 / m as f64;
            pts.push(([w[0][0] + t * d[0], w[0][1] + t * d[1]], d));
        }
    }
    pts
}

/// Re-checks each `(planner, path)` on `k` fresh terrains (module docs).
pub fn physics_check(
    cfg: &Ch5Config,
    data: &Ch5Data,
    paths: &[(String, Vec<[f64; 2]>)],
    k: usize,
    spacing: f64,
) -> anyhow::Result<Vec<PhysicsRow>> {
    let seed = cfg.seed ^ 0x00f1_51c5;
    let grids = terrains(data, k, seed)?;
    let soils = data.map.map_samples(cfg, k, seed ^ 0x5011)?;
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv()?, SpeedMethod::QuasiStatic)?;
    let vehicle = Vehicle::hmmwv()?;
    let model = data
        .accel
        .model(narx_ensemble::Method::DenaNet)
        .context("the DENA-Net model")?;
    let delay = data.accel.output_delay;
    let opts = SeriesOptions {
        ds: cfg.ds,
        throttle: cfg.throttle,
        t_end: cfg.ride_t_end,
    };
    let sim_model = reliability::smr::SimSpeedModel::new(&sim, 0)?;
    let mut rows = Vec::new();
    for (name, path) in paths.iter().filter(|(_, p)| p.len() >= 2) {
        let ride = RidePath::new(path)?;
        let profile =
            cornering_profile(&ride, &PurePursuit::default(), &CorneringLimit::default())?;
        // Acceleration: the simulator's rides and DENA's recursion on the same terrain.
        let accel: Vec<(f64, f64, f64, f64)> = grids
            .par_iter()
            .map(|g| -> anyhow::Result<(f64, f64, f64, f64)> {
                let (s, _) = simulate_series(&vehicle, g, &ride, &opts)?;
                let max_sim = s.a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let (max_corner, t_corner) = cornering_ride(&vehicle, g, &ride, &profile, cfg)?;
                let h = path_heights(g, &ride, cfg.ds, ride.length())?;
                let u = increments(&h);
                let init = vec![0.0; model.first_step().min(u.len())];
                let pred = aligned(&model.predict_mean(&u, &init)?, delay);
                let max_pred = pred.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                Ok((max_sim, max_pred, max_corner, t_corner))
            })
            .collect::<anyhow::Result<_>>()?;
        // Speed: every speed point on every terrain, physics against the GP.
        let pts = speed_points(path, spacing);
        let dim = 1 + soils.soil_parameters().len();
        let mut rows_x = Vec::with_capacity(pts.len() * k * dim);
        let mut t = soils.point_terms();
        let mut vals = vec![0.0; k];
        for &(p, d) in &pts {
            let id = soils.soil_at(p).context("a speed point off the soil map")?;
            soils.load(p, &mut t);
            let mut soil = vec![vec![0.0; k]; dim - 1];
            for (j, col) in soil.iter_mut().enumerate() {
                soils.soil_values(id, j, &t, &mut vals)?;
                col.copy_from_slice(&vals);
            }
            let hs = 0.5 * cfg.slope_step_m;
            for (s, g) in grids.iter().enumerate() {
                let hi = g.sample_bilinear(p[0] + hs * d[0], p[1] + hs * d[1]);
                let lo = g.sample_bilinear(p[0] - hs * d[0], p[1] - hs * d[1]);
                let (Some(hi), Some(lo)) = (hi, lo) else {
                    anyhow::bail!(
                        "speed point ({:.1}, {:.1}) too close to the map's edge",
                        p[0],
                        p[1]
                    );
                };
                rows_x.push(((hi - lo) / cfg.slope_step_m).max(0.0).atan().to_degrees());
                rows_x.extend(soil.iter().map(|c| c[s]));
            }
        }
        let n = pts.len() * k;
        let (mut v_sim, mut v_gp) = (vec![0.0; n], vec![0.0; n]);
        sim_model.predict(&rows_x, &mut v_sim, None)?;
        data.speed.model.predict(&rows_x, &mut v_gp, None)?;
        let mut pass = (vec![true; k], vec![true; k]);
        let mut agree = 0;
        for i in 0..n {
            let s = i % k;
            let (a, b) = (v_sim[i] >= cfg.v_e, v_gp[i] >= cfg.v_e);
            agree += usize::from(a == b);
            pass.0[s] &= a;
            pass.1[s] &= b;
        }
        let count = |v: &[bool]| v.iter().filter(|&&x| x).count();
        let both = (0..k).filter(|&s| pass.0[s] == pass.1[s]).count();
        let a_sim: Vec<bool> = accel.iter().map(|x| x.0 <= cfg.a_th).collect();
        let a_pred: Vec<bool> = accel.iter().map(|x| x.1 <= cfg.a_th).collect();
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
        };
        rows.push(PhysicsRow {
            planner: name.clone(),
            terrains: k,
            accel_pass: (
                count(&a_sim),
                count(&a_pred),
                a_sim.iter().zip(&a_pred).filter(|(x, y)| x == y).count(),
            ),
            median_max_a: (
                median(accel.iter().map(|x| x.0).collect()),
                median(accel.iter().map(|x| x.1).collect()),
            ),
            cornering_pass: (
                accel.iter().filter(|x| x.2 <= cfg.a_th).count(),
                accel
                    .iter()
                    .filter(|x| (x.2 <= cfg.a_th) == (x.1 <= cfg.a_th))
                    .count(),
            ),
            cornering_median: (
                median(accel.iter().map(|x| x.2).collect()),
                median(accel.iter().map(|x| x.3).collect()),
            ),
            speed_pass: (count(&pass.0), count(&pass.1), both),
            speed_points: pts.len(),
            speed_point_agreement: agree as f64 / n.max(1) as f64,
        });
    }
    Ok(rows)
}

/// The largest `|a|` of a ride tracking `profile` (averaged per `ds` of arc length, as the
/// training series are) and its time; a ride that stops short of the end fails (infinite).
fn cornering_ride(
    vehicle: &Vehicle,
    g: &Grid<f64>,
    ride: &RidePath,
    profile: &[(f64, f64)],
    cfg: &Ch5Config,
) -> anyhow::Result<(f64, f64)> {
    let mut o = RideOptions::new(Drive::SpeedProfile {
        profile: profile.to_vec(),
        kp: 4.0,
        ki: 0.4,
    });
    o.t_end = 4.0 * cfg.ride_t_end;
    let (s, sum) = simulate_series_with(vehicle, g, ride, cfg.ds, o)?;
    if !sum.completed {
        return Ok((f64::INFINITY, sum.time));
    }
    Ok((s.a.iter().fold(0.0f64, |m, v| m.max(v.abs())), sum.time))
}

/// The re-check as text.
pub fn physics_text(rows: &[PhysicsRow], a_th: f64, v_e: f64) -> String {
    let mut s = format!(
        "physics re-check on fresh terrains (grid sampler; simulator / surrogate / agree):\n\
         {:<22} {:>9} {:>22} {:>20} {:>22} {:>12}\n",
        "method",
        "terrains",
        format!("ride max|a| <= {a_th}"),
        "median max|a|",
        format!("mobile (v >= {v_e})"),
        "points agree"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<22} {:>9} {:>10} / {:>3} / {:>3} {:>9.1} / {:>6.1} {:>10} / {:>3} / {:>3} {:>11.4}\n  \
             {:<20} cornering ride (lateral <= 3 m/s^2): max|a| <= {a_th} on {} (agree with DENA \
             {}), median max|a| {:.1}, median time {:.1} s\n",
            r.planner,
            r.terrains,
            r.accel_pass.0,
            r.accel_pass.1,
            r.accel_pass.2,
            r.median_max_a.0,
            r.median_max_a.1,
            r.speed_pass.0,
            r.speed_pass.1,
            r.speed_pass.2,
            r.speed_point_agreement,
            "",
            r.cornering_pass.0,
            r.cornering_pass.1,
            r.cornering_median.0,
            r.cornering_median.1
        ));
    }
    s
}
