//! The DENA model of the vertical acceleration (Sec. 5.2.3, Eqs. 5.11-5.27; Sec. 5.3.2,
//! Figs. 5.10-5.11): DENA with GP base models (DENA-GP, the dissertation's), DENA with the
//! MLP base (DENA-Net) and a single GP-NARX, trained on seven rides ([`super::rides`]) and
//! tested on the eighth.
//!
//! *Exogenous input: height increments.* Eq. 5.11 writes the acceleration as a function of
//! the heights `h_i, ..., h_{i-p}`. We feed the increments `u_k = h_k - h_{k-1}` (`u_0 = 0`)
//! instead. A model of absolute heights is not invariant to a constant height offset: the
//! planning map's mean height varies by metres (the knoll alone is 9 m high) and a GP of
//! absolute heights would read an offset terrain as unseen inputs, whereas the vehicle's
//! ride does not change when the whole terrain is lifted. The `p` increments of a window
//! carry the same information as the window's heights relative to its oldest one, i.e. the
//! profile the vehicle feels. A caller that steps a model along a path
//! ([`narx_ensemble::NarxModel::step_batch`]) must therefore pass, per sample and point, the
//! height there minus the height at the previous point (`ds` m back along the path), and
//! start the windows at 0 (`start_windows(&vec![0.0; n])`: level ground, at rest).
//!
//! *Lags.* `p = q = 5` (Sec. 5.3.2: "the optimal number of lags ... five") with lead 0: the
//! window ends at the current point, so the model can be stepped point by point on a tree
//! (a lead would need the path beyond the node). The cluster count `Q` comes from the
//! Dirichlet-process mixture (the dissertation found 2).
//!
//! *Output delay.* The heights are sampled under the vehicle's CoM, but the CoM's heave at
//! `s` answers the front axle's terrain at `s + 1.7 m` (HMMWV), which a lead-0 window does
//! not hold. Such a model must guess the coming input from its own past outputs: it is
//! nearly autoregressive, and its recursion rings and drifts. The study therefore trains
//! the models to give, at path point `k`, the acceleration at point `k - d` (`a'_k =
//! a_(k-d)`, [`rides::delayed`]; `d = output_delay = 2` steps of 1 m): the window then ends
//! at the front axle. This is a lead of `d` re-indexed, and it keeps lead 0, so
//! `step_batch` steps it unchanged; a planner's step at point `k` returns the acceleration
//! `d` points back (`MMR_a`, the maximum over the path, is unchanged but for the last `d`
//! points, whose accelerations a child edge or a straight continuation would give). Probe
//! (seeds 2024, 1, 7; recursions from rest; default GP options): with `d = 0` DENA-GP's
//! largest `|a|` on the smooth training rides P1-P2 was 2.7-8.3 m/s^2 where the simulator
//! gave 1.9-2.5, and its test RMSE 2.8-5.3 m/s^2; with `d = 2`, 1.2-2.9 and 2.9-3.6
//! (2.2-3.6 with the regularisation below); `d = 3` was no better. `output_delay: 0` gives
//! the literal reading.
//!
//! *Regularisation.* The recursion feeds predictions back, so an interpolating GP (noise
//! ratio down to 1e-8) amplifies its own errors; the GP base models use a noise ratio of at
//! least 1e-2 of the output variance and the Matern 5/2 kernel (the acceleration has kinks
//! at landings), the networks a weight decay of 1e-3. In the probe, with `d = 2` or 3,
//! GP-NARX without it reached 16-31 m/s^2 on the smooth stretches of some rides (seed 1),
//! with it at most 11; DENA-GP's smooth maxima fell a little further.
//!
//! *Scores.* Root-mean-square error on the test path of the recursive prediction (Eq. 2.26)
//! started from the true first accelerations (as in Ch. 2), and of the one started from rest
//! (zero accelerations), which is how a planner starts it; per feature of the map; and, per
//! ride, the largest predicted `|a|` on smooth terrain against the simulator's (a planner
//! reads `|a| > a_th` as failure).
//!
//! *Cost.* The planners call `step_batch` once per path point for every Monte Carlo sample,
//! so its time for `step_samples` (5000) samples is measured (median of a few calls).

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;
use narx_ensemble::{Exogenous, Method, ModelFile, NarxModel};
use ormp_viz::{LegendKind, Overlay, categorical_color};
use serde::Serialize;
use terrain_field::Grid;

