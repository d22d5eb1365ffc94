//! Monte Carlo engine against closed forms, SMR against closed forms and against the
//! simulator directly, GO/NO-GO maps.

use mobility_sim::{MaxSpeedSimulator, SpeedMethod, Vehicle};
use reliability::mc::{Estimate, monte_carlo, monte_carlo_population, monte_carlo_until_cov};
use reliability::smr::{
    GO, GpSpeedModel, NO_DATA, NO_GO, SimSpeedModel, SmrMode, SmrOptions, SpeedModel, go_no_go,
    smr_for_ids, smr_map_by_id, smr_map_with_slope, smr_point, worst_case_smr_map,
};
use reliability::{AkMcs, AkMcsOptions, FnLimitState, Population, Result, SimulatorLimitState};
use surrogate_gp::Marginal;
use terrain_field::tables::builtin::table_4_3;
use terrain_field::{GeoRef, Grid};

fn norm_cdf(x: f64) -> f64 {
    ormp_core::normal::cdf(x)
}

/// `g = beta - (x1 + x2) / sqrt 2` with standard normal inputs: `Pf = Phi(-beta)` exactly.
fn linear(beta: f64) -> FnLimitState<impl Fn(&[f64]) -> f64 + Sync> {
    FnLimitState::new("linear", 2, move |x: &[f64]| {
        beta - (x[0] + x[1]) / 2f64.sqrt()
    })
}

#[test]
fn monte_carlo_matches_the_closed_form() {
    let sn = [Marginal::STANDARD_NORMAL; 2];
    for beta in [1.0, 2.0, 3.0] {
        let est = monte_carlo(&linear(beta), &sn, 1_000_000, 3).expect("mc");
        let exact = norm_cdf(-beta);
        let se = (exact * (1.0 - exact) / 1e6).sqrt();
        assert!(
            (est.pf - exact).abs() < 4.0 * se,
            "beta {beta}: {} vs {exact}",
            est.pf
        );
        assert!(est.ci95.0 <= est.pf && est.pf <= est.ci95.1);
        assert!((est.cov - ((1.0 - est.pf) / (1e6 * est.pf)).sqrt()).abs() < 1e-15);
    }
}

/// Coverage of the Wilson interval: over 400 independent estimates of a known Pf, about 95
/// % of the intervals contain it (binomial 3-sigma band on 400 trials: 0.917-0.983).
#[test]
fn wilson_interval_covers_about_95_percent() {
    let sn = [Marginal::STANDARD_NORMAL; 2];
    let exact = norm_cdf(-2.0);
    let ls = linear(2.0);
    let hits = (0..400u64)
        .filter(|&s| {
            let e = monte_carlo(&ls, &sn, 4096, 1000 + s).expect("mc");
            e.ci95.0 <= exact && exact <= e.ci95.1
        })
        .count();
    let frac = hits as f64 / 400.0;
    assert!((0.917..=0.983).contains(&frac), "coverage {frac}");
}

#[test]
fn estimate_by_hand() {
    let e = Estimate::from_counts(0, 1000);
    assert_eq!(e.pf, 0.0);
    assert_eq!(e.cov, f64::INFINITY);
    let z2 = reliability::mc::Z_975.powi(2);
    assert!(e.ci95.0 == 0.0 && (e.ci95.1 - z2 / (1000.0 + z2)).abs() < 1e-15);
    let e = Estimate::from_counts(50, 1000);
    assert!((e.cov - (0.95f64 / 50.0).sqrt()).abs() < 1e-15);
    // Wilson at p = 0.05, n = 1000: [0.03813, 0.06531] (textbook value).
    assert!(
        (e.ci95.0 - 0.03813).abs() < 5e-5 && (e.ci95.1 - 0.06531).abs() < 5e-5,
        "{:?}",
        e.ci95
    );
}

