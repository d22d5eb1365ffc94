//! AK-MCS with a population sized to the COV target and the bounded screen (issue 16): the
//! screen against full re-prediction on the same seed, and the crate's own benchmarks (a
//! three-branch series system, Pf 2.5e-3, and a kinked two-input problem, Pf 0.446) against
//! their exact Pf, starting from a 10^4 population.

mod common;
use common::in_pool;

use reliability::akmcs::{START_POPULATION, grown_size};
use reliability::benchmarks::{FourBranch, Kinked, Series};
use reliability::{AkMcs, AkMcsOptions, AkMcsResult, LimitState, Population, Refit, StopReason};
use surrogate_gp::Marginal;

fn run(opts: AkMcsOptions, ls: &dyn LimitState, pop: &mut Population) -> AkMcsResult {
    AkMcs::new(opts)
        .run(ls, pop, &mut |_| {})
        .expect("AK-MCS runs")
}

/// The options of the fast path: U learning, geometric refits (bounded screen), the COV
/// target of Echard et al.
fn fast(seed: u64) -> AkMcsOptions {
    AkMcsOptions {
        seed,
        refit: Refit::Geometric { ratio: 1.1 },
        cov_target: Some(0.05),
        max_calls: 600,
        ..AkMcsOptions::default()
    }
}

/// Runs `opts` screened and with full re-prediction on the same population; asserts the
/// same course (calls, Pf of every iteration, refits, stop, final estimate) and returns
/// (screened, full).
fn screened_and_full(
    opts: AkMcsOptions,
    ls: &dyn LimitState,
    marginals: &[Marginal],
    n: usize,
    seed: u64,
) -> (AkMcsResult, AkMcsResult) {
    let pop = Population::sample(marginals, n, seed).expect("pop");
    let screened = run(opts.clone(), ls, &mut pop.clone());
    let full = run(
        AkMcsOptions {
            full_prediction: true,
            ..opts
        },
        ls,
        &mut pop.clone(),
    );
    let name = ls.name();
    assert_eq!(screened.calls, full.calls, "{name}: calls");
    assert_eq!(screened.stop, full.stop, "{name}: stop");
    assert_eq!(screened.estimate, full.estimate, "{name}: final estimate");
    assert_eq!(screened.population, full.population, "{name}: population");
    assert_eq!(
        screened.history.len(),
        full.history.len(),
        "{name}: stop iteration"
    );
    for (k, (a, b)) in screened.history.iter().zip(&full.history).enumerate() {
        assert_eq!(
            (a.calls, a.pf, a.refit, a.population),
            (b.calls, b.pf, b.refit, b.population),
            "{name}: iteration {k}"
        );
        assert!(b.full_pass && b.predicted == b.population);
        // Below the stop level the criterion is the same (the screen's minimum is the
        // population's); at or above it both made a full pass.
        if b.criterion < 2.0 || a.full_pass {
            assert!(
                (a.criterion - b.criterion).abs() <= 1e-9 * b.criterion.abs().max(1.0),
                "{name}: iteration {k}: {} vs {}",
                a.criterion,
                b.criterion
            );
        }
    }
    (screened, full)
}

/// Total rows predicted over a run.
fn predicted(r: &AkMcsResult) -> usize {
    r.history.iter().map(|i| i.predicted).sum()
}

#[test]
fn bounded_screen_gives_the_course_of_full_prediction() {
    let cases: [(&dyn LimitState, Vec<Marginal>, usize, u64); 3] = [
        (&FourBranch::K6, FourBranch::marginals(), 100_000, 3),
        (&Series::THREE, Series::THREE.marginals(), 60_000, 5),
        (&Kinked::STANDARD, Kinked::marginals(), 5_000, 7),
    ];
    for (ls, m, n, seed) in cases {
        let opts = AkMcsOptions {
            cov_target: None,
            ..fast(seed)
        };
        let (s, f) = screened_and_full(opts, ls, &m, n, seed);
        println!(
            "{}: {} calls, pf {:.4e}, {} iterations; predicted rows {} screened vs {} full",
            ls.name(),
            s.calls,
            s.estimate.pf,
            s.history.len(),
            predicted(&s),
            predicted(&f)
        );
        assert_eq!(s.stop, StopReason::Converged);
        assert!(s.history.iter().any(|i| !i.full_pass));
        assert!(
            predicted(&s) * 2 < predicted(&f),
            "the screen must save work"
        );
    }
}

/// With a population that grows from 10^4 rows, the screen still follows the full path
/// (the enlargement invalidates the bound, and the new rows are predicted at once).
#[test]
fn bounded_screen_follows_full_prediction_through_growth() {
    let ls = Series::THREE;
    let (s, _) = screened_and_full(
        fast(11),
        &ls,
        &Series::THREE.marginals(),
        START_POPULATION,
        11,
    );
    assert!(s.population > START_POPULATION);
}

