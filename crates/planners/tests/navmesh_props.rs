//! Properties of the navigation mesh on random GO/NO-GO maps (dissertation Sec. 4.2.2.1,
//! Fig. 4.10): no network edge and no smoothed path crosses NO-GO or leaves the map, a
//! smoothed path is no shorter than the straight line and no longer than its node path, and
//! the navmesh path (Dijkstra on the network with corners, then the funnel) is no longer than
//! the 16-connected grid optimum plus one cell size; in fact it is the Euclidean shortest
//! path, checked against an independent visibility graph built with
//! `GoMap::segment_blocked`.

use planners::navmesh::polyline_length;
use planners::search::dijkstra;
use planners::{Connectivity, Edge, GoMap, Graph, GridGraph, NavMesh};
use proptest::prelude::*;

mod common;
use common::random_map;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_field::GeoRef;

/// Start and goal GO cells joined on the 16-connected grid, with the grid optimum.
fn endpoints(map: &GoMap, grid: &GridGraph, seed: u64) -> Option<([f64; 2], [f64; 2], f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let n = grid.graph.node_count();
    for _ in 0..20 {
        let (s, t) = (rng.random_range(0..n), rng.random_range(0..n));
        if s == t {
            continue;
        }
        if let Some(sp) = dijkstra(&grid.graph, s, t).expect("dijkstra") {
            let (sc, sr) = grid.cell(s);
            let (tc, tr) = grid.cell(t);
            return Some((map.cell_center(sc, sr), map.cell_center(tc, tr), sp.length));
        }
    }
    None
}

/// The map as text (north first, '#' NO-GO), for failure messages.
fn show(map: &GoMap) -> String {
    let mut s = String::new();
    for r in (0..map.nrows() as i64).rev() {
        for c in 0..map.ncols() as i64 {
            s.push(if map.is_go(c, r) { '.' } else { '#' });
        }
        s.push('\n');
    }
    s
}

/// Whether a segment along a grid line passes through a *pinch* (a grid vertex where two GO
/// cells touch diagonally between two NO-GO cells) inside it. `segment_blocked` lets such a
/// zero-width passage through (it only rejects diagonal passes); the mesh, like the grid
/// graph without corner cutting, does not join the two sides of a pinch.
fn passes_pinch(map: &GoMap, a: [f64; 2], b: [f64; 2]) -> bool {
    let (p, q) = (map.to_grid(a), map.to_grid(b));
    let round = |x: f64| (x.round() - x).abs() < 1e-9;
    for axis in 0..2 {
        let o = 1 - axis;
        if (p[axis] - q[axis]).abs() < 1e-9 && round(p[axis]) {
            let (lo, hi) = (p[o].min(q[o]), p[o].max(q[o]));
            let mut k = (lo + 1e-9).ceil();
            while k < hi - 1e-9 {
                let mut v = [0i64; 2];
                v[axis] = p[axis].round() as i64;
                v[o] = k as i64;
                let go = |dc: i64, dr: i64| map.is_go(v[0] + dc, v[1] + dr);
                let (sw, se, nw, ne) = (go(-1, -1), go(0, -1), go(-1, 0), go(0, 0));
                if (sw && ne && !se && !nw) || (se && nw && !sw && !ne) {
                    return true;
                }
                k += 1.0;
            }
        }
    }
    false
}

/// Euclidean shortest path length from `s` to `t` in the GO region, without the mesh:
/// Dijkstra on the visibility graph of `s`, `t` and every grid vertex with exactly three GO
/// cells around it, two nodes joined when `segment_blocked` (no corner cutting) allows it and
/// the segment does not slip through a pinch.
fn oracle(map: &GoMap, s: [f64; 2], t: [f64; 2]) -> Option<f64> {
    let mut pts = vec![s, t];
    for y in 1..map.nrows() as i64 {
        for x in 1..map.ncols() as i64 {
            let go = [(-1, -1), (0, -1), (-1, 0), (0, 0)]
                .iter()
                .filter(|&&(dc, dr)| map.is_go(x + dc, y + dr))
                .count();
            if go == 3 {
                pts.push(map.from_grid_units([x as f64, y as f64]));
            }
        }
    }
    let mut edges = Vec::new();
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let len = (pts[i][0] - pts[j][0]).hypot(pts[i][1] - pts[j][1]);
            if len > 0.0
                && !map.segment_blocked(pts[i], pts[j], false)
                && !passes_pinch(map, pts[i], pts[j])
            {
                edges.push(Edge {
                    a: i as u32,
                    b: j as u32,
                    len,
                });
            }
        }
    }
    let g = Graph::new(pts.len(), edges, None).expect("graph");
    dijkstra(&g, 0, 1).expect("dijkstra").map(|p| p.length)
}