#[test]
fn streamed_and_population_mc_agree_and_ignore_thread_count() {
    let sn = [Marginal::STANDARD_NORMAL; 2];
    let ls = linear(2.5);
    let pop = Population::sample(&sn, 100_000, 9).expect("pop");
    let a = monte_carlo_population(&ls, &pop).expect("mc");
    let b = monte_carlo(&ls, &sn, 100_000, 9).expect("mc");
    assert_eq!(a, b);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let c = one
        .install(|| monte_carlo(&ls, &sn, 100_000, 9))
        .expect("mc");
    assert_eq!(a, c);
    // Sequential COV-driven batches use the same samples: the result equals a single run of
    // the final size.
    let d = monte_carlo_until_cov(&ls, &sn, 0.05, 4096 * 4, 10_000_000, 9).expect("mc");
    assert!(d.cov <= 0.05);
    assert_eq!(d, monte_carlo(&ls, &sn, d.n as usize, 9).expect("mc"));
}

#[test]
fn mc_bad_input_is_an_error() {
    let sn = [Marginal::STANDARD_NORMAL; 2];
    let nan = FnLimitState::new(
        "half nan",
        2,
        |x: &[f64]| if x[0] > 2.0 { f64::NAN } else { 1.0 },
    );
    let err = monte_carlo(&nan, &sn, 100_000, 1).expect_err("NaN");
    assert!(err.to_string().contains("half nan"), "{err}");
    assert!(monte_carlo(&linear(1.0), &sn[..1], 10, 1).is_err());
    assert!(monte_carlo(&linear(1.0), &sn, 0, 1).is_err());
    assert!(monte_carlo_until_cov(&linear(1.0), &sn, 0.05, 1000, 10_000, 1).is_err());
}

/// A speed model with a closed-form SMR: `V = a - b slope + c k` with `slope ~ N(ms, ss)`
/// and the soil input `k ~ N(mk, sk)` (column 1); the other columns are ignored.
struct LinearSpeed {
    a: f64,
    b: f64,
    c: f64,
    sigma: f64,
}

impl SpeedModel for LinearSpeed {
    fn dim(&self) -> usize {
        7
    }
    fn predict(&self, x: &[f64], mean: &mut [f64], std: Option<&mut [f64]>) -> Result<()> {
        for (m, r) in mean.iter_mut().zip(x.chunks(7)) {
            *m = self.a - self.b * r[0] + self.c * r[1];
        }
        if let Some(s) = std {
            s.iter_mut().for_each(|v| *v = self.sigma);
        }
        Ok(())
    }
}

fn normals(ms: f64, ss: f64, mk: f64, sk: f64) -> Vec<Marginal> {
    let mut m = vec![
        Marginal::Normal { mean: ms, std: ss },
        Marginal::Normal { mean: mk, std: sk },
    ];
    m.extend(
        [Marginal::Normal {
            mean: 1.0,
            std: 0.1,
        }; 5],
    );
    m
}

