//! During the mission: what the speeds observed so far say about the rest of the path
//! ([`update_mission`]), and a new path from where the vehicle is ([`replan_mission`]).
//!
//! *Bayesian updating by importance weights.* Each Monte Carlo sample `s` of the map's
//! fields is one terrain everywhere ([`MapSamples`]), so the posterior of the fields given
//! the observations is the prior samples reweighted by the likelihood (Eq. 3.31's Bayes rule
//! over whole realizations instead of one point's parameters): at an observed point `p_j`
//! with observed maximum attainable speed `v_j`,
//! `L_s = prod_j N(v_j; mu_s(p_j), sigma_n^2 + sigma_s(p_j)^2)` (Eq. 3.32), `mu_s` and
//! `sigma_s` the surrogate's mean and standard deviation on sample `s`'s grade along the path
//! and soil at `p_j`, `sigma_n` the observation noise. The weights are `L_s / sum L`; their
//! effective sample size `ESS = 1 / sum w^2` says how many samples the posterior rests on
//! (reported; intervals use it). This is the same posterior as the dissertation's particle
//! filter with conditional fields (Eqs. 3.33-3.39), by another sampler: exact in the limit,
//! and degenerate when the observations are many and sharp (then the ESS is small).
//!
//! *The rest of the path* starts at the foot of the last observation on the path. Its
//! failure probability (Eq. 3.40) is the weighted share of samples that fail at one of its
//! speed points; the remaining mobilable distance (Eq. 3.41) of a sample is the distance
//! from the current position to its first failing point (beyond the end when none fails).
//!
//! *Replanning* draws the planning samples' posterior by systematic resampling and plans
//! from the current position to the goal on it (GO/NO-GO map and R-RRT* or the mission's
//! planner); the new path's MMR_v is estimated on fresh samples with their own weights.

use std::path::Path;

use mobility_sim::ride::Path as RidePath;
use ormp_core::streams::{Streams, domains};
use rand::Rng;
use reliability::mmr::{MapSamples, MapSamplesOptions};
use reliability::smr::model::SpeedModel;
use serde::{Deserialize, Serialize};

use crate::error::{MissionError, Result};
use crate::verify::{CHUNK, MmrCheck, Share, speed_points, speed_rows};

/// One observation: where the vehicle was and the maximum attainable speed it measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Position (m).
    pub p: [f64; 2],
    /// Observed speed (m/s).
    pub speed: f64,
    /// Arc length of its foot on the path (m).
    pub s: f64,
}

fn bad(what: &str, file: &Path, why: String) -> MissionError {
    MissionError::invalid(what, file.display(), why)
}

/// Reads a path file (`x,y` columns, an `s` column ignored; at least two points).
pub fn read_path(file: &Path) -> Result<Vec<[f64; 2]>> {
    let t = ormp_core::table::NumTable::read(file)?;
    let v = t.select(&["x", "y"])?;
    let pts: Vec<[f64; 2]> = v.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
    if pts.len() < 2 || !v.iter().all(|x| x.is_finite()) {
        return Err(bad(
            "path",
            file,
            "a path needs at least two rows of finite x,y".into(),
        ));
    }
    Ok(pts)
}

/// Reads observations (`x,y,speed` columns, in the order visited) and places them on
/// `path`: each must lie within `tolerance` m of it, in order along it.
pub fn read_observations(
    file: &Path,
    path: &[[f64; 2]],
    tolerance: f64,
) -> Result<Vec<Observation>> {
    let t = ormp_core::table::NumTable::read(file)?;
    let v = t.select(&["x", "y", "speed"])?;
    if v.is_empty() {
        return Err(bad("observations", file, "no observation rows".into()));
    }
    let ride = RidePath::new(path)?;
    let mut out: Vec<Observation> = Vec::new();
    for (k, r) in v.chunks_exact(3).enumerate() {
        let row = k + 1;
        if !r.iter().all(|x| x.is_finite()) || r[2] < 0.0 {
            return Err(bad(
                "observations",
                file,
                format!("row {row}: x, y must be finite and the speed a number >= 0"),
            ));
        }
        let pr = ride.project([r[0], r[1]], None, 0.0, 0.0);
        if pr.lateral.abs() > tolerance {
            return Err(bad(
                "observations",
                file,
                format!(
                    "row {row} at ({}, {}) is {:.1} m off the path (at most {tolerance} m)",
                    r[0],
                    r[1],
                    pr.lateral.abs()
                ),
            ));
        }
        if let Some(prev) = out.last()
            && pr.s + 1e-9 < prev.s
        {
            return Err(bad(
                "observations",
                file,
                format!(
                    "row {row} lies behind row {} along the path: give them in the order visited",
                    row - 1
                ),
            ));
        }
        out.push(Observation {
            p: [r[0], r[1]],
            speed: r[2],
            s: pr.s,
        });
    }
    Ok(out)
}

