//! Backpropagation through time for the LSTM of Eq. 2.8 over one window: a forward pass
//! that keeps every layer's gates and states, optional inverted-dropout masks on each
//! layer's output, and the exact backward pass (the gradient of the window's initial state
//! is dropped: truncated BPTT detaches at window boundaries).

use super::kern;
use super::lstm::{Lstm, cell_step, head};
use faer::traits::pulp::{Arch, Simd, WithSimd};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// What one layer keeps over a window of `T` steps.
#[derive(Debug, Clone, Default)]
struct LayerTape {
    /// `T x (H + m_l)`: `[h_{t-1}, x_t]`.
    v: Vec<f64>,
    /// `T x 4H`: activated gates `[f, i, C~, o]`.
    gates: Vec<f64>,
    /// `(T + 1) x H`: `C_{-1}` (initial) then `C_0 .. C_{T-1}`.
    c: Vec<f64>,
    /// `T x H`: `tanh(C_t)`.
    tc: Vec<f64>,
    /// `T x H`: `h_t`.
    h: Vec<f64>,
    /// `T x H`: the layer's output to the next layer or head, `h_t * mask_t`.
    out: Vec<f64>,
    /// `T x H`: inverted-dropout masks (0 or `1 / (1 - p)`); empty without dropout.
    mask: Vec<f64>,
}

/// Reusable buffers of a window's forward and backward passes (one per thread).
#[derive(Debug, Clone, Default)]
pub(crate) struct LstmWork {
    tape: Vec<LayerTape>,
    yhat: Vec<f64>,
    /// `T x H` gradients with respect to the current layer's output, then the layer below's.
    da: Vec<f64>,
    db: Vec<f64>,
    /// `T x 4H`: gradients with respect to the gate pre-activations, `[f | i | C~ | o]`.
    dzs: Vec<f64>,
    /// `4H x nv`: the transpose of the rows of the layer's matrix that gradients flow back
    /// through (`h_{t-1}`, and `x_t` above the first layer).
    wt: Vec<f64>,
    /// `nv`: gradient with respect to `v_t = [h_{t-1}, x_t]`; its first `H` entries carry
    /// `dL/dh_{t-1}` to the previous step.
    dv: Vec<f64>,
    zeros: Vec<f64>,
    dc: Vec<f64>,
}

fn fit_len(v: &mut Vec<f64>, n: usize) {
    v.clear();
    v.resize(n, 0.0);
}

impl LstmWork {
    fn prepare(&mut self, l: &Lstm, t: usize, dropout: bool) {
        let h = l.hidden;
        self.tape.resize_with(l.n_layers, LayerTape::default);
        for (tape, cell) in self.tape.iter_mut().zip(&l.cells) {
            fit_len(&mut tape.v, t * (h + cell.m_in));
            fit_len(&mut tape.gates, t * 4 * h);
            fit_len(&mut tape.c, (t + 1) * h);
            fit_len(&mut tape.tc, t * h);
            fit_len(&mut tape.h, t * h);
            fit_len(&mut tape.out, t * h);
            fit_len(&mut tape.mask, if dropout { t * h } else { 0 });
        }
        fit_len(&mut self.yhat, t);
        fit_len(&mut self.da, t * h);
        fit_len(&mut self.db, t * h);
        fit_len(&mut self.dzs, t * 4 * h);
        fit_len(&mut self.wt, 4 * h * 2 * h);
        fit_len(&mut self.dv, 2 * h);
        fit_len(&mut self.zeros, 2 * h);
        fit_len(&mut self.dc, h);
    }
}