#[test]
fn smr_of_a_linear_model_matches_the_closed_form() {
    let model = LinearSpeed {
        a: 10.0,
        b: 0.3,
        c: 2.0,
        sigma: 0.8,
    };
    let (ms, ss, mk, sk) = (20.0, 2.0, 1.0, 0.5);
    let e = 4.0;
    // V ~ N(a - b ms + c mk, b^2 ss^2 + c^2 sk^2).
    let mv = model.a - model.b * ms + model.c * mk;
    let sv = ((model.b * ss).powi(2) + (model.c * sk).powi(2)).sqrt();
    let exact = norm_cdf((mv - e) / sv);
    let opts = SmrOptions {
        threshold: e,
        n_mcs: 200_000,
        seed: 4,
        mode: SmrMode::Mean,
    };
    let rng = || {
        ormp_core::streams::Streams::new(4)
            .domain(ormp_core::streams::domains::SMR_COMBO)
            .stream(0)
    };
    let c = smr_point(&model, &normals(ms, ss, mk, sk), &opts, rng()).expect("smr");
    let se = (exact * (1.0 - exact) / 2e5).sqrt();
    assert!((c.smr - exact).abs() < 4.0 * se, "{} vs {exact}", c.smr);
    assert!(c.ci95.0 <= c.smr && c.smr <= c.ci95.1);
    assert!((c.speed_at_mean - mv).abs() < 1e-12);
    assert!((c.expected_speed - mv).abs() < 4.0 * sv / 2e5f64.sqrt());
    // Samples the model is unsure of, U = |mu - e| / sigma < 2: with mu ~ N(mv, sv^2),
    // Pr{|mu - e| < 2 sigma} = Phi((e + 2 sigma - mv) / sv) - Phi((e - 2 sigma - mv) / sv).
    let p_unsure =
        norm_cdf((e + 2.0 * model.sigma - mv) / sv) - norm_cdf((e - 2.0 * model.sigma - mv) / sv);
    let f_unsure = c.uncertain_fraction(opts.n_mcs);
    let se_u = (p_unsure * (1.0 - p_unsure) / 2e5).sqrt();
    assert!(
        (f_unsure - p_unsure).abs() < 4.0 * se_u,
        "{f_unsure} vs {p_unsure}"
    );
    assert!(c.doubt_exceeds_sampling_error(opts.n_mcs));
    // Predictive mode adds the surrogate's own normal: Pr{V + eps >= e}, eps ~ N(0, sigma^2).
    let p = smr_point(
        &model,
        &normals(ms, ss, mk, sk),
        &SmrOptions {
            mode: SmrMode::Predictive,
            ..opts
        },
        rng(),
    )
    .expect("smr");
    let exact_p = norm_cdf((mv - e) / (sv * sv + model.sigma * model.sigma).sqrt());
    assert!((p.smr - exact_p).abs() < 4.0 * se, "{} vs {exact_p}", p.smr);
}

#[test]
fn a_sample_count_too_big_for_memory_is_refused_before_drawing() {
    let model = LinearSpeed {
        a: 10.0,
        b: 0.3,
        c: 2.0,
        sigma: 0.8,
    };
    let opts = SmrOptions {
        n_mcs: 1_000_000_000,
        ..SmrOptions::default()
    };
    let rng = ormp_core::streams::Streams::new(4)
        .domain(ormp_core::streams::domains::SMR_COMBO)
        .stream(0);
    let t = std::time::Instant::now();
    let err = smr_point(&model, &normals(20.0, 2.0, 1.0, 0.5), &opts, rng).expect_err("big");
    assert!(t.elapsed().as_secs_f64() < 2.0);
    let msg = err.to_string();
    assert!(
        msg.contains("1000000000 Monte Carlo samples") && msg.contains("ORMP_MAX_MEMORY"),
        "{msg}"
    );
}

fn id_grid(ids: &[i32], ncols: usize) -> Grid<i32> {
    Grid::from_vec(
        ncols,
        ids.len() / ncols,
        GeoRef::with_cellsize(1.0),
        ids.to_vec(),
    )
    .expect("grid")
}

