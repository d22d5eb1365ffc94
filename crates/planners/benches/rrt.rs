//! Criterion benchmarks of RRT* (Sec. 5.1.3) on 200 m x 200 m with the ten discs of
//! `tests/rrt.rs`, from (10, 10) to (190, 190), step 5 m, default gamma (Eq. 5.2):
//! - (a) plain RRT*, 100,000 iterations (target: at most 1 s, i.e. at least 100,000
//!   iterations per second);
//! - (b) the time until the best cost is within 0.5 % of the exact optimum (the tangent
//!   visibility graph of `rrt::oracle`), plain and informed, and the gap left after a 1 s
//!   time limit;
//!
//! each with the neighbour radius of Eq. 5.2 (the default) and with the k nearest nodes
//! (k-nearest RRT*, `Neighbours::KNearest`).
//!
//! The figures are printed with `eprintln!` before the timed runs. The time to reach 0.5 %
//! is measured exactly: the iteration that first reached it is read off a 1 s run's cost
//! history, and a run of just that many iterations (same seed, no time limit, so the same
//! trajectory) is timed.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use planners::rrt::oracle::shortest_path;
use planners::{Disc, Neighbours, Obstacles, RrtOptions, Unconstrained, rrt_star};

const START: [f64; 2] = [10.0, 10.0];
const GOAL: [f64; 2] = [190.0, 190.0];

/// The layout of `tests/rrt.rs`.
fn ten_discs() -> Obstacles {
    let discs = [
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
    .collect();
    Obstacles::new([0.0, 0.0, 200.0, 200.0], discs, vec![]).expect("layout")
}

const RADIUS: Neighbours = Neighbours::Radius;
const K_NEAREST: Neighbours = Neighbours::KNearest;

fn opts(iterations: usize, informed: bool, seed: u64, neighbours: Neighbours) -> RrtOptions {
    RrtOptions {
        iterations,
        informed,
        seed,
        neighbours,
        ..Default::default()
    }
}

/// Prints the figures; returns the iterations plain RRT* (seed 0) needed for 0.5 %.
fn report(ws: &Obstacles, opt: f64, nb: Neighbours) -> Option<usize> {
    let mut first = None;
    let name = nb.name();
    for seed in 0..3 {
        let r = rrt_star(
            ws,
            &Unconstrained,
            START,
            GOAL,
            &opts(100_000, false, seed, nb),
        )
        .expect("run");
        eprintln!(
            "rrt (a) {name} seed {seed}: 100,000 plain iterations in {:.3} s = {:.0} it/s, {} \
             nodes, gap {:.4} %",
            r.elapsed_s,
            r.iterations as f64 / r.elapsed_s,
            r.nodes,
            100.0 * (r.cost - opt) / opt
        );
    }
    for informed in [false, true] {
        for seed in 0..3 {
            let o = RrtOptions {
                time_limit: Some(1.0),
                ..opts(usize::MAX, informed, seed, nb)
            };
            let r = rrt_star(ws, &Unconstrained, START, GOAL, &o).expect("run");
            let hit = r
                .best_cost_history
                .iter()
                .find(|&&(_, c)| c <= 1.005 * opt)
                .map(|&(i, _)| i);
            let to_hit = hit.map(|k| {
                let t = rrt_star(
                    ws,
                    &Unconstrained,
                    START,
                    GOAL,
                    &opts(k, informed, seed, nb),
                )
                .expect("run");
                t.elapsed_s
            });
            if !informed && seed == 0 {
                first = hit;
            }
            eprintln!(
                "rrt (b) {name} informed {informed} seed {seed}: 1 s limit: {} iterations \
                 ({:.0} it/s), gap {:.4} %; within 0.5 % after {} iterations = {} s",
                r.iterations,
                r.iterations as f64 / r.elapsed_s,
                100.0 * (r.cost - opt) / opt,
                hit.map_or("never".into(), |k| k.to_string()),
                to_hit.map_or("-".into(), |t| format!("{t:.3}"))
            );
        }
    }
    first
}

fn bench_rrt(c: &mut Criterion) {
    let ws = ten_discs();
    let opt = shortest_path(&ws, START, GOAL).expect("oracle").length;
    eprintln!(
        "rrt: oracle optimum {opt:.4} m (straight line {:.4} m)",
        180f64.hypot(180.0)
    );
    let mut g = c.benchmark_group("rrt");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    // The radius mode keeps its bench names, k-nearest gets a `k_nearest_` prefix (a filter
    // picks the timed runs; the figures are printed for both modes whatever the filter).
    let hits = [report(&ws, opt, RADIUS), report(&ws, opt, K_NEAREST)];
    for ((nb, prefix), hit) in [(RADIUS, ""), (K_NEAREST, "k_nearest_")]
        .into_iter()
        .zip(hits)
    {
        g.bench_function(format!("{prefix}plain_100k_iterations_ten_discs"), |b| {
            b.iter(|| {
                black_box(
                    rrt_star(
                        &ws,
                        &Unconstrained,
                        START,
                        GOAL,
                        &opts(100_000, false, 0, nb),
                    )
                    .expect("run"),
                )
            })
        });
        if let Some(k) = hit {
            g.bench_function(
                format!("{prefix}plain_until_within_0.5pct_of_oracle"),
                |b| {
                    b.iter(|| {
                        black_box(
                            rrt_star(&ws, &Unconstrained, START, GOAL, &opts(k, false, 0, nb))
                                .expect("run"),
                        )
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench_rrt);
criterion_main!(benches);
