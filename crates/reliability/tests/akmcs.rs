//! AK-MCS against the population's own Monte Carlo estimate on the benchmarks of Echard et
//! al. (2011), plus the options that change its course (EFF, variance, refit schedule, COV
//! target) and its behaviour on degenerate input.

mod common;
use common::in_pool;

use reliability::akmcs::{START_POPULATION, axial_rows, global_surrogate, grown_size};
use reliability::benchmarks::{FourBranch, Oscillator, Series};
use reliability::mc::monte_carlo_population;
use reliability::{
    AkMcs, AkMcsOptions, FnLimitState, Learning, LimitState, Population, Refit, ReliabilityError,
    StopReason,
};

fn run(opts: AkMcsOptions, ls: &dyn LimitState, pop: &mut Population) -> reliability::AkMcsResult {
    AkMcs::new(opts)
        .run(ls, pop, &mut |_| {})
        .expect("AK-MCS runs")
}

/// The headline check of the issue: 10^6 population, Pf within 2 % of the population's
/// Monte Carlo Pf, in about the paper's 126 calls.
#[test]
fn four_branch_one_million_matches_population_mc() {
    let ls = FourBranch::K6;
    let mut pop = Population::sample(&FourBranch::marginals(), 1_000_000, 1).expect("pop");
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    // The population estimate itself agrees with the published 4.416e-3 (10^6 samples too).
    assert!(
        (mc.pf - FourBranch::K6_PF).abs() < 3.0 * mc.cov * mc.pf,
        "{}",
        mc.pf
    );
    let res = run(
        AkMcsOptions {
            seed: 1,
            ..Default::default()
        },
        &ls,
        &mut pop,
    );
    let rel = (res.estimate.pf - mc.pf).abs() / mc.pf;
    println!(
        "four-branch: MC {:.4e}, AK-MCS {:.4e} ({} calls), rel {rel:.2e}",
        mc.pf, res.estimate.pf, res.calls
    );
    assert_eq!(res.stop, StopReason::Converged);
    assert!(rel <= 0.02, "relative error {rel}");
    assert!(res.calls <= 160, "{} calls (paper: 126)", res.calls);
    let last = res.history.last().expect("history");
    assert!(last.criterion >= 2.0 && last.full_pass && last.refit);
    assert_eq!(last.calls, res.calls);
    // Calls grow by one per iteration after the initial 12 random rows and the 4 axial
    // ones (the smallest and largest x1 and x2 of the population: four distinct rows).
    for (k, it) in res.history.iter().enumerate().skip(1) {
        assert!(it.calls == res.history[k - 1].calls || it.calls == res.history[k - 1].calls + 1);
    }
    assert_eq!(res.history[0].calls, 16);
}

/// Hyperparameters re-fitted only when the design grew by 10 %: Pf and calls stay as good
/// as with a re-fit at every iteration.
#[test]
fn geometric_refit_schedule_keeps_pf_and_calls() {
    let ls = FourBranch::K6;
    let pop = Population::sample(&FourBranch::marginals(), 200_000, 3).expect("pop");
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    let every = run(
        AkMcsOptions {
            seed: 3,
            ..Default::default()
        },
        &ls,
        &mut pop.clone(),
    );
    let geo = run(
        AkMcsOptions {
            seed: 3,
            refit: Refit::Geometric { ratio: 1.1 },
            ..Default::default()
        },
        &ls,
        &mut pop.clone(),
    );
    println!(
        "every: {} calls {:.4e}; geometric: {} calls {:.4e}; mc {:.4e}",
        every.calls, every.estimate.pf, geo.calls, geo.estimate.pf, mc.pf
    );
    for r in [&every, &geo] {
        assert_eq!(r.stop, StopReason::Converged);
        assert!((r.estimate.pf - mc.pf).abs() / mc.pf <= 0.02);
    }
    assert!(
        geo.calls as f64 <= 1.2 * every.calls as f64 + 5.0,
        "{} vs {}",
        geo.calls,
        every.calls
    );
    assert!(
        geo.history.iter().filter(|i| i.refit).count()
            < every.history.iter().filter(|i| i.refit).count()
    );
}