#[test]
fn id_maps_share_work_and_go_no_go_maps_nest() {
    // A linear model on Table 4.3's slope IDs (soil column 1 is k_phi ~ 1e9 there, so use
    // c = 0): V = 12 - 0.4 slope, SMR = Phi((12 - 0.4 mu_s - 2) / (0.4 sigma_s)).
    let model = LinearSpeed {
        a: 12.0,
        b: 0.4,
        c: 0.0,
        sigma: 0.0,
    };
    let table = table_4_3();
    let nd = -9999;
    let slope = id_grid(&[6, 6, 5, 4, 6, nd, 1, 5, 6], 3);
    let soil = id_grid(&[1, 1, 2, 3, 1, 2, 4, 2, 2], 3);
    let opts = SmrOptions {
        n_mcs: 20_000,
        seed: 8,
        ..SmrOptions::default()
    };
    let maps = smr_map_by_id(&model, &slope, &soil, &table, &opts).expect("maps");
    // Distinct combinations (6,1) x3, (5,2) x2, (4,3), (1,4), (6,2); one NODATA cell.
    let combos: Vec<(i32, i32, usize)> = maps.combos.iter().map(|c| (c.0, c.1, c.2)).collect();
    assert_eq!(
        combos,
        vec![(1, 4, 1), (4, 3, 1), (5, 2, 2), (6, 1, 3), (6, 2, 1)]
    );
    let smr = maps.smr.data();
    assert_eq!(smr[0], smr[1]);
    assert_eq!(smr[0], smr[4]);
    assert_eq!(smr[2], smr[7]);
    assert_eq!(smr[5], -9999.0);
    for (s_id, _, _, c) in &maps.combos {
        let st = table
            .slope
            .as_ref()
            .expect("slope")
            .stat(*s_id, "slope")
            .expect("stat");
        let exact = norm_cdf((12.0 - 0.4 * st.mean - 2.0) / (0.4 * st.std));
        let se = (exact * (1.0 - exact) / 2e4).sqrt().max(1e-4);
        assert!(
            (c.smr - exact).abs() < 4.0 * se,
            "slope id {s_id}: {} vs {exact}",
            c.smr
        );
    }
    // The same combination gets the same samples whatever else is on the map.
    let alone = smr_for_ids(&model, &table, 6, 1, &opts).expect("smr");
    assert_eq!(alone.smr, smr[0]);
    // GO/NO-GO (Eqs. 4.15-4.16): nested as R_t rises, NODATA kept.
    let rts = [0.5, 0.8, 0.9, 0.95, 0.99];
    let maps_go: Vec<Grid<u8>> = rts
        .iter()
        .map(|r| go_no_go(&maps.smr, *r).expect("go"))
        .collect();
    for (k, g) in maps_go.iter().enumerate() {
        for (i, v) in g.data().iter().enumerate() {
            let want = if i == 5 {
                NO_DATA
            } else if smr[i] >= rts[k] {
                GO
            } else {
                NO_GO
            };
            assert_eq!(*v, want);
            if k > 0 && *v == GO {
                assert_eq!(
                    maps_go[k - 1].data()[i],
                    GO,
                    "GO at {} but not at {}",
                    rts[k],
                    rts[k - 1]
                );
            }
        }
    }
    assert!(go_no_go(&maps.smr, 1.5).is_err());
    // Unknown IDs and mismatched maps are errors.
    let bad = id_grid(&[7, 6, 5, 4, 6, 6, 1, 5, 6], 3);
    let err = smr_map_by_id(&model, &bad, &soil, &table, &opts).expect_err("unknown id");
    assert!(err.to_string().contains("slope_id"), "{err}");
    let small = id_grid(&[1, 2], 2);
    assert!(smr_map_by_id(&model, &slope, &small, &table, &opts).is_err());
}

