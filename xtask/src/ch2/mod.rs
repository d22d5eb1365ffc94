//! Case study `ch2` (dissertation Sec. 2.3): vertical acceleration of the HMMWV at full
//! throttle over random terrains, predicted by LSTM, GP-NARX, NARX-Net, DENA-GP, DENA-Net,
//! DENA-DIFF-GP and DENA-DIFF-Net; Table 2.2 (RMSE and mean absolute error over ten test
//! paths, 40 and 80 training paths), Table 2.1 (DENA-DIFF's lags per cluster), Fig. 2.11
//! (the Dirichlet process's cluster count), Fig. 2.13 (cluster weights along a test path) and
//! Figs. 2.14-2.20 (predictions and errors on a test path).
//!
//! *Terrain.* Gaussian, mean 0 m, standard deviation 0.26 m (Sec. 2.3.1), squared-exponential
//! correlation with length 8 m instead of the text's 0.5 m (DESIGN.md, known slips). Probe
//! rides over 300 m x 300 m maps (five paths, seed 3) gave, for the interval-mean acceleration
//! at 0.5 m spacing: 4 m: rms 12-14 m/s^2 and 1 kHz peaks of 150-310 m/s^2 (bump stops); 6 m:
//! rms 9-11, peaks 70-160; 8 m: rms 4.7-5.6, peaks 13-28; 10 m: rms 2.9-5.4, peaks 8-67. The
//! text's 0.5 m is a washboard no HMMWV crosses at full throttle. 8 m gives hills and hollows of
//! about 2 m over tens of metres (Fig. 2.8's "maximum variability of about 2 meters") and
//! accelerations on the scale of Table 2.2's errors (2-4 m/s^2), with quiet and rough stretches
//! on one path: the non-stationarity DENA is for.
//!
//! *Paths.* Eq. 2.36's starts and ends, see [`data::scenario_paths`]. *Series.* Sampled every
//! 0.5 m along the path ([`narx_ensemble::ride`]). *Recursion.* Every method starts from the
//! true accelerations of the first `w` steps (`w` the largest lag window of all methods) and
//! predicts the rest recursively (Eq. 2.26); errors are over the predicted steps.

pub mod data;
mod report;
#[cfg(test)]
mod tests;

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;
use narx_ensemble::net::{LstmParams, MlpParams};
use narx_ensemble::{GpNarxParams, Lags, Method, NarxModel, PathPrediction, TrainOptions};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::Serialize;

/// The dissertation's numbers.
pub mod dissertation {
    /// Table 2.2: (method label, RMSE 40, RMSE 80, MAE 40, MAE 80).
    pub const TABLE_2_2: [(&str, f64, f64, f64, f64); 7] = [
        ("LSTM", 4.194, 3.517, 3.027, 2.550),
        ("GP-NARX", 3.818, 3.822, 2.606, 2.613),
        ("NARX-Net", 2.938, 2.036, 2.116, 1.402),
        ("DENA-GP", 2.301, 1.921, 1.512, 1.314),
        ("DENA-Net", 3.723, 2.749, 2.717, 2.031),
        ("DENA-DIFF-GP", 2.003, 1.910, 1.306, 1.236),
        ("DENA-DIFF-Net", 2.942, 2.563, 2.717, 1.926),
    ];
    /// Table 2.1: lags per cluster, Scenario 1 (DENA-DIFF-Net, DENA-DIFF-GP).
    pub const TABLE_2_1: [(&str, [usize; 3]); 2] = [
        ("DENA-DIFF-Net", [20, 15, 5]),
        ("DENA-DIFF-GP", [19, 18, 20]),
    ];
    /// Clusters found in Scenario 1 (Fig. 2.11).
    pub const CLUSTERS: usize = 3;
}

/// One scenario: paths per map and the train/test split.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    /// Name (`scenario_1`).
    pub name: String,
    /// Nine paths per map (Scenario 2) or five (Scenario 1).
    pub nine_paths: bool,
    /// Training paths.
    pub train: usize,
    /// Test paths.
    pub test: usize,
}

