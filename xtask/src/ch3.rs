//! Case study `ch3` (dissertation Sec. 3.3): MMR of a path over the Ch. 3 slope and soil maps
//! with the analytic model of Eq. 3.42 and Table 3.1; SILK against brute-force Monte Carlo
//! (Fig. 3.13); a failing realization hidden from a particle filter that observes the slope
//! and the speed along the path; the failure-probability history (Fig. 3.17), the RMD CDF
//! history (Fig. 3.18) and the posterior of the soil parameters against the hidden truth
//! (Fig. 3.16).
//!
//! *Threshold.* The maps are seeded stand-ins for the dissertation's (see [`crate::synth`]):
//! the path crosses other IDs than the dissertation's, and with its `e = 2 m/s` the path's
//! failure probability is not the published 0.1022. So that the study has failures to find
//! and a failing realization to hide, the threshold is calibrated: `e` is the 10.22 %
//! quantile of the per-sample minimum speed along the path (midway between two samples, so
//! that none lies on the limit state), which makes the Monte Carlo `Pf` 0.1022 on these
//! maps. The failure probability at `e = 2` is reported beside it.

use std::path::Path;

use anyhow::{Context as _, bail};
use bayes_update::PathFilterOptions;
use mission::mmr::path_points;
use mission::update::{Observations, UpdateOptions, run_update, write_update};
use ormp_core::streams::{Streams, domains};
use ormp_viz::{LineChart, Series, line_chart};
use rand_distr::{Distribution, StandardNormal};
use reliability::mmr::{Eq342, PathMmr, SilkOptions, silk};
use reliability::smr::SpeedModel;
use serde::Serialize;
use terrain_field::tables::builtin::table_3_1;

use crate::synth::{Ch3MapConfig, ch3_maps};

/// The dissertation's numbers (Sec. 3.3).
pub mod dissertation {
    /// Mission failure probability of its path (MCS and SILK, Fig. 3.13).
    pub const PF: f64 = 0.1022;
    /// SILK's added calls beyond the 15 initial points.
    pub const ADDED_CALLS: usize = 4;
    /// The hidden realization's first failing point (Fig. 3.14).
    pub const FAILURE_POINT: usize = 232;
    /// Where `Pf | v` rises close to 1 (Fig. 3.17).
    pub const PF_NEAR_ONE_AT: usize = 30;
}

/// Settings of the `ch3` study. Every number is written down; there is no `Default`.
#[derive(Debug, Clone, Serialize)]
pub struct Ch3Config {
    /// Seed of every random choice.
    pub seed: u64,
    /// The map generator.
    pub map: Ch3MapConfig,
    /// Path start and end (map units = cells).
    pub from: (f64, f64),
    /// Path end.
    pub to: (f64, f64),
    /// Points on the path.
    pub points: usize,
    /// Monte Carlo samples (and SILK's realizations).
    pub samples: usize,
    /// SILK's initial points.
    pub silk_initial: usize,
    /// The failure probability the threshold is calibrated to (module docs).
    pub target_pf: f64,
    /// The dissertation's threshold, reported beside the calibrated one.
    pub nominal_threshold: f64,
    /// Particles of the filter.
    pub particles: usize,
    /// Standard deviation of a speed observation (m/s).
    pub noise_std: f64,
    /// Points after which the posterior is compared with the truth (Fig. 3.16).
    pub posterior_at: usize,
    /// Scenario `inside_a_patch`: the hidden failure lies at least this many points into a
    /// run of one soil ID (module docs).
    pub patch_lead: usize,
}

impl Ch3Config {
    /// The dissertation's sizes.
    pub fn full(seed: u64) -> Self {
        Ch3Config {
            seed,
            map: Ch3MapConfig::DISSERTATION,
            from: (250.0, 150.0),
            to: (900.0, 450.0),
            points: 400,
            samples: 10_000,
            silk_initial: 15,
            target_pf: dissertation::PF,
            nominal_threshold: 2.0,
            particles: 2000,
            noise_std: 0.02,
            posterior_at: 50,
            patch_lead: 25,
        }
    }