/// Worst-case slope (Eqs. 5.33-5.36): on a plane of gradient tan(theta) the maximum slope
/// is theta everywhere, so the map equals the one with slope fixed at theta.
#[test]
fn worst_case_map_of_a_plane() {
    let theta = 12.0f64;
    let t = theta.to_radians().tan();
    let n = 8;
    let geo = GeoRef::with_cellsize(2.0);
    let height = Grid::from_fn(n, n, geo, |c, r| {
        2.0 * (0.6 * c as f64 + 0.8 * r as f64) * t
    })
    .expect("plane");
    let soil = Grid::from_vec(n, n, geo, vec![1; n * n]).expect("soil");
    // V = 8 - 0.25 slope + 4e-9 k_phi: k_phi ~ N(1e9, 1000) adds 4 +- 4e-6.
    let model = LinearSpeed {
        a: 8.0,
        b: 0.25,
        c: 4e-9,
        sigma: 0.0,
    };
    let table = table_4_3();
    let opts = SmrOptions {
        threshold: 8.9,
        n_mcs: 1000,
        seed: 1,
        ..SmrOptions::default()
    };
    let wc = worst_case_smr_map(&model, &height, &soil, &table, &opts).expect("map");
    // V = 12 - 3 = 9 >= 8.9 at theta = 12 deg everywhere: SMR 1; at 13 deg V = 8.75: SMR 0.
    assert!(
        wc.smr.data().iter().all(|v| *v == 1.0),
        "{:?}",
        &wc.smr.data()[..4]
    );
    let fixed = Grid::from_vec(n, n, geo, vec![13.0; n * n]).expect("slope");
    let m13 = smr_map_with_slope(&model, &fixed, &soil, &table, &opts).expect("map");
    assert!(m13.smr.data().iter().all(|v| *v == 0.0));
    for v in wc.speed_at_mean.data() {
        assert!((v - 9.0).abs() < 1e-6, "{v}");
    }
}

/// The check: the SMR of a cell from a surrogate equals the Monte Carlo frequency
/// computed directly from the simulator on the same samples (within the surrogate's
/// misclassification, here nil or nearly), for Table 4.3's slope ID 5 (26.5 deg) on soil 3
/// (SMR about 0.08 with the SCM wheel and the default HMMWV's 12 % driveline loss: both
/// outcomes occur in 3000 samples; soil 1, used before that loss, is down to 0.04).
#[test]
fn smr_from_akmcs_surrogate_equals_simulator_frequency() {
    let sim = MaxSpeedSimulator::new(Vehicle::hmmwv().expect("hmmwv"), SpeedMethod::QuasiStatic)
        .expect("sim");
    let table = table_4_3();
    let marg = reliability::smr::id_marginals(&table, 5, 3).expect("marginals");
    // Direct: the simulator on 3000 samples of the combination.
    let opts = SmrOptions {
        threshold: 2.0,
        n_mcs: 3000,
        seed: 21,
        mode: SmrMode::Mean,
    };
    let direct = smr_for_ids(
        &SimSpeedModel::new(&sim, 0).expect("model"),
        &table,
        5,
        3,
        &opts,
    )
    .expect("direct");
    println!("simulator SMR(5, 3) = {:.4} {:?}", direct.smr, direct.ci95);
    assert!(direct.smr > 0.05 && direct.smr < 0.95, "{}", direct.smr);
    // Surrogate: AK-MCS of g = V - 2 over a 3000-row population of the same distribution.
    let ls = SimulatorLimitState::new(&sim, 0, 2.0).expect("ls");
    let mut pop = Population::sample(&marg, 3000, 22).expect("pop");
    let res = AkMcs::new(AkMcsOptions {
        seed: 22,
        initial: 20,
        ..Default::default()
    })
    .run(&ls, &mut pop, &mut |_| {})
    .expect("akmcs");
    println!(
        "AK-MCS: {} calls, SMR {:.4}",
        res.calls,
        1.0 - res.estimate.pf
    );
    assert!(res.calls < 150, "{}", res.calls);
    let truth = monte_carlo_population(&ls, &pop).expect("mc");
    assert!(
        (res.estimate.pf - truth.pf).abs() <= 0.005,
        "{} vs {}",
        res.estimate.pf,
        truth.pf
    );
    // Its GP as a speed model of g (threshold 0) on the direct run's samples.
    // The GP was trained on raw inputs: describe them with Table 4.2's names, linear scales.
    let mut schema = mobility_sim::inputs::table_4_2();
    schema
        .inputs
        .iter_mut()
        .for_each(|i| i.scale = ormp_core::schema::Scale::Linear);
    let target = surrogate_gp::Target {
        name: "g".into(),
        unit: String::new(),
        offset: 0.0,
    };
    let surrogate = surrogate_gp::Surrogate::new(res.model, &schema.inputs, target).expect("file");
    let gp_model = GpSpeedModel::new(surrogate, &schema).expect("model");
    let via_gp = smr_for_ids(
        &gp_model,
        &table,
        5,
        3,
        &SmrOptions {
            threshold: 0.0,
            ..opts
        },
    )
    .expect("gp");
    println!("GP SMR(5, 3) = {:.4}", via_gp.smr);
    assert!(
        (via_gp.smr - direct.smr).abs() <= 0.01,
        "{} vs {}",
        via_gp.smr,
        direct.smr
    );
    // And both agree with the two independent populations' sampling error.
    let se = (direct.smr * (1.0 - direct.smr) / 3000.0).sqrt();
    assert!(((1.0 - truth.pf) - direct.smr).abs() < 4.0 * se * 2f64.sqrt());
}

