//! Degenerate and invalid input: duplicate training points, constant targets and inputs,
//! NaN, mismatched sizes, too few points. Each gives a documented recovery or the exact
//! error variant naming the row, column or size at fault.

// Index loops compare several parallel arrays element by element; clearer than zips.
#![allow(clippy::needless_range_loop)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use surrogate_gp::{Gp, GpError, GpParams, Noise, Trend, lhs};

fn data(n: usize, d: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let x = lhs(n, d, &mut ChaCha8Rng::seed_from_u64(seed));
    let y = x
        .chunks(d)
        .map(|p| (4.0 * p[0]).sin() + p.iter().sum::<f64>())
        .collect();
    (x, y)
}

#[test]
fn duplicate_points_with_equal_targets_are_rescued_by_jitter() {
    let (mut x, mut y) = data(20, 2, 1);
    // Row 20 repeats row 3 exactly.
    x.extend_from_slice(&[x[6], x[7]]);
    y.push(y[3]);
    let params = GpParams {
        noise: Noise::Fixed(0.0),
        ..GpParams::default()
    };
    let gp = params
        .fit(&x, 21, 2, &y)
        .expect("jitter makes it positive definite");
    assert!(gp.jitter() > 0.0 && gp.jitter() <= 1e-4);
    let (m, v) = gp.predict_one(&x[6..8]).expect("predict");
    assert!((m - y[3]).abs() < 1e-5, "{m} vs {}", y[3]);
    assert!(v < 1e-4 * gp.process_variance());
}

#[test]
fn duplicate_points_with_different_targets_are_explained_as_noise() {
    let (mut x, mut y) = data(30, 2, 2);
    let (x3, y3) = ([x[6], x[7]], y[3]);
    x.extend_from_slice(&x3);
    y.push(y3 + 0.2);
    let gp = GpParams::default().fit(&x, 31, 2, &y).expect("fit");
    // The estimated noise absorbs the disagreement; the mean lies between the two targets.
    assert!(
        gp.hyperparameters().noise > 1e-6,
        "noise {}",
        gp.hyperparameters().noise
    );
    let (m, _) = gp.predict_one(&x3).expect("predict");
    assert!(
        m > y3 - 0.05 && m < y3 + 0.25,
        "{m} vs {y3} and {}",
        y3 + 0.2
    );
}

#[test]
fn constant_targets_are_rejected() {
    let (x, _) = data(10, 2, 3);
    let y = vec![4.5; 10];
    match GpParams::default().fit(&x, 10, 2, &y) {
        Err(GpError::ConstantTarget { value, n }) => {
            assert_eq!(value, 4.5);
            assert_eq!(n, 10);
        }
        other => panic!("expected ConstantTarget, got {other:?}"),
    }
}

#[test]
fn nan_inputs_and_targets_name_row_and_column() {
    let (mut x, mut y) = data(10, 3, 4);
    x[3 * 3 + 1] = f64::NAN;
    match GpParams::default().fit(&x, 10, 3, &y) {
        Err(GpError::NonFinite {
            what: "x",
            row: 3,
            col: 1,
            ..
        }) => {}
        other => panic!("expected NonFinite x (3, 1), got {other:?}"),
    }
    x[3 * 3 + 1] = 0.5;
    y[7] = f64::INFINITY;
    match GpParams::default().fit(&x, 10, 3, &y) {
        Err(GpError::NonFinite {
            what: "y", row: 7, ..
        }) => {}
        other => panic!("expected NonFinite y row 7, got {other:?}"),
    }
}

