//! The Physarum solver (dissertation Sec. 4.2.2.2, Alg. 4.1, Eqs. 4.18-4.30).
//!
//! Each edge `e = (i, j)` of length `L_e` carries a conductivity `D_e`. An iteration solves
//! Kirchhoff's law (Eq. 4.20) for the node pressures,
//! `sum_i D_ij / L_ij (p_j - p_i) = 1` at a source, `-1` at a sink and 0 elsewhere (the
//! matrix form `A p = C` of Eqs. 4.23-4.29 with the signs flipped), takes the fluxes
//! `Q_e = D_e / L_e (p_i - p_j)` (Eq. 4.18) and updates `D_e <- (D_e + |Q_e|) / 2`, the
//! implicit step of Eq. 4.22 with `f(x) = x`, `r = 1`, `dt = 1`. It stops when
//! `sum_e |dD_e| <= th` (Alg. 4.1 line 3). The path is read off by walking from the start
//! along the largest conductivity, never returning to a node (lines 8-13).
//!
//! The pressures come from the grounded weighted Laplacian (one node of each solved
//! component held at 0), a sparse symmetric positive definite system factorised by faer's
//! sparse Cholesky: the symbolic factorisation is kept while the set of live edges is
//! unchanged. Edges whose conductivity falls below [`PhysarumOptions::floor`] are removed:
//! unused edges shrink like `0.5^t`, and without the removal their weights underflow and
//! the Laplacian becomes singular. Only components that hold a source are solved; their
//! balance of sources and sinks is checked.
//!
//! Several sources and sinks (Eq. 4.29) give the flow of the cheapest transport of one unit
//! from every source to some sink; the paths are read off one start at a time with the
//! update of Eq. 4.30 between them.

mod decompose;
mod system;

pub use decompose::plan_multi;

use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result, check_pairs, node_problem};
use crate::graph::Graph;
use system::System;

/// Settings of the solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysarumOptions {
    /// Stop when the summed change of the conductivities in one iteration is at most this
    /// (`th` of Alg. 4.1).
    pub threshold: f64,
    /// Give up after this many iterations (the run is then reported as not converged).
    pub max_iterations: usize,
    /// Conductivity of every edge at a cold start (Alg. 4.1 line 2: 0.5).
    pub initial: f64,
    /// Edges with a conductivity below this are removed.
    pub floor: f64,
    /// At a warm start every open edge gets at least this conductivity, so that edges that
    /// had died can carry flow again. Just above the floor: a competitor the previous run
    /// had already beaten starts from nearly nothing, so the knowledge is kept (at 1e-3 the
    /// beaten competitors must decay again and a warm start saves little).
    pub revive: f64,
}

impl Default for PhysarumOptions {
    fn default() -> Self {
        PhysarumOptions {
            threshold: 1e-6,
            max_iterations: 20_000,
            initial: 0.5,
            floor: 1e-10,
            revive: 1e-9,
        }
    }
}

impl PhysarumOptions {
    fn check(&self) -> Result<()> {
        let pos = |x: f64| x > 0.0 && x.is_finite();
        if !pos(self.threshold) || !pos(self.initial) || !pos(self.floor) || !pos(self.revive) {
            return Err(PlanError::InvalidOption(format!(
                "Physarum threshold, initial conductivity, floor and revive must be finite and > 0 \
                 (got {}, {}, {}, {})",
                self.threshold, self.initial, self.floor, self.revive
            )));
        }
        if self.floor >= self.initial || self.floor >= self.revive {
            return Err(PlanError::InvalidOption(format!(
                "the Physarum floor {} must lie below the initial conductivity {} and revive {}",
                self.floor, self.initial, self.revive
            )));
        }
        if self.max_iterations == 0 {
            return Err(PlanError::InvalidOption(
                "Physarum needs at least one iteration".into(),
            ));
        }
        Ok(())
    }
}

/// How a run of [`Physarum::solve`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Run {
    /// Iterations taken.
    pub iterations: usize,
    /// Whether `sum |dD| <= threshold` was reached.
    pub converged: bool,
    /// `sum |dD|` of the last iteration.
    pub last_change: f64,
    /// Edges still alive at the end.
    pub live_edges: usize,
    /// Symbolic factorisations computed (one per change of the live edge set).
    pub symbolic_factorisations: usize,
}

/// Solver state: the conductivities and which edges are open (finite length) and alive.
#[derive(Debug, Clone)]
pub struct Physarum<'g> {
    graph: &'g Graph,
    opts: PhysarumOptions,
    d: Vec<f64>,
    q: Vec<f64>,
    open: Vec<bool>,
    alive: Vec<bool>,
}

impl<'g> Physarum<'g> {
    /// A cold start: every edge open and at [`PhysarumOptions::initial`].
    pub fn new(graph: &'g Graph, opts: PhysarumOptions) -> Result<Self> {
        opts.check()?;
        let m = graph.edge_count();
        Ok(Physarum {
            graph,
            opts,
            d: vec![opts.initial; m],
            q: vec![0.0; m],
            open: vec![true; m],
            alive: vec![true; m],
        })
    }

