//! End-to-end tests of the `ormp` binary: JSON outputs and files written, and that values at
//! the ends of the accepted ranges still work. Bad input is in the table of `bad_input.rs`.

use std::path::Path;

mod common;
use common::{json, ormp};

/// The immobility reasons the quasi-static solver reports.
const IMMOBILITY: [&str; 4] = ["bottomed", "tip_over", "no_breakaway", "engine_limited"];

fn workspace() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn field_kl_prints_descending_eigenvalues_with_the_requested_energy() {
    let v = json(&ormp(&[
        "field",
        "kl",
        "--kernel",
        "se",
        "--lengths",
        "3,2",
        "--grid",
        "12x9",
        "--spacing",
        "1",
        "--energy",
        "0.9",
    ]));
    let eig: Vec<f64> = v["eigenvalues"]
        .as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("num"))
        .collect();
    assert_eq!(v["n_terms"].as_u64(), Some(eig.len() as u64));
    assert!(eig.windows(2).all(|w| w[0] >= w[1]), "descending");
    // A correlation matrix has unit diagonal, so the total energy is the number of points.
    assert_eq!(v["trace"].as_f64(), Some(108.0));
    let energy = v["energy"].as_f64().expect("energy");
    assert!((eig.iter().sum::<f64>() / 108.0 - energy).abs() < 1e-12);
    assert!(energy >= 0.9);
    // Dropping the last retained term must fall below the requested fraction (minimality).
    assert!((eig.iter().sum::<f64>() - eig[eig.len() - 1]) / 108.0 < 0.9);

    // The dense solver on the same points gives the same spectrum.
    let d = json(&ormp(&[
        "field",
        "kl",
        "--lengths",
        "3,2",
        "--grid",
        "12x9",
        "--energy",
        "0.9",
        "--solver",
        "full",
    ]));
    let eig_d: Vec<f64> = d["eigenvalues"]
        .as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("num"))
        .collect();
    assert_eq!(eig.len(), eig_d.len());
    for (a, b) in eig.iter().zip(&eig_d) {
        assert!((a - b).abs() < 1e-9 * a.max(1.0), "{a} vs {b}");
    }
}

#[test]
fn field_sample_is_seeded_and_writes_rasters_and_pngs() {
    let dir = tempfile::tempdir().expect("tmp");
    let spec = workspace().join("fixtures/fields/ch5_height.ron");
    let spec = spec.to_str().expect("utf8");
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    let va = json(&ormp(&[
        "field",
        "sample",
        "--spec",
        spec,
        "--n",
        "2",
        "--seed",
        "9",
        "--png",
        "--out",
        a.to_str().expect("utf8"),
    ]));
    assert_eq!(va["files"].as_array().expect("files").len(), 4);
    json(&ormp(&[
        "field",
        "sample",
        "--spec",
        spec,
        "--n",
        "1",
        "--seed",
        "9",
        "--out",
        b.to_str().expect("utf8"),
    ]));
    let ra = std::fs::read(a.join("realization_0000.asc")).expect("a0");
    let rb = std::fs::read(b.join("realization_0000.asc")).expect("b0");
    assert_eq!(ra, rb, "same seed, same realization 0 whatever --n");
    assert_ne!(
        ra,
        std::fs::read(a.join("realization_0001.asc")).expect("a1")
    );
    assert!(
        std::fs::metadata(a.join("realization_0001.png"))
            .expect("png")
            .len()
            > 1000
    );
}

