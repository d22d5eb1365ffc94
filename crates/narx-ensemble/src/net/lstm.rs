//! The LSTM baseline of Eq. 2.8: stacked LSTM cells over z-scored input steps and a linear
//! head, its parameter layout, sequence prediction and the exact loss gradient over windows.
//! Backpropagation through time is in `lstm_bptt.rs`, training in `lstm_fit.rs`.
//!
//! Eq. 2.8, for every layer, with `v_t = [h_{t-1}, x_t]`:
//! `f_t = sigma(W_f v_t + b_f)`, `i_t = sigma(W_i v_t + b_i)`,
//! `C~_t = tanh(W_C v_t + b_C)`, `C_t = f_t * C_{t-1} + i_t * C~_t`,
//! `o_t = sigma(W_o v_t + b_o)`, `h_t = o_t * tanh(C_t)`; layer `l + 1` reads layer `l`'s
//! `h_t` as its `x_t`, and the head gives `y_t = w . h_t + b` from the top layer.
//!
//! Flat parameters, per layer (input side first) with `H` the hidden size and `m_l` the
//! layer's input size (`m` for the first, `H` above): the `(H + m_l) x 4H` matrix row-major
//! (rows `0..H` multiply `h_{t-1}`, rows `H..H + m_l` multiply `x_t`; columns in gate blocks
//! `[f | i | C~ | o]`), then the `4H` biases in the same blocks; then the head's `H` weights
//! and its bias.

use super::kern;
use super::scale::Standardizer;
use faer::traits::pulp::{Arch, Simd, WithSimd};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Where one LSTM layer lives in the flat parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CellAt {
    /// Input size `m_l`.
    pub(crate) m_in: usize,
    /// Offset of the `(H + m_in) x 4H` matrix; the `4H` biases follow it.
    pub(crate) w: usize,
}

impl CellAt {
    pub(crate) fn b(&self, h: usize) -> usize {
        self.w + (h + self.m_in) * 4 * h
    }
}

/// A trained LSTM (Eq. 2.8): `m` z-scored features per step, `layers` stacked cells of
/// `hidden` units, a linear head, a z-scored target. Serialises through a checked mirror.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LstmFile", into = "LstmFile")]
pub struct Lstm {
    pub(crate) m: usize,
    pub(crate) hidden: usize,
    pub(crate) n_layers: usize,
    pub(crate) params: Vec<f64>,
    pub(crate) x_scale: Standardizer,
    pub(crate) y_scale: Standardizer,
    pub(crate) cells: Vec<CellAt>,
    /// Offset of the head's weights (its bias follows them).
    pub(crate) head: usize,
}

/// The stored form of an [`Lstm`].
#[derive(Debug, Clone, Serialize, Deserialize)]
struct LstmFile {
    features: usize,
    hidden: usize,
    layers: usize,
    /// Flat parameters (see the module documentation).
    params: Vec<f64>,
    x_scale: Standardizer,
    y_scale: Standardizer,
}

impl From<Lstm> for LstmFile {
    fn from(l: Lstm) -> LstmFile {
        LstmFile {
            features: l.m,
            hidden: l.hidden,
            layers: l.n_layers,
            params: l.params,
            x_scale: l.x_scale,
            y_scale: l.y_scale,
        }
    }
}

impl TryFrom<LstmFile> for Lstm {
    type Error = String;
    fn try_from(f: LstmFile) -> Result<Lstm, String> {
        if f.features == 0 || f.hidden == 0 || f.layers == 0 {
            return Err(format!(
                "LSTM with {} features, {} hidden, {} layers: all must be positive",
                f.features, f.hidden, f.layers
            ));
        }
        let l = Lstm::from_parts(f.features, f.hidden, f.layers, f.x_scale, f.y_scale);
        if f.params.len() != l.n_params() {
            return Err(format!(
                "LSTM has {} parameters, its sizes need {}",
                f.params.len(),
                l.n_params()
            ));
        }
        l.x_scale.validate("LSTM x_scale", l.m)?;
        l.y_scale.validate("LSTM y_scale", 1)?;
        Ok(Lstm {
            params: f.params,
            ..l
        })
    }
}

