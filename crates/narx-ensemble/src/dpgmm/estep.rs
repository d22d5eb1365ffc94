//! The variational E step (Bishop Eqs. 10.46-10.49 with the expectations 10.64-10.66 and
//! the stick-breaking `E[ln π_k]`), fused with the accumulation of the sufficient statistics
//! of the following M step (Eqs. 10.51-10.53).
//!
//! Rows are processed in fixed chunks of [`CHUNK_ROWS`] in parallel with rayon; each chunk
//! sums its own statistics and the chunk sums are added in chunk order, so the result is the
//! same to the bit whatever the number of threads. Within a chunk the two `O(rows K d²)`
//! parts are matrix products (faer, sequential), on the rows `a = [-1, x]` of the centred
//! data (the model is translation-equivariant):
//! - the whitened residuals `y_kj = ((x - m_k)ᵀ U_k)_j = a · [b_k; U_k]_{:, j}` of every
//!   component, with `U_k = L_k⁻ᵀ` the Cholesky factor of `ν_k W_k` and `b_k = m_kᵀ U_k`,
//!   so that `‖y_k‖²` is the Mahalanobis term of Eq. 10.64;
//! - the moments `Aᵀ [diag(r_1) A … diag(r_K) A]`, which hold `Σ r`, `Σ r x` and `Σ r x xᵀ`
//!   of every component.
//!
//! Each chunk is stored transposed (`(d + 1) x rows`, see [`chunked_transpose`]), so that
//! everything per row is a loop along a contiguous run of rows. Products are ordered
//! coordinate-major (`j K + k`) and split into blocks of [`BLOCK`] coordinates that skip the
//! zero upper part of `U_k` and the upper triangle of the symmetric moments: about 60 % of
//! the dense work for d = 40.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use ormp_core::simd::clear_upper_simd_state;
use rayon::prelude::*;

use super::linalg::{col_start, mahalanobis_sq, tri_len};

/// Rows per parallel chunk (fixed, so that the reduction order never changes).
pub(crate) const CHUNK_ROWS: usize = 256;

/// Coordinates per block of the triangular products.
const BLOCK: usize = 8;

/// A responsibility below `exp(SKIP_LOG_RESP)` relative to the row's largest (≈ 2e-22) is
/// taken as exactly 0 (its `exp` is not evaluated): it would not change any sum it enters
/// beyond rounding.
pub(crate) const SKIP_LOG_RESP: f64 = -50.0;

/// Sufficient statistics of the responsibilities over a set of rows: the moments `M =
/// Σ_n a_n ⊗ (r_n ⊗ a_n)` as a `(d + 1) x (d + 1) K` row-major matrix, entry `(i, j K + k)` =
/// `Σ_n r_nk a_ni a_nj` (read for `j <= i` only; the blocks of the product may fill part of
/// the upper triangle too), and `Σ_nk r_nk ln r_nk`.
#[derive(Debug, Clone)]
pub(crate) struct Stats {
    k: usize,
    d: usize,
    moments: Vec<f64>,
    /// `Σ_nk r_nk ln r_nk` (the negative entropy of `q(Z)`, Bishop Eq. 10.75).
    pub r_ln_r: f64,
}

impl Stats {
    fn zeros(k: usize, d: usize) -> Stats {
        Stats {
            k,
            d,
            moments: vec![0.0; (d + 1) * (d + 1) * k],
            r_ln_r: 0.0,
        }
    }

    fn add(&mut self, o: &Stats) {
        for (a, b) in self.moments.iter_mut().zip(&o.moments) {
            *a += b;
        }
        self.r_ln_r += o.r_ln_r;
    }

    #[inline]
    fn at(&self, i: usize, j: usize, c: usize) -> f64 {
        self.moments[i * (self.d + 1) * self.k + j * self.k + c]
    }

    /// `R_c = Σ_n r_nc`.
    #[inline]
    pub fn r(&self, c: usize) -> f64 {
        self.at(0, 0, c)
    }

    /// `(Σ_n r_nc x_n)_i`.
    #[inline]
    pub fn s1(&self, c: usize, i: usize) -> f64 {
        -self.at(i + 1, 0, c)
    }

    /// `(Σ_n r_nc x_n x_nᵀ)_ij` for `j <= i`.
    #[inline]
    pub fn s2(&self, c: usize, i: usize, j: usize) -> f64 {
        self.at(i + 1, j + 1, c)
    }
}

/// `(start, end)` of the blocks of `0..n` of width [`BLOCK`].
fn blocks(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n.div_ceil(BLOCK)).map(move |b| (b * BLOCK, ((b + 1) * BLOCK).min(n)))
}

