//! Tests of the `ch2` study.

use super::*;

/// The quick study on two maps (8 + 2 and 16 + 2 paths).
fn tiny(seed: u64) -> Ch2Config {
    let mut c = Ch2Config::quick(seed);
    c.maps = 2;
    c.scenarios[0].train = 8;
    c.scenarios[0].test = 2;
    c.scenarios[1].train = 16;
    c.scenarios[1].test = 2;
    c
}

#[test]
fn tiny_ch2_study_writes_every_output_with_every_method_scored() {
    let dir = tempfile::tempdir().expect("tmp");
    let summary = run(&tiny(3), dir.path()).expect("study runs");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("manifest.json")).expect("manifest"),
    )
    .expect("json");
    for o in manifest["outputs"].as_array().expect("outputs") {
        let p = dir.path().join(o.as_str().expect("name"));
        assert!(
            std::fs::metadata(&p).expect("exists").len() > 50,
            "{}",
            p.display()
        );
    }
    let names: Vec<&str> = manifest["outputs"]
        .as_array()
        .expect("outputs")
        .iter()
        .filter_map(|o| o.as_str())
        .collect();
    for fig in [
        "fig_2_11a_cluster_history.png",
        "fig_2_13_cluster_weights.png",
        "fig_2_14_prediction.png",
        "fig_2_19_abs_error.png",
        "fig_2_20_error_distribution.png",
    ] {
        assert!(names.contains(&fig), "{fig} missing from {names:?}");
    }
    // Table 2.2: seven methods in each scenario, every score finite and positive, and the
    // dissertation's numbers beside them.
    let table = std::fs::read_to_string(dir.path().join("table_2_2.csv")).expect("table");
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 14);
    for r in &rows {
        let cells: Vec<&str> = r.split(',').collect();
        let rmse: f64 = cells[4].parse().expect("rmse");
        let mae: f64 = cells[5].parse().expect("mae");
        let diss: f64 = cells[6].parse().expect("dissertation");
        assert!(
            rmse.is_finite() && mae > 0.0 && mae <= rmse && diss > 1.0,
            "{r}"
        );
    }
    // Every method is scored on the same test paths from the same step.
    for sc in summary["scenarios"].as_array().expect("scenarios") {
        let n = sc["test_paths"].as_array().expect("test").len();
        for s in sc["scores"].as_array().expect("scores") {
            assert_eq!(s["rmse_per_path"].as_array().expect("per path").len(), n);
        }
        // Scenario sizes: five paths per map, then nine.
        let per_map = if sc["scenario"]["nine_paths"].as_bool().expect("bool") {
            9
        } else {
            5
        };
        assert_eq!(sc["paths"], 2 * per_map);
    }
    // Table 2.1 has one row per DENA-DIFF cluster, each with the lag counts it tried.
    let t21 = std::fs::read_to_string(dir.path().join("table_2_1.csv")).expect("t21");
    assert!(t21.lines().count() >= 3, "{t21}");
    let text = std::fs::read_to_string(dir.path().join("summary.txt")).expect("summary");
    assert!(text.contains("ranking by RMSE, dissertation") && text.contains("scenario_2"));
}

#[test]
fn the_paths_follow_eq_2_36() {
    let c = Ch2Config::full(1);
    let five = data::scenario_paths(&c, false);
    let nine = data::scenario_paths(&c, true);
    assert_eq!((five.len(), nine.len()), (5, 9));
    for (a, b) in five.iter().chain(&nine) {
        assert_eq!((a[0], b[0]), (-140.0, 140.0));
        assert!(
            [a[1], b[1]]
                .iter()
                .all(|y| [-140.0, 0.0, 140.0].contains(y))
        );
    }
    // The five are among the nine.
    assert!(five.iter().all(|p| nine.contains(p)));
}