#[test]
fn map_slope_of_a_plane_and_render() {
    let dir = tempfile::tempdir().expect("tmp");
    // z = tan(20 deg) * x on 1 m cells: max slope 20 deg; heading 90 (north) sees 0.
    let t = 20f64.to_radians().tan();
    let mut text = String::from("ncols 6\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 1\n");
    for _ in 0..4 {
        let row: Vec<String> = (0..6)
            .map(|c| format!("{}", t * (c as f64 + 0.5)))
            .collect();
        text += &(row.join(" ") + "\n");
    }
    let h = dir.path().join("h.asc");
    std::fs::write(&h, text).expect("write");
    let out = dir.path().join("s.asc");
    let v = json(&ormp(&[
        "map",
        "slope",
        "--height",
        h.to_str().expect("utf8"),
        "--max",
        "--out",
        out.to_str().expect("utf8"),
    ]));
    assert!((v["min_deg"].as_f64().expect("min") - 20.0).abs() < 1e-9);
    assert!((v["max_deg"].as_f64().expect("max") - 20.0).abs() < 1e-9);
    let v = json(&ormp(&[
        "map",
        "slope",
        "--height",
        h.to_str().expect("utf8"),
        "--heading",
        "90",
        "--out",
        out.to_str().expect("utf8"),
    ]));
    assert!(v["max_deg"].as_f64().expect("max").abs() < 1e-9);
    let png = dir.path().join("s.png");
    json(&ormp(&[
        "map",
        "render",
        out.to_str().expect("utf8"),
        "--out",
        png.to_str().expect("utf8"),
        "--label",
        "slope (deg)",
    ]));
    assert!(std::fs::metadata(&png).expect("png").len() > 500);
}

#[test]
fn sim_speed_static_and_time_domain_agree_and_flag_immobility() {
    let soil = workspace().join("fixtures/soils/lete_sand.ron");
    let soil = soil.to_str().expect("utf8");
    let s = json(&ormp(&[
        "sim", "speed", "--slope", "8", "--soil", soil, "--method", "static",
    ]));
    let t = json(&ormp(&[
        "sim", "speed", "--slope", "8", "--soil", soil, "--method", "time",
    ]));
    let (vs, vt) = (
        s["max_speed"].as_f64().expect("v"),
        t["max_speed"].as_f64().expect("v"),
    );
    assert!(vs > 1.0, "LETE sand at 8 deg is drivable: {vs}");
    assert!((vs - vt).abs() <= 0.02 * vs, "static {vs} vs time {vt}");
    // Soil given parameter by parameter gives the same answer as the file.
    let p = json(&ormp(&[
        "sim", "speed", "--slope", "8", "--kphi", "5301000", "--kc", "102000", "--n", "0.79",
        "--c", "1300", "--phi", "31.1", "--janosi", "0.012",
    ]));
    assert_eq!(p["max_speed"], s["max_speed"]);
    // 60 deg is beyond any soil's grip for this vehicle.
    let steep = json(&ormp(&["sim", "speed", "--slope", "60", "--soil", soil]));
    assert_eq!(steep["max_speed"].as_f64(), Some(0.0));
    assert!(steep["immobility"].is_string());
    let reason = steep["immobility"].as_str().expect("reason");
    assert!(IMMOBILITY.contains(&reason), "{reason}");
    assert!(s["immobility"].is_null(), "mobile: {}", s["immobility"]);
    // Both solvers name the same gear and settle; an immobile run has no gear.
    assert_eq!(s["gear"], t["gear"]);
    assert!((1..=3).contains(&s["gear"].as_u64().expect("gear")));
    assert_eq!(
        (s["settled"].as_bool(), t["settled"].as_bool()),
        (Some(true), Some(true))
    );
    assert!(steep["gear"].is_null());
    // The Chrono-equivalent HMMWV with Chrono's shift schedule stays in first gear on the
    // level demo soil (its in-gear shaft settles just below the 2500 rpm upshift).
    let vehicle = workspace().join("fixtures/vehicles/hmmwv_chrono.ron");
    let demo = workspace().join("fixtures/soils/hmmwv_demo.ron");
    let c = json(&ormp(&[
        "sim",
        "speed",
        "--vehicle",
        vehicle.to_str().expect("utf8"),
        "--slope",
        "0",
        "--soil",
        demo.to_str().expect("utf8"),
    ]));
    assert_eq!(c["gear"].as_u64(), Some(1), "{c}");
    assert!(c["max_speed"].as_f64().expect("v") > 4.0);
}

