//! RRT* (dissertation Sec. 5.1.3): a sampling-based planner that grows a tree of straight,
//! collision-free edges from the start and rewires it so that every node keeps the cheapest
//! parent found so far; the cost of the best path to the goal never increases and tends to the
//! optimum as the tree grows (Karaman & Frazzoli 2011).
//!
//! One iteration: draw a free sample (the goal itself with probability `goal_bias`, otherwise
//! uniform in the bounds or, with `informed`, in the ellipse of points that could still
//! shorten the best path), steer from the nearest node towards it by at most `range`, and, if
//! the edge is free and the [`EdgeConstraint`] accepts it, pick among the new node's
//! neighbours the parent that gives it the lowest cost; then offer the new node as a parent
//! to each of those neighbours (rewiring). The neighbours are, by [`Neighbours`], either
//!
//! - ([`Neighbours::Radius`], the default) the nodes within the radius of Eq. 5.2,
//!   `r = gamma (ln G / G)^(1/dim)`, with `G` the node count and `dim = 2`, capped at
//!   `range`; or
//! - ([`Neighbours::KNearest`]) the `k = ceil(k_rrt ln G)` nearest nodes, with
//!   `k_rrt = 1.1 e (1 + 1/dim)` ([`K_RRT`]), at any distance (Karaman & Frazzoli 2011,
//!   Alg. 6 and Thm. 38, "k-nearest RRT*"; OMPL's default). Only the step towards a sample
//!   is capped at `range`, so while the tree is sparse its edges can be much longer than the
//!   step, and the path straightens sooner.
//!
//! Every candidate edge to or from a neighbour is checked against the workspace and the
//! constraint in both modes.
//!
//! Edge costs are Euclidean lengths. The [`EdgeConstraint`] hook lets the reliability
//! planners of Ch. 5 reuse the same tree: each node carries a state (e.g. the survival of
//! every Monte Carlo sample along the path so far), a node is only added or re-parented when
//! the constraint accepts the path, and a rewire is only kept when the whole re-parented
//! subtree still satisfies it.
//!
//! Files: `workspace` (obstacles), `tree` (the tree, re-parenting with state and cost
//! propagation), `near` (the neighbour sets), `planner` (the iteration), `sample` (uniform
//! and informed sampling), `oracle` (exact shortest paths among discs, for tests and
//! benchmarks).

use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result};

mod near;
pub mod oracle;
mod planner;
pub mod reliable;
mod sample;
pub mod shortcut;
mod tree;
pub mod workspace;

#[cfg(test)]
mod tests;

pub use planner::rrt_star;
pub use reliable::{AccelCheck, NodeReliability, Reliable, SpeedCheck};
pub use shortcut::shortcut;
pub use workspace::{Disc, Obstacles, Polygon, Workspace};

/// The constant `k_rrt` of k-nearest RRT* ([`Neighbours::KNearest`]): 1.1 times Karaman &
/// Frazzoli's bound `k_rrt* = e (1 + 1/d)` with `d = 2` (2011, Thm. 38), the same margin as
/// the default `gamma` (and OMPL's `rewireFactor` of 1.1); about 4.4852.
pub const K_RRT: f64 = 1.1 * std::f64::consts::E * (1.0 + 1.0 / 2.0);

/// How the neighbours of a new (or sampled again) node are chosen: the candidate parents and
/// the nodes offered the new node as their parent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Neighbours {
    /// The nodes within the shrinking radius of Eq. 5.2,
    /// `r = min(gamma (ln n / n)^(1/2), range)` with `n` the node count
    /// ([`RrtOptions::neighbour_radius`]).
    #[default]
    Radius,
    /// The `k = ceil(k_rrt ln n)` nearest nodes, `n` the node count and
    /// `k_rrt = 1.1 e (1 + 1/d)`, `d = 2` ([`K_RRT`], [`RrtOptions::neighbour_count`]):
    /// k-nearest RRT* (Karaman & Frazzoli 2011, Alg. 6 and Thm. 38). The neighbours' edges
    /// are not capped at `range` (only the step towards a sample is), and `gamma` is not
    /// used.
    KNearest,
}

impl Neighbours {
    /// The name used in files and on the command line: `radius` or `k-nearest`.
    pub fn name(self) -> &'static str {
        match self {
            Neighbours::Radius => "radius",
            Neighbours::KNearest => "k-nearest",
        }
    }
}

