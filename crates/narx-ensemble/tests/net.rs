//! Tests of the NARX-Net ([`Mlp`], Eq. 2.7) and LSTM ([`Lstm`], Eq. 2.8) regressors: exact
//! gradients against central differences, fits of known functions and of a dynamic system,
//! falling training loss and early stopping, bit-for-bit determinism across thread counts,
//! RON round trips and errors on bad input.

use narx_ensemble::NarxError;
use narx_ensemble::net::{
    Activation, Lstm, LstmParams, Mlp, MlpParams, MlpScratch, TrainReport, validation_split,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Sequences as `Lstm::fit` takes them: `(inputs T x m, targets T)` per path.
type Seqs = Vec<(Vec<f64>, Vec<f64>)>;

fn uniform(rng: &mut ChaCha8Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n)
        .map(|_| lo + (hi - lo) * rng.random::<f64>())
        .collect()
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let s: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (s / a.len() as f64).sqrt()
}

fn std_dev(a: &[f64]) -> f64 {
    let m = a.iter().sum::<f64>() / a.len() as f64;
    (a.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / a.len() as f64).sqrt()
}

/// Largest `|g - fd| / max(|g|, |fd|, floor)` over the components, with `fd` the central
/// difference of `loss` at step `h`.
fn worst_relative_error(
    p0: &[f64],
    g: &[f64],
    h: f64,
    floor: f64,
    mut loss: impl FnMut(&[f64]) -> f64,
) -> f64 {
    let mut worst = 0.0f64;
    let mut p = p0.to_vec();
    for k in 0..p0.len() {
        p[k] = p0[k] + h;
        let up = loss(&p);
        p[k] = p0[k] - h;
        let down = loss(&p);
        p[k] = p0[k];
        let fd = (up - down) / (2.0 * h);
        let err = (g[k] - fd).abs() / g[k].abs().max(fd.abs()).max(floor);
        worst = worst.max(err);
    }
    worst
}

fn small_mlp(activation: Activation, seed: u64) -> (Mlp, Vec<f64>, Vec<f64>, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // 17 rows: a full chunk of 16 and a chunk of one.
    let (n, d) = (17, 3);
    let x = uniform(&mut rng, n * d, -2.0, 2.0);
    let y = uniform(&mut rng, n, -1.0, 3.0);
    let params = MlpParams {
        hidden: vec![5, 4],
        activation,
        epochs: 1,
        validation_fraction: 0.0,
        ..MlpParams::default()
    };
    let (mut m, _) = Mlp::fit(&x, n, d, &y, &params, seed).expect("fit");
    let p = uniform(&mut rng, m.n_params(), -1.0, 1.0);
    m.set_params_flat(&p);
    (m, x, y, n)
}

#[test]
fn mlp_gradient_matches_central_differences_tanh() {
    let (m, x, y, n) = small_mlp(Activation::Tanh, 11);
    let (loss, g) = m.loss_and_grad(&x, n, &y);
    assert!(loss.is_finite() && g.len() == m.n_params());
    let mut probe = m.clone();
    let err = worst_relative_error(&m.params_flat(), &g, 1e-5, 1e-6, |p| {
        probe.set_params_flat(p);
        probe.loss_and_grad(&x, n, &y).0
    });
    println!(
        "MLP tanh [5, 4]: {} parameters, loss {loss:.4}, worst relative error {err:.2e}",
        m.n_params()
    );
    assert!(err < 1e-7, "worst relative gradient error {err:e}");
}

#[test]
fn mlp_gradient_matches_central_differences_relu() {
    let (m, x, y, n) = small_mlp(Activation::Relu, 12);
    let (loss, g) = m.loss_and_grad(&x, n, &y);
    let mut probe = m.clone();
    // Loss is piecewise quadratic in each parameter: the central difference is exact up to
    // rounding unless a pre-activation crosses 0 within the step (h = 1e-4).
    let err = worst_relative_error(&m.params_flat(), &g, 1e-4, 1e-6, |p| {
        probe.set_params_flat(p);
        probe.loss_and_grad(&x, n, &y).0
    });
    println!("MLP relu [5, 4]: loss {loss:.4}, worst relative error {err:.2e}");
    assert!(err < 1e-6, "worst relative gradient error {err:e}");
}

