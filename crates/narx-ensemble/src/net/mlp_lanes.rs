//! The NARX-Net's prediction for `L` rows at once ("lanes"), so that a step of many Monte
//! Carlo samples vectorises across the samples ([`crate::NarxModel::step_batch`]).
//!
//! Each lane gets exactly the operations of [`Mlp::predict`], in the same order: the
//! inputs standardised by `(x - mean) / scale`, each layer's output `j` accumulated as
//! `b_j + a_0 w_0j + a_1 w_1j + ...` (the order of `kern::affine`), the activation by
//! `kern::tanh` (or the ReLU select), the output mapped back by `z scale + mean`. The loops
//! over lanes are innermost and never mix lanes, and each multiply-add is fused exactly where
//! `kern::affine`'s is, so every lane's result has the bits of [`Mlp::predict`] on its row
//! (tested).

use super::kern;
use super::mlp::Mlp;
use super::params::Activation;

/// Outputs of a layer accumulated together (each in `L` lanes).
const OUT_BLOCK: usize = 4;

impl Mlp {
    /// Length of the activation scratch of [`Mlp::predict_lanes`] for one lane (multiply
    /// by `L`).
    pub(crate) fn lanes_scratch_len(&self) -> usize {
        self.act_len
    }

    /// Predictions for `L` raw rows `x` (`dim() x L`, lane-minor: entry `j L + l` is input
    /// `j` of row `l`; standardised in place), using `acts` (at least
    /// [`Mlp::lanes_scratch_len`]` x L`) for the layer outputs.
    #[inline(always)]
    pub(crate) fn predict_lanes<const L: usize>(
        &self,
        x: &mut [f64],
        acts: &mut [f64],
    ) -> [f64; L] {
        let d = self.dim();
        let x = &mut x[..d * L];
        let sc = &self.x_scale;
        for ((xj, &m), &s) in x.chunks_exact_mut(L).zip(&sc.mean).zip(&sc.scale) {
            for v in xj.iter_mut() {
                *v = (*v - m) / s;
            }
        }
        let p = &self.params;
        let last = self.layers.len() - 1;
        let acts = &mut acts[..self.act_len * L];
        for (l, la) in self.layers.iter().enumerate() {
            let (head, tail) = acts.split_at_mut(la.a_out * L);
            let inp: &[f64] = if l == 0 {
                x
            } else {
                &head[(la.a_out - la.n_in) * L..]
            };
            let out = &mut tail[..la.n_out * L];
            let b = la.w + la.n_in * la.n_out;
            affine_lanes::<L>(out, &p[b..b + la.n_out], &inp[..la.n_in * L], &p[la.w..b]);
            if l < last {
                match self.activation {
                    Activation::Tanh => kern::tanh_in_place(out),
                    Activation::Relu => out
                        .iter_mut()
                        .for_each(|v| *v = if *v < 0.0 { 0.0 } else { *v }),
                }
            }
        }
        let z = &acts[(self.act_len - 1) * L..];
        std::array::from_fn(|l| self.y_scale.invert1(z[l]))
    }
}

/// `out_j = b_j + Σ_i a_i w_ij` in every lane (`a`: `n_in x L`, `out`: `n_out x L`,
/// lane-minor; `w` row-major `n_in x n_out`), the inputs added in increasing `i`.
#[inline(always)]
fn affine_lanes<const L: usize>(out: &mut [f64], b: &[f64], a: &[f64], w: &[f64]) {
    let n = b.len();
    let mut j0 = 0;
    while j0 + OUT_BLOCK <= n {
        let mut acc = [[0.0f64; L]; OUT_BLOCK];
        for (o, &bj) in acc.iter_mut().zip(&b[j0..j0 + OUT_BLOCK]) {
            *o = [bj; L];
        }
        // (Indexing `w` by `i n` rather than zipping `w.chunks_exact(n)` keeps an integer
        // division by `n` out of every block.)
        for (i, ai) in a.chunks_exact(L).enumerate() {
            let wr = &w[i * n + j0..i * n + j0 + OUT_BLOCK];
            for (o, &wij) in acc.iter_mut().zip(wr) {
                for (ol, &al) in o.iter_mut().zip(ai) {
                    *ol = al.mul_add(wij, *ol);
                }
            }
        }
        let ob = &mut out[j0 * L..(j0 + OUT_BLOCK) * L];
        for (oj, o) in ob.chunks_exact_mut(L).zip(&acc) {
            oj.copy_from_slice(o);
        }
        j0 += OUT_BLOCK;
    }
    for j in j0..n {
        let mut acc = [b[j]; L];
        for (i, ai) in a.chunks_exact(L).enumerate() {
            let wij = w[i * n + j];
            for (ol, &al) in acc.iter_mut().zip(ai) {
                *ol = al.mul_add(wij, *ol);
            }
        }
        out[j * L..(j + 1) * L].copy_from_slice(&acc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::MlpParams;
    use faer::traits::pulp::{Arch, Simd, WithSimd};

    struct Op<'a, const L: usize>(&'a Mlp, &'a mut [f64], &'a mut [f64]);
    impl<const L: usize> WithSimd for Op<'_, L> {
        type Output = [f64; L];
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) -> [f64; L] {
            self.0.predict_lanes::<L>(self.1, self.2)
        }
    }

    /// Blocks of `L` rows of `x` (`d` columns) against one row at a time.
    fn check<const L: usize>(m: &Mlp, x: &[f64], d: usize) {
        for block in x.chunks_exact(d * L).take(5) {
            let mut xt = vec![0.0; d * L];
            for (l, row) in block.chunks_exact(d).enumerate() {
                for (j, &v) in row.iter().enumerate() {
                    xt[j * L + l] = v;
                }
            }
            let mut acts = vec![0.0; m.lanes_scratch_len() * L];
            let got = Arch::new().dispatch(Op::<L>(m, &mut xt, &mut acts));
            for (l, row) in block.chunks_exact(d).enumerate() {
                assert_eq!(got[l].to_bits(), m.predict(row).to_bits(), "L = {L}");
            }
        }
    }

    #[test]
    fn lanes_reproduce_one_row_predictions_bit_for_bit() {
        let d = 7;
        let n = 300;
        let x: Vec<f64> = (0..n * d).map(|i| (i as f64 * 0.37).sin() * 3.0).collect();
        let y: Vec<f64> = (0..n).map(|i| (i as f64 * 0.05).cos()).collect();
        for (activation, hidden) in [
            (Activation::Tanh, vec![9, 6]),
            (Activation::Tanh, vec![32, 32]),
            (Activation::Relu, vec![5]),
        ] {
            let p = MlpParams {
                hidden,
                activation,
                epochs: 3,
                ..MlpParams::default()
            };
            let (m, _) = Mlp::fit(&x, n, d, &y, &p, 2).expect("fit");
            check::<8>(&m, &x, d);
            check::<4>(&m, &x, d);
            check::<1>(&m, &x, d);
        }
    }
}