/// The second benchmark: the non-linear oscillator (six normal inputs), paper population
/// 7 x 10^4, 58 calls.
#[test]
fn oscillator_matches_population_mc() {
    let ls = Oscillator;
    let mut pop = Population::sample(&Oscillator::marginals(), 70_000, 5).expect("pop");
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    assert!(
        (mc.pf - Oscillator::PF).abs() < 3.0 * mc.cov * mc.pf,
        "{}",
        mc.pf
    );
    let res = run(
        AkMcsOptions {
            seed: 5,
            ..Default::default()
        },
        &ls,
        &mut pop,
    );
    let rel = (res.estimate.pf - mc.pf).abs() / mc.pf;
    println!(
        "oscillator: MC {:.4e}, AK-MCS {:.4e} ({} calls)",
        mc.pf, res.estimate.pf, res.calls
    );
    assert_eq!(res.stop, StopReason::Converged);
    assert!(rel <= 0.02, "relative error {rel}");
    assert!(res.calls <= 120, "{} calls (paper: 58)", res.calls);
}

#[test]
fn eff_learning_converges_too() {
    let ls = FourBranch::K6;
    let mut pop = Population::sample(&FourBranch::marginals(), 200_000, 7).expect("pop");
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    let res = run(
        AkMcsOptions {
            seed: 7,
            learning: Learning::Eff,
            ..Default::default()
        },
        &ls,
        &mut pop,
    );
    println!(
        "EFF: {} calls, {:.4e} vs {:.4e}",
        res.calls, res.estimate.pf, mc.pf
    );
    assert_eq!(res.stop, StopReason::Converged);
    assert!(res.history.last().expect("history").criterion <= 1e-3);
    assert!((res.estimate.pf - mc.pf).abs() / mc.pf <= 0.03);
}

/// Variance minimisation spends its calls everywhere, not at the limit state: after as
/// many calls as U needed it is further from the population Pf (Fig. 4.16b's ordering).
#[test]
fn variance_minimisation_is_less_accurate_at_equal_calls() {
    let ls = FourBranch::K6;
    let pop = Population::sample(&FourBranch::marginals(), 50_000, 11).expect("pop");
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    let u = run(
        AkMcsOptions {
            seed: 11,
            ..Default::default()
        },
        &ls,
        &mut pop.clone(),
    );
    let var = run(
        AkMcsOptions {
            seed: 11,
            learning: Learning::Variance,
            max_calls: u.calls,
            ..Default::default()
        },
        &ls,
        &mut pop.clone(),
    );
    assert_eq!(var.stop, StopReason::MaxCalls);
    assert_eq!(var.calls, u.calls);
    let eu = (u.estimate.pf - mc.pf).abs();
    let ev = (var.estimate.pf - mc.pf).abs();
    println!("U {eu:.3e} vs variance {ev:.3e} at {} calls", u.calls);
    assert!(eu < ev, "U error {eu} vs variance error {ev}");
}

/// The global comparator fitted to exactly AK-MCS's final design reproduces AK-MCS's final
/// model and hence its Pf (two code paths, one answer).
#[test]
fn global_surrogate_on_the_akmcs_design_gives_the_same_pf() {
    let ls = FourBranch::K6;
    let mut pop = Population::sample(&FourBranch::marginals(), 30_000, 13).expect("pop");
    let opts = AkMcsOptions {
        seed: 13,
        ..Default::default()
    };
    let res = run(opts.clone(), &ls, &mut pop);
    let design = res.model.train_x().to_vec();
    let glob = global_surrogate(&ls, &pop, &design, &opts.gp).expect("global");
    assert_eq!(glob.calls, res.calls);
    assert_eq!(glob.estimate.failures, res.estimate.failures);
}