fn small_lstm(layers: usize, seed: u64) -> (Lstm, Seqs) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = 2;
    let seqs: Seqs = (0..2)
        .map(|_| {
            (
                uniform(&mut rng, 8 * m, -1.5, 1.5),
                uniform(&mut rng, 8, -2.0, 2.0),
            )
        })
        .collect();
    let params = LstmParams {
        layers,
        hidden: 3,
        epochs: 1,
        window: 8,
        validation_fraction: 0.0,
        ..LstmParams::default()
    };
    let (mut l, _) = Lstm::fit(&seqs, m, &params, seed).expect("fit");
    let p = uniform(&mut rng, l.n_params(), -0.8, 0.8);
    l.set_params_flat(&p);
    (l, seqs)
}

fn lstm_gradient_check(layers: usize) {
    let (l, windows) = small_lstm(layers, 20 + layers as u64);
    let (loss, g) = l.loss_and_grad(&windows);
    assert!(loss.is_finite() && g.len() == l.n_params());
    let mut probe = l.clone();
    let err = worst_relative_error(&l.params_flat(), &g, 1e-5, 1e-6, |p| {
        probe.set_params_flat(p);
        probe.loss_and_grad(&windows).0
    });
    println!(
        "LSTM {layers} layer(s), hidden 3, 2 windows of 8 steps: {} parameters, loss {loss:.4}, worst relative error {err:.2e}",
        l.n_params()
    );
    assert!(err < 1e-6, "worst relative gradient error {err:e}");
}

#[test]
fn lstm_gradient_matches_central_differences_one_layer() {
    lstm_gradient_check(1);
}

#[test]
fn lstm_gradient_matches_central_differences_two_layers() {
    lstm_gradient_check(2);
}

/// `n` rows of `y = sin(x1) + x2^2` on `[-2, 2]^2`.
fn smooth_data(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x = uniform(&mut rng, 2 * n, -2.0, 2.0);
    let y = x.chunks(2).map(|r| r[0].sin() + r[1] * r[1]).collect();
    (x, y)
}

#[test]
fn mlp_fits_a_smooth_function() {
    let (x, y) = smooth_data(4000, 1);
    let params = MlpParams {
        hidden: vec![32, 32],
        epochs: 400,
        learning_rate: 3e-3,
        patience: 40,
        ..MlpParams::default()
    };
    let t = std::time::Instant::now();
    let (m, rep) = Mlp::fit(&x, 4000, 2, &y, &params, 5).expect("fit");
    let secs = t.elapsed().as_secs_f64();
    let (xt, yt) = smooth_data(1000, 2);
    let pred = m.predict_batch(&xt, 1000);
    let e = rmse(&pred, &yt);
    println!(
        "sin(x1) + x2^2: test RMSE {e:.4} (std of y {:.3}), {} epochs (best {}), {secs:.1} s",
        std_dev(&yt),
        rep.epochs_run,
        rep.best_epoch
    );
    assert!(e < 0.05, "test RMSE {e}");
}

#[test]
fn mlp_fits_a_linear_function_nearly_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let f = |r: &[f64]| 1.5 * r[0] - 2.0 * r[1] + 0.5 * r[2] + 3.0;
    let x = uniform(&mut rng, 3 * 2000, -1.0, 1.0);
    let y: Vec<f64> = x.chunks(3).map(f).collect();
    let xt = uniform(&mut rng, 3 * 500, -1.0, 1.0);
    let yt: Vec<f64> = xt.chunks(3).map(f).collect();
    // A linear model (no hidden layer) and a small tanh network.
    let linear = MlpParams {
        hidden: vec![],
        epochs: 300,
        learning_rate: 1e-2,
        ..MlpParams::default()
    };
    let (m, _) = Mlp::fit(&x, 2000, 3, &y, &linear, 1).expect("fit");
    let e_lin = rmse(&m.predict_batch(&xt, 500), &yt);
    let tanh = MlpParams {
        hidden: vec![16],
        epochs: 300,
        learning_rate: 3e-3,
        ..MlpParams::default()
    };
    let (m, _) = Mlp::fit(&x, 2000, 3, &y, &tanh, 1).expect("fit");
    let e_tanh = rmse(&m.predict_batch(&xt, 500), &yt);
    println!(
        "linear target (std {:.3}): test RMSE {e_lin:.2e} without hidden layer, {e_tanh:.2e} with [16] tanh",
        std_dev(&yt)
    );
    assert!(e_lin < 1e-6, "linear model RMSE {e_lin}");
    assert!(e_tanh < 0.01, "tanh network RMSE {e_tanh}");
}