fn inside_map(map: &GoMap, p: [f64; 2]) -> bool {
    let q = map.to_grid(p);
    let e = 1e-9;
    q[0] >= -e && q[1] >= -e && q[0] <= map.ncols() as f64 + e && q[1] <= map.nrows() as f64 + e
}

/// A map, its 16-connected grid and navigation mesh, a joined start and goal and the grid
/// optimum between them; `None` when no two GO cells are joined.
struct Case {
    map: GoMap,
    nm: NavMesh,
    start: [f64; 2],
    goal: [f64; 2],
    grid_len: f64,
}

fn case(ncols: usize, nrows: usize, frac: f64, seed: u64) -> Option<Case> {
    let map = random_map(ncols, nrows, frac, seed);
    let grid = GridGraph::build(&map, Connectivity::Sixteen, false).expect("grid");
    let nm = NavMesh::build(&map).expect("navmesh");
    let (start, goal, grid_len) = endpoints(&map, &grid, seed)?;
    Some(Case {
        map,
        nm,
        start,
        goal,
        grid_len,
    })
}

/// Checks (a) and (b) for a graph from the mesh: every edge and every segment of the
/// smoothed Dijkstra path stays in GO and on the map; the path runs from start to goal, is
/// no shorter than the straight line and no longer than the node path. Returns its length.
fn check_path(c: &Case, g: &Graph, ends: &[usize]) -> Result<f64, TestCaseError> {
    let (map, pts) = (&c.map, [c.start, c.goal]);
    let coords = g.points().expect("points");
    for e in g.edges() {
        let (a, b) = (coords[e.a as usize], coords[e.b as usize]);
        prop_assert!(inside_map(map, a) && inside_map(map, b));
        prop_assert!(
            !map.segment_blocked(a, b, false),
            "edge {a:?}-{b:?}\n{}",
            show(map)
        );
    }
    let sp = dijkstra(g, ends[0], ends[1])
        .expect("dijkstra")
        .ok_or_else(|| {
            TestCaseError::fail(format!(
                "no path {:?} -> {:?}\n{}",
                c.start,
                c.goal,
                show(map)
            ))
        })?;
    let path = c.nm.smooth(&sp.nodes, &pts).expect("smooth");
    prop_assert_eq!(path[0], c.start);
    prop_assert_eq!(*path.last().expect("goal"), c.goal);
    for w in path.windows(2) {
        prop_assert!(inside_map(map, w[0]) && inside_map(map, w[1]));
        prop_assert!(
            !map.segment_blocked(w[0], w[1], false),
            "segment {:?}-{:?} of {path:?}\n{}",
            w[0],
            w[1],
            show(map)
        );
    }
    let len = polyline_length(&path);
    let straight = (c.goal[0] - c.start[0]).hypot(c.goal[1] - c.start[1]);
    prop_assert!(len >= straight * (1.0 - 1e-12));
    prop_assert!(
        len <= sp.length * (1.0 + 1e-12),
        "{len} > node path {}",
        sp.length
    );
    Ok(len)
}

