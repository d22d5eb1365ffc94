//! The AK-MCS benchmark set of issue 16 against plain Monte Carlo, printed as a table:
//! series systems in 2-5 dimensions, the kinked large-`Pf` problem, the smooth parabolic
//! small-`Pf` problem, the four-branch system (k = 6) and the oscillator. For each:
//!
//! - plain Monte Carlo with `--mc N` samples (default `10^7`) on a seed of its own;
//! - AK-MCS+U from a `10^4` population grown to COV 5 % (geometric refits, ratio 1.1, the
//!   bounded screen), at most 1000 calls;
//! - `z`: the difference of the two estimates in units of the AK-MCS population's Monte
//!   Carlo standard deviation `COV x Pf`, and in units of the combined standard deviation
//!   of both estimates;
//! - the exact `Pf` where the problem has one, and the final population's own Monte Carlo
//!   `Pf` (every row evaluated): AK-MCS estimates that number, so the difference between
//!   the two is the surrogate's misclassification and the rest is the population's
//!   sampling error.
//!
//! `cargo run --release -p reliability --example akmcs_benchmarks [-- --mc 1e7 --seed 1]`

use std::time::Instant;

use reliability::akmcs::START_POPULATION;
use reliability::benchmarks::{FourBranch, Kinked, Oscillator, Parabolic, Series};
use reliability::mc::{monte_carlo, monte_carlo_population};
use reliability::{AkMcs, AkMcsOptions, LimitState, Population, Refit};
use surrogate_gp::Marginal;

type Problem = (String, Box<dyn LimitState>, Vec<Marginal>, Option<f64>);

fn problems() -> Vec<Problem> {
    let mut v: Vec<Problem> = Series::SET
        .iter()
        .map(|s| {
            (
                format!("series-{}", s.dim),
                Box::new(*s) as Box<dyn LimitState>,
                s.marginals(),
                Some(s.exact_pf()),
            )
        })
        .collect();
    v.push((
        "kinked".into(),
        Box::new(Kinked::STANDARD),
        Kinked::marginals(),
        Some(Kinked::STANDARD.exact_pf()),
    ));
    v.push((
        "parabolic".into(),
        Box::new(Parabolic::STANDARD),
        Parabolic::marginals(),
        Some(Parabolic::STANDARD.exact_pf()),
    ));
    v.push((
        "four-branch-k6".into(),
        Box::new(FourBranch::K6),
        FourBranch::marginals(),
        None,
    ));
    v.push((
        "oscillator".into(),
        Box::new(Oscillator),
        Oscillator::marginals(),
        None,
    ));
    v
}

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|s| {
            s.parse::<f64>()
                .unwrap_or_else(|_| panic!("{name} wants a number, got {s}"))
        })
        .unwrap_or(default)
}

fn main() {
    let mc_n = arg("--mc", 1e7) as usize;
    let seed = arg("--seed", 1.0) as u64;
    println!(
        "| problem | exact Pf | plain MC Pf (N = {mc_n:.0e}) | MC COV | AK-MCS Pf | N | COV | \
         population's MC Pf | calls | stop | z (AK COV) | z (both) | AK s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, ls, m, exact) in problems() {
        // A seed far from the AK-MCS population's, so the two estimates are independent.
        let mc = monte_carlo(ls.as_ref(), &m, mc_n, 1_000_003 + seed).expect("monte carlo");
        let mut pop = Population::sample(&m, START_POPULATION, seed).expect("population");
        let t = Instant::now();
        let r = AkMcs::new(AkMcsOptions {
            seed,
            refit: Refit::Geometric { ratio: 1.1 },
            cov_target: Some(0.05),
            max_calls: 1000,
            ..AkMcsOptions::default()
        })
        .run(ls.as_ref(), &mut pop, &mut |_| {})
        .expect("AK-MCS");
        let secs = t.elapsed().as_secs_f64();
        let own = monte_carlo_population(ls.as_ref(), &pop).expect("population MC");
        let sd_ak = r.estimate.cov * r.estimate.pf;
        let sd_mc = mc.cov * mc.pf;
        let d = r.estimate.pf - mc.pf;
        println!(
            "| {name} | {} | {:.4e} | {:.4} | {:.4e} | {} | {:.4} | {:.4e} | {} | {:?} | {:+.2} | \
             {:+.2} | {secs:.2} |",
            exact.map_or("-".to_string(), |e| format!("{e:.4e}")),
            mc.pf,
            mc.cov,
            r.estimate.pf,
            r.population,
            r.estimate.cov,
            own.pf,
            r.calls,
            r.stop,
            d / sd_ak,
            d / (sd_ak * sd_ak + sd_mc * sd_mc).sqrt(),
        );
    }
}
