//! MMR with the physics-based simulator as the speed model (`ormp mmr --simulator`): the
//! Table 4.3 columns reach the simulator's inputs through [`TableInputs`], and the MMR of
//! one point is the SMR of its IDs, computed by the independent SMR code (its own
//! marginals and streams), within Monte Carlo error; two far-apart points are independent.

use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use mobility_sim::vehicle::Vehicle;
use reliability::mmr::{PathFields, PathMmr, PathPoint, TableInputs};
use reliability::smr::{SimSpeedModel, SmrMode, SmrOptions, smr_for_ids};
use terrain_field::tables::builtin::table_4_3;

#[test]
fn simulator_mmr_of_one_point_is_the_smr_of_its_ids_and_two_far_points_multiply() {
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv().expect("hmmwv"), SpeedMethod::QuasiStatic)
        .expect("sim");
    let table = table_4_3();
    let (slope_id, soil_id, e, n) = (5, 3, 0.5, 3000);
    let smr = smr_for_ids(
        &SimSpeedModel::new(&sim, 0).expect("model"),
        &table,
        slope_id,
        soil_id,
        &SmrOptions {
            threshold: e,
            n_mcs: n,
            seed: 31,
            mode: SmrMode::Mean,
        },
    )
    .expect("smr")
    .smr;
    assert!(smr > 0.05 && smr < 0.95, "a mid-range SMR: {smr}");
    let model = TableInputs::new(SimSpeedModel::new(&sim, 0).expect("model"), &table)
        .expect("table 4.3 for the simulator");
    let point = |x: f64| PathPoint {
        x,
        y: 0.0,
        slope_id: Some(slope_id),
        soil_id,
    };
    // Table 4.3 has no correlation lengths: without defaults the path is refused.
    let mut bare = PathFields::new(&table, n, 32).expect("fields");
    let err = bare.push(&[point(0.0)]).expect_err("no lengths");
    assert!(err.to_string().contains("default lengths"), "{err}");
    let table = table.with_default_lengths((10.0, 10.0)).expect("lengths");
    let fields = PathFields::new(&table, n, 32).expect("fields");
    let mut mmr = PathMmr::on_fields(fields, e).expect("mmr");
    mmr.extend(&model, &[point(0.0)]).expect("one point");
    let one = mmr.estimate().mmr;
    let se = |p: f64| (p * (1.0 - p) / n as f64).sqrt();
    let tol = 4.0 * (2.0 * se(smr).powi(2)).sqrt();
    assert!(
        (one - smr).abs() < tol,
        "MMR {one} vs SMR {smr} (tolerance {tol})"
    );
    // A second point 1000 cells away (correlation e^-10^4): MMR = SMR^2.
    mmr.extend(&model, &[point(1000.0)]).expect("two points");
    let two = mmr.estimate().mmr;
    let want = smr * smr;
    let tol2 = 4.0 * (se(want).powi(2) + (2.0 * smr * se(smr)).powi(2)).sqrt();
    assert!(
        (two - want).abs() < tol2,
        "MMR {two} vs SMR^2 {want} (tolerance {tol2})"
    );
    println!("SMR {smr:.4}, MMR one point {one:.4}, two far points {two:.4} (SMR^2 {want:.4})");
}
