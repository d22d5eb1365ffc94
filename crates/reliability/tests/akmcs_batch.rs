//! Batches of design points per AK-MCS iteration by the kriging believer (issue 16, item 3):
//! batches of four reach the exact Pf of the
//! four-branch system, the three-branch series system and the kinked problem in fewer
//! iterations, each batch is one call of the limit state's batch evaluation, and the run does
//! not depend on the thread count.

mod common;
use common::in_pool;

use std::sync::Mutex;

use reliability::akmcs::START_POPULATION;
use reliability::benchmarks::{FourBranch, Kinked, Series};
use reliability::{AkMcs, AkMcsOptions, AkMcsResult, LimitState, Population, Refit, StopReason};

fn run(opts: AkMcsOptions, ls: &dyn LimitState, pop: &mut Population) -> AkMcsResult {
    AkMcs::new(opts)
        .run(ls, pop, &mut |_| {})
        .expect("AK-MCS runs")
}

/// The options of the fast path with `batch` points per iteration.
fn fast(seed: u64, batch: usize, cov_target: Option<f64>) -> AkMcsOptions {
    AkMcsOptions {
        seed,
        batch,
        refit: Refit::Geometric { ratio: 1.1 },
        cov_target,
        max_calls: 600,
        ..AkMcsOptions::default()
    }
}

/// `|Pf - exact|` in units of the Monte Carlo COV of `r`'s own population.
fn cov_off(r: &AkMcsResult, exact: f64) -> f64 {
    (r.estimate.pf - exact).abs() / (r.estimate.cov * r.estimate.pf)
}

/// Runs `K = 1` and `K = 4` from the same population; both within 3 Monte Carlo COV of
/// `exact`, and fewer iterations with `K = 4`.
fn one_and_four(ls: &dyn LimitState, pop: &Population, seed: u64, cov: Option<f64>, exact: f64) {
    let one = run(fast(seed, 1, cov), ls, &mut pop.clone());
    let four = run(fast(seed, 4, cov), ls, &mut pop.clone());
    let name = ls.name();
    for (k, r) in [(1, &one), (4, &four)] {
        println!(
            "{name}, K = {k}: {} calls, {} iterations, Pf {:.4e} (COV {:.3}, N {}) vs \
             exact {exact:.4e}, {:.2} COV off",
            r.calls,
            r.history.len(),
            r.estimate.pf,
            r.estimate.cov,
            r.population,
            cov_off(r, exact)
        );
        assert_eq!(r.stop, StopReason::Converged, "{name}, K = {k}");
        assert!(cov_off(r, exact) <= 3.0, "{name}, K = {k}: Pf off");
    }
    assert!(
        four.history.len() < one.history.len(),
        "{name}: {} iterations with K = 4, {} with K = 1",
        four.history.len(),
        one.history.len()
    );
}

#[test]
fn batches_of_four_keep_the_pf_in_fewer_iterations() {
    let sample =
        |m: &[surrogate_gp::Marginal], n, seed| Population::sample(m, n, seed).expect("pop");
    let four_branch = sample(&FourBranch::marginals(), 100_000, 3);
    one_and_four(&FourBranch::K6, &four_branch, 3, None, FourBranch::K6_PF);
    let ls = Series::THREE;
    let series = sample(&Series::THREE.marginals(), START_POPULATION, 13);
    one_and_four(&ls, &series, 13, Some(0.05), ls.exact_pf());
    let ls = Kinked::STANDARD;
    let kinked = sample(&Kinked::marginals(), START_POPULATION, 17);
    one_and_four(&ls, &kinked, 17, Some(0.05), ls.exact_pf());
}

/// A limit state that records the size of every batch it is asked for.
struct Counting<'a> {
    inner: &'a dyn LimitState,
    batches: Mutex<Vec<usize>>,
}

impl LimitState for Counting<'_> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn eval(&self, x: &[f64]) -> reliability::Result<f64> {
        self.inner.eval(x)
    }
    fn eval_batch(&self, x: &[f64]) -> reliability::Result<Vec<f64>> {
        self.batches
            .lock()
            .expect("lock")
            .push(x.len() / self.dim());
        self.inner.eval_batch(x)
    }
}

