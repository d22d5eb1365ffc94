//! `cargo xtask bench dpgmm`: our Dirichlet-process mixture (`narx_ensemble::dpgmm`)
//! against scikit-learn's `BayesianGaussianMixture(weight_concentration_prior_type=
//! "dirichlet_process", covariance_type="full")` on the same 2000 x 6 data with 4
//! well-separated clusters, from the same initial responsibilities (our k-means labels,
//! one-hot), with the same options (10 components, `α = 1/K`, `tol = 1e-3`, `max_iter =
//! 500`, `reg_covar = 1e-6`).
//!
//! Reported: the median fit time of each (7 runs; 3 with `--quick`; ours on the rayon pool,
//! scikit-learn with one BLAS thread, its fastest setting here), the speed-up, the
//! largest difference between the two weight vectors (the target is <= 1e-3), the
//! iterations of each, and (full run only) the time of our fit on 20000 x 40 rows (the 20 +
//! 20 lag case). The data, labels and the Python script are written to `out`; the report to
//! `out/dpgmm.json`. Without `python3` and scikit-learn the report says so and gives only
//! our figures.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::Context;
use narx_ensemble::dpgmm::{self, Concentration, DpGmm, DpGmmParams, Init};
use serde_json::{Value, json};

/// Components of both fits.
const COMPONENTS: usize = 10;

/// The reference, as a Python program: argv = data.csv labels.csv K alpha repeats; prints
/// JSON with the weights, iterations, bound and median seconds of `repeats` fits.
const SKLEARN_REFERENCE: &str = r#"
import json, sys, time, warnings
import numpy as np
from sklearn.mixture import BayesianGaussianMixture

X = np.loadtxt(sys.argv[1], delimiter=",", ndmin=2)
labels = np.loadtxt(sys.argv[2], dtype=int, ndmin=1)
k, alpha, repeats = int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
resp = np.zeros((X.shape[0], k))
resp[np.arange(X.shape[0]), labels] = 1.0


class FromLabels(BayesianGaussianMixture):
    # The first M step from the given one-hot responsibilities (in place of k-means).
    def _initialize_parameters(self, X, random_state, *args, **kwargs):
        self._initialize(X, resp)


def fit():
    m = FromLabels(n_components=k, covariance_type="full",
                   weight_concentration_prior_type="dirichlet_process",
                   weight_concentration_prior=alpha, max_iter=500, tol=1e-3,
                   reg_covar=1e-6, init_params="random", random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.fit(X)
    return m


times = []
for _ in range(repeats):
    t0 = time.perf_counter()
    m = fit()
    times.append(time.perf_counter() - t0)
times.sort()
import sklearn
print(json.dumps({
    "weights": m.weights_.tolist(),
    "iterations": int(m.n_iter_),
    "converged": bool(m.converged_),
    "lower_bound": float(m.lower_bound_),
    "median_s": times[len(times) // 2],
    "version": sklearn.__version__,
}))
"#;

/// SplitMix64 (the data need no more than a reproducible stream).
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1).
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// `n` rows in `d` columns from `groups` clusters of unequal sizes (shares 4:3:2:1 for four),
/// centres 12 apart on the first axes, each with its own scale and a correlation between
/// neighbouring coordinates.
fn synthetic(n: usize, d: usize, groups: usize, seed: u64) -> Vec<f64> {
    let mut rng = SplitMix(seed);
    let shares: Vec<f64> = (0..groups).map(|g| (groups - g) as f64).collect();
    let total: f64 = shares.iter().sum();
    let mut x = Vec::with_capacity(n * d);
    for _ in 0..n {
        let mut u = rng.uniform() * total;
        let mut g = groups - 1;
        for (i, &s) in shares.iter().enumerate() {
            if u < s {
                g = i;
                break;
            }
            u -= s;
        }
        let scale = 0.8 + 0.3 * g as f64;
        let mut prev = 0.0;
        for j in 0..d {
            let z = rng.normal();
            let centre =
                if j == g % d { 12.0 } else { 0.0 } + if j == (g + 1) % d { 3.0 } else { 0.0 };
            let v = scale * (z + 0.5 * prev);
            prev = z;
            x.push(centre + v);
        }
    }
    x
}

fn write_csv(path: &Path, x: &[f64], d: usize) -> anyhow::Result<()> {
    let mut s = String::with_capacity(x.len() * 24);
    for row in x.chunks_exact(d) {
        for (j, v) in row.iter().enumerate() {
            if j > 0 {
                s.push(',');
            }
            write!(s, "{v:.17e}")?;
        }
        s.push('\n');
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

fn median_ms(mut times: Vec<f64>) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2] * 1e3
}

/// Median time (ms) of `repeats` fits and the last model.
fn time_ours(
    x: &[f64],
    n: usize,
    d: usize,
    params: &DpGmmParams,
    repeats: usize,
) -> anyhow::Result<(f64, DpGmm)> {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let m = DpGmm::fit(x, n, d, params, 7)?;
        times.push(t0.elapsed().as_secs_f64());
        last = Some(m);
    }
    let m = last.context("no run")?;
    Ok((median_ms(times), m))
}