/// Sequences of `u_t ~ N(0, 1)` and `y_t = 0.9 y_{t-1} + u_t` (`y_{-1} = 0`).
fn filter_data(n_seq: usize, len: usize, seed: u64) -> Seqs {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n_seq)
        .map(|_| {
            let u: Vec<f64> = (0..len).map(|_| normal(&mut rng)).collect();
            let mut y = Vec::with_capacity(len);
            let mut prev = 0.0;
            for &ut in &u {
                prev = 0.9 * prev + ut;
                y.push(prev);
            }
            (u, y)
        })
        .collect()
}

#[test]
fn lstm_learns_a_first_order_filter_a_memoryless_map_cannot() {
    let train = filter_data(16, 500, 7);
    let params = LstmParams {
        hidden: 16,
        epochs: 60,
        learning_rate: 1e-2,
        window: 50,
        batch_size: 4,
        validation_fraction: 0.125,
        patience: 15,
        ..LstmParams::default()
    };
    let t = std::time::Instant::now();
    let (l, rep) = Lstm::fit(&train, 1, &params, 3).expect("fit");
    let secs = t.elapsed().as_secs_f64();
    let test = filter_data(1, 2000, 99).remove(0);
    let pred = l.predict(&test.0);
    let e = rmse(&pred, &test.1);
    let sd = std_dev(&test.1);
    // Memoryless baseline: a NARX-Net that sees u_t only.
    let (u, y): (Vec<f64>, Vec<f64>) = train
        .iter()
        .flat_map(|(u, y)| u.iter().copied().zip(y.iter().copied()))
        .unzip();
    let mp = MlpParams {
        hidden: vec![16],
        epochs: 50,
        ..MlpParams::default()
    };
    let (mem, _) = Mlp::fit(&u, u.len(), 1, &y, &mp, 3).expect("fit");
    let e_mem = rmse(&mem.predict_batch(&test.0, test.0.len()), &test.1);
    println!(
        "y_t = 0.9 y_(t-1) + u_t: LSTM test RMSE {e:.3}, memoryless MLP on u_t {e_mem:.3}, std of y {sd:.3}; {} epochs (best {}), {secs:.1} s",
        rep.epochs_run, rep.best_epoch
    );
    assert!(e < 0.15 * sd, "LSTM RMSE {e} vs std {sd}");
    assert!(e < 0.2 * e_mem, "LSTM RMSE {e} vs memoryless {e_mem}");
    assert!(e_mem > 0.8 * sd, "memoryless RMSE {e_mem} vs std {sd}");

    // Two layers with dropout between them and before the head still learn it.
    let deep = LstmParams {
        layers: 2,
        dropout: 0.1,
        ..params
    };
    let (l, rep) = Lstm::fit(&train, 1, &deep, 4).expect("fit");
    let e2 = rmse(&l.predict(&test.0), &test.1);
    println!(
        "  2 layers, dropout 0.1: test RMSE {e2:.3}; {} epochs (best {})",
        rep.epochs_run, rep.best_epoch
    );
    assert!(e2 < 0.25 * sd, "2-layer dropout LSTM RMSE {e2} vs std {sd}");
}

/// Index of the first smallest value.
fn argmin(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x < v[best] {
            best = i;
        }
    }
    best
}

fn gather(x: &[f64], y: &[f64], d: usize, rows: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let xs = rows
        .iter()
        .flat_map(|&r| x[r * d..(r + 1) * d].to_vec())
        .collect();
    (xs, rows.iter().map(|&r| y[r]).collect())
}

