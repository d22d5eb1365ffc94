//! Training of the LSTM: data checks, validation split by whole sequences, standardisation,
//! Glorot initialisation with forget-gate bias 1, and stateful truncated BPTT with
//! mini-batch Adam, gradient clipping, dropout and early stopping.
//!
//! # Why stateful windows
//!
//! Each training sequence is cut into consecutive windows of `window` steps, and a window
//! starts from the state the previous window of the same sequence ended in (computed with the
//! weights of one Adam step earlier; gradients are detached at the boundary), the first from
//! zero. Prediction runs a whole path from the zero state, so after its first few steps the
//! network always works from a warm state; zero-state windows would instead train every
//! window's first steps on a state prediction never sees, and spend them on a start-up
//! transient as long as the system's memory, in every window rather than once per path.
//! Carrying the state costs no extra computation. The price is the
//! order of updates: a mini-batch holds window `k` of `batch_size` sequences, and their
//! windows `0, 1, 2, ..` are visited in turn (the sequences are reshuffled into batches every
//! epoch), as in Keras' stateful LSTMs.

use super::TrainReport;
use super::adam::Adam;
use super::lstm::Lstm;
use super::lstm_bptt::LstmWork;
use super::params::LstmParams;
use super::scale::Standardizer;
use super::train::{EarlyStop, clip_global_norm, finite_loss, glorot, rng, split_items, streams};
use crate::error::{NarxError, Result};
use rand::seq::SliceRandom;
use rayon::prelude::*;

/// Standardised training data: `(inputs T x m, targets T)` per sequence.
type Seqs = [(Vec<f64>, Vec<f64>)];

impl Lstm {
    /// Train a stacked LSTM (Eq. 2.8) on `sequences`: per path, inputs (`T x m` row-major,
    /// `m` features per step) and targets (`T`).
    ///
    /// In order: the split of whole sequences of
    /// [`validation_split`](super::validation_split); z-scores of every feature and of the
    /// target over all training steps; Glorot-uniform weights, zero biases but 1 for the
    /// forget gate (stream [`streams::INIT`]); then epochs of stateful truncated BPTT (see
    /// the module documentation) with Adam (Kingma & Ba 2015) on the mean squared error of
    /// the standardised target, the mini-batch gradient clipped to global norm
    /// `params.gradient_clip`, inverted dropout on each layer's output when
    /// `params.dropout > 0`. With validation sequences (run whole from the zero state, as
    /// [`Lstm::predict`] does), training stops after `params.patience` epochs without a new
    /// best validation loss and the model keeps the best epoch's weights.
    ///
    /// Errors: `InvalidParam` from [`LstmParams::check`]; `InvalidInput` for no sequences,
    /// `m = 0`, an empty sequence, mismatched lengths, a non-finite value (naming sequence,
    /// step and feature) or too few sequences for the validation split; `Numerical` when a
    /// loss becomes NaN or infinite.
    pub fn fit(
        sequences: &[(Vec<f64>, Vec<f64>)],
        m: usize,
        params: &LstmParams,
        seed: u64,
    ) -> Result<(Lstm, TrainReport)> {
        params.check()?;
        check_sequences(sequences, m)?;
        let n = sequences.len();
        let (tr, va) = split_items(n, params.validation_fraction, seed, "sequences")?;
        let mut xcat = Vec::new();
        let mut ycat = Vec::new();
        for &s in &tr {
            xcat.extend_from_slice(&sequences[s].0);
            ycat.extend_from_slice(&sequences[s].1);
        }
        let all: Vec<usize> = (0..ycat.len()).collect();
        let x_scale = Standardizer::fit(&xcat, m, &all);
        let y_scale = Standardizer::fit(&ycat, 1, &all);
        drop((xcat, ycat));
        let seqs: Vec<(Vec<f64>, Vec<f64>)> = sequences
            .iter()
            .map(|(x, y)| {
                let ys = y.iter().map(|&v| y_scale.apply1(v)).collect();
                (x_scale.apply_all(x), ys)
            })
            .collect();
        let mut l = Lstm::from_parts(m, params.hidden, params.layers, x_scale, y_scale);
        l.init_glorot(seed);
        let report = train(&mut l, &seqs, (&tr, &va), params, seed)?;
        Ok((l, report))
    }

    /// Glorot-uniform matrices (fan-in `H + m_l`, fan-out `4H`) and head, zero biases except
    /// the forget gate's, which start at 1; stream [`streams::INIT`] of `seed`.
    pub(crate) fn init_glorot(&mut self, seed: u64) {
        let mut r = rng(seed, streams::INIT);
        let h = self.hidden;
        for cell in self.cells.clone() {
            let b = cell.b(h);
            glorot(&mut r, h + cell.m_in, 4 * h, &mut self.params[cell.w..b]);
            let bias = &mut self.params[b..b + 4 * h];
            bias.fill(0.0);
            bias[..h].fill(1.0);
        }
        let head = self.head;
        glorot(&mut r, h, 1, &mut self.params[head..head + h]);
        self.params[head + h] = 0.0;
    }
}