/// The moments of a chunk (`at`: `(d + 1) x rows`, the rows `a` as columns; `resp_t`: `K x
/// rows`) into `st`; `w` is scratch.
fn moments(at: &[f64], d: usize, k: usize, resp_t: &[f64], w: &mut Vec<f64>, st: &mut Stats) {
    let da = d + 1;
    let rows = at.len() / da;
    let wk = da * k;
    w.resize(wk * rows, 0.0);
    let w = &mut w[..wk * rows];
    // Wᵀ[j K + c, n] = a_nj r_nc.
    for (wj, aj) in w.chunks_exact_mut(k * rows).zip(at.chunks_exact(rows)) {
        for (wjc, rc) in wj.chunks_exact_mut(rows).zip(resp_t.chunks_exact(rows)) {
            for ((o, &a), &r) in wjc.iter_mut().zip(aj).zip(rc) {
                *o = a * r;
            }
        }
    }
    let am = MatRef::from_row_major_slice(at, da, rows);
    let wm = MatRef::from_row_major_slice(w, wk, rows);
    for (i0, i1) in blocks(da) {
        // Rows i0..i1 of M need the columns of coordinates j < i1 only.
        let dst = MatMut::from_row_major_slice_mut(&mut st.moments, da, wk).submatrix_mut(
            i0,
            0,
            i1 - i0,
            i1 * k,
        );
        let rhs = wm.subrows(0, i1 * k).transpose();
        matmul(
            dst,
            Accum::Replace,
            am.subrows(i0, i1 - i0),
            rhs,
            1.0,
            Par::Seq,
        );
    }
    clear_upper_simd_state();
}

/// What the row-by-row responsibilities need of `q(θ)`: per component the mean `m_k`
/// (K x d), the inverse Cholesky factor of the expected covariance `(ν_k W_k)⁻¹`,
/// column-packed (K x d(d+1)/2), and the row-independent part of `ln ρ_nk` (Eq. 10.46).
#[derive(Debug, Clone, Copy)]
pub(crate) struct EStepModel<'a> {
    pub d: usize,
    pub means: &'a [f64],
    pub linv: &'a [f64],
    pub log_const: &'a [f64],
}

impl EStepModel<'_> {
    /// Components.
    pub fn k(&self) -> usize {
        self.log_const.len()
    }

    /// `ln ρ_nk` of the row `x` for every k into `out` (Bishop Eq. 10.46): the constant
    /// minus half of `E[(x - μ_k)ᵀ Λ_k (x - μ_k)]`'s data part `ν_k (x - m_k)ᵀ W_k (x -
    /// m_k)` (Eq. 10.64; the `d / β_k` part is in the constant). `y` is scratch of length d.
    #[inline]
    pub fn log_rho(&self, x: &[f64], y: &mut [f64], out: &mut [f64]) {
        let d = self.d;
        let t = tri_len(d);
        for (k, o) in out.iter_mut().enumerate() {
            let m = &self.means[k * d..(k + 1) * d];
            let l = &self.linv[k * t..(k + 1) * t];
            *o = self.log_const[k] - 0.5 * mahalanobis_sq(l, x, m, y);
        }
    }
}

/// The E step's view of `q(θ)` as one matrix `Vᵀ` (d K x (d + 1) row-major, row `j K + k`):
/// `Vᵀ[jK + k, 0] = (b_k)_j`, `Vᵀ[jK + k, 1 + i] = (U_k)_ij`, with `U_k = L_k⁻ᵀ` (upper
/// triangular, `U_k U_kᵀ = ν_k W_k`) and `b_k = m_kᵀ U_k`; `Vᵀ a` for a row `a = [-1, x]`
/// is the whitened residual `(x - m_k)ᵀ U_k` of every component.
pub(crate) struct BlockModel<'a> {
    d: usize,
    k: usize,
    vt: Vec<f64>,
    log_const: &'a [f64],
}

