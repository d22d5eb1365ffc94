//! NARX data, recursion and ensembles against closed forms and independent computations.

use narx_ensemble::base::{BaseModel, GpNarxParams, Learner};
use narx_ensemble::dpgmm::DpGmmParams;
use narx_ensemble::partition::PartitionRule;
use narx_ensemble::{
    Dena, DenaOptions, Lags, Method, NarxData, NarxModel, Series, TrainOptions, rmse, train,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

/// A smooth random input: an AR(1) of coefficient 0.95 driven by unit normals.
fn input(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = Vec::with_capacity(n);
    let mut x = 0.0;
    for _ in 0..n {
        let e: f64 = StandardNormal.sample(&mut rng);
        x = 0.95 * x + 0.3 * e;
        u.push(x);
    }
    u
}

/// The linear ARX system `a_k = 0.2 + 0.6 a_{k-1} - 0.25 a_{k-2} + 0.8 u_k - 0.3 u_{k-1} +
/// e_k` (row order: `u_{k-1}, u_k, a_{k-2}, a_{k-1}`).
const ARX: [f64; 4] = [-0.3, 0.8, -0.25, 0.6];

fn arx_series(n: usize, noise: f64, seed: u64) -> Series {
    let u = input(n, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    let e = Normal::new(0.0, noise.max(1e-300)).expect("normal");
    let mut a = vec![0.0; n];
    for k in 2..n {
        let eps = if noise > 0.0 { e.sample(&mut rng) } else { 0.0 };
        a[k] =
            0.2 + ARX[3] * a[k - 1] + ARX[2] * a[k - 2] + ARX[1] * u[k] + ARX[0] * u[k - 1] + eps;
    }
    Series { u, a }
}

#[test]
fn a_linear_narx_recovers_the_coefficients_of_an_arx_system() {
    let lags = Lags::new(2, 2);
    // Noise-free: exact to rounding.
    let s = arx_series(400, 0.0, 1);
    let data = NarxData::build(&[s], lags, 0).expect("data");
    let BaseModel::Linear { model, .. } =
        BaseModel::fit(&Learner::Linear, &data, lags, 0).expect("fit")
    else {
        panic!("linear")
    };
    assert!((model.intercept - 0.2).abs() < 1e-10, "{}", model.intercept);
    for (c, t) in model.coefficients.iter().zip(ARX) {
        assert!((c - t).abs() < 1e-10, "{c} vs {t}");
    }
    // With noise of sd 0.05 over 20000 rows, the least-squares error of each coefficient is
    // about 0.05 / (sqrt(n) sd(column)) ~ 1e-3; allow 5 standard errors.
    let s = arx_series(20_000, 0.05, 2);
    let data = NarxData::build(&[s], lags, 0).expect("data");
    let BaseModel::Linear { model, .. } =
        BaseModel::fit(&Learner::Linear, &data, lags, 0).expect("fit")
    else {
        panic!("linear")
    };
    for (c, t) in model.coefficients.iter().zip(ARX) {
        assert!((c - t).abs() < 5e-3, "{c} vs {t}");
    }
}

#[test]
fn recursion_with_the_true_linear_model_reproduces_the_system() {
    // The noise-free system predicted recursively from its first two values is the system
    // itself: the recursion feeds back exactly what the system does (Eq. 2.26).
    let lags = Lags::new(2, 2);
    let s = arx_series(1000, 0.0, 3);
    let data = NarxData::build(std::slice::from_ref(&s), lags, 0).expect("data");
    let m = NarxModel::Single(BaseModel::fit(&Learner::Linear, &data, lags, 0).expect("fit"));
    let fresh = arx_series(1000, 0.0, 4);
    let p = m.predict_path(&fresh.u, &fresh.a[..2]).expect("predict");
    assert_eq!(p.first_step, 2);
    let err = rmse(&p.mean, &fresh.a);
    assert!(err < 1e-9, "{err}");
    assert!(p.std.iter().all(|s| *s == 0.0));
}

/// A nonlinear, stable system: `a_k = 0.5 a_{k-1} - 0.2 a_{k-2} + tanh(2 u_k) + 0.3 u_{k-1}^2`.
fn nonlinear(u: &[f64]) -> Vec<f64> {
    let mut a = vec![0.0; u.len()];
    for k in 2..u.len() {
        a[k] = 0.5 * a[k - 1] - 0.2 * a[k - 2] + (2.0 * u[k]).tanh() + 0.3 * u[k - 1] * u[k - 1];
    }
    a
}

#[test]
fn gp_narx_predicts_a_nonlinear_system_recursively_over_1000_steps() {
    let lags = Lags::new(2, 2);
    let train_u = input(1500, 5);
    let series = vec![Series {
        a: nonlinear(&train_u),
        u: train_u,
    }];
    let opts = TrainOptions {
        lags,
        gp: GpNarxParams {
            max_train: 600,
            ..GpNarxParams::default()
        },
        ..TrainOptions::default()
    };
    let m = train(Method::GpNarx, &series, &opts, 1).expect("train");
    let u = input(1000, 6);
    let a = nonlinear(&u);
    let p = m.predict_path(&u, &a[..2]).expect("predict");
    let sd = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64
        - (a.iter().sum::<f64>() / a.len() as f64).powi(2))
    .sqrt();
    let err = rmse(&p.mean[2..], &a[2..]);
    // Stated bound: the recursive error stays below 2 % of the response's standard deviation
    // over all 1000 steps (no drift), and the largest error below 10 %.
    assert!(err < 0.02 * sd, "rmse {err} vs sd {sd}");
    let worst = p
        .mean
        .iter()
        .zip(&a)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    eprintln!("nonlinear system: rmse {err:.2e}, worst {worst:.2e}, sd {sd:.3}");
    assert!(worst < 0.1 * sd, "worst {worst} vs sd {sd}");
    // The GP's standard deviation is positive and small against the response.
    assert!(p.std[2..].iter().all(|s| *s > 0.0 && *s < 0.1 * sd));
}

fn two_regime_series(n: usize, seed: u64) -> Series {
    // Calm where u < 0, rough where u > 0: two behaviours for the mixture to separate.
    let u = input(n, seed);
    let mut a = vec![0.0; n];
    for k in 2..n {
        a[k] = if u[k] < 0.0 {
            0.3 * a[k - 1] + 0.2 * u[k]
        } else {
            -0.5 * a[k - 1] + 2.0 * u[k] - 1.0 * u[k - 1]
        };
    }
    Series { u, a }
}

#[test]
fn dena_with_one_cluster_is_its_base_model() {
    let lags = Lags::new(3, 3);
    let series = vec![two_regime_series(600, 7), two_regime_series(600, 8)];
    let learner = Learner::Gp(GpNarxParams {
        max_train: 300,
        ..GpNarxParams::default()
    });
    let opts = DenaOptions {
        lags,
        gmm: DpGmmParams {
            components: 1,
            ..DpGmmParams::default()
        },
        ..DenaOptions::default()
    };
    let dena = Dena::train(&series, &learner, &opts, 11).expect("dena");
    assert_eq!(dena.clusters(), 1);
    // The single cluster holds every row, so its model is the base model trained on the
    // whole matrix with the cluster's seed (seed + 1).
    let data = NarxData::build(&series, lags, 0).expect("data");
    assert_eq!(dena.report.cluster_sizes, vec![data.n]);
    let single = NarxModel::Single(BaseModel::fit(&learner, &data, lags, 12).expect("fit"));
    let test = two_regime_series(500, 9);
    let a0 = &test.a[..3];
    let pd = NarxModel::Dena(Box::new(dena))
        .predict_path(&test.u, a0)
        .expect("dena");
    let ps = single.predict_path(&test.u, a0).expect("single");
    assert_eq!(pd.mean, ps.mean);
    assert_eq!(pd.std, ps.std);
    let w = pd.weights.expect("weights");
    assert!(w[3..].iter().all(|x| *x == 1.0));
}

#[test]
fn dena_weights_sum_to_one_and_its_variance_follows_eq_2_25() {
    let lags = Lags::new(3, 3);
    let series: Vec<Series> = (0..4).map(|s| two_regime_series(500, 20 + s)).collect();
    let learner = Learner::Gp(GpNarxParams {
        max_train: 200,
        ..GpNarxParams::default()
    });
    let opts = DenaOptions {
        lags,
        gmm: DpGmmParams {
            components: 6,
            ..DpGmmParams::default()
        },
        ..DenaOptions::default()
    };
    let dena = Dena::train(&series, &learner, &opts, 3).expect("dena");
    let q = dena.clusters();
    assert!(
        q >= 2,
        "the two regimes give at least two clusters, got {q}"
    );
    let threshold = PartitionRule::default().threshold(q);
    let test = two_regime_series(400, 40);
    let model = NarxModel::Dena(Box::new(dena.clone()));
    let p = model.predict_path(&test.u, &test.a[..3]).expect("predict");
    let w = p.weights.as_ref().expect("weights");
    let mut mixed = 0;
    for k in 3..test.len() {
        let wk = &w[k * q..(k + 1) * q];
        assert!(
            (wk.iter().sum::<f64>() - 1.0).abs() < 1e-12,
            "step {k}: {wk:?}"
        );
        // A kept weight is at least the renormalised threshold (Eq. 2.23).
        assert!(wk.iter().all(|x| *x == 0.0 || *x >= threshold), "{wk:?}");
        if wk.iter().filter(|x| **x > 0.0).count() > 1 {
            mixed += 1;
        }
        // Eq. 2.25 recomputed independently, model by model, at the row the recursion saw.
        let mut var = 0.0;
        let mut mean = 0.0;
        for (i, m) in dena.models.iter().enumerate() {
            if wk[i] == 0.0 {
                continue;
            }
            let BaseModel::Gp { gp, lags } = m else {
                panic!("gp")
            };
            let mut row = vec![0.0; lags.dim()];
            lags.row_into(&test.u, &p.mean[..k], k, &mut row);
            let (mu, v) = gp.predict_one(&row).expect("gp");
            var += wk[i] * wk[i] * (v.max(0.0) + gp.noise_variance());
            mean += wk[i] * mu;
        }
        assert!(
            (p.std[k] - var.sqrt()).abs() <= 1e-9 * var.sqrt().max(1e-12),
            "step {k}"
        );
        assert!(
            (p.mean[k] - mean).abs() <= 1e-12 * mean.abs().max(1.0),
            "step {k}"
        );
    }
    eprintln!(
        "{q} clusters, {mixed} of {} steps mix models",
        test.len() - 3
    );
    assert!(mixed > 0, "no step mixed two models");
}

#[test]
fn dena_diff_chooses_lags_per_cluster_and_all_methods_train() {
    let lags = Lags::new(2, 2);
    let series: Vec<Series> = (0..5).map(|s| two_regime_series(300, 60 + s)).collect();
    let mut opts = TrainOptions {
        lags,
        gp: GpNarxParams {
            max_train: 120,
            ..GpNarxParams::default()
        },
        ..TrainOptions::default()
    };
    opts.net.hidden = vec![8];
    opts.net.epochs = 5;
    opts.lstm.hidden = 4;
    opts.lstm.epochs = 2;
    opts.dena.gmm.components = 4;
    opts.dena.added_lags = vec![0, 2];
    let test = two_regime_series(200, 70);
    for m in Method::ALL {
        let model = train(m, &series, &opts, 5).unwrap_or_else(|e| panic!("{}: {e}", m.name()));
        let w = model.first_step();
        let p = model.predict_path(&test.u, &test.a[..w]).expect("predict");
        assert_eq!(p.mean.len(), test.len());
        assert!(p.mean.iter().all(|x| x.is_finite()), "{}", m.name());
        if let NarxModel::Dena(d) = &model
            && matches!(m, Method::DenaDiffGp | Method::DenaDiffNet)
        {
            assert_eq!(d.report.lag_search.len(), d.clusters());
            for (c, l) in d.report.lag_search.iter().zip(&d.report.lags) {
                assert_eq!(c.errors.len(), 2);
                // The default criterion is the recursive one: the chosen count has the
                // least recursive validation error of the ensemble.
                assert_eq!(c.recursive_errors.len(), 2);
                let best = c
                    .recursive_errors
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min);
                let at = c.added.iter().position(|r| *r == c.chosen).expect("r");
                assert_eq!(c.recursive_errors[at], best);
                assert_eq!(l.p, 2 + c.chosen);
            }
        }
    }
}

