//! Time outside the limit-state calls of AK-MCS (issue 16), printed, not asserted:
//!
//! - `per-iteration`: the three- and five-branch series systems on a fixed population of 10^6 rows
//!   with geometric refits (ratio 1.1) and the bounded screen, at most 1000 calls: median,
//!   mean and largest time per iteration outside the calls (the time between two
//!   iterations' records, less the time in the limit state);
//! - `totals`: the three-branch series system (Pf 2.5e-3) and the kinked problem (Pf 0.446)
//!   from a 10^4 population grown to COV 5 %: total time outside the calls, calls, Pf;
//! - `before` (slow): the former configuration on the series system, a fixed 10^6
//!   population with a refit at every iteration and the heuristic screen.
//!
//! `cargo run --release -p reliability --example akmcs_timing [-- per-iteration|totals|before]`

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use reliability::akmcs::START_POPULATION;
use reliability::benchmarks::{Kinked, Series};
use reliability::{AkMcs, AkMcsOptions, LimitState, Population, Refit};
use surrogate_gp::Marginal;

/// A limit state that adds up the time spent in it.
struct Timed<'a> {
    inner: &'a dyn LimitState,
    nanos: AtomicU64,
}

impl LimitState for Timed<'_> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn name(&self) -> String {
        self.inner.name()
    }
    fn eval(&self, x: &[f64]) -> reliability::Result<f64> {
        let t = Instant::now();
        let g = self.inner.eval(x);
        self.nanos
            .fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        g
    }
}

/// One run: (result, seconds per iteration outside the calls, total seconds outside).
fn timed_run(
    ls: &dyn LimitState,
    opts: AkMcsOptions,
    pop: &mut Population,
) -> (reliability::AkMcsResult, Vec<f64>, f64) {
    let timed = Timed {
        inner: ls,
        nanos: AtomicU64::new(0),
    };
    let start = Instant::now();
    let mut last = (0.0f64, 0u64);
    let mut per_iter = Vec::new();
    let r = AkMcs::new(opts)
        .run(&timed, pop, &mut |_| {
            let now = start.elapsed().as_secs_f64();
            let in_ls = timed.nanos.load(Ordering::Relaxed);
            per_iter.push((now - last.0) - (in_ls - last.1) as f64 * 1e-9);
            last = (now, in_ls);
        })
        .expect("AK-MCS");
    let total = start.elapsed().as_secs_f64() - timed.nanos.load(Ordering::Relaxed) as f64 * 1e-9;
    (r, per_iter, total)
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

fn report(name: &str, r: &reliability::AkMcsResult, per: &[f64], total: f64, exact: f64) {
    assert_eq!(
        per.len(),
        r.history.len(),
        "one observer call per iteration"
    );
    let mean = per.iter().sum::<f64>() / per.len() as f64;
    let max = per.iter().copied().fold(0.0, f64::max);
    let rows: Vec<f64> = r
        .history
        .iter()
        .filter(|i| !i.full_pass)
        .map(|i| i.predicted as f64)
        .collect();
    let screened = rows.len();
    // The figure: iterations with at most 500 design points.
    let upto: Vec<f64> = per
        .iter()
        .zip(&r.history)
        .filter(|(_, it)| it.calls <= 500)
        .map(|(t, _)| *t)
        .collect();
    let rows = if rows.is_empty() { 0.0 } else { median(&rows) };
    println!(
        "{name}: {} calls, {} iterations ({screened} screened, median {rows} rows \
         predicted), N {}, Pf {:.4e} (exact {exact:.4e}, COV {:.3}), stop {:?}; outside the \
         calls: total {total:.2} s, per iteration median {:.1} ms ({:.1} ms over the {} with n <= \
         500), mean {:.1} ms, max {:.0} ms",
        r.calls,
        r.history.len(),
        r.population,
        r.estimate.pf,
        r.estimate.cov,
        r.stop,
        median(per) * 1e3,
        median(&upto) * 1e3,
        upto.len(),
        mean * 1e3,
        max * 1e3
    );
}

fn fast(seed: u64) -> AkMcsOptions {
    AkMcsOptions {
        seed,
        refit: Refit::Geometric { ratio: 1.1 },
        max_calls: 1000,
        ..AkMcsOptions::default()
    }
}

fn problems() -> [(&'static str, &'static dyn LimitState, Vec<Marginal>, f64); 2] {
    [
        (
            "series-3",
            &Series::THREE,
            Series::THREE.marginals(),
            Series::THREE.exact_pf(),
        ),
        (
            "kinked",
            &Kinked::STANDARD,
            Kinked::marginals(),
            Kinked::STANDARD.exact_pf(),
        ),
    ]
}

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    if what == "per-iteration" || what == "all" {
        // The kinked problem on 10^6 rows is not here: its band of small U is a large
        // part of the population (it did not finish within 10 minutes).
        // The 5-branch system is the one of the set that needs about 500 design points.
        for ls in [Series::THREE, Series::SET[3]] {
            let mut pop = Population::sample(&ls.marginals(), 1_000_000, 1).expect("pop");
            let (r, per, total) = timed_run(&ls, fast(1), &mut pop);
            report(
                &format!("per-iteration, series-{}, N = 10^6", ls.dim),
                &r,
                &per,
                total,
                ls.exact_pf(),
            );
        }
    }
    if what == "totals" || what == "all" {
        for (name, ls, m, exact) in problems() {
            let mut pop = Population::sample(&m, START_POPULATION, 1).expect("pop");
            let opts = AkMcsOptions {
                cov_target: Some(0.05),
                ..fast(1)
            };
            let (r, per, total) = timed_run(ls, opts, &mut pop);
            report(&format!("totals, {name}, growing"), &r, &per, total, exact);
        }
    }
    if what == "before" {
        // The kinked problem is left out: on 10^6 rows with a refit at every iteration it
        // does not finish in reasonable time (issue 16: killed after 850 s).
        for (name, ls, m, exact) in problems().into_iter().take(1) {
            let mut pop = Population::sample(&m, 1_000_000, 1).expect("pop");
            let opts = AkMcsOptions {
                seed: 1,
                ..AkMcsOptions::default()
            };
            let (r, per, total) = timed_run(ls, opts, &mut pop);
            report(&format!("before, {name}, N = 10^6"), &r, &per, total, exact);
        }
    }
}
