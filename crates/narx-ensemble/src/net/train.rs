//! What the two training loops share: the seeded random streams of a fit, the validation
//! split, early stopping, Glorot initialisation, ordered sums of chunk gradients and global
//! gradient-norm clipping.

use crate::error::{NarxError, Result, bad_param};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The ChaCha8 streams of a fit's `seed` (`ChaCha8Rng::seed_from_u64(seed)` with
/// `set_stream(k)`): one stream per purpose, so that, e.g., changing the number of epochs
/// does not change the validation split. Pass a seed drawn from the run's seed namespace
/// (`ormp_core::streams`), e.g. `DomainStreams::seed_for(model index)`.
pub mod streams {
    /// The optional row subsample (`MlpParams::max_rows`).
    pub const SUBSAMPLE: u64 = 0;
    /// The validation split ([`validation_split`](super::validation_split)).
    pub const SPLIT: u64 = 1;
    /// Initial weights.
    pub const INIT: u64 = 2;
    /// The per-epoch shuffles of rows (MLP) or sequences (LSTM), one stream for the run.
    pub const SHUFFLE: u64 = 3;
    /// LSTM dropout masks: stream `DROPOUT | epoch << 28 | window`, `window` numbering the
    /// windows of the training sequences (sequence index times windows per sequence, plus
    /// the window's index in its sequence); one stream per window and epoch, so that the
    /// masks do not depend on which thread draws them.
    pub const DROPOUT: u64 = 1 << 56;
}

/// The generator of stream `stream` of `seed`.
pub(crate) fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// The validation split of a fit: `n` items (MLP rows, LSTM sequences) shuffled by stream
/// [`streams::SPLIT`] of `seed`; the first `round(fraction * n)` of the permutation (at least
/// one when `fraction > 0`) are held out. Returns `(training, validation)` indices, each in
/// increasing order. [`Mlp::fit`](super::Mlp::fit) (after its optional subsample) and
/// [`Lstm::fit`](super::Lstm::fit) split exactly so.
///
/// Errors: `InvalidParam` for a fraction outside `[0, 1)`, `InvalidInput` when nothing is
/// left to train on.
pub fn validation_split(n: usize, fraction: f64, seed: u64) -> Result<(Vec<usize>, Vec<usize>)> {
    split_items(n, fraction, seed, "items")
}

/// [`validation_split`], naming the items (`rows`, `sequences`) in errors.
pub(crate) fn split_items(
    n: usize,
    fraction: f64,
    seed: u64,
    what: &str,
) -> Result<(Vec<usize>, Vec<usize>)> {
    if !(0.0..1.0).contains(&fraction) {
        return Err(bad_param(
            "validation_fraction",
            format!("must be in [0, 1), got {fraction}"),
        ));
    }
    if fraction == 0.0 {
        return Ok(((0..n).collect(), Vec::new()));
    }
    let n_val = ((fraction * n as f64).round() as usize).max(1);
    if n_val >= n {
        return Err(NarxError::InvalidInput(format!(
            "validation_fraction {fraction} of {n} {what} leaves no training {what}; \
             give more {what} or set validation_fraction to 0"
        )));
    }
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut rng(seed, streams::SPLIT));
    let mut val = perm[..n_val].to_vec();
    let mut train = perm[n_val..].to_vec();
    val.sort_unstable();
    train.sort_unstable();
    Ok((train, val))
}

/// Early stopping on the validation loss: remembers the best epoch and its weights.
#[derive(Debug)]
pub(crate) struct EarlyStop {
    patience: usize,
    pub(crate) best: f64,
    pub(crate) best_epoch: usize,
    pub(crate) best_params: Vec<f64>,
}

impl EarlyStop {
    /// Nothing seen yet.
    pub(crate) fn new(patience: usize) -> EarlyStop {
        EarlyStop {
            patience,
            best: f64::INFINITY,
            best_epoch: 0,
            best_params: Vec::new(),
        }
    }

    /// Record epoch `epoch`'s validation loss (finite) at weights `params`; `true` when
    /// `patience` epochs have passed without a new best.
    pub(crate) fn observe(&mut self, epoch: usize, loss: f64, params: &[f64]) -> bool {
        if loss < self.best {
            self.best = loss;
            self.best_epoch = epoch;
            self.best_params.clear();
            self.best_params.extend_from_slice(params);
            false
        } else {
            epoch - self.best_epoch >= self.patience
        }
    }
}

/// Glorot/Xavier uniform: every entry of `out` drawn from `U(-a, a)`,
/// `a = sqrt(6 / (fan_in + fan_out))` (Glorot & Bengio 2010).
pub(crate) fn glorot(rng: &mut ChaCha8Rng, fan_in: usize, fan_out: usize, out: &mut [f64]) {
    let a = (6.0 / (fan_in + fan_out) as f64).sqrt();
    for w in out {
        *w = (2.0 * rng.random::<f64>() - 1.0) * a;
    }
}

/// Sum of per-chunk `(loss, gradient)` parts, added in chunk order (the order of `parts`),
/// so the result does not depend on which thread computed which chunk.
pub(crate) fn sum_parts(parts: Vec<(f64, Vec<f64>)>, n_params: usize) -> (f64, Vec<f64>) {
    let mut loss = 0.0;
    let mut grad = vec![0.0; n_params];
    for (l, g) in parts {
        loss += l;
        for (a, b) in grad.iter_mut().zip(&g) {
            *a += b;
        }
    }
    (loss, grad)
}

/// Scale `g` down to global L2 norm `clip` when it is longer; returns the norm before.
pub(crate) fn clip_global_norm(g: &mut [f64], clip: f64) -> f64 {
    let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm > clip {
        let s = clip / norm;
        g.iter_mut().for_each(|v| *v *= s);
    }
    norm
}

/// `Numerical` error when an epoch's loss is not finite.
pub(crate) fn finite_loss(model: &str, which: &str, epoch: usize, loss: f64) -> Result<()> {
    if loss.is_finite() {
        return Ok(());
    }
    Err(NarxError::Numerical(format!(
        "{model} {which} loss became {loss} in epoch {epoch}; try a smaller learning_rate"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_sizes_and_disjointness() {
        let (t, v) = validation_split(10, 0.25, 3).expect("split");
        assert_eq!((t.len(), v.len()), (7, 3));
        let mut all: Vec<usize> = t.iter().chain(&v).copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert_eq!(validation_split(10, 0.25, 3).expect("split").1, v);
        assert!(validation_split(1, 0.1, 3).is_err());
        assert!(validation_split(5, 1.0, 3).is_err());
        assert_eq!(validation_split(3, 0.0, 3).expect("split").1.len(), 0);
    }

    #[test]
    fn early_stop_waits_patience_epochs() {
        let mut e = EarlyStop::new(2);
        assert!(!e.observe(0, 1.0, &[0.0]));
        assert!(!e.observe(1, 0.5, &[1.0]));
        assert!(!e.observe(2, 0.7, &[2.0]));
        assert!(e.observe(3, 0.6, &[3.0]));
        assert_eq!((e.best_epoch, e.best_params.as_slice()), (1, &[1.0][..]));
    }
}