#[test]
fn a_model_file_round_trips() {
    let lags = Lags::new(2, 2);
    let series = vec![two_regime_series(300, 80)];
    let opts = TrainOptions {
        lags,
        gp: GpNarxParams {
            max_train: 100,
            ..GpNarxParams::default()
        },
        ..TrainOptions::default()
    };
    let m = train(Method::GpNarx, &series, &opts, 1).expect("train");
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("m.ron");
    m.save(&path).expect("save");
    let back = NarxModel::load(&path).expect("load");
    let test = two_regime_series(100, 81);
    let (a, b) = (
        m.predict_path(&test.u, &test.a[..2]).expect("a"),
        back.predict_path(&test.u, &test.a[..2]).expect("b"),
    );
    assert_eq!(a.mean, b.mean);
}

/// Drives `model` point by point with [`NarxModel::step_batch`] for three copies of a path
/// and returns their predictions (starting windows from the true first values).
fn stepped(model: &NarxModel, s: &Series, start: usize) -> Vec<Vec<f64>> {
    let (hu, ha) = model.step_history().expect("steppable");
    let n = 3;
    let mut w = narx_ensemble::StepWindows {
        n,
        hu,
        ha,
        u: (0..n)
            .flat_map(|_| s.u[start - hu..start].to_vec())
            .collect(),
        a: (0..n)
            .flat_map(|_| s.a[start - ha..start].to_vec())
            .collect(),
    };
    let mut out = vec![vec![0.0; s.len() - start]; n];
    let mut step = vec![0.0; n];
    for k in start..s.len() {
        model
            .step_batch(&mut w, &vec![s.u[k]; n], &mut step)
            .expect("step");
        for (o, v) in out.iter_mut().zip(&step) {
            o[k - start] = *v;
        }
    }
    out
}