#[test]
fn same_seed_same_result_whatever_the_thread_count() {
    let ls = FourBranch::K6;
    let go = |threads: usize| {
        in_pool(threads, || {
            let mut pop = Population::sample(&FourBranch::marginals(), 40_000, 17).expect("pop");
            let r = run(
                AkMcsOptions {
                    seed: 17,
                    ..Default::default()
                },
                &ls,
                &mut pop,
            );
            (r.estimate, r.calls, r.history, pop)
        })
    };
    let a = go(1);
    let b = go(3);
    assert_eq!(a.3, b.3);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
}

/// The COV target: a drawn population grows until COV <= 5 %; a given one cannot and says
/// so.
/// The axial rows of the initial design (`AkMcsOptions::axial`) are what lets AK-MCS find
/// every branch of the 5-branch series system: without them the ARD length scales of the
/// inputs whose branch the design never met grow to their bound and `U` stops the run with
/// the branch missing.
#[test]
fn axial_rows_find_every_branch_of_the_five_branch_series_system() {
    let s = Series::SET[3];
    assert_eq!(s.dim, 5);
    let exact = s.exact_pf();
    let start = Population::sample(&s.marginals(), START_POPULATION, 1).expect("pop");
    // The axial rows: per column the arg-min and arg-max, in column order.
    let rows = axial_rows(&start);
    assert_eq!(rows.len(), 10);
    for (j, pair) in rows.chunks(2).enumerate() {
        let col: Vec<f64> = (0..start.len()).map(|i| start.row(i)[j]).collect();
        let lo = col.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!((col[pair[0]], col[pair[1]]), (lo, hi));
        // The largest value of every input lies in its branch's failure region.
        assert!(hi > s.beta, "column {j}: max {hi}");
    }
    let opts = |axial| AkMcsOptions {
        seed: 1,
        axial,
        refit: Refit::Geometric { ratio: 1.1 },
        cov_target: Some(0.05),
        ..Default::default()
    };
    let mut pop = start.clone();
    let with = run(opts(true), &s, &mut pop);
    let mc = monte_carlo_population(&s, &pop).expect("mc");
    let z = (with.estimate.pf - exact) / (with.estimate.cov * with.estimate.pf);
    println!(
        "series-5 axial: Pf {:.4e} (population MC {:.4e}, exact {exact:.4e}, z {z:.2}), {} calls",
        with.estimate.pf, mc.pf, with.calls
    );
    assert_eq!(with.stop, StopReason::Converged);
    assert!(z.abs() < 3.0);
    // Against the population's own Monte Carlo: few misclassified rows.
    assert!((with.estimate.pf - mc.pf).abs() / mc.pf <= 0.03);
    let mut pop = start.clone();
    let without = run(opts(false), &s, &mut pop);
    let z = (without.estimate.pf - exact) / (without.estimate.cov * without.estimate.pf);
    println!(
        "series-5 random only: Pf {:.4e}, z {z:.2}, {} calls",
        without.estimate.pf, without.calls
    );
    assert!(
        z < -5.0,
        "the random design found every branch: the test lost its point"
    );
}

#[test]
fn cov_target_grows_a_drawn_population() {
    let ls = FourBranch::K6;
    let mut pop = Population::sample(&FourBranch::marginals(), 20_000, 19).expect("pop");
    let opts = AkMcsOptions {
        seed: 19,
        cov_target: Some(0.05),
        ..Default::default()
    };
    let res = run(opts.clone(), &ls, &mut pop);
    assert_eq!(res.stop, StopReason::Converged);
    assert!(res.estimate.cov <= 0.05, "{}", res.estimate.cov);
    // COV 5 % at Pf ~ 4.4e-3 needs N >= (1 - Pf) / (0.05^2 Pf) ~ 9.0e4: each growth goes
    // to 1.1 times what the Pf estimate of the converged smaller population asks for
    // (formerly the population doubled thrice, to 160,000).
    let mut sizes = vec![20_000];
    for w in res.history.windows(2) {
        if w[1].population != w[0].population {
            let want = grown_size(w[0].population, w[0].pf, 0.05, None, 10_000_000);
            assert_eq!(Some(w[1].population), want, "{:?}", w);
            assert!(w[0].cov > 0.05 && w[0].full_pass && w[0].refit);
            sizes.push(w[1].population);
        }
    }
    assert!(sizes.len() >= 2, "{sizes:?}");
    assert_eq!(res.population, *sizes.last().expect("size"));
    assert!((85_000..130_000).contains(&res.population), "{sizes:?}");
    assert_eq!(pop.len(), res.population);
    // The grown population starts with the rows of the first one.
    let first = Population::sample(&FourBranch::marginals(), 20_000, 19).expect("pop");
    assert_eq!(&pop.as_slice()[..40_000], first.as_slice());
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    assert!((res.estimate.pf - mc.pf).abs() / mc.pf <= 0.02);

    let fixed = Population::sample(&FourBranch::marginals(), 20_000, 19).expect("pop");
    let mut given = Population::from_rows(fixed.as_slice().to_vec(), 2).expect("rows");
    let res = run(opts, &ls, &mut given);
    assert_eq!(res.stop, StopReason::CovTargetUnmet);
    assert!(res.estimate.cov > 0.05);
}