#[test]
fn size_errors_are_reported() {
    let (x, y) = data(10, 2, 5);
    assert!(matches!(
        GpParams::default().fit(&x[..19], 10, 2, &y),
        Err(GpError::DimensionMismatch {
            expected: 20,
            got: 19,
            ..
        })
    ));
    assert!(matches!(
        GpParams::default().fit(&x, 10, 2, &y[..9]),
        Err(GpError::DimensionMismatch {
            expected: 10,
            got: 9,
            ..
        })
    ));
    assert!(matches!(
        GpParams::default().fit(&[], 0, 0, &[]),
        Err(GpError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        GpParams::default().fit(&x[..2], 1, 2, &y[..1]),
        Err(GpError::TooFewPoints { n: 1, min: 2 })
    ));
    let linear = GpParams {
        trend: Trend::Linear,
        ..GpParams::default()
    };
    // A linear trend in 2-D has 3 coefficients and needs 4 points.
    assert!(matches!(
        linear.fit(&x[..6], 3, 2, &y[..3]),
        Err(GpError::TooFewPoints { n: 3, min: 4 })
    ));
}

#[test]
fn a_constant_input_column_is_rejected_by_the_linear_trend_only() {
    let (mut x, _) = data(12, 2, 6);
    for i in 0..12 {
        x[i * 2 + 1] = 7.0;
    }
    let y: Vec<f64> = x.chunks(2).map(|p| (4.0 * p[0]).sin() + p[0]).collect();
    let linear = GpParams {
        trend: Trend::Linear,
        ..GpParams::default()
    };
    assert!(matches!(
        linear.fit(&x, 12, 2, &y),
        Err(GpError::ConstantInput { col: 1, value }) if value == 7.0
    ));
    // The constant trend copes: the column carries no information (zero gradient for its
    // length scale) and the model still fits the data.
    let gp = GpParams::default().fit(&x, 12, 2, &y).expect("fit");
    let pred = gp.predict(&x).expect("predict");
    for (m, t) in pred.mean.iter().zip(&y) {
        assert!((m - t).abs() < 1e-3);
    }
}

#[test]
fn bad_queries_and_updates_are_reported() {
    let (x, y) = data(10, 2, 7);
    let mut gp = GpParams::default().fit(&x, 10, 2, &y).expect("fit");
    assert!(matches!(
        gp.predict(&[0.1, 0.2, 0.3]),
        Err(GpError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        gp.predict(&[0.1, 0.2, f64::NAN, 0.3]),
        Err(GpError::NonFinite {
            what: "x",
            row: 1,
            col: 0,
            ..
        })
    ));
    let mut mean = vec![0.0; 2];
    let mut var = vec![0.0; 3];
    assert!(matches!(
        gp.predict_into(&[0.1, 0.2, 0.3, 0.4], &mut mean, &mut var),
        Err(GpError::DimensionMismatch {
            expected: 2,
            got: 3,
            ..
        })
    ));
    assert!(matches!(
        gp.add_point(&[0.1, f64::NAN], 1.0),
        Err(GpError::NonFinite { what: "x", .. })
    ));
    assert!(matches!(
        gp.add_point(&[0.1, 0.2], f64::NAN),
        Err(GpError::NonFinite {
            what: "y",
            row: 10,
            ..
        })
    ));
    assert!(matches!(
        gp.add_point(&[0.1], 1.0),
        Err(GpError::DimensionMismatch { .. })
    ));
    // Failed updates leave the model as it was.
    assert_eq!(gp.n_train(), 10);
}

#[test]
fn from_hyperparameters_rejects_inconsistent_hyperparameters() {
    let (x, y) = data(10, 2, 8);
    let gp = GpParams::default().fit(&x, 10, 2, &y).expect("fit");
    let mut h = gp.hyperparameters().clone();
    h.lengths.pop();
    assert!(matches!(
        Gp::from_hyperparameters(&x, 10, 2, &y, &h),
        Err(GpError::InvalidModel { .. })
    ));
    let mut h = gp.hyperparameters().clone();
    h.lengths[0] = -1.0;
    assert!(matches!(
        Gp::from_hyperparameters(&x, 10, 2, &y, &h),
        Err(GpError::InvalidModel { .. })
    ));
}

#[test]
fn a_fit_too_big_for_memory_is_refused_before_it_allocates() {
    // 50 000 points: each n x n matrix is 20 GB; the fit is refused with the estimate
    // (ormp_core::budget), in well under a second and without touching that memory.
    let n = 50_000;
    let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
    let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
    let t = std::time::Instant::now();
    let err = GpParams::default().fit(&x, n, 1, &y).expect_err("too big");
    assert!(t.elapsed().as_secs_f64() < 5.0);
    let msg = err.to_string();
    assert!(
        msg.contains("a GP fit on 50000 training points") && msg.contains("GiB"),
        "{msg}"
    );
    assert!(matches!(
        err,
        GpError::Core(ormp_core::CoreError::TooLarge { .. })
    ));
}
