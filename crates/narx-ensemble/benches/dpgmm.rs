//! Criterion benchmarks of the Dirichlet-process mixture (`narx_ensemble::dpgmm`):
//! - a fit on 2000 x 6 rows (four well-separated clusters), 10 components, from fixed k-means
//!   labels — the case `cargo xtask bench dpgmm` compares with scikit-learn (target: at
//!   least 5x faster);
//! - a fit on 20000 x 40 rows (the 20 + 20 lag case), 10 components (target: a few seconds);
//! - `predict_proba` of one 40-D row over 10 components (called once per step of a
//!   recursive prediction).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use narx_ensemble::dpgmm::{DpGmm, DpGmmParams, Init, kmeans};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// `n` rows, `d` columns, four groups with centres 12 apart on the first axes.
fn data(n: usize, d: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(n * d);
    for i in 0..n {
        let g = i % 4;
        for j in 0..d {
            let z: f64 = StandardNormal.sample(&mut rng);
            x.push(z + if j == g % d { 12.0 } else { 0.0 });
        }
    }
    x
}

fn bench_fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("dpgmm_fit");
    let (n, d) = (2000, 6);
    let x = data(n, d, 1);
    let labels = kmeans(&x, n, d, 10, 1, 3).expect("kmeans");
    let params = DpGmmParams {
        init: Init::Labels(labels),
        ..DpGmmParams::default()
    };
    g.bench_function("2000x6_k10", |b| {
        b.iter(|| DpGmm::fit(black_box(&x), n, d, &params, 1).expect("fit"))
    });

    let (n, d) = (20_000, 40);
    let x = data(n, d, 2);
    let labels = kmeans(&x, n, d, 10, 1, 3).expect("kmeans");
    let params = DpGmmParams {
        init: Init::Labels(labels),
        ..DpGmmParams::default()
    };
    g.sample_size(10);
    g.bench_function("20000x40_k10", |b| {
        b.iter(|| DpGmm::fit(black_box(&x), n, d, &params, 1).expect("fit"))
    });
    g.finish();
}

fn bench_predict(c: &mut Criterion) {
    let (n, d) = (4000, 40);
    let x = data(n, d, 3);
    let m = DpGmm::fit(&x, n, d, &DpGmmParams::default(), 1).expect("fit");
    let mut out = vec![0.0; m.components()];
    c.bench_function("dpgmm_predict_proba_40d_k10", |b| {
        b.iter(|| m.predict_proba(black_box(&x[..d]), &mut out))
    });
}

criterion_group!(benches, bench_fit, bench_predict);
criterion_main!(benches);
