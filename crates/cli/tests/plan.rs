//! `ormp plan` end to end: on an edge list with a known answer, on a GO/NO-GO map where the
//! three planners must agree with each other and with the files they write, and with three
//! vehicles whose assignment must be the best of all pairings computed from single-vehicle
//! runs. Bad inputs are rows of `bad_input.rs`.

use std::path::Path;

mod common;
use common::{json, ormp};

/// A 30 x 20 map of 2 m cells with two walls (gaps at opposite ends).
fn map(dir: &Path) -> String {
    let mut t = String::from(
        "ncols 30\nnrows 20\nxllcorner 100\nyllcorner 50\ncellsize 2\nNODATA_value -9999\n",
    );
    for r in 0..20 {
        let y = 19 - r; // row from the south
        let row: Vec<&str> = (0..30)
            .map(|c| match (c, y) {
                (9..=10, 0..=14) => "0",
                (19..=20, 5..=19) => "0",
                (25, 2) => "-9999",
                _ => "1",
            })
            .collect();
        t.push_str(&row.join(" "));
        t.push('\n');
    }
    let p = dir.join("g.asc");
    std::fs::write(&p, t).expect("write");
    p.display().to_string()
}

fn read_xy(p: &Path) -> Vec<[f64; 2]> {
    let text = std::fs::read_to_string(p).expect("path file");
    text.lines()
        .skip(1)
        .map(|l| {
            let (x, y) = l.split_once(',').expect("x,y");
            [x.parse().expect("x"), y.parse().expect("y")]
        })
        .collect()
}

fn length(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

#[test]
fn an_edge_list_gives_the_detour_and_its_length() {
    let dir = tempfile::tempdir().expect("dir");
    let e = dir.path().join("e.csv");
    // 10 -> 20 directly costs 10; 10 -> 30 -> 40 -> 20 costs 3.
    std::fs::write(&e, "u,v,length\n10,20,10\n10,30,1\n30,40,1\n40,20,1\n").expect("write");
    for planner in ["dijkstra", "physarum"] {
        let out = dir.path().join(planner);
        let r = json(&ormp(&[
            "plan",
            "--graph",
            &e.display().to_string(),
            "--planner",
            planner,
            "--start",
            "10",
            "--goal",
            "20",
            "--out",
            &out.display().to_string(),
        ]));
        assert!(
            (r["total_length"].as_f64().expect("length") - 3.0).abs() < 1e-9,
            "{r}"
        );
        let nodes = std::fs::read_to_string(out.join("path.csv")).expect("path.csv");
        assert_eq!(nodes, "node\n10\n30\n40\n20\n");
        let report: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("report.json")).expect("report"),
        )
        .expect("json");
        assert_eq!(
            report["vehicles"][0]["nodes"],
            serde_json::json!([10, 30, 40, 20])
        );
    }
}

#[test]
fn planners_agree_on_a_map_and_the_files_match_the_report() {
    let dir = tempfile::tempdir().expect("dir");
    let g = map(dir.path());
    for mesh in ["grid", "navmesh"] {
        let mut totals = Vec::new();
        for planner in ["dijkstra", "astar", "physarum"] {
            let out = dir.path().join(format!("{mesh}_{planner}"));
            let r = json(&ormp(&[
                "plan",
                "--gonogo",
                &g,
                "--planner",
                planner,
                "--mesh",
                mesh,
                "--start",
                "101,51",
                "--goal",
                "159,89",
                "--out",
                &out.display().to_string(),
            ]));
            let line = read_xy(&out.join("path.csv"));
            assert_eq!(line[0], [101.0, 51.0]);
            assert_eq!(*line.last().expect("end"), [159.0, 89.0]);
            let total = r["total_length"].as_f64().expect("total");
            assert!((length(&line) - total).abs() < 1e-9, "{mesh} {planner}");
            // Around both walls: at least the length of the detour's straight legs.
            assert!(total > (58f64).hypot(38.0), "{total}");
            assert!(out.join("path.png").is_file());
            if mesh == "navmesh" {
                let sm = read_xy(&out.join("path_smoothed.csv"));
                let sl = r["total_smoothed_length"].as_f64().expect("smoothed");
                assert!((length(&sm) - sl).abs() < 1e-9 && sl <= total + 1e-9);
            }
            totals.push(total);
        }
        assert!(
            totals
                .iter()
                .all(|t| (t - totals[0]).abs() < 1e-6 * totals[0]),
            "{mesh}: {totals:?}"
        );
    }
}

