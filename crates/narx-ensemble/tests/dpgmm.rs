//! The Dirichlet-process Gaussian mixture (dissertation Eqs. 2.10-2.14): recovery of
//! well-separated clusters, a monotone lower bound, the one-component conjugate update by
//! hand, the corrected Chinese restaurant process (Eq. 2.13), determinism across seeds and
//! thread counts, prediction, RON round trips and the errors of bad inputs.

use narx_ensemble::NarxError;
use narx_ensemble::dpgmm::{Concentration, DpGmm, DpGmmParams, Init, crp_probabilities};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// `per` points around each centre (rows of `centres`, `d` columns) with standard deviation
/// `sd`, the groups interleaved row by row; returns the data and the true group of each row.
fn blobs(centres: &[Vec<f64>], per: usize, sd: f64, seed: u64) -> (Vec<f64>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::new();
    let mut group = Vec::new();
    for _ in 0..per {
        for (g, c) in centres.iter().enumerate() {
            for &m in c {
                let z: f64 = StandardNormal.sample(&mut rng);
                x.push(m + sd * z);
            }
            group.push(g);
        }
    }
    (x, group)
}

/// Three 6-D centres 10 apart (an equilateral triangle in the first two coordinates).
fn three_centres() -> Vec<Vec<f64>> {
    let h = 10.0 * 3f64.sqrt() / 2.0;
    vec![
        vec![0.0, 0.0, 1.0, -2.0, 0.5, 3.0],
        vec![10.0, 0.0, 1.0, -2.0, 0.5, 3.0],
        vec![5.0, h, 1.0, -2.0, 0.5, 3.0],
    ]
}

/// Four overlapping 3-D groups (2 sd apart), so that the fit takes many iterations.
fn overlapping(seed: u64) -> (Vec<f64>, usize) {
    let centres = vec![
        vec![0.0, 0.0, 0.0],
        vec![2.0, 0.0, 0.0],
        vec![0.0, 2.0, 1.0],
        vec![2.5, 2.5, -1.0],
    ];
    let (x, _) = blobs(&centres, 100, 1.0, seed);
    (x, 400)
}