#[test]
fn stepping_samples_point_by_point_reproduces_the_recursion_bit_for_bit() {
    let lags = Lags::new(3, 4);
    let series: Vec<Series> = (0..4).map(|s| two_regime_series(400, 60 + s)).collect();
    let test = two_regime_series(300, 70);
    let opts = DenaOptions {
        lags,
        gmm: DpGmmParams {
            components: 6,
            ..DpGmmParams::default()
        },
        ..DenaOptions::default()
    };
    let learner = Learner::Gp(GpNarxParams {
        max_train: 150,
        ..GpNarxParams::default()
    });
    let dena = Dena::train(&series, &learner, &opts, 5).expect("dena");
    assert!(dena.clusters() >= 2);
    let single = BaseModel::fit(
        &Learner::Linear,
        &NarxData::build(&series, lags, lags.first_step()).expect("data"),
        lags,
        1,
    )
    .expect("linear");
    for model in [NarxModel::Dena(Box::new(dena)), NarxModel::Single(single)] {
        let start = model.first_step();
        assert_eq!(start, 4);
        let want = model
            .predict_mean(&test.u, &test.a[..start])
            .expect("recursion");
        for got in stepped(&model, &test, start) {
            assert_eq!(got[..], want[start..], "stepped vs recursive means");
        }
    }
    // A lead or an LSTM cannot be stepped.
    let lead = Lags { lead: 2, ..lags };
    let m = BaseModel::fit(
        &Learner::Linear,
        &NarxData::build(&series, lead, lead.first_step()).expect("data"),
        lead,
        1,
    )
    .expect("fit");
    let e = NarxModel::Single(m)
        .step_history()
        .expect_err("a lead cannot be stepped");
    assert!(e.to_string().contains("lead"), "{e}");
}

