//! End-to-end tests of `ormp gp fit` and `ormp gp predict`: a smooth function reproduced at
//! and between the training points, the fit JSON against the library's own model, duplicate
//! rows and log-scaled inputs. Bad input is in the table of `bad_input.rs`.

use std::path::{Path, PathBuf};

use surrogate_gp::{Gp, GpParams, KernelKind, Trend};

mod common;
use common::{json, ormp};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

fn f(x0: f64, x1: f64) -> f64 {
    (3.0 * x0).sin() + x1 * x1
}

/// A 40-point Latin hypercube in [0, 1]^2: stratum centres, the second coordinate a fixed
/// permutation of the strata (17 is coprime with 40), jittered deterministically.
fn design() -> Vec<[f64; 2]> {
    let n = 40;
    (0..n)
        .map(|i| {
            let j = (17 * i + 5) % n;
            let u = 0.5 + 0.3 * ((i as f64 * 1.7).sin());
            let v = 0.5 + 0.3 * ((i as f64 * 2.3).cos());
            [(i as f64 + u) / n as f64, (j as f64 + v) / n as f64]
        })
        .collect()
}

/// Writes `header` and `rows` (formatted with `{}`, which round-trips f64) as CSV.
fn write_csv(path: &Path, header: &str, rows: &[Vec<f64>]) {
    let mut text = format!("{header}\n");
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).expect("write csv");
}

fn read_prediction(path: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(path).expect("read prediction");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("mean,std"));
    lines
        .map(|l| {
            let (m, sd) = l.split_once(',').expect("two cells");
            (m.parse().expect("mean"), sd.parse().expect("std"))
        })
        .collect()
}

/// Loads the model inside a `gp fit` file with the library's own deserialiser.
fn load_wrapped(path: &Path) -> (Vec<String>, String, Gp) {
    let m = surrogate_gp::Surrogate::load(path).expect("model file parses");
    (m.input_names(), m.target().name.clone(), m.gp().clone())
}

/// Training table with an extra, unused column between the inputs, and the fitted model.
struct Fitted {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    train: PathBuf,
    model: PathBuf,
    fit: serde_json::Value,
    pts: Vec<[f64; 2]>,
}

fn fit_smooth(kernel: &str, trend: &str) -> Fitted {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path().to_path_buf();
    let pts = design();
    let rows: Vec<Vec<f64>> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| vec![p[0], i as f64, f(p[0], p[1]), p[1]])
        .collect();
    let train = dir.join("train.csv");
    write_csv(&train, "x0,id,y,x1", &rows);
    let model = dir.join("models/m.ron");
    let fit = json(&ormp(&[
        "gp",
        "fit",
        "--train",
        s(&train),
        "--target",
        "y",
        "--inputs",
        "x0,x1",
        "--kernel",
        kernel,
        "--trend",
        trend,
        "--restarts",
        "4",
        "--seed",
        "7",
        "--out",
        s(&model),
    ]));
    Fitted {
        _dir: tmp,
        dir,
        train,
        model,
        fit,
        pts,
    }
}

#[test]
fn gp_fit_then_predict_reproduces_a_smooth_function() {
    let t = fit_smooth("rbf-ard", "constant");
    let v = &t.fit;
    assert_eq!(v["n"].as_u64(), Some(40));
    assert_eq!(v["d"].as_u64(), Some(2));
    assert_eq!(v["inputs"], serde_json::json!(["x0", "x1"]));
    assert_eq!(v["target"]["name"], "y");
    assert_eq!(v["kernel"], "rbf-ard");
    assert_eq!(v["trend"], "constant");
    assert_eq!(v["restarts"].as_u64(), Some(4));
    assert_eq!(v["seed"].as_u64(), Some(7));
    assert_eq!(v["model"], s(&t.model));
    assert_eq!(v["duplicate_input_rows"].as_u64(), Some(0));
    assert!(
        v["log_marginal_likelihood"]
            .as_f64()
            .expect("lml")
            .is_finite()
    );
    for name in ["x0", "x1"] {
        let l = v["length_scales_in_gp_coordinates"][name]
            .as_f64()
            .expect("length scale");
        assert!(l > 0.0 && l.is_finite(), "{name}: {l}");
    }
    assert!(v["process_variance"].as_f64().expect("s2") > 0.0);
    assert!(v["noise_variance"].as_f64().expect("noise") >= 0.0);
    assert_eq!(v["trend_coefficients"].as_array().map(Vec::len), Some(1));
    assert!(v["jitter"].as_f64().expect("jitter") >= 0.0);
    assert!(t.model.exists());

    // At the training points (read from the training table itself, extra columns ignored
    // and in another order than the model's): the noise-free data are interpolated.
    let p_train = t.dir.join("p_train.csv");
    let pv = json(&ormp(&[
        "gp",
        "predict",
        "--model",
        s(&t.model),
        "--x",
        s(&t.train),
        "--out",
        s(&p_train),
    ]));
    assert_eq!(pv["n"].as_u64(), Some(40));
    assert_eq!(pv["model"], s(&t.model));
    assert_eq!(pv["out"], s(&p_train));
    let pred = read_prediction(&p_train);
    assert_eq!(pred.len(), 40);
    for (p, (mean, sd)) in t.pts.iter().zip(&pred) {
        let y = f(p[0], p[1]);
        assert!((mean - y).abs() < 1e-4, "at {p:?}: mean {mean} vs {y}");
        assert!(*sd >= 0.0 && *sd < 1e-3, "at {p:?}: std {sd}");
    }

    // Between the training points (columns x1, x0 only, in that order).
    let off: Vec<[f64; 2]> = vec![
        [0.5, 0.5],
        [0.1, 0.9],
        [0.33, 0.21],
        [0.77, 0.64],
        [0.9, 0.1],
    ];
    let xq = t.dir.join("xq.csv");
    write_csv(
        &xq,
        "x1,x0",
        &off.iter().map(|p| vec![p[1], p[0]]).collect::<Vec<_>>(),
    );
    let pq = t.dir.join("out/pq.csv");
    json(&ormp(&[
        "gp",
        "predict",
        "--model",
        s(&t.model),
        "--x",
        s(&xq),
        "--out",
        s(&pq),
    ]));
    let pred = read_prediction(&pq);
    assert_eq!(pred.len(), off.len());
    for (p, (mean, sd)) in off.iter().zip(&pred) {
        let y = f(p[0], p[1]);
        assert!((mean - y).abs() < 0.05, "at {p:?}: mean {mean} vs {y}");
        assert!(*sd > 0.0 && *sd < 0.1, "at {p:?}: std {sd}");
    }
}

