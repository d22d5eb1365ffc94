//! Properties of `plan_on_map` on random GO/NO-GO maps, for every planner and network: no
//! path crosses NO-GO or leaves the map, every path is at least the straight-line distance,
//! A* and Physarum find paths as short as Dijkstra's on the same network, and several
//! vehicles get the Hungarian optimum's total.

use planners::assign::optimal_assignment;
use planners::navmesh::DEFAULT_STEINER_SPACING;
use planners::physarum::PhysarumOptions;
use planners::plan::{MapPlanOptions, MeshKind, PlannerKind, build_map_graph, plan_on_map_graph};
use planners::{Connectivity, GoMap, GridGraph};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common;
use common::random_map;

/// `k` start and `k` goal cell centres all in the grid graph's component of the first.
type Points = Vec<[f64; 2]>;

fn endpoints(map: &GoMap, k: usize, seed: u64) -> Option<(Points, Points)> {
    let grid = GridGraph::build(map, Connectivity::Four, false).ok()?;
    let n = grid.graph.node_count();
    if n < 2 * k + 1 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let first = rng.random_range(0..n);
    let reach = planners::search::paths_to(&grid.graph, first, &(0..n).collect::<Vec<_>>()).ok()?;
    let comp: Vec<usize> = (0..n).filter(|&v| reach[v].is_some()).collect();
    if comp.len() < 2 * k + 2 {
        return None;
    }
    let mut pick: Vec<usize> = Vec::new();
    while pick.len() < 2 * k {
        let v = comp[rng.random_range(0..comp.len())];
        if !pick.contains(&v) {
            pick.push(v);
        }
    }
    let centre = |v: usize| {
        let (c, r) = grid.cell(v);
        map.cell_center(c, r)
    };
    Some((
        pick[..k].iter().map(|&v| centre(v)).collect(),
        pick[k..].iter().map(|&v| centre(v)).collect(),
    ))
}

fn meshes() -> [MeshKind; 6] {
    let g = |connectivity, corner_cutting| MeshKind::Grid {
        connectivity,
        corner_cutting,
    };
    [
        g(Connectivity::Four, false),
        g(Connectivity::Eight, false),
        g(Connectivity::Eight, true),
        g(Connectivity::Sixteen, false),
        MeshKind::NavMesh {
            steiner_spacing: DEFAULT_STEINER_SPACING,
        },
        MeshKind::NavMesh { steiner_spacing: 2 },
    ]
}

fn check_line(map: &GoMap, line: &[[f64; 2]], corner_cutting: bool) -> Result<(), TestCaseError> {
    for w in line.windows(2) {
        prop_assert!(
            !map.segment_blocked(w[0], w[1], corner_cutting),
            "segment {:?} -> {:?} enters NO-GO",
            w[0],
            w[1]
        );
    }
    for p in line {
        prop_assert!(map.cell_of(*p).is_some(), "{p:?} is off the map");
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn paths_stay_in_go_and_planners_agree(
        nc in 6usize..20, nr in 6usize..20, frac in 0.1f64..0.35, seed in any::<u64>(), vehicles in 1usize..4
    ) {
        let map = random_map(nc, nr, frac, seed);
        let Some((starts, goals)) = endpoints(&map, vehicles, seed) else { return Ok(()) };
        for mesh in meshes() {
            let mg = build_map_graph(&map, mesh, &starts, &goals).expect("network");
            let cc = matches!(mesh, MeshKind::Grid { corner_cutting: true, .. });
            let mut totals = Vec::new();
            let mut settled = true;
            for planner in [PlannerKind::Dijkstra, PlannerKind::Astar, PlannerKind::Physarum] {
                let opts = MapPlanOptions { planner, mesh, physarum: PhysarumOptions::default() };
                let plan = plan_on_map_graph(&mg, &starts, &goals, &opts).expect("plan");
                for (k, line) in plan.polylines.iter().enumerate() {
                    check_line(&map, line, cc)?;
                    let goal = goals[plan.plan.goal_of_start[k]];
                    let straight = (goal[0] - starts[k][0]).hypot(goal[1] - starts[k][1]);
                    prop_assert!(plan.polyline_lengths[k] >= straight * (1.0 - 1e-12));
                    if let Some(sm) = &plan.smoothed {
                        check_line(&map, &sm[k], false)?;
                        let sl = plan.smoothed_lengths.as_ref().expect("lengths")[k];
                        prop_assert!(sl >= straight * (1.0 - 1e-12));
                        prop_assert!(sl <= plan.polyline_lengths[k] * (1.0 + 1e-12));
                    }
                }
                totals.push(plan.plan.total);
                settled &= plan.plan.converged != Some(false);
            }
            let exact = optimal_assignment(&mg.graph, &mg.start_nodes, &mg.goal_nodes).expect("exact").total;
            for (name, t) in ["dijkstra", "astar"].iter().zip(&totals) {
                prop_assert!((t - exact).abs() <= 1e-9 * exact, "{name} {t} vs optimum {exact} on {mesh:?}");
            }
            // Physarum: the optimum when it settled; a run stopped by the iteration limit was
            // still separating two paths of nearly the same length.
            let tol = if settled { 1e-9 } else { 1e-3 };
            prop_assert!(
                (totals[2] - exact).abs() <= tol * exact,
                "physarum {} vs optimum {exact} on {mesh:?} (settled: {settled})", totals[2]
            );
        }
    }
}
