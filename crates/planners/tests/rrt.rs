//! RRT* (Sec. 5.1.3) end to end: the best cost never increases and every returned edge is
//! free (checked by dense sampling, independently of the planner's segment test); plain RRT*
//! approaches the straight line on an empty square and the exact optimum among ten discs;
//! a reliability-like constraint keeps every node's state exactly what its path gives;
//! bad input is refused clearly; a seed fixes the result.

use std::sync::atomic::{AtomicUsize, Ordering};

use planners::rrt::oracle::shortest_path;
use planners::{
    Disc, EdgeConstraint, Neighbours, Obstacles, PlanError, RrtOptions, RrtResult, Unconstrained,
    Workspace, rrt_star,
};
use proptest::prelude::*;

/// Ten disjoint discs on 200 m x 200 m; three sit on the diagonal from (10, 10) to
/// (190, 190). The bench `benches/rrt.rs` uses the same layout.
fn ten_discs() -> Vec<Disc> {
    [
        ([50.0, 50.0], 15.0),
        ([100.0, 100.0], 20.0),
        ([150.0, 150.0], 15.0),
        ([75.0, 130.0], 12.0),
        ([130.0, 70.0], 12.0),
        ([40.0, 120.0], 10.0),
        ([120.0, 30.0], 10.0),
        ([160.0, 100.0], 12.0),
        ([100.0, 165.0], 10.0),
        ([30.0, 170.0], 8.0),
    ]
    .into_iter()
    .map(|(c, r)| Disc { c, r })
    .collect()
}

const START: [f64; 2] = [10.0, 10.0];
const GOAL: [f64; 2] = [190.0, 190.0];

fn field(discs: Vec<Disc>) -> Obstacles {
    Obstacles::new([0.0, 0.0, 200.0, 200.0], discs, vec![]).expect("valid layout")
}

/// Every point of every edge, at 1 cm spacing, is at least `r - 1e-9` from each centre.
fn path_clear_by_sampling(path: &[[f64; 2]], discs: &[Disc]) -> Result<(), String> {
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = (len / 0.01).ceil().max(1.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            for (k, d) in discs.iter().enumerate() {
                let dd = (p[0] - d.c[0]).hypot(p[1] - d.c[1]);
                if dd < d.r - 1e-9 {
                    return Err(format!(
                        "edge {a:?} -> {b:?} enters disc {k} at {p:?} ({dd})"
                    ));
                }
            }
        }
    }
    Ok(())
}