fn check_early_stopping(rep: &TrainReport, patience: usize, epochs: usize) {
    assert_eq!(rep.epochs_run, rep.train_loss.len());
    assert_eq!(rep.epochs_run, rep.validation_loss.len());
    assert_eq!(rep.best_epoch, argmin(&rep.validation_loss));
    if rep.epochs_run < epochs {
        assert_eq!(rep.epochs_run, rep.best_epoch + patience + 1);
    }
}

#[test]
fn mlp_training_loss_falls_and_early_stopping_keeps_the_best_epoch() {
    // Few noisy rows and a wide network: the validation loss turns up, training stops.
    let mut rng = ChaCha8Rng::seed_from_u64(1008);
    let n = 300;
    let (x, mut y) = smooth_data(n, 8);
    y.iter_mut().for_each(|v| *v += 0.5 * normal(&mut rng));
    let params = MlpParams {
        hidden: vec![64, 64],
        epochs: 1000,
        batch_size: 16,
        learning_rate: 1e-2,
        validation_fraction: 0.3,
        patience: 15,
        ..MlpParams::default()
    };
    let (m, rep) = Mlp::fit(&x, n, 2, &y, &params, 4).expect("fit");
    let first = rep.train_loss[0];
    let last = *rep.train_loss.last().expect("epochs");
    let best = rep.validation_loss[rep.best_epoch];
    println!(
        "noisy MLP: train loss {first:.3} -> {last:.3}, validation best {best:.3} at epoch {} of {}, last {:.3}",
        rep.best_epoch,
        rep.epochs_run,
        rep.validation_loss.last().expect("epochs")
    );
    check_early_stopping(&rep, params.patience, params.epochs);
    assert!(rep.epochs_run < params.epochs, "early stopping never fired");
    assert!(last < 0.5 * first, "train loss {first} -> {last}");
    // The model holds the best epoch's weights: its loss on the validation rows (the split
    // `fit` made) is the reported best, to the bit.
    let (_, val_rows) = validation_split(n, params.validation_fraction, 4).expect("split");
    let (xv, yv) = gather(&x, &y, 2, &val_rows);
    let (val_loss, _) = m.loss_and_grad(&xv, val_rows.len(), &yv);
    assert_eq!(val_loss.to_bits(), best.to_bits(), "{val_loss} vs {best}");

    // A clean smooth target: the training loss falls by orders of magnitude.
    let (x, y) = smooth_data(2000, 9);
    let params = MlpParams {
        epochs: 60,
        learning_rate: 3e-3,
        ..MlpParams::default()
    };
    let (_, rep) = Mlp::fit(&x, 2000, 2, &y, &params, 9).expect("fit");
    let (first, last) = (rep.train_loss[0], *rep.train_loss.last().expect("epochs"));
    println!(
        "smooth MLP: train loss {first:.4} -> {last:.2e} in {} epochs",
        rep.epochs_run
    );
    assert!(last < 0.02 * first, "train loss {first} -> {last}");
}