use super::config::{Ch5Config, DISSERTATION_CLUSTERS};
use super::figures::{self, push};
use super::map::{Ch5Map, Region};
use super::rides::{self, RegionAccel, Ride, RideStats};
use crate::ch4::output::spinner;

/// The exogenous input of every model of the study (module docs); recorded in the model
/// files.
pub const INPUT: Exogenous = Exogenous::Increments;

/// The methods trained, in the order of [`AccelStage::models`].
pub const METHODS: [Method; 3] = [Method::DenaGp, Method::DenaNet, Method::GpNarx];

/// One trained model and its scores.
#[derive(Debug, Clone)]
pub struct AccelModel {
    /// The method.
    pub method: Method,
    /// The model (exogenous input: height increments, module docs).
    pub model: NarxModel,
    /// Its numbers.
    pub score: AccelScore,
}

/// A model's numbers.
#[derive(Debug, Clone, Serialize)]
pub struct AccelScore {
    /// The method's label.
    pub method: String,
    /// Test RMSE from the true first accelerations (m/s^2).
    pub rmse: f64,
    /// Test RMSE from rest (zero first accelerations).
    pub rmse_from_rest: f64,
    /// Largest predicted `|a|` on the test path (m/s^2).
    pub max_abs_predicted: f64,
    /// Per feature of the test path: samples, RMSE, largest true and predicted `|a|`.
    pub by_region: Vec<RegionScore>,
    /// Per ride (the seven training rides and the test ride), recursively from rest: the
    /// largest true and predicted `|a|` on the smooth terrain and overall. A planner reads
    /// `|a| > a_th` as failure, so a model that rings on smooth terrain would fail paths
    /// that the simulator passes.
    pub rides: Vec<RideMaxima>,
    /// Clusters `Q` (DENA).
    pub clusters: Option<usize>,
    /// Rows per cluster (DENA).
    pub cluster_sizes: Option<Vec<usize>>,
    /// Training time (s).
    pub train_s: f64,
    /// Median time of one `step_batch` call for `step_samples` samples (ms).
    pub step_batch_ms: f64,
    /// Its model file.
    pub file: String,
}

/// A model's error over one feature of the test path.
#[derive(Debug, Clone, Serialize)]
pub struct RegionScore {
    /// The feature.
    pub region: Region,
    /// Samples (predicted steps) on it.
    pub samples: usize,
    /// RMSE (m/s^2).
    pub rmse: f64,
    /// Largest true `|a|`.
    pub max_abs_true: f64,
    /// Largest predicted `|a|`.
    pub max_abs_predicted: f64,
}

/// A model's recursion along one ride.
#[derive(Debug, Clone, Serialize)]
pub struct RideMaxima {
    /// The path.
    pub path: String,
    /// Largest true `|a|` on its smooth samples (0 when none).
    pub smooth_true: f64,
    /// Largest predicted `|a|` there.
    pub smooth_predicted: f64,
    /// Largest true `|a|` (from step `w` on).
    pub all_true: f64,
    /// Largest predicted `|a|`.
    pub all_predicted: f64,
}

/// The feature of the point each step of a series delayed by `d` predicts.
fn delayed_regions(regions: &[Region], d: usize) -> Vec<Region> {
    (0..regions.len())
        .map(|k| regions[k.saturating_sub(d)])
        .collect()
}

/// The maxima of `model`'s recursion from rest along every ride (steps `w..` of the series
/// delayed by `d`).
fn ride_maxima(
    model: &NarxModel,
    all: &[Ride],
    w: usize,
    d: usize,
) -> anyhow::Result<Vec<RideMaxima>> {
    all.iter()
        .map(|r| {
            let s = &rides::delayed(&r.series, d);
            let regions = delayed_regions(&r.regions, d);
            let w = w.min(s.len());
            let p = model.predict_mean(&s.u, &vec![0.0; w])?;
            let mx = |v: &[f64], smooth: bool| {
                (w..v.len())
                    .filter(|&k| !smooth || regions[k] == Region::Smooth)
                    .map(|k| v[k].abs())
                    .fold(0.0, f64::max)
            };
            Ok(RideMaxima {
                path: r.path.name.clone(),
                smooth_true: mx(&s.a, true),
                smooth_predicted: mx(&p, true),
                all_true: mx(&s.a, false),
                all_predicted: mx(&p, false),
            })
        })
        .collect()
}

