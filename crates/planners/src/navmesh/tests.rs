//! Unit tests of the navigation mesh on small maps with known answers.

use std::collections::HashMap;

use terrain_field::GeoRef;

use super::*;
use crate::search::dijkstra;

/// A map from rows given north first ('#' NO-GO), cell size `cs`.
fn map(rows: &[&str], cs: f64) -> GoMap {
    let nr = rows.len();
    let nc = rows[0].len();
    let mut go = Vec::with_capacity(nc * nr);
    for r in 0..nr {
        go.extend(rows[nr - 1 - r].bytes().map(|b| b != b'#'));
    }
    GoMap::from_mask(nc, nr, GeoRef::with_cellsize(cs), go).expect("mask")
}

/// 8 x 8 cells of size 2 with the NO-GO block of cells 3..5 x 3..5 (world [6, 10]^2).
fn block() -> GoMap {
    let mut rows = vec!["........"; 8];
    rows[3] = "...##...";
    rows[4] = "...##...";
    map(&rows, 2.0)
}

fn area(t: &[[f64; 2]; 3]) -> f64 {
    0.5 * cross(t[0], t[1], t[2])
}

/// Sides shared by two triangles, counted from the triangle list alone.
fn shared_sides(tris: &[[[f64; 2]; 3]]) -> usize {
    let mut count: HashMap<[u64; 4], usize> = HashMap::new();
    for t in tris {
        for s in 0..3 {
            let (a, b) = (t[s], t[(s + 1) % 3]);
            let (a, b) = if (a[0], a[1]) < (b[0], b[1]) {
                (a, b)
            } else {
                (b, a)
            };
            *count
                .entry([
                    a[0].to_bits(),
                    a[1].to_bits(),
                    b[0].to_bits(),
                    b[1].to_bits(),
                ])
                .or_default() += 1;
        }
    }
    count.values().filter(|&&c| c == 2).count()
}

fn path_between(nm: &NavMesh, a: [f64; 2], b: [f64; 2]) -> Vec<[f64; 2]> {
    let pts = [a, b];
    let (g, ends) = nm.with_endpoints(&pts).expect("endpoints");
    let sp = dijkstra(&g, ends[0], ends[1]).expect("ok").expect("path");
    nm.smooth(&sp.nodes, &pts).expect("smooth")
}

#[test]
fn one_block_is_one_ring_of_its_four_corners() {
    let rings = no_go_polygons(&block());
    assert_eq!(
        rings,
        vec![vec![[6.0, 6.0], [10.0, 6.0], [10.0, 10.0], [6.0, 10.0]]]
    );
    // A block on the map's edge is clipped to it.
    let edge = map(&["##..", "##..", "....", "...."], 1.0);
    assert_eq!(
        no_go_polygons(&edge),
        vec![vec![[0.0, 2.0], [2.0, 2.0], [2.0, 4.0], [0.0, 4.0]]]
    );
}

#[test]
fn the_triangles_tile_exactly_the_go_area_and_stay_in_go() {
    for m in [
        block(),
        map(&["#..#.", ".#...", "..##.", "#...#", "....."], 1.5),
        map(&["....", ".#..", "..#.", "...."], 1.0),
    ] {
        let nm = NavMesh::build(&m).expect("mesh");
        let cs = m.geo().cellsize;
        let total: f64 = nm.triangles().iter().map(area).sum();
        assert!(
            (total - m.go_count() as f64 * cs * cs).abs() < 1e-9,
            "area {total} vs {} GO cells",
            m.go_count()
        );
        for t in nm.triangles() {
            assert!(area(t) > 1e-9, "degenerate {t:?}");
            for s in 0..3 {
                assert!(!m.segment_blocked(t[s], t[(s + 1) % 3], false), "{t:?}");
            }
        }
        let p = nm.graph().points().expect("points");
        for e in nm.graph().edges() {
            assert!(!m.segment_blocked(p[e.a as usize], p[e.b as usize], false));
        }
    }
}

