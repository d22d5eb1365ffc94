//! Variances of points that are predicted again and again while the model grows one point at
//! a time (the re-predicted rows of an active-learning loop), at `O(n)` per added point
//! instead of `O(n^2)`.
//!
//! The universal Kriging variance of [`Gp`] needs the whitened correlation column
//! `w = L^-1 r` of the query point (`r_i = k(x, x_i)`, `L` the Cholesky factor of `R`). When
//! [`Gp::add_point`] grows the factor by one row (`L' = [L 0; l^T d]`), the leading block is
//! unchanged, so `w'` is `w` with one more entry, `w_n = (r_n - l^T w) / d`: forward
//! substitution simply continues. A [`VarianceCache`] keeps `w` per query point (by a caller's
//! key) and extends it by the rows the factor gained since; everything after `w` (`|w|^2`,
//! `Ft^T w - f` and its small solve) is recomputed, `O(n p)`.
//!
//! *Validity.* A cached `w` is a prefix of the current one only while the factor has grown by
//! one-row updates since it was computed. Each factorisation (fit, build, reload, the
//! refactorising branch of [`Gp::add_point`], and every clone, whose later updates may
//! differ) gets a fresh lineage number; a cache built under another lineage is emptied
//! before use. Keys must name the same point from call to call (a key given a different
//! point is an error the cache cannot see: the caller owns the mapping).
//!
//! *Rounding.* The extended `w` equals the blocked solve of [`Gp::predict_into`] to
//! rounding (the same operations in a different order), so the variances agree to about
//! `1e-15 sigma^2`; the results do not depend on the thread count.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use super::Gp;
use crate::error::Result;
use crate::linalg;
use crate::simd;

/// Source of lineage numbers (see the module docs). Only equality matters.
static NEXT_LINEAGE: AtomicU64 = AtomicU64::new(1);

/// A factorisation's identity: cloning gives a new one, so two models never share a lineage
/// after either changes.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct Lineage(u64);

impl Lineage {
    pub(crate) fn fresh() -> Lineage {
        Lineage(NEXT_LINEAGE.fetch_add(1, Ordering::Relaxed))
    }
}

impl Clone for Lineage {
    fn clone(&self) -> Lineage {
        Lineage::fresh()
    }
}

/// Calls a cached point may go unrequested before its entry is dropped: a point that comes
/// back after a longer gap is recomputed from scratch.
const KEEP_CALLS: u64 = 8;

/// A cached whitened column: `w` (its length is the model size it was computed for) and the
/// call that last used it.
#[derive(Debug, Clone)]
struct Entry {
    w: Vec<f64>,
    used: u64,
}

/// Whitened correlation columns of query points, by key, for
/// [`Gp::predict_variance_cached`] (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct VarianceCache {
    lineage: u64,
    calls: u64,
    entries: HashMap<usize, Entry>,
}

impl VarianceCache {
    /// An empty cache.
    pub fn new() -> VarianceCache {
        VarianceCache::default()
    }

    /// Points cached.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no point is cached.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

impl Gp {
    /// Variances at the raw points `x` (row-major, `keys.len()` points, `var.len() ==
    /// keys.len()`), reusing and extending `cache`'s whitened columns under `keys` (see the
    /// module docs); equal to the variances of [`Gp::predict_into`] to rounding. A key
    /// repeated within one call is computed afresh each time.
    pub fn predict_variance_cached(
        &self,
        x: &[f64],
        keys: &[usize],
        cache: &mut VarianceCache,
        var: &mut [f64],
    ) -> Result<()> {
        self.check_query(x, keys.len(), Some(var.len()))?;
        if cache.lineage != self.lineage.0 {
            cache.entries.clear();
            cache.lineage = self.lineage.0;
        }
        cache.calls += 1;
        let n = self.n;
        // A column more than half the model behind is recomputed whole: extending it would
        // cost as much and need a larger copy of the factor's rows.
        let mut work: Vec<(usize, Vec<f64>)> = keys
            .iter()
            .map(|k| {
                let w = cache
                    .entries
                    .remove(k)
                    .map(|e| e.w)
                    .filter(|w| w.len() <= n && 2 * (n - w.len()) <= n)
                    .unwrap_or_default();
                (*k, w)
            })
            .collect();
        let lo = work
            .iter()
            .map(|(_, w)| w.len())
            .filter(|&m| m > 0)
            .min()
            .unwrap_or(n);
        let rows = FactorRows::copy(self, lo);
        let d = self.d;
        work.par_iter_mut()
            .zip(x.par_chunks(d))
            .zip(var.par_iter_mut())
            .for_each_init(
                || Buffers::new(d, self.gls.beta.len()),
                |b, (((_, w), xq), v)| *v = self.cached_one(xq, w, &rows, b),
            );
        let now = cache.calls;
        for (k, w) in work {
            cache.entries.insert(k, Entry { w, used: now });
        }
        cache.entries.retain(|_, e| now - e.used < KEEP_CALLS);
        Ok(())
    }