#[test]
fn lstm_training_loss_falls_and_early_stopping_keeps_the_best_epoch() {
    let mut data = filter_data(10, 300, 12);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for (_, y) in &mut data {
        y.iter_mut().for_each(|v| *v += 0.3 * normal(&mut rng));
    }
    let params = LstmParams {
        hidden: 12,
        epochs: 120,
        learning_rate: 3e-2,
        window: 30,
        batch_size: 4,
        validation_fraction: 0.3,
        patience: 8,
        ..LstmParams::default()
    };
    let (l, rep) = Lstm::fit(&data, 1, &params, 21).expect("fit");
    let first = rep.train_loss[0];
    let last = *rep.train_loss.last().expect("epochs");
    let best = rep.validation_loss[rep.best_epoch];
    println!(
        "LSTM: train loss {first:.3} -> {last:.3}, validation best {best:.4} at epoch {} of {}, last {:.4}",
        rep.best_epoch,
        rep.epochs_run,
        rep.validation_loss.last().expect("epochs")
    );
    check_early_stopping(&rep, params.patience, params.epochs);
    assert!(last < 0.2 * first, "train loss {first} -> {last}");
    // Whole validation sequences from the zero state, as `fit` scores them.
    let (_, val) = validation_split(data.len(), params.validation_fraction, 21).expect("split");
    let windows: Seqs = val.iter().map(|&s| data[s].clone()).collect();
    let (val_loss, _) = l.loss_and_grad(&windows);
    assert_eq!(val_loss.to_bits(), best.to_bits(), "{val_loss} vs {best}");
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn same_seed_same_bits_with_one_or_two_threads() {
    let (x, y) = smooth_data(1500, 30);
    let mp = MlpParams {
        epochs: 5,
        batch_size: 100,
        weight_decay: 1e-4,
        max_rows: Some(1200),
        ..MlpParams::default()
    };
    let fit_mlp = |seed| Mlp::fit(&x, 1500, 2, &y, &mp, seed).expect("fit");
    let (a, ra) = in_pool(1, || fit_mlp(5));
    let (b, rb) = in_pool(2, || fit_mlp(5));
    let (c, _) = in_pool(2, || fit_mlp(5));
    let (other, _) = in_pool(2, || fit_mlp(6));
    assert_eq!(bits(&a.params_flat()), bits(&b.params_flat()));
    assert_eq!(bits(&b.params_flat()), bits(&c.params_flat()));
    assert_eq!(ra, rb);
    assert_ne!(bits(&a.params_flat()), bits(&other.params_flat()));
    let pa = in_pool(1, || a.predict_batch(&x, 1500));
    assert_eq!(bits(&pa), bits(&in_pool(2, || b.predict_batch(&x, 1500))));

    let data = filter_data(9, 130, 31);
    let lp = LstmParams {
        layers: 2,
        hidden: 6,
        dropout: 0.2,
        epochs: 3,
        window: 40,
        batch_size: 3,
        ..LstmParams::default()
    };
    let fit_lstm = |seed| Lstm::fit(&data, 1, &lp, seed).expect("fit");
    let (a, ra) = in_pool(1, || fit_lstm(8));
    let (b, rb) = in_pool(2, || fit_lstm(8));
    let (other, _) = in_pool(2, || fit_lstm(9));
    assert_eq!(bits(&a.params_flat()), bits(&b.params_flat()));
    assert_eq!(ra, rb);
    assert_ne!(bits(&a.params_flat()), bits(&other.params_flat()));
    let windows = &data[..4];
    let ga = in_pool(1, || a.loss_and_grad(windows));
    let gb = in_pool(2, || b.loss_and_grad(windows));
    assert_eq!(ga.0.to_bits(), gb.0.to_bits());
    assert_eq!(bits(&ga.1), bits(&gb.1));
}

#[test]
fn predictions_agree_across_entry_points_and_survive_ron() {
    let (x, y) = smooth_data(500, 40);
    let params = MlpParams {
        hidden: vec![8, 8],
        activation: Activation::Relu,
        epochs: 20,
        ..MlpParams::default()
    };
    let (m, _) = Mlp::fit(&x, 500, 2, &y, &params, 1).expect("fit");
    let batch = m.predict_batch(&x, 500);
    let mut scratch = MlpScratch::new();
    for (r, row) in x.chunks(2).enumerate() {
        assert_eq!(m.predict(row).to_bits(), batch[r].to_bits());
        assert_eq!(
            m.predict_with(row, &mut scratch).to_bits(),
            batch[r].to_bits()
        );
    }
    assert_eq!((m.dim(), m.sizes()), (2, &[2, 8, 8, 1][..]));
    assert_eq!(m.n_params(), 2 * 8 + 8 + 8 * 8 + 8 + 8 + 1);
    assert!(m.predict(&[1.0]).is_nan() && m.predict(&[1.0, f64::NAN]).is_nan());
    let text = ron::to_string(&m).expect("serialise");
    let back: Mlp = ron::from_str(&text).expect("deserialise");
    assert_eq!(bits(&back.predict_batch(&x, 500)), bits(&batch));
    // A file whose weights do not match its layer sizes is refused, not a later panic.
    let mut bad = m.clone();
    bad.set_params_flat(&[0.0; 3]);
    assert_eq!(bits(&bad.params_flat()), bits(&m.params_flat()));
    let cut = text.replacen("sizes:[2,8,8,1]", "sizes:[2,8,9,1]", 1);
    assert_ne!(
        cut,
        text,
        "RON layout changed: {}",
        &text[..80.min(text.len())]
    );
    assert!(ron::from_str::<Mlp>(&cut).is_err());

    let data = filter_data(4, 120, 41);
    let lp = LstmParams {
        layers: 2,
        hidden: 5,
        epochs: 2,
        validation_fraction: 0.0,
        ..LstmParams::default()
    };
    let (l, rep) = Lstm::fit(&data, 1, &lp, 2).expect("fit");
    assert!(rep.validation_loss.is_empty() && rep.best_epoch == 1);
    let pred = l.predict(&data[0].0);
    assert_eq!(pred.len(), 120);
    let text = ron::to_string(&l).expect("serialise");
    let back: Lstm = ron::from_str(&text).expect("deserialise");
    assert_eq!(bits(&back.predict(&data[0].0)), bits(&pred));
    let cut = text.replacen("hidden:5", "hidden:6", 1);
    assert_ne!(cut, text);
    assert!(ron::from_str::<Lstm>(&cut).is_err());
    // Two features per step: an odd-length input is refused with an empty prediction.
    let data2: Seqs = data
        .iter()
        .map(|(u, y)| (u.iter().flat_map(|&v| [v, v * v]).collect(), y.clone()))
        .collect();
    let (l2, _) = Lstm::fit(&data2, 2, &lp, 2).expect("fit");
    assert_eq!((l2.features(), l2.hidden(), l2.layers()), (2, 5, 2));
    assert_eq!(l2.predict(&data2[0].0).len(), 120);
    assert!(l2.predict(&[1.0, 2.0, 3.0]).is_empty());
}

fn invalid_param<T: std::fmt::Debug>(r: narx_ensemble::Result<T>, name: &str) {
    match r {
        Err(NarxError::InvalidParam { field, .. }) => assert_eq!(field, name),
        other => panic!("expected InvalidParam {{ field: {name} }}, got {other:?}"),
    }
}

fn invalid_input<T: std::fmt::Debug>(r: narx_ensemble::Result<T>, needle: &str) {
    match r {
        Err(NarxError::InvalidInput(msg)) => {
            assert!(msg.contains(needle), "message {msg:?} lacks {needle:?}")
        }
        other => panic!("expected InvalidInput ({needle}), got {other:?}"),
    }
}

#[test]
fn bad_mlp_inputs_give_the_right_errors() {
    let (x, y) = smooth_data(20, 50);
    let p = MlpParams {
        epochs: 2,
        ..MlpParams::default()
    };
    let fit = |x: &[f64], n, y: &[f64], p: &MlpParams| Mlp::fit(x, n, 2, y, p, 0);
    invalid_input(fit(&[], 0, &[], &p), "0 rows");
    invalid_input(fit(&x[..39], 20, &y, &p), "x has 39 values");
    invalid_input(fit(&x, 20, &y[..19], &p), "y has 19 values");
    let mut xn = x.clone();
    xn[2 * 2 + 1] = f64::NAN;
    invalid_input(fit(&xn, 20, &y, &p), "x row 2 column 1 is NaN");
    let mut yn = y.clone();
    yn[7] = f64::INFINITY;
    invalid_input(fit(&x, 20, &yn, &p), "y row 7 is inf");
    invalid_input(fit(&x[..2], 1, &y[..1], &p), "leaves no training rows");
    let with = |f: &dyn Fn(&mut MlpParams)| {
        let mut q = p.clone();
        f(&mut q);
        q
    };
    invalid_param(fit(&x, 20, &y, &with(&|q| q.hidden = vec![8, 0])), "hidden");
    invalid_param(
        fit(&x, 20, &y, &with(&|q| q.learning_rate = 0.0)),
        "learning_rate",
    );
    invalid_param(
        fit(&x, 20, &y, &with(&|q| q.learning_rate = f64::NAN)),
        "learning_rate",
    );
    invalid_param(fit(&x, 20, &y, &with(&|q| q.epochs = 0)), "epochs");
    invalid_param(fit(&x, 20, &y, &with(&|q| q.batch_size = 0)), "batch_size");
    invalid_param(
        fit(&x, 20, &y, &with(&|q| q.weight_decay = -1.0)),
        "weight_decay",
    );
    invalid_param(
        fit(&x, 20, &y, &with(&|q| q.validation_fraction = 1.0)),
        "validation_fraction",
    );
    invalid_param(fit(&x, 20, &y, &with(&|q| q.patience = 0)), "patience");
    invalid_param(
        fit(&x, 20, &y, &with(&|q| q.max_rows = Some(1))),
        "max_rows",
    );
    assert!(MlpParams::default().check().is_ok());
    // A step so large that the loss overflows.
    match fit(&x, 20, &y, &with(&|q| q.learning_rate = 1e200)) {
        Err(NarxError::Numerical(msg)) => assert!(msg.contains("loss became"), "{msg}"),
        other => panic!("expected Numerical, got {other:?}"),
    }
    // Model-side misuse gives NaN, not a panic.
    let (m, _) = fit(&x, 20, &y, &p).expect("fit");
    assert!(m.loss_and_grad(&x, 20, &y[..3]).0.is_nan());
    assert!(m.predict_batch(&x[..3], 2).iter().all(|v| v.is_nan()));
}

#[test]
fn bad_lstm_inputs_give_the_right_errors() {
    let data = filter_data(3, 20, 60);
    let p = LstmParams {
        epochs: 1,
        hidden: 4,
        ..LstmParams::default()
    };
    invalid_input(Lstm::fit(&[], 1, &p, 0), "at least one sequence");
    invalid_input(Lstm::fit(&data, 0, &p, 0), "m = 0");
    let mut short = data.clone();
    short[1].0.pop();
    invalid_input(
        Lstm::fit(&short, 1, &p, 0),
        "sequence 1: 19 inputs for 20 targets",
    );
    let mut empty = data.clone();
    empty[2] = (vec![], vec![]);
    invalid_input(Lstm::fit(&empty, 1, &p, 0), "sequence 2 has no steps");
    let mut nan = data.clone();
    nan[1].0[5] = f64::NAN;
    invalid_input(
        Lstm::fit(&nan, 1, &p, 0),
        "sequence 1 step 5 feature 0 is NaN",
    );
    let two: Seqs = data
        .iter()
        .map(|(u, y)| (u.iter().flat_map(|&v| [v, 2.0 * v]).collect(), y.clone()))
        .collect();
    let mut nan2 = two.clone();
    nan2[0].0[2 * 3 + 1] = f64::NEG_INFINITY;
    invalid_input(
        Lstm::fit(&nan2, 2, &p, 0),
        "sequence 0 step 3 feature 1 is -inf",
    );
    let mut nan_y = data.clone();
    nan_y[0].1[4] = f64::NAN;
    invalid_input(
        Lstm::fit(&nan_y, 1, &p, 0),
        "sequence 0 target at step 4 is NaN",
    );
    invalid_input(
        Lstm::fit(&data[..1], 1, &p, 0),
        "leaves no training sequences",
    );
    let with = |f: &dyn Fn(&mut LstmParams)| {
        let mut q = p.clone();
        f(&mut q);
        Lstm::fit(&data, 1, &q, 0)
    };
    invalid_param(with(&|q| q.dropout = 1.0), "dropout");
    invalid_param(with(&|q| q.dropout = -0.1), "dropout");
    invalid_param(with(&|q| q.window = 0), "window");
    invalid_param(with(&|q| q.learning_rate = -1e-3), "learning_rate");
    invalid_param(with(&|q| q.hidden = 0), "hidden");
    invalid_param(with(&|q| q.layers = 0), "layers");
    invalid_param(with(&|q| q.batch_size = 0), "batch_size");
    invalid_param(with(&|q| q.gradient_clip = 0.0), "gradient_clip");
    invalid_param(
        with(&|q| q.validation_fraction = -0.5),
        "validation_fraction",
    );
    assert!(LstmParams::default().check().is_ok());
    let (l, _) = with(&|_| {}).expect("fit");
    assert!(l.loss_and_grad(&[(vec![1.0, 2.0], vec![1.0])]).0.is_nan());
    assert!(l.loss_and_grad(&[]).0.is_nan());
}
