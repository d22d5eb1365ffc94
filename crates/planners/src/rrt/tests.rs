//! Unit tests of the RRT* module: the workspace's exact geometry, the oracle against closed
//! forms and an independent polygon computation, the informed sampler, the options' checks
//! and the tree's re-parenting.

use std::f64::consts::PI;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use terrain_field::GeoRef;

use super::oracle::{shortest_path, shortest_path_among_discs};
use super::sample::Ellipse;
use super::tree::Tree;
use super::*;
use crate::gomap::GoMap;

fn square(side: f64, discs: Vec<Disc>, polygons: Vec<Polygon>) -> Obstacles {
    Obstacles::new([0.0, 0.0, side, side], discs, polygons).expect("valid workspace")
}

fn polyline_len(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

#[test]
fn disc_segments_block_through_the_inside_and_allow_touching() {
    let ws = square(
        10.0,
        vec![Disc {
            c: [5.0, 5.0],
            r: 1.0,
        }],
        vec![],
    );
    assert!(!ws.segment_free([1.0, 5.0], [9.0, 5.0]));
    // Tangent to the circle at (5, 6): touching is allowed.
    assert!(ws.segment_free([1.0, 6.0], [9.0, 6.0]));
    assert!(!ws.segment_free([1.0, 5.999], [9.0, 5.999]));
    // Ends on the circle, outside otherwise.
    assert!(ws.segment_free([5.0, 6.0], [5.0, 9.0]));
    // Leaves the bounds.
    assert!(!ws.segment_free([1.0, 1.0], [11.0, 1.0]));
    assert!(ws.point_free([5.0, 6.0]));
    assert!(!ws.point_free([5.0, 5.5]));
    assert!(!ws.point_free([-0.1, 5.0]));
    assert!(
        ws.point_free([0.0, 0.0]),
        "the bounds' edge belongs to the workspace"
    );
    let msg = ws.point_problem([5.2, 5.0]).expect("inside");
    assert!(msg.contains("disc 1"), "{msg}");
}

#[test]
fn polygon_segments_block_through_the_interior_only() {
    // A non-convex "U": the notch (3..7, 5..10) is free.
    let u = Polygon(vec![
        [2.0, 2.0],
        [8.0, 2.0],
        [8.0, 8.0],
        [7.0, 8.0],
        [7.0, 5.0],
        [3.0, 5.0],
        [3.0, 8.0],
        [2.0, 8.0],
    ]);
    let ws = square(10.0, vec![], vec![u]);
    // Through the base.
    assert!(!ws.segment_free([0.5, 3.0], [9.5, 3.0]));
    // Across the notch, from arm to arm: enters both arms.
    assert!(!ws.segment_free([1.0, 6.0], [9.0, 6.0]));
    // Inside the notch only, touching the inner walls at both ends.
    assert!(ws.segment_free([3.0, 6.0], [7.0, 6.0]));
    // Along the notch's floor (a polygon side): touching.
    assert!(ws.segment_free([3.0, 5.0], [7.0, 5.0]));
    // Along the outer bottom side and beyond it.
    assert!(ws.segment_free([1.0, 2.0], [9.0, 2.0]));
    // Touching the corner (2, 2) only, from outside to outside.
    assert!(ws.segment_free([1.0, 3.0], [3.0, 1.0]));
    assert!(ws.segment_free([1.0, 1.0], [2.0, 2.0]));
    // Through the corner into the interior, and cutting the corner.
    assert!(!ws.segment_free([1.0, 1.0], [3.0, 3.0]));
    assert!(!ws.segment_free([1.5, 3.0], [3.0, 1.5]));
    // Wholly inside an arm (no boundary crossing at all).
    assert!(!ws.segment_free([2.2, 6.0], [2.8, 7.0]));
    // Across the notch's mouth above the arms.
    assert!(ws.segment_free([1.0, 9.0], [9.0, 9.0]));
    // The mouth at y = 8 runs along the arms' tops and across the free notch.
    assert!(ws.segment_free([1.0, 8.0], [9.0, 8.0]));
    assert!(!ws.point_free([2.5, 3.0]));
    assert!(ws.point_free([5.0, 6.0]));
    assert!(ws.point_free([2.0, 5.0]), "the boundary is free");
    let msg = ws.point_problem([2.5, 3.0]).expect("inside");
    assert!(msg.contains("polygon 1"), "{msg}");
}

#[test]
fn obstacles_new_refuses_bad_input_naming_the_culprit() {
    let b = [0.0, 0.0, 10.0, 10.0];
    let err = |d: Vec<Disc>, p: Vec<Polygon>| {
        Obstacles::new(b, d, p)
            .expect_err("should be refused")
            .to_string()
    };
    let ok = Disc {
        c: [1.0, 1.0],
        r: 1.0,
    };
    let e = err(
        vec![
            ok,
            Disc {
                c: [5.0, 5.0],
                r: -2.0,
            },
        ],
        vec![],
    );
    assert!(e.contains("disc 2") && e.contains("radius -2"), "{e}");
    let e = err(
        vec![Disc {
            c: [5.0, 5.0],
            r: 0.0,
        }],
        vec![],
    );
    assert!(e.contains("disc 1") && e.contains("radius 0"), "{e}");
    let e = err(
        vec![Disc {
            c: [f64::NAN, 5.0],
            r: 1.0,
        }],
        vec![],
    );
    assert!(e.contains("not finite"), "{e}");
    let e = err(vec![], vec![Polygon(vec![[0.0, 0.0], [1.0, 1.0]])]);
    assert!(e.contains("polygon 1") && e.contains("at least 3"), "{e}");
    let e = err(
        vec![],
        vec![Polygon(vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])],
    );
    assert!(e.contains("zero area"), "{e}");
    let e = Obstacles::new([0.0, 0.0, -1.0, 10.0], vec![], vec![])
        .expect_err("xmax < xmin")
        .to_string();
    assert!(e.contains("xmin < xmax"), "{e}");
}

