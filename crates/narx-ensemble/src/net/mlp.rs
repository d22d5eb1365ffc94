//! The NARX-Net of Eq. 2.7: a feed-forward network mapping one row of lagged inputs
//! `[u_{k-p+1..k}, a_{k-q..k-1}]` to `a_k`, with its forward pass, exact backpropagation and
//! allocation-free single-row prediction. Training is in `mlp_fit.rs`.
//!
//! Parameters are stored flat, layer by layer, input side first: for a layer with `n_in`
//! inputs and `n_out` outputs, the `n_in x n_out` weight matrix row-major (row `i` holds the
//! weights leaving input `i`) and then the `n_out` biases. Hidden layers apply the
//! [`Activation`]; the last layer (one output) is linear.

use super::kern;
use super::params::Activation;
use super::scale::Standardizer;
use faer::traits::pulp::{Arch, Simd, WithSimd};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Rows per chunk of a mini-batch gradient (and of the validation loss): chunks are
/// computed in parallel and their sums added in chunk order, so a fit gives the same bits
/// with any number of threads.
pub const MLP_CHUNK: usize = 16;

/// Where one layer lives in the flat parameters and in the activation buffer (which holds
/// the outputs of every layer, first to last; the first layer reads the input row).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LayerAt {
    pub(crate) n_in: usize,
    pub(crate) n_out: usize,
    /// Offset of the weight matrix; the biases follow it.
    pub(crate) w: usize,
    /// Offset of the layer's output in the activation buffer (its input, for all but the
    /// first layer, is the `n_in` values before it).
    pub(crate) a_out: usize,
}

impl LayerAt {
    fn b(&self) -> usize {
        self.w + self.n_in * self.n_out
    }
}

/// A trained NARX-Net (Eq. 2.7): z-scored inputs, hidden layers, linear output, z-scored
/// target. Serialises (e.g. to RON) through a checked mirror, so a malformed file is a
/// deserialisation error, never a panic later.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "MlpFile", into = "MlpFile")]
pub struct Mlp {
    pub(crate) sizes: Vec<usize>,
    pub(crate) activation: Activation,
    pub(crate) params: Vec<f64>,
    pub(crate) x_scale: Standardizer,
    pub(crate) y_scale: Standardizer,
    pub(crate) layers: Vec<LayerAt>,
    pub(crate) act_len: usize,
    pub(crate) max_width: usize,
}

/// The stored form of an [`Mlp`].
#[derive(Debug, Clone, Serialize, Deserialize)]
struct MlpFile {
    /// Layer widths `[d, hidden.., 1]`.
    sizes: Vec<usize>,
    activation: Activation,
    /// Flat parameters (see the module documentation).
    params: Vec<f64>,
    x_scale: Standardizer,
    y_scale: Standardizer,
}

impl From<Mlp> for MlpFile {
    fn from(m: Mlp) -> MlpFile {
        MlpFile {
            sizes: m.sizes,
            activation: m.activation,
            params: m.params,
            x_scale: m.x_scale,
            y_scale: m.y_scale,
        }
    }
}

impl TryFrom<MlpFile> for Mlp {
    type Error = String;
    fn try_from(f: MlpFile) -> Result<Mlp, String> {
        if f.sizes.len() < 2 || f.sizes.contains(&0) || f.sizes.last() != Some(&1) {
            return Err(format!(
                "MLP layer sizes {:?}: need [inputs, hidden.., 1], all positive",
                f.sizes
            ));
        }
        let m = Mlp::from_parts(f.sizes, f.activation, f.x_scale, f.y_scale);
        if f.params.len() != m.n_params() {
            return Err(format!(
                "MLP has {} parameters, its layer sizes need {}",
                f.params.len(),
                m.n_params()
            ));
        }
        m.x_scale.validate("MLP x_scale", m.dim())?;
        m.y_scale.validate("MLP y_scale", 1)?;
        Ok(Mlp {
            params: f.params,
            ..m
        })
    }
}

