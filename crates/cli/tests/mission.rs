//! `ormp plan --mission` end to end on the Jacksboro DEM (a small variant of
//! `fixtures/missions/jacksboro.ron`: A*, fewer samples): the same files byte for byte with
//! one thread and two, and from the cache; every figure embedded in `report.html`; an
//! unreachable goal ends with exit 4 and leaves the maps to look at.

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("workspace root")
}

/// The example mission with A* and small Monte Carlo sizes, written into `dir`.
fn small_mission(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("fixtures/missions/jacksboro.ron"))
        .expect("example mission");
    let j = root().join("fixtures/missions/jacksboro");
    let text = text
        .replace("\"jacksboro/", &format!("\"{}/", j.display()))
        .replace("kind: RRrtStar", "kind: AStar")
        .replace("planning: 200", "planning: 100")
        .replace("verification: 2000", "verification: 600")
        .replace("physics_terrains: 10", "physics_terrains: 2");
    let p = dir.join("m.ron");
    std::fs::write(&p, text).expect("write mission");
    p
}

fn plan(mission: &Path, out: &Path, extra: &[&str], threads: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ormp"))
        .args(["plan", "--mission"])
        .arg(mission)
        .arg("--out")
        .arg(out)
        .args(extra)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("run ormp")
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_mission_gives_the_same_files_on_one_or_two_threads_and_from_the_cache() {
    let tmp = tempfile::tempdir().expect("tmp");
    let m = small_mission(tmp.path());
    let cache = tmp.path().join("cache");
    let c = cache.display().to_string();
    let runs = [
        ("one", vec!["--no-cache", "--quiet"], "1"),
        ("two", vec!["--cache-dir", c.as_str(), "--quiet"], "2"),
        (
            "cached",
            vec!["--cache-dir", c.as_str(), "--quiet", "--json"],
            "2",
        ),
    ];
    let mut outs = Vec::new();
    for (name, extra, threads) in &runs {
        let out = tmp.path().join(name);
        let o = plan(&m, &out, extra, threads);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        outs.push((out, o));
    }
    for (out, _) in &outs[1..] {
        // (report.md says whether the surrogate came from the cache.)
        for f in ["path.csv", "report.json"] {
            assert!(
                read(&outs[0].0.join(f)) == read(&out.join(f)),
                "{f} differs in {}",
                out.display()
            );
        }
    }
    // --json prints report.json.
    assert_eq!(outs[2].1.stdout, read(&outs[0].0.join("report.json")));
    let t: serde_json::Value =
        serde_json::from_slice(&read(&outs[2].0.join("timings.json"))).expect("timings");
    assert_eq!(t["results_from_cache"], true);
    assert_eq!(t["surrogate_from_cache"], true);
    let r: serde_json::Value =
        serde_json::from_slice(&read(&outs[0].0.join("report.json"))).expect("report");
    // The path joins the start to the goal, and its length is its vertices' polyline.
    let path = r["path"]["path"].as_array().expect("path");
    assert_eq!(path[0], serde_json::json!([1500.0, 5600.0]));
    assert_eq!(path[path.len() - 1], serde_json::json!([6000.0, 1200.0]));
    let pts: Vec<[f64; 2]> = path
        .iter()
        .map(|p| [p[0].as_f64().expect("x"), p[1].as_f64().expect("y")])
        .collect();
    let len: f64 = pts
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    assert!((len - r["path"]["length"].as_f64().expect("length")).abs() < 1e-6);
    // MMR_v along the path never rises and ends at the verified MMR_v.
    let along = r["verification"]["along"].as_array().expect("along");
    let v: Vec<f64> = along.iter().map(|p| p[1].as_f64().expect("mmr")).collect();
    assert!(v.windows(2).all(|w| w[1] <= w[0]));
    assert_eq!(
        v.last().copied(),
        r["verification"]["mmr_v"]["value"].as_f64()
    );
    // Every figure is embedded in the self-contained HTML.
    let html = String::from_utf8(read(&outs[0].0.join("report.html"))).expect("utf-8");
    assert_eq!(html.matches("data:image/png;base64,").count(), 5);
    assert!(!html.contains("http://") && !html.contains("https://"));
}

#[test]
fn the_same_mission_on_geotiff_maps_gives_the_same_report_byte_for_byte() {
    use terrain_field::geotiff::{GeoTiffOptions, SampleType, TiffCompression, write_geotiff_with};
    let tmp = tempfile::tempdir().expect("tmp");
    let m = small_mission(tmp.path());
    let j = root().join("fixtures/missions/jacksboro");
    let h = terrain_field::asc::read_asc(j.join("height.asc")).expect("height");
    let s = terrain_field::asc::read_id_map(j.join("soil_ids.asc")).expect("soil");
    let tif = |name: &str, g: &terrain_field::Grid<f64>, sample| {
        let o = GeoTiffOptions {
            sample,
            compression: TiffCompression::Lzw,
        };
        write_geotiff_with(tmp.path().join(name), g, &o).expect("write tif");
    };
    tif("height.tif", &h, SampleType::F64);
    tif(
        "soil.tif",
        &terrain_field::asc::id_grid_to_f64(&s),
        SampleType::U8,
    );
    let text = std::fs::read_to_string(&m).expect("mission");
    let text = text
        .replace(&format!("{}/height.asc", j.display()), "height.tif")
        .replace(&format!("{}/soil_ids.asc", j.display()), "soil.tif");
    assert!(text.contains("\"height.tif\"") && text.contains("\"soil.tif\""));
    let mt = tmp.path().join("tif.ron");
    std::fs::write(&mt, text).expect("write");
    let (a, b) = (tmp.path().join("asc"), tmp.path().join("tif"));
    for (mission, out) in [(&m, &a), (&mt, &b)] {
        let o = plan(mission, out, &["--no-cache", "--quiet"], "2");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in ["path.csv", "report.json"] {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{f} differs");
    }
}

#[test]
fn an_unreachable_goal_exits_4_and_leaves_the_maps() {
    let tmp = tempfile::tempdir().expect("tmp");
    let d = tmp.path();
    let head = "ncols 12\nnrows 12\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n";
    let (mut h, mut s) = (head.to_string(), head.to_string());
    for _r in 0..12 {
        let hr: Vec<String> = (0..12).map(|c| format!("{:.1}", 0.2 * c as f64)).collect();
        // A river (water, ID 0) down the middle column.
        let sr: Vec<&str> = (0..12).map(|c| if c == 6 { "0" } else { "1" }).collect();
        h.push_str(&(hr.join(" ") + "\n"));
        s.push_str(&(sr.join(" ") + "\n"));
    }
    std::fs::write(d.join("h.asc"), h).expect("h");
    std::fs::write(d.join("s.asc"), s).expect("s");
    let table = std::fs::read_to_string(root().join("fixtures/missions/jacksboro/table.ron"))
        .expect("table")
        .replace("water_id: None", "water_id: Some(0)");
    std::fs::write(d.join("t.ron"), table).expect("t");
    std::fs::write(
        d.join("m.ron"),
        r#"(name: "river", height: "h.asc", soil_ids: "s.asc", table: "t.ron",
            start: (25.0, 55.0), goal: (95.0, 55.0),
            thresholds: (speed: 2.0, accel: 5.0), targets: (speed: 0.9, accel: 0.9),
            planner: (kind: AStar),
            monte_carlo: (planning: 20, verification: 50, physics_terrains: 0),
            surrogate: (initial: 10, max_calls: 20, population_per_soil: 50))"#,
    )
    .expect("m");
    let out = d.join("out");
    let o = plan(&d.join("m.ron"), &out, &["--no-cache", "--quiet"], "2");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(
        err.contains("unreachable") && err.contains("gonogo.png"),
        "{err}"
    );
    for f in ["map.png", "smr.png", "gonogo.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(!out.join("report.json").exists());
}

/// The slope-ID example mission (`fixtures/missions/jacksboro_ids.ron`) with fewer samples.
fn id_mission(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("fixtures/missions/jacksboro_ids.ron"))
        .expect("example mission");
    let j = root().join("fixtures/missions/jacksboro");
    let text = text
        .replace("\"jacksboro/", &format!("\"{}/", j.display()))
        .replace("planning: 2000", "planning: 500")
        .replace("verification: 2000", "verification: 500");
    let p = dir.join("ids.ron");
    std::fs::write(&p, text).expect("write mission");
    p
}

#[test]
fn a_slope_id_mission_plans_on_the_id_map_and_verifies_over_it() {
    let tmp = tempfile::tempdir().expect("tmp");
    let m = id_mission(tmp.path());
    let (a, b) = (tmp.path().join("one"), tmp.path().join("two"));
    for (out, threads) in [(&a, "1"), (&b, "2")] {
        let o = plan(&m, out, &["--no-cache", "--quiet"], threads);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in ["path.csv", "report.json"] {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{f} differs");
    }
    let r: serde_json::Value =
        serde_json::from_slice(&read(&a.join("report.json"))).expect("report");
    // No heights: the report has slope classes instead, and no physics re-check.
    assert!(r["maps"]["height_range"].is_null());
    let cells: u64 = r["maps"]["slope_cells"]
        .as_object()
        .expect("slope cells")
        .values()
        .map(|v| v.as_u64().expect("count"))
        .sum();
    assert_eq!(cells, 6400);
    assert!(r["physics"].is_null());
    assert!(r["targets"]["accel"]["estimate"].is_null());
    // The GO/NO-GO map is the ID grid itself, and the path joins the endpoints.
    assert_eq!(r["gonogo"]["cells"], 6400);
    assert_eq!(r["gonogo"]["cellsize"], 90.0);
    let path = r["path"]["path"].as_array().expect("path");
    assert_eq!(path[0], serde_json::json!([1500.0, 5600.0]));
    assert_eq!(path[path.len() - 1], serde_json::json!([6000.0, 1200.0]));
    assert!(r["verification"]["mmr_v"]["value"].as_f64().expect("mmr") >= 0.9);
    let along = r["verification"]["along"].as_array().expect("along");
    let v: Vec<f64> = along.iter().map(|p| p[1].as_f64().expect("mmr")).collect();
    assert!(v.windows(2).all(|w| w[1] <= w[0]));
    let md = std::fs::read_to_string(a.join("report.md")).expect("report.md");
    assert!(md.contains("a slope-ID map has no heights to ride"), "{md}");
    // The during-mission update needs heights and says so before any work.
    let o = Command::new(env!("CARGO_BIN_EXE_ormp"))
        .args(["update", "--mission"])
        .arg(&m)
        .arg("--path")
        .arg(a.join("path.csv"))
        .arg("--observations")
        .arg(root().join("fixtures/missions/jacksboro_observations.csv"))
        .args(["--tolerance", "1000"])
        .arg("--out")
        .arg(tmp.path().join("upd"))
        .output()
        .expect("run ormp");
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("needs a height map"), "{err}");
}
