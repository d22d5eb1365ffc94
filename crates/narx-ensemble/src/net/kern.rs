//! Vectorisable inner loops of the networks: `axpy`, a register-blocked affine map
//! (`b + W^T a`), the weight gradient of a layer over several rows, a transpose, a
//! fixed-order dot product, and branch-free `exp`, `tanh` and logistic sigmoid.
//!
//! Everything here is `#[inline(always)]` so that, called from inside a `pulp` dispatch
//! (faer's runtime SIMD dispatcher: an `Op` struct whose `WithSimd::with_simd` is
//! `#[inline(always)]` too, run by `Arch::new().dispatch(op)`), it is compiled with the
//! machine's vector instructions. No routine reorders a sum: each output of the element-wise
//! and blocked loops gets its additions in source order whatever the vector width, and
//! [`dot`] adds in [`LANES`] interleaved partial sums combined in a fixed order. The
//! multiply-adds of [`axpy`], [`affine`], [`outer_acc`] and the polynomial of [`exp`] are fused
//! (`f64::mul_add`, exactly rounded: a hardware FMA inside a dispatch and the library's
//! `fma` outside one give the same bits); the others are not. So scalar, SSE2, AVX2 and
//! AVX-512 code agree bit for bit.

/// Partial sums of [`dot`].
pub(crate) const LANES: usize = 8;

/// `y += a * x` over the common length.
#[inline(always)]
pub(crate) fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi = a.mul_add(xi, *yi);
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
                acc[k] = ai.mul_add(wr[k], acc[k]);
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
                    acc[k] = ar.mul_add(dr[k], acc[k]);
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
    let mut v = [x];
    exp_array(&mut v);
    v[0]
}

/// Values per step of [`exp_in_place`] and [`tanh_in_place`]: the polynomial of [`exp`] is
/// a long chain of dependent operations, so several vectors go through each step together.
const INTERLEAVE: usize = 16;

/// [`exp`] of every value of `v`, each step of the evaluation applied to all `N` values
/// before the next (the same operations per value as [`exp`], so the same bits).
#[inline(always)]
fn exp_array<const N: usize>(v: &mut [f64; N]) {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: the high part has 11 trailing zero bits, so k * LN2_HI is
    // exact for |k| < 2^11.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1.5 * 2^52: adding it rounds to the nearest integer, left in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // Taylor coefficients 1 / 13!, ..., 1 / 1!, 1 / 0!, highest first.
    const C: [f64; 14] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ];
    let x: [f64; N] = std::array::from_fn(|i| v[i].clamp(-708.0, 709.0));
    let t: [f64; N] = std::array::from_fn(|i| x[i] * LOG2E + SHIFT);
    let r: [f64; N] = std::array::from_fn(|i| {
        let kf = t[i] - SHIFT;
        (x[i] - kf * LN2_HI) - kf * LN2_LO
    });
    let mut p = [C[0]; N];
    for &c in &C[1..] {
        for (pi, &ri) in p.iter_mut().zip(&r) {
            *pi = pi.mul_add(ri, c);
        }
    }
    for ((o, &pi), &ti) in v.iter_mut().zip(&p).zip(&t) {
        let k = (ti.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
        let scale = f64::from_bits((k.wrapping_add(1023) as u64) << 52);
        *o = pi * scale;
    }
}

/// `v = exp(v)` element-wise ([`exp`], [`INTERLEAVE`] values at a time).
#[inline(always)]
pub(crate) fn exp_in_place(v: &mut [f64]) {
    let mut chunks = v.chunks_exact_mut(INTERLEAVE);
    for c in &mut chunks {
        if let Ok(a) = <&mut [f64; INTERLEAVE]>::try_from(c) {
            exp_array(a);
        }
    }
    for x in chunks.into_remainder() {
        *x = exp(*x);
    }
}

/// `tanh(x) = sign(x) (1 - e^{-2|x|}) / (1 + e^{-2|x|})`: absolute error about `1e-16`
/// (relative error grows near 0, where the value is tiny), branch-free.
#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    let t = exp(-2.0 * x.abs());
    ((1.0 - t) / (1.0 + t)).copysign(x)
}

