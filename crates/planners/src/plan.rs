//! Planning on a GO/NO-GO map or a plain graph in one call: build the network, place the
//! starts and goals, run Dijkstra, A* or Physarum, and return the paths as node lists and
//! polylines with their lengths, the assignment of goals to starts and the timings.
//!
//! With several vehicles, Dijkstra and A* give the exact assignment (all-pairs shortest
//! paths and the Hungarian method, [`crate::assign`]); Physarum finds it itself (Eqs.
//! 4.29-4.30).

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::assign::optimal_assignment;
use crate::error::{PlanError, Result, check_pairs, node_problem};
use crate::gomap::GoMap;
use crate::graph::Graph;
use crate::grid::{Connectivity, GridGraph};
use crate::physarum::{Physarum, PhysarumOptions, plan_multi, plan_single};
use crate::search::{astar, dijkstra};

/// The planning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlannerKind {
    /// Dijkstra's algorithm (exact assignment for several vehicles).
    Dijkstra,
    /// A* with the Euclidean heuristic (exact assignment for several vehicles).
    Astar,
    /// The Physarum solver (Alg. 4.1, Eqs. 4.29-4.30).
    Physarum,
}

impl PlannerKind {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Dijkstra => "dijkstra",
            PlannerKind::Astar => "astar",
            PlannerKind::Physarum => "physarum",
        }
    }
}

/// Paths found on a graph.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraphPlan {
    /// Node path of each start.
    pub paths: Vec<Vec<usize>>,
    /// Goal index of each start.
    pub goal_of_start: Vec<usize>,
    /// Length of each path along the graph's edges.
    pub lengths: Vec<f64>,
    /// Sum of the lengths.
    pub total: f64,
    /// Physarum iterations (`None` for the exact searches).
    pub iterations: Option<usize>,
    /// Physarum: whether the conductivities settled (`sum |dD| <= threshold`) within the
    /// iteration limit; a run that did not still gives the path read off them.
    pub converged: Option<bool>,
    /// Nodes settled by the searches (`None` for Physarum).
    pub settled: Option<usize>,
}

/// Plans between node ids of `graph`: one path per start, as many goals as starts.
pub fn plan_on_graph(
    graph: &Graph,
    starts: &[usize],
    goals: &[usize],
    planner: PlannerKind,
    physarum: &PhysarumOptions,
) -> Result<GraphPlan> {
    let n = graph.node_count();
    check_pairs(starts, goals, |&v| node_problem(v, n))?;
    let no_path = |i: usize, j: usize| PlanError::NoPath {
        from: format!("start {}", i + 1),
        to: format!("goal {}", j + 1),
        detail: "they lie in different connected parts of the network".into(),
    };
    match planner {
        PlannerKind::Physarum => {
            let mut solver = Physarum::new(graph, *physarum)?;
            if starts.len() == 1 {
                check_reachable(graph, starts[0], goals[0])?;
                let p = plan_single(&mut solver, starts[0], goals[0])?;
                Ok(GraphPlan {
                    lengths: vec![p.length],
                    total: p.length,
                    paths: vec![p.nodes],
                    goal_of_start: vec![0],
                    iterations: Some(p.run.iterations),
                    converged: Some(p.run.converged),
                    settled: None,
                })
            } else {
                // The exact assignment also tells which start cannot reach any goal.
                optimal_assignment(graph, starts, goals)?;
                let m = plan_multi(&mut solver, starts, goals)?;
                Ok(GraphPlan {
                    paths: m.paths,
                    goal_of_start: m.goal_of_start,
                    lengths: m.lengths,
                    total: m.total,
                    iterations: Some(m.run.iterations),
                    converged: Some(m.run.converged),
                    settled: None,
                })
            }
        }
        PlannerKind::Dijkstra | PlannerKind::Astar if starts.len() == 1 => {
            let p = if planner == PlannerKind::Astar {
                astar(graph, starts[0], goals[0])?
            } else {
                dijkstra(graph, starts[0], goals[0])?
            };
            let p = p.ok_or_else(|| no_path(0, 0))?;
            Ok(GraphPlan {
                lengths: vec![p.length],
                total: p.length,
                settled: Some(p.settled),
                paths: vec![p.nodes],
                goal_of_start: vec![0],
                iterations: None,
                converged: None,
            })
        }
        PlannerKind::Dijkstra | PlannerKind::Astar => {
            let a = optimal_assignment(graph, starts, goals)?;
            Ok(GraphPlan {
                lengths: a.paths.iter().map(|p| p.length).collect(),
                settled: Some(a.paths.iter().map(|p| p.settled).sum()),
                paths: a.paths.into_iter().map(|p| p.nodes).collect(),
                goal_of_start: a.goal_of_start,
                total: a.total,
                iterations: None,
                converged: None,
            })
        }
    }
}

