//! End-to-end tests of `ormp reliability mcs|akmcs` and `ormp smr-map`: published benchmark
//! values, AK-MCS against Monte Carlo on the same population, an external model against its
//! exact answer, map invariants, and the README's example model `examples/my_model.py` (when
//! `python3` is there). Bad input and misbehaving models are in the table of `bad_input.rs`.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

mod common;
use common::{json, ormp};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

fn ci95(v: &serde_json::Value) -> (f64, f64) {
    let a = v["ci95"].as_array().expect("ci95 array");
    (a[0].as_f64().expect("lo"), a[1].as_f64().expect("hi"))
}

/// The `echo-sim` test binary of mobility-sim, when it was built into the same target
/// directory as `ormp`.
fn echo_sim() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_BIN_EXE_ormp")).parent()?;
    let name = format!("echo-sim{}", std::env::consts::EXE_SUFFIX);
    let p = dir.join(name);
    p.is_file().then_some(p)
}

#[test]
fn mcs_four_branch_matches_the_published_pf() {
    let v = json(&ormp(&[
        "reliability",
        "mcs",
        "--model",
        "four-branch",
        "--population",
        "200000",
        "--seed",
        "1",
    ]));
    assert_eq!(v["method"], "mcs");
    let pf = num(&v, "pf");
    let cov = num(&v, "cov");
    let published = 4.416e-3;
    assert!(
        (pf - published).abs() < 3.0 * cov * pf,
        "pf {pf} (cov {cov}) vs published {published}"
    );
    let (lo, hi) = ci95(&v);
    assert!(lo < pf && pf < hi, "ci95 [{lo}, {hi}] must contain {pf}");
    assert!(lo < published && published < hi);
    assert_eq!(v["calls"].as_u64(), Some(200_000));
    assert_eq!(v["population"].as_u64(), Some(200_000));
    assert_eq!(v["history"].as_array().map(Vec::len), Some(0));
    // pf is the failure fraction and cov its binomial coefficient of variation.
    let f = v["failures"].as_u64().expect("failures") as f64;
    assert_eq!(pf, f / 200_000.0);
    assert!((cov - ((1.0 - pf) / (200_000.0 * pf)).sqrt()).abs() < 1e-12);
}

#[test]
fn akmcs_four_branch_agrees_with_mcs_on_the_same_population() {
    let common = [
        "--model",
        "four-branch",
        "--population",
        "100000",
        "--seed",
        "2",
    ];
    let mut args = vec!["reliability", "mcs"];
    args.extend(common);
    let mc = json(&ormp(&args));
    let mut args = vec!["reliability", "akmcs"];
    args.extend(common);
    let ak = json(&ormp(&args));
    assert_eq!(ak["method"], "akmcs");
    let (pf_mc, pf_ak) = (num(&mc, "pf"), num(&ak, "pf"));
    assert!(
        (pf_ak - pf_mc).abs() <= 0.02 * pf_mc,
        "AK-MCS pf {pf_ak} vs MCS pf {pf_mc} on the same population"
    );
    let calls = ak["calls"].as_u64().expect("calls");
    assert!(calls < 200, "{calls} calls");
    assert_eq!(ak["stop"], "Converged");
    assert_eq!(ak["population"].as_u64(), Some(100_000));
    let history = ak["history"].as_array().expect("history");
    assert!(!history.is_empty());
    let first = &history[0];
    // 12 random rows and the 4 axial ones (per input its smallest and largest value).
    assert_eq!(first["calls"].as_u64(), Some(16), "default initial design");
    for key in ["criterion", "pf", "refit", "full_pass", "predicted"] {
        assert!(
            !first[key].is_null(),
            "history entry lacks `{key}`: {first}"
        );
    }
    // Calls never decrease; the last entry is the accepted model (U >= 2 on a full pass).
    let calls_seq: Vec<u64> = history
        .iter()
        .map(|h| h["calls"].as_u64().expect("calls"))
        .collect();
    assert!(calls_seq.windows(2).all(|w| w[0] <= w[1]));
    let last = history.last().expect("last");
    assert_eq!(last["calls"].as_u64(), Some(calls));
    assert!(num(last, "criterion") >= 2.0);
    assert_eq!(last["full_pass"], true);
    assert_eq!(num(last, "pf"), pf_ak);
    let (lo, hi) = ci95(&ak);
    assert!(lo < pf_ak && pf_ak < hi);
}

