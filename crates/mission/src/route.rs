//! Planning a mission's path on its GO/NO-GO map: A* or Dijkstra on the 8-connected grid of
//! GO cells (Ch. 4), RRT* or R-RRT* (Sec. 5.1.3, 5.2.4) with the GO/NO-GO map as the
//! workspace (Alg. 5.2's check first), optionally shortened by cutting corners that stay
//! feasible. Before any search, the start and goal must lie in one connected GO region
//! ([`crate::gonogo::go_region`]): otherwise no planner can succeed and the error says so.

use planners::plan::{MapPlanOptions, MeshKind, PlannerKind as GraphPlanner, plan_on_map};
use planners::rrt::{AccelCheck, Reliable, SpeedCheck, shortcut};
use planners::{Connectivity, GoMap, RrtOptions, Unconstrained, rrt_star};
use reliability::mmr::MapSamples;
use reliability::smr::model::SpeedModel;
use serde::{Deserialize, Serialize};

use crate::accel::AccelStage;
use crate::error::{MissionError, Result};
use crate::gonogo::go_region;
use crate::spec::{PlannerKind, Targets, Thresholds};

/// The planner's settings with the defaults resolved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RouteOptions {
    /// The algorithm.
    pub kind: PlannerKind,
    /// RRT* options (iterations, step, bias, neighbours, seed).
    pub rrt: RrtOptions,
    /// Arc length between speed checks (m).
    pub speed_spacing: f64,
    /// Base of the grade's central difference (m).
    pub slope_step: f64,
    /// Shorten the path.
    pub shortcut: bool,
}

/// A planned path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Route {
    /// Vertices from the start to the goal (m).
    pub path: Vec<[f64; 2]>,
    /// Its length (m).
    pub length: f64,
    /// Length before the shortcut (m).
    pub planned_length: f64,
    /// RRT*: iterations done (0 for the grid planners).
    pub iterations: usize,
    /// Tree or graph nodes.
    pub nodes: usize,
    /// RRT*: `(iteration, best length)` whenever the best length changed.
    pub history: Vec<(usize, f64)>,
    /// R-RRT*: edges the reliability check drove.
    pub edges_driven: usize,
    /// R-RRT*, MC-RRT*: MMR_v of the path on the planning samples.
    pub planning_mmr_v: Option<f64>,
    /// MC-RRT*: MMR_a of the path on the planning samples (the `accel` model's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planning_mmr_a: Option<f64>,
}