#[test]
fn three_vehicles_get_the_best_pairing_of_single_vehicle_runs() {
    let dir = tempfile::tempdir().expect("dir");
    let g = map(dir.path());
    let starts = ["101,51", "101,89", "131,60"];
    let goals = ["159,89", "159,51", "145,75"];
    // Single-vehicle lengths of all nine pairs, by Dijkstra.
    let mut cost = [[0.0; 3]; 3];
    for (i, s) in starts.iter().enumerate() {
        for (j, t) in goals.iter().enumerate() {
            let out = dir.path().join(format!("pair_{i}_{j}"));
            let r = json(&ormp(&[
                "plan",
                "--gonogo",
                &g,
                "--planner",
                "dijkstra",
                "--start",
                s,
                "--goal",
                t,
                "--out",
                &out.display().to_string(),
            ]));
            cost[i][j] = r["total_length"].as_f64().expect("length");
        }
    }
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let best = perms
        .iter()
        .map(|p| (0..3).map(|i| cost[i][p[i]]).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    for planner in ["dijkstra", "physarum"] {
        let out = dir.path().join(format!("multi_{planner}"));
        let mut args = vec!["plan", "--gonogo", &g, "--planner", planner];
        for (s, t) in starts.iter().zip(&goals) {
            args.extend(["--start", s, "--goal", t]);
        }
        let o = out.display().to_string();
        args.extend(["--out", &o]);
        let r = json(&ormp(&args));
        let total = r["total_length"].as_f64().expect("total");
        assert!(
            (total - best).abs() < 1e-6 * best,
            "{planner}: {total} vs best pairing {best}"
        );
        for k in 1..=3 {
            assert!(out.join(format!("path_{k}.csv")).is_file());
        }
    }
}

/// The three discs of the RRT* CLI tests, in a 200 m square.
const DISCS: [([f64; 2], f64); 3] = [
    ([50.0, 50.0], 15.0),
    ([100.0, 100.0], 20.0),
    ([150.0, 150.0], 15.0),
];

/// Writes [`DISCS`] as `o.csv` in `dir` and returns the command line of RRT* among them from
/// (10, 10) to (190, 190), 20,000 iterations, seed 3, into `out`, with `extra` options.
fn rrt_disc_args(dir: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut csv = String::from("cx,cy,r\n");
    for (c, r) in DISCS {
        csv.push_str(&format!("{},{},{r}\n", c[0], c[1]));
    }
    let obs = dir.join("o.csv");
    std::fs::write(&obs, csv).expect("write");
    let mut args: Vec<String> = [
        "plan",
        "--planner",
        "rrtstar",
        "--obstacles",
        &obs.display().to_string(),
        "--bounds",
        "0,0,200,200",
        "--start",
        "10,10",
        "--goal",
        "190,190",
        "--iterations",
        "20000",
        "--seed",
        "3",
        "--out",
        &out.display().to_string(),
    ]
    .map(String::from)
    .to_vec();
    args.extend(extra.iter().map(|e| e.to_string()));
    args
}

/// [`DISCS`] as planner obstacles, and the exact shortest path's length among them (tangent
/// graph) from (10, 10) to (190, 190).
fn disc_optimum() -> (Vec<planners::Disc>, f64) {
    let ds: Vec<planners::Disc> = DISCS
        .iter()
        .map(|&(c, r)| planners::Disc { c, r })
        .collect();
    let best = planners::rrt::oracle::shortest_path_among_discs(
        [0.0, 0.0, 200.0, 200.0],
        &ds,
        [10.0, 10.0],
        [190.0, 190.0],
    )
    .expect("oracle")
    .length;
    (ds, best)
}

#[test]
fn rrt_star_among_discs_stays_free_and_nears_the_exact_optimum() {
    let dir = tempfile::tempdir().expect("dir");
    let out = dir.path().join("rrt");
    let r = json(&run(&rrt_disc_args(dir.path(), &out, &["--range", "10"])));
    let path = read_xy(&out.join("path.csv"));
    let len = length(&path);
    assert!((len - r["length"].as_f64().expect("length")).abs() < 1e-6 * len);
    // Every segment clears every disc, checked at 1 cm.
    for w in path.windows(2) {
        let n = ((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) / 0.01).ceil() as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let p = [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
            for (c, rad) in DISCS {
                assert!(
                    (p[0] - c[0]).hypot(p[1] - c[1]) >= rad - 1e-9,
                    "{p:?} in a disc"
                );
            }
        }
    }
    // The exact optimum and a never-increasing history.
    let (_, best) = disc_optimum();
    assert!(
        len >= best - 1e-9 && len < best * 1.005,
        "{len} vs optimum {best}"
    );
    let h = r["best_cost_history"].as_array().expect("history");
    let costs: Vec<f64> = h.iter().map(|p| p[1].as_f64().expect("cost")).collect();
    assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{costs:?}");
    assert!(out.join("path.png").is_file());
    assert_eq!(r["options"]["neighbours"], "radius", "the default");
}

#[test]
fn rrt_star_takes_k_nearest_neighbours_and_refuses_an_unknown_mode() {
    let dir = tempfile::tempdir().expect("dir");
    let args = |mode: &str, out: &Path| rrt_disc_args(dir.path(), out, &["--neighbours", mode]);
    let out = dir.path().join("knn");
    let r = json(&run(&args("k-nearest", &out)));
    assert_eq!(r["options"]["neighbours"], "k-nearest", "{r}");
    let path = read_xy(&out.join("path.csv"));
    let len = length(&path);
    assert!((len - r["length"].as_f64().expect("length")).abs() < 1e-6 * len);
    let (ds, best) = disc_optimum();
    let ws = planners::Obstacles::new([0.0, 0.0, 200.0, 200.0], ds, vec![]).expect("ws");
    for w in path.windows(2) {
        assert!(planners::Workspace::segment_free(&ws, w[0], w[1]), "{w:?}");
    }
    // Measured: 0.21 % above the optimum (step 5 m, seed 3, 20,000 iterations).
    eprintln!(
        "k-nearest: {len} vs optimum {best}: {:.4} %",
        100.0 * (len - best) / best
    );
    assert!(
        len >= best - 1e-9 && len < best * 1.005,
        "{len} vs optimum {best}"
    );
    // An unknown mode is a usage error that lists the valid ones, and writes nothing.
    let bad_out = dir.path().join("bad");
    let bad = run(&args("nearest", &bad_out));
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("'nearest'")
            && err.contains("--neighbours")
            && err.contains("radius, k-nearest"),
        "{err}"
    );
    assert!(!bad_out.exists());
}