impl Lstm {
    /// Forward and backward pass over one standardised window `(xs T x m, ys T)`: returns
    /// the window's sum of squared errors and adds its gradient to `grad`.
    ///
    /// `init` is the initial state `[h_0, C_0, h_1, C_1, ..]` (zero when `None`; its
    /// gradient is not propagated). `dropout = Some((p, rng))` draws inverted-dropout masks
    /// on every layer's output from `rng` (layer by layer, step by step, unit by unit).
    /// `final_state`, when given, receives the state after the last step.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn window_pass(
        &self,
        xs: &[f64],
        ys: &[f64],
        init: Option<&[f64]>,
        dropout: Option<(f64, &mut ChaCha8Rng)>,
        grad: &mut [f64],
        work: &mut LstmWork,
        final_state: Option<&mut [f64]>,
    ) -> f64 {
        let t = ys.len();
        work.prepare(self, t, dropout.is_some());
        if let Some((p, rng)) = dropout {
            let keep = 1.0 / (1.0 - p);
            for tape in &mut work.tape {
                for mk in &mut tape.mask {
                    *mk = if rng.random::<f64>() < p { 0.0 } else { keep };
                }
            }
        }
        Arch::new().dispatch(WindowOp {
            l: self,
            xs,
            ys,
            init,
            grad,
            work,
            final_state,
        })
    }
}

struct WindowOp<'a> {
    l: &'a Lstm,
    xs: &'a [f64],
    ys: &'a [f64],
    init: Option<&'a [f64]>,
    grad: &'a mut [f64],
    work: &'a mut LstmWork,
    final_state: Option<&'a mut [f64]>,
}

impl WithSimd for WindowOp<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> f64 {
        let WindowOp {
            l,
            xs,
            ys,
            init,
            grad,
            work,
            final_state,
        } = self;
        forward(l, xs, init, work);
        if let Some(fs) = final_state {
            let (h, t) = (l.hidden, ys.len());
            for (k, tape) in work.tape.iter().enumerate() {
                let s = &mut fs[2 * k * h..2 * (k + 1) * h];
                s[..h].copy_from_slice(&tape.h[(t - 1) * h..t * h]);
                s[h..].copy_from_slice(&tape.c[t * h..(t + 1) * h]);
            }
        }
        let mut sse = 0.0;
        for (yh, &y) in work.yhat.iter_mut().zip(ys) {
            let e = *yh - y;
            sse += e * e;
            // From here on, yhat holds dL/dyhat.
            *yh = 2.0 * e;
        }
        backward(l, grad, work);
        sse
    }
}

/// Forward over the window, layer by layer, keeping the tape; `work.yhat` gets the head's
/// outputs. Step for step the same arithmetic as `Lstm::run_std`.
#[inline(always)]
fn forward(l: &Lstm, xs: &[f64], init: Option<&[f64]>, work: &mut LstmWork) {
    let h = l.hidden;
    let t_len = work.yhat.len();
    let p = &l.params;
    for li in 0..l.n_layers {
        let cell = l.cells[li];
        let (below, this) = work.tape.split_at_mut(li);
        let tape = &mut this[0];
        let vw = h + cell.m_in;
        let b = cell.b(h);
        let (w, bias) = (&p[cell.w..b], &p[b..b + 4 * h]);
        if let Some(s) = init {
            tape.c[..h].copy_from_slice(&s[(2 * li + 1) * h..(2 * li + 2) * h]);
        }
        for t in 0..t_len {
            let v = &mut tape.v[t * vw..(t + 1) * vw];
            if t > 0 {
                v[..h].copy_from_slice(&tape.h[(t - 1) * h..t * h]);
            } else if let Some(s) = init {
                v[..h].copy_from_slice(&s[2 * li * h..(2 * li + 1) * h]);
            }
            match below.last() {
                None => v[h..].copy_from_slice(&xs[t * cell.m_in..(t + 1) * cell.m_in]),
                Some(lower) => v[h..].copy_from_slice(&lower.out[t * h..(t + 1) * h]),
            }
            let (c_prev, c_next) = tape.c.split_at_mut((t + 1) * h);
            let c = &mut c_next[..h];
            c.copy_from_slice(&c_prev[t * h..]);
            cell_step(
                w,
                bias,
                h,
                v,
                &mut tape.gates[t * 4 * h..(t + 1) * 4 * h],
                c,
                &mut tape.tc[t * h..(t + 1) * h],
                &mut tape.h[t * h..(t + 1) * h],
            );
            let hs = &tape.h[t * h..(t + 1) * h];
            let out = &mut tape.out[t * h..(t + 1) * h];
            if tape.mask.is_empty() {
                out.copy_from_slice(hs);
            } else {
                for ((o, &hv), &mk) in out.iter_mut().zip(hs).zip(&tape.mask[t * h..]) {
                    *o = hv * mk;
                }
            }
        }
    }
    let top = &work.tape[l.n_layers - 1];
    for (t, yh) in work.yhat.iter_mut().enumerate() {
        *yh = head(l, &top.out[t * h..(t + 1) * h]);
    }
}

