//! `ormp narx`: the chain `field sample` -> `narx data` -> `narx train` -> `narx predict`
//! composes (the model knows its spacing; predicting from the map equals predicting from
//! the written series), and `narx cluster` finds the clusters of separated data.

use std::path::Path;

mod common;
use common::{json, ormp};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).expect("csv");
    let h = r
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.expect("row")
                .iter()
                .map(|c| c.parse().expect("number"))
                .collect()
        })
        .collect();
    (h, rows)
}

/// A 100 m x 40 m map and the ride series of four straight paths across it.
fn map_and_series(d: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    std::fs::write(
        d.join("spec.ron"),
        "(grid: (ncols: 400, nrows: 160, cellsize: 0.25, xll: 0.0, yll: 0.0), mean: 0.0, std: 0.26, kernel: SquaredExponential(lx: 8.0, ly: 8.0), method: Auto)",
    )
    .expect("spec");
    json(&ormp(&[
        "field",
        "sample",
        "--spec",
        s(&d.join("spec.ron")),
        "--n",
        "1",
        "--seed",
        "4",
        "--out",
        s(&d.join("maps")),
    ]));
    let map = d.join("maps").join("realization_0000.asc");
    let mut paths = Vec::new();
    for (k, y) in [8.0, 16.0, 24.0, 32.0].iter().enumerate() {
        let p = d.join(format!("p{k}.csv"));
        std::fs::write(&p, format!("x,y\n4,{y}\n96,{y}\n")).expect("path");
        paths.push(p.display().to_string());
    }
    let data = d.join("d.csv");
    let out = json(&ormp(&[
        "narx",
        "data",
        "--height",
        s(&map),
        "--paths",
        &paths.join(","),
        "--out",
        s(&data),
    ]));
    assert_eq!(out["rides"].as_array().expect("rides").len(), 4);
    let (h, rows) = read_csv(&data);
    assert_eq!(h, ["path", "s", "u", "a"]);
    // 92 m per path at 0.5 m: 185 samples each.
    assert_eq!(rows.len(), 4 * 185);
    (map, data)
}

