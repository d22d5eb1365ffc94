//! The ensemble weights of DENA (Eqs. 2.21-2.23) for `L` input rows at once ("lanes"), so
//! that a step of many Monte Carlo samples vectorises across the samples.
//!
//! Every row's arithmetic is the same sequence of operations whatever `L` and whichever
//! lane it sits in: no operation mixes lanes, and the quadratic forms use `pulp`'s SIMD
//! vectors (`add`, `sub`, `mul` lane by lane, no fused multiply-add), the rest plain lane
//! loops. Rust never contracts a multiply and an add into a fused multiply-add either, so
//! the one-row instance (`L = 1`, used along a recursion, on scalars) and the blocked one
//! (used by [`crate::NarxModel::step_batch`]) give the same bits, under any instruction
//! set.
//!
//! The weights are those of the mixture's responsibilities restricted to the kept
//! components and renormalised, then cut (Eq. 2.23). Only the kept components' densities
//! are evaluated: `ln ρ_c = const_c - ‖L_c⁻¹ (x - m_c)‖² / 2` is at most `const_c`, so the
//! others can only matter when a row is so far from every kept component that all their
//! responsibilities fall below `e⁻⁵⁰` of the best one (the weights are then uniform, as
//! when the mixture's restricted responsibilities are all 0); the other components are
//! evaluated only for a block with a row where the bound cannot exclude that. The weights
//! equal those of the restricted [`DpGmm::predict_proba`] up to rounding: the
//! exponentials are `net::kern::exp` (within a few units in the last place of `exp`),
//! taken relative to the best kept component rather than the best of all.

use faer::traits::pulp::{Scalar, Simd};

use super::estep::SKIP_LOG_RESP;
use super::linalg::tri_len;
use super::model::DpGmm;
use crate::net::kern::exp_in_place;

/// What the ensemble weights need of a mixture: the components, which of them are the
/// clusters, and the cut-off of Eq. 2.23.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KeptWeights<'a> {
    d: usize,
    /// Length of the rows the caller gives (the weights are uniform when it is not `d`,
    /// as the mixture's responsibilities of a row of the wrong length are NaN).
    input: usize,
    means: &'a [f64],
    /// Inverse Cholesky factors, column-packed (see `linalg`).
    linv: &'a [f64],
    log_const: &'a [f64],
    kept: &'a [usize],
    threshold: f64,
    /// The largest `const_c` of the components not kept (`-∞` if all are kept).
    bound: f64,
}

impl DpGmm {
    /// The weights of the components `kept` (indices below [`DpGmm::components`]) cut at
    /// `threshold`, for rows of length `input` (normally [`DpGmm::dim`]).
    pub(crate) fn kept_weights<'a>(
        &'a self,
        kept: &'a [usize],
        threshold: f64,
        input: usize,
    ) -> KeptWeights<'a> {
        let p = &self.post;
        let bound = (0..p.k)
            .filter(|c| !kept.contains(c))
            .map(|c| p.log_const[c])
            .fold(f64::NEG_INFINITY, f64::max);
        KeptWeights {
            d: p.d,
            input,
            means: &p.means,
            linv: &p.linv,
            log_const: &p.log_const,
            kept,
            threshold,
            bound,
        }
    }
}