#[test]
fn the_network_has_a_node_per_triangle_and_per_shared_side() {
    let nm = NavMesh::build(&block()).expect("mesh");
    // A square with a square hole: 8 corners, one hole, T = 8 + 2 - 2 triangles; 8 boundary
    // sides, so (3 T - 8) / 2 = 8 shared sides.
    assert_eq!(nm.triangles().len(), 8);
    assert_eq!(shared_sides(nm.triangles()), 8);
    assert_eq!(nm.portals().len(), 8);
    assert_eq!(nm.graph().node_count(), 16);
    assert_eq!(nm.graph().edge_count(), 16);
    // Centroid nodes first, then midpoints; each midpoint node joins its two triangles.
    for (p, tt) in nm.portals().iter().enumerate() {
        let node = 8 + p;
        assert_eq!(nm.graph().neighbours(node).len(), 2);
        for &t in tt {
            assert!(nm.graph().edge_between(t, node).is_some());
        }
        let site = nm.site(node, &[]).expect("site");
        assert_eq!(
            site,
            NodeSite::Midpoint {
                portal: p,
                triangles: *tt
            }
        );
    }
    // An open map: two triangles, one shared diagonal.
    let open = NavMesh::build(&map(&["...", "..."], 1.0)).expect("open");
    assert_eq!(open.triangles().len(), 2);
    assert_eq!(open.graph().node_count(), 3);
}

#[test]
fn the_funnel_path_around_a_block_is_the_analytic_shortest_path() {
    let nm = NavMesh::build(&block()).expect("mesh");
    // From (1, 7) to (15, 7): the straight line crosses the block; the shortest way passes
    // below it, touching the corners (6, 6) and (10, 6).
    let path = path_between(&nm, [1.0, 7.0], [15.0, 7.0]);
    assert_eq!(path, vec![[1.0, 7.0], [6.0, 6.0], [10.0, 6.0], [15.0, 7.0]]);
    let want = 2.0 * 26f64.sqrt() + 4.0;
    assert!((polyline_length(&path) - want).abs() < 1e-12);
    // A straight line grazing the block's lower side is kept straight (collinear corners are
    // path vertices, so no segment runs through a corner).
    let graze = path_between(&nm, [1.0, 6.0], [15.0, 6.0]);
    assert!((polyline_length(&graze) - 14.0).abs() < 1e-12, "{graze:?}");
    // Diagonal touching the corner (6, 6) from (1, 1) to (11, 11)? That enters the block;
    // from (3, 9) to (9, 3) it passes (6, 6) exactly: the corner becomes a vertex.
    let touch = path_between(&nm, [3.0, 9.0], [9.0, 3.0]);
    assert!(touch.contains(&[6.0, 6.0]), "{touch:?}");
    assert!((polyline_length(&touch) - 72f64.sqrt()).abs() < 1e-12);
    let m = block();
    for w in touch.windows(2) {
        assert!(!m.segment_blocked(w[0], w[1], false));
    }
}

#[test]
fn start_and_goal_in_one_triangle_give_the_straight_segment() {
    let nm = NavMesh::build(&map(&["...", "..."], 1.0)).expect("open");
    let path = path_between(&nm, [0.5, 0.5], [1.0, 0.25]);
    assert_eq!(path, vec![[0.5, 0.5], [1.0, 0.25]]);
    let same = path_between(&nm, [0.5, 0.5], [0.5, 0.5]);
    assert_eq!(same, vec![[0.5, 0.5]]);
}