/// Scratch buffers of one prediction or of one chunk of a gradient: standardised inputs,
/// the outputs of every layer, back-propagated deltas and a transposed weight matrix. Create
/// one per thread and reuse it; it grows to the largest model (and chunk) it has seen and
/// then costs no allocation.
#[derive(Debug, Clone, Default)]
pub struct MlpScratch {
    /// `rows x d` inputs.
    x: Vec<f64>,
    /// `rows x act_len` layer outputs.
    acts: Vec<f64>,
    /// `rows x max_width` deltas of the current layer and of the one below.
    d1: Vec<f64>,
    d2: Vec<f64>,
    /// Transpose of one weight matrix.
    wt: Vec<f64>,
    zeros: Vec<f64>,
}

impl MlpScratch {
    /// Empty buffers.
    pub fn new() -> MlpScratch {
        MlpScratch::default()
    }

    /// Room for `rows` rows of `m`, and for a transposed weight matrix when `backward`.
    fn fit_to(&mut self, m: &Mlp, rows: usize, backward: bool) {
        let grow = |v: &mut Vec<f64>, n: usize| {
            if v.len() < n {
                v.resize(n, 0.0);
            }
        };
        grow(&mut self.x, rows * m.dim());
        grow(&mut self.acts, rows * m.act_len);
        grow(&mut self.d1, rows * m.max_width);
        grow(&mut self.d2, rows * m.max_width);
        grow(&mut self.zeros, m.max_width);
        if backward {
            let wt = m.layers.iter().map(|la| la.n_in * la.n_out).max();
            grow(&mut self.wt, wt.unwrap_or(0));
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<MlpScratch> = RefCell::new(MlpScratch::new());
}

impl Mlp {
    /// A network of widths `sizes` (`[d, hidden.., 1]`) with zero parameters.
    pub(crate) fn from_parts(
        sizes: Vec<usize>,
        activation: Activation,
        x_scale: Standardizer,
        y_scale: Standardizer,
    ) -> Mlp {
        let mut layers = Vec::with_capacity(sizes.len() - 1);
        let (mut w, mut a_out) = (0, 0);
        for pair in sizes.windows(2) {
            let (n_in, n_out) = (pair[0], pair[1]);
            layers.push(LayerAt {
                n_in,
                n_out,
                w,
                a_out,
            });
            w += n_in * n_out + n_out;
            a_out += n_out;
        }
        let act_len = a_out;
        let max_width = sizes.iter().copied().max().unwrap_or(1);
        Mlp {
            params: vec![0.0; w],
            sizes,
            activation,
            x_scale,
            y_scale,
            layers,
            act_len,
            max_width,
        }
    }

    /// Inputs per row (`d` of [`Mlp::fit`]).
    pub fn dim(&self) -> usize {
        self.sizes[0]
    }

    /// Layer widths `[d, hidden.., 1]`.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// The hidden-layer activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Number of weights and biases.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// All weights and biases, flat (see the module documentation for the order).
    pub fn params_flat(&self) -> Vec<f64> {
        self.params.clone()
    }

    /// Replace all weights and biases (same order as [`Mlp::params_flat`]). A slice whose
    /// length is not [`Mlp::n_params`] leaves the model unchanged.
    pub fn set_params_flat(&mut self, p: &[f64]) {
        if p.len() == self.params.len() {
            self.params.copy_from_slice(p);
        }
    }

    /// Whether flat index `k` is a weight (not a bias); weight decay applies to weights only.
    pub(crate) fn weight_mask(&self) -> Vec<bool> {
        let mut mask = vec![false; self.params.len()];
        for la in &self.layers {
            mask[la.w..la.b()].iter_mut().for_each(|m| *m = true);
        }
        mask
    }

    /// Predict `a_k` for one row of `dim()` raw inputs (original units). Costs no heap
    /// allocation (a thread-local [`MlpScratch`] is reused); a row of another length gives
    /// NaN.
    pub fn predict(&self, row: &[f64]) -> f64 {
        SCRATCH
            .try_with(|s| match s.try_borrow_mut() {
                Ok(mut s) => self.predict_with(row, &mut s),
                Err(_) => self.predict_with(row, &mut MlpScratch::new()),
            })
            .unwrap_or_else(|_| self.predict_with(row, &mut MlpScratch::new()))
    }

    /// [`Mlp::predict`] with caller-owned scratch buffers.
    pub fn predict_with(&self, row: &[f64], scratch: &mut MlpScratch) -> f64 {
        if row.len() != self.dim() {
            return f64::NAN;
        }
        scratch.fit_to(self, 1, false);
        let d = self.dim();
        self.x_scale.apply(row, &mut scratch.x[..d]);
        let z = Arch::new().dispatch(ForwardOp {
            m: self,
            x: &scratch.x[..d],
            acts: &mut scratch.acts[..self.act_len],
        });
        self.y_scale.invert1(z)
    }

    /// Predictions for the `n` rows of the row-major `x` (`n x dim()`), in parallel; NaNs
    /// when `x.len() != n * dim()`.
    pub fn predict_batch(&self, x: &[f64], n: usize) -> Vec<f64> {
        let d = self.dim();
        if x.len() != n * d {
            return vec![f64::NAN; n];
        }
        x.par_chunks(d)
            .map_init(MlpScratch::new, |s, row| self.predict_with(row, s))
            .collect()
    }

    /// Mean squared error of the standardised target over the `n` rows of the raw `x`
    /// (`n x dim()`) and targets `y`, and its exact gradient with respect to
    /// [`Mlp::params_flat`] by backpropagation. NaN loss and zero gradient for mismatched
    /// lengths or `n = 0`.
    pub fn loss_and_grad(&self, x: &[f64], n: usize, y: &[f64]) -> (f64, Vec<f64>) {
        let d = self.dim();
        if n == 0 || x.len() != n * d || y.len() != n {
            return (f64::NAN, vec![0.0; self.n_params()]);
        }
        let xs = self.x_scale.apply_all(x);
        let ys: Vec<f64> = y.iter().map(|&v| self.y_scale.apply1(v)).collect();
        let idx: Vec<usize> = (0..n).collect();
        let (sse, mut g) = self.sse_and_grad(&xs, &ys, &idx);
        let inv = 1.0 / n as f64;
        g.iter_mut().for_each(|v| *v *= inv);
        (sse * inv, g)
    }

    /// Sum of squared errors over the standardised rows `idx` of `(xs, ys)` and its gradient,
    /// by chunks of [`MLP_CHUNK`] rows in parallel, added in chunk order.
    pub(crate) fn sse_and_grad(&self, xs: &[f64], ys: &[f64], idx: &[usize]) -> (f64, Vec<f64>) {
        let np = self.n_params();
        let parts: Vec<(f64, Vec<f64>)> = idx
            .par_chunks(MLP_CHUNK)
            .map_init(MlpScratch::new, |s, rows| {
                let mut g = vec![0.0; np];
                let sse = self.chunk(xs, ys, rows, Some(&mut g), s);
                (sse, g)
            })
            .collect();
        super::train::sum_parts(parts, np)
    }

    /// Sum of squared errors over the standardised rows `idx` of `(xs, ys)` (no gradient),
    /// chunked exactly as [`Mlp::sse_and_grad`] so that both give the same bits.
    pub(crate) fn sse(&self, xs: &[f64], ys: &[f64], idx: &[usize]) -> f64 {
        let parts: Vec<f64> = idx
            .par_chunks(MLP_CHUNK)
            .map_init(MlpScratch::new, |s, rows| self.chunk(xs, ys, rows, None, s))
            .collect();
        parts.into_iter().fold(0.0, |a, b| a + b)
    }

    /// One chunk: squared errors of rows `rows`, gradient added to `grad` when given.
    fn chunk(
        &self,
        xs: &[f64],
        ys: &[f64],
        rows: &[usize],
        grad: Option<&mut [f64]>,
        s: &mut MlpScratch,
    ) -> f64 {
        s.fit_to(self, rows.len(), grad.is_some());
        Arch::new().dispatch(ChunkOp {
            m: self,
            xs,
            ys,
            rows,
            grad,
            s,
        })
    }
}

struct ForwardOp<'a> {
    m: &'a Mlp,
    x: &'a [f64],
    acts: &'a mut [f64],
}

impl WithSimd for ForwardOp<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> f64 {
        forward(self.m, self.x, self.acts)
    }
}

