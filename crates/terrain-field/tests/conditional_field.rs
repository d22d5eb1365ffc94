//! Acceptance tests of the conditional Gaussian field (Eqs. 3.36-3.38): exact observations
//! are reproduced, variance never grows, the two-point closed form, Monte Carlo moments of
//! the conditional samples, and the jitter / not-positive-definite paths.

#![allow(clippy::unwrap_used)] // In tests a panic is the failure report.

mod common;

use common::*;
use faer::Mat;
use ormp_core::CoreError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use terrain_field::FieldError;
use terrain_field::conditional::{ConditionOptions, ConditionalField, Jitter};
use terrain_field::kernel::Kernel;

#[test]
fn exact_observations_are_reproduced_and_variance_shrinks() {
    let k = Kernel::Matern52 { lx: 4.0, ly: 3.0 };
    let (mean, std) = (1.5, 0.8);
    let obs = scattered_points(25, 20.0, 15.0);
    let y: Vec<f64> = (0..25)
        .map(|i| mean + std * (i as f64 * 1.7).sin())
        .collect();
    // Predict at the observed points and at 200 others.
    let mut pred = obs.clone();
    pred.extend(
        scattered_points(200, 22.0, 16.0)
            .into_iter()
            .map(|p| [p[0] - 1.0, p[1] - 0.5]),
    );
    let c =
        ConditionalField::from_kernel(&k, mean, std, &obs, &y, &pred, &ConditionOptions::default())
            .unwrap();
    let var = c.variance();
    for i in 0..25 {
        assert!(
            (c.mean()[i] - y[i]).abs() < 1e-8,
            "mean at observation {i}: {} vs {}",
            c.mean()[i],
            y[i]
        );
        assert!(
            var[i].abs() < 1e-8 * std * std,
            "variance at observation {i}: {}",
            var[i]
        );
    }
    for (i, v) in var.iter().enumerate() {
        assert!(
            *v <= std * std + 1e-12,
            "conditional variance {v} above prior at {i}"
        );
        assert!(*v >= -1e-10, "negative variance {v} at {i}");
    }
    // Far from every observation the prior comes back.
    let far = ConditionalField::from_kernel(
        &k,
        mean,
        std,
        &obs,
        &y,
        &[[500.0, 500.0]],
        &ConditionOptions::default(),
    )
    .unwrap();
    assert!((far.mean()[0] - mean).abs() < 1e-12);
    assert!((far.variance()[0] - std * std).abs() < 1e-12);
    // Samples at observed points equal the observations up to the jitter's own variance
    // (6 standard deviations of N(0, jitter)).
    let (_, jitter) = c.jitter();
    assert!(jitter <= 1e-6 * std * std);
    let s = c.sample(&mut ChaCha8Rng::seed_from_u64(4));
    for i in 0..25 {
        let tol = 6.0 * (jitter + 1e-8 * std * std).sqrt();
        assert!(
            (s[i] - y[i]).abs() < tol,
            "sample at observation {i}: {} vs {} (tol {tol})",
            s[i],
            y[i]
        );
    }
}

#[test]
fn two_point_closed_form() {
    // mu2|y1 = mu2 + rho s2/s1 (y1 - mu1), var = s2^2 (1 - rho^2), for several rho.
    for (mu1, mu2, s1, s2, rho, y1) in [
        (0.0, 0.0, 1.0, 1.0, 0.3, 1.2),
        (2.0, -1.0, 0.5, 3.0, -0.8, 1.1),
        (5.0, 5.0, 2.0, 2.0, 0.999, 4.0),
    ] {
        let s_ff = Mat::from_fn(1, 1, |_, _| s1 * s1);
        let s_uf = Mat::from_fn(1, 1, |_, _| rho * s1 * s2);
        let s_uu = Mat::from_fn(1, 1, |_, _| s2 * s2);
        let c = ConditionalField::from_moments(
            &[mu1],
            &[mu2],
            s_ff.as_ref(),
            s_uf.as_ref(),
            s_uu.as_ref(),
            &[y1],
            &ConditionOptions::default(),
        )
        .unwrap();
        let m = mu2 + rho * s2 / s1 * (y1 - mu1);
        let v = s2 * s2 * (1.0 - rho * rho);
        assert!(
            (c.mean()[0] - m).abs() < 1e-12,
            "rho {rho}: mean {} vs {m}",
            c.mean()[0]
        );
        assert!(
            (c.variance()[0] - v).abs() < 1e-12,
            "rho {rho}: var {} vs {v}",
            c.variance()[0]
        );
    }
    // The same through a kernel: rho = k(d).
    let k = Kernel::SquaredExponential { lx: 2.0, ly: 2.0 };
    let (p1, p2) = ([0.0, 0.0], [1.0, 1.5]);
    let rho = k.corr_points(p1, p2);
    let c = ConditionalField::from_kernel(
        &k,
        3.0,
        0.5,
        &[p1],
        &[3.6],
        &[p2],
        &ConditionOptions::default(),
    )
    .unwrap();
    assert!((c.mean()[0] - (3.0 + rho * 0.6)).abs() < 1e-12);
    assert!((c.variance()[0] - 0.25 * (1.0 - rho * rho)).abs() < 1e-12);
}

