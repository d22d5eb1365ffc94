//! One recursion step for many samples at once (Eqs. 5.21-5.26), for planners that grow a
//! tree of paths (Ch. 5, Algs. 5.1-5.2): every Monte Carlo sample drives over its own
//! terrain, so each keeps its own window of recent heights and predicted accelerations,
//! and a new path point advances all of them.
//!
//! [`StepWindows`] holds, per sample, the last `hu` heights (the newest is the current
//! point's) and the last `ha` predicted accelerations; [`NarxModel::step_batch`] predicts
//! the current point's acceleration of every sample from them and shifts it into the
//! window. A step is the same computation as a step of [`NarxModel::predict_mean`] (the
//! same rows, the same weights, the same model calls), so driving a path point by point
//! gives the recursion's values bit for bit (tested).
//!
//! The samples of a step are processed in fixed chunks of 256 in parallel, and within
//! a chunk in blocks of 8 samples whose arithmetic vectorises across the samples
//! (`dpgmm::lanes`, `net::mlp_lanes`): the DENA weights of every sample, then each network
//! on the samples that give it a nonzero weight, then the weighted sums in model order.
//! Every sample gets the operations of the one-row code in the same order, so the values
//! do not depend on the block, the lane, the chunking or the number of threads.
//!
//! Only models whose window ends at the current point can step this way: a lead (heights
//! ahead of the current point) would need the path beyond a tree node, and the LSTM's state
//! is not a window.

use faer::traits::pulp::{Arch, Simd, WithSimd};
use rayon::prelude::*;

use crate::base::{BaseModel, Scratch};
use crate::dena::Dena;
use crate::dpgmm::KeptWeights;
use crate::error::{NarxError, Result};
use crate::lags::Lags;
use crate::model::NarxModel;

/// Most samples per parallel chunk of a step.
const CHUNK: usize = 256;

/// Samples per parallel chunk for a batch of `n`: at least four chunks where that leaves 32 or
/// more samples in each (so that the 200 planning samples of a mission use both cores), at most
/// [`CHUNK`]. A function of `n` only, so the split does not depend on the thread count.
fn chunk_len(n: usize) -> usize {
    n.div_ceil(4).next_multiple_of(8).clamp(32, CHUNK)
}

/// Samples per block of the vectorised kernels (one AVX-512 or two AVX2 registers).
const LANES: usize = 8;

/// Per-sample windows of heights and accelerations (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct StepWindows {
    /// Samples.
    pub n: usize,
    /// Heights kept per sample (the newest is the current point's).
    pub hu: usize,
    /// Accelerations kept per sample.
    pub ha: usize,
    /// `n x hu`, oldest first.
    pub u: Vec<f64>,
    /// `n x ha`, oldest first.
    pub a: Vec<f64>,
}

impl NarxModel {
    /// The window lengths `(hu, ha)` a step needs: the largest `p` and `q` of the model's
    /// rows. Errors for an LSTM or a model with a lead (module docs).
    pub fn step_history(&self) -> Result<(usize, usize)> {
        let lags: Vec<crate::Lags> = match self {
            NarxModel::Single(m) => vec![m.lags()],
            NarxModel::Dena(d) => d
                .models
                .iter()
                .map(|m| m.lags())
                .chain([d.gmm_lags])
                .collect(),
            NarxModel::Lstm { .. } => {
                return Err(NarxError::InvalidInput(
                    "an LSTM cannot be stepped sample by sample on a tree (its state is not a \
                     window of past values); use GP-NARX, NARX-Net or a DENA"
                        .into(),
                ));
            }
        };
        if let Some(l) = lags.iter().find(|l| l.lead > 0) {
            return Err(NarxError::InvalidInput(format!(
                "a model with a lead of {} steps reads heights beyond the current point, which a \
                 tree node does not have; train it with lead 0",
                l.lead
            )));
        }
        let hu = lags.iter().map(|l| l.p).max().unwrap_or(1);
        let ha = lags.iter().map(|l| l.q).max().unwrap_or(1);
        Ok((hu, ha))
    }