    /// A small version for CI (the quick maps, a fifth of the path).
    pub fn quick(seed: u64) -> Self {
        Ch3Config {
            map: crate::maps::MapsConfig::quick(seed).ch3,
            from: (50.0, 30.0),
            to: (180.0, 90.0),
            points: 80,
            samples: 2000,
            particles: 500,
            posterior_at: 20,
            patch_lead: 10,
            ..Ch3Config::full(seed)
        }
    }
}

/// What the study found (printed and in `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Ch3Summary {
    /// Monte Carlo `Pf` at the nominal threshold.
    pub pf_at_nominal: f64,
    /// The calibrated threshold (m/s).
    pub threshold: f64,
    /// Monte Carlo `Pf` and its standard error at the calibrated threshold.
    pub mcs_pf: f64,
    /// Its standard error.
    pub mcs_se: f64,
    /// SILK's `Pf`, calls (initial included) and whether it converged.
    pub silk_pf: f64,
    /// SILK's model calls.
    pub silk_calls: usize,
    /// Whether SILK's stopping rule held.
    pub silk_converged: bool,
    /// `|Pf_SILK - Pf_MCS| / se`.
    pub silk_error_in_se: f64,
    /// The hidden-realization scenarios.
    pub scenarios: Vec<ScenarioSummary>,
}

/// What the filter did on one hidden realization.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioSummary {
    /// `nearest_232` or `inside_a_patch`.
    pub name: String,
    /// The hidden realization (sample index).
    pub hidden_sample: usize,
    /// Its first failing point (from 1).
    pub failure_point: usize,
    /// The soil ID there.
    pub soil_id: i32,
    /// Points of that soil ID the vehicle crossed just before.
    pub points_in_patch_before: usize,
    /// `Pf` before any observation.
    pub prior_pf: f64,
    /// First number of finished points after which `Pf | v > 0.5`.
    pub pf_above_half_at: Option<usize>,
    /// First number of finished points after which `Pf | v > 0.9`.
    pub pf_above_09_at: Option<usize>,
    /// `Pf | v` at the last point before the failure.
    pub pf_last: f64,
    /// Fraction of the soil parameters' truths inside their posterior 95 % intervals over
    /// the first `posterior_at` points.
    pub posterior_coverage: f64,
    /// Per soil parameter, the mean absolute error of the posterior mean over those points,
    /// and of the prior mean.
    pub posterior_mae: Vec<(String, f64, f64)>,
}