#[test]
fn three_separated_blobs_give_three_clusters() {
    let centres = three_centres();
    let (x, _) = blobs(&centres, 600, 1.0, 11);
    let n = 1800;
    let m = DpGmm::fit(&x, n, 6, &DpGmmParams::default(), 3).expect("fit");
    assert_eq!(m.components(), 10);
    assert_eq!(m.dim(), 6);
    assert_eq!(m.effective_clusters(0.01), 3, "weights {:?}", m.weights());
    assert!((m.weights().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(m.trace().converged);
    let mut matched = [false; 3];
    for (k, &w) in m.weights().iter().enumerate() {
        if w <= 0.01 {
            continue;
        }
        assert!((w - 1.0 / 3.0).abs() < 0.02, "weight {w}");
        let mean = &m.means()[k * 6..(k + 1) * 6];
        let (g, dist) = centres
            .iter()
            .enumerate()
            .map(|(g, c)| {
                let d2: f64 = c.iter().zip(mean).map(|(a, b)| (a - b) * (a - b)).sum();
                (g, d2.sqrt())
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("centres");
        assert!(
            dist < 0.2,
            "component {k} mean {mean:?} is {dist} from centre {g}"
        );
        assert!(!matched[g], "two components on centre {g}");
        matched[g] = true;
        // Expected covariance ≈ identity.
        let cov = &m.covariances()[k * 36..(k + 1) * 36];
        for i in 0..6 {
            for j in 0..6 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (cov[i * 6 + j] - want).abs() < 0.2,
                    "cov[{i}][{j}] = {}",
                    cov[i * 6 + j]
                );
            }
        }
    }
    // The trace ends on the final count; labels follow the true groups.
    assert_eq!(m.trace().effective_clusters.last().copied(), Some(3));
    assert_eq!(m.trace().iterations, m.trace().lower_bounds.len());
}

fn assert_monotone(bounds: &[f64]) {
    assert!(bounds.len() > 5, "only {} iterations", bounds.len());
    for w in bounds.windows(2) {
        let slack = 1e-9 * w[0].abs().max(1.0);
        assert!(w[1] >= w[0] - slack, "bound fell from {} to {}", w[0], w[1]);
    }
}

#[test]
fn lower_bound_never_decreases() {
    let (x, n) = overlapping(5);
    for concentration in [
        Concentration::Fixed(0.1),
        Concentration::Fixed(5.0),
        Concentration::Variational {
            shape: 1.0,
            rate: 1.0,
        },
        Concentration::Variational {
            shape: 2.0,
            rate: 0.5,
        },
    ] {
        let params = DpGmmParams {
            concentration: concentration.clone(),
            tol: 1e-8,
            ..DpGmmParams::default()
        };
        let m = DpGmm::fit(&x, n, 3, &params, 9).expect("fit");
        assert_monotone(&m.trace().lower_bounds);
        if let Concentration::Variational { .. } = concentration {
            // q(α) moves with the sticks.
            let a = &m.trace().alpha;
            assert!(a.iter().any(|&v| (v - a[0]).abs() > 1e-6), "{a:?}");
        }
    }
}

#[test]
fn escobar_west_runs_and_is_seeded() {
    let (x, n) = overlapping(6);
    let params = DpGmmParams {
        concentration: Concentration::EscobarWest {
            shape: 1.0,
            rate: 1.0,
            sweeps: 50,
        },
        ..DpGmmParams::default()
    };
    let a = DpGmm::fit(&x, n, 3, &params, 4).expect("fit");
    let b = DpGmm::fit(&x, n, 3, &params, 4).expect("fit");
    assert_eq!(a.trace().alpha, b.trace().alpha);
    let alpha = a.alpha();
    // A handful of clusters among 400 points: α of order 1 (Escobar & West's posterior).
    assert!(alpha > 0.05 && alpha < 5.0, "alpha {alpha}");
    assert!(a.effective_clusters(0.01) >= 1);
}

/// The conjugate Normal-Wishart update (Bishop Eqs. 10.60-10.63 with all r_n1 = 1).
#[test]
fn one_component_is_the_conjugate_update() {
    let (x, _) = blobs(&[vec![1.0, -2.0, 0.5]], 250, 1.5, 21);
    let (n, d) = (250usize, 3usize);
    let beta0 = 0.7;
    let nu0 = 4.5;
    let m0 = vec![0.5, 0.0, -1.0];
    let w0_inv = vec![2.0, 0.3, 0.0, 0.3, 1.0, -0.2, 0.0, -0.2, 1.5];
    let params = DpGmmParams {
        components: 1,
        mean_precision_prior: beta0,
        degrees_of_freedom_prior: Some(nu0),
        mean_prior: Some(m0.clone()),
        covariance_prior: Some(w0_inv.clone()),
        reg_covar: 0.0,
        ..DpGmmParams::default()
    };
    let m = DpGmm::fit(&x, n, d, &params, 0).expect("fit");
    let nf = n as f64;
    let mut xbar = vec![0.0; d];
    for row in x.chunks_exact(d) {
        for j in 0..d {
            xbar[j] += row[j] / nf;
        }
    }
    let mut s = vec![0.0; d * d];
    for row in x.chunks_exact(d) {
        for i in 0..d {
            for j in 0..d {
                s[i * d + j] += (row[i] - xbar[i]) * (row[j] - xbar[j]);
            }
        }
    }
    let beta_n = beta0 + nf;
    let nu_n = nu0 + nf;
    let m_n: Vec<f64> = (0..d)
        .map(|j| (beta0 * m0[j] + nf * xbar[j]) / beta_n)
        .collect();
    let mut w_n_inv = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            w_n_inv[i * d + j] = w0_inv[i * d + j]
                + s[i * d + j]
                + beta0 * nf / beta_n * (xbar[i] - m0[i]) * (xbar[j] - m0[j]);
        }
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(close(m.mean_precision()[0], beta_n));
    assert!(close(m.degrees_of_freedom()[0], nu_n));
    for (j, (&got, &want)) in m.means().iter().zip(&m_n).enumerate() {
        assert!(close(got, want), "m_N[{j}] {got} vs {want}");
    }
    let w = m.wishart_scale_inverse();
    let cov = m.covariances();
    for i in 0..d * d {
        assert!(
            close(w[i], w_n_inv[i]),
            "W_N^-1[{i}] {} vs {}",
            w[i],
            w_n_inv[i]
        );
        assert!(close(cov[i], w_n_inv[i] / nu_n));
    }
    // The stick: γ1 = 1 + N, γ2 = α (nothing after it); the weight is 1.
    let (g1, g2) = m.weight_concentration();
    assert!(close(g1[0], 1.0 + nf) && close(g2[0], 0.1));
    assert_eq!(m.weights(), &[1.0]);
    let mut p = [0.0];
    m.predict_proba(&[0.0, 0.0, 0.0], &mut p);
    assert_eq!(p, [1.0]);
}

#[test]
fn crp_probabilities_are_the_corrected_eq_2_13() {
    // Counts 3, 1, 2 (N = 6 seated), α = 2: p = (3, 1, 2, 2) / 8.
    let p = crp_probabilities(&[3, 1, 2], 2.0);
    assert_eq!(p, vec![0.375, 0.125, 0.25, 0.25]);
    let p = crp_probabilities(&[10, 0, 5], 0.5);
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    assert!((p[0] - 10.0 / 15.5).abs() < 1e-15 && p[1] == 0.0);
    assert!((p[3] - 0.5 / 15.5).abs() < 1e-15);
    // The first customer opens a table; α = 0 never opens one.
    assert_eq!(crp_probabilities(&[], 1.3), vec![1.0]);
    assert_eq!(crp_probabilities(&[4], 0.0), vec![1.0, 0.0]);
    assert_eq!(crp_probabilities(&[], f64::NAN), vec![1.0]);
}

fn bits(m: &DpGmm) -> Vec<u64> {
    let mut v: Vec<u64> = m.weights().iter().map(|x| x.to_bits()).collect();
    v.extend(m.means().iter().map(|x| x.to_bits()));
    v.extend(m.covariances().iter().map(|x| x.to_bits()));
    v.extend(m.trace().lower_bounds.iter().map(|x| x.to_bits()));
    v.push(m.lower_bound().to_bits());
    v
}

#[test]
fn same_seed_same_bits_and_thread_count_does_not_matter() {
    let (x, _) = blobs(&three_centres(), 700, 1.2, 2);
    let n = 2100;
    let params = DpGmmParams {
        init: Init::KMeans { restarts: 2 },
        concentration: Concentration::Variational {
            shape: 1.0,
            rate: 1.0,
        },
        ..DpGmmParams::default()
    };
    let fit_in = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| DpGmm::fit(&x, n, 6, &params, seed).expect("fit"))
    };
    let a1 = fit_in(1, 17);
    let a2 = fit_in(2, 17);
    let b = fit_in(2, 17);
    assert_eq!(bits(&a1), bits(&a2));
    assert_eq!(bits(&a2), bits(&b));
    let p1 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| a1.predict_proba_batch(&x, n));
    let p2 = a1.predict_proba_batch(&x, n);
    assert!(p1.iter().zip(&p2).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn prediction_matches_batch_labels_and_survives_ron() {
    let (x, group) = blobs(&three_centres(), 200, 1.0, 8);
    let n = 600;
    let m = DpGmm::fit(&x, n, 6, &DpGmmParams::default(), 1).expect("fit");
    let batch = m.predict_proba_batch(&x, n);
    let k = m.components();
    let mut p = vec![0.0; k];
    for i in 0..n {
        m.predict_proba(&x[i * 6..(i + 1) * 6], &mut p);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(p, batch[i * k..(i + 1) * k].to_vec());
    }
    // Labels are a relabelling of the true groups, but for a few points in the tails that
    // the broad, nearly empty components (posterior ≈ prior) claim.
    assert_eq!(m.effective_clusters(0.01), 3);
    let labels = m.labels(&x, n);
    let mut agree = 0;
    for g in 0..3 {
        let mut counts = vec![0usize; k];
        for (l, _) in labels.iter().zip(&group).filter(|(_, gg)| **gg == g) {
            counts[*l] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(0);
        assert!(m.weights()[counts.iter().position(|&c| c == top).unwrap_or(0)] > 0.3);
        agree += top;
    }
    assert!(agree >= n - 6, "{agree} of {n} labels follow the groups");
    // RON round trip: same predictions.
    let text = ron::to_string(&m).expect("ron");
    let back: DpGmm = ron::from_str(&text).expect("back");
    assert_eq!(back.weights(), m.weights());
    assert_eq!(back.trace(), m.trace());
    assert_eq!(back.predict_proba_batch(&x, n), batch);
    // Wrong lengths: NaN / empty, no panic.
    let mut q = vec![0.0; k];
    m.predict_proba(&[1.0, 2.0], &mut q);
    assert!(q.iter().all(|v| v.is_nan()));
    assert!(m.labels(&x[..10], 3).is_empty());
    // A corrupted model file is refused.
    let broken = text.replacen("components:10", "components:11", 1);
    assert!(ron::from_str::<DpGmm>(&broken).is_err());
}

#[test]
fn high_dimension_predict_uses_the_heap_scratch() {
    // d = 70 > the stack buffer: same values as the batch path.
    let d = 70;
    let c0 = vec![0.0; d];
    let c1: Vec<f64> = (0..d).map(|i| if i % 7 == 0 { 6.0 } else { 0.0 }).collect();
    let (x, _) = blobs(&[c0, c1], 150, 1.0, 4);
    let params = DpGmmParams {
        components: 4,
        max_iter: 50,
        ..DpGmmParams::default()
    };
    let m = DpGmm::fit(&x, 300, d, &params, 2).expect("fit");
    let batch = m.predict_proba_batch(&x, 300);
    let mut p = vec![0.0; 4];
    for i in [0, 1, 150, 299] {
        m.predict_proba(&x[i * d..(i + 1) * d], &mut p);
        assert_eq!(p, batch[i * 4..(i + 1) * 4].to_vec());
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn labels_init_is_used() {
    let (x, group) = blobs(&three_centres(), 100, 1.0, 12);
    let params = DpGmmParams {
        components: 5,
        init: Init::Labels(group.clone()),
        ..DpGmmParams::default()
    };
    let m = DpGmm::fit(&x, 300, 6, &params, 0).expect("fit");
    // The true labels are already the answer: components 0..3 hold the groups.
    assert_eq!(m.labels(&x, 300), group);
    assert_eq!(m.effective_clusters(0.01), 3);
}

fn expect_input(r: narx_ensemble::Result<DpGmm>, needle: &str) {
    match r {
        Err(NarxError::InvalidInput(m)) => assert!(m.contains(needle), "{m}"),
        other => panic!("expected InvalidInput containing {needle:?}, got {other:?}"),
    }
}

fn expect_param(r: narx_ensemble::Result<DpGmm>, field: &str) {
    match r {
        Err(NarxError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected InvalidParam for {field}, got {other:?}"),
    }
}

#[test]
fn bad_inputs_are_clear_errors() {
    let p = DpGmmParams::default();
    let (x, _) = blobs(&[vec![0.0, 0.0], vec![5.0, 5.0]], 20, 1.0, 1);
    expect_input(DpGmm::fit(&x[..2], 1, 2, &p, 0), "at least 2");
    expect_input(DpGmm::fit(&[], 0, 0, &p, 0), "d = 0");
    expect_input(DpGmm::fit(&x, 40, 3, &p, 0), "expected n x d");
    let mut bad = x.clone();
    bad[2 * 7 + 1] = f64::NAN;
    expect_input(DpGmm::fit(&bad, 40, 2, &p, 0), "row 7, column 1");
    bad[2 * 7 + 1] = f64::INFINITY;
    expect_input(DpGmm::fit(&bad, 40, 2, &p, 0), "row 7, column 1");
    // A constant column makes the default covariance prior singular.
    let constant: Vec<f64> = x.chunks_exact(2).flat_map(|r| [r[0], 1.0]).collect();
    expect_input(DpGmm::fit(&constant, 40, 2, &p, 0), "positive definite");

    let with = |f: &dyn Fn(&mut DpGmmParams)| {
        let mut q = DpGmmParams::default();
        f(&mut q);
        DpGmm::fit(&x, 40, 2, &q, 0)
    };
    expect_param(with(&|q| q.components = 0), "components");
    expect_param(with(&|q| q.max_iter = 0), "max_iter");
    expect_param(with(&|q| q.tol = -1.0), "tol");
    expect_param(with(&|q| q.reg_covar = f64::NAN), "reg_covar");
    expect_param(
        with(&|q| q.mean_precision_prior = 0.0),
        "mean_precision_prior",
    );
    expect_param(
        with(&|q| q.concentration = Concentration::Fixed(0.0)),
        "concentration",
    );
    expect_param(
        with(&|q| {
            q.concentration = Concentration::Variational {
                shape: 1.0,
                rate: -1.0,
            }
        }),
        "concentration.rate",
    );
    expect_param(
        with(&|q| {
            q.concentration = Concentration::EscobarWest {
                shape: 1.0,
                rate: 1.0,
                sweeps: 0,
            }
        }),
        "concentration.sweeps",
    );
    expect_param(with(&|q| q.init = Init::Labels(vec![0; 39])), "init");
    expect_param(with(&|q| q.init = Init::Labels(vec![10; 40])), "init");
    expect_param(
        with(&|q| q.init = Init::KMeans { restarts: 0 }),
        "init.restarts",
    );
    expect_param(
        with(&|q| q.degrees_of_freedom_prior = Some(1.0)),
        "degrees_of_freedom_prior",
    );
    expect_param(with(&|q| q.mean_prior = Some(vec![0.0])), "mean_prior");
    expect_param(
        with(&|q| q.covariance_prior = Some(vec![1.0, 2.0, 2.0, 1.0])),
        "covariance_prior",
    );
    expect_param(
        with(&|q| q.covariance_prior = Some(vec![1.0, 0.5, 0.0, 1.0])),
        "covariance_prior",
    );
    expect_param(
        with(&|q| q.covariance_prior = Some(vec![1.0; 3])),
        "covariance_prior",
    );
    // ν₀ just above d - 1 is allowed.
    assert!(with(&|q| q.degrees_of_freedom_prior = Some(1.01)).is_ok());
}

#[test]
fn fewer_rows_than_components_still_fit() {
    // 3 rows, 10 components: k-means seeds only as many centres as there are rows.
    let x = [0.0, 1.0, 0.2, 0.9, 5.0, -3.0];
    let m = DpGmm::fit(&x, 3, 2, &DpGmmParams::default(), 0).expect("fit");
    assert_eq!(m.components(), 10);
    assert!((m.weights().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(m.lower_bound().is_finite());
    let mut p = vec![0.0; 10];
    m.predict_proba(&[0.1, 1.0], &mut p);
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

/// A case: name, data, n, d, k-means seed, sklearn's n_iter_, lower_bound_, weights_.
type Reference = (
    &'static str,
    Vec<f64>,
    usize,
    usize,
    u64,
    usize,
    f64,
    [f64; 10],
);

/// scikit-learn 1.9.1's `BayesianGaussianMixture(n_components=10, covariance_type="full",
/// weight_concentration_prior_type="dirichlet_process", weight_concentration_prior=0.1,
/// tol=1e-3, max_iter=500, reg_covar=1e-6)` started (through `_initialize`) from the one-hot
/// responsibilities of the same k-means labels, on the same data (written to CSV with 17
/// digits): its `weights_`, `n_iter_` and `lower_bound_`, as the script of `cargo xtask
/// bench dpgmm` prints them.
#[test]
fn matches_scikit_learn_from_the_same_start() {
    let cases: [Reference; 2] = [
        (
            "3 blobs, 600 x 6",
            blobs(&three_centres(), 200, 1.0, 8).0,
            600,
            6,
            1,
            118,
            -2720.3213120339105,
            [
                0.0016636482022552204,
                0.0016608804772193042,
                0.00320718250022133,
                0.3327199275797099,
                0.0016512177894884299,
                0.3295205096034419,
                0.32941286993265373,
                0.00014898822344170396,
                1.3544383937858395e-05,
                1.2313076307143773e-06,
            ],
        ),
        (
            "4 overlapping groups, 400 x 3",
            overlapping(5).0,
            400,
            3,
            9,
            134,
            -998.4119782566048,
            [
                0.2628627729147783,
                0.16237981984067948,
                0.30651725534530994,
                0.26799500653264513,
                0.00022285956716768923,
                2.025994345246595e-05,
                1.8418130410624315e-06,
                1.6743754918750363e-07,
                1.522159538068276e-08,
                1.3837813982439152e-09,
            ],
        ),
    ];
    for (name, x, n, d, seed, iterations, bound, weights) in cases {
        let labels = narx_ensemble::dpgmm::kmeans(&x, n, d, 10, 1, seed).expect("kmeans");
        let params = DpGmmParams {
            init: Init::Labels(labels),
            ..DpGmmParams::default()
        };
        let m = DpGmm::fit(&x, n, d, &params, 0).expect("fit");
        assert_eq!(m.trace().iterations, iterations, "{name}");
        assert!(
            (m.lower_bound() - bound).abs() < 1e-9 * bound.abs(),
            "{name}: {}",
            m.lower_bound()
        );
        for (k, (&ours, &theirs)) in m.weights().iter().zip(&weights).enumerate() {
            assert!(
                (ours - theirs).abs() < 1e-9,
                "{name}: weight {k} {ours} vs {theirs}"
            );
        }
    }
}