    /// Windows for `n` samples that start on flat ground at `height` with zero acceleration
    /// history (the vehicle at rest before the first point), or with the given per-sample
    /// start heights.
    pub fn start_windows(&self, heights: &[f64]) -> Result<StepWindows> {
        let (hu, ha) = self.step_history()?;
        let n = heights.len();
        let mut u = Vec::with_capacity(n * hu);
        for &h in heights {
            u.extend(std::iter::repeat_n(h, hu));
        }
        Ok(StepWindows {
            n,
            hu,
            ha,
            u,
            a: vec![0.0; n * ha],
        })
    }

    /// Moves every sample to its next point, with height `heights[s]`, and predicts its
    /// acceleration there (into `out[s]`, also shifted into the window).
    pub fn step_batch(&self, w: &mut StepWindows, heights: &[f64], out: &mut [f64]) -> Result<()> {
        let (hu, ha) = self.step_history()?;
        if (w.hu, w.ha) != (hu, ha) || w.u.len() != w.n * hu || w.a.len() != w.n * ha {
            return Err(NarxError::InvalidInput(format!(
                "windows of {} heights and {} accelerations per sample, the model needs {hu} \
                 and {ha}",
                w.hu, w.ha
            )));
        }
        if heights.len() != w.n || out.len() != w.n {
            return Err(NarxError::InvalidInput(format!(
                "{} samples, but {} heights and {} outputs given",
                w.n,
                heights.len(),
                out.len()
            )));
        }
        if let Some(s) = heights.iter().position(|h| !h.is_finite()) {
            return Err(NarxError::InvalidInput(format!(
                "height of sample {s} is not finite ({})",
                heights[s]
            )));
        }
        let kw = match self {
            NarxModel::Dena(d) => Some(d.kept_weights()),
            _ => None,
        };
        let chunk = chunk_len(w.n);
        let results: Vec<Result<()>> = w
            .u
            .par_chunks_mut(chunk * hu)
            .zip(w.a.par_chunks_mut(chunk * ha))
            .zip(heights.par_chunks(chunk))
            .zip(out.par_chunks_mut(chunk))
            .map_init(Buffers::default, |b, (((uc, ac), hc), oc)| {
                for (us, &h) in uc.chunks_exact_mut(hu).zip(hc) {
                    push(us, h);
                }
                let c = Chunk { hu, ha, uc, ac, oc };
                match (self, kw) {
                    (NarxModel::Dena(d), Some(kw)) => Arch::new().dispatch(DenaOp { d, kw, c, b }),
                    (NarxModel::Single(m), _) => Arch::new().dispatch(SingleOp { m, c, b }),
                    _ => Err(NarxError::InvalidInput(
                        "an LSTM cannot be stepped sample by sample".into(),
                    )),
                }
            })
            .collect();
        results.into_iter().collect()
    }
}

/// One chunk of a step: the windows (heights already shifted to the new point) and the
/// outputs of its samples.
struct Chunk<'a> {
    hu: usize,
    ha: usize,
    /// `n x hu` heights, the newest the current point's.
    uc: &'a mut [f64],
    /// `n x ha` accelerations.
    ac: &'a mut [f64],
    /// `n` outputs.
    oc: &'a mut [f64],
}

