//! Training of the NARX-Net: data checks, optional subsample, validation split,
//! standardisation, Glorot initialisation, mini-batch Adam with early stopping.

use super::TrainReport;
use super::adam::Adam;
use super::mlp::Mlp;
use super::params::MlpParams;
use super::scale::Standardizer;
use super::train::{EarlyStop, finite_loss, glorot, rng, split_items, streams};
use crate::error::{NarxError, Result};
use rand::seq::SliceRandom;

impl Mlp {
    /// Train a NARX-Net (Eq. 2.7) on the `n` rows of the row-major `x` (`n x d`, lagged
    /// inputs) and targets `y` (`n`).
    ///
    /// In order: the optional subsample of `params.max_rows` rows (stream
    /// [`streams::SUBSAMPLE`]); the row split of [`validation_split`](super::validation_split)
    /// on the rows kept; z-scores of every input column and of the target fitted on the
    /// training rows; Glorot-uniform weights and zero biases (stream [`streams::INIT`]); then
    /// epochs of mini-batch Adam (Kingma & Ba 2015) on the mean squared error of the
    /// standardised target, rows reshuffled every epoch (stream [`streams::SHUFFLE`]). With a
    /// validation part, training stops after `params.patience` epochs without a new best
    /// validation loss and the model keeps the best epoch's weights.
    ///
    /// Errors: `InvalidParam` from [`MlpParams::check`]; `InvalidInput` for empty data,
    /// mismatched lengths, a non-finite value (naming its row and column) or too few rows for
    /// the validation split; `Numerical` when a loss becomes NaN or infinite.
    pub fn fit(
        x: &[f64],
        n: usize,
        d: usize,
        y: &[f64],
        params: &MlpParams,
        seed: u64,
    ) -> Result<(Mlp, TrainReport)> {
        params.check()?;
        check_data(x, n, d, y)?;
        let rows = subsample(n, params.max_rows, seed);
        let (tr, va) = split_items(rows.len(), params.validation_fraction, seed, "rows")?;
        let tr: Vec<usize> = tr.iter().map(|&i| rows[i]).collect();
        let va: Vec<usize> = va.iter().map(|&i| rows[i]).collect();
        let x_scale = Standardizer::fit(x, d, &tr);
        let y_scale = Standardizer::fit(y, 1, &tr);
        let gather = |idx: &[usize]| {
            let mut xs = vec![0.0; idx.len() * d];
            for (o, &r) in xs.chunks_exact_mut(d).zip(idx) {
                x_scale.apply(&x[r * d..(r + 1) * d], o);
            }
            let ys: Vec<f64> = idx.iter().map(|&r| y_scale.apply1(y[r])).collect();
            (xs, ys)
        };
        let (xt, yt) = gather(&tr);
        let (xv, yv) = gather(&va);
        let mut sizes = Vec::with_capacity(params.hidden.len() + 2);
        sizes.push(d);
        sizes.extend_from_slice(&params.hidden);
        sizes.push(1);
        let mut m = Mlp::from_parts(sizes, params.activation, x_scale, y_scale);
        m.init_glorot(seed);
        let report = train(&mut m, (&xt, &yt), (&xv, &yv), params, seed)?;
        Ok((m, report))
    }

    /// Glorot-uniform weights, zero biases, from stream [`streams::INIT`] of `seed`.
    pub(crate) fn init_glorot(&mut self, seed: u64) {
        let mut r = rng(seed, streams::INIT);
        for la in self.layers.clone() {
            let nw = la.n_in * la.n_out;
            glorot(&mut r, la.n_in, la.n_out, &mut self.params[la.w..la.w + nw]);
            self.params[la.w + nw..la.w + nw + la.n_out].fill(0.0);
        }
    }
}

/// The epochs of mini-batch Adam on standardised training rows `(xt, yt)`, early stopping on
/// `(xv, yv)` when it is not empty.
fn train(
    m: &mut Mlp,
    (xt, yt): (&[f64], &[f64]),
    (xv, yv): (&[f64], &[f64]),
    params: &MlpParams,
    seed: u64,
) -> Result<TrainReport> {
    let (nt, nv) = (yt.len(), yv.len());
    let mut adam = Adam::new(m.n_params(), params.learning_rate);
    let decay = (params.weight_decay > 0.0).then(|| m.weight_mask());
    let mut order: Vec<usize> = (0..nt).collect();
    let val_idx: Vec<usize> = (0..nv).collect();
    let mut shuffle = rng(seed, streams::SHUFFLE);
    let mut stop = EarlyStop::new(params.patience);
    let mut report = TrainReport {
        epochs_run: 0,
        train_loss: Vec::new(),
        validation_loss: Vec::new(),
        best_epoch: 0,
    };
    for epoch in 0..params.epochs {
        order.shuffle(&mut shuffle);
        let mut sse_sum = 0.0;
        for batch in order.chunks(params.batch_size) {
            let (sse, mut g) = m.sse_and_grad(xt, yt, batch);
            sse_sum += sse;
            let inv = 1.0 / batch.len() as f64;
            g.iter_mut().for_each(|v| *v *= inv);
            if let Some(mask) = &decay {
                for ((g, &w), &is_w) in g.iter_mut().zip(&m.params).zip(mask) {
                    if is_w {
                        *g += params.weight_decay * w;
                    }
                }
            }
            adam.step(&mut m.params, &g);
        }
        let train_loss = sse_sum / nt as f64;
        finite_loss("MLP", "training", epoch, train_loss)?;
        report.train_loss.push(train_loss);
        if nv > 0 {
            let val = m.sse(xv, yv, &val_idx) * (1.0 / nv as f64);
            finite_loss("MLP", "validation", epoch, val)?;
            report.validation_loss.push(val);
            if stop.observe(epoch, val, &m.params) {
                break;
            }
        }
    }
    report.epochs_run = report.train_loss.len();
    if nv > 0 {
        m.params = stop.best_params;
        report.best_epoch = stop.best_epoch;
    } else {
        report.best_epoch = report.epochs_run - 1;
    }
    Ok(report)
}

/// The rows trained on: all, or a seeded subsample of `max_rows` of them (increasing order).
fn subsample(n: usize, max_rows: Option<usize>, seed: u64) -> Vec<usize> {
    match max_rows {
        Some(k) if k < n => {
            let mut r = rng(seed, streams::SUBSAMPLE);
            let mut rows = rand::seq::index::sample(&mut r, n, k).into_vec();
            rows.sort_unstable();
            rows
        }
        _ => (0..n).collect(),
    }
}

/// Lengths and finiteness of the training data.
fn check_data(x: &[f64], n: usize, d: usize, y: &[f64]) -> Result<()> {
    if n == 0 || d == 0 {
        return Err(NarxError::InvalidInput(format!(
            "MLP training data has {n} rows and {d} columns; need at least one of each"
        )));
    }
    if x.len() != n * d {
        return Err(NarxError::InvalidInput(format!(
            "x has {} values, expected n * d = {n} * {d} = {}",
            x.len(),
            n * d
        )));
    }
    if y.len() != n {
        return Err(NarxError::InvalidInput(format!(
            "y has {} values, expected one per row ({n})",
            y.len()
        )));
    }
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(NarxError::InvalidInput(format!(
            "x row {} column {} is {} (inputs must be finite)",
            k / d,
            k % d,
            x[k]
        )));
    }
    if let Some(k) = y.iter().position(|v| !v.is_finite()) {
        return Err(NarxError::InvalidInput(format!(
            "y row {k} is {} (targets must be finite)",
            y[k]
        )));
    }
    Ok(())
}
