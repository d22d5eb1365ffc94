//! Criterion benchmarks of the neural regressors at the sizes of the dissertation's ride
//! study (Ch. 2): a [32, 32] NARX-Net on 40 lagged inputs predicting one row and running a
//! 2000-step recursive prediction, a 32-unit LSTM predicting a 2000-step path, and one
//! training epoch of each on a moderate set; and one `NarxModel::step_batch` of 5000
//! Monte Carlo samples for a DENA-Net of the planners' size (Ch. 5: lags `p = q = 5`, a
//! 10-component mixture, [32, 32] tanh networks), trained here on ride-like series.

use criterion::{Criterion, criterion_group, criterion_main};
use narx_ensemble::dpgmm::DpGmmParams;
use narx_ensemble::net::{Lstm, LstmParams, Mlp, MlpParams};
use narx_ensemble::{Dena, DenaOptions, Lags, Learner, NarxModel, Series};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Lags of terrain height and of acceleration in a row (20 + 20 = 40 inputs).
const LAGS: usize = 20;

/// A ride-like series: terrain heights `u` and a damped response `a` to them.
fn series(len: usize, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
    let mut u = Vec::with_capacity(len);
    let mut a = Vec::with_capacity(len);
    let (mut h, mut v, mut p) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..len {
        h = 0.9 * h + 0.1 * (rng.random::<f64>() - 0.5);
        let acc = -40.0 * (p - h) - 6.0 * v;
        v += 0.01 * acc;
        p += 0.01 * v;
        u.push(h);
        a.push(acc.tanh() * 5.0);
    }
    (u, a)
}

/// NARX rows `[u_{k-LAGS+1..k}, a_{k-LAGS..k-1}]` and targets `a_k` of one series.
fn narx_rows(u: &[f64], a: &[f64], x: &mut Vec<f64>, y: &mut Vec<f64>) {
    for k in LAGS..u.len() {
        x.extend_from_slice(&u[k + 1 - LAGS..=k]);
        x.extend_from_slice(&a[k - LAGS..k]);
        y.push(a[k]);
    }
}

fn narx_data(paths: usize, len: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for _ in 0..paths {
        let (u, a) = series(len, &mut rng);
        narx_rows(&u, &a, &mut x, &mut y);
    }
    (x, y)
}

fn bench_mlp(c: &mut Criterion) {
    let (x, y) = narx_data(10, 1000, 1);
    let n = y.len();
    let d = 2 * LAGS;
    let quick = MlpParams {
        epochs: 2,
        ..MlpParams::default()
    };
    let (m, _) = Mlp::fit(&x, n, d, &y, &quick, 1).expect("fit");
    let row = x[..d].to_vec();
    let mut g = c.benchmark_group("mlp");
    g.bench_function("predict_row_d40_h32x32", |b| {
        b.iter(|| black_box(m.predict(black_box(&row))))
    });
    // Recursive prediction: each output becomes the newest acceleration lag of the next row.
    let (u, _) = series(2000 + LAGS, &mut ChaCha8Rng::seed_from_u64(2));
    g.bench_function("recursive_2000_steps_d40_h32x32", |b| {
        let mut r = vec![0.0; d];
        b.iter(|| {
            r[LAGS..].fill(0.0);
            let mut last = 0.0;
            for k in LAGS..LAGS + 2000 {
                r[..LAGS].copy_from_slice(&u[k + 1 - LAGS..=k]);
                r.copy_within(LAGS + 1.., LAGS);
                r[d - 1] = last;
                last = m.predict(&r);
            }
            black_box(last)
        })
    });
    g.sample_size(10);
    let one = MlpParams {
        epochs: 1,
        ..MlpParams::default()
    };
    g.bench_function("train_epoch_9980_rows_d40_h32x32", |b| {
        b.iter(|| black_box(Mlp::fit(&x, n, d, &y, &one, 3).expect("fit")))
    });
    g.finish();
}

fn bench_lstm(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let seqs: Vec<(Vec<f64>, Vec<f64>)> = (0..10).map(|_| series(1500, &mut rng)).collect();
    let quick = LstmParams {
        epochs: 1,
        ..LstmParams::default()
    };
    let (l, _) = Lstm::fit(&seqs, 1, &quick, 1).expect("fit");
    let (u, _) = series(2000, &mut rng);
    let mut g = c.benchmark_group("lstm");
    g.bench_function("predict_2000_steps_h32", |b| {
        b.iter(|| black_box(l.predict(black_box(&u))))
    });
    g.sample_size(10);
    g.bench_function("train_epoch_10x1500_steps_h32", |b| {
        b.iter(|| black_box(Lstm::fit(&seqs, 1, &quick, 2).expect("fit")))
    });
    g.finish();
}

/// A DENA-Net as the Ch. 5 planners use it: lags `p = q = 5` (no lead), a 10-component
/// mixture, [32, 32] tanh networks (a few epochs: the step's cost does not depend on how
/// well they are trained).
fn dena_net() -> NarxModel {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let series: Vec<Series> = (0..8)
        .map(|_| {
            let (u, a) = series(1500, &mut rng);
            Series { u, a }
        })
        .collect();
    let opts = DenaOptions {
        lags: Lags::new(5, 5),
        gmm: DpGmmParams {
            components: 10,
            ..DpGmmParams::default()
        },
        ..DenaOptions::default()
    };
    let net = MlpParams {
        epochs: 5,
        ..MlpParams::default()
    };
    let d = Dena::train(&series, &Learner::Net(net), &opts, 7).expect("dena");
    NarxModel::Dena(Box::new(d))
}

fn bench_step(c: &mut Criterion) {
    const SAMPLES: usize = 5000;
    let model = dena_net();
    // Heights along a path at a different offset per sample, as the planners' samples
    // drive over their own terrain; the windows are warmed up over a few points first.
    let (u, _) = series(4000, &mut ChaCha8Rng::seed_from_u64(6));
    let heights: Vec<Vec<f64>> = (0..64)
        .map(|k| (0..SAMPLES).map(|s| u[(s * 7 + k) % u.len()]).collect())
        .collect();
    let mut w = model.start_windows(&vec![0.0; SAMPLES]).expect("windows");
    let mut out = vec![0.0; SAMPLES];
    for h in &heights[..16] {
        model.step_batch(&mut w, h, &mut out).expect("step");
    }
    let mut g = c.benchmark_group("step_batch");
    let mut k = 0;
    g.bench_function("dena_net_5000_samples_p5_q5_k10_h32x32", |b| {
        b.iter(|| {
            k = (k + 1) % heights.len();
            model
                .step_batch(&mut w, &heights[k], &mut out)
                .expect("step");
            black_box(out[0])
        })
    });
    g.finish();
}

criterion_group!(benches, bench_mlp, bench_lstm, bench_step);
criterion_main!(benches);