/// Settings of the `ch2` study. Every number is written down; there is no `Default`.
#[derive(Debug, Clone, Serialize)]
pub struct Ch2Config {
    /// Seed of every random choice.
    pub seed: u64,
    /// A reduced run (CI).
    pub quick: bool,
    /// Height maps.
    pub maps: usize,
    /// Side of the square maps (m), centred on the origin.
    pub map_size: f64,
    /// Cell size (m).
    pub cellsize: f64,
    /// Standard deviation of the heights (m).
    pub height_sd: f64,
    /// Squared-exponential correlation length (m).
    pub correlation_length: f64,
    /// Paths run from `x = -e` to `x = e` (Eq. 2.36: 140 m).
    pub path_half_span: f64,
    /// Sample spacing along a path (m).
    pub ds: f64,
    /// The two scenarios.
    pub scenarios: Vec<Scenario>,
    /// Training options of every method.
    pub train: TrainOptions,
    /// Methods, in Table 2.2's order.
    pub methods: Vec<Method>,
    /// Lags tried for each base model (GP, net; the LSTM tries their distinct `p`), chosen
    /// by recursive validation on a fifth of the training paths
    /// ([`narx_ensemble::select_lags`]); DENA and DENA-DIFF use their base model's choice.
    pub lag_candidates: Vec<Lags>,
}

impl Ch2Config {
    /// The study at full size.
    pub fn full(seed: u64) -> Ch2Config {
        let lags = Lags {
            p: 10,
            q: 10,
            lead: 4,
        };
        let mut train = TrainOptions {
            lags,
            gp: GpNarxParams::default(),
            net: MlpParams {
                hidden: vec![64, 64],
                ..MlpParams::default()
            },
            lstm: LstmParams {
                layers: 1,
                hidden: 32,
                ..LstmParams::default()
            },
            ..TrainOptions::default()
        };
        train.dena.lags = lags;
        train.dena.added_lags = vec![0, 5, 10];
        Ch2Config {
            seed,
            quick: false,
            maps: 10,
            map_size: 300.0,
            cellsize: 0.25,
            height_sd: 0.26,
            correlation_length: 8.0,
            path_half_span: 140.0,
            ds: 0.5,
            scenarios: vec![
                Scenario {
                    name: "scenario_1".into(),
                    nine_paths: false,
                    train: 40,
                    test: 10,
                },
                Scenario {
                    name: "scenario_2".into(),
                    nine_paths: true,
                    train: 80,
                    test: 10,
                },
            ],
            train,
            methods: Method::ALL.to_vec(),
            lag_candidates: vec![
                Lags {
                    p: 10,
                    q: 10,
                    lead: 4,
                },
                Lags {
                    p: 10,
                    q: 2,
                    lead: 4,
                },
                Lags {
                    p: 20,
                    q: 2,
                    lead: 4,
                },
                Lags {
                    p: 20,
                    q: 5,
                    lead: 4,
                },
            ],
        }
    }

    /// A small version for CI: three maps, 12 + 3 and 24 + 3 paths, small models.
    pub fn quick(seed: u64) -> Ch2Config {
        let mut c = Ch2Config::full(seed);
        c.quick = true;
        c.maps = 3;
        c.scenarios[0].train = 12;
        c.scenarios[0].test = 3;
        c.scenarios[1].train = 24;
        c.scenarios[1].test = 3;
        c.train.gp.max_train = 250;
        c.train.gp.gp.restarts = 1;
        c.train.gp.gp.max_iter = 30;
        c.train.net.hidden = vec![16];
        c.train.net.epochs = 20;
        c.train.lstm.hidden = 8;
        c.train.lstm.epochs = 3;
        c.train.dena.gmm_max_rows = 1500;
        c.train.dena.added_lags = vec![0, 5];
        c.lag_candidates = vec![
            Lags {
                p: 10,
                q: 10,
                lead: 4,
            },
            Lags {
                p: 20,
                q: 2,
                lead: 4,
            },
        ];
        c
    }
}

