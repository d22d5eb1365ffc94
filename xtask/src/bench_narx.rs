//! `cargo xtask bench narx`: the NARX targets of issue #13 on the Ch. 2 data, medians of
//! repeated runs:
//!
//! - DENA-GP training on Scenario 1 (40 training paths of the full `ch2` study) <= 60 s;
//! - recursive prediction of a 2000-step path with DENA-GP (mean and standard deviation)
//!   <= 50 ms; the path's heights are four test paths' heights end to end (the cost depends
//!   on the length, the clusters the inputs visit and the models' sizes, not on the terrain);
//! - the same prediction with the other methods, for the record.
//!
//! The DP-GMM comparison with scikit-learn is `cargo xtask bench dpgmm`. Written to
//! `target/bench/narx.json`.

use std::path::Path;
use std::time::Instant;

use narx_ensemble::{Method, NarxModel};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::Serialize;

use crate::ch2::{Ch2Config, data};

/// The figures.
#[derive(Debug, Serialize)]
pub struct NarxBench {
    /// Training paths and rows.
    pub train_paths: usize,
    /// DENA-GP training times (s), each run.
    pub dena_gp_train_s: Vec<f64>,
    /// Their median (s).
    pub dena_gp_train_median_s: f64,
    /// Clusters of the DENA-GP model.
    pub clusters: usize,
    /// Steps of the predicted path.
    pub steps: usize,
    /// Median prediction time per method (ms), Table 2.2's order.
    pub predict_median_ms: Vec<(String, f64)>,
    /// Threads of the rayon pool.
    pub threads: usize,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs the benchmark (`quick`: the quick study's data, one run each).
pub fn run(dir: &Path, quick: bool) -> anyhow::Result<NarxBench> {
    let seed = 2024;
    let cfg = if quick {
        Ch2Config::quick(seed)
    } else {
        Ch2Config::full(seed)
    };
    let sc = &cfg.scenarios[0];
    let maps = data::maps(&cfg)?;
    let runs = data::simulate(&cfg, &maps, sc.nine_paths)?;
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(
        seed ^ 0x0073_706c_6974,
    ));
    let train: Vec<_> = order[..sc.train]
        .iter()
        .map(|&i| runs[i].series.clone())
        .collect();
    let repeats = if quick { 1 } else { 3 };
    let mut times = Vec::new();
    let mut dena = None;
    for r in 0..repeats {
        let t = Instant::now();
        let m = narx_ensemble::train(Method::DenaGp, &train, &cfg.train, seed)?;
        times.push(t.elapsed().as_secs_f64());
        eprintln!(
            "bench narx: DENA-GP training run {} took {:.1} s",
            r + 1,
            times[r]
        );
        dena = Some(m);
    }
    let dena = dena.ok_or_else(|| anyhow::anyhow!("no run"))?;
    let clusters = match &dena {
        NarxModel::Dena(d) => d.clusters(),
        _ => 0,
    };
    let mut u = Vec::new();
    for &i in &order[sc.train..] {
        u.extend_from_slice(&runs[i].series.u);
    }
    let steps = 2000.min(u.len());
    u.truncate(steps);
    let a0 = vec![0.0; 64];
    let mut models = vec![(Method::DenaGp, dena)];
    for m in [
        Method::GpNarx,
        Method::NarxNet,
        Method::DenaNet,
        Method::Lstm,
    ] {
        models.push((m, narx_ensemble::train(m, &train, &cfg.train, seed)?));
    }
    let reps = if quick { 3 } else { 21 };
    let mut predict = Vec::new();
    for (m, model) in &models {
        let mut t = Vec::new();
        for _ in 0..reps {
            let s = Instant::now();
            let p = model.predict_path(&u, &a0)?;
            t.push(s.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(p);
        }
        predict.push((m.label().to_string(), median(&mut t)));
    }
    let report = NarxBench {
        train_paths: train.len(),
        dena_gp_train_median_s: median(&mut times.clone()),
        dena_gp_train_s: times,
        clusters,
        steps,
        predict_median_ms: predict,
        threads: rayon::current_num_threads(),
    };
    std::fs::create_dir_all(dir)?;
    ormp_core::fsio::write_atomic(
        dir.join("narx.json"),
        (serde_json::to_string_pretty(&report)? + "\n").as_bytes(),
    )?;
    Ok(report)
}