#[test]
fn duplicate_population_rows_are_harmless() {
    let ls = FourBranch::K6;
    let base = Population::sample(&FourBranch::marginals(), 20_000, 23).expect("pop");
    let mut doubled = base.as_slice().to_vec();
    doubled.extend_from_slice(base.as_slice());
    let mut pop = Population::from_rows(doubled, 2).expect("rows");
    let mc = monte_carlo_population(&ls, &pop).expect("mc");
    let res = run(
        AkMcsOptions {
            seed: 23,
            ..Default::default()
        },
        &ls,
        &mut pop,
    );
    assert_eq!(res.stop, StopReason::Converged);
    assert!(
        (res.estimate.pf - mc.pf).abs() / mc.pf <= 0.03,
        "{} vs {}",
        res.estimate.pf,
        mc.pf
    );
}

#[test]
fn garbage_from_the_model_is_an_error_not_a_panic() {
    let pop = Population::sample(&FourBranch::marginals(), 5_000, 29).expect("pop");
    // NaN on part of the space.
    let nan = FnLimitState::new("nan model", 2, |x: &[f64]| {
        if x[0] > 1.0 { f64::NAN } else { 1.0 - x[1] }
    });
    let err = AkMcs::default()
        .run(&nan, &mut pop.clone(), &mut |_| {})
        .expect_err("NaN must fail");
    assert!(matches!(err, ReliabilityError::NonFinite { .. }), "{err}");
    assert!(err.to_string().contains("nan model"), "{err}");
    // A constant response cannot be modelled by a GP: a clear error naming the constant.
    let constant = FnLimitState::new("constant", 2, |_: &[f64]| 1.0);
    let err = AkMcs::default()
        .run(&constant, &mut pop.clone(), &mut |_| {})
        .expect_err("constant");
    assert!(err.to_string().contains("constant"), "{err}");
    // Options out of range.
    for bad in [
        AkMcsOptions {
            initial: 1,
            ..Default::default()
        },
        AkMcsOptions {
            initial: 10_000,
            ..Default::default()
        },
        AkMcsOptions {
            u_stop: -1.0,
            ..Default::default()
        },
        AkMcsOptions {
            screen_u: 1.0,
            ..Default::default()
        },
        AkMcsOptions {
            max_calls: 5,
            ..Default::default()
        },
        AkMcsOptions {
            refit: Refit::Geometric { ratio: 1.0 },
            ..Default::default()
        },
    ] {
        assert!(
            AkMcs::new(bad)
                .run(&FourBranch::K6, &mut pop.clone(), &mut |_| {})
                .is_err()
        );
    }
    // Dimension mismatch.
    let p3 =
        Population::sample(&[surrogate_gp::Marginal::STANDARD_NORMAL; 3], 100, 1).expect("pop");
    assert!(
        AkMcs::default()
            .run(&FourBranch::K6, &mut p3.clone(), &mut |_| {})
            .is_err()
    );
}
