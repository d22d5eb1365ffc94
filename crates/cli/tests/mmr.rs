//! `ormp mmr` end to end: a path file over two ID maps gives the MMR the library computes on
//! the same points (the map-units-to-cells conversion and the ID lookup checked by building
//! the points by hand). Bad paths are rows of `bad_input.rs`.

use std::path::Path;

mod common;
use common::{json, ormp};
use reliability::mmr::{Eq342, PathMmr, PathPoint, SilkOptions, silk};

/// A 40 x 20 map of 10 m cells: slope ID 3 west of x = 200, 5 east; soil ID 1 west of x =
/// 250, 3 up to x = 380, water (0) beyond.
fn maps(dir: &Path) -> (String, String) {
    let asc = |name: &str, f: &dyn Fn(usize) -> i32| {
        let mut t = String::from(
            "ncols 40\nnrows 20\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n",
        );
        for _ in 0..20 {
            let row: Vec<String> = (0..40).map(|c| f(c).to_string()).collect();
            t.push_str(&row.join(" "));
            t.push('\n');
        }
        let p = dir.join(name);
        std::fs::write(&p, t).expect("write");
        p.display().to_string()
    };
    (
        asc("slope.asc", &|c| if c < 20 { 3 } else { 5 }),
        asc("soil.asc", &|c| match c {
            0..25 => 1,
            25..38 => 3,
            _ => 0,
        }),
    )
}

fn path_file(dir: &Path, name: &str, xy: &[(f64, f64)]) -> String {
    let mut t = String::from("x,y\n");
    for (x, y) in xy {
        t.push_str(&format!("{x},{y}\n"));
    }
    let p = dir.join(name);
    std::fs::write(&p, t).expect("write");
    p.display().to_string()
}

#[test]
fn mmr_of_a_path_equals_the_library_on_the_same_points() {
    let dir = tempfile::tempdir().expect("tmp");
    let (slope, soil) = maps(dir.path());
    let xy: Vec<(f64, f64)> = (0..30).map(|k| (5.0 + 10.0 * k as f64, 103.0)).collect();
    let path = path_file(dir.path(), "path.csv", &xy);
    let out = ormp(&[
        "mmr",
        "--slope-ids",
        &slope,
        "--soil-ids",
        &soil,
        "--path",
        &path,
        "--threshold",
        "2.01",
        "--samples",
        "5000",
        "--seed",
        "3",
    ]);
    let v = json(&out);
    assert_eq!(v["points"], 30);
    assert_eq!(v["samples"], 5000);
    assert_eq!(v["calls"], 150_000);
    let (mmr, pf) = (
        v["mmr"].as_f64().expect("mmr"),
        v["pf"].as_f64().expect("pf"),
    );
    assert!((mmr + pf - 1.0).abs() < 1e-12);
    assert!(mmr > 0.05 && mmr <= v["smr_min"].as_f64().expect("smr_min"));
    // The same points by hand: Table 3.1 lengths are in cells, so x / 10, y / 10.
    let points: Vec<PathPoint> = xy
        .iter()
        .map(|&(x, y)| {
            let c = (x / 10.0).floor() as usize;
            PathPoint {
                x: x / 10.0,
                y: y / 10.0,
                slope_id: Some(if c < 20 { 3 } else { 5 }),
                soil_id: if c < 25 { 1 } else { 3 },
            }
        })
        .collect();
    let table = terrain_field::tables::builtin::table_3_1();
    let mut m = PathMmr::new(&table, 2.01, 5000, 3).expect("mmr");
    m.extend(&Eq342, &points).expect("extend");
    assert_eq!(m.estimate().mmr, mmr);

    // SILK on the same realizations: the library's result, a few calls, and within three
    // standard errors of the Monte Carlo estimate.
    let out = ormp(&[
        "mmr",
        "--slope-ids",
        &slope,
        "--soil-ids",
        &soil,
        "--path",
        &path,
        "--threshold",
        "2.01",
        "--samples",
        "5000",
        "--seed",
        "3",
        "--method",
        "silk",
    ]);
    let s = json(&out);
    assert_eq!(s["method"], "silk");
    assert_eq!(s["converged"], true);
    let r = silk(
        m.fields(),
        2.01,
        &Eq342,
        &SilkOptions {
            seed: 3,
            ..SilkOptions::default()
        },
    )
    .expect("silk");
    assert_eq!(s["pf"].as_f64(), Some(r.failure.pf));
    assert_eq!(s["calls"].as_u64(), Some(r.calls as u64));
    assert_eq!(s["history"].as_array().map(Vec::len), Some(r.history.len()));
    let se = (pf * (1.0 - pf) / 5000.0).sqrt();
    assert!(
        (r.failure.pf - pf).abs() <= 3.0 * se,
        "{} vs {pf}",
        r.failure.pf
    );
}