/// One method's scores on one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct MethodScore {
    /// The method.
    pub method: String,
    /// Mean over the test paths of each path's RMSE (m/s^2).
    pub rmse: f64,
    /// Mean over the test paths of each path's mean absolute error (m/s^2).
    pub mae: f64,
    /// Per test path RMSE.
    pub rmse_per_path: Vec<f64>,
    /// Training time (s).
    pub train_seconds: f64,
    /// Prediction time over all test paths (s).
    pub predict_seconds: f64,
    /// Clusters (DENA methods).
    pub clusters: Option<usize>,
    /// Lags of each cluster's model (DENA methods: `p` per cluster).
    pub cluster_lags: Option<Vec<usize>>,
    /// The lags used (`p`, `q`; DENA-DIFF: its base lags).
    pub lags: (usize, usize),
    /// Recursive validation RMSE of each lag candidate, when this method chose them.
    pub lag_validation: Vec<((usize, usize), f64)>,
}

/// A scenario's results.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioResult {
    /// Which scenario.
    pub scenario: Scenario,
    /// Paths simulated.
    pub paths: usize,
    /// Series length range (samples).
    pub steps: (usize, usize),
    /// Steps given to every recursion before it predicts.
    pub warmup: usize,
    /// Rms and peak of the series' accelerations (m/s^2).
    pub acceleration_rms: f64,
    /// Largest |a| of any 1 kHz record (m/s^2).
    pub acceleration_peak_raw: f64,
    /// Scores in Table 2.2's order.
    pub scores: Vec<MethodScore>,
    /// Test path indices (into the simulated paths).
    pub test_paths: Vec<usize>,
    /// The Dirichlet process of the first DENA method: effective clusters per iteration and
    /// the component weights.
    pub cluster_history: Vec<usize>,
    /// Component weights of that mixture.
    pub component_weights: Vec<f64>,
}

/// Trained models and the first test path's predictions (for the figures).
pub(crate) struct Trained {
    pub(crate) result: ScenarioResult,
    pub(crate) first_test: narx_ensemble::Series,
    pub(crate) predictions: Vec<(Method, PathPrediction)>,
    pub(crate) models: Vec<(Method, NarxModel)>,
}

/// Runs the study into `dir`; returns the summary.
pub fn run(cfg: &Ch2Config, dir: &Path) -> anyhow::Result<serde_json::Value> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let t0 = Instant::now();
    let maps = data::maps(cfg)?;
    let mut trained = Vec::new();
    for sc in &cfg.scenarios {
        eprintln!("ch2: {} ...", sc.name);
        trained.push(run_scenario(cfg, sc, &maps)?);
    }
    let summary = report::write(cfg, dir, &maps, &trained, t0.elapsed().as_secs_f64())?;
    Ok(summary)
}

