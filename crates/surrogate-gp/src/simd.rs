//! Vectorisable inner loops: a branch-free `exp`, squared scaled distances, correlation
//! columns and dot products, run through faer's runtime SIMD dispatcher (`pulp`) so that the
//! compiler may use AVX2/FMA registers on machines that have them.
//!
//! Every routine here uses IEEE additions, multiplications, divisions, square roots and
//! fused multiply-adds (`f64::mul_add`, correctly rounded in hardware and in the software
//! fallback alike) in a fixed order, never reassociated, so scalar and vector code give the
//! same bits, and so do one and many threads. Call these routines only through the
//! dispatching wrappers: outside a `pulp` dispatch, `mul_add` may be a slow library call.

use crate::kernel::KernelKind;
use faer::traits::pulp::{Arch, Simd, WithSimd};

/// Width of the manual multi-accumulator used for reductions; the compiler cannot vectorise
/// a float sum on its own (that would reorder additions), so we sum in `LANES` interleaved
/// partial sums, combined in a fixed order.
const LANES: usize = 8;

/// `exp(x)` without branches, accurate to a few units in the last place on `[-708, 709]`
/// (below, the result is about `1e-308` instead of a subnormal or zero, which no correlation
/// can tell apart from zero). Cody-Waite range reduction `x = k ln 2 + r`, `|r| <= ln 2 / 2`,
/// then the degree-13 Taylor polynomial of `e^r` (truncation error below `5e-18`).
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: the high part has 11 trailing zero bits.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1.5 * 2^52: adding it rounds to the nearest integer and leaves that integer in the low
    // mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let x = x.clamp(-708.0, 709.0);
    let t = x * LOG2E + SHIFT;
    let kf = t - SHIFT;
    // kf * LN2_HI is exact (LN2_HI has 11 trailing zero bits), so the fused form is the
    // classical Cody-Waite reduction.
    let r = kf.mul_add(-LN2_LO, kf.mul_add(-LN2_HI, x));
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

/// Sum of `a[i] * b[i]` in [`LANES`] interleaved partial sums (fixed order).
#[inline(always)]
fn dot_inline(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; LANES];
    let mut ca = a.chunks_exact(LANES);
    let mut cb = b.chunks_exact(LANES);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    for (l, (x, y)) in ca.remainder().iter().zip(cb.remainder()).enumerate() {
        acc[l] += x * y;
    }
    combine(&acc)
}

/// Fixed-order combination of the partial sums.
#[inline(always)]
fn combine(acc: &[f64; LANES]) -> f64 {
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}

/// `sum a[i] * b[i]`, vectorised, deterministic.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    struct Op<'a>(&'a [f64], &'a [f64]);
    impl WithSimd for Op<'_> {
        type Output = f64;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) -> f64 {
            dot_inline(self.0, self.1)
        }
    }
    Arch::new().dispatch(Op(a, b))
}

/// `out[t] = sum_k (zt[k * n + i0 + t] - q[k])^2` for `t < out.len()`: squared distances
/// between the query `q` and rows `i0..i0 + out.len()` of the column-major `n x d` matrix
/// `zt` (inputs already divided by their length scales).
#[inline(always)]
fn sqdist_inline(zt: &[f64], n: usize, q: &[f64], i0: usize, out: &mut [f64]) {
    let m = out.len();
    let mut i = 0;
    while i + LANES <= m {
        let mut acc = [0.0f64; LANES];
        for (k, &qk) in q.iter().enumerate() {
            let base = k * n + i0 + i;
            let col = &zt[base..base + LANES];
            for l in 0..LANES {
                let t = col[l] - qk;
                acc[l] = t.mul_add(t, acc[l]);
            }
        }
        out[i..i + LANES].copy_from_slice(&acc);
        i += LANES;
    }
    for t in i..m {
        let mut r2 = 0.0;
        for (k, &qk) in q.iter().enumerate() {
            let v = zt[k * n + i0 + t] - qk;
            r2 = v.mul_add(v, r2);
        }
        out[t] = r2;
    }
}

/// A correlation function of the squared scaled distance, as a type so that the kernel
/// choice is made once per column, outside the vector loop.
trait CorrFn {
    /// `k` at squared scaled distance `r2`.
    fn corr(r2: f64) -> f64;
}

/// `exp(-r^2 / 2)`.
struct Se;
impl CorrFn for Se {
    #[inline(always)]
    fn corr(r2: f64) -> f64 {
        exp(-0.5 * r2)
    }
}

/// `(1 + s + s^2 / 3) exp(-s)`, `s = sqrt(5 r^2)`.
struct M52;
impl CorrFn for M52 {
    #[inline(always)]
    fn corr(r2: f64) -> f64 {
        let s = (5.0 * r2).sqrt();
        (1.0 + s + s * s / 3.0) * exp(-s)
    }
}