#[test]
fn sim_sweep_writes_a_seeded_latin_hypercube() {
    let dir = tempfile::tempdir().expect("tmp");
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    let v = json(&ormp(&[
        "sim",
        "sweep",
        "--n",
        "130",
        "--seed",
        "5",
        "--out",
        a.to_str().expect("utf8"),
    ]));
    assert_eq!(v["n"], 130);
    json(&ormp(&[
        "sim",
        "sweep",
        "--n",
        "130",
        "--seed",
        "5",
        "--out",
        b.to_str().expect("utf8"),
    ]));
    let text = std::fs::read_to_string(&a).expect("csv");
    assert_eq!(
        text,
        std::fs::read_to_string(&b).expect("csv"),
        "same seed, same sweep"
    );
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("slope_deg,k_phi,k_c,n,cohesion,friction_angle,janosi_k,max_speed,immobility")
    );
    // Eight numbers, then the immobility reason (empty exactly when the speed is positive).
    let (rows, reasons): (Vec<Vec<f64>>, Vec<String>) = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), 9, "{l}");
            let nums = cells[..8].iter().map(|x| x.parse().expect("num")).collect();
            (nums, cells[8].to_string())
        })
        .unzip();
    assert_eq!(rows.len(), 130);
    for (r, why) in rows.iter().zip(&reasons) {
        assert_eq!(r[7] == 0.0, !why.is_empty(), "{r:?}: `{why}`");
        assert!(
            why.is_empty() || IMMOBILITY.contains(&why.as_str()),
            "{why}"
        );
    }
    // One sample per slope stratum of [0, 45] deg (Latin hypercube), across three chunks.
    let mut strata: Vec<usize> = rows
        .iter()
        .map(|r| (r[0] / 45.0 * 130.0) as usize)
        .collect();
    strata.sort_unstable();
    assert_eq!(strata, (0..130).collect::<Vec<_>>());
    // Streamed in chunks of 64 rows, the design is the library's sweep design, row for row.
    let want = mobility_sim::inputs::sweep_rows(130, 5);
    for (k, (r, w)) in rows.iter().zip(&want).enumerate() {
        assert_eq!(&r[..7], &w[..], "row {k}");
    }
    assert!(rows.iter().all(|r| r[7] >= 0.0 && r[7].is_finite()));
    assert_eq!(
        v["immobile"].as_u64(),
        Some(rows.iter().filter(|r| r[7] == 0.0).count() as u64)
    );
}

#[test]
fn sim_ride_on_flat_ground_accelerates_without_vertical_motion() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut text = String::from("ncols 60\nnrows 20\nxllcorner 0\nyllcorner 0\ncellsize 2\n");
    for _ in 0..20 {
        text += &(vec!["0.5"; 60].join(" ") + "\n");
    }
    let h = dir.path().join("flat.asc");
    std::fs::write(&h, text).expect("write");
    let p = dir.path().join("path.csv");
    std::fs::write(&p, "x,y\n10,20\n110,20\n").expect("write");
    let out = dir.path().join("ride.csv");
    let v = json(&ormp(&[
        "sim",
        "ride",
        "--height",
        h.to_str().expect("utf8"),
        "--path",
        p.to_str().expect("utf8"),
        "--speed",
        "8",
        "--out",
        out.to_str().expect("utf8"),
    ]));
    assert!(
        (v["distance"].as_f64().expect("s") - 100.0).abs() < 1.0,
        "{v}"
    );
    let text = std::fs::read_to_string(&out).expect("csv");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().expect("num")).collect())
        .collect();
    // Flat ground: squat while accelerating moves the body a little, but once the speed is
    // steady the vertical acceleration settles to zero.
    let tail = &rows[rows.len() - 100..];
    let worst = tail.iter().map(|r| r[5].abs()).fold(0.0, f64::max);
    assert!(worst < 1e-3, "steady-state vertical acceleration {worst}");
    let last = &rows[rows.len() - 1];
    assert!(
        (last[6] - 8.0).abs() < 0.5,
        "tracks the 8 m/s target: {}",
        last[6]
    );
    assert!((last[4] - 0.5).abs() < 1e-12, "terrain height");
}