/// Runs the study into `dir`.
pub fn run(cfg: &Ch3Config, dir: &Path) -> anyhow::Result<Ch3Summary> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let table = table_3_1();
    let maps = ch3_maps(&cfg.map, cfg.seed)?;
    let n = cfg.points;
    let xy: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            [
                cfg.from.0 + t * (cfg.to.0 - cfg.from.0),
                cfg.from.1 + t * (cfg.to.1 - cfg.from.1),
            ]
        })
        .collect();
    let points = path_points(&xy, Some(&maps.slope_ids), &maps.soil_ids, &table)
        .context("the Ch. 3 path on these maps (another --seed may avoid the water)")?;
    write_path(dir, &xy, &points)?;

    // Monte Carlo at the nominal threshold, then the calibration on the same samples.
    let mut nominal = PathMmr::new(&table, cfg.nominal_threshold, cfg.samples, cfg.seed)?;
    nominal.extend(&Eq342, &points)?;
    let min_speed = min_speeds(nominal.fields())?;
    let mut sorted = min_speed.clone();
    sorted.sort_by(f64::total_cmp);
    // Midway between the k-th and (k+1)-th smallest minimum speed: exactly k samples fail,
    // and none lies on the limit state (a sample whose speed equals `e` would stay
    // uncertain to any surrogate).
    let k = ((cfg.target_pf * cfg.samples as f64) as usize).clamp(1, cfg.samples - 1);
    let e = 0.5 * (sorted[k - 1] + sorted[k]);
    let mut mcs = PathMmr::new(&table, e, cfg.samples, cfg.seed)?;
    mcs.extend(&Eq342, &points)?;
    let truth = mcs.estimate().failure;
    let se = (truth.pf * (1.0 - truth.pf) / cfg.samples as f64).sqrt();

    // SILK on the same realizations (Fig. 3.13).
    let silk_options = SilkOptions {
        initial: cfg.silk_initial,
        seed: cfg.seed,
        ..SilkOptions::default()
    };
    let sr = silk(mcs.fields(), e, &Eq342, &silk_options)?;
    write_silk(dir, &sr.history, truth.pf, cfg.silk_initial)?;

    // The hidden failing realizations (module docs): first failure nearest the
    // dissertation's share of the path (point 232 of 400), any failure or one at least
    // `patch_lead` points into a run of one soil ID.
    let want = dissertation::FAILURE_POINT * n / 400;
    let lead = |k: usize| patch_lead(&points, k);
    let pick = |min_lead: usize| {
        mcs.first_failures()
            .enumerate()
            .filter_map(|(s, f)| f.map(|k| (s, k)))
            .filter(|&(_, k)| lead(k) >= min_lead)
            .min_by_key(|&(s, k)| (k.abs_diff(want), s))
    };
    let model = sr.model();
    let mut scenarios = Vec::new();
    for (name, min_lead) in [("nearest_232", 0), ("inside_a_patch", cfg.patch_lead)] {
        let Some((hidden, fail_at)) = pick(min_lead) else {
            println!("  no failing sample for scenario {name}; skipped");
            continue;
        };
        let sub = dir.join(name);
        if sub.exists() {
            // No stale figures of an earlier run beside this one's.
            std::fs::remove_dir_all(&sub)
                .with_context(|| format!("cannot clear {}", sub.display()))?;
        }
        let h = Hidden {
            sample: hidden,
            fail_at,
        };
        scenarios.push(scenario(cfg, &sub, name, &mcs, &model, &points, e, h)?);
    }
    let summary = Ch3Summary {
        pf_at_nominal: nominal.estimate().failure.pf,
        threshold: e,
        mcs_pf: truth.pf,
        mcs_se: se,
        silk_pf: sr.failure.pf,
        silk_calls: sr.calls,
        silk_converged: sr.converged,
        silk_error_in_se: (sr.failure.pf - truth.pf).abs() / se.max(f64::MIN_POSITIVE),
        scenarios,
    };
    ormp_core::fsio::write_atomic(
        dir.join("summary.json"),
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    print_summary(&summary, cfg);
    crate::write_manifest(dir, "ch3", cfg, &list_outputs(dir)?)?;
    Ok(summary)
}

/// The hidden realization of a scenario.
#[derive(Debug, Clone, Copy)]
struct Hidden {
    sample: usize,
    fail_at: usize,
}

/// One hidden realization: observations up to the point before its failure (slope exactly,
/// speed with noise), the filter on the SILK surrogate, its files in `dir`.
#[allow(clippy::too_many_arguments)]
fn scenario(
    cfg: &Ch3Config,
    dir: &Path,
    name: &str,
    mcs: &PathMmr,
    model: &dyn SpeedModel,
    points: &[reliability::mmr::PathPoint],
    e: f64,
    h: Hidden,
) -> anyhow::Result<ScenarioSummary> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let table = table_3_1();
    let n = points.len();
    let truth_rows: Vec<Vec<f64>> = (0..n).map(|k| mcs.fields().row(h.sample, k)).collect();
    let truth_speed: Vec<f64> = truth_rows
        .iter()
        .map(|r| Eq342::speed(&[r[0], r[1], r[2], r[3]]))
        .collect();
    write_truth(dir, &truth_rows, &truth_speed, e)?;
    let mut rng = Streams::new(cfg.seed)
        .domain(domains::PATH_UPDATE)
        .stream(u64::MAX - h.sample as u64);
    let obs = Observations {
        observed: vec![0],
        points: (0..h.fail_at)
            .map(|k| {
                let z: f64 = StandardNormal.sample(&mut rng);
                bayes_update::PointObservation {
                    speeds: vec![truth_speed[k] + cfg.noise_std * z],
                    inputs: vec![truth_rows[k][0]],
                }
            })
            .collect(),
    };
    write_observations(dir, &obs)?;
    let options = UpdateOptions {
        filter: PathFilterOptions {
            particles: cfg.particles,
            noise_std: cfg.noise_std,
            // The filter's own realizations, independent of the hidden one's samples.
            seed: cfg.seed ^ 0x5eed_f117,
            ..PathFilterOptions::default()
        },
        forecast_every: 1,
    };
    let bar = crate::ch4::output::bar(obs.points.len() as u64, &format!("ch3 {name}"));
    let report = run_update(model, &table, points, e, &obs, &options, &mut |k| {
        bar.set_position(k as u64)
    })?;
    bar.finish_and_clear();
    write_update(&report, dir)?;
    let (coverage, mae) =
        write_posterior(dir, &report, &truth_rows, &table, points, cfg.posterior_at)?;
    let first_above = |p: f64| {
        report
            .forecasts
            .iter()
            .find(|f| f.pf > p)
            .map(|f| f.finished)
    };
    let k = h.fail_at;
    let lead = patch_lead(points, k);
    Ok(ScenarioSummary {
        name: name.into(),
        hidden_sample: h.sample,
        failure_point: k + 1,
        soil_id: points[k].soil_id,
        points_in_patch_before: lead,
        prior_pf: report.prior.pf,
        pf_above_half_at: first_above(0.5),
        pf_above_09_at: first_above(0.9),
        pf_last: report.forecasts.last().map_or(report.prior.pf, |f| f.pf),
        posterior_coverage: coverage,
        posterior_mae: mae,
    })
}