impl<'a> BlockModel<'a> {
    pub fn new(m: &EStepModel<'a>) -> BlockModel<'a> {
        let (d, k) = (m.d, m.k());
        let (t, da) = (tri_len(d), d + 1);
        let mut vt = vec![0.0; d * k * da];
        for c in 0..k {
            let l = &m.linv[c * t..(c + 1) * t];
            let mean = &m.means[c * d..(c + 1) * d];
            for j in 0..d {
                let row = &mut vt[(j * k + c) * da..(j * k + c + 1) * da];
                // (U_c)_ij = (L_c⁻¹)_ji for i <= j: column i of L_c⁻¹ (column-packed).
                for i in 0..=j {
                    row[1 + i] = l[col_start(d, i) + j - i];
                }
                row[0] = (0..=j).map(|i| mean[i] * row[1 + i]).sum();
            }
        }
        BlockModel {
            d,
            k,
            vt,
            log_const: m.log_const,
        }
    }
}

/// Scratch of one worker: the residuals, the log-densities, the responsibilities, the
/// weighted rows (all transposed: one row of the buffer per quantity, one column per data
/// row).
#[derive(Default)]
struct Scratch {
    y: Vec<f64>,
    log_rho: Vec<f64>,
    resp: Vec<f64>,
    w: Vec<f64>,
    max: Vec<f64>,
    sum: Vec<f64>,
}

/// One chunk of the E step on `at` (`(d + 1) x rows`, rows `a = [-1, x]` as columns):
/// responsibilities of its rows and their statistics.
fn chunk_e_step(at: &[f64], m: &BlockModel<'_>, sc: &mut Scratch, st: &mut Stats) {
    let (d, k) = (m.d, m.k);
    let (dk, da) = (d * k, d + 1);
    let rows = at.len() / da;
    let mut ybuf = std::mem::take(&mut sc.y);
    ybuf.resize(dk * rows, 0.0);
    let y = &mut ybuf[..dk * rows];
    let am = MatRef::from_row_major_slice(at, da, rows);
    let vm = MatRef::from_row_major_slice(&m.vt, dk, da);
    for (j0, j1) in blocks(d) {
        // Coordinates j0..j1 use a_0..a_j1 only (U_k is upper triangular).
        let dst = MatMut::from_row_major_slice_mut(y, dk, rows).subrows_mut(j0 * k, (j1 - j0) * k);
        let lhs = vm.submatrix(j0 * k, 0, (j1 - j0) * k, j1 + 1);
        matmul(
            dst,
            Accum::Replace,
            lhs,
            am.subrows(0, j1 + 1),
            1.0,
            Par::Seq,
        );
    }
    clear_upper_simd_state();
    st.r_ln_r = responsibilities_t(k, rows, y, m.log_const, sc);
    sc.y = ybuf;
    moments(at, d, k, &sc.resp[..k * rows], &mut sc.w, st);
}

/// The responsibilities `resp` (K x rows, in `sc.resp`) from the whitened residuals `y`
/// (d K x rows): `ln ρ_k = const_k - ‖y_k‖² / 2`, normalised by log-sum-exp. Returns `Σ r
/// ln r`.
fn responsibilities_t(
    k: usize,
    rows: usize,
    y: &[f64],
    log_const: &[f64],
    sc: &mut Scratch,
) -> f64 {
    let n = k * rows;
    sc.log_rho.clear();
    sc.log_rho.resize(n, 0.0);
    sc.resp.resize(n, 0.0);
    sc.max.clear();
    sc.max.resize(rows, f64::NEG_INFINITY);
    sc.sum.clear();
    sc.sum.resize(rows, 0.0);
    let (lr, resp) = (&mut sc.log_rho[..n], &mut sc.resp[..n]);
    for yj in y.chunks_exact(n) {
        for (q, &v) in lr.iter_mut().zip(yj) {
            *q += v * v;
        }
    }
    for (lc, &c) in lr.chunks_exact_mut(rows).zip(log_const) {
        for (v, mx) in lc.iter_mut().zip(sc.max.iter_mut()) {
            *v = c - 0.5 * *v;
            *mx = mx.max(*v);
        }
    }
    for (ec, lc) in resp.chunks_exact_mut(rows).zip(lr.chunks_exact(rows)) {
        for (((e, &l), &mx), s) in ec.iter_mut().zip(lc).zip(&sc.max).zip(sc.sum.iter_mut()) {
            *e = exp_or_zero(l - mx);
            *s += *e;
        }
    }
    // max ← ln-sum-exp, sum ← 1 / sum.
    for (mx, s) in sc.max.iter_mut().zip(sc.sum.iter_mut()) {
        *mx += s.ln();
        *s = 1.0 / *s;
    }
    let mut r_ln_r = 0.0;
    for (ec, lc) in resp.chunks_exact_mut(rows).zip(lr.chunks_exact(rows)) {
        for (((e, &l), &lse), &inv) in ec.iter_mut().zip(lc).zip(&sc.max).zip(&sc.sum) {
            if *e > 0.0 {
                *e *= inv;
                r_ln_r += *e * (l - lse);
            }
        }
    }
    r_ln_r
}

/// `exp(t)`, or 0 below [`SKIP_LOG_RESP`]. Not inlined, so that the compiler cannot turn
/// the branch into a select that evaluates `exp` for every entry.
#[inline(never)]
fn exp_or_zero(t: f64) -> f64 {
    if t >= SKIP_LOG_RESP { t.exp() } else { 0.0 }
}

/// Sums the chunk statistics in chunk order.
fn reduce(parts: Vec<Stats>, k: usize, d: usize) -> Stats {
    let mut it = parts.into_iter();
    let mut total = it.next().unwrap_or_else(|| Stats::zeros(k, d));
    for p in it {
        total.add(&p);
    }
    total
}

/// The rows of `x` (d columns) as `a = [-1, x]`, stored chunk by chunk ([`CHUNK_ROWS`]
/// rows; the last may be shorter), each chunk transposed to `(d + 1) x rows` row-major: the
/// input of [`EStep::run`] and [`hard_stats`].
pub(crate) fn chunked_transpose(x: &[f64], d: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(x.len() / d * (d + 1));
    for xc in x.chunks(CHUNK_ROWS * d) {
        let rows = xc.len() / d;
        out.extend(std::iter::repeat_n(-1.0, rows));
        for j in 0..d {
            out.extend(xc.chunks_exact(d).map(|r| r[j]));
        }
    }
    out
}

thread_local! {
    /// Each worker thread's buffers, kept across chunks, iterations and fits (no allocation
    /// in the steady state).
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The E step of a fit, with the per-chunk statistics kept from one iteration to the next.
pub(crate) struct EStep {
    parts: Vec<Stats>,
    total: Stats,
}

impl EStep {
    /// For `n` rows, K components, d columns.
    pub fn new(n: usize, k: usize, d: usize) -> EStep {
        EStep {
            parts: vec![Stats::zeros(k, d); n.div_ceil(CHUNK_ROWS)],
            total: Stats::zeros(k, d),
        }
    }

    /// The E step over all rows of `xt` (see [`chunked_transpose`]; centred in a fit): the
    /// statistics of the responsibilities under `m`, the chunks summed in chunk order.
    pub fn run(&mut self, xt: &[f64], m: &EStepModel<'_>) -> &Stats {
        let bm = BlockModel::new(m);
        self.parts
            .par_iter_mut()
            .zip(xt.par_chunks(CHUNK_ROWS * (m.d + 1)))
            .for_each(|(st, xc)| {
                SCRATCH.with(|sc| chunk_e_step(xc, &bm, &mut sc.borrow_mut(), st));
            });
        let total = &mut self.total;
        total.moments.fill(0.0);
        total.r_ln_r = 0.0;
        for p in &self.parts {
            total.add(p);
        }
        &self.total
    }
}

/// Statistics of hard responsibilities (`r_nk = 1` for `k = labels[n]`) of the rows of
/// `xt` (as for [`e_step`]).
pub(crate) fn hard_stats(xt: &[f64], d: usize, labels: &[usize], k: usize) -> Stats {
    let parts: Vec<Stats> = xt
        .par_chunks(CHUNK_ROWS * (d + 1))
        .zip(labels.par_chunks(CHUNK_ROWS))
        .map(|(xc, lc)| {
            let rows = lc.len();
            let mut st = Stats::zeros(k, d);
            let mut resp_t = vec![0.0; k * rows];
            for (r, &c) in lc.iter().enumerate() {
                resp_t[c * rows + r] = 1.0;
            }
            moments(xc, d, k, &resp_t, &mut Vec::new(), &mut st);
            st
        })
        .collect();
    reduce(parts, k, d)
}

/// Responsibilities of every row (n x K), in parallel over fixed chunks.
pub(crate) fn responsibilities(x: &[f64], m: &EStepModel<'_>) -> Vec<f64> {
    let (d, k) = (m.d, m.k());
    let n = x.len() / d;
    let mut out = vec![0.0; n * k];
    out.par_chunks_mut(CHUNK_ROWS * k)
        .zip(x.par_chunks(CHUNK_ROWS * d))
        .for_each(|(oc, xc)| {
            let mut y = vec![0.0; d];
            for (o, row) in oc.chunks_exact_mut(k).zip(xc.chunks_exact(d)) {
                row_proba(m, row, &mut y, o);
            }
        });
    out
}

/// Responsibilities of one row into `out` (length K): `ln ρ` normalised by log-sum-exp, in
/// place. `y` (length d) is scratch; nothing is allocated.
#[inline]
pub(crate) fn row_proba(m: &EStepModel<'_>, x: &[f64], y: &mut [f64], out: &mut [f64]) {
    m.log_rho(x, y, out);
    let max = out.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sum = 0.0;
    for o in out.iter_mut() {
        let t = *o - max;
        *o = if t >= SKIP_LOG_RESP { t.exp() } else { 0.0 };
        sum += *o;
    }
    for o in out.iter_mut() {
        *o /= sum;
    }
}
