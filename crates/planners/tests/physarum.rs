//! The Physarum solver against exact methods: Dijkstra for one vehicle, all-pairs Dijkstra
//! with the Hungarian method for several, brute force for both on small graphs.

use planners::assign::{hungarian, optimal_assignment};
use planners::physarum::{Physarum, PhysarumOptions, plan_multi, plan_multi_eq430, plan_single};
use planners::search::{astar, dijkstra};
use planners::{Connectivity, Edge, GoMap, Graph, GridGraph};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_field::GeoRef;

/// A connected random graph: a random spanning tree plus extra edges, lengths in [1, 10).
fn random_graph(n: usize, extra: usize, rng: &mut ChaCha8Rng) -> Graph {
    let mut edges = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for v in 1..n {
        let u = rng.random_range(0..v);
        seen.insert((u.min(v), u.max(v)));
        edges.push(Edge {
            a: u as u32,
            b: v as u32,
            len: rng.random_range(1.0..10.0),
        });
    }
    let mut tries = 0;
    while edges.len() < n - 1 + extra && tries < 10 * extra {
        tries += 1;
        let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
        if a == b || !seen.insert((a.min(b), a.max(b))) {
            continue;
        }
        edges.push(Edge {
            a: a as u32,
            b: b as u32,
            len: rng.random_range(1.0..10.0),
        });
    }
    Graph::new(n, edges, None).expect("valid graph")
}

/// Shortest simple-path length by depth-first enumeration (small graphs only).
fn brute_force(g: &Graph, s: usize, t: usize) -> f64 {
    fn go(g: &Graph, u: usize, t: usize, seen: &mut Vec<bool>, len: f64, best: &mut f64) {
        if len >= *best {
            return;
        }
        if u == t {
            *best = len;
            return;
        }
        for &(v, k) in g.neighbours(u) {
            let v = v as usize;
            if !seen[v] {
                seen[v] = true;
                go(g, v, t, seen, len + g.edges()[k as usize].len, best);
                seen[v] = false;
            }
        }
    }
    let mut seen = vec![false; g.node_count()];
    seen[s] = true;
    let mut best = f64::INFINITY;
    go(g, s, t, &mut seen, 0.0, &mut best);
    best
}

#[test]
fn dijkstra_equals_brute_force_on_small_random_graphs() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for case in 0..200 {
        let n = rng.random_range(2..10);
        let g = random_graph(n, rng.random_range(0..12), &mut rng);
        let (s, t) = (rng.random_range(0..n), rng.random_range(0..n));
        let p = dijkstra(&g, s, t).expect("ok").expect("connected");
        let bf = brute_force(&g, s, t);
        assert!(
            (p.length - bf).abs() < 1e-9,
            "case {case}: {} vs {bf}",
            p.length
        );
        assert!((g.path_length(&p.nodes).expect("path") - p.length).abs() < 1e-9);
    }
}

#[test]
fn astar_equals_dijkstra_on_grids_with_obstacles() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for case in 0..40 {
        let n = 20;
        let go: Vec<bool> = (0..n * n).map(|_| rng.random_bool(0.75)).collect();
        let map = GoMap::from_mask(n, n, GeoRef::with_cellsize(1.5), go).expect("mask");
        let conn = [
            Connectivity::Four,
            Connectivity::Eight,
            Connectivity::Sixteen,
        ][case % 3];
        let gg = GridGraph::build(&map, conn, case % 2 == 0).expect("grid");
        let m = gg.graph.node_count();
        if m < 2 {
            continue;
        }
        let (s, t) = (rng.random_range(0..m), rng.random_range(0..m));
        let d = dijkstra(&gg.graph, s, t).expect("ok");
        let a = astar(&gg.graph, s, t).expect("ok");
        match (d, a) {
            (Some(d), Some(a)) => {
                assert!((d.length - a.length).abs() < 1e-9, "case {case}");
                assert!(
                    a.settled <= d.settled,
                    "A* settled more nodes than Dijkstra"
                );
            }
            (None, None) => {}
            (d, a) => panic!("case {case}: reachability differs: {d:?} vs {a:?}"),
        }
    }
}

#[test]
fn physarum_path_equals_dijkstra_node_for_node_on_random_graphs() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut iterations = Vec::new();
    for case in 0..60 {
        let n = rng.random_range(4..30);
        let g = random_graph(n, rng.random_range(0..2 * n), &mut rng);
        let (s, t) = (0, n - 1);
        let d = dijkstra(&g, s, t).expect("ok").expect("connected");
        let mut solver = Physarum::new(&g, PhysarumOptions::default()).expect("options");
        let p = plan_single(&mut solver, s, t).expect("converges");
        assert!(p.run.converged, "case {case}");
        assert_eq!(p.nodes, d.nodes, "case {case}");
        assert!((p.length - d.length).abs() < 1e-9);
        iterations.push(p.run.iterations);
    }
    assert!(iterations.iter().all(|&k| k > 1));
}