#[test]
fn free_area_is_exact_for_disjoint_obstacles_and_estimated_otherwise() {
    let tri = Polygon(vec![[10.0, 10.0], [20.0, 10.0], [10.0, 20.0]]);
    let ws = square(
        100.0,
        vec![Disc {
            c: [50.0, 50.0],
            r: 10.0,
        }],
        vec![tri],
    );
    assert!((ws.free_area() - (10_000.0 - 100.0 * PI - 50.0)).abs() < 1e-9);
    // Two overlapping discs: the lattice estimate is close to the exact union area.
    let (r, d) = (10.0_f64, 10.0_f64);
    let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - 0.5 * d * (4.0 * r * r - d * d).sqrt();
    let union = 2.0 * PI * r * r - lens;
    let ws = square(
        100.0,
        vec![Disc { c: [45.0, 50.0], r }, Disc { c: [55.0, 50.0], r }],
        vec![],
    );
    let est = 10_000.0 - ws.free_area();
    assert!((est - union).abs() / union < 0.01, "{est} vs {union}");
}

#[test]
fn oracle_is_the_straight_line_without_obstacles() {
    let p = shortest_path_among_discs([0.0, 0.0, 200.0, 200.0], &[], [10.0, 10.0], [190.0, 190.0])
        .expect("path");
    assert!((p.length - 180.0 * 2f64.sqrt()).abs() < 1e-12);
    assert_eq!(p.polyline, vec![[10.0, 10.0], [190.0, 190.0]]);
}

#[test]
fn oracle_matches_the_closed_form_around_one_disc() {
    // Start and goal at distance a from the centre on either side: two tangents of length
    // sqrt(a^2 - R^2) and an arc of angle pi - 2 acos(R / a).
    for (a, r) in [(50.0, 10.0), (50.0, 40.0), (30.0, 29.0), (80.0, 1.0)] {
        let c = [100.0, 100.0];
        let (s, g) = ([c[0] - a, c[1]], [c[0] + a, c[1]]);
        let p = shortest_path_among_discs([0.0, 0.0, 200.0, 200.0], &[Disc { c, r }], s, g)
            .expect("path");
        let exact = 2.0 * (a * a - r * r).sqrt() + r * (PI - 2.0 * (r / a).acos());
        assert!(
            (p.length - exact).abs() < 1e-9 * exact,
            "a {a} R {r}: {} vs {exact}",
            p.length
        );
        // The sampled polyline is a little shorter (chords of the arc), by < 1e-5 relative.
        let pl = polyline_len(&p.polyline);
        assert!(
            pl <= exact + 1e-9 && (exact - pl) / exact < 1e-5,
            "{pl} vs {exact}"
        );
    }
}