/// Per feature of `regions`, the error of `pred` against `truth` from step `w` on.
fn region_scores(regions: &[Region], pred: &[f64], truth: &[f64], w: usize) -> Vec<RegionScore> {
    Region::ALL
        .iter()
        .filter_map(|&r| {
            let idx: Vec<usize> = (w..truth.len()).filter(|&k| regions[k] == r).collect();
            if idx.is_empty() {
                return None;
            }
            let p: Vec<f64> = idx.iter().map(|&k| pred[k]).collect();
            let t: Vec<f64> = idx.iter().map(|&k| truth[k]).collect();
            let mx = |v: &[f64]| v.iter().map(|a| a.abs()).fold(0.0, f64::max);
            Some(RegionScore {
                region: r,
                samples: idx.len(),
                rmse: narx_ensemble::rmse(&p, &t),
                max_abs_true: mx(&t),
                max_abs_predicted: mx(&p),
            })
        })
        .collect()
}

/// The numbers of the acceleration stage.
#[derive(Debug, Clone, Serialize)]
pub struct AccelSummary {
    /// Exogenous input.
    pub input: String,
    /// Lags `(p, q, lead)`.
    pub lags: (usize, usize, usize),
    /// Sample spacing (m).
    pub ds: f64,
    /// Training and test paths.
    pub paths: Vec<String>,
    /// Training rows.
    pub training_samples: usize,
    /// Test samples.
    pub test_samples: usize,
    /// Steps given to every recursion before it predicts.
    pub warmup: usize,
    /// Output delay `d` (steps): step `k` of a model predicts the acceleration at path point
    /// `k - d` (module docs).
    pub output_delay: usize,
    /// Largest true `|a|` on the test path.
    pub test_max_abs: f64,
    /// Per feature, the rides' accelerations.
    pub regions: Vec<RegionAccel>,
    /// Per ride.
    pub rides: Vec<RideStats>,
    /// Per model.
    pub models: Vec<AccelScore>,
    /// The dissertation's cluster count.
    pub dissertation_clusters: usize,
    /// Samples of the timed step.
    pub step_samples: usize,
}

/// The acceleration models and their record: what the planning half uses.
#[derive(Debug, Clone)]
pub struct AccelStage {
    /// The models' exogenous input ([`INPUT`]: height increments).
    pub input: Exogenous,
    /// Output delay `d` (steps of `ds`): the output of the step at path point `k` is the
    /// acceleration at point `k - d` (module docs).
    pub output_delay: usize,
    /// DENA-GP, DENA-Net, GP-NARX ([`METHODS`]).
    pub models: Vec<AccelModel>,
    /// Their numbers.
    pub summary: AccelSummary,
}

impl AccelStage {
    /// The model of `method`, if trained.
    pub fn model(&self, method: Method) -> Option<&NarxModel> {
        self.models
            .iter()
            .find(|m| m.method == method)
            .map(|m| &m.model)
    }
}

/// The file name of a method's model.
pub fn model_file_name(m: Method) -> String {
    format!("accel_{}.ron", m.name().replace('-', "_"))
}