impl KeptWeights<'_> {
    /// Length of the rows.
    pub fn dim(&self) -> usize {
        self.input
    }

    /// Length of the scratch of [`KeptWeights::weights`] per lane (multiply by `L`).
    pub fn scratch_len(&self) -> usize {
        self.d
    }

    /// `ln ρ_c` (Bishop Eq. 10.46) of `L` rows: `x` and the scratch `v` are `d x L`,
    /// lane-minor (entry `j L + l` is coordinate `j` of row `l`). Eight lanes go as
    /// vectors of `simd` when they fill whole vectors, anything else as scalars (the same
    /// operations per lane).
    #[inline(always)]
    fn log_rho<S: Simd, const L: usize>(
        &self,
        simd: S,
        c: usize,
        x: &[f64],
        v: &mut [f64],
    ) -> [f64; L] {
        let d = self.d;
        let t = tri_len(d);
        let m = &self.means[c * d..(c + 1) * d];
        let lc = &self.linv[c * t..(c + 1) * t];
        let (x, v) = (&x[..d * L], &mut v[..d * L]);
        let k = self.log_const[c];
        let mut out = [0.0f64; L];
        match (L, S::F64_LANES) {
            (8, 4) => vectors::<S, 2>(simd, lc, m, k, x, v, &mut out),
            (8, 8) => vectors::<S, 1>(simd, lc, m, k, x, v, &mut out),
            (8, 2) => vectors::<S, 4>(simd, lc, m, k, x, v, &mut out),
            _ => vectors::<Scalar, L>(Scalar, lc, m, k, x, v, &mut out),
        }
        out
    }

    /// The weights (Eqs. 2.21-2.23) of `L` rows into `w` (`Q x L`, lane-minor) from the
    /// rows `x` (`d x L`, lane-minor); `v` ([`KeptWeights::scratch_len`]` x L`) is scratch.
    ///
    /// Per row: `ln ρ_c` of the kept components, their responsibilities relative to the
    /// largest (`e⁻⁵⁰` and below count as 0) normalised to sum to 1 (uniform `1 / Q` when
    /// a component that is not kept outweighs every kept one by more than `e⁵⁰`), then
    /// those below the threshold set to 0 (but never the largest) and the rest
    /// renormalised.
    #[inline(always)]
    pub fn weights<S: Simd, const L: usize>(
        &self,
        simd: S,
        x: &[f64],
        v: &mut [f64],
        w: &mut [f64],
    ) {
        let q = self.kept.len();
        let w = &mut w[..q * L];
        if self.input != self.d {
            w.fill(1.0 / q as f64);
            return self.cut::<L>(w, [1.0 / q as f64; L]);
        }
        let mut best = [f64::NEG_INFINITY; L];
        for (wi, &c) in w.chunks_exact_mut(L).zip(self.kept) {
            let lr = self.log_rho::<S, L>(simd, c, x, v);
            for ((o, b), &r) in wi.iter_mut().zip(best.iter_mut()).zip(&lr) {
                *o = r;
                *b = b.max(r);
            }
        }
        let mut uniform = [false; L];
        if best.iter().any(|&b| !(b - self.bound >= SKIP_LOG_RESP)) {
            let mut other = [f64::NEG_INFINITY; L];
            let k = self.log_const.len();
            for c in (0..k).filter(|c| !self.kept.contains(c)) {
                let lr = self.log_rho::<S, L>(simd, c, x, v);
                for (o, &r) in other.iter_mut().zip(&lr) {
                    *o = o.max(r);
                }
            }
            for ((u, &b), &o) in uniform.iter_mut().zip(&best).zip(&other) {
                *u = !(b - o >= SKIP_LOG_RESP);
            }
        }
        // Responsibilities relative to the largest: e^t for t = ln ρ - max, 0 for t below
        // the cut-off (or NaN). Such t are marked NaN first (e^t of any other t here is
        // finite), so that all the exponentials go through one interleaved pass.
        for wi in w.chunks_exact_mut(L) {
            for (o, &b) in wi.iter_mut().zip(&best) {
                let t = *o - b;
                *o = if t >= SKIP_LOG_RESP { t } else { f64::NAN };
            }
        }
        exp_in_place(w);
        let mut sum = [0.0f64; L];
        for wi in w.chunks_exact_mut(L) {
            for (o, s) in wi.iter_mut().zip(sum.iter_mut()) {
                if o.is_nan() {
                    *o = 0.0;
                }
                *s += *o;
            }
        }
        let flat = 1.0 / q as f64;
        let mut top = [0.0f64; L];
        for wi in w.chunks_exact_mut(L) {
            for (((o, &u), &s), t) in wi.iter_mut().zip(&uniform).zip(&sum).zip(top.iter_mut()) {
                *o = if u { flat } else { *o / s };
                *t = t.max(*o);
            }
        }
        self.cut::<L>(w, top);
    }

    /// Eq. 2.23 on the weights `w` (`Q x L`) whose largest per lane are `top`, as
    /// `partition::cut_weights` does it.
    #[inline(always)]
    fn cut<const L: usize>(&self, w: &mut [f64], top: [f64; L]) {
        let mut kept_sum = [0.0f64; L];
        for wi in w.chunks_exact_mut(L) {
            for ((o, &t), s) in wi.iter_mut().zip(&top).zip(kept_sum.iter_mut()) {
                if *o < self.threshold && *o < t {
                    *o = 0.0;
                }
                *s += *o;
            }
        }
        for wi in w.chunks_exact_mut(L) {
            for (o, &s) in wi.iter_mut().zip(&kept_sum) {
                *o = if s > 0.0 { *o / s } else { *o };
            }
        }
    }
}