/// The part of `path` after arc length `s` (starting at the point at `s`).
pub fn rest_of_path(path: &[[f64; 2]], s: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut acc = 0.0;
    for w in path.windows(2) {
        let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        if out.is_empty() && acc + l >= s {
            let t = if l > 0.0 {
                ((s - acc) / l).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.push([
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ]);
        }
        if !out.is_empty() && out.last() != Some(&w[1]) {
            out.push(w[1]);
        }
        acc += l;
    }
    out
}

/// Log-likelihood of every sample of `ms` given the observations (module docs), and the
/// surrogate's mean speed of every sample at every observation (observation-major).
pub fn log_likelihoods(
    ms: &MapSamples,
    model: &dyn SpeedModel,
    path: &[[f64; 2]],
    obs: &[Observation],
    slope_step: f64,
    noise: f64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let ride = RidePath::new(path)?;
    let pts: Vec<([f64; 2], [f64; 2], f64)> = obs
        .iter()
        .map(|o| (o.p, ride.direction_at(o.s), o.s))
        .collect();
    let n = ms.samples();
    let rows = speed_rows(ms, &pts, slope_step)?;
    let (mut mean, mut sd) = (vec![0.0; pts.len() * n], vec![0.0; pts.len() * n]);
    model.predict(&rows, &mut mean, Some(&mut sd))?;
    let mut ll = vec![0.0; n];
    for (j, o) in obs.iter().enumerate() {
        for (s, l) in ll.iter_mut().enumerate() {
            let var = noise * noise + sd[j * n + s].powi(2);
            let d = o.speed - mean[j * n + s];
            *l += -0.5 * d * d / var - 0.5 * (std::f64::consts::TAU * var).ln();
        }
    }
    Ok((ll, mean))
}

/// Normalised weights and their effective sample size.
pub fn weights(ll: &[f64]) -> (Vec<f64>, f64) {
    let max = ll.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = ll.iter().map(|l| (l - max).exp()).collect();
    let sum: f64 = w.iter().sum();
    let w: Vec<f64> = w.iter().map(|x| x / sum).collect();
    let ess = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
    (w, ess)
}

/// Systematic resampling of `w` into `n` indices with one uniform from `rng`.
pub fn systematic<R: Rng + ?Sized>(w: &[f64], n: usize, rng: &mut R) -> Vec<usize> {
    let u0: f64 = rng.random::<f64>() / n as f64;
    let mut out = Vec::with_capacity(n);
    let (mut i, mut c) = (0, w[0]);
    for k in 0..n {
        let u = u0 + k as f64 / n as f64;
        while u > c && i + 1 < w.len() {
            i += 1;
            c += w[i];
        }
        out.push(i);
    }
    out
}

/// The settings of an update.
#[derive(Debug, Clone, Copy)]
pub struct UpdateSettings<'a> {
    /// Statistics table.
    pub table: &'a terrain_field::tables::StatsTable,
    /// Mean height.
    pub height: &'a terrain_field::Grid<f64>,
    /// Soil IDs.
    pub soil_ids: &'a terrain_field::Grid<i32>,
    /// KL settings (`n`, `seed` replaced).
    pub kl: MapSamplesOptions,
    /// `v_e`.
    pub threshold: f64,
    /// Speed-point spacing (m).
    pub spacing: f64,
    /// Grade base (m).
    pub slope_step: f64,
    /// Observation noise (m/s).
    pub noise: f64,
}

