//! `ormp update` end to end: observations along a path over two ID maps give the library's
//! filter result, and its files; a SILK surrogate can stand in for the model.

use std::path::Path;

mod common;
use common::{json, ormp};
use mission::update::{UpdateOptions, read_observations, run_update};
use reliability::mmr::{Eq342, PathPoint};

/// A 40 x 20 map of 10 m cells, slope ID 3 and soil ID 2 everywhere.
fn maps(dir: &Path) -> (String, String) {
    let asc = |name: &str, id: i32| {
        let mut t = String::from(
            "ncols 40\nnrows 20\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n",
        );
        for _ in 0..20 {
            let row: Vec<String> = (0..40).map(|_| id.to_string()).collect();
            t.push_str(&row.join(" "));
            t.push('\n');
        }
        let p = dir.join(name);
        std::fs::write(&p, t).expect("write");
        p.display().to_string()
    };
    (asc("slope.asc", 3), asc("soil.asc", 2))
}

#[test]
fn update_equals_the_library_and_writes_its_files() {
    let dir = tempfile::tempdir().expect("tmp");
    let (slope, soil) = maps(dir.path());
    let mut path = String::from("x,y\n");
    for k in 0..30 {
        path.push_str(&format!("{},{}\n", 5.0 + 10.0 * k as f64, 103.0));
    }
    let path_file = dir.path().join("path.csv");
    std::fs::write(&path_file, path).expect("path");
    // Ten visited points; slow speeds, two measurements at point 4.
    let mut obs = String::from("point,speed,slope\n");
    for k in 1..=10 {
        obs.push_str(&format!("{k},{},12.1\n", 2.55 - 0.01 * k as f64));
        if k == 4 {
            obs.push_str("4,2.50,12.1\n");
        }
    }
    let obs_file = dir.path().join("obs.csv");
    std::fs::write(&obs_file, obs).expect("obs");
    let out_dir = dir.path().join("u");
    let (p, o, od) = (
        path_file.display().to_string(),
        obs_file.display().to_string(),
        out_dir.display().to_string(),
    );
    let args = [
        "update",
        "--slope-ids",
        &slope,
        "--soil-ids",
        &soil,
        "--path",
        &p,
        "--observations",
        &o,
        "--threshold",
        "2.5",
        "--particles",
        "800",
        "--noise",
        "0.05",
        "--seed",
        "6",
        "--out",
        &od,
    ];
    let v = json(&ormp(&args));
    assert_eq!(v["observed_points"], 10);
    for f in [
        "pf_history.csv",
        "rmd_cdf.csv",
        "posterior.csv",
        "pf_history.png",
    ] {
        assert!(out_dir.join(f).is_file(), "{f}");
    }
    // The library on the same points (Table 3.1 lengths in cells: x / 10, y / 10).
    let table = terrain_field::tables::builtin::table_3_1();
    let points: Vec<PathPoint> = (0..30)
        .map(|k| PathPoint {
            x: (5.0 + 10.0 * k as f64) / 10.0,
            y: 10.3,
            slope_id: Some(3),
            soil_id: 2,
        })
        .collect();
    let names: Vec<String> = [
        "slope",
        "cohesive_strength",
        "friction_coefficient",
        "bulk_density",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let observations = read_observations(&obs_file, &names, 30).expect("obs");
    assert_eq!(observations.points[3].speeds.len(), 2);
    let options = UpdateOptions {
        filter: bayes_update::PathFilterOptions {
            particles: 800,
            noise_std: 0.05,
            seed: 6,
            ..Default::default()
        },
        forecast_every: 1,
    };
    let r = run_update(
        &Eq342,
        &table,
        &points,
        2.5,
        &observations,
        &options,
        &mut |_| {},
    )
    .expect("library");
    let last = r.forecasts.last().expect("forecast");
    assert_eq!(v["pf"].as_f64(), Some(last.pf));
    assert_eq!(v["prior_pf"].as_f64(), Some(r.prior.pf));
    // Slow observed speeds on soil 2 (mean speed about 2.7 m/s) raise the failure
    // probability of the rest of the path (the comparison can fail).
    assert!(last.pf > r.prior.pf, "{} vs prior {}", last.pf, r.prior.pf);
    let csv = std::fs::read_to_string(out_dir.join("pf_history.csv")).expect("csv");
    assert_eq!(
        csv.lines().count(),
        1 + 1 + 10,
        "header, prior, ten forecasts"
    );

    // A SILK surrogate in place of the model.
    let mut silk_args = args.to_vec();
    silk_args.extend(["--likelihood", "silk", "--samples", "2000"]);
    let s = json(&ormp(&silk_args));
    assert!(
        s["model"].as_str().is_some_and(|m| m.starts_with("silk (")),
        "{s}"
    );
    // Prior 0, exact model 0.56, the 15-call surrogate 0.54 on this seed.
    assert!((s["pf"].as_f64().expect("pf") - last.pf).abs() < 0.1, "{s}");
}