/// Shortest path around one convex polygon between two points on either side: the shorter
/// chain of the convex hull of the polygon and the two points (monotone chain hull).
fn around_convex(poly: &[[f64; 2]], s: [f64; 2], g: [f64; 2]) -> f64 {
    let mut pts: Vec<[f64; 2]> = poly.to_vec();
    pts.push(s);
    pts.push(g);
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let turn = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let chain = |it: &mut dyn Iterator<Item = [f64; 2]>| {
        let mut h: Vec<[f64; 2]> = Vec::new();
        for p in it {
            while h.len() >= 2 && turn(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        polyline_len(&h)
    };
    let lower = chain(&mut pts.iter().copied());
    let upper = chain(&mut pts.iter().rev().copied());
    lower.min(upper)
}

#[test]
fn oracle_agrees_with_a_fine_circumscribed_polygon() {
    // Off-centre layout: start and goal not symmetric about the disc.
    let (c, r) = ([100.0, 95.0], 30.0);
    let (s, g) = ([20.0, 100.0], [185.0, 110.0]);
    let exact = shortest_path_among_discs([0.0, 0.0, 200.0, 200.0], &[Disc { c, r }], s, g)
        .expect("path")
        .length;
    // A regular polygon circumscribing the disc is longer by O(1/n^2).
    let n = 20_000;
    let rr = r / (PI / n as f64).cos();
    let poly: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / n as f64;
            [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
        })
        .collect();
    let around = around_convex(&poly, s, g);
    assert!(
        around >= exact && around - exact < 1e-5,
        "{around} vs {exact}"
    );
}

#[test]
fn oracle_refuses_overlapping_discs_and_bad_endpoints() {
    let b = [0.0, 0.0, 100.0, 100.0];
    let two = [
        Disc {
            c: [40.0, 50.0],
            r: 10.0,
        },
        Disc {
            c: [55.0, 50.0],
            r: 10.0,
        },
    ];
    let e = shortest_path_among_discs(b, &two, [1.0, 1.0], [99.0, 99.0]).expect_err("overlap");
    assert!(e.to_string().contains("discs 1 and 2"), "{e}");
    let one = [Disc {
        c: [50.0, 50.0],
        r: 10.0,
    }];
    let e = shortest_path_among_discs(b, &one, [50.0, 52.0], [99.0, 99.0]).expect_err("inside");
    assert!(
        matches!(e, PlanError::BadEndpoint { ref which, .. } if which == "start"),
        "{e}"
    );
    let ws = square(
        100.0,
        vec![],
        vec![Polygon(vec![[1.0, 1.0], [2.0, 1.0], [1.0, 2.0]])],
    );
    assert!(shortest_path(&ws, [5.0, 5.0], [9.0, 9.0]).is_err());
}

#[test]
fn informed_samples_lie_in_the_ellipse_and_fill_it() {
    let (s, g) = ([10.0, 20.0], [60.0, 50.0]);
    let cmin = (50.0f64).hypot(30.0);
    let e = Ellipse::new(s, g, 1.2 * cmin);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 20_000;
    let mut near_focus_line = 0;
    for _ in 0..n {
        let p = e.draw(&mut rng);
        let sum = (p[0] - s[0]).hypot(p[1] - s[1]) + (p[0] - g[0]).hypot(p[1] - g[1]);
        assert!(sum <= 1.2 * cmin * (1.0 + 1e-12), "{sum}");
        // Uniformity check: the share inside the half-size ellipse (same centre and axes)
        // is 1/4.
        let m = [0.5 * (s[0] + g[0]), 0.5 * (s[1] + g[1])];
        let q = [2.0 * (p[0] - m[0]) + m[0], 2.0 * (p[1] - m[1]) + m[1]];
        if e.contains(q) {
            near_focus_line += 1;
        }
    }
    let share = near_focus_line as f64 / n as f64;
    assert!((share - 0.25).abs() < 0.015, "{share}");
    assert!((e.area() - PI * 0.6 * cmin * 0.5 * cmin * (1.44f64 - 1.0).sqrt()).abs() < 1e-9);
}

#[test]
fn options_are_checked_with_clear_messages() {
    let bad = |o: RrtOptions, needle: &str| {
        let e = o.check().expect_err(needle).to_string();
        assert!(e.contains(needle), "{e} lacks {needle}");
    };
    let d = RrtOptions::default();
    d.check().expect("defaults are valid");
    bad(RrtOptions { iterations: 0, ..d }, "iterations");
    bad(
        RrtOptions {
            time_limit: Some(0.0),
            ..d
        },
        "time limit",
    );
    bad(
        RrtOptions {
            time_limit: Some(f64::NAN),
            ..d
        },
        "time limit",
    );
    bad(RrtOptions { range: 0.0, ..d }, "range");
    bad(
        RrtOptions {
            range: f64::INFINITY,
            ..d
        },
        "range",
    );
    bad(
        RrtOptions {
            goal_bias: 1.0,
            ..d
        },
        "goal bias",
    );
    bad(
        RrtOptions {
            goal_bias: -0.1,
            ..d
        },
        "goal bias",
    );
    bad(
        RrtOptions {
            goal_radius: -1.0,
            ..d
        },
        "goal radius",
    );
    bad(
        RrtOptions {
            gamma: Some(0.0),
            ..d
        },
        "gamma",
    );
}

#[test]
fn default_gamma_and_radius_follow_eq_5_2() {
    // gamma* = 2 sqrt(3/2) sqrt(A / pi); times 1.1.
    let a = 40_000.0;
    let g = RrtOptions::default_gamma(a);
    assert!((g - 1.1 * 2.0 * 1.5f64.sqrt() * (a / PI).sqrt()).abs() < 1e-9);
    let r = RrtOptions::neighbour_radius(g, 100.0, 10_000);
    assert!((r - g * (10_000f64.ln() / 10_000.0).sqrt()).abs() < 1e-12);
    assert_eq!(RrtOptions::neighbour_radius(g, 2.0, 10_000), 2.0);
    assert_eq!(RrtOptions::neighbour_radius(g, 2.0, 1), 0.0);
}

#[test]
fn k_follows_k_rrt_ln_n() {
    // k_rrt = 1.1 e (1 + 1/2) = 4.48517...; k = ceil(k_rrt ln n).
    assert!((K_RRT - 1.65 * std::f64::consts::E).abs() < 1e-15);
    assert!((K_RRT - 4.485_165_017).abs() < 1e-9);
    for (n, k) in [
        (0, 0),
        (1, 0),
        (2, 4),
        (3, 5),
        (10, 11),
        (1000, 31),
        (20_000, 45),
    ] {
        assert_eq!(RrtOptions::neighbour_count(n), k, "n = {n}");
    }
    for n in [2usize, 7, 100, 12_345, 1 << 20] {
        let k = RrtOptions::neighbour_count(n);
        let x = K_RRT * (n as f64).ln();
        assert!(
            (k as f64) >= x && (k as f64) < x + 1.0,
            "n {n}: k {k} vs {x}"
        );
    }
}

/// The near set by brute force: every node but one within 1e-9 of `p`, by distance (the
/// planner's edge length, then id), the first `k` of them or those within `r`.
fn brute_near(pos: &[[f64; 2]], p: [f64; 2], k: Option<usize>, r: f64) -> Vec<usize> {
    let mut all: Vec<(f64, usize)> = pos
        .iter()
        .enumerate()
        .map(|(i, &q)| (super::tree::dist(q, p), i))
        .filter(|&(d, _)| d >= 1e-9)
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    match k {
        Some(k) => all.into_iter().take(k).map(|(_, i)| i).collect(),
        None => all
            .into_iter()
            .filter(|&(d, _)| d <= r)
            .map(|(_, i)| i)
            .collect(),
    }
}

#[test]
fn near_sets_equal_brute_force_k_nearest_and_radius_sets() {
    use super::near::{Near, Neighbourhood};
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (gamma, range) = (RrtOptions::default_gamma(10_000.0), 5.0);
    let ids = |near: &[Near]| {
        let mut v: Vec<(f64, usize)> = near.iter().map(|nb| (nb.d, nb.id)).collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        v.into_iter().map(|(_, i)| i).collect::<Vec<_>>()
    };
    let mut near = Vec::new();
    // One k-nearest search across all trees (its radius hint carried from tree to tree,
    // too large after the big ones and too small after the small ones), and a fresh one per
    // tree.
    let mut carried = Neighbourhood::new(Neighbours::KNearest, gamma, range);
    let mut radius = Neighbourhood::new(Neighbours::Radius, gamma, range);
    for n in [1usize, 2, 3, 5, 17, 60, 500, 4000, 30, 4, 800] {
        // Random nodes, or (every third tree) a lattice of 1 m, where distances tie.
        let lattice = n % 3 == 0;
        let mut t: Tree<()> = Tree::new([50.0, 50.0], (), [99.0, 99.0], 1e-9, 16);
        while t.len() < n {
            let p = if lattice {
                let i = t.len() as f64;
                [40.0 + (i % 20.0), 40.0 + (i / 20.0).floor()]
            } else {
                [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0)]
            };
            t.push(p, 0, polyline_len(&[[50.0, 50.0], p]), ());
        }
        let k = RrtOptions::neighbour_count(n);
        let r = RrtOptions::neighbour_radius(gamma, range, n);
        // Fresh points (on a lattice, half-way between nodes: ties), and the nodes themselves
        // (each its own "same" node).
        let mut queries: Vec<([f64; 2], Option<usize>)> = (0..20)
            .map(|_| {
                let p: [f64; 2] = [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0)];
                let p = if lattice {
                    p.map(|x| x.floor() + 0.5)
                } else {
                    p
                };
                (p, None)
            })
            .collect();
        queries.extend((0..n.min(10)).map(|i| (t.pos[i * (n / n.min(10))], None)));
        for q in &mut queries {
            q.1 = t.pos.iter().position(|&x| x == q.0);
        }
        let mut fresh = Neighbourhood::new(Neighbours::KNearest, gamma, range);
        for (p, same) in queries {
            let want = brute_near(&t.pos, p, Some(k), 0.0);
            assert_eq!(want.len(), k.min(n - usize::from(same.is_some())));
            for hood in [&mut carried, &mut fresh] {
                assert_eq!(hood.gather(&t, p, &mut near), same, "n {n}, p {p:?}");
                assert_eq!(ids(&near), want, "k-nearest, n {n} (k {k}), p {p:?}");
            }
            assert_eq!(radius.gather(&t, p, &mut near), same, "n {n}, p {p:?}");
            assert_eq!(
                ids(&near),
                brute_near(&t.pos, p, None, r),
                "radius {r}, n {n}"
            );
        }
    }
}