/// Backward over the window after [`forward`], with `work.yhat` holding `dL/dyhat`: the
/// head, then every layer from the top, each through time from the last step.
#[inline(always)]
fn backward(l: &Lstm, grad: &mut [f64], work: &mut LstmWork) {
    let h = l.hidden;
    let t_len = work.yhat.len();
    let p = &l.params;
    let wh = &p[l.head..l.head + h];
    {
        let top = &work.tape[l.n_layers - 1];
        let (gw, gb) = grad[l.head..l.head + h + 1].split_at_mut(h);
        for (t, &dy) in work.yhat.iter().enumerate() {
            kern::axpy(gw, dy, &top.out[t * h..(t + 1) * h]);
            gb[0] += dy;
            let da = &mut work.da[t * h..(t + 1) * h];
            for (d, &w) in da.iter_mut().zip(wh) {
                *d = dy * w;
            }
        }
    }
    for li in (0..l.n_layers).rev() {
        let cell = l.cells[li];
        let tape = &work.tape[li];
        let vw = h + cell.m_in;
        let nv = if li > 0 { vw } else { h };
        let b = cell.b(h);
        let w = &p[cell.w..b];
        kern::transpose(w, nv, 4 * h, &mut work.wt);
        // d/d(out) -> d/d(h) through this layer's dropout mask.
        if !tape.mask.is_empty() {
            for (d, &mk) in work.da.iter_mut().zip(&tape.mask) {
                *d *= mk;
            }
        }
        let (dv, dc) = (&mut work.dv[..nv], &mut work.dc[..h]);
        dv.fill(0.0);
        dc.fill(0.0);
        for t in (0..t_len).rev() {
            let g = &tape.gates[t * 4 * h..(t + 1) * 4 * h];
            let (gf, gi, gg, go) = (&g[..h], &g[h..2 * h], &g[2 * h..3 * h], &g[3 * h..]);
            let tc = &tape.tc[t * h..(t + 1) * h];
            let c_prev = &tape.c[t * h..(t + 1) * h];
            let da = &work.da[t * h..(t + 1) * h];
            let dz = &mut work.dzs[t * 4 * h..(t + 1) * 4 * h];
            let (zf, rest) = dz.split_at_mut(h);
            let (zi, rest) = rest.split_at_mut(h);
            let (zg, zo) = rest.split_at_mut(h);
            let dh = &dv[..h];
            for k in 0..h {
                let dhk = da[k] + dh[k];
                let dck = dc[k] + dhk * go[k] * (1.0 - tc[k] * tc[k]);
                zo[k] = dhk * tc[k] * go[k] * (1.0 - go[k]);
                zf[k] = dck * c_prev[k] * gf[k] * (1.0 - gf[k]);
                zi[k] = dck * gg[k] * gi[k] * (1.0 - gi[k]);
                zg[k] = dck * gi[k] * (1.0 - gg[k] * gg[k]);
                dc[k] = dck * gf[k];
            }
            // dv = W[..nv, ..] dz: dL/dh_{t-1}, and dL/dx_t above the first layer.
            kern::affine(dv, &work.zeros[..nv], dz, &work.wt[..4 * h * nv]);
            if li > 0 {
                work.db[t * h..(t + 1) * h].copy_from_slice(&dv[h..]);
            }
        }
        let (gw, gb) = grad[cell.w..b + 4 * h].split_at_mut(vw * 4 * h);
        kern::outer_acc(gw, vw, 4 * h, t_len, &tape.v, vw, &work.dzs, 4 * h);
        kern::rows_acc(gb, t_len, &work.dzs, 4 * h);
        std::mem::swap(&mut work.da, &mut work.db);
    }
}
