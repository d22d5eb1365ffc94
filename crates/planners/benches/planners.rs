//! Criterion benchmarks of the planning layer's targets (issue: planners part 1):
//! - Dijkstra on a 1000 x 1000 8-connected grid with 25 % obstacles, graph build included
//!   (<= 0.3 s), and A* on the same (faster);
//! - Physarum on a 30 x 30 4-connected grid with 20 % of the nodes removed, to the default
//!   stopping rule (the SciPy reference of the same update is `cargo xtask bench physarum`);
//! - Physarum on the Ch. 4 navigation mesh (R_t = 0.9 map in `fixtures/maps`), one vehicle
//!   (<= 50 ms) and three (<= 100 ms).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use planners::navmesh::DEFAULT_STEINER_SPACING;
use planners::physarum::{Physarum, PhysarumOptions, plan_multi, plan_single};
use planners::plan::{MeshKind, build_map_graph};
use planners::search::{astar, dijkstra};
use planners::{Connectivity, GoMap, GridGraph};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_field::GeoRef;

/// A random map with `share` of the cells NO-GO, the 3 x 3 corners at the start and goal
/// kept GO.
pub fn random_map(n: usize, share: f64, seed: u64) -> GoMap {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut go: Vec<bool> = (0..n * n).map(|_| !rng.random_bool(share)).collect();
    for r in 0..3 {
        for c in 0..3 {
            go[r * n + c] = true;
            go[(n - 1 - r) * n + (n - 1 - c)] = true;
        }
    }
    GoMap::from_mask(n, n, GeoRef::with_cellsize(1.0), go).expect("mask")
}

fn bench_search(c: &mut Criterion) {
    let map = random_map(1000, 0.25, 7);
    let mut g = c.benchmark_group("search");
    g.sample_size(10);
    let gg = GridGraph::build(&map, Connectivity::Eight, false).expect("grid");
    let (s, t) = (0, gg.graph.node_count() - 1);
    assert!(
        dijkstra(&gg.graph, s, t).expect("ok").is_some(),
        "corners connected"
    );
    g.bench_function("dijkstra_1000x1000_8conn_25pct_with_build", |b| {
        b.iter(|| {
            let gg = GridGraph::build(&map, Connectivity::Eight, false).expect("grid");
            black_box(dijkstra(&gg.graph, 0, gg.graph.node_count() - 1).expect("ok"))
        })
    });
    g.bench_function("astar_1000x1000_8conn_25pct_with_build", |b| {
        b.iter(|| {
            let gg = GridGraph::build(&map, Connectivity::Eight, false).expect("grid");
            black_box(astar(&gg.graph, 0, gg.graph.node_count() - 1).expect("ok"))
        })
    });
    g.bench_function("grid_build_1000x1000_8conn", |b| {
        b.iter(|| black_box(GridGraph::build(&map, Connectivity::Eight, false).expect("grid")))
    });
    g.finish();
}

fn bench_physarum_grid(c: &mut Criterion) {
    let map = random_map(30, 0.2, 11);
    let gg = GridGraph::build(&map, Connectivity::Four, false).expect("grid");
    let (s, t) = (0, gg.graph.node_count() - 1);
    let opts = PhysarumOptions::default();
    let mut g = c.benchmark_group("physarum");
    g.bench_function("grid_30x30_4conn_20pct_removed", |b| {
        b.iter(|| {
            let mut p = Physarum::new(&gg.graph, opts).expect("options");
            black_box(plan_single(&mut p, s, t).expect("plan"))
        })
    });
    g.finish();
}

fn ch4_map() -> Option<GoMap> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps/ch4_gonogo_rt0.9.asc");
    let grid = terrain_field::asc::read_asc(&p).ok()?;
    GoMap::from_grid(&grid).ok()
}

fn bench_physarum_ch4(c: &mut Criterion) {
    let Some(map) = ch4_map() else {
        eprintln!("fixtures/maps/ch4_gonogo_rt0.9.asc missing: Ch. 4 mesh benches skipped");
        return;
    };
    let cases = planners_ch4_endpoints();
    let mut g = c.benchmark_group("physarum_ch4");
    let opts = PhysarumOptions::default();
    let one = build_map_graph(
        &map,
        MeshKind::NavMesh {
            steiner_spacing: DEFAULT_STEINER_SPACING,
        },
        &cases.0[..1],
        &cases.1[..1],
    )
    .expect("mesh");
    g.bench_function("navmesh_single_vehicle", |b| {
        b.iter(|| {
            let mut p = Physarum::new(&one.graph, opts).expect("options");
            black_box(plan_single(&mut p, one.start_nodes[0], one.goal_nodes[0]).expect("plan"))
        })
    });
    let three = build_map_graph(
        &map,
        MeshKind::NavMesh {
            steiner_spacing: DEFAULT_STEINER_SPACING,
        },
        &cases.0[1..],
        &cases.1[1..],
    )
    .expect("mesh");
    g.bench_function("navmesh_three_vehicles", |b| {
        b.iter(|| {
            let mut p = Physarum::new(&three.graph, opts).expect("options");
            black_box(plan_multi(&mut p, &three.start_nodes, &three.goal_nodes).expect("plan"))
        })
    });
    g.bench_function("navmesh_build", |b| {
        b.iter(|| {
            black_box(
                build_map_graph(
                    &map,
                    MeshKind::NavMesh {
                        steiner_spacing: DEFAULT_STEINER_SPACING,
                    },
                    &cases.0[..1],
                    &cases.1[..1],
                )
                .expect("mesh"),
            )
        })
    });
    g.finish();
}

/// The Ch. 4 endpoints: (starts, goals), the single-vehicle case first, then the three
/// vehicles' (kept in step with `xtask/src/ch4`).
fn planners_ch4_endpoints() -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps/ch4_endpoints.csv"),
    )
    .expect("fixtures/maps/ch4_endpoints.csv");
    let (mut s, mut t) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line
            .split(',')
            .skip(1)
            .map(|v| v.trim().parse().expect("number"))
            .collect();
        s.push([f[0], f[1]]);
        t.push([f[2], f[3]]);
    }
    (s, t)
}

criterion_group!(
    benches,
    bench_search,
    bench_physarum_grid,
    bench_physarum_ch4
);
criterion_main!(benches);