/// `out = k - ‖L⁻¹ (x - m)‖² / 2` for the rows `x` (`d x L` lane-minor, as `N` vectors of
/// `S` per coordinate; `v` the same size, scratch), the quadratic form summed as
/// `estep::EStepModel::log_rho` sums it: `y_i = Σ_{j <= i} (L⁻¹)_ij v_j` in increasing
/// `j`, then `‖y‖²` in four partial sums over `i mod 4` (for `i` below `4 ⌊d / 4⌋`),
/// combined as `(s_0 + s_2) + (s_1 + s_3)`, plus the last `y_i²` one by one. Rows `i` go
/// four at a time, which gives independent chains of additions.
#[inline(always)]
fn vectors<S: Simd, const N: usize>(
    simd: S,
    lc: &[f64],
    m: &[f64],
    k: f64,
    x: &[f64],
    v: &mut [f64],
    out: &mut [f64],
) {
    let d = m.len();
    let (xv, _) = S::as_simd_f64s(x);
    let (vv, _) = S::as_mut_simd_f64s(v);
    for ((vj, xj), &mj) in vv.chunks_exact_mut(N).zip(xv.chunks_exact(N)).zip(m) {
        let mj = simd.splat_f64s(mj);
        for (a, &b) in vj.iter_mut().zip(xj) {
            *a = simd.sub_f64s(b, mj);
        }
    }
    let vv = &*vv;
    let sq = |s: S::f64s, y: S::f64s| simd.add_f64s(s, simd.mul_f64s(y, y));
    let zero = simd.splat_f64s(0.0);
    let mut acc = [[zero; N]; 4];
    let mut i0 = 0;
    while i0 + 4 <= d {
        let y = rows_of::<S, N, 4>(simd, lc, d, i0, vv);
        for (s, yr) in acc.iter_mut().zip(&y) {
            for (sl, &yl) in s.iter_mut().zip(yr) {
                *sl = sq(*sl, yl);
            }
        }
        i0 += 4;
    }
    let mut sum: [S::f64s; N] = std::array::from_fn(|n| {
        let a = simd.add_f64s(acc[0][n], acc[2][n]);
        let b = simd.add_f64s(acc[1][n], acc[3][n]);
        simd.add_f64s(a, b)
    });
    let mut tail = |y: &[[S::f64s; N]]| {
        for yr in y {
            for (sl, &yl) in sum.iter_mut().zip(yr) {
                *sl = sq(*sl, yl);
            }
        }
    };
    match d - i0 {
        1 => tail(&rows_of::<S, N, 1>(simd, lc, d, i0, vv)),
        2 => tail(&rows_of::<S, N, 2>(simd, lc, d, i0, vv)),
        3 => tail(&rows_of::<S, N, 3>(simd, lc, d, i0, vv)),
        _ => {}
    }
    let (k, half) = (simd.splat_f64s(k), simd.splat_f64s(0.5));
    let (ov, _) = S::as_mut_simd_f64s(out);
    for (o, &s) in ov.iter_mut().zip(&sum) {
        *o = simd.sub_f64s(k, simd.mul_f64s(half, s));
    }
}

