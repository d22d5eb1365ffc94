//! The particle filter against exact results: the Kalman (conjugate Gaussian) posterior of a
//! static linear-Gaussian problem, systematic resampling's counts, the Liu-West kernel's
//! moments, Eq. 3.32 against its closed form, and the error and determinism contracts.

use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// `n` draws of `N(m, P)` for a 2 x 2 `P`, row-major.
fn gaussian_2d(n: usize, m: [f64; 2], p: [[f64; 2]; 2], seed: u64) -> Vec<f64> {
    let l11 = p[0][0].sqrt();
    let l21 = p[1][0] / l11;
    let l22 = (p[1][1] - l21 * l21).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let (a, b): (f64, f64) = (
            StandardNormal.sample(&mut rng),
            StandardNormal.sample(&mut rng),
        );
        x.push(m[0] + l11 * a);
        x.push(m[1] + l21 * a + l22 * b);
    }
    x
}

fn inv2(a: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ]
}

#[test]
fn posterior_matches_the_kalman_filter_of_a_linear_gaussian_problem() {
    // theta ~ N(m0, P0); y_k = h_k . theta + eps, eps ~ N(0, s^2), h_k = (cos k, sin k).
    let (m0, p0) = ([1.0, -0.5], [[1.0, 0.3], [0.3, 0.5]]);
    let (s, truth) = (0.5, [1.4, -0.2]);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let obs: Vec<([f64; 2], f64)> = (0..30)
        .map(|k| {
            let h = [(k as f64).cos(), (k as f64).sin()];
            let e: f64 = StandardNormal.sample(&mut rng);
            (h, h[0] * truth[0] + h[1] * truth[1] + s * e)
        })
        .collect();
    // Exact posterior in information form.
    let i0 = inv2(p0);
    let mut info = i0;
    let mut b = [
        i0[0][0] * m0[0] + i0[0][1] * m0[1],
        i0[1][0] * m0[0] + i0[1][1] * m0[1],
    ];
    for (h, y) in &obs {
        for r in 0..2 {
            for c in 0..2 {
                info[r][c] += h[r] * h[c] / (s * s);
            }
            b[r] += h[r] * y / (s * s);
        }
    }
    let p = inv2(info);
    let m = [
        p[0][0] * b[0] + p[0][1] * b[1],
        p[1][0] * b[0] + p[1][1] * b[1],
    ];
    // The filter.
    let n = 20_000;
    let mut pf = ParticleSet::new(2, gaussian_2d(n, m0, p0, 7), 3).expect("set");
    let mut resamplings = 0;
    for (h, y) in &obs {
        let r = pf
            .step(
                |x| gaussian_log_likelihood(&[*y], h[0] * x[0] + h[1] * x[1], 0.0, s),
                0.5,
                0.98,
            )
            .expect("step");
        resamplings += usize::from(r.resampled);
    }
    let (pm, pc) = (pf.mean(), pf.covariance());
    println!(
        "Kalman mean {m:?} cov {p:?}; filter mean {pm:?} cov {pc:?}; {resamplings} resamplings"
    );
    assert!(resamplings >= 3, "{resamplings}");
    // Monte Carlo error: the posterior standard deviation over sqrt(n / 10) (resampling and
    // rejuvenation cost efficiency; the filter's error is far below the prior's spread).
    for k in 0..2 {
        let se = (p[k][k] / (n as f64 / 10.0)).sqrt();
        assert!(
            (pm[k] - m[k]).abs() < 4.0 * se,
            "mean {k}: {} vs {}",
            pm[k],
            m[k]
        );
        let rel = (pc[k * 2 + k] / p[k][k] - 1.0).abs();
        assert!(
            rel < 4.0 * (2.0 / (n as f64 / 10.0)).sqrt(),
            "var {k}: {} vs {}",
            pc[k * 3],
            p[k][k]
        );
    }
    // The prior mean is far outside that error: the test can fail.
    assert!((m0[0] - m[0]).abs() > 20.0 * (p[0][0] / (n as f64 / 10.0)).sqrt());
}