/// Builds the terrain, rides the paths, trains and scores the models, times `step_batch`,
/// and writes the models, Figs. 5.10-5.11 and their CSVs into `dir`.
pub fn build_accel_models(
    cfg: &Ch5Config,
    map: &Ch5Map,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<AccelStage> {
    let sp = spinner("terrain realization");
    let terrain = rides::realization(cfg, map)?;
    sp.finish_and_clear();
    terrain_field::asc::write_asc(dir.join("terrain_realization.asc"), &terrain)?;
    push(outputs, "terrain_realization.asc");
    let paths = rides::training_paths(cfg);
    let sp = spinner("rides (8 paths)");
    let all = rides::ride_paths(cfg, map, &terrain, &paths)?;
    sp.finish_and_clear();
    let (region_accel, ride_stats) = rides::ride_stats(&all, cfg.a_th);
    let (train, test) = all.split_at(all.len() - 1);
    let test = &test[0];
    let d = cfg.output_delay;
    let train_series: Vec<narx_ensemble::Series> =
        train.iter().map(|r| rides::delayed(&r.series, d)).collect();
    let mut models = Vec::new();
    for m in METHODS {
        let sp = spinner(&format!("training {}", m.label()));
        let t = Instant::now();
        let model = narx_ensemble::train(m, &train_series, &cfg.train, cfg.seed)
            .with_context(|| format!("training {}", m.label()))?;
        let secs = t.elapsed().as_secs_f64();
        sp.finish_and_clear();
        models.push((m, model, secs));
    }
    let warmup = models
        .iter()
        .map(|(_, m, _)| m.first_step())
        .max()
        .unwrap_or(0);
    let w = warmup.min(test.series.len());
    let s = &rides::delayed(&test.series, d);
    let regions = delayed_regions(&test.regions, d);
    let mut out = Vec::new();
    let mut preds = Vec::new();
    for (m, model, secs) in models {
        let pred = model.predict_path(&s.u, &s.a[..w])?;
        let rest = model.predict_mean(&s.u, &vec![0.0; w])?;
        let sp = spinner(&format!("timing {} step_batch", m.label()));
        let step_ms = time_step_batch(&model, &s.u, cfg.step_samples, cfg.step_repeats)?;
        sp.finish_and_clear();
        let file = model_file_name(m);
        ModelFile::new(
            m,
            cfg.train.lags,
            Some(cfg.ds),
            train_series.len(),
            model.clone(),
        )
        .with_input(INPUT)
        .save(&dir.join(&file))?;
        push(outputs, &file);
        let (clusters, sizes) = match &model {
            NarxModel::Dena(d) => (Some(d.clusters()), Some(d.report.cluster_sizes.clone())),
            _ => (None, None),
        };
        let score = AccelScore {
            method: m.label().into(),
            rmse: narx_ensemble::rmse(&pred.mean[w..], &s.a[w..]),
            rmse_from_rest: narx_ensemble::rmse(&rest[w..], &s.a[w..]),
            max_abs_predicted: pred.mean[w..].iter().map(|a| a.abs()).fold(0.0, f64::max),
            by_region: region_scores(&regions, &pred.mean, &s.a, w),
            rides: ride_maxima(&model, &all, w, d)?,
            clusters,
            cluster_sizes: sizes,
            train_s: secs,
            step_batch_ms: step_ms,
            file,
        };
        preds.push((m, pred));
        out.push(AccelModel {
            method: m,
            model,
            score,
        });
    }
    let summary = AccelSummary {
        input: "height increments u_k = h_k - h_(k-1), u_0 = 0 (module docs of ch5::accel)".into(),
        lags: (cfg.train.lags.p, cfg.train.lags.q, cfg.train.lags.lead),
        ds: cfg.ds,
        paths: paths.iter().map(|p| p.name.clone()).collect(),
        training_samples: train_series.iter().map(|s| s.len()).sum(),
        test_samples: s.len(),
        warmup: w,
        output_delay: d,
        test_max_abs: s.a.iter().map(|a| a.abs()).fold(0.0, f64::max),
        regions: region_accel,
        rides: ride_stats,
        models: out.iter().map(|m| m.score.clone()).collect(),
        dissertation_clusters: DISSERTATION_CLUSTERS,
        step_samples: cfg.step_samples,
    };
    write_figures(cfg, map, &terrain, &all, &preds, &summary, dir, outputs)?;
    Ok(AccelStage {
        input: INPUT,
        output_delay: d,
        models: out,
        summary,
    })
}

/// The median time (ms) of one `step_batch` call for `n` samples, whose increments are
/// taken along `u` at a different offset per sample (after a warm-up of one window).
pub fn time_step_batch(
    model: &NarxModel,
    u: &[f64],
    n: usize,
    repeats: usize,
) -> anyhow::Result<f64> {
    let mut w = model.start_windows(&vec![0.0; n])?;
    let (hu, _) = model.step_history()?;
    let len = u.len().max(1);
    let mut h = vec![0.0; n];
    let mut out = vec![0.0; n];
    let mut times = Vec::new();
    for step in 0..hu + repeats.max(1) {
        for (s, v) in h.iter_mut().enumerate() {
            *v = u.get((s * 7 + step) % len).copied().unwrap_or(0.0);
        }
        let t = Instant::now();
        model.step_batch(&mut w, &h, &mut out)?;
        if step >= hu {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

/// Fig. 5.10 (the terrain with the eight paths) and Fig. 5.11 (the test path), with the
/// test path's CSV.
#[allow(clippy::too_many_arguments)]
fn write_figures(
    cfg: &Ch5Config,
    map: &Ch5Map,
    terrain: &Grid<f64>,
    all: &[Ride],
    preds: &[(Method, narx_ensemble::PathPrediction)],
    summary: &AccelSummary,
    dir: &Path,
    outputs: &mut Vec<String>,
) -> anyhow::Result<()> {
    let stride = (2.0 / terrain.cellsize()).round().max(1.0) as usize;
    let mut overlays = vec![figures::contour_overlay(
        terrain,
        1.0,
        stride,
        "contours (1 m)",
    )];
    let mut feat = super::map::feature_overlays(map)?;
    feat.truncate(1);
    for f in &mut feat {
        f.label = Some("rough patch".into());
    }
    overlays.extend(feat);
    for (k, r) in all.iter().enumerate() {
        let mut o = Overlay::path(
            r.path.points.clone(),
            categorical_color(k),
            r.path.name.clone(),
        );
        o.width = if k + 1 == all.len() { 4 } else { 2 };
        overlays.push(o);
    }
    figures::raster(
        terrain,
        "mu(x) + one realization of the height field, cf. Fig. 5.10",
        "height (m)",
        LegendKind::Continuous {
            min: None,
            max: None,
        },
        &overlays,
        &dir.join("fig_5_10_terrain_paths.png"),
    )?;
    push(outputs, "fig_5_10_terrain_paths.png");
    let Some(test) = all.last() else {
        return Ok(());
    };
    let s = &test.series;
    let d = summary.output_delay;
    let from = summary.warmup.saturating_sub(d);
    let mut series = vec![figures::series("simulator", cfg.ds, &s.a, 0)];
    let aligned: Vec<(Vec<f64>, Vec<f64>)> = preds
        .iter()
        .map(|(_, p)| (rides::aligned(&p.mean, d), rides::aligned(&p.std, d)))
        .collect();
    for (((m, _), sc), (mean, _)) in preds.iter().zip(&summary.models).zip(&aligned) {
        series.push(figures::series(
            &format!("{} (RMSE {:.2})", m.label(), sc.rmse),
            cfg.ds,
            mean,
            from,
        ));
    }
    let len = s.len() as f64 * cfg.ds;
    for sign in [1.0, -1.0] {
        series.push(ormp_viz::Series {
            name: if sign > 0.0 {
                format!("+a_th = {} m/s^2", cfg.a_th)
            } else {
                "-a_th".into()
            },
            points: vec![(0.0, sign * cfg.a_th), (len, sign * cfg.a_th)],
        });
    }
    figures::chart(
        &dir.join("fig_5_11_test_path.png"),
        &format!(
            "Test path {}: DENA vs GP-NARX, cf. Fig. 5.11",
            test.path.name
        ),
        "distance along the path (m)",
        "vertical acceleration (m/s^2)",
        series,
    )?;
    figures::chart(
        &dir.join("fig_5_11b_test_heights.png"),
        "Test path: terrain height and its increments (the models' input)",
        "distance along the path (m)",
        "m",
        vec![
            figures::series("height (m)", cfg.ds, &test.heights, 0),
            figures::series("increment per ds (m)", cfg.ds, &s.u, 0),
        ],
    )?;
    let mut csv = String::from("s_m,region,height,increment,a_simulator");
    for (m, _) in preds {
        csv.push_str(&format!(",{0},{0}_sd", m.name()));
    }
    csv.push('\n');
    for k in 0..s.len() {
        csv.push_str(&format!(
            "{},{},{},{},{}",
            k as f64 * cfg.ds,
            test.regions[k].name(),
            test.heights[k],
            s.u[k],
            s.a[k]
        ));
        for (mean, sd) in &aligned {
            match (mean.get(k), sd.get(k)) {
                (Some(m), Some(s)) if k >= from => csv.push_str(&format!(",{m},{s}")),
                _ => csv.push_str(",,"),
            }
        }
        csv.push('\n');
    }
    ormp_core::fsio::write_atomic(dir.join("fig_5_11_test_path.csv"), csv.as_bytes())?;
    for f in [
        "fig_5_11_test_path.png",
        "fig_5_11b_test_heights.png",
        "fig_5_11_test_path.csv",
    ] {
        push(outputs, f);
    }
    Ok(())
}