fn write_observations(dir: &Path, obs: &Observations) -> anyhow::Result<()> {
    let mut t = String::from("point,speed,slope\n");
    for (k, o) in obs.points.iter().enumerate() {
        for v in &o.speeds {
            t.push_str(&format!("{},{v},{}\n", k + 1, o.inputs[0]));
        }
    }
    ormp_core::fsio::write_atomic(dir.join("observations.csv"), t.as_bytes())?;
    Ok(())
}

/// How many points just before point `k` share its soil ID.
fn patch_lead(points: &[reliability::mmr::PathPoint], k: usize) -> usize {
    (0..k)
        .rev()
        .take_while(|&i| points[i].soil_id == points[k].soil_id)
        .count()
}

/// Per sample, the smallest Eq. 3.42 speed along the path.
fn min_speeds(fields: &reliability::mmr::PathFields) -> anyhow::Result<Vec<f64>> {
    let (n, d, pts) = (fields.samples(), fields.dim(), fields.points().len());
    let mut out = vec![f64::INFINITY; n];
    let tile = 256;
    for s0 in (0..n).step_by(tile) {
        let len = tile.min(n - s0);
        let rows = fields.tile_rows((0, pts), (s0, len));
        let mut v = vec![0.0; len];
        for block in rows.chunks(len * d) {
            Eq342.predict(block, &mut v, None)?;
            for (o, x) in out[s0..s0 + len].iter_mut().zip(&v) {
                *o = o.min(*x);
            }
        }
    }
    Ok(out)
}

fn write_path(
    dir: &Path,
    xy: &[[f64; 2]],
    points: &[reliability::mmr::PathPoint],
) -> anyhow::Result<()> {
    let mut t = String::from("x,y\n");
    let mut ids = String::from("point,slope_id,soil_id\n");
    for (k, (p, q)) in xy.iter().zip(points).enumerate() {
        t.push_str(&format!("{},{}\n", p[0], p[1]));
        ids.push_str(&format!(
            "{},{},{}\n",
            k + 1,
            q.slope_id.unwrap_or(-1),
            q.soil_id
        ));
    }
    ormp_core::fsio::write_atomic(dir.join("path.csv"), t.as_bytes())?;
    ormp_core::fsio::write_atomic(dir.join("path_ids.csv"), ids.as_bytes())?;
    Ok(())
}

fn chart(path: &Path, title: &str, x: &str, y: &str, series: Vec<Series>) -> anyhow::Result<()> {
    let c = LineChart {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        size: (900, 500),
    };
    line_chart(&c, path).with_context(|| format!("drawing {}", path.display()))
}