struct ChunkOp<'a> {
    m: &'a Mlp,
    xs: &'a [f64],
    ys: &'a [f64],
    rows: &'a [usize],
    grad: Option<&'a mut [f64]>,
    s: &'a mut MlpScratch,
}

impl WithSimd for ChunkOp<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> f64 {
        let ChunkOp {
            m,
            xs,
            ys,
            rows,
            grad,
            s,
        } = self;
        let (d, al, mw) = (m.dim(), m.act_len, m.max_width);
        // Gather the chunk's rows first: their (scattered) loads overlap.
        for (ri, &r) in rows.iter().enumerate() {
            s.x[ri * d..(ri + 1) * d].copy_from_slice(&xs[r * d..(r + 1) * d]);
        }
        let mut sse = 0.0;
        for (ri, &r) in rows.iter().enumerate() {
            let x = &s.x[ri * d..(ri + 1) * d];
            let e = forward(m, x, &mut s.acts[ri * al..(ri + 1) * al]) - ys[r];
            sse += e * e;
            s.d1[ri * mw] = 2.0 * e;
        }
        if let Some(g) = grad {
            backward(m, rows.len(), g, s);
        }
        sse
    }
}

/// Forward pass of the standardised row `x`: every layer's output is written to `acts`.
/// Returns the (standardised) output.
#[inline(always)]
fn forward(m: &Mlp, x: &[f64], acts: &mut [f64]) -> f64 {
    let p = &m.params;
    let last = m.layers.len() - 1;
    for (l, la) in m.layers.iter().enumerate() {
        let (head, tail) = acts.split_at_mut(la.a_out);
        let inp = if l == 0 {
            x
        } else {
            &head[la.a_out - la.n_in..]
        };
        let out = &mut tail[..la.n_out];
        let b = la.b();
        kern::affine(out, &p[b..b + la.n_out], inp, &p[la.w..b]);
        if l < last {
            match m.activation {
                Activation::Tanh => kern::tanh_in_place(out),
                Activation::Relu => out
                    .iter_mut()
                    .for_each(|v| *v = if *v < 0.0 { 0.0 } else { *v }),
            }
        }
    }
    acts[m.act_len - 1]
}

