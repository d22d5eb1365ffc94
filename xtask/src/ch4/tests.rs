//! Tests of the `ch4` study.

use super::*;
use mobility_sim::Simulator;
use mobility_sim::Vehicle;
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use terrain_field::Grid;

#[test]
fn tiny_ch4_study_writes_every_output_and_checks_against_the_simulator() {
    let dir = tempfile::tempdir().expect("tmp");
    let report = run(&Ch4Config::tiny(5), dir.path()).expect("study runs");
    for o in report
        .outputs
        .iter()
        .cloned()
        .chain(["manifest.json".into(), "summary.json".into()])
    {
        let p = dir.path().join(&o);
        assert!(
            std::fs::metadata(&p).expect("exists").len() > 50,
            "{}",
            p.display()
        );
    }
    // Nested GO maps (also checked in `run`), re-read from the .asc files.
    let mut prev: Option<Grid<f64>> = None;
    for rt in [0.8, 0.9, 0.95] {
        let g =
            terrain_field::asc::read_asc(dir.path().join(format!("fig_4_18_go_no_go_rt{rt}.asc")))
                .expect("asc");
        assert_eq!((g.ncols(), g.nrows()), (60, 60));
        if let Some(p) = &prev {
            for (a, b) in p.data().iter().zip(g.data()) {
                assert!(*b != 1.0 || *a == 1.0, "not nested at R_t = {rt}");
            }
        }
        prev = Some(g);
    }
    // Surrogate SMR (after map refinement) vs simulator SMR per combination. The two
    // come from independent samples of 200 each, so their difference has a standard
    // error of at most sqrt(2 * 0.25 / 200) = 0.05 on top of the surrogate's
    // misclassification: 0.15 is three standard errors. Steeper slope IDs (1 is 39 deg, 6 is
    // 17.5 deg) are no easier: on every soil the simulator's SMR does not rise with the
    // slope beyond its 95 % intervals. (With the SCM wheel mobility is Coulomb-limited, so
    // the steep IDs keep a small SMR where a sample's friction angle exceeds the slope.)
    let mut rdr = csv::Reader::from_path(dir.path().join("combos.csv")).expect("csv");
    let mut n = 0;
    let mut by_soil: std::collections::BTreeMap<i32, Vec<(i32, f64, f64, f64)>> =
        std::collections::BTreeMap::new();
    for rec in rdr.records() {
        let rec = rec.expect("row");
        let slope_id: i32 = rec[0].parse().expect("slope_id");
        let gp: f64 = rec[3].parse().expect("smr_gp");
        let sim: f64 = rec[4].parse().expect("smr_sim");
        let (lo, hi): (f64, f64) = (rec[5].parse().expect("lo"), rec[6].parse().expect("hi"));
        assert!(lo <= sim && sim <= hi, "{rec:?}");
        assert!((0.0..=1.0).contains(&gp), "{rec:?}");
        assert!((gp - sim).abs() <= 0.15, "{rec:?}");
        let soil_id: i32 = rec[1].parse().expect("soil_id");
        by_soil
            .entry(soil_id)
            .or_default()
            .push((slope_id, sim, lo, hi));
        n += 1;
    }
    for (soil, mut rows) in by_soil {
        rows.sort_by_key(|r| r.0);
        for w in rows.windows(2) {
            let (steep, gentle) = (w[0], w[1]);
            assert!(
                steep.2 <= gentle.3,
                "soil {soil}: slope ID {} SMR {} above slope ID {} SMR {}",
                steep.0,
                steep.1,
                gentle.0,
                gentle.1
            );
        }
    }
    assert!(n >= 6, "{n} combinations");
    // AK-MCS Pf vs the population's true Pf.
    let (truth, cov) = (report.pf_true.pf, report.pf_true.cov);
    let pf = report.methods[0].pf;
    assert!(
        (pf - truth).abs() <= (0.1 * truth).max(3.0 * cov * truth),
        "AK-MCS {pf} vs {truth}"
    );
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("manifest.json")).expect("manifest"),
    )
    .expect("json");
    assert_eq!(manifest["config"]["seed"], 5);
    assert!(manifest["timings"]["total_s"].as_f64().expect("t") > 0.0);
    // Every option the libraries ran with is recorded, as run.
    let o = &manifest["options"];
    assert_eq!(o["akmcs_u"]["u_stop"], 2.0);
    assert_eq!(o["akmcs_variance"]["learning"], "Variance");
    assert_eq!(
        o["refine"]["akmcs"]["max_calls"],
        report.akmcs_u.calls + Ch4Config::tiny(5).refine_max_calls
    );
    assert_eq!(o["smr_sim"]["n_mcs"], Ch4Config::tiny(5).sim_n_mcs);
    assert_eq!(o["gp"]["restarts"], Ch4Config::tiny(5).gp_restarts);
}

#[test]
fn coordinate_limit_state_maps_back_to_raw_units() {
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv().expect("hmmwv"), SpeedMethod::QuasiStatic)
        .expect("sim");
    let raw_ls = reliability::SimulatorLimitState::new(&sim, 0, 2.0).expect("ls");
    let schema = Ch4Config::tiny(1).schema().expect("schema");
    let ls = reliability::CoordLimitState::new(&raw_ls, schema.clone()).expect("coords");
    let z = [10.0, 8.0, 7.5, 2.2, 500.0, 30.0, 0.03];
    let raw = schema.to_values(&z);
    assert_eq!(raw[0], 10.0);
    assert!((raw[1] - 1e8).abs() < 1e-3 && (raw[2] - 10f64.powf(7.5)).abs() < 1e-3);
    let v = sim.eval(&raw).expect("eval")[0];
    assert!((reliability::LimitState::eval(&ls, &z).expect("g") - (v - 2.0)).abs() < 1e-12);
}
