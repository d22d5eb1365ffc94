//! Determinism: the same seed gives the same bits, and neither fitting nor prediction
//! depends on the number of rayon threads or on the API tier used.

// Index loops compare several parallel arrays element by element; clearer than zips.
#![allow(clippy::needless_range_loop)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use surrogate_gp::{Gp, GpParams, KernelKind, PredictScratch, lhs};

fn data() -> (Vec<f64>, Vec<f64>) {
    let x = lhs(80, 4, &mut ChaCha8Rng::seed_from_u64(31));
    let y = x
        .chunks(4)
        .map(|p| (4.0 * p[0]).sin() + p[1] * p[2] + 0.3 * p[3])
        .collect();
    (x, y)
}

fn fit(seed: u64) -> Gp {
    fit_kernel(seed, KernelKind::Matern52Ard)
}

fn fit_kernel(seed: u64, kernel: KernelKind) -> Gp {
    let (x, y) = data();
    GpParams {
        kernel,
        seed,
        ..GpParams::default()
    }
    .fit(&x, 80, 4, &y)
    .expect("fit")
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
}

#[test]
fn same_seed_same_hyperparameters() {
    let (a, b) = (fit(5), fit(5));
    assert_eq!(a.hyperparameters(), b.hyperparameters());
    assert_eq!(a.fit_report(), b.fit_report());
    // Another seed starts elsewhere (start 0, the box centre, is shared).
    let c = fit(6);
    let (ra, rc) = (
        a.fit_report().expect("report"),
        c.fit_report().expect("report"),
    );
    assert_eq!(ra.restarts[0].start, rc.restarts[0].start);
    assert_ne!(ra.restarts[1].start, rc.restarts[1].start);
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    let a = pool(1).install(|| fit(3));
    let b = pool(2).install(|| fit(3));
    assert_eq!(a.hyperparameters(), b.hyperparameters());
    let q = lhs(1000, 4, &mut ChaCha8Rng::seed_from_u64(32));
    let pa = pool(1).install(|| a.predict(&q)).expect("p");
    let pb = pool(2).install(|| a.predict(&q)).expect("p");
    assert_eq!(pa, pb);
    assert_eq!(pa, b.predict(&q).expect("p"));
}

#[test]
fn every_prediction_tier_gives_the_same_bits() {
    // The mean-only tiers run a kernel vectorised over queries, the others over training
    // points: the same bits for both kernels.
    for kernel in [KernelKind::Matern52Ard, KernelKind::SquaredExponentialArd] {
        tiers_agree(&fit_kernel(1, kernel));
    }
}

fn tiers_agree(gp: &Gp) {
    let m = 1000;
    let q = lhs(m, 4, &mut ChaCha8Rng::seed_from_u64(33));
    let batch = gp.predict(&q).expect("p");
    let (mut mean, mut var) = (vec![0.0; m], vec![0.0; m]);
    let mut s = PredictScratch::new();
    gp.predict_into_with(&q, &mut mean, &mut var, &mut s)
        .expect("p");
    assert_eq!(mean, batch.mean);
    assert_eq!(var, batch.variance);
    let mut mean_only = vec![0.0; m];
    gp.predict_mean_into(&q, &mut mean_only).expect("p");
    assert_eq!(mean_only, batch.mean);
    gp.predict_mean_into_with(&q, &mut mean_only, &mut s)
        .expect("p");
    assert_eq!(mean_only, batch.mean);
    // Alone, a point gets the same mean bits; its variance (a triangular solve over a
    // different chunk shape) agrees to rounding.
    let s2 = gp.process_variance();
    for i in [0, 255, 256, 999] {
        let (mi, vi) = gp.predict_one(&q[i * 4..(i + 1) * 4]).expect("p");
        assert_eq!(mi, batch.mean[i]);
        assert!((vi - batch.variance[i]).abs() <= 1e-12 * s2);
    }
    // A sub-batch that starts elsewhere gives the same means.
    let sub = gp.predict(&q[100 * 4..700 * 4]).expect("p");
    assert_eq!(sub.mean[..], batch.mean[100..700]);
    // Mean-only batches of a few points (a recursive prediction asks for one at a time)
    // take the column path and give the block path's bits.
    for (start, len) in [(0, 1), (17, 3), (300, 4), (500, 5)] {
        let mut few = vec![0.0; len];
        gp.predict_mean_into_with(&q[start * 4..(start + len) * 4], &mut few, &mut s)
            .expect("p");
        assert_eq!(
            few[..],
            batch.mean[start..start + len],
            "{len} points at {start}"
        );
    }
}
