//! Vectorisable inner loops of the networks: `axpy`, a register-blocked affine map
//! (`b + W^T a`), the weight gradient of a layer over several rows, a transpose, a
//! fixed-order dot product, and branch-free `exp`, `tanh` and logistic sigmoid.
//!
//! Everything here is `#[inline(always)]` so that, called from inside a `pulp` dispatch
//! (faer's runtime SIMD dispatcher: an `Op` struct whose `WithSimd::with_simd` is
//! `#[inline(always)]` too, run by `Arch::new().dispatch(op)`), it is compiled with the
//! machine's vector instructions. No routine uses a fused multiply-add or reorders a sum:
//! each output of the element-wise and blocked loops gets its additions in source order
//! whatever the vector width, and [`dot`] adds in [`LANES`] interleaved partial sums
//! combined in a fixed order, so scalar, SSE2 and AVX code agree bit for bit.

/// Partial sums of [`dot`].
pub(crate) const LANES: usize = 8;

/// `y += a * x` over the common length.
#[inline(always)]
pub(crate) fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Columns of [`affine`] kept in registers at a time.
const BLOCK: usize = 32;

/// `out = b + sum_i a[i] * w[i, ..]` with `w` row-major `a.len() x out.len()`: a
/// matrix-vector product whose outputs are accumulated [`BLOCK`] at a time in registers
/// (the additions into each output are those of repeated [`axpy`], in the same order).
#[inline(always)]
pub(crate) fn affine(out: &mut [f64], b: &[f64], a: &[f64], w: &[f64]) {
    let n = out.len();
    let b = &b[..n];
    let w = &w[..a.len() * n];
    let mut j0 = 0;
    while j0 + BLOCK <= n {
        let mut acc = [0.0f64; BLOCK];
        acc.copy_from_slice(&b[j0..j0 + BLOCK]);
        for (&ai, row) in a.iter().zip(w.chunks_exact(n)) {
            let wr = &row[j0..j0 + BLOCK];
            for k in 0..BLOCK {
                acc[k] += ai * wr[k];
            }
        }
        out[j0..j0 + BLOCK].copy_from_slice(&acc);
        j0 += BLOCK;
    }
    if j0 < n {
        let o = &mut out[j0..];
        o.copy_from_slice(&b[j0..]);
        for (&ai, row) in a.iter().zip(w.chunks_exact(n)) {
            axpy(o, ai, &row[j0..]);
        }
    }
}

/// `g[i, j] += sum_r a[r * sa + i] * d[r * sd + j]` for `i < n_in`, `j < n_out`, `r < rows`
/// (`g` row-major `n_in x n_out`): the weight gradient of a layer over several rows (or time
/// steps), [`BLOCK`] columns of `g` at a time held in registers while the rows are added in
/// increasing order.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn outer_acc(
    g: &mut [f64],
    n_in: usize,
    n_out: usize,
    rows: usize,
    a: &[f64],
    sa: usize,
    d: &[f64],
    sd: usize,
) {
    for (i, gi) in g[..n_in * n_out].chunks_exact_mut(n_out).enumerate() {
        let mut j0 = 0;
        while j0 + BLOCK <= n_out {
            let mut acc = [0.0f64; BLOCK];
            acc.copy_from_slice(&gi[j0..j0 + BLOCK]);
            for r in 0..rows {
                let ar = a[r * sa + i];
                let dr = &d[r * sd + j0..r * sd + j0 + BLOCK];
                for k in 0..BLOCK {
                    acc[k] += ar * dr[k];
                }
            }
            gi[j0..j0 + BLOCK].copy_from_slice(&acc);
            j0 += BLOCK;
        }
        if j0 < n_out {
            let tail = &mut gi[j0..];
            for r in 0..rows {
                let ar = a[r * sa + i];
                axpy(tail, ar, &d[r * sd + j0..r * sd + n_out]);
            }
        }
    }
}

/// `g[j] += sum_r d[r * sd + j]` for `j < g.len()`, rows in increasing order.
#[inline(always)]
pub(crate) fn rows_acc(g: &mut [f64], rows: usize, d: &[f64], sd: usize) {
    let n = g.len();
    for r in 0..rows {
        for (gj, &v) in g.iter_mut().zip(&d[r * sd..r * sd + n]) {
            *gj += v;
        }
    }
}

/// `wt[j * n_rows + r] = w[r * n_cols + j]` for `r < n_rows`, `j < n_cols`: the transpose of
/// the first `n_rows` rows of the row-major `w`.
#[inline(always)]
pub(crate) fn transpose(w: &[f64], n_rows: usize, n_cols: usize, wt: &mut [f64]) {
    for (r, row) in w[..n_rows * n_cols].chunks_exact(n_cols).enumerate() {
        for (j, &v) in row.iter().enumerate() {
            wt[j * n_rows + r] = v;
        }
    }
}

/// `sum a[i] * b[i]` over the common length, in [`LANES`] interleaved partial sums added in
/// a fixed order (vectorisable, deterministic).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; LANES];
    let mut ca = a.chunks_exact(LANES);
    let mut cb = b.chunks_exact(LANES);
    for (xa, xb) in (&mut ca).zip(&mut cb) {
        for k in 0..LANES {
            acc[k] += xa[k] * xb[k];
        }
    }
    for (k, (&x, &y)) in ca.remainder().iter().zip(cb.remainder()).enumerate() {
        acc[k] += x * y;
    }
    // Lanes k and k + 4 first (one vector addition), then a fixed horizontal sum.
    let s = [
        acc[0] + acc[4],
        acc[1] + acc[5],
        acc[2] + acc[6],
        acc[3] + acc[7],
    ];
    (s[0] + s[2]) + (s[1] + s[3])
}

