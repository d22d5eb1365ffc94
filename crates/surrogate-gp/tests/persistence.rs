//! RON serialisation of fitted models: exact round trips, files, models grown by
//! `add_point`, and errors for malformed or inconsistent text.

// Index loops compare several parallel arrays element by element; clearer than zips.
#![allow(clippy::needless_range_loop)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use surrogate_gp::{Gp, GpError, GpParams, KernelKind, Noise, Trend, lhs};

fn model(kernel: KernelKind, trend: Trend) -> Gp {
    let (n, d) = (30, 3);
    let x = lhs(n, d, &mut ChaCha8Rng::seed_from_u64(21));
    let y: Vec<f64> = x
        .chunks(d)
        .map(|p| 10.0 + (3.0 * p[0]).sin() * 4.0 + p[1] - p[2] * p[2])
        .collect();
    GpParams {
        kernel,
        trend,
        ..GpParams::default()
    }
    .fit(&x, n, d, &y)
    .expect("fit")
}

fn queries() -> Vec<f64> {
    lhs(300, 3, &mut ChaCha8Rng::seed_from_u64(22))
}

#[test]
fn ron_round_trip_predicts_identical_bits() {
    for kernel in [KernelKind::SquaredExponentialArd, KernelKind::Matern52Ard] {
        for trend in [Trend::Constant, Trend::Linear] {
            let gp = model(kernel, trend);
            let text = gp.to_ron().expect("serialise");
            let back = Gp::from_ron(&text).expect("parse");
            assert_eq!(back.hyperparameters(), gp.hyperparameters());
            assert_eq!(back.jitter(), gp.jitter());
            assert_eq!(back.train_x(), gp.train_x());
            let q = queries();
            assert_eq!(back.predict(&q).expect("p"), gp.predict(&q).expect("p"));
            assert_eq!(back.log_likelihood(), gp.log_likelihood());
        }
    }
}

#[test]
fn a_jittered_model_reloads_with_its_jitter() {
    let (n, d) = (15, 2);
    let mut x = lhs(n, d, &mut ChaCha8Rng::seed_from_u64(23));
    x.extend_from_slice(&[x[0], x[1]]);
    let y: Vec<f64> = x.chunks(d).map(|p| p[0] + (5.0 * p[1]).sin()).collect();
    let gp = GpParams {
        noise: Noise::Fixed(0.0),
        ..GpParams::default()
    }
    .fit(&x, n + 1, d, &y)
    .expect("fit");
    assert!(gp.jitter() > 0.0);
    let back = Gp::from_ron(&gp.to_ron().expect("ron")).expect("parse");
    assert_eq!(back.jitter(), gp.jitter());
    let q = lhs(50, d, &mut ChaCha8Rng::seed_from_u64(24));
    assert_eq!(back.predict(&q).expect("p"), gp.predict(&q).expect("p"));
}

#[test]
fn save_and_load_through_a_file_and_serde() {
    let gp = model(KernelKind::Matern52Ard, Trend::Constant);
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("gp.ron");
    gp.save(&path).expect("save");
    let back = Gp::load(&path).expect("load");
    let q = queries();
    assert_eq!(back.predict(&q).expect("p"), gp.predict(&q).expect("p"));
    // The serde impls embed a model in other RON documents.
    let text = ron::to_string(&vec![gp.clone()]).expect("serde");
    let models: Vec<Gp> = ron::from_str(&text).expect("serde back");
    assert_eq!(
        models[0].predict(&q).expect("p"),
        gp.predict(&q).expect("p")
    );
    assert!(matches!(
        Gp::load(&dir.path().join("missing.ron")),
        Err(GpError::Core(ormp_core::CoreError::Io { .. }))
    ));
}

/// The reloaded model refactorises from scratch, so it agrees with the incrementally grown
/// one to rounding amplified by the condition number of `R`; a noise ratio of `1e-6` keeps
/// that below `1e-10` (at the default lower bound `1e-8`, with a nearly flat input
/// direction, we saw `3e-9`).
#[test]
fn a_model_grown_by_add_point_reloads_to_rounding() {
    let (n, d) = (30, 3);
    let x = lhs(n + 4, d, &mut ChaCha8Rng::seed_from_u64(21));
    let y: Vec<f64> = x
        .chunks(d)
        .map(|p| 10.0 + (3.0 * p[0]).sin() * 4.0 + p[1] - p[2] * p[2])
        .collect();
    let mut gp = GpParams {
        trend: Trend::Linear,
        noise: Noise::Fixed(1e-6),
        ..GpParams::default()
    }
    .fit(&x[..n * d], n, d, &y[..n])
    .expect("fit");
    for i in n..n + 4 {
        gp.add_point(&x[i * d..(i + 1) * d], y[i]).expect("add");
    }
    let back = Gp::from_ron(&gp.to_ron().expect("ron")).expect("parse");
    assert_eq!(back.n_train(), 34);
    let q = queries();
    let (a, b) = (gp.predict(&q).expect("p"), back.predict(&q).expect("p"));
    let s2 = gp.process_variance();
    for i in 0..q.len() / 3 {
        assert!((a.mean[i] - b.mean[i]).abs() <= 1e-10 * a.mean[i].abs().max(1.0));
        assert!((a.variance[i] - b.variance[i]).abs() <= 1e-10 * s2);
    }
}

#[test]
fn malformed_and_inconsistent_text_is_rejected() {
    match Gp::from_ron("(format_version: 1,\n hyperparameters: oops") {
        Err(GpError::Core(ormp_core::CoreError::Ron { line, .. })) => assert!(line >= 1),
        other => panic!("expected a RON error, got {other:?}"),
    }
    let gp = model(KernelKind::SquaredExponentialArd, Trend::Constant);
    let text = gp.to_ron().expect("ron");
    let bumped = text.replacen("format_version: 1", "format_version: 2", 1);
    assert!(matches!(
        Gp::from_ron(&bumped),
        Err(GpError::InvalidModel { .. })
    ));
    // Drop the training targets' first value: n no longer matches y.
    let start = text.find("y: [").expect("y field") + 4;
    let comma = start + text[start..].find(',').expect("comma");
    let shortened = format!("{}{}", &text[..start], &text[comma + 1..]);
    assert!(matches!(
        Gp::from_ron(&shortened),
        Err(GpError::DimensionMismatch { .. })
    ));
}