/// The epochs of stateful truncated BPTT on the training sequences `tr` of `seqs`, early
/// stopping on the sequences `va`.
fn train(
    l: &mut Lstm,
    seqs: &Seqs,
    (tr, va): (&[usize], &[usize]),
    params: &LstmParams,
    seed: u64,
) -> Result<TrainReport> {
    let mut adam = Adam::new(l.n_params(), params.learning_rate);
    let mut order = tr.to_vec();
    let mut shuffle = rng(seed, streams::SHUFFLE);
    let mut stop = EarlyStop::new(params.patience);
    let train_steps: usize = tr.iter().map(|&s| seqs[s].1.len()).sum();
    let val_steps: usize = va.iter().map(|&s| seqs[s].1.len()).sum();
    let mut report = TrainReport {
        epochs_run: 0,
        train_loss: Vec::new(),
        validation_loss: Vec::new(),
        best_epoch: 0,
    };
    for epoch in 0..params.epochs {
        order.shuffle(&mut shuffle);
        let mut sse_sum = 0.0;
        for group in order.chunks(params.batch_size) {
            sse_sum += train_group(l, seqs, group, &mut adam, params, (seed, epoch));
        }
        let train_loss = sse_sum / train_steps as f64;
        finite_loss("LSTM", "training", epoch, train_loss)?;
        report.train_loss.push(train_loss);
        if !va.is_empty() {
            let parts: Vec<f64> = va
                .par_iter()
                .map(|&s| l.sse_std(&seqs[s].0, &seqs[s].1))
                .collect();
            let val = parts.into_iter().fold(0.0, |a, b| a + b) * (1.0 / val_steps as f64);
            finite_loss("LSTM", "validation", epoch, val)?;
            report.validation_loss.push(val);
            if stop.observe(epoch, val, &l.params) {
                break;
            }
        }
    }
    report.epochs_run = report.train_loss.len();
    if va.is_empty() {
        report.best_epoch = report.epochs_run - 1;
    } else {
        l.params = stop.best_params;
        report.best_epoch = stop.best_epoch;
    }
    Ok(report)
}

/// One batch of sequences through all their windows (one Adam step per window index),
/// carrying each sequence's state; returns the summed squared errors.
fn train_group(
    l: &mut Lstm,
    seqs: &Seqs,
    group: &[usize],
    adam: &mut Adam,
    params: &LstmParams,
    (seed, epoch): (u64, usize),
) -> f64 {
    let (w, m, np) = (params.window, l.m, l.n_params());
    let per_seq = seqs
        .iter()
        .map(|s| s.1.len().div_ceil(w))
        .max()
        .unwrap_or(1);
    let mut states = vec![vec![0.0; l.state_len()]; group.len()];
    let n_win = group
        .iter()
        .map(|&s| seqs[s].1.len().div_ceil(w))
        .max()
        .unwrap_or(0);
    let mut sse_sum = 0.0;
    for k in 0..n_win {
        let members: Vec<usize> = (0..group.len())
            .filter(|&g| seqs[group[g]].1.len() > k * w)
            .collect();
        let net: &Lstm = l;
        let parts: Vec<(f64, Vec<f64>, Vec<f64>)> = members
            .par_iter()
            .map_init(LstmWork::default, |work, &g| {
                let s = group[g];
                let (x, y) = &seqs[s];
                let (t0, t1) = (k * w, ((k + 1) * w).min(y.len()));
                let mut grad = vec![0.0; np];
                let mut fs = vec![0.0; net.state_len()];
                let key = (epoch as u64) << 28 | (s * per_seq + k) as u64;
                let mut drng = (params.dropout > 0.0).then(|| rng(seed, streams::DROPOUT | key));
                let sse = net.window_pass(
                    &x[t0 * m..t1 * m],
                    &y[t0..t1],
                    Some(&states[g]),
                    drng.as_mut().map(|r| (params.dropout, r)),
                    &mut grad,
                    work,
                    Some(&mut fs),
                );
                (sse, grad, fs)
            })
            .collect();
        let steps: usize = members
            .iter()
            .map(|&g| seqs[group[g]].1.len().min((k + 1) * w) - k * w)
            .sum();
        let mut grad = vec![0.0; np];
        for ((sse, g, fs), &gi) in parts.into_iter().zip(&members) {
            sse_sum += sse;
            for (a, b) in grad.iter_mut().zip(&g) {
                *a += b;
            }
            states[gi] = fs;
        }
        let inv = 1.0 / steps as f64;
        grad.iter_mut().for_each(|v| *v *= inv);
        clip_global_norm(&mut grad, params.gradient_clip);
        adam.step(&mut l.params, &grad);
    }
    sse_sum
}

/// Shapes and finiteness of the training sequences.
fn check_sequences(sequences: &Seqs, m: usize) -> Result<()> {
    if sequences.is_empty() {
        return Err(NarxError::InvalidInput(
            "LSTM training needs at least one sequence, got none".into(),
        ));
    }
    if m == 0 {
        return Err(NarxError::InvalidInput(
            "LSTM inputs need at least one feature per step (m = 0)".into(),
        ));
    }
    for (s, (x, y)) in sequences.iter().enumerate() {
        if y.is_empty() {
            return Err(NarxError::InvalidInput(format!(
                "sequence {s} has no steps"
            )));
        }
        if x.len() != y.len() * m {
            return Err(NarxError::InvalidInput(format!(
                "sequence {s}: {} inputs for {} targets and {m} features per step (expected {})",
                x.len(),
                y.len(),
                y.len() * m
            )));
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(NarxError::InvalidInput(format!(
                "sequence {s} step {} feature {} is {} (inputs must be finite)",
                k / m,
                k % m,
                x[k]
            )));
        }
        if let Some(k) = y.iter().position(|v| !v.is_finite()) {
            return Err(NarxError::InvalidInput(format!(
                "sequence {s} target at step {k} is {} (targets must be finite)",
                y[k]
            )));
        }
    }
    Ok(())
}