#[test]
fn systematic_resampling_copies_each_particle_its_expected_number_of_times() {
    // With weights w_j, systematic resampling makes floor(N w_j) or ceil(N w_j) copies.
    let n = 1000;
    let x: Vec<f64> = (0..n).map(|j| j as f64).collect();
    let mut pf = ParticleSet::new(1, x, 1).expect("set");
    pf.reweight(|x| -0.5 * ((x[0] - 300.0) / 40.0).powi(2))
        .expect("reweight");
    let w = pf.weights();
    pf.resample(1.0).expect("resample");
    let mut counts = vec![0usize; n];
    for j in 0..n {
        counts[pf.particle(j)[0] as usize] += 1;
    }
    for j in 0..n {
        let e = n as f64 * w[j];
        assert!(
            (counts[j] as f64 - e).abs() < 1.0 + 1e-9,
            "particle {j}: {} copies, expected {e}",
            counts[j]
        );
    }
    assert!((pf.ess() - n as f64).abs() < 1e-6);
}

#[test]
fn liu_west_rejuvenation_keeps_the_mean_and_covariance() {
    let n = 40_000;
    let mut pf = ParticleSet::new(
        2,
        gaussian_2d(n, [0.0, 0.0], [[1.0, 0.0], [0.0, 1.0]], 5),
        8,
    )
    .expect("set");
    pf.reweight(|x| -0.5 * ((x[0] - 0.5) / 0.8).powi(2) - 0.3 * x[1])
        .expect("w");
    let (m, c) = (pf.mean(), pf.covariance());
    pf.resample(0.9).expect("resample");
    let (m2, c2) = (pf.mean(), pf.covariance());
    let ne = n as f64 / 3.0;
    for k in 0..2 {
        assert!(
            (m2[k] - m[k]).abs() < 4.0 * (c[k * 3] / ne).sqrt(),
            "{m2:?} vs {m:?}"
        );
    }
    for k in 0..4 {
        assert!(
            (c2[k] - c[k]).abs() < 4.0 * (2.0 / ne).sqrt() * c[0].max(c[3]),
            "{c2:?} vs {c:?}"
        );
    }
    // The copies are broken up: no two particles coincide.
    let mut v: Vec<f64> = (0..n).map(|j| pf.particle(j)[0]).collect();
    v.sort_by(f64::total_cmp);
    assert!(v.windows(2).all(|w| w[0] != w[1]));
}

#[test]
fn the_likelihood_of_eq_3_32_is_a_product_of_normal_densities() {
    let obs = [2.1, 1.7, 2.4];
    let (mu, sv, se): (f64, f64, f64) = (2.0, 0.3, 0.4);
    let s = (sv * sv + se * se).sqrt();
    let pdf =
        |v: f64| (-0.5 * ((v - mu) / s).powi(2)).exp() / (s * (2.0 * std::f64::consts::PI).sqrt());
    let want: f64 = obs.iter().map(|v| pdf(*v)).product();
    let got = gaussian_log_likelihood(&obs, mu, sv, se).exp();
    assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
}

#[test]
fn impossible_observations_and_bad_inputs_are_errors() {
    let mut pf = ParticleSet::new(1, vec![0.0, 1.0, 2.0], 1).expect("set");
    let before = pf.weights();
    let e = pf.reweight(|_| f64::NEG_INFINITY).expect_err("degenerate");
    assert!(matches!(e, UpdateError::Degenerate { .. }), "{e}");
    assert_eq!(pf.weights(), before);
    assert!(ParticleSet::new(2, vec![1.0, 2.0, 3.0], 1).is_err());
    assert!(ParticleSet::new(1, vec![f64::NAN], 1).is_err());
    assert!(ParticleSet::new(0, vec![], 1).is_err());
    assert!(pf.resample(0.0).is_err());
    assert!(pf.step(|_| 0.0, 1.5, 0.9).is_err());
}

#[test]
fn same_seed_same_posterior_whatever_the_thread_count() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| {
                let mut pf = ParticleSet::new(
                    2,
                    gaussian_2d(3000, [0.0, 0.0], [[1.0, 0.2], [0.2, 1.0]], 4),
                    9,
                )
                .expect("set");
                for k in 0..10 {
                    let y = 0.3 * k as f64;
                    pf.step(
                        |x| gaussian_log_likelihood(&[y], x[0] + x[1], 0.1, 0.5),
                        0.6,
                        0.97,
                    )
                    .expect("step");
                }
                (pf.mean(), pf.covariance())
            })
    };
    assert_eq!(run(1), run(3));
}