#[test]
fn combo_samples_are_the_smr_samples() {
    // A model that reads column 0 (slope): SMR from smr_for_ids equals the fraction of
    // combo_samples rows whose speed clears the threshold.
    let model = LinearSpeed {
        a: 12.0,
        b: 0.4,
        c: 0.0,
        sigma: 0.0,
    };
    let table = table_4_3();
    let opts = SmrOptions {
        n_mcs: 5000,
        seed: 3,
        ..SmrOptions::default()
    };
    let rows = reliability::smr::combo_samples(&table, 6, 2, &opts).expect("rows");
    assert_eq!(rows.len(), 5000 * 7);
    let frac = rows.chunks(7).filter(|r| 12.0 - 0.4 * r[0] >= 2.0).count() as f64 / 5000.0;
    assert_eq!(
        frac,
        smr_for_ids(&model, &table, 6, 2, &opts).expect("smr").smr
    );
}

#[test]
fn a_percent_grade_table_reads_every_slope_sample_as_an_angle() {
    use terrain_field::tables::SlopeUnit;
    // V = the slope in degrees, e = 21 deg: under the percent-grade reading slope ID 1
    // (39 %, sd 1 %) is mobile when s >= 100 tan(21 deg) = 38.39 %, with probability
    // Phi((39 - 38.39) / 1) = 0.730; read as degrees it always is.
    let model = LinearSpeed {
        a: 0.0,
        b: -1.0,
        c: 0.0,
        sigma: 0.0,
    };
    let deg = table_4_3();
    let pct = deg
        .with_slope_unit(SlopeUnit::PercentGrade)
        .expect("percent");
    let opts = SmrOptions {
        threshold: 21.0,
        n_mcs: 20_000,
        seed: 4,
        ..SmrOptions::default()
    };
    let exact = norm_cdf(39.0 - 100.0 * 21f64.to_radians().tan());
    let p = smr_for_ids(&model, &pct, 1, 3, &opts).expect("percent");
    let se = (exact * (1.0 - exact) / 20_000.0).sqrt();
    assert!((p.smr - exact).abs() < 4.0 * se, "{} vs {exact}", p.smr);
    assert!((p.speed_at_mean - 0.39f64.atan().to_degrees()).abs() < 1e-12);
    assert_eq!(
        smr_for_ids(&model, &deg, 1, 3, &opts).expect("deg").smr,
        1.0
    );
    // The same draws, each slope sample turned into degrees (not the statistics).
    let rows_deg = reliability::smr::combo_samples(&deg, 1, 3, &opts).expect("rows");
    let rows_pct = reliability::smr::combo_samples(&pct, 1, 3, &opts).expect("rows");
    for (a, b) in rows_deg.chunks(7).zip(rows_pct.chunks(7)) {
        assert_eq!(b[0], SlopeUnit::PercentGrade.to_degrees(a[0]));
        assert_eq!(a[1..], b[1..]);
    }
}
