//! k-means for the initial responsibilities: k-means++ seeding (Arthur & Vassilvitskii
//! 2007) from a seeded ChaCha8 generator, then Lloyd iterations until no label changes.
//! The assignment step runs in parallel over fixed chunks; the centre update is sequential,
//! so the labels do not depend on the number of threads.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::estep::CHUNK_ROWS;

/// Most Lloyd iterations per run.
const MAX_LLOYD: usize = 300;

#[inline]
fn dist_sq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// k-means++: the first centre uniformly, each next one with probability proportional to
/// the squared distance to the nearest centre chosen so far. Returns `min(k, n)` centres
/// (fewer when the data has fewer distinct rows).
fn seed_centres(x: &[f64], n: usize, d: usize, k: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut centres = Vec::with_capacity(k * d);
    let first = rng.random_range(0..n);
    centres.extend_from_slice(&x[first * d..(first + 1) * d]);
    let mut near: Vec<f64> = x
        .chunks_exact(d)
        .map(|r| dist_sq(r, &centres[..d]))
        .collect();
    while centres.len() < k * d {
        let total: f64 = near.iter().sum();
        if !(total > 0.0) {
            break;
        }
        let mut u = rng.random::<f64>() * total;
        let mut pick = n - 1;
        for (i, &w) in near.iter().enumerate() {
            if u < w {
                pick = i;
                break;
            }
            u -= w;
        }
        let c = x[pick * d..(pick + 1) * d].to_vec();
        for (v, r) in near.iter_mut().zip(x.chunks_exact(d)) {
            *v = v.min(dist_sq(r, &c));
        }
        centres.extend_from_slice(&c);
    }
    centres
}

/// Nearest centre of every row and the total squared distance (summed in chunk order).
fn assign(x: &[f64], d: usize, centres: &[f64], labels: &mut [usize]) -> f64 {
    let parts: Vec<f64> = labels
        .par_chunks_mut(CHUNK_ROWS)
        .zip(x.par_chunks(CHUNK_ROWS * d))
        .map(|(lc, xc)| {
            let mut inertia = 0.0;
            for (l, row) in lc.iter_mut().zip(xc.chunks_exact(d)) {
                let (mut best, mut best_d) = (0, f64::INFINITY);
                for (c, centre) in centres.chunks_exact(d).enumerate() {
                    let dd = dist_sq(row, centre);
                    if dd < best_d {
                        best = c;
                        best_d = dd;
                    }
                }
                *l = best;
                inertia += best_d;
            }
            inertia
        })
        .collect();
    parts.iter().sum()
}

/// One k-means run: labels and inertia.
fn run_once(x: &[f64], n: usize, d: usize, k: usize, rng: &mut ChaCha8Rng) -> (Vec<usize>, f64) {
    let mut centres = seed_centres(x, n, d, k, rng);
    let kc = centres.len() / d;
    let mut labels = vec![usize::MAX; n];
    let mut prev = vec![usize::MAX; n];
    let mut inertia = assign(x, d, &centres, &mut labels);
    for _ in 0..MAX_LLOYD {
        if labels == prev {
            break;
        }
        let mut sums = vec![0.0; kc * d];
        let mut counts = vec![0usize; kc];
        for (row, &l) in x.chunks_exact(d).zip(&labels) {
            counts[l] += 1;
            for (s, &v) in sums[l * d..(l + 1) * d].iter_mut().zip(row) {
                *s += v;
            }
        }
        for c in 0..kc {
            // An empty cluster keeps its centre.
            if counts[c] > 0 {
                for j in 0..d {
                    centres[c * d + j] = sums[c * d + j] / counts[c] as f64;
                }
            }
        }
        prev.copy_from_slice(&labels);
        inertia = assign(x, d, &centres, &mut labels);
    }
    (labels, inertia)
}

/// Labels (each below `k`) of the best of `restarts` k-means runs.
pub(crate) fn kmeans_labels(
    x: &[f64],
    n: usize,
    d: usize,
    k: usize,
    restarts: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<usize> {
    let mut best: Option<(Vec<usize>, f64)> = None;
    for _ in 0..restarts.max(1) {
        let (labels, inertia) = run_once(x, n, d, k, rng);
        if best.as_ref().is_none_or(|(_, b)| inertia < *b) {
            best = Some((labels, inertia));
        }
    }
    best.map(|(l, _)| l).unwrap_or_else(|| vec![0; n])
}

/// k-means labels of the `n` rows of `x` (row-major `n x d`): k-means++ seeding from a
/// ChaCha8 generator seeded with `seed`, Lloyd iterations until no label changes (at most
/// 300), best of `restarts` runs by within-cluster sum of squares. This is the
/// initialisation [`super::Init::KMeans`] uses (with the fit's seed); exposed so that the
/// same labels can be handed to another implementation.
///
/// Errors: the data checks of [`super::DpGmm::fit`]; `k` or `restarts` of 0.
pub fn kmeans(
    x: &[f64],
    n: usize,
    d: usize,
    k: usize,
    restarts: usize,
    seed: u64,
) -> crate::error::Result<Vec<usize>> {
    use rand::SeedableRng;
    super::params::check_data(x, n, d)?;
    if k == 0 {
        return Err(crate::error::bad_param("k", "must be at least 1"));
    }
    if restarts == 0 {
        return Err(crate::error::bad_param("restarts", "must be at least 1"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(kmeans_labels(x, n, d, k, restarts, &mut rng))
}
