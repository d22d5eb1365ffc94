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
        .chain(["manifest.json", "summary.json", "README.md"].map(String::from))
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
    // misclassification: 0.15 is three standard errors. Steeper slope IDs (1 is 39 %, 21.3
    // deg, 6 is 17.5 %, 9.9 deg, in the study's percent-grade reading) are no easier: on
    // every soil the simulator's SMR does not rise with the slope beyond its 95 % intervals.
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
    assert_eq!(manifest["config"]["slopes"], "PercentGrade");
    // The reading is stated in the summary, the README and the printed summary's file.
    assert_eq!(
        report.slope_reading.unit,
        terrain_field::tables::SlopeUnit::PercentGrade
    );
    for f in ["README.md", "summary.txt"] {
        let text = std::fs::read_to_string(dir.path().join(f)).expect("text");
        assert!(text.contains("read as percent grade"), "{f}");
        assert!(text.contains("--slopes as-printed"), "{f}");
    }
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

#[test]
fn tiny_ch4_maps_are_a_planning_problem_at_rt_0_9() {
    // The study's default seed, tiny sizes: the real surrogate's GO/NO-GO map at R_t = 0.9.
    let dir = tempfile::tempdir().expect("tmp");
    let report = run(&Ch4Config::tiny(2024), dir.path()).expect("study runs");
    let chk = report
        .planning_case
        .checks
        .iter()
        .find(|c| c.r_t == 0.9)
        .expect("R_t = 0.9");
    assert!(
        (0.30..=0.85).contains(&chk.go_share),
        "GO share {}",
        chk.go_share
    );
    assert!(chk.is_planning_problem(), "{chk:?}");
    // Independently, from the written map.
    let go =
        terrain_field::asc::read_asc(dir.path().join("fig_4_18_go_no_go_rt0.9.asc")).expect("asc");
    let n = go.ncols();
    let open: Vec<bool> = go.data().iter().map(|v| *v == 1.0).collect();
    let case = crate::synth::CH4_CASE;
    let cell = |p: [f64; 2]| {
        let (c, r) = go.world_to_cell(p[0], p[1]).expect("on the map");
        go.index(c, r)
    };
    for p in case.endpoints() {
        assert!(open[cell(p)], "endpoint {p:?} is NO-GO");
    }
    let share = open.iter().filter(|o| **o).count() as f64 / open.len() as f64;
    assert_eq!(share, chk.go_share);
    let no_go_on_line = (0..=1000)
        .map(|k| {
            let f = f64::from(k) / 1000.0;
            let (s, t) = (case.start, case.goal);
            cell([s[0] + f * (t[0] - s[0]), s[1] + f * (t[1] - s[1])])
        })
        .filter(|&i| !open[i])
        .count();
    assert!(no_go_on_line > 0, "the straight S-T line meets no NO-GO");
    // The new obstacle cuts the S-T shortest path; a longer way round remains.
    let shortest = |open: &[bool], a, b| super::case::shortest_path(open, n, cell(a), cell(b));
    let (len, path) = shortest(&open, case.start, case.goal).expect("S and T are connected");
    let straight = (case.goal[0] - case.start[0]).hypot(case.goal[1] - case.start[1]);
    assert!(len > straight, "{len} vs {straight}");
    assert!(
        path.iter()
            .any(|&i| case.new_obstacle.contains(go.cell_center(i % n, i / n))),
        "the obstacle misses the shortest path"
    );
    let mut shut = open.clone();
    for (i, o) in shut.iter_mut().enumerate() {
        if case.new_obstacle.contains(go.cell_center(i % n, i / n)) {
            *o = false;
        }
    }
    let (detour, _) = shortest(&shut, case.start, case.goal).expect("a way round");
    assert!(detour > len, "{detour} vs {len}");
    assert_eq!(chk.grid_path_length, Some(len));
    assert_eq!(chk.grid_path_length_with_obstacle, Some(detour));
    for a in case.starts {
        for b in case.goals {
            assert!(shortest(&open, a, b).is_some() && shortest(&shut, a, b).is_some());
        }
    }
}

#[test]
fn the_as_printed_reading_is_a_variant_with_its_own_directory() {
    use terrain_field::tables::SlopeUnit;
    let pct = Ch4Config::tiny(1);
    let deg = Ch4Config::tiny(1).with_slopes(SlopeUnit::Degrees);
    assert_eq!((pct.dir_name(), deg.dir_name()), ("ch4", "ch4_as_printed"));
    assert_eq!(
        pct.table().expect("table").slope_unit().expect("unit"),
        Some(SlopeUnit::PercentGrade)
    );
    assert_eq!(
        deg.table().expect("table"),
        terrain_field::tables::builtin::table_4_3()
    );
    assert!(slope_reading_note(SlopeUnit::PercentGrade).contains("--slopes as-printed"));
    assert!(slope_reading_note(SlopeUnit::Degrees).contains("`cargo xtask case-study ch4`"));
    let root = tempfile::tempdir().expect("tmp");
    let e = crate::run_case_study("maps", true, 1, root.path(), Some(SlopeUnit::Degrees))
        .expect_err("not a ch4 option");
    assert!(e.to_string().contains("ch4 study only"), "{e}");
}