/// Without --population, AK-MCS starts from 10^4 points and grows them until COV(Pf) <= 5 %
/// (geometric refits and the bounded screen by default); the history records the size.
#[test]
fn akmcs_without_a_population_grows_one_to_the_cov_target() {
    let v = json(&ormp(&[
        "reliability",
        "akmcs",
        "--model",
        "four-branch",
        "--seed",
        "1",
    ]));
    assert_eq!(v["stop"], "Converged");
    let (pf, cov) = (num(&v, "pf"), num(&v, "cov"));
    assert!(cov <= 0.05, "cov {cov}");
    // Published Pf 4.416e-3 from 10^6 samples (COV 1.5 %).
    let z = (pf - 4.416e-3).abs() / (pf * (cov * cov + 0.015 * 0.015).sqrt());
    assert!(z <= 3.0, "pf {pf}: {z} COV from the published value");
    let history = v["history"].as_array().expect("history");
    assert_eq!(history[0]["population"].as_u64(), Some(10_000));
    let n = v["population"].as_u64().expect("population");
    assert!(n > 10_000, "{n}");
    assert_eq!(
        history.last().expect("last")["population"].as_u64(),
        Some(n)
    );
    // COV = sqrt((1 - Pf) / (N Pf)) of the final population.
    assert!((cov - ((1.0 - pf) / (n as f64 * pf)).sqrt()).abs() < 1e-12);
}