/// Runs scikit-learn on the files; `Err(note)` when Python or scikit-learn is missing.
fn run_sklearn(out: &Path, repeats: usize) -> Result<Value, String> {
    let script = out.join("dpgmm_sklearn.py");
    std::fs::write(&script, SKLEARN_REFERENCE).map_err(|e| format!("writing the script: {e}"))?;
    let probe = Command::new("python3")
        .args(["-c", "import sklearn"])
        .output();
    match probe {
        Err(e) => {
            return Err(format!(
                "python3 not found ({e}): scikit-learn reference skipped"
            ));
        }
        Ok(o) if !o.status.success() => {
            return Err(
                "python3 has no scikit-learn (`pip install scikit-learn` and rerun)".into(),
            );
        }
        Ok(_) => {}
    }
    let o = Command::new("python3")
        .arg(&script)
        .arg(out.join("dpgmm_data.csv"))
        .arg(out.join("dpgmm_labels.csv"))
        .arg(COMPONENTS.to_string())
        .arg(format!("{:e}", 1.0 / COMPONENTS as f64))
        .arg(repeats.to_string())
        // Older OpenBLAS workarounds slow a current numpy down; not wanted in a timing.
        .env_remove("OPENBLAS_CORETYPE")
        .env_remove("OPENBLAS_L2_SIZE")
        // One BLAS thread: scikit-learn's fastest setting for products this small (with two
        // threads on a 2-core machine its run took 4-20x longer and varied widely).
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .output()
        .map_err(|e| format!("running python3: {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "the scikit-learn script failed: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("no message")
        ));
    }
    serde_json::from_slice(&o.stdout).map_err(|e| format!("reading the script's JSON: {e}"))
}

/// The comparison; writes `out/dpgmm.json` and returns the same JSON.
pub fn run(quick: bool, out: &Path) -> anyhow::Result<Value> {
    std::fs::create_dir_all(out)?;
    let (n, d) = (2000, 6);
    let repeats = if quick { 3 } else { 7 };
    let x = synthetic(n, d, 4, 2024);
    let labels = dpgmm::kmeans(&x, n, d, COMPONENTS, 1, 2024)?;
    write_csv(&out.join("dpgmm_data.csv"), &x, d)?;
    let label_text: String = labels.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(out.join("dpgmm_labels.csv"), label_text)?;

    let params = DpGmmParams {
        components: COMPONENTS,
        max_iter: 500,
        tol: 1e-3,
        concentration: Concentration::Fixed(1.0 / COMPONENTS as f64),
        reg_covar: 1e-6,
        init: Init::Labels(labels),
        ..DpGmmParams::default()
    };
    let (ours_ms, ours) = time_ours(&x, n, d, &params, repeats)?;

    let mut report = json!({
        "data": format!("{n} x {d}, 4 clusters, seed 2024"),
        "components": COMPONENTS,
        "ours_ms": ours_ms,
        "ours_weights": ours.weights(),
        "iterations_ours": ours.trace().iterations,
        "converged_ours": ours.trace().converged,
        "lower_bound_ours": ours.lower_bound(),
        "effective_clusters_ours": ours.effective_clusters(0.01),
    });
    println!("dpgmm: {n} x {d}, K = {COMPONENTS}, median of {repeats}");
    println!(
        "  {:<14} {:>10} {:>6} {:>16}",
        "", "ms", "iter", "lower bound"
    );
    println!(
        "  {:<14} {:>10.2} {:>6} {:>16.6}",
        "ours",
        ours_ms,
        ours.trace().iterations,
        ours.lower_bound()
    );
    match run_sklearn(out, repeats) {
        Ok(sk) => {
            let sk_w: Vec<f64> = serde_json::from_value(sk["weights"].clone())?;
            let sk_ms = sk["median_s"].as_f64().unwrap_or(f64::NAN) * 1e3;
            let diff = sk_w
                .iter()
                .zip(ours.weights())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let obj = report.as_object_mut().context("report")?;
            obj.insert("sklearn_ms".into(), json!(sk_ms));
            obj.insert("speedup".into(), json!(sk_ms / ours_ms));
            obj.insert("max_weight_diff".into(), json!(diff));
            obj.insert("weights_match".into(), json!(diff <= 1e-3));
            obj.insert("sklearn_weights".into(), json!(sk_w));
            obj.insert("iterations_sklearn".into(), sk["iterations"].clone());
            obj.insert("lower_bound_sklearn".into(), sk["lower_bound"].clone());
            obj.insert("sklearn_version".into(), sk["version"].clone());
            println!(
                "  {:<14} {:>10.2} {:>6} {:>16.6}",
                "scikit-learn",
                sk_ms,
                sk["iterations"],
                sk["lower_bound"].as_f64().unwrap_or(f64::NAN)
            );
            println!(
                "  speed-up {:.1}x, max |weight difference| {diff:.2e}",
                sk_ms / ours_ms
            );
        }
        Err(note) => {
            println!("  scikit-learn: {note}");
            if let Some(obj) = report.as_object_mut() {
                obj.insert("sklearn_note".into(), json!(note));
            }
        }
    }
    if !quick {
        let (n40, d40) = (20_000, 40);
        let x40 = synthetic(n40, d40, 4, 7);
        let p40 = DpGmmParams {
            components: COMPONENTS,
            ..DpGmmParams::default()
        };
        let (ms, m) = time_ours(&x40, n40, d40, &p40, 1)?;
        println!(
            "  ours, {n40} x {d40}: {ms:.0} ms, {} iterations, {} clusters",
            m.trace().iterations,
            m.effective_clusters(0.01)
        );
        if let Some(obj) = report.as_object_mut() {
            obj.insert("ours_40d_ms".into(), json!(ms));
            obj.insert("iterations_40d".into(), json!(m.trace().iterations));
        }
    }
    std::fs::write(
        out.join("dpgmm.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    Ok(report)
}