impl Chunk<'_> {
    fn len(&self) -> usize {
        self.oc.len()
    }

    /// The row at `lags` of sample `s` (as `Lags::row_into` makes it from the sample's
    /// series) into `out`.
    #[inline(always)]
    fn row(&self, lags: Lags, s: usize, out: &mut [f64]) {
        let (p, q) = (lags.p, lags.q);
        let us = &self.uc[s * self.hu..(s + 1) * self.hu];
        let as_ = &self.ac[s * self.ha..(s + 1) * self.ha];
        out[..p].copy_from_slice(&us[self.hu - p..]);
        out[p..p + q].copy_from_slice(&as_[self.ha - q..]);
    }

    /// The rows at `lags` of the samples `ss` (at most `L`) into `x`, transposed (`dim x L`,
    /// lane-minor); lanes without a sample are 0.
    #[inline(always)]
    fn rows_t<const L: usize>(&self, lags: Lags, ss: impl Iterator<Item = usize>, x: &mut [f64]) {
        let (p, dim) = (lags.p, lags.dim());
        let x = &mut x[..dim * L];
        x.fill(0.0);
        for (l, s) in ss.enumerate() {
            let us = &self.uc[s * self.hu + self.hu - p..(s + 1) * self.hu];
            let as_ = &self.ac[(s + 1) * self.ha - lags.q..(s + 1) * self.ha];
            for (j, &v) in us.iter().chain(as_).enumerate() {
                x[j * L + l] = v;
            }
        }
    }

    /// Writes sample `s`'s prediction `v` to its output and shifts it into its window.
    #[inline(always)]
    fn put(&mut self, s: usize, v: f64) {
        push(&mut self.ac[s * self.ha..(s + 1) * self.ha], v);
        self.oc[s] = v;
    }
}

/// Shifts the window `w` one place towards its start and puts `v` last (`rotate_left(1)`
/// and a store, without the call to `memmove` that costs more than the move of a few
/// values).
#[inline(always)]
fn push(w: &mut [f64], v: f64) {
    let mut carry = v;
    for x in w.iter_mut().rev() {
        carry = std::mem::replace(x, carry);
    }
}

/// Buffers of one worker's chunks.
#[derive(Default)]
struct Buffers {
    /// Transposed rows of a block.
    x: Vec<f64>,
    /// Scratch of the weights of a block.
    v: Vec<f64>,
    /// Weights of a block (`Q x LANES`).
    wl: Vec<f64>,
    /// Weights of the chunk's samples (`n x Q`).
    w: Vec<f64>,
    /// Model means of the chunk's samples (`n x Q`, set where the weight is nonzero).
    m: Vec<f64>,
    /// Samples of the chunk that use each model (`Q x n`, the first `count[i]` of row `i`).
    idx: Vec<usize>,
    count: Vec<usize>,
    /// Layer outputs of a network on a block.
    acts: Vec<f64>,
    /// One row.
    row: Vec<f64>,
    base: Scratch,
}

impl Buffers {
    fn fit(&mut self, dim: usize) {
        if self.x.len() < dim * LANES {
            self.x.resize(dim * LANES, 0.0);
        }
        if self.row.len() < dim {
            self.row.resize(dim, 0.0);
        }
    }
}

/// A DENA step of one chunk, under SIMD dispatch.
struct DenaOp<'a> {
    d: &'a Dena,
    kw: KeptWeights<'a>,
    c: Chunk<'a>,
    b: &'a mut Buffers,
}

