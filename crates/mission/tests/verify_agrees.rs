//! The verification's Monte Carlo MMR_v (`mission::verify::mmr_check`) against the
//! planners' own path check (`planners::rrt::Reliable::drive_all`) on the same samples: two
//! independent implementations of Eq. 5.10 must count the same survivors, sample for sample.

use mission::spec::SurrogateSpec;
use mission::speed::speed_stage;
use mission::verify::{VerifyInputs, mmr_check};
use ormp_core::streams::{Streams, domains};
use planners::rrt::{Reliable, SpeedCheck};
use reliability::mmr::{MapSamples, MapSamplesOptions};
use terrain_field::asc::{read_asc, read_id_map};
use terrain_field::tables::StatsTable;

#[test]
fn verification_counts_the_same_survivors_as_the_planners_check() {
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/missions/jacksboro");
    let height = read_asc(root.join("height.asc")).expect("height");
    let soil = read_id_map(root.join("soil_ids.asc")).expect("soil");
    let table = StatsTable::load(root.join("table.ron")).expect("table");
    let spec = SurrogateSpec {
        initial: 20,
        max_calls: 40,
        population_per_soil: 200,
        ..SurrogateSpec::default()
    };
    let vehicle = mobility_sim::Vehicle::hmmwv().expect("hmmwv");
    let speed = speed_stage(&table, &vehicle, None, 2.0, &spec, None, &mut |_, _, _| {})
        .expect("surrogate");
    // A path across the ridge: some samples fail on it, not all.
    let path = [
        [1500.0, 5600.0],
        [1575.0, 2295.0],
        [2025.0, 2295.0],
        [2385.0, 2565.0],
        [6000.0, 1200.0],
    ];
    let kl = MapSamplesOptions {
        n: 300,
        seed: 0,
        energy: 0.95,
        node_spacing: 45.0,
    };
    let v = VerifyInputs {
        table: &table,
        height: &height,
        soil_ids: &soil,
        kl,
        speed_threshold: 2.0,
        accel_threshold: 5.0,
        spacing: 45.0,
        slope_step: 90.0,
        ride: Default::default(),
    };
    let seed = 7;
    let check = mmr_check(&v, &speed.model, &path, 300, seed, |_| {}).expect("check");
    // Chunk 0 of the verification draws its samples with this seed.
    let ms_seed = Streams::new(seed).domain(domains::MISSION).seed_for(0);
    let ms = MapSamples::new(
        &table,
        Some(&height),
        &soil,
        &MapSamplesOptions {
            seed: ms_seed,
            ..kl
        },
    )
    .expect("samples");
    let c = Reliable::new(
        &ms,
        Some(SpeedCheck {
            model: &speed.model,
            threshold: 2.0,
            target: 0.5,
            spacing: 45.0,
            slope_step: 90.0,
        }),
        None,
    )
    .expect("constraint");
    let st = c.drive_all(&path).expect("driven");
    let survivors = (check.mmr_v.value * 300.0).round() as usize;
    assert_eq!(survivors, st.survivors_v);
    assert!(
        survivors > 0 && survivors < 300,
        "a path where the check matters: {survivors}"
    );
}