#[test]
fn gp_fit_json_matches_the_library_and_the_saved_model() {
    for (kernel, trend, kk, tt) in [
        (
            "rbf-ard",
            "constant",
            KernelKind::SquaredExponentialArd,
            Trend::Constant,
        ),
        ("matern52", "linear", KernelKind::Matern52Ard, Trend::Linear),
    ] {
        let t = fit_smooth(kernel, trend);
        let v = &t.fit;
        assert_eq!(v["kernel"], kernel);
        assert_eq!(v["trend"], trend);
        let lml = v["log_marginal_likelihood"].as_f64().expect("lml");

        // Round trip: the saved model, loaded back, has the same likelihood and parameters.
        let (inputs, target, gp) = load_wrapped(&t.model);
        assert_eq!(inputs, ["x0", "x1"]);
        assert_eq!(target, "y");
        assert_eq!(gp.n_train(), 40);
        assert_eq!(gp.dim(), 2);
        let tol = 1e-9 * lml.abs().max(1.0);
        assert!(
            (gp.log_likelihood() - lml).abs() <= tol,
            "{kernel}: reloaded {} vs fit {lml}",
            gp.log_likelihood()
        );
        let ls = gp.length_scales();
        for (k, name) in ["x0", "x1"].iter().enumerate() {
            let l = v["length_scales_in_gp_coordinates"][name]
                .as_f64()
                .expect("l");
            assert!((ls[k] - l).abs() <= 1e-9 * l, "{name}: {} vs {l}", ls[k]);
        }
        let beta: Vec<f64> = v["trend_coefficients"]
            .as_array()
            .expect("beta")
            .iter()
            .map(|b| b.as_f64().expect("num"))
            .collect();
        assert_eq!(beta.len(), if tt == Trend::Linear { 3 } else { 1 });
        for (a, b) in gp.trend_coefficients().iter().zip(&beta) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "beta {a} vs {b}");
        }
        let s2 = v["process_variance"].as_f64().expect("s2");
        assert!((gp.process_variance() - s2).abs() <= 1e-9 * s2);

        // The library fitting the same data with the same options gives the same model.
        let x: Vec<f64> = t.pts.iter().flat_map(|p| [p[0], p[1]]).collect();
        let y: Vec<f64> = t.pts.iter().map(|p| f(p[0], p[1])).collect();
        let params = GpParams {
            kernel: kk,
            trend: tt,
            restarts: 4,
            seed: 7,
            ..GpParams::default()
        };
        let lib = Gp::fit(&x, 40, 2, &y, &params.check().expect("valid")).expect("fit");
        assert!(
            (lib.log_likelihood() - lml).abs() <= tol,
            "{kernel}: library {} vs cli {lml}",
            lib.log_likelihood()
        );
        assert_eq!(v["jitter"].as_f64(), Some(lib.jitter()));
        let report = lib.fit_report().expect("report");
        assert_eq!(
            v["optimizer"]["best_start"].as_u64(),
            Some(report.best as u64)
        );

        // Predictions through the CLI equal the reloaded model's.
        let xq = t.dir.join("xq.csv");
        write_csv(&xq, "x0,x1", &[vec![0.25, 0.75], vec![0.6, 0.3]]);
        let pq = t.dir.join("pq.csv");
        json(&ormp(&[
            "gp",
            "predict",
            "--model",
            s(&t.model),
            "--x",
            s(&xq),
            "--out",
            s(&pq),
        ]));
        let want = gp.predict(&[0.25, 0.75, 0.6, 0.3]).expect("predict");
        for (k, (m, sd)) in read_prediction(&pq).into_iter().enumerate() {
            assert_eq!(m, want.mean[k]);
            assert!((sd - want.variance[k].sqrt()).abs() <= 1e-12 * sd.max(1e-12));
        }
    }
}