impl Lstm {
    /// A network of the given sizes with zero parameters.
    pub(crate) fn from_parts(
        m: usize,
        hidden: usize,
        n_layers: usize,
        x_scale: Standardizer,
        y_scale: Standardizer,
    ) -> Lstm {
        let mut cells = Vec::with_capacity(n_layers);
        let mut w = 0;
        for l in 0..n_layers {
            let m_in = if l == 0 { m } else { hidden };
            cells.push(CellAt { m_in, w });
            w += (hidden + m_in) * 4 * hidden + 4 * hidden;
        }
        Lstm {
            m,
            hidden,
            n_layers,
            params: vec![0.0; w + hidden + 1],
            x_scale,
            y_scale,
            cells,
            head: w,
        }
    }

    /// Features per step (`m` of [`Lstm::fit`]).
    pub fn features(&self) -> usize {
        self.m
    }

    /// Hidden size of every layer.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// Stacked layers.
    pub fn layers(&self) -> usize {
        self.n_layers
    }

    /// Number of weights and biases.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// All weights and biases, flat (see the module documentation for the order).
    pub fn params_flat(&self) -> Vec<f64> {
        self.params.clone()
    }

    /// Replace all weights and biases (same order as [`Lstm::params_flat`]). A slice whose
    /// length is not [`Lstm::n_params`] leaves the model unchanged.
    pub fn set_params_flat(&mut self, p: &[f64]) {
        if p.len() == self.params.len() {
            self.params.copy_from_slice(p);
        }
    }

    /// Length of the recurrent state `[h_0, C_0, h_1, C_1, ..]` (`2 * layers * hidden`).
    pub(crate) fn state_len(&self) -> usize {
        2 * self.n_layers * self.hidden
    }

    /// Predictions (original units) for every step of one sequence of raw inputs
    /// (`T x features()` row-major), run from the zero state without dropout. Empty when
    /// `inputs.len()` is not a multiple of `features()`.
    pub fn predict(&self, inputs: &[f64]) -> Vec<f64> {
        if inputs.len() % self.m != 0 {
            return Vec::new();
        }
        let xs = self.x_scale.apply_all(inputs);
        let mut out = self.run_std(&xs);
        out.iter_mut().for_each(|v| *v = self.y_scale.invert1(*v));
        out
    }

    /// Standardised predictions for standardised inputs `xs` (`T x m`), from the zero state.
    pub(crate) fn run_std(&self, xs: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(xs.len() / self.m);
        Arch::new().dispatch(SeqOp {
            l: self,
            xs,
            out: &mut out,
        });
        out
    }

    /// Sum of squared errors of the standardised sequence `(xs, ys)` run from the zero state:
    /// the same arithmetic, in the same order, as the loss of a window in
    /// [`Lstm::loss_and_grad`].
    pub(crate) fn sse_std(&self, xs: &[f64], ys: &[f64]) -> f64 {
        let pred = self.run_std(xs);
        let mut sse = 0.0;
        for (p, y) in pred.iter().zip(ys) {
            let e = p - y;
            sse += e * e;
        }
        sse
    }

    /// Mean squared error of the standardised target over every step of the `windows`
    /// (each `(inputs T x features(), targets T)` in original units, run from the zero state,
    /// without dropout) and its exact gradient with respect to [`Lstm::params_flat`] by
    /// backpropagation through time. Windows are computed in parallel and added in order.
    /// NaN loss and zero gradient when a window is malformed or there are no steps.
    pub fn loss_and_grad(&self, windows: &[(Vec<f64>, Vec<f64>)]) -> (f64, Vec<f64>) {
        let np = self.n_params();
        let steps: usize = windows.iter().map(|w| w.1.len()).sum();
        let bad = windows.iter().any(|(x, y)| x.len() != y.len() * self.m);
        if bad || steps == 0 {
            return (f64::NAN, vec![0.0; np]);
        }
        let parts: Vec<(f64, Vec<f64>)> = windows
            .par_iter()
            .map_init(super::lstm_bptt::LstmWork::default, |work, (x, y)| {
                let xs = self.x_scale.apply_all(x);
                let ys: Vec<f64> = y.iter().map(|&v| self.y_scale.apply1(v)).collect();
                let mut g = vec![0.0; np];
                let sse = self.window_pass(&xs, &ys, None, None, &mut g, work, None);
                (sse, g)
            })
            .collect();
        let (sse, mut g) = super::train::sum_parts(parts, np);
        let inv = 1.0 / steps as f64;
        g.iter_mut().for_each(|v| *v *= inv);
        (sse * inv, g)
    }
}