#[test]
fn physarum_path_equals_dijkstra_on_grid_graphs_with_unique_shortest_paths() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (mut kept, mut skipped) = (0, 0);
    for case in 0..40 {
        let n = 12;
        let go: Vec<bool> = (0..n * n).map(|_| rng.random_bool(0.8)).collect();
        let map = GoMap::from_mask(n, n, GeoRef::with_cellsize(1.0), go).expect("mask");
        let gg = GridGraph::build(&map, Connectivity::Eight, false).expect("grid");
        // Scale the lengths by random factors in [1, 2) so that the shortest path is unique.
        let edges: Vec<Edge> = gg
            .graph
            .edges()
            .iter()
            .map(|e| Edge {
                len: e.len * rng.random_range(1.0..2.0),
                ..*e
            })
            .collect();
        let g = Graph::new(gg.graph.node_count(), edges, None).expect("graph");
        let m = g.node_count();
        let (s, t) = (0, m - 1);
        let Some(d) = dijkstra(&g, s, t).expect("ok") else {
            continue;
        };
        // Unique with a margin: the best path that avoids one of its edges is >= 0.5 % longer
        // (near-ties are correct but take Physarum very many iterations to separate).
        let second = second_shortest(&g, s, t, &d.nodes);
        if second < 1.005 * d.length {
            skipped += 1;
            continue;
        }
        kept += 1;
        let mut solver = Physarum::new(&g, PhysarumOptions::default()).expect("options");
        let p = plan_single(&mut solver, s, t).expect("converges");
        assert!(p.run.converged, "case {case}");
        assert_eq!(p.nodes, d.nodes, "case {case}");
    }
    println!("grid cases kept {kept}, skipped as near-ties {skipped}");
    assert!(kept >= 15, "kept {kept}, skipped {skipped}");
}

/// Length of the best s-t path that avoids at least one edge of `path`.
fn second_shortest(g: &Graph, s: usize, t: usize, path: &[usize]) -> f64 {
    let mut best = f64::INFINITY;
    for w in path.windows(2) {
        let cut = g.edge_between(w[0], w[1]).expect("edge");
        let edges: Vec<Edge> = g
            .edges()
            .iter()
            .enumerate()
            .filter(|&(k, _)| k != cut)
            .map(|(_, e)| *e)
            .collect();
        let h = Graph::new(g.node_count(), edges, None).expect("graph");
        if let Some(p) = dijkstra(&h, s, t).expect("ok") {
            best = best.min(p.length);
        }
    }
    best
}

#[test]
fn multi_vehicle_physarum_total_equals_the_hungarian_optimum() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut greedy_worse = 0;
    for case in 0..30 {
        let n = rng.random_range(10..40);
        let g = random_graph(n, rng.random_range(n..3 * n), &mut rng);
        let k = rng.random_range(2..4);
        let mut nodes: Vec<usize> = (0..n).collect();
        for i in 0..2 * k {
            let j = rng.random_range(i..n);
            nodes.swap(i, j);
        }
        let (starts, goals) = (&nodes[..k], &nodes[k..2 * k]);
        let exact = optimal_assignment(&g, starts, goals).expect("assignment");
        let mut solver = Physarum::new(&g, PhysarumOptions::default()).expect("options");
        let plan = plan_multi(&mut solver, starts, goals).expect("plan");
        assert!(plan.run.converged, "case {case}");
        assert!(
            (plan.total - exact.total).abs() < 1e-6 * exact.total,
            "case {case}: Physarum {} vs Hungarian {}",
            plan.total,
            exact.total
        );
        let mut used = plan.goal_of_start.clone();
        used.sort_unstable();
        assert_eq!(used, (0..k).collect::<Vec<_>>());
        // The dissertation's greedy read-out (Eq. 4.30) of the same settled state.
        let mut solver = Physarum::new(&g, PhysarumOptions::default()).expect("options");
        let greedy = plan_multi_eq430(&mut solver, starts, goals).expect("plan");
        let sum: f64 = greedy
            .paths
            .iter()
            .map(|p| g.path_length(p).expect("path"))
            .sum();
        assert!((sum - greedy.total).abs() < 1e-9 && greedy.total >= exact.total * (1.0 - 1e-9));
        if greedy.total > exact.total * (1.0 + 1e-9) {
            greedy_worse += 1;
        }
    }
    println!("Eq. 4.30 read-out worse than the optimum in {greedy_worse} of 30 cases");
    // The Hungarian method itself on a case with a known answer.
    let (col, total) = hungarian(&[
        vec![4.0, 1.0, 3.0],
        vec![2.0, 0.0, 5.0],
        vec![3.0, 2.0, 2.0],
    ])
    .expect("assignment");
    assert_eq!((col, total), (vec![1, 0, 2], 5.0));
}

#[test]
fn warm_start_after_an_edge_vanishes_needs_fewer_iterations_than_cold() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut warm_total = 0;
    let mut cold_total = 0;
    for case in 0..20 {
        let n = 30;
        let g = random_graph(n, 60, &mut rng);
        let (s, t) = (0, n - 1);
        let mut solver = Physarum::new(&g, PhysarumOptions::default()).expect("options");
        let first = plan_single(&mut solver, s, t).expect("first");
        // Cut the middle edge of the path.
        let mid = first.nodes.len() / 2;
        let cut = g
            .edge_between(first.nodes[mid - 1], first.nodes[mid])
            .expect("edge");
        let mut edges: Vec<Edge> = g.edges().to_vec();
        edges.remove(cut);
        let reduced = Graph::new(n, edges, None).expect("graph");
        let Some(exact) = dijkstra(&reduced, s, t).expect("ok") else {
            continue;
        };
        solver.set_open(&[cut], false);
        solver.warm();
        let warm = plan_single(&mut solver, s, t).expect("warm");
        assert!(warm.run.converged, "case {case}");
        let mut cold_solver = Physarum::new(&g, PhysarumOptions::default()).expect("options");
        cold_solver.set_open(&[cut], false);
        let cold = plan_single(&mut cold_solver, s, t).expect("cold");
        assert!(cold.run.converged, "case {case}");
        assert!((warm.length - exact.length).abs() < 1e-9, "case {case}");
        assert!((cold.length - exact.length).abs() < 1e-9, "case {case}");
        warm_total += warm.run.iterations;
        cold_total += cold.run.iterations;
    }
    println!("iterations after the cut: warm {warm_total}, cold {cold_total}");
    assert!(
        warm_total < cold_total,
        "warm {warm_total} vs cold {cold_total}"
    );
}
