//! The exact assignment baseline: the Hungarian method (shortest augmenting paths with
//! potentials, O(n^2 m)) on a cost matrix, and its use on all-pairs shortest paths to give
//! the optimal pairing of starts and goals that the multi-vehicle Physarum is judged by.

use crate::error::{PlanError, Result};
use crate::graph::Graph;
use crate::search::{ShortestPath, all_pairs};

/// The optimal assignment of `n` rows to distinct columns of an `n x m` cost matrix
/// (`n <= m`): `(column of each row, total cost)`. Infinite entries are forbidden pairs;
/// errors when no assignment avoids them or the matrix is ragged or has NaN.
pub fn hungarian(cost: &[Vec<f64>]) -> Result<(Vec<usize>, f64)> {
    let n = cost.len();
    if n == 0 {
        return Ok((Vec::new(), 0.0));
    }
    let m = cost[0].len();
    if cost.iter().any(|r| r.len() != m) || m < n {
        return Err(PlanError::InvalidOption(format!(
            "assignment needs a rectangular matrix with at least as many columns as rows ({n} rows)"
        )));
    }
    if cost
        .iter()
        .flatten()
        .any(|c| c.is_nan() || *c == f64::NEG_INFINITY)
    {
        return Err(PlanError::InvalidOption(
            "assignment costs hold NaN or -inf".into(),
        ));
    }
    // Forbidden pairs cost more than any assignment of allowed pairs.
    let finite_sum: f64 = cost
        .iter()
        .flatten()
        .filter(|c| c.is_finite())
        .map(|c| c.abs())
        .sum();
    let big = 1.0 + 2.0 * finite_sum;
    let c = |i: usize, j: usize| {
        if cost[i][j].is_finite() {
            cost[i][j]
        } else {
            big
        }
    };
    // 1-based potentials u (rows), v (columns); p[j] = row matched to column j.
    let (mut u, mut v) = (vec![0.0; n + 1], vec![0.0; m + 1]);
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let cur = c(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut col = vec![0usize; n];
    for j in 1..=m {
        if p[j] != 0 {
            col[p[j] - 1] = j - 1;
        }
    }
    let mut total = 0.0;
    for (i, &j) in col.iter().enumerate() {
        if !cost[i][j].is_finite() {
            return Err(PlanError::NoPath {
                from: format!("start {}", i + 1),
                to: "every goal left to it".into(),
                detail: "no assignment reaches a goal from every start".into(),
            });
        }
        total += cost[i][j];
    }
    Ok((col, total))
}

/// The optimal pairing of starts with goals and the paths it uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// Goal index of each start.
    pub goal_of_start: Vec<usize>,
    /// Shortest path of each start to its goal.
    pub paths: Vec<ShortestPath>,
    /// Sum of the path lengths.
    pub total: f64,
}

/// All-pairs Dijkstra between `starts` and `goals` (as many goals as starts) and the
/// Hungarian optimum on the lengths.
pub fn optimal_assignment(g: &Graph, starts: &[usize], goals: &[usize]) -> Result<Assignment> {
    if starts.len() != goals.len() {
        return Err(PlanError::InvalidOption(format!(
            "{} starts and {} goals: give as many goals as starts",
            starts.len(),
            goals.len()
        )));
    }
    let mut table = all_pairs(g, starts, goals)?;
    let cost: Vec<Vec<f64>> = table
        .iter()
        .map(|r| {
            r.iter()
                .map(|p| p.as_ref().map_or(f64::INFINITY, |p| p.length))
                .collect()
        })
        .collect();
    let (goal_of_start, total) = hungarian(&cost)?;
    let paths = goal_of_start
        .iter()
        .enumerate()
        .map(|(i, &j)| table[i][j].take().expect("finite cost has a path"))
        .collect();
    Ok(Assignment {
        goal_of_start,
        paths,
        total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every permutation of `0..n`.
    fn permutations(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for p in permutations(n - 1) {
            for k in 0..=p.len() {
                let mut q = p.clone();
                q.insert(k, n - 1);
                out.push(q);
            }
        }
        out
    }

    #[test]
    fn hungarian_equals_brute_force_on_random_square_matrices() {
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in 1..=6 {
            for _ in 0..20 {
                let cost: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..n).map(|_| (next() * 100.0).round()).collect())
                    .collect();
                let best = permutations(n)
                    .iter()
                    .map(|p| p.iter().enumerate().map(|(i, &j)| cost[i][j]).sum::<f64>())
                    .fold(f64::INFINITY, f64::min);
                let (col, total) = hungarian(&cost).expect("assignment");
                let sum: f64 = col.iter().enumerate().map(|(i, &j)| cost[i][j]).sum();
                assert_eq!(sum, total);
                assert_eq!(total, best, "n {n}: {cost:?}");
            }
        }
    }

    #[test]
    fn forbidden_pairs_are_avoided_or_reported() {
        let inf = f64::INFINITY;
        let (col, total) = hungarian(&[vec![1.0, inf], vec![inf, 2.0]]).expect("feasible");
        assert_eq!((col, total), (vec![0, 1], 3.0));
        let err = hungarian(&[vec![1.0, inf], vec![1.0, inf]]).expect_err("infeasible");
        assert!(err.to_string().contains("no assignment"), "{err}");
    }
}