fn write_silk(
    dir: &Path,
    history: &[reliability::mmr::SilkIteration],
    mcs_pf: f64,
    initial: usize,
) -> anyhow::Result<()> {
    let mut t = String::from("calls,added,pf,eps_max,uncertain\n");
    for h in history {
        t.push_str(&format!(
            "{},{},{},{},{}\n",
            h.calls,
            h.calls - initial,
            h.pf,
            h.eps_max,
            h.uncertain
        ));
    }
    ormp_core::fsio::write_atomic(dir.join("silk_history.csv"), t.as_bytes())?;
    let added: Vec<(f64, f64)> = history
        .iter()
        .map(|h| ((h.calls - initial) as f64, h.pf))
        .collect();
    let last = added.last().map_or(0.0, |p| p.0);
    chart(
        &dir.join("fig_3_13_silk.png"),
        "Mission failure probability against added calls (Fig. 3.13)",
        "added model calls",
        "Pf",
        vec![
            Series {
                name: "SILK".into(),
                points: added,
            },
            Series {
                name: "MCS, 10^4 samples".into(),
                points: vec![(0.0, mcs_pf), (last.max(1.0), mcs_pf)],
            },
        ],
    )
}

fn write_truth(dir: &Path, rows: &[Vec<f64>], speed: &[f64], e: f64) -> anyhow::Result<()> {
    let mut t = String::from("point,slope,cohesion,friction,density,speed\n");
    for (k, (r, v)) in rows.iter().zip(speed).enumerate() {
        t.push_str(&format!(
            "{},{},{},{},{},{v}\n",
            k + 1,
            r[0],
            r[1],
            r[2],
            r[3]
        ));
    }
    ormp_core::fsio::write_atomic(dir.join("hidden_truth.csv"), t.as_bytes())?;
    let n = speed.len() as f64;
    chart(
        &dir.join("fig_3_14_truth_speed.png"),
        "Speed of the hidden realization along the path (Fig. 3.14)",
        "point",
        "V (m/s)",
        vec![
            Series {
                name: "hidden realization".into(),
                points: speed
                    .iter()
                    .enumerate()
                    .map(|(k, v)| ((k + 1) as f64, *v))
                    .collect(),
            },
            Series {
                name: "threshold e".into(),
                points: vec![(1.0, e), (n, e)],
            },
        ],
    )
}

/// `posterior_50.csv` and one figure per soil parameter (Fig. 3.16); returns the truths'
/// coverage by the 95 % intervals and the posterior and prior mean absolute errors.
#[allow(clippy::type_complexity)]
fn write_posterior(
    dir: &Path,
    report: &mission::update::UpdateReport,
    truth: &[Vec<f64>],
    table: &terrain_field::tables::StatsTable,
    points: &[reliability::mmr::PathPoint],
    upto: usize,
) -> anyhow::Result<(f64, Vec<(String, f64, f64)>)> {
    let upto = upto.min(report.posteriors.len());
    if upto == 0 {
        bail!("no visited point to compare");
    }
    let mut t = String::from("point,input,mean,ci_lo,ci_hi,truth\n");
    let (mut inside, mut total) = (0usize, 0usize);
    let mut mae = Vec::new();
    for (k, name) in report.inputs.iter().enumerate().skip(1) {
        let (mut post_err, mut prior_err) = (0.0, 0.0);
        let mut series = vec![Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for p in &report.posteriors[..upto] {
            let y = truth[p.point][k];
            let (lo, hi) = p.ci95[k];
            t.push_str(&format!(
                "{},{name},{},{lo},{hi},{y}\n",
                p.point + 1,
                p.mean[k]
            ));
            inside += usize::from(lo <= y && y <= hi);
            total += 1;
            post_err += (p.mean[k] - y).abs();
            prior_err += (prior_mean(table, &points[p.point], k) - y).abs();
            let x = (p.point + 1) as f64;
            series[0].push((x, p.mean[k]));
            series[1].push((x, lo));
            series[2].push((x, hi));
            series[3].push((x, y));
        }
        mae.push((
            name.clone(),
            post_err / upto as f64,
            prior_err / upto as f64,
        ));
        let names = ["posterior mean", "2.5 %", "97.5 %", "hidden truth"];
        chart(
            &dir.join(format!("fig_3_16_{name}.png")),
            &format!("Posterior of {name} against the hidden truth (Fig. 3.16)"),
            "point",
            name,
            names
                .iter()
                .zip(series)
                .map(|(n, p)| Series {
                    name: (*n).into(),
                    points: p,
                })
                .collect(),
        )?;
    }
    ormp_core::fsio::write_atomic(dir.join("posterior_truth.csv"), t.as_bytes())?;
    Ok((inside as f64 / total as f64, mae))
}

/// The prior mean of soil input `k` (1-3, after the slope) at a path point: its ID's table
/// mean.
fn prior_mean(
    table: &terrain_field::tables::StatsTable,
    point: &reliability::mmr::PathPoint,
    k: usize,
) -> f64 {
    table
        .soil
        .id(point.soil_id)
        .map_or(f64::NAN, |s| s.values[k - 1].mean)
}

fn list_outputs(dir: &Path) -> anyhow::Result<Vec<String>> {
    let mut v: Vec<String> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "manifest.json")
        .collect();
    v.sort();
    Ok(v)
}