fn check_reachable(graph: &Graph, s: usize, t: usize) -> Result<()> {
    if dijkstra(graph, s, t)?.is_none() {
        return Err(PlanError::NoPath {
            from: "start 1".into(),
            to: "goal 1".into(),
            detail: "they lie in different connected parts of the network".into(),
        });
    }
    Ok(())
}

/// How the network is built from a GO/NO-GO map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum MeshKind {
    /// A uniform grid graph.
    Grid {
        /// 4, 8 or 16 neighbours.
        connectivity: Connectivity,
        /// Allow diagonal moves past a NO-GO corner.
        corner_cutting: bool,
    },
    /// The navigation mesh (constrained Delaunay triangulation, Fig. 4.10).
    NavMesh {
        /// Steiner vertices at every this many interior grid vertices (0: none; see
        /// [`crate::navmesh::DEFAULT_STEINER_SPACING`]).
        steiner_spacing: usize,
    },
}

/// Settings of [`plan_on_map`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapPlanOptions {
    /// The algorithm.
    pub planner: PlannerKind,
    /// The network.
    pub mesh: MeshKind,
    /// Physarum settings (used by [`PlannerKind::Physarum`]).
    pub physarum: PhysarumOptions,
}

/// A network built on a map with the starts and goals placed on it.
#[derive(Debug, Clone)]
pub struct MapGraph {
    /// The network (node coordinates in map units).
    pub graph: Graph,
    /// Node of each start.
    pub start_nodes: Vec<usize>,
    /// Node of each goal.
    pub goal_nodes: Vec<usize>,
    /// Seconds to build it.
    pub build_s: f64,
    /// The navigation mesh, when the network is one.
    pub navmesh: Option<crate::navmesh::NavMesh>,
    /// The start and goal points as placed (starts, then goals).
    endpoints: Vec<[f64; 2]>,
}

/// Paths planned on a map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapPlan {
    /// The graph-level result.
    pub plan: GraphPlan,
    /// Each vehicle's path as a polyline in map units, from its start point to its goal.
    pub polylines: Vec<Vec<[f64; 2]>>,
    /// Length of each polyline.
    pub polyline_lengths: Vec<f64>,
    /// Navigation mesh only: each path shortened by the funnel algorithm inside its channel
    /// of triangles.
    pub smoothed: Option<Vec<Vec<[f64; 2]>>>,
    /// Lengths of the smoothed paths.
    pub smoothed_lengths: Option<Vec<f64>>,
    /// Nodes of the network.
    pub graph_nodes: usize,
    /// Edges of the network.
    pub graph_edges: usize,
    /// Seconds to build the network.
    pub build_s: f64,
    /// Seconds to plan on it.
    pub solve_s: f64,
}