/// Each iteration's points go to the limit state as one batch of `K` (the last one cut to
/// the call budget), the calls are counted one per point, and a batch holds distinct rows.
#[test]
fn a_batch_is_one_evaluation_of_k_points() {
    let ls = Counting {
        inner: &FourBranch::K6,
        batches: Mutex::new(Vec::new()),
    };
    let mut pop = Population::sample(&FourBranch::marginals(), 20_000, 29).expect("pop");
    // The initial design: 12 random rows and the 4 axial ones (smallest and largest x1, x2).
    let opts = AkMcsOptions {
        max_calls: 16 + 3 * 5 + 2,
        ..fast(29, 5, None)
    };
    let r = run(opts, &ls, &mut pop);
    assert_eq!(r.stop, StopReason::MaxCalls);
    let batches = ls.batches.into_inner().expect("lock");
    assert_eq!(batches, vec![16, 5, 5, 5, 2]);
    assert_eq!(r.calls, 33);
    assert_eq!(r.model.n_train(), 33);
    let calls: Vec<usize> = r.history.iter().map(|i| i.calls).collect();
    assert_eq!(calls, vec![16, 21, 26, 31, 33]);
    let x = r.model.train_x();
    let rows: Vec<&[f64]> = x.chunks(2).collect();
    for (a, ra) in rows.iter().enumerate() {
        assert!(rows[..a].iter().all(|rb| rb != ra), "row {a} repeated");
    }
}

#[test]
fn batches_are_the_same_whatever_the_thread_count() {
    let go = |threads: usize| {
        in_pool(threads, || {
            let mut pop = Population::sample(&FourBranch::marginals(), 40_000, 31).expect("pop");
            let r = run(fast(31, 4, None), &FourBranch::K6, &mut pop);
            (r.estimate, r.calls, r.history, r.model.train_x().to_vec())
        })
    };
    let (a, b) = (go(1), go(3));
    assert_eq!(a, b);
    assert!(a.1 > 12, "the run learned something");
}

/// Between refits every added point, batch or not, goes in by the `O(n^2)` one-row Cholesky
/// extension of `Gp::add_point`; the model a run ends with on its call budget (no refit
/// since the initial design) predicts as a from-scratch factorisation of the same design at
/// the same hyperparameters, to 1e-9 relative, and holds the true values only (the
/// believer's pseudo-observations stay in its copy).
#[test]
fn incremental_updates_equal_a_fresh_factorisation() {
    for batch in [1, 4] {
        let ls = FourBranch::K6;
        let mut pop = Population::sample(&FourBranch::marginals(), 20_000, 37).expect("pop");
        let opts = AkMcsOptions {
            max_calls: 60,
            refit: Refit::Geometric { ratio: 100.0 },
            ..fast(37, batch, None)
        };
        let r = run(opts, &ls, &mut pop);
        assert_eq!(r.stop, StopReason::MaxCalls, "batch {batch}");
        assert_eq!(r.model.n_train(), 60);
        assert!(r.history.iter().skip(1).all(|i| !i.refit), "batch {batch}");
        let (x, y) = (r.model.train_x(), r.model.train_y());
        let truth = ls.eval_batch(x).expect("g");
        assert_eq!(y, truth.as_slice(), "batch {batch}: design values");
        let hyp = r.model.hyperparameters();
        let fresh = surrogate_gp::Gp::from_hyperparameters(x, 60, 2, y, hyp).expect("fresh");
        let q = &pop.as_slice()[..2 * 2000];
        let (a, b) = (r.model.predict(q).expect("p"), fresh.predict(q).expect("p"));
        let s2 = fresh.process_variance();
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            let dm = (a.mean[i] - b.mean[i]).abs() / b.mean[i].abs().max(1.0);
            let dv = (a.variance[i] - b.variance[i]).abs() / s2;
            worst = worst.max(dm).max(dv);
        }
        println!("batch {batch}: largest relative difference {worst:.2e}");
        assert!(worst <= 1e-9, "batch {batch}: {worst:e}");
        assert!((r.model.process_variance() - s2).abs() <= 1e-9 * s2);
    }
}
