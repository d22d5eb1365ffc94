//! The RRT* iteration of Sec. 5.1.3: sample, steer, choose the cheapest feasible parent among
//! the neighbours (within the radius of Eq. 5.2, or the `ceil(k_rrt ln n)` nearest nodes),
//! insert, rewire; and [`rrt_star`], which validates the input, runs the iterations and
//! collects the result.

use std::time::Instant;

use kiddo::SquaredEuclidean;

use super::near::{Near, Neighbourhood, SAME};
use super::sample::Sampler;
use super::tree::{NONE, Tree, dist};
use super::workspace::Workspace;
use super::{EdgeConstraint, Neighbours, RrtOptions, RrtResult, TreeNode};
use crate::error::{PlanError, Result};

/// A rewire must lower a node's cost by more than this.
const GAIN: f64 = 1e-12;
/// The clock is read once per this many iterations.
const CLOCK_EVERY: usize = 256;

struct Run<'a, W: ?Sized, C: EdgeConstraint + ?Sized> {
    ws: &'a W,
    c: &'a C,
    tree: Tree<C::State>,
    sampler: Sampler,
    range: f64,
    /// How the near set is found.
    hood: Neighbourhood,
    /// The near set, reused from iteration to iteration.
    near: Vec<Near>,
    /// The part of the near set worth checking (sorted), reused too.
    cand: Vec<Near>,
}

impl<W: Workspace + ?Sized, C: EdgeConstraint + ?Sized> Run<'_, W, C> {
    /// Fills `self.near` with the neighbour set of `p` ([`Neighbourhood::gather`]), with
    /// their distance to `p`. Returns a node within [`SAME`] of `p`, if any.
    fn gather(&mut self, p: [f64; 2]) -> Option<usize> {
        self.hood.gather(&self.tree, p, &mut self.near)
    }

    /// One iteration.
    fn step(&mut self) {
        let Some(xr) = self.sampler.next(self.ws, self.tree.best) else {
            return;
        };
        let nn = self.tree.kd.nearest_one::<SquaredEuclidean>(&xr);
        let xn_id = nn.item as usize;
        let xn = self.tree.pos[xn_id];
        let d = dist(xn, xr);
        if d < SAME {
            // The sample is a node already: try to give that node a cheaper parent.
            self.gather(xn);
            self.improve(xn_id);
            return;
        }
        let new = if d <= self.range {
            xr
        } else {
            let s = self.range / d;
            [xn[0] + s * (xr[0] - xn[0]), xn[1] + s * (xr[1] - xn[1])]
        };
        if !self.ws.segment_free(xn, new) {
            return;
        }
        let Some(s_nearest) = self.c.extend(&self.tree.states[xn_id], xn, new) else {
            return;
        };
        if let Some(same) = self.gather(new) {
            self.improve(same);
            return;
        }
        // Choose the parent: cheapest first, lazily checked; the nearest node (already
        // checked) wins the ties and everything costlier.
        let len_n = dist(xn, new);
        let via_nearest = self.tree.cost[xn_id] + len_n;
        self.cand.clear();
        for nb in &mut self.near {
            nb.key = self.tree.cost[nb.id] + nb.d;
            if nb.key < via_nearest && nb.id != xn_id {
                self.cand.push(*nb);
            }
        }
        self.cand
            .sort_unstable_by(|a, b| a.key.total_cmp(&b.key).then(a.id.cmp(&b.id)));
        let mut parent = (xn_id, len_n, s_nearest);
        for nb in &self.cand {
            if !self.ws.segment_free(self.tree.pos[nb.id], new) {
                continue;
            }
            if let Some(s) = self
                .c
                .extend(&self.tree.states[nb.id], self.tree.pos[nb.id], new)
            {
                parent = (nb.id, nb.d, s);
                break;
            }
        }
        let id = self.tree.push(new, parent.0, parent.1, parent.2);
        self.rewire(id);
    }

    /// Offers `x` as the parent of every node of the near set (nearest first, i.e. ascending
    /// by the cost they would get) for which that is cheaper.
    fn rewire(&mut self, x: usize) {
        // Costs only decrease during the rewiring and cost(x) stays put (x is no descendant
        // of the nodes it adopts), so a node that does not pass the test now never will.
        let cx = self.tree.cost[x];
        self.cand.clear();
        for nb in &self.near {
            if nb.id != x && cx + nb.d < self.tree.cost[nb.id] - GAIN {
                self.cand.push(*nb);
            }
        }
        self.cand
            .sort_unstable_by(|a, b| a.d.total_cmp(&b.d).then(a.id.cmp(&b.id)));
        let px = self.tree.pos[x];
        for k in 0..self.cand.len() {
            let nb = self.cand[k];
            // Costs change as rewires go on: read them fresh.
            let through = self.tree.cost[x] + nb.d;
            if through < self.tree.cost[nb.id] - GAIN
                && self.ws.segment_free(px, self.tree.pos[nb.id])
            {
                self.tree.reparent(self.c, nb.id, x, nb.d);
            }
        }
    }

    /// `x` was sampled again: re-parent it to the cheapest feasible node of the near set if
    /// that lowers its cost, and if it does, rewire the near set through it.
    fn improve(&mut self, x: usize) {
        if self.tree.parent[x] == NONE {
            return;
        }
        let px = self.tree.pos[x];
        self.near.retain(|nb| nb.id != x);
        let cx = self.tree.cost[x];
        self.cand.clear();
        for nb in &mut self.near {
            // Distances to x itself (the near set may have been gathered around a point
            // within SAME of it): edge lengths always come from the two nodes' positions.
            nb.d = dist(self.tree.pos[nb.id], px);
            nb.key = self.tree.cost[nb.id] + nb.d;
            if nb.key < cx - GAIN {
                self.cand.push(*nb);
            }
        }
        self.cand
            .sort_unstable_by(|a, b| a.key.total_cmp(&b.key).then(a.id.cmp(&b.id)));
        let mut better = false;
        for k in 0..self.cand.len() {
            let nb = self.cand[k];
            if self.ws.segment_free(self.tree.pos[nb.id], px)
                && self.tree.reparent(self.c, x, nb.id, nb.d)
            {
                better = true;
                break;
            }
        }
        if better {
            self.rewire(x);
        }
    }
}

