//! The Ch. 4 planning case on its R_t = 0.9 GO/NO-GO map (`fixtures/maps`, written by
//! `cargo xtask case-study ch4`): Physarum equals Dijkstra before and after the new obstacle
//! (x 34-46 m, y 14-26 m), re-planning from the path's middle and from S, and a warm start
//! from the settled state needs fewer iterations than a cold one; three vehicles get the
//! Hungarian optimum before and after.

use std::path::Path;

use planners::GoMap;
use planners::assign::optimal_assignment;
use planners::navmesh::DEFAULT_STEINER_SPACING;
use planners::physarum::{Physarum, PhysarumOptions, plan_multi, plan_single};
use planners::plan::{MeshKind, blocked_edges, build_map_graph};
use planners::search::dijkstra;

fn fixture() -> GoMap {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps/ch4_gonogo_rt0.9.asc");
    let grid = terrain_field::asc::read_asc(&p).expect("fixture map");
    GoMap::from_grid(&grid).expect("GO/NO-GO")
}

/// The new obstacle of the Ch. 4 case.
const OBSTACLE: [f64; 4] = [34.0, 14.0, 46.0, 26.0];

const MESH: MeshKind = MeshKind::NavMesh {
    steiner_spacing: DEFAULT_STEINER_SPACING,
};

#[test]
fn case_1_dynamic_replanning_is_exact_and_warm_starts_save_iterations() {
    let map = fixture();
    let mg = build_map_graph(&map, MESH, &[[5.5, 5.5]], &[[54.5, 54.5]]).expect("mesh");
    let g = &mg.graph;
    let (s, t) = (mg.start_nodes[0], mg.goal_nodes[0]);
    let opts = PhysarumOptions::default();
    let mut state = Physarum::new(g, opts).expect("options");
    let orig = plan_single(&mut state, s, t).expect("plan");
    let exact = dijkstra(g, s, t).expect("ok").expect("joined");
    assert!(orig.run.converged && (orig.length - exact.length).abs() < 1e-9);
    let closed = blocked_edges(g, &map.with_obstacle(OBSTACLE), false);
    let reduced = g.without(&closed);
    // M: halfway along the path, or the last node before the obstacle if it comes first.
    let cut = orig
        .nodes
        .windows(2)
        .position(|w| closed.contains(&g.edge_between(w[0], w[1]).expect("edge")))
        .expect("the obstacle cuts the path");
    let m = orig.nodes[(orig.nodes.len() / 2).min(cut)];
    // Dynamic-middle warm-starts from the original's state, dynamic-all from the
    // dynamic-middle's (the latest knowledge of the map, as a mission would hold it).
    let (mut warm_total, mut cold_total) = (0, 0);
    state.set_open(&closed, false);
    for from in [m, s] {
        state.warm();
        let w = plan_single(&mut state, from, t).expect("warm");
        let mut cold = Physarum::new(g, opts).expect("options");
        cold.set_open(&closed, false);
        let c = plan_single(&mut cold, from, t).expect("cold");
        let d = dijkstra(&reduced, from, t).expect("ok").expect("joined");
        assert!(w.run.converged && c.run.converged);
        assert!((w.length - d.length).abs() < 1e-9 && (c.length - d.length).abs() < 1e-9);
        println!(
            "from node {from}: warm {} iterations, cold {}",
            w.run.iterations, c.run.iterations
        );
        warm_total += w.run.iterations;
        cold_total += c.run.iterations;
    }
    assert!(
        warm_total < cold_total,
        "warm {warm_total} vs cold {cold_total}"
    );
}

#[test]
fn case_2_three_vehicles_get_the_hungarian_optimum_before_and_after_the_obstacle() {
    let map = fixture();
    let starts = [[4.5, 30.5], [14.5, 12.5], [30.5, 4.5]];
    let goals = [[30.5, 55.5], [46.5, 47.5], [55.5, 30.5]];
    let mg = build_map_graph(&map, MESH, &starts, &goals).expect("mesh");
    let g = &mg.graph;
    let (s, t) = (&mg.start_nodes, &mg.goal_nodes);
    let opts = PhysarumOptions::default();
    let mut state = Physarum::new(g, opts).expect("options");
    let p = plan_multi(&mut state, s, t).expect("plan");
    let exact = optimal_assignment(g, s, t).expect("assignment");
    assert!(
        (p.total - exact.total).abs() < 1e-9 * exact.total,
        "{} vs {}",
        p.total,
        exact.total
    );
    let closed = blocked_edges(g, &map.with_obstacle(OBSTACLE), false);
    let mut warm = state.clone();
    warm.set_open(&closed, false);
    warm.warm();
    let w = plan_multi(&mut warm, s, t).expect("warm");
    let exact2 = optimal_assignment(&g.without(&closed), s, t).expect("assignment");
    assert!(
        (w.total - exact2.total).abs() < 1e-9 * exact2.total,
        "{} vs {}",
        w.total,
        exact2.total
    );
    assert!(exact2.total > exact.total);
}
