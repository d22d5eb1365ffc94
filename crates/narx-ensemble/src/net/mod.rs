//! Neural-network regressors written for this crate (no ML library): the feed-forward
//! NARX-Net of Eq. 2.7 ([`Mlp`]) and the stacked LSTM baseline of Eq. 2.8 ([`Lstm`]).
//!
//! Both models standardise their inputs and their target (z-scores fitted on the training
//! part and stored in the model), train by mini-batch Adam (Kingma & Ba 2015) on
//! the mean squared error of the standardised target, keep the weights of the epoch with the
//! smallest validation loss (early stopping) and predict in the original units.
//!
//! # Reproducibility
//!
//! A fit is a function of its data, its parameters and its `seed`, down to the last bit,
//! whatever the number of rayon threads: the mini-batch gradient is the sum of gradients of
//! fixed-size chunks ([`MLP_CHUNK`] rows, or one LSTM window), computed in parallel and added
//! in chunk order; every random draw (subsample, validation split, initial weights, shuffles,
//! dropout masks) comes from its own ChaCha8 stream of `seed` ([`streams`]). The inner loops
//! run under faer's runtime SIMD dispatch, reorder no sum and fuse only exactly rounded
//! multiply-adds (`f64::mul_add`), so vector and scalar code give the same bits.
//!
//! # Files
//!
//! - `params.rs`: [`MlpParams`], [`LstmParams`], [`Activation`] and their checks.
//! - `mlp.rs`, `mlp_fit.rs`, `mlp_lanes.rs`: the NARX-Net, its backpropagation, its training
//!   loop and its prediction for several rows at once (vectorised across the rows).
//! - `lstm.rs`, `lstm_bptt.rs`, `lstm_fit.rs`: the LSTM, its backpropagation through time
//!   and its stateful training loop.
//! - `adam.rs`, `scale.rs`, `kern.rs`, `train.rs`: Adam, standardisation, vectorisable
//!   kernels (`exp`, `tanh`, sigmoid, register-blocked matrix-vector products and weight
//!   gradients, dot) and what both training loops share (seeded streams, validation split,
//!   early stopping, ordered sums of chunk gradients, gradient clipping).

mod adam;
pub(crate) mod kern;
mod lstm;
mod lstm_bptt;
mod lstm_fit;
mod mlp;
mod mlp_fit;
mod mlp_lanes;
mod params;
mod scale;
mod train;

pub use lstm::Lstm;
pub use mlp::{MLP_CHUNK, Mlp, MlpScratch};
pub use params::{Activation, LstmParams, MlpParams};
pub use train::{streams, validation_split};

use serde::{Deserialize, Serialize};

/// What a training run did, epoch by epoch.
///
/// Losses are mean squared errors of the *standardised* target (so 1.0 is the loss of
/// predicting the training mean). Index `e` of the vectors is epoch `e` (0-based).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Epochs trained (`train_loss.len()`); fewer than asked when early stopping fired.
    pub epochs_run: usize,
    /// Mean training loss of each epoch: the mean over the epoch's mini-batches, weighted by
    /// their size, of the loss at the weights the batch was computed at (as Keras reports
    /// it), so for an LSTM trained with dropout it is measured with dropout on.
    pub train_loss: Vec<f64>,
    /// Loss on the validation part after each epoch; empty when `validation_fraction` is 0.
    pub validation_loss: Vec<f64>,
    /// The (0-based) epoch whose weights the model keeps: the smallest validation loss (the
    /// first one on ties), or the last epoch when there is no validation part.
    pub best_epoch: usize,
}