/// A 60 m x 60 m height map with a hill, a soil map of IDs 1 and 5, as `.asc`.
fn reliability_maps(dir: &Path) -> (String, String) {
    let mut h = String::from(
        "ncols 60\nnrows 60\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n",
    );
    let mut s = h.clone();
    for r in 0..60 {
        let y = 59.5 - r as f64;
        let hs: Vec<String> = (0..60)
            .map(|c| {
                let x = c as f64 + 0.5;
                let d2 = (x - 30.0).powi(2) + (y - 30.0).powi(2);
                format!("{:.4}", 6.0 * (-d2 / (2.0 * 8.0 * 8.0)).exp())
            })
            .collect();
        h.push_str(&hs.join(" "));
        h.push('\n');
        let ids: Vec<&str> = (0..60).map(|c| if c < 30 { "1" } else { "5" }).collect();
        s.push_str(&ids.join(" "));
        s.push('\n');
    }
    let (hp, sp) = (dir.join("h.asc"), dir.join("s.asc"));
    std::fs::write(&hp, h).expect("write");
    std::fs::write(&sp, s).expect("write");
    (hp.display().to_string(), sp.display().to_string())
}

/// A `gp fit` speed surrogate of the Table 5.1 inputs (`V = 14 - 0.6 slope`, m/s) and a
/// `narx train` GP-NARX of two rides over `h` (lags 2, 2, lead 0): their files and the series.
fn reliability_models(d: &Path, h: &str) -> (String, String, String) {
    // A speed surrogate of the Table 5.1 inputs: V = 14 - 0.6 slope (m/s), soils irrelevant.
    let mut train =
        String::from("slope_deg,k_phi,k_c,n,cohesion,friction_angle,janosi_k,max_speed\n");
    for k in 0..40 {
        let slope = 30.0 * k as f64 / 39.0;
        let f = (k * 7 % 11) as f64 / 10.0;
        train.push_str(&format!(
            "{slope},{},{},{},{},{},{},{}\n",
            1e7 + 9.9e8 * f,
            5e6 + 4.95e8 * f,
            2.0 + 0.8 * f,
            450.0 + 500.0 * f,
            27.5 + 10.0 * f,
            0.029 + 0.019 * f,
            14.0 - 0.6 * slope
        ));
    }
    std::fs::write(d.join("train.csv"), train).expect("write");
    let m = d.join("m.ron").display().to_string();
    json(&ormp(&[
        "gp",
        "fit",
        "--train",
        &d.join("train.csv").display().to_string(),
        "--target",
        "max_speed",
        "--inputs",
        "slope_deg,k_phi,k_c,n,cohesion,friction_angle,janosi_k",
        "--target-unit",
        "m/s",
        "--seed",
        "1",
        "--out",
        &m,
    ]));
    // A NARX model of the ride over this map, lead 0, from two rides.
    let (p1, p2) = (d.join("p1.csv"), d.join("p2.csv"));
    std::fs::write(&p1, "x,y\n2,10\n58,20\n").expect("write");
    std::fs::write(&p2, "x,y\n2,50\n58,35\n").expect("write");
    let series = d.join("series.csv").display().to_string();
    json(&ormp(&[
        "narx",
        "data",
        "--height",
        h,
        "--paths",
        &format!("{},{}", p1.display(), p2.display()),
        "--ds",
        "1",
        "--out",
        &series,
    ]));
    let a = d.join("a.ron").display().to_string();
    json(&ormp(&[
        "narx",
        "train",
        "--data",
        &series,
        "--method",
        "gp-narx",
        "--lags",
        "2,2",
        "--lead",
        "0",
        "--max-train",
        "150",
        "--seed",
        "1",
        "--out",
        &a,
    ]));
    (m, a, series)
}