/// Backward pass over `rows` rows after [`forward`] of each (inputs in `s.x`, layer outputs
/// in `s.acts`, `dL/doutput` of row `r` in `s.d1[r * max_width]`): adds the gradient of the
/// rows' loss to `grad`, layer by layer from the output, each layer's weight gradient summed
/// over the rows in order.
#[inline(always)]
fn backward(m: &Mlp, rows: usize, grad: &mut [f64], s: &mut MlpScratch) {
    let p = &m.params;
    let (d, al, mw) = (m.dim(), m.act_len, m.max_width);
    let MlpScratch {
        x,
        acts,
        d1,
        d2,
        wt,
        zeros,
    } = s;
    let (mut dz, mut dn) = (&mut d1[..rows * mw], &mut d2[..rows * mw]);
    for (l, la) in m.layers.iter().enumerate().rev() {
        let (n_in, n_out) = (la.n_in, la.n_out);
        // Row r's input to this layer is inp[r * stride..][..n_in].
        let (inp, stride) = if l == 0 {
            (&x[..], d)
        } else {
            (&acts[la.a_out - n_in..], al)
        };
        let (gw, gb) = grad[la.w..la.b() + n_out].split_at_mut(n_in * n_out);
        kern::outer_acc(gw, n_in, n_out, rows, inp, stride, dz, mw);
        kern::rows_acc(gb, rows, dz, mw);
        if l == 0 {
            break;
        }
        kern::transpose(&p[la.w..la.b()], n_in, n_out, wt);
        for r in 0..rows {
            let dnr = &mut dn[r * mw..r * mw + n_in];
            kern::affine(
                dnr,
                &zeros[..n_in],
                &dz[r * mw..r * mw + n_out],
                &wt[..n_in * n_out],
            );
            let a = &inp[r * stride..r * stride + n_in];
            match m.activation {
                Activation::Tanh => {
                    for (o, &a) in dnr.iter_mut().zip(a) {
                        *o *= 1.0 - a * a;
                    }
                }
                Activation::Relu => {
                    for (o, &a) in dnr.iter_mut().zip(a) {
                        *o = if a > 0.0 { *o } else { 0.0 };
                    }
                }
            }
        }
        std::mem::swap(&mut dz, &mut dn);
    }
}