    /// The conductivity of every edge (0 for removed and closed edges).
    pub fn conductivity(&self) -> &[f64] {
        &self.d
    }

    /// The flux of every edge in the last iteration, positive from its end `a` to `b`
    /// (Eq. 4.18).
    pub fn flux(&self) -> &[f64] {
        &self.q
    }

    /// The graph solved on.
    pub fn graph(&self) -> &'g Graph {
        self.graph
    }

    /// Closes edges (an obstacle cut them: `L_ij = inf`) or opens them again (`L_ij = l`,
    /// their conductivity set to [`PhysarumOptions::revive`]).
    pub fn set_open(&mut self, edges: &[usize], open: bool) {
        for &k in edges {
            if k < self.open.len() {
                self.open[k] = open;
                self.alive[k] = open;
                self.d[k] = if open { self.opts.revive } else { 0.0 };
            }
        }
    }

    /// Prepares a warm start after the map or the terminals changed: every open edge keeps
    /// its conductivity but at least [`PhysarumOptions::revive`].
    pub fn warm(&mut self) {
        for k in 0..self.d.len() {
            if self.open[k] {
                self.alive[k] = true;
                self.d[k] = self.d[k].max(self.opts.revive);
            }
        }
    }

    /// Iterates Alg. 4.1 lines 3-7 from the current conductivities with unit inflow at each
    /// of `sources` and unit outflow at each of `sinks` (Eqs. 4.20, 4.29) until the
    /// conductivities settle.
    pub fn solve(&mut self, sources: &[usize], sinks: &[usize]) -> Result<Run> {
        let n = self.graph.node_count();
        check_terminals(n, sources, sinks)?;
        let mut rhs_of = vec![0.0; n];
        for &s in sources {
            rhs_of[s] += 1.0;
        }
        for &t in sinks {
            rhs_of[t] -= 1.0;
        }
        let mut system: Option<System> = None;
        let mut symbolic_count = 0;
        let mut last_change = f64::INFINITY;
        let mut iterations = 0;
        let mut pressure = vec![0.0; n];
        let mut live = self.alive.iter().filter(|&&a| a).count();
        let mut died = false;
        while iterations < self.opts.max_iterations {
            let keep = match system.as_mut() {
                Some(sys) if died => {
                    2 * live >= sys.pattern_edges()
                        && sys.refresh(self.graph, &self.alive, sources, &rhs_of)?
                }
                Some(_) => true,
                None => false,
            };
            if !keep {
                system = Some(System::build(self.graph, &self.alive, sources, &rhs_of)?);
                symbolic_count += 1;
            }
            let sys = system.as_mut().expect("built above");
            sys.pressures(self.graph, &self.d, &self.alive, &rhs_of, &mut pressure)
                .map_err(|detail| PlanError::Solve {
                    iteration: iterations,
                    detail,
                })?;
            iterations += 1;
            let mut change = 0.0;
            died = false;
            for (k, e) in self.graph.edges().iter().enumerate() {
                if !self.alive[k] {
                    self.q[k] = 0.0;
                    continue;
                }
                let (a, b) = (e.a as usize, e.b as usize);
                let q = if sys.solved[a] && sys.solved[b] {
                    self.d[k] / e.len * (pressure[a] - pressure[b])
                } else {
                    0.0
                };
                self.q[k] = q;
                let new = 0.5 * (q.abs() + self.d[k]);
                change += (new - self.d[k]).abs();
                if new < self.opts.floor {
                    self.d[k] = 0.0;
                    self.alive[k] = false;
                    live -= 1;
                    died = true;
                } else {
                    self.d[k] = new;
                }
            }
            last_change = change;
            if change <= self.opts.threshold {
                break;
            }
        }
        Ok(Run {
            iterations,
            converged: last_change <= self.opts.threshold,
            last_change,
            live_edges: live,
            symbolic_factorisations: symbolic_count,
        })
    }

    /// Alg. 4.1 lines 8-13: from `start`, step to the neighbour joined by the largest
    /// conductivity `d`, never returning to a node left behind (the zeroing of line 12),
    /// until a node of `goals` is reached. Errors when no goal can be reached.
    ///
    /// Two additions make the walk safe where the literal one is not:
    /// - only edges whose flux `flow` (signed as [`Physarum::flux`]) leaves the current node
    ///   are candidates: with several sources (Eq. 4.29) another vehicle's flow may pass
    ///   through a start, and the largest-conductivity step could walk up that flow to the
    ///   other source, a dead end; with one source this changes nothing on a settled state;
    /// - at a dead end (a goal already taken, where the flow ends) the walk backs up to the
    ///   last node with an untried candidate and takes its next-largest conductivity.
    pub fn extract_path(
        &self,
        d: &[f64],
        flow: &[f64],
        start: usize,
        goals: &[usize],
    ) -> Result<Vec<usize>> {
        let g = self.graph;
        let mut visited = vec![false; g.node_count()];
        // Depth-first: each stack entry is a node and its candidates, best last.
        let candidates = |v: usize, visited: &[bool]| {
            let mut c: Vec<(f64, usize)> = g
                .neighbours(v)
                .iter()
                .filter(|&&(j, k)| {
                    !visited[j as usize]
                        && d[k as usize] > 0.0
                        && outflow(g, flow, k as usize, v) > 0.0
                })
                .map(|&(j, k)| (d[k as usize], j as usize))
                .collect();
            c.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
            c
        };
        visited[start] = true;
        let mut stack: Vec<(usize, Vec<(f64, usize)>)> = vec![(start, candidates(start, &visited))];
        while let Some((v, cands)) = stack.last_mut() {
            if goals.contains(v) {
                return Ok(stack.iter().map(|(v, _)| *v).collect());
            }
            match cands.pop() {
                Some((_, next)) if !visited[next] => {
                    visited[next] = true;
                    let c = candidates(next, &visited);
                    stack.push((next, c));
                }
                Some(_) => {}
                None => {
                    stack.pop();
                }
            }
        }
        Err(PlanError::NoPath {
            from: format!("node {start}"),
            to: format!("goal nodes {goals:?}"),
            detail: "no goal is reached along the flow of the conductivities".into(),
        })
    }
}