/// 256 cases (or `PROPTEST_CASES` when set, for longer runs); no regression files.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// The property, on the network with corners: (a), (b), (c) the smoothed path is
    /// no longer than the 16-connected grid optimum plus one cell (it is even no longer than
    /// the grid optimum), and (d) it is the Euclidean shortest path.
    #[test]
    fn navmesh_paths_stay_in_go_and_are_within_a_cell_of_the_grid_optimum(
        ncols in 8usize..=24,
        nrows in 8usize..=24,
        frac in 0.15f64..0.35,
        seed in any::<u64>(),
    ) {
        let Some(c) = case(ncols, nrows, frac, seed) else {
            return Err(TestCaseError::reject("no joined pair of GO cells"));
        };
        let (g, ends) = c
            .nm
            .with_endpoints_and_corners(&[c.start, c.goal])
            .expect("endpoints");
        let len = check_path(&c, &g, &ends)?;
        let (cs, grid) = (c.map.geo().cellsize, c.grid_len);
        let msg = || format!("{:?} -> {:?}\n{}", c.start, c.goal, show(&c.map));
        prop_assert!(len <= grid + cs, "navmesh {len} > grid {grid} + {cs}: {}", msg());
        prop_assert!(len <= grid * (1.0 + 1e-12), "navmesh {len} > grid {grid}: {}", msg());
        let best = oracle(&c.map, c.start, c.goal).expect("the grid path exists");
        prop_assert!(
            (len - best).abs() <= 1e-9 * best.max(1.0),
            "navmesh {len} vs shortest {best}: {}",
            msg()
        );
    }

    /// On the network of Fig. 4.10 alone: (a) and (b), and the smoothed path is no shorter
    /// than the Euclidean shortest path.
    #[test]
    fn fig_4_10_paths_stay_in_go_and_are_taut_in_their_channel(
        ncols in 8usize..=24,
        nrows in 8usize..=24,
        frac in 0.15f64..0.35,
        seed in any::<u64>(),
    ) {
        let Some(c) = case(ncols, nrows, frac, seed) else {
            return Err(TestCaseError::reject("no joined pair of GO cells"));
        };
        let (g, ends) = c.nm.with_endpoints(&[c.start, c.goal]).expect("endpoints");
        let len = check_path(&c, &g, &ends)?;
        let best = oracle(&c.map, c.start, c.goal).expect("the grid path exists");
        prop_assert!(len >= best * (1.0 - 1e-12));
    }
}

/// A map where Dijkstra on the network of Fig. 4.10 picks the channel on the worse side of an
/// obstacle: smoothed, that path is more than one cell longer than the 16-connected grid
/// optimum; with the corners the path is the shortest one, below the grid optimum.
#[test]
fn the_corners_fix_a_channel_the_centroid_network_gets_wrong() {
    let rows = [
        "......##", ".....#..", "........", "........", "#....#..", "..#..#..", ".....#..",
        "........", "....###.", "........", "........", "........", "........", "......##",
        "...#.###", ".....###", ".....###", "......##", "........", "........",
    ];
    let (nc, nr) = (8, rows.len());
    let mut go = Vec::new();
    for r in 0..nr {
        go.extend(rows[nr - 1 - r].bytes().map(|b| b == b'.'));
    }
    let map = GoMap::from_mask(nc, nr, GeoRef::with_cellsize(1.0), go).expect("mask");
    let grid = GridGraph::build(&map, Connectivity::Sixteen, false).expect("grid");
    let (s, t) = ((1, 14), (7, 11));
    let (gs, gt) = (
        grid.node_at(s.0, s.1).expect("GO"),
        grid.node_at(t.0, t.1).expect("GO"),
    );
    let grid_len = dijkstra(&grid.graph, gs, gt)
        .expect("ok")
        .expect("path")
        .length;
    let pts = [map.cell_center(s.0, s.1), map.cell_center(t.0, t.1)];
    let nm = NavMesh::build(&map).expect("navmesh");
    let smoothed = |(g, ends): (Graph, Vec<usize>)| {
        let sp = dijkstra(&g, ends[0], ends[1]).expect("ok").expect("path");
        polyline_length(&nm.smooth(&sp.nodes, &pts).expect("smooth"))
    };
    let plain = smoothed(nm.with_endpoints(&pts).expect("points"));
    let corners = smoothed(nm.with_endpoints_and_corners(&pts).expect("points"));
    assert!(
        plain > grid_len + 1.0,
        "Fig. 4.10 {plain} vs grid {grid_len}"
    );
    assert!(corners <= grid_len, "corners {corners} vs grid {grid_len}");
    let best = oracle(&map, pts[0], pts[1]).expect("path");
    assert!((corners - best).abs() < 1e-9, "{corners} vs {best}");
}