/// Builds the network of `map` and places the starts and goals (world coordinates) on it.
pub fn build_map_graph(
    map: &GoMap,
    mesh: MeshKind,
    starts: &[[f64; 2]],
    goals: &[[f64; 2]],
) -> Result<MapGraph> {
    check_pairs(starts, goals, |&p| map.endpoint_problem(p))?;
    let t = Instant::now();
    match mesh {
        MeshKind::Grid {
            connectivity,
            corner_cutting,
        } => {
            let gg = GridGraph::build(map, connectivity, corner_cutting)?;
            let node = |p: [f64; 2]| {
                let (c, r) = map.cell_of(p).expect("checked on the map");
                gg.node_at(c, r).expect("checked GO")
            };
            Ok(MapGraph {
                start_nodes: starts.iter().map(|&p| node(p)).collect(),
                goal_nodes: goals.iter().map(|&p| node(p)).collect(),
                graph: gg.graph,
                build_s: t.elapsed().as_secs_f64(),
                navmesh: None,
                endpoints: starts.iter().chain(goals).copied().collect(),
            })
        }
        MeshKind::NavMesh { steiner_spacing } => {
            let nm = crate::navmesh::NavMesh::build_with_spacing(map, steiner_spacing)?;
            let pts: Vec<[f64; 2]> = starts.iter().chain(goals).copied().collect();
            let (graph, nodes) = nm.with_endpoints(&pts)?;
            Ok(MapGraph {
                graph,
                start_nodes: nodes[..starts.len()].to_vec(),
                goal_nodes: nodes[starts.len()..].to_vec(),
                build_s: t.elapsed().as_secs_f64(),
                navmesh: Some(nm),
                endpoints: pts,
            })
        }
    }
}

use crate::navmesh::polyline_length;

/// Plans on a built network: the paths as nodes and as polylines from the exact start
/// points to the goal points.
pub fn plan_on_map_graph(
    mg: &MapGraph,
    starts: &[[f64; 2]],
    goals: &[[f64; 2]],
    opts: &MapPlanOptions,
) -> Result<MapPlan> {
    let t = Instant::now();
    let plan = plan_on_graph(
        &mg.graph,
        &mg.start_nodes,
        &mg.goal_nodes,
        opts.planner,
        &opts.physarum,
    )?;
    let solve_s = t.elapsed().as_secs_f64();
    let pts = mg.graph.points().unwrap_or_default();
    let mut polylines = Vec::new();
    for (i, nodes) in plan.paths.iter().enumerate() {
        let mut line = vec![starts[i]];
        for &v in nodes {
            if line.last() != Some(&pts[v]) {
                line.push(pts[v]);
            }
        }
        let goal = goals[plan.goal_of_start[i]];
        if line.last() != Some(&goal) {
            line.push(goal);
        }
        polylines.push(line);
    }
    let (smoothed, smoothed_lengths) = match &mg.navmesh {
        Some(nm) => {
            let mut out = Vec::new();
            for nodes in &plan.paths {
                out.push(nm.smooth(nodes, &mg.endpoints)?);
            }
            let lens = out.iter().map(|p| polyline_length(p)).collect();
            (Some(out), Some(lens))
        }
        None => (None, None),
    };
    Ok(MapPlan {
        polyline_lengths: polylines.iter().map(|p| polyline_length(p)).collect(),
        polylines,
        smoothed,
        smoothed_lengths,
        graph_nodes: mg.graph.node_count(),
        graph_edges: mg.graph.edge_count(),
        build_s: mg.build_s,
        solve_s,
        plan,
    })
}

/// [`build_map_graph`] then [`plan_on_map_graph`].
pub fn plan_on_map(
    map: &GoMap,
    starts: &[[f64; 2]],
    goals: &[[f64; 2]],
    opts: &MapPlanOptions,
) -> Result<MapPlan> {
    let mg = build_map_graph(map, opts.mesh, starts, goals)?;
    plan_on_map_graph(&mg, starts, goals, opts)
}

/// Edges of a map's network that a changed map blocks (their segment enters NO-GO in
/// `changed`): the edges to close for dynamic re-planning (`L_ij = inf`).
pub fn blocked_edges(graph: &Graph, changed: &GoMap, corner_cutting: bool) -> Vec<usize> {
    let Some(p) = graph.points() else {
        return Vec::new();
    };
    graph
        .edges()
        .iter()
        .enumerate()
        .filter(|(_, e)| changed.segment_blocked(p[e.a as usize], p[e.b as usize], corner_cutting))
        .map(|(k, _)| k)
        .collect()
}
