//! The cached variances of `Gp::predict_variance_cached` against the full prediction of
//! `Gp::predict_into` while the model grows by one-row updates, refactorises, and is cloned.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use surrogate_gp::{AddOutcome, Gp, GpParams, KernelKind, Noise, Trend, VarianceCache, lhs};

const D: usize = 3;

fn response(p: &[f64]) -> f64 {
    (3.0 * p[0]).sin() + p[1] * p[2] - 0.5 * p[2]
}

fn model(kernel: KernelKind, trend: Trend) -> Gp {
    model_with(kernel, trend, GpParams::default().noise)
}

fn model_with(kernel: KernelKind, trend: Trend, noise: Noise) -> Gp {
    let x = lhs(25, D, &mut ChaCha8Rng::seed_from_u64(3));
    let y: Vec<f64> = x.chunks(D).map(response).collect();
    GpParams {
        kernel,
        trend,
        noise,
        ..GpParams::default()
    }
    .fit(&x, 25, D, &y)
    .expect("fit")
}

/// Largest difference between the cached variances of the rows `keys` of `q` and the full
/// prediction, relative to the process variance.
fn worst(gp: &Gp, q: &[f64], keys: &[usize], cache: &mut VarianceCache) -> f64 {
    let mut xs = Vec::new();
    for &k in keys {
        xs.extend_from_slice(&q[k * D..(k + 1) * D]);
    }
    let mut cached = vec![0.0; keys.len()];
    gp.predict_variance_cached(&xs, keys, cache, &mut cached)
        .expect("cached");
    let full = gp.predict(&xs).expect("full").variance;
    let s2 = gp.process_variance();
    cached
        .iter()
        .zip(&full)
        .map(|(a, b)| (a - b).abs() / s2)
        .fold(0.0, f64::max)
}

#[test]
fn cached_variances_follow_one_row_updates_with_gaps() {
    for (kernel, trend) in [
        (KernelKind::Matern52Ard, Trend::Constant),
        (KernelKind::SquaredExponentialArd, Trend::Linear),
    ] {
        let mut gp = model(kernel, trend);
        let q = lhs(400, D, &mut ChaCha8Rng::seed_from_u64(4));
        let extra = lhs(60, D, &mut ChaCha8Rng::seed_from_u64(5));
        let mut cache = VarianceCache::new();
        let mut worst_all = 0.0f64;
        for (step, p) in extra.chunks(D).enumerate() {
            // A sliding, overlapping window of keys: some rows come back after gaps of
            // several updates, some are new, some leave.
            let keys: Vec<usize> = (0..400).filter(|k| (k + 7 * step) % 5 < 3).collect();
            worst_all = worst_all.max(worst(&gp, &q, &keys, &mut cache));
            assert_eq!(
                gp.add_point(p, response(p)).expect("add"),
                AddOutcome::Incremental
            );
        }
        assert!(
            worst_all < 1e-12,
            "{kernel:?} {trend:?}: relative difference {worst_all:e}"
        );
        assert!(!cache.is_empty());
    }
}

#[test]
fn a_refactorisation_or_a_clone_starts_a_new_lineage() {
    // No nugget, so that a duplicate point forces a refactorisation below.
    let mut gp = model_with(KernelKind::Matern52Ard, Trend::Constant, Noise::Fixed(0.0));
    let q = lhs(200, D, &mut ChaCha8Rng::seed_from_u64(6));
    let keys: Vec<usize> = (0..200).collect();
    let mut cache = VarianceCache::new();
    assert!(worst(&gp, &q, &keys, &mut cache) < 1e-12);

    // A clone that learns other points than the original: the same cache used for both,
    // alternately, must never hand one model the other's columns.
    let mut twin = gp.clone();
    let a = lhs(10, D, &mut ChaCha8Rng::seed_from_u64(7));
    let b = lhs(10, D, &mut ChaCha8Rng::seed_from_u64(8));
    for (pa, pb) in a.chunks(D).zip(b.chunks(D)) {
        gp.add_point(pa, response(pa)).expect("add");
        twin.add_point(pb, response(pb)).expect("add");
        assert!(worst(&gp, &q, &keys, &mut cache) < 1e-12);
        assert!(worst(&twin, &q, &keys, &mut cache) < 1e-12);
    }

    // A duplicate training point leaves no pivot: the model refactorises (with jitter),
    // and the columns cached before are not reused.
    let mut grown = gp.clone();
    assert!(worst(&grown, &q, &keys, &mut cache) < 1e-12);
    let dup = grown.train_x()[..D].to_vec();
    let outcome = grown.add_point(&dup, response(&dup)).expect("add");
    assert!(
        matches!(outcome, AddOutcome::Refactorised { .. }),
        "{outcome:?}"
    );
    assert!(worst(&grown, &q, &keys, &mut cache) < 1e-12);
}

#[test]
fn cached_variances_do_not_depend_on_the_thread_count() {
    let mut gp = model(KernelKind::Matern52Ard, Trend::Linear);
    let q = lhs(700, D, &mut ChaCha8Rng::seed_from_u64(9));
    let keys: Vec<usize> = (0..700).collect();
    let extra = lhs(5, D, &mut ChaCha8Rng::seed_from_u64(10));
    let run = |gp: &mut Gp, threads: usize| -> Vec<f64> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut gp = gp.clone();
        let mut cache = VarianceCache::new();
        let mut out = Vec::new();
        for p in extra.chunks(D) {
            let mut v = vec![0.0; keys.len()];
            pool.install(|| gp.predict_variance_cached(&q, &keys, &mut cache, &mut v))
                .expect("cached");
            out.extend(v);
            gp.add_point(p, response(p)).expect("add");
        }
        out
    };
    let one = run(&mut gp, 1);
    let two = run(&mut gp, 2);
    assert_eq!(one, two);
}
