//! Partition of the training rows into overlapping clusters (Sec. 2.2.1): the overlap rule
//! of Eq. 2.15, the minimum cluster size of Eq. 2.18, and the ensemble cut-off of Eq. 2.23
//! that shares the overlap rule's threshold.

use serde::{Deserialize, Serialize};

/// Options of the partition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PartitionRule {
    /// Numerator `c` of the threshold `c / (Q - 1)` of Eqs. 2.15 and 2.23 (default 0.05).
    pub overlap: f64,
    /// Smallest cluster as a fraction of the rows; `None` (default) is Eq. 2.18's
    /// `L(x_c,i) > N_T / Q`.
    pub min_fraction: Option<f64>,
    /// Components with an expected weight above this are the effective clusters
    /// (default 0.01).
    pub effective_weight: f64,
}

impl Default for PartitionRule {
    fn default() -> Self {
        PartitionRule {
            overlap: 0.05,
            min_fraction: None,
            effective_weight: 0.01,
        }
    }
}

impl PartitionRule {
    /// The threshold `c / (Q - 1)` of Eqs. 2.15 and 2.23 for `q` clusters (0 for one
    /// cluster: it takes every row and every weight).
    pub fn threshold(&self, q: usize) -> f64 {
        if q <= 1 {
            0.0
        } else {
            self.overlap / (q - 1) as f64
        }
    }

    /// Smallest allowed cluster of `n` rows among `q`: one more than `n / q` (Eq. 2.18's
    /// strict inequality), or `ceil(min_fraction n)`; never more than `n`.
    pub fn min_size(&self, n: usize, q: usize) -> usize {
        let m = match self.min_fraction {
            None => n / q.max(1) + 1,
            Some(f) => (f * n as f64).ceil() as usize,
        };
        m.min(n)
    }
}

/// The components whose weight exceeds `threshold`, in component order.
pub fn effective_components(weights: &[f64], threshold: f64) -> Vec<usize> {
    let kept: Vec<usize> = (0..weights.len())
        .filter(|&k| weights[k] > threshold)
        .collect();
    if kept.is_empty() {
        // Every weight at or below the threshold cannot happen for weights that sum to one
        // and a threshold below 1 / K; keep the heaviest so that there is a cluster.
        let best = (0..weights.len())
            .max_by(|&i, &j| weights[i].total_cmp(&weights[j]))
            .unwrap_or(0);
        return vec![best];
    }
    kept
}

/// Responsibilities over the kept components, renormalised to sum to one per row
/// (`resp` is `n x K`, the result `n x Q`). `P(x_T,j, i | theta)` of Eq. 2.15.
pub fn restrict(resp: &[f64], k: usize, kept: &[usize]) -> Vec<f64> {
    let q = kept.len();
    let n = resp.len() / k.max(1);
    let mut out = vec![0.0; n * q];
    for (row, o) in resp.chunks_exact(k).zip(out.chunks_exact_mut(q)) {
        let s: f64 = kept.iter().map(|&c| row[c]).sum();
        for (oi, &c) in o.iter_mut().zip(kept) {
            *oi = if s > 0.0 { row[c] / s } else { 1.0 / q as f64 };
        }
    }
    out
}

/// The ensemble weights of Eqs. 2.22-2.23 from the cluster probabilities `p` of one input
/// (in place): probabilities below `threshold` are set to zero and the rest renormalised.
/// At least the largest survives (for `Q >= 2` it is at least `1 / Q`, above the threshold).
#[inline]
pub fn cut_weights(p: &mut [f64], threshold: f64) {
    let best = p.iter().cloned().fold(0.0, f64::max);
    let mut s = 0.0;
    for x in p.iter_mut() {
        if *x < threshold && *x < best {
            *x = 0.0;
        }
        s += *x;
    }
    if s > 0.0 {
        for x in p.iter_mut() {
            *x /= s;
        }
    }
}

/// The rows of each cluster.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    /// Row indices of each cluster, ascending (Eq. 2.16).
    pub members: Vec<Vec<usize>>,
    /// Rows added to each cluster by the minimum-size rule (Eq. 2.18).
    pub topped_up: Vec<usize>,
    /// The threshold used (Eq. 2.15).
    pub threshold: f64,
}

