//! Several vehicles from a settled multi-source run by flow decomposition.
//!
//! With unit inflow at every start and unit outflow at every goal (Eq. 4.29) the settled
//! fluxes are a cheapest transport of one unit from each start to the goals. Split into
//! start-to-goal paths (each following the flux downhill), they give a fractional
//! assignment; every pair it uses has a shortest path among its flux-carrying edges, so a
//! perfect matching within those pairs (chosen by the Hungarian method on their lengths) is
//! an optimal assignment, and the decomposed paths are the vehicles' shortest paths. This
//! replaces the greedy read-out of Eq. 4.30 ([`super::plan_multi_eq430`]), which can pair a
//! start with another vehicle's goal where flows merge or split.

use crate::assign::hungarian;
use crate::error::{PlanError, Result};
use crate::graph::Graph;

use super::{MultiPlan, Physarum, outflow};

/// Remaining supply or demand below this is rounding, not flow.
const EPS: f64 = 1e-6;

/// One piece of the decomposition: `amount` of start `i`'s unit goes to goal `j` along
/// `path`.
struct Piece {
    i: usize,
    j: usize,
    path: Vec<usize>,
}

/// Splits the signed fluxes `flow` into start-to-goal paths.
fn decompose(g: &Graph, flow: &[f64], starts: &[usize], goals: &[usize]) -> Result<Vec<Piece>> {
    let mut r = flow.to_vec();
    let mut demand = vec![1.0; goals.len()];
    let mut pieces = Vec::new();
    for (i, &s) in starts.iter().enumerate() {
        let mut supply = 1.0;
        let mut guard = 0;
        while supply > EPS {
            guard += 1;
            if guard > g.edge_count() + 2 {
                break;
            }
            // Widest step downhill until a goal with demand left.
            let mut path = vec![s];
            let mut v = s;
            let mut width = supply;
            let j = loop {
                if let Some(j) = goals
                    .iter()
                    .position(|&t| t == v)
                    .filter(|&j| demand[j] > EPS)
                {
                    break Some(j);
                }
                let best = g
                    .neighbours(v)
                    .iter()
                    .map(|&(w, k)| (outflow(g, &r, k as usize, v), w as usize))
                    .filter(|&(f, _)| f > 0.0)
                    .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
                match best {
                    Some((f, w)) if path.len() <= g.node_count() => {
                        width = width.min(f);
                        path.push(w);
                        v = w;
                    }
                    _ => break None,
                }
            };
            let Some(j) = j else { break };
            let amount = width.min(demand[j]);
            for w in path.windows(2) {
                let k = g.edge_between(w[0], w[1]).expect("path edges exist");
                if g.edges()[k].a as usize == w[0] {
                    r[k] -= amount;
                } else {
                    r[k] += amount;
                }
            }
            supply -= amount;
            demand[j] -= amount;
            pieces.push(Piece { i, j, path });
        }
        if supply > 1e-3 {
            return Err(PlanError::NoPath {
                from: format!("start {}", i + 1),
                to: "the goals".into(),
                detail: format!(
                    "only {:.3} of its unit of flow reaches a goal; the run may not have settled",
                    1.0 - supply
                ),
            });
        }
    }
    Ok(pieces)
}

/// Several vehicles (Eq. 4.29) read off by flow decomposition (see the module docs).
pub fn plan_multi(
    solver: &mut Physarum<'_>,
    starts: &[usize],
    goals: &[usize],
) -> Result<MultiPlan> {
    let run = solver.solve(starts, goals)?;
    let g = solver.graph;
    let pieces = decompose(g, &solver.q, starts, goals)?;
    let n = starts.len();
    let mut best: Vec<Vec<Option<(f64, usize)>>> = vec![vec![None; n]; n];
    for (p, piece) in pieces.iter().enumerate() {
        let len = g.path_length(&piece.path)?;
        let cell = &mut best[piece.i][piece.j];
        if cell.is_none_or(|(l, _)| len < l) {
            *cell = Some((len, p));
        }
    }
    let cost: Vec<Vec<f64>> = best
        .iter()
        .map(|row| {
            row.iter()
                .map(|c| c.map_or(f64::INFINITY, |(l, _)| l))
                .collect()
        })
        .collect();
    let (goal_of_start, total) = hungarian(&cost)?;
    let mut paths = Vec::with_capacity(n);
    let mut lengths = Vec::with_capacity(n);
    for (i, &j) in goal_of_start.iter().enumerate() {
        let (len, p) = best[i][j].expect("the matching uses pairs with flow");
        paths.push(pieces[p].path.clone());
        lengths.push(len);
    }
    Ok(MultiPlan {
        goal_of_start,
        paths,
        lengths,
        total,
        run,
    })
}
