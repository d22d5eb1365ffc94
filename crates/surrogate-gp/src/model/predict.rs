//! Batched prediction of the Kriging mean and variance (Eqs. 3.20, 4.11): cross-correlations
//! of a chunk of query points as an `n x m` matrix, one blocked triangular solve (BLAS-3,
//! faer's AVX-512 kernels where the CPU has them) for the whole chunk, chunks of a fixed
//! size in parallel with rayon.
//!
//! *Reproducibility.* Every chunk runs the same sequential code whichever thread takes it, so
//! nothing depends on the number of threads. The mean of a point is its own sequence of
//! operations (correlation column and its dot product with `alpha`), so it is the same bits
//! whether the point is predicted alone or in any batch. The variance goes through the
//! chunk's triangular solve, whose rounding may depend on the point's column within its
//! chunk: predicting a point alone and inside a batch can differ in the last bits of the
//! variance (about `1e-15 sigma^2`), never between runs of the same call.

use super::Gp;
use crate::error::{GpError, Result};
use crate::simd;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Mat, Par};
use rayon::prelude::*;

/// Query points per chunk (columns of one triangular solve).
const CHUNK: usize = 256;

thread_local! {
    /// This thread's buffers for a batch of one chunk.
    static SCRATCH: std::cell::RefCell<PredictScratch> =
        std::cell::RefCell::new(PredictScratch::new());
}

/// Means and variances of the latent response at a batch of points (raw output units).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// `mu(x)` of Eq. 4.11 at each point.
    pub mean: Vec<f64>,
    /// `sigma^2(x)` of Eq. 4.11 at each point (the universal Kriging variance, `>= 0`).
    pub variance: Vec<f64>,
}

impl Prediction {
    /// Standard deviations `sigma(x)`.
    pub fn std(&self) -> Vec<f64> {
        self.variance.iter().map(|v| v.sqrt()).collect()
    }
}

/// Reusable buffers for [`Gp::predict_into_with`] and [`Gp::predict_mean_into_with`]: hold
/// one per worker in a hot loop so that prediction allocates nothing after the first call.
#[derive(Debug, Clone)]
pub struct PredictScratch {
    r: Mat<f64>,
    fstar: Vec<f64>,
    u: Vec<f64>,
    q: Vec<f64>,
    w: Vec<f64>,
    /// Scaled queries of a mean-only chunk, column-major.
    qt: Vec<f64>,
    /// One correlation column (mean-only chunks of few points).
    col: Vec<f64>,
}

impl Default for PredictScratch {
    fn default() -> Self {
        PredictScratch::new()
    }
}

impl PredictScratch {
    /// Empty buffers; they grow to the model's size on first use.
    pub fn new() -> Self {
        PredictScratch {
            r: Mat::zeros(0, 0),
            fstar: Vec::new(),
            u: Vec::new(),
            q: Vec::new(),
            w: Vec::new(),
            qt: Vec::new(),
            col: Vec::new(),
        }
    }

    /// Buffers for a model of `n` points in `d` dimensions with `p` trend terms; the
    /// correlation matrix only when variances are wanted.
    fn fit_to(&mut self, n: usize, d: usize, p: usize, variance: bool) {
        if variance && (self.r.nrows() != n || self.r.ncols() != CHUNK) {
            self.r = Mat::zeros(n, CHUNK);
        }
        self.fstar.resize(p * CHUNK, 0.0);
        self.u.resize(d, 0.0);
        self.q.resize(d, 0.0);
        self.w.resize(p, 0.0);
    }
}

impl Gp {
    /// Mean and variance at the `m = x.len() / d` raw points in `x` (row-major), in parallel.
    pub fn predict(&self, x: &[f64]) -> Result<Prediction> {
        let m = x.len() / self.d;
        let mut mean = vec![0.0; m];
        let mut variance = vec![0.0; m];
        self.predict_into(x, &mut mean, &mut variance)?;
        Ok(Prediction { mean, variance })
    }

    /// Mean and variance at one raw point (length `d`); the mean is bit-identical to any
    /// batch prediction of the same point, the variance equal to rounding.
    pub fn predict_one(&self, x: &[f64]) -> Result<(f64, f64)> {
        let (mut m, mut v) = ([0.0], [0.0]);
        self.predict_into_with(x, &mut m, &mut v, &mut PredictScratch::new())?;
        Ok((m[0], v[0]))
    }

    /// Batched mean and variance into caller buffers (`mean.len() == var.len() ==
    /// x.len() / d`), parallel over fixed chunks of query points.
    pub fn predict_into(&self, x: &[f64], mean: &mut [f64], var: &mut [f64]) -> Result<()> {
        self.check_query(x, mean.len(), Some(var.len()))?;
        if mean.len() <= CHUNK {
            // One chunk: on this thread, with its buffers (a caller's parallel loop of small
            // batches then neither waits on the pool nor allocates).
            SCRATCH.with_borrow_mut(|s| self.chunk(x, mean, Some(var), s));
            return Ok(());
        }
        let d = self.d;
        x.par_chunks(CHUNK * d)
            .zip(mean.par_chunks_mut(CHUNK))
            .zip(var.par_chunks_mut(CHUNK))
            .for_each_init(PredictScratch::new, |s, ((xc, mc), vc)| {
                self.chunk(xc, mc, Some(vc), s)
            });
        Ok(())
    }