/// Squared distances ([`sqdist_inline`]), then the correlation in one vectorised pass.
#[inline(always)]
fn corr_fused<K: CorrFn>(zt: &[f64], n: usize, q: &[f64], i0: usize, out: &mut [f64]) {
    sqdist_inline(zt, n, q, i0, out);
    for v in out.iter_mut() {
        *v = K::corr(*v);
    }
}

/// `g(r^2)` with `d k / d log l_k = g(r^2) s_k`, `s_k = (dx_k / l_k)^2`, in place.
#[inline(always)]
fn grad_factor_inplace(kind: KernelKind, buf: &mut [f64]) {
    match kind {
        KernelKind::SquaredExponentialArd => {
            for v in buf.iter_mut() {
                *v = exp(-0.5 * *v);
            }
        }
        KernelKind::Matern52Ard => {
            for v in buf.iter_mut() {
                let s = (5.0 * *v).sqrt();
                *v = (5.0 / 3.0) * (1.0 + s) * exp(-s);
            }
        }
    }
}

/// Correlations `k(z_i, q)` for rows `i0..i0 + out.len()` of `zt` (see [`sqdist_inline`]).
pub(crate) fn corr_col(
    kind: KernelKind,
    zt: &[f64],
    n: usize,
    q: &[f64],
    i0: usize,
    out: &mut [f64],
) {
    struct Op<'a> {
        kind: KernelKind,
        zt: &'a [f64],
        n: usize,
        q: &'a [f64],
        i0: usize,
        out: &'a mut [f64],
    }
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) {
            match self.kind {
                KernelKind::SquaredExponentialArd => {
                    corr_fused::<Se>(self.zt, self.n, self.q, self.i0, self.out)
                }
                KernelKind::Matern52Ard => {
                    corr_fused::<M52>(self.zt, self.n, self.q, self.i0, self.out)
                }
            }
        }
    }
    Arch::new().dispatch(Op {
        kind,
        zt,
        n,
        q,
        i0,
        out,
    })
}

/// Correlation column and its dot product with `a`: fills `out` (length `n`) as
/// [`corr_col`] does from row 0 and returns `sum_t out[t] * a[t]` in [`dot_inline`]'s order.
/// Each query point's column is its own sequence of operations, so the result does not
/// depend on the other points of a batch.
pub(crate) fn corr_col_dot(
    kind: KernelKind,
    zt: &[f64],
    n: usize,
    q: &[f64],
    out: &mut [f64],
    a: &[f64],
) -> f64 {
    struct Op<'a> {
        kind: KernelKind,
        zt: &'a [f64],
        n: usize,
        q: &'a [f64],
        out: &'a mut [f64],
        a: &'a [f64],
    }
    impl WithSimd for Op<'_> {
        type Output = f64;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) -> f64 {
            match self.kind {
                KernelKind::SquaredExponentialArd => {
                    corr_fused::<Se>(self.zt, self.n, self.q, 0, self.out)
                }
                KernelKind::Matern52Ard => corr_fused::<M52>(self.zt, self.n, self.q, 0, self.out),
            }
            dot_inline(self.out, self.a)
        }
    }
    Arch::new().dispatch(Op {
        kind,
        zt,
        n,
        q,
        out,
        a,
    })
}

/// Queries per vector block of [`corr_dot_block`].
const QBLOCK: usize = 16;

/// Length of a padded column of [`corr_dot_block`]'s queries (`m` rounded up to a
/// multiple of [`QBLOCK`]).
pub(crate) fn query_stride(m: usize) -> usize {
    m.div_ceil(QBLOCK) * QBLOCK
}