/// One step of Eq. 2.8 for one layer of `hsz` units: `v = [h_{t-1}, x_t]`, `c` holds
/// `C_{t-1}` on entry and `C_t` on exit; writes the activated gates `[f, i, C~, o]` to
/// `gates`, `tanh(C_t)` to `tc` and `h_t` to `h`. `w`, `b` are the layer's matrix and biases.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn cell_step(
    w: &[f64],
    b: &[f64],
    hsz: usize,
    v: &[f64],
    gates: &mut [f64],
    c: &mut [f64],
    tc: &mut [f64],
    h: &mut [f64],
) {
    cell_gates(w, b, hsz, v, gates);
    cell_state(hsz, gates, c, tc, h);
}

/// The activated gates `[f, i, C~, o]` of Eq. 2.8 for `v = [h_{t-1}, x_t]`.
#[inline(always)]
pub(crate) fn cell_gates(w: &[f64], b: &[f64], hsz: usize, v: &[f64], gates: &mut [f64]) {
    let gates = &mut gates[..4 * hsz];
    kern::affine(gates, b, v, w);
    let (fi, go) = gates.split_at_mut(2 * hsz);
    let (g, o) = go.split_at_mut(hsz);
    kern::sigmoid_in_place(fi);
    kern::tanh_in_place(g);
    kern::sigmoid_in_place(o);
}

/// `C_t = f * C_{t-1} + i * C~` (in place in `c`), `tc = tanh(C_t)`, `h = o * tc`.
#[inline(always)]
pub(crate) fn cell_state(hsz: usize, gates: &[f64], c: &mut [f64], tc: &mut [f64], h: &mut [f64]) {
    let (f, i) = (&gates[..hsz], &gates[hsz..2 * hsz]);
    let (g, o) = (&gates[2 * hsz..3 * hsz], &gates[3 * hsz..4 * hsz]);
    let (c, tc, h) = (&mut c[..hsz], &mut tc[..hsz], &mut h[..hsz]);
    for k in 0..hsz {
        c[k] = f[k] * c[k] + i[k] * g[k];
        tc[k] = kern::tanh(c[k]);
        h[k] = o[k] * tc[k];
    }
}

/// The head `y = w . h + b` (fixed-order dot).
#[inline(always)]
pub(crate) fn head(l: &Lstm, h: &[f64]) -> f64 {
    let w = &l.params[l.head..l.head + l.hidden];
    kern::dot(w, h) + l.params[l.head + l.hidden]
}

struct SeqOp<'a> {
    l: &'a Lstm,
    xs: &'a [f64],
    out: &'a mut Vec<f64>,
}

impl WithSimd for SeqOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) {
        let SeqOp { l, xs, out } = self;
        let hsz = l.hidden;
        // Per layer: v = [h_{t-1}, x_t]; gates, C, tanh(C).
        let mut v: Vec<Vec<f64>> = l.cells.iter().map(|c| vec![0.0; hsz + c.m_in]).collect();
        let mut gates = vec![0.0; 4 * hsz];
        let mut c = vec![0.0; l.n_layers * hsz];
        let mut tc = vec![0.0; hsz];
        let p = &l.params;
        let top = l.n_layers - 1;
        for x in xs.chunks_exact(l.m) {
            v[0][hsz..].copy_from_slice(x);
            for (li, cell) in l.cells.iter().enumerate() {
                let b = cell.b(hsz);
                cell_gates(&p[cell.w..b], &p[b..b + 4 * hsz], hsz, &v[li], &mut gates);
                let (vl, above) = v.split_at_mut(li + 1);
                let h = &mut vl[li][..hsz];
                cell_state(hsz, &gates, &mut c[li * hsz..(li + 1) * hsz], &mut tc, h);
                if li < top {
                    above[0][hsz..].copy_from_slice(h);
                }
            }
            out.push(head(l, &v[top][..hsz]));
        }
    }
}