/// Drives `model` point by point with [`NarxModel::step_batch`], one sample per path (the
/// windows started from each path's true first values), and returns each sample's
/// predictions from `start` on.
fn stepped_paths(model: &NarxModel, paths: &[Series], start: usize) -> Vec<Vec<f64>> {
    let (hu, ha) = model.step_history().expect("steppable");
    let n = paths.len();
    let mut w = narx_ensemble::StepWindows {
        n,
        hu,
        ha,
        u: paths
            .iter()
            .flat_map(|s| s.u[start - hu..start].to_vec())
            .collect(),
        a: paths
            .iter()
            .flat_map(|s| s.a[start - ha..start].to_vec())
            .collect(),
    };
    let len = paths.iter().map(Series::len).min().expect("paths");
    let mut out = vec![Vec::with_capacity(len - start); n];
    let mut step = vec![0.0; n];
    for k in start..len {
        let h: Vec<f64> = paths.iter().map(|s| s.u[k]).collect();
        model.step_batch(&mut w, &h, &mut step).expect("step");
        for (o, v) in out.iter_mut().zip(&step) {
            o.push(*v);
        }
    }
    out
}

#[test]
fn stepping_dena_net_samples_on_their_own_paths_reproduces_the_recursion_bit_for_bit() {
    let lags = Lags::new(3, 4);
    let series: Vec<Series> = (0..4).map(|s| two_regime_series(400, 160 + s)).collect();
    let opts = DenaOptions {
        lags,
        gmm: DpGmmParams {
            components: 6,
            ..DpGmmParams::default()
        },
        ..DenaOptions::default()
    };
    let net = narx_ensemble::net::MlpParams {
        hidden: vec![16, 8],
        epochs: 20,
        ..narx_ensemble::net::MlpParams::default()
    };
    let dena = Dena::train(&series, &Learner::Net(net.clone()), &opts, 9).expect("dena");
    assert!(dena.clusters() >= 2);
    let single = BaseModel::fit(
        &Learner::Net(net),
        &NarxData::build(&series, lags, lags.first_step()).expect("data"),
        lags,
        3,
    )
    .expect("net");
    // 147 samples, each on its own path (so that the lanes of a block differ and use
    // different models): four parallel chunks of 40, 40, 40 and 27, each of full blocks of
    // the vectorised kernels, the last one ending in a partial block.
    let paths: Vec<Series> = (0..147).map(|s| two_regime_series(250, 300 + s)).collect();
    for model in [NarxModel::Dena(Box::new(dena)), NarxModel::Single(single)] {
        let start = model.first_step();
        let got = stepped_paths(&model, &paths, start);
        let mut mixed = 0;
        for (p, g) in paths.iter().zip(&got) {
            let want = model.predict_mean(&p.u, &p.a[..start]).expect("recursion");
            let want = &want[start..p.len()];
            assert_eq!(g.len(), want.len());
            for (k, (x, y)) in g.iter().zip(want).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "step {k}: stepped {x} vs recursive {y}"
                );
            }
            if let NarxModel::Dena(d) = &model {
                let w = model.predict_path(&p.u, &p.a[..start]).expect("path");
                let q = d.clusters();
                let w = w.weights.expect("weights");
                mixed += w
                    .chunks_exact(q)
                    .filter(|wk| wk.iter().filter(|x| **x > 0.0).count() > 1)
                    .count();
            }
        }
        if matches!(model, NarxModel::Dena(_)) {
            assert!(mixed > 0, "no step mixed two models");
        }
    }
}