/// What the observations say about the rest of the path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RestForecast {
    /// Observations used.
    pub observations: usize,
    /// Current position (the last observation's foot on the path) and distance driven (m).
    pub position: ([f64; 2], f64),
    /// Length of the rest of the path (m).
    pub remaining: f64,
    /// Samples and the effective sample size of their posterior weights.
    pub samples: (usize, f64),
    /// Failure probability of the rest of the path before the observations (Eq. 3.40).
    pub prior_pf: f64,
    /// ... and after them, with a Wilson interval on the ESS.
    pub posterior_pf: Share,
    /// `(d, Pr{RMD <= d})` before and after, on 101 distances from 0 to the rest's length.
    pub rmd_cdf: Vec<(f64, f64, f64)>,
    /// Each observation against the surrogate's speed there, before and after.
    pub observed: Vec<ObservedPoint>,
    /// Set when the effective sample size is below [`MIN_ESS`].
    pub warning: Option<String>,
}

/// The effective sample size below which an update warns.
pub const MIN_ESS: f64 = 30.0;

/// One observation against the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservedPoint {
    /// Arc length (m).
    pub s: f64,
    /// Observed speed (m/s).
    pub observed: f64,
    /// Mean and sd of the surrogate's speed there over the prior samples.
    pub prior: (f64, f64),
    /// ... over the weighted samples.
    pub posterior: (f64, f64),
}

/// What [`score`] keeps of one sample.
struct Scored {
    /// Log-likelihood of the observations.
    ll: f64,
    /// Distance to the first failing speed point of the rest (None: mobile to the end).
    fail: Option<f64>,
    /// Mobile at each speed point of the rest.
    mobile: Vec<bool>,
    /// Surrogate mean speed at each observation.
    at_obs: Vec<f64>,
}

/// Every sample's [`Scored`].
fn score(
    u: &UpdateSettings<'_>,
    model: &dyn SpeedModel,
    path: &[[f64; 2]],
    obs: &[Observation],
    rest: &[[f64; 2]],
    samples: usize,
    seed: u64,
) -> Result<Vec<Scored>> {
    let pts = speed_points(rest, u.spacing);
    let streams = Streams::new(seed).domain(domains::MISSION);
    let mut out = Vec::with_capacity(samples);
    let mut done = 0;
    for c in 0..samples.div_ceil(CHUNK) {
        let n = CHUNK.min(samples - done);
        let opts = MapSamplesOptions {
            n,
            seed: streams.seed_for(c as u64),
            ..u.kl
        };
        let ms = MapSamples::new(u.table, Some(u.height), u.soil_ids, &opts)?;
        let (ll, at) = log_likelihoods(&ms, model, path, obs, u.slope_step, u.noise)?;
        let rows = speed_rows(&ms, &pts, u.slope_step)?;
        let mut v = vec![0.0; pts.len() * n];
        model.predict(&rows, &mut v, None)?;
        for (s, l) in ll.into_iter().enumerate() {
            let mobile: Vec<bool> = (0..pts.len())
                .map(|j| v[j * n + s] >= u.threshold)
                .collect();
            let fail = mobile.iter().position(|m| !m).map(|j| pts[j].2);
            let at_obs = (0..obs.len()).map(|j| at[j * n + s]).collect();
            out.push(Scored {
                ll: l,
                fail,
                mobile,
                at_obs,
            });
        }
        done += n;
    }
    Ok(out)
}