/// What a node carries besides its position and cost, e.g. the per-sample survival of the
/// reliability planners, and the rule that decides whether a path may be extended.
///
/// `extend` must be a pure function of its arguments: the planner relies on it to re-check
/// (or, for a zero-sized `State`, to skip re-checking) the descendants of a re-parented node.
pub trait EdgeConstraint: Sync {
    /// The per-node state.
    type State: Clone + Send + Sync;
    /// State at the start.
    fn root(&self, start: [f64; 2]) -> Self::State;
    /// State after driving from `from` (whose state is `parent`) straight to `to`; `None` when
    /// the path to `to` violates the constraint.
    fn extend(&self, parent: &Self::State, from: [f64; 2], to: [f64; 2]) -> Option<Self::State>;

    /// The state of a node after a rewire upstream changed its parent's state to `parent`;
    /// `old` is the node's state before (its edge `from -> to` is unchanged). Must equal
    /// `extend(parent, from, to)`; a constraint may use `old` to skip work that depends on
    /// the edge alone. The default calls `extend`.
    fn reextend(
        &self,
        parent: &Self::State,
        from: [f64; 2],
        to: [f64; 2],
        old: &Self::State,
    ) -> Option<Self::State> {
        let _ = old;
        self.extend(parent, from, to)
    }

    /// The most descendants a rewire may re-check (`None`: any number). A constraint whose
    /// states depend on the whole path (a NARX recursion) bounds the cost of one rewire this
    /// way: rewires of larger subtrees are skipped, so every state stays exact and only
    /// some improvements are given up.
    fn max_rewire_subtree(&self) -> Option<usize> {
        None
    }
}

/// Plain RRT*: no state, every edge is accepted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unconstrained;

impl EdgeConstraint for Unconstrained {
    type State = ();
    fn root(&self, _start: [f64; 2]) {}
    fn extend(&self, _parent: &(), _from: [f64; 2], _to: [f64; 2]) -> Option<()> {
        Some(())
    }
}

/// Options of [`rrt_star`].
///
/// With `time_limit: None` a run is fully determined by the seed and the options. A time
/// limit makes the number of iterations done, and so the result, depend on the machine's
/// speed and load; the iteration budget does not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RrtOptions {
    /// Iterations (samples drawn), at least 1.
    pub iterations: usize,
    /// Stop after this many seconds of wall time (checked every 256 iterations); `None` for
    /// no limit. Must be > 0.
    pub time_limit: Option<f64>,
    /// Longest edge grown towards a sample (the steering step), > 0.
    pub range: f64,
    /// Probability that a sample is the goal itself, in `[0, 1)`.
    pub goal_bias: f64,
    /// Nodes within this distance of the goal reach it; 0 means only a node at the goal
    /// (within 1e-9).
    pub goal_radius: f64,
    /// How the neighbour set is chosen: the radius of Eq. 5.2 (the default) or the
    /// `ceil(k_rrt ln n)` nearest nodes (k-nearest RRT*), see [`Neighbours`].
    pub neighbours: Neighbours,
    /// The constant `gamma` of Eq. 5.2 ([`Neighbours::Radius`] only); `None` for 1.1 times
    /// Karaman & Frazzoli's bound `gamma* = 2 (1 + 1/d)^(1/d) (free_area / pi)^(1/d)`
    /// (d = 2), see [`RrtOptions::default_gamma`].
    pub gamma: Option<f64>,
    /// Once a path is known, sample uniformly in the prolate ellipse with foci at the start
    /// and goal and transverse diameter equal to the best cost (plus `goal_radius`), where
    /// every point that can still shorten the path lies (Gammell et al. 2014, informed RRT*);
    /// samples outside the bounds are rejected. The neighbour radius (by default) stays that
    /// of Eq. 5.2 for the whole free area, so as the samples crowd into a thinning ellipse the
    /// near sets grow and iterations get slower (in the ten-disc bench, about 120,000 informed
    /// against 210,000 plain iterations in 1 s), but each one does more good (0.01 % above
    /// the optimum after 1 s against 0.05 %).
    pub informed: bool,
    /// Seed of the sampler (ChaCha8).
    pub seed: u64,
    /// Also record the best cost every this many iterations (0: only when it changes, and at
    /// the last iteration).
    pub history_every: usize,
}

impl Default for RrtOptions {
    fn default() -> Self {
        RrtOptions {
            iterations: 20_000,
            time_limit: None,
            range: 5.0,
            goal_bias: 0.05,
            goal_radius: 0.0,
            neighbours: Neighbours::Radius,
            gamma: None,
            informed: false,
            seed: 0,
            history_every: 0,
        }
    }
}

