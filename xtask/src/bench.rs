//! `cargo xtask bench akmcs`: the time AK-MCS spends outside the limit-state calls (issue 16),
//! measured on the crate's benchmark problems and written to `target/bench/akmcs.json`:
//!
//! - `per_iteration`: the three- and five-branch series systems on a fixed population of
//!   10^6 rows with geometric refits (ratio 1.1) and the bounded screen, at most 500 calls:
//!   median, mean and largest time per iteration outside the calls (the time between two
//!   iterations' records, less the time in the limit state), the median over the iterations
//!   with at most 500 design points being the figure (target 20 ms);
//! - `totals`: the three-branch series system (Pf 2.5e-3) and the kinked problem (Pf 0.446)
//!   from a 10^4 population grown to COV 5 %: total time outside the calls (target 10 s),
//!   calls, Pf against the exact value;
//! - with `--before` also the former configuration on the series system (a fixed 10^6
//!   population, a refit at every iteration, the heuristic screen; minutes).
//!
//! `--quick` runs the per-iteration part on 10^5 rows and at most 150 calls (a smoke test,
//! not the figure).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use reliability::akmcs::START_POPULATION;
use reliability::benchmarks::{Kinked, Series};
use reliability::{AkMcs, AkMcsOptions, AkMcsResult, LimitState, Population, Refit};
use serde::Serialize;
use surrogate_gp::Marginal;

/// `<workspace>/target/bench`.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench")
}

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

/// One measured run.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// Problem and setting.
    pub name: String,
    /// Calls of the limit state.
    pub calls: usize,
    /// Iterations.
    pub iterations: usize,
    /// Iterations that were screened (not full passes).
    pub screened: usize,
    /// Median rows given a fresh mean per screened iteration.
    pub median_rows_predicted: f64,
    /// Final population size.
    pub population: usize,
    /// The `Pf` estimate.
    pub pf: f64,
    /// Its coefficient of variation.
    pub cov: f64,
    /// The exact `Pf`.
    pub exact_pf: f64,
    /// Why the run stopped.
    pub stop: String,
    /// Seconds outside the calls, in total.
    pub total_s: f64,
    /// Median milliseconds outside the calls per iteration.
    pub median_ms: f64,
    /// The same over the iterations with at most 500 design points (the figure).
    pub median_ms_n500: f64,
    /// Mean milliseconds per iteration.
    pub mean_ms: f64,
    /// Largest milliseconds of one iteration (a full pass).
    pub max_ms: f64,
}

impl Timing {
    fn line(&self) -> String {
        format!(
            "{}: {} calls, {} iterations ({} screened, median {} rows predicted), N {}, Pf \
             {:.4e} (exact {:.4e}, COV {:.3}), stop {}; outside the calls: total {:.2} s, per \
             iteration median {:.1} ms ({:.1} ms with n <= 500), mean {:.1} ms, max {:.0} ms",
            self.name,
            self.calls,
            self.iterations,
            self.screened,
            self.median_rows_predicted,
            self.population,
            self.pf,
            self.exact_pf,
            self.cov,
            self.stop,
            self.total_s,
            self.median_ms,
            self.median_ms_n500,
            self.mean_ms,
            self.max_ms
        )
    }
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// Runs `opts` on `ls` over `pop` and times it.
fn timed_run(
    name: String,
    ls: &dyn LimitState,
    exact_pf: f64,
    opts: AkMcsOptions,
    pop: &mut Population,
) -> anyhow::Result<Timing> {
    let timed = Timed {
        inner: ls,
        nanos: AtomicU64::new(0),
    };
    let start = Instant::now();
    let mut last = (0.0f64, 0u64);
    let mut per = Vec::new();
    let r: AkMcsResult = AkMcs::new(opts).run(&timed, pop, &mut |_| {
        let now = start.elapsed().as_secs_f64();
        let in_ls = timed.nanos.load(Ordering::Relaxed);
        per.push((now - last.0) - (in_ls - last.1) as f64 * 1e-9);
        last = (now, in_ls);
    })?;
    let total_s = start.elapsed().as_secs_f64() - timed.nanos.load(Ordering::Relaxed) as f64 * 1e-9;
    let rows: Vec<f64> = r
        .history
        .iter()
        .filter(|i| !i.full_pass)
        .map(|i| i.predicted as f64)
        .collect();
    let upto: Vec<f64> = per
        .iter()
        .zip(&r.history)
        .filter(|(_, it)| it.calls <= 500)
        .map(|(t, _)| *t)
        .collect();
    Ok(Timing {
        name,
        calls: r.calls,
        iterations: r.history.len(),
        screened: rows.len(),
        median_rows_predicted: if rows.is_empty() { 0.0 } else { median(&rows) },
        population: r.population,
        pf: r.estimate.pf,
        cov: r.estimate.cov,
        exact_pf,
        stop: format!("{:?}", r.stop),
        total_s,
        median_ms: median(&per) * 1e3,
        median_ms_n500: median(&upto) * 1e3,
        mean_ms: per.iter().sum::<f64>() / per.len().max(1) as f64 * 1e3,
        max_ms: per.iter().copied().fold(0.0, f64::max) * 1e3,
    })
}

fn fast(max_calls: usize) -> AkMcsOptions {
    AkMcsOptions {
        seed: 1,
        refit: Refit::Geometric { ratio: 1.1 },
        max_calls,
        ..AkMcsOptions::default()
    }
}

/// The measurements and where they were written.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Fixed 10^6 populations (10^5 with `--quick`).
    pub per_iteration: Vec<Timing>,
    /// Populations grown from 10^4 rows to COV 5 %.
    pub totals: Vec<Timing>,
    /// The former configuration (with `--before`).
    pub before: Vec<Timing>,
    /// Threads available.
    pub threads: usize,
    /// Git revision measured.
    pub revision: String,
    /// The JSON file written.
    pub written: PathBuf,
}