/// Rows `i0..i0 + R` of `y = L⁻¹ v` (`lc` the column-packed `L⁻¹` of a `d x d` factor, `v`
/// `d x N` vectors), each `y_i` summed over `j <= i` in increasing `j`: first `j <= i0`,
/// which all `R` rows take, then the triangle `i0 < j <= i0 + r`.
#[inline(always)]
fn rows_of<S: Simd, const N: usize, const R: usize>(
    simd: S,
    lc: &[f64],
    d: usize,
    i0: usize,
    v: &[S::f64s],
) -> [[S::f64s; N]; R] {
    let mut y = [[simd.splat_f64s(0.0); N]; R];
    let fma = |y: &mut [S::f64s; N], a: f64, vj: &[S::f64s]| {
        let a = simd.splat_f64s(a);
        for (yl, &vl) in y.iter_mut().zip(vj) {
            *yl = simd.add_f64s(*yl, simd.mul_f64s(a, vl));
        }
    };
    // (i, j) is at col_start(d, j) + i - j, so (i0 + r, j) at off_j + r with off_0 = i0
    // and off_{j + 1} = off_j + d - j - 1 (columns shrink by one). `off_j + R - 1 <=
    // col_start(d, j) + d - 1 - j` (as `i0 + R <= d`), the end of column `j`, so
    // `lc[off_j..off_j + R]` is in bounds; in the triangle, its entries `r < j - i0` (the
    // end of column `j - 1`) are not used.
    let mut off = i0;
    for (j, vj) in v.chunks_exact(N).take(i0 + 1).enumerate() {
        for (yr, &a) in y.iter_mut().zip(&lc[off..off + R]) {
            fma(yr, a, vj);
        }
        off += d - j - 1;
    }
    for t in 1..R {
        let j = i0 + t;
        let col = &lc[off..off + R];
        for r in t..R {
            fma(&mut y[r], col[r], &v[j * N..(j + 1) * N]);
        }
        off += d - j - 1;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dpgmm::DpGmmParams;
    use crate::partition::cut_weights;
    use faer::traits::pulp::{Arch, WithSimd};

    /// Rows around four centres 12 apart on the first axes (unit normal-ish noise).
    fn rows(n: usize, d: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut u = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut x = Vec::with_capacity(n * d);
        for i in 0..n {
            for j in 0..d {
                let c = if j == (i % 4) % d { 12.0 } else { 0.0 };
                x.push(c + 2.0 * (u() + u() + u()));
            }
        }
        x
    }

    /// The weights as the mixture's responsibilities restricted, renormalised and cut.
    fn reference(m: &DpGmm, kept: &[usize], thr: f64, row: &[f64]) -> Vec<f64> {
        let mut p = vec![0.0; m.components()];
        m.predict_proba(row, &mut p);
        let s: f64 = kept.iter().map(|&c| p[c]).sum();
        let q = kept.len();
        let mut w: Vec<f64> = kept
            .iter()
            .map(|&c| if s > 0.0 { p[c] / s } else { 1.0 / q as f64 })
            .collect();
        cut_weights(&mut w, thr);
        w
    }

    struct Op<'a>(&'a KeptWeights<'a>, &'a [f64], &'a mut [f64], &'a mut [f64]);
    impl WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            self.0.weights::<S, 8>(simd, self.1, self.2, self.3);
        }
    }

    #[test]
    fn blocks_of_rows_give_the_bits_of_single_rows_and_the_restricted_mixture() {
        for d in [1, 3, 5, 8, 10] {
            let n = 400;
            let x = rows(n, d, d as u64);
            let params = DpGmmParams {
                components: 6,
                ..DpGmmParams::default()
            };
            let m = DpGmm::fit(&x, n, d, &params, 1).expect("fit");
            // Two kept components: the closest to the first two centres (a third centre is
            // then far from every kept component).
            let near = |centre: usize| {
                (0..m.components())
                    .min_by(|&a, &b| {
                        let dist = |c: usize| {
                            (0..d)
                                .map(|j| {
                                    let t = if j == centre % d { 12.0 } else { 0.0 };
                                    (m.means()[c * d + j] - t).powi(2)
                                })
                                .sum::<f64>()
                        };
                        dist(a).total_cmp(&dist(b))
                    })
                    .unwrap_or(0)
            };
            let mut kept = vec![near(0), near(1)];
            kept.sort_unstable();
            kept.dedup();
            let thr = 0.05;
            let kw = m.kept_weights(&kept, thr, d);
            let q = kept.len();
            // Test rows: data rows, rows between centres, far rows, a NaN row.
            let mut test = rows(61, d, 99 + d as u64);
            test.extend((0..d).map(|j| if j == 0 { 6.0 } else { 0.0 }));
            test.extend(std::iter::repeat_n(1e3, d));
            test.extend(std::iter::repeat_n(f64::NAN, d));
            let nt = test.len() / d;
            let mut one = vec![0.0; nt * q];
            let mut v = vec![0.0; kw.scratch_len()];
            for (r, o) in test.chunks_exact(d).zip(one.chunks_exact_mut(q)) {
                kw.weights::<Scalar, 1>(Scalar, r, &mut v, o);
            }
            let mut uniform = 0;
            for (i, (r, o)) in test.chunks_exact(d).zip(one.chunks_exact(q)).enumerate() {
                let want = reference(&m, &kept, thr, r);
                if r.iter().all(|v| v.is_finite()) {
                    for (a, b) in o.iter().zip(&want) {
                        assert!((a - b).abs() <= 1e-12, "d {d} row {i}: {o:?} vs {want:?}");
                        assert_eq!(*a == 0.0, *b == 0.0, "d {d} row {i}: {o:?} vs {want:?}");
                    }
                } else {
                    assert_eq!(o, &want[..], "d {d}: NaN row");
                }
                if q > 1 && want.iter().all(|w| *w == want[0]) {
                    uniform += 1;
                }
            }
            if q > 1 {
                assert!(uniform > 0, "d {d}: no row exercised the uniform weights");
            }
            // Blocks of eight (the last padded with zero rows), dispatched and scalar.
            let nb = nt.div_ceil(8);
            let mut xt = vec![0.0; nb * 8 * d];
            for (s, r) in test.chunks_exact(d).enumerate() {
                for (j, &val) in r.iter().enumerate() {
                    xt[(s / 8) * 8 * d + j * 8 + s % 8] = val;
                }
            }
            let mut v8 = vec![0.0; kw.scratch_len() * 8];
            for simd in [true, false] {
                let mut w8 = vec![0.0; q * 8];
                for (b, xb) in xt.chunks_exact(8 * d).enumerate() {
                    if simd {
                        Arch::new().dispatch(Op(&kw, xb, &mut v8, &mut w8));
                    } else {
                        kw.weights::<Scalar, 8>(Scalar, xb, &mut v8, &mut w8);
                    }
                    for l in 0..8.min(nt - b * 8) {
                        for i in 0..q {
                            let (a, e) = (w8[i * 8 + l], one[(b * 8 + l) * q + i]);
                            assert_eq!(a.to_bits(), e.to_bits(), "d {d} row {}", b * 8 + l);
                        }
                    }
                }
            }
        }
    }
}