#[test]
fn loops_in_a_node_path_are_cut_from_the_channel() {
    let nm = NavMesh::build(&block()).expect("mesh");
    let nt = nm.triangles().len();
    // Walk t0 -> its neighbour u -> back to t0 -> another neighbour v.
    let t0 = (0..nt)
        .find(|&t| (0..3).filter(|&k| nm.neighbour(t, k).is_some()).count() >= 2)
        .expect("a triangle with two neighbours");
    let mids: Vec<usize> = nm
        .portals()
        .iter()
        .enumerate()
        .filter(|(_, tt)| tt.contains(&t0))
        .map(|(p, _)| nt + p)
        .collect();
    let other = |node: usize| match nm.site(node, &[]).expect("site") {
        NodeSite::Midpoint { triangles, .. } => triangles[0] + triangles[1] - t0,
        s => panic!("{s:?}"),
    };
    let (u, v) = (other(mids[0]), other(mids[1]));
    let nodes = [t0, mids[0], u, mids[0], t0, mids[1], v];
    assert_eq!(nm.channel(&nodes, &[]).expect("channel"), vec![t0, v]);
    // Two centroids that see each other are joined through the triangles between them;
    // two on opposite sides of the block are refused.
    let m = block();
    let pair = |blocked: bool| {
        (0..nt)
            .flat_map(|a| (0..nt).map(move |b| (a, b)))
            .find(|&(a, b)| {
                a != b && m.segment_blocked(nm.centroid(a), nm.centroid(b), false) == blocked
            })
            .expect("a pair")
    };
    let (a, b) = pair(false);
    let ch = nm.channel(&[a, b], &[]).expect("visible");
    assert_eq!((ch[0], ch[ch.len() - 1]), (a, b));
    let (a, b) = pair(true);
    assert!(nm.channel(&[a, b], &[]).is_err());
}

#[test]
fn points_are_located_boundary_inclusive_and_no_go_points_are_refused() {
    let m = block();
    let nm = NavMesh::build(&m).expect("mesh");
    // A corner of the block and a point on its side belong to GO triangles.
    assert!(nm.triangle_of([6.0, 6.0]).is_some());
    assert!(nm.triangle_of([8.0, 6.0]).is_some());
    assert!(nm.triangle_of([0.0, 0.0]).is_some());
    assert_eq!(nm.triangle_of([8.0, 8.0]), None);
    assert_eq!(nm.triangle_of([-0.1, 3.0]), None);
    for p in [[1.0, 1.0], [7.9, 5.9], [15.0, 3.0]] {
        let t = nm.triangle_of(p).expect("in GO");
        let [a, b, c] = nm.triangles()[t];
        assert!(cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0);
    }
    let err = nm
        .with_endpoints(&[[1.0, 1.0], [8.0, 8.0]])
        .expect_err("NO-GO point");
    match err {
        PlanError::BadEndpoint { which, .. } => assert_eq!(which, "point 1"),
        e => panic!("{e}"),
    }
    let (g, ends) = nm.with_endpoints(&[[1.0, 1.0], [15.0, 15.0]]).expect("ok");
    assert_eq!(ends, vec![16, 17]);
    assert_eq!(g.node_count(), 18);
    let t = nm.triangle_of([1.0, 1.0]).expect("GO");
    assert_eq!(
        nm.site(16, &[[1.0, 1.0], [15.0, 15.0]]).expect("site"),
        NodeSite::Endpoint {
            index: 0,
            triangle: t
        }
    );
}

#[test]
fn a_map_without_go_is_refused_and_pinches_do_not_join_triangles() {
    let none = map(&["##", "##"], 1.0);
    assert!(matches!(
        NavMesh::build(&none),
        Err(PlanError::InvalidGraph(_))
    ));
    // NO-GO cells (1, 1) and (2, 2) touch at the grid vertex (2, 2): two rings, and the GO
    // cells (1, 2) and (2, 1) beside the pinch are joined only around the obstacles.
    let m = map(&["....", "..#.", ".#..", "...."], 1.0);
    assert_eq!(no_go_polygons(&m).len(), 2);
    let nm = NavMesh::build(&m).expect("mesh");
    let total: f64 = nm.triangles().iter().map(area).sum();
    assert!((total - 14.0).abs() < 1e-12);
    let p = nm.graph().points().expect("points");
    for e in nm.graph().edges() {
        assert!(!m.segment_blocked(p[e.a as usize], p[e.b as usize], false));
    }
    // From cell (1, 2) to cell (2, 1) the path goes around an obstacle.
    let path = path_between(&nm, [1.5, 2.5], [2.5, 1.5]);
    assert!(polyline_length(&path) > 2f64.sqrt() + 0.1, "{path:?}");
    for w in path.windows(2) {
        assert!(!m.segment_blocked(w[0], w[1], false), "{path:?}");
    }
}

