//! The during-mission update (`mission::during`) against a hidden truth: one of the Monte
//! Carlo terrains is taken as the real one, its speeds (the simulator's) at eight points of
//! the driven part are the observations (noise 0.01 m/s), and the posterior must single it out:
//! the rest of the path then fails with probability ~1 when that terrain fails on it and ~0
//! when it does not, while the prior says neither. Plus the importance-weight pieces.

use mission::during::{
    Observation, UpdateSettings, rest_of_path, systematic, update_mission, weights,
};
use mission::verify::{speed_points, speed_rows};
use mobility_sim::simulator::{MaxSpeedSimulator, SpeedMethod};
use ormp_core::streams::{Streams, domains};
use reliability::mmr::{MapSamples, MapSamplesOptions};
use reliability::smr::SimSpeedModel;
use reliability::smr::model::SpeedModel;
use terrain_field::asc::{read_asc, read_id_map};
use terrain_field::tables::StatsTable;

#[test]
fn equal_likelihoods_give_uniform_weights_and_systematic_resampling_keeps_proportions() {
    let (w, ess) = weights(&[-3.0; 8]);
    assert!(w.iter().all(|x| (x - 0.125).abs() < 1e-15));
    assert!((ess - 8.0).abs() < 1e-9);
    let (w, ess) = weights(&[0.0, 2f64.ln(), 0.0, 0.0]);
    assert!((w[1] - 0.4).abs() < 1e-15 && (ess - 1.0 / 0.28).abs() < 1e-9);
    let mut rng = Streams::new(3).domain(domains::MISSION).stream(4);
    let idx = systematic(&[0.25, 0.5, 0.0, 0.25], 8, &mut rng);
    let count = |k| idx.iter().filter(|&&i| i == k).count();
    assert_eq!((count(0), count(1), count(2), count(3)), (2, 4, 0, 2));
}

#[test]
fn sharp_observations_single_out_the_hidden_terrain() {
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/missions/jacksboro");
    let height = read_asc(root.join("height.asc")).expect("height");
    let soil = read_id_map(root.join("soil_ids.asc")).expect("soil");
    let table = StatsTable::load(root.join("table.ron")).expect("table");
    // The simulator itself as the model: no surrogate doubt blurs the likelihood.
    let sim = MaxSpeedSimulator::new(
        mobility_sim::Vehicle::hmmwv().expect("hmmwv"),
        SpeedMethod::QuasiStatic,
    )
    .expect("simulator");
    let model = SimSpeedModel::new(&sim, 0).expect("model");
    // The first leg of the example mission's path, across the dip at 600-900 m.
    let path = [[1500.0, 5600.0], [1575.0, 2295.0]];
    let (n, seed, spacing, step) = (100, 11, 45.0, 90.0);
    let kl = MapSamplesOptions {
        n,
        seed: 0,
        energy: 0.95,
        node_spacing: 45.0,
    };
    // The update's samples (one chunk: its seed is stream 0 of the seed's mission domain).
    let ms = MapSamples::new(
        &table,
        Some(&height),
        &soil,
        &MapSamplesOptions {
            seed: Streams::new(seed).domain(domains::MISSION).seed_for(0),
            ..kl
        },
    )
    .expect("samples");
    // Eight observations 60 m apart on the first leg, before the dip where terrains differ.
    let dir = [75.0 / 3305.85, -3305.0 / 3305.85];
    let pts: Vec<([f64; 2], [f64; 2], f64)> = (1..=8)
        .map(|k| {
            let s = 60.0 * k as f64;
            ([1500.0 + s * dir[0], 5600.0 + s * dir[1]], dir, s)
        })
        .collect();
    let mut truth = vec![0.0; pts.len() * n];
    model
        .predict(
            &speed_rows(&ms, &pts, step).expect("rows"),
            &mut truth,
            None,
        )
        .expect("predict");
    // Which samples fail on the rest of the path.
    let rest = rest_of_path(&path, 480.0);
    let rp = speed_points(&rest, spacing);
    let mut v = vec![0.0; rp.len() * n];
    model
        .predict(&speed_rows(&ms, &rp, step).expect("rows"), &mut v, None)
        .expect("predict");
    // The threshold: the median over the terrains of their slowest point on the rest, so
    // that about half of them fail there.
    let mut slowest: Vec<f64> = (0..n)
        .map(|s| {
            (0..rp.len())
                .map(|j| v[j * n + s])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    slowest.sort_by(f64::total_cmp);
    let v_e = 0.5 * (slowest[n / 2 - 1] + slowest[n / 2]);
    let fails = |s: usize| (0..rp.len()).any(|j| v[j * n + s] < v_e);
    let failing = (0..n).find(|&s| fails(s)).expect("a failing terrain");
    let mobile = (0..n).find(|&s| !fails(s)).expect("a mobile terrain");
    let prior = (0..n).filter(|&s| fails(s)).count() as f64 / n as f64;
    assert!(prior > 0.05 && prior < 0.95, "prior Pf {prior}");
    let u = UpdateSettings {
        table: &table,
        height: &height,
        soil_ids: &soil,
        kl,
        threshold: v_e,
        spacing,
        slope_step: step,
        noise: 0.01,
    };
    for (hidden, want) in [(failing, 1.0), (mobile, 0.0)] {
        let obs: Vec<Observation> = pts
            .iter()
            .enumerate()
            .map(|(j, p)| Observation {
                p: p.0,
                speed: truth[j * n + hidden],
                s: p.2,
            })
            .collect();
        let f = update_mission(&u, &model, &path, &obs, n, seed).expect("update");
        assert!((f.prior_pf - prior).abs() < 1e-12);
        assert!(
            (f.posterior_pf.value - want).abs() < 0.01,
            "hidden {hidden}: posterior Pf {} (ESS {:.2})",
            f.posterior_pf.value,
            f.samples.1
        );
        // The posterior mean at each observation is the hidden terrain's speed.
        for (j, o) in f.observed.iter().enumerate() {
            assert!((o.posterior.0 - truth[j * n + hidden]).abs() < 0.05);
        }
    }
}