    /// Batched mean only (no triangular solve), parallel over chunks; the same bits as the
    /// means of [`Gp::predict_into`].
    pub fn predict_mean_into(&self, x: &[f64], mean: &mut [f64]) -> Result<()> {
        self.check_query(x, mean.len(), None)?;
        if mean.len() <= CHUNK {
            SCRATCH.with_borrow_mut(|s| self.chunk(x, mean, None, s));
            return Ok(());
        }
        let d = self.d;
        x.par_chunks(CHUNK * d)
            .zip(mean.par_chunks_mut(CHUNK))
            .for_each_init(PredictScratch::new, |s, (xc, mc)| {
                self.chunk(xc, mc, None, s)
            });
        Ok(())
    }

    /// Sequential [`Gp::predict_into`] with caller-held buffers (for callers that
    /// parallelise themselves, e.g. one Monte Carlo chunk per task). Uses the same chunk
    /// partition as [`Gp::predict_into`], hence gives the same bits.
    pub fn predict_into_with(
        &self,
        x: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        scratch: &mut PredictScratch,
    ) -> Result<()> {
        self.check_query(x, mean.len(), Some(var.len()))?;
        let d = self.d;
        for ((xc, mc), vc) in x
            .chunks(CHUNK * d)
            .zip(mean.chunks_mut(CHUNK))
            .zip(var.chunks_mut(CHUNK))
        {
            self.chunk(xc, mc, Some(vc), scratch);
        }
        Ok(())
    }

    /// Sequential [`Gp::predict_mean_into`] with caller-held buffers.
    pub fn predict_mean_into_with(
        &self,
        x: &[f64],
        mean: &mut [f64],
        scratch: &mut PredictScratch,
    ) -> Result<()> {
        self.check_query(x, mean.len(), None)?;
        let d = self.d;
        for (xc, mc) in x.chunks(CHUNK * d).zip(mean.chunks_mut(CHUNK)) {
            self.chunk(xc, mc, None, scratch);
        }
        Ok(())
    }

    /// Sizes and finiteness of a query.
    pub(super) fn check_query(&self, x: &[f64], n_mean: usize, n_var: Option<usize>) -> Result<()> {
        let d = self.d;
        if x.len() % d != 0 {
            return Err(GpError::DimensionMismatch {
                what: "query points x (a multiple of d values)",
                expected: (x.len() / d + 1) * d,
                got: x.len(),
            });
        }
        let m = x.len() / d;
        for got in std::iter::once(n_mean).chain(n_var) {
            if got != m {
                return Err(GpError::DimensionMismatch {
                    what: "output buffer (one entry per query point)",
                    expected: m,
                    got,
                });
            }
        }
        super::validate::check_points(x, m, d)
    }
}

/// Mean-only chunks of at most this many points take the column-by-column path: the
/// block path pads its queries to a multiple of 16 (a single query, as in a recursive
/// prediction, would cost 16 columns). Both give the same bits.
const FEW_QUERIES: usize = 4;

impl Gp {
    /// Predicts one chunk of at most [`CHUNK`] points.
    fn chunk(&self, x: &[f64], mean: &mut [f64], var: Option<&mut [f64]>, s: &mut PredictScratch) {
        let (n, d) = (self.n, self.d);
        let p = self.gls.beta.len();
        let m = mean.len();
        s.fit_to(n, d, p, var.is_some());
        let hyp = &self.hyper;
        if var.is_none() && m > FEW_QUERIES {
            // Mean only: the scaled queries column-major, then all correlations and their
            // dot products with alpha in one pass vectorised over the queries (the same bits
            // as the column-by-column path below).
            let stride = simd::query_stride(m);
            s.qt.clear();
            s.qt.resize(d * stride, 0.0);
            for j in 0..m {
                hyp.input_scaler.apply(&x[j * d..(j + 1) * d], &mut s.u);
                for k in 0..d {
                    s.qt[k * stride + j] = s.u[k] / hyp.lengths[k];
                }
                let f = &mut s.fstar[j * p..(j + 1) * p];
                hyp.trend.basis(&s.u, f);
            }
            simd::corr_dot_block(hyp.kernel, &self.zt, n, &s.qt, &self.gls.alpha, mean);
            for (j, mj) in mean.iter_mut().enumerate() {
                let f = &s.fstar[j * p..(j + 1) * p];
                let fb: f64 = f.iter().zip(&self.gls.beta).map(|(a, b)| a * b).sum();
                *mj = (fb + *mj) * hyp.output_scaler.std + hyp.output_scaler.mean;
            }
            return;
        }
        for j in 0..m {
            hyp.input_scaler.apply(&x[j * d..(j + 1) * d], &mut s.u);
            for k in 0..d {
                s.q[k] = s.u[k] / hyp.lengths[k];
            }
            let f = &mut s.fstar[j * p..(j + 1) * p];
            hyp.trend.basis(&s.u, f);
            let col = if var.is_some() {
                s.r.col_as_slice_mut(j)
            } else {
                s.col.resize(n, 0.0);
                &mut s.col[..]
            };
            let ra = simd::corr_col_dot(hyp.kernel, &self.zt, n, &s.q, col, &self.gls.alpha);
            let fb: f64 = f.iter().zip(&self.gls.beta).map(|(a, b)| a * b).sum();
            mean[j] = (fb + ra) * hyp.output_scaler.std + hyp.output_scaler.mean;
        }
        let Some(var) = var else {
            return;
        };
        solve_lower_triangular_in_place(self.l.as_ref(), s.r.as_mut().subcols_mut(0, m), Par::Seq);
        simd::clear_upper_simd_state();
        for (j, v) in var.iter_mut().enumerate() {
            let f = &s.fstar[j * p..(j + 1) * p];
            *v = self.whitened_variance(s.r.col_as_slice(j), f, &mut s.w);
        }
    }
}