/// Writes `text` as `name` in `dir`.
fn file(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

#[test]
fn values_at_the_ends_of_the_accepted_ranges_work() {
    let dir = tempfile::tempdir().expect("tmp");
    let s = |p: &Path| p.to_str().expect("utf8").to_string();
    // field kl: energy 0.5 (the range is (0, 1]); negative numbers parse as values.
    let v = json(&ormp(&[
        "field",
        "kl",
        "--lengths",
        "10,10",
        "--grid",
        "10x10",
        "--energy",
        "0.5",
    ]));
    assert!(v["energy"].as_f64().expect("energy") >= 0.5);
    // field sample: a spec with a quantity and unit, --seed at the top of its range.
    let spec = file(
        dir.path(),
        "small.ron",
        "(grid: (ncols: 8, nrows: 6, cellsize: 1.0), mean: 1.3, std: 0.4, \
         kernel: SquaredExponential(lx: 3.0, ly: 3.0), quantity: \"height\", unit: \"m\")",
    );
    let out = s(&dir.path().join("out"));
    let v = json(&ormp(&[
        "field",
        "sample",
        "--spec",
        &s(&spec),
        "--out",
        &out,
        "--n",
        "2",
        "--seed",
        "18446744073709551615",
        "--png",
    ]));
    assert_eq!(v["files"].as_array().expect("files").len(), 4);
    assert_eq!(v["seed"].as_u64(), Some(u64::MAX));
    // map render: the smallest size and negative colour-bar ends draw, nothing temporary
    // is left behind.
    let cont = file(
        dir.path(),
        "height.asc",
        "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1.5 2 3\n4 5 6.25\n",
    );
    let png = dir.path().join("h.png");
    let v = json(&ormp(&[
        "map",
        "render",
        &s(&cont),
        "--out",
        &s(&png),
        "--size",
        "16",
        "--legend",
        "continuous",
        "--range",
        "-1,10",
    ]));
    assert_eq!(v["ncols"].as_u64(), Some(3));
    assert!(std::fs::metadata(&png).expect("png").len() > 100);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "no temporary left: {names:?}"
    );
    // sim speed: slope 0 (the low end of [0, 90)); counts in scientific notation.
    let soil = workspace().join("fixtures/soils/lete_sand.ron");
    let flat = json(&ormp(&[
        "sim",
        "speed",
        "--slope",
        "0",
        "--soil",
        soil.to_str().expect("utf8"),
    ]));
    assert!(flat["max_speed"].as_f64().expect("v") > 1.0);
    let pf = json(&ormp(&[
        "reliability",
        "mcs",
        "--model",
        "four-branch",
        "--population",
        "1e4",
        "--seed",
        "0",
    ]));
    assert_eq!(pf["population"].as_u64(), Some(10_000));
}

#[test]
fn an_interrupted_sweep_leaves_nothing_at_its_out_path() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("s.csv");
    // 10^8 rows: streamed, so it starts at once; killed once rows are being written.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ormp"))
        .args(["sim", "sweep", "--n", "1e8", "--seed", "1", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let temp_size = || {
        std::fs::read_dir(dir.path())
            .expect("dir")
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".s.csv.tmp"))
            .filter_map(|e| e.metadata().ok())
            .map(|m| m.len())
            .max()
    };
    let t0 = std::time::Instant::now();
    while temp_size().unwrap_or(0) < 8192 && t0.elapsed() < std::time::Duration::from_secs(20) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert_eq!(
        child.try_wait().expect("wait").map(|s| s.code()),
        None,
        "still running"
    );
    child.kill().expect("kill");
    child.wait().expect("wait");
    assert!(temp_size().unwrap_or(0) >= 8192, "rows were being written");
    // The half-written CSV is only ever the hidden temporary, never the --out file.
    assert!(!out.exists(), "no half-written {}", out.display());
}