/// `ormp` with owned arguments.
fn run(args: &[String]) -> std::process::Output {
    ormp(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The inputs of a reliability planner on the test map, and its command line.
struct ReliabilityFiles<'a> {
    table: &'a str,
    h: &'a str,
    s: &'a str,
    m: &'a str,
    a: &'a str,
}

impl ReliabilityFiles<'_> {
    /// `ormp plan --planner P` from (5, 30) to (55, 30) with thresholds 6 m/s and 50 m/s^2,
    /// 300 samples, 400 iterations, then `extra`.
    fn plan_args<'b>(&'b self, planner: &'b str, out: &Path, extra: &[&'b str]) -> Vec<String> {
        let mut v: Vec<String> = [
            "plan",
            "--planner",
            planner,
            "--table",
            self.table,
            "--height",
            self.h,
            "--soil",
            self.s,
            "--speed-model",
            self.m,
            "--accel-model",
            self.a,
            "--speed-threshold",
            "6",
            "--accel-threshold",
            "50",
            "--samples",
            "300",
            "--iterations",
            "400",
            "--range",
            "6",
            "--goal-bias",
            "0.1",
            "--start",
            "5,30",
            "--goal",
            "55,30",
            "--seed",
            "2",
        ]
        .iter()
        .chain(extra)
        .map(|x| x.to_string())
        .collect();
        v.extend(["--out".to_string(), out.display().to_string()]);
        v
    }
}