impl RrtOptions {
    /// Checks every option's range; the message names the option and its value.
    pub fn check(&self) -> Result<()> {
        let bad = |msg: String| Err(PlanError::InvalidOption(msg));
        if self.iterations == 0 {
            return bad("RRT* iterations must be at least 1 (got 0)".into());
        }
        if let Some(t) = self.time_limit.filter(|t| !(*t > 0.0 && t.is_finite())) {
            return bad(format!(
                "RRT* time limit must be a finite number of seconds > 0 (got {t}); leave it \
                 out for no limit"
            ));
        }
        if !(self.range > 0.0 && self.range.is_finite()) {
            return bad(format!(
                "RRT* range (longest step) must be a finite number > 0 (got {})",
                self.range
            ));
        }
        if !(self.goal_bias >= 0.0 && self.goal_bias < 1.0) {
            return bad(format!(
                "RRT* goal bias must lie in [0, 1) (got {})",
                self.goal_bias
            ));
        }
        if !(self.goal_radius >= 0.0 && self.goal_radius.is_finite()) {
            return bad(format!(
                "RRT* goal radius must be a finite number >= 0 (got {})",
                self.goal_radius
            ));
        }
        if let Some(g) = self.gamma.filter(|g| !(*g > 0.0 && g.is_finite())) {
            return bad(format!(
                "RRT* gamma (Eq. 5.2) must be a finite number > 0 (got {g}); leave it out \
                 for the default"
            ));
        }
        Ok(())
    }

    /// The default `gamma` of Eq. 5.2 for a free area: `1.1 gamma*` with
    /// `gamma* = 2 (1 + 1/d)^(1/d) (free_area / zeta_d)^(1/d)`, `d = 2` and `zeta_2 = pi` the
    /// area of the unit disc (Karaman & Frazzoli 2011, Thm. 38).
    pub fn default_gamma(free_area: f64) -> f64 {
        let d = 2.0_f64;
        1.1 * 2.0 * (1.0 + 1.0 / d).powf(1.0 / d) * (free_area / std::f64::consts::PI).powf(1.0 / d)
    }

    /// The neighbour radius of Eq. 5.2 for `n` nodes, `min(gamma (ln n / n)^(1/2), range)`
    /// (0 for a single node).
    pub fn neighbour_radius(gamma: f64, range: f64, n: usize) -> f64 {
        if n < 2 {
            return 0.0;
        }
        let nf = n as f64;
        (gamma * (nf.ln() / nf).sqrt()).min(range)
    }

    /// The size of the k-nearest neighbour set for `n` nodes, `k = ceil(k_rrt ln n)` with
    /// `k_rrt` = [`K_RRT`] (0 for a single node; Karaman & Frazzoli 2011, Alg. 6).
    pub fn neighbour_count(n: usize) -> usize {
        if n < 2 {
            return 0;
        }
        (K_RRT * (n as f64).ln()).ceil() as usize
    }
}

/// One node of the final tree (for figures).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TreeNode {
    /// Position.
    pub p: [f64; 2],
    /// Parent node (index into the tree), `None` for the root (the start).
    pub parent: Option<usize>,
    /// Length of the tree path from the start.
    pub cost: f64,
}

/// What [`rrt_star`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RrtResult<S> {
    /// From the start to the best node in the goal region; empty when none was reached.
    pub path: Vec<[f64; 2]>,
    /// Length of `path`, `INFINITY` when none was found.
    pub cost: f64,
    /// State of the path's last node.
    pub goal_state: Option<S>,
    /// `(iteration, best cost)` each time the best cost changed (iteration 0: before the
    /// first sample), and at the last iteration done.
    pub best_cost_history: Vec<(usize, f64)>,
    /// Iterations done.
    pub iterations: usize,
    /// Nodes in the tree.
    pub nodes: usize,
    /// Samples rejected because they were not free (each iteration draws until one is free,
    /// up to a budget).
    pub rejected_samples: usize,
    /// Wall time of the run (s).
    pub elapsed_s: f64,
    /// The tree: node 0 is the start.
    pub tree: Vec<TreeNode>,
    /// State of every node, indexed like `tree`.
    pub states: Vec<S>,
    /// Nodes in the goal region, in the order they were added.
    pub goal_nodes: Vec<usize>,
}

impl<S> RrtResult<S> {
    /// True when a path to the goal region was found.
    pub fn found(&self) -> bool {
        !self.path.is_empty()
    }

    /// The path and its cost, or [`PlanError::NoPath`] when none was found.
    pub fn into_path(self, start: [f64; 2], goal: [f64; 2]) -> Result<(Vec<[f64; 2]>, f64)> {
        if self.path.is_empty() {
            return Err(PlanError::NoPath {
                from: format!("start ({}, {})", start[0], start[1]),
                to: format!("goal ({}, {})", goal[0], goal[1]),
                detail: format!(
                    "RRT* reached no node in the goal region after {} iterations ({} nodes)",
                    self.iterations, self.nodes
                ),
            });
        }
        Ok((self.path, self.cost))
    }
}