fn path_len(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

fn random_discs() -> impl Strategy<Value = Vec<Disc>> {
    proptest::collection::vec((5.0..95.0f64, 5.0..95.0f64, 1.0..15.0f64), 0..9).prop_map(|v| {
        v.into_iter()
            .map(|(x, y, r)| Disc { c: [x, y], r })
            // Keep the start (3, 3) and goal (97, 97) free.
            .filter(|d| {
                [[3.0, 3.0], [97.0, 97.0]]
                    .iter()
                    .all(|p: &[f64; 2]| (p[0] - d.c[0]).hypot(p[1] - d.c[1]) > d.r)
            })
            .collect()
    })
}

/// The properties of one run of the proptest below: a best cost that never increases and
/// ends at the result's, a path from the start into the goal region as long as its cost, and
/// every tree edge clear of every disc.
fn check_run(discs: &[Disc], opts: &RrtOptions) -> Result<(), TestCaseError> {
    let ws = Obstacles::new([0.0, 0.0, 100.0, 100.0], discs.to_vec(), vec![]).expect("ws");
    let res = rrt_star(&ws, &Unconstrained, [3.0, 3.0], [97.0, 97.0], opts).expect("runs");
    let h = &res.best_cost_history;
    prop_assert!(
        h.windows(2).all(|w| w[1].1 <= w[0].1 && w[1].0 > w[0].0),
        "{h:?}"
    );
    prop_assert_eq!(h.last().map(|e| e.0), Some(res.iterations));
    prop_assert_eq!(h.last().map(|e| e.1), Some(res.cost));
    if res.found() {
        prop_assert_eq!(res.path[0], [3.0, 3.0]);
        let end = res.path[res.path.len() - 1];
        prop_assert!((end[0] - 97.0).hypot(end[1] - 97.0) <= opts.goal_radius.max(1e-9));
        prop_assert!((path_len(&res.path) - res.cost).abs() < 1e-9 * res.cost.max(1.0));
        if let Err(e) = path_clear_by_sampling(&res.path, discs) {
            prop_assert!(false, "{}", e);
        }
    } else {
        prop_assert!(res.cost.is_infinite());
    }
    // Every tree edge is free too, and no node sits inside a disc.
    for n in &res.tree {
        if let Some(p) = n.parent {
            if let Err(e) = path_clear_by_sampling(&[res.tree[p].p, n.p], discs) {
                prop_assert!(false, "{}", e);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Both neighbour sets on every case: k-nearest edges are not capped at the step.
    #[test]
    fn history_never_increases_and_edges_are_free(
        discs in random_discs(),
        seed in any::<u64>(),
        range in 2.0..20.0f64,
        informed in any::<bool>(),
        goal_radius in prop_oneof![Just(0.0), 0.5..5.0f64],
    ) {
        for neighbours in [Neighbours::Radius, Neighbours::KNearest] {
            let opts = RrtOptions {
                iterations: 1500, range, informed, goal_radius, seed, neighbours,
                ..Default::default()
            };
            check_run(&discs, &opts)?;
        }
    }
}

fn plain(iterations: usize, seed: u64) -> RrtOptions {
    RrtOptions {
        iterations,
        seed,
        ..Default::default()
    }
}

fn gap(res: &RrtResult<()>, optimum: f64) -> f64 {
    (res.cost - optimum) / optimum
}

/// The first iteration whose best cost is within 0.5 % of `optimum`.
fn first_within_half_a_percent(res: &RrtResult<()>, optimum: f64) -> Option<usize> {
    res.best_cost_history
        .iter()
        .find(|&&(_, c)| c < 1.005 * optimum)
        .map(|&(i, _)| i)
}

#[test]
fn plain_rrt_star_nears_the_straight_line_on_an_empty_square() {
    let ws = field(vec![]);
    let straight = (180.0f64).hypot(180.0);
    let gaps = |range: f64, informed: bool| -> Vec<f64> {
        (0..4)
            .map(|seed| {
                let opts = RrtOptions {
                    range,
                    informed,
                    ..plain(20_000, seed)
                };
                let res = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
                gap(&res, straight)
            })
            .collect()
    };
    // The default step of 5 m caps the neighbour radius of Eq. 5.2 at 5 m for all of the
    // 20,000 iterations (gamma (ln n / n)^(1/2) > 5 m until n is about 39,000), so a larger
    // gamma changes nothing there (half the default gives 1.0-1.5 %); at 20,000 iterations
    // plain RRT* is 0.64-0.75 % above the
    // straight line, and below 0.5 % from 22,100-25,500 iterations on (seeds 0-3). With a
    // 10 m step it is within 0.09 % by 20,000, and informed RRT* with the 5 m step within
    // 0.0004 %.
    let step5 = gaps(5.0, false);
    let step10 = gaps(10.0, false);
    let informed5 = gaps(5.0, true);
    eprintln!(
        "empty 200 x 200, 20k iterations, gaps: plain step 5 {step5:?}; plain step 10 \
         {step10:?}; informed step 5 {informed5:?}"
    );
    assert!(
        step10.iter().all(|&g| (0.0..0.005).contains(&g)),
        "{step10:?}"
    );
    assert!(
        informed5.iter().all(|&g| (0.0..0.005).contains(&g)),
        "{informed5:?}"
    );
    assert!(step5.iter().all(|&g| (0.0..0.01).contains(&g)), "{step5:?}");
    for seed in 0..4 {
        let res = rrt_star(&ws, &Unconstrained, START, GOAL, &plain(40_000, seed)).expect("run");
        let first = first_within_half_a_percent(&res, straight);
        eprintln!(
            "plain step 5, seed {seed}: gap {:.4} % at 40k iterations, below 0.5 % from \
             iteration {first:?}",
            100.0 * gap(&res, straight)
        );
        assert!(gap(&res, straight) < 0.005);
    }
}

#[test]
fn k_nearest_rrt_star_is_within_half_a_percent_on_an_empty_square() {
    // k-nearest RRT* (k = ceil(1.1 e (1 + 1/2) ln n), edges to neighbours not capped at the
    // step) with the default step of 5 m, where the radius of Eq. 5.2 leaves plain RRT* at
    // 0.64-0.75 % (the test above): at 20,000 iterations (about 19,000 nodes, k = 45) it is
    // 0.040-0.138 % above the straight line (seeds 0-3), and below 0.5 % from iteration
    // 252-674 on: while the tree is sparse its k nearest nodes lie far apart, and the long
    // free edges to them straighten the tree at once.
    let ws = field(vec![]);
    let straight = (180.0f64).hypot(180.0);
    let mut gaps = Vec::new();
    for seed in 0..4 {
        let opts = RrtOptions {
            neighbours: Neighbours::KNearest,
            ..plain(20_000, seed)
        };
        let res = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
        let first = first_within_half_a_percent(&res, straight);
        eprintln!(
            "k-nearest step 5, seed {seed}: gap {:.4} % at 20k iterations ({} nodes), below \
             0.5 % from iteration {first:?}",
            100.0 * gap(&res, straight),
            res.nodes
        );
        gaps.push(gap(&res, straight));
    }
    assert!(gaps.iter().all(|&g| (0.0..0.005).contains(&g)), "{gaps:?}");
}

#[test]
fn rrt_star_approaches_the_oracle_among_ten_discs() {
    let ws = field(ten_discs());
    let opt = shortest_path(&ws, START, GOAL).expect("oracle").length;
    // Measured gaps (seeds 0-2): plain 0.55-0.90 % at 20k iterations and 0.066-0.089 % at
    // 100k; informed 0.064-0.096 % at 20k and 0.009-0.013 % at 100k. k-nearest: plain
    // 0.12-0.19 % at 20k and 0.077-0.099 % at 100k (the capped radius then holds about 200
    // nodes, k only 52); informed 0.069-0.11 % at 20k. No time limit, so these are the same
    // on every machine; the bounds leave some room.
    let (radius, k_nearest) = (Neighbours::Radius, Neighbours::KNearest);
    for (neighbours, informed, n, bound) in [
        (radius, false, 20_000, 0.01),
        (radius, false, 100_000, 0.002),
        (radius, true, 20_000, 0.002),
        (radius, true, 100_000, 0.0005),
        (k_nearest, false, 20_000, 0.004),
        (k_nearest, false, 100_000, 0.002),
        (k_nearest, true, 20_000, 0.002),
    ] {
        let mut gaps = Vec::new();
        for seed in 0..3 {
            let opts = RrtOptions {
                informed,
                neighbours,
                ..plain(n, seed)
            };
            let res = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
            path_clear_by_sampling(&res.path, ws.discs()).expect("free path");
            gaps.push(gap(&res, opt));
        }
        eprintln!(
            "ten discs, oracle {opt:.4} m, {neighbours:?}, informed {informed}, {n} iterations: \
             gaps {gaps:?}"
        );
        assert!(gaps.iter().all(|&g| (0.0..bound).contains(&g)), "{gaps:?}");
    }
}

/// A reliability-like constraint: the state is (path length, length driven through a rough
/// disc); a path may cross at most `budget` metres of rough ground, and its length may exceed
/// 1.3 times the straight distance from the start by at most 2 m. A shorter path can cut
/// deeper into the rough disc, so re-parenting a node can break its descendants.
struct Rough {
    start: [f64; 2],
    centre: [f64; 2],
    radius: f64,
    budget: f64,
    refused: AtomicUsize,
}

impl Rough {
    /// Length of the part of `a -> b` inside the rough disc.
    fn chord(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let d = [b[0] - a[0], b[1] - a[1]];
        let w = [a[0] - self.centre[0], a[1] - self.centre[1]];
        let qa = d[0] * d[0] + d[1] * d[1];
        let qb = 2.0 * (d[0] * w[0] + d[1] * w[1]);
        let qc = w[0] * w[0] + w[1] * w[1] - self.radius * self.radius;
        let disc = qb * qb - 4.0 * qa * qc;
        if qa == 0.0 || disc <= 0.0 {
            return 0.0;
        }
        let (t1, t2) = (
            (-qb - disc.sqrt()) / (2.0 * qa),
            (-qb + disc.sqrt()) / (2.0 * qa),
        );
        (t2.min(1.0) - t1.max(0.0)).max(0.0) * qa.sqrt()
    }

    fn ok(&self, s: (f64, f64), p: [f64; 2]) -> bool {
        let straight = (p[0] - self.start[0]).hypot(p[1] - self.start[1]);
        s.1 <= self.budget && s.0 <= 1.3 * straight + 2.0
    }
}

impl EdgeConstraint for Rough {
    type State = (f64, f64);
    fn root(&self, _: [f64; 2]) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn extend(&self, s: &(f64, f64), from: [f64; 2], to: [f64; 2]) -> Option<(f64, f64)> {
        let next = (
            s.0 + (to[0] - from[0]).hypot(to[1] - from[1]),
            s.1 + self.chord(from, to),
        );
        if self.ok(next, to) {
            Some(next)
        } else {
            self.refused.fetch_add(1, Ordering::Relaxed);
            None
        }
    }
}

#[test]
fn constrained_states_match_their_paths_after_rewiring() {
    constrained_states_match_their_paths(Neighbours::Radius);
    constrained_states_match_their_paths(Neighbours::KNearest);
}

fn constrained_states_match_their_paths(neighbours: Neighbours) {
    let ws = field(vec![Disc {
        c: [60.0, 140.0],
        r: 15.0,
    }]);
    let rough = Rough {
        start: START,
        centre: [100.0, 100.0],
        radius: 40.0,
        budget: 25.0,
        refused: AtomicUsize::new(0),
    };
    let opts = RrtOptions {
        history_every: 1000,
        neighbours,
        ..plain(20_000, 5)
    };
    let res = rrt_star(&ws, &rough, START, GOAL, &opts).expect("runs");
    assert!(res.found(), "a path around the rough disc exists");
    let refused = rough.refused.load(Ordering::Relaxed);
    let mut max_rough: f64 = 0.0;
    for (i, node) in res.tree.iter().enumerate() {
        // Walk root -> node and recompute the state from scratch.
        let mut chain = vec![i];
        let mut u = i;
        while let Some(p) = res.tree[u].parent {
            chain.push(p);
            u = p;
        }
        assert_eq!(u, 0, "every node hangs from the root");
        chain.reverse();
        let mut s = rough.root(START);
        for w in chain.windows(2) {
            s = rough
                .extend(&s, res.tree[w[0]].p, res.tree[w[1]].p)
                .unwrap_or_else(|| panic!("node {i}: its own path violates the constraint"));
        }
        assert_eq!(
            s, res.states[i],
            "node {i}: stored state differs from its path's"
        );
        assert!(rough.ok(s, node.p));
        assert!(
            (s.0 - node.cost).abs() <= 1e-9 * node.cost.max(1.0),
            "node {i}"
        );
        max_rough = max_rough.max(s.1);
    }
    let (len, through) = res.goal_state.expect("state at the goal");
    assert!((len - res.cost).abs() < 1e-9 * res.cost);
    // The straight line crosses 80 m of rough ground; the constraint holds it to 25 m.
    assert!(through <= 25.0);
    eprintln!(
        "constrained, {neighbours:?}: cost {:.3} m, rough {:.3} m at the goal, max rough \
         {:.3}, {} nodes, {} refused extensions",
        res.cost, through, max_rough, res.nodes, refused
    );
    assert!(refused > 0);
}

#[test]
fn bad_input_is_refused_clearly() {
    let ws = field(ten_discs());
    let run = |s: [f64; 2], g: [f64; 2], o: RrtOptions| {
        rrt_star(&ws, &Unconstrained, s, g, &o).expect_err("should fail")
    };
    match run([100.0, 105.0], GOAL, plain(10, 0)) {
        PlanError::BadEndpoint { which, detail } => {
            assert_eq!(which, "start");
            assert!(detail.contains("inside disc 2"), "{detail}");
        }
        e => panic!("{e}"),
    }
    match run(START, [190.0, 201.0], plain(10, 0)) {
        PlanError::BadEndpoint { which, detail } => {
            assert_eq!(which, "goal");
            assert!(detail.contains("outside"), "{detail}");
        }
        e => panic!("{e}"),
    }
    let e = Obstacles::new(
        [0.0, 0.0, 10.0, 10.0],
        vec![Disc {
            c: [5.0, 5.0],
            r: -3.0,
        }],
        vec![],
    )
    .expect_err("negative radius");
    assert!(
        e.to_string().contains("disc 1") && e.to_string().contains("radius -3"),
        "{e}"
    );
    let e = run(
        START,
        GOAL,
        RrtOptions {
            time_limit: Some(0.0),
            ..plain(10, 0)
        },
    );
    assert!(
        matches!(e, PlanError::InvalidOption(ref m) if m.contains("time limit")),
        "{e}"
    );
    let e = run(
        START,
        GOAL,
        RrtOptions {
            range: 0.0,
            ..plain(10, 0)
        },
    );
    assert!(
        matches!(e, PlanError::InvalidOption(ref m) if m.contains("range")),
        "{e}"
    );
    let e = run(START, GOAL, plain(0, 0));
    assert!(
        matches!(e, PlanError::InvalidOption(ref m) if m.contains("iterations")),
        "{e}"
    );
}

#[test]
fn no_path_is_an_empty_result_that_maps_to_no_path() {
    let ws = field(vec![]);
    let opts = RrtOptions {
        range: 1.0,
        ..plain(50, 0)
    };
    let res = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
    assert!(!res.found() && res.cost.is_infinite() && res.goal_state.is_none());
    assert_eq!(res.best_cost_history, vec![(50, f64::INFINITY)]);
    let e = res.into_path(START, GOAL).expect_err("no path");
    assert!(matches!(e, PlanError::NoPath { .. }), "{e}");
}

#[test]
fn a_seed_fixes_the_result() {
    let ws = field(ten_discs());
    let mut trees = Vec::new();
    for neighbours in [Neighbours::Radius, Neighbours::KNearest] {
        let opts = RrtOptions {
            history_every: 500,
            neighbours,
            ..plain(5000, 42)
        };
        let a = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
        let b = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
        assert!(a.found());
        assert_eq!(a.path, b.path);
        assert_eq!(a.best_cost_history, b.best_cost_history);
        assert_eq!(a.tree, b.tree);
        assert_eq!(a.rejected_samples, b.rejected_samples);
        let c = rrt_star(
            &ws,
            &Unconstrained,
            START,
            GOAL,
            &RrtOptions { seed: 43, ..opts },
        )
        .expect("runs");
        assert_ne!(a.tree, c.tree);
        trees.push(a.tree);
    }
    assert_ne!(trees[0], trees[1], "the neighbour set changes the tree");
}

#[test]
fn a_time_limit_stops_on_the_clock() {
    let ws = field(ten_discs());
    let opts = RrtOptions {
        time_limit: Some(0.05),
        ..plain(usize::MAX, 1)
    };
    let res = rrt_star(&ws, &Unconstrained, START, GOAL, &opts).expect("runs");
    assert!(
        res.iterations % 256 == 0 && res.iterations > 0,
        "{}",
        res.iterations
    );
    assert!(
        res.elapsed_s >= 0.05 && res.elapsed_s < 1.0,
        "{}",
        res.elapsed_s
    );
}

#[test]
fn axis_aligned_runs_with_many_shared_coordinates_work() {
    // Start and goal on one horizontal line: the goal-biased steps share y = 100 exactly,
    // the case where kd-trees with fixed buckets can fail to split.
    let ws = field(vec![]);
    let opts = RrtOptions {
        goal_bias: 0.99,
        range: 0.5,
        ..plain(5_000, 3)
    };
    let res = rrt_star(&ws, &Unconstrained, [0.0, 100.0], [200.0, 100.0], &opts).expect("runs");
    let on_line = res.tree.iter().filter(|n| n.p[1] == 100.0).count();
    eprintln!("{on_line} of {} nodes at y = 100 exactly", res.nodes);
    assert!(on_line > 32, "more than a kd bucket's worth");
    assert!(res.found() && res.cost < 202.0, "{}", res.cost);
}

#[test]
fn shortcutting_keeps_the_path_free_never_longer_and_within_the_constraint() {
    let ws = Obstacles::new([0.0, 0.0, 200.0, 200.0], ten_discs(), vec![]).expect("ws");
    let opts = RrtOptions {
        iterations: 3000,
        seed: 5,
        ..RrtOptions::default()
    };
    let res = rrt_star(&ws, &Unconstrained, [10.0, 10.0], [190.0, 190.0], &opts).expect("plan");
    assert!(res.found());
    let (short, state) = planners::rrt::shortcut(&ws, &Unconstrained, &res.path);
    assert!(state.is_some());
    let len = |p: &[[f64; 2]]| -> f64 {
        p.windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    };
    assert_eq!(short.first(), res.path.first());
    assert_eq!(short.last(), res.path.last());
    assert!(
        len(&short) <= res.cost + 1e-9,
        "{} vs {}",
        len(&short),
        res.cost
    );
    assert!(short.len() <= res.path.len());
    let best = shortest_path(&ws, [10.0, 10.0], [190.0, 190.0])
        .expect("oracle")
        .length;
    assert!(len(&short) >= best - 1e-9);
    for w in short.windows(2) {
        assert!(ws.segment_free(w[0], w[1]));
    }
}
