//! Helpers of [`super::PathFilter`]: stream numbers, resampling's reordering, weights and
//! weighted quantiles.

use rayon::prelude::*;

/// What a stream of the filter's domain draws ([`stream_key`]).
#[derive(Clone, Copy)]
pub(super) enum Draw {
    Resample = 0,
    MoveNormal = 1,
    MoveUniform = 2,
}

/// Stream number of a draw at step `c`: `c` in the top 24 bits, the kind in the next 2,
/// then the move `m` (8 bits), the moved field's index `i` among the point's inputs (10
/// bits) and the finished point `q` of that field (20 bits, as `PathFields` allows).
pub(super) fn stream_key(c: usize, kind: Draw, m: usize, i: usize, q: usize) -> u64 {
    ((c as u64) << 40) | ((kind as u64) << 38) | ((m as u64) << 30) | ((i as u64) << 20) | q as u64
}

/// Reorders `data`, blocks of `idx.len()` particles (point-major histories), into the
/// order of `idx` (resampling's ancestors): gathered into `scratch`, which then becomes
/// `data` (the old buffer is kept as the next call's scratch, so no memory is allocated
/// once the buffers have grown); blocks in parallel.
pub(super) fn permute(data: &mut Vec<f64>, scratch: &mut Vec<f64>, idx: &[usize]) {
    let block = idx.len();
    scratch.resize(data.len(), 0.0);
    scratch
        .par_chunks_mut(block)
        .zip(data.par_chunks(block))
        .for_each(|(dst, old)| {
            for (d, &j) in dst.iter_mut().zip(idx) {
                *d = old[j];
            }
        });
    std::mem::swap(data, scratch);
}

pub(super) fn normalise(log_w: &[f64]) -> Vec<f64> {
    let m = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = log_w.iter().map(|l| (l - m).exp()).collect();
    let s: f64 = w.iter().sum();
    w.into_iter().map(|v| v / s).collect()
}

/// Weighted 2.5 % and 97.5 % quantiles of column `k`.
pub(super) fn weighted_ci95(x: &[f64], d: usize, k: usize, w: &[f64]) -> (f64, f64) {
    let mut v: Vec<(f64, f64)> = x.chunks(d).map(|r| r[k]).zip(w.iter().copied()).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let q = |p: f64| {
        let mut cum = 0.0;
        for &(val, wj) in &v {
            cum += wj;
            if cum >= p {
                return val;
            }
        }
        v.last().map_or(f64::NAN, |t| t.0)
    };
    (q(0.025), q(0.975))
}