/// Partitions `n` rows with cluster probabilities `p` (`n x q`, rows summing to one):
/// row `j` joins cluster `i` when `p_ji >= c / (q - 1)` (Eq. 2.15); a cluster smaller than
/// [`PartitionRule::min_size`] takes the non-member rows of highest `p_ji` (its nearest rows
/// in probability, ties by row index) until it is large enough (Eq. 2.18). Every row is in
/// at least one cluster (its most probable one), so the union is the whole set (Eq. 2.17).
pub fn partition(p: &[f64], q: usize, rule: &PartitionRule) -> Partition {
    let n = p.len() / q.max(1);
    let threshold = rule.threshold(q);
    let min = rule.min_size(n, q);
    let mut members = Vec::with_capacity(q);
    let mut topped_up = Vec::with_capacity(q);
    for i in 0..q {
        let mut m: Vec<usize> = (0..n)
            .filter(|&j| {
                let row = &p[j * q..(j + 1) * q];
                row[i] >= threshold || is_argmax(row, i)
            })
            .collect();
        let mut added = 0;
        if m.len() < min {
            let mut inside = vec![false; n];
            for &j in &m {
                inside[j] = true;
            }
            let mut rest: Vec<usize> = (0..n).filter(|&j| !inside[j]).collect();
            rest.sort_by(|&a, &b| p[b * q + i].total_cmp(&p[a * q + i]).then(a.cmp(&b)));
            added = min - m.len();
            m.extend_from_slice(&rest[..added]);
            m.sort_unstable();
        }
        members.push(m);
        topped_up.push(added);
    }
    Partition {
        members,
        topped_up,
        threshold,
    }
}

/// Whether `i` is the first index of the row's largest value.
fn is_argmax(row: &[f64], i: usize) -> bool {
    let mut best = 0;
    for k in 1..row.len() {
        if row[k] > row[best] {
            best = k;
        }
    }
    best == i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_overlap_rule_and_the_minimum_size() {
        // Three clusters: threshold 0.05 / 2 = 0.025; minimum size 10 / 3 + 1 = 4.
        let p = [
            [0.97, 0.03, 0.0],
            [0.9, 0.1, 0.0],
            [0.98, 0.0, 0.02],
            [0.5, 0.5, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.99, 0.01],
            [0.0, 0.6, 0.4],
            [0.0, 0.2, 0.8],
            [0.01, 0.0, 0.99],
            [0.3, 0.3, 0.4],
        ];
        let flat: Vec<f64> = p.iter().flatten().copied().collect();
        let part = partition(&flat, 3, &PartitionRule::default());
        assert_eq!(part.threshold, 0.025);
        assert_eq!(part.members[0], vec![0, 1, 2, 3, 9]);
        assert_eq!(part.members[1], vec![0, 1, 3, 4, 5, 6, 7, 9]);
        // Cluster 2 has 6, 7, 8, 9 by the threshold (0.4, 0.8, 0.99, 0.4): 4 rows, enough.
        assert_eq!(part.members[2], vec![6, 7, 8, 9]);
        assert_eq!(part.topped_up, vec![0, 0, 0]);
        // A stricter minimum (6 rows) tops cluster 2 up with its next most probable rows,
        // 2 (0.02) and 5 (0.01).
        let rule = PartitionRule {
            min_fraction: Some(0.6),
            ..PartitionRule::default()
        };
        let part = partition(&flat, 3, &rule);
        assert_eq!(part.members[2], vec![2, 5, 6, 7, 8, 9]);
        assert_eq!(part.topped_up[2], 2);
    }

    #[test]
    fn cut_weights_follow_eq_2_23() {
        let mut w = [0.7, 0.29, 0.01];
        cut_weights(&mut w, 0.025);
        assert_eq!(w[2], 0.0);
        assert!((w[0] - 0.7 / 0.99).abs() < 1e-15 && (w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let mut one = [1.0];
        cut_weights(&mut one, 0.0);
        assert_eq!(one, [1.0]);
    }

    #[test]
    fn restriction_renormalises_over_the_kept_components() {
        let resp = [0.5, 0.3, 0.2, 0.0, 0.6, 0.4];
        let r = restrict(&resp, 3, &[0, 1]);
        assert!((r[0] - 0.625).abs() < 1e-15 && (r[1] - 0.375).abs() < 1e-15);
        assert_eq!(&r[2..], &[0.0, 1.0]);
        assert_eq!(effective_components(&[0.5, 0.005, 0.495], 0.01), vec![0, 2]);
    }
}
