//! Training options of the NARX-Net ([`MlpParams`]) and of the LSTM ([`LstmParams`]), with
//! their documented defaults and range checks.

use crate::error::{Result, bad_param};
use serde::{Deserialize, Serialize};

/// Hidden-layer activation of the NARX-Net (the output layer is always linear).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Activation {
    /// Hyperbolic tangent (the default).
    #[default]
    Tanh,
    /// Rectified linear unit `max(0, z)`.
    Relu,
}

/// Options of [`Mlp::fit`](super::Mlp::fit), the feed-forward NARX-Net of Eq. 2.7.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MlpParams {
    /// Widths of the hidden layers, input side first; default `[32, 32]`. Every width must
    /// be at least 1; an empty list gives a linear model (one affine layer).
    pub hidden: Vec<usize>,
    /// Hidden-layer activation; default [`Activation::Tanh`].
    pub activation: Activation,
    /// Most epochs to train; default 200 (at least 1).
    pub epochs: usize,
    /// Rows per mini-batch; default 64 (at least 1; the last batch of an epoch may be
    /// smaller).
    pub batch_size: usize,
    /// Adam step size; default `1e-3` (positive and finite).
    pub learning_rate: f64,
    /// L2 penalty on the weights (not the biases), added to the gradient as
    /// `weight_decay * w` before the Adam step; default 0 (finite, not negative).
    pub weight_decay: f64,
    /// Share of the rows held out (seeded shuffle) to stop early on; default 0.1, in
    /// `[0, 1)`; 0 trains on every row for `epochs` epochs and keeps the last weights.
    pub validation_fraction: f64,
    /// Epochs without a new best validation loss before training stops; default 20 (at
    /// least 1).
    pub patience: usize,
    /// Train on a seeded random subsample of this many rows (without replacement) when the
    /// data has more; default `None` (all rows). At least 2 when given.
    pub max_rows: Option<usize>,
}

impl Default for MlpParams {
    fn default() -> Self {
        MlpParams {
            hidden: vec![32, 32],
            activation: Activation::Tanh,
            epochs: 200,
            batch_size: 64,
            learning_rate: 1e-3,
            weight_decay: 0.0,
            validation_fraction: 0.1,
            patience: 20,
            max_rows: None,
        }
    }
}

impl MlpParams {
    /// `Ok` when every option is in range, else `InvalidParam` naming the first one that is
    /// not.
    pub fn check(&self) -> Result<()> {
        if let Some(k) = self.hidden.iter().position(|&h| h == 0) {
            return Err(bad_param(
                "hidden",
                format!("hidden layer {k} has 0 neurons; every width must be at least 1"),
            ));
        }
        at_least_one("epochs", self.epochs)?;
        at_least_one("batch_size", self.batch_size)?;
        positive_finite("learning_rate", self.learning_rate)?;
        if !(self.weight_decay >= 0.0 && self.weight_decay.is_finite()) {
            return Err(bad_param(
                "weight_decay",
                format!("must be finite and >= 0, got {}", self.weight_decay),
            ));
        }
        fraction("validation_fraction", self.validation_fraction)?;
        at_least_one("patience", self.patience)?;
        match self.max_rows {
            Some(m) if m < 2 => Err(bad_param(
                "max_rows",
                format!("must be at least 2 when given, got {m}"),
            )),
            _ => Ok(()),
        }
    }
}

/// Options of [`Lstm::fit`](super::Lstm::fit), the stacked LSTM of Eq. 2.8.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LstmParams {
    /// Stacked LSTM layers; default 1 (at least 1).
    pub layers: usize,
    /// Cell/hidden size of every layer; default 32 (at least 1).
    pub hidden: usize,
    /// Inverted-dropout rate on the outputs of each layer (between stacked layers and before
    /// the linear head; never on the recurrent state), in training only; default 0, in
    /// `[0, 1)`.
    pub dropout: f64,
    /// Adam step size; default `1e-3` (positive and finite).
    pub learning_rate: f64,
    /// Most epochs to train; default 50 (at least 1).
    pub epochs: usize,
    /// Truncated-BPTT length: sequences are cut into consecutive windows of this many steps
    /// (the last one of a sequence may be shorter); default 100 (at least 1).
    pub window: usize,
    /// Sequences per mini-batch (one window of each per Adam step); default 16 (at least 1).
    pub batch_size: usize,
    /// Share of the *sequences* held out (seeded shuffle) to stop early on; default 0.1, in
    /// `[0, 1)`; 0 keeps the last weights.
    pub validation_fraction: f64,
    /// Epochs without a new best validation loss before training stops; default 10 (at
    /// least 1).
    pub patience: usize,
    /// Largest global L2 norm of a mini-batch gradient: a larger one is scaled down to it;
    /// default 1.0 (positive; `f64::INFINITY` turns clipping off).
    pub gradient_clip: f64,
}

impl Default for LstmParams {
    fn default() -> Self {
        LstmParams {
            layers: 1,
            hidden: 32,
            dropout: 0.0,
            learning_rate: 1e-3,
            epochs: 50,
            window: 100,
            batch_size: 16,
            validation_fraction: 0.1,
            patience: 10,
            gradient_clip: 1.0,
        }
    }
}

impl LstmParams {
    /// `Ok` when every option is in range, else `InvalidParam` naming the first one that is
    /// not.
    pub fn check(&self) -> Result<()> {
        at_least_one("layers", self.layers)?;
        at_least_one("hidden", self.hidden)?;
        fraction("dropout", self.dropout)?;
        positive_finite("learning_rate", self.learning_rate)?;
        at_least_one("epochs", self.epochs)?;
        at_least_one("window", self.window)?;
        at_least_one("batch_size", self.batch_size)?;
        fraction("validation_fraction", self.validation_fraction)?;
        at_least_one("patience", self.patience)?;
        if !(self.gradient_clip > 0.0) {
            return Err(bad_param(
                "gradient_clip",
                format!(
                    "must be > 0 (f64::INFINITY for no clipping), got {}",
                    self.gradient_clip
                ),
            ));
        }
        Ok(())
    }
}

fn at_least_one(field: &str, v: usize) -> Result<()> {
    if v == 0 {
        return Err(bad_param(field, "must be at least 1, got 0"));
    }
    Ok(())
}

fn positive_finite(field: &str, v: f64) -> Result<()> {
    if !(v > 0.0 && v.is_finite()) {
        return Err(bad_param(field, format!("must be finite and > 0, got {v}")));
    }
    Ok(())
}

fn fraction(field: &str, v: f64) -> Result<()> {
    if !(0.0..1.0).contains(&v) {
        return Err(bad_param(field, format!("must be in [0, 1), got {v}")));
    }
    Ok(())
}