/// [`tanh`] of `N` values, step by step over all of them (the same bits).
#[inline(always)]
fn tanh_array<const N: usize>(v: &mut [f64; N]) {
    let mut t: [f64; N] = std::array::from_fn(|i| -2.0 * v[i].abs());
    exp_array(&mut t);
    for (x, &ti) in v.iter_mut().zip(&t) {
        *x = ((1.0 - ti) / (1.0 + ti)).copysign(*x);
    }
}

/// Logistic sigmoid `1 / (1 + e^{-x})`.
#[inline(always)]
pub(crate) fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + exp(-x))
}

/// `v = tanh(v)` element-wise ([`tanh`], [`INTERLEAVE`] values at a time).
#[inline(always)]
pub(crate) fn tanh_in_place(v: &mut [f64]) {
    let mut chunks = v.chunks_exact_mut(INTERLEAVE);
    for c in &mut chunks {
        if let Ok(a) = <&mut [f64; INTERLEAVE]>::try_from(c) {
            tanh_array(a);
        }
    }
    for x in chunks.into_remainder() {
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

    /// The scalar `exp` written out (one value, one statement per step).
    fn exp_reference(x: f64) -> f64 {
        const LOG2E: f64 = std::f64::consts::LOG2_E;
        const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
        const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
        const SHIFT: f64 = 6_755_399_441_055_744.0;
        let x = x.clamp(-708.0, 709.0);
        let t = x * LOG2E + SHIFT;
        let kf = t - SHIFT;
        let r = (x - kf * LN2_HI) - kf * LN2_LO;
        let mut p: f64 = 1.0 / 6_227_020_800.0;
        p = p.mul_add(r, 1.0 / 479_001_600.0);
        p = p.mul_add(r, 1.0 / 39_916_800.0);
        p = p.mul_add(r, 1.0 / 3_628_800.0);
        p = p.mul_add(r, 1.0 / 362_880.0);
        p = p.mul_add(r, 1.0 / 40_320.0);
        p = p.mul_add(r, 1.0 / 5_040.0);
        p = p.mul_add(r, 1.0 / 720.0);
        p = p.mul_add(r, 1.0 / 120.0);
        p = p.mul_add(r, 1.0 / 24.0);
        p = p.mul_add(r, 1.0 / 6.0);
        p = p.mul_add(r, 0.5);
        p = p.mul_add(r, 1.0);
        p = p.mul_add(r, 1.0);
        let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
        let scale = f64::from_bits((k.wrapping_add(1023) as u64) << 52);
        p * scale
    }

    #[test]
    fn interleaved_exp_and_tanh_match_the_scalar_ones_bit_for_bit() {
        let x: Vec<f64> = (0..1000)
            .map(|i| (i as f64 * 0.731).sin() * 30.0 - 3.0)
            .chain([0.0, -0.0, 800.0, -800.0, 1e-300, f64::NAN])
            .collect();
        let (mut e, mut t) = (x.clone(), x.clone());
        exp_in_place(&mut e);
        tanh_in_place(&mut t);
        // The same under SIMD dispatch (the instruction set of the machine).
        struct Op<'a>(&'a mut [f64], &'a mut [f64]);
        impl faer::traits::pulp::WithSimd for Op<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: faer::traits::pulp::Simd>(self, _: S) {
                exp_in_place(self.0);
                tanh_in_place(self.1);
            }
        }
        let (mut es, mut ts) = (x.clone(), x.clone());
        faer::traits::pulp::Arch::new().dispatch(Op(&mut es, &mut ts));
        assert!(es.iter().zip(&e).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(ts.iter().zip(&t).all(|(a, b)| a.to_bits() == b.to_bits()));
        for ((&xi, ei), ti) in x.iter().zip(&e).zip(&t) {
            assert_eq!(ei.to_bits(), exp(xi).to_bits(), "exp({xi})");
            assert_eq!(exp(xi).to_bits(), exp_reference(xi).to_bits(), "exp({xi})");
            let t_ref = exp_reference(-2.0 * xi.abs());
            let t_ref = ((1.0 - t_ref) / (1.0 + t_ref)).copysign(xi);
            assert_eq!(tanh(xi).to_bits(), t_ref.to_bits(), "tanh({xi})");
            assert_eq!(ti.to_bits(), tanh(xi).to_bits(), "tanh({xi})");
        }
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
                        want = a[r * 4 + i].mul_add(d[r * (n_out + 2) + j], want);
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