/// `exp(x)` without branches, accurate to a few units in the last place on `[-708, 709]`
/// (clamped outside). Cody-Waite reduction `x = k ln 2 + r`, `|r| <= ln 2 / 2`, then the
/// degree-13 Taylor polynomial of `e^r` in Horner form. NaN gives NaN.
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: the high part has 11 trailing zero bits, so k * LN2_HI is
    // exact for |k| < 2^11.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1.5 * 2^52: adding it rounds to the nearest integer, left in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let x = x.clamp(-708.0, 709.0);
    let t = x * LOG2E + SHIFT;
    let kf = t - SHIFT;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let mut p: f64 = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let scale = f64::from_bits((k.wrapping_add(1023) as u64) << 52);
    p * scale
}

/// `tanh(x) = sign(x) (1 - e^{-2|x|}) / (1 + e^{-2|x|})`: absolute error about `1e-16`
/// (relative error grows near 0, where the value is tiny), branch-free.
#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    let t = exp(-2.0 * x.abs());
    ((1.0 - t) / (1.0 + t)).copysign(x)
}

/// Logistic sigmoid `1 / (1 + e^{-x})`.
#[inline(always)]
pub(crate) fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + exp(-x))
}

/// `v = tanh(v)` element-wise.
#[inline(always)]
pub(crate) fn tanh_in_place(v: &mut [f64]) {
    for x in v.iter_mut() {
        *x = tanh(*x);
    }
}

/// `v = sigmoid(v)` element-wise.
#[inline(always)]
pub(crate) fn sigmoid_in_place(v: &mut [f64]) {
    for x in v.iter_mut() {
        *x = sigmoid(*x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_tanh_sigmoid_match_std() {
        let mut worst = [0.0f64; 3];
        for i in -4000..=4000 {
            let x = i as f64 * 0.01;
            let e = (exp(x) - x.exp()).abs() / x.exp();
            worst[0] = worst[0].max(e);
            worst[1] = worst[1].max((tanh(x) - x.tanh()).abs());
            let s = 1.0 / (1.0 + (-x).exp());
            worst[2] = worst[2].max((sigmoid(x) - s).abs());
        }
        assert!(worst[0] < 1e-15, "exp rel err {}", worst[0]);
        assert!(worst[1] < 1e-15, "tanh abs err {}", worst[1]);
        assert!(worst[2] < 1e-15, "sigmoid abs err {}", worst[2]);
        assert!(exp(f64::NAN).is_nan() && tanh(f64::NAN).is_nan());
        assert_eq!(tanh(1000.0), 1.0);
        assert_eq!(tanh(-1000.0), -1.0);
    }

    #[test]
    fn dot_matches_plain_sum() {
        let a: Vec<f64> = (0..37).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..37).map(|i| (i as f64 * 0.11).cos()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-13);
        struct Op<'a>(&'a [f64], &'a [f64]);
        impl faer::traits::pulp::WithSimd for Op<'_> {
            type Output = f64;
            #[inline(always)]
            fn with_simd<S: faer::traits::pulp::Simd>(self, _: S) -> f64 {
                dot(self.0, self.1)
            }
        }
        let simd = faer::traits::pulp::Arch::new().dispatch(Op(&a, &b));
        assert_eq!(dot(&a, &b).to_bits(), simd.to_bits());
    }

    #[test]
    fn affine_matches_repeated_axpy_bit_for_bit() {
        for n in [1, 5, 32, 45, 128] {
            let a: Vec<f64> = (0..7).map(|i| (i as f64 * 0.7).sin()).collect();
            let w: Vec<f64> = (0..7 * n).map(|i| (i as f64 * 0.13).cos()).collect();
            let b: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
            let mut want = b.clone();
            for (i, &ai) in a.iter().enumerate() {
                axpy(&mut want, ai, &w[i * n..(i + 1) * n]);
            }
            let mut got = vec![0.0; n];
            affine(&mut got, &b, &a, &w);
            assert_eq!(got, want);
        }
    }

    #[test]
    fn outer_acc_and_transpose_match_plain_loops() {
        let (rows, n_in) = (5, 3);
        for n_out in [1, 32, 40] {
            let a: Vec<f64> = (0..rows * 4).map(|i| (i as f64 * 0.3).sin()).collect();
            let d: Vec<f64> = (0..rows * (n_out + 2))
                .map(|i| (i as f64 * 0.7).cos())
                .collect();
            let mut g = vec![0.5; n_in * n_out];
            outer_acc(&mut g, n_in, n_out, rows, &a, 4, &d, n_out + 2);
            for i in 0..n_in {
                for j in 0..n_out {
                    let mut want = 0.5;
                    for r in 0..rows {
                        want += a[r * 4 + i] * d[r * (n_out + 2) + j];
                    }
                    assert_eq!(g[i * n_out + j], want);
                }
            }
            let mut wt = vec![0.0; 2 * n_out];
            transpose(&d, 2, n_out, &mut wt);
            for r in 0..2 {
                for j in 0..n_out {
                    assert_eq!(wt[j * 2 + r], d[r * n_out + j]);
                }
            }
        }
    }
}