#[test]
fn reliability_planners_compose_with_gp_fit_and_narx_train_files() {
    let dir = tempfile::tempdir().expect("dir");
    let d = dir.path();
    let (h, s) = reliability_maps(d);
    let (m, a, series) = reliability_models(d, &h);
    let table = root_fixture("fixtures/tables/table_5_1.ron");
    let files = ReliabilityFiles {
        table: &table,
        h: &h,
        s: &s,
        m: &m,
        a: &a,
    };
    for planner in ["r-rrtstar", "mc-rrtstar"] {
        let out = d.join(planner);
        let r = json(&run(&files.plan_args(planner, &out, &[])));
        let rel = &r["reliability"];
        let mv = rel["mmr_v"]["value"].as_f64().expect("mmr_v");
        assert!(mv >= 0.95, "{planner}: MMR_v {mv} below its target: {r}");
        let ci = rel["mmr_v"]["ci95"].as_array().expect("ci");
        assert!(ci[0].as_f64().expect("lo") <= mv && mv <= ci[1].as_f64().expect("hi"));
        if planner == "mc-rrtstar" {
            assert!(
                rel["mmr_a"]["value"].as_f64().expect("mmr_a") >= 0.95,
                "{r}"
            );
        } else {
            assert!(rel["mmr_a"].is_null(), "{r}");
        }
        // The hill's flanks are steeper than 6 m/s allows (14 - 0.6 slope < 6 above 13.3 deg):
        // the path goes round, longer than the straight 50 m.
        let path = read_xy(&out.join("path.csv"));
        assert!(length(&path) > 50.5, "{planner}: {}", length(&path));
    }
    // The k-nearest neighbour set under the constraints: the targets still hold.
    let out = d.join("knn");
    let r = json(&run(&files.plan_args(
        "mc-rrtstar",
        &out,
        &["--neighbours", "k-nearest"],
    )));
    assert_eq!(r["options"]["neighbours"], "k-nearest", "{r}");
    for m in ["mmr_v", "mmr_a"] {
        let v = r["reliability"][m]["value"].as_f64().expect("mmr");
        assert!(v >= 0.95, "k-nearest: {m} {v} below its target: {r}");
    }
    assert!(length(&read_xy(&out.join("path.csv"))) > 50.5);
    // A model with a lead cannot be stepped on a tree.
    let lead = d.join("lead.ron").display().to_string();
    json(&ormp(&[
        "narx",
        "train",
        "--data",
        &series,
        "--method",
        "gp-narx",
        "--lags",
        "2,2",
        "--lead",
        "1",
        "--max-train",
        "100",
        "--out",
        &lead,
    ]));
    let bad = ormp(&[
        "plan",
        "--planner",
        "mc-rrtstar",
        "--table",
        &table,
        "--height",
        &h,
        "--soil",
        &s,
        "--speed-model",
        &m,
        "--accel-model",
        &lead,
        "--samples",
        "50",
        "--start",
        "5,30",
        "--goal",
        "55,30",
        "--out",
        &d.join("bad").display().to_string(),
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("lead"));
}

#[test]
fn a_shortcut_path_planned_to_the_lower_bound_keeps_its_targets() {
    let dir = tempfile::tempdir().expect("dir");
    let d = dir.path();
    let (h, s) = reliability_maps(d);
    let (m, a, _) = reliability_models(d, &h);
    let table = root_fixture("fixtures/tables/table_5_1.ron");
    // Shortcut and planned to the lower bound: never longer, and the lower bound meets R.
    let out = d.join("short");
    let files = ReliabilityFiles {
        table: &table,
        h: &h,
        s: &s,
        m: &m,
        a: &a,
    };
    let r = json(&run(&files.plan_args(
        "mc-rrtstar",
        &out,
        &["--shortcut", "--lower-bound"],
    )));
    let (len, planned) = (
        r["length"].as_f64().expect("len"),
        r["planned_length"].as_f64().expect("planned"),
    );
    assert!(len <= planned + 1e-9 && len > 50.5, "{len} vs {planned}");
    assert!((length(&read_xy(&out.join("path.csv"))) - len).abs() < 1e-6);
    let lo = r["reliability"]["mmr_v"]["ci95"][0].as_f64().expect("lo");
    assert!(lo >= 0.95, "lower bound {lo}: {r}");
    // Every node but the root was kept after its edge was driven.
    let edges = r["reliability"]["edges_driven"].as_u64().expect("edges");
    let nodes = r["nodes"].as_u64().expect("nodes");
    assert!(edges + 1 >= nodes, "{edges} edges driven for {nodes} nodes");
}

fn root_fixture(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("root")
        .join(rel)
        .display()
        .to_string()
}