#[test]
fn the_corners_of_a_block_see_each_other_along_its_sides() {
    let m = block();
    let nm = NavMesh::build(&m).expect("mesh");
    let mut corners = nm.corners();
    corners.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    assert_eq!(
        corners,
        vec![[6.0, 6.0], [6.0, 10.0], [10.0, 6.0], [10.0, 10.0]]
    );
    // The four sides (the diagonals point into the block at both ends).
    assert_eq!(nm.corner_edge_count(), 4);
    let pts = [[1.0, 7.0], [15.0, 7.0], [3.0, 12.0]];
    let (g, ends) = nm.with_endpoints_and_corners(&pts).expect("graph");
    // 16 network nodes, the 3 points, then the 4 corners.
    assert_eq!(ends, vec![16, 17, 18]);
    assert_eq!(g.node_count(), 23);
    assert!(matches!(
        nm.site(19, &pts),
        Ok(NodeSite::Corner { index: 0 })
    ));
    assert!(nm.site(23, &pts).is_err());
    // Points 0 and 2 see each other; 0 and 1 do not (the block is between them).
    assert!(g.edge_between(16, 18).is_some());
    assert!(g.edge_between(16, 17).is_none());
    let p = g.points().expect("points");
    for e in g.edges() {
        assert!(!m.segment_blocked(p[e.a as usize], p[e.b as usize], false));
    }
    // Shortest path from point 0 to point 1 over the corners, then from point 2 to point 1.
    let sp = dijkstra(&g, 16, 17).expect("ok").expect("path");
    let path = nm.smooth(&sp.nodes, &pts).expect("smooth");
    assert_eq!(path, vec![[1.0, 7.0], [6.0, 6.0], [10.0, 6.0], [15.0, 7.0]]);
    assert!((sp.length - polyline_length(&path)).abs() < 1e-12);
    let sp = dijkstra(&g, 18, 17).expect("ok").expect("path");
    let path = nm.smooth(&sp.nodes, &pts).expect("smooth");
    let want = 53f64.sqrt() + 34f64.sqrt();
    assert_eq!(path, vec![[3.0, 12.0], [10.0, 10.0], [15.0, 7.0]]);
    assert!((polyline_length(&path) - want).abs() < 1e-12);
    assert_eq!(nm.shortest_path(pts[2], pts[1]).expect("ok"), Some(path));
    // Separate GO regions: no path.
    let split = NavMesh::build(&map(&["..#..", "..#..", "..#.."], 1.0)).expect("mesh");
    assert_eq!(
        split.shortest_path([0.5, 0.5], [4.5, 2.5]).expect("ok"),
        None
    );
}

#[test]
fn a_path_through_another_added_point_keeps_a_valid_channel() {
    // On the network of Fig. 4.10 an added point is a node like any other; a path may run
    // through it. Its channel and funnel path stay valid.
    let m = map(
        &["......", ".##...", ".##.#.", "......", "...#..", "......"],
        1.0,
    );
    let nm = NavMesh::build(&m).expect("mesh");
    let pts = [[0.5, 0.5], [3.5, 3.5], [2.5, 2.5], [5.5, 5.5]];
    for corners in [false, true] {
        let (g, ends) = if corners {
            nm.with_endpoints_and_corners(&pts)
        } else {
            nm.with_endpoints(&pts)
        }
        .expect("graph");
        for (s, t) in [(0, 3), (3, 0), (1, 2), (0, 1)] {
            let sp = dijkstra(&g, ends[s], ends[t]).expect("ok").expect("path");
            let ch = nm.channel(&sp.nodes, &pts).expect("channel");
            for w in ch.windows(2) {
                assert!((0..3).any(|k| nm.neighbour(w[0], k) == Some(w[1])));
            }
            let path = nm.smooth(&sp.nodes, &pts).expect("smooth");
            assert_eq!((path[0], path[path.len() - 1]), (pts[s], pts[t]));
            for w in path.windows(2) {
                assert!(!m.segment_blocked(w[0], w[1], false), "{path:?}");
            }
            assert!(polyline_length(&path) <= sp.length + 1e-12);
        }
    }
}
