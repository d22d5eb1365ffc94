//! The README's chain `ormp sim sweep` -> `ormp gp fit` -> `ormp smr-map --model`, run end to
//! end and checked against `ormp smr-map --simulator` on the same Monte Carlo samples: for
//! every slope/soil combination the surrogate's SMR is inside the simulator's 95 % interval,
//! or the tool said why not (the model extrapolates there, or is unsure of the samples' side
//! of the threshold).

use std::collections::BTreeMap;
use std::path::Path;

mod common;
use common::{json, ormp};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

/// Two rows of six cells: slope IDs 5 and 6 (the Table 4.3 slopes the HMMWV can climb on
/// some soils) against the six soil IDs, one cell per combination.
fn write_id_maps(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let head = "ncols 6\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n";
    let slope = dir.join("slope_ids.asc");
    let soil = dir.join("soil_ids.asc");
    std::fs::write(&slope, format!("{head}5 5 5 5 5 5\n6 6 6 6 6 6\n")).expect("write");
    std::fs::write(&soil, format!("{head}1 2 3 4 5 6\n1 2 3 4 5 6\n")).expect("write");
    (slope, soil)
}

/// One row of `combos.csv`.
#[derive(Debug, Clone, Copy)]
struct Row {
    smr: f64,
    ci: (f64, f64),
    /// Samples whose side of the threshold the model is unsure of (0 for the simulator).
    uncertain: f64,
}

fn read_combos(path: &Path) -> BTreeMap<(i32, i32), Row> {
    let mut rdr = csv::Reader::from_path(path).expect("combos.csv");
    let h = rdr.headers().expect("header").clone();
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (cs, cg, cm, lo, hi, un) = (
        col("slope_id"),
        col("soil_id"),
        col("smr"),
        col("ci_lo"),
        col("ci_hi"),
        col("uncertain_samples"),
    );
    rdr.records()
        .map(|r| {
            let r = r.expect("row");
            let f = |k: usize| r[k].parse::<f64>().expect("number");
            let key = (r[cs].parse().expect("id"), r[cg].parse().expect("id"));
            (
                key,
                Row {
                    smr: f(cm),
                    ci: (f(lo), f(hi)),
                    uncertain: f(un),
                },
            )
        })
        .collect()
}

fn id_pairs(v: &serde_json::Value) -> Vec<(i32, i32)> {
    v.as_array()
        .expect("list of pairs")
        .iter()
        .map(|p| {
            let a = p.as_array().expect("pair");
            (
                a[0].as_i64().expect("id") as i32,
                a[1].as_i64().expect("id") as i32,
            )
        })
        .collect()
}

#[test]
fn sweep_fit_smr_map_agrees_with_the_simulator_or_says_why_not() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();
    let (slope_ids, soil_ids) = write_id_maps(dir);
    // A box around Table 4.3's soils and slope 6 (the README's advice: sweep where the
    // map's soils are), k_phi and k_c log-uniform. Slope 5 (26.5 deg) lies beyond it: with
    // the SCM wheel the speed falls off a Coulomb cliff between about 20 and 30 deg, which a
    // 400-point GP cannot resolve, and there the surrogate must say it extrapolates.
    let sweep = dir.join("sweep.csv");
    let bounds = "slope_deg=10:24,k_phi=1e6:2e9,k_c=3e5:1e9,n=1.6:3.0,cohesion=250:1000,\
                  friction_angle=20:40,janosi_k=0.015:0.055";
    let out = ormp(&[
        "sim",
        "sweep",
        "--n",
        "400",
        "--seed",
        "1",
        "--bounds",
        bounds,
        "--out",
        s(&sweep),
    ]);
    let sw = json(&out);
    assert_eq!(sw["n"], 400);
    assert_eq!(sw["inputs"][3]["upper"], 3.0, "the sweep reports its box");
    let model = dir.join("gp.ron");
    json(&ormp(&[
        "gp",
        "fit",
        "--train",
        s(&sweep),
        "--target",
        "max_speed",
        "--kernel",
        "rbf-ard",
        "--seed",
        "1",
        "--out",
        s(&model),
    ]));
    let common = [
        "--slope-ids",
        s(&slope_ids),
        "--soil-ids",
        s(&soil_ids),
        "--n-mcs",
        "1000",
        "--seed",
        "3",
    ];
    let gp_dir = dir.join("smr_gp");
    let sim_dir = dir.join("smr_sim");
    let mut gp_args = vec!["smr-map", "--model", s(&model), "--out", s(&gp_dir)];
    gp_args.extend(common);
    let gp_out = ormp(&gp_args);
    let gp_report = json(&gp_out);
    let mut sim_args = vec!["smr-map", "--simulator", "hmmwv", "--out", s(&sim_dir)];
    sim_args.extend(common);
    let sim_report = json(&ormp(&sim_args));
    assert_eq!(sim_report["extrapolated_samples"], 0);
    assert_eq!(sim_report["uncertain_samples"], 0, "the simulator is exact");

    let gp = read_combos(&gp_dir.join("combos.csv"));
    let sim = read_combos(&sim_dir.join("combos.csv"));
    assert_eq!(gp.len(), 12);
    assert_eq!(
        gp.keys().collect::<Vec<_>>(),
        sim.keys().collect::<Vec<_>>()
    );
    let extrapolated = id_pairs(&gp_report["extrapolated_combos"]);
    let doubtful = id_pairs(&gp_report["doubtful_combos"]);
    let stderr = String::from_utf8_lossy(&gp_out.stderr);
    assert_eq!(
        stderr.contains("extrapolates"),
        !extrapolated.is_empty(),
        "{stderr}"
    );
    assert_eq!(
        stderr.contains("is unsure"),
        !doubtful.is_empty(),
        "{stderr}"
    );
    let mut confident = 0;
    for (key, g) in &gp {
        if key.0 == 5 {
            assert!(g.uncertain >= 500.0, "beyond the box: {key:?} {g:?}");
        }
        let m = sim[key];
        let inside = m.ci.0 <= g.smr && g.smr <= m.ci.1;
        let flagged = extrapolated.contains(key) || doubtful.contains(key);
        eprintln!(
            "slope {} / soil {}: gp {:.3} ({} unsure)  sim {:.3} [{:.3}, {:.3}]  extrapolated {}  \
             doubtful {}",
            key.0,
            key.1,
            g.smr,
            g.uncertain,
            m.smr,
            m.ci.0,
            m.ci.1,
            extrapolated.contains(key),
            doubtful.contains(key)
        );
        assert!(
            inside || flagged,
            "slope {} / soil {}: SMR {} from the surrogate, simulator {} [{}, {}], no warning",
            key.0,
            key.1,
            g.smr,
            m.smr,
            m.ci.0,
            m.ci.1
        );
        // Inside the box the model is sure of almost every sample.
        if !extrapolated.contains(key) && g.uncertain <= 0.05 * 1000.0 {
            confident += 1;
        }
    }
    // The warnings are not a blanket: a combination's flag may come from a few samples (at
    // an SMR near 1 the binomial interval is tight), but inside the box (slope 6) the
    // surrogate is unsure of at most 5 % of the samples on most soils, while beyond it
    // (slope 5) it is unsure of most of them.
    assert!(
        confident >= 4,
        "only {confident} of 12 combinations inside and sure"
    );
    // The mobile combinations are there: the simulator finds slope 6 / soil 1 mostly GO.
    assert!(sim[&(6, 1)].smr > 0.5, "{:?}", sim[&(6, 1)]);
}