/// Asserts `r` agrees with `exact` within 3 Monte Carlo COV of its own population.
fn within_three_cov(name: &str, r: &AkMcsResult, exact: f64) {
    let z = (r.estimate.pf - exact).abs() / (r.estimate.cov * r.estimate.pf);
    println!(
        "{name}: AK-MCS {:.4e} (COV {:.3}, N {}) vs exact {exact:.4e}, {z:.2} COV, {} calls",
        r.estimate.pf, r.estimate.cov, r.population, r.calls
    );
    assert!(z <= 3.0, "{name}: {z} COV off");
}

#[test]
fn series_three_grows_to_the_target_and_matches_the_exact_pf() {
    let ls = Series::THREE;
    let mut pop = Population::sample(&Series::THREE.marginals(), START_POPULATION, 13).expect("p");
    let r = run(fast(13), &ls, &mut pop);
    assert_eq!(r.stop, StopReason::Converged);
    assert!(r.estimate.cov <= 0.05, "{}", r.estimate.cov);
    within_three_cov("series-3", &r, ls.exact_pf());
    // COV 5 % at Pf 2.5e-3 needs 1.6e5 rows: the population grew, to 1.1 times what the
    // Pf estimate before the growth asked for.
    assert!(r.population >= 150_000, "{}", r.population);
    let grew: Vec<_> = r
        .history
        .windows(2)
        .filter(|w| w[1].population != w[0].population)
        .collect();
    assert!(!grew.is_empty());
    for w in grew {
        let want = grown_size(w[0].population, w[0].pf, 0.05, None, 10_000_000);
        assert_eq!(Some(w[1].population), want);
    }
    assert_eq!(
        r.history.first().map(|i| i.population),
        Some(START_POPULATION)
    );
}

#[test]
fn kinked_large_pf_matches_the_exact_pf_without_growing() {
    let ls = Kinked::STANDARD;
    let mut pop = Population::sample(&Kinked::marginals(), START_POPULATION, 17).expect("pop");
    let r = run(fast(17), &ls, &mut pop);
    assert_eq!(r.stop, StopReason::Converged);
    within_three_cov("kinked", &r, ls.exact_pf());
    // At Pf ~ 0.446, 10^4 rows already give COV ~ 1 %.
    assert_eq!(r.population, START_POPULATION);
    assert!(r.estimate.cov < 0.012);
}

#[test]
fn a_fixed_population_does_not_grow() {
    let ls = Series::THREE;
    let mut pop = Population::sample(&Series::THREE.marginals(), START_POPULATION, 19).expect("p");
    let r = run(
        AkMcsOptions {
            max_population: START_POPULATION,
            ..fast(19)
        },
        &ls,
        &mut pop,
    );
    assert_eq!(r.stop, StopReason::CovTargetUnmet);
    assert_eq!(r.population, START_POPULATION);
    assert_eq!(pop.len(), START_POPULATION);
    assert!(r.estimate.cov > 0.05);
}

#[test]
fn grown_size_solves_the_cov_for_n() {
    // Pf 0.01, COV 0.05: N = 0.99 / (0.0025 * 0.01) = 39,600, times 1.1.
    assert_eq!(
        grown_size(10_000, 0.01, 0.05, None, 10_000_000),
        Some(43_560)
    );
    // Capped by the maximum, and none once there.
    assert_eq!(grown_size(10_000, 0.01, 0.05, None, 20_000), Some(20_000));
    assert_eq!(grown_size(20_000, 0.01, 0.05, None, 20_000), None);
    // No failure seen: doubles.
    assert_eq!(
        grown_size(10_000, 0.0, 0.05, None, 10_000_000),
        Some(20_000)
    );
    // A fixed increment, refused past the maximum.
    assert_eq!(
        grown_size(10_000, 0.01, 0.05, Some(5), 10_000_000),
        Some(10_005)
    );
    assert_eq!(grown_size(10_000, 0.01, 0.05, Some(5), 10_004), None);
    // Always at least one row more.
    assert_eq!(grown_size(10_000, 0.5, 0.5, None, 10_000_000), Some(10_001));
}

#[test]
fn screened_growing_run_is_the_same_whatever_the_thread_count() {
    let ls = Series::THREE;
    let go = |threads: usize| {
        in_pool(threads, || {
            let mut pop =
                Population::sample(&Series::THREE.marginals(), START_POPULATION, 23).expect("pop");
            let r = run(fast(23), &ls, &mut pop);
            (r.estimate, r.calls, r.history, pop)
        })
    };
    let a = go(1);
    let b = go(3);
    assert!(a.3.len() > START_POPULATION);
    assert_eq!(a.3, b.3);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
}