fn length(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// Refuses endpoints that are NO-GO or in different GO regions.
pub fn check_reachable(map: &GoMap, start: [f64; 2], goal: [f64; 2], target: f64) -> Result<()> {
    for (name, p) in [("start", start), ("goal", goal)] {
        if let Some(why) = map.endpoint_problem(p) {
            return Err(MissionError::Unreachable(format!(
                "the {name} ({}, {}) is not on a GO cell of the GO/NO-GO map at R_v = {target}: \
                 {why}; move it, or lower targets.speed",
                p[0], p[1]
            )));
        }
    }
    let region = go_region(map, start);
    let Some((c, r)) = map.cell_of(goal) else {
        return Err(MissionError::Unreachable("the goal is off the map".into()));
    };
    if !region[r * map.ncols() + c] {
        let cells = region.iter().filter(|v| **v).count();
        return Err(MissionError::Unreachable(format!(
            "the goal ({}, {}) is unreachable: no chain of GO cells joins it to the start \
             ({}, {}) at R_v = {target} (the start's GO region has {cells} of {} GO cells); \
             lower targets.speed or choose another goal",
            goal[0],
            goal[1],
            start[0],
            start[1],
            map.go_count()
        )));
    }
    Ok(())
}

/// Plans the path (module docs) on `map` (the GO/NO-GO map; for MC-RRT* the passable
/// map, [`crate::gonogo::passable_map`]); the MC planners step the `accel` model along
/// their edges on the heights of the samples given with it (the planning samples with a
/// smooth mean, [`crate::pipeline`]).
#[allow(clippy::too_many_arguments)]
pub fn plan_route(
    map: &GoMap,
    ms: Option<&MapSamples>,
    speed: &dyn SpeedModel,
    accel: Option<(&AccelStage, &MapSamples)>,
    thresholds: &Thresholds,
    targets: &Targets,
    start: [f64; 2],
    goal: [f64; 2],
    o: &RouteOptions,
) -> Result<Route> {
    check_reachable(map, start, goal, targets.speed)?;
    match o.kind {
        PlannerKind::AStar | PlannerKind::Dijkstra => {
            let planner = if o.kind == PlannerKind::AStar {
                GraphPlanner::Astar
            } else {
                GraphPlanner::Dijkstra
            };
            let opts = MapPlanOptions {
                planner,
                mesh: MeshKind::Grid {
                    connectivity: Connectivity::Eight,
                    corner_cutting: false,
                },
                physarum: Default::default(),
            };
            let mp = plan_on_map(map, &[start], &[goal], &opts)?;
            let raw = mp.polylines.into_iter().next().unwrap_or_default();
            let planned_length = length(&raw);
            let path = if o.shortcut {
                shortcut(map, &Unconstrained, &raw).0
            } else {
                raw
            };
            Ok(Route {
                length: length(&path),
                path,
                planned_length,
                iterations: 0,
                nodes: mp.graph_nodes,
                history: Vec::new(),
                edges_driven: 0,
                planning_mmr_v: None,
                planning_mmr_a: None,
            })
        }
        PlannerKind::RrtStar => {
            let mut res = rrt_star(map, &Unconstrained, start, goal, &o.rrt)?;
            if !res.found() {
                return Err(no_path(&res.iterations, res.nodes, start, goal, o.kind));
            }
            let planned_length = res.cost;
            if o.shortcut {
                res.path = shortcut(map, &Unconstrained, &res.path).0;
            }
            Ok(Route {
                length: length(&res.path),
                path: res.path,
                planned_length,
                iterations: res.iterations,
                nodes: res.nodes,
                history: res.best_cost_history,
                edges_driven: 0,
                planning_mmr_v: None,
                planning_mmr_a: None,
            })
        }
        PlannerKind::RRrtStar | PlannerKind::McRrtStar | PlannerKind::McRrtStar2 => {
            let check = SpeedCheck {
                model: speed,
                threshold: thresholds.speed,
                target: targets.speed,
                spacing: o.speed_spacing,
                slope_step: o.slope_step,
            };
            let ms = ms.ok_or_else(|| {
                MissionError::invalid(
                    "planner.kind",
                    o.kind.name(),
                    "needs map-wide samples of the height field (a height map)",
                )
            })?;
            let accel = if o.kind.checks_accel() {
                let (a, heights) = accel.ok_or_else(|| {
                    MissionError::invalid("accel", "missing", "MC-RRT* needs the accel model")
                })?;
                Some(AccelCheck {
                    model: &a.model,
                    threshold: thresholds.accel,
                    target: targets.accel,
                    ds: a.ds,
                    input: a.input,
                    heights: Some(heights),
                })
            } else {
                None
            };
            let c = Reliable::new(ms, Some(check), accel)?;
            let mut res = rrt_star(map, &c, start, goal, &o.rrt)?;
            if let Some(e) = c.take_error() {
                return Err(MissionError::invalid("speed model", "-", e));
            }
            if !res.found() {
                return Err(no_path(&res.iterations, res.nodes, start, goal, o.kind));
            }
            let planned_length = res.cost;
            if o.shortcut {
                res.path = shortcut(map, &c, &res.path).0;
            }
            let edges_driven = c.edges_driven();
            let st = c.drive_all(&res.path);
            let mmr = st.as_ref().map(|st| st.mmr_v());
            let mmr_a = st
                .as_ref()
                .filter(|_| o.kind.checks_accel())
                .map(|st| st.mmr_a());
            Ok(Route {
                length: length(&res.path),
                path: res.path,
                planned_length,
                iterations: res.iterations,
                nodes: res.nodes,
                history: res.best_cost_history,
                edges_driven,
                planning_mmr_v: mmr,
                planning_mmr_a: mmr_a,
            })
        }
    }
}

fn no_path(
    iterations: &usize,
    nodes: usize,
    start: [f64; 2],
    goal: [f64; 2],
    kind: PlannerKind,
) -> MissionError {
    MissionError::Unreachable(format!(
        "no path from ({}, {}) to ({}, {}) after {iterations} iterations ({nodes} nodes), \
         though a chain of {} cells joins them: raise planner.iterations, or the {} \
         may be out of reach along every route",
        start[0],
        start[1],
        goal[0],
        goal[1],
        if kind == PlannerKind::McRrtStar {
            "passable"
        } else {
            "GO"
        },
        if kind.checks_accel() {
            "MMR_v or MMR_a target (thresholds.accel against the accel model)"
        } else {
            "MMR_v target"
        }
    ))
}