/// The update (module docs) on `samples` fresh samples seeded by `seed`.
pub fn update_mission(
    u: &UpdateSettings<'_>,
    model: &dyn SpeedModel,
    path: &[[f64; 2]],
    obs: &[Observation],
    samples: usize,
    seed: u64,
) -> Result<RestForecast> {
    let last = obs
        .last()
        .ok_or_else(|| MissionError::invalid("observations", 0, "none given"))?;
    let rest = rest_of_path(path, last.s);
    let remaining: f64 = rest
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    if rest.len() < 2 || remaining <= 0.0 {
        return Err(MissionError::invalid(
            "observations",
            obs.len(),
            "the last observation is at the goal: nothing of the path is left",
        ));
    }
    let sc = score(u, model, path, obs, &rest, samples, seed)?;
    let ll: Vec<f64> = sc.iter().map(|x| x.ll).collect();
    let (w, ess) = weights(&ll);
    let n = sc.len() as f64;
    let prior_pf = sc.iter().filter(|x| x.fail.is_some()).count() as f64 / n;
    let pf = sc
        .iter()
        .zip(&w)
        .filter(|(x, _)| x.fail.is_some())
        .fold(0.0, |a, (_, w)| a + w);
    let observed = obs
        .iter()
        .enumerate()
        .map(|(j, o)| {
            let moments = |wt: &dyn Fn(usize) -> f64| {
                let m: f64 = sc
                    .iter()
                    .enumerate()
                    .map(|(i, x)| wt(i) * x.at_obs[j])
                    .sum();
                let v: f64 = sc
                    .iter()
                    .enumerate()
                    .map(|(i, x)| wt(i) * (x.at_obs[j] - m).powi(2))
                    .sum();
                (m, v.max(0.0).sqrt())
            };
            let prior = moments(&|_| 1.0 / n);
            let post = moments(&|i| w[i]);
            ObservedPoint {
                s: o.s,
                observed: o.speed,
                prior,
                posterior: post,
            }
        })
        .collect();
    let warning = (ess < MIN_ESS).then(|| {
        format!(
            "the posterior rests on {ess:.1} effective samples of {}: the observations are far \
             from what the prior expects (compare `observed` with each point's prior mean and \
             sd) or too many and too sharp for importance weights; raise \
             monte_carlo.verification or --noise",
            sc.len()
        )
    });
    let k = ess.round().max(1.0) as usize;
    let fails = ((pf * k as f64).round() as usize).min(k);
    let mut ci = Share::of(k - fails, k);
    ci = Share {
        value: pf,
        ci95: (1.0 - ci.ci95.1, 1.0 - ci.ci95.0),
        samples: sc.len(),
    };
    let rmd_cdf = (0..=100)
        .map(|i| {
            let d = remaining * i as f64 / 100.0;
            let before = sc.iter().filter(|x| x.fail.is_some_and(|f| f <= d)).count() as f64 / n;
            let after = sc
                .iter()
                .zip(&w)
                .filter(|(x, _)| x.fail.is_some_and(|f| f <= d))
                .fold(0.0, |a, (_, w)| a + w);
            (d, before, after)
        })
        .collect();
    Ok(RestForecast {
        observations: obs.len(),
        position: (rest[0], last.s),
        remaining,
        samples: (sc.len(), ess),
        prior_pf,
        posterior_pf: ci,
        rmd_cdf,
        observed,
        warning,
    })
}

/// Weighted MMR_v of `path` on fresh samples given the observations made on `driven`.
#[allow(clippy::too_many_arguments)]
pub fn weighted_mmr(
    u: &UpdateSettings<'_>,
    model: &dyn SpeedModel,
    driven: &[[f64; 2]],
    obs: &[Observation],
    path: &[[f64; 2]],
    samples: usize,
    seed: u64,
) -> Result<MmrCheck> {
    let pts = speed_points(path, u.spacing);
    let sc = score(u, model, driven, obs, path, samples, seed)?;
    let ll: Vec<f64> = sc.iter().map(|x| x.ll).collect();
    let (w, ess) = weights(&ll);
    let along: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| {
            let alive = sc
                .iter()
                .zip(&w)
                .filter(|(x, _)| x.fail.is_none_or(|f| f > p.2))
                .fold(0.0, |a, (_, w)| a + w);
            (p.2, alive)
        })
        .collect();
    let min_point_smr = (0..pts.len())
        .map(|j| {
            sc.iter()
                .zip(&w)
                .filter(|(x, _)| x.mobile[j])
                .fold(0.0, |a, (_, w)| a + w)
        })
        .fold(1.0, f64::min);
    let value = along.last().map_or(1.0, |a| a.1);
    let k = ess.round().max(1.0) as usize;
    let ok = ((value * k as f64).round() as usize).min(k);
    let s = Share::of(ok, k);
    Ok(MmrCheck {
        mmr_v: Share {
            value,
            ci95: s.ci95,
            samples: sc.len(),
        },
        along,
        min_point_smr,
    })
}