/// --population N is a fixed population: a COV target it misses is reported, not chased;
/// a bad --refit-ratio is refused.
#[test]
fn akmcs_fixed_population_does_not_grow() {
    let v = json(&ormp(&[
        "reliability",
        "akmcs",
        "--model",
        "four-branch",
        "--population",
        "20000",
        "--cov-target",
        "0.05",
        "--refit-ratio",
        "1.1",
        "--seed",
        "3",
    ]));
    assert_eq!(v["stop"], "CovTargetUnmet");
    assert_eq!(v["population"].as_u64(), Some(20_000));
    assert!(num(&v, "cov") > 0.05);
    let out = ormp(&[
        "reliability",
        "akmcs",
        "--model",
        "four-branch",
        "--refit-ratio",
        "1",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--refit-ratio 1"), "{err}");
}

#[test]
fn mcs_with_the_echo_sim_model_counts_exactly_the_slow_points() {
    let Some(echo) = echo_sim() else {
        eprintln!(
            "skipped: no echo-sim next to {} (build it with `cargo build -p mobility-sim --bin echo-sim`)",
            env!("CARGO_BIN_EXE_ormp")
        );
        return;
    };
    // echo-sim answers with the quasi-static HMMWV maximum speed of the seven Table 4.2
    // inputs, the same model as `ormp sim sweep` (default vehicle hmmwv, method static). So
    // with g = V - 2 the exact Pf of a population is the fraction of sweep rows whose
    // max_speed is below 2 m/s.
    let tmp = tempfile::tempdir().expect("tmp");
    let sweep = tmp.path().join("sweep.csv");
    json(&ormp(&[
        "sim",
        "sweep",
        "--n",
        "120",
        "--seed",
        "5",
        "--out",
        s(&sweep),
    ]));
    let text = std::fs::read_to_string(&sweep).expect("sweep csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header.len(), 9);
    assert_eq!(header[8], "immobility");
    let mut pop = header[..7].join(",") + "\n";
    let mut slow = 0usize;
    let mut n = 0usize;
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let cells: Vec<&str> = line.split(',').collect();
        pop.push_str(&cells[..7].join(","));
        pop.push('\n');
        let v: f64 = cells[7].parse().expect("speed");
        if v < 2.0 {
            slow += 1;
        }
        n += 1;
    }
    assert_eq!(n, 120);
    assert!(
        0 < slow && slow < n,
        "a mixed population: {slow} of {n} slow"
    );
    let pop_path = tmp.path().join("pop.csv");
    std::fs::write(&pop_path, pop).expect("write population");
    let v = json(&ormp(&[
        "reliability",
        "mcs",
        "--model-cmd",
        s(&echo),
        "--dim",
        "7",
        "--threshold",
        "2",
        "--population-file",
        s(&pop_path),
    ]));
    assert_eq!(v["failures"].as_u64(), Some(slow as u64));
    assert_eq!(num(&v, "pf"), slow as f64 / n as f64);
    assert_eq!(v["calls"].as_u64(), Some(n as u64));
    let (lo, hi) = ci95(&v);
    assert!(lo < num(&v, "pf") && num(&v, "pf") < hi);
}

#[test]
fn an_external_model_with_more_outputs_than_used_works() {
    let Some(echo) = echo_sim() else {
        eprintln!(
            "skipped: no echo-sim next to {} (build it with `cargo build -p mobility-sim --bin echo-sim`)",
            env!("CARGO_BIN_EXE_ormp")
        );
        return;
    };
    let tmp = tempfile::tempdir().expect("tmp");
    // Twenty points of the seven Table 4.2 inputs that echo-sim evaluates.
    let mut pop = String::from("slope,k_phi,k_c,n,c,phi,k\n");
    for k in 0..20 {
        pop.push_str(&format!("{},1000000,1000000,1,100,30,0.01\n", k % 15));
    }
    let pop_path = tmp.path().join("pop.csv");
    std::fs::write(&pop_path, pop).expect("write population");
    // Output 2 of `--outputs 3` is `v + 2`, so g = v + 2 - 4 fails exactly where v < 2.
    let cmd = format!("{} --outputs 3", s(&echo));
    let run = |output: &str, threshold: &str| {
        json(&ormp(&[
            "reliability",
            "mcs",
            "--model-cmd",
            &cmd,
            "--dim",
            "7",
            "--timeout",
            "1e300",
            "--output",
            output,
            "--threshold",
            threshold,
            "--population-file",
            s(&pop_path),
        ]))
    };
    let v = run("2", "4");
    assert_eq!(v["calls"].as_u64(), Some(20));
    assert_eq!(v["failures"], run("0", "2")["failures"]);
}

/// `--batch 4` adds four points per iteration (calls go up by 4 between iterations, or not at
/// all on the refit and full pass before a stop), reaches the published Pf and takes fewer
/// iterations than `--batch 1` on the same population.
#[test]
fn akmcs_batch_adds_k_points_per_iteration() {
    let go = |k: &str| {
        json(&ormp(&[
            "reliability",
            "akmcs",
            "--model",
            "four-branch",
            "--population",
            "100000",
            "--refit-ratio",
            "1.1",
            "--seed",
            "3",
            "--batch",
            k,
        ]))
    };
    let (one, four) = (go("1"), go("4"));
    let iterations = |v: &serde_json::Value| v["history"].as_array().expect("history").len();
    for (k, v) in [(1, &one), (4, &four)] {
        println!(
            "--batch {k}: {} calls, {} iterations, pf {}",
            v["calls"],
            iterations(v),
            v["pf"]
        );
        assert_eq!(v["stop"], "Converged");
        let (pf, cov) = (num(v, "pf"), num(v, "cov"));
        let z = (pf - 4.416e-3).abs() / (pf * (cov * cov + 0.015 * 0.015).sqrt());
        assert!(
            z <= 3.0,
            "--batch {k}: pf {pf}: {z} COV from the published value"
        );
    }
    let calls: Vec<u64> = four["history"]
        .as_array()
        .expect("history")
        .iter()
        .map(|h| h["calls"].as_u64().expect("calls"))
        .collect();
    assert_eq!(calls[0], 16);
    // The report echoes the options the run used.
    assert_eq!(four["options"]["batch"].as_u64(), Some(4));
    assert_eq!(four["options"]["axial"].as_bool(), Some(true));
    assert!(
        calls.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 4),
        "{calls:?}"
    );
    assert!(calls.windows(2).any(|w| w[1] == w[0] + 4));
    assert!(iterations(&four) < iterations(&one));
}

fn have_python3() -> bool {
    std::process::Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `ormp args...` run from the workspace root (so that `examples/...` resolves as in the
/// README).
fn ormp_in_root(args: &[&str]) -> std::process::Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("the workspace root");
    std::process::Command::new(env!("CARGO_BIN_EXE_ormp"))
        .args(args)
        .current_dir(root)
        .output()
        .expect("run ormp")
}

#[test]
fn the_readme_example_model_matches_the_built_in_four_branch() {
    if !have_python3() {
        eprintln!("skipped: python3 is not on PATH (examples/my_model.py needs it)");
        return;
    }
    // The README's command, as written.
    let readme = [
        "reliability",
        "akmcs",
        "--model-cmd",
        "python3 examples/my_model.py",
        "--dim",
        "2",
        "--dist",
        "std-normal",
        "--population",
        "100000",
        "--seed",
        "1",
    ];
    let py = json(&ormp_in_root(&readme));
    let builtin = json(&ormp(&[
        "reliability",
        "akmcs",
        "--model",
        "four-branch",
        "--dist",
        "std-normal",
        "--population",
        "100000",
        "--seed",
        "1",
    ]));
    // The same g, bit for bit (the same formula in the same order; JSON round-trips
    // doubles exactly), so the same run.
    for key in ["pf", "cov", "calls", "failures", "stop"] {
        assert_eq!(py[key], builtin[key], "`{key}`: {py} vs {builtin}");
    }
    assert_eq!(py["model"], "python3 examples/my_model.py");
    let pf = num(&py, "pf");
    assert!((pf - 4.416e-3).abs() < 1e-3, "pf {pf}");
}

/// Writes an ESRI ASCII grid with `rows` listed north first.
fn write_asc(path: &Path, rows: &[&[i32]]) {
    let mut t = format!(
        "ncols {}\nnrows {}\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n",
        rows[0].len(),
        rows.len()
    );
    for r in rows {
        let line: Vec<String> = r.iter().map(i32::to_string).collect();
        t.push_str(&line.join(" "));
        t.push('\n');
    }
    std::fs::write(path, t).expect("write asc");
}

/// The data values of an `.asc` file, in file order.
fn read_values(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).expect("read asc");
    text.lines()
        .skip(6)
        .flat_map(|l| {
            l.split_whitespace()
                .map(|v| v.parse::<f64>().expect("number"))
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn smr_map_with_the_simulator_is_consistent_across_outputs() {
    let tmp = tempfile::tempdir().expect("tmp");
    let slope = tmp.path().join("slope_ids.asc");
    let soil = tmp.path().join("soil_ids.asc");
    // 3 x 2 cells, four distinct (slope, soil) combinations, one of them three times.
    let slope_rows: [&[i32]; 2] = [&[6, 6, 5], &[6, 1, 5]];
    let soil_rows: [&[i32]; 2] = [&[1, 1, 3], &[1, 4, 2]];
    write_asc(&slope, &slope_rows);
    write_asc(&soil, &soil_rows);
    let out = tmp.path().join("out");
    let v = json(&ormp(&[
        "smr-map",
        "--simulator",
        "hmmwv",
        "--n-mcs",
        "200",
        "--slope-ids",
        s(&slope),
        "--soil-ids",
        s(&soil),
        "--rt",
        "0.8,0.9,0.95",
        "--seed",
        "7",
        "--out",
        s(&out),
    ]));
    for f in [
        "smr.asc",
        "smr.png",
        "speed_at_mean.asc",
        "speed_at_mean.png",
        "expected_speed.asc",
        "expected_speed.png",
        "go_nogo_rt0.8.asc",
        "go_nogo_rt0.8.png",
        "go_nogo_rt0.9.asc",
        "go_nogo_rt0.95.asc",
        "go_nogo_rt0.95.png",
        "combos.csv",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let smr = read_values(&out.join("smr.asc"));
    assert_eq!(smr.len(), 6);
    assert!(smr.iter().all(|v| (0.0..=1.0).contains(v)), "{smr:?}");

    // Same IDs, same SMR.
    let ids: Vec<(i32, i32)> = slope_rows
        .iter()
        .zip(&soil_rows)
        .flat_map(|(a, b)| a.iter().copied().zip(b.iter().copied()))
        .collect();
    let mut by_ids: HashMap<(i32, i32), f64> = HashMap::new();
    for (k, id) in ids.iter().enumerate() {
        let prev = *by_ids.entry(*id).or_insert(smr[k]);
        assert_eq!(prev, smr[k], "cells with IDs {id:?} differ");
    }

    // GO maps are nested: every GO cell at a higher target is GO at a lower one, and each
    // is SMR >= r_t exactly.
    let targets = [0.8, 0.9, 0.95];
    let go: Vec<Vec<f64>> = targets
        .iter()
        .map(|rt| read_values(&out.join(format!("go_nogo_rt{rt}.asc"))))
        .collect();
    for (g, rt) in go.iter().zip(targets) {
        for (cell, smr_v) in g.iter().zip(&smr) {
            assert_eq!(*cell, if *smr_v >= rt { 1.0 } else { 0.0 });
        }
    }
    for (k, ((lo, mid), hi)) in go[0].iter().zip(&go[1]).zip(&go[2]).enumerate() {
        assert!(
            hi <= mid && mid <= lo,
            "cell {k}: GO at a higher target only"
        );
    }
    let reported = v["go_nogo"].as_array().expect("go_nogo");
    assert_eq!(reported.len(), 3);
    for (r, g) in reported.iter().zip(&go) {
        let n_go = g.iter().filter(|c| **c == 1.0).count() as u64;
        assert_eq!(r["go_cells"].as_u64(), Some(n_go));
        assert_eq!(r["no_go_cells"].as_u64(), Some(6 - n_go));
    }

    // combos.csv: one row per distinct combination, counts summing to the six cells.
    let text = std::fs::read_to_string(out.join("combos.csv")).expect("combos");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "slope_id,soil_id,cells,smr,ci_lo,ci_hi,speed_at_mean,expected_speed,extrapolated_samples,uncertain_samples"
        )
    );
    let mut rows: BTreeMap<(i32, i32), (usize, f64)> = BTreeMap::new();
    for line in lines.filter(|l| !l.is_empty()) {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c.len(), 10);
        // The simulator itself never extrapolates and is sure of every sample.
        assert_eq!((c[8], c[9]), ("0", "0"), "{line}");
        let key = (c[0].parse().expect("slope"), c[1].parse().expect("soil"));
        let cells: usize = c[2].parse().expect("cells");
        let smr_v: f64 = c[3].parse().expect("smr");
        let (lo, hi): (f64, f64) = (c[4].parse().expect("lo"), c[5].parse().expect("hi"));
        assert!(lo <= smr_v && smr_v <= hi, "{line}");
        assert!(
            rows.insert(key, (cells, smr_v)).is_none(),
            "duplicate {key:?}"
        );
    }
    let distinct: std::collections::BTreeSet<(i32, i32)> = ids.iter().copied().collect();
    assert_eq!(
        rows.keys().copied().collect::<Vec<_>>(),
        distinct.into_iter().collect::<Vec<_>>()
    );
    assert_eq!(rows.values().map(|r| r.0).sum::<usize>(), 6);
    assert_eq!(rows[&(6, 1)].0, 3);
    for (id, (_, smr_v)) in &rows {
        assert_eq!(by_ids[id], *smr_v);
    }
    assert_eq!(v["combos"].as_array().map(Vec::len), Some(rows.len()));
    assert_eq!(v["cells"].as_u64(), Some(6));
}