/// [`corr_col_dot`] for many queries at once: `out[j] = sum_i k(z_i, q_j) a[i]` for the
/// `m = out.len()` queries of `qt` (column-major with its columns padded to a multiple of
/// [`QBLOCK`], `qt[k * stride + j]`, see [`query_stride`]), vectorised over the
/// queries instead of the training points. Every query's value is the same sequence of
/// operations as in [`corr_col_dot`] (squared distance over `k` in order by fused
/// multiply-adds from zero, the correlation, the product with `a[i]` added to partial sum
/// `i mod LANES`, the [`combine`]), so the same bits.
pub(crate) fn corr_dot_block(
    kind: KernelKind,
    zt: &[f64],
    n: usize,
    qt: &[f64],
    a: &[f64],
    out: &mut [f64],
) {
    struct Op<'a> {
        kind: KernelKind,
        zt: &'a [f64],
        n: usize,
        qt: &'a [f64],
        a: &'a [f64],
        out: &'a mut [f64],
    }
    #[inline(always)]
    fn block<K: CorrFn>(zt: &[f64], n: usize, qt: &[f64], a: &[f64], out: &mut [f64]) {
        let m = out.len();
        let stride = query_stride(m);
        let d = qt.len() / stride.max(1);
        for j0 in (0..m).step_by(QBLOCK) {
            let mut acc = [[0.0f64; QBLOCK]; LANES];
            for i0 in (0..n).step_by(LANES) {
                for (l, acc) in acc.iter_mut().enumerate().take(n - i0) {
                    let i = i0 + l;
                    let mut r2 = [0.0f64; QBLOCK];
                    for k in 0..d {
                        let zik = zt[k * n + i];
                        let q: &[f64; QBLOCK] = qt[k * stride + j0..][..QBLOCK]
                            .try_into()
                            .unwrap_or(&[0.0; QBLOCK]);
                        for jj in 0..QBLOCK {
                            let t = zik - q[jj];
                            r2[jj] = t.mul_add(t, r2[jj]);
                        }
                    }
                    let ai = a[i];
                    for jj in 0..QBLOCK {
                        acc[jj] += K::corr(r2[jj]) * ai;
                    }
                }
            }
            let w = QBLOCK.min(m - j0);
            for (jj, o) in out[j0..j0 + w].iter_mut().enumerate() {
                let lanes: [f64; LANES] = std::array::from_fn(|l| acc[l][jj]);
                *o = combine(&lanes);
            }
        }
    }
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) {
            let Op {
                kind,
                zt,
                n,
                qt,
                a,
                out,
            } = self;
            match kind {
                KernelKind::SquaredExponentialArd => block::<Se>(zt, n, qt, a, out),
                KernelKind::Matern52Ard => block::<M52>(zt, n, qt, a, out),
            }
        }
    }
    Arch::new().dispatch(Op {
        kind,
        zt,
        n,
        qt,
        a,
        out,
    })
}

/// Gradient contribution of one column of the lower triangle: with `w[t] = W[i0 + t, j]`
/// (`W = alpha alpha^T / sigma^2 - R^-1`) and `q = z_j`, adds
/// `sum_t w[t] g(r^2) (z_{i0+t,k} - q_k)^2` to `acc[k]` for every dimension `k`.
/// `scratch` needs `w.len()` entries.
#[allow(clippy::too_many_arguments)]
pub(crate) fn grad_col(
    kind: KernelKind,
    zt: &[f64],
    n: usize,
    q: &[f64],
    i0: usize,
    w: &[f64],
    scratch: &mut [f64],
    acc: &mut [f64],
) {
    struct Op<'a> {
        kind: KernelKind,
        zt: &'a [f64],
        n: usize,
        q: &'a [f64],
        i0: usize,
        w: &'a [f64],
        scratch: &'a mut [f64],
        acc: &'a mut [f64],
    }
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, _: S) {
            let Op {
                kind,
                zt,
                n,
                q,
                i0,
                w,
                scratch,
                acc,
            } = self;
            let m = w.len();
            let h = &mut scratch[..m];
            sqdist_inline(zt, n, q, i0, h);
            grad_factor_inplace(kind, h);
            for (hv, &wv) in h.iter_mut().zip(w) {
                *hv *= wv;
            }
            for (k, &qk) in q.iter().enumerate() {
                let col = &zt[k * n + i0..k * n + i0 + m];
                let mut s = [0.0f64; LANES];
                let mut cc = col.chunks_exact(LANES);
                let mut ch = h.chunks_exact(LANES);
                for (z, hh) in (&mut cc).zip(&mut ch) {
                    for l in 0..LANES {
                        let t = z[l] - qk;
                        s[l] += hh[l] * (t * t);
                    }
                }
                for (l, (z, hh)) in cc.remainder().iter().zip(ch.remainder()).enumerate() {
                    let t = z - qk;
                    s[l] += hh * (t * t);
                }
                acc[k] += combine(&s);
            }
        }
    }
    Arch::new().dispatch(Op {
        kind,
        zt,
        n,
        q,
        i0,
        w,
        scratch,
        acc,
    })
}

pub(crate) use ormp_core::simd::clear_upper_simd_state;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_std_to_a_few_ulp() {
        let mut worst = 0.0f64;
        let mut x = -700.0;
        while x <= 700.0 {
            let rel = (exp(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
            x += 0.013_7;
        }
        for &x in &[
            0.0,
            -1e-300,
            1e-17,
            -0.5,
            -1.0,
            1.0,
            -0.346_573_590_279_972_6,
        ] {
            let rel = (exp(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
        }
        assert!(worst < 1e-15, "worst relative error {worst}");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(-1e4) < 1e-300 && exp(-1e4) >= 0.0);
    }

    #[test]
    fn dot_matches_naive_sum() {
        let a: Vec<f64> = (0..37).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..37).map(|i| (i as f64 * 0.11).cos()).collect();
        let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-13);
    }
}