#[test]
fn gp_fit_accepts_duplicate_rows_and_reports_them() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    // Every point twice, same target: the noise/jitter keeps the factorisation positive
    // definite and the model still interpolates.
    let mut rows = Vec::new();
    for i in 0..12 {
        let x = i as f64 / 11.0;
        rows.push(vec![x, (4.0 * x).sin()]);
        rows.push(vec![x, (4.0 * x).sin()]);
    }
    let train = dir.join("dup.csv");
    write_csv(&train, "x,y", &rows);
    let model = dir.join("m.ron");
    let v = json(&ormp(&[
        "gp",
        "fit",
        "--train",
        s(&train),
        "--target",
        "y",
        "--out",
        s(&model),
    ]));
    assert_eq!(v["n"].as_u64(), Some(24));
    assert_eq!(v["duplicate_input_rows"].as_u64(), Some(12));
    let p = dir.join("p.csv");
    json(&ormp(&[
        "gp",
        "predict",
        "--model",
        s(&model),
        "--x",
        s(&train),
        "--out",
        s(&p),
    ]));
    for (r, (mean, _)) in rows.iter().zip(read_prediction(&p)) {
        assert!((mean - r[1]).abs() < 1e-3, "{mean} vs {}", r[1]);
    }

    // Same inputs, different targets: the estimated noise absorbs the disagreement.
    let mut rows = Vec::new();
    for i in 0..12 {
        let x = i as f64 / 11.0;
        rows.push(vec![x, (4.0 * x).sin() + 0.05]);
        rows.push(vec![x, (4.0 * x).sin() - 0.05]);
    }
    write_csv(&train, "x,y", &rows);
    let v = json(&ormp(&[
        "gp",
        "fit",
        "--train",
        s(&train),
        "--target",
        "y",
        "--out",
        s(&model),
    ]));
    assert_eq!(v["duplicate_input_rows"].as_u64(), Some(12));
    let noise = v["noise_variance"].as_f64().expect("noise");
    assert!(noise > 1e-4, "noise variance {noise}");
}

/// `gp fit` on an input spanning decades (`k_phi`, log10 by the Table 4.2 default), then
/// `gp predict` on raw values: the predictions equal the GP's own on `log10` coordinates
/// computed here by hand, so the stored transform is applied exactly once.
#[test]
fn gp_fit_then_predict_round_trips_log_transformed_inputs() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    let rows: Vec<Vec<f64>> = (0..30)
        .map(|i| {
            let lk = 1.0 + 7.0 * (i as f64 + 0.5) / 30.0;
            let n = 0.8 + 1.2 * ((i * 7) % 30) as f64 / 30.0;
            vec![10f64.powf(lk), n, (lk * 0.7).sin() + n * n]
        })
        .collect();
    let train = dir.join("train.csv");
    write_csv(&train, "k_phi,n,y", &rows);
    let model = dir.join("m.ron");
    let fit = json(&ormp(&[
        "gp",
        "fit",
        "--train",
        s(&train),
        "--target",
        "y",
        "--seed",
        "3",
        "--out",
        s(&model),
    ]));
    assert_eq!(fit["scales"]["k_phi"], "log10");
    assert_eq!(fit["scales"]["n"], "linear");
    let xq = dir.join("xq.csv");
    let q: Vec<Vec<f64>> = vec![vec![3.0e3, 1.1], vec![2.5e6, 1.9], vec![40.0, 0.9]];
    write_csv(&xq, "k_phi,n", &q);
    let out = dir.join("p.csv");
    let pred = json(&ormp(&[
        "gp",
        "predict",
        "--model",
        s(&model),
        "--x",
        s(&xq),
        "--out",
        s(&out),
    ]));
    assert_eq!(pred["rows_outside_training_range"], 0);
    let cli = read_prediction(&out);
    let (_, _, gp) = load_wrapped(&model);
    for (row, (m, sd)) in q.iter().zip(&cli) {
        let (mu, var) = gp.predict_one(&[row[0].log10(), row[1]]).expect("gp");
        assert!((m - mu).abs() <= 1e-12 * mu.abs().max(1.0), "{m} vs {mu}");
        // Variances agree to rounding of the kernel sums, relative to the process variance
        // (a variance near 0 loses digits to cancellation, so compare variances, not sds).
        let s2 = gp.process_variance();
        assert!(
            (sd * sd - var.max(0.0)).abs() <= 1e-10 * s2,
            "{sd}^2 vs {var}"
        );
    }
    // Extrapolation is counted: k_phi = 1e12 lies beyond the training range.
    write_csv(&xq, "k_phi,n", &[vec![1e12, 1.0]]);
    let pred = json(&ormp(&[
        "gp",
        "predict",
        "--model",
        s(&model),
        "--x",
        s(&xq),
        "--out",
        s(&out),
    ]));
    assert_eq!(pred["rows_outside_training_range"], 1);
}