fn print_summary(s: &Ch3Summary, cfg: &Ch3Config) {
    use dissertation as d;
    println!(
        "Ch. 3 case study ({} points, {} samples)",
        cfg.points, cfg.samples
    );
    println!(
        "  Pf at e = {} m/s: {:.4} (dissertation {:.4} on its map)",
        cfg.nominal_threshold,
        s.pf_at_nominal,
        d::PF
    );
    println!(
        "  calibrated e = {:.4} m/s: MCS Pf {:.4} +/- {:.4}",
        s.threshold, s.mcs_pf, s.mcs_se
    );
    println!(
        "  SILK Pf {:.4} with {} calls ({} initial + {} added; dissertation +{}), {:.2} se \
         from MCS, converged {}",
        s.silk_pf,
        s.silk_calls,
        cfg.silk_initial,
        s.silk_calls - cfg.silk_initial,
        d::ADDED_CALLS,
        s.silk_error_in_se,
        s.silk_converged
    );
    for sc in &s.scenarios {
        println!(
            "  scenario {}: hidden realization {} fails at point {} (dissertation {}), soil {} \
             after {} points of it",
            sc.name,
            sc.hidden_sample,
            sc.failure_point,
            d::FAILURE_POINT,
            sc.soil_id,
            sc.points_in_patch_before
        );
        println!(
            "    Pf | v: prior {:.3}, > 0.5 after {:?} points, > 0.9 after {:?}, {:.3} at the \
             last point (dissertation: near 1 at about {})",
            sc.prior_pf,
            sc.pf_above_half_at,
            sc.pf_above_09_at,
            sc.pf_last,
            d::PF_NEAR_ONE_AT
        );
        println!(
            "    posterior 95 % intervals cover {:.0} % of the soil truths over the first {} \
             points",
            100.0 * sc.posterior_coverage,
            cfg.posterior_at
        );
        for (name, post, prior) in &sc.posterior_mae {
            println!("      {name}: mean |error| posterior {post:.4}, prior {prior:.4}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quick study end to end: SILK agrees with Monte Carlo on the same realizations,
    /// the filter's prior forecast is the planning-phase Pf, its files are written.
    #[test]
    fn quick_study_runs_and_agrees_with_monte_carlo() {
        let dir = tempfile::tempdir().expect("tmp");
        let cfg = Ch3Config::quick(2024);
        let s = run(&cfg, dir.path()).expect("study");
        assert!(s.silk_converged);
        assert!(s.silk_error_in_se < 3.0, "{}", s.silk_error_in_se);
        // The calibration hits its target up to the discreteness of the samples.
        assert!((s.mcs_pf - cfg.target_pf).abs() <= 1.0 / cfg.samples as f64 + 1e-12);
        let sc = s.scenarios.first().expect("a scenario");
        // Before any observation the filter's Pf is the Monte Carlo Pf on its own
        // realizations: within four standard errors of the study's.
        let se = (s.mcs_pf * (1.0 - s.mcs_pf) / cfg.particles as f64).sqrt();
        assert!(
            (sc.prior_pf - s.mcs_pf).abs() < 4.0 * se,
            "{} vs {}",
            sc.prior_pf,
            s.mcs_pf
        );
        assert!(sc.posterior_coverage > 0.8, "{}", sc.posterior_coverage);
        for f in [
            "fig_3_13_silk.png",
            "silk_history.csv",
            "summary.json",
            "manifest.json",
        ] {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        let sub = dir.path().join(&sc.name);
        for f in [
            "pf_history.csv",
            "rmd_cdf.csv",
            "posterior_truth.csv",
            "observations.csv",
        ] {
            assert!(sub.join(f).is_file(), "{f}");
        }
    }
}