/// Checks the workspace and endpoints, and returns `gamma` (unused, and not computed, with
/// [`Neighbours::KNearest`]).
fn check_input<W: Workspace + ?Sized>(
    ws: &W,
    start: [f64; 2],
    goal: [f64; 2],
    opts: &RrtOptions,
) -> Result<f64> {
    opts.check()?;
    let [x0, y0, x1, y1] = ws.bounds();
    if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) || !(x0 < x1) || !(y0 < y1) {
        return Err(PlanError::InvalidOption(format!(
            "the workspace bounds [{x0}, {y0}, {x1}, {y1}] are not a finite rectangle"
        )));
    }
    for (which, p) in [("start", start), ("goal", goal)] {
        if let Some(detail) = ws.point_problem(p) {
            return Err(PlanError::BadEndpoint {
                which: which.into(),
                detail,
            });
        }
    }
    if opts.neighbours == Neighbours::KNearest {
        // gamma is not used (nor the free area computed).
        return Ok(opts.gamma.unwrap_or(0.0));
    }
    match opts.gamma {
        Some(g) => Ok(g),
        None => {
            let a = ws.free_area();
            if !(a > 0.0 && a.is_finite()) {
                return Err(PlanError::InvalidOption(format!(
                    "the workspace's free area is {a}, so the default RRT* gamma (Eq. 5.2) is \
                     undefined: give gamma explicitly"
                )));
            }
            Ok(RrtOptions::default_gamma(a))
        }
    }
}

/// RRT* from `start` to `goal` in `ws` under `constraint` (dissertation Sec. 5.1.3; by
/// [`RrtOptions::neighbours`], the neighbours are the nodes within the radius of Eq. 5.2,
/// `r = min(gamma (ln G / G)^(1/2), range)` with `G` the current node count, or the
/// `k = ceil(k_rrt ln G)` nearest nodes of k-nearest RRT*, see [`Neighbours`]).
///
/// Errors: an option out of range ([`RrtOptions::check`]), bounds that are not a finite
/// rectangle, a start or goal that is not a free point of `ws` (`BadEndpoint` with `which`
/// "start" or "goal"), or no free area for the default gamma. Not reaching the goal is not an
/// error: the result then has an empty path and an infinite cost (see
/// [`RrtResult::into_path`]). When the start already lies in the goal region the result is
/// the one-node path at once, without iterations.
///
/// Without a time limit, the same options and seed give the same result on every machine; a
/// time limit (checked every 256 iterations) makes the result depend on the machine's speed.
pub fn rrt_star<W, C>(
    ws: &W,
    constraint: &C,
    start: [f64; 2],
    goal: [f64; 2],
    opts: &RrtOptions,
) -> Result<RrtResult<C::State>>
where
    W: Workspace + ?Sized,
    C: EdgeConstraint + ?Sized,
{
    let gamma = check_input(ws, start, goal, opts)?;
    let t0 = Instant::now();
    let goal_tol = opts.goal_radius.max(SAME);
    // Grown as needed beyond this (a time-limited run may be given usize::MAX iterations).
    let cap = opts.iterations.saturating_add(1).min(1 << 16);
    let tree = Tree::new(start, constraint.root(start), goal, goal_tol, cap);
    let mut run = Run {
        ws,
        c: constraint,
        tree,
        sampler: Sampler::new(opts.seed, ws.bounds(), start, goal, opts),
        range: opts.range,
        hood: Neighbourhood::new(opts.neighbours, gamma, opts.range),
        near: Vec::new(),
        cand: Vec::new(),
    };
    let mut history = Vec::new();
    let mut done = 0;
    if run.tree.best.is_finite() {
        history.push((0, run.tree.best));
    } else {
        let mut last = f64::INFINITY;
        while done < opts.iterations {
            if done % CLOCK_EVERY == 0
                && done > 0
                && opts
                    .time_limit
                    .is_some_and(|t| t0.elapsed().as_secs_f64() >= t)
            {
                break;
            }
            run.step();
            done += 1;
            let best = run.tree.best;
            if best != last || (opts.history_every > 0 && done % opts.history_every == 0) {
                history.push((done, best));
                last = best;
            }
        }
        if history.last().is_none_or(|&(i, _)| i != done) {
            history.push((done, run.tree.best));
        }
    }
    let Run { tree, sampler, .. } = run;
    let path = tree.best_node.map(|b| tree.path_to(b)).unwrap_or_default();
    let goal_state = tree.best_node.map(|b| tree.states[b].clone());
    let nodes: Vec<TreeNode> = (0..tree.len())
        .map(|i| TreeNode {
            p: tree.pos[i],
            parent: (tree.parent[i] != NONE).then_some(tree.parent[i]),
            cost: tree.cost[i],
        })
        .collect();
    Ok(RrtResult {
        path,
        cost: tree.best,
        goal_state,
        best_cost_history: history,
        iterations: done,
        nodes: nodes.len(),
        rejected_samples: sampler.rejected,
        elapsed_s: t0.elapsed().as_secs_f64(),
        tree: nodes,
        states: tree.states,
        goal_nodes: tree.goal_nodes,
    })
}