/// State = number of edges on the path; refuses paths of more than `max` edges.
struct Hops {
    max: usize,
}
impl EdgeConstraint for Hops {
    type State = usize;
    fn root(&self, _: [f64; 2]) -> usize {
        0
    }
    fn extend(&self, p: &usize, _: [f64; 2], _: [f64; 2]) -> Option<usize> {
        (*p < self.max).then_some(p + 1)
    }
}

#[test]
fn reparenting_updates_descendants_or_changes_nothing() {
    // 0 (0,0) - 1 (0,2) - 2 (2,2) - 3 (3,2) = goal, and 4 (1,1) under 0.
    let r2 = 2f64.sqrt();
    let mk = || {
        let mut t: Tree<usize> = Tree::new([0.0, 0.0], 0, [3.0, 2.0], 1e-9, 8);
        t.push([0.0, 2.0], 0, 2.0, 1);
        t.push([2.0, 2.0], 1, 2.0, 2);
        t.push([3.0, 2.0], 2, 1.0, 3);
        t.push([1.0, 1.0], 0, r2, 1);
        t
    };
    let mut t = mk();
    assert_eq!((t.best, t.best_node), (5.0, Some(3)));
    // Node 2 under node 4: 2 hops for node 2, 3 for node 3; costs drop by 4 - 2 sqrt 2.
    assert!(t.reparent(&Hops { max: 3 }, 2, 4, r2));
    assert_eq!(t.states, vec![0, 1, 2, 3, 1]);
    assert_eq!(t.parent[2], 4);
    assert_eq!(t.cost[2], r2 + r2);
    assert_eq!(t.cost[3], r2 + r2 + 1.0);
    assert_eq!((t.best, t.best_node), (t.cost[3], Some(3)));
    // Under node 5 (2 hops) node 2 would have 3 hops and its child 3 four: refused, and
    // nothing changes.
    let mut t = mk();
    let five = t.push([1.5, 1.5], 4, 0.5f64.sqrt(), 2);
    let before = (t.parent.clone(), t.cost.clone(), t.states.clone());
    assert!(!t.reparent(&Hops { max: 3 }, 2, five, 0.5f64.sqrt()));
    assert_eq!((t.parent.clone(), t.cost.clone(), t.states.clone()), before);
    assert_eq!(
        t.path_to(3),
        vec![[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [3.0, 2.0]]
    );
}

#[test]
fn plans_on_a_go_map() {
    // 20 x 20 cells of 1 m with a NO-GO wall x in [9, 11), y < 15.
    let mut go = vec![true; 400];
    for r in 0..15 {
        go[r * 20 + 9] = false;
        go[r * 20 + 10] = false;
    }
    let map = GoMap::from_mask(20, 20, GeoRef::with_cellsize(1.0), go).expect("map");
    assert_eq!(Workspace::free_area(&map), 370.0);
    let opts = RrtOptions {
        iterations: 3000,
        range: 2.0,
        seed: 1,
        ..Default::default()
    };
    for neighbours in [Neighbours::Radius, Neighbours::KNearest] {
        let o = RrtOptions { neighbours, ..opts };
        let res = rrt_star(&map, &Unconstrained, [2.0, 2.0], [18.0, 2.0], &o).expect("runs");
        assert!(res.found());
        // Every tree edge (k-nearest edges are longer than the step) stays on GO cells.
        for n in &res.tree {
            if let Some(p) = n.parent {
                assert!(
                    !map.segment_blocked(res.tree[p].p, n.p, false),
                    "{neighbours:?}"
                );
            }
        }
        // Around the wall's top corners (9, 15) and (11, 15): at least 2 * hypot(7, 13) + 2.
        let lower = 2.0 * 7f64.hypot(13.0) + 2.0;
        assert!(
            res.cost >= lower - 1e-9 && res.cost < 1.1 * lower,
            "{neighbours:?}: {} vs {lower}",
            res.cost
        );
    }
    let e = rrt_star(&map, &Unconstrained, [9.5, 2.0], [18.0, 2.0], &opts).expect_err("NO-GO");
    assert!(e.to_string().starts_with("start"), "{e}");
}

#[test]
fn start_in_the_goal_region_is_a_one_node_path() {
    let ws = square(10.0, vec![], vec![]);
    let opts = RrtOptions {
        goal_radius: 1.0,
        ..Default::default()
    };
    let res = rrt_star(&ws, &Unconstrained, [5.0, 5.0], [5.5, 5.0], &opts).expect("runs");
    assert_eq!(res.path, vec![[5.0, 5.0]]);
    assert_eq!((res.cost, res.iterations), (0.0, 0));
    assert_eq!(res.best_cost_history, vec![(0, 0.0)]);
}

#[test]
fn the_kd_tree_takes_many_points_sharing_a_coordinate() {
    // kiddo's mutable tree has fixed buckets of 32; v5.3 splits buckets whose points share
    // the split coordinate by moving on to the other axis (only more than 32 identical
    // points would fail, and the planner never inserts a node within 1e-9 of another).
    let mut t: Tree<()> = Tree::new([0.0, 100.0], (), [200.0, 100.0], 1e-9, 16);
    for i in 1..5000 {
        t.push([i as f64 * 0.01, 100.0], i - 1, 0.01, ());
    }
    for i in 1..5000 {
        t.push([25.0, 100.0 + i as f64 * 0.01], 2500, 0.01, ());
    }
    let nn =
        t.kd.nearest_one::<kiddo::SquaredEuclidean>(&[25.0, 100.0 + 12.344]);
    assert_eq!(t.pos[nn.item as usize], [25.0, 100.0 + 1234.0 * 0.01]);
    let within =
        t.kd.within_unsorted::<kiddo::SquaredEuclidean>(&[10.0, 100.0], 0.0501 * 0.0501);
    assert_eq!(within.len(), 11);
}