/// 20,000 conditional samples have the conditional mean and covariance (Eq. 3.38).
#[test]
fn conditional_samples_have_conditional_moments() {
    let k = Kernel::Exponential { lx: 3.0, ly: 3.0 };
    let obs = [[0.0, 0.0], [4.0, 0.0], [8.0, 1.0]];
    let y = [0.7, -0.3, 1.2];
    let pred: Vec<[f64; 2]> = (0..12).map(|i| [i as f64 * 0.9 - 1.0, 0.5]).collect();
    let c =
        ConditionalField::from_kernel(&k, 0.2, 1.3, &obs, &y, &pred, &ConditionOptions::default())
            .unwrap();
    let pairs = [(0, 0), (3, 3), (11, 11), (0, 1), (2, 3), (5, 9), (4, 6)];
    let mut acc = PairMoments::new(&pairs);
    let mut rng = ChaCha8Rng::seed_from_u64(38);
    let n = 20_000;
    for _ in 0..n {
        acc.add(&c.sample(&mut rng));
    }
    let cov = c.covariance();
    for (i, &(a, b)) in pairs.iter().enumerate() {
        let s = acc.stats(i);
        assert_within(
            &format!("mean at {a}"),
            s.mean_a,
            c.mean()[a],
            se_mean(cov[(a, a)], n),
        );
        assert_within(
            &format!("cov {a}-{b}"),
            s.cov,
            cov[(a, b)],
            se_cov(cov[(a, a)], cov[(b, b)], cov[(a, b)], n),
        );
    }
}

/// Duplicated observation points make `S_ff` exactly singular. The jitter escalation
/// recovers a factorisation (documented behaviour): the conditional mean there is the
/// average of the two conflicting values, and the jitter used is reported.
#[test]
fn duplicated_observations_are_recovered_by_jitter() {
    let k = Kernel::SquaredExponential { lx: 3.0, ly: 3.0 };
    let obs = [[1.0, 1.0], [1.0, 1.0], [5.0, 2.0]];
    let y = [1.0, 2.0, 0.0];
    let c = ConditionalField::from_kernel(
        &k,
        0.0,
        1.0,
        &obs,
        &y,
        &[[1.0, 1.0], [3.0, 1.5]],
        &ConditionOptions::default(),
    )
    .unwrap();
    let (jitter_obs, _) = c.jitter();
    assert!(
        jitter_obs > 0.0 && jitter_obs <= 1e-6,
        "jitter {jitter_obs}"
    );
    assert!(
        (c.mean()[0] - 1.5).abs() < 1e-3,
        "mean at the duplicated point: {}",
        c.mean()[0]
    );
    // Consistent duplicates are simply reproduced.
    let c = ConditionalField::from_kernel(
        &k,
        0.0,
        1.0,
        &obs,
        &[1.0, 1.0, 0.0],
        &[[1.0, 1.0]],
        &ConditionOptions::default(),
    )
    .unwrap();
    assert!((c.mean()[0] - 1.0).abs() < 1e-6);
}

#[test]
fn indefinite_covariance_is_not_positive_definite() {
    // A "covariance" with correlation 2 is indefinite: no small jitter can fix it.
    let s_ff = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 2.0 });
    let s_uf = Mat::from_fn(1, 2, |_, _| 0.5);
    let s_uu = Mat::from_fn(1, 1, |_, _| 1.0);
    match ConditionalField::from_moments(
        &[0.0, 0.0],
        &[0.0],
        s_ff.as_ref(),
        s_uf.as_ref(),
        s_uu.as_ref(),
        &[1.0, 1.0],
        &ConditionOptions::default(),
    ) {
        Err(FieldError::NotPositiveDefinite { size, jitter }) => {
            assert_eq!(size, 2);
            assert!(
                (jitter - 1e-6).abs() < 1e-15,
                "largest jitter tried: {jitter}"
            );
        }
        other => panic!("expected NotPositiveDefinite, got {other:?}"),
    }
    // Without room to escalate, even the singular duplicate case fails cleanly.
    let strict = ConditionOptions {
        jitter: Jitter {
            start_rel: 1e-300,
            max_rel: 1e-300,
            factor: 10.0,
        },
        ..ConditionOptions::default()
    };
    let k = Kernel::SquaredExponential { lx: 3.0, ly: 3.0 };
    let r = ConditionalField::from_kernel(
        &k,
        0.0,
        1.0,
        &[[0.0, 0.0], [0.0, 0.0]],
        &[1.0, 2.0],
        &[[1.0, 0.0]],
        &strict,
    );
    assert!(
        matches!(r, Err(FieldError::NotPositiveDefinite { size: 2, .. })),
        "{r:?}"
    );
}

#[test]
fn observation_noise_is_supported() {
    let k = Kernel::Matern32 { lx: 2.0, ly: 2.0 };
    let obs = [[0.0, 0.0], [0.0, 0.0]];
    // Two noisy readings at one point: no jitter needed, mean = sum(y)/(2 + noise/var).
    let opts = ConditionOptions {
        noise_var: 0.5,
        ..ConditionOptions::default()
    };
    let c = ConditionalField::from_kernel(&k, 0.0, 1.0, &obs, &[1.0, 2.0], &[[0.0, 0.0]], &opts)
        .unwrap();
    assert_eq!(c.jitter().0, 0.0);
    assert!((c.mean()[0] - 3.0 / 2.5).abs() < 1e-12);
    assert!((c.variance()[0] - (1.0 - 2.0 / 2.5)).abs() < 1e-12);
}

#[test]
fn dimension_errors() {
    let s = Mat::<f64>::identity(2, 2);
    let s_uf = Mat::<f64>::zeros(3, 2);
    let s_uu = Mat::<f64>::identity(2, 2);
    let r = ConditionalField::from_moments(
        &[0.0; 2],
        &[0.0; 2],
        s.as_ref(),
        s_uf.as_ref(),
        s_uu.as_ref(),
        &[0.0; 2],
        &ConditionOptions::default(),
    );
    assert!(
        matches!(r, Err(FieldError::Core(CoreError::DimensionMismatch { ref what, expected: 2, got: 3 })) if what == "S_uf rows")
    );
}