    /// The variance at one raw point `xq`, extending (or computing) its whitened column `w`.
    fn cached_one(&self, xq: &[f64], w: &mut Vec<f64>, rows: &FactorRows, b: &mut Buffers) -> f64 {
        let (n, d) = (self.n, self.d);
        let hyp = &self.hyper;
        hyp.input_scaler.apply(xq, &mut b.u);
        for k in 0..d {
            b.q[k] = b.u[k] / hyp.lengths[k];
        }
        let m = w.len();
        w.resize(n, 0.0);
        simd::corr_col(hyp.kernel, &self.zt, n, &b.q, m, &mut w[m..]);
        if m == 0 {
            linalg::solve_lower_vec(self.l.as_ref(), w);
        } else {
            for k in m..n {
                let (lrow, diag) = rows.row(k);
                w[k] = (w[k] - simd::dot(lrow, &w[..k])) / diag;
            }
        }
        hyp.trend.basis(&b.u, &mut b.f);
        self.whitened_variance(w, &b.f, &mut b.t)
    }

    /// `sigma^2 [1 - |w|^2 + |Lg^-1 (Ft^T w - f)|^2]` (raw units) for a whitened column `w`
    /// and trend basis `f`; `t` is scratch of the trend's size.
    pub(super) fn whitened_variance(&self, w: &[f64], f: &[f64], t: &mut [f64]) -> f64 {
        let p = self.gls.beta.len();
        let os = &self.hyper.output_scaler;
        let s2 = self.gls.sigma2 * os.std * os.std;
        let qn = simd::dot(w, w);
        for (a, (ta, fa)) in t.iter_mut().zip(f).enumerate() {
            *ta = simd::dot(linalg::col(&self.gls.ft, a), w) - fa;
        }
        linalg::small_solve_lower(&self.gls.lg, p, t);
        let wn: f64 = t.iter().map(|v| v * v).sum();
        (s2 * (1.0 - qn + wn)).max(0.0)
    }
}

/// Rows `lo..n` of the Cholesky factor, each as its strictly lower part followed by its
/// diagonal, contiguous (the factor is column-major, so its rows are strided).
struct FactorRows {
    lo: usize,
    data: Vec<f64>,
}

impl FactorRows {
    fn copy(gp: &Gp, lo: usize) -> FactorRows {
        let n = gp.n;
        let mut data = Vec::with_capacity((lo..n).map(|k| k + 1).sum());
        for k in lo..n {
            data.extend((0..=k).map(|j| gp.l[(k, j)]));
        }
        FactorRows { lo, data }
    }

    /// Row `k`'s strictly lower part and its diagonal.
    fn row(&self, k: usize) -> (&[f64], f64) {
        // Rows lo..k take (lo + 1) + ... + k entries before row k.
        let start = (k - self.lo) * (k + self.lo + 1) / 2;
        (&self.data[start..start + k], self.data[start + k])
    }
}

/// Per-worker buffers of [`Gp::cached_one`].
struct Buffers {
    u: Vec<f64>,
    q: Vec<f64>,
    f: Vec<f64>,
    t: Vec<f64>,
}

impl Buffers {
    fn new(d: usize, p: usize) -> Buffers {
        Buffers {
            u: vec![0.0; d],
            q: vec![0.0; d],
            f: vec![0.0; p],
            t: vec![0.0; p],
        }
    }
}