/// The flux of edge `k` leaving node `v`.
pub(crate) fn outflow(g: &Graph, flow: &[f64], k: usize, v: usize) -> f64 {
    if g.edges()[k].a as usize == v {
        flow[k]
    } else {
        -flow[k]
    }
}

fn check_terminals(n: usize, sources: &[usize], sinks: &[usize]) -> Result<()> {
    check_pairs(sources, sinks, |&v| node_problem(v, n))?;
    for (i, s) in sources.iter().enumerate() {
        if let Some(j) = sinks.iter().position(|t| t == s) {
            return Err(PlanError::BadEndpoint {
                which: format!("start {}", i + 1),
                detail: format!("is the same node as goal {}", j + 1),
            });
        }
    }
    Ok(())
}

/// A path found by the Physarum solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysarumPath {
    /// Nodes from the start to the goal.
    pub nodes: Vec<usize>,
    /// Sum of its edge lengths.
    pub length: f64,
    /// How the iteration ended.
    pub run: Run,
}

/// One vehicle: Alg. 4.1 from the current state of `solver` (cold or warm) between `start`
/// and `goal`. A run that reaches `max_iterations` before the conductivities settle still
/// gives the path read off them, with `run.converged` false (two paths whose lengths differ
/// by a fraction `x` separate only like `((1 + x) / 2)^t`). Errors when the walk finds no
/// path.
pub fn plan_single(solver: &mut Physarum<'_>, start: usize, goal: usize) -> Result<PhysarumPath> {
    let run = solver.solve(&[start], &[goal])?;
    let nodes = solver.extract_path(&solver.d, &solver.q, start, &[goal])?;
    let length = solver.graph.path_length(&nodes)?;
    Ok(PhysarumPath { nodes, length, run })
}

/// Several vehicles: the paths and the assignment of goals to starts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultiPlan {
    /// Goal index of each start.
    pub goal_of_start: Vec<usize>,
    /// Node path of each start.
    pub paths: Vec<Vec<usize>>,
    /// Length of each path.
    pub lengths: Vec<f64>,
    /// Sum of the lengths.
    pub total: f64,
    /// How the iteration ended.
    pub run: Run,
}

/// Several vehicles as the dissertation reads them off (Eq. 4.29): one run with unit inflow
/// at every start and unit outflow at every goal, then a path per start in the order given,
/// walking to the first goal not yet taken, with the conductivities of each path's edges
/// lowered before the next (Eq. 4.30: `D - 1` where `D > 1`, else `0.8 D`). Where flows
/// merge or split this greedy read-out can give a worse assignment than the flow itself;
/// [`plan_multi`] decomposes the flow instead. Not-settled runs as in [`plan_single`].
pub fn plan_multi_eq430(
    solver: &mut Physarum<'_>,
    starts: &[usize],
    goals: &[usize],
) -> Result<MultiPlan> {
    let run = solver.solve(starts, goals)?;
    let g = solver.graph;
    let mut d = solver.d.clone();
    let mut open_goals: Vec<usize> = goals.to_vec();
    let (mut paths, mut lengths, mut goal_of_start) = (Vec::new(), Vec::new(), Vec::new());
    for &s in starts {
        let nodes = solver.extract_path(&d, &solver.q, s, &open_goals)?;
        let end = *nodes.last().expect("a path has its start");
        open_goals.retain(|&t| t != end);
        goal_of_start.push(
            goals
                .iter()
                .position(|&t| t == end)
                .expect("walk ends at a goal"),
        );
        for w in nodes.windows(2) {
            let k = g
                .edge_between(w[0], w[1])
                .expect("consecutive path nodes are joined");
            d[k] = if d[k] > 1.0 { d[k] - 1.0 } else { 0.8 * d[k] };
        }
        lengths.push(g.path_length(&nodes)?);
        paths.push(nodes);
    }
    let total = lengths.iter().sum();
    Ok(MultiPlan {
        goal_of_start,
        paths,
        lengths,
        total,
        run,
    })
}