fn run_scenario(
    cfg: &Ch2Config,
    sc: &Scenario,
    maps: &[terrain_field::Grid<f64>],
) -> anyhow::Result<Trained> {
    let runs = data::simulate(cfg, maps, sc.nine_paths)?;
    anyhow::ensure!(
        runs.len() >= sc.train + sc.test,
        "{}: {} paths, fewer than {} + {}",
        sc.name,
        runs.len(),
        sc.train,
        sc.test
    );
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(
        cfg.seed ^ 0x0073_706c_6974,
    ));
    let train_idx = &order[..sc.train];
    let test_idx: Vec<usize> = order[sc.train..sc.train + sc.test].to_vec();
    let train: Vec<_> = train_idx.iter().map(|&i| runs[i].series.clone()).collect();
    let chosen = choose_lags(cfg, sc, &train)?;
    let mut models = Vec::new();
    let mut times = Vec::new();
    let mut used = Vec::new();
    for &m in &cfg.methods {
        let (lags, validation) = chosen(m);
        eprintln!(
            "ch2: {} training {} on {} paths, lags ({}, {})",
            sc.name,
            m.label(),
            train.len(),
            lags.p,
            lags.q
        );
        let mut opts = cfg.train.clone();
        opts.lags = lags;
        let t = Instant::now();
        let model = narx_ensemble::train(m, &train, &opts, cfg.seed)
            .with_context(|| format!("training {}", m.label()))?;
        times.push(t.elapsed().as_secs_f64());
        models.push((m, model));
        used.push((lags, validation));
    }
    let warmup = models
        .iter()
        .map(|(_, m)| m.first_step())
        .max()
        .unwrap_or(0);
    let mut scores = Vec::new();
    let mut predictions = Vec::new();
    for (((m, model), secs), (lags, validation)) in models.iter().zip(&times).zip(&used) {
        let t = Instant::now();
        let (mut rmse, mut mae) = (Vec::new(), Vec::new());
        for (j, &i) in test_idx.iter().enumerate() {
            let s = &runs[i].series;
            let pred = model.predict_path(&s.u, &s.a[..warmup.min(s.len())])?;
            let w = warmup.min(s.len());
            rmse.push(narx_ensemble::rmse(&pred.mean[w..], &s.a[w..]));
            mae.push(narx_ensemble::mae(&pred.mean[w..], &s.a[w..]));
            if j == 0 {
                predictions.push((*m, pred));
            }
        }
        let (clusters, cluster_lags) = match model {
            NarxModel::Dena(d) => (
                Some(d.clusters()),
                Some(d.models.iter().map(|b| b.lags().p).collect()),
            ),
            _ => (None, None),
        };
        scores.push(MethodScore {
            method: m.label().into(),
            rmse: mean(&rmse),
            mae: mean(&mae),
            rmse_per_path: rmse,
            train_seconds: *secs,
            predict_seconds: t.elapsed().as_secs_f64(),
            clusters,
            cluster_lags,
            lags: (lags.p, lags.q),
            lag_validation: validation.iter().map(|(l, e)| ((l.p, l.q), *e)).collect(),
        });
    }
    let (cluster_history, component_weights) = models
        .iter()
        .find_map(|(_, m)| match m {
            NarxModel::Dena(d) => {
                Some((d.report.cluster_history.clone(), d.report.weights.clone()))
            }
            _ => None,
        })
        .unwrap_or_default();
    let all_a: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.series.a.iter().copied())
        .collect();
    let result = ScenarioResult {
        scenario: sc.clone(),
        paths: runs.len(),
        steps: (
            runs.iter().map(|r| r.series.len()).min().unwrap_or(0),
            runs.iter().map(|r| r.series.len()).max().unwrap_or(0),
        ),
        warmup,
        acceleration_rms: (all_a.iter().map(|a| a * a).sum::<f64>() / all_a.len().max(1) as f64)
            .sqrt(),
        acceleration_peak_raw: runs
            .iter()
            .map(|r| r.ride.peak_abs_acceleration)
            .fold(0.0, f64::max),
        scores,
        test_paths: test_idx.clone(),
        cluster_history,
        component_weights,
    };
    Ok(Trained {
        result,
        first_test: runs[test_idx[0]].series.clone(),
        predictions,
        models,
    })
}

/// Lags and their validation scores per method: GP-NARX, NARX-Net and the LSTM choose
/// among the candidates by recursive validation; the DENA methods take their base model's.
#[allow(clippy::type_complexity)]
fn choose_lags(
    cfg: &Ch2Config,
    sc: &Scenario,
    train: &[narx_ensemble::Series],
) -> anyhow::Result<impl Fn(Method) -> (Lags, Vec<(Lags, f64)>)> {
    let pick = |m: Method, cands: &[Lags]| -> anyhow::Result<(Lags, Vec<(Lags, f64)>)> {
        if cands.len() == 1 {
            return Ok((cands[0], Vec::new()));
        }
        eprintln!("ch2: {} choosing the lags of {}", sc.name, m.label());
        Ok(narx_ensemble::select_lags(
            m, train, cands, &cfg.train, 0.2, cfg.seed,
        )?)
    };
    let gp = pick(Method::GpNarx, &cfg.lag_candidates)?;
    let net = pick(Method::NarxNet, &cfg.lag_candidates)?;
    let mut lstm_cands: Vec<Lags> = Vec::new();
    for l in &cfg.lag_candidates {
        if !lstm_cands.iter().any(|c| c.p == l.p) {
            lstm_cands.push(*l);
        }
    }
    let lstm = pick(Method::Lstm, &lstm_cands)?;
    Ok(move |m: Method| match m {
        Method::GpNarx => gp.clone(),
        Method::NarxNet => net.clone(),
        Method::Lstm => lstm.clone(),
        Method::DenaGp | Method::DenaDiffGp => (gp.0, Vec::new()),
        Method::DenaNet | Method::DenaDiffNet => (net.0, Vec::new()),
    })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}
