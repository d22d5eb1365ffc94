//! Criterion benchmarks of the three costs that matter in AK-MCS: fitting (n = 1300, d = 7,
//! 5 restarts), predicting mean and variance at 10^6 points (n = 200, d = 7), and adding one
//! training point to an n = 200 model.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use std::hint::black_box;
use surrogate_gp::{Gp, GpParams, KernelKind, lhs};

/// A smooth 7-D test response with different sensitivities per input.
fn response(p: &[f64]) -> f64 {
    (3.0 * p[0]).sin() + p[1] * p[1] + 0.5 * p[2] * p[3] + (2.0 * p[4]).cos() + 0.3 * p[5]
        - p[6].powi(3)
}

fn data(n: usize, d: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let x = lhs(n, d, &mut rng);
    let y = x.chunks(d).map(response).collect();
    (x, y)
}

fn params() -> GpParams {
    GpParams {
        kernel: KernelKind::SquaredExponentialArd,
        ..GpParams::default()
    }
}

fn bench_fit(c: &mut Criterion) {
    let (x, y) = data(1300, 7, 1);
    let p = params().check().expect("valid");
    let mut g = c.benchmark_group("fit");
    g.sample_size(10);
    g.bench_function("fit_n1300_d7_5restarts", |b| {
        b.iter(|| black_box(Gp::fit(&x, 1300, 7, &y, &p).expect("fit")))
    });
    g.finish();
}

fn bench_predict(c: &mut Criterion) {
    let (x, y) = data(200, 7, 2);
    let gp = Gp::fit(&x, 200, 7, &y, &params().check().expect("valid")).expect("fit");
    let m = 1_000_000;
    let (q, _) = data(m, 7, 3);
    let mut mean = vec![0.0; m];
    let mut var = vec![0.0; m];
    let mut g = c.benchmark_group("predict");
    g.sample_size(10);
    g.bench_function("predict_1e6_n200_d7", |b| {
        b.iter(|| {
            gp.predict_into(&q, &mut mean, &mut var).expect("predict");
            black_box(&var);
        })
    });
    // Mean only on a small model, as a Monte Carlo over a surrogate uses it (n = 40, d = 4:
    // SILK's model on the Ch. 3 path).
    let x = lhs(40, 4, &mut rand_chacha::ChaCha8Rng::seed_from_u64(5));
    let y: Vec<f64> = x
        .chunks(4)
        .map(|p| (3.0 * p[0]).sin() + p[1] * p[1] + 0.5 * p[2] * p[3])
        .collect();
    let gp = Gp::fit(&x, 40, 4, &y, &params().check().expect("valid")).expect("fit");
    let q = lhs(m, 4, &mut rand_chacha::ChaCha8Rng::seed_from_u64(6));
    g.bench_function("predict_mean_1e6_n40_d4", |b| {
        b.iter(|| {
            gp.predict_mean_into(&q, &mut mean).expect("predict");
            black_box(&mean);
        })
    });
    g.finish();
}

fn bench_add(c: &mut Criterion) {
    let (x, y) = data(201, 7, 4);
    let gp = Gp::fit(
        &x[..200 * 7],
        200,
        7,
        &y[..200],
        &params().check().expect("valid"),
    )
    .expect("fit");
    let mut g = c.benchmark_group("update");
    g.bench_function("add_point_n200", |b| {
        b.iter_batched(
            || gp.clone(),
            |mut m| {
                m.add_point(&x[200 * 7..], y[200]).expect("add");
                m
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench_fit, bench_predict, bench_add);
criterion_main!(benches);
