//! MC-RRT*-2 in a mission (`planner.kind: McRrtStar2`, an accel model trained on rides over
//! the mission's own map) against R-RRT* on the same map, samples and model. The map is
//! 400 m square: a band of ridges 1 m high, 40 m apart, across its middle, and a smooth
//! gap in the band on the east side. The straight line from the south-west to the
//! north-west crosses the ridges, where at 10 m/s the vehicle heaves by more than `a_th`;
//! R-RRT* does not look at the acceleration and takes it, MC-RRT*-2 must keep MMR_a >= R_a
//! on its planning samples, and the ride simulator must agree on fresh terrains.

use std::path::Path;

use mission::pipeline::{RunOptions, Silent, run_mission};
use mission::spec::Mission;
use planners::rrt::{AccelCheck, Reliable};
use reliability::mmr::{MapSamples, MapSamplesOptions};
use terrain_field::{GeoRef, Grid};

const N: usize = 40;
const CELL: f64 = 10.0;

/// Height of the test map at `(x, y)` (m).
fn height(x: f64, y: f64) -> f64 {
    let band = (-((y - 200.0) / 60.0).powi(4)).exp();
    let gap = 1.0 / (1.0 + (-(x - 300.0) / 10.0).exp());
    2.0 + 0.004 * x + band * (1.0 - gap) * (std::f64::consts::TAU * y / 40.0).cos()
}

fn write_maps(dir: &Path) {
    let geo = GeoRef {
        xll: 0.0,
        yll: 0.0,
        cellsize: CELL,
        nodata: -9999.0,
    };
    let h = Grid::from_fn(N, N, geo, |c, r| {
        height((c as f64 + 0.5) * CELL, (r as f64 + 0.5) * CELL)
    })
    .expect("height");
    terrain_field::asc::write_asc(dir.join("h.asc"), &h).expect("write h");
    let soil = Grid::from_fn(N, N, geo, |_, _| 1.0).expect("soil");
    terrain_field::asc::write_asc(dir.join("s.asc"), &soil).expect("write s");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/missions/jacksboro");
    let t = std::fs::read_to_string(root.join("table.ron")).expect("table");
    let t = t.replace(
        "height: Some((mean: 0.0, std: 1.5, lengths: Some((400.0, 400.0)))),",
        "height: Some((mean: 0.0, std: 0.05, lengths: Some((60.0, 60.0)))),",
    );
    std::fs::write(dir.join("t.ron"), t).expect("write t");
}

fn mission(dir: &Path, kind: &str) -> Mission {
    let text = format!(
        r#"(
    name: "ridges",
    height: "h.asc",
    soil_ids: "s.asc",
    table: "t.ron",
    start: (60.0, 40.0),
    goal: (60.0, 360.0),
    thresholds: (speed: 2.0, accel: 1.5),
    targets: (speed: 0.9, accel: 0.9),
    planner: (kind: {kind}, iterations: 1200, range: Some(40.0)),
    monte_carlo: (planning: 40, verification: 200, physics_terrains: 4, node_spacing: Some(10.0)),
    surrogate: (initial: 20, max_calls: 60, population_per_soil: 300),
    ride: (top_speed: 10.0, lateral_accel: 3.0, ds: 2.0),
    accel: Train((rides: 10)),
    seed: 3,
)"#
    );
    let p = dir.join(format!("{kind}.ron"));
    std::fs::write(&p, &text).expect("write mission");
    Mission::load(&p).expect("mission")
}

#[test]
fn mc_rrt_star_2_keeps_mmr_a_where_r_rrt_star_does_not() {
    let tmp = tempfile::tempdir().expect("tmp");
    write_maps(tmp.path());
    let opts = RunOptions {
        cache: Some(tmp.path().join("cache")),
    };
    let mc = run_mission(&mission(tmp.path(), "McRrtStar2"), &opts, &Silent).expect("MC-RRT*-2");
    let r = run_mission(&mission(tmp.path(), "RRrtStar"), &opts, &Silent).expect("R-RRT*");
    let accel = mc.accel.as_ref().expect("accel model");
    assert!(r.accel.is_none());
    // The model learnt the ride: better than predicting 0 on its held-out ride.
    let sc = &accel.score;
    assert!(
        sc.test_rmse_from_rest < sc.test_rms_true,
        "{} >= {}",
        sc.test_rmse_from_rest,
        sc.test_rms_true
    );
    // Both drive the planning samples with the model, MC-RRT*-2's path meets R_a.
    let mc_a = mc.route.planning_mmr_a.expect("MC-RRT*-2 reports MMR_a");
    assert!(mc_a >= 0.9, "MC-RRT*-2's planning MMR_a {mc_a}");
    // R-RRT*'s path, driven on the same samples with the same model, does not.
    let inputs = &mc.inputs;
    let height = inputs.height.as_ref().expect("height");
    let ms = MapSamples::new(
        &inputs.table,
        Some(height),
        &inputs.soil_ids,
        &MapSamplesOptions {
            n: 40,
            seed: ormp_core::streams::Streams::new(3)
                .domain(ormp_core::streams::domains::MISSION)
                .seed_for(0),
            energy: 0.95,
            node_spacing: 10.0,
        },
    )
    .expect("samples");
    let check = AccelCheck {
        model: &accel.model,
        threshold: 1.5,
        target: 0.9,
        ds: accel.ds,
        input: accel.input,
        heights: None,
    };
    let c = Reliable::new(&ms, None, Some(check)).expect("constraint");
    let drive = |p: &[[f64; 2]]| c.drive_all(p).expect("drive").mmr_a();
    let r_a = drive(&r.route.path);
    assert!(r_a < 0.9, "R-RRT*'s path keeps MMR_a {r_a} by the model");
    assert!((drive(&mc.route.path) - mc_a).abs() < 0.15);
    // The ride simulator on fresh terrains: R-RRT*'s path fails a_th, MC-RRT*-2's keeps it.
    let (pm, pr) = (
        mc.physics.as_ref().expect("physics"),
        r.physics.as_ref().expect("physics"),
    );
    assert!(
        pr.mmr_a.value < 0.5,
        "R-RRT* by the simulator: MMR_a {} (max |a| {:?})",
        pr.mmr_a.value,
        pr.max_accel
    );
    assert!(
        pm.mmr_a.value >= 0.75,
        "MC-RRT*-2 by the simulator: MMR_a {} (max |a| {:?})",
        pm.mmr_a.value,
        pm.max_accel
    );
    // Avoiding the ridges costs length.
    assert!(mc.route.length > r.route.length);
    eprintln!(
        "R-RRT* {:.0} m, MMR_a {r_a:.3} (model) {:.2} (sim, max |a| {:.2}); MC-RRT*-2 {:.0} m, \
         MMR_a {mc_a:.3} (model) {:.2} (sim, max |a| {:.2}); model rmse {:.3} vs rms {:.3}",
        r.route.length,
        pr.mmr_a.value,
        pr.max_accel.1,
        mc.route.length,
        pm.mmr_a.value,
        pm.max_accel.1,
        sc.test_rmse_from_rest,
        sc.test_rms_true
    );
}