#[test]
fn mmr_with_a_surrogate_file_equals_the_library() {
    let dir = tempfile::tempdir().expect("tmp");
    let (slope, soil) = maps(dir.path());
    let xy: Vec<(f64, f64)> = (0..20).map(|k| (5.0 + 10.0 * k as f64, 103.0)).collect();
    let path = path_file(dir.path(), "path.csv", &xy);
    // Eq. 3.42 on a grid over slope IDs 3 and 5 and soil IDs 1 and 3 (+/- 3 sd), with the
    // table's parameter names as columns.
    let mut t = String::from("slope,cohesive_strength,friction_coefficient,bulk_density,speed\n");
    for i in 0..120 {
        let u = |k: usize| ((i * (2 * k + 3) + k * 7) % 120) as f64 / 119.0;
        let y = [
            10.5 + 7.0 * u(0),
            0.1 + 6.3 * u(1),
            0.0 + 0.8 * u(2),
            0.0 + 2.5 * u(3),
        ];
        let v = Eq342::speed(&y);
        t.push_str(&format!("{},{},{},{},{v}\n", y[0], y[1], y[2], y[3]));
    }
    let train = dir.path().join("train.csv");
    std::fs::write(&train, t).expect("train");
    let model = dir.path().join("m.ron");
    let (train_s, model_s) = (train.display().to_string(), model.display().to_string());
    ormp(&[
        "gp", "fit", "--train", &train_s, "--target", "speed", "--seed", "1", "--out", &model_s,
    ]);
    let args = [
        "mmr",
        "--slope-ids",
        &slope,
        "--soil-ids",
        &soil,
        "--path",
        &path,
        "--threshold",
        "2.01",
        "--samples",
        "2000",
        "--seed",
        "4",
        "--model",
        &model_s,
    ];
    let v = json(&ormp(&args));
    let points: Vec<PathPoint> = xy
        .iter()
        .map(|&(x, y)| {
            let c = (x / 10.0).floor() as usize;
            PathPoint {
                x: x / 10.0,
                y: y / 10.0,
                slope_id: Some(if c < 20 { 3 } else { 5 }),
                soil_id: if c < 25 { 1 } else { 3 },
            }
        })
        .collect();
    let table = terrain_field::tables::builtin::table_3_1();
    let names: Vec<String> = [
        "slope",
        "cohesive_strength",
        "friction_coefficient",
        "bulk_density",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let gp = reliability::smr::GpSpeedModel::for_inputs(
        surrogate_gp::Surrogate::load(&model).expect("load"),
        &names,
    )
    .expect("model");
    let mut m = PathMmr::new(&table, 2.01, 2000, 4).expect("mmr");
    m.extend(&gp, &points).expect("extend");
    assert_eq!(v["mmr"].as_f64(), Some(m.estimate().mmr));
    // The surrogate is close to the model it was fitted to (the comparison can fail).
    let mut exact = PathMmr::new(&table, 2.01, 2000, 4).expect("mmr");
    exact.extend(&Eq342, &points).expect("extend");
    let (a, b) = (m.estimate().mmr, exact.estimate().mmr);
    assert!((a - b).abs() < 0.05, "surrogate {a} vs Eq. 3.42 {b}");

    // A surrogate of other inputs is refused, naming both lists.
    let renamed = std::fs::read_to_string(&train).expect("train").replacen(
        "slope,cohesive_strength",
        "grade,cohesion",
        1,
    );
    let other = dir.path().join("other.csv");
    std::fs::write(&other, renamed).expect("other");
    let other_model = dir.path().join("other.ron").display().to_string();
    let other_s = other.display().to_string();
    ormp(&[
        "gp",
        "fit",
        "--train",
        &other_s,
        "--target",
        "speed",
        "--seed",
        "1",
        "--out",
        &other_model,
    ]);
    let mut bad = args.to_vec();
    *bad.last_mut().expect("args") = &other_model;
    let out = ormp(&bad);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("speed surrogate")
            && err.contains("cohesive_strength")
            && err.contains("grade"),
        "{err}"
    );
}

/// `--simulator hmmwv` on Table 4.3 with `--default-lengths`: the library's MMR with the
/// simulator on the table's columns (`TableInputs`) and the lengths filled in, on the same
/// points (a 10 m cell map, so lengths of 2 cells span 20 m).
#[test]
fn simulator_mmr_equals_the_library_on_table_4_3() {
    use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
    use mobility_sim::vehicle::Vehicle;
    use reliability::mmr::TableInputs;
    use reliability::smr::SimSpeedModel;
    let dir = tempfile::tempdir().expect("tmp");
    let (slope, soil) = maps(dir.path());
    let xy: Vec<(f64, f64)> = (0..6).map(|k| (215.0 + 10.0 * k as f64, 103.0)).collect();
    let path = path_file(dir.path(), "path.csv", &xy);
    let table_file = dir.path().join("t43.ron");
    std::fs::write(&table_file, terrain_field::tables::builtin::TABLE_4_3).expect("write");
    let out = ormp(&[
        "mmr",
        "--slope-ids",
        &slope,
        "--soil-ids",
        &soil,
        "--table",
        &table_file.display().to_string(),
        "--simulator",
        "hmmwv",
        "--default-lengths",
        "2,2",
        "--path",
        &path,
        "--threshold",
        "0.5",
        "--samples",
        "300",
        "--seed",
        "5",
    ]);
    let v = json(&out);
    assert_eq!(v["calls"], 6 * 300);
    let mmr = v["mmr"].as_f64().expect("mmr");
    assert!(mmr > 0.0 && mmr < 1.0, "{mmr}");
    let points: Vec<PathPoint> = xy
        .iter()
        .map(|&(x, y)| {
            let c = (x / 10.0).floor() as usize;
            PathPoint {
                x: x / 10.0,
                y: y / 10.0,
                slope_id: Some(5),
                soil_id: if c < 25 { 1 } else { 3 },
            }
        })
        .collect();
    let table = terrain_field::tables::builtin::table_4_3()
        .with_default_lengths((2.0, 2.0))
        .expect("lengths");
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv().expect("hmmwv"), SpeedMethod::QuasiStatic)
        .expect("sim");
    let model =
        TableInputs::new(SimSpeedModel::new(&sim, 0).expect("model"), &table).expect("inputs");
    let mut m = PathMmr::new(&table, 0.5, 300, 5).expect("mmr");
    m.extend(&model, &points).expect("extend");
    assert_eq!(m.estimate().mmr, mmr);
}