impl WithSimd for DenaOp<'_> {
    type Output = Result<()>;
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Result<()> {
        let DenaOp { d, kw, mut c, b } = self;
        let (n, q) = (c.len(), d.clusters());
        let dim = d.models.iter().map(|m| m.lags().dim()).chain([kw.dim()]);
        b.fit(dim.max().unwrap_or(0));
        b.v.resize(kw.scratch_len() * LANES, 0.0);
        b.wl.resize(q * LANES, 0.0);
        b.w.resize(n * q, 0.0);
        b.m.resize(n * q, 0.0);
        // The weights of every sample (Eqs. 2.21-2.23).
        for s0 in (0..n).step_by(LANES) {
            let s1 = (s0 + LANES).min(n);
            c.rows_t::<LANES>(d.gmm_lags, s0..s1, &mut b.x);
            kw.weights::<S, LANES>(simd, &b.x, &mut b.v, &mut b.wl);
            for (s, ws) in (s0..s1).zip(b.w[s0 * q..s1 * q].chunks_exact_mut(q)) {
                for (i, o) in ws.iter_mut().enumerate() {
                    *o = b.wl[i * LANES + s - s0];
                }
            }
        }
        // The samples that weight each model (without branches: every sample is written,
        // the count advances where the weight is nonzero).
        b.idx.resize(q * n, 0);
        b.count.clear();
        b.count.resize(q, 0);
        for (s, ws) in b.w[..n * q].chunks_exact(q).enumerate() {
            for (i, (&w, c)) in ws.iter().zip(b.count.iter_mut()).enumerate() {
                b.idx[i * n + *c] = s;
                *c += usize::from(w != 0.0);
            }
        }
        // Each model on those samples. Means of unused models stay 0, so that the sums
        // below can add `w m = 0` for them: adding +0 leaves a sum started at +0 unchanged.
        b.m.fill(0.0);
        for (i, model) in d.models.iter().enumerate() {
            let ids = &b.idx[i * n..i * n + b.count[i]];
            match model {
                BaseModel::Net { lags, mlp } if mlp.dim() == lags.dim() => {
                    b.acts.resize(mlp.lanes_scratch_len() * LANES, 0.0);
                    for blk in ids.chunks(LANES) {
                        // A short last block goes in half the lanes (the same values).
                        let m: &[f64] = if blk.len() <= LANES / 2 {
                            c.rows_t::<{ LANES / 2 }>(*lags, blk.iter().copied(), &mut b.x);
                            &mlp.predict_lanes::<{ LANES / 2 }>(&mut b.x, &mut b.acts)
                        } else {
                            c.rows_t::<LANES>(*lags, blk.iter().copied(), &mut b.x);
                            &mlp.predict_lanes::<LANES>(&mut b.x, &mut b.acts)
                        };
                        for (&s, &v) in blk.iter().zip(m) {
                            b.m[s * q + i] = v;
                        }
                    }
                }
                _ => {
                    let lags = model.lags();
                    for &s in ids {
                        let r = &mut b.row[..lags.dim()];
                        c.row(lags, s, r);
                        b.m[s * q + i] = model.mean(r, &mut b.base)?;
                    }
                }
            }
        }
        // The weighted sums (Eq. 2.24), in model order as the recursion adds them.
        for s in 0..n {
            let mut acc = 0.0;
            for (&w, &m) in b.w[s * q..(s + 1) * q].iter().zip(&b.m[s * q..(s + 1) * q]) {
                acc += w * m;
            }
            c.put(s, acc);
        }
        Ok(())
    }
}

/// A step of one chunk for a single model, under SIMD dispatch.
struct SingleOp<'a> {
    m: &'a BaseModel,
    c: Chunk<'a>,
    b: &'a mut Buffers,
}

impl WithSimd for SingleOp<'_> {
    type Output = Result<()>;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> Result<()> {
        let SingleOp { m, mut c, b } = self;
        let (n, lags) = (c.len(), m.lags());
        b.fit(lags.dim());
        match m {
            BaseModel::Net { mlp, .. } if mlp.dim() == lags.dim() => {
                b.acts.resize(mlp.lanes_scratch_len() * LANES, 0.0);
                for s0 in (0..n).step_by(LANES) {
                    let s1 = (s0 + LANES).min(n);
                    c.rows_t::<LANES>(lags, s0..s1, &mut b.x);
                    let v = mlp.predict_lanes::<LANES>(&mut b.x, &mut b.acts);
                    for (s, &v) in (s0..s1).zip(&v) {
                        c.put(s, v);
                    }
                }
            }
            _ => {
                for s in 0..n {
                    let r = &mut b.row[..lags.dim()];
                    c.row(lags, s, r);
                    let v = m.mean(r, &mut b.base)?;
                    c.put(s, v);
                }
            }
        }
        Ok(())
    }
}