/// Runs the AK-MCS timings (see the module docs) and writes `dir/akmcs.json`.
pub fn run_akmcs(dir: &Path, quick: bool, before: bool) -> anyhow::Result<BenchReport> {
    std::fs::create_dir_all(dir)?;
    let (rows, max_calls) = if quick {
        (100_000, 150)
    } else {
        (1_000_000, 500)
    };
    let mut per_iteration = Vec::new();
    // The kinked problem is not run on 10^6 rows: its band of small U is a large part of
    // the population. The five-branch system is the one of the set that needs about 500
    // design points.
    for ls in [Series::THREE, Series::SET[3]] {
        let mut pop = Population::sample(&ls.marginals(), rows, 1)?;
        let name = format!("per-iteration, series-{}, N = {rows}", ls.dim);
        let t = timed_run(name, &ls, ls.exact_pf(), fast(max_calls), &mut pop)?;
        println!("{}", t.line());
        per_iteration.push(t);
    }
    let mut totals = Vec::new();
    let problems: [(&str, &dyn LimitState, Vec<Marginal>, f64); 2] = [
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
    ];
    for (name, ls, m, exact) in &problems {
        let mut pop = Population::sample(m, START_POPULATION, 1)?;
        let opts = AkMcsOptions {
            cov_target: Some(0.05),
            ..fast(1000)
        };
        let t = timed_run(
            format!("totals, {name}, growing"),
            *ls,
            *exact,
            opts,
            &mut pop,
        )?;
        println!("{}", t.line());
        totals.push(t);
    }
    let mut before_runs = Vec::new();
    if before {
        let (name, ls, m, exact) = &problems[0];
        let mut pop = Population::sample(m, 1_000_000, 1)?;
        let opts = AkMcsOptions {
            seed: 1,
            ..AkMcsOptions::default()
        };
        let t = timed_run(
            format!("before, {name}, N = 10^6"),
            *ls,
            *exact,
            opts,
            &mut pop,
        )?;
        println!("{}", t.line());
        before_runs.push(t);
    }
    let written = dir.join("akmcs.json");
    let report = BenchReport {
        per_iteration,
        totals,
        before: before_runs,
        threads: threads(),
        revision: crate::git_revision(),
        written: written.clone(),
    };
    std::fs::write(&written, serde_json::to_string_pretty(&report)?)?;
    Ok(report)
}

/// Threads available to the run (the figures depend on it).
fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quick_bench_writes_its_report_and_the_growing_runs_meet_the_exact_pf() {
        let dir = tempfile::tempdir().expect("tempdir");
        let r = run_akmcs(dir.path(), true, false).expect("bench runs");
        let text = std::fs::read_to_string(dir.path().join("akmcs.json")).expect("written");
        let v: serde_json::Value = serde_json::from_str(&text).expect("json");
        assert_eq!(v["per_iteration"].as_array().map(Vec::len), Some(2));
        for t in &r.per_iteration {
            assert!(t.calls <= 150 && t.iterations > 0, "{}", t.line());
        }
        // The growing runs converge to their COV target within 3 COV of the exact Pf.
        for t in &r.totals {
            assert_eq!(t.stop, "Converged", "{}", t.line());
            assert!(t.cov <= 0.05, "{}", t.line());
            let z = (t.pf - t.exact_pf).abs() / (t.cov * t.pf);
            assert!(z <= 3.0, "{}: z {z}", t.line());
        }
    }
}