#[test]
fn ride_series_train_and_predict_compose() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let (map, data) = map_and_series(d);
    let model = d.join("m.ron");
    let t = json(&ormp(&[
        "narx",
        "train",
        "--data",
        s(&data),
        "--method",
        "dena-gp",
        "--lags",
        "4,4",
        "--lead",
        "3",
        "--components",
        "4",
        "--max-train",
        "150",
        "--seed",
        "2",
        "--out",
        s(&model),
    ]));
    assert_eq!(t["ds"], 0.5);
    assert_eq!(t["series"], 4);
    let q = t["model"]["clusters"].as_u64().expect("clusters");
    assert!((1..=4).contains(&q));
    // A fifth path: predicted from the map, and from the same path's series written by
    // `narx data` (heights and its first accelerations).
    let test_path = d.join("test.csv");
    std::fs::write(&test_path, "x,y\n4,12\n96,28\n").expect("path");
    let test_data = d.join("test_data.csv");
    json(&ormp(&[
        "narx",
        "data",
        "--height",
        s(&map),
        "--paths",
        s(&test_path),
        "--out",
        s(&test_data),
    ]));
    let (_, td) = read_csv(&test_data);
    let series_file = d.join("series.csv");
    let mut text = String::from("s,u,a\n");
    for r in &td {
        text.push_str(&format!("{},{},{}\n", r[1], r[2], r[3]));
    }
    std::fs::write(&series_file, text).expect("series");
    let from_series = d.join("a1.csv");
    let p1 = json(&ormp(&[
        "narx",
        "predict",
        "--model",
        s(&model),
        "--path-data",
        s(&series_file),
        "--out",
        s(&from_series),
    ]));
    let from_map = d.join("a2.csv");
    let p2 = json(&ormp(&[
        "narx",
        "predict",
        "--model",
        s(&model),
        "--height",
        s(&map),
        "--path",
        s(&test_path),
        "--out",
        s(&from_map),
    ]));
    assert_eq!(p1["steps"], p2["steps"]);
    let (h1, r1) = read_csv(&from_series);
    let (h2, r2) = read_csv(&from_map);
    assert_eq!(h1, ["s", "u", "mean", "std", "a"]);
    assert_eq!(h2, ["s", "u", "mean", "std"]);
    let w = p1["first_step"].as_u64().expect("w") as usize;
    for (a, b) in r1.iter().zip(&r2) {
        assert_eq!(a[1], b[1], "the same heights");
    }
    // Same heights; the map run starts from zeros, the series run from the true first
    // accelerations, so they differ only through those initial values.
    let rmse = p1["error"]["rmse"].as_f64().expect("rmse");
    let sd = (td.iter().map(|r| r[3] * r[3]).sum::<f64>() / td.len() as f64).sqrt();
    assert!(
        rmse.is_finite() && rmse < 2.0 * sd,
        "rmse {rmse}, signal rms {sd}"
    );
    assert!(
        r1[w..].iter().all(|r| r[3] > 0.0),
        "a GP ensemble has a positive std"
    );
    // The training table holds four paths: predict takes one and says so.
    let many = ormp(&[
        "narx",
        "predict",
        "--model",
        s(&model),
        "--path-data",
        s(&data),
        "--out",
        s(&d.join("a4.csv")),
    ]);
    assert_eq!(many.status.code(), Some(1));
    let err = String::from_utf8_lossy(&many.stderr);
    assert!(err.contains("holds 4 paths"), "{err}");
    // A series sampled at another spacing is refused.
    let coarse = d.join("coarse.csv");
    std::fs::write(&coarse, "s,u\n0,0\n1,0\n2,0\n").expect("coarse");
    let bad = ormp(&[
        "narx",
        "predict",
        "--model",
        s(&model),
        "--path-data",
        s(&coarse),
        "--out",
        s(&d.join("a3.csv")),
    ]);
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("sampled every 1 m") && err.contains("every 0.5 m"),
        "{err}"
    );
}

#[test]
fn cluster_finds_three_separated_groups() {
    let dir = tempfile::tempdir().expect("tmp");
    let x = dir.path().join("x.csv");
    // Three tight groups in 3-D, 60 points each, on a deterministic lattice of offsets.
    let mut text = String::from("x1,x2,x3,tag\n");
    for (c, centre) in [[0.0, 0.0, 0.0], [10.0, 0.0, 5.0], [0.0, 10.0, -5.0]]
        .iter()
        .enumerate()
    {
        for k in 0..60 {
            let o = [
                ((k * 7) % 11) as f64 / 11.0 - 0.5,
                ((k * 5) % 13) as f64 / 13.0 - 0.5,
                ((k * 3) % 7) as f64 / 7.0 - 0.5,
            ];
            text.push_str(&format!(
                "{},{},{},g{c}\n",
                centre[0] + o[0],
                centre[1] + o[1],
                centre[2] + o[2]
            ));
        }
    }
    std::fs::write(&x, text).expect("x");
    let labels = dir.path().join("l.csv");
    let out = json(&ormp(&[
        "narx",
        "cluster",
        "--data",
        s(&x),
        "--components",
        "8",
        "--seed",
        "1",
        "--labels",
        s(&labels),
    ]));
    assert_eq!(out["effective_clusters"], 3);
    assert_eq!(out["columns"], serde_json::json!(["x1", "x2", "x3"]));
    let w: Vec<f64> = out["weights"]
        .as_array()
        .expect("w")
        .iter()
        .map(|v| v.as_f64().expect("f"))
        .collect();
    assert_eq!(w.len(), 8);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let (_, l) = read_csv(&labels);
    // Each group of 60 rows carries one label, and the three labels differ.
    let group: Vec<f64> = (0..3).map(|g| l[g * 60][1]).collect();
    for (k, r) in l.iter().enumerate() {
        assert_eq!(r[1], group[k / 60], "row {k}");
    }
    assert!(group[0] != group[1] && group[1] != group[2] && group[0] != group[2]);
}
